//! Lambert's law of diffuse reflection.

use crate::lanes::Lane;

/// The diffuse factor `max(N·L, 0)` of Lambert's law, `cos θ` for the angle of incidence θ.
///
/// The reflected intensity depends on the angle of illumination only, not on the viewer:
/// `I = k_d I_p cos θ` (times the attenuation). A light behind the surface (`N·L < 0`)
/// contributes nothing, hence the clamp at 0. `n_dot_l` is `N·L` for unit `N` and `L`, `L`
/// pointing from the surface towards the light; one point (`f32`) or a batch's lanes.
///
/// This is the function the renderer runs: the scalar path and every lane of the batched
/// kernel call it.
///
/// Source: the lecture, "b) Diffuse Reflection"; J. H. Lambert, *Photometria* (1760).
///
/// ```
/// use illum_shading::{lambert, Vec3A};
/// // light at 60° from the normal: cos 60° = 0.5
/// let l = Vec3A::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
/// assert!((lambert(Vec3A::Z.dot(l)) - 0.5).abs() < 1e-6);
/// // light behind the surface: nothing
/// assert_eq!(lambert(Vec3A::Z.dot(-l)), 0.0);
/// ```
#[must_use]
#[inline(always)]
pub fn lambert<S: Lane>(n_dot_l: S) -> S {
    n_dot_l.max(S::splat(0.0))
}
