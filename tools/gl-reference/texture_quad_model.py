#!/usr/bin/env python3
"""A NumPy model of the texture-quad fixture: each pixel's ray is hit with the plane in
illum's camera model, and the texture is sampled trilinearly (LINEAR_MIPMAP_LINEAR over the
fixture's mip chain) at a level of detail chosen one of three ways. It writes a PNG to compare
with gl.png (texture_quad_compare.py), to tell how much of a difference is the LOD rule.

    python3 tools/gl-reference/texture_quad_model.py --lod llvmpipe -o model.png

--lod:
  llvmpipe  what Mesa 22.3's llvmpipe does by default (gallivm lp_build_lod_selector with
            GALLIVM_PERF unset): per aligned 2x2 pixel quad, the derivatives are the forward
            differences of (s, t) in texels from the quad's first pixel to its right and lower
            neighbours (--quad-origin says which pixel is first), shared by the 4 pixels;
            rho^2 = max(ds_x^2 + dt_x^2, ds_y^2 + dt_y^2); lambda = 0.5 * fast_log2(rho^2),
            fast_log2(m 2^e) = e + m - 1 for m in [1, 2) (piecewise linear in the mantissa,
            exact at powers of two, up to 0.086 low between them, so lambda up to 0.043 low).
  spec      the GL spec's own: per pixel, analytic derivatives (the Jacobian of (s, t) at the
            pixel centre), rho = max(|d/dx|, |d/dy|), lambda = log2(rho).
  cone      an isotropic footprint: the ray cone's width at the hit, t * 2 tan(fov_y/2)/height
            (t the ray's length), in texels on the surface without the 1/cos(theta) stretch:
            lambda = log2(width * texels per unit). It equals the minor axis of the pixel's
            footprint, so it stays sharp (and aliases) where GL blurs.
  cone-cos  the same width divided by |cos theta| (theta between ray and normal), the usual
            ray-cone LOD (Akenine-Moeller et al. 2019): close to the footprint's major axis.

Level k is level k-1's 2x2 box average, stored as 8-bit (see texture_quad.py). Bilinear and
mip weights are exact floats here; llvmpipe's 8-bit AoS sampler quantizes them to 1/256, so
expect +-1 from that alone.
"""

import argparse
import math
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
import texture_quad as tq  # noqa: E402


def rays(x, y):
    """Hit of the rays through image positions (x, y) (pixel units, y down) with y = 0:
    (u, v, t, cos_theta) with t the length along the unit ray."""
    eye = np.asarray(tq.EYE, np.float64)
    f = tq._normalize(np.asarray(tq.LOOK_AT) - eye)
    r = tq._normalize(np.cross(f, tq.UP))
    u = np.cross(r, f)
    hh = math.tan(math.radians(tq.FOV_Y) / 2)
    hw = hh * tq.WIDTH / tq.HEIGHT
    sx = (2 * x / tq.WIDTH - 1) * hw
    sy = (1 - 2 * y / tq.HEIGHT) * hh
    d = f[None, None, :] + sx[..., None] * r + sy[..., None] * u
    dn = d / np.linalg.norm(d, axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -eye[1] / dn[..., 1]
    p = eye + t[..., None] * dn
    hit = (dn[..., 1] < 0) & (p[..., 0] >= -tq.X) & (p[..., 0] <= tq.X) & \
          (p[..., 2] >= tq.ZFAR) & (p[..., 2] <= tq.ZNEAR)
    return p[..., 0] / tq.REPEAT, -p[..., 2] / tq.REPEAT, t, np.abs(dn[..., 1]), hit


def fast_log2(x):
    m, e = np.frexp(x)          # x = m 2^e, m in [0.5, 1)
    return (e - 1) + (2 * m - 1)


def bilinear(level, s, t):
    """GL_LINEAR on one level with GL_REPEAT; s, t in [0, 1) units; level in GL row order."""
    n_t, n_s = level.shape[:2]
    x, y = s * n_s - 0.5, t * n_t - 0.5
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = (x - x0)[..., None], (y - y0)[..., None]
    x0, y0 = x0.astype(np.int64), y0.astype(np.int64)
    x1, y1 = (x0 + 1) % n_s, (y0 + 1) % n_t
    x0, y0 = x0 % n_s, y0 % n_t
    L = level.astype(np.float64) / 255.0
    return ((1 - fx) * (1 - fy) * L[y0, x0] + fx * (1 - fy) * L[y0, x1]
            + (1 - fx) * fy * L[y1, x0] + fx * fy * L[y1, x1])


def render(lod_rule, quad_origin="top"):
    H, W = tq.HEIGHT, tq.WIDTH
    jj, ii = np.meshgrid(np.arange(H, dtype=np.float64), np.arange(W, dtype=np.float64),
                         indexing="ij")
    u, v, t, cos, hit = rays(ii + 0.5, jj + 0.5)
    tex = tq.TEX
    if lod_rule == "llvmpipe":
        # the quad's first pixel: column even, row even (top) or odd (bottom) in image rows
        qi = ii - ii % 2
        qj = jj - jj % 2 if quad_origin == "top" else jj - jj % 2 + 1
        dy_sign = 1.0 if quad_origin == "top" else -1.0
        u0, v0, *_ = rays(qi + 0.5, qj + 0.5)
        ux, vx, *_ = rays(qi + 1.5, qj + 0.5)
        uy, vy, *_ = rays(qi + 0.5, qj + 0.5 + dy_sign)
        rho2 = np.maximum(((ux - u0) * tex) ** 2 + ((vx - v0) * tex) ** 2,
                          ((uy - u0) * tex) ** 2 + ((vy - v0) * tex) ** 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = 0.5 * fast_log2(rho2)
    elif lod_rule == "spec":
        e = 1e-3
        ux, vx, *_ = rays(ii + 0.5 + e, jj + 0.5)
        uy, vy, *_ = rays(ii + 0.5, jj + 0.5 + e)
        rx = np.hypot((ux - u) * tex / e, (vx - v) * tex / e)
        ry = np.hypot((uy - u) * tex / e, (vy - v) * tex / e)
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.log2(np.maximum(rx, ry))
    else:
        pix = 2 * math.tan(math.radians(tq.FOV_Y) / 2) / H   # spread per unit length
        width = t * pix * tex / tq.REPEAT                     # texels
        if lod_rule == "cone-cos":
            width = width / cos
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.log2(width)
    lam = np.where(np.isfinite(lam), lam, 0.0)
    levels = [lv[::-1] for lv in tq.mip_chain(tq.checker())]   # GL row order (t = 0 first)
    last = len(levels) - 1
    s_, t_ = u % 1.0, v % 1.0
    out = np.zeros((H, W, 3))
    mag = lam <= 0
    lo = np.clip(np.floor(lam), 0, last).astype(int)
    frac = np.where((lam > 0) & (np.floor(lam) < last), lam - np.floor(lam), 0.0)
    out[mag] = bilinear(levels[0], s_[mag], t_[mag])
    for k in range(last + 1):
        m = (~mag) & (lo == k)
        if not m.any():
            continue
        a = bilinear(levels[k], s_[m], t_[m])
        b = bilinear(levels[min(k + 1, last)], s_[m], t_[m])
        out[m] = a + frac[m][:, None] * (b - a)
    img = np.floor(np.clip(out, 0, 1) * 255 + 0.5).astype(np.uint8)
    bg = np.array([int(math.floor(255 * c + 0.5)) for c in tq.BACKGROUND], np.uint8)
    img[~hit] = bg
    return img, np.where(hit, lam, np.nan)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--lod", choices=["llvmpipe", "spec", "cone", "cone-cos"],
                    default="llvmpipe")
    ap.add_argument("--quad-origin", choices=["top", "bottom"], default="top",
                    help="llvmpipe: which row of a 2x2 quad its derivatives are taken at "
                         "(on this fixture both give the same bytes)")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--lod-table", action="store_true",
                    help="print the LOD at the centre column for every 4th covered row")
    args = ap.parse_args()
    img, lam = render(args.lod, args.quad_origin)
    tq.write_png(args.output, img)
    if args.lod_table:
        c = tq.WIDTH // 2
        for j in range(tq.HEIGHT):
            if np.isfinite(lam[j, c]) and (j % 4 == 0):
                print("row %3d  lambda %6.2f" % (j, lam[j, c]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
