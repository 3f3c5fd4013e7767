#!/usr/bin/env bash
# On the GPU machine (no GDAL): the shallow-water engine's CUDA backend (issue 18) built, tested and
# measured in one call, stage by stage, each bounded in time; every log and result goes into
# $OUT/device_shallow.tgz when the script ends.
#
# Usage: bash scripts/device_shallow.sh   (the device call carries gpu_inputs/, which git ignores)
# Env: STAGES (default "tests sanitizers bench parity kettle dems big"; "ranks": a rank per GPU over
#      Open MPI, the decomposition tests and parallel_bench --gpu-passes; "kettle_ranks": the kettle storm
#      on each rank count, a rank per GPU), RANKS (the rank counts of those stages, default "1 2"), SHALLOW_INPUTS (the ESRI ASCII
#      DEMs, default gpu_inputs/: made on a machine with GDAL by `gdal_translate -of AAIGrid`, the Eno
#      DEM warped to UTM 17N at 10 m first: scripts/make_gpu_inputs.sh), DEVICE_BUILD_DIR, BIG_N (cells per side of the generated
#      domain, default 4096), BIG_HOURS (its simulated hours, default 0.25), STAGE_TIMEOUT (s, default 400),
#      RAIN_DT (the rain step of the DEM runs [s], default 1; `rainflood run`'s default is 0.1).
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
# Everything goes into one archive, $OUT/device_shallow.tgz (the device brings back at most 8 files),
# written when the script ends, also when a stage fails; DEADLINE_S (default 540) bounds the whole call.
final=${OUT:-$root/device_out}
mkdir -p "$final"
out=$(mktemp -d)
trap 'tar -czf "$final/device_shallow.tgz" -C "$out" . 2>/dev/null' EXIT
start_s=$SECONDS
deadline=${DEADLINE_S:-540}
build=${DEVICE_BUILD_DIR:-$root/build-device}
inputs=${SHALLOW_INPUTS:-$root/gpu_inputs}
stages=${STAGES:-"tests sanitizers bench parity kettle dems big"}
limit=${STAGE_TIMEOUT:-400}
rain_dt=${RAIN_DT:-1}
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.sm,clocks.max.sm --format=csv | tee "$out/gpu.txt"
git -C "$root" rev-parse --short HEAD 2>/dev/null | tee "$out/commit.txt"
# Warnings stay warnings here (g++ 13 there, 12 in CI): a new one must not cost the call; they are counted.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRAINFLOOD_WITH_GIS=OFF -DRAINFLOOD_WITH_CUDA=ON \
      > "$out/configure.log" 2>&1 || { tail -40 "$out/configure.log"; exit 1; }
targets=(shallow_gpu_tests shallow_bench shallow_dem_run)
[[ " $stages " == *" ranks "* ]] && targets+=(parallel_tests parallel_bench)
rank_counts=${RANKS:-"1 2"}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
cmake --build "$build" -j "$(nproc)" --target "${targets[@]}" > "$out/build.log" 2>&1 \
  || { grep -E "error|Error" -A3 "$out/build.log" | head -60; exit 1; }
echo "== build ok, $(grep -c 'warning' "$out/build.log") warning lines (build.log)"
run_dem=("$build/tests/bench/shallow_dem_run" --rain-dt-s "$rain_dt")

# Seconds a stage may take: STAGE_TIMEOUT, and no later than 15 s before the deadline.
budget() {
  local left=$(( deadline - (SECONDS - start_s) - 15 ))
  (( left < 1 )) && left=1
  (( left < limit )) && echo "$left" || echo "$limit"
}

# Device memory in use [MiB], sampled every 200 ms while a command runs; prints the peak.
with_memory() {
  local log=$1; shift
  nvidia-smi --query-gpu=memory.used --format=csv,noheader,nounits -lms 200 > "$log.mem" 2>/dev/null &
  local sampler=$!
  timeout "$(budget)" "$@" > "$log" 2>&1
  local rc=$?
  kill "$sampler" 2>/dev/null; wait "$sampler" 2>/dev/null
  echo "rc=$rc peak device memory $(sort -n "$log.mem" | tail -1) MiB" | tee -a "$log"
  tail -3 "$log"
}

for stage in $stages; do
  (( SECONDS - start_s > deadline - 20 )) && { echo "== deadline: stage $stage and later not run"; break; }
  echo "== stage $stage at $(( SECONDS - start_s )) s"
  case $stage in
    tests)
      timeout "$(budget)" "$build/tests/shallow_gpu_tests" > "$out/shallow_gpu_tests.log" 2>&1
      echo "== shallow_gpu_tests rc=$?"; grep -E "^\[  (PASSED|FAILED|SKIPPED) |^(first step|lake|Ritter|rain|Thacker|split|one step|300 steps)" "$out/shallow_gpu_tests.log" ;;
    sanitizers)
      timeout "$(budget)" compute-sanitizer --tool memcheck "$build/tests/shallow_gpu_tests" --gtest_filter='*FirstStep*:*Splitting*:*RainOnASlope*' \
        > "$out/memcheck_shallow.log" 2>&1
      echo "== memcheck rc=$? $(grep -E 'ERROR SUMMARY' "$out/memcheck_shallow.log")"
      timeout "$(budget)" compute-sanitizer --tool racecheck "$build/tests/shallow_gpu_tests" --gtest_filter='*FirstStep*:*Splitting*' \
        > "$out/racecheck_shallow.log" 2>&1
      echo "== racecheck rc=$? $(grep -E 'RACECHECK SUMMARY|ERROR SUMMARY' "$out/racecheck_shallow.log")" ;;
    bench)
      timeout "$(budget)" "$build/tests/bench/shallow_bench" --gpu --seconds 2 > "$out/shallow_bench_gpu.log" 2>&1
      echo "== shallow_bench --gpu rc=$?"; cat "$out/shallow_bench_gpu.log" ;;
    parity)
      # The kettle storm's first PARITY_HOURS (default 5 min) on both backends: volumes and depth maps compared on the host.
      for b in cuda cpu; do
        with_memory "$out/kettle_start_$b.log" "${run_dem[@]}" "$inputs/minnesota_kettle_lidar_1m.asc" --backend $b --end-hours "${PARITY_HOURS:-0.0833}" \
          --every-s 60 --out "$out/kettle_start_$b.asc"
      done ;;
    kettle)
      with_memory "$out/kettle_cuda.log" "${run_dem[@]}" "$inputs/minnesota_kettle_lidar_1m.asc" --backend cuda --every-s 900 \
        --out "$out/kettle_cuda.asc" ;;
    dems)
      for f in "$inputs"/*.asc; do
        name=$(basename "$f" .asc)
        [[ $name == minnesota_kettle_lidar_1m ]] && continue
        with_memory "$out/${name}_cuda.log" "${run_dem[@]}" "$f" --backend cuda --every-s 1800 --out "$out/${name}_cuda.asc"
      done ;;
    big)
      with_memory "$out/generated_${BIG_N:-4096}_cuda.log" "${run_dem[@]}" --generate "${BIG_N:-4096}" --backend cuda \
        --end-hours "${BIG_HOURS:-0.25}" --every-s 60 ;;
    ranks)
      # A rank per GPU (issue 22): the decomposition tests on 1 and 2 ranks (two ranks share a GPU where
      # there is one), then the basin's scaling with the passes on the GPU against the CPU threads.
      for n in $rank_counts; do
        OMP_NUM_THREADS=4 timeout "$(budget)" mpirun --oversubscribe --bind-to none -np $n "$build/tests/parallel_tests" \
          --gtest_filter='*Passes*:*Valley*' > "$out/parallel_tests_$n.log" 2>&1
        echo "== parallel_tests on $n rank(s) rc=$?"; grep -E "^\[  (PASSED|FAILED|SKIPPED) |cuda passes|rank\(s\)" "$out/parallel_tests_$n.log"
      done
      for n in $rank_counts; do
        OMP_NUM_THREADS=$(( $(nproc) / n )) timeout "$(budget)" mpirun --oversubscribe --bind-to none -np $n "$build/tests/bench/parallel_bench" \
          --gpu-passes --cols 1024 --rows 1024 --steps 20 > "$out/parallel_bench_gpu_$n.log" 2>&1
        echo "== parallel_bench --gpu-passes on $n rank(s) rc=$?"; cat "$out/parallel_bench_gpu_$n.log"
      done ;;
    kettle_ranks)
      # The kettle storm on each rank count, a rank per GPU (strong scaling against one GPU rank and, in
      # the kettle stage, the one-rank CUDA solver).
      for n in $rank_counts; do
        OMP_NUM_THREADS=$(( $(nproc) / n )) with_memory "$out/kettle_ranks_$n.log" mpirun --oversubscribe --bind-to none -np $n \
          "${run_dem[@]}" "$inputs/minnesota_kettle_lidar_1m.asc" --backend cuda --every-s 1800 --out "$out/kettle_ranks_$n.asc"
      done ;;
    *) echo "unknown stage $stage" ;;
  esac
done
