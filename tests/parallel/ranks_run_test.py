#!/usr/bin/env python3
"""`mpirun -np N rainflood run` as users run it (issue 22), read back with GDAL as a GIS user would.

1. The sample DEM's demo storm on 1, 2 and 4 ranks: every GeoTIFF product, flood.nc's depth slices,
   mass_balance.csv and summary.json's volumes must be the same, bit for bit.
2. One rank of two killed (SIGKILL, by the run's fault hook at 120 s simulated, after the second
   checkpoint): mpirun fails, the checkpoint from the last output time stays valid, and `--resume` on two
   ranks ends with the products of a run never interrupted.

Usage: ranks_run_test.py RAINFLOOD MPIEXEC SCENARIO WORKDIR
"""
import csv
import json
import os
import shutil
import subprocess
import sys
import time

import numpy as np
from osgeo import gdal

gdal.UseExceptions()
rainflood, mpiexec, scenario, work = sys.argv[1:5]
env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")
failures = []


def run(ranks, out, *extra, check=True):
    cmd = [mpiexec, "--oversubscribe", "-np", str(ranks), rainflood, "run", scenario, "--set", f"run.out={out}", *extra]
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if check and p.returncode != 0:
        sys.exit(f"FAIL: {' '.join(cmd)} exited {p.returncode}:\n{p.stderr[-3000:]}")
    return p


def rasters(out):
    names = sorted(f for f in os.listdir(out) if f.endswith(".tif"))
    arrays = {f: gdal.Open(os.path.join(out, f)).ReadAsArray() for f in names}
    nc = gdal.Open(f'NETCDF:"{os.path.join(out, "flood.nc")}":depth')
    arrays["flood.nc:depth"] = nc.ReadAsArray()
    return arrays


def balance(out):
    with open(os.path.join(out, "mass_balance.csv")) as f:
        return [row for row in csv.reader(f)]


def volumes(out):
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)["volume_m3"]


def same(a_out, b_out, what):
    a, b = rasters(a_out), rasters(b_out)
    if sorted(a) != sorted(b):
        failures.append(f"{what}: products differ: {sorted(a)} vs {sorted(b)}")
        return
    for name in a:
        if a[name].shape != b[name].shape or not np.array_equal(a[name], b[name], equal_nan=True):
            diff = np.nanmax(np.abs(a[name].astype(float) - b[name].astype(float)))
            failures.append(f"{what}: {name} differs (largest difference {diff})")
    # The balance rows without the wall-clock-free columns' formatting changing: the whole rows.
    if balance(a_out) != balance(b_out):
        failures.append(f"{what}: mass_balance.csv differs")
    if volumes(a_out) != volumes(b_out):
        failures.append(f"{what}: summary.json volumes differ: {volumes(a_out)} vs {volumes(b_out)}")
    print(f"{what}: {len(a)} rasters, {len(balance(a_out)) - 1} balance rows compared")


shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
# The CPU backend: bit for bit over any rank count. (On a GPU machine one rank would run the CUDA
# solver and several the CPU solver with their passes on the GPU, which agree to a tolerance.)
short = ["--set", "run.end_hours=0.1", "--set", "run.output_every_s=120", "--set", "run.backend=cpu"]
outs = {}
for ranks in (1, 2, 4):
    outs[ranks] = os.path.join(work, f"ranks{ranks}")
    t0 = time.time()
    run(ranks, outs[ranks], *short)
    with open(os.path.join(outs[ranks], "summary.json")) as f:
        s = json.load(f)
    print(f"{ranks} rank(s): {time.time() - t0:.1f} s wall, ranks in summary.json {s['ranks']}, balance closes {s['mass_balance_closes']}")
    if s["ranks"] != ranks or not s["mass_balance_closes"]:
        failures.append(f"{ranks} ranks: summary.json says ranks {s['ranks']}, closes {s['mass_balance_closes']}")
same(outs[1], outs[2], "2 ranks against 1")
same(outs[1], outs[4], "4 ranks against 1")

# A rank killed: the run stops, the last checkpoint stays valid, and --resume finishes it.
longer = ["--set", "run.end_hours=0.2", "--set", "run.output_every_s=60", "--set", "run.backend=cpu"]
straight = os.path.join(work, "straight")
run(1, straight, *longer)
killed = os.path.join(work, "killed")
cmd = [mpiexec, "--oversubscribe", "-np", "2", rainflood, "run", scenario, "--set", f"run.out={killed}", *longer]
# Rank 1 kills itself (SIGKILL) at the end of the step that reaches 120 s simulated, after that step's
# checkpoint: a fault at a simulated time (RAINFLOOD_FAULT_KILL_RANK_AT_S), so no race with the run.
checkpoint = os.path.join(killed, "checkpoint.bin")
launcher = subprocess.Popen(cmd, env={**env, "RAINFLOOD_FAULT_KILL_RANK_AT_S": "1:120"}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
_, err = launcher.communicate()
said = [l.strip() for l in err.splitlines() if "noticed" in l or "exited on signal" in l]
print(f"rank 1 killed at 120 s simulated; mpirun exited {launcher.returncode}: {said[:1]}")
if launcher.returncode == 0:
    failures.append("mpirun exited 0 after a rank was killed")
if not os.path.exists(checkpoint):
    failures.append("no checkpoint after the kill")
p = subprocess.run([mpiexec, "--oversubscribe", "-np", "2", rainflood, "run", "--resume", killed], env=env, capture_output=True, text=True)
if p.returncode != 0:
    failures.append(f"--resume after the kill exited {p.returncode}: {p.stderr[-2000:]}")
else:
    resumed_line = [l for l in p.stderr.splitlines() if "resuming" in l]
    print(f"resumed: {resumed_line[:1]}")
    same(straight, killed, "killed at a rank and resumed, against uninterrupted")

if failures:
    print("FAIL:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("PASS")
