#!/usr/bin/python3
"""The tables of validation/spheric2/results/2026-12-25b_h100/README.md, from the runs' files:

    /usr/bin/python3 validation/spheric2/results/2026-12-25b_h100/tables.py

ngrid (the default search) and DualSPHysics 5.4 (DBC, the same physics: dsph/make_case.py) on SPHERIC 2
at dp 0.02, 0.01 and 0.007, every figure over the window all of them cover, [0, 1.5] s (dp 0.007 ran to
1.5 s), then the 6 s runs at 0.02 and 0.01 over [0, 6] s, then the wall clocks. The last row: DualSPHysics with mDBC (Boundary 2, SlipMode 1, symplectic; the
walls' normals from dsph/add_normals.py), dp 0.02 only (call 5).
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import compare  # noqa: E402  (validation/spheric2/compare.py)

EXP = compare.DEFAULT_EXP
PREV = os.path.join(HERE, "..", "2026-12-25_h100")
RUNS = [("ngrid", 0.02, os.path.join(PREV, "dp0.02_grid", "run")),
        ("ngrid", 0.01, os.path.join(PREV, "dp0.01_grid", "run")),
        ("ngrid", 0.007, os.path.join(HERE, "dp0.007_grid_1.5s", "run")),
        ("DualSPHysics", 0.02, os.path.join(HERE, "dsph_dp0.02_dbc", "run")),
        ("DualSPHysics", 0.01, os.path.join(HERE, "dsph_dp0.01_dbc", "run")),
        ("DualSPHysics", 0.007, os.path.join(HERE, "dsph_dp0.007_dbc_1.5s", "run")),
        ("DualSPHysics mDBC", 0.02, os.path.join(HERE, "dsph_dp0.02_mdbc", "run"))]


def fmt(v, spec):
    return "n/a" if v is None else format(v, spec)


def row(code, dp, run, until):
    res, _, _, _ = compare.compare(run, None, EXP, None, True, until)
    f = res["figures"]
    arr = f["arrival_s"]
    p1 = f["p1_first_peak"]
    with open(os.path.join(run, "summary.json")) as fh:
        s = json.load(fh)
    h = f["height_rms_m"]
    cells = [code, f"{dp}", f"{s.get('fluid_particles'):,}"]
    cells += [fmt(h[n], ".4f") for n in ("H1", "H2", "H3", "H4")]
    cells += [fmt(arr[n]["sim_minus_exp"], "+.3f") for n in ("H3", "H2", "H1")]
    cells += [fmt(None if p1["value_pa"] is None else p1["value_pa"] / 1e3, ".1f"), fmt(p1["time_s"], ".3f"),
              fmt(None if p1["smoothed_5ms_value_pa"] is None else p1["smoothed_5ms_value_pa"] / 1e3, ".1f")]
    esc = f.get("escaped_fluid_particles_max")
    cells += ["n/a" if esc is None else f"{int(esc)}", f"{s.get('excluded_particles', s.get('excluded_particles_total', 'n/a'))}"]
    return "| " + " | ".join(cells) + " |"


def table(until):
    print(f"\nOver [0, {until}] s:\n")
    print("| code | dp (m) | fluid particles | H1 RMS (m) | H2 RMS | H3 RMS | H4 RMS | H3 arrival - exp (s) | H2 | H1 "
          "| P1 peak (kPa) | at (s) | 5 ms mean (kPa) | most past a wall | excluded (run) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for code, dp, run in RUNS:
        if until > 1.5 and dp == 0.007:
            continue
        print(row(code, dp, run, until))


def speed():
    print("\nWall clock, dp 0.01 to 1.2 s, one call on one H100 (commit bb5804b), and the 6 s runs:\n")
    print("| run | particles | steps | wall (s) | ms per step |")
    print("| --- | ---: | ---: | ---: | ---: |")
    items = [("ngrid grid (default), 1.2 s", "dp0.01_grid_1.2s"), ("ngrid grid, list skin 0.25, 1.2 s", "dp0.01_gridl-0.25_1.2s"),
             ("ngrid uniform (comparator), 1.2 s", "dp0.01_uniform_1.2s"), ("DualSPHysics -cellmode:h, 1.2 s", "dsph_dp0.01_dbc_1.2s"),
             ("ngrid grid, 6 s (2026-12-25_h100)", os.path.join("..", "2026-12-25_h100", "dp0.01_grid")),
             ("ngrid uniform, 6 s (2026-12-25_h100)", os.path.join("..", "2026-12-25_h100", "dp0.01_uniform")),
             ("DualSPHysics, 6 s", "dsph_dp0.01_dbc"), ("ngrid grid dp 0.007, 1.5 s", "dp0.007_grid_1.5s"),
             ("DualSPHysics dp 0.007, 1.5 s", "dsph_dp0.007_dbc_1.5s")]
    for name, d in items:
        with open(os.path.join(HERE, d, "run", "summary.json")) as fh:
            s = json.load(fh)
        wall, steps = s.get("wall_time_s"), s.get("steps")
        print(f"| {name} | {s.get('particles'):,} | {steps:,} | {wall:.1f} | {1e3 * wall / steps:.3f} |")


if __name__ == "__main__":
    table(1.5)
    table(6.0)
    speed()
