#!/usr/bin/python3
"""Opens a run's report.html in headless Chromium, as a person's browser would, and checks what it shows.

Usage: check_report_in_browser.py RUN_DIR WORK_DIR

- Chromium loads the page from disk with the network off, runs it, and dumps the rendered DOM; every
  <img> must carry data-decoded="yes" and the pixel size of its PNG beside the report, as the page's
  load handler records them from the browser's own decoding (naturalWidth, naturalHeight).
- The page's console must show no error, and no resource may fail to load.
- A screenshot of the page is taken and read back (matplotlib's PNG reader): it must not be blank,
  and it must hold the maps' blues.
Exit 0 when all hold; each failure is printed on one line and the exit code is 1.
"""
import os
import re
import shutil
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("check_report_in_browser: no Chromium on PATH; expected the Debian package chromium (scripts/setup.sh)")


def run_browser(args, work, log_name):
    base = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
            "--no-first-run", "--no-default-browser-check", "--disable-extensions",
            "--enable-logging=stderr", "--v=0", "--user-data-dir=" + os.path.join(work, "profile"),
            # No network at all: the report must be self-contained.
            "--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=127.0.0.1:9"]
    r = subprocess.run(base + args, capture_output=True, text=True, timeout=180)
    with open(os.path.join(work, log_name), "w") as f:
        f.write(r.stderr)
    return r


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def main():
    run_dir, work = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    os.makedirs(work, exist_ok=True)
    report = os.path.join(run_dir, "report.html")
    failures = []
    if not os.path.isfile(report):
        print(f"check_report_in_browser: {report} is missing")
        return 1
    url = "file://" + report

    dom = run_browser(["--virtual-time-budget=10000", "--dump-dom", url], work, "dump_dom.log")
    html = dom.stdout
    with open(os.path.join(work, "dom.html"), "w") as f:
        f.write(html)
    if dom.returncode != 0 or "<body" not in html:
        failures.append(f"chromium --dump-dom exited {dom.returncode} without a page")
    imgs = re.findall(r"<img\b[^>]*>", html)
    if len(imgs) < 3:
        failures.append(f"the rendered page has {len(imgs)} pictures; expected the 3 quicklooks")
    for tag in imgs:
        alt = re.search(r'alt="([^"]*)"', tag)
        name = alt.group(1) if alt else "?"
        decoded = re.search(r'data-decoded="(\w+)"', tag)
        w = re.search(r'data-width="(\d+)"', tag)
        h = re.search(r'data-height="(\d+)"', tag)
        if not decoded or decoded.group(1) != "yes":
            failures.append(f"picture '{name}' was not decoded by the browser ({decoded.group(1) if decoded else 'no mark'})")
            continue
        if not w or not h or int(w.group(1)) == 0 or int(h.group(1)) == 0:
            failures.append(f"picture '{name}' has no size in the browser")
    for png in ("max_depth.png", "hazard.png", "arrival_time.png"):
        path = os.path.join(run_dir, png)
        if not os.path.isfile(path):
            failures.append(f"{png} is missing beside the report")
            continue
        size = png_size(path)
        if not any(f'data-width="{size[0]}"' in t and f'data-height="{size[1]}"' in t for t in imgs):
            failures.append(f"no decoded picture in the page has the size of {png} ({size[0]} x {size[1]})")
    marker = re.search(r'data-pictures-decoded="(\d+) of (\d+)"', html)
    if not marker or marker.group(1) != marker.group(2):
        failures.append(f"the page's own count of decoded pictures: {marker.group(0) if marker else 'missing'}")
    if html.count("<svg") < 3:
        failures.append(f"the page has {html.count('<svg')} plots; expected 3 (water balance, wet area, largest depth)")

    shot_path = os.path.join(work, "report_screenshot.png")
    shot = run_browser(["--virtual-time-budget=10000", "--hide-scrollbars", "--window-size=1200,2400",
                        "--screenshot=" + shot_path, url], work, "screenshot.log")
    for log in (dom.stderr, shot.stderr):
        for line in log.splitlines():
            if "CONSOLE" in line and ("Uncaught" in line or "Error" in line):
                failures.append("console: " + line.strip()[:300])
            if "net::ERR_" in line and "file://" in line:
                failures.append("a resource failed to load: " + line.strip()[:300])
    if not os.path.isfile(shot_path):
        failures.append(f"chromium --screenshot wrote no picture (exit {shot.returncode})")
    else:
        img = mpimg.imread(shot_path)[:, :, :3]
        if img.shape[0] < 1000 or img.shape[1] < 1000:
            failures.append(f"the screenshot is {img.shape[1]} x {img.shape[0]} px; expected 1200 x 2400")
        if float(img.std()) < 0.02:
            failures.append("the screenshot is blank")
        blue = (img[:, :, 2] > img[:, :, 0] + 0.15).mean()
        if blue < 0.001:
            failures.append(f"the screenshot shows no water blue ({100 * blue:.3f} % of its pixels)")
    for f in failures:
        print("check_report_in_browser: " + f)
    if not failures:
        print(f"check_report_in_browser: {len(imgs)} pictures decoded, {html.count('<svg')} plots, no console error; "
              f"screenshot {shot_path}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
