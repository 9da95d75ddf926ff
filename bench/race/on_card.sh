#!/usr/bin/env bash
# One device call for the exact grid: build ngrid for the card (fast and reproducible builds), its GPU
# tests, the race against DualSPHysics (bench/race/run_race.sh) and an ncu summary of the interaction.
#
#   source .device/setup.sh && bash bench/race/on_card.sh SECONDS [PHASES]   # on the GPU machine
#
# PHASES, in the order given (default "build tests race ncu"):
#   build   cmake + ninja into /tmp/ng-fast and /tmp/ng-repro (kept while the machine stays warm)
#   tests   ctest -L gpu in both builds (GPU_TESTS: a ctest -R filter; default: every GPU test)
#   race    bench/race/run_race.sh (DPS, CODES, NSTEPS as there)
#   ncu     Nsight Compute on the exact grid's interaction kernel at the last of DPS
#   ncusrc  Nsight Compute's source counters (instructions and stalls per line) of the interaction
#           of each of NCU_SEARCHES (default "grid uniform"; grid-X, gridk-X as in the race) at NCU_DP (default 0.00428)
#   ncutime every kernel's duration under ncu (one metric, each launch serialised) over NCU_STEPS
#           (default 70) steps at NCU_DP of each of NCUTIME_SEARCHES (default "grid"; race codes), summed
#           by kernel (bench/race/kernel_times.py)
#   ncuvalid every kernel's duration under ncu on SPHERIC 2 at NCU_VALID_DP (default 0.01), over
#           NCU_VALID_SPAN s (default 0.0015) from a checkpoint at NCU_VALID_FROM s (default 0.5)
#   valid   SPHERIC 2 at each of VALID_DPS (default 0.02) with each of VALID_SEARCHES (default "grid
#           uniform"; grid-X, gridk-X too), the whole 6 s or VALID_END s, VALID_SETS added to ngrid's options,
#           VALID_SCENE_ARGS to make_scene.py's (--lattice box), VALID_TAG to the run folders' names
#           (validation/run.sh spheric2; probes, summary, result JSON kept)
#   dsphvalid DualSPHysics 5.4 on SPHERIC 2 at each of DSPH_VALID_DPS (default 0.02), wall DSPH_VALID_WALL
#           (default dbc), to DSPH_VALID_END s (default 6): validation/spheric2/dsph/run_case.sh (DSPH_LAYERS=N: walls N deep; DSPH_VALID_TAG: the folders' suffix; DSPH_DDT=3:
#           DensityDT 3)
# Carry .device and .peer (../shared/peer); run bench/race/stamp_commit.sh here first, so that the
# builds record the commit. Logs go under $OUT, the table last.
set -u
deadline=$(( $(date +%s) + ${1:-560} ))
phases=${2:-build tests race ncu}
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
O=${OUT:-/tmp/ngrid-out}
mkdir -p "$O"
left() { echo $(( deadline - $(date +%s) )); }
summary=()
note() { summary+=("$1"); echo "== $1"; }
# ngrid's options for a search code of the race (grid-X, gridk-X too): searchArgs, SEARCH_ARGS.
# shellcheck source=bench/race/search_codes.sh
source "$root/bench/race/search_codes.sh"
fast=/tmp/ng-fast repro=/tmp/ng-repro
for ph in $phases; do
  (( $(left) > 20 )) || { note "$ph: skipped (deadline)"; continue; }
  case $ph in
    build)
      common=(-G Ninja -DCMAKE_BUILD_TYPE=Release -DNGRID_CUDA=ON -DCMAKE_CUDA_ARCHITECTURES=90 -DNGRID_VTK=OFF)
      # The commit the builds record (bench/race/stamp_commit.sh, run before the call): the card's copy
      # of the tree carries stale git metadata.
      [[ -s $root/.device/commit ]] && common+=("-DNGRID_COMMIT=$(head -c 64 "$root/.device/commit")")
      t0=$(date +%s)
      (cmake -S "$root" -B $fast "${common[@]}" >$O/cmake_fast.log 2>&1 && ninja -C $fast -j10 ngrid ngrid_gpu_tests >$O/build_fast.log 2>&1) &
      (cmake -S "$root" -B $repro "${common[@]}" -DNGRID_REPRODUCIBLE=ON >$O/cmake_repro.log 2>&1 &&
        ninja -C $repro -j6 ngrid_gpu_tests >$O/build_repro.log 2>&1) &
      wait
      note "build: fast $( [[ -x $fast/ngrid ]] && echo ok || echo FAILED), reproducible $( [[ -x $repro/tests/gpu/ngrid_gpu_tests ]] && echo ok || echo FAILED) in $(( $(date +%s) - t0 )) s"
      grep -h -B2 -A6 'error' $O/build_*.log | head -30
      ;;
    tests)
      for b in $repro $fast; do
        name=$(basename $b)
        t=$(( $(left) / 2 > 240 ? 240 : $(left) / 2 ))
        (cd $b && OMP_NUM_THREADS=8 timeout $t ctest -L gpu --timeout 150 -E ngrid_mpi_gpu ${GPU_TESTS:+-R "$GPU_TESTS"} \
          --output-on-failure >$O/ctest_$name.log 2>&1)
        note "ctest -L gpu $name: rc=$? $(grep -E 'tests passed|tests failed' $O/ctest_$name.log)"
        grep -E '\*\*\*Failed|Failure|Timeout' $O/ctest_$name.log | head -8
        grep -hE '^\[exact grid' $O/ctest_$name.log | head -8
      done
      ;;
    race)
      NGRID=$fast/ngrid timeout $(( $(left) - 10 )) bash "$root/bench/race/run_race.sh" $O/race >$O/race.log 2>&1
      note "race: rc=$?"
      cat $O/race/table.md 2>/dev/null
      ;;
    ncu)
      dp=${NCU_DP:-0.00428}
      timeout $(( $(left) - 5 )) ncu --kernel-name regex:'^interact' --launch-skip 20 --launch-count 2 \
        --section SpeedOfLight --section ComputeWorkloadAnalysis --section MemoryWorkloadAnalysis --section Occupancy \
        --section LaunchStats \
        $fast/ngrid run "$root/scenes/dsph_dambreak.toml" --set physics.spacing=$dp --steps 30 --backend cuda --quiet \
        --out /tmp/ncu_grid >$O/ncu_grid.txt 2>&1
      note "ncu grid: rc=$?"
      grep -E 'interact[A-Z]|SM Throughput|DRAM Throughput|Compute \(SM\)|Achieved Occupancy|Registers Per|Duration|Executed Ipc' $O/ncu_grid.txt | head -20
      ;;
    ncusrc)
      # Where the instructions go: per source line (SourceCounters, -lineinfo), for each search of
      # NCU_SEARCHES (default "grid uniform"; grid-X and gridk-X as in the
      # race) at NCU_DP; the report, its details and its source page.
      dp=${NCU_DP:-0.00428}
      for search in ${NCU_SEARCHES:-grid uniform}; do
        (( $(left) > 40 )) || break
        rep=/tmp/ncusrc_$search
        searchArgs $search
        timeout $(( $(left) - 20 )) ncu --kernel-name regex:'^interact' --launch-skip 20 --launch-count 1 \
          --section SourceCounters --section WarpStateStats --section InstructionStats --section SpeedOfLight \
          --section MemoryWorkloadAnalysis_Tables --import-source yes -f -o $rep \
          $fast/ngrid run "$root/scenes/dsph_dambreak.toml" --set physics.spacing=$dp --steps 25 --backend cuda --quiet \
          "${SEARCH_ARGS[@]}" --out /tmp/ncusrc_run_$search >$O/ncusrc_$search.log 2>&1
        note "ncu source $search: rc=$?"
        ncu --import $rep.ncu-rep --page details >$O/ncusrc_${search}_details.txt 2>&1
        ncu --import $rep.ncu-rep --page source --csv --print-source cuda,sass >$O/ncusrc_${search}_source.csv 2>&1 ||
          ncu --import $rep.ncu-rep --page source --csv >$O/ncusrc_${search}_source.csv 2>&1
        cp $rep.ncu-rep $O/ 2>/dev/null
        grep -E 'Executed Instructions  |Warp Cycles Per Issued|Stall|Duration' $O/ncusrc_${search}_details.txt | head -12
      done
      ;;
    ncutime)
      dp=${NCU_DP:-0.00428}
      for search in ${NCUTIME_SEARCHES:-grid}; do
        (( $(left) > 40 )) || break
        searchArgs $search
        sfx=$([[ $search == grid ]] || echo "_$search")
        timeout $(( $(left) - 10 )) ncu --metrics gpu__time_duration.sum --csv --launch-count 4000 \
          $fast/ngrid run "$root/scenes/dsph_dambreak.toml" --set physics.spacing=$dp --steps ${NCU_STEPS:-70} \
          --backend cuda --quiet "${SEARCH_ARGS[@]}" --out /tmp/ncutime_run$sfx >$O/ncutime$sfx.csv 2>$O/ncutime$sfx.log
        note "ncu kernel times $search: rc=$?"
        python3 "$root/bench/race/kernel_times.py" $O/ncutime$sfx.csv ${NCU_STEPS:-70} | tee $O/ncutime_table$sfx.md
      done
      ;;
    ncuvalid)
      # Every kernel's duration on SPHERIC 2 in the flood: the run to NCU_VALID_FROM s (default 0.5)
      # writes its checkpoint at the end, and a restart from it runs NCU_VALID_SPAN s more (default
      # 0.0015, about 30 steps at dp 0.01, two or three list builds) under ncu.
      dp=${NCU_VALID_DP:-0.01} from=${NCU_VALID_FROM:-0.5}
      d=/tmp/ncuvalid_dp$dp
      rm -rf $d && mkdir -p $d
      python3 "$root/validation/spheric2/make_scene.py" --dp $dp --end-time $from ${VALID_SCENE_ARGS:-} >$d/scene.toml
      timeout $(( $(left) - 60 )) $fast/ngrid run $d/scene.toml --backend cuda --out $d/run --quiet >$O/ncuvalid_run.log 2>&1
      note "ncuvalid dp $dp to $from s: rc=$?"
      until=$(python3 -c "print($from + ${NCU_VALID_SPAN:-0.0015})")
      timeout $(( $(left) - 10 )) ncu --metrics gpu__time_duration.sum --csv --launch-count 6000 \
        $fast/ngrid run $d/scene.toml --restart $d/run/checkpoint.h5 --set run.end_time=$until --backend cuda --quiet \
        --out $d/run2 >$O/ncuvalid.csv 2>$O/ncuvalid.log
      note "ncuvalid under ncu to $until s: rc=$?"
      steps=$(python3 -c "import json; print(json.load(open('$d/run2/summary.json'))['steps'] - json.load(open('$d/run/summary.json'))['steps'])" 2>/dev/null || echo 1)
      cp $d/run2/summary.json $O/ncuvalid_summary.json 2>/dev/null
      python3 "$root/bench/race/kernel_times.py" $O/ncuvalid.csv $steps | tee $O/ncuvalid_table.md
      ;;
    valid)
      # ngrid itself here; the comparison with the experiment runs where numpy and matplotlib are
      # (validation/spheric2/compare.py on the fetched run folders).
      for dp in ${VALID_DPS:-0.02}; do
        for search in ${VALID_SEARCHES:-grid uniform}; do
          (( $(left) > 30 )) || break
          d=$O/spheric2_dp${dp}_$search${VALID_TAG:-}
          mkdir -p $d
          searchArgs $search
          python3 "$root/validation/spheric2/make_scene.py" --dp $dp ${VALID_END:+--end-time $VALID_END} \
            ${VALID_SCENE_ARGS:-} >$d/scene.toml &&
            timeout $(( $(left) - 10 )) $fast/ngrid run $d/scene.toml --backend cuda --out $d/run "${SEARCH_ARGS[@]}" \
              --progress 30 ${VALID_SETS:-} >$d/ngrid.log 2>&1
          note "spheric2 dp $dp $search: rc=$? $(tail -1 $d/ngrid.log)"
          # What comes back is small: the checkpoints and snapshots stay here (named in the log).
          find $d -type f -size +4M -printf 'left on the card: %p (%s bytes)\n' -delete >>$d/ngrid.log
        done
      done
      ;;
    dsphvalid)
      for dp in ${DSPH_VALID_DPS:-0.02}; do
        (( $(left) > 60 )) || break
        d=$O/dsph_spheric2_dp${dp}_${DSPH_VALID_WALL:-dbc}${DSPH_VALID_TAG:-}
        bash "$root/validation/spheric2/dsph/run_case.sh" $dp ${DSPH_VALID_WALL:-dbc} ${DSPH_VALID_END:-6} $d \
          $(( $(left) - 30 )) >$d.log 2>&1
        note "dsph spheric2 dp $dp: rc=$? $(tail -1 $d.log)"
        gzip -f $d/case/data/Gauges*.csv 2>/dev/null
      done
      ;;
  esac
done
(cd $O && tar -czf /tmp/race_logs.tgz . && find . -mindepth 1 -delete && mv /tmp/race_logs.tgz .)
echo; echo "=== summary"; printf '%s\n' "${summary[@]}"
