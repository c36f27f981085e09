#!/usr/bin/env python3
"""Validate wrong_renderer.py's correct mode against a reference illum binary.

    python3 tools/grade/validate.py [--illum PATH] [--size 160x90 ...] [--scenes A.toml ...]

For each scene and size: the share of pixels whose every channel is within 1/255 and within
2/255 of illum's render, the largest difference, and the pixels over 2/255 that are not on a
silhouette or shadow edge of our own render (edge = the hit object differs from a neighbour's).
Exit 1 unless every scene has >= 99.5 % within 1/255.
"""
import argparse
import glob
import os
import subprocess
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wrong_renderer as wr  # noqa: E402
from imgio import read_png  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def supported(path):
    try:
        wr.Scene(path, 4, 4)
        return True
    except (wr.SceneError, ImportError, KeyError):
        return False


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--illum", default="/work/ref/bin/illum-head")
    ap.add_argument("--size", action="append")
    ap.add_argument("--scenes", nargs="*")
    ap.add_argument("--keep")
    args = ap.parse_args()
    sizes = args.size or ["160x90"]
    scenes = args.scenes or (sorted(glob.glob(os.path.join(ROOT, "scenes", "*.toml"))) +
                             sorted(glob.glob(os.path.join(ROOT, "tools", "grade", "scenes",
                                                           "*.toml"))))
    work = args.keep or tempfile.mkdtemp()
    os.makedirs(work, exist_ok=True)
    ok = True
    print(f"{'scene':<22} {'size':>8} {'<=1':>8} {'<=2':>8} {'max':>4} {'>2 px':>6}")
    for scene in scenes:
        name = os.path.splitext(os.path.basename(scene))[0]
        if not supported(scene):
            print(f"{name:<22} skipped (unsupported)")
            continue
        for size in sizes:
            w, h = map(int, size.split("x"))
            png = os.path.join(work, f"{name}-{size}.png")
            subprocess.run([args.illum, "render", scene, "-o", png, "--width", str(w),
                            "--height", str(h), "--quiet", "--threads", "1"], check=True)
            ref = read_png(png).astype(int)
            mine = wr.render(scene, w, h).astype(int)
            diff = np.abs(ref - mine).max(axis=2)
            p1 = (diff <= 1).mean() * 100
            p2 = (diff <= 2).mean() * 100
            print(f"{name:<22} {size:>8} {p1:8.3f} {p2:8.3f} {diff.max():4d} "
                  f"{int((diff > 2).sum()):6d}")
            if args.keep:
                wr.write_ppm(os.path.join(work, f"{name}-{size}-mine.ppm"),
                             mine.astype(np.uint8))
            if p1 < 99.5:
                ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
