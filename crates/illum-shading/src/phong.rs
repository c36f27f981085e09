//! Phong's specular term `(R·V)^n`.

use crate::exponent::Raise;
use crate::lanes::Lane;

/// `R·V` from dot products, without forming `R`: with `R = 2N(N·L) − L` (the mirror direction
/// of `L`, [`crate::reflect`]), `R·V = 2(N·L)(N·V) − L·V`.
///
/// ```
/// use illum_shading::{r_dot_v, reflect, Vec3A};
/// let s = std::f32::consts::FRAC_1_SQRT_2;
/// let (n, l, v) = (Vec3A::Z, Vec3A::new(-s, 0.0, s), Vec3A::Z);
/// // R = (s, 0, s), so R·V = s = 0.7071, and 2·s·1 − (L·V = s) = s.
/// assert!((r_dot_v(n.dot(l), n.dot(v), l.dot(v)) - reflect(n, l).dot(v)).abs() < 1e-6);
/// ```
#[must_use]
#[inline(always)]
pub fn r_dot_v<S: Lane>(n_dot_l: S, n_dot_v: S, l_dot_v: S) -> S {
    S::splat(2.0) * n_dot_l * n_dot_v - l_dot_v
}

/// Phong's specular factor `max(R·V, 0)^n`, and 0 where `N·L ≤ 0`.
///
/// `R` is the direction of maximum (mirror) reflection of the light; `cos α = R·V` measures how
/// far the viewer is from it. `n` is the surface's specular exponent: about 1 for a dull face,
/// 200 for a polished one (raised as [`crate::Exponent`] says). The highlight is suppressed where
/// the light is behind the surface (`N·L ≤ 0`), where `R` would otherwise point out of the
/// surface and light it from within. `n = 0` gives 1 wherever the light is in front (`x^0 = 1`,
/// including `0^0`).
///
/// This is the function the renderer runs: the scalar path and every lane of the batched
/// kernel call it, with `R·V` from [`r_dot_v`].
///
/// Source: the lecture, "c) Specular Reflection / Phong Model"; B. T. Phong, "Illumination for
/// computer generated pictures", CACM 18(6), 1975.
///
/// ```
/// use illum_shading::{phong, r_dot_v, Vec3A};
/// let s = std::f32::consts::FRAC_1_SQRT_2;
/// let (n, l) = (Vec3A::Z, Vec3A::new(-s, 0.0, s));
/// // V at 45° on the other side of N: V lies exactly along R, so R·V = 1 and 1^27 = 1.
/// let v = Vec3A::new(s, 0.0, s);
/// assert!((phong(n.dot(l), r_dot_v(n.dot(l), n.dot(v), l.dot(v)), &27.0) - 1.0).abs() < 1e-5);
/// // V along N instead: R·V = cos 45° = 0.7071, and 0.7071^2 = 0.5.
/// let v = Vec3A::Z;
/// assert!((phong(n.dot(l), r_dot_v(n.dot(l), n.dot(v), l.dot(v)), &2.0) - 0.5).abs() < 1e-6);
/// // The light behind the surface: no highlight, whatever R·V is.
/// assert_eq!(phong(-0.1f32, 1.0, &2.0), 0.0);
/// ```
#[must_use]
#[inline(always)]
pub fn phong<S: Lane>(n_dot_l: S, r_dot_v: S, n: &impl Raise<S>) -> S {
    let zero = S::splat(0.0);
    S::select(n_dot_l.gt(zero), n.raise(r_dot_v.max(zero)), zero)
}
