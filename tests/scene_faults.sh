#!/usr/bin/env bash
# Scene-input and command-line faults of issue 12: each bad input exits 2 within 20 s (never a hang,
# never "completed after 0 steps"), with a message that names the key, the value and the range, and
# leaves no output folder behind. A huge output or checkpoint interval means none after the first.
#   scene_faults.sh NGRID
set -uo pipefail
ngrid=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export OMP_NUM_THREADS=1
fail=0

# A tank of 1000 m at 1 cm (within float resolution): 1e15 particles, three lattice counts of 1e5.
cat >"$work/huge.toml" <<'EOF'
[box]
min = [0.0, 0.0, 0.0]
max = [1000.0, 1000.0, 1000.0]
[[fluid]]
min = [0.0, 0.0, 0.0]
max = [1000.0, 1000.0, 1000.0]
[physics]
spacing = 0.01
EOF
mkfifo "$work/scene.fifo"
{ echo 'name = "x"'; head -c $((17 << 20)) /dev/zero | tr '\0' '#'; echo; } >"$work/large.toml"

refused() {  # NAME "MESSAGE FRAGMENT" ARGS...
  local name=$1 want=$2 rc=0
  shift 2
  local out=$work/out.$name log=$work/$name.log
  timeout 20 "$ngrid" run --backend cpu --quiet --out "$out" "$@" >"$log" 2>&1 || rc=$?
  if [[ $rc -eq 124 ]]; then
    echo "FAIL $name: no answer within 20 s (a hang)"; fail=1; return
  fi
  if [[ $rc -ne 2 ]]; then
    echo "FAIL $name: exit $rc, expected 2"; tail -5 "$log"; fail=1; return
  fi
  if ! grep -qF -- "$want" "$log"; then
    echo "FAIL $name: the message lacks \"$want\":"; cat "$log"; fail=1; return
  fi
  if ! grep -q '^ngrid: error: ' "$log"; then
    echo "FAIL $name: no line starts with \"ngrid: error: \":"; cat "$log"; fail=1; return
  fi
  if [[ -e $out ]]; then
    echo "FAIL $name: the refused run left $out behind"; fail=1; return
  fi
  echo "ok   $name: $(grep -m1 'error' "$log" | tr -d '\000-\010\016-\037')"
}

# The same for a whole command line: NAME "MESSAGE FRAGMENT" ARGS... (no --out is added).
cli_refused() {
  local name=$1 want=$2 rc=0 log=$work/$1.log
  shift 2
  (cd "$work" && timeout 20 "$ngrid" "$@") >"$log" 2>&1 || rc=$?
  if [[ $rc -ne 2 ]]; then
    echo "FAIL $name: exit $rc, expected 2"; tail -5 "$log"; fail=1; return
  fi
  if ! grep -q "^ngrid: error: .*$want" "$log"; then
    echo "FAIL $name: no \"ngrid: error: ...$want\" line:"; cat "$log"; fail=1; return
  fi
  if [[ -e $work/out ]]; then
    echo "FAIL $name: the refused command left $work/out behind"; fail=1; return
  fi
  echo "ok   $name: $(grep -m1 'error' "$log")"
}

refused mueller_h_large "physics.h must be in (1, 16] spacings" --set physics.model=mueller --set physics.h=10
refused mueller_h_tiny "got 1e-30 m" --set physics.model=mueller --set physics.h=1e-30
refused spacing_tiny "physics.spacing = 1e-09 m is below the float resolution" --set physics.spacing=1e-9
refused count_huge "1e+15 particles, more than the id range" "$work/huge.toml"
refused dev_zero "scene /dev/zero: is a device, not a regular file" /dev/zero
refused fifo "scene.fifo: is a FIFO, not a regular file" "$work/scene.fifo"
refused large_file "over the 16 MiB a scene file may have" "$work/large.toml"
refused gravity_float "physics.gravity must be finite as a float" --set "physics.gravity=[1e39, 0.0, 0.0]"
refused gravity_range "physics.gravity must have a magnitude of at most 1000 m/s^2" --set "physics.gravity=[0.0, 0.0, -1e20]"
refused end_time_float "run.end_time must be finite as a float" --set run.end_time=1e300
refused end_time_steps "steps, more than 1000000000" --set run.end_time=1e30
refused dt_tiny "physics.dt must be 0 (the default step) or at least 1e-12 s, got 1e-300" --set physics.dt=1e-300
refused sound_speed "physics.sound_speed must be 0 (derived) or in (0, 100000] m/s, got 1e+300" --set physics.sound_speed=1e300
refused output_interval "run.output_interval must be finite as a float" --set run.output_interval=1e300
refused checkpoint_interval "run.checkpoint_interval must be finite as a float" --set run.checkpoint_interval=1e300
refused stencil_wrap "stencil.rx must be in [1, 16], got 4294967300" --set stencil.rx=4294967300
refused check_every_wrap "run.check_every must be in [1, 1000000000], got 4294967296" --set run.check_every=4294967296
refused mdbc_stencil "boundary.model = \"mdbc\" needs an exact neighbour search" --set boundary.model=\"mdbc\" --neighbors stencil
refused mdbc_extrapolation "boundary.mdbc_extrapolation must be one of pressure_clone, gradient, shepard" \
  --set boundary.model=\"mdbc\" --set boundary.mdbc_extrapolation=\"linear\"
refused mdbc_extrapolation_dbc "boundary.mdbc_extrapolation applies to boundary.model = \"mdbc\" only" \
  --set boundary.mdbc_extrapolation=\"shepard\"
refused boundary_model "boundary.model must be one of dbc, mdbc" --set boundary.model=\"ghost\"
refused integrator "physics.integrator must be one of verlet, symplectic; got \"leapfrog\"" \
  --set physics.integrator=\"leapfrog\"
refused verlet_steps_symplectic "physics.verlet_steps applies to physics.integrator = \"verlet\" only" \
  --set physics.integrator=\"symplectic\" --set physics.verlet_steps=20
refused transport_nccl "--transport nccl: the NCCL halo transport is not usable by a run on one rank" --transport nccl --steps 5

# Issue 20: the scene's name is the base of every snapshot's file name. A NUL cut the names short
# (every snapshot written to one file "a", a series naming files that did not exist), "." hid every
# file, a name too long for the file system failed at the first snapshot, leaving a folder behind.
refused name_nul 'name "a\x00b" has U+0000 (NUL, a control character) at position 2' --set 'name="a\u0000b"'
refused name_esc 'name "a\x1Bb" has U+001B (ESC, a control character)' --set 'name="a\u001bb"'
refused name_slash "name \"a/b\" has '/' (a path separator) at position 2" --set 'name="a/b"'
refused name_dot "name \".\" starts with '.': its files would be hidden" --set 'name="."'
refused name_dotdot "name \"..\" starts with '.'" --set 'name=".."'
refused name_hidden "name \".x\" starts with '.'" --set 'name=".x"'
long=$(printf 'n%.0s' $(seq 1 240))
refused name_long "name is 240 characters: its longest vtk snapshot file name" --set "name=$long"
refused name_long_hdf5 "here a name may have at most" --set "name=$long" --set output.format=hdf5
# The longest name that fits is accepted (its files fit too: 3 steps run and write their snapshots).
limit=$(getconf NAME_MAX "$work" 2>/dev/null || echo 255)
room=$(sed -n 's/.*here a name may have at most \([0-9]*\) characters.*/\1/p' "$work/name_long.log")
fits=$(printf 'n%.0s' $(seq 1 "${room:-1}"))
if timeout 60 "$ngrid" run --backend cpu --quiet --steps 3 --out "$work/fits" --set "name=$fits" >"$work/fits.log" 2>&1 &&
   [[ -f $work/fits/${fits}_00000003.vtp && ${#room} -gt 0 && $room -lt $limit ]]; then
  echo "ok   name of $room characters (NAME_MAX $limit): accepted, its snapshots written"
else
  echo "FAIL a name of the longest allowed length (${room:-?} characters) did not run:"; tail -3 "$work/fits.log"; fail=1
fi
# A run shorter than one time step took 0 steps and reported "completed".
refused end_time_tiny "run.end_time = 1e-30 s is shorter than one time step" --set run.end_time=1e-30
refused end_time_under_step "is shorter than one time step" --set physics.dt=1e-4 --set run.end_time=5e-5
# 0 meant "derived" without saying so: a value given must be > 0, and leaving the key out derives it.
refused mass_zero "physics.mass must be > 0 (leave it out for the default" --set physics.model=mueller --set physics.mass=0
refused stiffness_zero "physics.stiffness must be > 0 (leave it out for the default, c0^2), got 0" \
  --set physics.model=mueller --set physics.stiffness=0
refused viscosity_zero "physics.viscosity must be > 0 (leave it out for the default" --set physics.model=mueller \
  --set physics.viscosity=0
refused layers_zero "boundary.layers must be in [1, 16] (leave it out for the default" --set boundary.layers=0

# Command-line errors carry the same prefix as every other error; integers are decimal.
cli_refused cli_unknown_option "The following argument was not expected: --bogus" run --bogus --out out
cli_refused cli_steps_word '--steps: must be a decimal integer, got "abc"' run --steps abc --out out
cli_refused cli_steps_hex '--steps: must be a decimal integer, got "0x10"' run --steps 0x10 --out out
cli_refused cli_threads_hex '--threads: must be a decimal integer, got "0x2"' run --threads 0x2 --out out
cli_refused cli_backend "--backend: gpu not in" run --backend gpu --out out
cli_refused cli_restart_missing "--restart: File does not exist: $work/none.h5" run --restart "$work/none.h5" --out out
cli_refused cli_unknown_command 'unknown command "frobnicate" (the commands are run and bench)' frobnicate
# "010" is ten (strtoll's base 0 read it as octal 8).
if timeout 60 "$ngrid" run --backend cpu --quiet --steps 010 --out "$work/octal" >"$work/octal.log" 2>&1 &&
   grep -q '"steps": 10,' "$work/octal/summary.json"; then
  echo "ok   --steps 010: 10 steps"
else
  echo "FAIL --steps 010 did not run 10 steps: $(grep '"steps"' "$work/octal/summary.json" 2>/dev/null)"; fail=1
fi

# A huge interval (within a float) means no snapshot after the first but the last, no checkpoint
# before the end; a short one, for contrast, gives several of each.
outputs() {  # INTERVAL -> "snapshots checkpoints"
  local out=$work/interval.$1
  timeout 60 "$ngrid" run --backend cpu --quiet --steps 30 --out "$out" --set run.output_interval="$1" \
    --set run.checkpoint_interval="$1" --set run.final_checkpoint=false >"$out.log" 2>&1 || { echo "x x"; return; }
  echo "$(ls "$out" | grep -c '\.vtp$') $(ls "$out" | grep -c '^checkpoint')"
}
huge=$(outputs 1e30) short=$(outputs 0.001)
# A build without parallel HDF5 writes no checkpoint at all (it warns): only the snapshots count.
grep -q "checkpoints are DISABLED" "$work/interval.0.001.log" && short="${short%% *} 1"
if [[ $huge == "2 0" && ${short%% *} -gt 2 && ${short##* } -gt 0 ]]; then
  echo "ok   interval 1e30: the first and the last snapshot, no checkpoint (0.001: $short)"
else
  echo "FAIL huge interval: snapshots and checkpoints $huge at 1e30, $short at 0.001 (expected \"2 0\" and more)"
  fail=1
fi

[[ $fail -eq 0 ]] && echo "scene faults: every bad input refused with exit 2, a message and no folder"
exit $fail
