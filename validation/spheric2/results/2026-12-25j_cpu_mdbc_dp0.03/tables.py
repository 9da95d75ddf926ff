#!/usr/bin/python3
"""The table of validation/spheric2/results/2026-12-25j_cpu_mdbc_dp0.03/README.md, from the runs' files:

    /usr/bin/python3 validation/spheric2/results/2026-12-25j_cpu_mdbc_dp0.03/tables.py

ngrid's mDBC with the penetration control (symplectic) at dp 0.03 on the CPU, two variants of this
folder (DensityDT 3's diffusion, "fourtakas_full"; the pressure-cloning extrapolation) beside the
fifth session's mDBC runs (2026-12-25i_cpu_mdbc_dp0.03) and DBC at the same spacing (2026-12-25g_ddt,
the same scene), each through validation/spheric2/compare.py over [0, T], T the shorter of
the run and 1.3 s.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import compare  # noqa: E402  (validation/spheric2/compare.py)

G = os.path.join(HERE, "..", "2026-12-25g_ddt")
I = os.path.join(HERE, "..", "2026-12-25i_cpu_mdbc_dp0.03")
RUNS = [  # (label, dp, run folder)
    ("DBC, symplectic", 0.03, os.path.join(G, "cpu_dp0.03_1.3s_symplectic_fourtakas")),
    ("mDBC gradient, symplectic", 0.03, os.path.join(I, "mdbc_gradient_symplectic")),
    ("mDBC gradient, symplectic, no-penetration", 0.03, os.path.join(I, "mdbc_gradient_symplectic_nopen")),
    ("**mDBC gradient, no-penetration, fourtakas_full**", 0.03, os.path.join(HERE, "full_nopen")),
    ("**mDBC pressure_clone, no-penetration**", 0.03, os.path.join(HERE, "clone_nopen")),
]


def fmt(v, spec):
    return "n/a" if v is None else format(v, spec)


def row(label, dp, run):
    s = compare.vlib.read_run_summary(run)
    until = min(1.3, float(s.get("simulated_time_s") or 1.3))
    res, _, _, _ = compare.compare(run, None, compare.DEFAULT_EXP, None, True, until)
    f = res["figures"]
    h, arr, p1 = f["height_rms_m"], f["arrival_s"], f["p1_first_peak"]
    series = s.get("series", [])
    first = next((p["time"] for p in series if (p.get("escaped_fluid_particles") or 0) > 0), None)
    depth = max((float(p.get("escape_depth_m") or 0) for p in series), default=0.0)
    cells = [label, f"{dp}", f"[0, {until:g}]"]
    cells += [fmt(h[n], ".4f") for n in ("H1", "H2", "H3", "H4")]
    cells += [fmt(arr[n]["sim_minus_exp"], "+.3f") for n in ("H3", "H2", "H1")]
    cells += [fmt(None if p1["value_pa"] is None else p1["value_pa"] / 1e3, ".1f"), fmt(p1["time_s"], ".3f"),
              fmt(None if p1["smoothed_5ms_value_pa"] is None else p1["smoothed_5ms_value_pa"] / 1e3, ".1f")]
    most = f["escaped_fluid_particles_max"]
    cells += [fmt(None if most is None else int(most), "d"), fmt(first, ".2f"), f"{depth / dp:.2f}"]
    return "| " + " | ".join(cells) + " |"


def main():
    print("| run | dp (m) | window (s) | H1 RMS (m) | H2 RMS | H3 RMS | H4 RMS | H3 arrival - exp (s) | H2 | H1 "
          "| P1 peak (kPa) | at (s) | 5 ms mean (kPa) | most past a wall plane | first at (s) | deepest (dp) |")
    print("| --- | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for label, dp, run in RUNS:
        if not os.path.exists(os.path.join(run, "summary.json")):
            print(f"| {label} | {dp} | (not run) |" + " |" * 13)
            continue
        print(row(label, dp, run))


if __name__ == "__main__":
    main()
