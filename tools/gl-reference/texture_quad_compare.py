#!/usr/bin/env python3
"""Compare a render of the texture-quad fixture's scene.toml with llvmpipe's gl.png, by bands
of image rows.

    python3 tools/gl-reference/texture_quad_compare.py IMAGE.png [--gl GL.png] [--json]
        [--bands far:56:90,middle:90:150,near:150:240]

Per band (rows [start, end), top row 0) and for the whole covered area, it prints over the
covered pixels (those where either image differs from the background colour) the mean and max
absolute byte difference (the largest of R, G, B per pixel) and the share of pixels within 2,
8 and 32 of 255. It also prints the coverage mismatch (a pixel that is background in one image
only) and each band's mean byte value in both, which tells a blurrier or sharper filter from a
brighter or darker one. The default bands are taken from gl.png: "horizon" is the rows from
the first covered row where GL is a flat grey (every covered pixel equal), "far" the next
third of the remaining covered rows, "middle" and "near" the two thirds below.

Reads PNGs with tools/bench/compare_images.py (zlib and the PNG filters; no Pillow). Exit
status 0, or 2 on bad input (sizes differ, not PNG).
"""

import argparse
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "bench"))
import compare_images  # noqa: E402

FIXTURE = os.path.join(ROOT, "crates", "illum", "tests", "fixtures", "texture-quad")
BACKGROUND = np.array([51, 102, 204], dtype=np.uint8)  # [0.2, 0.4, 0.8] in scene.toml


def read(path):
    w, h, rgb = compare_images.read_png(path)
    return np.frombuffer(rgb, dtype=np.uint8).reshape(h, w, 3)


def default_bands(gl):
    cov = np.any(gl != BACKGROUND, axis=2)
    rows = np.nonzero(cov.any(axis=1))[0]
    if not len(rows):
        return [("all", 0, gl.shape[0])]
    first, end = int(rows[0]), int(rows[-1]) + 1
    flat = first
    while flat < end:
        px = gl[flat][cov[flat]]
        if len(px) and np.all(px == px[0]):
            flat += 1
        else:
            break
    bands = []
    if flat > first:
        bands.append(("horizon", first, flat))
    n = end - flat
    a, b = flat + n // 3, flat + 2 * n // 3
    bands += [("far", flat, a), ("middle", a, b), ("near", b, end)]
    return [bd for bd in bands if bd[2] > bd[1]]


def stats(a, b, mask):
    d = np.abs(a.astype(np.int16) - b.astype(np.int16)).max(axis=2)[mask]
    n = int(d.size)
    if n == 0:
        return {"pixels": 0}
    return {
        "pixels": n,
        "mean_abs": float(d.mean()),
        "max_abs": int(d.max()),
        "within_2": float((d <= 2).mean()),
        "within_8": float((d <= 8).mean()),
        "within_32": float((d <= 32).mean()),
        "mean_image": float(a[mask].mean()),
        "mean_gl": float(b[mask].mean()),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("image", help="the render to check (PNG, 8-bit)")
    ap.add_argument("--gl", default=os.path.join(FIXTURE, "gl.png"), help="default: %(default)s")
    ap.add_argument("--bands", help="NAME:START:END,... in rows (top row 0, END exclusive)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    args = ap.parse_args()
    try:
        img, gl = read(args.image), read(args.gl)
    except (OSError, ValueError) as e:
        print("texture_quad_compare: %s" % e, file=sys.stderr)
        return 2
    if img.shape != gl.shape:
        print("texture_quad_compare: sizes differ: %dx%d vs %dx%d"
              % (img.shape[1], img.shape[0], gl.shape[1], gl.shape[0]), file=sys.stderr)
        return 2
    if args.bands:
        bands = []
        for part in args.bands.split(","):
            name, s, e = part.split(":")
            bands.append((name, int(s), int(e)))
    else:
        bands = default_bands(gl)

    cov_i, cov_g = np.any(img != BACKGROUND, axis=2), np.any(gl != BACKGROUND, axis=2)
    covered = cov_i | cov_g
    out = {"coverage_mismatch": int((cov_i != cov_g).sum()), "covered": int(covered.sum()),
           "bands": []}
    for name, s, e in bands:
        m = np.zeros_like(covered)
        m[s:e] = covered[s:e]
        out["bands"].append(dict(name=name, rows=[s, e], **stats(img, gl, m)))
    out["all"] = dict(name="all covered", rows=[0, gl.shape[0]], **stats(img, gl, covered))

    if args.json:
        print(json.dumps(out, indent=1))
        return 0
    print("coverage mismatch: %d pixels (of %d covered)" % (out["coverage_mismatch"],
                                                           out["covered"]))
    print("%-12s %9s %7s %6s %5s %7s %7s %7s %7s %7s" % (
        "band", "rows", "pixels", "mean", "max", "<=2", "<=8", "<=32", "img", "gl"))
    for r in out["bands"] + [out["all"]]:
        if r["pixels"] == 0:
            print("%-12s %4d-%-4d %7d" % (r["name"], r["rows"][0], r["rows"][1] - 1, 0))
            continue
        print("%-12s %4d-%-4d %7d %6.2f %5d %6.2f%% %6.2f%% %6.2f%% %7.2f %7.2f" % (
            r["name"], r["rows"][0], r["rows"][1] - 1, r["pixels"], r["mean_abs"], r["max_abs"],
            100 * r["within_2"], 100 * r["within_8"], 100 * r["within_32"],
            r["mean_image"], r["mean_gl"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
