#!/usr/bin/env bash
# The whole test suite (README command 2, after scripts/setup.sh): ctest, then the plain-clone check
# (scripts/plain_clone_check.sh: both README commands in a fresh clone with no ../shared).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${RAINFLOOD_BUILD_DIR:-$root/build}
cd "$build"
jobs=$(nproc)
# Tests run side by side; each gets its share of the cores, so OpenMP threads never oversubscribe
# (oversubscribed spinning threads slow the SPH tests down a hundredfold).
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
ctest --output-on-failure -j "$jobs" --timeout 900
if [[ "${RAINFLOOD_SKIP_CLONE_CHECK:-}" == 1 ]]; then
  echo "test.sh: the plain-clone check is left out here (RAINFLOOD_SKIP_CLONE_CHECK=1: this is that check's own clone)"
elif [[ -d "$root/.git" ]]; then
  bash "$root/scripts/plain_clone_check.sh"
else
  echo "test.sh: $root is not a git clone, so the plain-clone check cannot clone it; skipped"
fi
