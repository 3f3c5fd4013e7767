#!/usr/bin/env bash
# Fuzzes the readers of users' files (issue 40): the `fuzz` CMake preset (build-fuzz/: Clang,
# libFuzzer, AddressSanitizer with LeakSanitizer, UndefinedBehaviorSanitizer), then each target of
# tests/fuzz/fuzz_targets.hpp for SECONDS, as many at once as there are cores. Each starts from its
# saved inputs in tests/fuzz/corpus/<target>/ and grows a working corpus in build-fuzz/fuzz/corpus/.
# A crash, leak, timeout or out-of-memory is kept in build-fuzz/fuzz/findings/<target>/, and the
# fuzzing goes on (libFuzzer's fork mode) until the time is up; fix it, then
# copy the input into tests/fuzz/corpus/<target>/, where the ctest case Fuzz.* replays it for good.
# Needs clang, libFuzzer and LLVM's OpenMP (Debian: clang libfuzzer-14-dev libomp-14-dev).
#
#   bash scripts/fuzz.sh [SECONDS per target, default 600] [target ...]   (targets: all by default;
#   RAINFLOOD_FUZZ_JOBS=N runs N at once instead of one a core)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
seconds=${1:-600}
shift || true
all=(dem scenario set_value csv storm_netcdf checkpoint)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=("${all[@]}")
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "fuzz.sh: SECONDS = '$seconds'; expected a whole number of seconds >= 1" >&2
  exit 2
fi
for t in "${targets[@]}"; do
  if [[ ! " ${all[*]} " =~ " $t " ]]; then
    echo "fuzz.sh: no target '$t'; expected one of: ${all[*]}" >&2
    exit 2
  fi
done
if ! command -v clang++ > /dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a > /dev/null 2>&1; then
  echo "fuzz.sh: needs clang and libFuzzer; install them with: apt-get install clang libfuzzer-14-dev libomp-14-dev" >&2
  exit 2
fi
cmake --preset fuzz > /dev/null
cmake --build --preset fuzz -j "$(nproc)"

out=build-fuzz/fuzz
mkdir -p "$out/corpus" "$out/findings" "$out/logs"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:strict_string_checks=1"
export LSAN_OPTIONS="suppressions=$root/scripts/sanitize.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export OMP_NUM_THREADS=1

run_one() {
  local t=$1
  mkdir -p "$out/corpus/$t" "$out/findings/$t"
  # -fork=1 with -ignore_*: a finding is saved and the fuzzing goes on for the whole time, in a child
  # process that is restarted. -timeout: one input that takes this long is a hang; -rss_limit_mb: one
  # that needs this much is an out-of-memory (the DEM target refuses past 256 MiB itself).
  "$out/fuzz_$t" -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 -max_total_time="$seconds" -timeout=30 \
    -rss_limit_mb=2048 -artifact_prefix="$out/findings/$t/" "$out/corpus/$t" "tests/fuzz/corpus/$t" > "$out/logs/$t.log" 2>&1 || true
}

jobs=${RAINFLOOD_FUZZ_JOBS:-$(nproc)}  # targets at once
status=0
for t in "${targets[@]}"; do
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  echo "fuzz.sh: $t for $seconds s ($out/logs/$t.log)"
  run_one "$t" &
done
wait || true

printf '\n%-13s %12s %10s %8s  %s\n' target runs cov_edges corpus findings | tee "$out/summary.txt"
for t in "${targets[@]}"; do
  # fork mode's status lines: "#RUNS: cov: EDGES ft: ... corp: INPUTS ... time: Ts job: J ..."
  runs=$(grep -aoE '^#[0-9]+: cov: [0-9]+' "$out/logs/$t.log" | tail -1 | grep -oE '^#[0-9]+' | tr -d '#')
  cov=$(grep -aoE '^#[0-9]+: cov: [0-9]+' "$out/logs/$t.log" | tail -1 | grep -oE '[0-9]+$')
  inputs=$(find "$out/corpus/$t" -type f | wc -l)
  found=$(find "$out/findings/$t" -type f | wc -l)
  [ "$found" -eq 0 ] || status=1
  printf '%-13s %12s %10s %8s  %s\n' "$t" "${runs:-?}" "${cov:-?}" "$inputs" \
    "$([ "$found" -eq 0 ] && echo none || find "$out/findings/$t" -type f | tr '\n' ' ')" | tee -a "$out/summary.txt"
done
exit "$status"
