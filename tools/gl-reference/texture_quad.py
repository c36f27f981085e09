#!/usr/bin/env python3
"""Make the texture-quad fixture: a checkerboard quad receding to the horizon, drawn by Mesa's
llvmpipe (headless OSMesa) with GL_LINEAR_MIPMAP_LINEAR, for illum's textures to be compared with.

    python3 tools/gl-reference/texture_quad.py [--out DIR] [--ss 16] \
        [--geometry-check ILLUM_BIN]

(PYOPENGL_PLATFORM is set to osmesa when unset.)  Writes into DIR (default
crates/illum/tests/fixtures/texture-quad):

  checker.png   the texture: 256x256 RGB, squares of 16 texels, 0 and 255 (the top-left
                square black); it averages to exactly 0.5 over any whole repeat
  quad.obj      one quad on y = 0, x in [-1000, 1000], z in [-1000, 10], two triangles,
                vt = (x/4, -z/4): one repeat of the texture per 4 world units
  scene.toml    illum's scene: 320x240, the camera 1 unit above the plane looking 14 degrees
                down, `ambient` shading so that a pixel is its texel (map_kd, colorspace linear)
  gl.png        llvmpipe's picture, top row first, 8-bit RGB
  gl-ss16.png   with --ss N (N > 1): the same drawn at N x N times the size and box-averaged
                (still LINEAR_MIPMAP_LINEAR, mag LINEAR), a sharper estimate of the pixel's
                true average

--geometry-check ILLUM_BIN also renders the scene's geometry with a plain white material in
illum (a temporary copy of scene.toml without map_kd) and a constant white quad in GL, and
prints the share of pixels where both agree on quad versus background.

The GL state (fixed function, compatibility profile):
  * projection = gluPerspective(fov_y, w/h, 0.05, 5000), modelview = gluLookAt(eye, look_at,
    up), both built here in float64 (no GLU needed) and loaded with glLoadMatrixd;
    glViewport(0, 0, w, h); GL samples at pixel centres, and the rows read back bottom-up are
    flipped, so row 0 is the top, as in illum;
  * no lighting, no depth test, no dithering, no blending; glClearColor(background);
  * GL_TEXTURE_2D, GL_TEXTURE_ENV_MODE GL_REPLACE (fragment colour = texel), GL_REPEAT in s
    and t, min GL_LINEAR_MIPMAP_LINEAR, mag GL_LINEAR, no anisotropy, GL_RGB8;
  * the mip chain is made here, not by glGenerateMipmap: level k+1 = the 2x2 box average of
    level k's float values (level 0 = bytes/255; the averages are kept unrounded from level to
    level), each level rounded half up to 8 bits (round(255 v), as GL stores a float in an
    8-bit texel) and uploaded with glTexImage2D(level k).  For this texture levels 0-4 are
    exactly 0/255 (squares of 16, 8, 4, 2, 1 texels) and levels 5-8 are uniformly 0.5, stored
    as 128;
  * texture rows are uploaded bottom row of the PNG first, so GL's t = 0 is the PNG's bottom
    row, which is illum's convention (v = 0 is the image's bottom row).
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

import numpy as np  # noqa: E402
from OpenGL import GL, osmesa  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools", "bench"))
import compare_images  # noqa: E402  (the project's PNG reader/writer, pure Python)
from gl_reference import GLFailure, _check  # noqa: E402  (the conformance harness's)

DEFAULT_OUT = os.path.join(ROOT, "crates", "illum", "tests", "fixtures", "texture-quad")

# ---------------------------------------------------------------------------- the fixture

TEX = 256          # texture side, texels
SQUARE = 16        # checker square side, texels
WIDTH, HEIGHT = 320, 240
BACKGROUND = (0.2, 0.4, 0.8)      # bytes 51, 102, 204: not grey, so coverage shows
EYE = (0.0, 1.0, 0.0)
LOOK_AT = (0.0, 0.0, -4.0)        # 14.04 degrees down; the horizon is near row 56
UP = (0.0, 1.0, 0.0)
FOV_Y = 50.0
NEAR, FAR = 0.05, 5000.0
# The quad: x in [-X, X], z in [ZFAR, ZNEAR]; vt = (x / REPEAT, -z / REPEAT).
X, ZFAR, ZNEAR = 1000.0, -1000.0, 10.0
REPEAT = 4.0   # world units per repeat of the texture: the near field is magnified

SCENE = """\
# A checkerboard quad on y = 0 receding to the horizon: illum's textures against Mesa's
# llvmpipe with GL_LINEAR_MIPMAP_LINEAR (gl.png). Made by tools/gl-reference/texture_quad.py;
# README.md says how. Ambient-only shading with ka = 1, I_a = 1 and a linear texture, so a
# pixel's bytes are the filtered texel's: round(255 * value).

[image]
width = {w}
height = {h}
background = [{bg[0]}, {bg[1]}, {bg[2]}]
encoding = "linear"
samples = 1

[camera]
eye = [{eye[0]:g}, {eye[1]:g}, {eye[2]:g}]
look_at = [{at[0]:g}, {at[1]:g}, {at[2]:g}]
up = [{up[0]:g}, {up[1]:g}, {up[2]:g}]
fov_y = {fov:g}

[shading]
model = "ambient"
ambient = 1

[material.checker]
ka = 1
kd = 0
ks = 0
{texture}
[[object]]
kind = "mesh"
path = "quad.obj"
material = "checker"
"""

TEXTURE_LINE = 'map_kd = { file = "checker.png", colorspace = "linear" }\n'
PLAIN_LINE = "color = [1, 1, 1]\n"


def scene_text(textured=True):
    return SCENE.format(w=WIDTH, h=HEIGHT, bg=BACKGROUND, eye=EYE, at=LOOK_AT, up=UP, fov=FOV_Y,
                        texture=TEXTURE_LINE if textured else PLAIN_LINE)


def quad():
    """Corners (x, y, z), their (u, v), and two counter-clockwise (seen from +y) triangles."""
    pos = [(-X, 0.0, ZNEAR), (X, 0.0, ZNEAR), (X, 0.0, ZFAR), (-X, 0.0, ZFAR)]
    uv = [(x / REPEAT, -z / REPEAT) for x, _, z in pos]
    tris = [(0, 1, 2), (0, 2, 3)]
    return pos, uv, tris


def obj_text():
    pos, uv, tris = quad()
    out = ["# The texture-quad fixture's plane: y = 0, x in [%g, %g], z in [%g, %g]."
           % (-X, X, ZFAR, ZNEAR),
           "# vt = (x/%g, -z/%g): one repeat of checker.png per %g world units, v growing "
           "away from the eye." % (REPEAT, REPEAT, REPEAT),
           "# Made by tools/gl-reference/texture_quad.py."]
    out += ["v %g %g %g" % p for p in pos]
    out += ["vt %g %g" % t for t in uv]
    out += ["vn 0 1 0"]
    out += ["f " + " ".join("%d/%d/1" % (i + 1, i + 1) for i in t) for t in tris]
    return "\n".join(out) + "\n"


def checker():
    """(TEX, TEX, 3) uint8, PNG row order (row 0 = top); the top-left square is black."""
    i = np.arange(TEX) // SQUARE
    c = ((i[:, None] + i[None, :]) % 2 * 255).astype(np.uint8)
    return np.repeat(c[:, :, None], 3, axis=2)


def mip_chain(img8):
    """[level0, level1, ...] as uint8 arrays: each level the 2x2 box average of the previous
    level's float values (unrounded), rounded half up to 8 bits for storage."""
    f = img8.astype(np.float64) / 255.0
    levels = [img8]
    while f.shape[0] > 1 or f.shape[1] > 1:
        h, w = max(f.shape[0] // 2, 1), max(f.shape[1] // 2, 1)
        f = f.reshape(h, f.shape[0] // h, w, f.shape[1] // w, 3).mean(axis=(1, 3))
        levels.append(np.floor(f * 255.0 + 0.5).astype(np.uint8))
    return levels


# ---------------------------------------------------------------------------- matrices


def _normalize(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v)


def perspective(fov_y, aspect, near, far):
    """gluPerspective, as a row-major 4x4."""
    f = 1.0 / math.tan(math.radians(fov_y) / 2.0)
    return np.array([[f / aspect, 0, 0, 0],
                     [0, f, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
                     [0, 0, -1, 0]], dtype=np.float64)


def look_at(eye, at, up):
    """gluLookAt, as a row-major 4x4."""
    eye = np.asarray(eye, dtype=np.float64)
    f = _normalize(np.asarray(at, dtype=np.float64) - eye)
    s = _normalize(np.cross(f, _normalize(up)))
    u = np.cross(s, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[:3, 3] = -m[:3, :3] @ eye
    return m


# ---------------------------------------------------------------------------- GL


class Mesa:
    def __init__(self):
        self.ctx = osmesa.OSMesaCreateContextExt(osmesa.OSMESA_RGBA, 0, 0, 0, None)
        if not self.ctx:
            raise GLFailure("OSMesaCreateContextExt failed")
        self.buf = None
        self.tex = None

    def version(self):
        return {k: GL.glGetString(getattr(GL, k)).decode()
                for k in ("GL_VERSION", "GL_RENDERER", "GL_VENDOR")}

    def _target(self, w, h):
        self.buf = np.zeros((h, w, 4), dtype=np.uint8)   # OSMesa: bottom row first
        if not osmesa.OSMesaMakeCurrent(self.ctx, self.buf, GL.GL_UNSIGNED_BYTE, w, h):
            raise GLFailure("OSMesaMakeCurrent(%dx%d) failed" % (w, h))

    def upload(self, levels):
        """The explicit mip chain; levels are in PNG row order, uploaded bottom row first."""
        if self.buf is None:
            self._target(4, 4)
        self.tex = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.tex)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        for k, lv in enumerate(levels):
            data = np.ascontiguousarray(lv[::-1])           # GL's t = 0 is the first row
            GL.glTexImage2D(GL.GL_TEXTURE_2D, k, GL.GL_RGB8, lv.shape[1], lv.shape[0], 0,
                            GL.GL_RGB, GL.GL_UNSIGNED_BYTE, data)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_BASE_LEVEL, 0)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAX_LEVEL, len(levels) - 1)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER,
                           GL.GL_LINEAR_MIPMAP_LINEAR)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_S, GL.GL_REPEAT)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_T, GL.GL_REPEAT)
        _check("texture upload")

    def draw(self, w, h, textured=True):
        """The quad at w x h; returns (h, w, 3) uint8, top row first."""
        self._target(w, h)
        GL.glViewport(0, 0, w, h)
        return _draw_with_projection(self, perspective(FOV_Y, w / h, NEAR, FAR), textured)


def box_down(img, n):
    """(H*n, W*n, 3) uint8 -> (H, W, 3) uint8: the mean of each n x n block, rounded."""
    h, w = img.shape[0] // n, img.shape[1] // n
    m = img.reshape(h, n, w, n, 3).astype(np.float64).mean(axis=(1, 3))
    return np.floor(m + 0.5).astype(np.uint8)


def write_png(path, img):
    compare_images.write_png(path, img.shape[1], img.shape[0], img.tobytes())


def read_png(path):
    w, h, rgb = compare_images.read_png(path)
    return np.frombuffer(rgb, dtype=np.uint8).reshape(h, w, 3)


def draw_ss(mesa, n):
    """The picture at n x n samples per pixel, drawn in horizontal strips (the whole 16x
    picture would be 5120 x 3840) by shearing the projection, then box-averaged."""
    W, H = WIDTH * n, HEIGHT * n
    strip = max(1, 2048 // n) * n          # rows of the big picture per strip, a multiple of n
    rows = []
    aspect = W / H
    P = perspective(FOV_Y, aspect, NEAR, FAR)
    for y0 in range(0, H, strip):          # y0: first big-picture row (from the top)
        hs = min(strip, H - y0)
        # NDC y of the strip's top and bottom edges in the whole picture; map them to [1, -1].
        top, bot = 1.0 - 2.0 * y0 / H, 1.0 - 2.0 * (y0 + hs) / H
        sy, oy = 2.0 / (top - bot), -(top + bot) / (top - bot)
        S = np.array([[1, 0, 0, 0], [0, sy, 0, oy], [0, 0, 1, 0], [0, 0, 0, 1]], np.float64)
        mesa._target(W, hs)
        GL.glViewport(0, 0, W, hs)
        img = _draw_with_projection(mesa, S @ P)
        rows.append(img)
    return box_down(np.concatenate(rows, axis=0), n)


def _draw_with_projection(mesa, proj, textured=True):
    """Draw the quad with projection `proj` into mesa's current target; (h, w, 3) uint8, top
    row first."""
    for cap in (GL.GL_LIGHTING, GL.GL_DEPTH_TEST, GL.GL_DITHER, GL.GL_BLEND,
                GL.GL_CULL_FACE, GL.GL_ALPHA_TEST, GL.GL_FOG, GL.GL_SCISSOR_TEST):
        GL.glDisable(cap)
    GL.glShadeModel(GL.GL_SMOOTH)
    GL.glHint(GL.GL_PERSPECTIVE_CORRECTION_HINT, GL.GL_NICEST)
    GL.glMatrixMode(GL.GL_PROJECTION)
    GL.glLoadMatrixd(proj.T.ravel())  # column-major
    GL.glMatrixMode(GL.GL_MODELVIEW)
    GL.glLoadMatrixd(look_at(EYE, LOOK_AT, UP).T.ravel())
    GL.glClearColor(BACKGROUND[0], BACKGROUND[1], BACKGROUND[2], 1.0)
    GL.glClear(GL.GL_COLOR_BUFFER_BIT)
    if textured:
        GL.glEnable(GL.GL_TEXTURE_2D)
        GL.glBindTexture(GL.GL_TEXTURE_2D, mesa.tex)
        GL.glTexEnvi(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE, GL.GL_REPLACE)
    else:
        GL.glDisable(GL.GL_TEXTURE_2D)
    pos, uv, tris = quad()
    GL.glColor4d(1.0, 1.0, 1.0, 1.0)
    GL.glBegin(GL.GL_TRIANGLES)
    for t in tris:
        for i in t:
            GL.glTexCoord2d(*uv[i])
            GL.glVertex3d(*pos[i])
    GL.glEnd()
    GL.glFinish()
    _check("draw")
    return np.ascontiguousarray(mesa.buf[::-1, :, :3])


def coverage(img):
    """True where the pixel is not exactly the background's bytes."""
    bg = np.array([int(math.floor(255 * c + 0.5)) for c in BACKGROUND], dtype=np.uint8)
    return np.any(img != bg, axis=2)


def geometry_check(mesa, illum, out_dir):
    """Coverage of the quad: illum (white, no texture) against GL (white, no texture)."""
    with tempfile.TemporaryDirectory() as tmp:
        with open(os.path.join(tmp, "scene.toml"), "w") as fh:
            fh.write(scene_text(textured=False))
        with open(os.path.join(tmp, "quad.obj"), "w") as fh:
            fh.write(obj_text())
        png = os.path.join(tmp, "illum-white.png")
        subprocess.run([illum, "render", os.path.join(tmp, "scene.toml"), "-o", png],
                       check=True, stdout=subprocess.DEVNULL)
        a = read_png(png)
    g = mesa.draw(WIDTH, HEIGHT, textured=False)
    ca, cg = coverage(a), coverage(g)
    white = np.array([255, 255, 255], np.uint8)
    for name, img, cov in (("illum", a, ca), ("GL", g, cg)):
        bad = cov & np.any(img != white, axis=2)
        if bad.any():
            print("geometry: %s has %d covered pixels that are not white" % (name, bad.sum()))
    agree = float((ca == cg).mean())
    rows = np.nonzero(ca.any(axis=1))[0]
    grows = np.nonzero(cg.any(axis=1))[0]
    print("geometry: coverage agrees on %d of %d pixels (%.4f %%); covered: illum %d, GL %d"
          % (int((ca == cg).sum()), ca.size, 100 * agree, int(ca.sum()), int(cg.sum())))
    print("geometry: first covered row: illum %d, GL %d" % (rows[0], grows[0]))
    diff = np.argwhere(ca != cg)
    if len(diff):
        print("geometry: differing pixels (row, col), first 10:", diff[:10].tolist())
    return agree


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=DEFAULT_OUT, help="fixture folder (default: %(default)s)")
    ap.add_argument("--ss", type=int, default=16,
                    help="also write gl-ss<N>.png, N x N samples per pixel (0 or 1: skip)")
    ap.add_argument("--geometry-check", metavar="ILLUM_BIN",
                    help="compare the quad's coverage in illum (untextured) and GL")
    ap.add_argument("--version", action="store_true", help="print GL_VERSION/RENDERER and exit")
    args = ap.parse_args()

    mesa = Mesa()
    mesa._target(4, 4)
    version = mesa.version()
    if args.version:
        for k, v in version.items():
            print("%s: %s" % (k, v))
        return 0

    os.makedirs(args.out, exist_ok=True)
    tex = checker()
    levels = mip_chain(tex)
    write_png(os.path.join(args.out, "checker.png"), tex)
    with open(os.path.join(args.out, "quad.obj"), "w") as fh:
        fh.write(obj_text())
    with open(os.path.join(args.out, "scene.toml"), "w") as fh:
        fh.write(scene_text(textured=True))
    mesa.upload(levels)
    img = mesa.draw(WIDTH, HEIGHT, textured=True)
    write_png(os.path.join(args.out, "gl.png"), img)
    for k, v in version.items():
        print("%s: %s" % (k, v))
    print("mip levels (side: distinct byte values):",
          ", ".join("%d: %s" % (lv.shape[0], sorted(set(lv.ravel().tolist()))) for lv in levels))
    print("wrote %s/{checker.png, quad.obj, scene.toml, gl.png}" % args.out)
    if args.ss and args.ss > 1:
        ss = draw_ss(mesa, args.ss)
        name = "gl-ss%d.png" % args.ss
        write_png(os.path.join(args.out, name), ss)
        print("wrote %s/%s" % (args.out, name))
    if args.geometry_check:
        agree = geometry_check(mesa, args.geometry_check, args.out)
        if agree < 0.999:
            print("geometry: below 99.9 %")
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
