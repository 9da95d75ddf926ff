#!/usr/bin/env python3
"""Where a kernel's instructions go, from Nsight Compute's source page (on_card.sh's ncusrc phase).

  python3 bench/race/ncu_lines.py RESULTS/ncusrc_grid_source.csv[.gz] [--top 30]

Reads `ncu --page source --csv --print-source cuda,sass` (SourceCounters collected with -lineinfo)
and prints, per source file, and then per source line (the most executed first): the share of the
warp instructions executed, the share of the warp-stall samples, and the lanes active per executed
instruction (32 = every lane of the warp busy; what is lost below it is SIMT divergence).
"""
import argparse
import collections
import csv
import gzip
import sys


def rows_of(path):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt", newline="") as f:
        yield from csv.reader(f)


def read(path):
    """(file, line, source, warp instructions, thread instructions, stall samples) per source line."""
    lines, header, fname = [], None, "?"
    for r in rows_of(path):
        if len(r) == 2 and r[0] == "File Path":
            fname = r[1].rsplit("/", 1)[-1]
            continue
        if r and r[0] == "Line No":
            header = {}
            for i, name in enumerate(r):  # "Source" comes twice (CUDA, SASS): the first of each name
                header.setdefault(name, i)
            continue
        if not header or not r or not r[0] or len(r) < len(header):
            continue
        try:
            warp = int(r[header["Instructions Executed"]])
            thread = int(r[header["Thread Instructions Executed"]])
            stall = int(r[header["Warp Stall Sampling (All Samples)"]])
        except (KeyError, ValueError):
            continue
        lines.append((fname, r[0], r[1].strip(), warp, thread, stall))
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv")
    ap.add_argument("--top", type=int, default=30)
    a = ap.parse_args()
    lines = read(a.csv)
    if not lines:
        sys.exit(f"{a.csv}: no source lines with instruction counts (was SourceCounters collected?)")
    warps = sum(x[3] for x in lines) or 1
    stalls = sum(x[5] for x in lines) or 1
    print(f"{a.csv}: {warps:,} warp instructions, {stalls:,} stall samples, "
          f"{sum(x[4] for x in lines) / warps:.1f} lanes an instruction")
    by_file = collections.defaultdict(lambda: [0, 0, 0])
    for f, _, _, w, t, s in lines:
        by_file[f][0] += w
        by_file[f][1] += t
        by_file[f][2] += s
    print("\n| file | warp instructions | stall samples | lanes an instruction |\n| --- | ---: | ---: | ---: |")
    for f, (w, t, s) in sorted(by_file.items(), key=lambda kv: -kv[1][0]):
        if w:
            print(f"| {f} | {100 * w / warps:.1f}% | {100 * s / stalls:.1f}% | {t / w:.1f} |")
    print("\n| file:line | warp instructions | stall samples | lanes | source |\n| --- | ---: | ---: | ---: | --- |")
    for f, n, src, w, t, s in sorted(lines, key=lambda x: -x[3])[: a.top]:
        print(f"| {f}:{n} | {100 * w / warps:.1f}% | {100 * s / stalls:.1f}% | {t / max(w, 1):.1f} | "
              f"`{src[:80].replace('|', '/')}` |")


if __name__ == "__main__":
    main()
