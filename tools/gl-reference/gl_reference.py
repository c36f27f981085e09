#!/usr/bin/env python3
"""Run OpenGL fixed-function lighting cases through Mesa (headless OSMesa) and
record, per vertex, the lit colour GL feedback returns and the final fragment
colour read back from a float framebuffer.

    PYOPENGL_PLATFORM=osmesa python gl_reference.py cases.json [-o out.json]

(PYOPENGL_PLATFORM is set to osmesa by this script when unset.)
Input: see caseio.py.  Output: {"cases": [{"name", "vertices": [{"lit", "color"}]}]}.
Exit status: 0 ok, 2 invalid input, 3 a GL/Mesa failure.

How a vertex is drawn
---------------------
Lighting and fog must see the vertex's own eye-space position and normal, so the
modelview matrix stays the identity for lights and vertices.  Vertex i of a case
owns framebuffer pixel (1 + i % COLS, 1 + i // COLS).  It is drawn as the *last*
(provoking) vertex of a small triangle, with GL_FLAT shading, the scissor box
set to its pixel, and a projection matrix made for it that moves its eye-space
(x, y) to that pixel's lower-left corner; the other two triangle vertices are
the same point moved by +1 in eye x and in eye y (same eye z, so the same fog
coordinate), landing two pixels to the right / above.  So:
  * the pixel's colour is the provoking vertex's colour (flat shading), exactly;
  * the triangle's winding (CCW or CW in window space) makes it front- or
    back-facing, which is what selects the back colour under two-sided lighting
    (points are always front-facing, so GL_POINTS cannot test back faces);
  * the fog coordinate is the same at all three vertices, so interpolation
    does not change it.
With a "modelview" in the case, it is loaded before the lights are given (so glLight
moves them to eye space as at the time of the call) and stays loaded while the vertices
are drawn; the other two triangle vertices are then the eye-space offsets above mapped
back to object space (M^-1), so the triangle in eye space is the same as without it.
Each vertex's glColor is given before it (GL's initial white when the case has none).
The same triangles are drawn once in GL_FEEDBACK mode (GL_3D_COLOR) to get the
lit primary colour of the provoking vertex, and once for real to get the
fragment colour (colour sum + fog) from the GL_FLOAT OSMesa buffer.
"""

import argparse
import ctypes
import os
import sys

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

import numpy as np  # noqa: E402
from OpenGL import GL, osmesa  # noqa: E402
from OpenGL.raw.GL.VERSION import GL_1_0 as rawgl  # noqa: E402  (glRenderMode wrapper is broken)

import caseio  # noqa: E402

COLS = 64
FEEDBACK_FLOATS_PER_VERTEX = 7  # GL_3D_COLOR: x, y, z, r, g, b, a

FRAGMENT_CLAMP = {
    "true": GL.GL_TRUE,
    "false": GL.GL_FALSE,
    "fixed-only": GL.GL_FIXED_ONLY,
}


class GLFailure(Exception):
    pass


def _check(what):
    err = GL.glGetError()
    if err != GL.GL_NO_ERROR:
        raise GLFailure("GL error 0x%04x after %s" % (err, what))


class Mesa:
    def __init__(self, fragment_clamp="true"):
        self.fragment_clamp = FRAGMENT_CLAMP[fragment_clamp]
        self.ctx = None
        self.new_context()

    def new_context(self):
        """(Re)create the context.  Mesa keeps every fixed-function shader variant
        it compiles; each random case is a new variant, so a long run slows down and
        grows unless the context is renewed now and then."""
        if self.ctx is not None:
            osmesa.OSMesaDestroyContext(self.ctx)
        self.ctx = osmesa.OSMesaCreateContextExt(osmesa.OSMESA_RGBA, 0, 0, 0, None)
        if not self.ctx:
            raise GLFailure("OSMesaCreateContextExt failed")
        self.w = self.h = 0
        self.buf = None
        self._ensure(COLS + 3, 4)

    def _ensure(self, w, h):
        if w <= self.w and h <= self.h:
            return
        self.w, self.h = max(w, self.w), max(h, self.h)
        self.buf = np.zeros((self.h, self.w, 4), dtype=np.float32)
        if not osmesa.OSMesaMakeCurrent(self.ctx, self.buf, GL.GL_FLOAT, self.w, self.h):
            raise GLFailure("OSMesaMakeCurrent(GL_FLOAT) failed")
        self._fixed_state()

    def version(self):
        return {
            "GL_VERSION": GL.glGetString(GL.GL_VERSION).decode(),
            "GL_RENDERER": GL.glGetString(GL.GL_RENDERER).decode(),
            "GL_VENDOR": GL.glGetString(GL.GL_VENDOR).decode(),
        }

    def _fixed_state(self):
        GL.glViewport(0, 0, self.w, self.h)
        GL.glDisable(GL.GL_DITHER)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_CULL_FACE)
        GL.glDisable(GL.GL_BLEND)
        GL.glDisable(GL.GL_ALPHA_TEST)
        GL.glDisable(GL.GL_TEXTURE_2D)
        GL.glDisable(GL.GL_COLOR_SUM)  # ignored while lighting is on (spec 3.9)
        GL.glEnable(GL.GL_LIGHTING)
        # Input normals are directions; GL lights with the normal as given unless
        # NORMALIZE is on.  With an identity modelview it only matters for non-unit input.
        GL.glEnable(GL.GL_NORMALIZE)
        GL.glShadeModel(GL.GL_FLAT)
        GL.glFrontFace(GL.GL_CCW)
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
        GL.glEnable(GL.GL_SCISSOR_TEST)
        GL.glHint(GL.GL_FOG_HINT, GL.GL_DONT_CARE)
        GL.glClampColor(GL.GL_CLAMP_VERTEX_COLOR, GL.GL_TRUE)
        GL.glClampColor(GL.GL_CLAMP_FRAGMENT_COLOR, self.fragment_clamp)
        GL.glClampColor(GL.GL_CLAMP_READ_COLOR, GL.GL_FALSE)
        _check("fixed state")

    # ---- per-case state ----

    def _set_state(self, case):
        GL.glDisable(GL.GL_COLOR_MATERIAL)  # before glMaterial: a tracked colour would win
        GL.glMatrixMode(GL.GL_MODELVIEW)
        if case.get("modelview") is None:
            GL.glLoadIdentity()  # lights are given in eye space
        else:
            GL.glLoadMatrixd(case["modelview"])  # lights are moved to eye space by glLight
        for cap, on in ((GL.GL_NORMALIZE, case.get("normalize", True)),
                        (GL.GL_RESCALE_NORMAL, case.get("rescale_normal", False))):
            (GL.glEnable if on else GL.glDisable)(cap)
        lm = case["light_model"]
        GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, lm["ambient"])
        GL.glLightModeli(GL.GL_LIGHT_MODEL_LOCAL_VIEWER, int(lm["local_viewer"]))
        GL.glLightModeli(GL.GL_LIGHT_MODEL_TWO_SIDE, int(lm["two_side"]))
        GL.glLightModeli(GL.GL_LIGHT_MODEL_COLOR_CONTROL,
                         GL.GL_SEPARATE_SPECULAR_COLOR if lm["separate_specular"]
                         else GL.GL_SINGLE_COLOR)
        for face, m in ((GL.GL_FRONT, case["material"]), (GL.GL_BACK, case["back_material"])):
            GL.glMaterialfv(face, GL.GL_AMBIENT, m["ambient"])
            GL.glMaterialfv(face, GL.GL_DIFFUSE, m["diffuse"])
            GL.glMaterialfv(face, GL.GL_SPECULAR, m["specular"])
            GL.glMaterialfv(face, GL.GL_EMISSION, m["emission"])
            GL.glMaterialf(face, GL.GL_SHININESS, m["shininess"])
        for i in range(caseio.MAX_LIGHTS):
            light = GL.GL_LIGHT0 + i
            if i >= len(case["lights"]):
                GL.glDisable(light)
                continue
            L = case["lights"][i]
            GL.glEnable(light)
            GL.glLightfv(light, GL.GL_POSITION, L["position"])
            GL.glLightfv(light, GL.GL_AMBIENT, L["ambient"])
            GL.glLightfv(light, GL.GL_DIFFUSE, L["diffuse"])
            GL.glLightfv(light, GL.GL_SPECULAR, L["specular"])
            GL.glLightfv(light, GL.GL_SPOT_DIRECTION, L["spot_direction"])
            GL.glLightf(light, GL.GL_SPOT_EXPONENT, L["spot_exponent"])
            GL.glLightf(light, GL.GL_SPOT_CUTOFF, L["spot_cutoff"])
            GL.glLightf(light, GL.GL_CONSTANT_ATTENUATION, L["constant_attenuation"])
            GL.glLightf(light, GL.GL_LINEAR_ATTENUATION, L["linear_attenuation"])
            GL.glLightf(light, GL.GL_QUADRATIC_ATTENUATION, L["quadratic_attenuation"])
        fog = case["fog"]
        if fog is None:
            GL.glDisable(GL.GL_FOG)
        else:
            GL.glEnable(GL.GL_FOG)
            GL.glFogi(GL.GL_FOG_MODE, {"linear": GL.GL_LINEAR, "exp": GL.GL_EXP,
                                       "exp2": GL.GL_EXP2}[fog["mode"]])
            GL.glFogf(GL.GL_FOG_START, fog["start"])
            GL.glFogf(GL.GL_FOG_END, fog["end"])
            GL.glFogf(GL.GL_FOG_DENSITY, fog["density"])
            GL.glFogfv(GL.GL_FOG_COLOR, fog["color"])
        cm = case.get("color_material")
        if cm is not None:
            face = {"front": GL.GL_FRONT, "back": GL.GL_BACK,
                    "front_and_back": GL.GL_FRONT_AND_BACK}[cm["face"]]
            mode = {"emission": GL.GL_EMISSION, "ambient": GL.GL_AMBIENT,
                    "diffuse": GL.GL_DIFFUSE, "specular": GL.GL_SPECULAR,
                    "ambient_and_diffuse": GL.GL_AMBIENT_AND_DIFFUSE}[cm["mode"]]
            GL.glColorMaterial(face, mode)
            GL.glEnable(GL.GL_COLOR_MATERIAL)
        _check("case state")

    def _geometry(self, case, v):
        """(eye position of v, the triangle's three object-space vertices, provoking last)."""
        x, y, z = v["position"]
        m = case.get("modelview")
        if m is None:
            e = (x, y, z)
            a = (x + 1.0, y, z)
            b = (x, y + 1.0, z)
        else:
            M = np.array(m, dtype=np.float64).reshape(4, 4).T  # column-major
            e = tuple(float(c) for c in (M @ np.array([x, y, z, 1.0]))[:3])
            inv = np.linalg.inv(M)
            a = tuple(float(c) for c in (inv @ np.array([e[0] + 1.0, e[1], e[2], 1.0]))[:3])
            b = tuple(float(c) for c in (inv @ np.array([e[0], e[1] + 1.0, e[2], 1.0]))[:3])
        others = (a, b) if v["side"] == "front" else (b, a)  # CCW front, CW back
        return e, (others[0], others[1], (x, y, z))

    def _pixel(self, i):
        # One pixel of margin on every side keeps all three triangle vertices strictly
        # inside the clip volume: a clipped triangle would feed back clipped vertices.
        return 1 + i % COLS, 1 + i // COLS

    def _draw_vertex(self, i, v, case):
        """Draw vertex v as the provoking vertex of its triangle (see module doc)."""
        px, py = self._pixel(i)
        (x, y, z), corners = self._geometry(case, v)
        kx, ky = 4.0 / self.w, 4.0 / self.h  # one eye unit = two pixels
        xn, yn = 2.0 * px / self.w - 1.0, 2.0 * py / self.h - 1.0
        # Column-major: maps eye (x', y') to NDC (xn + kx (x'-x), yn + ky (y'-y)), z_ndc = 0, w = 1.
        proj = [kx, 0, 0, 0,
                0, ky, 0, 0,
                0, 0, 0, 0,
                xn - kx * x, yn - ky * y, 0, 1]
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd(proj)
        GL.glScissor(px, py, 1, 1)
        GL.glBegin(GL.GL_TRIANGLES)
        GL.glColor4d(*v["color"])
        GL.glNormal3d(*v["normal"])
        GL.glVertex3d(*corners[0])
        GL.glVertex3d(*corners[1])
        GL.glColor4d(*v["color"])
        GL.glNormal3d(*v["normal"])
        GL.glVertex3d(*corners[2])  # last vertex = provoking vertex (GL default convention)
        GL.glEnd()

    def run_case(self, case):
        verts = case["vertices"]
        n = len(verts)
        rows = (n + COLS - 1) // COLS
        self._ensure(COLS + 3, rows + 3)
        self._set_state(case)

        # 1. Feedback pass: lit primary colour per vertex.  Mesa's feedback path is slow
        # per draw call, so all triangles go in one glBegin/glEnd under one projection
        # (lighting does not depend on the projection); polygon k of the feedback is
        # vertex k's triangle.
        size = n * (2 + 3 * FEEDBACK_FLOATS_PER_VERTEX) + 16
        fb = (ctypes.c_float * size)()
        rawgl.glFeedbackBuffer(size, GL.GL_3D_COLOR, fb)
        rawgl.glRenderMode(GL.GL_FEEDBACK)
        expected = self._draw_feedback(verts, case)
        count = rawgl.glRenderMode(GL.GL_RENDER)
        _check("feedback")
        if count < 0:
            raise GLFailure("feedback buffer overflow")
        lit = self._parse_feedback(list(fb[:count]), expected)

        # 2. Render pass: fragment colour from the float framebuffer.
        GL.glScissor(0, 0, self.w, self.h)
        GL.glClearColor(-1.0, -1.0, -1.0, -1.0)  # sentinel: float buffers are not clamped
        GL.glClear(GL.GL_COLOR_BUFFER_BIT)
        for i, v in enumerate(verts):
            self._draw_vertex(i, v, case)
        GL.glFinish()
        _check("render")
        out = []
        for i in range(n):
            px, py = self._pixel(i)
            col = self.buf[py, px].copy()  # OSMesa's buffer is bottom row first (Y up)
            if np.all(col == -1.0):
                raise GLFailure("%s: vertex %d wrote no fragment" % (case["name"], i))
            out.append((lit[i], [float(c) for c in col]))
        return out

    def _draw_feedback(self, verts, case):
        """All triangles in one draw; returns each provoking vertex's window (x, y)."""
        geo = [self._geometry(case, v) for v in verts]
        ext = max(max(abs(e[0]), abs(e[1])) for e, _ in geo) + 2.0
        sc = 1.0 / ext  # keeps every triangle vertex strictly inside the clip volume
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd([sc, 0, 0, 0, 0, sc, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1])
        expected = []
        GL.glBegin(GL.GL_TRIANGLES)
        for v, ((x, y, _z), corners) in zip(verts, geo):
            GL.glColor4d(*v["color"])
            GL.glNormal3d(*v["normal"])
            GL.glVertex3d(*corners[0])
            GL.glVertex3d(*corners[1])
            GL.glVertex3d(*corners[2])  # provoking vertex
            expected.append(((sc * x + 1.0) * self.w / 2.0, (sc * y + 1.0) * self.h / 2.0))
        GL.glEnd()
        return expected

    def _parse_feedback(self, data, expected):
        lit = []
        k = 0
        while k < len(data):
            token = int(data[k])
            if token != GL.GL_POLYGON_TOKEN:
                raise GLFailure("unexpected feedback token %r" % data[k])
            m = int(data[k + 1])
            k += 2
            vs = [data[k + j * 7: k + j * 7 + 7] for j in range(m)]
            k += 7 * m
            i = len(lit)
            if m != 3 or i >= len(expected):
                raise GLFailure("unexpected feedback polygon %d (%d vertices)" % (i, m))
            ex, ey = expected[i]
            q = vs[2]  # the provoking (last) vertex
            if abs(q[0] - ex) > 1e-3 * self.w or abs(q[1] - ey) > 1e-3 * self.h:
                raise GLFailure("feedback polygon %d: provoking vertex at (%g, %g), "
                                "expected (%g, %g)" % (i, q[0], q[1], ex, ey))
            lit.append([float(c) for c in q[3:7]])
        if len(lit) != len(expected):
            raise GLFailure("feedback returned %d polygons for %d vertices"
                            % (len(lit), len(expected)))
        return lit


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases", nargs="?", default="-", help="cases JSON (default: stdin)")
    ap.add_argument("-o", "--output", default="-", help="output JSON (default: stdout)")
    ap.add_argument("--fragment-clamp", choices=sorted(FRAGMENT_CLAMP), default="true",
                    help="glClampColor(GL_CLAMP_FRAGMENT_COLOR, ...); default true: "
                         "clamp like a GL 1.5 fixed-point framebuffer would "
                         "(see DEVIATIONS.md)")
    ap.add_argument("--renew", type=int, default=50, metavar="N",
                    help="renew the GL context every N cases (0: never); results do not "
                         "depend on it, only speed and memory do")
    ap.add_argument("--progress", action="store_true", help="report progress on stderr")
    ap.add_argument("--version", action="store_true", help="print GL_VERSION/RENDERER and exit")
    args = ap.parse_args()

    cases = None if args.version else caseio.load_cases(args.cases)  # fail fast on bad input
    mesa = Mesa(args.fragment_clamp)
    if args.version:
        for k, v in mesa.version().items():
            print("%s: %s" % (k, v))
        return 0
    results = []
    try:
        for ci, case in enumerate(cases):
            if ci and args.renew and ci % args.renew == 0:
                mesa.new_context()
            results.append((case["name"], mesa.run_case(case)))
            if args.progress and (ci + 1) % 100 == 0:
                sys.stderr.write("gl_reference: %d/%d cases\n" % (ci + 1, len(cases)))
    except GLFailure as e:
        sys.stderr.write("gl failure: %s\n" % e)
        return 3
    caseio.write_output(results, args.output, fmt=caseio.float32_text)
    return 0


if __name__ == "__main__":
    sys.exit(caseio.main_guard(main))
