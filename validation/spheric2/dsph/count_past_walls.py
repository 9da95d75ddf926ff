#!/usr/bin/python3
"""Counts, in each particle file of a DualSPHysics run of make_case.py's case (-sv:binx), the fluid
particles past a wall: beyond the walls' surfaces half a dp outside their first layers (add_normals.py's
surfaces, mDBC's), which stand where ngrid's nominal faces stand relative to its own first layers
(ngrid lays them half a dp outside the faces), so the count is ngrid's escaped_fluid_particles.

    /usr/bin/python3 validation/spheric2/dsph/count_past_walls.py CASE.bi4 PARTS_DIR --probes-json PROBES.json

CASE.bi4 is GenCase's case (for the surfaces: the fluid's first layers at the start), PARTS_DIR holds
Part_NNNN.bi4. Prints one line per part (its time, the count, the deepest past its plane in dp, and
the count by wall), then the largest count.
"""

import argparse
import glob
import json
import os
import struct
import sys

import add_normals
import jbinary


def part_time(values):
    """TimeStep is a double among the part item's values (name, type 12, 8 bytes)."""
    key = b"TimeStep"
    i = values.find(struct.pack("<I", len(key)) + key)
    if i < 0:
        return None
    j = i + 4 + len(key)
    if struct.unpack_from("<i", values, j)[0] != 12:
        return None
    return struct.unpack_from("<d", values, j + 4)[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("case")
    ap.add_argument("parts")
    ap.add_argument("--probes-json", required=True)
    a = ap.parse_args()
    with open(a.probes_json) as f:
        cfg = json.load(f)
    _, root = jbinary.load(a.case)
    pos0, nbound = add_normals.case_particles(a.case, root.find(b"PART_0000"))
    lo, hi, blo, bhi = add_normals.surfaces(pos0, nbound, cfg["dp"], cfg["box"][0], cfg["box"][1])
    names = ["x-", "x+", "y-", "y+", "z-", "box"]
    worst = 0
    files = sorted(glob.glob(os.path.join(a.parts, "Part_[0-9][0-9][0-9][0-9].bi4")))
    if not files:
        print(f"count_past_walls.py: no Part_NNNN.bi4 in {a.parts}", file=sys.stderr)
        return 2
    for path in files:
        _, r = jbinary.load(path)
        part = r.items[0]
        arr, idp = part.array(b"Pos"), part.array(b"Idp")
        fmt, size = ("<3f", 12) if arr.type == 22 else ("<3d", 24)
        ids = struct.unpack("<%dI" % idp.count, idp.data)
        by = dict.fromkeys(names, 0)
        deepest = 0.0
        for k in range(arr.count):
            if ids[k] < nbound:
                continue
            x = struct.unpack_from(fmt, arr.data, size * k)
            for a_, (l, h) in enumerate(zip(lo, hi)):
                if x[a_] < l:
                    by[names[2 * a_]] += 1
                    deepest = max(deepest, l - x[a_])
                    break
                if x[a_] > h:
                    by[names[2 * a_ + 1]] += 1
                    deepest = max(deepest, x[a_] - h)
                    break
            else:
                if all(blo[q] < x[q] < bhi[q] for q in range(3)):
                    by["box"] += 1
                    deepest = max(deepest, min(x[0] - blo[0], bhi[0] - x[0], x[1] - blo[1], bhi[1] - x[1],
                                               bhi[2] - x[2]))
        total = sum(by.values())
        worst = max(worst, total)
        t = part_time(part.values)
        print("%s t=%s past a wall: %d, the deepest %.2f dp  %s" % (
            os.path.basename(path), "?" if t is None else "%.3f" % t, total, deepest / cfg["dp"],
            " ".join("%s %d" % kv for kv in by.items() if kv[1])))
    print("most past a wall: %d" % worst)
    return 0


if __name__ == "__main__":
    sys.exit(main())
