#!/usr/bin/env bash
# The race on the card, in one device call: DualSPHysics 5.4 and ngrid back to back on DualSPHysics'
# own dam break, the same number of steps at each spacing, every code's own log kept
# (bench/race/README.md). Each run is skipped when the time left would not cover it; the race
# table (bench/race/table.py) is printed last with the call's table (jobs/card_session.sh).
#
#   bash bench/race/run_race.sh [OUTDIR] [--budget SECONDS] [--dps "DP ..."] [--steps N]
#                               [--codes "CODE ..."] [--codes-fine "CODE ..."] [--dsph-opts "OPTIONS"] [--dry-run]
#
# Needs: the DualSPHysics binary, GenCase and the cases in .peer/ (a copy of ../shared/peer/), the
# dp 0.002 case in bench/race/cases/, and ngrid built with CUDA (NGRID, else the fast build of
# .stage/builds.dirs, bench/gpu/pack_builds.sh). The environment's DPS, NSTEPS, CODES, CODES_FINE,
# DSPH_OPTS and DRY=1 are the options' defaults. Writes OUTDIR/<code>_<dp without the dot>/ (ngrid:
# summary.json and log; DualSPHysics: Run.out, gencase.log and log), OUTDIR/table.md and
# OUTDIR/logs.tar.gz.
set -u -o pipefail
export LC_ALL=C
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cd "$root" || exit 3
# shellcheck source-path=SCRIPTDIR/../.. source=jobs/card_session.sh
source "$root/jobs/card_session.sh"
# shellcheck source=bench/race/search_codes.sh
source "$root/bench/race/search_codes.sh"

# grid-X: the exact grid with gpu.gather = X (grid-direct a thread per cell, grid-tiled4 warps of a row,
# grid-tiled1 row warps with queues of 16 and 32; grid: warps of 8 cells of 4 rows).
CODES_KNOWN="dsph grid grid-direct grid-tiled1 grid-tiled4 gridk-queued gridk-flat gridw-fused gridw-prefetch gridw-plain stencil uniform"
usage() {
  cat <<EOF
usage: bench/race/run_race.sh [OUTDIR] [options]
  OUTDIR              where the runs go (default: --out, \$OUT, /tmp/ngrid-out)
  --dps "DP ..."      the spacings (default "0.0068 0.00428")
  --steps N           steps of every run (default 1000)
  --codes "CODE ..."  of $CODES_KNOWN (default "dsph grid uniform"; grid-X is the exact
                      grid with gpu.gather = X, gridk-X with gpu.exact_kernel = X,
                      gridl-X with grid.list_skin = X (any skin), gridw-X with
                      gpu.list_walk = X, gridb-warp / gridb-thread with gpu.list_build,
                      grido-search / grido-close with grid.list_close_first false / true,
                      gridi-X with grid.list_inner_skin = X)
  --codes-fine "..."  the codes at dp < 0.004 (default: --codes)
  --dsph-opts "OPTS"  DualSPHysics' options (default "-cellmode:h", its fastest)
EOF
}

dps=${DPS:-0.0068 0.00428}
nsteps=${NSTEPS:-1000}
codes=${CODES:-dsph grid uniform}
codesFine=${CODES_FINE:-}
dsphOpts=${DSPH_OPTS:--cellmode:h}
outdir=
[[ ${DRY:-0} == 1 ]] && set -- --dry-run "$@"
card_options run_race.sh "$@"
set -- "${CARD_ARGS[@]+"${CARD_ARGS[@]}"}"
while [[ $# -gt 0 ]]; do
  case $1 in
    --dps|--steps|--codes|--codes-fine|--dsph-opts)
      [[ $# -ge 2 && -n $2 ]] || card_usage_error "$1 needs a value"
      case $1 in
        --dps) dps=$2 ;;
        --steps) nsteps=$2 ;;
        --codes) codes=$2 ;;
        --codes-fine) codesFine=$2 ;;
        --dsph-opts) dsphOpts=$2 ;;
      esac
      shift ;;
    -*) card_usage_error "unknown argument '$1'" ;;
    *) [[ -z $outdir ]] || card_usage_error "one OUTDIR only, got '$outdir' and '$1'"
       outdir=$1 ;;
  esac
  shift
done
[[ $nsteps =~ ^[0-9]+$ && $nsteps -gt 0 ]] || card_usage_error "--steps '$nsteps': not a positive count"
for dp in $dps; do
  [[ $dp =~ ^0\.[0-9]+$ ]] || card_usage_error "--dps: '$dp' is not a spacing in m below 1 (0.00428)"
done
[[ -n $codesFine ]] || codesFine=$codes
for code in $codes $codesFine; do
  [[ " $CODES_KNOWN " == *" $code "* || $code =~ ^grid[li]-[0-9]+(\.[0-9]+)?$ || $code =~ ^gridb-(warp|thread)$ || $code =~ ^grido-(search|close)$ ]] ||
    card_usage_error "--codes: unknown code '$code' (of $CODES_KNOWN, gridl-SKIN, gridi-SKIN, gridb-warp, gridb-thread, grido-search, grido-close)"
done
if [[ -n $outdir ]]; then
  [[ $CARD_DRY == 1 ]] || { mkdir -p "$outdir" && outdir=$(cd "$outdir" && pwd); } || exit 3
  CARD_OUT=$outdir
fi

card_start
if [[ -n ${NGRID:-} ]]; then
  NG=$NGRID
else
  card_builds
  NG=$CARD_FAST/ngrid
fi
O=$CARD_OUT
peer=$root/.peer
tag() { echo "${1//./}"; }  # 0.00428 -> 000428

# DualSPHysics and GenCase, unpacked once.
bin=$O/.bin
if [[ " $codes $codesFine " == *" dsph "* ]] && card_have "$peer/bin/DualSPHysics5.4_linux64.gz" "DualSPHysics"; then
  if [[ $CARD_DRY == 1 ]]; then
    echo "[dry-run] gzip -dc $peer/bin/{DualSPHysics5.4_linux64,GenCase_linux64}.gz into $bin/"
  else
    mkdir -p "$bin"
    for f in DualSPHysics5.4_linux64 GenCase_linux64; do
      if ! { gzip -dc "$peer/bin/$f.gz" >"$bin/$f" && chmod +x "$bin/$f"; }; then
        card_result "unpack $f" 1
        codes=${codes//dsph/} codesFine=${codesFine//dsph/}
      fi
    done
  fi
else
  codes=${codes//dsph/} codesFine=${codesFine//dsph/}
fi

for dp in $dps; do
  t=$(tag "$dp")
  caseXml=$peer/cases/DamBreak_dp${dp#0.}_Def.xml
  [[ -f $caseXml ]] || caseXml=$root/bench/race/cases/DamBreak_dp${dp#0.}_Def.xml
  runCodes=$codes
  awk -v d="$dp" 'BEGIN { exit !(d < 0.004) }' && runCodes=$codesFine
  for code in $runCodes; do
    card_fits 40 "$code at dp $dp" || continue
    dir=$O/${code}_$t
    [[ $CARD_DRY == 1 ]] || { rm -rf "$dir" && mkdir -p "$dir"; }
    case $code in
      dsph)
        card_have "$caseXml" "DualSPHysics at dp $dp" || continue
        [[ $CARD_DRY == 1 ]] || cp "$caseXml" "$dir/case_Def.xml"
        card_run "${code}_$t/gencase.log" 120 "$bin/GenCase_linux64" "$dir/case_Def" "$dir/case" -save:-vtkcells
        rc=$?
        card_result "GenCase at dp $dp" $rc
        [[ $rc == 0 ]] || continue
        # shellcheck disable=SC2086  # the options are words
        card_run "${code}_$t/log" 300 env CUDA_MODULE_LOADING=EAGER "$bin/DualSPHysics5.4_linux64" -gpu "$dir/case" "$dir" \
          -dirdataout data -sv:none -svres:0 -nsteps:"$nsteps" $dsphOpts
        card_result "DualSPHysics $dsphOpts at dp $dp" $?
        [[ $CARD_DRY == 1 ]] || rm -f "$dir/case.bi4"
        ;;
      *)
        searchArgs "$code"
        # 90 s: a run of NSTEPS takes under 20 s at 1.2M particles; a hung kernel costs no more.
        card_run "${code}_$t/log" 90 "$NG" run "$root/scenes/dsph_dambreak.toml" \
          --set physics.spacing="$dp" --steps "$nsteps" --backend cuda "${SEARCH_ARGS[@]}" --out "$dir" --quiet
        card_result "ngrid $code at dp $dp" $?
        card_summarize run "  $code dp $dp" "$dir/summary.json"
        ;;
    esac
  done
done
[[ $CARD_DRY == 1 ]] || rm -rf "$bin"

# The race table from the codes' own logs.
if [[ $CARD_DRY == 1 ]]; then
  echo "[dry-run] python3 bench/race/table.py $O > $O/table.md"
else
  python3 "$root/bench/race/table.py" "$O" >"$O/table.md" 2>&1
  card_quote "$O/table.md" '.' 40
fi
card_end
