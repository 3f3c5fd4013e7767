#!/usr/bin/env bash
# The Merewether DEM comes zipped: extracts topography1.asc into OUT_DIR, where validate_sph looks for it.
# Usage: bash tests/validation/merewether/extract_dem.sh DATA_DIR OUT_DIR   (DATA_DIR: the benchmarks folder)
set -euo pipefail
python3 -m zipfile -e "$1/merewether-arr15/topography1.zip" "$2"
