#!/usr/bin/python3
"""The table of validation/spheric2/results/2026-12-25k_cpu_mdbc_trend/README.md, from the runs' files:

    /usr/bin/python3 validation/spheric2/results/2026-12-25k_cpu_mdbc_trend/tables.py

DBC (the scene as make_scene.py writes it) and the scene of make_scene.py --walls mdbc (mDBC, gradient,
the penetration control, symplectic, DensityDT 3) at dp 0.04 and 0.03 on the CPU, 0 to 1.3 s, each
through validation/spheric2/compare.py over [0, 1.3] s.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import screen_table  # noqa: E402  (validation/spheric2/screen_table.py)

RUNS = [(label, dp, os.path.join(HERE, f"{tag}_dp{dp}"))
        for dp in (0.04, 0.03) for label, tag in (("DBC (the scene)", "dbc"), ("**--walls mdbc**", "mdbc"))]
RUNS.insert(2, ("--walls mdbc, boundary.layers = 4", 0.04, os.path.join(HERE, "mdbc4l_dp0.04")))

if __name__ == "__main__":
    screen_table.main(RUNS)
