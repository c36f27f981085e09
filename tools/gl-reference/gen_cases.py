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


def deviation_hits(case, vertex):
    """Ids of the documented Mesa deviations (mesa_deviations.py, DEVIATIONS.md)
    that this vertex sits on; an empty list means it is safe to compare."""
    norm = caseio.normalize_case(dict(case, vertices=[vertex]), 0)
    return mesa_deviations.hits(norm, norm["vertices"][0])


def generate(seed, ncases, nverts, raw=False):
    g = Gen(seed)
    cases = []
    for i in range(ncases):
        while True:
            c = g.case(i, nverts)
            tries = 0
            while len(c["vertices"]) < nverts and tries < 200:
                v = g.vertex(c)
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
    ap.add_argument("-o", "--output", default="-")
    args = ap.parse_args()
    text = dump(generate(args.seed, args.cases, args.vertices, args.raw))
    if args.output == "-":
        sys.stdout.write(text)
    else:
        with open(args.output, "w") as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
