#!/usr/bin/env python3
"""Translate an illum scene (TOML) into the POV-Ray 3.7 scene that computes the same image.

    python3 tools/bench/to_pov.py SCENE.toml -o SCENE.pov [--width W] [--height H]
    povray SCENE.ini +OOUT.png      # the .ini is written next to the .pov (size, no AA, gamma 1)

Only what can be translated *exactly* is accepted; anything else stops with exit code 2 and a
message naming the key. Accepted: [image] width/height/background (linear encoding, 1 sample);
perspective and orthographic cameras; shading model "phong" (R.V Phong), viewer "local",
constant specular weight, ambient (I_a), shadows, max_depth; point and directional lights with
an intensity and nothing else; materials ka/kd/ks/n/color/specular_color (white when ks > 0)/
kr/kt (grey)/ior; sphere and plane objects.

How each piece maps, and what POV-Ray 3.7 does (read in its source, backend/render/trace.cpp,
and checked by rendering small scenes with both; images agree within 1/255 except as noted):

* Frame: POV-Ray is left-handed, so every point and vector has its z negated. The camera is
  written as explicit location/direction/right/up vectors (no look_at): POV-Ray's ray is
  direction + x0*right + y0*up with x0 = (i + 0.5)/w - 0.5, y0 = 0.5 - (j + 0.5)/h (pixel
  centres, row 0 at the top), which is illum's mapping with right = 2*hw*r, up = 2*hh*u. The
  orthographic camera moves the origin instead, as illum's. Images come out the same way up.
* Output: POV-Ray's 8-bit PNG with File_Gamma=1.0 is round(255*clamp(I)) as illum's (checked
  with backgrounds at k + 0.4, 0.49, 0.499, 0.4999, 0.5, 0.501, 0.6 steps: it rounds, it does
  not truncate). Colours are single precision inside POV-Ray (and illum computes in f32), so
  a pixel near a rounding boundary may differ by 1/255.
* Ambient: POV-Ray adds pigment * finish.ambient * global ambient_light * opacity, so
  ambient_light = I_a and finish ambient = ka / (1 - kt). `emission` (3.7) is also multiplied by
  the pigment and the opacity: refused unless 0.
* Diffuse: pigment * diffuse * |N.L| * light colour * opacity (brilliance 1, no albedo keyword,
  crand 0): finish diffuse = kd / (1 - kt). No extra factor.
* Phong: phong * (R_eye . L)^phong_size * light colour, where R_eye is the view ray reflected
  about N: R_eye.L = R.V, symmetric. Counted only where R.V > 0, and (a speed-up) not at all
  where phong_size >= 60 and R.V <= 0.0008, which changes nothing at 8 bits. The highlight has
  the light's colour, not multiplied by the pigment or the opacity: = ks * O_s * S * I_p only
  with O_s = 1 (refused otherwise). illum's n = 0 gives S = 1 even where R.V <= 0: refused.
* Light behind the surface: POV-Ray skips a light's diffuse and phong where N.L < 1e-10 (N
  already turned towards the viewer), illum where N.L <= 0: the same at 8 bits.
* Normals: POV-Ray flips the normal when it points along the ray (dot(N, D) > 0), as illum.
* shadows = false: every object gets `no_shadow`. A `shadowless` light would be wrong: POV-Ray
  computes no phong or specular highlight at all from a shadowless (fill) light (checked: the
  highlights vanish, up to 111/255).
* Shadow rays (the one difference that shows): POV-Ray starts them at P itself and ignores
  hits nearer than 1e-3 (SHADOW_TOLERANCE) or within 1e-3 of the light; illum starts them at
  P + eps*N (eps = 1e-4 * max(1, scene extent)) along the L computed at P, and takes hits in
  (0, d - eps). Where a shadow ray grazes a sphere's silhouette one renderer sees the sphere
  and the other does not, and the pixel differs by that light's whole diffuse + phong term.
  On spheres-1000-peer that is 299 pixels (0.23%) at 480x270 and 4924 (0.24%) at 1920x1080;
  re-shading them in Python (double precision) with each renderer's rules reproduces both
  images within 1/255 (all 299; a sample of 308 of the 4924).
* Secondary rays (reflection, refraction): illum starts them at P + eps*N (reflected) or
  P - eps*N (transmitted) and takes hits beyond eps; POV-Ray starts them at P and takes hits
  beyond 1e-4 (MIN_ISECT_DEPTH). The offset moves the refracted ray inside the glass sphere,
  and the glass minifies what lies behind it, so its picture of the sphere field is shifted by
  a fraction of a pixel: on spheres-1000-glass at 480x270, 480 of the 493 differing pixels on
  the glass are explained by this alone (POV-Ray's rules with illum's secondary origins give
  illum's byte), 12 by the shadow rule, 1 by both. With both rules, the Python re-shading
  reproduces every one of the 782 differing pixels (0.60%), and a sample of 312 of the 12462
  (0.60%) at 1920x1080.
* Sphere silhouettes: POV-Ray counts a ray as hitting a sphere only where the squared half
  chord r^2 - |perp|^2 > 1e-10; illum where it is >= 0 (computed in f32). A pixel centre that
  lies exactly on a silhouette (r^2 - d^2 = 0 in exact arithmetic, within 1e-15 in double) is
  a hit for illum and a miss for POV-Ray. The Phong grid puts pixel centres exactly on its
  circles (e.g. (4.2, 0.6) is at (0.8, 0.6) from the centre (5, 0)): 8 pixels at 960x540,
  22 at 1920x1080, none at 480x270, up to 96/255 (illum's edge against the background).
* Transparency: pigment transmit kt (filter 0), interior ior, reflection kr (constant: no
  fresnel, no metallic), conserve_energy off. Shadow rays are multiplied by the transmit value
  at every surface crossed (twice through a sphere) and are not bent: illum's mean k_t rule,
  for grey k_t. POV-Ray continues a shadow ray from each transparent hit with the same 1e-3
  tolerance, illum from eps beyond the surface: the same grazing difference as above.
* Refraction: Snell's law (Heckbert's form) from the exact hit point; POV-Ray entering/leaving
  by its interior stack, illum by the side of the outward normal: the same for one sphere.
  Total internal reflection: POV-Ray adds the reflected colour unfiltered (weight 1) and skips
  the ordinary kr reflection; illum weights the reflection kr + kt. Equal when kr + kt = 1
  (the benchmark glass: 0.1 + 0.9); refused otherwise.
* A transparent surface with ior 1: POV-Ray continues the ray without counting a trace level
  (a "continued" ray), so its depth limit differs from illum's: refused.
* Depth: POV-Ray counts the camera ray as trace level 1 and returns black for a ray past
  max_trace_level; illum traces no secondary ray at depth max_depth. So max_trace_level =
  max_depth + 1 (checked: max_depth 2 with max_trace_level 2 differs by up to 96/255).
* adc_bailout = shading.bailout (both 1/255 by default): each drops a secondary ray whose
  accumulated weight is below it. POV-Ray multiplies each bounce's largest channel, illum takes
  the largest channel of the product of the colours: the same for grey k_r and k_t (coloured
  ones are refused where the bailout is not 0).
* Numbers are written with repr() (exact doubles).
"""
import argparse
import math
import os
import sys
import tomllib


class Refuse(Exception):
    pass


def refuse(msg):
    raise Refuse(msg)


def only_keys(table, allowed, where):
    for k in table:
        if k not in allowed:
            refuse(f"`{where}{k}` is not supported by the POV-Ray exporter")


def num(x, where):
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        refuse(f"`{where}` must be a number")
    return float(x)


def vec3(x, where):
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        return (float(x),) * 3
    if not isinstance(x, list) or len(x) != 3:
        refuse(f"`{where}` must be 3 numbers")
    return tuple(num(c, where) for c in x)


def point3(x, where):
    if not isinstance(x, list) or len(x) != 3:
        refuse(f"`{where}` must be 3 numbers [x, y, z]")
    return tuple(num(c, where) for c in x)


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a, where="vector"):
    n = math.sqrt(dot(a, a))
    if n == 0 or not math.isfinite(n):
        refuse(f"`{where}` has zero length")
    return scale(a, 1.0 / n)


def g(x):
    """A float in full precision (repr round-trips exactly)."""
    if x == 0:
        return "0"
    return repr(float(x))


def pv(a):
    """A vector in POV-Ray's left-handed frame: z negated."""
    return f"<{g(a[0])}, {g(a[1])}, {g(-a[2])}>"


def rgb(c):
    return f"<{g(c[0])}, {g(c[1])}, {g(c[2])}>"


def translate(scene, width=None, height=None):
    only_keys(scene, {"image", "camera", "shading", "light", "material", "object"}, "")

    # --- image
    img = scene.get("image", {})
    only_keys(img, {"width", "height", "background", "encoding", "samples"}, "image.")
    w = int(img.get("width", 512)) if width is None else width
    h = int(img.get("height", 512)) if height is None else height
    if w <= 0 or h <= 0:
        refuse("image size must be positive")
    bg = vec3(img.get("background", 0.0), "image.background")
    if img.get("encoding", "linear") != "linear":
        refuse("`image.encoding` must be \"linear\" (POV-Ray is run with File_Gamma=1.0)")
    if img.get("samples", 1) != 1:
        refuse("`image.samples` must be 1 (POV-Ray's anti-aliasing is adaptive, not an N x N box)")

    # --- camera
    cam = scene.get("camera", {})
    only_keys(cam, {"projection", "eye", "look_at", "up", "fov_y", "height"}, "camera.")
    proj = cam.get("projection", "perspective")
    eye = point3(cam.get("eye", [0, 0, 5]), "camera.eye")
    look = point3(cam.get("look_at", [0, 0, 0]), "camera.look_at")
    up = point3(cam.get("up", [0, 1, 0]), "camera.up")
    f = norm(sub(look, eye), "camera.look_at - camera.eye")
    r = norm(cross(f, up), "camera direction x up")
    u = cross(r, f)
    if proj == "perspective":
        if "height" in cam:
            refuse("`camera.height` applies to an orthographic camera")
        fov = num(cam.get("fov_y", 45), "camera.fov_y")
        if not 0 < fov < 180:
            refuse("`camera.fov_y` must be in (0, 180)")
        hh = math.tan(math.radians(fov) / 2)
        kind = "perspective"
    elif proj == "orthographic":
        if "fov_y" in cam:
            refuse("`camera.fov_y` applies to a perspective camera")
        hh = num(cam.get("height", 2), "camera.height") / 2
        kind = "orthographic"
    else:
        refuse(f"`camera.projection` = {proj!r} is not supported")
    hw = hh * w / h
    # illum: dir = f + sx r + sy u, sx = (2x/w - 1) hw = (x/w - 0.5) * 2hw.
    # POV-Ray: dir = direction + x0 right + y0 up, x0 = x/w - 0.5, y0 = 0.5 - y/h.
    camera = (
        f"camera {{\n  {kind}\n  location {pv(eye)}\n  direction {pv(f)}\n"
        f"  right {pv(scale(r, 2 * hw))}\n  up {pv(scale(u, 2 * hh))}\n}}\n"
    )

    # --- shading
    sh = scene.get("shading", {})
    only_keys(sh, {"model", "ambient", "shadows", "max_depth", "viewer", "specular_weight",
                   "fresnel", "interpolation", "bailout"}, "shading.")
    model = sh.get("model", "phong")
    if model not in ("phong", "lambert", "ambient"):
        refuse(f"`shading.model` = {model!r} is not supported (only \"phong\", \"lambert\", "
               "\"ambient\" translate exactly)")
    if sh.get("viewer", "local") != "local":
        refuse("`shading.viewer` must be \"local\"")
    if sh.get("specular_weight", "constant") != "constant":
        refuse("`shading.specular_weight` must be \"constant\"")
    if sh.get("fresnel", False):
        refuse("`shading.fresnel` must be false (POV-Ray's fresnel is the full Fresnel "
               "equation, not Schlick's)")
    ia = vec3(sh.get("ambient", 1.0), "shading.ambient")
    shadows = sh.get("shadows", False)
    if not isinstance(shadows, bool):
        refuse("`shading.shadows` must be true or false")
    bailout = float(sh.get("bailout", 1 / 255))
    if not 0 <= bailout <= 1:
        refuse("`shading.bailout` must be in [0, 1]")
    max_depth = int(sh.get("max_depth", 5))
    if not 0 <= max_depth <= 255:
        refuse("`shading.max_depth` must be in [0, 255] (POV-Ray's max_trace_level <= 256)")

    # --- lights
    lights = []
    for i, L in enumerate(scene.get("light", [])):
        where = f"light[{i}]."
        kind_l = L.get("kind")
        inten = vec3(L.get("intensity", 1.0), where + "intensity")
        for key in ("diffuse", "specular"):
            if key in L and vec3(L[key], where + key) != inten:
                refuse(f"`{where}{key}` differs from the intensity: POV-Ray lights have one colour")
        if num(max(vec3(L.get("ambient", 0.0), where + "ambient")), where + "ambient") != 0 or \
                min(vec3(L.get("ambient", 0.0), where + "ambient")) != 0:
            refuse(f"`{where}ambient` must be 0 (POV-Ray lights have no ambient term)")
        att = L.get("attenuation", "none")
        if att != "none":
            refuse(f"`{where}attenuation` must be \"none\" (POV-Ray's fade_distance/fade_power "
                   "is 2/(1 + (d/fd)^fp), not these forms)")
        if kind_l == "point":
            only_keys(L, {"kind", "position", "intensity", "diffuse", "specular", "ambient",
                          "attenuation"}, where)
            pos = point3(L.get("position"), where + "position")
            lights.append(f"light_source {{ {pv(pos)} color rgb {rgb(inten)} }}\n")
        elif kind_l == "directional":
            only_keys(L, {"kind", "direction", "intensity", "diffuse", "specular", "ambient",
                          "attenuation"}, where)
            d = norm(point3(L.get("direction"), where + "direction"), where + "direction")
            lights.append(("directional", d, inten))
        else:
            refuse(f"`{where}kind` = {kind_l!r} is not supported (point, directional)")

    # --- materials
    mats = {}
    for name, m in scene.get("material", {}).items():
        where = f"material.{name}."
        only_keys(m, {"ka", "kd", "ks", "n", "color", "specular_color", "kr", "kt", "ior",
                      "emission", "model"}, where)
        if "model" in m and m["model"] != model:
            refuse(f"`{where}model`: per-material models are not supported")
        ka = num(m.get("ka", 0.2), where + "ka")
        kd = num(m.get("kd", 0.8), where + "kd")
        ks = num(m.get("ks", 0.0), where + "ks")
        n = num(m.get("n", 0.0), where + "n")
        od = vec3(m.get("color", 1.0), where + "color")
        os_ = vec3(m.get("specular_color", 1.0), where + "specular_color")
        kr = vec3(m.get("kr", 0.0), where + "kr")
        kt = vec3(m.get("kt", 0.0), where + "kt")
        ior = num(m.get("ior", 1.0), where + "ior")
        if vec3(m.get("emission", 0.0), where + "emission") != (0.0, 0.0, 0.0):
            refuse(f"`{where}emission` must be 0 (POV-Ray's emission is multiplied by the pigment)")
        if model == "ambient":
            kd = ks = 0.0
        elif model == "lambert":
            ks = 0.0
        if ks != 0:
            if n <= 0:
                refuse(f"`{where}n` must be > 0 with ks > 0 (illum's S = 1 for n = 0 where "
                       "N.L > 0; POV-Ray's phong needs R.V > 0)")
            if os_ != (1.0, 1.0, 1.0):
                refuse(f"`{where}specular_color` must be white: POV-Ray's phong highlight has "
                       "the light's colour (metallic only approximates the pigment)")
        if not (kt[0] == kt[1] == kt[2]):
            refuse(f"`{where}kt` must be grey (POV-Ray's transmit is one number)")
        t = kt[0]
        if not 0 <= t <= 1:
            refuse(f"`{where}kt` must be in [0, 1]")
        opacity = 1.0 - t
        if opacity == 0 and (ka != 0 or kd != 0):
            refuse(f"`{where[:-1]}`: with kt = 1 POV-Ray drops ambient and diffuse (opacity 0)")
        fin = []
        fin.append(f"ambient {g(ka / opacity) if ka else 0}")
        fin.append(f"diffuse {g(kd / opacity) if kd else 0}")
        fin.append("brilliance 1")
        fin.append("specular 0")
        if ks != 0:
            fin.append(f"phong {g(ks)} phong_size {g(n)}")
        else:
            fin.append("phong 0")
        if kr != (0.0, 0.0, 0.0):
            if bailout != 0 and not (kr[0] == kr[1] == kr[2]):
                refuse(f"`{where}kr` must be grey where `shading.bailout` is not 0 (the two "
                       "weigh a coloured path differently)")
            if max_depth > 0:
                fin.append(f"reflection {{ rgb {rgb(kr)} }}")
        pig = f"pigment {{ rgbft <{g(od[0])}, {g(od[1])}, {g(od[2])}, 0, {g(t)}> }}"
        tex = f"texture {{ {pig} finish {{ {' '.join(fin)} }} }}"
        if t != 0:
            if ior <= 0:
                refuse(f"`{where}ior` must be > 0")
            if ior == 1 and max_depth > 0:
                refuse(f"`{where}ior` = 1 with kt > 0: POV-Ray passes such a ray straight on "
                       "without counting a trace level, so max_depth would not match")
            if ior != 1 and max_depth > 0 and any(abs(kr[i] + t - 1) > 1e-12 for i in range(3)):
                refuse(f"`{where[:-1]}`: kr + kt must be 1 with ior != 1: under total internal "
                       "reflection POV-Ray weights the reflection 1, illum kr + kt")
            tex += f" interior {{ ior {g(ior)} }}"
        mats[name] = tex

    # --- objects
    objs = []
    extent = max(abs(c) for c in eye)
    for i, o in enumerate(scene.get("object", [])):
        where = f"object[{i}]."
        kind_o = o.get("kind")
        mname = o.get("material")
        if mname is None:
            refuse(f"`{where}material` is required by the exporter (illum's default material "
                   "would have to be written out)")
        if mname not in mats:
            refuse(f"`{where}material` = {mname!r} is not defined")
        ns = "" if shadows else " no_shadow"
        if kind_o == "sphere":
            only_keys(o, {"kind", "center", "radius", "material"}, where)
            c = point3(o.get("center"), where + "center")
            rad = num(o.get("radius"), where + "radius")
            if rad <= 0:
                refuse(f"`{where}radius` must be > 0")
            extent = max(extent, max(abs(x) for x in c) + rad)
            objs.append(f"sphere {{ {pv(c)}, {g(rad)} {mats[mname]}{ns} }}\n")
        elif kind_o == "plane":
            only_keys(o, {"kind", "point", "normal", "material"}, where)
            p = point3(o.get("point"), where + "point")
            nrm = norm(point3(o.get("normal"), where + "normal"), where + "normal")
            extent = max(extent, max(abs(x) for x in p))
            objs.append(f"plane {{ {pv(nrm)}, {g(dot(nrm, p))} {mats[mname]}{ns} }}\n")
        else:
            refuse(f"`{where}kind` = {kind_o!r} is not supported (sphere, plane)")

    # Directional lights: a parallel light placed far away along -direction.
    far = 1e6 * max(1.0, extent)
    out_lights = []
    for L in lights:
        if isinstance(L, tuple):
            _, d, inten = L
            pos = scale(d, -far)
            out_lights.append(f"light_source {{ {pv(pos)} color rgb {rgb(inten)} parallel "
                              f"point_at <0, 0, 0> }}\n")
        else:
            out_lights.append(L)

    head = (
        "// Generated by tools/bench/to_pov.py from an illum scene; do not edit by hand.\n"
        "#version 3.7;\n"
        f"global_settings {{\n  assumed_gamma 1.0\n  ambient_light rgb {rgb(ia)}\n"
        f"  max_trace_level {max_depth + 1}\n  adc_bailout {bailout!r}\n}}\n"
        f"background {{ rgb {rgb(bg)} }}\n"
    )
    pov = head + camera + "".join(out_lights) + "".join(objs)
    ini = (
        f"Width={w}\nHeight={h}\nAntialias=Off\nOutput_File_Type=N\nBits_Per_Color=8\n"
        "File_Gamma=1.0\nDisplay=Off\nPause_When_Done=Off\nVerbose=Off\n"
    )
    return pov, ini


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", help="the .pov to write (default: SCENE with .pov)")
    ap.add_argument("--width", type=int)
    ap.add_argument("--height", type=int)
    a = ap.parse_args()
    try:
        with open(a.scene, "rb") as fh:
            scene = tomllib.load(fh)
        pov, ini = translate(scene, a.width, a.height)
    except Refuse as e:
        print(f"to_pov: {a.scene}: cannot translate exactly: {e}", file=sys.stderr)
        sys.exit(2)
    except (OSError, tomllib.TOMLDecodeError) as e:
        print(f"to_pov: {a.scene}: {e}", file=sys.stderr)
        sys.exit(2)
    out = a.output or os.path.splitext(a.scene)[0] + ".pov"
    with open(out, "w") as fh:
        fh.write(pov)
    ini_path = os.path.splitext(out)[0] + ".ini"
    with open(ini_path, "w") as fh:
        fh.write(f"Input_File_Name={os.path.abspath(out)}\n" + ini)


if __name__ == "__main__":
    main()
