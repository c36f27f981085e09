//! Blinn's halfway-vector specular term `(N·H)^n`.

use crate::exponent::Raise;
use crate::lanes::Lane;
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

/// `N·H` from dot products, without forming `H`: `N·H = (N·L + N·V)/|L + V|`, with
/// `|L + V|² = 2 + 2 L·V` for unit `L` and `V`; 0 where `L = −V` (see [`halfway`]).
///
/// Where `L` and `V` are the same for a whole batch (a light at infinity seen by a viewer at
/// infinity, the case where the lecture says Blinn's form saves work) the batched kernel forms
/// `H` once with [`halfway`] and takes `N·H` as a dot product instead; `tests/batch.rs` holds
/// the two forms together.
///
/// ```
/// use illum_shading::{halfway, n_dot_h, Vec3A};
/// let (n, l, v) = (Vec3A::new(0.0, 0.6, 0.8), Vec3A::X, Vec3A::Z);
/// // H = (1, 0, 1)/√2, N·H = 0.8/√2 = 0.565685.
/// assert!((n_dot_h(n.dot(l), n.dot(v), l.dot(v)) - n.dot(halfway(l, v))).abs() < 1e-6);
/// assert!((n_dot_h(n.dot(l), n.dot(v), l.dot(v)) - 0.565_685).abs() < 1e-6);
/// ```
#[must_use]
#[inline(always)]
pub fn n_dot_h<S: Lane>(n_dot_l: S, n_dot_v: S, l_dot_v: S) -> S {
    let (zero, two) = (S::splat(0.0), S::splat(2.0));
    let len = l_dot_v.mul_add(two, two).max(zero).sqrt();
    S::select(len.gt(zero), (n_dot_l + n_dot_v) / len, zero)
}

/// Blinn's specular factor `max(N·H, 0)^n`, and 0 where `N·L ≤ 0`.
///
/// The lecture's "simplified formulation": `N·H` replaces `R·V`. It is not the same number —
/// the angle between `N` and `H` is half the angle between `R` and `V` when all lie in one
/// plane — so the same `n` gives a wider highlight than Phong's (about `4n` matches it).
/// `n = 0` gives 1 wherever the light is in front.
///
/// This is the function the renderer runs: the scalar path and every lane of the batched
/// kernel call it, with `N·H` from [`n_dot_h`] (or a constant `H`).
///
/// Source: the lecture ("A simplified formulation considers the halfway vector H"); J. F. Blinn,
/// "Models of light reflection for computer synthesized pictures", SIGGRAPH 1977.
///
/// ```
/// use illum_shading::{blinn_phong, n_dot_h, Vec3A};
/// // L at 45° on one side, V at 45° on the other: H = N, N·H = 1.
/// let s = std::f32::consts::FRAC_1_SQRT_2;
/// let (n, l, v) = (Vec3A::Z, Vec3A::new(-s, 0.0, s), Vec3A::new(s, 0.0, s));
/// let nh = n_dot_h(n.dot(l), n.dot(v), l.dot(v));
/// assert!((blinn_phong(n.dot(l), nh, &27.0) - 1.0).abs() < 1e-5);
/// // L at 90° (grazing, N·L = 0): no highlight.
/// assert_eq!(blinn_phong(0.0f32, 0.7, &1.0), 0.0);
/// ```
#[must_use]
#[inline(always)]
pub fn blinn_phong<S: Lane>(n_dot_l: S, n_dot_h: S, n: &impl Raise<S>) -> S {
    let zero = S::splat(0.0);
    S::select(n_dot_l.gt(zero), n.raise(n_dot_h.max(zero)), zero)
}
