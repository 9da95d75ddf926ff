#!/usr/bin/python3
"""Writes a DualSPHysics 5.4 case definition of SPHERIC benchmark 2 (Kleefsman et al. 2005), so that the
peer code runs the case ngrid validates on, on the same card, with in-run gauges at ngrid's probes.

    /usr/bin/python3 validation/spheric2/dsph/make_case.py --dp DP --wall dbc|mdbc --out CASE_Def.xml
        [--end 6.0] [--probes-json PROBES.json]

The frame, the tank, the column and the box are those of validation/spheric2/make_scene.py (x from the
wall opposite the water, z up). The wall is laid the way DualSPHysics' own examples lay it: its boundary
particles on the nominal faces of the tank and the box (GenCase's lattice, pointref at the origin), three
layers deep (ngrid lays ceil(2h / dp - 1/2) = 3 at coefh 1; --layers N for another depth), outward for the tank and inward for the box,
whose coordinates are rounded to the lattice as DualSPHysics' mDBC example of this case rounds them
(`roundpos`). The fluid fills the void of the column's block, so its first layer stands dp off the walls'.

Physics: ngrid's SPHERIC 2 scene (make_scene.py), in DualSPHysics' words: Wendland (Kernel 2), coefh 1
(h = sqrt(3) dp), coefsound 20 with the still water level 0.55 m (c0 = 20 sqrt(g 0.55)), artificial
viscosity 0.01 on fluid and walls, Fourtakas density diffusion 0.1 off beside a boundary (DensityDT 2;
--ddt 3 keeps it there, ngrid's "fourtakas_full"), CFL 0.2, RhopOut 700 / 1300, a hydrostatic start
(rhopgradient 2), no shifting.
  --wall dbc:  Boundary 1 (DBC), Verlet with an Euler step every 40 (ngrid's default integrator).
  --wall mdbc: Boundary 2 (mDBC, English et al. 2022), SlipMode 1, symplectic, as DualSPHysics 5.4's
               mDBC example of this case runs it. The walls' normals are not in this file: GenCase 5.0
               cannot put them where DualSPHysics 5.4 reads them; add_normals.py adds them to the case
               GenCase writes (the surfaces half a dp outside the walls' first layers, as the example's
               "GeometryForNormals" draws them).

Gauges (DualSPHysics' JGaugeSystem, every 1 ms):
  H1-H4: `swl` on the vertical line at (x, 0.5) from z = 0 to 1: the free surface where the fluid's
         kernel-summed mass falls under half a particle's (masslimit coef 0.5, checked every dp / 2).
  P1-P8: `mesh` points computing the Shepard-corrected density (kclimit 0.5, 0 below it), turned into
         Tait's pressure by gauges_to_probes.py. Positions: those of ngrid's probes, 1.5 h off the box's
         face, taken from the box's face as laid here (the rounded one); P1-P4 one vertical line of four
         points, P5-P8 one line along x. A second pair of lines dp / 2 off the face ("_near", the offset of
         DualSPHysics' mDBC example) is written for information.
The sensors' y is 0.4745, 0.176 m from the box's side edge (make_scene.py says where that comes from).
"""

import argparse
import json
import math
import sys

TANK = ((0.0, 0.0, 0.0), (3.22, 1.0, 1.0))
COLUMN = ((1.992, 0.0, 0.0), (3.22, 1.0, 0.55))
BOX = ((0.6635, 0.2985, 0.0), (0.8245, 0.7015, 0.161))
GAUGE_X = {"H1": 0.496, "H2": 0.992, "H3": 1.488, "H4": 2.638}
GAUGE_Y = 0.5
SENSOR_Y = 0.4745
FRONT_Z = [0.021, 0.061, 0.101, 0.141]          # P1-P4 on the front face (the one the flood meets)
TOP_BEHIND = [0.021, 0.061, 0.101, 0.141]       # P5-P8 on the top face, this far behind the front edge
PROBE_OFFSET_H = 1.5
LAYERS = 3
STILL_WATER = 0.55


def lattice(v, dp):
    """GenCase's lattice point nearest v (pointref at the origin)."""
    return round(v / dp) * dp


def geometry(dp):
    """The box as laid on the lattice, and the probe positions off its faces."""
    box_lo = [lattice(v, dp) for v in BOX[0]]
    box_hi = [lattice(v, dp) for v in BOX[1]]
    h = math.sqrt(3.0) * dp
    probes = {}
    for off_name, off in (("", PROBE_OFFSET_H * h), ("_near", 0.5 * dp)):
        front_x = box_hi[0] + off
        top_z = box_hi[2] + off
        for k, z in enumerate(FRONT_Z):
            probes["P%d%s" % (k + 1, off_name)] = (front_x, SENSOR_Y, z)
        for k, b in enumerate(TOP_BEHIND):
            probes["P%d%s" % (k + 5, off_name)] = (box_hi[0] - b, SENSOR_Y, top_z)
    return box_lo, box_hi, h, probes


def f(v):
    return "%.9g" % v


def gauges_xml(probes):
    out = ['        <special>', '            <gauges>', '                <default>',
           '                    <savevtkpart value="false" />',
           '                    <computedt value="0.001" />',
           '                    <output value="true" />',
           '                    <outputdt value="0" />',
           '                </default>']
    for name, x in GAUGE_X.items():
        out += ['                <swl name="%s">' % name,
                '                    <masslimit coef="0.5" />',
                '                    <pointdp coefdp="0.5" />',
                '                    <point0 x="%s" y="%s" z="0" />' % (f(x), f(GAUGE_Y)),
                '                    <point2 x="%s" y="%s" z="%s" />' % (f(x), f(GAUGE_Y), f(TANK[1][2])),
                '                </swl>']
    for suffix in ("", "_near"):
        p1, p5 = probes["P1" + suffix], probes["P5" + suffix]
        lines = (("Front" + suffix, p1, (0, 0, 1), 0.12),   # P1-P4 up the front face
                 ("Top" + suffix, p5, (-1, 0, 0), 0.12))    # P5-P8 back along the top face
        for name, p0, v1, length in lines:
            out += ['                <mesh name="%s">' % name,
                    '                    <point x="%s" y="%s" z="%s" />' % tuple(f(c) for c in p0),
                    '                    <vec1 x="%d" y="%d" z="%d" />' % v1,
                    '                    <vec2 x="0" y="0" z="0" />',
                    '                    <vec3 x="0" y="0" z="0" />',
                    '                    <size1 length="%s" distpt="0.04" />' % f(length),
                    '                    <outputdata value="rhop" />',
                    '                    <outputfmt value="csv" />',
                    '                    <kclimit value="0.5" />',
                    '                    <kcdummy value="0" />',
                    '                </mesh>']
    out += ['            </gauges>', '        </special>']
    return out


def wall_box(mk, faces, lo, hi, outward, layers=LAYERS):
    """GenCase's boundary particles on the faces of [lo, hi], `layers` deep (outward +1 or inward -1)."""
    pad = " " * 20
    return [pad + '<setmkbound mk="%d" />' % mk,
            pad + '<drawbox>',
            pad + '    <boxfill>%s</boxfill>' % faces,
            pad + '    <point x="%s" y="%s" z="%s" />' % tuple(f(c) for c in lo),
            pad + '    <size x="%s" y="%s" z="%s" />' % tuple(f(hi[a] - lo[a]) for a in range(3)),
            pad + '    <layers vdp="%s" />' % ",".join(str(outward * k) for k in range(layers)),
            pad + '</drawbox>']


def case_xml(dp, wall, end, probes, box_lo, box_hi, ddt=2, layers=LAYERS):
    mdbc = wall == "mdbc"
    tank_lo, tank_hi = TANK
    pad = (layers + 1) * dp
    L = []
    L.append('<?xml version="1.0" encoding="UTF-8" ?>')
    # (no double hyphen in an XML comment: the options are spelt without their dashes)
    L.append('<!-- SPHERIC 2 for DualSPHysics 5.4, written by ngrid validation/spheric2/dsph/make_case.py '
             '(dp %s, wall %s, end %s): edit that script, not this file -->' % (f(dp), wall, f(end)))
    L.append('<case>')
    L.append('    <casedef>')
    L.append('        <constantsdef>')
    L.append('            <gravity x="0" y="0" z="-9.81" />')
    L.append('            <rhop0 value="1000" />')
    L.append('            <rhopgradient value="2" />')
    L.append('            <hswl value="%s" auto="false" />' % f(STILL_WATER))
    L.append('            <gamma value="7" />')
    L.append('            <speedsystem value="0" auto="true" />')
    L.append('            <coefsound value="20" />')
    L.append('            <speedsound value="0" auto="true" />')
    L.append('            <coefh value="1.0" />')
    L.append('            <cflnumber value="0.2" />')
    L.append('        </constantsdef>')
    L.append('        <mkconfig boundcount="240" fluidcount="9" />')
    L.append('        <geometry>')
    L.append('            <definition dp="%s">' % f(dp))
    L.append('                <pointref x="0" y="0" z="0" />')
    L.append('                <pointmin x="%s" y="%s" z="%s" />' % tuple(f(c - pad) for c in tank_lo))
    L.append('                <pointmax x="%s" y="%s" z="%s" />' % tuple(f(c + pad) for c in tank_hi))
    L.append('            </definition>')
    L.append('            <commands>')
    L.append('                <mainlist>')
    L.append('                    <setshapemode>dp | bound</setshapemode>')
    L.append('                    <setdrawmode mode="full" />')
    # The tank's five walls, layers outward from its faces; the obstacle's five faces, layers inward.
    L += wall_box(0, "bottom | left | right | front | back", tank_lo, tank_hi, 1, layers)
    L += wall_box(1, "top | left | right | front | back", box_lo, box_hi, -1, layers)
    L.append('                    <setmkfluid mk="0" />')
    seed = tuple(0.5 * (COLUMN[0][a] + COLUMN[1][a]) for a in range(3))
    L.append('                    <fillbox x="%s" y="%s" z="%s">' % tuple(f(c) for c in seed))
    L.append('                        <modefill>void</modefill>')
    L.append('                        <point x="%s" y="%s" z="%s" />' % tuple(f(c) for c in COLUMN[0]))
    L.append('                        <size x="%s" y="%s" z="%s" />' % tuple(f(COLUMN[1][a] - COLUMN[0][a]) for a in range(3)))
    L.append('                    </fillbox>')
    L.append('                    <shapeout file="" />')
    L.append('                </mainlist>')
    L.append('            </commands>')
    L.append('        </geometry>')
    L.append('    </casedef>')
    L.append('    <execution>')
    L += gauges_xml(probes)
    L.append('        <parameters>')
    params = [("SavePosDouble", 0), ("Boundary", 2 if mdbc else 1)]
    if mdbc:
        params += [("SlipMode", 1)]
    params += [("StepAlgorithm", 2 if mdbc else 1), ("VerletSteps", 40), ("Kernel", 2), ("ViscoTreatment", 1),
               ("Visco", 0.01), ("ViscoBoundFactor", 1), ("DensityDT", ddt), ("DensityDTvalue", 0.1),
               ("Shifting", 0), ("CoefDtMin", 0.05), ("DtIni", 0), ("DtMin", 0), ("DtAllParticles", 0),
               ("TimeMax", end), ("TimeOut", 0.05), ("PartsOutMax", 1), ("RhopOutMin", 700),
               ("RhopOutMax", 1300)]
    for k, v in params:
        L.append('            <parameter key="%s" value="%s" />' % (k, f(v) if isinstance(v, float) else v))
    L.append('            <simulationdomain>')
    L.append('                <posmin x="default" y="default" z="default" />')
    L.append('                <posmax x="default" y="default" z="default + 50%" />')
    L.append('            </simulationdomain>')
    L.append('        </parameters>')
    L.append('    </execution>')
    L.append('</case>')
    return "\n".join(L) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dp", type=float, required=True, help="particle spacing (m)")
    ap.add_argument("--wall", choices=["dbc", "mdbc"], default="dbc", help="DualSPHysics' boundary model")
    ap.add_argument("--end", type=float, default=6.0, help="simulated time (s), default the benchmark's 6")
    ap.add_argument("--ddt", type=int, choices=[2, 3], default=2,
                    help="DensityDT: 2 (Fourtakas, off beside a boundary: ngrid's \"fourtakas\") or 3 (Fourtakas "
                         "full, ngrid's \"fourtakas_full\"); default 2")
    ap.add_argument("--layers", type=int, default=LAYERS,
                    help="boundary layers of the tank and the box (ngrid's boundary.layers); default %d. DensityDT 3 "
                         "wants walls 2h deep: 4 at coefh 1" % LAYERS)
    ap.add_argument("--out", required=True, help="the case definition to write (NAME_Def.xml)")
    ap.add_argument("--probes-json", help="where to write the probes' positions and the case's dp and h")
    a = ap.parse_args()
    if not (0.001 <= a.dp <= 0.1):
        print("make_case.py: --dp %g is outside [0.001, 0.1] m" % a.dp, file=sys.stderr)
        return 2
    if not a.out.endswith("_Def.xml"):
        print("make_case.py: --out must end in _Def.xml (GenCase's naming), got %s" % a.out, file=sys.stderr)
        return 2
    if not (1 <= a.layers <= 8):
        print("make_case.py: --layers %d is outside [1, 8]" % a.layers, file=sys.stderr)
        return 2
    box_lo, box_hi, h, probes = geometry(a.dp)
    with open(a.out, "w") as fh:
        fh.write(case_xml(a.dp, a.wall, a.end, probes, box_lo, box_hi, a.ddt, a.layers))
    if a.probes_json:
        with open(a.probes_json, "w") as fh:
            json.dump({"dp": a.dp, "h": h, "wall": a.wall, "box": [box_lo, box_hi], "probes": probes,
                       "gauges": {k: [x, GAUGE_Y] for k, x in GAUGE_X.items()}}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
