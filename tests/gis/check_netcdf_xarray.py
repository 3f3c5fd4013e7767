#!/usr/bin/env python3
"""Opens a rainflood NetCDF with xarray, as a GIS user's client would, and checks it.

Exit 0 when the dims are (time, y, x), the times decode to the expected datetimes, every data
variable names a grid mapping whose CRS pyproj recognises as the expected EPSG code. Any failure
prints one line and exits 1.
"""
import argparse
import sys

import numpy as np
import pyproj
import xarray as xr


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("path")
    ap.add_argument("--times", required=True, help="expected seconds since start, comma separated")
    ap.add_argument("--start", required=True, help="run start, ISO 8601 without zone")
    ap.add_argument("--vars", required=True)
    ap.add_argument("--epsg", type=int, required=True)
    a = ap.parse_args()

    ds = xr.open_dataset(a.path)
    expected = np.datetime64(a.start) + np.array([int(float(t) * 1e9) for t in a.times.split(",")], dtype="timedelta64[ns]")
    if not np.array_equal(ds["time"].values.astype("datetime64[ns]"), expected):
        print(f"times {ds['time'].values} != {expected}")
        return 1
    for name in a.vars.split(","):
        var = ds[name]
        if var.dims != ("time", "y", "x"):
            print(f"{name}: dims {var.dims}, expected (time, y, x)")
            return 1
        mapping = var.attrs.get("grid_mapping") or var.encoding.get("grid_mapping")
        if mapping not in ds.variables:
            print(f"{name}: grid_mapping {mapping!r} not found")
            return 1
        crs = pyproj.CRS.from_cf(ds[mapping].attrs)
        if crs.to_epsg() != a.epsg:
            print(f"{name}: CRS is EPSG:{crs.to_epsg()}, expected EPSG:{a.epsg}")
            return 1
        if not np.isnan(var.values[0, 0, 0]):
            print(f"{name}: the fill value was not decoded as missing")
            return 1
    if ds.attrs.get("Conventions") != "CF-1.8":
        print(f"Conventions = {ds.attrs.get('Conventions')!r}")
        return 1
    print(f"ok: {a.path}: {dict(ds.sizes)}, CRS EPSG:{a.epsg}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
