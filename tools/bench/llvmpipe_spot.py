#!/usr/bin/env python3
"""Time Mesa's llvmpipe (through OSMesa) drawing illum's textured Spot benchmark scene.

    python3 tools/bench/llvmpipe_spot.py benches/scenes/spot-textured-1080p.toml \
        --without-unsupported [--runs 11] [--threads 2] [--wall-runs 5] \
        [-o /tmp/llvmpipe-spot.png] [--compare /tmp/illum-spot.png] \
        [--write-scene /tmp/spot-free.toml] [--mips gl|numpy] [--json] [--min-idle 0.9]

The peer measurement for illum's textured rendering (benches/scenes/spot-textured-1080p.toml
and spot-untextured-1080p.toml): the scene's one OBJ mesh (v / vt / f read here; its MTL's
Ka, Kd, Ks, Ns and map_Kd) gets illum's angle-weighted smooth vertex normals per position
(llvmpipe_bunny.build_buffers), each distinct (position, vt) corner becomes one vertex
[x y z nx ny nz u v], uploaded as one VBO + index buffer, and is drawn with a GLSL 3.30 core
fragment shader of illum's per-pixel `blinn-phong` model with the MTL material in colour
form (k_a = Ka, k_d = Kd, k_s = 1, O_s = Ks, n = Ns, O_d = the texel, or 1 untextured):

    I = Ka Ia Od + sum_l Ip_l [ Kd Od max(N.L, 0) + Ks max(N.H, 0)^n ],
    H = normalize(L + V),  S = 0 where N.L <= 0

N the normalized interpolated normal, flipped on back faces (illum shades the side the ray
sees), V towards the eye at each fragment; then clamp to [0, 1] and, for encoding = "srgb",
the sRGB curve in the shader, into an RGBA8 frame.

The texture (map_Kd, with shading.textures = "on" or "map_kd"): the PNG (pure-Python decode,
llvmpipe_bunny.read_png) is uploaded bottom row first (GL's t = 0 is the image's bottom row,
illum's v = 0), internal format GL_SRGB8 (GL decodes the sRGB bytes to linear before
filtering, as illum decodes colour maps), GL_REPEAT, min GL_LINEAR_MIPMAP_LINEAR, mag
GL_LINEAR, no anisotropy.  Mip levels: `--mips gl` (default) glGenerateMipmap; `--mips numpy`
builds them here as illum does (2x2 box average of linear values, carried in float), each
level stored as sRGB bytes.  Level of detail differs by design: GL takes, per 2x2 quad, the
larger uv derivative along the screen axes; illum a per-sample ray cone (its width over
|cos theta|), so small texture differences are expected (docs/textures.md).

What GL cannot do here and the script refuses unless --without-unsupported: shadows
(shading.shadows = true) and planes (the floor, kind = "plane").  With the flag, it ignores
shadows and drops every plane, and says so on stderr and in the JSON ("dropped"); --write-scene
PATH writes the same reduced scene for illum (shadows = false, no planes, the mesh path made
absolute), so both renderers can be timed and compared on the same picture.  Also refused:
other models / interpolations, attenuation, spots, light ambient, more than one mesh or one
MTL material, vn in the OBJ, map options, maps other than map_Kd, scene-file materials on the
mesh, samples > 1.

Figures per llvmpipe thread count, as llvmpipe_bunny.py (each in its own child process, as
LP_NUM_THREADS is read at pipe-screen creation):

  draw        glClear + glDrawElements + glFinish into a 1920x1080 RGBA8 + depth24 FBO,
              median of --runs frames after 2 warm-ups
  readback    the same plus glReadPixels of the RGBA8 frame into a preallocated buffer
  whole       wall time of a whole child process (`--frames 1`): Python start-up, imports,
              OBJ + MTL parse, normals, texture PNG decode, context, shaders, upload, mips,
              one frame, readback, PNG written (pure Python + zlib level 1); median of
              --wall-runs processes

plus the readback alone, each series' minimum, the one-frame process's stages and the CPU time
per frame of each thread (main thread: vertex stage, setup, binning; "llvmpipe-N": raster +
fragment shading + texture sampling).

As a module:  measure(scene_toml_path, runs=11, threads=2, ...) -> dict of medians (seconds);
compare_png (from llvmpipe_bunny) for the image agreement.
"""

import argparse
import json
import os
import sys
import time
import tomllib

HERE = os.path.abspath(__file__)
sys.path.insert(0, os.path.dirname(HERE))
# llvmpipe_bunny: scene view + lights, normals, camera, GL setup, frame timing, PNG I/O,
# compare, child spawning and measure() plumbing
import llvmpipe_bunny as lb  # noqa: E402
from llvmpipe_bunny import SceneError, _col  # noqa: E402

# ---------------------------------------------------------------------------- scene


def load_mtl(path):
    """{name: {"Ka", "Kd", "Ks", "Ns", "illum", "map_Kd"}} of an MTL file (a plain subset)."""
    mats, cur = {}, None
    with open(path, "r") as f:
        for line in f:
            p = line.split("#", 1)[0].split()
            if not p:
                continue
            key = p[0]
            if key == "newmtl":
                cur = mats.setdefault(" ".join(p[1:]), {})
            elif cur is None:
                continue
            elif key in ("Ka", "Kd", "Ks"):
                v = [float(x) for x in p[1:4]]
                cur[key] = v * 3 if len(v) == 1 else v
            elif key == "Ns":
                cur["Ns"] = float(p[1])
            elif key == "illum":
                cur["illum"] = int(p[1])
            elif key.lower() == "map_kd":
                if len(p) != 2 or p[1].startswith("-"):
                    raise SceneError("%s: map_Kd options are not supported" % path)
                cur["map_Kd"] = os.path.join(os.path.dirname(path), p[1])
            elif key.lower().startswith("map_") or key.lower() in ("bump", "norm", "disp"):
                raise SceneError("%s: %s is not supported (map_Kd only)" % (path, key))
            elif key in ("d", "Tr", "Tf", "Ke", "Ni"):
                pass   # not used by illum's local model for an opaque illum-2 material
    return mats


def load_obj(path):
    """v / vt / f (fan-triangulated, negative indices), mtllib / usemtl.
    -> pos, uv, tris [(v0, v1, v2)], tri_t [(t0, t1, t2) or -1s], mtllibs, materials used."""
    pos, uv, tris, tri_t, libs, used = [], [], [], [], [], set()
    cur = None
    with open(path, "r") as f:
        for line in f:
            if line.startswith("v "):
                p = line.split()
                pos.append((float(p[1]), float(p[2]), float(p[3])))
            elif line.startswith("vt "):
                p = line.split()
                uv.append((float(p[1]), float(p[2]) if len(p) > 2 else 0.0))
            elif line.startswith("vn "):
                raise SceneError("%s: vn (file normals) is not supported here" % path)
            elif line.startswith("f "):
                vi, ti = [], []
                for c in line.split()[1:]:
                    parts = c.split("/")
                    v = int(parts[0])
                    vi.append(v - 1 if v > 0 else len(pos) + v)
                    if len(parts) >= 2 and parts[1]:
                        t = int(parts[1])
                        ti.append(t - 1 if t > 0 else len(uv) + t)
                    else:
                        ti.append(-1)
                for k in range(1, len(vi) - 1):
                    tris.append((vi[0], vi[k], vi[k + 1]))
                    tri_t.append((ti[0], ti[k], ti[k + 1]))
                used.add(cur)
            elif line.startswith("mtllib "):
                libs += line.split()[1:]
            elif line.startswith("usemtl "):
                cur = line.split(None, 1)[1].strip()
    return pos, uv, tris, tri_t, libs, used


def reduced_scene(s):
    """The scene without what GL cannot draw here: shadows off, planes dropped.
    -> (scene dict, [what was dropped])."""
    s = json.loads(json.dumps(s))   # deep copy
    dropped = []
    sh = s.setdefault("shading", {})
    if sh.get("shadows", False):
        sh["shadows"] = False
        dropped.append("shadows")
    objs = s.get("object", [])
    planes = [o for o in objs if o.get("kind") == "plane"]
    if planes:
        s["object"] = [o for o in objs if o.get("kind") != "plane"]
        dropped.append("%d plane(s)" % len(planes))
    return s, dropped


def load_scene(path, without_unsupported=False):
    """The subset of illum's scene format this benchmark draws, with illum's defaults."""
    with open(path, "rb") as f:
        s = tomllib.load(f)
    dropped = []
    if without_unsupported:
        s, dropped = reduced_scene(s)
    view = lb.load_view(s)
    sh = s.get("shading", {})
    if sh.get("model", "phong") != "blinn-phong":
        raise SceneError("only shading.model = blinn-phong is supported "
                         "(llvmpipe_bunny.py draws phong)")
    if sh.get("interpolation", "phong") != "phong":
        raise SceneError("only shading.interpolation = phong is supported")
    if sh.get("viewer", "local") != "local" or sh.get("specular_weight", "constant") != "constant":
        raise SceneError("only viewer = local, specular_weight = constant are supported")
    if sh.get("fresnel", False):
        raise SceneError("fresnel is not supported")
    if sh.get("shadows", False):
        raise SceneError("shadows are not supported by GL here: pass --without-unsupported "
                         "to draw without them (and time illum's --write-scene copy)")
    if sh.get("texture_filter", "trilinear") != "trilinear":
        raise SceneError("only texture_filter = trilinear (GL_LINEAR_MIPMAP_LINEAR)")
    tex_mode = sh.get("textures", "on")
    if tex_mode not in ("on", "off", "map_kd"):
        raise SceneError("shading.textures %r is not supported" % tex_mode)
    if "depth_cue" in s or "fog" in s:
        raise SceneError("depth cue / fog are not supported")
    lights = lb.load_lights(s)
    objs = s.get("object", [])
    kinds = [o.get("kind") for o in objs]
    if "plane" in kinds:
        raise SceneError("planes are not drawn by GL here: pass --without-unsupported to "
                         "drop them (and time illum's --write-scene copy)")
    if kinds != ["mesh"]:
        raise SceneError("exactly one mesh object is supported, got %r" % kinds)
    obj = objs[0]
    if "transform" in obj or "obj" in obj:
        raise SceneError("mesh transform / inline obj are not supported")
    if "material" in obj:
        raise SceneError("a scene material on the mesh is not supported (the MTL's is used)")
    if any("#" in k for k in s.get("material", {})):
        raise SceneError("MTL material patches are not supported")
    mesh = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(path)), obj["path"]))
    ia = _col(sh.get("ambient"), 1.0)
    return dict(view, **{
        "lights": lights,
        "ia": ia,
        "textures": tex_mode != "off",
        "mesh": mesh,
        "dropped": dropped,
        "raw": s,
        "path": os.path.abspath(path),
    })


def material_of(sc, libs, used):
    """The mesh's one MTL material in colour form: Ka Ia, Kd, Ks (k_s = 1, O_s = Ks), n."""
    if len(used) != 1 or None in used:
        raise SceneError("exactly one usemtl material for every face is supported, got %r"
                         % sorted(map(str, used)))
    name = next(iter(used))
    mats = {}
    for lib in libs:
        mats.update(load_mtl(os.path.join(os.path.dirname(sc["mesh"]), lib)))
    if name not in mats:
        raise SceneError("usemtl %r: not in %r" % (name, libs))
    m = mats[name]
    if m.get("illum", 2) not in (1, 2):
        raise SceneError("MTL illum %r is not supported (1 or 2)" % m.get("illum"))
    ka, kd, ks = _col(m.get("Ka"), 0.2), _col(m.get("Kd"), 0.8), _col(m.get("Ks"), 0.0)
    if m.get("illum", 2) == 1:
        ks = [0.0] * 3
    return {
        "name": name,
        "ambient": [ka[i] * sc["ia"][i] for i in range(3)],   # Ka Ia (times Od in GLSL)
        "diffuse": kd,                                        # Kd (times Od in GLSL)
        "specular": ks,                                       # k_s O_s = 1 * Ks
        "n": float(m.get("Ns", 0.0)),
        "map_Kd": m.get("map_Kd") if sc["textures"] else None,
    }


def build_vertices(pos, uv, tris, tri_t):
    """Interleaved float32 [x y z nx ny nz u v], one per distinct (position, vt) corner, and
    uint32 indices.  Normals per position, illum's angle-weighted smooth normals (zero where
    the sum is zero; the shader then uses the face normal)."""
    import numpy as np
    pv, _ = lb.build_buffers(pos, [], tris, [None] * len(tris))   # indexed by position
    N = pv[:, 3:]
    T = np.asarray(tris, dtype=np.int64).reshape(-1)
    Tt = np.asarray(tri_t, dtype=np.int64).reshape(-1)
    UV = np.asarray(uv, dtype=np.float32).reshape(-1, 2)
    keys = T * (len(uv) + 1) + (Tt + 1)
    uniq, inv = np.unique(keys, return_inverse=True)
    vi, ti = uniq // (len(uv) + 1), uniq % (len(uv) + 1) - 1
    uvs = np.where((ti >= 0)[:, None], UV[np.maximum(ti, 0)] if len(uv) else 0, 0)
    verts = np.hstack([np.asarray(pos, dtype=np.float32)[vi], N[vi],
                       uvs.astype(np.float32)]).astype(np.float32)
    return np.ascontiguousarray(verts), np.ascontiguousarray(inv.astype(np.uint32))


# ---------------------------------------------------------------------------- write scene


def _toml_key(k):
    return k if k.replace("_", "").replace("-", "").isalnum() else json.dumps(k)


def _toml_val(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_val(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join("%s = %s" % (_toml_key(k), _toml_val(x))
                                for k, x in v.items()) + " }"
    raise TypeError(type(v))


def write_scene(s, src_path, out_path, note):
    """Write scene dict `s` as TOML, object paths made absolute (relative to src_path)."""
    base = os.path.dirname(os.path.abspath(src_path))
    lines = ["# " + l for l in note.splitlines()]
    lines += ["%s = %s" % (_toml_key(k), _toml_val(v)) for k, v in s.items()
              if not isinstance(v, (dict, list)) or (isinstance(v, list) and not all(
                  isinstance(x, dict) for x in v)) or not v]
    lines.append("")
    for key, val in s.items():
        if isinstance(val, list) and val and all(isinstance(x, dict) for x in val):
            for item in val:
                item = dict(item)
                if key == "object" and "path" in item:
                    item["path"] = os.path.normpath(os.path.join(base, item["path"]))
                lines.append("[[%s]]" % _toml_key(key))
                lines += ["%s = %s" % (_toml_key(k), _toml_val(x)) for k, x in item.items()]
                lines.append("")
        elif isinstance(val, dict) and val and all(isinstance(x, dict) for x in val.values()):
            for sub, tbl in val.items():
                lines.append("[%s.%s]" % (_toml_key(key), _toml_key(sub)))
                lines += ["%s = %s" % (_toml_key(k), _toml_val(x)) for k, x in tbl.items()]
                lines.append("")
        elif isinstance(val, dict) and val:
            lines.append("[%s]" % _toml_key(key))
            lines += ["%s = %s" % (_toml_key(k), _toml_val(x)) for k, x in val.items()]
            lines.append("")
    with open(out_path, "w") as f:
        f.write("\n".join(lines))


# ---------------------------------------------------------------------------- GL

VS = """#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_mvp;
out vec3 v_pos;
out vec3 v_nrm;
out vec2 v_uv;
void main() {
    v_pos = a_pos;
    v_nrm = a_nrm;
    v_uv = a_uv;
    gl_Position = u_mvp * vec4(a_pos, 1.0);
}
"""


def fragment_shader(lights, zero_normals, textured):
    """GLSL 3.30 Blinn-Phong for these lights (count and kinds compiled in, the loop unrolled,
    as llvmpipe_bunny.fragment_shader); Od = the sRGB8 texture's filtered linear texel."""
    normal = lb.glsl_normal(zero_normals)
    terms = lb.glsl_light_terms(lights, (
        "            vec3 H = normalize(L + V);\n"
        "            float S = u_n == 0.0 ? 1.0 : pow(max(dot(N, H), 0.0), u_n);\n"), "kdOd")
    od = "texture(u_tex, v_uv).rgb" if textured else "vec3(1.0)"
    return """#version 330 core
in vec3 v_pos;
in vec3 v_nrm;
in vec2 v_uv;
uniform vec3 u_eye;
uniform vec3 u_ambient;   // Ka Ia
uniform vec3 u_kd;        // Kd
uniform vec3 u_ks;        // k_s Os = Ks
uniform float u_n;
uniform vec3 u_vec[8];    // directional: L (towards the light); point: position
uniform vec3 u_idiff[8];
uniform vec3 u_ispec[8];
uniform bool u_srgb;
uniform sampler2D u_tex;
out vec4 o_color;
void main() {
    vec3 Od = %s;   // GL_SRGB8: decoded to linear, then filtered
%s    if (!gl_FrontFacing) N = -N;
    vec3 V = normalize(u_eye - v_pos);
    vec3 kdOd = u_kd * Od;
    vec3 I = u_ambient * Od;
%s""" % (od, normal, terms) + lb.GLSL_OUT


def _srgb_to_linear(b):
    import numpy as np
    c = b.astype(np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _linear_to_srgb8(v):
    import numpy as np
    v = np.clip(v, 0.0, 1.0)
    s = np.where(v <= 0.0031308, 12.92 * v, 1.055 * v ** (1 / 2.4) - 0.055)
    return np.floor(255.0 * s + 0.5).astype(np.uint8)


def numpy_mips(img8):
    """Levels 1.. as sRGB bytes: illum's box average of linear values, carried in float
    (even sides: 2x2; odd sides are not handled here, they are refused)."""
    f = _srgb_to_linear(img8)
    out = []
    while f.shape[0] > 1 or f.shape[1] > 1:
        h, w = f.shape[0], f.shape[1]
        if (h > 1 and h % 2) or (w > 1 and w % 2):
            raise SceneError("--mips numpy needs power-of-two sides")
        f = f.reshape(max(h // 2, 1), min(h, 2), max(w // 2, 1), min(w, 2), 3).mean(axis=(1, 3))
        out.append(_linear_to_srgb8(f))
    return out


def run_child(args):
    """One process: set up, draw, time, read back, optionally write the PNG; returns dict."""
    t_start = time.perf_counter()
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
    import OpenGL
    OpenGL.ERROR_CHECKING = False
    import numpy as np
    from OpenGL import GL, osmesa
    t_import = time.perf_counter()

    sc = load_scene(args.scene, args.without_unsupported)
    pos, uv, tris, tri_t, libs, used = load_obj(sc["mesh"])
    mat = material_of(sc, libs, used)
    t_parse = time.perf_counter()
    verts, idx = build_vertices(pos, uv, tris, tri_t)
    t_normals = time.perf_counter()
    tex = None
    if mat["map_Kd"]:
        tw, th, tch, timg = lb.read_png(mat["map_Kd"])
        tex = np.ascontiguousarray(timg[::-1, :, :3])   # bottom row first: t = 0 = v = 0
    t_png = time.perf_counter()
    W, H = sc["width"], sc["height"]

    ctx, dummy, info = lb.gl_context(compat_fallback=False)
    zero_normals = bool((np.abs(verts[:, 3:6]).sum(axis=1) == 0).any())
    fs = fragment_shader(sc["lights"], zero_normals, tex is not None)
    prog = lb.gl_program(VS, fs)
    mvp, near, far = lb.view_proj(sc, verts)
    U = lb.set_uniforms(prog, sc, mvp, mat)

    if tex is not None:
        GL.glActiveTexture(GL.GL_TEXTURE0)
        t_id = GL.glGenTextures(1)
        GL.glBindTexture(GL.GL_TEXTURE_2D, t_id)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_SRGB8, tw, th, 0, GL.GL_RGB,
                        GL.GL_UNSIGNED_BYTE, tex)
        if args.mips == "gl":
            GL.glGenerateMipmap(GL.GL_TEXTURE_2D)
        else:
            for k, lev in enumerate(numpy_mips(tex), start=1):
                GL.glTexImage2D(GL.GL_TEXTURE_2D, k, GL.GL_SRGB8, lev.shape[1], lev.shape[0],
                                0, GL.GL_RGB, GL.GL_UNSIGNED_BYTE, np.ascontiguousarray(lev))
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_S, GL.GL_REPEAT)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_T, GL.GL_REPEAT)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER,
                           GL.GL_LINEAR_MIPMAP_LINEAR)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR)
        GL.glUniform1i(U("u_tex"), 0)

    lb.gl_target(W, H, sc["background"])
    lb.gl_mesh(verts, idx, ((0, 3, 0), (1, 3, 12), (2, 2, 24)))
    t_setup = time.perf_counter()

    res = {"info": info, "near": near, "far": far, "triangles": len(tris),
           "vertices": int(verts.shape[0]), "textured": tex is not None,
           "texture": mat["map_Kd"], "mips": args.mips if tex is not None else None,
           "material": {k: v for k, v in mat.items() if k != "map_Kd"},
           "dropped": sc["dropped"], "LP_NUM_THREADS": os.environ.get("LP_NUM_THREADS")}
    pixels, timings = lb.run_frames(W, H, int(idx.size), args.frames)
    res.update(timings)
    t_frame = time.perf_counter()
    res["threads_in_process"] = lb.llvmpipe_thread_names()
    if args.output:
        lb.write_frame(args.output, pixels, W, H, sc["encoding"] == "srgb")
    t_end = time.perf_counter()
    res["stages_s"] = {"imports": t_import - t_start, "obj_mtl_parse": t_parse - t_import,
                       "normals_vertices": t_normals - t_parse, "texture_png": t_png - t_normals,
                       "context_shaders_upload_mips": t_setup - t_png,
                       "frames": t_frame - t_setup, "png": t_end - t_frame,
                       "in_python_total": t_end - t_start}
    osmesa.OSMesaDestroyContext(ctx)
    del dummy
    return res


# ---------------------------------------------------------------------------- driver


def measure(scene_toml_path, runs=11, threads=2, wall_runs=5, output=None,
            without_unsupported=False, mips="gl"):
    """Medians, in seconds, for one llvmpipe thread count (keys as llvmpipe_bunny.measure,
    plus "triangles", "vertices", "textured", "mips", "dropped")."""
    child_args = ["--mips", mips] + (["--without-unsupported"] if without_unsupported else [])
    return lb.measure_script(HERE, "llvmpipe-spot", scene_toml_path, runs, threads,
                             wall_runs, output, child_args,
                             ("triangles", "vertices", "textured", "mips", "dropped"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("--runs", type=int, default=11, help="timed frames (median)")
    ap.add_argument("--threads", default="2", help="LP_NUM_THREADS values, comma-separated")
    ap.add_argument("--wall-runs", type=int, default=5, help="whole-process runs (median)")
    ap.add_argument("-o", "--output", default="/tmp/llvmpipe-spot.png")
    ap.add_argument("--compare", help="illum's PNG of the same (reduced) scene: agreement")
    ap.add_argument("--tol", type=int, default=2, help="byte tolerance for --compare")
    ap.add_argument("--without-unsupported", action="store_true",
                    help="draw without shadows and without planes instead of refusing them")
    ap.add_argument("--write-scene", metavar="PATH",
                    help="write the reduced scene (no shadows, no planes) for illum and exit "
                         "(no GL)")
    ap.add_argument("--mips", choices=("gl", "numpy"), default="gl",
                    help="glGenerateMipmap, or illum's linear box average built here")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--min-idle", type=float, metavar="FRACTION",
                    help="before each child, wait (up to 30 s) until the CPUs were this idle")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--frames", type=int, default=11, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(run_child(args)))
        return 0
    if args.write_scene:
        with open(args.scene, "rb") as f:
            s, dropped = reduced_scene(tomllib.load(f))
        write_scene(s, args.scene, args.write_scene,
                    "%s without %s (what GL cannot draw): written by "
                    "tools/bench/llvmpipe_spot.py --write-scene"
                    % (args.scene, " and ".join(dropped) or "nothing"))
        print("wrote %s (dropped: %s)" % (args.write_scene, ", ".join(dropped) or "nothing"))
        return 0
    lb.QUIET["min_idle"] = args.min_idle
    load_scene(args.scene, args.without_unsupported)   # refuse early, in this process
    rows = []
    threads = [int(t) for t in args.threads.split(",")]
    for t in threads:
        rows.append(measure(args.scene, args.runs, t, args.wall_runs,
                            args.output if t == threads[-1] else None,
                            args.without_unsupported, args.mips))
    if rows[0]["dropped"]:
        sys.stderr.write("llvmpipe_spot: drawn WITHOUT %s (GL cannot draw them here)\n"
                         % " and ".join(rows[0]["dropped"]))
    cmp_ = lb.compare_png(args.output, args.compare, tol=args.tol) if args.compare else None
    if args.json:
        print(json.dumps({"results": rows, "compare": cmp_}, indent=1))
        return 0
    r0 = rows[0]
    print("%s | %s | %s" % (r0["renderer"], r0["version"], r0["context"]))
    print("scene %s, %s, %d triangles, %d vertices; dropped: %s; %d timed frames, "
          "whole process median of %d"
          % (args.scene, "textured (mips: %s)" % r0["mips"] if r0["textured"] else "untextured",
             r0["triangles"], r0["vertices"], ", ".join(r0["dropped"]) or "nothing",
             args.runs, args.wall_runs))
    lb.print_rows(rows, args.output)
    if cmp_:
        print("vs %s: %.4f of all pixels within %d/255 (%.4f of the %d covered), "
              "%.4f equal, max diff %d, mean diff (covered) %.3f, coverage mismatch %d px"
              % (args.compare, cmp_["within_tol"], cmp_["tol"], cmp_["within_tol_covered"],
                 cmp_["covered_pixels"], cmp_["equal"], cmp_["max_diff"],
                 cmp_["mean_diff_covered"], cmp_["coverage_mismatch"]))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except SceneError as e:
        sys.stderr.write("llvmpipe_spot: %s\n" % e)
        sys.exit(2)
