#!/usr/bin/env python3
"""Draw a scene's `illum shader` program with Mesa (OSMesa, llvmpipe, 4.5 core profile) on
the triangles of `illum shader --geometry`, and compare the picture with illum's.

    PYOPENGL_PLATFORM=osmesa python scene_check.py --illum ILLUM SCENE.toml \
        [--target glsl330|glsl120|es100|es300|wgsl] [--naga WGSL_TO_GLSL] \
        [--compare IMAGE.png] [--tol 1] [--min-share 0.999] [-o OUT.png] [--keep DIR]

It runs `illum shader SCENE --target T --geometry G.obj -o DIR`, reads the OBJ (world-space
triangles, one normal per corner, `usemtl` groups, the camera's matrices and the image size
in its comments), draws every material's triangles with that material's uniforms from
illum.materials.json into an RGBA8 framebuffer with a 24-bit depth buffer (GL_LESS), the
clear colour the scene's background, and writes the picture (top row first) as a PNG.
With --compare it prints the share of pixels within --tol/255 of IMAGE (every channel)
and exits 1 below --min-share.  Exit status 4 when glslangValidator, naga or Mesa refuses
a shader.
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

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "bench"))
import llvmpipe_bunny  # noqa: E402  (its PNG reader/writer and compare_png)


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write("%s failed (%d):\n%s%s" % (" ".join(cmd), p.returncode, p.stdout,
                                                    p.stderr))
        sys.exit(4)
    return p


def read_obj(path):
    """(header dict, {material: float32 array of [x y z nx ny nz] per corner})."""
    head, pos, nrm = {}, [], []
    groups, current = {}, None
    with open(path) as f:
        for line in f:
            if line.startswith("# "):
                parts = line[2:].split()
                if parts and parts[0] in ("illum_ModelView", "illum_Projection", "image",
                                          "background", "depth"):
                    head[parts[0]] = [float(x) for x in parts[1:]]
            elif line.startswith("v "):
                pos.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("vn "):
                nrm.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("usemtl "):
                current = line.split(None, 1)[1].strip()
                groups.setdefault(current, [])
            elif line.startswith("f "):
                for c in line.split()[1:]:
                    v, n = c.split("//")
                    groups[current].append(pos[int(v) - 1] + nrm[int(n) - 1])
    return head, {k: np.asarray(v, dtype=np.float32) for k, v in groups.items()}


def encode(c, srgb):
    c = min(max(c, 0.0), 1.0)
    if srgb:
        c = 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055
    return c


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--illum", required=True)
    ap.add_argument("--target", default="glsl330",
                    choices=["glsl330", "glsl120", "es100", "es300", "wgsl"])
    ap.add_argument("--naga", help="the wgsl_to_glsl example binary (WGSL only)")
    ap.add_argument("--validator", default=shutil.which("glslangValidator"))
    ap.add_argument("--compare", help="illum's PNG of the same scene")
    ap.add_argument("--tol", type=int, default=1, help="in 1/255 (default 1)")
    ap.add_argument("--min-share", type=float, default=0.999)
    ap.add_argument("--srgb", action="store_true", help="the scene's image.encoding is srgb")
    ap.add_argument("-o", "--output", default="scene.png")
    ap.add_argument("--keep")
    args = ap.parse_args()
    work = args.keep or tempfile.mkdtemp(prefix="illum-scene-")
    os.makedirs(work, exist_ok=True)
    try:
        return draw(args, work)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)


def draw(args, work):
    obj = os.path.join(work, "geometry.obj")
    run([args.illum, "shader", args.scene, "--target", args.target, "--geometry", obj,
         "-o", work])
    if args.target == "wgsl":
        out = os.path.join(work, "glsl")
        os.makedirs(out, exist_ok=True)
        run([args.naga, os.path.join(work, "illum.wgsl"), out])
        refl = json.load(open(os.path.join(out, "reflection.json")))
        blocks = {}
        for stage in ("vertex", "fragment"):
            for var, block in refl.get(stage, {}).items():
                blocks[block] = 0 if var == "illum_Transform" else 1
        files = [os.path.join(out, "illum.vert"), os.path.join(out, "illum.frag")]
    else:
        blocks = {"illum_Material": 1}
        files = [os.path.join(work, "illum.vert"), os.path.join(work, "illum.frag")]
    if args.validator:
        for f in files:
            run([args.validator, f])
    vert, frag = (open(f).read() for f in files)
    materials = json.load(open(os.path.join(work, "illum.materials.json")))
    head, groups = read_obj(obj)
    W, H = (int(x) for x in head["image"])

    attribs = np.array([osmesa.OSMESA_FORMAT, osmesa.OSMESA_RGBA, osmesa.OSMESA_DEPTH_BITS, 0,
                        osmesa.OSMESA_PROFILE, osmesa.OSMESA_CORE_PROFILE,
                        osmesa.OSMESA_CONTEXT_MAJOR_VERSION, 4,
                        osmesa.OSMESA_CONTEXT_MINOR_VERSION, 5, 0], dtype=np.int32)
    ctx = osmesa.OSMesaCreateContextAttribs(attribs, None)
    dummy = np.zeros((4, 4, 4), dtype=np.uint8)
    if not ctx or not osmesa.OSMesaMakeCurrent(ctx, dummy, GL.GL_UNSIGNED_BYTE, 4, 4):
        sys.stderr.write("gl failure: no 4.5 core OSMesa context\n")
        return 3
    fbo = GL.glGenFramebuffers(1)
    GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
    rc, rd = GL.glGenRenderbuffers(2)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rc)
    GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA8, W, H)
    GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, rc)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rd)
    GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_DEPTH_COMPONENT24, W, H)
    GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, rd)
    GL.glViewport(0, 0, W, H)
    GL.glEnable(GL.GL_DEPTH_TEST)
    GL.glDepthFunc(GL.GL_LESS)
    GL.glDisable(GL.GL_CULL_FACE)
    GL.glDisable(GL.GL_DITHER)
    bg = [encode(c, args.srgb) for c in head["background"]]
    GL.glClearColor(bg[0], bg[1], bg[2], 1.0)
    GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)

    def shader(kind, src):
        s = GL.glCreateShader(kind)
        GL.glShaderSource(s, src)
        GL.glCompileShader(s)
        if not GL.glGetShaderiv(s, GL.GL_COMPILE_STATUS):
            sys.stderr.write("Mesa does not compile it:\n%s\n" % GL.glGetShaderInfoLog(s).decode())
            sys.exit(4)
        return s
    prog = GL.glCreateProgram()
    GL.glAttachShader(prog, shader(GL.GL_VERTEX_SHADER, vert))
    GL.glAttachShader(prog, shader(GL.GL_FRAGMENT_SHADER, frag))
    GL.glBindAttribLocation(prog, 0, "illum_Position")
    GL.glBindAttribLocation(prog, 1, "illum_Normal")
    GL.glLinkProgram(prog)
    if not GL.glGetProgramiv(prog, GL.GL_LINK_STATUS):
        sys.stderr.write("Mesa does not link it:\n%s\n" % GL.glGetProgramInfoLog(prog).decode())
        return 4
    GL.glUseProgram(prog)
    for name, binding in blocks.items():
        idx = GL.glGetUniformBlockIndex(prog, name)
        if idx != GL.GL_INVALID_INDEX:
            GL.glUniformBlockBinding(prog, idx, binding)
    mv = np.array(head["illum_ModelView"], np.float32)
    pj = np.array(head["illum_Projection"], np.float32)
    sizes = {b["name"]: b["size"] for b in materials["blocks"]}
    ubos = {}
    for name, binding in (("illum_Transform", 0), ("illum_Material", 1)):
        if name in sizes:
            b = GL.glGenBuffers(1)
            GL.glBindBuffer(GL.GL_UNIFORM_BUFFER, b)
            GL.glBufferData(GL.GL_UNIFORM_BUFFER, sizes[name], None, GL.GL_DYNAMIC_DRAW)
            GL.glBindBufferBase(GL.GL_UNIFORM_BUFFER, binding, b)
            ubos[name] = b
    if "illum_Transform" in ubos:
        data = bytearray(sizes["illum_Transform"])
        data[0:64] = mv.tobytes()
        data[64:128] = pj.tobytes()
        GL.glBindBuffer(GL.GL_UNIFORM_BUFFER, ubos["illum_Transform"])
        GL.glBufferSubData(GL.GL_UNIFORM_BUFFER, 0, len(data), bytes(data))
    else:
        GL.glUniformMatrix4fv(GL.glGetUniformLocation(prog, "illum_ModelView"), 1, GL.GL_FALSE, mv)
        GL.glUniformMatrix4fv(GL.glGetUniformLocation(prog, "illum_Projection"), 1, GL.GL_FALSE, pj)
    vao = GL.glGenVertexArrays(1)
    GL.glBindVertexArray(vao)
    by_name = {m["name"]: m["uniforms"] for m in materials["materials"]}
    for name, corners in groups.items():
        uniforms = by_name[name]
        if "illum_Material" in ubos:
            data = bytearray(sizes["illum_Material"])
            for e in uniforms:
                o, v = e["offset"], e["value"]
                if e["type"] == "int":
                    data[o:o + 4] = np.int32(v).tobytes()
                elif e["type"] == "float":
                    data[o:o + 4] = np.float32(v).tobytes()
                else:
                    data[o:o + 16] = np.array(v, np.float32).tobytes()
            GL.glBindBuffer(GL.GL_UNIFORM_BUFFER, ubos["illum_Material"])
            GL.glBufferSubData(GL.GL_UNIFORM_BUFFER, 0, len(data), bytes(data))
        else:
            for e in uniforms:
                loc = GL.glGetUniformLocation(prog, e["name"])
                if loc < 0:
                    continue
                if e["type"] == "int":
                    GL.glUniform1i(loc, e["value"])
                elif e["type"] == "float":
                    GL.glUniform1f(loc, e["value"])
                else:
                    GL.glUniform4f(loc, *e["value"])
        data = np.ascontiguousarray(corners)
        # world-space positions get w = 1 from the attribute default
        vbo = GL.glGenBuffers(1)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, data.nbytes, data, GL.GL_STATIC_DRAW)
        GL.glEnableVertexAttribArray(0)
        GL.glVertexAttribPointer(0, 3, GL.GL_FLOAT, GL.GL_FALSE, 24, ctypes.c_void_p(0))
        GL.glEnableVertexAttribArray(1)
        GL.glVertexAttribPointer(1, 3, GL.GL_FLOAT, GL.GL_FALSE, 24, ctypes.c_void_p(12))
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, len(corners))
        GL.glDeleteBuffers(1, [vbo])
    GL.glFinish()
    pixels = np.zeros((H, W, 4), dtype=np.uint8)
    GL.glReadPixels(0, 0, W, H, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, pixels)
    err = GL.glGetError()
    if err != GL.GL_NO_ERROR:
        sys.stderr.write("gl failure: GL error 0x%04x\n" % err)
        return 3
    rgb = np.ascontiguousarray(pixels[::-1, :, :3])
    llvmpipe_bunny.write_png(args.output, rgb.tobytes(), W, H, srgb=args.srgb)
    print("scene_check: %s (%s, %d triangles) -> %s"
          % (args.scene, args.target, sum(len(c) for c in groups.values()) // 3, args.output))
    if args.compare:
        c = llvmpipe_bunny.compare_png(args.output, args.compare, tol=args.tol)
        print("vs %s: %.5f of the pixels within %d/255 (%d of %d differ by more; max %d), "
              "%.5f equal" % (args.compare, c["within_tol"], args.tol,
                              round((1 - c["within_tol"]) * c["pixels"]), c["pixels"],
                              c["max_diff"], c["equal"]))
        if c["within_tol"] < args.min_share:
            print("FAIL: below %.4f" % args.min_share)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
