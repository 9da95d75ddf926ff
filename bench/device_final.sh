#!/bin/bash
# One device call for the release numbers: GPU tests of the fast and the reproducible build, the
# 2-ranks-on-one-GPU invariance test, `ngrid bench --backend cuda`, and 1 against 2 ranks on the
# card with the MPI transport. Logs under $OUT, a summary printed last. From the project root, after
# `source .device/setup.sh`, carrying .device, build-h100/ngrid, build-h100/tests/gpu,
# build-h100/tests/ngrid_mpi_tests, build-h100-repro/tests/gpu, build-h100-repro/tests/ngrid_mpi_tests.
# Modes: (none) everything; quick: tests + 4 sizes; mini: the 2-rank test + 1M; bench: no tests, every size.
set -u -o pipefail
O=${OUT:-/tmp/ngrid-out}
mkdir -p "$O"
S=$O/summary.txt
: >"$S"
nvidia-smi --query-gpu=name,memory.total,clocks.sm,clocks.max.sm --format=csv >>"$S" 2>&1
for b in build-h100 build-h100-repro; do
  [[ ${1:-} == bench ]] && break
  [[ ${1:-} == mini ]] || (cd $b/tests/gpu && timeout 150 ctest -L gpu --timeout 120) >"$O/ctest_${b#build-}.log" 2>&1
  echo "ctest -L gpu in $b: rc=$? $(grep -E 'tests passed|tests failed' "$O/ctest_${b#build-}.log")" >>"$S"
  timeout 120 mpirun -np 2 --oversubscribe $b/tests/ngrid_mpi_tests --gtest_filter='MpiGpu.*' >"$O/mpigpu_${b#build-}.log" 2>&1
  echo "2 ranks on one GPU ($b): rc=$? $(grep -E '^\[  (PASSED|FAILED) ' "$O/mpigpu_${b#build-}.log" | head -2 | tr '\n' ' ')" >>"$S"
done
sizes=(1024 4096 16384 65536 262144 1048576 4194304 16777216 67108864); acc=(1024 4096 16384 65536 262144 1048576)
[[ ${1:-} == quick ]] && sizes=(16384 262144 1048576 4194304) && acc=(262144)
[[ ${1:-} == mini ]] && sizes=(1048576) && acc=(65536)
timeout 420 build-h100/ngrid bench --backend cuda --sizes "${sizes[@]}" \
  --accuracy-sizes "${acc[@]}" --steps 30 --warmup 10 --json "$O/bench_cuda.json" \
  --markdown "$O/bench_cuda.md" >"$O/bench.log" 2>&1
echo "ngrid bench --backend cuda: rc=$?" >>"$S"
for p in 1 2; do
  timeout 60 mpirun -np $p --oversubscribe build-h100/ngrid run --backend cuda --quiet --out "$O/run$p" \
    --min-layers 8 --set physics.spacing=0.005 --set run.output_interval=0 --set output.format=none \
    --set run.checkpoint_interval=0 --steps 300 >"$O/run$p.log" 2>&1
  echo "ngrid run, $p rank(s) on the GPU: rc=$?" >>"$S"
  cp "$O/run$p/summary.json" "$O/run${p}_summary.json" 2>/dev/null
done
python3 - "$O" >>"$S" 2>&1 <<'PY'
import json, sys
o = sys.argv[1]
for p in (1, 2):
    try:
        j = json.load(open(f"{o}/run{p}_summary.json"))
    except Exception as e:
        print(f"run{p}: {e}"); continue
    m = j["ms_per_step"]; d = j.get("distribution", {})
    print(f"run {p} rank(s): {j['particles']} particles, grid {j['grid']['dims']}, ms/step maint {m['maintenance']:.3f} "
          f"density {m['density']:.3f} forces {m['forces']:.3f} total {m['total']:.3f}; distribution {json.dumps(d)[:600]}")
PY
cat "$O/bench_cuda.md" >>"$S" 2>/dev/null
cat "$S"
