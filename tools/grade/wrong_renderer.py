#!/usr/bin/env python3
"""An independent renderer of the lecture's lighting equation, with the grader's catalogued
mistakes behind flags: the test set of `illum grade`.

    python3 tools/grade/wrong_renderer.py SCENE.toml OUT.ppm [--width W] [--height H]
            [--mistake ID[:FACTOR] ...] [--noise SEED]

Written from docs/scene-format.md ("Semantics that decide pixel values") and the catalogue
of docs/grading.md only: it shares no code with illum. Python 3.11+ (tomllib) and NumPy.
Writes a binary PPM (P6). See tools/grade/README.md for what is covered.
"""
import argparse
import math
import os
import sys
import tomllib

import numpy as np

MISTAKES = [
    "ndotl-not-clamped", "specular-behind-surface", "reflect-sign",
    "halfway-instead-of-reflect", "reflect-instead-of-halfway", "normal-not-normalized",
    "light-vector-reversed", "view-vector-reversed", "specular-times-od", "ambient-missing",
    "ambient-not-times-od", "attenuation-missing", "attenuation-not-clamped",
    "attenuation-on-ambient", "light-ambient-not-attenuated", "exponent-wrong",
    "depth-cue-reversed", "shadow-acne", "gamma-missing", "gamma-twice", "byte-overflow",
    "channels-bgr", "image-flipped-y", "half-pixel-offset", "fov-or-aspect-wrong",
]

MIN_DENOMINATOR = 1e-6
MODELS = {"ambient": 0, "lambert": 1, "phong": 2, "blinn-phong": 3, "gl": 4}
INF = np.inf


class SceneError(Exception):
    pass


def rgb(value, default):
    """A colour: a number is a grey, [r, g, b] is itself."""
    if value is None:
        value = default
    if isinstance(value, (int, float)):
        return np.array([float(value)] * 3)
    if len(value) != 3:
        raise SceneError(f"expected a colour, got {value!r}")
    return np.array([float(v) for v in value])


def vec3(value):
    if value is None or len(value) != 3:
        raise SceneError(f"expected [x, y, z], got {value!r}")
    return np.array([float(v) for v in value])


def normalize(v):
    return v / np.linalg.norm(v)


def dot(a, b):
    """Row-wise dot product of (k, 3) arrays (or a (k, 3) array and a (3,) vector)."""
    return np.einsum("...i,...i->...", a, b)


def srgb_transfer(c):
    c = np.maximum(c, 0.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


# ---------------------------------------------------------------------------------------------
# The scene


class Material:
    def __init__(self, table, scene_model):
        t = table or {}
        colour_form = any(k in t for k in ("Ka", "Kd", "Ks"))
        if colour_form:
            self.ka = rgb(t.get("Ka"), 0.2)
            self.kd = rgb(t.get("Kd"), 0.8)
            self.ks = rgb(1.0, 1.0)
            self.od = rgb(1.0, 1.0)
            self.os = rgb(t.get("Ks"), 0.0)
        else:
            self.ka = rgb(t.get("ka"), 0.2)
            self.kd = rgb(t.get("kd"), 0.8)
            self.ks = rgb(t.get("ks"), 0.0)
            self.od = rgb(t.get("color"), 1.0)
            self.os = rgb(t.get("specular_color"), 1.0)
        self.colour_form = colour_form
        self.n = float(t.get("n", t.get("Ns", 0.0)))
        self.emission = rgb(t.get("emission"), 0.0)
        self.kr = rgb(t.get("kr"), 0.0)
        self.kt = rgb(t.get("kt"), 0.0)
        self.ior = float(t.get("ior", 1.0))
        self.model = MODELS[t.get("model", scene_model)]


class Light:
    def __init__(self, t):
        self.kind = t["kind"]
        if self.kind not in ("point", "directional", "spot"):
            raise SceneError(f"unknown light kind {self.kind!r}")
        self.position = vec3(t["position"]) if self.kind != "directional" else None
        self.direction = normalize(vec3(t["direction"])) if self.kind != "point" else None
        intensity = rgb(t.get("intensity"), 1.0)
        self.diffuse = rgb(t.get("diffuse"), intensity)
        self.specular = rgb(t.get("specular"), intensity)
        self.ambient = rgb(t.get("ambient"), 0.0)
        att = t.get("attenuation", "none")
        if att == "none":
            self.att = ("none",)
        elif isinstance(att, dict) and "d0" in att:
            self.att = ("d0", float(att["d0"]))
        elif isinstance(att, dict):
            self.att = ("k", float(att.get("kc", 0.0)), float(att.get("kl", 0.0)),
                        float(att.get("kq", 0.0)), bool(att.get("clamp", True)))
        else:
            raise SceneError(f"bad attenuation {att!r}")
        self.cutoff = float(t.get("cutoff", 180.0))
        self.exponent = float(t.get("exponent", 0.0))


class Sphere:
    def __init__(self, center, radius):
        self.center = center
        self.radius = radius

    def roots(self, O, D):
        oc = O - self.center
        b = dot(oc, D)
        c = dot(oc, oc) - self.radius * self.radius
        disc = b * b - c
        ok = disc > 0  # a tangent ray misses
        sq = np.sqrt(np.where(ok, disc, 0.0))
        t0 = np.where(ok, -b - sq, INF)
        t1 = np.where(ok, -b + sq, INF)
        return t0, t1

    def hit(self, O, D, tmin):
        t0, t1 = self.roots(O, D)
        return np.where(t0 > tmin, t0, np.where(t1 > tmin, t1, INF)), None

    def crossings(self, O, D, tmin, tmax):
        t0, t1 = self.roots(O, D)
        return (((t0 > tmin) & (t0 < tmax)).astype(int) +
                ((t1 > tmin) & (t1 < tmax)).astype(int))

    def normals(self, P, prim, normalize=True):
        n = (P - self.center) / self.radius
        return n, (n if normalize else P - self.center)

    def extent(self):
        return float(np.max(np.abs(self.center))) + self.radius


class Plane:
    def __init__(self, point, normal):
        self.point = point
        self.n = normalize(normal)

    def _t(self, O, D):
        denom = dot(D, self.n)
        num = dot(self.point - O, self.n)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / denom
        return np.where(denom != 0, t, INF)

    def hit(self, O, D, tmin):
        t = self._t(O, D)
        return np.where(t > tmin, t, INF), None

    def crossings(self, O, D, tmin, tmax):
        t = self._t(O, D)
        return ((t > tmin) & (t < tmax)).astype(int)

    def normals(self, P, prim, normalize=True):
        n = np.broadcast_to(self.n, P.shape).copy()
        return n, n

    def extent(self):
        return float(np.max(np.abs(self.point)))


class Scene:
    def __init__(self, path, width=None, height=None):
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
        self.path = path
        img = doc.get("image", {})
        self.width = int(width or img.get("width", 512))
        self.height = int(height or img.get("height", 512))
        self.background = rgb(img.get("background"), 0.0)
        self.encoding = img.get("encoding", "linear")
        self.samples = int(img.get("samples", 1))

        cam = doc.get("camera", {})
        self.projection = cam.get("projection", "perspective")
        self.eye = vec3(cam.get("eye", [0, 0, 5]))
        self.look_at = vec3(cam.get("look_at", [0, 0, 0]))
        self.up = vec3(cam.get("up", [0, 1, 0]))
        self.fov_y = float(cam.get("fov_y", 45.0))
        self.cam_height = float(cam.get("height", 2.0))

        if doc.get("render", {}).get("backend", "raytrace") != "raytrace":
            raise SceneError("only the raytrace backend is supported")

        sh = doc.get("shading", {})
        self.model = sh.get("model", "phong")
        self.specular_weight = sh.get("specular_weight", "constant")
        self.viewer = sh.get("viewer", "local")
        self.ambient = rgb(sh.get("ambient"), 1.0)
        self.shadows = bool(sh.get("shadows", False))
        self.max_depth = int(sh.get("max_depth", 5))
        self.bailout = float(sh.get("bailout", 1.0 / 255.0))
        self.fresnel = bool(sh.get("fresnel", False))

        self.depth_cue = doc.get("depth_cue")
        if self.depth_cue is not None:
            dc = self.depth_cue
            self.depth_cue = dict(front=float(dc["front"]), back=float(dc["back"]),
                                  s_front=float(dc.get("s_front", 1.0)),
                                  s_back=float(dc.get("s_back", 0.0)),
                                  color=rgb(dc.get("color"), 0.0),
                                  distance=dc.get("distance", "eye-plane"))
        self.fog = doc.get("fog")
        if self.fog is not None:
            fg = self.fog
            self.fog = dict(mode=fg["mode"], start=float(fg.get("start", 0.0)),
                            end=float(fg.get("end", 1.0)), density=float(fg.get("density", 1.0)),
                            color=rgb(fg.get("color"), 0.0))

        self.lights = [Light(t) for t in doc.get("light", [])]
        mats = doc.get("material", {})
        if sh.get("interpolation", "phong") != "phong" and any(
                o.get("kind") == "mesh" for o in doc.get("object", [])):
            raise SceneError("only interpolation = \"phong\" is supported for meshes")
        # Every material gets an index into self.material_list; objects hold indices.
        self.material_list = []
        index = {}

        def add(name, material):
            index[name] = len(self.material_list)
            self.material_list.append(material)
            return index[name]

        # Texture maps are not written here: a scene with any is not this renderer's.
        MAPS = ("map_ka", "map_kd", "map_ks", "map_ns", "map_d", "map_ke", "bump", "norm")
        if sh.get("textures", "on") != "off" and any(
                k in t for t in mats.values() for k in MAPS):
            raise SceneError("texture maps are not supported")
        for name, t in mats.items():
            if "#" not in name:
                add(name, Material(t, self.model))
        default = index["default"] if "default" in index else add(
            "\0default", Material({}, self.model))

        self.objects = []
        self.object_mats = []  # per object: a material index (or, for a mesh, one per face)
        folder = os.path.dirname(os.path.abspath(path))
        for t in doc.get("object", []):
            kind = t["kind"]
            if kind == "sphere":
                obj = Sphere(vec3(t["center"]), float(t["radius"]))
                mat = index[t["material"]] if "material" in t else default
            elif kind == "plane":
                obj = Plane(vec3(t["point"]), vec3(t["normal"]))
                mat = index[t["material"]] if "material" in t else default
            elif kind == "mesh":
                import mesh  # tools/grade/mesh.py
                try:
                    a, b, c, cn, tri_mat, mtl = mesh.load_mesh(t, folder)
                except NotImplementedError as e:
                    raise SceneError(str(e))
                if "material" in t:
                    fm = np.full(len(a), index[t["material"]], dtype=int)
                elif sh.get("textures", "on") != "off" and any(
                        m.get("maps") for m in mtl.values()):
                    raise SceneError("texture maps (an MTL's) are not supported")
                else:
                    ids = {}
                    for mname in sorted(set(m for m in tri_mat if m is not None and m in mtl)):
                        key = f"{t['path']}#{mname}" if "path" in t else mname
                        table = mesh.mtl_to_table(mtl[mname], self.model)
                        table.update(mats.get(key, {}))
                        ids[mname] = add(key, Material(table, self.model))
                    fm = np.array([ids.get(m, default) for m in tri_mat], dtype=int)
                obj = mesh.Mesh(a, b, c, cn[0], cn[1], cn[2], fm)
                mat = fm
            else:
                raise SceneError(f"unknown object kind {kind!r}")
            self.objects.append(obj)
            self.object_mats.append(mat)

        extent = float(np.max(np.abs(self.eye)))
        for obj in self.objects:
            extent = max(extent, obj.extent())
        self.eps = 1e-5 * max(1.0, extent)
        # Rays leave spheres and planes ε_exact off the surface, meshes ε (both at least 32
        # units in the last place of the point's largest coordinate).
        self.eps_exact = 1e-6 * max(1.0, extent)
        self.exact = np.array([type(o).__name__ != "Mesh" for o in self.objects], dtype=bool)
        used = set()
        for mat in self.object_mats:
            used.update(np.atleast_1d(mat).tolist())
        self.transparent = any(np.any(self.material_list[i].kt != 0) for i in used)


# ---------------------------------------------------------------------------------------------
# The renderer


class Renderer:
    def __init__(self, scene, mistakes):
        self.s = scene
        self.m = mistakes  # id -> parameter (True or a factor)
        s = scene
        self.mats = s.material_list
        # Per-object material arrays, indexed by the hit object.
        self.ka = np.array([m.ka for m in self.mats]).reshape(-1, 3)
        self.kd = np.array([m.kd for m in self.mats]).reshape(-1, 3)
        self.ks = np.array([m.ks for m in self.mats]).reshape(-1, 3)
        self.od = np.array([m.od for m in self.mats]).reshape(-1, 3)
        self.os = np.array([m.os for m in self.mats]).reshape(-1, 3)
        self.em = np.array([m.emission for m in self.mats]).reshape(-1, 3)
        self.kr = np.array([m.kr for m in self.mats]).reshape(-1, 3)
        self.kt = np.array([m.kt for m in self.mats]).reshape(-1, 3)
        self.ior = np.array([m.ior for m in self.mats])
        n = np.array([m.n for m in self.mats])
        if "exponent-wrong" in mistakes:
            n = n * float(mistakes["exponent-wrong"])
        self.n = n
        self.model = np.array([m.model for m in self.mats], dtype=int)
        self.kt_mean = np.minimum(self.kt.mean(axis=1), 1.0) if len(self.mats) else np.zeros(0)

        self.f = normalize(s.look_at - s.eye)
        self.r = normalize(np.cross(self.f, s.up))
        self.u = np.cross(self.r, self.f)
        self.v_inf = normalize(s.eye - s.look_at)

    # -- visibility -----------------------------------------------------------------------

    def closest(self, O, D, tmin):
        """(t, object index, primitive index) of the closest hits; object -1 for none."""
        best_t = np.full(len(O), INF)
        best_i = np.full(len(O), -1, dtype=int)
        best_p = np.full(len(O), -1, dtype=int)
        for i, obj in enumerate(self.s.objects):
            t, prim = obj.hit(O, D, tmin)
            upd = t < best_t  # strict: on a tie the earlier object stays
            best_t = np.where(upd, t, best_t)
            best_i = np.where(upd, i, best_i)
            if prim is not None:
                best_p = np.where(upd, prim, best_p)
        return best_t, best_i, best_p

    def shadow_vis(self, O, D, tmax):
        """Visibility along shadow rays from O along D for t in (0, tmax)."""
        s = self.s
        vis = np.ones(len(O))
        count = np.zeros(len(O), dtype=int)
        for i, obj in enumerate(s.objects):
            mat = s.object_mats[i]
            if np.ndim(mat) == 0:
                c = obj.crossings(O, D, 0.0, tmax)
                vis = vis * np.power(self.kt_mean[mat], c)
            else:
                c, prod = obj.crossings(O, D, 0.0, tmax, self.kt_mean)
                vis = vis * prod
            count += c
        if not s.transparent:
            return np.where(count > 0, 0.0, 1.0)
        return np.where(count > 16, 0.0, vis)

    # -- the lighting equation --------------------------------------------------------------

    def local(self, P, N, V, obj, off):
        """I_local at points P with shading normal N (unit unless the normal mistake) and V;
        `off` is each point's ray-origin offset."""
        m, s = self.m, self.s
        ka, kd, ks = self.ka[obj], self.kd[obj], self.ks[obj]
        od, os_, em = self.od[obj], self.os[obj], self.em[obj]
        n = self.n[obj][:, None]
        model = self.model[obj]
        lit = model >= 1
        spec_on = (model >= 2)[:, None]
        blinn = (model >= 3)[:, None]
        if "halfway-instead-of-reflect" in m:
            blinn = blinn | (model == 2)[:, None]
        if "reflect-instead-of-halfway" in m:
            blinn = blinn & ~(model >= 3)[:, None]
        if "view-vector-reversed" in m:
            V = -V

        amb_od = ka * (1.0 if "ambient-not-times-od" in m else od)
        I = em.copy()
        glob = amb_od * s.ambient
        if "ambient-missing" in m:
            glob = glob * 0.0
        if "attenuation-on-ambient" not in m:
            I += glob
        off = off[:, None]
        nunit = N / np.linalg.norm(N, axis=1)[:, None]

        for light in s.lights:
            if light.kind == "directional":
                L = np.broadcast_to(-light.direction, P.shape)
                d = np.full(len(P), INF)
            else:
                toL = light.position - P
                d = np.linalg.norm(toL, axis=1)
                with np.errstate(invalid="ignore", divide="ignore"):
                    L = toL / d[:, None]
                L = np.nan_to_num(L)
            if "light-vector-reversed" in m:
                L = -L
            # attenuation
            if light.kind == "directional" or light.att[0] == "none" or \
                    "attenuation-missing" in m:
                fatt = np.ones(len(P))
            elif light.att[0] == "d0":
                fatt = 1.0 / np.maximum(d + light.att[1], MIN_DENOMINATOR)
            else:
                _, kc, kl, kq, clamp = light.att
                fatt = 1.0 / np.maximum(kc + kl * d + kq * d * d, MIN_DENOMINATOR)
                if clamp and "attenuation-not-clamped" not in m:
                    fatt = np.minimum(1.0, fatt)
            # spot
            if light.kind == "spot" and light.cutoff != 180.0:
                c = dot(-L, light.direction)
                inside = c >= math.cos(math.radians(light.cutoff))
                with np.errstate(invalid="ignore", divide="ignore"):
                    spot = np.where(inside, np.power(np.maximum(c, 0.0), light.exponent), 0.0)
            else:
                spot = np.ones(len(P))
            fs = (fatt * spot)[:, None]

            # the light's own ambient
            amb_l = amb_od * light.ambient
            if "ambient-missing" in m:
                amb_l = amb_l * 0.0
            if "light-ambient-not-attenuated" in m:
                I += amb_l
            else:
                I += fs * amb_l
            if "attenuation-on-ambient" in m:
                I += fs * glob

            NL = dot(N, L)
            front = NL > 0
            diff = np.where((lit & front) | (lit & ("ndotl-not-clamped" in m)), NL, 0.0)
            if "ndotl-not-clamped" not in m:
                diff = np.maximum(diff, 0.0)
            diffuse = light.diffuse * kd * od * diff[:, None]

            # specular
            if "reflect-sign" in m:
                R = L - 2.0 * N * NL[:, None]
            else:
                R = 2.0 * N * NL[:, None] - L
            RV = dot(R, V)
            LV = L + V
            lv = np.linalg.norm(LV, axis=1)
            with np.errstate(invalid="ignore", divide="ignore"):
                H = np.where(lv[:, None] > 0, LV / lv[:, None], 0.0)
            NH = dot(N, H)
            base = np.where(blinn[:, 0], NH, RV)
            S = np.power(np.maximum(base, 0.0)[:, None], n)
            if "specular-behind-surface" not in m:
                S = np.where(front[:, None], S, 0.0)
            if s.specular_weight == "fresnel":
                F0 = ((self.ior[obj] - 1) / (self.ior[obj] + 1)) ** 2
                W = F0 + (1 - F0) * np.power(np.clip(1 - NL, 0.0, None), 5)
                w = W[:, None] * np.ones(3)
            else:
                w = ks
            scol = od if "specular-times-od" in m else os_
            specular = np.where(spec_on, light.specular * w * scol * S, 0.0)

            # shadows
            vis = np.ones(len(P))
            if s.shadows:
                cast = lit & front & (fs[:, 0] > 0)
                if np.any(cast):
                    idx = np.nonzero(cast)[0]
                    if "shadow-acne" in m:
                        O = P[idx]
                    else:
                        O = P[idx] + off[idx] * nunit[idx]
                    vis[idx] = self.shadow_vis(O, L[idx], d[idx] - s.eps)
            I += fs * vis[:, None] * (diffuse + specular)

        gl = model == 4
        if np.any(gl):
            I = np.where(gl[:, None], np.clip(I, 0.0, 1.0), I)
        return I

    # -- rays -------------------------------------------------------------------------------

    def trace(self, O, D, depth, weight=None):
        """The colour along rays O + tD at depth `depth`; `weight` is each ray's accumulated
        weight (1 for camera rays), which the bailout compares."""
        s = self.s
        if weight is None:
            weight = np.ones((len(O), 3))
        camera = depth == 0
        C = np.broadcast_to(s.background, O.shape).copy()
        t, obj, prim = self.closest(O, D, 0.0 if camera else s.eps)
        hit = obj >= 0
        if not np.any(hit):
            return C
        hi = np.nonzero(hit)[0]
        O, D, t, obj, prim = O[hi], D[hi], t[hi], obj[hi], prim[hi]
        weight = weight[hi]
        P = O + t[:, None] * D
        eps = np.where(s.exact[obj], s.eps_exact, s.eps)
        off = np.maximum(eps, 3.8e-6 * np.max(np.abs(P), axis=1))
        Ng = np.empty_like(P)
        Nsh = np.empty_like(P)
        mid = np.empty(len(P), dtype=int)
        unnorm = "normal-not-normalized" in self.m
        for i, o in enumerate(s.objects):
            sel = obj == i
            if np.any(sel):
                Ng[sel], Nsh[sel] = o.normals(P[sel], prim[sel], not unnorm)
                mat = s.object_mats[i]
                mid[sel] = mat if np.ndim(mat) == 0 else mat[prim[sel]]
        back = dot(Ng, D) > 0
        side = np.where(back[:, None], -Ng, Ng)  # geometric normal on the ray's side
        gl = (self.model[mid] == 4)[:, None]
        N = np.where(back[:, None] & ~gl, -Nsh, Nsh)
        if camera and s.viewer == "infinite":
            V = np.broadcast_to(self.v_inf, P.shape)
        else:
            V = -D
        I = self.local(P, N, V, mid, off)

        if depth < s.max_depth:
            kr, kt = self.kr[mid], self.kt[mid]
            trace_mask = np.any(kr != 0, axis=1) | np.any(kt != 0, axis=1)
            if np.any(trace_mask):
                I[trace_mask] += self.secondary(P[trace_mask], D[trace_mask],
                                                side[trace_mask], back[trace_mask],
                                                mid[trace_mask], depth, off[trace_mask],
                                                weight[trace_mask])

        if camera:
            I = self.atmosphere(I, P)
        C[hi] = I
        return C

    def secondary(self, P, D, Ns, back, obj, depth, off, weight):
        s = self.s
        kr, kt, ior = self.kr[obj], self.kt[obj], self.ior[obj]
        off = off[:, None]
        cos_i = -dot(D, Ns)
        eta = np.where(back, ior, 1.0 / ior)
        sin2t = eta * eta * (1.0 - cos_i * cos_i)
        tir = sin2t > 1.0
        cos_t = np.sqrt(np.maximum(1.0 - sin2t, 0.0))
        has_t = np.any(kt != 0, axis=1)
        if s.fresnel:
            F0 = ((ior - 1) / (ior + 1)) ** 2
            cos = np.where(eta <= 1.0, cos_i, cos_t)
            F = F0 + (1 - F0) * np.power(1 - cos, 5)
            F = np.where(tir, 1.0, F)
            F = np.where(back & ~has_t & (ior > 1.0), 1.0, F)
            wr = F[:, None] * (kr + kt)
            wt = (1 - F)[:, None] * kt
            wt = np.where(tir[:, None], 0.0, wt)
        else:
            wr = np.where(tir[:, None], kr + kt, kr)
            wt = np.where(tir[:, None], 0.0, kt)
        out = np.zeros_like(P)
        # Traced: a non-zero weight whose accumulated weight's largest channel reaches the
        # bailout.
        rsel = np.any(wr != 0, axis=1) & (np.max(weight * wr, axis=1) >= s.bailout)
        if np.any(rsel):
            Dr = D[rsel] - 2.0 * Ns[rsel] * dot(Ns[rsel], D[rsel])[:, None]
            Or = P[rsel] + off[rsel] * Ns[rsel]
            out[rsel] += wr[rsel] * self.trace(Or, Dr, depth + 1, weight[rsel] * wr[rsel])
        tsel = np.any(wt != 0, axis=1) & (np.max(weight * wt, axis=1) >= s.bailout)
        if np.any(tsel):
            e = eta[tsel][:, None]
            Dt = e * D[tsel] + (e * cos_i[tsel][:, None] - cos_t[tsel][:, None]) * Ns[tsel]
            Dt = Dt / np.linalg.norm(Dt, axis=1)[:, None]
            Ot = P[tsel] - off[tsel] * Ns[tsel]
            out[tsel] += wt[tsel] * self.trace(Ot, Dt, depth + 1, weight[tsel] * wt[tsel])
        return out

    def atmosphere(self, I, P):
        s = self.s
        if s.depth_cue is not None:
            dc = s.depth_cue
            sf, sb = dc["s_front"], dc["s_back"]
            if "depth-cue-reversed" in self.m:
                sf, sb = sb, sf
            if dc["distance"] == "radial":
                z0 = np.linalg.norm(P - s.eye, axis=1)
            else:
                z0 = dot(P - s.eye, self.f)
            z0 = np.clip(z0, dc["front"], dc["back"])
            s0 = sb + (z0 - dc["back"]) * (sf - sb) / (dc["front"] - dc["back"])
            s0 = s0[:, None]
            return s0 * I + (1 - s0) * dc["color"]
        if s.fog is not None:
            fg = s.fog
            z = dot(P - s.eye, self.f)
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                if fg["mode"] == "linear":
                    f = (fg["end"] - z) / (fg["end"] - fg["start"])
                elif fg["mode"] == "exp":
                    f = np.exp(-fg["density"] * z)
                else:
                    f = np.exp(-(fg["density"] * z) ** 2)
            f = np.where(np.isnan(f), 1.0, np.clip(f, 0.0, 1.0))[:, None]
            return f * I + (1 - f) * fg["color"]
        return I

    # -- the image --------------------------------------------------------------------------

    def camera_rays(self, x, y):
        s = self.s
        W, H = s.width, s.height
        fov_wrong = self.m.get("fov-or-aspect-wrong") == "fov"
        if s.projection == "orthographic":
            hh = s.cam_height if fov_wrong else s.cam_height / 2
        else:
            hh = math.tan(math.radians(s.fov_y) / (1 if fov_wrong else 2))
        hw = hh if self.m.get("fov-or-aspect-wrong") is True else hh * W / H
        sx = (2 * x / W - 1) * hw
        sy = (1 - 2 * y / H) * hh
        if s.projection == "orthographic":
            O = s.eye + sx[:, None] * self.r + sy[:, None] * self.u
            D = np.broadcast_to(self.f, O.shape).copy()
        else:
            D = self.f + sx[:, None] * self.r + sy[:, None] * self.u
            D = D / np.linalg.norm(D, axis=1)[:, None]
            O = np.broadcast_to(s.eye, D.shape).copy()
        return O, D

    def render_linear(self):
        """The mean linear colour of every pixel, (H, W, 3)."""
        s = self.s
        W, H, N = s.width, s.height, s.samples
        jj, ii = np.mgrid[0:H, 0:W]
        shift = -0.5 if "half-pixel-offset" in self.m else 0.0
        acc = np.zeros((H * W, 3))
        for a in range(N):
            for b in range(N):
                x = (ii.ravel() + (a + 0.5) / N + shift).astype(float)
                y = (jj.ravel() + (b + 0.5) / N + shift).astype(float)
                O, D = self.camera_rays(x, y)
                acc += self.trace(O, D, 0)
        return (acc / (N * N)).reshape(H, W, 3)

    def encode(self, I):
        m, s = self.m, self.s
        srgb = s.encoding == "srgb" and "gamma-missing" not in m
        if "byte-overflow" in m:
            c = np.maximum(np.nan_to_num(I, nan=0.0), 0.0)
        else:
            c = np.clip(np.nan_to_num(I, nan=0.0), 0.0, 1.0)
        if srgb:
            c = srgb_transfer(c)
        if "gamma-twice" in m:
            c = srgb_transfer(c)
        v = np.floor(255.0 * c + 0.5)
        if "byte-overflow" in m:
            v = np.mod(v, 256)
        else:
            v = np.clip(v, 0, 255)
        out = v.astype(np.uint8)
        if "channels-bgr" in m:
            out = out[:, :, ::-1]
        if "image-flipped-y" in m:
            out = out[::-1]
        return np.ascontiguousarray(out)


def parse_mistakes(items):
    out = {}
    for item in items or []:
        for part in item.split(","):
            part = part.strip()
            if not part:
                continue
            name, _, arg = part.partition(":")
            if name not in MISTAKES:
                raise SystemExit(f"unknown mistake {name!r}; known: {', '.join(MISTAKES)}")
            if name == "exponent-wrong":
                out[name] = float(arg) if arg else 2.0
            elif name == "fov-or-aspect-wrong" and arg:
                if arg not in ("aspect", "fov"):
                    raise SystemExit("fov-or-aspect-wrong:aspect (the default: hw = hh) or "
                                     ":fov (tan(fov_y) for tan(fov_y/2), an orthographic "
                                     "height taken as the half-height)")
                out[name] = True if arg == "aspect" else "fov"
            else:
                out[name] = True
    return out


def render(scene_path, width=None, height=None, mistakes=None, noise=None):
    scene = Scene(scene_path, width, height)
    r = Renderer(scene, mistakes or {})
    img = r.encode(r.render_linear())
    if noise is not None:
        rng = np.random.default_rng(noise)
        img = np.clip(img.astype(int) + rng.integers(-1, 2, size=img.shape), 0, 255)
        img = img.astype(np.uint8)
    return img


def write_ppm(path, img):
    h, w, _ = img.shape
    with open(path, "wb") as fh:
        fh.write(b"P6\n%d %d\n255\n" % (w, h))
        fh.write(img.tobytes())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    ap.add_argument("--mistake", action="append", default=[],
                    help="a catalogue id (exponent-wrong:FACTOR, default 2; "
                    "fov-or-aspect-wrong:aspect|fov, default aspect); repeatable")
    ap.add_argument("--noise", type=int, metavar="SEED",
                    help="add uniform noise in {-1, 0, +1} per channel after encoding")
    args = ap.parse_args(argv)
    try:
        img = render(args.scene, args.width, args.height, parse_mistakes(args.mistake),
                     args.noise)
    except SceneError as e:
        print(f"{args.scene}: {e}", file=sys.stderr)
        return 2
    write_ppm(args.out, img)
    return 0


if __name__ == "__main__":
    sys.exit(main())
