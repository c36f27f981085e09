"""Predicates for the documented places where Mesa (llvmpipe, Mesa 22.3) and the
OpenGL 1.5 spec disagree, or where the comparison is ill-conditioned
(DEVIATIONS.md has the table, the numbers and minimal cases).

    hits(case, vertex) -> list of deviation ids that this vertex sits on

`case` is a normalized case (caseio.normalize_case) and `vertex` one of its
vertices.  gen_cases.py redraws vertices that hit any of these; compare.py
--cases ... --skip-deviations leaves them out of the comparison.
"""

import spec_model

# Effects smaller than this are below any tolerance we use (5e-5); ignore them.
EPS_EFFECT = 1e-6
# Within this of a discontinuity, float32 (Mesa) and float64 (spec model) may
# land on different sides.
EPS_BOUNDARY = 1e-5

IDS = {
    "D1": "shininess 0: specular of an attenuated/spot light is (n.L)^(n.L), not 1",
    "D2": "two-sided, one face's shininess 0 and the other's not: 0^0 = 0 on the zero face",
    "D3": "spot cone boundary: Mesa tests dot > cos(cutoff), spec dot >= cos(cutoff)",
    "D4": "colour sum (separate specular) is not clamped before fog or at the framebuffer",
    "D5": "linear fog with start == end (spec divides by zero)",
    "D6": "glColorMaterial(GL_BACK) under two-sided lighting: a back vertex's green and "
          "blue come out wrong (0 or 1)",
    "B1": "n.L within 1e-5 of 0 with a specular term: the f_i step is ill-conditioned",
    "B2": "n.h within 1e-5 of 0 with shininess < 1: x^s is ill-conditioned at x = 0",
}


def _spec_product(mat, L):
    return max(abs(mat["specular"][c] * L["specular"][c]) for c in range(3))


def _attenuated_or_spot(L):
    """Mesa's ffvertex_prog computes an attenuation factor (and so takes its LIT
    path) for positional lights with a spot cutoff or non-default attenuation."""
    if L["position"][3] == 0.0:
        return L["spot_cutoff"] != 180.0  # infinite spot lights: spot factor only
    return (L["spot_cutoff"] != 180.0 or L["constant_attenuation"] != 1.0
            or L["linear_attenuation"] != 0.0 or L["quadratic_attenuation"] != 0.0)


def mesa_shininess_is_zero(case):
    """Mesa's ffvertex_prog key bit: the front shininess is 0 and, with two-sided
    lighting, the back one too."""
    if case["material"]["shininess"] != 0.0:
        return False
    if case["light_model"]["two_side"] and case["back_material"]["shininess"] != 0.0:
        return False
    return True


def hits(case, vertex):
    out = []

    def add(i):
        if i not in out:
            out.append(i)

    mat, _n, terms, lights, _v = spec_model.light_terms(case, vertex)
    zero_key = mesa_shininess_is_zero(case)
    for L, t in zip(lights, terms):
        k = t["att"] * t["spot"] * _spec_product(mat, L)
        nl, nh = t["ndotl"], t["ndoth"]
        # D1: LIT on (n.L, n.L, n.L, n.L): specular factor (n.L)^(n.L) instead of 1.
        if (zero_key and _attenuated_or_spot(L) and nl > 0.0
                and k * abs(1.0 - nl ** nl) > EPS_EFFECT):
            add("D1")
        # D2: LIT with exponent 0 and n.h <= 0 gives 0 (spec: 0^0 = 1).
        if (not zero_key and mat["shininess"] == 0.0 and nl > 0.0 and nh < EPS_BOUNDARY
                and k > EPS_EFFECT):
            add("D2")
        # D3: on (or within float noise of) the cone's edge.
        if t["spot_dot"] is not None and abs(t["spot_dot"] - t["cos_cutoff"]) < EPS_BOUNDARY:
            # Only matters if the light would contribute anything there.
            add("D3")
        # B1: the f_i step at n.L = 0 (exact zeros are safe: both sides get exactly 0).
        if nl != 0.0 and abs(nl) < EPS_BOUNDARY:
            s = spec_model.spec_pow(max(nh, 0.0), mat["shininess"])
            if k * s > EPS_EFFECT:
                add("B1")
        # B2: x^s near x = 0 for small s (exact zeros are safe).
        if (nh != 0.0 and abs(nh) < EPS_BOUNDARY and mat["shininess"] < 1.0 and nl > 0.0
                and k > EPS_EFFECT):
            add("B2")
    if case["light_model"]["separate_specular"]:
        parts = {}
        spec_model.shade_vertex(case, vertex, parts=parts)
        if any(parts["primary"][c] + parts["secondary"][c] > 1.0 + EPS_EFFECT
               for c in range(3)):
            add("D4")
    fog = case["fog"]
    if fog is not None and fog["mode"] == "linear" and fog["start"] == fog["end"]:
        add("D5")
    cm = case.get("color_material")
    if (cm is not None and cm["face"] == "back" and case["light_model"]["two_side"]
            and vertex["side"] == "back"):
        add("D6")
    return out
