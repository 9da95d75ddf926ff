#!/usr/bin/python3
"""The table of validation/spheric2/results/2026-12-25j_cpu_mdbc_dp0.03/README.md, from the runs' files:

    /usr/bin/python3 validation/spheric2/results/2026-12-25j_cpu_mdbc_dp0.03/tables.py

ngrid's mDBC with the penetration control (symplectic) at dp 0.03 on the CPU, two variants of this
folder (DensityDT 3's diffusion, "fourtakas_full"; the pressure-cloning extrapolation) beside the
fifth session's mDBC runs (2026-12-25i_cpu_mdbc_dp0.03) and DBC at the same spacing (2026-12-25g_ddt,
the same scene), each through validation/spheric2/compare.py over [0, T], T the shorter of
the run and 1.3 s.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import screen_table  # noqa: E402  (validation/spheric2/screen_table.py)

G = os.path.join(HERE, "..", "2026-12-25g_ddt")
I = os.path.join(HERE, "..", "2026-12-25i_cpu_mdbc_dp0.03")
RUNS = [  # (label, dp, run folder)
    ("DBC, symplectic", 0.03, os.path.join(G, "cpu_dp0.03_1.3s_symplectic_fourtakas")),
    ("mDBC gradient, symplectic", 0.03, os.path.join(I, "mdbc_gradient_symplectic")),
    ("mDBC gradient, symplectic, no-penetration", 0.03, os.path.join(I, "mdbc_gradient_symplectic_nopen")),
    ("**mDBC gradient, no-penetration, fourtakas_full**", 0.03, os.path.join(HERE, "full_nopen")),
    ("**mDBC pressure_clone, no-penetration**", 0.03, os.path.join(HERE, "clone_nopen")),
]


if __name__ == "__main__":
    screen_table.main(RUNS)
