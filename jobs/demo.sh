#!/usr/bin/env bash
# README command 1: install what is missing, build, and run the default dam break into out/
# (ParaView: open out/dam_break.pvd). On the GPU when there is one, else on the CPU.
# Extra arguments go to `ngrid run`, e.g.  bash jobs/demo.sh --steps 200
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/jobs/install_deps.sh"
bash "$root/jobs/build.sh" build
cd "$root"
exec ./build/ngrid run --backend auto --out out "$@"
