#!/usr/bin/python3
"""The table of validation/spheric2/results/2026-12-25i_cpu_mdbc_dp0.03/README.md, from the runs' files:

    /usr/bin/python3 validation/spheric2/results/2026-12-25i_cpu_mdbc_dp0.03/tables.py

ngrid's mDBC (gradient, symplectic) with and without the penetration control at dp 0.03 on the CPU,
beside DBC at the same spacing (2026-12-25g_ddt, the same scene) and mDBC at dp 0.04
(2026-12-25f_cpu_mdbc_box), each through validation/spheric2/compare.py over [0, T], T the shorter of
the run and 1.3 s.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import screen_table  # noqa: E402  (validation/spheric2/screen_table.py)

G = os.path.join(HERE, "..", "2026-12-25g_ddt")
F = os.path.join(HERE, "..", "2026-12-25f_cpu_mdbc_box")
RUNS = [  # (label, dp, run folder)
    ("DBC, Verlet", 0.03, os.path.join(G, "cpu_dp0.03_1.3s_fourtakas")),
    ("DBC, symplectic", 0.03, os.path.join(G, "cpu_dp0.03_1.3s_symplectic_fourtakas")),
    ("**mDBC gradient, symplectic**", 0.03, os.path.join(HERE, "mdbc_gradient_symplectic")),
    ("**mDBC gradient, symplectic, no-penetration**", 0.03, os.path.join(HERE, "mdbc_gradient_symplectic_nopen")),
    ("mDBC gradient, symplectic", 0.04, os.path.join(F, "ngrid_mdbc_gradient_symplectic_box")),
    ("mDBC gradient, symplectic, no-penetration", 0.04, os.path.join(F, "ngrid_mdbc_gradient_symplectic_box_nopen")),
]


if __name__ == "__main__":
    screen_table.main(RUNS)
