#!/usr/bin/env python3
"""Opens a run's flood.nc with xarray, as a GIS user's client would: dims (time, y, x) of the input's
size for depth, wse, speed and infiltration (cumulative: never falling); increasing times; the CRS found through grid_mapping and equal to the
input's (pyproj). Prints one line and exits 1 on the first failure."""
import argparse
import sys

import numpy as np
import pyproj
import xarray as xr


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("path")
    ap.add_argument("--nx", type=int, required=True)
    ap.add_argument("--ny", type=int, required=True)
    ap.add_argument("--crs-wkt-file", required=True)
    ap.add_argument("--min-times", type=int, default=1)
    a = ap.parse_args()
    ds = xr.open_dataset(a.path)
    expected = pyproj.CRS.from_wkt(open(a.crs_wkt_file).read())
    if ds.sizes.get("time", 0) < a.min_times:
        print(f"{ds.sizes.get('time', 0)} time slices, expected >= {a.min_times}")
        return 1
    if not np.all(np.diff(ds["time"].values.astype("datetime64[ns]").astype(np.int64)) > 0):
        print("times do not increase")
        return 1
    for name in ("depth", "wse", "speed", "infiltration"):
        v = ds[name]
        if v.dims != ("time", "y", "x") or v.shape[1:] != (a.ny, a.nx):
            print(f"{name}: dims {v.dims} shape {v.shape}, expected (time, y, x) with y={a.ny}, x={a.nx}")
            return 1
        gm = ds[v.attrs["grid_mapping"]]
        crs = pyproj.CRS.from_wkt(gm.attrs["crs_wkt"])
        if not crs.equals(expected, ignore_axis_order=True):
            print(f"{name}: CRS {crs.name} is not the input's {expected.name}")
            return 1
    depth = ds["depth"].values
    if np.nanmin(depth) < 0:
        print("negative depth")
        return 1
    f = ds["infiltration"].values
    if np.nanmin(f) < 0 or (f.shape[0] > 1 and np.nanmin(np.diff(f, axis=0)) < 0):
        print("infiltration is negative or falls over time; expected a cumulative depth")
        return 1
    if ds["infiltration"].attrs.get("units") != "m":
        print(f"infiltration units {ds['infiltration'].attrs.get('units')!r}, expected 'm'")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
