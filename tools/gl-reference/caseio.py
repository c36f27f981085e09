"""Shared reading, defaulting and validation of the lighting-case JSON.

Both gl_reference.py (Mesa) and spec_model.py (the spec, in numpy) read cases
through this module, so they see exactly the same inputs with the same GL
defaults filled in.

The vocabulary (everything in eye space, colours RGBA):

  {"cases": [{"name": str,
              "light_model": {"ambient", "local_viewer", "two_side", "separate_specular"},
              "material": {"ambient", "diffuse", "specular", "emission", "shininess"},
              "back_material": null | {same keys as material},
              "lights": [{"position", "ambient", "diffuse", "specular", "spot_direction",
                          "spot_exponent", "spot_cutoff", "constant_attenuation",
                          "linear_attenuation", "quadratic_attenuation"}, ...],   (at most 8)
              "fog": null | {"mode": "linear"|"exp"|"exp2", "start", "end", "density", "color"},
              "modelview": [16 numbers, column-major, affine],   (absent: identity)
              "normalize": bool (default true), "rescale_normal": bool (default false),
              "color_material": null | {"face": "front"|"back"|"front_and_back",
                                        "mode": "emission"|"ambient"|"diffuse"|"specular"|
                                                "ambient_and_diffuse"},
              "vertices": [{"position": [x,y,z], "normal": [x,y,z], "side": "front"|"back",
                            "color": [r,g,b,a]}]}]}

Every key except "vertices" (and a vertex's "position") is optional and takes the
value glGet reports in a fresh context, but for "normalize", which is on unless
turned off (the vocabulary always normalized).  With "modelview", vertices,
normals, light positions and spot directions are in object space (the lights are
given under that modelview, as glLight transforms them at the time of the call).
Unknown keys are errors.
"""

import json
import math
import sys

EXIT_INVALID = 2


class CaseError(Exception):
    """An input error; str() names the case index/name and the key."""


# ---- GL defaults (OpenGL 1.5 tables 6.9-6.11, as glGet reports them) ----

LIGHT_MODEL_DEFAULTS = {
    "ambient": [0.2, 0.2, 0.2, 1.0],
    "local_viewer": False,
    "two_side": False,
    "separate_specular": False,
}

MATERIAL_DEFAULTS = {
    "ambient": [0.2, 0.2, 0.2, 1.0],
    "diffuse": [0.8, 0.8, 0.8, 1.0],
    "specular": [0.0, 0.0, 0.0, 1.0],
    "emission": [0.0, 0.0, 0.0, 1.0],
    "shininess": 0.0,
}


def light_defaults(index):
    """GL's defaults for light `index`: LIGHT0 is white, the others black."""
    white = [1.0, 1.0, 1.0, 1.0]
    black = [0.0, 0.0, 0.0, 1.0]
    return {
        "position": [0.0, 0.0, 1.0, 0.0],
        "ambient": [0.0, 0.0, 0.0, 1.0],
        "diffuse": list(white if index == 0 else black),
        "specular": list(white if index == 0 else black),
        "spot_direction": [0.0, 0.0, -1.0],
        "spot_exponent": 0.0,
        "spot_cutoff": 180.0,
        "constant_attenuation": 1.0,
        "linear_attenuation": 0.0,
        "quadratic_attenuation": 0.0,
    }


FOG_DEFAULTS = {
    "mode": "exp",  # GL_FOG_MODE defaults to GL_EXP
    "start": 0.0,
    "end": 1.0,
    "density": 1.0,
    "color": [0.0, 0.0, 0.0, 0.0],
}

VERTEX_DEFAULTS = {"normal": [0.0, 0.0, 1.0], "side": "front", "color": [1.0, 1.0, 1.0, 1.0]}

COLOR_MATERIAL_DEFAULTS = {"face": "front_and_back", "mode": "ambient_and_diffuse"}
COLOR_MATERIAL_FACES = ("front", "back", "front_and_back")
COLOR_MATERIAL_MODES = ("emission", "ambient", "diffuse", "specular", "ambient_and_diffuse")

MAX_LIGHTS = 8
FOG_MODES = ("linear", "exp", "exp2")


# ---- validation helpers ----

def _where(ci, name):
    return "case %d (%s)" % (ci, json.dumps(name)) if name is not None else "case %d" % ci


def _num(v, where, key):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise CaseError("%s: %s must be a number, got %s" % (where, key, json.dumps(v)))
    v = float(v)
    if not math.isfinite(v):
        raise CaseError("%s: %s must be finite, got %r" % (where, key, v))
    return v


def _vec(v, n, where, key):
    if not isinstance(v, list) or len(v) != n:
        raise CaseError("%s: %s must be a list of %d numbers, got %s"
                        % (where, key, n, json.dumps(v)))
    return [_num(x, where, "%s[%d]" % (key, i)) for i, x in enumerate(v)]


def _bool(v, where, key):
    if not isinstance(v, bool):
        raise CaseError("%s: %s must be true or false, got %s" % (where, key, json.dumps(v)))
    return v


def _obj(v, where, key):
    if not isinstance(v, dict):
        raise CaseError("%s: %s must be an object, got %s" % (where, key, json.dumps(v)))
    return v


def _unknown(d, allowed, where, prefix):
    for k in d:
        if k not in allowed:
            raise CaseError("%s: unknown key %s%s (allowed: %s)"
                            % (where, prefix, json.dumps(k), ", ".join(sorted(allowed))))


def _material(raw, where, key):
    raw = _obj(raw, where, key)
    _unknown(raw, MATERIAL_DEFAULTS, where, key + ".")
    m = {}
    for k, dv in MATERIAL_DEFAULTS.items():
        kk = "%s.%s" % (key, k)
        if k == "shininess":
            m[k] = _num(raw.get(k, dv), where, kk)
            if not 0.0 <= m[k] <= 128.0:
                raise CaseError("%s: %s = %r is outside [0, 128] (GL_INVALID_VALUE)"
                                % (where, kk, m[k]))
        else:
            m[k] = _vec(raw.get(k, dv), 4, where, kk)
    return m


def _light(raw, index, where):
    key = "lights[%d]" % index
    raw = _obj(raw, where, key)
    defaults = light_defaults(index)
    _unknown(raw, defaults, where, key + ".")
    L = {}
    for k, dv in defaults.items():
        kk = "%s.%s" % (key, k)
        v = raw.get(k, dv)
        if isinstance(dv, list):
            L[k] = _vec(v, len(dv), where, kk)
        else:
            L[k] = _num(v, where, kk)
    kk = key + "."
    if not 0.0 <= L["spot_exponent"] <= 128.0:
        raise CaseError("%s: %sspot_exponent = %r is outside [0, 128] (GL_INVALID_VALUE)"
                        % (where, kk, L["spot_exponent"]))
    c = L["spot_cutoff"]
    if not (0.0 <= c <= 90.0 or c == 180.0):
        raise CaseError("%s: %sspot_cutoff = %r is outside [0, 90] and not 180 "
                        "(GL_INVALID_VALUE)" % (where, kk, c))
    for a in ("constant_attenuation", "linear_attenuation", "quadratic_attenuation"):
        if L[a] < 0.0:
            raise CaseError("%s: %s%s = %r is negative (GL_INVALID_VALUE)"
                            % (where, kk, a, L[a]))
    return L


def normalize_case(raw, ci):
    """Validate one raw case and return it with every GL default filled in."""
    name = raw.get("name") if isinstance(raw, dict) else None
    where = _where(ci, name if isinstance(name, str) else None)
    raw = _obj(raw, where, "the case")
    _unknown(raw, ("name", "light_model", "material", "back_material", "lights", "fog",
                   "modelview", "normalize", "rescale_normal", "color_material",
                   "vertices"), where, "")
    if name is not None and not isinstance(name, str):
        raise CaseError("%s: name must be a string" % where)
    case = {"name": name if name is not None else "case %d" % ci}

    lm_raw = _obj(raw.get("light_model", {}), where, "light_model")
    _unknown(lm_raw, LIGHT_MODEL_DEFAULTS, where, "light_model.")
    lm = {"ambient": _vec(lm_raw.get("ambient", LIGHT_MODEL_DEFAULTS["ambient"]), 4, where,
                          "light_model.ambient")}
    for k in ("local_viewer", "two_side", "separate_specular"):
        lm[k] = _bool(lm_raw.get(k, LIGHT_MODEL_DEFAULTS[k]), where, "light_model." + k)
    case["light_model"] = lm

    case["material"] = _material(raw.get("material", {}), where, "material")
    bm = raw.get("back_material")
    case["back_material"] = (dict(case["material"]) if bm is None
                             else _material(bm, where, "back_material"))

    lights = raw.get("lights", [])
    if not isinstance(lights, list):
        raise CaseError("%s: lights must be a list" % where)
    if len(lights) > MAX_LIGHTS:
        raise CaseError("%s: lights has %d entries; GL_MAX_LIGHTS is %d"
                        % (where, len(lights), MAX_LIGHTS))
    case["lights"] = [_light(L, i, where) for i, L in enumerate(lights)]

    fog = raw.get("fog")
    if fog is None:
        case["fog"] = None
    else:
        fog = _obj(fog, where, "fog")
        _unknown(fog, FOG_DEFAULTS, where, "fog.")
        f = {}
        f["mode"] = fog.get("mode", FOG_DEFAULTS["mode"])
        if f["mode"] not in FOG_MODES:
            raise CaseError("%s: fog.mode must be one of %s, got %s"
                            % (where, ", ".join(FOG_MODES), json.dumps(f["mode"])))
        for k in ("start", "end", "density"):
            f[k] = _num(fog.get(k, FOG_DEFAULTS[k]), where, "fog." + k)
        if f["density"] < 0.0:
            raise CaseError("%s: fog.density = %r is negative (GL_INVALID_VALUE)"
                            % (where, f["density"]))
        f["color"] = _vec(fog.get("color", FOG_DEFAULTS["color"]), 4, where, "fog.color")
        case["fog"] = f

    mv = raw.get("modelview")
    if mv is None:
        case["modelview"] = None
    else:
        m = _vec(mv, 16, where, "modelview")
        if m[3] != 0.0 or m[7] != 0.0 or m[11] != 0.0 or m[15] != 1.0:
            raise CaseError("%s: modelview's last row is not (0, 0, 0, 1): only affine "
                            "modelview matrices are taken" % where)
        a = [[m[0], m[4], m[8]], [m[1], m[5], m[9]], [m[2], m[6], m[10]]]
        det = (a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
               - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
               + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]))
        if det == 0.0:
            raise CaseError("%s: modelview's upper 3 x 3 is singular" % where)
        case["modelview"] = m
    case["normalize"] = _bool(raw.get("normalize", True), where, "normalize")
    case["rescale_normal"] = _bool(raw.get("rescale_normal", False), where, "rescale_normal")
    cm = raw.get("color_material")
    if cm is None:
        case["color_material"] = None
    else:
        cm = _obj(cm, where, "color_material")
        _unknown(cm, COLOR_MATERIAL_DEFAULTS, where, "color_material.")
        face = cm.get("face", COLOR_MATERIAL_DEFAULTS["face"])
        mode = cm.get("mode", COLOR_MATERIAL_DEFAULTS["mode"])
        if face not in COLOR_MATERIAL_FACES:
            raise CaseError("%s: color_material.face must be one of %s, got %s"
                            % (where, ", ".join(COLOR_MATERIAL_FACES), json.dumps(face)))
        if mode not in COLOR_MATERIAL_MODES:
            raise CaseError("%s: color_material.mode must be one of %s, got %s"
                            % (where, ", ".join(COLOR_MATERIAL_MODES), json.dumps(mode)))
        case["color_material"] = {"face": face, "mode": mode}

    if "vertices" not in raw:
        raise CaseError("%s: vertices is required" % where)
    verts = raw["vertices"]
    if not isinstance(verts, list) or not verts:
        raise CaseError("%s: vertices must be a non-empty list" % where)
    out = []
    for vi, v in enumerate(verts):
        key = "vertices[%d]" % vi
        v = _obj(v, where, key)
        _unknown(v, ("position", "normal", "side", "color"), where, key + ".")
        if "position" not in v:
            raise CaseError("%s: %s.position is required" % (where, key))
        p = _vec(v["position"], 3, where, key + ".position")
        n = _vec(v.get("normal", VERTEX_DEFAULTS["normal"]), 3, where, key + ".normal")
        color = _vec(v.get("color", VERTEX_DEFAULTS["color"]), 4, where, key + ".color")
        if n == [0.0, 0.0, 0.0] and case["normalize"]:
            raise CaseError("%s: %s.normal is the zero vector (lighting is undefined)"
                            % (where, key))
        side = v.get("side", VERTEX_DEFAULTS["side"])
        if side not in ("front", "back"):
            raise CaseError("%s: %s.side must be \"front\" or \"back\", got %s"
                            % (where, key, json.dumps(side)))
        out.append({"position": p, "normal": n, "side": side, "color": color})
    case["vertices"] = out
    return case


def load_cases(path):
    """Read a cases file ('-' or None = stdin); return the list of normalized cases."""
    try:
        if path in (None, "-"):
            doc = json.load(sys.stdin)
        else:
            with open(path) as fh:
                doc = json.load(fh)
    except (OSError, ValueError) as e:
        raise CaseError("cannot read cases from %s: %s" % (path or "stdin", e))
    if not isinstance(doc, dict) or not isinstance(doc.get("cases"), list):
        raise CaseError('the input must be an object {"cases": [...]}')
    if set(doc) - {"cases"}:
        raise CaseError("unknown top-level key(s): %s" % ", ".join(sorted(set(doc) - {"cases"})))
    return [normalize_case(c, i) for i, c in enumerate(doc["cases"])]


def float32_text(x):
    """Shortest decimal that reads back as the same float32 (Mesa's values are float32)."""
    import numpy as np
    return float(str(np.float32(x)))


def float64_text(x):
    """9 significant digits: plenty for a 5e-5 comparison, and keeps files small."""
    return float("%.9g" % x)


def _clean(x, fmt):
    # JSON has no NaN/Inf: write them as null (compare.py treats null as a mismatch).
    x = float(x)
    return fmt(x) if math.isfinite(x) else None


def write_output(results, path, fmt=float64_text):
    """results: list of (name, [(lit4, color4), ...]).  Compact JSON, one case a line."""
    lines = []
    for name, verts in results:
        vs = [{"lit": [_clean(c, fmt) for c in lit], "color": [_clean(c, fmt) for c in col]}
              for lit, col in verts]
        lines.append(json.dumps({"name": name, "vertices": vs}, separators=(",", ":"),
                                allow_nan=False))
    text = '{"cases":[\n' + ",\n".join(lines) + "\n]}\n"
    if path in (None, "-"):
        sys.stdout.write(text)
    else:
        with open(path, "w") as fh:
            fh.write(text)


def main_guard(fn):
    """Run fn(); turn CaseError into a message on stderr and exit status 2."""
    try:
        return fn()
    except CaseError as e:
        sys.stderr.write("error: %s\n" % e)
        sys.exit(EXIT_INVALID)
