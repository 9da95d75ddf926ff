#!/usr/bin/env bash
# The scripts of a device call (bench/gpu/run_gpu_tests.sh, bench/gpu/run_bench.sh, bench/race/on_card.sh,
# bench/race/run_race.sh, validation/run_on_card.sh, jobs/card_session.sh) cannot run here (no
# GPU); what can is checked so that they do not rot: they parse, --help and bad arguments behave,
# a dry run prints the commands a call would run and writes nothing, and a real run with a stand-in
# ngrid writes its logs, its tar of logs and a table last, skips what the budget does not cover,
# and exits 1 when an item fails; a validation run chained over calls goes on from its checkpoint.
#   card_scripts.sh [REPO]
set -u -o pipefail
repo=$(cd "${1:-$(dirname "$0")/..}" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
scripts=(bench/gpu/run_gpu_tests.sh bench/gpu/run_bench.sh bench/race/run_race.sh validation/run_on_card.sh)

# They parse.
for s in "${scripts[@]}" jobs/card_session.sh; do
  bash -n "$repo/$s" || fail "$s does not parse"
done
python3 -c "import ast, sys; ast.parse(open(sys.argv[1]).read())" "$repo/jobs/card_summary.py" || fail "jobs/card_summary.py does not parse"
for s in bench/race/on_card.sh bench/race/stamp_commit.sh bench/race/search_codes.sh; do
  bash -n "$repo/$s" || fail "$s does not parse"
done
# on_card.sh's ncutime table: ncu's per-launch durations summed by kernel, units and namespaces read.
printf '%s\n' '"ID","Kernel Name","Metric Name","Metric Unit","Metric Value"' \
  '"0","void <unnamed>::interactListedFused<1, 0, 1>(ngrid::ConstStateView, Vec4 *)","gpu__time_duration.sum","usecond","1,500.0"' \
  '"1","void <unnamed>::interactListedFused<1, 0, 1>(ngrid::ConstStateView, Vec4 *)","gpu__time_duration.sum","msecond","0.5"' \
  '"2","fillCandidates(ngrid::ConstStateView)","gpu__time_duration.sum","nsecond","4000000"' >"$work/ncu.csv"
table=$(python3 "$repo/bench/race/kernel_times.py" "$work/ncu.csv" 10) || fail "kernel_times.py exits $?"
[[ $table == *"| interactListedFused | 2 | 2.000 | 0.2000 |"* && $table == *"| fillCandidates | 1 | 4.000 |"* ]] ||
  fail "kernel_times.py's table: $table"

# --help exits 0 and names the common options; a bad argument or budget exits 2 and writes nothing.
for s in "${scripts[@]}"; do
  out=$(OUT=$work/help bash "$repo/$s" --help 2>&1) || fail "$s --help exits $?"
  [[ $out == *--budget* && $out == *--dry-run* ]] || fail "$s --help lacks the common options: $out"
  OUT=$work/bad bash "$repo/$s" --no-such-option >"$work/bad.log" 2>&1
  rc=$?
  [[ $rc == 2 ]] || fail "$s --no-such-option exits $rc, not 2"
  grep -q "no-such-option" "$work/bad.log" || fail "$s: the error does not name the argument: $(cat "$work/bad.log")"
  OUT=$work/bad bash "$repo/$s" --budget soon >/dev/null 2>&1
  rc=$?
  [[ $rc == 2 ]] || fail "$s --budget soon exits $rc, not 2"
  [[ ! -e $work/bad ]] || fail "$s wrote $work/bad before refusing its arguments"
done
bash "$repo/bench/gpu/run_bench.sh" --dry-run warp_drive >/dev/null 2>&1
[[ $? == 2 ]] || fail "run_bench.sh accepted an unknown item"
bash "$repo/bench/race/run_race.sh" --dry-run --dps "fine" >/dev/null 2>&1
[[ $? == 2 ]] || fail "run_race.sh accepted a spacing that is not a number"
bash "$repo/bench/race/run_race.sh" --dry-run --codes "grid lammps" >/dev/null 2>&1
[[ $? == 2 ]] || fail "run_race.sh accepted an unknown code"
bash "$repo/validation/run_on_card.sh" --dry-run --runs "dam_break 0.01 1.0" >/dev/null 2>&1
[[ $? == 2 ]] || fail "run_on_card.sh accepted an unknown case"

# A dry run prints what a call would run, and writes nothing.
expectDry() {  # SCRIPT FRAGMENT... (after --)
  local s=$1 args=() out
  shift
  while [[ $1 != -- ]]; do args+=("$1"); shift; done
  shift
  out=$(OUT=$work/dry bash "$repo/$s" --dry-run "${args[@]+"${args[@]}"}" 2>&1) || fail "$s --dry-run exits $?"
  for f in "$@"; do [[ $out == *"$f"* ]] || fail "$s --dry-run: no \"$f\" in:"$'\n'"$out"; done
  [[ ! -e $work/dry ]] || fail "$s --dry-run wrote $work/dry"
}
# It builds a CUDA build that is missing (a clean clone, as in CI); one already built here (or
# packed into .stage) it uses as it is.
building=()
[[ -x $repo/build-cuda/ngrid || -f $repo/.stage/builds.tar.gz ]] || building=("bash jobs/build.sh build-cuda")
expectDry bench/gpu/run_gpu_tests.sh -- "ctest -L gpu" "build-cuda-repro OMP_NUM_THREADS=8 ctest" \
  "build-cuda OMP_NUM_THREADS=8 ctest" "${building[@]+"${building[@]}"}" "--gtest_filter=MpiGpu." "mpirun -np 2"
expectDry bench/gpu/run_bench.sh -- "ngrid bench --backend cuda --set physics.model=wcsph" "ngrid_gpu_steps" \
  "gpu.sort_rounds=8" "stencil.rx=2" "mpirun -np 2" "--sync-output" "ncu --launch-skip"
expectDry bench/gpu/run_bench.sh ranks -- "mpirun -np 1" "mpirun -np 2"
expectDry bench/race/run_race.sh -- "GenCase_linux64" "DualSPHysics5.4_linux64 -gpu" "-nsteps:1000 -cellmode:h" \
  "--neighbors grid" "--neighbors uniform" "grid_00068/log" "uniform_000428/log" "bench/race/table.py"
expectDry bench/race/run_race.sh --codes grid-direct --dps 0.002 --steps 7 -- "gpu.gather=\\\"direct\\\"" \
  "grid-direct_0002/log" "--steps 7"
expectDry validation/run_on_card.sh --runs "still_water 0.02 0.5" -- "valid_still_water_0.02/run" \
  "run.end_time=0.5" "physics.spacing=0.02" "still_water/compare.py"
expectDry validation/run_on_card.sh --runs "spheric2 0.02 0.5" --scene-args "--walls mdbc" -- \
  "make_scene.py --walls mdbc" "valid_spheric2_0.02/run"

# A stand-in ngrid: writes a summary.json into --out (exit FAKE_RC, default 0).
fake=$work/build-cuda
mkdir -p "$fake" "$work/build-cuda-repro"
# It also leaves a checkpoint.h5 and its arguments (args.log); FAKE_TIME sets its simulated time.
cat >"$fake/ngrid" <<'EOF'
#!/usr/bin/env bash
[[ ${1:-} == --version ]] && { echo "ngrid 0.0.0 (stand-in)"; exit 0; }
out= args="$*"
while [[ $# -gt 0 ]]; do [[ $1 == --out ]] && out=$2; shift; done
if [[ -n $out ]]; then
  mkdir -p "$out"
  echo "$args" >>"$out/args.log"
  : >"$out/checkpoint.h5"
  cat >"$out/summary.json" <<JSON
{"particles": 100, "fluid_particles": 80, "boundary_particles": 20, "steps": 10, "simulated_time_s": ${FAKE_TIME:-0.01},
 "ms_per_step": {"total": 1.5, "maintenance": 0.5, "interaction": 1.0}, "wall_time_s": 0.2, "bytes_per_particle": 88,
 "grid": {"dims": [5, 5, 4]}, "series": [{"recall": 0.995}], "status": "completed", "neighbors": "ngrid"}
JSON
fi
echo "stand-in ngrid ran"
exit "${FAKE_RC:-0}"
EOF
cp "$fake/ngrid" "$work/build-cuda-repro/ngrid"
chmod +x "$fake/ngrid" "$work/build-cuda-repro/ngrid"
export NGRID_FAST_BUILD=$fake NGRID_REPRO_BUILD=$work/build-cuda-repro

# The race with ngrid alone (NGRID, OUTDIR as bench/race/on_card.sh passes them): the files where
# table.py reads them, the table last.
# A skin code and an order code too: table.py once dropped a code with a dot in it (gridl-0.05).
NGRID=$fake/ngrid bash "$repo/bench/race/run_race.sh" "$work/race" --codes "grid uniform gridl-0.05 grido-close" --dps 0.0068 \
  --steps 10 --budget 120 >"$work/race.log" 2>&1
rc=$?
[[ $rc == 0 ]] || fail "run_race.sh with a stand-in exits $rc: $(tail -20 "$work/race.log")"
for f in grid_00068/summary.json uniform_00068/summary.json grid_00068/log summary.txt logs.tar.gz table.md; do
  [[ -e $work/race/$f ]] || fail "run_race.sh left no $f"
done
grep -q 'uniform_00068/log' <<<"$(tar -tzf "$work/race/logs.tar.gz")" || fail "logs.tar.gz lacks the runs' logs"
grep -q 'ngrid uniform at dp 0.0068: ok' "$work/race.log" || fail "the table lacks the comparator's run: $(cat "$work/race.log")"
grep -q '100 particles (80 fluid, 20 boundary), 10 steps' "$work/race.log" || fail "the table lacks the run's summary line"
grep -q '| 0.0068 | ngrid, comparator (cell list) |' "$work/race/table.md" || fail "the table lacks the comparator: $(cat "$work/race/table.md")"
grep -q '| 0.0068 | ngrid, exact grid, pair list skin 0.05 |' "$work/race/table.md" ||
  fail "the table lacks the skin code's row: $(cat "$work/race/table.md")"
grep -q 'grid.list_close_first=true' "$work/race/grido-close_00068/args.log" ||
  fail "grido-close did not pass grid.list_close_first=true: $(cat "$work/race/grido-close_00068/args.log")"
[[ $(tail -1 "$work/race.log") == "  | 0.0068 | ngrid, exact grid, pair list with its close candidates first |"* ]] ||
  fail "the race table is not last: $(tail -3 "$work/race.log")"

# A validation run longer than a call: the second call goes on from the first's checkpoint (and
# keeps the first's summary), a finished run is not run again, and each call copies the results.
st=$work/state
runs=(--runs "still_water 0.02 0.5" --state "$st" --no-compare --budget 120)
OUT=$work/v1 bash "$repo/validation/run_on_card.sh" "${runs[@]}" >"$work/v1.log" 2>&1 || fail "run_on_card.sh, call 1: $(cat "$work/v1.log")"
OUT=$work/v2 FAKE_TIME=0.5 bash "$repo/validation/run_on_card.sh" "${runs[@]}" >"$work/v2.log" 2>&1 || fail "run_on_card.sh, call 2: $(cat "$work/v2.log")"
OUT=$work/v3 FAKE_TIME=0.5 bash "$repo/validation/run_on_card.sh" "${runs[@]}" >"$work/v3.log" 2>&1 || fail "run_on_card.sh, call 3: $(cat "$work/v3.log")"
a=$st/valid_still_water_0.02/run/args.log
[[ $(wc -l <"$a") == 2 ]] || fail "the chained run ran $(wc -l <"$a") times in three calls, not 2: $(cat "$a")"
[[ $(sed -n 1p "$a") != *--restart* ]] || fail "call 1 restarted from nothing: $(sed -n 1p "$a")"
[[ $(sed -n 2p "$a") == *"--restart $st/valid_still_water_0.02/run/checkpoint.h5"* ]] || fail "call 2 did not go on: $(sed -n 2p "$a")"
[[ $(sed -n 2p "$a") == *"run.checkpoint_interval=0.25"* ]] || fail "no checkpoints asked: $(sed -n 2p "$a")"
grep -q 'goes on from its checkpoint (t = 0.01 s)' "$work/v2.log" || fail "call 2 does not say it goes on: $(cat "$work/v2.log")"
grep -q 'finished in an earlier call' "$work/v3.log" || fail "call 3 does not say the run is finished: $(cat "$work/v3.log")"
for f in v2/valid_still_water_0.02/run/summary_until_0.0100.json v2/valid_still_water_0.02/run/summary.json \
  v3/valid_still_water_0.02/run/summary.json v3/valid_still_water_0.02/scene.toml; do
  [[ -e $work/$f ]] || fail "run_on_card.sh left no $f"
done

# SPHERIC 2's scene takes --scene-args (python3 with tomllib writes it; the stand-in runs it).
OUT=$work/v4 bash "$repo/validation/run_on_card.sh" --runs "spheric2 0.04 0.1" --state "$work/state4" --no-compare \
  --budget 120 --scene-args "--walls mdbc" >"$work/v4.log" 2>&1 || fail "run_on_card.sh --scene-args: $(cat "$work/v4.log")"
grep -q '^model = "mdbc"' "$work/v4/valid_spheric2_0.04/scene.toml" ||
  fail "--scene-args \"--walls mdbc\" did not reach the scene: $(head -20 "$work/v4/valid_spheric2_0.04/scene.toml")"

# A failing item: exit 1, the failure in the table; an item the budget does not cover is skipped.
OUT=$work/failing FAKE_RC=3 bash "$repo/bench/gpu/run_bench.sh" --budget 100 snapshots tables >"$work/failing.log" 2>&1
rc=$?
[[ $rc == 1 ]] || fail "run_bench.sh with a failing ngrid exits $rc, not 1"
grep -q 'HDF5 snapshots written in the background: FAILED (rc 3)' "$work/failing.log" || fail "no failure in: $(cat "$work/failing.log")"
grep -q 'skipped (Tables 1 and 2)' "$work/failing.log" || fail "the tables were not skipped on a 100 s budget"

if [[ $fails -gt 0 ]]; then
  echo "card scripts: $fails check(s) failed"
  exit 1
fi
echo "card scripts: parse, arguments, dry runs and a stand-in run checked"
