//! Phong's specular term `(R·V)^n`.

use crate::optics::reflect;
use glam::Vec3A;

/// Phong's specular factor `max(R·V, 0)^n` with `R = 2N(N·L) − L`, and 0 where `N·L ≤ 0`.
///
/// `R` is the direction of maximum (mirror) reflection of the light; `cos α = R·V` measures how
/// far the viewer is from it. `n` is the surface's specular exponent: about 1 for a dull face,
/// 200 for a polished one. The highlight is suppressed where the light is behind the surface
/// (`N·L ≤ 0`), where `R` would otherwise point out of the surface and light it from within.
/// `n = 0` gives 1 wherever the light is in front (`x^0 = 1`, including `0^0`).
///
/// Source: the lecture, "c) Specular Reflection / Phong Model"; B. T. Phong, "Illumination for
/// computer generated pictures", CACM 18(6), 1975.
///
/// ```
/// use illum_shading::{phong, Vec3A};
/// // L at 45° on one side, V at 45° on the other: V lies exactly along R, so R·V = 1.
/// let s = std::f32::consts::FRAC_1_SQRT_2;
/// let l = Vec3A::new(-s, 0.0, s);
/// let v = Vec3A::new(s, 0.0, s);
/// assert!((phong(Vec3A::Z, l, v, 27.0) - 1.0).abs() < 1e-5);
/// // V along N instead: R·V = cos 45° = 0.7071, and 0.7071^2 = 0.5
/// assert!((phong(Vec3A::Z, l, Vec3A::Z, 2.0) - 0.5).abs() < 1e-6);
/// ```
#[must_use]
#[inline]
pub fn phong(n: Vec3A, l: Vec3A, v: Vec3A, exponent: f32) -> f32 {
    debug_assert!(n.is_normalized() && l.is_normalized() && v.is_normalized());
    if n.dot(l) <= 0.0 {
        return 0.0;
    }
    let r = reflect(n, l);
    r.dot(v).max(0.0).powf(exponent)
}
