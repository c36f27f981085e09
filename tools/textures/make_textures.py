#!/usr/bin/env python3
"""Write the test textures of illum into scenes/textures/ (Python 3 standard library only).

    python3 tools/textures/make_textures.py [--out DIR] [--check]

The output is deterministic: the PNGs carry only IHDR, IDAT and IEND (no time stamp, no
gamma or colour chunks), every row uses filter 0 (None) and IDAT is zlib level 9, so the
same Python gives the same bytes. --check decodes every file written (with the small
decoder below, all five PNG filters) and compares it texel by texel with what was meant.

Conventions
-----------
Texel (i, j) is column i (0 = left) and row j (0 = the TOP row of the image, the first row
in the file). OBJ/MTL texture coordinates put v = 0 at the BOTTOM row, so the centre of
texel (i, j) of a W x H image is

    u = (i + 0.5) / W,    v = 1 - (j + 0.5) / H.

Files
-----
checker-8x8.png       8x8 RGB 8-bit: (255,255,255) when (i + j) is even, else (0,0,0).
                      Texel (0,0), the top-left, is white.
ramp-5x3.png          5x3 RGB 8-bit (odd sizes): texel (i, j) = (50*i, 100*j, 200) exactly.
ramp16-4x2.png        4x2 RGB 16-bit: texel (i, j) = (16384*i, 65535*j, 32768).
rgba-cutout-4x4.png   4x4 RGBA 8-bit: colour (255,255,255) everywhere; alpha 255 in
                      columns 0 and 1 (u < 0.5), alpha 0 in columns 2 and 3 (u > 0.5).
bumps-height.png      256x256 greyscale 16-bit height map h(u, v) in [0, 1], stored as
                      floor(h * 65535 + 0.5): an 8x8 grid of round bumps (see below).
bumps-normal.png      256x256 RGB 8-bit tangent-space normal map of the same h.
normal-flat-2x2.png   2x2 RGB 8-bit, every texel (128, 128, 255).
normal-tilt-2x2.png   2x2 RGB 8-bit, every texel (218, 128, 218).

The height field
----------------
Bumps sit on a grid of pitch P = 1/8 (32 texels), centred at u_c = (k + 0.5)/8,
v_c = (l + 0.5)/8 for k, l = 0..7, with radius R = 3/64 (12 texels; R < P/2, so the
ground between bumps is flat, every bump lies inside its own cell and the map tiles
seamlessly). With du = u - u_c, dv = v - v_c of the nearest centre and q = (du² + dv²)/R²,

    h = (1 - q)³                  for q < 1,   else 0,
    ∂h/∂u = -6 (1 - q)² du / R²,  ∂h/∂v = -6 (1 - q)² dv / R²   (for q < 1, else 0),

in texture units (u, v each run 0..1 across the whole image; per texel, divide by 256).
The cube (rather than (1 - q)²) makes h C2 at the rim r = R: h, its slope and its
curvature all reach 0 there, so a normal taken from central differences of the height
map (s·(h[i+1] - h[i-1])·256/2) agrees with the slopes decoded from this normal map
to within 0.024, 8-bit rounding included (with (1 - q)² the rim texels would be off by
0.09). The largest slope, at r = R/√5, is 96 / (25√5 R) = 2048/(25√5) ≈ 36.636 per
texture unit (≈ 0.1431 per texel).
Bump centres fall between texels (at pixel coordinate 32k + 16), so the texels of a bump
are symmetric about its centre; the four highest, at r = √2/512 (q = 1/288), have
h = (287/288)³ ≈ 0.98962, stored as 64855.

The normal map
--------------
Strength s = BUMP_STRENGTH = 1/32. For every texel, at its centre (u, v) above,

    n = normalize(-s ∂h/∂u, -s ∂h/∂v, 1)
    byte = floor((n * 0.5 + 0.5) * 255 + 0.5)           (round half up, per channel)

red = +u (towards the right), green = +v (OpenGL convention, +Y up: towards the image's
TOP row, since v grows upwards), blue = the surface normal. n is the normal of the
displaced surface P + s·h·N on a flat patch whose texture coordinates are isometric
(one texture unit = one unit of length along T = ∂P/∂u and B = ∂P/∂v, with T, B, N
orthonormal). It therefore matches a `bump -bm 0.03125 bumps-height.png` that displaces
by bm·h with h in [0, 1] and gradients taken per texture unit; a renderer that takes the
height gradient per texel would need bm = s·256 = 8 for the same normals. The steepest
normal is tilted atan(s · 36.636) = atan(1.1449) ≈ 48.87° from the surface normal.
Decoding n = byte/255·2 - 1: the flat ground is (128,128,255) → (0.00392, 0.00392, 1).

The two 2x2 normal maps, decoded as n = byte/255·2 - 1 (and then normalised):
  normal-flat-2x2  (128,128,255) → (0.003922, 0.003922, 1.000000), |n| = 1.000015,
                   normalised (0.003922, 0.003922, 0.999985): 0.3178° off +z.
  normal-tilt-2x2  (218,128,218) → (0.709804, 0.003922, 0.709804), |n| = 1.003822,
                   normalised (0.707101, 0.003907, 0.707101): atan(x/z) = 45° exactly toward +u,
                   0.22° toward +v. It is the encoding of (sin 45°, 0, cos 45°):
                   (0.70711·0.5 + 0.5)·255 = 217.66 → 218.

Licence: the generated files are part of illum, MIT OR Apache-2.0.
"""
import argparse
import json
import math
import os
import struct
import sys
import zlib

BUMP_GRID = 8  # bumps per side
BUMP_RADIUS = 3.0 / 64.0  # texture units
BUMP_STRENGTH = 1.0 / 32.0  # s in n = normalize(-s dh/du, -s dh/dv, 1)
BUMP_SIZE = 256  # texels per side

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_OUT = os.path.normpath(os.path.join(HERE, "..", "..", "scenes", "textures"))

COLOR_TYPES = {1: 0, 3: 2, 4: 6}  # channels -> PNG colour type (grey, RGB, RGBA)


# ---------------------------------------------------------------- PNG writing / reading


def _chunk(kind, data):
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def encode_png(width, height, depth, channels, rows):
    """rows: a list of `height` lists of width*channels integers (0..2^depth - 1)."""
    raw = bytearray()
    for row in rows:
        assert len(row) == width * channels
        raw.append(0)  # filter: None
        if depth == 8:
            raw += bytes(row)
        else:
            raw += struct.pack(">%dH" % len(row), *row)
    ihdr = struct.pack(">IIBBBBB", width, height, depth, COLOR_TYPES[channels], 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", ihdr)
            + _chunk(b"IDAT", zlib.compress(bytes(raw), 9)) + _chunk(b"IEND", b""))


def decode_png(data):
    """(width, height, depth, channels, rows) of a non-interlaced grey/RGB/RGBA PNG."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])
        if crc != zlib.crc32(kind + body) & 0xFFFFFFFF:
            raise ValueError("bad CRC in %r" % kind)
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
        pos += 12 + length
    width, height, depth, ctype, _, _, interlace = ihdr
    channels = {v: k for k, v in COLOR_TYPES.items()}[ctype]
    if interlace or depth not in (8, 16):
        raise ValueError("unsupported PNG")
    bpp = channels * depth // 8
    stride = width * bpp
    raw = zlib.decompress(idat)
    if len(raw) != height * (stride + 1):
        raise ValueError("IDAT size")
    prev = bytearray(stride)
    rows = []
    for y in range(height):
        ftype = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if ftype == 1:
                line[x] = (line[x] + a) & 255
            elif ftype == 2:
                line[x] = (line[x] + b) & 255
            elif ftype == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif ftype == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[x] = (line[x] + pred) & 255
            elif ftype != 0:
                raise ValueError("bad filter")
        prev = line
        if depth == 8:
            rows.append(list(line))
        else:
            rows.append(list(struct.unpack(">%dH" % (stride // 2), bytes(line))))
    return width, height, depth, channels, rows


# ---------------------------------------------------------------- the textures


def uniform(width, height, texel):
    return [list(texel) * width for _ in range(height)]


def checker():
    return [[c for i in range(8) for c in ((255,) * 3 if (i + j) % 2 == 0 else (0,) * 3)]
            for j in range(8)]


def ramp():
    return [[c for i in range(5) for c in (50 * i, 100 * j, 200)] for j in range(3)]


def ramp16():
    return [[c for i in range(4) for c in (16384 * i, 65535 * j, 32768)] for j in range(2)]


def cutout():
    return [[c for i in range(4) for c in (255, 255, 255, 255 if i < 2 else 0)]
            for j in range(4)]


def bump(u, v):
    """(h, dh/du, dh/dv) of the bump field at texture coordinates (u, v)."""
    pitch = 1.0 / BUMP_GRID
    du = u - (math.floor(u / pitch) + 0.5) * pitch
    dv = v - (math.floor(v / pitch) + 0.5) * pitch
    r2 = BUMP_RADIUS * BUMP_RADIUS
    q = (du * du + dv * dv) / r2
    if q >= 1.0:
        return 0.0, 0.0, 0.0
    w = 1.0 - q
    return w ** 3, -6.0 * w * w * du / r2, -6.0 * w * w * dv / r2


def texel_uv(i, j, width, height):
    return (i + 0.5) / width, 1.0 - (j + 0.5) / height


def round_half_up(x):
    return int(math.floor(x + 0.5))


def bumps_height():
    n = BUMP_SIZE
    return [[round_half_up(bump(*texel_uv(i, j, n, n))[0] * 65535) for i in range(n)]
            for j in range(n)]


def encode_normal(nx, ny, nz):
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    return [round_half_up((c / length * 0.5 + 0.5) * 255) for c in (nx, ny, nz)]


def bumps_normal():
    n, s = BUMP_SIZE, BUMP_STRENGTH
    rows = []
    for j in range(n):
        row = []
        for i in range(n):
            _, hu, hv = bump(*texel_uv(i, j, n, n))
            row += encode_normal(-s * hu, -s * hv, 1.0)
        rows.append(row)
    return rows


# name, width, height, bit depth, channels, builder, description
TEXTURES = [
    ("checker-8x8.png", 8, 8, 8, 3, checker,
     "checkerboard: texel (i, j) (column i, row j from the top) is (255,255,255) when i+j is "
     "even, else (0,0,0); the top-left texel is white"),
    ("ramp-5x3.png", 5, 3, 8, 3, ramp,
     "odd-sized ramp: texel (i, j) = (50*i, 100*j, 200)"),
    ("ramp16-4x2.png", 4, 2, 16, 3, ramp16,
     "16-bit ramp: texel (i, j) = (16384*i, 65535*j, 32768)"),
    ("rgba-cutout-4x4.png", 4, 4, 8, 4, cutout,
     "cut-out: white everywhere, alpha 255 in columns 0-1 (u < 0.5), alpha 0 in columns 2-3"),
    ("bumps-height.png", 256, 256, 16, 1, bumps_height,
     "height map, h = round(65535 * h(u,v)): 8x8 round bumps h = (1 - (r/R)^2)^3, R = 3/64 "
     "texture units (12 texels), pitch 1/8, centres ((k+0.5)/8, (l+0.5)/8); tiles seamlessly"),
    ("bumps-normal.png", 256, 256, 8, 3, bumps_normal,
     "tangent-space normal map (OpenGL, green = +v = towards the top row) of bumps-height: "
     "n = normalize(-s dh/du, -s dh/dv, 1), s = 1/32, derivatives per texture unit, "
     "byte = floor((n/2 + 1/2) * 255 + 1/2)"),
    ("normal-flat-2x2.png", 2, 2, 8, 3, lambda: uniform(2, 2, (128, 128, 255)),
     "flat normal map, all (128,128,255) = (0.003922, 0.003922, 1) decoded as byte/255*2-1"),
    ("normal-tilt-2x2.png", 2, 2, 8, 3, lambda: uniform(2, 2, (218, 128, 218)),
     "tilted normal map, all (218,128,218) = (0.709804, 0.003922, 0.709804) decoded as "
     "byte/255*2-1, normalised (0.707101, 0.003907, 0.707101): 45 degrees toward +u"),
]

CREDITS = """\
# Textures used by the tests and example scenes

Every file here is generated by `tools/textures/make_textures.py` (Python 3 standard
library only; run `python3 tools/textures/make_textures.py --check` to rewrite and
verify them). `textures.json` lists each file's size, bit depth, channels and content;
the script's docstring gives the exact texel values and the normal-map formula.

| file | source | licence |
|---|---|---|
""" + "".join("| `%s` | generated by `tools/textures/make_textures.py` | MIT OR Apache-2.0, "
              "as the project |\n" % t[0] for t in TEXTURES) + """\
| `textures.json`, `CREDITS.md` | generated by `tools/textures/make_textures.py` | MIT OR Apache-2.0, as the project |
"""


def manifest():
    return {
        "generator": "tools/textures/make_textures.py",
        "licence": "MIT OR Apache-2.0",
        "texel_convention": "texel (i, j) is column i from the left, row j from the top; "
                            "its centre is u = (i + 0.5)/W, v = 1 - (j + 0.5)/H "
                            "(OBJ v = 0 is the bottom row)",
        "textures": [
            {"file": name, "width": w, "height": h, "bit_depth": d, "channels": c,
             "color_type": {1: "grey", 3: "RGB", 4: "RGBA"}[c], "description": desc}
            for name, w, h, d, c, _, desc in TEXTURES
        ],
        "bumps": {"grid": BUMP_GRID, "radius": "3/64", "strength": "1/32",
                  "height": "(1 - (r/R)^2)^3 for r < R, else 0",
                  "normal": "normalize(-s dh/du, -s dh/dv, 1), u and v in [0,1] per texture",
                  "encoding": "floor((n * 0.5 + 0.5) * 255 + 0.5)"},
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=DEFAULT_OUT)
    ap.add_argument("--check", action="store_true",
                    help="decode every file written and compare it with what was meant")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    failed = False
    for name, w, h, d, c, build, _ in TEXTURES:
        rows = build()
        data = encode_png(w, h, d, c, rows)
        path = os.path.join(args.out, name)
        with open(path, "wb") as fh:
            fh.write(data)
        if args.check:
            with open(path, "rb") as fh:
                got = decode_png(fh.read())
            ok = got == (w, h, d, c, rows)
            failed |= not ok
            print("%-22s %3dx%-3d %2d-bit %d ch  %s" % (name, w, h, d, c,
                                                    "ok" if ok else "MISMATCH"))
    with open(os.path.join(args.out, "textures.json"), "w") as fh:
        json.dump(manifest(), fh, indent=2)
        fh.write("\n")
    with open(os.path.join(args.out, "CREDITS.md"), "w") as fh:
        fh.write(CREDITS)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
