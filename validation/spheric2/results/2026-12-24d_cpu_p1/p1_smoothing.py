#!/usr/bin/env python3
"""P1's first impact peak, raw and after a centred moving average, for the runs of this folder.

Usage: p1_smoothing.py RUN_DIR [RUN_DIR ...]   (each holding run/probes.csv, run/summary.json and
spheric2_result.json, as validation/run.sh writes them)

The peak is compare.py's: the largest sample in [t_rise, t_rise + 0.05 s], t_rise the first time
the series reaches 2 kPa after 0.05 s. The smoothed peak is the same definition applied to the
series after vlib.moving_average (a centred boxcar of round(width / probe dt) samples). With probes
every 1 ms a 1 ms window is one sample, i.e. the raw series. The experiment (1 kHz) is put through
the same filter, so the ratio sim / exp is like for like.
"""
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import vlib  # noqa: E402
import compare  # noqa: E402

WIDTHS = [0.001, 0.002, 0.005, 0.010, 0.020]
exp = compare.load_experiment(os.path.join(HERE, "..", "..", "data", "kleefsman2005_exp.dat.gz"))


def peak(t, p, w):
    y = p if w is None else vlib.moving_average(t, p, w)
    v, tp, _ = vlib.first_peak(t, y, compare.PEAK_THRESHOLD_PA, compare.PEAK_WINDOW_S, compare.PEAK_T_MIN_S)
    return v, tp


def row(label, t, p):
    out = {"raw": peak(t, p, None)}
    for w in WIDTHS:
        out[f"{w * 1000:g}ms"] = peak(t, p, w)
    return out


res = {"experiment": row("experiment", exp["time"], exp["P1"])}
for d in sys.argv[1:]:
    names, t, sim = vlib.read_probes_csv(os.path.join(d, "run", "probes.csv"))
    r = row(d, t, sim["P1"])
    s = vlib.read_summary(os.path.join(d, "run", "summary.json"))
    esc = [(e.get("time"), e.get("escaped_fluid_particles")) for e in s.get("series", [])]
    r["escaped_fluid_particles"] = esc
    r["t_end"] = float(t[-1])
    try:
        f = json.load(open(os.path.join(d, "spheric2_result.json")))["figures"]
        r["height_rms_m"] = f["height_rms_m"]
        r["window_covered_s"] = f["window_covered_s"]
    except (OSError, KeyError):
        pass
    res[os.path.normpath(d)] = r

e = res["experiment"]
for k, r in res.items():
    cells = []
    for key in ["raw"] + [f"{w * 1000:g}ms" for w in WIDTHS]:
        v, tp = r[key]
        cells.append("n/a" if v is None else f"{v / 1000:.1f} kPa @ {tp:.3f} ({v / e[key][0]:.2f}x)")
    print(f"{k}: " + " | ".join(f"{key}: {c}" for key, c in zip(["raw"] + [f'{w * 1000:g}ms' for w in WIDTHS], cells)))
    if "escaped_fluid_particles" in r:
        print(f"   t_end {r['t_end']:.4f} s, height RMS {r.get('height_rms_m')}, window {r.get('window_covered_s')}")
        esc = [(tt, n) for tt, n in r["escaped_fluid_particles"] if n]
        print(f"   escaped_fluid_particles: max {max([n for _, n in r['escaped_fluid_particles']] or [0])}"
              f", first nonzero at {esc[0][0] if esc else None} s, last output {r['escaped_fluid_particles'][-1]}")
json.dump(res, open(os.path.join(HERE, "p1_smoothing.json"), "w"), indent=1)
