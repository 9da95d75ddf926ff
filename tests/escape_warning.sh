#!/usr/bin/env bash
# Fluid that passes a wall is said, not only counted: a jet at 8 m/s into a one-layer wall (allowed
# thin) puts fluid past the wall planes within 10 ms, and the run warns at each new most, naming the
# walls and the depth, while summary.json's series count them by wall (escaped_by_wall, each particle
# once, their sum the total). A tank at rest warns of nothing.
#   escape_warning.sh NGRID
set -uo pipefail
ngrid=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1
fail=0
scene() {  # VELOCITY LAYERS
  cat <<EOT
[box]
min = [0.0, 0.0, 0.0]
max = [0.3, 0.1, 0.3]
[boundary]
layers = $2
allow_thin = true
[[fluid]]
min = [0.1, 0.0, 0.0]
max = [0.28, 0.1, 0.1]
velocity = [$1, 0.0, 0.0]
[physics]
spacing = 0.02
coefsound = 40.0
[run]
end_time = 0.01
output_interval = 0.001
EOT
}
scene 8.0 1 >"$work/jet.toml"
timeout 120 "$ngrid" run "$work/jet.toml" --backend cpu --quiet --out "$work/jet" >"$work/jet.log" 2>&1 || { echo "FAIL jet: exit $?"; cat "$work/jet.log"; fail=1; }
grep -q "fluid particles past the wall planes at t = .*x+ [0-9]" "$work/jet.log" ||
  { echo "FAIL jet: no warning naming x+:"; cat "$work/jet.log"; fail=1; }
python3 - "$work/jet/summary.json" <<'PY' || fail=1
import json, sys
s = json.load(open(sys.argv[1]))["series"]
most = max(p["escaped_fluid_particles"] for p in s)
if most <= 0:
    sys.exit("FAIL jet: no fluid counted past a wall")
for p in s:
    if sum(p["escaped_by_wall"].values()) != p["escaped_fluid_particles"]:
        sys.exit(f"FAIL jet: by wall {p['escaped_by_wall']} does not add up to {p['escaped_fluid_particles']}")
    if p["escaped_fluid_particles"] and not p["escape_depth_m"] > 0:
        sys.exit("FAIL jet: fluid past a wall at depth 0")
PY
scene 0.0 3 >"$work/rest.toml"
timeout 120 "$ngrid" run "$work/rest.toml" --backend cpu --quiet --out "$work/rest" >"$work/rest.log" 2>&1 || { echo "FAIL rest: exit $?"; fail=1; }
if grep -q "past the wall planes" "$work/rest.log"; then echo "FAIL rest: a tank at rest warned:"; cat "$work/rest.log"; fail=1; fi
[[ $fail -eq 0 ]] && echo "escape warning: a jet through a thin wall warned by wall, a tank at rest did not"
exit $fail
