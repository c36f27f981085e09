//! The ambient term `k_a I_a O_d`.

use glam::Vec3A;

/// The lecture's ambient term, per channel: `I = k_a · I_a · O_d`.
///
/// Light that has bounced so often it arrives equally from every direction: the same on every
/// face, independent of the normal and of the viewer, so with this term alone the edges of an
/// object are lost (the lecture's first figure). `k_a` is the ambient reflection coefficient in
/// [0, 1], `i_a` the ambient intensity and `o_d` the object's diffuse colour.
///
/// Source: the lecture, "a) Ambient lighting"; coloured form from "2. Color".
///
/// ```
/// use illum_shading::{ambient, Vec3A};
/// // k_a = 0.1, I_a = 1, O_d = (1, 0.5, 0): I = (0.1, 0.05, 0)
/// let i = ambient(Vec3A::splat(0.1), Vec3A::ONE, Vec3A::new(1.0, 0.5, 0.0));
/// assert_eq!(i, Vec3A::new(0.1, 0.05, 0.0));
/// ```
#[must_use]
#[inline]
pub fn ambient(k_a: Vec3A, i_a: Vec3A, o_d: Vec3A) -> Vec3A {
    k_a * i_a * o_d
}
