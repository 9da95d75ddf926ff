#!/usr/bin/env bash
# ngrid's measurements on the card, in one device call, with the fast CUDA build: the items below
# in the order given (default: all, most wanted first), each skipped when the time left would not
# cover it. Logs, JSON and Markdown tables under $OUT, a table last (jobs/card_session.sh); what
# they measured goes into bench/gpu/README.md and bench/README.md.
#   bash bench/gpu/run_bench.sh [--budget SECONDS] [--dry-run] [ITEM ...]
# Carry .device and .stage (bench/gpu/pack_builds.sh), or pass --build.
set -u -o pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$root" || exit 3
# shellcheck source-path=SCRIPTDIR/../.. source=jobs/card_session.sh
source "$root/jobs/card_session.sh"

ALL_ITEMS="wcsph tables sort_rounds stencils ranks gathers largest snapshots ncu"
usage() {
  cat <<EOF
usage: bench/gpu/run_bench.sh [options] [ITEM ...]
Items (default: $ALL_ITEMS):
  wcsph        ngrid bench of the WCSPH dam break at 1M (ngrid beside the comparator), ngrid_gpu_steps --model wcsph
  tables       ngrid bench, the paper's Tables 1 and 2 (Mueller), 1k to 16M particles (64M when time allows)
  sort_rounds  the line sorts' transposition rounds 0, 4, 8 at 1M (maintenance ms)
  stencils     ngrid bench at 1M with the stencils 4,3,4 3,3,4 2,2,4, with recall
  ranks        ngrid run of 1 and of 2 ranks on the one card (300 steps at dp 5 mm)
  gathers      ngrid_gpu_steps at 1M with each gather kernel, the comparator, stencil 2,2,4; 4M to 64M
  largest      ngrid_gpu_steps at the largest size the card holds (BIG=N overrides)
  snapshots    HDF5 snapshots written in the background, then with --sync-output (snapshot_writes)
  ncu          an ncu listing of 40 kernels of an evolving 1M step
EOF
}

card_options run_bench.sh "$@"
items=("${CARD_ARGS[@]+"${CARD_ARGS[@]}"}")
[[ ${#items[@]} -gt 0 ]] || read -ra items <<<"$ALL_ITEMS"
for i in "${items[@]}"; do
  [[ " $ALL_ITEMS " == *" $i "* ]] || card_usage_error "unknown item '$i' (items: $ALL_ITEMS)"
done
card_start
card_builds
NG=$CARD_FAST/ngrid
STEPS=$CARD_FAST/bench/ngrid_gpu_steps
O=$CARD_OUT

bench_rows() { card_quote "$1" '^\| [0-9]' "${2:-12}"; }

item_wcsph() {
  card_have "$NG" "wcsph bench" || return
  if card_fits 90 "wcsph bench"; then
    card_run bench_wcsph.log 150 "$NG" bench --backend cuda --set physics.model=wcsph --sizes 1048576 --steps 30 \
      --warmup 10 --no-accuracy --json "$O/bench_wcsph.json" --markdown "$O/bench_wcsph.md"
    card_result "ngrid bench, WCSPH dam break at 1M" $?
    bench_rows "$O/bench_wcsph.md" 3
  fi
  if card_have "$STEPS" "gpu_steps wcsph" && card_fits 40 "gpu_steps wcsph"; then
    card_run gpu_steps_wcsph.log 60 "$STEPS" --model wcsph --sizes 1048576 --steps 30
    card_result "ngrid_gpu_steps --model wcsph, 1M" $?
    card_quote "$O/gpu_steps_wcsph.log" '^\| (ngrid|uniform)' 4
  fi
}

item_tables() {
  card_have "$NG" "tables" && card_fits 150 "Tables 1 and 2" || return
  local sizes=(1024 4096 16384 65536 262144 1048576 4194304 16777216)
  (($(card_left) > 330)) && sizes+=(67108864)
  card_run bench_cuda.log 300 "$NG" bench --backend cuda --sizes "${sizes[@]}" \
    --accuracy-sizes 1024 16384 262144 1048576 --steps 30 --warmup 10 --json "$O/bench_cuda.json" --markdown "$O/bench_cuda.md"
  card_result "ngrid bench --backend cuda, Tables 1 and 2" $?
  bench_rows "$O/bench_cuda.md" 16
}

item_sort_rounds() {
  card_have "$NG" "sort rounds" && card_fits 60 "sort rounds" || return
  local r ms best=none bestMs=1e9
  for r in 0 4 8; do
    card_run "sort_$r.log" 60 "$NG" bench --backend cuda --sizes 1048576 --no-accuracy --set gpu.sort_rounds=$r \
      --steps 30 --warmup 10 --json "$O/sort_$r.json"
    card_result "line sorts with $r transposition rounds" $?
    [[ $CARD_DRY == 1 ]] && continue
    ms=$(python3 "$root/jobs/card_summary.py" maintenance "$O/sort_$r.json")
    card_note "  ngrid maintenance $ms ms (1M, dam break)"
    if awk -v a="$ms" -v b="$bestMs" 'BEGIN { exit !(a + 0 < b + 0) }'; then best=$r bestMs=$ms; fi
  done
  [[ $CARD_DRY == 1 ]] || card_note "fewest maintenance ms with gpu.sort_rounds=$best (the other items keep the scene's)"
}

item_stencils() {
  card_have "$NG" "stencils" || return
  local st rx ry rz
  for st in 4,3,4 3,3,4 2,2,4; do
    card_fits 45 "stencil $st" || continue
    IFS=, read -r rx ry rz <<<"$st"
    card_run "sweep_$st.log" 60 "$NG" bench --backend cuda --sizes 1048576 --accuracy-sizes 1048576 --steps 30 \
      --warmup 10 --set stencil.rx="$rx" --set stencil.ry="$ry" --set stencil.rz="$rz" \
      --json "$O/sweep_$st.json" --markdown "$O/sweep_$st.md"
    card_result "ngrid bench, stencil $st" $?
    bench_rows "$O/sweep_$st.md" 4
  done
}

item_ranks() {
  card_have "$NG" "ranks" || return
  local p
  for p in 1 2; do
    card_fits 35 "run of $p rank(s)" || continue
    card_run "run$p.log" 60 mpirun -np "$p" --oversubscribe "$NG" run --backend cuda --quiet --out "$O/run$p" \
      --min-layers 8 --set physics.spacing=0.005 --set run.output_interval=0 --set output.format=none \
      --set run.checkpoint_interval=0 --steps 300
    card_result "ngrid run, $p rank(s) on the card" $?
    card_summarize run "  $p rank(s)" "$O/run$p/summary.json" --distribution
  done
}

item_gathers() {
  card_have "$STEPS" "gathers" || return
  local g
  for g in tiled tiled1 tiled4 direct; do
    card_fits 30 "gather $g" || continue
    card_run "steps_$g.log" 120 "$STEPS" --sizes 1048576 --gather "$g" --steps 30 --warmup 10
    card_result "ngrid_gpu_steps 1M, gather $g" $?
    card_quote "$O/steps_$g.log" '^\| ngrid' 2
  done
  if card_fits 30 "comparator steps"; then
    card_run steps_uniform.log 120 "$STEPS" --sizes 1048576 --uniform --ngrid-off --steps 30 --warmup 10
    card_result "ngrid_gpu_steps 1M, the comparator" $?
    card_quote "$O/steps_uniform.log" '^\| uniform' 2
  fi
  for g in tiled direct; do
    card_fits 30 "gather $g, stencil 2,2,4" || continue
    card_run "steps_${g}_224.log" 120 "$STEPS" --sizes 1048576 --gather "$g" --stencil 2,2,4 --steps 30 --warmup 10
    card_result "ngrid_gpu_steps 1M, gather $g, stencil 2,2,4" $?
    card_quote "$O/steps_${g}_224.log" '^\| ngrid' 2
  done
  if card_fits 120 "steps 4M to 64M"; then
    card_run steps_large.log 200 "$STEPS" --sizes 4194304,16777216,67108864 --steps 20 --warmup 5 --uniform
    card_result "ngrid_gpu_steps 4M, 16M, 64M" $?
    card_quote "$O/steps_large.log" '^\| (ngrid|uniform)' 6
  fi
}

item_largest() {
  card_have "$STEPS" "largest" && card_fits 100 "largest N" || return
  local big
  # The particle code's id range (kernels/particle_code.hpp: 2^30 cells) caps N (an H200 held 1.5 times that).
  big=${BIG:-1073741824}
  card_run steps_big.log 300 "$STEPS" --sizes "$big" --steps 3 --warmup 1
  card_result "ngrid_gpu_steps at $big particles" $?
  card_quote "$O/steps_big.log" '^\| (ngrid|uniform)|rror' 3
}

item_snapshots() {
  card_have "$NG" "snapshots" || return
  local m extra how
  for m in background sync; do
    card_fits 45 "snapshots, $m" || continue
    extra=()
    how="in the background"
    [[ $m == sync ]] && extra=(--sync-output) how="by the run"
    card_run "snapshots_$m.log" 60 "$NG" run --backend cuda --quiet --out "$O/snapshots_$m" --set physics.spacing=0.004 \
      --set run.end_time=0.1 --set run.output_interval=0.01 --set output.format=hdf5 --set run.checkpoint_interval=0 \
      "${extra[@]+"${extra[@]}"}"
    card_result "HDF5 snapshots written $how" $?
    card_summarize run "  $m" "$O/snapshots_$m/summary.json" --snapshots
    [[ $CARD_DRY == 1 ]] || rm -f "$O/snapshots_$m"/*.h5
  done
}

item_ncu() {
  card_have "$NG" "ncu" && card_fits 60 "ncu" || return
  command -v ncu >/dev/null || [[ $CARD_DRY == 1 ]] || { card_note "skipped (ncu): no ncu here"; return; }
  card_run ncu.csv 120 ncu --launch-skip 300 --launch-count 40 --csv --print-units base \
    --metrics gpu__time_duration.sum,dram__bytes_read.sum,dram__bytes_write.sum,sm__throughput.avg.pct_of_peak_sustained_elapsed \
    "$NG" bench --backend cuda --sizes 1048576 --no-accuracy --steps 10 --warmup 30
  card_result "ncu listing of a 1M step" $?
  card_summarize ncu "$O/ncu.csv"
}

for i in "${items[@]}"; do "item_$i"; done
card_end
