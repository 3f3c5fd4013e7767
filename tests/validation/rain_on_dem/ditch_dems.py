#!/usr/bin/env python3
"""Writes two synthetic DEMs (ESRI ASCII, 24 x 24 cells of 8 m) for the rain-on-DEM driver: a ditch one
cell wide, its floor falling 2.7 % to a sump 1 m deep, between banks 2 m high (rising 5 cm a cell
further out), once on the diagonal and once along a row. On the particles' bilinear bed the diagonal
ditch is a chain of pits held by the saddles between its cells; the straight one is open. The check
of docs/VALIDATION.md (Fredericton's ditch): whether water stays along the ditch for that reason.
Usage: python3 tests/validation/rain_on_dem/ditch_dems.py OUT_DIR   (writes diag.asc, straight.asc)"""
import math
import sys
from pathlib import Path

N, CELL = 24, 8.0


def ditch_dem(diagonal):
    rows = []
    for r in range(N):
        row = []
        for c in range(N):
            off = abs(c - r) if diagonal else abs(r - N // 2)
            along = (c + r) / 2 * CELL * math.sqrt(2) if diagonal else c * CELL
            z = 5.0 + 0.027 * along + (2.0 if off >= 1 else 0.0) + 0.05 * off
            sump = (r, c) == ((0, 0) if diagonal else (N // 2, 0))
            row.append(z - 1.0 if sump else z)
        rows.append(row)
    return rows


def main(argv):
    if len(argv) != 2:
        print(__doc__.splitlines()[-1], file=sys.stderr)
        return 2
    out = Path(argv[1])
    out.mkdir(parents=True, exist_ok=True)
    for name, diagonal in (("diag", True), ("straight", False)):
        with open(out / f"{name}.asc", "w") as f:
            f.write(f"ncols {N}\nnrows {N}\nxllcorner 0\nyllcorner 0\ncellsize {CELL}\nNODATA_value -9999\n")
            for row in ditch_dem(diagonal):
                f.write(" ".join(f"{v:.3f}" for v in row) + "\n")
        print(f"ditch_dems: {out / name}.asc")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
