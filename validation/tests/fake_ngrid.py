#!/usr/bin/python3
"""A stand-in for `ngrid run`, for testing the validation scripts before (or without) the engine.

    NGRID=validation/tests/fake_ngrid.py validation/run.sh spheric2 ...

It accepts the interface of the engine's design (run SCENE --out DIR [--set k=v ...] [--backend B]
[--quiet] [--threads N]) and writes probes.csv and summary.json of the promised shape, filled with
SYNTHETIC data: for the SPHERIC 2 scene the experiment itself, resampled and perturbed; for still
water a Tait hydrostatic column. Its summary says device "FAKE ...", and every result JSON made from
it carries "synthetic": true. Nothing it writes is a measurement.

FAKE_NGRID_MODE picks the perturbation (comma-separated, applied in order):
  good            small noise only (default)
  shift=S         delay every series by S seconds
  hscale=F        multiply the heights by F
  pscale=F        multiply the pressures by F
  pshift=S        delay the pressures only by S seconds
  dry             every probe reads 0 (the water never moves)
  prel=F          still water: pressures off by the fraction F
  drift=M         still water: the surface drifts by M metres over the run
  energy_rise=J   the total energy rises by J joules at mid-run
  escapes=N       SPHERIC 2: N fluid particles past the x+ wall plane from mid-run
  crash           exit 2 after writing nothing
  nostatus        status "interrupted"
FAKE_NGRID_SEED (default 1) seeds the noise.
"""

import json
import math
import os
import sys
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(REPO, "validation", "spheric2"))


def set_key(scene, key, value):
    parts = key.split(".")
    d = scene
    for p in parts[:-1]:
        d = d.setdefault(p, {})
    try:
        v = json.loads(value)
    except json.JSONDecodeError:
        v = value.strip('"')
    d[parts[-1]] = v


def parse(argv):
    if not argv or argv[0] != "run":
        print("fake ngrid: only 'run' is faked", file=sys.stderr)
        sys.exit(2)
    scene_path = None
    out = "out"
    sets = []
    i = 1
    while i < len(argv):
        a = argv[i]
        if a == "--out":
            out = argv[i + 1]
            i += 2
        elif a == "--set":
            sets.append(argv[i + 1])
            i += 2
        elif a in ("--backend", "--threads", "--steps"):
            i += 2
        elif a == "--quiet":
            i += 1
        elif a.startswith("-"):
            print(f"fake ngrid: unknown option {a}", file=sys.stderr)
            sys.exit(2)
        else:
            scene_path = a
            i += 1
    with open(scene_path, "rb") as f:
        scene = tomllib.load(f)
    for s in sets:
        k, _, v = s.partition("=")
        set_key(scene, k, v)
    return scene, out


def modes():
    out = []
    for m in os.environ.get("FAKE_NGRID_MODE", "good").split(","):
        k, _, v = m.strip().partition("=")
        out.append((k, float(v) if v else None))
    return out


def write_outputs(out, names, t, cols, summary):
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "probes.csv"), "w") as f:
        f.write("# FAKE ngrid (validation/tests/fake_ngrid.py): synthetic probes, not a simulation\n")
        f.write("# units: s, m (height), Pa (pressure)\n")
        f.write(",".join(["time"] + names) + "\n")
        for i in range(len(t)):
            f.write(",".join([f"{t[i]:.6f}"] + [f"{cols[n][i]:.6g}" for n in names]) + "\n")
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)


def base_summary(scene, n_fluid, n_bound, t_end, steps, series):
    ph = scene.get("physics", {})
    status = "interrupted" if any(k == "nostatus" for k, _ in modes()) else "completed"
    return {"particles": n_fluid + n_bound, "fluid_particles": n_fluid, "boundary_particles": n_bound,
            "steps": steps, "simulated_time_s": t_end, "wall_time_s": 0.01,
            "device": "FAKE engine (validation/tests/fake_ngrid.py), synthetic data",
            "physics": {"model": "wcsph", "spacing": ph.get("spacing"), "coefh": ph.get("coefh", 1.0),
                        "rest_density": 1000.0, "gravity": [0.0, 0.0, -9.81]},
            "status": status, "series": series}


def fake_spheric2(scene, out, rng):
    import compare as sp2
    exp = sp2.load_experiment(sp2.DEFAULT_EXP)
    run = scene.get("run", {})
    t_end = float(run.get("end_time", 6.0))
    dt = float(run.get("probe_interval", 0.001))
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    names = [p["name"] for p in scene["probe"]]
    cols = {}
    shift = pshift = 0.0
    hscale = pscale = 1.0
    dry = False
    escapes = 0
    for k, v in modes():
        if k == "escapes":
            escapes = int(v)
        elif k == "shift":
            shift = v
        elif k == "pshift":
            pshift = v
        elif k == "hscale":
            hscale = v
        elif k == "pscale":
            pscale = v
        elif k == "dry":
            dry = True
    for n in names:
        is_h = n.startswith("H")
        s = shift + (0.0 if is_h else pshift)
        y = np.interp(t - s, exp["time"], exp[n], left=exp[n][0])
        if is_h:
            y = hscale * y + rng.normal(0.0, 0.002, t.size)
        else:
            y = pscale * y + rng.normal(0.0, 50.0, t.size)
        cols[n] = np.zeros_like(t) if dry else y
    dp = float(scene["physics"]["spacing"])
    n_fluid = math.prod(math.floor(L / dp + 0.5) for L in (1.228, 1.0, 0.55))   # the engine's lattice rule
    n_bound = int(4 * 11.66 / dp ** 2)
    ts = np.arange(0.0, t_end + 1e-9, float(run.get("output_interval", 0.05)))
    pe0 = n_fluid * 1000 * dp ** 3 * 9.81 * 0.275
    series = []
    for x in ts:
        n_out = escapes if x >= t_end / 2 else 0
        series.append({"time": float(x), "kinetic_energy": 0.0, "potential_energy": pe0, "total_energy": pe0,
                       "escaped_fluid_particles": n_out,
                       "escaped_by_wall": {w: (n_out if w == "x+" else 0) for w in ("x-", "x+", "y-", "y+", "z-", "z+", "solids")},
                       "escape_depth_m": 0.001 if n_out else 0.0})
    write_outputs(out, names, t, cols, base_summary(scene, n_fluid, n_bound, t_end, int(t_end / 1.5e-4), series))


def fake_still_water(scene, out, rng):
    run = scene.get("run", {})
    t_end = float(run.get("end_time", 1.0))
    dt = float(run.get("probe_interval", 0.002))
    t = np.arange(0.0, t_end + 0.5 * dt, dt)
    dp = float(scene["physics"]["spacing"])
    fl = scene["fluid"][0]
    nx, ny, nz = (math.floor((fl["max"][a] - fl["min"][a]) / dp + 1e-6) for a in range(3))
    h0 = nz * dp
    g, rho0 = 9.81, 1000.0
    c0 = float(scene["physics"].get("coefsound", 20.0)) * math.sqrt(g * h0)
    prel, drift, erise = 0.0, 0.0, 0.0
    dry = False
    for k, v in modes():
        if k == "prel":
            prel = v
        elif k == "drift":
            drift = v
        elif k == "energy_rise":
            erise = v
        elif k == "dry":
            dry = True
    names = [p["name"] for p in scene["probe"]]
    cols = {}
    ring = np.exp(-t / 0.05) * np.cos(2 * math.pi * t * c0 / (4 * h0))   # a decaying acoustic start-up
    for p in scene["probe"]:
        n = p["name"]
        if p["kind"] == "height":
            y = h0 + drift * t / t_end + 0.0003 * ring + rng.normal(0.0, 0.0002, t.size)
        else:
            d = h0 - p["position"][2]
            ptait = rho0 * g * d * (1 + g * d / (2 * c0 * c0)) if d > 0 else 0.0
            y = ptait * (1 + prel) + 0.05 * rho0 * g * h0 * ring + rng.normal(0.0, 5.0, t.size)
        cols[n] = np.zeros_like(t) if dry else y
    n_fluid = nx * ny * nz
    n_bound = int(4 * ((nx + 8) * (ny + 8) - nx * ny) * (nz + 6) + 4 * (nx + 8) * (ny + 8))
    m = rho0 * dp ** 3
    pe0 = n_fluid * m * g * h0 / 2
    ts = np.arange(0.0, t_end + 1e-9, float(run.get("output_interval", 0.01)))
    series = []
    for x in ts:
        ke = 1e-4 * math.exp(-x / 0.05) * math.sin(math.pi * min(x / 0.02, 1.0)) ** 2
        pe = pe0 - 2 * ke - 1e-4 * (1 - math.exp(-x / 0.05))
        tot = pe + ke + (erise if x >= t_end / 2 else 0.0)
        series.append({"time": float(x), "kinetic_energy": ke, "potential_energy": pe, "total_energy": tot})
    write_outputs(out, names, t, cols, base_summary(scene, n_fluid, n_bound, t_end, int(t_end / 1e-4), series))


def main():
    if any(k == "crash" for k, _ in modes()):
        print("fake ngrid: crashing as asked (FAKE_NGRID_MODE=crash)", file=sys.stderr)
        return 2
    scene, out = parse(sys.argv[1:])
    rng = np.random.default_rng(int(os.environ.get("FAKE_NGRID_SEED", "1")))
    name = scene.get("name")
    if name == "spheric2":
        fake_spheric2(scene, out, rng)
    elif name == "still_water":
        fake_still_water(scene, out, rng)
    else:
        print(f"fake ngrid: no synthetic data for scene '{name}'", file=sys.stderr)
        return 2
    print(f"fake ngrid: wrote SYNTHETIC {out}/probes.csv and summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
