#!/usr/bin/env bash
# The validation cases on the card, in one device call or a chain of them: each run of ngrid (fast
# CUDA build, no snapshots) with its probes.csv and summary.json kept under $OUT/valid_CASE_DP/,
# most important first, skipped when the time left would not cover it; a table last
# (jobs/card_session.sh). A run lives in the state folder (--state, default /tmp/ngrid-valid, which
# a warm device machine keeps between calls) and writes a checkpoint every --checkpoint-every
# simulated seconds and when the call's time runs out (timeout's SIGTERM); the next call with the
# same --runs goes on from it (ngrid run --restart: the probes continue, bit for bit the uninterrupted
# run on the CPU), so a run longer than one call (SPHERIC 2 at dp 0.007) takes two or three calls
# back to back. Each call copies what the runs have so far into $OUT; a finished run is not run again.
# Where the machine's python3 has numpy and matplotlib the comparison runs there too; otherwise back
# here, from the call's logs.tar.gz unpacked into RESULTS:
#   python3 validation/CASE/compare.py --run RESULTS/valid_CASE_DP/run --scene RESULTS/valid_CASE_DP/scene.toml \
#     --out RESULTS/valid_CASE_DP --dp DP
# (validation/README.md, "On the card"). A run's segments each leave their summary
# (summary.json the last, summary_until_T.json those before).
#   bash validation/run_on_card.sh [--budget SECONDS] [--runs "CASE DP END,..."] [--state DIR]
#                                  [--checkpoint-every S] [--dry-run]
# Carry .device and .stage (bench/gpu/pack_builds.sh). VALID_BACKEND (default cuda) runs them
# elsewhere (cpu: a rehearsal of the chain on the Debian machine).
set -u -o pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root" || exit 3
# shellcheck source-path=SCRIPTDIR/.. source=jobs/card_session.sh
source "$root/jobs/card_session.sh"

usage() {
  cat <<'EOF'
usage: validation/run_on_card.sh [options]
  --runs "SPECS"   the runs, "CASE DP END" comma-separated, most important first; CASE spheric2 or
                   still_water, DP the spacing (m), END the simulated time (s)
                   (default "spheric2 0.03 6.0,spheric2 0.02 6.0,spheric2 0.01 6.0,still_water 0.01 1.0")
  --no-compare     do not run the comparison on the machine, even where numpy and matplotlib are there
  --state DIR      where the runs live between calls (default /tmp/ngrid-valid; a warm machine keeps it)
  --checkpoint-every S   simulated seconds between checkpoints (default 0.25)
  --set KEY=VALUE  passed to every run (ngrid run --set; repeatable), e.g. --set 'run.neighbors="uniform"';
                   give the same in every call of a chain
  --scene-args "ARGS"  added to validation/spheric2/make_scene.py's arguments for SPHERIC 2's scene, e.g.
                   --scene-args "--walls mdbc" (the scene is written once, in the run's first call)
EOF
}

runs=${VALID:-spheric2 0.03 6.0,spheric2 0.02 6.0,spheric2 0.01 6.0,still_water 0.01 1.0}
compare=1
state=${VALID_STATE:-/tmp/ngrid-valid}
every=${VALID_CHECKPOINT_EVERY:-0.25}
backend=${VALID_BACKEND:-cuda}
sets=()
scene_args=()
card_options run_on_card.sh "$@"
set -- "${CARD_ARGS[@]+"${CARD_ARGS[@]}"}"
while [[ $# -gt 0 ]]; do
  case $1 in
    --no-compare) compare=0 ;;
    --runs)
      [[ $# -ge 2 && -n $2 ]] || card_usage_error "--runs needs a value"
      runs=$2
      shift ;;
    --state)
      [[ $# -ge 2 && -n $2 ]] || card_usage_error "--state needs a folder"
      state=$2
      shift ;;
    --checkpoint-every)
      [[ $# -ge 2 && $2 =~ ^[0-9]*\.?[0-9]+$ ]] || card_usage_error "--checkpoint-every needs a number of seconds"
      every=$2
      shift ;;
    --scene-args)
      [[ $# -ge 2 ]] || card_usage_error "--scene-args needs a value"
      read -ra scene_args <<<"$2"
      shift ;;
    --set)
      [[ $# -ge 2 && $2 == *=* ]] || card_usage_error "--set needs KEY=VALUE"
      sets+=(--set "$2")
      shift ;;
    *) card_usage_error "unknown argument '$1'" ;;
  esac
  shift
done
number='^[0-9]*\.?[0-9]+$'
IFS=, read -ra specs <<<"$runs"
for spec in "${specs[@]}"; do
  read -r case dp end extra <<<"$spec"
  [[ ($case == spheric2 || $case == still_water) && $dp =~ $number && $end =~ $number && -z ${extra:-} ]] ||
    card_usage_error "--runs: '$spec' is not \"CASE DP END\" (CASE spheric2 or still_water)"
done

card_start
card_builds
NG=$CARD_FAST/ngrid
O=$CARD_OUT
[[ $compare == 1 && $CARD_DRY == 0 ]] && ! python3 -c 'import numpy, matplotlib' 2>/dev/null && compare=0 &&
  card_note "no numpy or matplotlib here: compare back on the Debian machine (validation/README.md)"

# The run's status (its words joined by _) and simulated time from its summary.json ("none 0" without one).
runStatus() {
  python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(j.get("status","?").replace(" ","_"), j.get("simulated_time_s",0))' \
    "$1" 2>/dev/null || echo "none 0"
}

# validRun CASE DP END: ngrid's run in $state/valid_CASE_DP/run, begun or continued from its
# checkpoint, and what it has so far copied into $O/valid_CASE_DP (the layout validation/run.sh writes).
validRun() {
  local c=$1 dp=$2 end=$3
  local home=$state/valid_${c}_$dp dir=$O/valid_${c}_$dp
  local scene=$home/scene.toml run=$home/run
  local status=none simulated=0 restart=()
  if [[ $CARD_DRY == 1 ]]; then
    echo "[dry-run] mkdir -p $run; the scene into $scene (once${scene_args[*]:+: make_scene.py ${scene_args[*]}})"
  else
    mkdir -p "$run" "$dir/run" || { card_result "valid $c dp $dp" 3 "no state folder $home"; return; }
    if [[ ! -s $scene ]]; then
      if [[ $c == spheric2 ]]; then
        # One scene per dp: the pressure probes sit 1.5 h off the box's faces (make_scene.py says why).
        python3 validation/spheric2/make_scene.py --dp "$dp" "${scene_args[@]+"${scene_args[@]}"}" >"$scene" || { card_result "valid $c dp $dp" 4 "no scene"; return; }
      else
        cp "validation/$c/$c.toml" "$scene"
      fi
    fi
    read -r status simulated <<<"$(runStatus "$run/summary.json")"
  fi
  if [[ $status == completed ]] && awk -v t="$simulated" -v e="$end" 'BEGIN { exit !(t >= e - 1e-9) }'; then
    card_note "  $c dp $dp: finished in an earlier call (t = $simulated s)"
  else
    if [[ -f $run/checkpoint.h5 ]]; then
      restart=(--restart "$run/checkpoint.h5")
      [[ -f $run/summary.json ]] && mv "$run/summary.json" "$run/summary_until_$(printf '%.4f' "$simulated").json"
      card_note "  $c dp $dp: goes on from its checkpoint (t = $simulated s)"
    fi
    card_run "valid_${c}_$dp/run/ngrid.log" 600 "$NG" run "$scene" --backend "$backend" --quiet --out "$run" \
      "${restart[@]+"${restart[@]}"}" --set "physics.spacing=$dp" --set "run.end_time=$end" --set output.format=\"none\" \
      --set run.final_checkpoint=true --set "run.checkpoint_interval=$every" "${sets[@]+"${sets[@]}"}"
    local rc=$?
    ((rc == 124)) && card_note "  $c dp $dp: the call's time ran out; its checkpoint goes on in the next call"
    card_result "valid $c dp $dp" $rc
  fi
  if [[ $CARD_DRY == 0 ]]; then
    cp "$scene" "$dir/" && cp "$run"/probes.csv "$run"/summary*.json "$dir/run/" 2>/dev/null
    card_summarize run "  $c dp $dp" "$dir/run/summary.json"
    read -r status simulated <<<"$(runStatus "$run/summary.json")"
    [[ $status == completed ]] || return 0
  fi
  [[ $compare == 1 ]] || return 0
  card_run "valid_${c}_$dp/compare.log" 120 python3 "validation/$c/compare.py" --run "$dir/run" --scene "$dir/scene.toml" \
    --out "$dir" --dp "$dp" --command "ngrid run $scene (validation/run_on_card.sh)" \
    --engine "$("$NG" --version 2>/dev/null | head -1)"
  card_result "  compare $c dp $dp (1: a target missed)" $?
  card_quote "$dir/compare.log" '.' 3
}

if card_have "$NG" "validation runs"; then
  for spec in "${specs[@]}"; do
    read -r case dp end <<<"$spec"
    card_fits 40 "$case dp $dp to $end s" || break
    validRun "$case" "$dp" "$end"
  done
fi
card_end
