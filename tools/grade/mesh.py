"""Triangle meshes for wrong_renderer.py: an OBJ/MTL reader as docs/scene-format.md describes
it (fan triangulation, angle-weighted vertex normals, the transform, MTL materials by `illum`),
and ray intersection through a small bounding-volume tree, vectorised over rays."""
import math
import os

import numpy as np

INF = np.inf
LEAF = 128


def _rot(axis, deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    if axis == 0:
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _floats(parts):
    return [float(p) for p in parts]


def parse_mtl(path):
    """{name: dict of MTL keys} of one library."""
    mats, cur = {}, None
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            parts = line.split("#", 1)[0].split()
            if not parts:
                continue
            key, rest = parts[0], parts[1:]
            if key == "newmtl":
                cur = mats.setdefault(" ".join(rest), {})
            elif cur is not None and key in ("Ka", "Kd", "Ks", "Ke", "Tf", "Kt"):
                v = _floats(rest[:3])
                cur[key] = v * 3 if len(v) == 1 else v
            elif cur is not None and key in ("Ns", "Ni", "d", "Tr"):
                cur[key] = float(rest[0])
            elif cur is not None and key == "illum":
                cur[key] = int(rest[0])
            elif cur is not None and key.lower() in ("map_ka", "map_kd", "map_ks", "map_ns",
                                                     "map_d", "map_ke", "map_bump", "bump",
                                                     "norm"):
                cur.setdefault("maps", []).append(key)  # only noted: not rendered here
    return mats


def mtl_to_table(m, scene_model):
    """A scene material table (colour form) for an MTL material, with its own model."""
    ka = m.get("Ka", [0.0] * 3)
    kd = m.get("Kd", [0.8] * 3)
    ks = m.get("Ks", [0.0] * 3)
    ke = m.get("Ke", [0.0] * 3)
    ni = m.get("Ni", 1.0)
    if ni <= 0:
        ni = 1.0
    illum = m.get("illum", 2)
    if "d" in m:
        opacity = m["d"]
    elif "Tr" in m:
        opacity = 1.0 - m["Tr"]
    else:
        opacity = 1.0
    opacity = min(max(opacity, 0.0), 1.0)
    t = {"Ka": ka, "Kd": kd, "Ks": ks, "Ns": m.get("Ns", 0.0), "emission": ke, "ior": ni,
         "model": "blinn-phong"}
    if illum == 0:
        t = {"Ka": [0.0] * 3, "Kd": [0.0] * 3, "Ks": [0.0] * 3, "Ns": 0.0,
             "emission": [a + b for a, b in zip(kd, ke)], "ior": ni, "model": scene_model}
    elif illum in (1, 10):
        t["model"] = "lambert"
        t["Ks"] = [0.0] * 3
    elif illum in (3, 8):
        t["kr"] = ks
    elif illum == 5:
        raise NotImplementedError("MTL illum 5 (Fresnel-weighted per material)")
    elif illum in (4, 9):
        t["kr"] = ks
        t["kt"] = [1.0 - opacity] * 3
    elif illum in (6, 7):
        if illum == 7:
            raise NotImplementedError("MTL illum 7 (Fresnel-weighted per material)")
        t["kr"] = ks
        tf = m.get("Tf", m.get("Kt"))
        t["kt"] = tf if tf is not None else [1.0 - opacity] * 3
    return t


def parse_obj(text, folder):
    """(vertices, file normals, faces [(vertex idx, normal idx or None, material name)],
    {material name: MTL dict})."""
    verts, norms, faces, mtl = [], [], [], {}
    cur = None
    for line in text.splitlines():
        parts = line.split("#", 1)[0].split()
        if not parts:
            continue
        key, rest = parts[0], parts[1:]
        if key == "v":
            verts.append(_floats(rest[:3]))
        elif key == "vn":
            norms.append(_floats(rest[:3]))
        elif key == "f":
            vi, ni = [], []
            for corner in rest:
                fields = corner.split("/")
                i = int(fields[0])
                vi.append(i - 1 if i > 0 else len(verts) + i)
                if len(fields) >= 3 and fields[2]:
                    j = int(fields[2])
                    ni.append(j - 1 if j > 0 else len(norms) + j)
                else:
                    ni.append(None)
            faces.append((vi, ni, cur))
        elif key == "usemtl":
            cur = " ".join(rest)
        elif key == "mtllib" and folder is not None:
            for name in rest:
                p = os.path.join(folder, name)
                if os.path.exists(p):
                    mtl.update(parse_mtl(p))
    return np.array(verts, dtype=float).reshape(-1, 3), np.array(norms, dtype=float).reshape(
        -1, 3), faces, mtl


class Mesh:
    """Triangles a, b, c with face normals and per-corner shading normals."""

    def __init__(self, a, b, c, na, nb, nc, face_mat):
        self.a, self.b, self.c = a, b, c
        self.e1, self.e2 = b - a, c - a
        fn = np.cross(self.e1, self.e2)
        ln = np.linalg.norm(fn, axis=1)
        self.fn = fn / np.where(ln > 0, ln, 1.0)[:, None]
        self.na, self.nb, self.nc = na, nb, nc
        self.face_mat = face_mat  # material index per triangle (into the scene's list)
        self._build()

    # -- a bounding-volume tree over the triangles ---------------------------------------------
    def _build(self):
        cen = (self.a + self.b + self.c) / 3
        lo = np.minimum(np.minimum(self.a, self.b), self.c)
        hi = np.maximum(np.maximum(self.a, self.b), self.c)
        self.nodes = []  # (lo, hi, left, right, tri idx or None)

        def build(idx):
            nlo, nhi = lo[idx].min(axis=0), hi[idx].max(axis=0)
            node = len(self.nodes)
            self.nodes.append(None)
            if len(idx) <= LEAF:
                self.nodes[node] = (nlo, nhi, -1, -1, idx)
                return node
            axis = int(np.argmax(cen[idx].max(axis=0) - cen[idx].min(axis=0)))
            order = idx[np.argsort(cen[idx, axis], kind="stable")]
            half = len(order) // 2
            left = build(order[:half])
            right = build(order[half:])
            self.nodes[node] = (nlo, nhi, left, right, None)
            return node

        build(np.arange(len(self.a)))

    def _leaves(self, O, D):
        """Yield (ray indices, triangle indices) for every leaf box each ray enters."""
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / D
        stack = [(0, np.arange(len(O)))]
        while stack:
            node, rays = stack.pop()
            lo, hi, left, right, tris = self.nodes[node]
            o, iv = O[rays], inv[rays]
            with np.errstate(invalid="ignore"):
                t1 = (lo - o) * iv
                t2 = (hi - o) * iv
            t1 = np.where(np.isnan(t1), -INF, t1)
            t2 = np.where(np.isnan(t2), INF, t2)
            tn = np.minimum(t1, t2).max(axis=1)
            tf = np.maximum(t1, t2).min(axis=1)
            pad = 1e-9 * (1 + np.abs(tf))
            keep = tf + pad >= np.maximum(tn, 0.0) - pad
            rays = rays[keep]
            if len(rays) == 0:
                continue
            if tris is not None:
                yield rays, tris
            else:
                stack.append((left, rays))
                stack.append((right, rays))

    def _tri_t(self, O, D, tris):
        """(k, m) ray-triangle distances (inf where no hit), Moller-Trumbore."""
        e1, e2, a = self.e1[tris], self.e2[tris], self.a[tris]
        Dx, Dy, Dz = D[:, 0:1], D[:, 1:2], D[:, 2:3]
        e1x, e1y, e1z = e1[:, 0], e1[:, 1], e1[:, 2]
        e2x, e2y, e2z = e2[:, 0], e2[:, 1], e2[:, 2]
        px = Dy * e2z - Dz * e2y  # p = D x e2
        py = Dz * e2x - Dx * e2z
        pz = Dx * e2y - Dy * e2x
        det = px * e1x + py * e1y + pz * e1z
        sx = O[:, 0:1] - a[:, 0]
        sy = O[:, 1:2] - a[:, 1]
        sz = O[:, 2:3] - a[:, 2]
        qx = sy * e1z - sz * e1y  # q = s x e1
        qy = sz * e1x - sx * e1z
        qz = sx * e1y - sy * e1x
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            u = (sx * px + sy * py + sz * pz) * inv
            v = (Dx * qx + Dy * qy + Dz * qz) * inv
            t = (qx * e2x + qy * e2y + qz * e2z) * inv
        ok = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1)
        return np.where(ok, t, INF)

    def hit(self, O, D, tmin):
        best_t = np.full(len(O), INF)
        best_p = np.full(len(O), -1, dtype=int)
        for rays, tris in self._leaves(O, D):
            t = self._tri_t(O[rays], D[rays], tris)
            t = np.where(t > tmin, t, INF)
            j = np.argmin(t, axis=1)  # the first of equal ones: the earlier triangle
            tj = t[np.arange(len(rays)), j]
            cur = best_t[rays]
            upd = (tj < cur) | ((tj == cur) & (tris[j] < best_p[rays]) & np.isfinite(tj))
            best_t[rays] = np.where(upd, tj, cur)
            best_p[rays] = np.where(upd, tris[j], best_p[rays])
        return best_t, best_p

    def crossings(self, O, D, tmin, tmax, kt_mean=None):
        """(count, product of kt_mean) of the triangles crossed with t in (tmin, tmax)."""
        count = np.zeros(len(O), dtype=int)
        prod = np.ones(len(O))
        for rays, tris in self._leaves(O, D):
            t = self._tri_t(O[rays], D[rays], tris)
            inside = (t > tmin) & (t < tmax[rays, None])
            count[rays] += inside.sum(axis=1)
            if kt_mean is not None:
                k = kt_mean[self.face_mat[tris]]
                prod[rays] *= np.prod(np.where(inside, k[None, :], 1.0), axis=1)
        return count, prod

    def normals(self, P, prim, normalize=True):
        """(geometric, shading) normals at hits P of triangles prim (phong interpolation)."""
        a, e1, e2 = self.a[prim], self.e1[prim], self.e2[prim]
        # barycentric weights of P
        d00 = np.einsum("ki,ki->k", e1, e1)
        d01 = np.einsum("ki,ki->k", e1, e2)
        d11 = np.einsum("ki,ki->k", e2, e2)
        w = P - a
        d20 = np.einsum("ki,ki->k", w, e1)
        d21 = np.einsum("ki,ki->k", w, e2)
        den = d00 * d11 - d01 * d01
        with np.errstate(divide="ignore", invalid="ignore"):
            wb = (d11 * d20 - d01 * d21) / den
            wc = (d00 * d21 - d01 * d20) / den
        wa = 1 - wb - wc
        ns = wa[:, None] * self.na[prim] + wb[:, None] * self.nb[prim] + wc[:, None] * self.nc[
            prim]
        ln = np.linalg.norm(ns, axis=1)
        fn = self.fn[prim]
        if normalize:
            ns = np.where(ln[:, None] > 0, ns / np.where(ln > 0, ln, 1.0)[:, None], fn)
        else:
            ns = np.where(ln[:, None] > 0, ns, fn)
        return fn, ns

    def extent(self):
        pts = np.concatenate([self.a, self.b, self.c])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return float(max(np.abs(lo).max(), np.abs(hi).max()))


def load_mesh(t, folder, scene_path_name=None):
    """(vertices, normals, faces, mtl, transform) -> triangle arrays and MTL tables."""
    if "obj" in t:
        verts, fnorms, faces, mtl = parse_obj(t["obj"], None)
    else:
        p = os.path.join(folder, t["path"])
        with open(p, encoding="utf-8", errors="replace") as fh:
            verts, fnorms, faces, mtl = parse_obj(fh.read(), os.path.dirname(p))
    tr = t.get("transform", {})
    scale = tr.get("scale", 1.0)
    scale = np.array([float(scale)] * 3 if isinstance(scale, (int, float)) else
                     [float(s) for s in scale])
    rot = [float(r) for r in tr.get("rotate", [0, 0, 0])]
    trans = np.array([float(x) for x in tr.get("translate", [0, 0, 0])])
    M = _rot(2, rot[2]) @ _rot(1, rot[1]) @ _rot(0, rot[0]) @ np.diag(scale)
    Minv_T = np.linalg.inv(M).T
    V = verts @ M.T + trans
    FN = fnorms @ Minv_T.T if len(fnorms) else fnorms

    tris, tri_fnorm, tri_mat = [], [], []
    for vi, ni, mat in faces:
        has_n = all(j is not None and 0 <= j < len(FN) for j in ni)
        for k in range(1, len(vi) - 1):
            tris.append((vi[0], vi[k], vi[k + 1]))
            tri_fnorm.append((ni[0], ni[k], ni[k + 1]) if has_n else None)
            tri_mat.append(mat)
    tris = np.array(tris, dtype=int).reshape(-1, 3)
    a, b, c = V[tris[:, 0]], V[tris[:, 1]], V[tris[:, 2]]
    fn = np.cross(b - a, c - a)
    ln = np.linalg.norm(fn, axis=1)
    fnu = fn / np.where(ln > 0, ln, 1.0)[:, None]

    # angle-weighted vertex normals
    vn = np.zeros_like(V)
    corners = [(a, b, c), (b, c, a), (c, a, b)]
    for k, (p, q, r) in enumerate(corners):
        u, w = q - p, r - p
        cosang = np.einsum("ki,ki->k", u, w) / np.maximum(
            np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1), 1e-300)
        ang = np.arccos(np.clip(cosang, -1, 1))
        np.add.at(vn, tris[:, k], fnu * ang[:, None])
    lvn = np.linalg.norm(vn, axis=1)
    corner_n = []
    for k in range(3):
        n = vn[tris[:, k]]
        ln_ = lvn[tris[:, k]]
        n = np.where(ln_[:, None] > 0, n / np.where(ln_ > 0, ln_, 1.0)[:, None], fnu)
        corner_n.append(n)
    for i, fi in enumerate(tri_fnorm):
        if fi is not None:
            for k in range(3):
                n = FN[fi[k]]
                ln_ = np.linalg.norm(n)
                corner_n[k][i] = n / ln_ if ln_ > 0 else fnu[i]
    return a, b, c, corner_n, tri_mat, mtl
