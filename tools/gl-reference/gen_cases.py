#!/usr/bin/env python3
"""Deterministic random lighting cases for gl_reference.py / spec_model.py / illum shade.

    python gen_cases.py --seed S --cases N [--vertices V] [-o cases.json] [--raw]

The same seed and arguments give the same bytes (Python's random.Random, which
is stable across platforms and versions for random()/choice-free use here: only
rng.random() is called).  Every float in the output is rounded to 7 significant
digits, so both sides read exactly the numbers in the file.

What is covered: 1-8 lights (directional w=0, point, spot with random cutoff
and exponent, some with w != 1, some keys omitted so GL's per-light defaults
apply), random materials incl. shininess 0, near 0, 128 and the range between,
emission, separate back materials, local and infinite viewer, two-sided
lighting with front and back vertices, separate specular, constant/linear/
quadratic attenuation, fog off/linear/exp/exp2 (start > end too, factors
beyond [0,1] too), vertices in front of the eye with random unit normals,
some facing away from the lights and some exactly perpendicular to one.

--extended adds the state of issue 20, drawn from a second random stream (so the
cases without it are those of the same seed): a modelview (rotation, uniform or
non-uniform scale, translation) with the lights and vertices given in object
space, GL_NORMALIZE off and GL_RESCALE_NORMAL on or off, non-unit normals, and
glColorMaterial (every face and mode) with per-vertex colours.

Steering: a vertex that lands on a documented Mesa deviation (DEVIATIONS.md;
see `deviation_hits`) is redrawn, unless --raw is given.  Nothing else is
steered.
"""

import argparse
import json
import math
import random
import sys

import caseio
import mesa_deviations

SIG = 7


def r7(x):
    x = float("%.*g" % (SIG, x))
    return 0.0 if x == 0.0 else x  # no "-0.0" in the files


class Gen:
    def __init__(self, seed):
        self.rng = random.Random(seed)

    # --- primitives (only rng.random() is used, for stability) ---
    def u(self, a=0.0, b=1.0):
        return a + (b - a) * self.rng.random()

    def chance(self, p):
        return self.rng.random() < p

    def pick(self, seq):
        return seq[min(int(self.rng.random() * len(seq)), len(seq) - 1)]

    def randint(self, a, b):
        return a + min(int(self.rng.random() * (b - a + 1)), b - a)

    def color(self, lo=0.0, hi=1.0, alpha=None):
        if self.chance(0.04):
            lo, hi = -0.5, 1.5  # GL takes any colour; the lit colour is clamped later
        c = [r7(self.u(lo, hi)) for _ in range(3)]
        c.append(r7(self.u()) if alpha is None else alpha)
        return c

    def unit(self):
        while True:
            v = [self.u(-1, 1) for _ in range(3)]
            n = math.sqrt(sum(x * x for x in v))
            if 0.1 < n <= 1.0:
                return [x / n for x in v]

    def unit7(self):
        return [r7(x) for x in self.unit()]

    # --- case parts ---
    def shininess(self):
        k = self.rng.random()
        if k < 0.12:
            return 0.0
        if k < 0.22:
            return r7(10 ** self.u(-6, -0.5))  # near 0
        if k < 0.27:
            return 128.0
        if k < 0.40:
            return float(self.randint(1, 128))
        return r7(self.u(0, 128))

    def material(self):
        m = {}
        if self.chance(0.9):
            m["ambient"] = self.color(alpha=r7(self.u()))
        if self.chance(0.95):
            m["diffuse"] = self.color(alpha=r7(self.u()) if self.chance(0.7) else 1.0)
        if self.chance(0.85):
            m["specular"] = self.color(alpha=1.0)
        if self.chance(0.5):
            m["emission"] = self.color(0.0, 0.3, alpha=1.0)
        if self.chance(0.95):
            m["shininess"] = self.shininess()
        return m

    def light(self, index, kind):
        L = {}
        # Spot lights at infinity (w = 0) too: GL applies the spot factor to them as well.
        if kind == "directional" or (kind == "spot" and self.chance(0.2)):
            d = self.unit()
            s = self.u(0.5, 3.0) if self.chance(0.3) else 1.0
            L["position"] = [r7(d[0] * s), r7(d[1] * s), r7(d[2] * s), 0.0]
        else:
            p = [self.u(-6, 6), self.u(-6, 6), self.u(-14, 4)]
            w = 1.0 if self.chance(0.8) else r7(self.pick([0.5, 2.0, self.u(0.25, 4.0)]))
            L["position"] = [r7(p[0] * w), r7(p[1] * w), r7(p[2] * w), w]
        if self.chance(0.6):
            L["ambient"] = self.color(0.0, 0.3, alpha=1.0)
        if self.chance(0.9 if index else 0.7):  # LIGHT0's defaults are white, others' black
            L["diffuse"] = self.color(alpha=1.0)
        if self.chance(0.9 if index else 0.7):
            L["specular"] = self.color(alpha=1.0)
        if kind == "spot":
            # Aim roughly at the vertex region so that some vertices fall inside the cone.
            if L["position"][3] != 0.0:
                w = L["position"][3]
                src = [L["position"][i] / w for i in range(3)]
            else:
                src = [L["position"][i] * 10 for i in range(3)]
            tgt = [self.u(-3, 3), self.u(-3, 3), self.u(-10, -2)]
            d = [tgt[i] - src[i] for i in range(3)]
            n = math.sqrt(sum(x * x for x in d)) or 1.0
            j = self.unit()
            d = [d[i] / n + 0.3 * j[i] for i in range(3)]
            s = self.u(0.5, 2.0) if self.chance(0.3) else 1.0  # non-unit direction too
            L["spot_direction"] = [r7(x * s) for x in d]
            k = self.rng.random()
            L["spot_cutoff"] = (90.0 if k < 0.08 else 0.0 if k < 0.1
                                else float(self.randint(1, 90)) if k < 0.3 else r7(self.u(0, 90)))
            k = self.rng.random()
            L["spot_exponent"] = (0.0 if k < 0.25 else r7(10 ** self.u(-5, -1)) if k < 0.35
                                  else 128.0 if k < 0.4 else r7(self.u(0, 128)))
        elif self.chance(0.05):
            L["spot_cutoff"] = 180.0  # explicit default
        if L["position"][3] != 0.0 or self.chance(0.2):
            k = self.rng.random()
            if k < 0.3:
                pass  # GL defaults 1, 0, 0
            else:
                L["constant_attenuation"] = r7(self.u(0.2, 2.0)) if self.chance(0.9) else 0.0
                L["linear_attenuation"] = r7(self.u(0, 0.8)) if self.chance(0.7) else 0.0
                L["quadratic_attenuation"] = r7(self.u(0, 0.3)) if self.chance(0.6) else 0.0
                if L["constant_attenuation"] == 0.0 and L["linear_attenuation"] == 0.0 \
                        and L["quadratic_attenuation"] == 0.0:
                    L["constant_attenuation"] = 1.0
        return L

    def fog(self):
        k = self.rng.random()
        if k < 0.35:
            return None
        mode = self.pick(["linear", "exp", "exp2"])
        f = {"mode": mode}
        if mode == "linear":
            a, b = self.u(-5, 14), self.u(-5, 20)
            if abs(a - b) < 0.5:
                b = a + 0.5
            f["start"], f["end"] = r7(a), r7(b)
        else:
            f["density"] = r7(self.u(0, 0.6)) if self.chance(0.95) else 0.0
            if self.chance(0.2):
                f["start"], f["end"] = r7(self.u(-5, 5)), r7(self.u(5, 10))  # unused by exp
        f["color"] = self.color(alpha=r7(self.u()))
        return f

    def vertex(self, case):
        p = [r7(self.u(-4, 4)), r7(self.u(-4, 4)), r7(self.u(-12, -0.5))]
        k = self.rng.random()
        lights = case.get("lights", [])
        if k < 0.12 and lights:
            # Exactly perpendicular to one light: an axis normal and a light direction
            # whose component along that axis is exactly 0.
            n, p = self.perpendicular(p, self.pick(lights))
        elif k < 0.2:
            n = self.pick([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0],
                           [0.0, 0.0, -1.0], [-1.0, 0.0, 0.0]])
        else:
            n = self.unit7()
        side = "back" if self.chance(0.35) else "front"
        v = {"position": p, "normal": n}
        if side == "back" or self.chance(0.5):
            v["side"] = side
        return v

    def perpendicular(self, p, L):
        P = L["position"]
        if P[3] == 0.0:
            d = P[:3]
        else:
            d = [P[i] / P[3] - p[i] for i in range(3)]
        axis = min(range(3), key=lambda i: abs(d[i]))
        n = [0.0, 0.0, 0.0]
        n[axis] = 1.0 if self.chance(0.5) else -1.0
        if P[3] != 0.0:
            # Put the vertex in the light's plane along that axis: d[axis] == 0 exactly
            # (only when P/w is exact, i.e. w == 1).
            if P[3] == 1.0:
                p = list(p)
                p[axis] = P[axis]
                if axis == 2 and p[2] > -0.5:
                    return self.unit7(), [p[0], p[1], r7(self.u(-12, -0.5))]
            else:
                return self.unit7(), p
        elif d[axis] != 0.0:
            return self.unit7(), p
        return n, p

    def case(self, index, nverts):
        c = {"name": "random %d" % index}
        lm = {}
        if self.chance(0.8):
            lm["ambient"] = self.color(0.0, 0.4, alpha=1.0)
        for k in ("local_viewer", "two_side", "separate_specular"):
            if self.chance(0.9):
                lm[k] = self.chance(0.5)
        c["light_model"] = lm
        c["material"] = self.material()
        c["back_material"] = self.material() if self.chance(0.5) else None
        nl = self.randint(1, 8)
        kinds = [self.pick(["directional", "point", "spot"]) for _ in range(nl)]
        c["lights"] = [self.light(i, k) for i, k in enumerate(kinds)]
        c["fog"] = self.fog()
        c["vertices"] = []
        return c


def _mat3(m):
    """Rows of the upper 3 x 3 of a column-major 4 x 4 matrix."""
    return [[m[0], m[4], m[8]], [m[1], m[5], m[9]], [m[2], m[6], m[10]]]


def _inv3(a):
    det = (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
           - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
           + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
    inv = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            r = [k for k in range(3) if k != j]
            c = [k for k in range(3) if k != i]
            inv[i][j] = (-1) ** (i + j) * (a[r[0]][c[0]] * a[r[1]][c[1]]
                                           - a[r[0]][c[1]] * a[r[1]][c[0]]) / det
    return inv


def _mul3(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


class Extended:
    """The extended state of one case, from its own random stream."""

    def __init__(self, seed):
        self.g = Gen("extended %d" % seed)

    def extend(self, c):
        """Add the extended state to case c (its lights are in eye space) in place and
        return what the vertices need: (M rows, M^-1 rows, translation) or None."""
        g = self.g
        xf = None
        if g.chance(0.5):
            q = [g.u(-1, 1) for _ in range(4)]
            n = math.sqrt(sum(x * x for x in q)) or 1.0
            w, x, y, z = [v / n for v in q]
            R = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                 [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                 [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
            k = g.rng.random()
            if k < 0.45:
                sc = [g.u(0.3, 3.0)] * 3  # uniform: GL_RESCALE_NORMAL is exact
            elif k < 0.8:
                sc = [g.u(0.5, 2.0) for _ in range(3)]
            else:
                sc = [1.0, 1.0, 1.0]
            t = [g.u(-3, 3) for _ in range(3)]
            A = [[r7(R[i][j] * sc[j]) for j in range(3)] for i in range(3)]
            t = [r7(x) for x in t]
            c["modelview"] = [A[0][0], A[1][0], A[2][0], 0.0,
                              A[0][1], A[1][1], A[2][1], 0.0,
                              A[0][2], A[1][2], A[2][2], 0.0,
                              t[0], t[1], t[2], 1.0]
            inv = _inv3(A)
            for L in c["lights"]:
                P = L["position"]
                if P[3] == 0.0:
                    L["position"] = [r7(x) for x in _mul3(inv, P[:3])] + [0.0]
                else:
                    e = [P[i] / P[3] - t[i] for i in range(3)]
                    o = _mul3(inv, e)
                    L["position"] = [r7(x * P[3]) for x in o] + [P[3]]
                if "spot_direction" in L:
                    L["spot_direction"] = [r7(x) for x in _mul3(inv, L["spot_direction"])]
            xf = (A, inv, t)
            if g.chance(0.6):
                c["normalize"] = g.chance(0.5)
            if g.chance(0.6):
                c["rescale_normal"] = g.chance(0.6)
        elif g.chance(0.3):
            c["normalize"] = False
        if g.chance(0.5):
            cm = {}
            if g.chance(0.8):
                cm["face"] = g.pick(["front", "back", "front_and_back"])
            if g.chance(0.85):
                cm["mode"] = g.pick(["emission", "ambient", "diffuse", "specular",
                                     "ambient_and_diffuse"])
            c["color_material"] = cm
        return xf

    def vertex(self, c, v, xf):
        """Vertex v (eye space) in the case's object space, with a colour and, without
        GL_NORMALIZE, a normal that is not unit."""
        g = self.g
        v = dict(v)
        if not c.get("normalize", True) and g.chance(0.5):
            s = g.u(0.5, 1.6)
            v["normal"] = [r7(x * s) for x in v["normal"]]
        if xf is not None:
            A, inv, t = xf
            p = v["position"]
            v["position"] = [r7(x) for x in _mul3(inv, [p[i] - t[i] for i in range(3)])]
            # n_obj = A^T n_eye, so that n_obj A^-1 = n_eye; divided by GL_RESCALE_NORMAL's
            # factor when it applies, so that the lit normal is n_eye again (a normal
            # longer than about 1.6 would overflow (n.h)^128 in float32).
            n = v["normal"]
            k = 1.0
            if c.get("rescale_normal", False) and not c.get("normalize", True):
                k = math.sqrt(inv[2][0] ** 2 + inv[2][1] ** 2 + inv[2][2] ** 2)
            v["normal"] = [r7(k * sum(A[kk][j] * n[kk] for kk in range(3))) for j in range(3)]
        if g.chance(0.9 if c.get("color_material") is not None else 0.2):
            v["color"] = g.color(alpha=r7(g.u()))
        return v


def deviation_hits(case, vertex):
    """Ids of the documented Mesa deviations (mesa_deviations.py, DEVIATIONS.md)
    that this vertex sits on; an empty list means it is safe to compare."""
    norm = caseio.normalize_case(dict(case, vertices=[vertex]), 0)
    return mesa_deviations.hits(norm, norm["vertices"][0])


def generate(seed, ncases, nverts, raw=False, extended=False):
    g = Gen(seed)
    ext = Extended(seed) if extended else None
    cases = []
    for i in range(ncases):
        while True:
            c = g.case(i, nverts)
            eye = c
            xf = None
            if ext is not None:
                eye = json.loads(json.dumps(c))  # the eye-space lights, for g.vertex
                xf = ext.extend(c)
            tries = 0
            while len(c["vertices"]) < nverts and tries < 200:
                v = g.vertex(eye)
                if ext is not None:
                    v = ext.vertex(c, v, xf)
                if not raw and deviation_hits(c, v):
                    tries += 1  # redraw: this vertex sits on a documented deviation
                    continue
                c["vertices"].append(v)
            if len(c["vertices"]) == nverts:
                break
            # Almost every vertex of this case is on a deviation (e.g. shininess 0 with
            # many attenuated lights): draw a new case in its place.
        cases.append(c)
    return cases


def dump(cases):
    lines = [json.dumps(c, separators=(",", ":")) for c in cases]
    return '{"cases":[\n' + ",\n".join(lines) + "\n]}\n"


def main():
    ap = argparse.ArgumentParser(description="deterministic random lighting cases")
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--cases", type=int, required=True)
    ap.add_argument("--vertices", type=int, default=10, help="vertices per case")
    ap.add_argument("--raw", action="store_true",
                    help="do not redraw vertices that hit documented Mesa deviations")
    ap.add_argument("--extended", action="store_true",
                    help="add modelview, normal scaling and colour material (issue 20)")
    ap.add_argument("-o", "--output", default="-")
    args = ap.parse_args()
    text = dump(generate(args.seed, args.cases, args.vertices, args.raw, args.extended))
    if args.output == "-":
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
