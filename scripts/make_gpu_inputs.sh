#!/usr/bin/env bash
# On a machine with GDAL and ../shared: the shared DEMs as ESRI ASCII grids in gpu_inputs/ (untracked),
# for scripts/device_shallow.sh on the GPU machine, which has no GDAL. The Eno DEM is geographic: it is
# warped to UTM 17N at 10 m (its own resolution), as the engine needs metres.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dems=${SHARED_DEMS:-$root/../shared/dems}
out=$root/gpu_inputs
mkdir -p "$out"
for d in minnesota_kettle_lidar_1m fredericton_floodplain_lidar_2m merewether_urban_lidar_1m mongon_peru_aster_30m; do
  gdal_translate -q -of AAIGrid "$dems/$d.tif" "$out/$d.asc"
done
tmp=$(mktemp -d)
gdalwarp -q -t_srs EPSG:32617 -r bilinear -tr 10 10 "$dems/eno_river_nc_ned_10m.tif" "$tmp/eno.tif"
gdal_translate -q -of AAIGrid "$tmp/eno.tif" "$out/eno_river_nc_ned_10m_utm17n_10m.asc"
rm -rf "$tmp" "$out"/*.prj "$out"/*.aux.xml
grep -qx '/gpu_inputs/' "$root/.git/info/exclude" 2>/dev/null || echo '/gpu_inputs/' >> "$root/.git/info/exclude"
ls -la "$out"
