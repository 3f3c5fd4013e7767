#!/usr/bin/env bash
# The main job on a bundled sample DEM (README command 1, after scripts/setup.sh): describe the DEM,
# then the whole pipeline (rain, shallow-water SPH flow, flood maps, report) with sample_dems/demo.toml,
# about a minute and a half on 2 cores. It prints where the report and the maps are, and the mass balance.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
exe=${RAINFLOOD_BUILD_DIR:-$root/build}/rainflood
dem=$root/sample_dems/town_utm33n_2m.tif
out=${RAINFLOOD_DEMO_OUT:-$root/rainflood_demo}

"$exe" --version
echo
"$exe" info "$dem"
echo
"$exe" run "$root/sample_dems/demo.toml" --out "$out"
echo
echo "demo: open $out/report.html in a browser (maps, plots, the scenario); the flood maps (COG, with QGIS styles) and flood.nc are in $out"
echo "demo: the mass balance per output time ($out/mass_balance.csv):"
column -t -s, "$out/mass_balance.csv" 2>/dev/null | cut -c1-150 || cat "$out/mass_balance.csv"
