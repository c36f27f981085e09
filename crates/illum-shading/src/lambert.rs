//! Lambert's law of diffuse reflection.

use glam::Vec3A;

/// The diffuse factor `max(N·L, 0)` of Lambert's law, `cos θ` for the angle of incidence θ.
///
/// The reflected intensity depends on the angle of illumination only, not on the viewer:
/// `I = k_d I_p cos θ` (times the attenuation). A light behind the surface (`N·L < 0`)
/// contributes nothing, hence the clamp at 0.
///
/// `n` and `l` are unit vectors, `l` pointing from the surface towards the light.
///
/// Source: the lecture, "b) Diffuse Reflection"; J. H. Lambert, *Photometria* (1760).
///
/// ```
/// use illum_shading::{lambert, Vec3A};
/// // light at 60° from the normal: cos 60° = 0.5
/// let l = Vec3A::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
/// assert!((lambert(Vec3A::Z, l) - 0.5).abs() < 1e-6);
/// // light behind the surface: nothing
/// assert_eq!(lambert(Vec3A::Z, -l), 0.0);
/// ```
#[must_use]
#[inline]
pub fn lambert(n: Vec3A, l: Vec3A) -> f32 {
    debug_assert!(n.is_normalized() && l.is_normalized());
    n.dot(l).max(0.0)
}
