#!/usr/bin/env python3
"""Time Mesa's llvmpipe (through OSMesa) drawing an illum mesh benchmark scene.

    python3 tools/bench/llvmpipe_bunny.py benches/scenes/bunny-4lights-1080p.toml \
        [--runs 11] [--threads 1,2] [--wall-runs 5] [-o /tmp/llvmpipe-bunny.png] \
        [--compare /tmp/illum-bunny.png] [--json] [--min-idle 0.9]

The scene's one mesh (OBJ: v/vn/f read here) gets illum's angle-weighted smooth vertex
normals (corners without a file normal), is uploaded as one VBO + index buffer, and is drawn
with a GLSL 3.30 core fragment shader evaluating illum's per-pixel `phong` model:

    I = ka Ia Od + sum_l Ip_l [ kd Od max(N.L, 0) + ks Os max(R.V, 0)^n ],  S = 0 where N.L <= 0

with N the normalized interpolated normal (flipped on back faces, as illum does), V towards
the eye at each fragment (local viewer), then clamp to [0, 1] and 8-bit RGBA.  Supported:
directional and point lights without attenuation, coefficient-form materials, the
perspective camera, no shadows / reflection / depth cue (the script refuses anything else).

Three figures per llvmpipe thread count (LP_NUM_THREADS; it is read when the process creates
its pipe screen, so every thread count runs in its own child process):

  draw        glClear + glDrawElements + glFinish into a 1920x1080 RGBA8 + depth24 FBO,
              median of --runs frames after 2 warm-ups
  readback    the same plus glReadPixels of the RGBA8 frame into a preallocated buffer
  whole       wall time of a whole child process (`--frames 1`): Python start-up, imports,
              OBJ parse, normals, context, upload, one frame, readback, PNG written (pure
              Python + zlib level 1) -- median of --wall-runs processes

Also reported: the readback alone, the minimum of each series, and the CPU time per frame of
each thread of the timing process (the main thread runs Mesa's vertex stage, setup and
binning; "llvmpipe-N" threads rasterize and shade), which tells whether LP_NUM_THREADS took
effect even when a busy shared machine hides it in the wall times.

As a module:  measure(scene_toml_path, runs=11, threads=2) -> dict of medians (seconds),
plus compare_png(a, b, tol=2) for the image agreement.
"""

import argparse
import json
import math
import os
import struct
import subprocess
import sys
import time
import tomllib
import zlib

HERE = os.path.abspath(__file__)

# ---------------------------------------------------------------------------- scene


class SceneError(Exception):
    pass


def _col(v, default):
    if v is None:
        v = default
    if isinstance(v, (int, float)):
        return [float(v)] * 3
    if len(v) != 3:
        raise SceneError("colour must be a number or [r, g, b]: %r" % (v,))
    return [float(x) for x in v]


def _norm(v):
    n = math.sqrt(sum(x * x for x in v))
    return [x / n for x in v]


def load_view(s):
    """Image size, background, encoding and perspective camera of scene dict `s`, with
    illum's defaults (refusing samples > 1, other encodings and projections)."""
    img = s.get("image", {})
    if img.get("samples", 1) != 1:
        raise SceneError("image.samples != 1 is not supported")
    enc = img.get("encoding", "linear")
    if enc not in ("linear", "srgb"):
        raise SceneError("image.encoding %r" % enc)
    cam = s.get("camera", {})
    if cam.get("projection", "perspective") != "perspective":
        raise SceneError("only perspective cameras are supported")
    return {
        "width": int(img.get("width", 512)),
        "height": int(img.get("height", 512)),
        "background": _col(img.get("background"), 0.0),
        "encoding": enc,
        "eye": [float(x) for x in cam.get("eye", [0, 0, 5])],
        "look_at": [float(x) for x in cam.get("look_at", [0, 0, 0])],
        "up": [float(x) for x in cam.get("up", [0, 1, 0])],
        "fov_y": float(cam.get("fov_y", 45)),
    }


def load_lights(s):
    """Scene dict `s`'s lights: directional / point, no attenuation, no light ambient, <= 8."""
    lights = []
    for L in s.get("light", []):
        kind = L["kind"]
        if kind not in ("directional", "point"):
            raise SceneError("light kind %r is not supported" % kind)
        if L.get("attenuation", "none") != "none":
            raise SceneError("light attenuation is not supported")
        if any(_col(L.get("ambient"), 0.0)):
            raise SceneError("light ambient is not supported")
        inten = _col(L.get("intensity"), 1.0)
        lights.append({
            "kind": kind,
            # directional: L = -direction (the direction the light travels)
            "vec": ([-x for x in _norm(L["direction"])] if kind == "directional"
                    else [float(x) for x in L["position"]]),
            "diffuse": _col(L.get("diffuse"), inten),
            "specular": _col(L.get("specular"), inten),
        })
    if len(lights) > 8:
        raise SceneError("at most 8 lights")
    return lights


def load_scene(path):
    """The subset of illum's scene format this benchmark draws, with illum's defaults."""
    with open(path, "rb") as f:
        s = tomllib.load(f)
    view = load_view(s)
    sh = s.get("shading", {})
    if sh.get("model", "phong") != "phong":
        raise SceneError("only shading.model = phong is supported")
    if sh.get("interpolation", "phong") != "phong":
        raise SceneError("only shading.interpolation = phong is supported")
    if sh.get("viewer", "local") != "local" or sh.get("specular_weight", "constant") != "constant":
        raise SceneError("only viewer = local, specular_weight = constant are supported")
    if sh.get("shadows", False):
        raise SceneError("shadows are not supported")
    if "depth_cue" in s or "fog" in s:
        raise SceneError("depth cue / fog are not supported")
    lights = load_lights(s)
    objs = s.get("object", [])
    if len(objs) != 1 or objs[0].get("kind") != "mesh":
        raise SceneError("exactly one mesh object is supported")
    obj = objs[0]
    if "transform" in obj:
        raise SceneError("mesh transform is not supported")
    mats = s.get("material", {})
    m = mats.get(obj["material"], {}) if "material" in obj else {}
    if any(k in m for k in ("Ka", "Kd", "Ks", "kr", "kt", "emission", "model")):
        raise SceneError("only coefficient-form materials without kr/kt/emission")
    od, os_ = _col(m.get("color"), 1.0), _col(m.get("specular_color"), 1.0)
    ka, kd, ks = _col(m.get("ka"), 0.2), _col(m.get("kd"), 0.8), _col(m.get("ks"), 0.0)
    ia = _col(sh.get("ambient"), 1.0)
    return dict(view, **{
        "lights": lights,
        "ambient": [ka[i] * ia[i] * od[i] for i in range(3)],   # ka Ia Od
        "diffuse": [kd[i] * od[i] for i in range(3)],           # kd Od
        "specular": [ks[i] * os_[i] for i in range(3)],         # ks Os
        "n": float(m.get("n", m.get("Ns", 0.0))),
        "mesh": os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)),
                                              obj["path"])),
    })


# ---------------------------------------------------------------------------- mesh


def load_obj(path):
    """Parse v / vn / f (fan-triangulated; v, v/t, v//n, v/t/n, negative indices)."""
    pos, nrm, tris, tri_n = [], [], [], []
    with open(path, "r") as f:
        for line in f:
            if line.startswith("v "):
                p = line.split()
                pos.append((float(p[1]), float(p[2]), float(p[3])))
            elif line.startswith("vn "):
                p = line.split()
                nrm.append((float(p[1]), float(p[2]), float(p[3])))
            elif line.startswith("f "):
                vi, ni = [], []
                for c in line.split()[1:]:
                    parts = c.split("/")
                    v = int(parts[0])
                    vi.append(v - 1 if v > 0 else len(pos) + v)
                    if len(parts) >= 3 and parts[2]:
                        n = int(parts[2])
                        ni.append(n - 1 if n > 0 else len(nrm) + n)
                    else:
                        ni.append(None)
                for k in range(1, len(vi) - 1):
                    tris.append((vi[0], vi[k], vi[k + 1]))
                    t = (ni[0], ni[k], ni[k + 1])
                    ok = all(x is not None and 0 <= x < len(nrm) for x in t)
                    tri_n.append(t if ok else None)
    return pos, nrm, tris, tri_n


def build_buffers(pos, nrm, tris, tri_n):
    """Interleaved float32 [x y z nx ny nz] vertices + uint32 indices.

    Corners without file normals get illum's angle-weighted mean of the face normals around
    their position (Thuermer & Wuethrich), normalized; a zero sum gets the zero vector and
    the shader falls back to the face normal, as illum's shading_normal does."""
    import numpy as np
    P = np.asarray(pos, dtype=np.float32)
    T = np.asarray(tris, dtype=np.int64).reshape(-1, 3)
    if all(t is None for t in tri_n):
        a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
        fn = np.cross(b - a, c - a)
        ln = np.linalg.norm(fn, axis=1, keepdims=True)
        good = (ln[:, 0] > 0)
        fn = np.where(ln > 0, fn / np.where(ln > 0, ln, 1), 0).astype(np.float32)
        acc = np.zeros_like(P)
        corners = (a, b, c)
        for k in range(3):
            p0, p1, p2 = corners[k], corners[(k + 1) % 3], corners[(k + 2) % 3]
            e1, e2 = p1 - p0, p2 - p0
            e1 = e1 / np.maximum(np.linalg.norm(e1, axis=1, keepdims=True), 1e-30)
            e2 = e2 / np.maximum(np.linalg.norm(e2, axis=1, keepdims=True), 1e-30)
            ang = np.arccos(np.clip(np.einsum("ij,ij->i", e1, e2), -1.0, 1.0))
            w = (ang * good)[:, None] * fn
            np.add.at(acc, T[:, k], w)
        ln = np.linalg.norm(acc, axis=1, keepdims=True)
        N = np.where(ln > 0, acc / np.where(ln > 0, ln, 1), 0).astype(np.float32)
        verts = np.hstack([P, N]).astype(np.float32)
        idx = T.astype(np.uint32).ravel()
    else:
        # Mixed / file normals: unindexed corners (each corner its own vertex).
        smooth = build_buffers(pos, nrm, tris, [None] * len(tris))[0][:, 3:]
        Nf = np.asarray(nrm, dtype=np.float32) if nrm else np.zeros((0, 3), np.float32)
        out = np.empty((len(tris) * 3, 6), np.float32)
        for i, (t, tn) in enumerate(zip(tris, tri_n)):
            for k in range(3):
                out[3 * i + k, :3] = P[t[k]]
                if tn is None:
                    out[3 * i + k, 3:] = smooth[t[k]]
                else:
                    v = Nf[tn[k]]
                    l = float(np.linalg.norm(v))
                    out[3 * i + k, 3:] = v / l if l > 0 else 0
        verts, idx = out, np.arange(len(tris) * 3, dtype=np.uint32)
    return np.ascontiguousarray(verts), np.ascontiguousarray(idx)


# ---------------------------------------------------------------------------- PNG


def write_png(path, rgb_rows, width, height, srgb=False, level=1):
    """8-bit RGB PNG, filter 0 on every row; rgb_rows: bytes of height*width*3, top row first."""
    raw = bytearray()
    stride = width * 3
    for y in range(height):
        raw.append(0)
        raw += rgb_rows[y * stride:(y + 1) * stride]

    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2,
                                                            0, 0, 0))
    if srgb:
        out += chunk(b"sRGB", b"\x00")
    out += chunk(b"IDAT", zlib.compress(bytes(raw), level)) + chunk(b"IEND", b"")
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(out)
    os.replace(tmp, path)


def read_png(path):
    """Decode an 8-bit RGB/RGBA non-interlaced PNG -> (width, height, channels, bytes)."""
    import numpy as np
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError("%s: not a PNG" % path)
    i, idat = 8, bytearray()
    while i < len(data):
        ln, = struct.unpack(">I", data[i:i + 4])
        t = data[i + 4:i + 8]
        d = data[i + 8:i + 8 + ln]
        if t == b"IHDR":
            w, h, depth, ctype, _, _, interlace = struct.unpack(">IIBBBBB", d)
        elif t == b"IDAT":
            idat += d
        i += 12 + ln
    if depth != 8 or ctype not in (2, 6) or interlace:
        raise ValueError("%s: only 8-bit RGB/RGBA non-interlaced PNGs" % path)
    ch = 3 if ctype == 2 else 4
    raw = np.frombuffer(zlib.decompress(bytes(idat)), dtype=np.uint8).reshape(h, 1 + w * ch)
    filt, rows = raw[:, 0], raw[:, 1:].astype(np.int32)
    out = np.zeros((h, w * ch), dtype=np.int32)
    prev = np.zeros(w * ch, dtype=np.int32)
    for y in range(h):
        f, r = filt[y], rows[y]
        if f == 0:
            cur = r
        elif f == 2:
            cur = (r + prev) & 255
        elif f == 1:
            cur = (np.cumsum(r.reshape(w, ch), axis=0) & 255).ravel()
        else:  # Average / Paeth: sequential in x
            cur = r.copy()
            pl = prev.tolist()
            cl = cur.tolist()
            for x in range(w * ch):
                a = cl[x - ch] if x >= ch else 0
                b = pl[x]
                if f == 3:
                    cl[x] = (cl[x] + ((a + b) >> 1)) & 255
                else:
                    c = pl[x - ch] if x >= ch else 0
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pr = a if (pa <= pb and pa <= pc) else (b if pb <= pc else c)
                    cl[x] = (cl[x] + pr) & 255
            cur = np.asarray(cl, dtype=np.int32)
        out[y] = cur
        prev = cur
    return w, h, ch, out.astype(np.uint8).reshape(h, w, ch)


def compare_png(a_path, b_path, tol=2):
    import numpy as np
    wa, ha, _, A = read_png(a_path)
    wb, hb, _, B = read_png(b_path)
    if (wa, ha) != (wb, hb):
        raise ValueError("sizes differ: %dx%d vs %dx%d" % (wa, ha, wb, hb))
    d = np.abs(A[:, :, :3].astype(np.int16) - B[:, :, :3].astype(np.int16)).max(axis=2)
    cov_a, cov_b = A[:, :, :3].any(axis=2), B[:, :, :3].any(axis=2)
    cov = cov_a | cov_b
    return {
        "pixels": int(d.size),
        "within_tol": float((d <= tol).mean()),
        "within_tol_covered": float((d[cov] <= tol).mean()) if cov.any() else 1.0,
        "covered_pixels": int(cov.sum()),
        "equal": float((d == 0).mean()),
        "max_diff": int(d.max()),
        "mean_diff_covered": float(d[cov].mean()) if cov.any() else 0.0,
        "coverage_mismatch": int((cov_a != cov_b).sum()),
        "tol": tol,
    }


# ---------------------------------------------------------------------------- GL

VS = """#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
uniform mat4 u_mvp;
out vec3 v_pos;
out vec3 v_nrm;
void main() {
    v_pos = a_pos;
    v_nrm = a_nrm;
    gl_Position = u_mvp * vec4(a_pos, 1.0);
}
"""

def glsl_light_terms(lights, specular, kd="u_kd"):
    """The GLSL of the unrolled light loop (count and kinds compiled in): per light, L and
    ndl = N.L, then where ndl > 0 the `specular` lines (setting float S from N, L, V, ndl)
    and I += Id kd ndl + Is u_ks S."""
    terms = []
    for i, L in enumerate(lights):
        lvec = ("u_vec[%d]" % i if L["kind"] == "directional"
                else "normalize(u_vec[%d] - v_pos)" % i)
        terms.append("""    {
        vec3 L = %s;
        float ndl = dot(N, L);
        if (ndl > 0.0) {
%s            I += u_idiff[%d] * %s * ndl + u_ispec[%d] * u_ks * S;
        }
    }
""" % (lvec, specular, i, kd, i))
    return "".join(terms)


def glsl_normal(zero_normals):
    """GLSL setting vec3 N, the normalized interpolated normal; with zero_normals, the face
    normal where it is zero (illum: a zero vertex normal falls back to the face normal)."""
    if zero_normals:
        return ("    vec3 fn = normalize(cross(dFdx(v_pos), dFdy(v_pos)));\n"
                "    float l = length(v_nrm);\n"
                "    vec3 N = l > 0.0 ? v_nrm / l : fn;\n")
    return "    vec3 N = normalize(v_nrm);\n"


# The end of both fragment shaders: clamp, the sRGB curve for encoding = "srgb", RGBA out.
GLSL_OUT = """    I = clamp(I, 0.0, 1.0);
    if (u_srgb) {
        I = mix(12.92 * I, 1.055 * pow(I, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, I));
    }
    o_color = vec4(I, 1.0);
}
"""


def fragment_shader(lights, zero_normals):
    """GLSL 3.30 fragment shader for these lights: the light count and kinds are compiled
    in (the loop unrolled, as an application that knows its lights would write it; with a
    uniform loop count llvmpipe was ~1.4x slower here); colours and vectors are uniforms."""
    normal = glsl_normal(zero_normals)
    terms = glsl_light_terms(lights, (
        "            vec3 R = 2.0 * N * ndl - L;\n"
        "            float S = u_n == 0.0 ? 1.0 : pow(max(dot(R, V), 0.0), u_n);\n"))
    return """#version 330 core
in vec3 v_pos;
in vec3 v_nrm;
uniform vec3 u_eye;
uniform vec3 u_ambient;   // ka Ia Od
uniform vec3 u_kd;        // kd Od
uniform vec3 u_ks;        // ks Os
uniform float u_n;
uniform vec3 u_vec[8];    // directional: L (towards the light); point: position
uniform vec3 u_idiff[8];
uniform vec3 u_ispec[8];
uniform bool u_srgb;
out vec4 o_color;
void main() {
%s    if (!gl_FrontFacing) N = -N;                   // illum shades the side the ray sees
    vec3 V = normalize(u_eye - v_pos);             // local viewer
    vec3 I = u_ambient;
%s""" % (normal, terms) + GLSL_OUT


def _sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def view_proj(sc, verts):
    """Column-major 4x4 MVP for illum's camera; near/far from the mesh's eye-plane depths."""
    import numpy as np
    eye = sc["eye"]
    f = _norm(_sub(sc["look_at"], eye))
    r = _norm(_cross(f, sc["up"]))
    u = _cross(r, f)
    view = np.array([[r[0], r[1], r[2], -_dot(r, eye)],
                     [u[0], u[1], u[2], -_dot(u, eye)],
                     [-f[0], -f[1], -f[2], _dot(f, eye)],
                     [0, 0, 0, 1]], dtype=np.float64)
    depth = (verts[:, :3].astype(np.float64) - np.asarray(eye)) @ np.asarray(f)
    zmax = float(depth.max())
    zmin = float(depth.min())
    extent = max(float(np.abs(verts[:, :3]).max()), max(abs(x) for x in eye), 1e-9)
    near = 0.5 * zmin if zmin > 0 else 1e-6 * extent
    far = 2.0 * zmax if zmax > 0 else 1.0
    t = math.tan(math.radians(sc["fov_y"]) / 2)
    aspect = sc["width"] / sc["height"]
    proj = np.array([[1 / (t * aspect), 0, 0, 0],
                     [0, 1 / t, 0, 0],
                     [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
                     [0, 0, -1, 0]], dtype=np.float64)
    return (proj @ view).astype(np.float32), near, far


def llvmpipe_thread_names():
    """Names of this process's threads (llvmpipe's rasterizer threads are 'llvmpipe-N')."""
    names = []
    try:
        for t in os.listdir("/proc/self/task"):
            with open("/proc/self/task/%s/comm" % t) as f:
                names.append(f.read().strip())
    except OSError:
        pass
    return sorted(names)


def thread_cpu_s():
    """{thread name: user+system CPU seconds} of this process's threads (same names summed)."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for t in os.listdir("/proc/self/task"):
        try:
            with open("/proc/self/task/%s/stat" % t) as f:
                st = f.read()
        except OSError:
            continue
        name = st[st.index("(") + 1:st.rindex(")")]
        fields = st[st.rindex(")") + 2:].split()
        out[name] = out.get(name, 0.0) + (int(fields[11]) + int(fields[12])) / tick
    return out


def gl_context(compat_fallback=True):
    """An OSMesa 3.3 core context (with compat_fallback, else a compatibility one), made
    current on a 16x16 dummy window-system buffer: frames go to an FBO (gl_target), so
    glFinish does not also copy each frame into the OSMesa user buffer.
    -> (ctx, dummy, info); keep `dummy` alive while the context is current."""
    import numpy as np
    from OpenGL import GL, osmesa
    attribs = np.array([osmesa.OSMESA_FORMAT, osmesa.OSMESA_RGBA,
                        osmesa.OSMESA_DEPTH_BITS, 24,
                        osmesa.OSMESA_PROFILE, osmesa.OSMESA_CORE_PROFILE,
                        osmesa.OSMESA_CONTEXT_MAJOR_VERSION, 3,
                        osmesa.OSMESA_CONTEXT_MINOR_VERSION, 3, 0], dtype=np.int32)
    ctx = osmesa.OSMesaCreateContextAttribs(attribs, None)
    profile = "3.3 core (OSMesaCreateContextAttribs)"
    if not ctx and compat_fallback:
        ctx = osmesa.OSMesaCreateContextExt(osmesa.OSMESA_RGBA, 24, 0, 0, None)
        profile = "compatibility (OSMesaCreateContextExt)"
    if not ctx:
        raise RuntimeError("OSMesa context creation failed" if compat_fallback
                           else "OSMesa 3.3 core context creation failed")
    dummy = np.zeros((16, 16, 4), dtype=np.uint8)
    if not osmesa.OSMesaMakeCurrent(ctx, dummy, GL.GL_UNSIGNED_BYTE, 16, 16):
        raise RuntimeError("OSMesaMakeCurrent failed")
    info = {
        "GL_RENDERER": GL.glGetString(GL.GL_RENDERER).decode(),
        "GL_VERSION": GL.glGetString(GL.GL_VERSION).decode(),
        "GL_SHADING_LANGUAGE_VERSION":
            GL.glGetString(GL.GL_SHADING_LANGUAGE_VERSION).decode(),
        "context": profile,
    }
    return ctx, dummy, info


def gl_program(vs, fs, attrib_names=()):
    """Compile, link and use a vertex + fragment shader program; attrib_names[i] is bound to
    location i before linking (for GLSL without layout qualifiers)."""
    from OpenGL import GL

    def shader(kind, src):
        s = GL.glCreateShader(kind)
        GL.glShaderSource(s, src)
        GL.glCompileShader(s)
        if not GL.glGetShaderiv(s, GL.GL_COMPILE_STATUS):
            raise RuntimeError(GL.glGetShaderInfoLog(s).decode())
        return s
    prog = GL.glCreateProgram()
    GL.glAttachShader(prog, shader(GL.GL_VERTEX_SHADER, vs))
    GL.glAttachShader(prog, shader(GL.GL_FRAGMENT_SHADER, fs))
    for i, name in enumerate(attrib_names):
        GL.glBindAttribLocation(prog, i, name)
    GL.glLinkProgram(prog)
    if not GL.glGetProgramiv(prog, GL.GL_LINK_STATUS):
        raise RuntimeError(GL.glGetProgramInfoLog(prog).decode())
    GL.glUseProgram(prog)
    return prog


def set_uniforms(prog, sc, mvp, mat):
    """The shaders' common uniforms: u_mvp, u_eye, u_srgb and the lights from scene `sc`;
    u_ambient, u_kd, u_ks, u_n from mat["ambient"], ["diffuse"], ["specular"], ["n"].
    -> U(name), the uniform location lookup."""
    from OpenGL import GL
    U = lambda name: GL.glGetUniformLocation(prog, name)  # noqa: E731
    GL.glUniformMatrix4fv(U("u_mvp"), 1, GL.GL_TRUE, mvp)
    GL.glUniform3f(U("u_eye"), *sc["eye"])
    GL.glUniform3f(U("u_ambient"), *mat["ambient"])
    GL.glUniform3f(U("u_kd"), *mat["diffuse"])
    GL.glUniform3f(U("u_ks"), *mat["specular"])
    GL.glUniform1f(U("u_n"), mat["n"])
    GL.glUniform1i(U("u_srgb"), 1 if sc["encoding"] == "srgb" else 0)
    for i, L in enumerate(sc["lights"]):
        GL.glUniform3f(U("u_vec[%d]" % i), *L["vec"])
        GL.glUniform3f(U("u_idiff[%d]" % i), *L["diffuse"])
        GL.glUniform3f(U("u_ispec[%d]" % i), *L["specular"])
    return U


def gl_target(W, H, background):
    """Bind a W x H RGBA8 + depth24 FBO; depth test LESS, no culling, clear colour
    `background` (clamped to 1)."""
    from OpenGL import GL
    fbo = GL.glGenFramebuffers(1)
    GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
    rb_c, rb_d = GL.glGenRenderbuffers(2)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb_c)
    GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA8, W, H)
    GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0,
                                 GL.GL_RENDERBUFFER, rb_c)
    GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb_d)
    GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_DEPTH_COMPONENT24, W, H)
    GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT,
                                 GL.GL_RENDERBUFFER, rb_d)
    if GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) != GL.GL_FRAMEBUFFER_COMPLETE:
        raise RuntimeError("FBO incomplete")
    GL.glViewport(0, 0, W, H)
    GL.glEnable(GL.GL_DEPTH_TEST)
    GL.glDepthFunc(GL.GL_LESS)
    GL.glDisable(GL.GL_CULL_FACE)
    bg = background
    GL.glClearColor(min(bg[0], 1), min(bg[1], 1), min(bg[2], 1), 1.0)


def gl_mesh(verts, idx, layout):
    """Upload interleaved float32 rows `verts` as one VBO and uint32 `idx` as the index
    buffer of a bound VAO; layout: (location, floats, byte offset) per attribute.  Then
    glFinish and raise on any GL error of the setup so far."""
    from OpenGL import GL
    vao = GL.glGenVertexArrays(1)
    GL.glBindVertexArray(vao)
    vbo, ibo = GL.glGenBuffers(2)
    GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
    GL.glBufferData(GL.GL_ARRAY_BUFFER, verts.nbytes, verts, GL.GL_STATIC_DRAW)
    GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, ibo)
    GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, idx.nbytes, idx, GL.GL_STATIC_DRAW)
    stride = int(verts.shape[1]) * verts.itemsize
    for loc, n, off in layout:
        GL.glEnableVertexAttribArray(loc)
        GL.glVertexAttribPointer(loc, n, GL.GL_FLOAT, GL.GL_FALSE, stride, GL.GLvoidp(off))
    GL.glFinish()
    err = GL.glGetError()
    if err != GL.GL_NO_ERROR:
        raise RuntimeError("GL error 0x%04x during setup" % err)


def run_frames(W, H, count, frames):
    """Draw `count` indices (glClear + glDrawElements + glFinish) and read the W x H RGBA8
    frame back.  frames == 1: once.  Otherwise 2 warm-ups, then `frames` interleaved
    measurements of the draw, the readback alone and draw + readback, with the CPU time
    per frame of each thread.  -> (pixels, {timing keys}; empty for frames == 1)."""
    import numpy as np
    from OpenGL import GL
    pixels = np.empty((H, W, 4), dtype=np.uint8)
    null = GL.GLvoidp(0)

    def draw():
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glDrawElements(GL.GL_TRIANGLES, count, GL.GL_UNSIGNED_INT, null)
        GL.glFinish()

    def readback():
        GL.glReadPixels(0, 0, W, H, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, pixels)

    res = {}
    if frames == 1:
        draw()
        readback()
        return pixels, res
    for _ in range(2):
        draw()
        readback()
    d, dr, rb = [], [], []
    cpu0, w0 = thread_cpu_s(), time.perf_counter()
    for _ in range(frames):   # interleave the measurements
        t0 = time.perf_counter()
        draw()
        t1 = time.perf_counter()
        readback()                 # the readback alone, of the finished frame
        t2 = time.perf_counter()
        d.append(t1 - t0)
        rb.append(t2 - t1)
        t0 = time.perf_counter()
        draw()
        readback()
        dr.append(time.perf_counter() - t0)
    cpu1, w1 = thread_cpu_s(), time.perf_counter()
    # CPU time per drawn frame of each thread: the main thread ("python3") runs Mesa's
    # vertex shading, clipping, triangle setup and binning; "llvmpipe-N" rasterize + shade.
    nf = 2 * frames
    res["cpu_ms_per_frame_by_thread"] = {
        k: round(1e3 * (cpu1.get(k, 0.0) - cpu0.get(k, 0.0)) / nf, 1) for k in cpu1}
    res["wall_ms_per_frame_in_loop"] = round(1e3 * (w1 - w0) / nf, 1)
    for k, v in (("draw", d), ("draw_readback", dr), ("readback", rb)):
        v.sort()
        res[k + "_s"] = v[len(v) // 2]
        res[k + "_all_s"] = v
    return pixels, res


def write_frame(path, pixels, W, H, srgb):
    """Write the RGBA8 frame read back from GL (rows bottom first) as an RGB PNG."""
    import numpy as np
    rgb = np.ascontiguousarray(pixels[::-1, :, :3])   # GL rows are bottom first
    write_png(path, rgb.tobytes(), W, H, srgb=srgb)


def run_child(args):
    """One process: set up, draw, time, read back, optionally write the PNG; returns dict."""
    t_start = time.perf_counter()
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    import OpenGL
    OpenGL.ERROR_CHECKING = False          # keep PyOpenGL's per-call glGetError out of timings
    import numpy as np
    from OpenGL import osmesa
    t_import = time.perf_counter()

    sc = load_scene(args.scene)
    pos, nrm, tris, tri_n = load_obj(sc["mesh"])
    t_parse = time.perf_counter()
    verts, idx = build_buffers(pos, nrm, tris, tri_n)
    t_normals = time.perf_counter()
    W, H = sc["width"], sc["height"]

    ctx, dummy, info = gl_context()
    profile = info["context"]
    zero_normals = bool((np.abs(verts[:, 3:]).sum(axis=1) == 0).any())
    vs, fs = VS, fragment_shader(sc["lights"], zero_normals)
    if "core" not in profile:
        vs = vs.replace("#version 330 core", "#version 130").replace(
            "layout(location = 0) in", "in").replace("layout(location = 1) in", "in")
        fs = fs.replace("#version 330 core", "#version 130")
    prog = gl_program(vs, fs, ("a_pos", "a_nrm"))
    mvp, near, far = view_proj(sc, verts)
    set_uniforms(prog, sc, mvp, sc)
    gl_target(W, H, sc["background"])
    gl_mesh(verts, idx, ((0, 3, 0), (1, 3, 12)))
    t_setup = time.perf_counter()

    res = {"info": info, "near": near, "far": far, "triangles": len(tris),
           "vertices": int(verts.shape[0]), "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS")}
    pixels, timings = run_frames(W, H, int(idx.size), args.frames)
    res.update(timings)
    t_frame = time.perf_counter()
    res["threads_in_process"] = llvmpipe_thread_names()
    if args.output:
        write_frame(args.output, pixels, W, H, sc["encoding"] == "srgb")
    t_end = time.perf_counter()
    res["stages_s"] = {"imports": t_import - t_start, "obj_parse": t_parse - t_import,
                       "normals": t_normals - t_parse, "context_shaders_upload":
                       t_setup - t_normals, "frames": t_frame - t_setup,
                       "png": t_end - t_frame, "in_python_total": t_end - t_start}
    osmesa.OSMesaDestroyContext(ctx)
    del dummy
    return res


# ---------------------------------------------------------------------------- driver


def _child_env(threads):
    env = dict(os.environ)
    env["PYOPENGL_PLATFORM"] = "osmesa"
    env["GALLIUM_DRIVER"] = "llvmpipe"
    env["LP_NUM_THREADS"] = str(threads)
    return env


def _cpu_idle(interval=1.0):
    """Fraction of all CPUs idle over `interval` seconds (from /proc/stat)."""
    def snap():
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:]]
        return v[3] + v[4], sum(v)
    i0, t0 = snap()
    time.sleep(interval)
    i1, t1 = snap()
    return (i1 - i0) / max(t1 - t0, 1)


QUIET = {"min_idle": None, "max_wait_s": 30.0}


def wait_for_quiet():
    """With QUIET["min_idle"] set, wait (at most QUIET["max_wait_s"]) until the machine is that idle."""
    if QUIET["min_idle"] is None:
        return None
    t_end = time.time() + QUIET["max_wait_s"]
    while True:
        idle = _cpu_idle()
        if idle >= QUIET["min_idle"] or time.time() > t_end:
            return idle


def spawn_child(script, scene, threads, frames, output=None, child_args=()):
    """Run `script --child scene --frames N [child_args] [-o output]` with LP_NUM_THREADS =
    threads (after wait_for_quiet) -> (its JSON result, wall seconds of the process)."""
    idle = wait_for_quiet()
    if idle is not None:
        sys.stderr.write("[idle %.0f%%] " % (100 * idle))
    cmd = [sys.executable, script, "--child", scene, "--frames", str(frames)]
    cmd += list(child_args)
    if output:
        cmd += ["-o", output]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=_child_env(threads), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError("child failed (%d): %s" % (p.returncode, p.stderr.strip()))
    return json.loads(p.stdout.strip().splitlines()[-1]), wall


def measure_script(script, tmp_tag, scene_toml_path, runs, threads, wall_runs, output,
                   child_args=(), extra_keys=()):
    """measure() for any script with this one's --child protocol: one child for the frame
    timings, `wall_runs` one-frame children for the whole-process time (the last writes
    `output` when given, the others /tmp/<tmp_tag>-<pid>-<threads>.png, removed);
    extra_keys: more keys copied from the timing child's result."""
    scene = os.path.abspath(scene_toml_path)
    r, _ = spawn_child(script, scene, threads, runs, None, child_args)
    walls, last = [], None
    for i in range(wall_runs):
        out = output if (output and i == wall_runs - 1) else (
            "/tmp/%s-%d-%d.png" % (tmp_tag, os.getpid(), threads))
        last, w = spawn_child(script, scene, threads, 1, out, child_args)
        walls.append(w)
        if out != output:
            os.unlink(out)
    walls.sort()
    res = {
        "threads": threads,
        "draw_s": r["draw_s"],
        "draw_readback_s": r["draw_readback_s"],
        "readback_s": r["readback_s"],
        "draw_min_s": r["draw_all_s"][0],
        "draw_readback_min_s": r["draw_readback_all_s"][0],
        "whole_process_min_s": min(walls),
        "whole_process_s": walls[len(walls) // 2],
        "whole_process_all_s": walls,
        "draw_all_s": r["draw_all_s"],
        "draw_readback_all_s": r["draw_readback_all_s"],
        "renderer": r["info"]["GL_RENDERER"],
        "version": r["info"]["GL_VERSION"],
        "context": r["info"]["context"],
        "process_threads": r["threads_in_process"],
        "cpu_ms_per_frame_by_thread": r["cpu_ms_per_frame_by_thread"],
        "one_frame_stages_s": last["stages_s"] if last else None,
    }
    for k in extra_keys:
        res[k] = r[k]
    res["runs"] = runs
    return res


def measure(scene_toml_path, runs=11, threads=2, wall_runs=5, output=None):
    """Medians, in seconds, for one llvmpipe thread count:
    {"draw_s", "draw_readback_s", "whole_process_s", "threads", "renderer", "version", ...}.
    Spawns one child for the frame timings and `wall_runs` one-frame children for the
    whole-process time (the last one writes `output` when given)."""
    return measure_script(HERE, "llvmpipe-bunny", scene_toml_path, runs, threads, wall_runs,
                          output)


def print_rows(rows, output):
    """The text report's table of medians, CPU per thread, one-frame stages and PNG path."""
    print("medians (min in brackets)")
    print("| LP_NUM_THREADS | draw | draw + readback | readback alone "
          "| whole process (1 frame + PNG) | llvmpipe threads seen |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        lp = sum(1 for n in r["process_threads"] if n.startswith("llvmpipe"))
        print("| %d | %.1f (%.1f) ms | %.1f (%.1f) ms | %.1f ms | %.0f (%.0f) ms | %d |"
              % (r["threads"], 1e3 * r["draw_s"], 1e3 * r["draw_min_s"],
                 1e3 * r["draw_readback_s"], 1e3 * r["draw_readback_min_s"],
                 1e3 * r["readback_s"], 1e3 * r["whole_process_s"],
                 1e3 * r["whole_process_min_s"], lp))
    for r in rows:
        print("LP_NUM_THREADS=%d: CPU ms per frame by thread %s"
              % (r["threads"], r["cpu_ms_per_frame_by_thread"]))
    st = rows[-1]["one_frame_stages_s"]
    if st:
        print("one-frame process stages (ms): " +
              ", ".join("%s %.0f" % (k, 1e3 * v) for k, v in st.items()))
    print("PNG: %s" % output)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--runs", type=int, default=11, help="timed frames (median)")
    ap.add_argument("--threads", default="1,2", help="LP_NUM_THREADS values, comma-separated")
    ap.add_argument("--wall-runs", type=int, default=5, help="whole-process runs (median)")
    ap.add_argument("-o", "--output", default="/tmp/llvmpipe-bunny.png")
    ap.add_argument("--compare", help="illum's PNG of the same scene: report agreement")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--min-idle", type=float, metavar="FRACTION",
                    help="before each child process, wait (up to 30 s) until the CPUs "
                         "were this idle over 1 s, e.g. 0.9 on a shared machine")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--frames", type=int, default=11, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(run_child(args)))
        return 0
    QUIET["min_idle"] = args.min_idle
    rows = []
    threads = [int(t) for t in args.threads.split(",")]
    for t in threads:
        rows.append(measure(args.scene, args.runs, t, args.wall_runs,
                            args.output if t == threads[-1] else None))
    cmp_ = None
    if args.compare:
        cmp_ = compare_png(args.output, args.compare)
    if args.json:
        print(json.dumps({"results": rows, "compare": cmp_}, indent=1))
        return 0
    r0 = rows[0]
    print("%s | %s | %s" % (r0["renderer"], r0["version"], r0["context"]))
    print("scene %s, %d timed frames, whole process median of %d"
          % (args.scene, args.runs, args.wall_runs))
    print_rows(rows, args.output)
    if cmp_:
        print("vs %s: %.4f of all pixels within %d/255 (%.4f of the %d covered), "
              "%.4f equal, max diff %d, coverage mismatch %d px"
              % (args.compare, cmp_["within_tol"], cmp_["tol"], cmp_["within_tol_covered"],
                 cmp_["covered_pixels"], cmp_["equal"], cmp_["max_diff"],
                 cmp_["coverage_mismatch"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
