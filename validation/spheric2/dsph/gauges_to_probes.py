#!/usr/bin/python3
"""Turns a DualSPHysics run of make_case.py's SPHERIC 2 case into ngrid's run files, so that
validation/spheric2/compare.py (and trend.py) read the peer's run as they read ngrid's.

    /usr/bin/python3 validation/spheric2/dsph/gauges_to_probes.py --dsph-out DSPH_OUT_DIR
        --probes-json PROBES.json --out RUN_DIR [--device "NVIDIA H100 ..."] [--command "..."]

Reads DSPH_OUT_DIR/GaugesSWL_H1..H4.csv (the free surface z on each gauge's vertical line),
GaugesMesh_Front_Rhop.csv and GaugesMesh_Top_Rhop.csv (the Shepard-corrected density at P1-P4 and
P5-P8, 0 where the fluid's kernel sum is under 0.5) and Run.out (Tait's B, the particle counts, the
steps, the runtime, the excluded particles, whether it finished). Writes RUN_DIR/probes.csv
(time,H1..H4,P1..P8: heights in m, pressures in Pa by Tait's equation p = B ((rho / rho0)^7 - 1),
0 where the gauge read no fluid), RUN_DIR/probes_near.csv (the same pressures dp / 2 off the face)
and RUN_DIR/summary.json (the fields compare.py reads; no energy series: DualSPHysics writes none).
Exit 4 on a missing or malformed input.
"""

import argparse
import json
import math
import os
import re
import sys

RHO0 = 1000.0
GAMMA = 7.0
HEIGHTS = ["H1", "H2", "H3", "H4"]


class InputError(Exception):
    pass


def read_semicolon(path):
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file (did the gauge run?)")
    with open(path) as f:
        return [[c.strip() for c in line.rstrip("\n").split(";")] for line in f if line.strip()]


def read_swl(path):
    rows = read_semicolon(path)
    if not rows or not rows[0][0].startswith("time"):
        raise InputError(f"{path}: not a GaugesSWL file (header {rows[:1]})")
    col = rows[0].index("swlz [m]")
    return [(float(r[0]), float(r[col])) for r in rows[1:]]


def read_mesh(path, npoints):
    """JMeshTDatas CSV: a format line, a mesh line, then 'time [s];v(0:0:0);...' and the samples."""
    rows = read_semicolon(path)
    start = next((i for i, r in enumerate(rows) if r[0].startswith("time")), None)
    if start is None or len(rows[start]) != npoints + 1:
        raise InputError(f"{path}: no 'time' header of {npoints} points")
    return [(float(r[0]), [float(v) for v in r[1:]]) for r in rows[start + 1:]]


def run_out_facts(path):
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")
    text = open(path, errors="replace").read()

    def num(pattern, cast=float):
        m = re.search(pattern, text, re.M)
        return cast(m.group(1).replace(",", "")) if m else None
    return {
        "cte_b": num(r"^CteB=([0-9.eE+-]+)"),
        "cs0": num(r"^Cs0=([0-9.eE+-]+)"),
        "particles": num(r"^CaseNp=([0-9,]+)", int),
        "boundary_particles": num(r"^CaseNbound=([0-9,]+)", int),
        "fluid_particles": num(r"^CaseNfluid=([0-9,]+)", int),
        "time_max": num(r"^TimeMax=([0-9.eE+-]+)"),
        "steps": num(r"^Steps of simulation\.*: ([0-9,]+)", int),
        "runtime_s": num(r"^Simulation Runtime\.*: ([0-9.eE+-]+)"),
        "total_runtime_s": num(r"^Total Runtime\.*: ([0-9.eE+-]+)"),
        "excluded": num(r"^Excluded particles\.*: ([0-9,]+)", int),
        "finished_ok": "Finished execution (code=0)" in text,
        "version": (re.search(r"DualSPHysics\S* (v[0-9.]+)", text) or [None, None])[1],
    }


def pressure(rho, b):
    return 0.0 if rho <= 0.0 else b * ((rho / RHO0) ** GAMMA - 1.0)


def same_steps(name, series, times):
    """The gauges are computed at the same steps (JGaugeSystem, every computedt): the samples pair by
    index. Their printed times differ in the last digits only (SWL's %f, the mesh's 12 digits)."""
    if len(series) != len(times) or any(abs(t - u) > 2e-6 for (t, _), u in zip(series, times)):
        raise InputError(f"{name}: its samples are not at the SWL gauges' steps")
    return [v for _, v in series]


def write_probes(path, times, heights, front, top, b, probes, suffix, note):
    names = HEIGHTS + ["P%d" % k for k in range(1, 9)]
    with open(path, "w") as f:
        f.write("# DualSPHysics probes of SPHERIC 2 (validation/spheric2/dsph/): time in s; heights in m "
                "(GaugeSWL: the free surface on the vertical line); pressures in Pa (Tait's equation of "
                "the Shepard-corrected density, 0 where the fluid kernel sum is under 0.5)%s\n" % note)
        f.write("# " + "; ".join(["%s (%g, %g, %g)" % ((n,) + tuple(probes[n + suffix])) for n in names[4:]]) + "\n")
        f.write("time," + ",".join(names) + "\n")
        for i, t in enumerate(times):
            hs = [heights[n][i][1] for n in HEIGHTS]
            ps = [pressure(r, b) for r in front[i] + top[i]]
            f.write("%.6f," % t + ",".join("%.6g" % v for v in hs + ps) + "\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dsph-out", required=True, help="DualSPHysics' output folder (Run.out, Gauges*.csv)")
    ap.add_argument("--probes-json", required=True, help="make_case.py's --probes-json")
    ap.add_argument("--out", required=True, help="where probes.csv and summary.json go")
    ap.add_argument("--device", default=None, help="the card, for summary.json")
    ap.add_argument("--command", default=None, help="how the run was made, for summary.json")
    a = ap.parse_args()
    try:
        with open(a.probes_json) as f:
            cfg = json.load(f)
        facts = run_out_facts(os.path.join(a.dsph_out, "Run.out"))
        if facts["cte_b"] is None:
            raise InputError(f"{a.dsph_out}/Run.out: no CteB= line")
        heights = {n: read_swl(os.path.join(a.dsph_out, "GaugesSWL_%s.csv" % n)) for n in HEIGHTS}
        times = [t for t, _ in heights["H1"]]
        for n in HEIGHTS[1:]:
            if [t for t, _ in heights[n]] != times:
                raise InputError(f"GaugesSWL_{n}.csv: sample times differ from H1's")
        if not times:
            raise InputError("GaugesSWL_H1.csv: no samples")
        os.makedirs(a.out, exist_ok=True)
        for suffix, name in (("", "probes.csv"), ("_near", "probes_near.csv")):
            front, top = (same_steps(f"GaugesMesh_{g}{suffix}_Rhop.csv",
                                     read_mesh(os.path.join(a.dsph_out, f"GaugesMesh_{g}{suffix}_Rhop.csv"), 4), times)
                          for g in ("Front", "Top"))
            note = "" if not suffix else "; the pressure points dp / 2 off the box's face"
            write_probes(os.path.join(a.out, name), times, heights, front, top, facts["cte_b"],
                         cfg["probes"], suffix, note)
    except (InputError, OSError, ValueError, KeyError) as e:
        print(f"gauges_to_probes.py: {e}", file=sys.stderr)
        return 4
    t_end = times[-1]
    completed = facts["finished_ok"] and facts["time_max"] is not None and t_end >= facts["time_max"] - 0.01
    summary = {
        "engine": "DualSPHysics %s" % (facts["version"] or "5.4"),
        "device": a.device,
        "command": a.command,
        "status": "completed" if completed else "stopped",
        "particles": facts["particles"],
        "fluid_particles": facts["fluid_particles"],
        "boundary_particles": facts["boundary_particles"],
        "steps": facts["steps"],
        "simulated_time_s": t_end,
        "wall_time_s": facts["runtime_s"],
        "total_runtime_s": facts["total_runtime_s"],
        "excluded_particles": facts["excluded"],
        "physics": {"model": "wcsph", "spacing": cfg["dp"], "h": cfg["h"], "wall": cfg["wall"],
                    "speed_of_sound": facts["cs0"], "tait_b": facts["cte_b"]},
        "series": [],
    }
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print("gauges_to_probes.py: %d samples to t = %.4f s, %s, %s excluded" % (
        len(times), t_end, summary["status"], facts["excluded"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
