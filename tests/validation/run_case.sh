#!/usr/bin/env bash
# Runs one validation case and compares it: bash tests/validation/run_case.sh CASE BUILD_DIR OUT_DIR [--full] [--backend cuda]
# The figure goes to OUT_DIR/CASE.png, the metrics to OUT_DIR/CASE/metrics.json.
set -euo pipefail
case_name=$1 build=$2 out=$3
shift 3
here=$(cd "$(dirname "$0")" && pwd)
"$build/tests/validate_sph" --case "$case_name" --out "$out/$case_name" "$@"
/usr/bin/python3 "$here/compare.py" "$here/$case_name" "$out/$case_name" --figure "$out/$case_name.png"
