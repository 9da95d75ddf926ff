#!/usr/bin/python3
"""Adds mDBC's wall normals to a GenCase 5.0 case of make_case.py, so that DualSPHysics 5.4 runs it
with mDBC (Boundary 2). DualSPHysics 5.4 reads them from the case file, one float3 array "BoundNor" in
the part item, a vector per boundary particle from the particle to its ghost node, the particle's mirror
across the wall's surface (JSphCpu_mdbc.cpp: gpos = pos + boundnor); only GenCase 5.4.350 or later
writes it, and the peer's GenCase is 5.0.185, whose normals file 5.4 refuses.

    /usr/bin/python3 validation/spheric2/dsph/add_normals.py CASE.bi4 --probes-json PROBES.json

The surfaces, as DualSPHysics' mDBC example of this case draws them (its "GeometryForNormals"): half a
dp from each wall's first layer of particles towards the fluid. The tank: the box [x0, x1] x [y0, y1] x
[z0, inf) of those surfaces (half a dp outside the column's first layer where it touches the tank's
walls, half a dp inside x = 0 on the far wall), a tank particle's ghost node its mirror across the box's nearest point
(across a face, an edge or a corner: boundnor = 2 (nearest point - particle)). The obstacle: the box laid
(PROBES.json "box", its first layers) grown by dp / 2 on its five open faces, a particle of its shell
mirrored across the nearest of them. Rewrites CASE.bi4 in place (a second run refuses: the array is there).
"""

import argparse
import json
import re
import struct
import sys

import jbinary

TANK = ((0.0, 0.0, 0.0), (3.22, 1.0, 1.0))


def surfaces(pos, nbound, dp, box_lo, box_hi):
    """The walls' surfaces, half a dp outside their first layers: the tank's (lo, hi) and the obstacle's
    (blo, bhi), from the particles of the case (boundary first, then the fluid at its start)."""
    fluid = pos[nbound:]
    # The tank's surfaces half a dp outside the fluid's first layer where the column touches a wall
    # (x+, y-, y+, the floor: the fluid fills the column from dp off the walls' first layers), and
    # half a dp inside x = 0, a lattice plane (pointref at the origin), where it does not.
    lo = [0.5 * dp, min(p[1] for p in fluid) - 0.5 * dp, min(p[2] for p in fluid) - 0.5 * dp]
    hi = [max(p[0] for p in fluid) + 0.5 * dp, max(p[1] for p in fluid) + 0.5 * dp, float("inf")]
    # the obstacle as make_case.py laid it, on GenCase's lattice: its first layers' coordinates
    blo = [box_lo[a] - 0.5 * dp for a in range(3)]
    bhi = [box_hi[a] + 0.5 * dp for a in range(3)]
    return lo, hi, blo, bhi


def normals(pos, nbound, dp, box_lo, box_hi):
    bound = pos[:nbound]
    lo, hi, blo, bhi = surfaces(pos, nbound, dp, box_lo, box_hi)
    shell = 3.0 * dp  # the obstacle's three layers, from its surfaces at dp / 2 outside the first
    out, nbox = [], 0
    for p in bound:
        d = [p[0] - blo[0], bhi[0] - p[0], p[1] - blo[1], bhi[1] - p[1], bhi[2] - p[2]]
        in_box = min(d) > 0 and p[2] > -0.25 * dp and min(d) < shell + 0.25 * dp
        if in_box:
            nbox += 1
            k = d.index(min(d))
            v = [0.0, 0.0, 0.0]
            v[(0, 0, 1, 1, 2)[k]] = (-2.0, 2.0, -2.0, 2.0, 2.0)[k] * d[k]
            out.append(v)
            continue
        q = [min(max(p[a], lo[a]), hi[a] if a < 2 else float("inf")) for a in range(3)]
        out.append([2.0 * (q[a] - p[a]) for a in range(3)])
    return out, nbox, lo, hi, blo, bhi


def case_particles(bi4, part):
    """The case's positions (boundary particles first, by id) and its boundary count (GenCase's .out)."""
    posd, idp = part.array(b"Posd"), part.array(b"Idp")
    if posd is None or idp is None or posd.type != 23 or idp.type != 8:
        raise ValueError("no Posd (double3) and Idp (uint) arrays")
    n = posd.count
    pos = [struct.unpack_from("<3d", posd.data, 24 * i) for i in range(n)]
    ids = struct.unpack("<%dI" % n, idp.data)
    ordered = 0
    while ordered < n and ids[ordered] == ordered:
        ordered += 1
    with open(bi4[:-len(".bi4")] + ".out", errors="replace") as f:
        m = re.search(r"bound=(\d+)", f.read())
    if not m or int(m.group(1)) > ordered:
        raise ValueError("the boundary count from GenCase's .out is missing or above the ordered ids")
    return pos, int(m.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bi4", help="GenCase's case file (NAME.bi4), rewritten in place")
    ap.add_argument("--probes-json", required=True, help="make_case.py's --probes-json (dp and the box as laid)")
    a = ap.parse_args()
    try:
        with open(a.probes_json) as f:
            cfg = json.load(f)
        head, root = jbinary.load(a.bi4)
        part = root.find(b"PART_0000")
        if part is None:
            raise ValueError("no PART_0000 item")
        if part.array(b"BoundNor") is not None:
            raise ValueError("the case already has BoundNor")
        pos, nbound = case_particles(a.bi4, part)
    except (OSError, ValueError, KeyError) as e:
        print(f"add_normals.py: {a.bi4}: {e}", file=sys.stderr)
        return 2
    nor, nbox, lo, hi, blo, bhi = normals(pos, nbound, cfg["dp"], cfg["box"][0], cfg["box"][1])
    data = b"".join(struct.pack("<3f", *v) for v in nor)
    part.arrays.append(jbinary.Array(b"BoundNor", 0, jbinary.FLOAT3, nbound, data))
    jbinary.save(a.bi4, head, root)
    zero = sum(1 for v in nor if v == [0.0, 0.0, 0.0])
    print("add_normals.py: %d boundary particles (%d the obstacle's, %d without a normal); tank surfaces "
          "x %.4f..%.4f y %.4f..%.4f z %.4f; obstacle x %.4f..%.4f y %.4f..%.4f z ..%.4f" %
          (nbound, nbox, zero, lo[0], hi[0], lo[1], hi[1], lo[2], blo[0], bhi[0], blo[1], bhi[1], bhi[2]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
