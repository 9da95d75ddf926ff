#!/usr/bin/python3
"""Self-tests of the validation scripts on SYNTHETIC data (no engine needed):

    /usr/bin/python3 validation/tests/test_validation.py [-k NAME] [-v]

The stand-in engine validation/tests/fake_ngrid.py writes probes.csv and summary.json of the
promised shape: the SPHERIC 2 experiment itself (shifted, scaled, noised) and a Tait hydrostatic
column. A faithful copy must pass the targets, a clearly wrong one must fail them, and every
reader must fail loudly on a broken input. Runs in a temporary folder; takes about a minute.
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
VAL = os.path.dirname(HERE)
REPO = os.path.dirname(VAL)
sys.path.insert(0, VAL)
sys.path.insert(0, os.path.join(VAL, "spheric2"))
import numpy as np  # noqa: E402

import vlib  # noqa: E402
import compare as sp2  # noqa: E402  (validation/spheric2/compare.py)

PY = sys.executable
FAKE = os.path.join(HERE, "fake_ngrid.py")
RUN_SH = os.path.join(VAL, "run.sh")
TMP = None
TESTS = []


def test(fn):
    TESTS.append(fn)
    return fn


def load_still_water_compare():
    import importlib.util
    spec = importlib.util.spec_from_file_location("sw_compare", os.path.join(VAL, "still_water", "compare.py"))
    m = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(m)
    return m


sw = load_still_water_compare()


def fake_run(case, mode="good", sets=(), dp=None):
    """Runs the fake engine on the case's scene; returns (run_dir, scene_path)."""
    d = tempfile.mkdtemp(dir=TMP)
    scene = os.path.join(d, "scene.toml")
    if case == "spheric2":
        with open(scene, "w") as f:
            subprocess.run([PY, os.path.join(VAL, "spheric2", "make_scene.py"), "--dp", str(dp or 0.01)],
                           stdout=f, check=True)
    else:
        shutil.copy(os.path.join(VAL, "still_water", "still_water.toml"), scene)
    args = [PY, FAKE, "run", scene, "--out", os.path.join(d, "run")]
    if case == "still_water" and dp:
        args += ["--set", f"physics.spacing={dp}"]
    for s in sets:
        args += ["--set", s]
    env = dict(os.environ, FAKE_NGRID_MODE=mode)
    subprocess.run(args, env=env, check=True, capture_output=True)
    return os.path.join(d, "run"), scene


def run_sh(*args, env_extra=None):
    env = dict(os.environ, NGRID=FAKE)
    env.update(env_extra or {})
    return subprocess.run(["bash", RUN_SH, *args], env=env, capture_output=True, text=True)


# ------------------------------------------------------------------------------------------------
# SPHERIC 2


@test
def spheric2_faithful_copy_passes():
    run, scene = fake_run("spheric2")
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is True, r["failed"]
    for n in sp2.HEIGHTS:
        assert r["figures"]["height_rms_m"][n] < 0.004, r["figures"]["height_rms_m"]
    pk = r["figures"]["p1_first_peak"]
    assert abs(pk["rel_error"]) < 0.03 and abs(pk["time_error_s"]) < 0.002, pk
    for n in sp2.DOWNSTREAM:
        assert abs(r["figures"]["arrival_s"][n]["sim_minus_exp"]) < 0.005, r["figures"]["arrival_s"]
    assert r["synthetic"] is True


@test
def spheric2_fluid_past_a_wall_fails_naming_the_wall():
    run, scene = fake_run("spheric2", "escapes=3")
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is False and r["failed"] == ["no_fluid_past_walls"], r["failed"]
    assert r["figures"]["escaped_by_wall_max"]["x+"] == 3 and r["figures"]["escaped_by_wall_max"]["y-"] == 0
    assert r["figures"]["escape_depth_max_m"] == 0.001


@test
def spheric2_escapes_of_an_earlier_segment_count():
    # A run chained over calls (validation/run_on_card.sh) keeps each earlier segment's summary as
    # summary_until_T.json: fluid past a wall there fails the check as in summary.json.
    run, scene = fake_run("spheric2", "escapes=3")
    path = os.path.join(run, "summary.json")
    with open(path) as f:
        whole = json.load(f)
    cut = 3 * len(whole["series"]) // 4  # the fake's escapes begin mid-run
    earlier, last = dict(whole, series=whole["series"][:cut]), dict(whole, series=whole["series"][cut:])
    for point in last["series"]:
        point["escaped_fluid_particles"], point["escape_depth_m"] = 0, 0.0
        point["escaped_by_wall"] = {w: 0 for w in point["escaped_by_wall"]}
    with open(path, "w") as f:
        json.dump(last, f)
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is True, "the last segment alone lets no fluid past a wall"
    with open(os.path.join(run, f"summary_until_{earlier['series'][-1]['time']:.4f}.json"), "w") as f:
        json.dump(earlier, f)
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is False and r["failed"] == ["no_fluid_past_walls"], r["failed"]
    assert r["figures"]["escaped_by_wall_max"]["x+"] == 3, r["figures"]["escaped_by_wall_max"]


@test
def spheric2_late_flow_fails():
    run, scene = fake_run("spheric2", "shift=0.1")
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is False and "p1_peak_time" in r["failed"], r["failed"]
    assert abs(r["figures"]["arrival_s"]["H3"]["sim_minus_exp"] - 0.1) < 0.005


@test
def spheric2_heights_50pc_high_fail():
    run, scene = fake_run("spheric2", "hscale=1.5")
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is False
    assert {"H1_rms", "H2_rms", "H3_rms", "H4_rms"} <= set(r["failed"]), r["failed"]


@test
def spheric2_heights_off_by_2cm_pass_3cm_fail():
    # a constant offset e gives an RMS of e exactly (plus the noise): the 0.03 m limit, both sides
    run, scene = fake_run("spheric2")
    names, ts, sim = vlib.read_probes_csv(os.path.join(run, "probes.csv"))
    for off, ok in ((0.02, True), (0.035, False)):
        path = os.path.join(run, "probes.csv")
        with open(path, "w") as f:
            f.write(",".join(["time"] + names) + "\n")
            for i in range(len(ts)):
                vals = [sim[n][i] + (off if n.startswith("H") else 0.0) for n in names]
                f.write(",".join([repr(ts[i])] + [repr(v) for v in vals]) + "\n")
        r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
        assert all(abs(r["figures"]["height_rms_m"][n] - off) < 0.002 for n in sp2.HEIGHTS)
        assert r["checks"]["H1_rms"]["pass"] is ok


@test
def spheric2_p1_peak_tolerance_both_sides():
    for scale, ok in ((0.9, True), (1.1, True), (0.8, False), (1.2, False)):
        run, scene = fake_run("spheric2", f"pscale={scale}")
        r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
        assert r["checks"]["p1_peak_value"]["pass"] is ok, (scale, r["figures"]["p1_first_peak"])
    for shift, ok in ((0.015, True), (-0.015, True), (0.03, False)):
        run, scene = fake_run("spheric2", f"pshift={shift}")
        r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
        assert r["checks"]["p1_peak_time"]["pass"] is ok, (shift, r["figures"]["p1_first_peak"])


@test
def spheric2_still_reservoir_fails_everything():
    run, scene = fake_run("spheric2", "dry")
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is False
    assert r["figures"]["p1_first_peak"]["value_pa"] is None
    assert {"H4_rms", "p1_peak_value", "p1_peak_time"} <= set(r["failed"]), r["failed"]
    assert r["figures"]["arrival_s"]["H1"]["sim"] is None


@test
def spheric2_short_run_fails_full_mode_passes_smoke():
    run, scene = fake_run("spheric2", sets=["run.end_time=3.0"])
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["pass"] is False and r["failed"] == ["full_window"], r["failed"]
    assert r["figures"]["window_covered_s"][1] <= 3.0 + 1e-9
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP, smoke=True)
    assert r["pass"] is None and r["mode"] == "smoke"


@test
def spheric2_coarse_probe_sampling_fails_peak():
    run, scene = fake_run("spheric2", sets=["run.probe_interval=0.005"])
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert not r["checks"]["p1_peak_value"]["pass"] and not r["checks"]["p1_peak_time"]["pass"]
    assert r["checks"]["H1_rms"]["pass"]


@test
def spheric2_interrupted_run_fails():
    run, scene = fake_run("spheric2", "nostatus")
    r, *_ = sp2.compare(run, scene, sp2.DEFAULT_EXP)
    assert r["failed"] == ["run_completed"], r["failed"]


@test
def spheric2_label_check_catches_the_header_order():
    """If the columns were taken as the file's header says (H1, H2, H3), the arrival order breaks."""
    d = tempfile.mkdtemp(dir=TMP)
    bad = os.path.join(d, "swapped.dat")
    data = np.loadtxt(sp2.DEFAULT_EXP, skiprows=1)
    data[:, [9, 11]] = data[:, [11, 9]]
    np.savetxt(bad, data, header="Time (s) P1 (Pa) P2 (Pa) P3 (Pa) P4 (Pa) P5 (Pa) P6 (Pa) P7 (Pa) P8 (Pa) "
               "H1 (m) H2 (m) H3 (m) H4 (m)", comments="")
    try:
        sp2.load_experiment(bad)
    except sp2.DataLabelError as e:
        assert "arrival order" in str(e), e
    else:
        raise AssertionError("the swapped columns were not caught")
    # and through the command line: exit 5, loudly
    run, scene = fake_run("spheric2")
    p = subprocess.run([PY, os.path.join(VAL, "spheric2", "compare.py"), "--run", run, "--scene", scene,
                        "--exp", bad, "--out", d], capture_output=True, text=True)
    assert p.returncode == 5 and "DATA LABEL CHECK FAILED" in p.stderr, (p.returncode, p.stderr)
    # the real file passes, with the README's arrival times
    exp = sp2.load_experiment(sp2.DEFAULT_EXP)
    for n, t in sp2.README_ARRIVALS.items():
        assert abs(exp["arrivals"][n] - t) < 0.005


@test
def spheric2_experiment_peak_matches_the_readme():
    exp = sp2.load_experiment(sp2.DEFAULT_EXP)
    v, t, rise = vlib.first_peak(exp["time"], exp["P1"], sp2.PEAK_THRESHOLD_PA, sp2.PEAK_WINDOW_S, sp2.PEAK_T_MIN_S)
    assert abs(v - 11200) < 100 and abs(t - 0.415) < 0.001, (v, t)


@test
def spheric2_committed_scene_is_the_generator_output():
    out = subprocess.run([PY, os.path.join(VAL, "spheric2", "make_scene.py")], capture_output=True,
                         text=True, check=True).stdout
    with open(os.path.join(VAL, "spheric2", "spheric2.toml")) as f:
        assert f.read() == out, "spheric2.toml differs from make_scene.py's output: regenerate it"
    scene = vlib.load_toml(os.path.join(VAL, "spheric2", "spheric2.toml"))
    pos = vlib.probe_positions(scene)
    assert list(pos) == ["H1", "H2", "H3", "H4"] + [f"P{k}" for k in range(1, 9)]
    h = 3 ** 0.5 * 0.01
    # the box's front face on the tank's lattice at dp 0.01: 0.8245 moved to 0.82
    assert abs(pos["P1"][1][0] - (0.82 + 1.5 * h)) < 1e-6 and pos["P1"][1][2] == 0.021
    assert abs(pos["P5"][1][2] - (0.16 + 1.5 * h)) < 1e-6 and abs(pos["P8"][1][0] - 0.679) < 1e-9
    # every pressure probe is outside the box and inside the tank
    for n, (kind, (x, y, z)) in pos.items():
        if kind == "pressure":
            inside_box = 0.6635 <= x <= 0.8245 and 0.2985 <= y <= 0.7015 and z <= 0.161
            assert not inside_box and 0 < x < 3.22 and 0 < z < 1, (n, x, y, z)


@test
def spheric2_scene_offset_follows_dp():
    out = subprocess.run([PY, os.path.join(VAL, "spheric2", "make_scene.py"), "--dp", "0.02"],
                         capture_output=True, text=True, check=True).stdout
    import tomllib
    pos = vlib.probe_positions(tomllib.loads(out))
    assert abs(pos["P1"][1][0] - (0.82 + 1.5 * 3 ** 0.5 * 0.02)) < 1e-6
    blocks = subprocess.run([PY, os.path.join(VAL, "spheric2", "make_scene.py"), "--dp", "0.02", "--lattice", "blocks"],
                            capture_output=True, text=True, check=True).stdout
    assert 'lattice = "blocks"' in blocks
    pos = vlib.probe_positions(tomllib.loads(blocks))
    assert abs(pos["P1"][1][0] - (0.8245 + 1.5 * 3 ** 0.5 * 0.02)) < 1e-6, "blocks: the nominal face"
    p = subprocess.run([PY, os.path.join(VAL, "spheric2", "make_scene.py"), "--dp", "0.1"], capture_output=True)
    assert p.returncode == 2


@test
def spheric2_scene_names_its_density_diffusion():
    import tomllib
    make = os.path.join(VAL, "spheric2", "make_scene.py")
    default = tomllib.loads(subprocess.run([PY, make, "--dp", "0.02"], capture_output=True, text=True,
                                           check=True).stdout)
    full = tomllib.loads(subprocess.run([PY, make, "--dp", "0.02", "--diffusion", "fourtakas_full"],
                                        capture_output=True, text=True, check=True).stdout)
    other = {"fourtakas": "fourtakas_full", "fourtakas_full": "fourtakas"}
    d = default["physics"]["density_diffusion_term"]
    assert d in other, d
    assert full["physics"]["density_diffusion_term"] == "fourtakas_full"
    flipped = tomllib.loads(subprocess.run([PY, make, "--dp", "0.02", "--diffusion", other[d]], capture_output=True,
                                           text=True, check=True).stdout)
    assert flipped["physics"]["density_diffusion_term"] == other[d]
    del default["physics"]["density_diffusion_term"], flipped["physics"]["density_diffusion_term"]
    assert default == flipped, "--diffusion changes nothing but the term"
    p = subprocess.run([PY, make, "--diffusion", "molteni"], capture_output=True)
    assert p.returncode == 2


@test
def spheric2_scene_walls_mdbc_is_the_screened_configuration():
    import tomllib
    make = os.path.join(VAL, "spheric2", "make_scene.py")
    run = lambda *a: subprocess.run([PY, make, "--dp", "0.02", *a], capture_output=True, text=True, check=True).stdout
    dbc, mdbc = tomllib.loads(run()), tomllib.loads(run("--walls", "mdbc"))
    assert "model" not in dbc["boundary"] and "integrator" not in dbc["physics"], "dbc: the engine's defaults"
    assert mdbc["boundary"]["model"] == "mdbc" and mdbc["boundary"]["mdbc_extrapolation"] == "gradient"
    assert mdbc["boundary"]["mdbc_no_penetration"] is True and mdbc["physics"]["integrator"] == "symplectic"
    assert mdbc["physics"]["density_diffusion_term"] == "fourtakas_full", "mdbc's default diffusion: DensityDT 3"
    two = tomllib.loads(run("--walls", "mdbc", "--diffusion", "fourtakas"))
    assert two["physics"]["density_diffusion_term"] == "fourtakas", "--diffusion still decides"
    for k in ("model", "mdbc_extrapolation", "mdbc_no_penetration"):
        del mdbc["boundary"][k]
    del mdbc["physics"]["integrator"], mdbc["physics"]["density_diffusion_term"], dbc["physics"]["density_diffusion_term"]
    assert mdbc == dbc, "--walls changes nothing but the wall model, the integrator and the default diffusion"
    assert subprocess.run([PY, make, "--walls", "mdbc2"], capture_output=True).returncode == 2


@test
def spheric2_box_lattice_puts_every_face_on_the_tanks_lattice():
    import tomllib
    dp = 0.007
    out = subprocess.run([PY, os.path.join(VAL, "spheric2", "make_scene.py"), "--dp", str(dp)],
                         capture_output=True, text=True, check=True).stdout
    scene = tomllib.loads(out)
    assert scene["boundary"]["lattice"] == "box"
    corners = [scene["box"]["max"], scene["fluid"][0]["min"], scene["fluid"][0]["max"],
               scene["solid"][0]["min"], scene["solid"][0]["max"]]
    for c in corners:
        for v in c:
            assert abs(v / dp - round(v / dp)) < 1e-6, (c, v)
    assert scene["box"]["max"] == [3.22, 1.001, 1.001] and scene["solid"][0]["max"][0] == 0.826
    # the sensors off the face the scene has, not the nominal 0.8245
    pos = vlib.probe_positions(scene)
    assert abs(pos["P1"][1][0] - (0.826 + 1.5 * 3 ** 0.5 * dp)) < 1e-6
    assert abs(pos["P5"][1][2] - (0.161 + 1.5 * 3 ** 0.5 * dp)) < 1e-6
    assert pos["P1"][1][1] == 0.4745, "across the tank the sensors stay where the experiment had them"


DSPH = os.path.join(VAL, "spheric2", "dsph")


def dsph_case(dp, wall="dbc", end=6.0):
    d = tempfile.mkdtemp(dir=TMP)
    xml, pj = os.path.join(d, "S2_Def.xml"), os.path.join(d, "probes.json")
    subprocess.run([PY, os.path.join(DSPH, "make_case.py"), "--dp", str(dp), "--wall", wall, "--end", str(end),
                    "--out", xml, "--probes-json", pj], check=True)
    import xml.etree.ElementTree as ET
    with open(pj) as f:
        return d, ET.parse(xml).getroot(), json.load(f)


@test
def dsph_case_matches_the_scene():
    """The peer's case: DualSPHysics' parameters are ngrid's scene's, its gauges stand at the probes."""
    d, root, cfg = dsph_case(0.01)
    par = {e.get("key"): e.get("value") for e in root.iter("parameter")}
    assert par["Boundary"] == "1" and par["StepAlgorithm"] == "1" and par["Kernel"] == "2", par
    assert par["Visco"] == "0.01" and par["DensityDT"] == "2" and par["DensityDTvalue"] == "0.1", par
    assert par["RhopOutMin"] == "700" and par["RhopOutMax"] == "1300" and par["TimeMax"] == "6", par
    assert root.find(".//coefsound").get("value") == "20" and root.find(".//coefh").get("value") == "1.0"
    assert root.find(".//hswl").get("value") == "0.55"
    swl = {e.get("name"): float(e.find("point0").get("x")) for e in root.iter("swl")}
    assert swl == {"H1": 0.496, "H2": 0.992, "H3": 1.488, "H4": 2.638}, swl
    # the box on GenCase's lattice (dp 0.01: the front face 0.8245 rounds to 0.82), P1 1.5 h off it
    box_hi = cfg["box"][1]
    assert abs(box_hi[0] - 0.82) < 1e-12 and abs(box_hi[2] - 0.16) < 1e-12, cfg["box"]
    h = 3 ** 0.5 * 0.01
    assert abs(cfg["probes"]["P1"][0] - (0.82 + 1.5 * h)) < 1e-9 and cfg["probes"]["P1"][2] == 0.021
    assert abs(cfg["probes"]["P1_near"][0] - 0.825) < 1e-9
    assert abs(cfg["probes"]["P8"][0] - (0.82 - 0.141)) < 1e-9
    assert abs(cfg["probes"]["P5"][2] - (0.16 + 1.5 * h)) < 1e-9
    front = [m for m in root.iter("mesh") if m.get("name") == "Front"][0]
    assert abs(float(front.find("point").get("x")) - cfg["probes"]["P1"][0]) < 1e-7
    assert front.find("vec1").get("z") == "1" and front.find("size1").get("distpt") == "0.04"
    d2, root2, _ = dsph_case(0.02, "mdbc")
    par2 = {e.get("key"): e.get("value") for e in root2.iter("parameter")}
    assert par2["Boundary"] == "2" and par2["StepAlgorithm"] == "2" and par2["SlipMode"] == "1"
    p = subprocess.run([PY, os.path.join(DSPH, "make_case.py"), "--dp", "0.5", "--out", os.path.join(d, "x_Def.xml")],
                       capture_output=True)
    assert p.returncode == 2 and not os.path.exists(os.path.join(d, "x_Def.xml"))


def write_dsph_gauges(folder, times, swl, rho_front, rho_top, finished=True):
    os.makedirs(folder, exist_ok=True)
    for n, z in swl.items():
        with open(os.path.join(folder, f"GaugesSWL_{n}.csv"), "w") as f:
            f.write("time [s];swlx [m];swly [m];swlz [m];pos0x [m];pos0y [m];pos0z [m];pos2x [m];pos2y [m];pos2z [m]\n")
            for t, v in zip(times, z):
                f.write(f"{t:.6f};0.5;0.5;{v:g};0.5;0.5;0;0.5;0.5;1\n")
    for suffix in ("", "_near"):
        for name, rho in (("Front", rho_front), ("Top", rho_top)):
            with open(os.path.join(folder, f"GaugesMesh_{name}{suffix}_Rhop.csv"), "w") as f:
                f.write("Format;DataName;DataUnits\nJMeshTDatas-200817;Rhop; [kg/m^3]\n")
                f.write("time [s];v(0:0:0);v(1:0:0);v(2:0:0);v(3:0:0)\n")
                for t, r in zip(times, rho):
                    f.write(f"  {t:.12E};" + ";".join(f"  {v:.7E}" for v in r) + "\n")
    with open(os.path.join(folder, "Run.out"), "w") as f:
        f.write("DualSPHysics5 v5.4.355 (test)\nCaseNp=1,000\nCaseNbound=400\nCaseNfluid=600\nCteB=308314.3\n"
                f"Cs0=46.45\nTimeMax={times[-1]}\nExcluded particles...............: 3\n"
                "Steps of simulation..............: 1,234\nSimulation Runtime...............: 12.5 sec.\n"
                + ("Finished execution (code=0).\n" if finished else ""))


@test
def dsph_gauges_become_probes():
    """Tait's pressure of the gauges' density, 0 where they read no fluid; a run cut short is 'stopped'."""
    d, _, _ = dsph_case(0.02, end=0.003)
    times = [0.0, 0.001, 0.002, 0.003]
    swl = {n: [0.1 * k, 0.1 * k, 0.1 * k, 0.1 * k] for k, n in enumerate(["H1", "H2", "H3", "H4"], 1)}
    front = [[0, 0, 0, 0], [1000, 1001, 0, 0], [1010, 999, 0, 0], [1000, 1000, 1000, 1000]]
    top = [[0, 0, 0, 0]] * 4
    write_dsph_gauges(os.path.join(d, "data"), times, swl, front, top)
    run = os.path.join(d, "run")
    subprocess.run([PY, os.path.join(DSPH, "gauges_to_probes.py"), "--dsph-out", os.path.join(d, "data"),
                    "--probes-json", os.path.join(d, "probes.json"), "--out", run], check=True, capture_output=True)
    names, ts, sim = vlib.read_probes_csv(os.path.join(run, "probes.csv"))
    assert names == ["H1", "H2", "H3", "H4"] + [f"P{k}" for k in range(1, 9)] and list(ts) == times
    b = 308314.3
    assert sim["H3"][2] == 0.3 and sim["P1"][0] == 0 and sim["P3"][1] == 0
    assert abs(sim["P1"][2] - b * (1.01 ** 7 - 1)) < 1e-3 * b * 0.07, sim["P1"][2]
    assert abs(sim["P2"][1] - b * (1.001 ** 7 - 1)) < 1.0 and sim["P2"][2] < 0
    with open(os.path.join(run, "summary.json")) as f:
        s = json.load(f)
    assert s["status"] == "completed" and s["fluid_particles"] == 600 and s["steps"] == 1234
    assert s["excluded_particles"] == 3 and s["physics"]["spacing"] == 0.02 and s["wall_time_s"] == 12.5
    # compare.py reads the converted run
    out = os.path.join(d, "cmp")
    subprocess.run([PY, os.path.join(VAL, "spheric2", "compare.py"), "--run", run, "--out", out, "--smoke"],
                   check=True, capture_output=True)
    assert os.path.isfile(os.path.join(out, "spheric2_result.json"))
    # a run that did not finish is not 'completed'; a missing gauge is an input error (exit 4)
    write_dsph_gauges(os.path.join(d, "data2"), times, swl, front, top, finished=False)
    subprocess.run([PY, os.path.join(DSPH, "gauges_to_probes.py"), "--dsph-out", os.path.join(d, "data2"),
                    "--probes-json", os.path.join(d, "probes.json"), "--out", run], check=True, capture_output=True)
    with open(os.path.join(run, "summary.json")) as f:
        assert json.load(f)["status"] == "stopped"
    # a density gauge whose samples are not at the heights' steps is refused (exit 4), not paired
    write_dsph_gauges(os.path.join(d, "data3"), times, swl, front, top)
    write_dsph_gauges(os.path.join(d, "data4"), times[:3], swl, front, top)
    shutil.copy(os.path.join(d, "data4", "GaugesMesh_Top_Rhop.csv"), os.path.join(d, "data3", "GaugesMesh_Top_Rhop.csv"))
    p = subprocess.run([PY, os.path.join(DSPH, "gauges_to_probes.py"), "--dsph-out", os.path.join(d, "data3"),
                        "--probes-json", os.path.join(d, "probes.json"), "--out", run], capture_output=True, text=True)
    assert p.returncode == 4 and "GaugesMesh_Top_Rhop.csv" in p.stderr, p.stderr
    os.remove(os.path.join(d, "data2", "GaugesSWL_H2.csv"))
    p = subprocess.run([PY, os.path.join(DSPH, "gauges_to_probes.py"), "--dsph-out", os.path.join(d, "data2"),
                        "--probes-json", os.path.join(d, "probes.json"), "--out", run], capture_output=True, text=True)
    assert p.returncode == 4 and "GaugesSWL_H2.csv" in p.stderr, p.stderr


@test
def dsph_normals_mirror_each_wall_particle():
    """add_normals.py: a particle's ghost node is its mirror across the surface half a dp outside the walls'
    first layer (faces, an edge of the tank, the box's top); the file round-trips through jbinary.py."""
    sys.path.insert(0, DSPH)
    import jbinary
    import struct
    dp = 0.02
    d, _, cfg = dsph_case(dp)
    bx0, bx1 = cfg["box"]
    bound = [(1.0, 0.5, 0.0),             # the floor's first layer: up by dp
             (2.0, 0.5, -dp),             # its second: up by 3 dp
             (3.22, 0.5, 0.5),            # the x+ wall's first layer: back by dp
             (3.22 + dp, 0.0, 0.0),       # a corner of the x+ wall, the y- wall and the floor, one layer out
             (0.0, 0.5, 0.3),             # the far wall x = 0, with no fluid beside it
             (0.75, 0.5, bx1[2]),         # the box's top layer: up by dp
             (bx1[0] - dp, 0.5, 0.08)]    # the box's front face, second layer: forward by 3 dp
    fluid = [(2.0, dp, dp), (3.22 - dp, 1.0 - dp, 0.5)]
    pos = bound + fluid
    part = jbinary.Item()
    part.name = b"PART_0000"
    part.values = b"v" * 7
    part.arrays = [jbinary.Array(b"Idp", 0, 8, len(pos), struct.pack("<%dI" % len(pos), *range(len(pos)))),
                   jbinary.Array(b"Posd", 0, 23, len(pos), b"".join(struct.pack("<3d", *p) for p in pos))]
    root = jbinary.Item()
    root.name, root.values, root.items = b"JPartDataBi4", b"head values", [part]
    head = (b"#FileJBD JPartDataBi4").ljust(59, b" ") + b"\n" + bytes(4)
    bi4 = os.path.join(d, "S2.bi4")
    jbinary.save(bi4, head, root)
    h2, r2 = jbinary.load(bi4)
    assert h2 == head and jbinary.item_bytes(r2, False) == jbinary.item_bytes(root, False)
    with open(os.path.join(d, "S2.out"), "w") as f:
        f.write(f"Total particles: {len(pos)} (bound={len(bound)} (fx={len(bound)} mv=0 ft=0) fluid={len(fluid)})\n")
    subprocess.run([PY, os.path.join(DSPH, "add_normals.py"), bi4, "--probes-json", os.path.join(d, "probes.json")],
                   check=True, capture_output=True)
    _, r3 = jbinary.load(bi4)
    nor = r3.find(b"PART_0000").array(b"BoundNor")
    assert nor is not None and nor.type == 22 and nor.count == len(bound)
    got = [struct.unpack_from("<3f", nor.data, 12 * i) for i in range(len(bound))]
    want = [(0, 0, dp), (0, 0, 3 * dp), (-dp, 0, 0), (-3 * dp, dp, dp), (dp, 0, 0), (0, 0, dp), (3 * dp, 0, 0)]
    for g, w, p in zip(got, want, bound):
        assert all(abs(a - b) < 1e-6 for a, b in zip(g, w)), (p, g, w)
    p = subprocess.run([PY, os.path.join(DSPH, "add_normals.py"), bi4, "--probes-json", os.path.join(d, "probes.json")],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "already" in p.stderr, p.stderr
    # count_past_walls.py: a part whose two fluid particles have moved, one under the floor's surface
    # (dp / 2 above the first layer) by 0.3 dp, one a spacing into the box under its top; the boundary particles do not count.
    moved = bound + [(1.0, 0.5, 0.2 * dp), (0.75, 0.5, bx1[2] - 0.5 * dp)]
    parts = os.path.join(d, "parts")
    os.makedirs(parts)
    pitem = jbinary.Item()
    pitem.name = b"PART_0001"
    pitem.values = struct.pack("<I", 8) + b"TimeStep" + struct.pack("<i", 12) + struct.pack("<d", 0.25)
    pitem.arrays = [jbinary.Array(b"Idp", 0, 8, len(moved), struct.pack("<%dI" % len(moved), *range(len(moved)))),
                    jbinary.Array(b"Pos", 0, 22, len(moved), b"".join(struct.pack("<3f", *p) for p in moved))]
    proot = jbinary.Item()
    proot.name, proot.items = b"JPartDataBi4", [pitem]
    jbinary.save(os.path.join(parts, "Part_0001.bi4"), head, proot)
    # the case file without its normals again, for the surfaces (add_normals.py rewrote it)
    jbinary.save(bi4, head, root)
    out = subprocess.run([PY, os.path.join(DSPH, "count_past_walls.py"), bi4, parts, "--probes-json",
                          os.path.join(d, "probes.json")], check=True, capture_output=True, text=True).stdout
    assert "t=0.250 past a wall: 2, the deepest 1.00 dp  z- 1 box 1" in out and "most past a wall: 2" in out, out


@test
def dsph_run_case_refuses_bad_arguments():
    sh = os.path.join(DSPH, "run_case.sh")
    for args in ([], ["0.02", "xdbc", "6", TMP], ["0.5", "mdbc", "6", TMP]):
        p = subprocess.run(["bash", sh] + args, capture_output=True, text=True)
        assert p.returncode == 2, (args, p.returncode, p.stderr)
    p = subprocess.run(["bash", sh, "0.02", "dbc", "6", os.path.join(TMP, "nopeer")], capture_output=True,
                       text=True, env=dict(os.environ, PEER=os.path.join(TMP, "no-such-peer")))
    assert p.returncode == 2 and "no-such-peer" in p.stderr, p.stderr


# ------------------------------------------------------------------------------------------------
# Still water


@test
def still_water_hydrostatic_passes():
    run, scene = fake_run("still_water")
    r, *_ = sw.compare(run, scene)
    assert r["pass"] is True, r["failed"]
    assert r["figures"]["pressure_max_abs_rel_error_interior"] < 0.01
    assert r["figures"]["interior_probes"] == [f"P{k}" for k in range(2, 10)], r["figures"]["interior_probes"]
    assert r["figures"]["energy_rose_above_initial"] is False


@test
def still_water_pressure_tolerance_both_sides():
    for rel, ok in ((0.025, True), (-0.025, True), (0.05, False), (-0.05, False)):
        run, scene = fake_run("still_water", f"prel={rel}")
        r, *_ = sw.compare(run, scene)
        assert r["checks"]["pressure_interior"]["pass"] is ok, (rel, r["figures"]["pressure_max_abs_rel_error_interior"])


@test
def still_water_surface_drift_fails():
    run, scene = fake_run("still_water", "drift=0.006")        # mean over the last quarter ~5 mm > 3 mm
    r, *_ = sw.compare(run, scene)
    assert r["failed"] == ["surface_within_1pc"], r["failed"]
    run, scene = fake_run("still_water", "drift=-0.02")
    r, *_ = sw.compare(run, scene)
    assert {"surface_within_1pc", "gauge_within_dp"} <= set(r["failed"]), r["failed"]


@test
def still_water_energy_rise_is_caught():
    run, scene = fake_run("still_water", "energy_rise=0.001")
    r, *_ = sw.compare(run, scene)
    assert r["figures"]["energy_rose_above_initial"] is True
    assert r["failed"] == ["energy_never_above_initial"], r["failed"]
    assert abs(r["figures"]["energy_max_rise_j"] - 0.001) < 2e-4


@test
def still_water_interior_follows_dp():
    run, scene = fake_run("still_water", dp=0.005)
    r, *_ = sw.compare(run, scene, dp=0.005)
    assert r["figures"]["interior_probes"] == [f"P{k}" for k in range(1, 10)], r["figures"]["interior_probes"]
    assert r["pass"] is True, r["failed"]
    run, scene = fake_run("still_water", dp=0.02)
    r, *_ = sw.compare(run, scene, dp=0.02)
    assert r["figures"]["interior_probes"] == [f"P{k}" for k in range(3, 9)], r["figures"]["interior_probes"]


@test
def still_water_dry_fails():
    run, scene = fake_run("still_water", "dry")
    r, *_ = sw.compare(run, scene)
    assert {"pressure_interior", "surface_within_1pc", "gauge_within_dp"} <= set(r["failed"]), r["failed"]


# ------------------------------------------------------------------------------------------------
# Readers


@test
def probes_csv_reader():
    d = tempfile.mkdtemp(dir=TMP)
    p = os.path.join(d, "probes.csv")
    with open(p, "w") as f:
        f.write("# ngrid 1.0\n#\n\n time , H1, P1\n0.0, 0.1, 5\n# a comment in between\n0.001,0.2 ,6e1\n")
    names, t, c = vlib.read_probes_csv(p)
    assert names == ["H1", "P1"] and list(t) == [0.0, 0.001] and list(c["P1"]) == [5.0, 60.0]
    for bad, msg in (("time,H1\n0,1,2\n", ":2: 3 fields"), ("t,H1\n0,1\n", "header must start"),
                     ("time,H1\n0,x\n", ":2: not a number"), ("time,H1\n", "no samples"),
                     ("time,H1\n1,0\n0,0\n", "increasing"), ("time,H1,H1\n0,1,1\n", "repeated")):
        with open(p, "w") as f:
            f.write(bad)
        try:
            vlib.read_probes_csv(p)
        except vlib.InputError as e:
            assert msg in str(e), (msg, str(e))
        else:
            raise AssertionError(f"accepted {bad!r}")


@test
def missing_probe_and_summary_are_input_errors():
    run, scene = fake_run("spheric2")
    with open(os.path.join(run, "summary.json")) as f:
        s = json.load(f)
    del s["series"]
    with open(os.path.join(run, "summary.json"), "w") as f:
        json.dump(s, f)
    try:
        sp2.compare(run, scene, sp2.DEFAULT_EXP)
    except vlib.InputError as e:
        assert "series" in str(e)
    else:
        raise AssertionError("summary without series accepted")
    run, scene = fake_run("spheric2")
    names, ts, sim = vlib.read_probes_csv(os.path.join(run, "probes.csv"))
    with open(os.path.join(run, "probes.csv"), "w") as f:
        f.write("time,H1,H2\n0,0,0\n")
    try:
        sp2.compare(run, scene, sp2.DEFAULT_EXP)
    except vlib.InputError as e:
        assert "no column for" in str(e) and "P1" in str(e)
    else:
        raise AssertionError("missing probes accepted")


@test
def series_helpers():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    y = np.array([0.0, 0.0, 2.0, 4.0])
    assert vlib.first_crossing(t, y, 1.0) == 1.5
    assert vlib.first_crossing(t, y, 5.0) is None
    assert vlib.first_crossing(t, y, 3.0, t_min=2.5) == 3.0
    v, tp, rise = vlib.first_peak(np.arange(10) * 0.01, np.array([0, 0, 3, 9, 7, 0, 0, 20, 0, 0.0]), 2.0, 0.035)
    assert (v, tp) == (9.0, 0.03) and abs(rise - 0.01 - 2 / 300) < 1e-12, (v, tp, rise)
    tt = np.arange(4) * 0.001
    assert np.allclose(vlib.moving_average(tt, [1.0, 2.0, 3.0, 4.0], 0.005), [2.0, 2.5, 2.5, 3.0])
    assert np.allclose(vlib.moving_average(np.arange(5.0), [0, 0, 3, 0, 0.0], 3.0), [0, 1, 1, 1, 0])
    rms, n, _ = vlib.rms_error_on_reference(np.array([0.5, 1.5, 9.0]), np.array([0.0, 0.0, 0.0]),
                                            np.array([0.0, 1.0, 2.0]), np.array([1.0, 1.0, 3.0]), 0, 6)
    assert n == 2 and abs(rms - ((1 + 4) / 2) ** 0.5) < 1e-12, (rms, n)


# ------------------------------------------------------------------------------------------------
# run.sh, end to end with the fake engine, and trend.py


@test
def run_sh_usage_errors():
    for args, msg in (((), "no case"), (("dambreak",), "unknown case"), (("--dp", "0.01"), "the case comes first"),
                      (("spheric2", "--dp"), "needs a value"), (("spheric2", "--dp", "abc"), "not a positive"),
                      (("spheric2", "--dp", "-0.01"), "not a positive"), (("spheric2", "--dp", "0"), "not a positive"),
                      (("spheric2", "--end-time", "1s"), "not a positive"), (("spheric2", "--backend", "gpu"), "cpu, cuda"),
                      (("spheric2", "--set", "physics.alpha"), "key=value"), (("spheric2", "--bogus"), "unknown argument"),
                      (("spheric2", "--dp", "0.1"), "does not resolve")):
        p = run_sh(*args)
        assert p.returncode == 2 and msg in p.stderr, (args, p.returncode, p.stderr)
    p = run_sh("--help")
    assert p.returncode == 0 and "usage: validation/run.sh CASE" in p.stdout
    p = run_sh("still_water", "--help")
    assert p.returncode == 0
    p = run_sh("still_water", env_extra={"NGRID": "/nonexistent/ngrid"})
    assert p.returncode == 3 and "no ngrid binary" in p.stderr, p.stderr


@test
def run_sh_end_to_end_and_trend():
    out = tempfile.mkdtemp(dir=TMP)
    results = []
    for dp, noise_mode in ((0.02, "hscale=1.06,pscale=0.88"), (0.01, "hscale=1.03,pscale=0.94"), (0.007, "good")):
        o = os.path.join(out, f"dp{dp}")
        p = run_sh("spheric2", "--dp", str(dp), "--out", o, env_extra={"FAKE_NGRID_MODE": noise_mode})
        assert p.returncode == 0, (p.returncode, p.stdout, p.stderr)
        last = p.stdout.strip().splitlines()[-1]
        assert last.startswith("spheric2 [SYNTHETIC] dp=") and last.endswith("PASS"), last
        for f in ("spheric2_result.json", "spheric2.png", "spheric2_pressures.png", "scene.toml",
                  "run/probes.csv", "run/summary.json", "run/ngrid.log"):
            assert os.path.isfile(os.path.join(o, f)), f
        with open(os.path.join(o, "spheric2_result.json")) as fh:
            r = json.load(fh)
        assert r["dp_m"] == dp and r["command"].startswith(FAKE) and r["pass"] is True
        results.append(os.path.join(o, "spheric2_result.json"))
    p = subprocess.run([PY, os.path.join(VAL, "trend.py"), *results, "--out", out], capture_output=True, text=True)
    assert p.returncode == 0 and "errors shrink as dp shrinks: YES" in p.stdout, (p.stdout, p.stderr)
    assert os.path.isfile(os.path.join(out, "spheric2_trend.png"))
    with open(os.path.join(out, "spheric2_trend.json")) as fh:
        t = json.load(fh)
    assert t["dp_m"] == [0.02, 0.01, 0.007] and t["synthetic"] is True
    # a refinement that makes H4 worse breaks the trend
    o = os.path.join(out, "dp0.005")
    p = run_sh("spheric2", "--dp", "0.005", "--out", o, env_extra={"FAKE_NGRID_MODE": "hscale=1.04"})
    assert p.returncode == 0
    p = subprocess.run([PY, os.path.join(VAL, "trend.py"), *results, os.path.join(o, "spheric2_result.json"),
                        "--out", out], capture_output=True, text=True)
    assert p.returncode == 1 and "errors shrink as dp shrinks: NO" in p.stdout, p.stdout
    p = subprocess.run([PY, os.path.join(VAL, "trend.py"), results[0]], capture_output=True, text=True)
    assert p.returncode == 2
    p = subprocess.run([PY, os.path.join(VAL, "table.py"), *results], capture_output=True, text=True)
    assert p.returncode == 0 and p.stdout.count("| PASS |") == 3 and "SYNTHETIC" in p.stdout, p.stdout


@test
def trend_ties_within_resolution():
    d = tempfile.mkdtemp(dir=TMP)
    paths = []
    for dp, tv, hv in ((0.02, 0.002, 0.02), (0.01, 0.003, 0.01), (0.007, 0.001, 0.005)):
        p = os.path.join(d, f"r{dp}.json")
        vlib.write_json(p, {"case": "spheric2", "mode": "full", "dp_m": dp, "pass": True,
                            "trend_figures": {"H1_rms_m": hv, "p1_peak_abs_time_error_s": tv},
                            "trend_resolution": {"p1_peak_abs_time_error_s": 0.001}})
        paths.append(p)
    p = subprocess.run([PY, os.path.join(VAL, "trend.py"), *paths, "--out", d], capture_output=True, text=True)
    assert p.returncode == 0, p.stdout      # 0.002 -> 0.003 s is within the 1 ms sampling: a tie
    with open(paths[1]) as f:
        r = json.load(f)
    r["trend_resolution"] = {}
    r["trend_figures"]["p1_peak_abs_time_error_s"] = 0.0035
    vlib.write_json(paths[1], r)
    p = subprocess.run([PY, os.path.join(VAL, "trend.py"), *paths, "--out", d], capture_output=True, text=True)
    assert p.returncode == 1, p.stdout      # 1.5 ms worse, beyond the resolution of either run


@test
def run_sh_exit_codes():
    out = tempfile.mkdtemp(dir=TMP)
    p = run_sh("spheric2", "--out", out, env_extra={"FAKE_NGRID_MODE": "hscale=1.5"})
    assert p.returncode == 1 and "FAIL (" in p.stdout, (p.returncode, p.stdout)
    assert os.path.isfile(os.path.join(out, "spheric2_result.json"))
    p = run_sh("spheric2", "--out", out, env_extra={"FAKE_NGRID_MODE": "crash"})
    assert p.returncode == 3 and "ngrid exited with 2" in p.stderr, (p.returncode, p.stderr)
    for f in ("spheric2_result.json", "spheric2.png", "spheric2_pressures.png", "run/probes.csv"):
        assert not os.path.exists(os.path.join(out, f)), f"{f} of the earlier run survived a failed one"
    p = run_sh("spheric2", "--out", out, "--end-time", "0.01", "--smoke")
    assert p.returncode == 0 and "SMOKE" in p.stdout, (p.returncode, p.stdout, p.stderr)
    p = run_sh("spheric2", "--out", out, "--end-time", "0.01")
    assert p.returncode == 1 and "full_window" in p.stdout, p.stdout
    p = run_sh("still_water", "--out", out, "--dp", "0.01", "--end-time", "0.1", "--set", "run.probe_interval=0.004")
    assert p.returncode == 0 and "still_water [SYNTHETIC]" in p.stdout and "PASS" in p.stdout, (p.stdout, p.stderr)
    with open(os.path.join(out, "run", "probes.csv")) as f:
        rows = [ln for ln in f if ln[0].isdigit()]
    assert len(rows) == 26, len(rows)         # 0.1 s at 4 ms: the --set reached the engine
    d = tempfile.mkdtemp(dir=TMP)
    p = run_sh("spheric2", "--out", out, env_extra={"NGRID_SPHERIC2_DATA": os.path.join(d, "none.dat")})
    assert p.returncode == 4 and "no experiment data" in p.stderr


def main(argv):
    global TMP
    verbose = "-v" in argv
    pick = argv[argv.index("-k") + 1] if "-k" in argv else None
    TMP = tempfile.mkdtemp(prefix="ngrid_validation_tests_")
    failed = []
    chosen = [t for t in TESTS if not pick or pick in t.__name__]
    for t in chosen:
        try:
            t()
            print(f"ok    {t.__name__}")
        except Exception:
            failed.append(t.__name__)
            print(f"FAIL  {t.__name__}")
            traceback.print_exc(limit=None if verbose else 3)
    if not failed:
        shutil.rmtree(TMP, ignore_errors=True)
    else:
        print(f"(kept {TMP})")
    print(f"validation self-tests: {len(chosen) - len(failed)} of {len(chosen)} passed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
