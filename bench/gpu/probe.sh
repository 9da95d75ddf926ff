#!/bin/bash
# One device call for decisions, not for the release tables: the gpu tests and the 2-ranks-on-one-GPU
# test of both builds, `ngrid bench --backend cuda` at 1M for several stencils (recall at 1M in the
# same run), and an ncu listing of one evolving dam-break step's kernels. From the project root, after
# `source .device/setup.sh`; carry as bench/device_final.sh says.
#   bash bench/gpu/probe.sh [tests] [sweep] [sort] [steps] [ncu]   (BIG=N: the largest size for steps)
set -u -o pipefail
O=${OUT:-/tmp/ngrid-out}
mkdir -p "$O"
S=$O/summary.txt
: >"$S"
nvidia-smi --query-gpu=name,memory.total,clocks.sm,clocks.max.sm --format=csv,noheader >>"$S" 2>&1
want() { local w; for w in $ARGS; do [[ $w == "$1" ]] && return 0; done; return 1; }
ARGS="$*"
if want tests; then
  for b in build-h100 build-h100-repro; do
    (cd $b/tests/gpu && timeout 200 ctest -L gpu --timeout 150 --output-on-failure) >"$O/ctest_${b#build-}.log" 2>&1
    echo "ctest -L gpu in $b: rc=$? $(grep -E 'tests passed|tests failed' "$O/ctest_${b#build-}.log")" >>"$S"
    grep -E "Failed|\*\*\*" "$O/ctest_${b#build-}.log" | head -10 >>"$S"
    timeout 120 mpirun -np 2 --oversubscribe $b/tests/ngrid_mpi_tests --gtest_filter='MpiGpu.*' >"$O/mpigpu_${b#build-}.log" 2>&1
    echo "2 ranks on one GPU ($b): rc=$? $(grep -E '^\[  (PASSED|FAILED) ' "$O/mpigpu_${b#build-}.log" | head -2 | tr '\n' ' ')" >>"$S"
  done
fi
if want sweep; then
  for st in 4,4,4 4,3,4 3,3,4 3,3,3 2,2,4; do
    IFS=, read -r rx ry rz <<<"$st"
    timeout 150 build-h100/ngrid bench --backend cuda --sizes 1048576 --accuracy-sizes 1048576 --steps 30 --warmup 10 \
      --set stencil.rx=$rx --set stencil.ry=$ry --set stencil.rz=$rz --json "$O/sweep_$st.json" \
      --markdown "$O/sweep_$st.md" >"$O/sweep_$st.log" 2>&1
    echo "bench stencil $st: rc=$?" >>"$S"
    grep -E "^\| [0-9]" "$O/sweep_$st.md" >>"$S"
  done
fi
if want sort; then
  # Maintenance against the odd-even transposition rounds tried before the bitonic network.
  for r in 0 2 4 8; do
    NGRID_CUDA_SORT_ROUNDS=$r timeout 120 build-h100/ngrid bench --backend cuda --sizes 1048576 4194304 --no-accuracy \
      --steps 30 --warmup 10 --json "$O/sort_$r.json" --markdown "$O/sort_$r.md" >"$O/sort_$r.log" 2>&1
    echo "bench, transposition rounds $r: rc=$?" >>"$S"
    grep -E "^\| [0-9]" "$O/sort_$r.md" | head -2 >>"$S"
  done
fi
if want steps; then
  # ngrid_gpu_steps: the lattice runs of bench/gpu/README.md (1M at rest), then the largest sizes.
  T=build-h100/tests/gpu/ngrid_gpu_steps
  {
    timeout 60 $T --sizes 1048576 --steps 30 --warmup 10 --uniform
    timeout 60 $T --sizes 1048576 --steps 30 --warmup 10 --stencil 2,2,4
    timeout 150 $T --sizes 4194304,16777216,67108864 --steps 10 --warmup 3 --uniform
    timeout 200 $T --sizes ${BIG:-1073741824} --steps 3 --warmup 1
  } >"$O/steps.log" 2>&1
  echo "ngrid_gpu_steps: rc=$?" >>"$S"
  grep -E "^\| (ngrid|uniform)" "$O/steps.log" | cut -c1-220 >>"$S"
fi
if want ncu; then
  timeout 200 ncu --launch-skip 300 --launch-count 60 --csv --print-units base \
    --metrics gpu__time_duration.sum,dram__bytes_read.sum,dram__bytes_write.sum,sm__throughput.avg.pct_of_peak_sustained_elapsed,launch__grid_size,launch__block_size \
    build-h100/ngrid bench --backend cuda --sizes 1048576 --no-accuracy --steps 10 --warmup 30 >"$O/ncu.csv" 2>"$O/ncu.err"
  echo "ncu: rc=$?" >>"$S"
  python3 - "$O/ncu.csv" >>"$S" 2>&1 <<'PY'
import csv, sys, collections
rows = [r for r in csv.reader(open(sys.argv[1])) if len(r) > 10]
h = rows[0]; rows = rows[1:]
ki, mi, vi, ii = h.index("Kernel Name"), h.index("Metric Name"), h.index("Metric Value"), h.index("ID")
by = collections.OrderedDict()
for r in rows:
    by.setdefault(r[ii], {"k": r[ki][:60]})[r[mi]] = r[vi]
for i, d in list(by.items())[:60]:
    print(f"{i:>4} {d['k']:<60} us {float(d.get('gpu__time_duration.sum','0').replace(',',''))/1000:8.1f} "
          f"rdMB {float(d.get('dram__bytes_read.sum','0').replace(',',''))/1e6:7.1f} wrMB {float(d.get('dram__bytes_write.sum','0').replace(',',''))/1e6:7.1f} "
          f"sm% {d.get('sm__throughput.avg.pct_of_peak_sustained_elapsed','')} grid {d.get('launch__grid_size','')} blk {d.get('launch__block_size','')}")
PY
fi
cat "$S"
