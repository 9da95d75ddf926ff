#!/usr/bin/python3
"""Counts, in each VTK snapshot of an ngrid SPHERIC 2 run (output.format = "vtk"), the fluid particles
past each wall plane, as summary.json's escaped_fluid_particles counts them in all (kernels/state_sums.hpp
WallPlanes: the tank's faces x-, x+, y-, y+, z- and the box's block), so that the leak has a place.

    /usr/bin/python3 validation/spheric2/results/2026-12-25c_cpu_mdbc/ngrid_past_walls.py RUN_DIR

Reads RUN_DIR/*.vtp (ngrid's raw appended PolyData, UInt64 headers); type 0 is fluid.
"""
import glob
import os
import re
import sys

import numpy as np

TANK = ((0.0, 0.0, 0.0), (3.22, 1.0, 1.0))
BOX = ((0.6635, 0.2985, 0.0), (0.8245, 0.7015, 0.161))
DP = 0.04  # the screen's spacing
NP_TYPES = {"Float32": np.float32, "UInt32": np.uint32, "UInt8": np.uint8}


def read_vtp(path):
    raw = open(path, "rb").read()
    head_end = raw.index(b"<AppendedData")
    head = raw[:head_end].decode()
    base = raw.index(b"_", head_end) + 1
    t = float(re.search(r'Name="TimeValue"[^>]*>([^<]+)<', head).group(1))
    out = {}
    for m in re.finditer(r'<DataArray type="(\w+)" Name="(\w+)" NumberOfComponents="(\d+)" format="appended" offset="(\d+)"', head):
        typ, name, comp, off = m.group(1), m.group(2), int(m.group(3)), int(m.group(4))
        n = int(np.frombuffer(raw, np.uint64, 1, base + off)[0])
        a = np.frombuffer(raw, NP_TYPES[typ], n // np.dtype(NP_TYPES[typ]).itemsize, base + off + 8)
        out[name] = a.reshape(-1, comp) if comp > 1 else a
    return t, out


def main(run):
    worst = 0
    for path in sorted(glob.glob(os.path.join(run, "*.vtp"))):
        t, d = read_vtp(path)
        x = d["position"][d["type"] == 0].astype(np.float64)
        by = {}
        deep = [0.0]
        left = np.ones(len(x), bool)
        for a, nm in enumerate("xyz"):
            lo = x[:, a] < TANK[0][a]
            by[nm + "-"] = int(np.sum(lo & left)); deep += list(TANK[0][a] - x[lo & left, a]); left &= ~lo
            if nm != "z":
                hi = x[:, a] > TANK[1][a]
                by[nm + "+"] = int(np.sum(hi & left)); deep += list(x[hi & left, a] - TANK[1][a]); left &= ~hi
        inbox = np.all((x > np.array(BOX[0])) & (x < np.array(BOX[1])), axis=1) & left
        by["box"] = int(np.sum(inbox))
        if inbox.any():
            b = x[inbox]
            deep += list(np.min(np.stack([b[:, 0] - BOX[0][0], BOX[1][0] - b[:, 0], b[:, 1] - BOX[0][1],
                                          BOX[1][1] - b[:, 1], BOX[1][2] - b[:, 2]]), axis=0))
        total = sum(by.values())
        worst = max(worst, total)
        print("t=%.3f past a wall: %d, the deepest %.2f dp  %s" % (t, total, max(deep) / DP,
                                                                 " ".join("%s %d" % kv for kv in by.items() if kv[1])))
    print("most past a wall: %d" % worst)


if __name__ == "__main__":
    main(sys.argv[1])
