#!/usr/bin/env python3
"""Compare two 8-bit PNGs pixel by pixel (pure Python: zlib and the PNG filters, no Pillow).

    python3 tools/bench/compare_images.py A.png B.png [--diff DIFF.png] [--threshold 99.9]
                                          [--tolerance 1] [--json]

Prints the share of pixels whose every channel differs by at most --tolerance (in 1/255 steps,
default 1), the largest difference, how many pixels differ at all, and the bounding box of the
pixels over the tolerance. --diff writes an image: black where equal, grey where within the
tolerance, and |A - B| scaled x16 (clipped) in red where beyond it. Exit 0 when the share is at
least --threshold percent, 1 when it is below, 2 on bad input (different sizes, not 8-bit).
"""
import argparse
import json
import struct
import sys
import zlib


def read_png(path):
    with open(path, "rb") as fh:
        data = fh.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(f"{path}: not a PNG")
    pos, idat, hdr, palette = 8, [], None, None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        ctype = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if ctype == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif ctype == b"PLTE":
            palette = body
        elif ctype == b"IDAT":
            idat.append(body)
        elif ctype == b"IEND":
            break
    w, h, depth, ctype, _, _, interlace = hdr
    if depth != 8 or interlace != 0:
        raise ValueError(f"{path}: need an 8-bit, non-interlaced PNG (depth {depth}, "
                         f"interlace {interlace})")
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}[ctype]
    raw = zlib.decompress(b"".join(idat))
    stride = w * channels
    bpp = channels
    out = bytearray(h * stride)
    prev = bytearray(stride)
    i = 0
    for y in range(h):
        ft = raw[i]
        line = bytearray(raw[i + 1:i + 1 + stride])
        i += 1 + stride
        if ft == 1:
            for x in range(bpp, stride):
                line[x] = (line[x] + line[x - bpp]) & 255
        elif ft == 2:
            for x in range(stride):
                line[x] = (line[x] + prev[x]) & 255
        elif ft == 3:
            for x in range(stride):
                left = line[x - bpp] if x >= bpp else 0
                line[x] = (line[x] + ((left + prev[x]) >> 1)) & 255
        elif ft == 4:
            for x in range(stride):
                a = line[x - bpp] if x >= bpp else 0
                b = prev[x]
                c = prev[x - bpp] if x >= bpp else 0
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pr = a if (pa <= pb and pa <= pc) else (b if pb <= pc else c)
                line[x] = (line[x] + pr) & 255
        elif ft != 0:
            raise ValueError(f"{path}: bad filter type {ft}")
        out[y * stride:(y + 1) * stride] = line
        prev = line
    # to RGB
    if ctype == 2:
        rgb = out
    elif ctype == 6:
        rgb = bytearray(w * h * 3)
        rgb[0::3], rgb[1::3], rgb[2::3] = out[0::4], out[1::4], out[2::4]
    elif ctype == 0:
        rgb = bytearray(w * h * 3)
        rgb[0::3] = rgb[1::3] = rgb[2::3] = out
    elif ctype == 4:
        rgb = bytearray(w * h * 3)
        rgb[0::3] = rgb[1::3] = rgb[2::3] = out[0::2]
    else:  # palette
        rgb = bytearray(w * h * 3)
        for k, idx in enumerate(out):
            rgb[3 * k:3 * k + 3] = palette[3 * idx:3 * idx + 3]
    return w, h, bytes(rgb)


def write_png(path, w, h, rgb):
    raw = b"".join(b"\x00" + rgb[y * w * 3:(y + 1) * w * 3] for y in range(h))

    def chunk(t, b):
        return struct.pack(">I", len(b)) + t + b + struct.pack(">I", zlib.crc32(t + b))

    with open(path, "wb") as fh:
        fh.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                 + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def compare(a, b, tolerance=1, diff_path=None):
    wa, ha, pa = read_png(a)
    wb, hb, pb = read_png(b)
    if (wa, ha) != (wb, hb):
        raise ValueError(f"sizes differ: {a} is {wa}x{ha}, {b} is {wb}x{hb}")
    n = wa * ha
    # Per-byte absolute differences in one pass (bytes.translate is not applicable; use ints).
    d = bytes(abs(x - y) for x, y in zip(pa, pb))
    within = differ = 0
    maxd = 0
    x0, y0, x1, y1 = wa, ha, -1, -1
    diff = bytearray(n * 3) if diff_path else None
    for k in range(n):
        m = max(d[3 * k], d[3 * k + 1], d[3 * k + 2])
        if m:
            differ += 1
            if m > maxd:
                maxd = m
        if m <= tolerance:
            within += 1
            if diff is not None and m:
                diff[3 * k:3 * k + 3] = b"\x40\x40\x40"
        else:
            x, y = k % wa, k // wa
            x0, y0, x1, y1 = min(x0, x), min(y0, y), max(x1, x), max(y1, y)
            if diff is not None:
                diff[3 * k] = min(255, 16 * m)
    if diff is not None:
        write_png(diff_path, wa, ha, bytes(diff))
    return {
        "width": wa, "height": ha, "pixels": n,
        "within": within, "within_pct": 100.0 * within / n,
        "differing": differ, "max_diff": maxd, "tolerance": tolerance,
        "beyond_bbox": None if x1 < 0 else [x0, y0, x1, y1],
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--diff", help="write a difference image here")
    ap.add_argument("--threshold", type=float, default=99.9,
                    help="minimum percentage of pixels within the tolerance (default 99.9)")
    ap.add_argument("--tolerance", type=int, default=1, help="per channel, in 1/255 (default 1)")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    try:
        r = compare(a.a, a.b, a.tolerance, a.diff)
    except (OSError, ValueError, KeyError, zlib.error) as e:
        print(f"compare_images: {e}", file=sys.stderr)
        sys.exit(2)
    r["threshold_pct"] = a.threshold
    r["ok"] = r["within_pct"] >= a.threshold
    if a.json:
        print(json.dumps(r))
    else:
        print(f"{a.a} vs {a.b}: {r['width']}x{r['height']}: {r['within_pct']:.4f}% of pixels within "
              f"{r['tolerance']}/255 ({r['pixels'] - r['within']} beyond), {r['differing']} differ "
              f"at all, max difference {r['max_diff']}/255"
              + (f", beyond-tolerance pixels in x {r['beyond_bbox'][0]}..{r['beyond_bbox'][2]}, "
                 f"y {r['beyond_bbox'][1]}..{r['beyond_bbox'][3]}" if r["beyond_bbox"] else "")
              + (" -> ok" if r["ok"] else f" -> FAIL (need {a.threshold}%)"))
    sys.exit(0 if r["ok"] else 1)


if __name__ == "__main__":
    main()
