#!/usr/bin/python3
"""The tables of this folder's README from the runs' probes and summaries.

    /usr/bin/python3 validation/spheric2/results/2026-12-24e/figures.py [--json OUT.json]

1. Each run's error figures against the experiment (compare.py's definitions, vlib's functions):
   the RMS of H1-H4 over [0, 6] s and over [0, 3.95] s (the window in which no dp 0.01 run had yet
   excluded a particle, and which the runs of 2026-12-24b that stopped at 4.346 and 4.899 s cover),
   and P1's first peak.
2. Fluid particles outside the boundaries (summary.json's series, `escaped_fluid_particles`, one
   value per 0.05 s output) and excluded by the density limits (`excluded_particles`). A run chained
   over several calls (2026-12-24b/dp0.01_grid) keeps only its last segments' series in summary.json.
"""
import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
RES = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(RES, "..", ".."))
sys.path.insert(0, os.path.join(RES, ".."))
import vlib  # noqa: E402
import compare  # noqa: E402

RUNS = [
    ("dp 0.01 grid, exclusion (24e)", "2026-12-24e/dp0.01_grid_rhopout"),
    ("dp 0.01 uniform, exclusion (24c)", "2026-12-24c/dp0.01_uniform_rhopout"),
    ("dp 0.01 grid, warp queues, no exclusion, stopped 4.346 s (24b)", "2026-12-24b/dp0.01_grid"),
    ("dp 0.01 uniform, no exclusion, stopped 4.899 s (24b)", "2026-12-24b/dp0.01_uniform"),
    ("dp 0.02 grid (24e)", "2026-12-24e/dp0.02_grid"),
    ("dp 0.02 uniform (24e)", "2026-12-24e/dp0.02_uniform"),
    ("dp 0.02 grid, warp queues (24b)", "2026-12-24b/dp0.02_grid"),
    ("dp 0.02 uniform (24b)", "2026-12-24b/dp0.02_uniform"),
]
WINDOWS = [(0.0, 3.95), (0.0, 6.0)]


def run_figures(d):
    exp = compare.load_experiment(compare.DEFAULT_EXP)
    _, ts, sim = vlib.read_probes_csv(os.path.join(RES, d, "run", "probes.csv"))
    with open(os.path.join(RES, d, "run", "summary.json")) as f:
        s = json.load(f)
    out = {"t_end": float(ts[-1]), "status": s.get("status"), "steps": s.get("steps"),
           "wall_s": s.get("wall_time_s"), "device": s.get("device"), "rms": {}}
    for lo, hi in WINDOWS:
        key = f"{lo:g}-{hi:g}"
        if ts[-1] < hi - compare.END_TIME_SLACK_S:
            out["rms"][key] = None
            continue
        out["rms"][key] = {n: vlib.rms_error_on_reference(exp["time"], exp[n], ts, sim[n], lo, hi)[0]
                           for n in compare.HEIGHTS}
    pv, pt, _ = vlib.first_peak(ts, sim["P1"], compare.PEAK_THRESHOLD_PA, compare.PEAK_WINDOW_S,
                                compare.PEAK_T_MIN_S)
    out["p1_peak_pa"], out["p1_peak_s"] = pv, pt
    ser = s["series"]
    esc = [(r["time"], r.get("escaped_fluid_particles") or 0) for r in ser]
    exc = [(r["time"], r.get("excluded_particles") or 0) for r in ser]
    nz = [e for e in esc if e[1] > 0]
    mx = max(esc, key=lambda e: e[1])
    out["escaped"] = {"max": mx[1], "max_at_s": mx[0], "outputs": len(esc), "outputs_nonzero": len(nz),
                      "first_s": nz[0][0] if nz else None, "last_s": nz[-1][0] if nz else None,
                      "at_end": esc[-1][1], "sum_over_outputs": int(sum(e[1] for e in esc))}
    fx = [e for e in exc if e[1] > 0]
    out["series_span_s"] = [ser[0]["time"], ser[-1]["time"]]
    out["excluded"] = {"final": exc[-1][1], "first_output_s": fx[0][0] if fx else None}
    out["mass"] = [ser[0]["mass"], ser[-1]["mass"]]
    out["density_range_outputs"] = [min(r["density_min"] for r in ser), max(r["density_max"] for r in ser)]
    out["dt_min_s"] = s["time_step"]["min"]
    return out


def f4(v):
    return "-" if v is None else f"{v:.4f}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=os.path.join(HERE, "figures.json"))
    a = ap.parse_args(argv)
    res = {}
    for label, d in RUNS:
        res[d] = dict(run_figures(d), label=label)
    print("### RMS against the experiment (m) and P1's first peak\n")
    print("| run | to (s) | H1 0-3.95 | H2 0-3.95 | H3 0-3.95 | H4 0-3.95 | H1 0-6 | H2 0-6 | H3 0-6 | H4 0-6 | P1 peak (kPa, s) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |")
    for d, r in res.items():
        a_ = r["rms"]["0-3.95"] or {}
        b_ = r["rms"]["0-6"] or {}
        pk = "-" if r["p1_peak_pa"] is None else f"{r['p1_peak_pa'] / 1000:.2f}, {r['p1_peak_s']:.3f}"
        print(f"| {r['label']} (`{d}`) | {r['t_end']:.3f} | "
              + " | ".join(f4(a_.get(n)) for n in compare.HEIGHTS) + " | "
              + " | ".join(f4(b_.get(n)) for n in compare.HEIGHTS) + f" | {pk} |")
    print("\n### Fluid particles outside the boundaries (`escaped_fluid_particles`) and excluded\n")
    print("| run | outputs cover (s) | most at an output (at s) | outputs with any / all | first, last (s) | at the end | sum over outputs | excluded at the end (first output) | fluid mass start, end (kg) | density at outputs (kg/m^3) | smallest dt (s) |")
    print("| --- | --- | --- | --- | --- | ---: | ---: | --- | --- | --- | ---: |")
    for d, r in res.items():
        e, x = r["escaped"], r["excluded"]
        span = "-" if e["first_s"] is None else f"{e['first_s']:.2f}, {e['last_s']:.2f}"
        first_x = "-" if x["first_output_s"] is None else f"{x['first_output_s']:.2f}"
        sp = r["series_span_s"]
        print(f"| {r['label']} | {sp[0]:.2f} to {sp[1]:.2f} | {e['max']} ({e['max_at_s']:.2f}) | {e['outputs_nonzero']} / {e['outputs']} | "
              f"{span} | {e['at_end']} | {e['sum_over_outputs']} | {x['final']} ({first_x}) | "
              f"{r['mass'][0]:.2f}, {r['mass'][1]:.2f} | {r['density_range_outputs'][0]:.0f} to "
              f"{r['density_range_outputs'][1]:.0f} | {r['dt_min_s']:.2e} |")
    with open(a.json, "w") as f:
        json.dump(res, f, indent=1)
        f.write("\n")
    print(f"\nwrote {a.json}")


if __name__ == "__main__":
    main()
