#!/usr/bin/env bash
# The main job on a bundled sample DEM (README command 1, after scripts/setup.sh).
# Until `rainflood run` lands (issue 5) this is: describe the DEM, export it through both writers,
# and run the rain model over it; each step prints where its outputs are.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
exe=${RAINFLOOD_BUILD_DIR:-$root/build}/rainflood
dem=$root/sample_dems/valley_utm33n_2m.tif
out=${RAINFLOOD_DEMO_OUT:-$root/rainflood_demo}

"$exe" --version
echo
"$exe" info "$dem"
echo
"$exe" export "$dem" --out "$out/export"
echo
"$exe" rain "$dem" --backend auto --rain-mm-h 50 --rain-hours 0.25 --end-hours 0.3 --out "$out/rain"
echo
echo "demo: outputs are in $out (export/: elevation.tif, elevation.nc; rain/: rain_depth.tif, rain_hits.tif, rain_balance.json)"
