#!/bin/bash
# A short device call on the final build: the GPU tests of the fast build, the MPI GPU tests at 2
# ranks (with the NCCL self-exchange time), the background-writer tests, and one GPU run with HDF5
# snapshots written in the background and then synchronously (summary.json snapshot_writes).
# Carry .device, build-h100/ngrid, build-h100/tests/gpu, build-h100/tests/ngrid_mpi_tests,
# build-h100/tests/ngrid_io_tests; begin with `source .device/setup.sh &&`.
set -u
O=${OUT:-/tmp/ngrid-out}
mkdir -p "$O"
(cd build-h100/tests/gpu && timeout 60 ctest -L gpu --timeout 50 > $O/ctest.log 2>&1; echo "ctest -L gpu (fast build, final code): rc=$? $(grep -E 'tests passed|tests failed' $O/ctest.log)")
timeout 40 mpirun -np 2 --oversubscribe build-h100/tests/ngrid_mpi_tests --gtest_filter='MpiGpu.*' > $O/mpigpu.log 2>&1; echo "MpiGpu 2 ranks: rc=$? $(grep -c 'OK \]' $O/mpigpu.log) OK"; grep "nccl self exchange" $O/mpigpu.log
timeout 30 build-h100/tests/ngrid_io_tests --gtest_filter='*Async*:*Background*' > $O/io.log 2>&1; echo "async writer tests: rc=$?"
for m in bg sync; do
  extra=(); [[ $m == sync ]] && extra=(--sync-output)
  timeout 60 build-h100/ngrid run --backend cuda --quiet --out $O/run_$m --set physics.spacing=0.004 --set run.end_time=0.1 \
    --set run.output_interval=0.01 --set output.format=hdf5 --set run.checkpoint_interval=0 "${extra[@]}" > $O/run_$m.log 2>&1
  echo "run $m: rc=$?"
  python3 -c "
import json; j=json.load(open('$O/run_$m/summary.json')); m=j['ms_per_step']
print(' ', j['particles'], 'particles', j['steps'], 'steps, wall', round(j['wall_time_s'],2), 's; ms/step total', round(m['total'],3), 'output', round(m['output'],3), j['snapshot_writes'].get('mode'), 'write_ms', j['snapshot_writes'].get('write_ms'), 'waited_ms', j['snapshot_writes'].get('waited_ms'))"
done
rm -rf $O/run_bg/*.h5 $O/run_sync/*.h5
