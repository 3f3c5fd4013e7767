#!/usr/bin/env bash
# The main job on a bundled sample DEM (README command 1, after scripts/setup.sh): describe the DEM,
# then the whole pipeline (rain, SPH, carpet, flood maps) with sample_dems/demo.toml, a few minutes
# on 2 cores. It prints where the maps are and the mass balance.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
exe=${RAINFLOOD_BUILD_DIR:-$root/build}/rainflood
dem=$root/sample_dems/valley_utm33n_8m_small.tif
out=${RAINFLOOD_DEMO_OUT:-$root/rainflood_demo}

"$exe" --version
echo
"$exe" info "$dem"
echo
"$exe" run "$root/sample_dems/demo.toml" --out "$out"
echo
echo "demo: flood maps (COG) and flood.nc are in $out; the mass balance per output time is $out/mass_balance.csv:"
column -t -s, "$out/mass_balance.csv" 2>/dev/null | cut -c1-150 || cat "$out/mass_balance.csv"
