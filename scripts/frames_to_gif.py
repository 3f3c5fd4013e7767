#!/usr/bin/env python3
"""Assembles `rainflood render` frames (DIR/frame_*.png) into an animated GIF, for docs and reports
where an MP4 (`render --video`, ffmpeg) will not do. Needs python3-pil (Pillow).

Usage: python3 scripts/frames_to_gif.py FRAMES_DIR OUT.gif [--ms-per-frame 600] [--colours 128]
"""
import argparse
import glob
import os
import sys


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("frames", help="folder with frame_00000.png ...")
    ap.add_argument("out", help="the GIF to write")
    ap.add_argument("--ms-per-frame", type=int, default=600)
    ap.add_argument("--colours", type=int, default=128, help="palette size (at most 256)")
    a = ap.parse_args()
    try:
        from PIL import Image
    except ImportError:
        print("frames_to_gif.py: Pillow is not installed; expected python3-pil (apt-get install python3-pil)", file=sys.stderr)
        return 2
    files = sorted(glob.glob(os.path.join(a.frames, "frame_*.png")))
    if not files:
        print(f"frames_to_gif.py: {a.frames}: no frame_*.png; expected the --out folder of rainflood render", file=sys.stderr)
        return 2
    frames = [Image.open(f).convert("RGB").quantize(colors=min(256, a.colours), method=Image.Quantize.MEDIANCUT) for f in files]
    tmp = a.out + ".part"
    frames[0].save(tmp, format="GIF", save_all=True, append_images=frames[1:], duration=a.ms_per_frame, loop=0, optimize=True)
    os.replace(tmp, a.out)
    print(f"frames_to_gif.py: {len(files)} frames -> {a.out} ({os.path.getsize(a.out)} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
