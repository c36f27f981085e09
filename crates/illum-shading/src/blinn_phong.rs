//! Blinn's halfway-vector specular term `(N·H)^n`.

use glam::Vec3A;

/// The halfway vector `H = (L + V)/|L + V|`, between the light and the viewer.
///
/// When `L = −V` exactly (the light straight behind the surface as seen by the viewer) the sum
/// is zero and `H` is undefined; this returns the zero vector there, so `N·H = 0` (and with
/// `n = 0`, `0^0 = 1`, as for every other point the light reaches).
///
/// ```
/// use illum_shading::{halfway, Vec3A};
/// let h = halfway(Vec3A::X, Vec3A::Y);
/// let s = std::f32::consts::FRAC_1_SQRT_2;
/// assert!((h - Vec3A::new(s, s, 0.0)).length() < 1e-6);
/// ```
#[must_use]
#[inline]
pub fn halfway(l: Vec3A, v: Vec3A) -> Vec3A {
    (l + v).normalize_or_zero()
}

/// Blinn's specular factor `max(N·H, 0)^n`, and 0 where `N·L ≤ 0`.
///
/// The lecture's "simplified formulation": `N·H` replaces `R·V`. It is not the same number —
/// the angle between `N` and `H` is half the angle between `R` and `V` when all lie in one
/// plane — so the same `n` gives a wider highlight than Phong's (about `4n` matches it).
/// `n = 0` gives 1 wherever the light is in front.
///
/// Source: the lecture ("A simplified formulation considers the halfway vector H"); J. F. Blinn,
/// "Models of light reflection for computer synthesized pictures", SIGGRAPH 1977.
///
/// ```
/// use illum_shading::{blinn_phong, Vec3A};
/// // L at 45° on one side, V at 45° on the other: H = N, N·H = 1.
/// let s = std::f32::consts::FRAC_1_SQRT_2;
/// assert!((blinn_phong(Vec3A::Z, Vec3A::new(-s, 0.0, s), Vec3A::new(s, 0.0, s), 27.0) - 1.0).abs() < 1e-5);
/// // L at 90° (grazing, N·L = 0): no highlight.
/// assert_eq!(blinn_phong(Vec3A::Z, Vec3A::X, Vec3A::Z, 1.0), 0.0);
/// ```
#[must_use]
#[inline]
pub fn blinn_phong(n: Vec3A, l: Vec3A, v: Vec3A, exponent: f32) -> f32 {
    debug_assert!(n.is_normalized() && l.is_normalized() && v.is_normalized());
    if n.dot(l) <= 0.0 {
        return 0.0;
    }
    n.dot(halfway(l, v)).max(0.0).powf(exponent)
}
