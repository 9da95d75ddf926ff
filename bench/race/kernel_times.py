#!/usr/bin/env python3
"""Sums ncu's per-launch durations (gpu__time_duration.sum, --csv) by kernel: launches, total ms,
ms per step, share. Usage: kernel_times.py NCU_CSV STEPS (bench/race/on_card.sh, phase ncutime)."""
import csv
import re
import sys


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: kernel_times.py NCU_CSV STEPS")
    steps = int(sys.argv[2])
    rows = [l for l in open(sys.argv[1], errors="replace") if l.startswith('"')]
    total = {}
    for r in csv.DictReader(rows):
        if r.get("Metric Name") != "gpu__time_duration.sum":
            continue
        name = r["Kernel Name"].replace("(anonymous namespace)", "").replace("<unnamed>", "")
        name = re.sub(r"\(.*", "", name).split("<")[0].split("::")[-1].split(" ")[-1]
        unit = r.get("Metric Unit", "ns")
        v = float(r["Metric Value"].replace(",", ""))
        v *= {"ns": 1e-6, "usecond": 1e-3, "us": 1e-3, "msecond": 1.0, "ms": 1.0, "nsecond": 1e-6}.get(unit, 1e-6)
        n, t = total.get(name, (0, 0.0))
        total[name] = (n + 1, t + v)
    all_ms = sum(t for _, t in total.values())
    print(f"| kernel | launches | ms | ms per step ({steps} steps) | share |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for name, (n, t) in sorted(total.items(), key=lambda kv: -kv[1][1]):
        print(f"| {name} | {n} | {t:.3f} | {t / steps:.4f} | {100 * t / all_ms:.1f}% |")
    print(f"| all | {sum(n for n, _ in total.values())} | {all_ms:.3f} | {all_ms / steps:.4f} | 100% |")


if __name__ == "__main__":
    main()
