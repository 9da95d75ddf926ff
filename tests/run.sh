#!/usr/bin/env bash
# README command 2: install what is missing, build, and run the whole CPU test suite (unit tests,
# MPI tests at 1, 2 and 3 ranks). Where nvcc is present, also build every CUDA target (the GPU tests
# themselves, label gpu, run only on a machine with a GPU: ctest -L gpu in build-cuda).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/jobs/install_deps.sh"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 PMIX_MCA_pcompress_base_silence_warning=1

echo "[ngrid] CPU build"
bash "$root/jobs/build.sh" build -DNGRID_CUDA=OFF
(cd "$root/build" && ctest --output-on-failure --timeout 600 -LE gpu)

nvcc_path=$(command -v nvcc || true)
[[ -z $nvcc_path && -x /usr/local/cuda/bin/nvcc ]] && nvcc_path=/usr/local/cuda/bin/nvcc
if [[ -n $nvcc_path ]]; then
  echo "[ngrid] CUDA build ($nvcc_path): compiling every kernel and GPU test for sm_90"
  bash "$root/jobs/build.sh" build-cuda -DNGRID_CUDA=ON -DCMAKE_CUDA_COMPILER="$nvcc_path" \
    -DCMAKE_CUDA_ARCHITECTURES=90
  if nvidia-smi -L >/dev/null 2>&1; then
    (cd "$root/build-cuda" && ctest --output-on-failure --timeout 900)
  else
    echo "[ngrid] no GPU here: CUDA targets built, GPU tests not run (they run with: cd build-cuda && ctest -L gpu)"
  fi
else
  echo "[ngrid] nvcc not found: CUDA targets not built"
fi
