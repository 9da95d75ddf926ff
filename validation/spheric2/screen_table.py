"""The table of a SPHERIC 2 screen: runs over [0, T] (T the shorter of the run and `until`), one row each,
through compare.py (the results folders' tables.py print theirs with it):

    import screen_table; screen_table.main([(label, dp, run folder), ...])

Columns: the height RMS, the fronts' arrivals against the experiment, P1's first peak (raw and after
the 5 ms mean), the most fluid particles past a wall plane at an output, when the first was, and the
deepest one, in spacings.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare  # noqa: E402  (validation/spheric2/compare.py)

HEADER = ("| run | dp (m) | window (s) | H1 RMS (m) | H2 RMS | H3 RMS | H4 RMS | H3 arrival - exp (s) | H2 | H1 "
          "| P1 peak (kPa) | at (s) | 5 ms mean (kPa) | most past a wall plane | first at (s) | deepest (dp) |\n"
          "| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")


def fmt(v, spec):
    return "n/a" if v is None else format(v, spec)


def row(label, dp, run, until=1.3):
    s = compare.vlib.read_run_summary(run)
    until = min(until, float(s.get("simulated_time_s") or until))
    res, _, _, _ = compare.compare(run, None, compare.DEFAULT_EXP, None, True, until)
    f = res["figures"]
    h, arr, p1 = f["height_rms_m"], f["arrival_s"], f["p1_first_peak"]
    series = s.get("series", [])
    first = next((p["time"] for p in series if (p.get("escaped_fluid_particles") or 0) > 0), None)
    depth = max((float(p.get("escape_depth_m") or 0) for p in series), default=0.0)
    cells = [label, f"{dp}", f"[0, {until:g}]"]
    cells += [fmt(h[n], ".4f") for n in ("H1", "H2", "H3", "H4")]
    cells += [fmt(arr[n]["sim_minus_exp"], "+.3f") for n in ("H3", "H2", "H1")]
    cells += [fmt(None if p1["value_pa"] is None else p1["value_pa"] / 1e3, ".1f"), fmt(p1["time_s"], ".3f"),
              fmt(None if p1["smoothed_5ms_value_pa"] is None else p1["smoothed_5ms_value_pa"] / 1e3, ".1f")]
    most = f["escaped_fluid_particles_max"]
    cells += [fmt(None if most is None else int(most), "d"), fmt(first, ".2f"), f"{depth / dp:.2f}"]
    return "| " + " | ".join(cells) + " |"


def main(runs, until=1.3):
    print(HEADER)
    for label, dp, run in runs:
        if not os.path.exists(os.path.join(run, "summary.json")):
            print(f"| {label} | {dp} | (not run) |" + " |" * 13)
            continue
        print(row(label, dp, run, until))
