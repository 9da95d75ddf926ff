#!/usr/bin/python3
"""The tables of validation/spheric2/results/2026-12-25h_h200/README.md, from the runs' files:

    /usr/bin/python3 validation/spheric2/results/2026-12-25h_h200/tables.py

Each row: one run through validation/spheric2/compare.py over the window named. ngrid's default search
throughout; the runs of this folder on an H200, the earlier ones (2026-12-25e_h100: fourtakas, the box
lattice; 2026-12-25g_ddt: fourtakas_full with 3 layers; 2026-12-25b_h100: DualSPHysics 5.4 with
DensityDT 2, 3 layers) on H100s.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import compare  # noqa: E402  (validation/spheric2/compare.py)

E = os.path.join(HERE, "..", "2026-12-25e_h100")
G = os.path.join(HERE, "..", "2026-12-25g_ddt")
B = os.path.join(HERE, "..", "2026-12-25b_h100")


def runs(dp):
    """(label, run folder) of every run at dp, the baseline first."""
    tag = {0.02: "dp0.02", 0.01: "dp0.01", 0.007: "dp0.007"}[dp]
    if dp == 0.007:
        return [("ngrid fourtakas, 3 layers, Verlet (H100)", os.path.join(E, "dp0.007_grid_box_1.5s", "run")),
                ("ngrid fourtakas_full, 3 layers (H100)", os.path.join(G, "card_dp0.007_fourtakas_full_1.5s", "run")),
                ("**ngrid fourtakas_full, 4 layers**", os.path.join(HERE, "card_dp0.007_fourtakas_full_4l_1.5s", "run")),
                ("DualSPHysics DensityDT 2, 3 layers (H100)", os.path.join(B, "dsph_dp0.007_dbc_1.5s", "run"))]
    return [("ngrid fourtakas, 3 layers, Verlet (H100)", os.path.join(E, f"{tag}_grid_box", "run")),
            ("ngrid fourtakas_full, 3 layers (H100)", os.path.join(G, f"card_{tag}_fourtakas_full", "run")),
            ("**ngrid fourtakas_full, 4 layers**", os.path.join(HERE, f"card_{tag}_fourtakas_full_4l", "run")),
            ("**ngrid fourtakas, symplectic**", os.path.join(HERE, f"card_{tag}_symplectic", "run")),
            ("DualSPHysics DensityDT 2, 3 layers (H100)", os.path.join(B, f"dsph_{tag}_dbc", "run")),
            ("**DualSPHysics DensityDT 3, 4 layers**", os.path.join(HERE, f"dsph_{tag}_dbc_ddt3_4l", "run"))]


WINDOWS = [(0.02, 6.0), (0.01, 6.0), (0.02, 1.5), (0.01, 1.5), (0.007, 1.5)]


def fmt(v, spec):
    return "n/a" if v is None else format(v, spec)


def run_facts(run):
    """The most fluid particles excluded and the highest fluid particle over the whole run (the
    earlier segments' series too), or None where the summary has no such series (DualSPHysics')."""
    s = compare.vlib.read_run_summary(run)
    excl = compare.vlib.series_max(s, "excluded_particles")
    tops = [float(p["max_position"][2]) for p in s.get("series", []) if p.get("max_position")]
    return (None if excl is None else int(excl)), (max(tops) if tops else None), s


def row(label, dp, until, run):
    res, _, _, _ = compare.compare(run, None, compare.DEFAULT_EXP, None, True, until)
    f = res["figures"]
    h, arr, p1 = f["height_rms_m"], f["arrival_s"], f["p1_first_peak"]
    excl, ztop, s = run_facts(run)
    most = f["escaped_fluid_particles_max"]
    cells = [label, f"{dp}", f"[0, {until}]", fmt(s.get("steps"), ",")]
    cells += [fmt(h[n], ".4f") for n in ("H1", "H2", "H3", "H4")]
    cells += [fmt(arr[n]["sim_minus_exp"], "+.3f") for n in ("H3", "H2", "H1")]
    cells += [fmt(None if p1["value_pa"] is None else p1["value_pa"] / 1e3, ".1f"), fmt(p1["time_s"], ".3f"),
              fmt(None if p1["smoothed_5ms_value_pa"] is None else p1["smoothed_5ms_value_pa"] / 1e3, ".1f")]
    cells += [fmt(None if most is None else int(most), "d"), fmt(excl, "d"), fmt(ztop, ".2f")]
    return "| " + " | ".join(cells) + " |"


def main():
    print("| run | dp (m) | window (s) | steps (whole run) | H1 RMS (m) | H2 RMS | H3 RMS | H4 RMS "
          "| H3 arrival - exp (s) | H2 | H1 | P1 peak (kPa) | at (s) | 5 ms mean (kPa) | most past a wall plane "
          "| excluded (most) | highest fluid z (m) |")
    print("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for dp, until in WINDOWS:
        for label, run in runs(dp):
            print(row(label, dp, until, run))


if __name__ == "__main__":
    main()
