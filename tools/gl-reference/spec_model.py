#!/usr/bin/env python3
"""An independent, deliberately plain implementation of the OpenGL 1.5
fixed-function lighting equation (spec section 2.14.1), the lit-colour clamp
(2.14.6), colour sum (3.9) and fog (3.10), in float64, on the same case JSON
as gl_reference.py.  It produces the same output JSON, so

    python spec_model.py cases.json > spec.json
    python compare.py mesa.json spec.json

shows where Mesa departs from the spec (DEVIATIONS.md lists what was found).

Choices the spec leaves open, and what this model does:
  * fog coordinate c: the spec defines it as the eye-coordinate distance from
    the eye to the fragment and allows approximating it by |z_e|; this model
    uses |z_e| (what Mesa does; --fog-distance radial gives the exact distance).
  * 0^0 (shininess 0 with n.h <= 0, or spot exponent 0 with a zero spot dot
    product) is 1, as in C's pow() and ordinary mathematics; the spec has no
    special case for it.
"""

import argparse
import math
import sys

import caseio


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def unit(a):
    n = math.sqrt(dot(a, a))
    return [a[0] / n, a[1] / n, a[2] / n]


def cdot(a, b):
    """The spec's  a (.) b  = max(a . b, 0)."""
    return max(dot(a, b), 0.0)


def clamp01(x):
    if math.isnan(x):
        return x
    return min(max(x, 0.0), 1.0)


def cos_deg(a):
    """cos of an angle in degrees, exact at the angles where the exact value is a
    float (math.cos(math.radians(90)) is 6.1e-17, not 0)."""
    exact = {0.0: 1.0, 60.0: 0.5, 90.0: 0.0}
    if a in exact:
        return exact[a]
    return math.cos(math.radians(a))


def spec_pow(x, y):
    # x >= 0 always here.  0^0 = 1 (see module doc).
    return math.pow(x, y)


def mat3_inverse(m):
    """Inverse of the upper 3 x 3 of a column-major 4 x 4 matrix, as rows."""
    a = [[m[0], m[4], m[8]], [m[1], m[5], m[9]], [m[2], m[6], m[10]]]
    det = (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
           - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
           + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
    inv = [[0.0] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            r = [k for k in range(3) if k != j]
            c = [k for k in range(3) if k != i]
            minor = a[r[0]][c[0]] * a[r[1]][c[1]] - a[r[0]][c[1]] * a[r[1]][c[0]]
            inv[i][j] = (-1) ** (i + j) * minor / det
    return inv


def transform(m, v4):
    """M v for a column-major 4 x 4 M."""
    return [sum(m[4 * k + i] * v4[k] for k in range(4)) for i in range(4)]


def eye_state(case, vertex):
    """(lights, position, normal, material-chooser) in eye space, as GL 1.5 2.11.3 and
    2.14.2 move them: P_e = M P, n_e = n M^-1 (then normalized or rescaled), lights
    M P and M3 s; colour material (2.14.3) applied to the face(s) it tracks."""
    m = case.get("modelview")
    lights = case["lights"]
    V = list(vertex["position"])
    n = list(vertex["normal"])
    if m is not None:
        V = transform(m, V + [1.0])[:3]
        inv = mat3_inverse(m)
        n = [sum(n[k] * inv[k][j] for k in range(3)) for j in range(3)]  # row vector n M^-1
        lights = []
        for L in case["lights"]:
            L = dict(L)
            L["position"] = transform(m, L["position"])
            s = L["spot_direction"]
            L["spot_direction"] = transform(m, list(s) + [0.0])[:3]
            lights.append(L)
        if not case.get("normalize", True) and case.get("rescale_normal", False):
            f = 1.0 / math.sqrt(inv[2][0] ** 2 + inv[2][1] ** 2 + inv[2][2] ** 2)
            n = [f * x for x in n]
    if case.get("normalize", True):
        n = unit(n)
    return lights, V, n


def material_for(case, vertex, back):
    mat = case["back_material"] if back else case["material"]
    cm = case.get("color_material")
    if cm is not None and cm["face"] in ("front_and_back", "back" if back else "front"):
        mat = dict(mat)
        c = list(vertex.get("color", [1.0, 1.0, 1.0, 1.0]))
        for k in {"emission": ["emission"], "ambient": ["ambient"], "diffuse": ["diffuse"],
                  "specular": ["specular"],
                  "ambient_and_diffuse": ["ambient", "diffuse"]}[cm["mode"]]:
            mat[k] = c
    return mat


def light_terms(case, vertex):
    """Per-light intermediate values of 2.14.1 for one vertex, after the
    two-sided normal/material choice.  Returned for inspection (gen_cases uses
    them to find vertices that sit on a documented Mesa deviation)."""
    lm = case["light_model"]
    back = lm["two_side"] and vertex["side"] == "back"
    mat = material_for(case, vertex, back)
    lights, V, n = eye_state(case, vertex)
    if back:
        n = [-n[0], -n[1], -n[2]]  # 2.14.1: back colour uses the negated normal
    # VP_e: unit vector from the vertex to the eye, or (0,0,1) for an infinite viewer.
    VPe = unit([-V[0], -V[1], -V[2]]) if lm["local_viewer"] else [0.0, 0.0, 1.0]
    terms = []
    for L in lights:
        P = L["position"]
        if P[3] != 0.0:
            d = [P[0] / P[3] - V[0], P[1] / P[3] - V[1], P[2] / P[3] - V[2]]
            dist = math.sqrt(dot(d, d))
            VP = unit(d)
            k0, k1, k2 = (L["constant_attenuation"], L["linear_attenuation"],
                          L["quadratic_attenuation"])
            att = 1.0 / (k0 + k1 * dist + k2 * dist * dist)
        else:
            VP = unit(P[:3])  # direction of a light at infinity
            dist = None
            att = 1.0  # 2.14.1: att = 1 when P_pli's w is 0
        if L["spot_cutoff"] == 180.0:
            spot_dot = None
            spot = 1.0
        else:
            sd = unit(L["spot_direction"])
            spot_dot = dot([-VP[0], -VP[1], -VP[2]], sd)  # P_pli V . s_dli
            cos_cut = cos_deg(L["spot_cutoff"])
            spot = spec_pow(spot_dot, L["spot_exponent"]) if spot_dot >= cos_cut else 0.0
        h = unit([VP[0] + VPe[0], VP[1] + VPe[1], VP[2] + VPe[2]])
        ndotl = dot(n, VP)
        ndoth = dot(n, h)
        f = 1.0 if cdot(n, VP) != 0.0 else 0.0
        spec = f * spec_pow(max(ndoth, 0.0), mat["shininess"])
        terms.append({"att": att, "spot": spot, "spot_dot": spot_dot, "dist": dist,
                      "ndotl": ndotl, "ndoth": ndoth, "f": f, "spec": spec,
                      "w": P[3], "cutoff": L["spot_cutoff"],
                      "cos_cutoff": None if spot_dot is None else cos_cut,
                      "spot_exponent": L["spot_exponent"]})
    return mat, n, terms, lights, V


def shade_vertex(case, vertex, fog_distance="abs-z", parts=None):
    """(lit, color) for one vertex.  If `parts` is a dict it also receives the
    clamped primary ("primary") and secondary ("secondary") colours."""
    lm = case["light_model"]
    mat, n, terms, lights, V = light_terms(case, vertex)
    acs = lm["ambient"]
    pri = [0.0, 0.0, 0.0]
    sec = [0.0, 0.0, 0.0]
    for c in range(3):
        pri[c] = mat["emission"][c] + mat["ambient"][c] * acs[c]
    for L, t in zip(lights, terms):
        k = t["att"] * t["spot"]
        diff = max(t["ndotl"], 0.0)
        for c in range(3):
            pri[c] += k * (mat["ambient"][c] * L["ambient"][c]
                           + diff * mat["diffuse"][c] * L["diffuse"][c])
            s = k * t["spec"] * mat["specular"][c] * L["specular"][c]
            if lm["separate_specular"]:
                sec[c] += s
            else:
                pri[c] += s
    alpha = mat["diffuse"][3]  # 2.14.1: A = alpha of the material diffuse colour
    # 2.14.6: the lit colours are clamped to [0, 1].
    lit = [clamp01(pri[0]), clamp01(pri[1]), clamp01(pri[2]), clamp01(alpha)]
    sec = [clamp01(s) for s in sec]
    if parts is not None:
        parts["primary"] = list(lit)
        parts["secondary"] = list(sec)
    # 3.9 colour sum (always applied while lighting is on): primary + secondary RGB,
    # secondary alpha ignored; the sum is clamped to [0, 1].
    col = [clamp01(lit[c] + sec[c]) for c in range(3)] + [lit[3]]
    fog = case["fog"]
    if fog is not None:
        x, y, z = V
        if fog_distance == "radial":
            cdist = math.sqrt(x * x + y * y + z * z)
        else:
            cdist = abs(z)
        if fog["mode"] == "linear":
            num, den = fog["end"] - cdist, fog["end"] - fog["start"]
            if den != 0.0:
                f = num / den
            else:  # start == end: the spec's formula divides by zero; IEEE result
                f = math.copysign(math.inf, num) if num != 0.0 else math.nan
        elif fog["mode"] == "exp":
            f = math.exp(-fog["density"] * cdist)
        else:
            f = math.exp(-((fog["density"] * cdist) ** 2))
        f = clamp01(f)
        # 3.10: C = f C_r + (1 - f) C_f on R, G, B; alpha is not changed by fog.
        # The fog colour's components are clamped to [0, 1] when specified (3.10).
        cf = [clamp01(x) for x in fog["color"]]
        for c in range(3):
            col[c] = f * col[c] + (1.0 - f) * cf[c]
    return lit, col


def main():
    ap = argparse.ArgumentParser(description="OpenGL 1.5 lighting spec model")
    ap.add_argument("cases", nargs="?", default="-")
    ap.add_argument("-o", "--output", default="-")
    ap.add_argument("--fog-distance", choices=("abs-z", "radial"), default="abs-z")
    args = ap.parse_args()
    cases = caseio.load_cases(args.cases)
    results = []
    for case in cases:
        results.append((case["name"], [shade_vertex(case, v, args.fog_distance)
                                       for v in case["vertices"]]))
    caseio.write_output(results, args.output)
    return 0


if __name__ == "__main__":
    sys.exit(caseio.main_guard(main))
