#!/usr/bin/python3
"""How far apart are two SPHERIC 2 runs' probes? (grid against comparator, issue 18: "its probes
equal the comparator's within round-off growth").

    /usr/bin/python3 validation/spheric2/results/2026-12-24e/probe_diff.py [--json OUT.json]

For each pair of runs below (each a folder with run/probes.csv) and each probe (H1-H4 in m, P1-P8 in
Pa), over the windows [0, 0.5], [0, 2], [0, 3.95] and [0, 6] s (cut to the time both runs cover):
  * rms: the RMS of B - A, B interpolated linearly (numpy.interp) onto A's sample times;
  * max: the largest |B - A| on those samples;
  * first_any: the first sample time at which the two differ at all (the same row of both files,
    while both rows carry the same time stamp; after the stamps part, interpolated as above);
  * first_tol: the first time |B - A| exceeds 1e-6 m (heights) or 1 Pa (pressures).
Also: the first row whose time stamp differs (the runs' time steps parted), whether the two files
are byte-identical, and whether the probe positions (the header) agree.

[0, 3.95] s is the window in which no dp 0.01 run had excluded a particle yet (the comparator's first
exclusion came between 3.965 and 4.0 s, the grid's between 4.05 and 4.1 s), so differences there are
the summation order's alone. The reference pairs (two runs that differ only in the order of their
sums: another search or another kernel of the same search) show how large round-off growth is on
this flow; a grid-vs-comparator pair "within round-off growth" differs no more than they do.
"""
import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
RES = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(RES, "..", ".."))
import vlib  # noqa: E402

HEIGHTS = ["H1", "H2", "H3", "H4"]
PRESSURES = [f"P{k}" for k in range(1, 9)]
WINDOWS = [(0.0, 0.5), (0.0, 2.0), (0.0, 3.95), (0.0, 6.0)]
TOL = {"m": 1e-6, "Pa": 1.0}
GROWTH = [(0.0, 0.1), (0.1, 0.2), (0.2, 0.3), (0.3, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.95), (3.95, 6.0)]

# (label, A, B, kind): kind "test" is the pair the issue asks about, "ref" a round-off reference,
# "excl" the same code with and without the density exclusion (equal until the first exclusion),
# "same" a pair expected to be bit-identical.
PAIRS = [
    ("dp 0.01: grid (pair list, fused walk; exclusion) vs uniform comparator (exclusion)",
     "2026-12-24c/dp0.01_uniform_rhopout", "2026-12-24e/dp0.01_grid_rhopout", "test"),
    ("dp 0.02: grid (pair list, fused walk) vs uniform comparator, one call",
     "2026-12-24e/dp0.02_uniform", "2026-12-24e/dp0.02_grid", "test"),
    ("ref dp 0.01: grid (warp queues, 2026-12-24b) vs uniform (2026-12-24b), no exclusion, to 4.346 s",
     "2026-12-24b/dp0.01_uniform", "2026-12-24b/dp0.01_grid", "ref"),
    ("ref dp 0.01: grid (warp queues, 24b, no exclusion) vs grid (pair list, 24e, exclusion from 4.1 s)",
     "2026-12-24b/dp0.01_grid", "2026-12-24e/dp0.01_grid_rhopout", "ref"),
    ("excl dp 0.01: uniform 24b (no exclusion) vs uniform 24c (exclusion from ~3.97 s)",
     "2026-12-24b/dp0.01_uniform", "2026-12-24c/dp0.01_uniform_rhopout", "excl"),
    ("ref dp 0.02: grid (warp queues, 2026-12-24b) vs uniform (2026-12-24b)",
     "2026-12-24b/dp0.02_uniform", "2026-12-24b/dp0.02_grid", "ref"),
    ("ref dp 0.02: grid (warp queues, 24b) vs grid (pair list, fused walk, 24e)",
     "2026-12-24b/dp0.02_grid", "2026-12-24e/dp0.02_grid", "ref"),
    ("same dp 0.02: grid, pair list, H200 (24c, dp0.02_grid_list) vs fused walk, H100 (24e)",
     "2026-12-24c/dp0.02_grid_list", "2026-12-24e/dp0.02_grid", "same"),
    ("same dp 0.02: uniform H200 (24c) vs uniform H100 (24e)",
     "2026-12-24c/dp0.02_uniform", "2026-12-24e/dp0.02_uniform", "same"),
]


def header_positions(path):
    with open(path) as f:
        for line in f:
            if line.startswith("#") and "height (" in line:
                return line.strip()
    return None


def first_time(t, mask):
    i = np.flatnonzero(mask)
    return None if i.size == 0 else float(t[i[0]])


def diff_pair(a_dir, b_dir):
    pa = os.path.join(RES, a_dir, "run", "probes.csv")
    pb = os.path.join(RES, b_dir, "run", "probes.csv")
    _, ta, A = vlib.read_probes_csv(pa)
    _, tb, B = vlib.read_probes_csv(pb)
    with open(pa, "rb") as f1, open(pb, "rb") as f2:
        identical = f1.read() == f2.read()
    n = min(len(ta), len(tb))
    same_t = ta[:n] == tb[:n]
    t_part = None if same_t.all() else float(ta[np.flatnonzero(~same_t)[0]])
    stamp_offset = float(np.max(np.abs(ta[:n] - tb[:n])))
    # rows that share a stamp are compared row by row; afterwards B is interpolated onto A's times
    k = n if t_part is None else int(np.flatnonzero(~same_t)[0])
    t_common = min(ta[-1], tb[-1])
    m = ta <= t_common
    t = ta[m]
    out = {"identical_bytes": identical, "same_positions": header_positions(pa) == header_positions(pb),
           "t_a": float(ta[-1]), "t_b": float(tb[-1]), "covered_s": float(t_common),
           "time_stamps_part_at_s": t_part, "largest_stamp_offset_s": stamp_offset, "probes": {},
           "growth": {}}
    for name in HEIGHTS + PRESSURES:
        unit = "m" if name in HEIGHTS else "Pa"
        bi = np.interp(t, tb, B[name])
        bi[:k] = B[name][:k]                      # exact rows while the stamps agree
        d = bi - A[name][m]
        rec = {"unit": unit,
               "first_any_s": first_time(t, d != 0),
               "first_tol_s": first_time(t, np.abs(d) > TOL[unit]),
               "windows": {}}
        for lo, hi in WINDOWS:
            w = (t >= lo) & (t <= hi)
            key = f"{lo:g}-{hi:g}"
            if hi > t_common + 0.002:
                rec["windows"][key] = None         # the pair does not cover this window
                continue
            rec["windows"][key] = {"rms": float(np.sqrt(np.mean(d[w] ** 2))),
                                   "max": float(np.max(np.abs(d[w])))}
        out["probes"][name] = rec
        if name in HEIGHTS:                        # the largest |B - A| in successive intervals
            out["growth"][name] = {f"{lo:g}-{hi:g}": (None if hi > t_common + 0.002 else
                                   float(np.max(np.abs(d[(t >= lo) & (t < hi)]))))
                                   for lo, hi in GROWTH}
    return out


def plot(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 2, figsize=(13, 8), sharex=True)
    for ax, name in zip(axes.flat, HEIGHTS):
        for r in results:
            if r["kind"] == "same":
                continue
            _, ta, A = vlib.read_probes_csv(os.path.join(RES, r["a"], "run", "probes.csv"))
            _, tb, B = vlib.read_probes_csv(os.path.join(RES, r["b"], "run", "probes.csv"))
            m = ta <= min(ta[-1], tb[-1])
            d = np.abs(np.interp(ta[m], tb, B[name]) - A[name][m])
            # the running maximum over 10 ms, so the curves read as envelopes
            env = np.array([d[max(0, i - 10):i + 1].max() for i in range(d.size)])
            style = {"test": dict(lw=1.6), "ref": dict(lw=0.8, ls="--", alpha=0.8),
                     "excl": dict(lw=0.8, ls=":", color="k")}[r["kind"]]
            ax.semilogy(ta[m], np.maximum(env, 1e-9), label=r["label"][:70], **style)
        ax.axhline(1e-6, color="k", lw=0.6)
        ax.set_title(f"|{name}(B) - {name}(A)|, 10 ms running max")
        ax.set_ylim(1e-8, 0.3)
        ax.set_xlim(0, 6)
        ax.grid(alpha=0.3)
        ax.set_ylabel("m")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    axes[0, 0].legend(fontsize=6, loc="lower right")
    fig.suptitle("SPHERIC 2 probes: grid against comparator (solid), round-off reference pairs (dashed), "
                 "with/without the density exclusion (dotted)")
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    fig.savefig(path, dpi=100)
    plt.close(fig)


def fmt(v, f):
    return "-" if v is None else format(v, f)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=os.path.join(HERE, "probe_diff.json"))
    a = ap.parse_args(argv)
    results = []
    for label, ad, bd, kind in PAIRS:
        r = diff_pair(ad, bd)
        r.update({"label": label, "a": ad, "b": bd, "kind": kind})
        results.append(r)
        print(f"\n### {label}\nA = {ad}, B = {bd}; covered to {r['covered_s']:.3f} s; byte-identical: "
              f"{r['identical_bytes']}; same probe positions: {r['same_positions']}; time stamps part at "
              f"{fmt(r['time_stamps_part_at_s'], '.4f')} s (at most {1e6 * r['largest_stamp_offset_s']:.0f} us apart)\n")
        print("| probe | first differs (s) | first > 1e-6 m / 1 Pa (s) | "
              + " | ".join(f"RMS {lo:g}-{hi:g} s" for lo, hi in WINDOWS) + " | max 0-6 s |")
        print("| --- | ---: | ---: | " + " | ".join("---:" for _ in WINDOWS) + " | ---: |")
        for name, rec in r["probes"].items():
            f = ".2e" if rec["unit"] == "m" else ".0f"
            cells = []
            for lo, hi in WINDOWS:
                w = rec["windows"][f"{lo:g}-{hi:g}"]
                cells.append("-" if w is None else format(w["rms"], f))
            last = [w for w in rec["windows"].values() if w is not None][-1]
            print(f"| {name} ({rec['unit']}) | {fmt(rec['first_any_s'], '.3f')} | {fmt(rec['first_tol_s'], '.3f')} | "
                  + " | ".join(cells) + f" | {format(last['max'], f)} |")
    print("\n### The largest |B - A| of each height gauge in successive intervals (m)\n")
    print("| pair | gauge | " + " | ".join(f"{lo:g}-{hi:g} s" for lo, hi in GROWTH) + " |")
    print("| --- | --- | " + " | ".join("---:" for _ in GROWTH) + " |")
    for r in results:
        if r["kind"] == "same":
            continue
        for name in HEIGHTS:
            print(f"| {r['b']} - {r['a']} | {name} | "
                  + " | ".join(fmt(v, ".1e") for v in r["growth"][name].values()) + " |")
    plot(results, os.path.join(HERE, "probe_diff.png"))
    with open(a.json, "w") as f:
        json.dump(results, f, indent=1)
        f.write("\n")
    print(f"\nwrote {a.json}")


if __name__ == "__main__":
    main()
