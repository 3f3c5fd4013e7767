#!/usr/bin/python3
"""Checks the QGIS styles beside a run's GeoTIFF products, as QGIS would need them.

Usage: check_styles.py RUN_DIR

For every product GeoTIFF there must be "<name>.qml" beside it that
- parses as XML (Python's ElementTree) with the root <qgis> and one singlebandpseudocolor renderer;
- names band 1, which must exist in the raster (gdalinfo -json reads the raster independently);
- covers the raster's value range (gdalinfo -mm): classificationMin <= the smallest value and
  classificationMax >= the largest, without being more than 2.5 x the largest (ramps only);
- lists colour ramp items in ascending order, each with a #rrggbb colour, inside the range;
- items with alpha 0 (dry cells drawn transparent) are left out of the checks on the classes;
- for hazard.qml: the classes of the hazard rating at 0.75, 1.25 and 2.0 and an open last class.
Exit 0 when all hold; each failure is one line and the exit code is 1.
"""
import json
import math
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

PRODUCTS = ["max_depth", "max_speed", "time_of_max_depth", "arrival_time", "duration", "hazard", "final_depth"]


def raster_facts(tif):
    out = subprocess.run(["gdalinfo", "-json", "-mm", tif], capture_output=True, text=True, check=True).stdout
    info = json.loads(out)
    bands = info["bands"]
    b = bands[0]
    lo = b.get("computedMin", math.nan)
    hi = b.get("computedMax", math.nan)
    return len(bands), lo, hi


def number(text):
    return math.inf if text == "inf" else float(text)


def check(run_dir, name, failures):
    tif = os.path.join(run_dir, name + ".tif")
    qml = os.path.join(run_dir, name + ".qml")
    if not os.path.isfile(qml):
        failures.append(f"{qml} is missing")
        return
    try:
        root = ET.parse(qml).getroot()
    except ET.ParseError as e:
        failures.append(f"{qml}: not valid XML ({e})")
        return
    if root.tag != "qgis":
        failures.append(f"{qml}: the root element is <{root.tag}>; expected <qgis>")
    renderers = root.findall("./pipe/rasterrenderer")
    if len(renderers) != 1 or renderers[0].get("type") != "singlebandpseudocolor":
        failures.append(f"{qml}: expected one singlebandpseudocolor rasterrenderer under <pipe>")
        return
    r = renderers[0]
    bands, lo, hi = raster_facts(tif)
    band = int(r.get("band", "0"))
    if band < 1 or band > bands:
        failures.append(f"{qml}: names band {band}; {tif} has {bands}")
    cmin, cmax = float(r.get("classificationMin")), float(r.get("classificationMax"))
    shader = r.find("./rastershader/colorrampshader")
    if shader is None:
        failures.append(f"{qml}: no colorrampshader")
        return
    # Items drawn transparent (alpha 0: dry cells) are not classes.
    items = [i for i in shader.findall("item") if i.get("alpha", "255") != "0"]
    values = [number(i.get("value")) for i in items]
    if len(items) < 2:
        failures.append(f"{qml}: {len(items)} colour items; expected at least 2")
    if values != sorted(values):
        failures.append(f"{qml}: item values {values} are not ascending")
    for i in items:
        if not re.fullmatch(r"#[0-9a-f]{6}", i.get("color", "")):
            failures.append(f"{qml}: item colour {i.get('color')!r} is not #rrggbb")
    if not math.isnan(lo) and cmin > lo + 1e-6:
        failures.append(f"{qml}: classificationMin {cmin} is above the raster's smallest value {lo}")
    if not math.isnan(hi) and cmax < hi - 1e-6:
        failures.append(f"{qml}: classificationMax {cmax} is below the raster's largest value {hi}")
    if name == "hazard":
        if shader.get("colorRampType") != "DISCRETE":
            failures.append(f"{qml}: expected DISCRETE classes")
        if values[:3] != [0.75, 1.25, 2.0] or not math.isinf(values[-1]):
            failures.append(f"{qml}: class limits {values}; expected 0.75, 1.25, 2.0 and inf")
    else:
        if shader.get("colorRampType") != "INTERPOLATED":
            failures.append(f"{qml}: expected an INTERPOLATED ramp")
        if hi > 0 and cmax > 2.5 * hi + 1e-9:
            failures.append(f"{qml}: classificationMax {cmax} is more than 2.5 x the raster's largest value {hi}")
        if any(v < cmin - 1e-9 or v > cmax + 1e-9 for v in values):
            failures.append(f"{qml}: item values {values} leave the range [{cmin}, {cmax}]")


def main():
    run_dir = sys.argv[1]
    failures = []
    for name in PRODUCTS:
        check(run_dir, name, failures)
    for f in failures:
        print("check_styles: " + f)
    if not failures:
        print(f"check_styles: {len(PRODUCTS)} styles are valid QGIS raster styles that fit their rasters")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
