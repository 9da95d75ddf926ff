#!/usr/bin/env bash
# Strong or weak scaling of `ngrid run` over MPI ranks (Z slabs), one summary.json per run,
# collected into a CSV (and a Markdown table) of step times, halo traffic and exchange times.
#
#   jobs/scaling_study.sh [options] [-- extra ngrid run arguments]
#     --mode strong|weak   strong: one scene for every rank count; weak: the fluid column (and the
#                          box) P times as tall on P ranks, so that each slab keeps the same layers
#                          and the same halo (default strong)
#     --ranks "1 2 4"      rank counts (default "1 2")
#     --steps N            steps per run (default 200)
#     --spacing S          physics.spacing of the default dam break (default 0.0125: 19,200 particles)
#     --backend B          cpu | cuda (default cpu)
#     --threads T          OpenMP threads per rank (default 1)
#     --min-layers L       the same layer floor for every run, so that all of them lay the same grid
#                          (default: rz x the largest rank count)
#     --launch CMD         launcher, {P} replaced by the rank count (default "mpirun -n {P}
#                          --oversubscribe", plus "--bind-to none" with more than one thread: Open MPI
#                          binds each rank to one core by default); under Slurm e.g. "srun -n {P}"
#     --ngrid PATH         the ngrid binary (default build/ngrid)
#     --out DIR            where runs, results.csv and results.md go (default scaling_<mode>)
#
# Times are per step, of the slowest rank (ms_per_step) and, for the halo, the mean and largest
# over ranks; see bench/mpi/README.md for what each column measures.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
mode=strong ranks="1 2" steps=200 spacing=0.0125 backend=cpu threads=1 minLayers=""
launch="" ngrid="$root/build/ngrid" out=""
extra=()
while (($#)); do
  case $1 in
    --mode) mode=$2; shift 2 ;;
    --ranks) ranks=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --spacing) spacing=$2; shift 2 ;;
    --backend) backend=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --min-layers) minLayers=$2; shift 2 ;;
    --launch) launch=$2; shift 2 ;;
    --ngrid) ngrid=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    -h|--help) sed -n '2,25p' "$0"; exit 0 ;;
    *) echo "scaling_study.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ $mode == strong || $mode == weak ]] || { echo "scaling_study.sh: --mode must be strong or weak, got $mode" >&2; exit 2; }
[[ -x $ngrid ]] || { echo "scaling_study.sh: no ngrid binary at $ngrid (build first: jobs/build.sh)" >&2; exit 2; }
command -v python3 >/dev/null || { echo "scaling_study.sh: needs python3 to read summary.json" >&2; exit 2; }
out=${out:-scaling_$mode}
if [[ -z $launch ]]; then
  launch="mpirun -n {P} --oversubscribe"
  ((threads > 1)) && launch+=" --bind-to none"
fi
mkdir -p "$out"
largest=0
for p in $ranks; do ((p > largest)) && largest=$p; done
minLayers=${minLayers:-$((4 * largest))}
export OMP_NUM_THREADS=$threads OMPI_ALLOW_RUN_AS_ROOT=${OMPI_ALLOW_RUN_AS_ROOT:-1}
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=${OMPI_ALLOW_RUN_AS_ROOT_CONFIRM:-1}

# The default dam break (src/scene_text.cpp), its column and box scaled in height by `tall`.
scene() {
  local tall=$1
  cat <<TOML
name = "dam_break_x$tall"
[box]
min = [0.0, 0.0, 0.0]
max = [1.0, 0.25, $(python3 -c "print(0.6 * $tall)")]
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [0.3, 0.25, $(python3 -c "print(0.5 * $tall)")]
[physics]
spacing = $spacing
wall_damping = 0.9
[run]
output_interval = 0.0
[output]
format = "none"
TOML
}

for p in $ranks; do
  tall=1
  [[ $mode == weak ]] && tall=$p
  dir="$out/p$p"
  mkdir -p "$dir"
  scene "$tall" > "$dir/scene.toml"
  cmd=${launch//\{P\}/$p}
  echo "[scaling] $mode, $p rank(s): $cmd $ngrid run $dir/scene.toml --steps $steps --backend $backend --min-layers $minLayers ${extra[*]}"
  $cmd "$ngrid" run "$dir/scene.toml" --steps "$steps" --backend "$backend" --min-layers "$minLayers" \
    --quiet --out "$dir" "${extra[@]}"
done

python3 - "$out" "$mode" $ranks <<'PY'
import json, sys
out, mode, ranks = sys.argv[1], sys.argv[2], [int(r) for r in sys.argv[3:]]
cols = ["mode", "ranks", "particles", "grid", "layers_per_rank", "active_min", "active_max", "step_ms",
        "maintenance_ms", "density_ms", "forces_ms", "halo_bytes_per_step", "exchange_ms_mean", "exchange_ms_max",
        "hidden_ms_mean", "hidden_ms_max", "zsort_rounds_max", "zsort_rounds_mean", "zsort_ms_max", "efficiency",
        "device"]
rows, base = [], None
for p in ranks:
    j = json.load(open(f"{out}/p{p}/summary.json"))
    d, t = j["distribution"], j["ms_per_step"]
    step = t["maintenance"] + t["density"] + t["forces"]
    if base is None:
        base = (p, step)
    # strong: T1 / (P TP) relative to the first run; weak: T1 / TP
    eff = base[1] * base[0] / (p * step) if mode == "strong" else base[1] / step
    act = d["active_particles_per_rank"]
    rows.append([mode, p, j["particles"], "x".join(map(str, j["grid"]["dims"])),
                 "/".join(map(str, d["layers_per_rank"])), min(act), max(act), step, t["maintenance"], t["density"],
                 t["forces"], d["halo"]["bytes_per_step"], d["halo"]["exchange_ms_per_step"]["mean"],
                 d["halo"]["exchange_ms_per_step"]["max"], d["halo"]["hidden_ms_per_step"]["mean"],
                 d["halo"]["hidden_ms_per_step"]["max"], d["zsort"]["rounds_max"], d["zsort"]["rounds_mean"],
                 d["zsort"]["ms_per_step"]["max"], eff, j["device"]])
fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)
with open(f"{out}/results.csv", "w") as f:
    f.write(",".join(cols) + "\n")
    for r in rows:
        f.write(",".join(fmt(v) if not isinstance(v, str) or "," not in v else f'"{v}"' for v in r) + "\n")
with open(f"{out}/results.md", "w") as f:
    f.write("| " + " | ".join(cols) + " |\n|" + "---|" * len(cols) + "\n")
    for r in rows:
        f.write("| " + " | ".join(fmt(v) for v in r) + " |\n")
print(open(f"{out}/results.md").read())
PY
echo "[scaling] $out/results.csv"
