#!/usr/bin/env python3
"""Compile and run `illum shader` programs in Mesa (OSMesa, llvmpipe, 4.5 core profile) on the
cases of gen_cases.py, and read back every vertex's colour from a float framebuffer.

    PYOPENGL_PLATFORM=osmesa python shader_check.py --illum ILLUM --target T cases.json \
        [--bake | --uniforms] [--per-fragment] [--match spec|mesa] [--naga WGSL_TO_GLSL] \
        [--validator glslangValidator] [-o colors.json] [--keep DIR]

Output: {"cases": [{"name", "vertices": [{"color": [r, g, b, a]}]}]}, which compare.py
--keys color holds against gl_reference.py's output for the same cases.  Exit status: 0
ok, 2 invalid input, 3 a GL/Mesa failure, 4 a shader that glslangValidator or naga refuses.

How a vertex is drawn
---------------------
As in gl_reference.py, vertex i of the run owns pixel (1 + i % COLS, 1 + i // COLS), is
the last vertex of a small triangle whose other two vertices are its eye-space position
moved by +1 in x and in y (mapped back to object space when the case has a modelview),
and gets a projection that puts it on its pixel's lower-left corner, with a one-pixel
scissor box; the winding makes the triangle front- or back-facing.  The other two
vertices land SPAN = 1024 pixels away (outside the framebuffer, clipped or in the guard
band): with two-pixel triangles the attribute gradients were so steep that llvmpipe's
planes, evaluated from the framebuffer's origin, lost up to 2e-4.  A shader has no flat
shading in GLSL 1.20 or ES 1.00, so the other two vertices are given with w = 2^20
(illum_Position is a vec4: the same points, homogeneously): perspective-correct
interpolation then weighs them by about 1/w, and the pixel sees the provoking vertex's
values to within a few 1e-7.  They carry the same normal and colour.

--uniforms: one program for all the cases; each case's values (illum.uniforms.json) are
uploaded before its vertices are drawn (a std140 / WGSL buffer filled at the offsets the
file gives, or glUniform* by name).  --bake: one program per case.  WGSL goes through naga
(the wgsl_to_glsl example of the illum crate: validation, then GLSL 3.30 for each entry
point, and the names of its uniform blocks, which are bound by name).
"""

import argparse
import ctypes
import json
import os
import shutil
import subprocess
import sys
import tempfile

os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

import numpy as np  # noqa: E402
from OpenGL import GL, osmesa  # noqa: E402

import caseio  # noqa: E402

COLS = 256
W_FAR = float(2 ** 20)
# The other two vertices are this many pixels away: a large triangle has small gradients, so
# llvmpipe's attribute planes (evaluated from the framebuffer's origin) lose no precision.
SPAN = 1024.0
EXIT_GL = 3
EXIT_SHADER = 4


class GLFailure(Exception):
    pass


class ShaderRefused(Exception):
    pass


def _check(what):
    err = GL.glGetError()
    if err != GL.GL_NO_ERROR:
        raise GLFailure("GL error 0x%04x after %s" % (err, what))


def geometry(case, v, w_far=W_FAR):
    """The triangle of one vertex: (eye position, three object-space vec4 corners,
    provoking last)."""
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
    far = [tuple(c * w_far for c in p) + (w_far,) for p in others]
    return e, (far[0], far[1], (x, y, z, 1.0))


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise ShaderRefused("%s failed (%d):\n%s%s" % (" ".join(cmd), p.returncode,
                                                       p.stdout, p.stderr))
    return p


class Harness:
    def __init__(self, nverts):
        attribs = np.array([osmesa.OSMESA_FORMAT, osmesa.OSMESA_RGBA,
                            osmesa.OSMESA_DEPTH_BITS, 0,
                            osmesa.OSMESA_PROFILE, osmesa.OSMESA_CORE_PROFILE,
                            osmesa.OSMESA_CONTEXT_MAJOR_VERSION, 4,
                            osmesa.OSMESA_CONTEXT_MINOR_VERSION, 5, 0], dtype=np.int32)
        self.ctx = osmesa.OSMesaCreateContextAttribs(attribs, None)
        if not self.ctx:
            raise GLFailure("OSMesaCreateContextAttribs (4.5 core) failed")
        self.dummy = np.zeros((4, 4, 4), dtype=np.float32)
        if not osmesa.OSMesaMakeCurrent(self.ctx, self.dummy, GL.GL_FLOAT, 4, 4):
            raise GLFailure("OSMesaMakeCurrent failed")
        self.w = COLS + 3
        self.h = (nverts + COLS - 1) // COLS + 3
        self.fbo = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, self.fbo)
        rb = GL.glGenRenderbuffers(1)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
        GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA32F, self.w, self.h)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0,
                                     GL.GL_RENDERBUFFER, rb)
        if GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) != GL.GL_FRAMEBUFFER_COMPLETE:
            raise GLFailure("float framebuffer incomplete")
        GL.glViewport(0, 0, self.w, self.h)
        GL.glDisable(GL.GL_DEPTH_TEST)
        GL.glDisable(GL.GL_CULL_FACE)
        GL.glDisable(GL.GL_BLEND)
        GL.glDisable(GL.GL_DITHER)
        GL.glEnable(GL.GL_SCISSOR_TEST)
        GL.glScissor(0, 0, self.w, self.h)
        GL.glClearColor(-1.0, -1.0, -1.0, -1.0)  # sentinel: float buffers are not clamped
        GL.glClear(GL.GL_COLOR_BUFFER_BIT)
        self.vao = GL.glGenVertexArrays(1)
        GL.glBindVertexArray(self.vao)
        self.ubos = {}
        _check("setup")

    def version(self):
        return {"GL_VERSION": GL.glGetString(GL.GL_VERSION).decode(),
                "GL_RENDERER": GL.glGetString(GL.GL_RENDERER).decode()}

    def upload_geometry(self, corners):
        """corners: list of (pos4, normal3, color4) in draw order."""
        data = np.array([list(p) + list(n) + list(c) for p, n, c in corners], dtype=np.float32)
        vbo = GL.glGenBuffers(1)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_STATIC_DRAW)
        stride = 11 * 4
        for loc, size, off in ((0, 4, 0), (1, 3, 16), (2, 4, 28)):
            GL.glEnableVertexAttribArray(loc)
            GL.glVertexAttribPointer(loc, size, GL.GL_FLOAT, GL.GL_FALSE, stride,
                                     ctypes.c_void_p(off))
        _check("geometry")

    def program(self, vert, frag, blocks):
        """Compile and link; blocks: {block name in the GLSL: binding point}."""
        def shader(kind, src):
            s = GL.glCreateShader(kind)
            GL.glShaderSource(s, src)
            GL.glCompileShader(s)
            if not GL.glGetShaderiv(s, GL.GL_COMPILE_STATUS):
                raise ShaderRefused("Mesa does not compile it:\n%s"
                                    % GL.glGetShaderInfoLog(s).decode())
            return s
        p = GL.glCreateProgram()
        vs, fs = shader(GL.GL_VERTEX_SHADER, vert), shader(GL.GL_FRAGMENT_SHADER, frag)
        GL.glAttachShader(p, vs)
        GL.glAttachShader(p, fs)
        for i, n in enumerate(("illum_Position", "illum_Normal", "illum_Color")):
            GL.glBindAttribLocation(p, i, n)
        GL.glLinkProgram(p)
        if not GL.glGetProgramiv(p, GL.GL_LINK_STATUS):
            raise ShaderRefused("Mesa does not link it:\n%s" % GL.glGetProgramInfoLog(p).decode())
        GL.glDeleteShader(vs)
        GL.glDeleteShader(fs)
        for name, binding in blocks.items():
            idx = GL.glGetUniformBlockIndex(p, name)
            if idx != GL.GL_INVALID_INDEX:
                GL.glUniformBlockBinding(p, idx, binding)
        GL.glUseProgram(p)
        _check("program")
        return p

    def ubo(self, binding, size):
        if binding not in self.ubos:
            b = GL.glGenBuffers(1)
            GL.glBindBuffer(GL.GL_UNIFORM_BUFFER, b)
            GL.glBufferData(GL.GL_UNIFORM_BUFFER, size, None, GL.GL_DYNAMIC_DRAW)
            GL.glBindBufferBase(GL.GL_UNIFORM_BUFFER, binding, b)
            self.ubos[binding] = (b, size)
        return self.ubos[binding][0]

    def set_uniforms(self, prog, entries, blocks):
        """entries: the case's list from illum.uniforms.json; blocks: {name: (binding, size)}."""
        bufs = {name: bytearray(size) for name, (binding, size) in blocks.items()}
        for e in entries:
            ty, v = e["type"], e["value"]
            blk = e.get("block")
            if blk is not None:
                buf, off = bufs[blk], e["offset"]
                if ty == "int":
                    buf[off:off + 4] = np.int32(v).tobytes()
                elif ty == "float":
                    buf[off:off + 4] = np.float32(v).tobytes()
                elif ty == "mat3":
                    for c in range(3):
                        o = off + 16 * c
                        buf[o:o + 12] = np.array(v[3 * c:3 * c + 3], np.float32).tobytes()
                else:
                    arr = np.array(v, np.float32).tobytes()
                    buf[off:off + len(arr)] = arr
                continue
            loc = GL.glGetUniformLocation(prog, e["name"])
            if loc < 0:
                continue  # not used by this program (the compiler removed it)
            if ty == "int":
                GL.glUniform1i(loc, v)
            elif ty == "float":
                GL.glUniform1f(loc, v)
            elif ty == "vec3":
                GL.glUniform3f(loc, *v)
            elif ty == "vec4":
                GL.glUniform4f(loc, *v)
            elif ty == "mat3":
                GL.glUniformMatrix3fv(loc, 1, GL.GL_FALSE, np.array(v, np.float32))
            elif ty == "mat4":
                GL.glUniformMatrix4fv(loc, 1, GL.GL_FALSE, np.array(v, np.float32))
            else:
                raise GLFailure("uniform %s: unknown type %s" % (e["name"], ty))
        for name, (binding, size) in blocks.items():
            GL.glBindBuffer(GL.GL_UNIFORM_BUFFER, self.ubo(binding, size))
            GL.glBufferSubData(GL.GL_UNIFORM_BUFFER, 0, size, bytes(bufs[name]))
        _check("uniforms")

    def draw(self, prog, first, pixel, eye, projection_name, transform_block):
        """Draw the triangle at corners [3 first, 3 first + 3) onto `pixel`."""
        px, py = pixel
        x, y, _z = eye
        kx, ky = 2.0 * SPAN / self.w, 2.0 * SPAN / self.h  # one eye unit = SPAN pixels
        xn, yn = 2.0 * px / self.w - 1.0, 2.0 * py / self.h - 1.0
        proj = np.array([kx, 0, 0, 0, 0, ky, 0, 0, 0, 0, 0, 0,
                         xn - kx * x, yn - ky * y, 0, 1], dtype=np.float32)
        if transform_block is None:
            GL.glUniformMatrix4fv(GL.glGetUniformLocation(prog, projection_name), 1,
                                  GL.GL_FALSE, proj)
        else:
            binding, offset = transform_block
            GL.glBindBuffer(GL.GL_UNIFORM_BUFFER, self.ubos[binding][0])
            GL.glBufferSubData(GL.GL_UNIFORM_BUFFER, offset, 64, proj.tobytes())
        GL.glScissor(px, py, 1, 1)
        GL.glDrawArrays(GL.GL_TRIANGLES, 3 * first, 3)

    def read(self):
        GL.glFinish()
        out = np.zeros((self.h, self.w, 4), dtype=np.float32)
        GL.glReadPixels(0, 0, self.w, self.h, GL.GL_RGBA, GL.GL_FLOAT, out)
        _check("read")
        return out


def on_a_step(case, vertex):
    """Per fragment, the pixel is lit at a point a few 1e-7 from the vertex: where the
    equation jumps there (the f_i step at n.L = 0 with a specular term, the edge of a spot
    cone), the two may land on different sides.  gen_cases.py puts vertices exactly on
    n.L = 0 on purpose, so these are marked "skip": "P1" and compare.py leaves them out."""
    import spec_model
    mat, _n, terms, lights, _v = spec_model.light_terms(case, vertex)
    for L, t in zip(lights, terms):
        k = max(abs(mat["specular"][c] * L["specular"][c]) for c in range(3))
        if abs(t["ndotl"]) < 1e-5 and k * t["att"] * t["spot"] > 1e-6:
            return True
        if t["spot_dot"] is not None and abs(t["spot_dot"] - t["cos_cutoff"]) < 1e-5:
            return True
    return False


def pixel_of(i):
    return 1 + i % COLS, 1 + i // COLS


def validate(validator, path):
    """glslangValidator on one file (its stage from the extension, its version from #version)."""
    if validator:
        run([validator, path])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cases")
    ap.add_argument("--illum", required=True, help="the illum binary")
    ap.add_argument("--target", required=True,
                    choices=["glsl330", "glsl120", "es100", "es300", "wgsl"])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--bake", action="store_true")
    mode.add_argument("--uniforms", action="store_true")
    ap.add_argument("--per-fragment", action="store_true")
    ap.add_argument("--match", choices=["spec", "mesa"], default="spec")
    ap.add_argument("--naga", help="the wgsl_to_glsl example binary (WGSL only)")
    ap.add_argument("--validator", default=shutil.which("glslangValidator"),
                    help="glslangValidator (default: on PATH; '' to skip)")
    ap.add_argument("--limit", type=int, default=0, help="only the first N cases")
    ap.add_argument("--keep", help="keep the shaders in this folder")
    ap.add_argument("-o", "--output", default="-")
    args = ap.parse_args()
    if args.target == "wgsl" and not args.naga:
        ap.error("--target wgsl needs --naga")
    if not args.validator:
        sys.stderr.write("shader_check: no glslangValidator: the shaders are only compiled by "
                         "Mesa\n")

    cases = caseio.load_cases(args.cases)
    if args.limit:
        cases = cases[:args.limit]
    work = args.keep or tempfile.mkdtemp(prefix="illum-shader-")
    os.makedirs(work, exist_ok=True)
    try:
        return check(args, cases, work)
    except ShaderRefused as e:
        sys.stderr.write("shader refused: %s\n" % e)
        return EXIT_SHADER
    except GLFailure as e:
        sys.stderr.write("gl failure: %s\n" % e)
        return EXIT_GL
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)


def sources(args, stem, work):
    """(vertex, fragment, {block name: binding}) of one generated program, validated."""
    if args.target == "wgsl":
        out = os.path.join(work, stem + ".glsl")
        os.makedirs(out, exist_ok=True)
        run([args.naga, os.path.join(work, stem + ".wgsl"), out])
        with open(os.path.join(out, "reflection.json")) as f:
            refl = json.load(f)
        blocks = {}
        for stage in ("vertex", "fragment"):
            for var, block in refl.get(stage, {}).items():
                blocks[block] = 0 if var == "illum_Transform" else 1
        files = [os.path.join(out, "illum.vert"), os.path.join(out, "illum.frag")]
    else:
        blocks = {"illum_State": 1}
        files = [os.path.join(work, stem + ".vert"), os.path.join(work, stem + ".frag")]
    for f in files:
        validate(args.validator, f)
    with open(files[0]) as f:
        vert = f.read()
    with open(files[1]) as f:
        frag = f.read()
    return vert, frag, blocks


def check(args, cases, work):
    with open(args.cases) as f:
        doc = json.load(f)
    raw = {"cases": doc["cases"][:len(cases)]}
    path = os.path.join(work, "cases.json")
    with open(path, "w") as f:
        json.dump(raw, f)
    cmd = [args.illum, "shader", path, "--target", args.target, "--match", args.match,
           "-o", work]
    cmd.append("--uniforms" if args.uniforms else "--bake")
    if args.per_fragment:
        cmd.append("--per-fragment")
    run(cmd)

    nverts = sum(len(c["vertices"]) for c in cases)
    gl = Harness(nverts)
    corners, draws = [], []
    for ci, case in enumerate(cases):
        for v in case["vertices"]:
            eye, tri = geometry(case, v)
            for p in tri:
                corners.append((p, v["normal"], v["color"]))
            draws.append((ci, eye))
    gl.upload_geometry(corners)

    wgsl = args.target == "wgsl"
    blocks_sizes = {}
    values = None
    if args.uniforms:
        with open(os.path.join(work, "illum.uniforms.json")) as f:
            values = json.load(f)
        for b in values["blocks"]:
            blocks_sizes[b["name"]] = (0 if b["name"] == "illum_Transform" else 1, b["size"])
    if wgsl and "illum_Transform" not in blocks_sizes:
        blocks_sizes["illum_Transform"] = (0, 176)
    transform = (0, 64) if wgsl else None  # illum_Projection's place in illum_Transform

    prog = None
    if args.uniforms:
        vert, frag, names = sources(args, "illum", work)
        prog = gl.program(vert, frag, names)
    k = 0
    for ci, case in enumerate(cases):
        if not args.uniforms:
            stem = "illum" if len(cases) == 1 else "illum.%d" % ci
            vert, frag, names = sources(args, stem, work)
            if prog is not None:
                GL.glDeleteProgram(prog)
            prog = gl.program(vert, frag, names)
            if wgsl:
                entries = [{"name": "illum_ModelView", "type": "mat4", "block": "illum_Transform",
                            "offset": 0, "value": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]}]
                gl.set_uniforms(prog, entries, {"illum_Transform": (0, 176)})
        else:
            gl.set_uniforms(prog, values["cases"][ci]["uniforms"], blocks_sizes)
        for _ in case["vertices"]:
            gl.draw(prog, k, pixel_of(k), draws[k][1], "illum_Projection", transform)
            k += 1
    img = gl.read()
    results = []
    k = 0
    for case in cases:
        vs = []
        for _ in case["vertices"]:
            px, py = pixel_of(k)
            col = [float(c) for c in img[py, px]]
            if all(c == -1.0 for c in col):
                raise GLFailure("%s: vertex %d wrote no fragment" % (case["name"], len(vs)))
            entry = {"color": [caseio.float32_text(c) for c in col]}
            if args.per_fragment and on_a_step(case, case["vertices"][len(vs)]):
                entry["skip"] = "P1"
            vs.append(entry)
            k += 1
        results.append({"name": case["name"], "vertices": vs})
    text = '{"cases":[\n' + ",\n".join(json.dumps(r, separators=(",", ":")) for r in results) \
        + "\n]}\n"
    if args.output == "-":
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as f:
            f.write(text)
    sys.stderr.write("shader_check: %s %s%s, %d cases, %d vertices: %s\n"
                     % (args.target, "uniforms" if args.uniforms else "bake",
                        " per-fragment" if args.per_fragment else "", len(cases), nverts,
                        gl.version()["GL_RENDERER"]))
    return 0


if __name__ == "__main__":
    sys.exit(caseio.main_guard(main))
