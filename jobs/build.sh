#!/usr/bin/env bash
# Configures and builds ngrid into a folder (default: build). CUDA is used when nvcc is found
# (NGRID_CUDA=AUTO); pass extra CMake arguments after the folder.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-build}
shift || true
jobs=${NGRID_BUILD_JOBS:-$(nproc)}
cmake -S "$root" -B "$root/$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
cmake --build "$root/$dir" -j "$jobs"
