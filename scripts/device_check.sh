#!/usr/bin/env bash
# On the GPU machine (no GDAL, no netCDF): build the core, the CUDA backends, their tests and the
# benchmarks from source in one go, run the tests and the benchmarks. Logs go to $OUT when set.
# Usage: bash scripts/device_check.sh [rain bench args...]
# Env: SKIP_SANITIZERS=1, DEVICE_BUILD_DIR, CTEST_REGEX (only the tests it matches), CTEST_EXCLUDE (not the tests it matches), SKIP_RAIN_BENCH=1, SKIP_SPH_BENCH=1, SPH_BENCH_SECONDS,
#      SPH_BENCH_MIN_N, SPH_BENCH_CPU_MAX_N, SPH_BENCH_CELLS (neighbour cells per h to compare, e.g. 1,2),
#      VALIDATE_CASES (validation cases to run at full resolution on the GPU, e.g. "macdonald:--width,5 dam_break_wet",
#      a case's own validate_sph arguments after a colon, comma-separated, and LABEL@ before it to name its
#      output folder, e.g. "kettle@rain_on_dem:--dem,DIR/kettle.asc":
#      their CSVs go to $OUT/validation.tgz, for tests/validation/compare.py on a machine with matplotlib),
#      VALIDATE_DATA (the benchmark data, default ../shared/benchmarks), VALIDATE_ARGS (more validate_sph arguments), VALIDATE_TIMEOUT (seconds a case may run),
#      DEVICE_TARGETS (build only these targets, e.g. "sph_gpu_tests validate_sph": ctest then runs only CTEST_REGEX's tests of them)
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${OUT:-$root/device_out}
mkdir -p "$out"
# Inside the tree (ignored): a warm machine keeps it from one call to the next.
build=${DEVICE_BUILD_DIR:-$root/build-device}
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.sm,clocks.max.sm --format=csv | tee "$out/gpu.txt"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DRAINFLOOD_WITH_GIS=OFF -DRAINFLOOD_WITH_CUDA=ON \
      -DRAINFLOOD_WARNINGS_AS_ERRORS=ON > "$out/configure.log" 2>&1 || { tail -40 "$out/configure.log"; exit 1; }
cmake --build "$build" -j "$(nproc)" ${DEVICE_TARGETS:+--target $DEVICE_TARGETS} > "$out/build.log" 2>&1 || { grep -E "error|Error" "$out/build.log" | head -40; exit 1; }
echo "== build ok"
# Four tests at a time, each with a quarter of the cores: OpenMP threads must not oversubscribe.
jobs=4
threads=$(( $(nproc) / jobs )); ((threads < 1)) && threads=1
(cd "$build" && OMP_NUM_THREADS=$threads ctest --output-on-failure -j $jobs --timeout 300 ${CTEST_REGEX:+-R "$CTEST_REGEX"} ${CTEST_EXCLUDE:+-E "$CTEST_EXCLUDE"} > "$out/ctest.log" 2>&1); rc=$?
grep -E "tests passed|Failed|Skipped|\*\*\*" "$out/ctest.log" | head -40
echo "== ctest rc=$rc"
if [[ "${SKIP_SANITIZERS:-}" != 1 ]] && command -v compute-sanitizer >/dev/null; then
  compute-sanitizer --tool memcheck "$build/tests/rain_tests" --gtest_filter='*ThinRidge/cuda:*Drain*/cuda:*SavedState*/cuda' > "$out/memcheck.log" 2>&1
  echo "== memcheck rc=$? $(grep -E 'ERROR SUMMARY' "$out/memcheck.log")"
  compute-sanitizer --tool memcheck "$build/tests/sph_gpu_tests" --gtest_filter='*Runaway*:*Inflow*:CarpetGpuParity.*:HandOffGpu.*' > "$out/memcheck_sph.log" 2>&1
  echo "== memcheck sph rc=$? $(grep -E 'ERROR SUMMARY' "$out/memcheck_sph.log")"
  compute-sanitizer --tool racecheck "$build/tests/sph_gpu_tests" --gtest_filter='*Runaway*:CarpetGpuParity.*' > "$out/racecheck_sph.log" 2>&1
  echo "== racecheck sph rc=$? $(grep -E 'RACECHECK SUMMARY|ERROR SUMMARY' "$out/racecheck_sph.log")"
  compute-sanitizer --tool racecheck "$build/tests/rain_tests" --gtest_filter='*ThinRidge/cuda' > "$out/racecheck.log" 2>&1
  echo "== racecheck rc=$? $(grep -E 'RACECHECK SUMMARY|ERROR SUMMARY' "$out/racecheck.log")"
fi
if [[ -n "${VALIDATE_CASES:-}" ]]; then
  mkdir -p "$out/validation"
  data=${VALIDATE_DATA:-$root/../shared/benchmarks}
  for spec in $VALIDATE_CASES; do
    label=${spec%%[:@]*} case_args=()
    [[ $spec == *@* ]] && spec=${spec#*@}
    c=${spec%%:*}
    [[ $spec == *:* ]] && IFS=, read -ra case_args <<< "${spec#*:}"
    mkdir -p "$out/validation/$label"
    [[ $c == merewether ]] && bash "$root/tests/validation/merewether/extract_dem.sh" "$data" "$out/validation/$label"
    timeout "${VALIDATE_TIMEOUT:-3600}" /usr/bin/time -f "== $label: %e s wall" "$build/tests/validate_sph" --case "$c" --out "$out/validation/$label" \
      --full --backend cuda --data "$data" ${VALIDATE_ARGS:-} "${case_args[@]}" > "$out/validation/$label.log" 2>&1
    echo "== validate $label rc=$? $(tail -1 "$out/validation/$label.log")"
    rm -f "$out/validation/$label/topography1.asc"
    # After every case: a call cut off at its limit still brings back the cases it finished.
    tar -C "$out" -czf "$out/validation.tgz" validation
  done
  rm -rf "$out/validation"
fi
if [[ "${SKIP_RAIN_BENCH:-}" != 1 ]]; then "$build/tests/bench/rain_bench" "$@" 2>&1 | tee "$out/rain_bench.txt"; fi
if [[ "${SKIP_SPH_BENCH:-}" != 1 ]]; then RAINFLOOD_SPH_PROFILE=1 "$build/tests/bench/sph_bench" --min-n ${SPH_BENCH_MIN_N:-1e5} --max-n ${SPH_BENCH_CPU_MAX_N:-1e6} --gpu-max-n 1e7 --seconds ${SPH_BENCH_SECONDS:-2} --cells-per-h ${SPH_BENCH_CELLS:-1} 2>&1 | tee "$out/sph_bench.txt"; fi
exit $rc
