#!/usr/bin/env bash
# One DualSPHysics 5.4 run of SPHERIC 2 on the card (make_case.py's case), turned into ngrid's run files.
#
#   bash validation/spheric2/dsph/run_case.sh DP WALL END OUTDIR [SECONDS]
#
# DP the spacing (m), WALL dbc or mdbc (mDBC's wall normals added to GenCase's case by add_normals.py:
# the peer's GenCase 5.0 cannot write them where DualSPHysics 5.4 reads them), END the simulated time (s), SECONDS the wall-clock limit of
# the run (default 540). Needs the peer's binaries: PEER (default .peer, a copy of ../shared/peer) holds
# bin/DualSPHysics5.4_linux64.gz and bin/GenCase_linux64.gz. Writes OUTDIR/case/ (the definition, GenCase's
# and DualSPHysics' logs, Run.out, the gauges' CSVs) and OUTDIR/run/ (probes.csv, probes_near.csv,
# summary.json: compare.py's inputs). Exit 0 when the run finished and its files were written, 2 on
# bad arguments, 3 when a tool failed or the limit stopped the run (whatever the gauges had written
# by then is converted all the same). DSPH_DEVICE=-cpu runs it on the CPU (a local smoke test).
# DSPH_DDT=3 writes DensityDT 3 (Fourtakas full, ngrid's "fourtakas_full"); default 2. DSPH_LAYERS=N lays
# the walls N layers deep (make_case.py --layers; default 3).
set -u
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)
here="$root/validation/spheric2/dsph"
usage() { echo "usage: bash validation/spheric2/dsph/run_case.sh DP dbc|mdbc END OUTDIR [SECONDS]" >&2; exit 2; }
[[ $# -ge 4 ]] || usage
dp=$1 wall=$2 end=$3 out=$4 limit=${5:-540}
[[ $wall == dbc || $wall == mdbc ]] || { echo "run_case.sh: WALL must be dbc or mdbc, got '$wall'" >&2; exit 2; }
peer=${PEER:-$root/.peer}
for f in DualSPHysics5.4_linux64 GenCase_linux64; do
  [[ -s $peer/bin/$f.gz ]] || { echo "run_case.sh: no $peer/bin/$f.gz (copy ../shared/peer to .peer and carry it)" >&2; exit 2; }
done
mkdir -p "$out/case" "$out/bin" || exit 3
out=$(cd "$out" && pwd)
for f in DualSPHysics5.4_linux64 GenCase_linux64; do
  gzip -dc "$peer/bin/$f.gz" >"$out/bin/$f" && chmod +x "$out/bin/$f" || exit 3
done
c=$out/case
python3 "$here/make_case.py" --dp "$dp" --wall "$wall" --end "$end" --out "$c/S2_Def.xml" --ddt "${DSPH_DDT:-2}" \
  ${DSPH_LAYERS:+--layers "$DSPH_LAYERS"} \
  --probes-json "$c/probes.json" || exit 2
t0=$(date +%s)
(cd "$c" && "$out/bin/GenCase_linux64" S2_Def data/S2 -save:-vtkcells >gencase.log 2>&1) ||
  { echo "run_case.sh: GenCase failed (tail of $c/gencase.log):" >&2; tail -5 "$c/gencase.log" >&2; exit 3; }
if [[ $wall == mdbc ]]; then
  python3 "$here/add_normals.py" "$c/data/S2.bi4" --probes-json "$c/probes.json" >"$c/normals.log" 2>&1 ||
    { echo "run_case.sh: add_normals.py failed:" >&2; cat "$c/normals.log" >&2; exit 3; }
fi
t1=$(date +%s)
rc=0
# -cellmode:h: DualSPHysics' fastest cells (the race's); -sv:none: no particle files, the gauges write
# their own CSVs; the limit stops a run that would outlast the call (its gauges so far are kept).
(cd "$c" && CUDA_MODULE_LOADING=EAGER timeout "$limit" "$out/bin/DualSPHysics5.4_linux64" ${DSPH_DEVICE:--gpu} -cellmode:h \
   data/S2 data -sv:none -svres:0 >dsph.log 2>&1) || rc=3
t2=$(date +%s)
python3 "$here/gauges_to_probes.py" --dsph-out "$c/data" --probes-json "$c/probes.json" --out "$out/run" \
  --device "$(nvidia-smi --query-gpu=name --format=csv,noheader 2>/dev/null | head -1)" \
  --command "bash validation/spheric2/dsph/run_case.sh $dp $wall $end OUTDIR $limit" || rc=3
cp "$c/data/Run.out" "$c/Run.out" 2>/dev/null
echo "run_case.sh: dp $dp $wall to $end s: GenCase $((t1 - t0)) s, DualSPHysics $((t2 - t1)) s, rc $rc"
rm -rf "$out/bin" "$c/data"/*.bi4 "$c/data"/*.vtk
exit $rc
