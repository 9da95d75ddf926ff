#!/usr/bin/python3
"""The tables of validation/spheric2/results/2026-12-25e_h100/README.md, from the runs' files:

    /usr/bin/python3 validation/spheric2/results/2026-12-25e_h100/tables.py

boundary.lattice = "blocks" (the layout before) against "box" (the default now), ngrid's default search,
each pair over the window both runs cover: dp 0.01 to 1.2 s (both on one H200, 2026-12-25d_h200), dp 0.007
to 1.5 s (blocks 2026-12-25b_h100, box here, H100s), and the 6 s runs at dp 0.02 and 0.01 (blocks
2026-12-25_h100, box here, H100s).
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import compare  # noqa: E402  (validation/spheric2/compare.py)

RES = os.path.join(HERE, "..")
PAIRS = [  # (dp, until, blocks run, box run)
    (0.01, 1.2, os.path.join(RES, "2026-12-25d_h200", "dp0.01_grid_blocks_1.2s", "run"),
     os.path.join(RES, "2026-12-25d_h200", "dp0.01_grid_box_1.2s", "run")),
    (0.007, 1.5, os.path.join(RES, "2026-12-25b_h100", "dp0.007_grid_1.5s", "run"),
     os.path.join(HERE, "dp0.007_grid_box_1.5s", "run")),
    (0.02, 6.0, os.path.join(RES, "2026-12-25_h100", "dp0.02_grid", "run"), os.path.join(HERE, "dp0.02_grid_box", "run")),
    (0.01, 6.0, os.path.join(RES, "2026-12-25_h100", "dp0.01_grid", "run"), os.path.join(HERE, "dp0.01_grid_box", "run")),
]


def fmt(v, spec):
    return "n/a" if v is None else format(v, spec)


def escapes(run):
    """The most fluid particles past a wall plane at any output, and by wall where the run counted it."""
    with open(os.path.join(run, "summary.json")) as fh:
        s = json.load(fh)
    most, by = 0, {}
    for p in s.get("series", []):
        most = max(most, int(p.get("escaped_fluid_particles", 0)))
        for w, n in (p.get("escaped_by_wall") or {}).items():
            by[w] = max(by.get(w, 0), int(n))
    where = ", ".join(f"{w} {n}" for w, n in by.items() if n) if by else "not counted by wall"
    return most, where or "none", s


def row(name, dp, until, run):
    res, _, _, _ = compare.compare(run, None, compare.DEFAULT_EXP, None, True, until)
    f = res["figures"]
    h, arr, p1 = f["height_rms_m"], f["arrival_s"], f["p1_first_peak"]
    most, where, s = escapes(run)
    cells = [name, f"{dp}", f"[0, {until}]", f"{s.get('fluid_particles'):,}"]
    cells += [fmt(h[n], ".4f") for n in ("H1", "H2", "H3", "H4")]
    cells += [fmt(arr[n]["sim_minus_exp"], "+.3f") for n in ("H3", "H2", "H1")]
    cells += [fmt(None if p1["value_pa"] is None else p1["value_pa"] / 1e3, ".1f"), fmt(p1["time_s"], ".3f"),
              fmt(None if p1["smoothed_5ms_value_pa"] is None else p1["smoothed_5ms_value_pa"] / 1e3, ".1f")]
    cells += [f"{most}", where]
    return "| " + " | ".join(cells) + " |"


def main():
    print("| lattice | dp (m) | window (s) | fluid particles | H1 RMS (m) | H2 RMS | H3 RMS | H4 RMS "
          "| H3 arrival - exp (s) | H2 | H1 | P1 peak (kPa) | at (s) | 5 ms mean (kPa) | most past a wall | where |")
    print("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for dp, until, blocks, box in PAIRS:
        print(row("blocks", dp, until, blocks))
        print(row("**box**", dp, until, box))


if __name__ == "__main__":
    main()
