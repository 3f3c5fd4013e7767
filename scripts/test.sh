#!/usr/bin/env bash
# The whole test suite through ctest (README command 2, after scripts/setup.sh).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${RAINFLOOD_BUILD_DIR:-$root/build}
cd "$build"
jobs=$(nproc)
# Tests run side by side; each gets its share of the cores, so OpenMP threads never oversubscribe
# (oversubscribed spinning threads slow the SPH tests down a hundredfold).
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
ctest --output-on-failure -j "$jobs" --timeout 900
