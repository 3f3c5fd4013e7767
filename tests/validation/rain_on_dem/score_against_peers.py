#!/usr/bin/python3
"""Scores a rainflood run on a shared DEM against the peers' maps (../shared/peers/<dem>/):
CSI of depth > 0.05 m against FSM (closed) and LISFLOOD-FP's final depth, the water-level error where
both are wet, RMSE and the largest difference against LISFLOOD-FP, and the volume. Reads the GeoTIFFs
through GDAL's own command-line tool (gdal_translate to an ESRI ASCII grid), as a GIS user's client would.

Usage: score_against_peers.py RUN_DIR PEERS_DEM_DIR DEM.tif
       score_against_peers.py FINAL_DEPTH.asc PEERS_DEM_DIR DEM.tif
The second form scores a final depth map alone, on the DEM's grid: what the GPU machine's
`shallow_dem_run --out` writes (it has no GDAL); the volume and times then come from its log.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np


def read(path):
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "grid.asc")
        subprocess.run(["gdal_translate", "-q", "-of", "AAIGrid", path, out], check=True)
        header = {}
        with open(out) as f:
            for _ in range(6):
                k, v = f.readline().split()
                header[k.lower()] = float(v)
        a = np.loadtxt(out, skiprows=6)
        if "nodata_value" in header:
            a[a == header["nodata_value"]] = np.nan
        return a


def csi(a, b, thr=0.05):
    wa, wb = a > thr, b > thr
    hit = np.sum(wa & wb)
    return float(hit / max(1, np.sum(wa | wb))), int(hit), int(np.sum(wa & ~wb)), int(np.sum(~wa & wb))


def main():
    run, peers, dem_path = sys.argv[1:4]
    depth_only = run.endswith(".asc")
    ours = np.nan_to_num(read(run if depth_only else os.path.join(run, "final_depth.tif")), nan=0.0)
    ours[ours < 0] = 0
    dem = read(dem_path)
    out = {}
    for name, rel in (("fsm", "fsm-closed/final_depth.tif"), ("lisflood", "lisflood-fp/final_depth.tif")):
        ref = np.nan_to_num(read(os.path.join(peers, rel)), nan=0.0)
        ref[ref < 0] = 0
        c, hit, only_ours, only_ref = csi(ours, ref)
        both = (ours > 0.05) & (ref > 0.05)
        level = float(np.mean(np.abs((ours - ref)[both]))) if both.any() else float("nan")
        out[name] = {"csi": c, "hit": hit, "rainflood_only": only_ours, "peer_only": only_ref,
                     "level_error_m": level, "rmse_m": float(np.sqrt(np.mean((ours - ref) ** 2))),
                     "largest_difference_m": float(np.max(np.abs(ours - ref)))}
    out["valid_cells"] = int(np.sum(np.isfinite(dem)))
    if depth_only:
        print(json.dumps(out, indent=2))
        return
    summary = json.load(open(os.path.join(run, "summary.json")))
    out["volume_m3"] = summary["volume_m3"]
    out["wall_time_s"] = summary["wall_time_s"]
    out["simulated_time_s"] = summary["simulated_time_s"]
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
