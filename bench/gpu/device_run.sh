#!/bin/bash
# One device call: the gpu tests of both builds, then the stage timings. Logs under $OUT, a short
# summary printed last. Run from the project root after `source .device/setup.sh`, carrying
# .device, build-h100/tests/gpu, build-h100-repro/tests/gpu and build-h100/ngrid.
#   bash bench/gpu/device_run.sh [tests|bench|all|final] [large sizes for ngrid_gpu_steps, e.g. 536870912]
set -u -o pipefail
what=${1:-all}
big=${2:-}
O=${OUT:-/tmp/ngrid-out}
mkdir -p "$O"
S=$O/summary.txt
: >"$S"
{ nvidia-smi --query-gpu=name,memory.total,clocks.sm,clocks.max.sm,clocks.mem,power.draw --format=csv;
  ldd build-h100/ngrid | grep -E "toml|not found"; } >>"$S" 2>&1
if [[ $what == tests || $what == all || $what == final ]]; then
  for b in build-h100 build-h100-repro; do
    (cd $b/tests/gpu && timeout 400 ctest -L gpu --output-on-failure --timeout 300) >"$O/ctest_${b#build-}.log" 2>&1
    echo "ctest -L gpu in $b: rc=$?" >>"$S"
    grep -E "tests passed|tests failed|\*\*\*Failed|Failed  |Skipped|SKIPPED \(fast" "$O/ctest_${b#build-}.log" | head -30 >>"$S"
    # the measured tolerances the tests print
    $b/tests/gpu/ngrid_gpu_tests --gtest_filter='*FastBuild*:*LongRun*:*Comparator*' 2>&1 | grep "^\[" | grep -v "^\[ \|^\[-\|^\[=" >>"$S"
  done
fi
if [[ $what == bench || $what == all ]]; then
  T=build-h100/tests/gpu/ngrid_gpu_steps
  {
    for g in tiled tiled1 tiled4 direct; do timeout 120 $T --sizes 1048576 --gather $g --steps 30 --warmup 10; done
    timeout 120 $T --sizes 1048576 --uniform --ngrid-off --steps 30 --warmup 10
    for g in tiled direct; do timeout 120 $T --sizes 1048576 --gather $g --stencil 2,2,4 --steps 30 --warmup 10; done
    timeout 200 $T --sizes 4194304,16777216,67108864 --steps 20 --warmup 5 --uniform
    [[ -n $big ]] && timeout 300 $T --sizes "$big" --steps 5 --warmup 2
  } 2>&1 | grep -v "^| method\|^|---" >"$O/steps.log"
  for st in default 224; do
    extra=(); [[ $st == 224 ]] && extra=(--set stencil.rx=2 --set stencil.ry=2 --set stencil.rz=4)
    sizes=(1048576); [[ $st == default ]] && sizes=(1024 4096 16384 65536 262144 1048576 4194304 16777216)
    timeout 300 build-h100/ngrid bench --backend cuda --sizes "${sizes[@]}" --accuracy-sizes 262144 --steps 30 --warmup 10 \
      "${extra[@]}" --json "$O/bench_$st.json" >>"$O/bench.log" 2>&1
    echo "ngrid bench (stencil $st) rc=$?" >>"$S"
  done
  grep "^| [0-9]" "$O/bench.log" >>"$S"
  echo "| method | particles | grid (stencil) | maintain ms | density ms | forces ms | step ms | B/particle | device |" >>"$S"
  cut -c1-250 "$O/steps.log" >>"$S"
fi
if [[ $what == final ]]; then
  timeout 240 build-h100/ngrid bench --backend cuda --sizes 1024 4096 16384 65536 262144 1048576 4194304 \
    --accuracy-sizes 262144 --steps 30 --warmup 10 --json "$O/bench_default.json" >"$O/bench.log" 2>&1
  echo "ngrid bench (default stencil) rc=$?" >>"$S"
  grep "^| [0-9]" "$O/bench.log" >>"$S"
fi
cat "$S"
