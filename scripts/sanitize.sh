#!/usr/bin/env bash
# The CPU test suite under AddressSanitizer and UndefinedBehaviorSanitizer (issue 40): the `sanitize`
# CMake preset (build-sanitize/: -fsanitize=address,undefined, CUDA and the viewer off), then ctest.
# Any report fails its test: UBSan stops at the first finding, ASan at the first error, and
# LeakSanitizer reports at exit. scripts/sanitize.supp lists the leaks of libraries we do not patch,
# each with its reason. Not a CI step (it takes several times the plain suite's time on 2 cores).
#
#   bash scripts/sanitize.sh [ctest arguments, e.g. -R Shallow]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
cmake --preset sanitize
cmake --build --preset sanitize -j "$(nproc)"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=0"
export LSAN_OPTIONS="suppressions=$root/scripts/sanitize.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
cd build-sanitize
status=0
ctest --output-on-failure -j "$(nproc)" --timeout 3600 -E '^Decomposition\.' "$@" || status=$?
# The runs under mpirun: Open MPI's plugins leave allocations whose code it has unloaded at
# MPI_Finalize, so LeakSanitizer cannot name (or suppress) them. AddressSanitizer and UBSan stay on.
# A selection of the user's (-R ...) replaces this pass's own; a selection without Decomposition
# tests skips the pass.
if [ $# -eq 0 ] || [[ "$*" == *Decomposition* ]]; then
  ASAN_OPTIONS="${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0}" ctest --output-on-failure -j "$(nproc)" --timeout 3600 -R '^Decomposition\.' "$@" ||
    status=$?
fi
exit "$status"
