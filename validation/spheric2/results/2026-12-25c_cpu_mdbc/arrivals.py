#!/usr/bin/python3
"""The table of this folder's README: the first time H3, H2, H1 read over 1 cm, and the most fluid
particles past a wall plane, for ngrid and DualSPHysics with DBC and mDBC at dp 0.04 (CPU).

    /usr/bin/python3 validation/spheric2/results/2026-12-25c_cpu_mdbc/arrivals.py
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", ".."))
import vlib  # noqa: E402

RUNS = [("ngrid DBC, Verlet (2026-12-24f_cpu_h1)", os.path.join(HERE, "..", "2026-12-24f_cpu_h1", "dp0.04_dbc_alpha0.01")),
        ("ngrid mDBC pressure_clone, Verlet (2026-12-25_cpu_mdbc)", os.path.join(HERE, "..", "2026-12-25_cpu_mdbc", "dp0.04_mdbc")),
        ("ngrid mDBC gradient, symplectic", os.path.join(HERE, "ngrid_mdbc_gradient_symplectic")),
        ("DualSPHysics DBC, Verlet", os.path.join(HERE, "dsph_dbc", "run")),
        ("DualSPHysics mDBC (slip mode 1), symplectic", os.path.join(HERE, "dsph_mdbc", "run"))]
print("| run | H3 (s) | H2 (s) | H1 (s) | most fluid past a wall plane |")
print("| --- | ---: | ---: | ---: | ---: |")
for name, run in RUNS:
    _, ts, sim = vlib.read_probes_csv(os.path.join(run, "probes.csv"))
    a = [vlib.first_crossing(ts, sim[n], 0.01) for n in ("H3", "H2", "H1")]
    with open(os.path.join(run, "summary.json")) as f:
        s = json.load(f)
    esc = [p.get("escaped_fluid_particles") for p in s.get("series", []) if "escaped_fluid_particles" in p]
    cells = ["n/a" if v is None else f"{v:.3f}" for v in a] + [str(max(esc)) if esc else "not counted"]
    print(f"| {name} | " + " | ".join(cells) + " |")
print("| experiment | 0.194 | 0.358 | 0.918 | 0 |")
