#!/usr/bin/python3
"""Writes the SPHERIC benchmark 2 scene (Kleefsman et al. 2005) for one particle spacing.

    /usr/bin/python3 validation/spheric2/make_scene.py --dp 0.01 > scene.toml

The committed validation/spheric2/spheric2.toml is this script's output at the default dp
(ci_smoke.sh checks that they agree). run.sh writes one scene per dp, because the pressure
probes sit 1.5 h off the box's faces and h follows dp (see PROBE_OFFSET_H below).
"""

import argparse
import math
import sys

# ---- Geometry, in the shared README's frame: x from the wall opposite the water, y across the
# ---- tank (0 to 1 m), z up from the floor. Source: ../shared/validation/README.md.
TANK = ((0.0, 0.0, 0.0), (3.22, 1.0, 1.0))
WATER = ((1.992, 0.0, 0.0), (3.22, 1.0, 0.55))        # 1.228 x 1.0 x 0.55 m at the far end
BOX_CENTRE_X, BOX_CENTRE_Y = 0.744, 0.5               # centred 0.744 m from the wall, on the centre line
BOX_LX, BOX_LY, BOX_LZ = 0.161, 0.403, 0.161          # 0.161 (x) x 0.403 (y) x 0.161 (z) m
BOX = ((BOX_CENTRE_X - BOX_LX / 2, BOX_CENTRE_Y - BOX_LY / 2, 0.0),
       (BOX_CENTRE_X + BOX_LX / 2, BOX_CENTRE_Y + BOX_LY / 2, BOX_LZ))   # x 0.6635-0.8245, y 0.2985-0.7015
BOX_FRONT_X = BOX[1][0]    # 0.8245: the face that meets the flood (the water comes from +x)
BOX_TOP_Z = BOX[1][2]      # 0.161

# ---- Height gauges: x from the shared README (Kleefsman et al. 2005: H1 0.496, H2 0.992, H3 1.488 m
# ---- downstream, H4 2.638 m in the reservoir). y is not in the README: the gauges stood on the tank's
# ---- centre line, y = 0.5 m, as the public set-ups of this case place them -- Lethe
# ---- (chaos-polymtl/lethe, examples/multiphysics/3d-dam-break/3d-dam-break_postprocess.py samples
# ---- x = 0.496/0.992/1.488/2.638 at y = 0 in a tank spanning y = -0.5..0.5) and AQUAgpusph
# ---- (sanguinariojoe/aquagpusph, examples/3D/spheric_testcase2_dambreak, h_sensor.cl: |y| < 2 dr
# ---- around y = 0, the tank centred on y = 0). H1 then stands right behind the box, as the README says.
GAUGE_Y = 0.5
GAUGES = [("H1", 0.496), ("H2", 0.992), ("H3", 1.488), ("H4", 2.638)]

# ---- Pressure sensors. README: P1-P4 on the box's front face at heights of about 0.021 + 0.04 k m,
# ---- P5-P8 on its top face. The exact heights 0.021, 0.061, 0.101, 0.141 m and the top sensors at
# ---- 0.021, 0.061, 0.101, 0.141 m behind the front edge follow the SPHERIC test 2 description
# ---- (Issa and Violeau, ERCOFTAC SPHERIC test-case 2, release 1.1, 2006, test_case_2_v1p1.pdf,
# ---- shipped with AQUAgpusph's set-up in examples/3D/spheric_testcase2_dambreak/src/doc/; its
# ---- figure 7), as AQUAgpusph's Create.py and PySPH's dam_break_3d.py place them. Across the tank,
# ---- the same figure 7 puts the column of sensors 0.176 m from the box's side edge, not on the
# ---- centre line: y = 0.2985 + 0.176 = 0.4745 m here (copies of DualSPHysics 5.4's mDBC example of
# ---- this case in public repositories, examples/mdbc/04_Dambreak, measure at y = 0.471: the
# ---- description's box edge at 0.295 plus 0.176; its own git repository does not hold that example).
# ---- Until 2026-12-24 the sensors stood at y = 0.5 (the dp 0.02 runs of validation/README.md).
SENSOR_FROM_BOX_EDGE = 0.176
SENSOR_Y = BOX[0][1] + SENSOR_FROM_BOX_EDGE            # 0.4745
FRONT_SENSOR_Z = [0.021, 0.061, 0.101, 0.141]          # P1..P4
TOP_SENSOR_BEHIND_EDGE = [0.021, 0.061, 0.101, 0.141]  # P5..P8, distance behind the front edge

# ---- Probe offset off the face. With dynamic boundary particles (DBC) a gap of about a kernel
# ---- radius opens between the fluid and the wall particles, and a point on the face interpolates
# ---- from a half-empty kernel. DualSPHysics' own examples measure "at point close to the boundary
# ---- and 1.5h away" (examples/main/01_DamBreak and 05_SloshingTank run scripts;
# ---- CaseDambreak_PointsPressure_Correct.txt puts the points at x = 0.8779 for a wall at x = 0.9:
# ---- 0.0221 m = 1.5 h at dp = 0.0085, h = coefh sqrt(3) dp with coefh = 1). So the offset is in
# ---- units of h, not metres: the gap scales with h, and a fixed distance would sit inside the gap
# ---- at coarse dp and needlessly far out at fine dp. At dp 0.01, coefh 1: 1.5 h = 0.0260 m.
# ---- Measured from the solid's nominal face (its min/max in the scene), along the face's normal.
PROBE_OFFSET_H = 1.5

DEFAULT_DP = 0.01
DEFAULT_COEFH = 1.0


def smoothing_length(dp, coefh):
    return coefh * math.sqrt(3.0) * dp


def snapped(corners, dp):
    """boundary.lattice = "box" (src/scene.cpp snapToBoxLattice): each coordinate moved to the nearest
    face of the cells of dp laid from the tank's lower corner, as ngrid does it."""
    return tuple(tuple(TANK[0][a] + math.floor((c[a] - TANK[0][a]) / dp + 0.5) * dp for a in range(3))
                 for c in corners)


def geometry(dp, lattice):
    """The tank, water and box as the scene writes them: nominal, or on the tank's lattice."""
    if lattice == "blocks":
        return TANK, WATER, BOX
    return snapped(TANK, dp), snapped(WATER, dp), snapped(BOX, dp)


def probe_list(dp, coefh, lattice="box"):
    off = PROBE_OFFSET_H * smoothing_length(dp, coefh)
    # The sensors sit off the box's faces as the scene has them (moved onto the lattice with "box");
    # across the tank they stay where the experiment had them.
    box = geometry(dp, lattice)[2]
    front_x, top_z = r(box[1][0]), r(box[1][2])
    probes = []
    for name, x in GAUGES:
        probes.append((name, "height", (x, GAUGE_Y, 0.0),
                       f"height gauge, x = {x} m on the centre line"))
    for k, z in enumerate(FRONT_SENSOR_Z):
        probes.append((f"P{k + 1}", "pressure", (front_x + off, SENSOR_Y, z),
                       f"front face x = {front_x} + 1.5 h, z = {z} m, {SENSOR_FROM_BOX_EDGE} m from the box's side"))
    for k, d in enumerate(TOP_SENSOR_BEHIND_EDGE):
        probes.append((f"P{k + 5}", "pressure", (front_x - d, SENSOR_Y, top_z + off),
                       f"top face z = {top_z} + 1.5 h, {d} m behind the front edge, {SENSOR_FROM_BOX_EDGE} m from the box's side"))
    return probes


def r(v):
    """Coordinates to 1 micrometre (readable, and far below any dp)."""
    return float(f"{v:.6f}")


def vec(v):
    return "[" + ", ".join(repr(r(c)) for c in v) + "]"


# ---- Density diffusion (Fourtakas et al. 2019, Comput. Fluids 190). DualSPHysics has two forms
# ---- (JSphCpu.cpp, DDT_DDT2 and DDT_DDT2Full): DensityDT=2 drops the term for every fluid particle
# ---- with a boundary neighbour, DensityDT=3 keeps it there over the fluid pairs; its mDBC example of
# ---- this case (examples/mdbc/04_Dambreak) uses 3. A front running along the floor lies within 2h
# ---- of the floor all through, so under 2 it has no diffusion at all.
DEFAULT_DIFFUSION = "fourtakas"
DIFFUSION_LINES = {
    "fourtakas": 'density_diffusion_term = "fourtakas"  # off beside a boundary (DualSPHysics\' DensityDT=2)\n',
    "fourtakas_full": 'density_diffusion_term = "fourtakas_full"  # on over fluid pairs everywhere (DensityDT=3)\n',
}


# ---- Walls. "dbc": dynamic boundary particles (Crespo et al. 2007), the scene's. "mdbc": modified DBC
# ---- (English et al. 2022, Comp. Part. Mech. 9) as DualSPHysics 5.4 runs its mDBC example of this case
# ---- (examples/mdbc/04_Dambreak: the gradient extrapolation of its slip mode 1, the symplectic
# ---- integrator), with its penetration control (NoPenetration) on: without it ngrid's mDBC lets fluid
# ---- past the walls (spheric2/results/2026-12-25i_cpu_mdbc_dp0.03/). With "mdbc" the default diffusion
# ---- is DensityDT 3's, which that example uses, over DensityDT 2's (2026-12-25j_cpu_mdbc_dp0.03/).
DEFAULT_WALLS = "dbc"
WALL_LINES = {
    "dbc": "",
    "mdbc": ('model = "mdbc"                # modified DBC (English et al. 2022)\n'
             'mdbc_extrapolation = "gradient"  # DualSPHysics 5.4\'s slip mode 1, its SPHERIC 2 example\'s\n'
             'mdbc_no_penetration = true    # DualSPHysics 5.4\'s NoPenetration (needs the symplectic integrator)\n'),
}
INTEGRATOR_LINES = {
    "dbc": "",
    "mdbc": 'integrator = "symplectic"     # DualSPHysics\' mDBC examples; the penetration control needs it\n',
}
DEFAULT_DIFFUSION_FOR = {"dbc": DEFAULT_DIFFUSION, "mdbc": "fourtakas_full"}


def scene_text(dp=DEFAULT_DP, coefh=DEFAULT_COEFH, end_time=6.0, lattice="box", diffusion=None,
               walls=DEFAULT_WALLS):
    h = smoothing_length(dp, coefh)
    diffusion = diffusion or DEFAULT_DIFFUSION_FOR[walls]
    tank, water, box = geometry(dp, lattice)
    diffusion_lines = DIFFUSION_LINES[diffusion]
    lattice_line = ('lattice = "box"               # one lattice for fluid, walls and box: the faces below are on it\n'
                    if lattice == "box" else
                    'lattice = "blocks"            # each block on its own lattice (the layout before 2026-12-25)\n')
    lines = f"""# SPHERIC benchmark 2: dam break against a box (Kleefsman et al. 2005, J. Comput. Phys. 206;
# the MARIN experiment). Generated by validation/spheric2/make_scene.py --dp {dp} -- edit that script,
# not this file. Frame of ../shared/validation/README.md: x from the wall opposite the water, y across
# the tank, z up. Sources of every position: comments in make_scene.py.
# dp = {dp} m, h = coefh sqrt(3) dp = {h:.6f} m, pressure probes 1.5 h = {PROBE_OFFSET_H * h:.6f} m off the face.
name = "spheric2"

[box]                         # the tank, 3.22 x 1.0 x 1.0 m
min = {vec(tank[0])}
max = {vec(tank[1])}

[boundary]                    # every wall but the top (z+), the engine's default, written out
faces = ["x-", "x+", "y-", "y+", "z-"]
{lattice_line}{WALL_LINES[walls]}
[[fluid]]                     # the water column, 1.228 x 1.0 x 0.55 m, at the far end (x = 1.992 to 3.22)
min = {vec(water[0])}
max = {vec(water[1])}

[[solid]]                     # the box, 0.161 x 0.403 x 0.161 m, centred 0.744 m from the x- wall on y = 0.5
min = {vec(box[0])}
max = {vec(box[1])}

[physics]
model = "wcsph"
spacing = {dp}
kernel = "wendland"
coefh = {coefh}
coefsound = 20.0              # c0 = 20 sqrt(g 0.55) = 46.5 m/s
viscosity_model = "artificial"
alpha = 0.01                  # DualSPHysics' advice for near-irrotational flow; the benchmark's water
                              # (nu = 1e-6 m^2/s) is physics.viscosity_model = "laminar", a variant to try
{diffusion_lines}density_diffusion = 0.1       # Fourtakas et al. 2019, delta = 0.1
cfl = 0.2
{INTEGRATOR_LINES[walls]}density_out_min = 700.0       # DualSPHysics' RhopOut, on by default there: a fluid particle whose density
density_out_max = 1300.0      # leaves [700, 1300] is excluded (dp 0.01 blew up at 4.35 s without it)

[run]
{"end_time = " + repr(float(end_time)):<30}# the benchmark's 6 s
output_interval = 0.05        # summary series (energies) every 0.05 s
probe_interval = 0.001        # 1 ms, the experiment's sampling; the P1 peak needs it
checkpoint_interval = 0.0     # only at the end: a 6 s run at 7 mm would otherwise rewrite ~GBs

[output]
format = "none"               # probes.csv and summary.json are all the comparison reads
"""
    out = [lines]
    for name, kind, pos, why in probe_list(dp, coefh, lattice):
        out.append(f"""
[[probe]]                     # {why}
name = "{name}"
kind = "{kind}"
position = {vec(pos)}
""")
    return "".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dp", type=float, default=DEFAULT_DP, help="particle spacing (m), default 0.01")
    ap.add_argument("--coefh", type=float, default=DEFAULT_COEFH, help="h = coefh sqrt(3) dp, default 1.0")
    ap.add_argument("--end-time", type=float, default=6.0, help="simulated time (s), default 6")
    ap.add_argument("--lattice", choices=("box", "blocks"), default="box",
                    help="boundary.lattice: box (the default: one lattice from the tank's corner, every face "
                         "moved onto it, as GenCase lays a case) or blocks (each block on its own lattice, the "
                         "layout before 2026-12-25)")
    ap.add_argument("--diffusion", choices=tuple(DIFFUSION_LINES), default=None,
                    help="physics.density_diffusion_term: fourtakas (off beside a boundary, DualSPHysics' "
                         "DensityDT=2) or fourtakas_full (on over fluid pairs everywhere, DensityDT=3); "
                         f"default {DEFAULT_DIFFUSION} with --walls dbc, fourtakas_full with --walls mdbc")
    ap.add_argument("--walls", choices=tuple(WALL_LINES), default=DEFAULT_WALLS,
                    help="the wall model: dbc (the default, validated) or mdbc (experimental: modified DBC as "
                         "DualSPHysics 5.4's SPHERIC 2 example, gradient extrapolation, its penetration control, "
                         "symplectic)")
    a = ap.parse_args(argv)
    if not (a.dp > 0 and a.dp < 0.161 / 2):
        ap.error(f"--dp {a.dp}: must be > 0 and resolve the 0.161 m box (dp < 0.08)")
    if not (a.coefh > 0) or not (a.end_time > 0):
        ap.error("--coefh and --end-time must be > 0")
    sys.stdout.write(scene_text(a.dp, a.coefh, a.end_time, a.lattice, a.diffusion, a.walls))


if __name__ == "__main__":
    main()
