//! The lecture's atmospheric attenuation (depth cueing).

use glam::Vec3A;

/// Depth cueing: `I' = s0·I + (1 − s0)·I_dc` with
/// `s0 = s_b + (z0 − z_b)(s_f − s_b)/(z_f − z_b)`, `z0` clamped to `[z_f, z_b]`.
///
/// Objects fade into the colour of the "atmosphere" `I_dc` with their distance `z0` from the
/// viewer: at or before the front plane `z_f` the scale is `s_f` (typically 1, no fading), at or
/// beyond the back plane `z_b` it is `s_b` (typically 0, all atmosphere). In between it is
/// linear. `z` here is a *distance* from the viewer, growing away from it.
///
/// Source: the lecture, "3. Atmospheric attenuation"; Foley et al., §16.1.3.
///
/// ```
/// use illum_shading::{DepthCue, Vec3A};
/// let cue = DepthCue { z_front: 10.0, z_back: 40.0, s_front: 1.0, s_back: 0.0, color: Vec3A::splat(0.5) };
/// // z0 = 25 is halfway: s0 = 0 + (25 − 40)(1 − 0)/(10 − 40) = 0.5
/// assert_eq!(cue.s0(25.0), 0.5);
/// // I = 1: I' = 0.5·1 + 0.5·0.5 = 0.75
/// assert_eq!(cue.apply(Vec3A::ONE, 25.0), Vec3A::splat(0.75));
/// // in front of z_f and behind z_b the scale stays at s_f and s_b
/// assert_eq!(cue.s0(2.0), 1.0);
/// assert_eq!(cue.s0(100.0), 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepthCue {
    /// `z_f`: distance of the front plane.
    pub z_front: f32,
    /// `z_b`: distance of the back plane (`z_b ≠ z_f`).
    pub z_back: f32,
    /// `s_f`: the scale at and before the front plane.
    pub s_front: f32,
    /// `s_b`: the scale at and beyond the back plane.
    pub s_back: f32,
    /// `I_dc`: the colour of the atmosphere.
    pub color: Vec3A,
}

impl DepthCue {
    /// The scale `s0` at distance `z0`.
    #[must_use]
    #[inline]
    pub fn s0(&self, z0: f32) -> f32 {
        let (lo, hi) = if self.z_front <= self.z_back {
            (self.z_front, self.z_back)
        } else {
            (self.z_back, self.z_front)
        };
        let z0 = z0.clamp(lo, hi);
        let s0 = self.s_back
            + (z0 - self.z_back) * (self.s_front - self.s_back) / (self.z_front - self.z_back);
        if s0.is_finite() {
            s0
        } else {
            // Scales near the f32 limit overflow the product above; the same interpolation as
            // weights in [0, 1] stays finite.
            let t = (z0 - self.z_back) / (self.z_front - self.z_back);
            self.s_back * (1.0 - t) + self.s_front * t
        }
    }

    /// [`DepthCue::apply`] for many colours: `colors[i] = self.apply(colors[i], z0[i])`.
    ///
    /// ```
    /// use illum_shading::{DepthCue, Vec3A};
    /// let cue = DepthCue { z_front: 10.0, z_back: 40.0, s_front: 1.0, s_back: 0.0, color: Vec3A::ZERO };
    /// let mut c = [Vec3A::ONE, Vec3A::ONE];
    /// // s0 = 0.5 halfway, 0 behind the back plane.
    /// cue.apply_all(&[25.0, 100.0], &mut c);
    /// assert_eq!(c, [Vec3A::splat(0.5), Vec3A::ZERO]);
    /// ```
    ///
    /// # Panics
    /// If `z0` is shorter than `colors`.
    pub fn apply_all(&self, z0: &[f32], colors: &mut [Vec3A]) {
        assert!(z0.len() >= colors.len(), "fewer depths than colours");
        for (c, &z0) in colors.iter_mut().zip(z0) {
            *c = self.apply(*c, z0);
        }
    }

    /// The depth-cued colour `s0·I + (1 − s0)·I_dc` at distance `z0`.
    #[must_use]
    #[inline]
    pub fn apply(&self, i: Vec3A, z0: f32) -> Vec3A {
        let s0 = self.s0(z0);
        s0 * i + (1.0 - s0) * self.color
    }
}
