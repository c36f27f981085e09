//! The lecture's atmospheric attenuation (depth cueing).

use crate::lanes::Lane;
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
/// assert_eq!(cue.s0(25.0f32), 0.5);
/// // I = 1: I' = 0.5·1 + 0.5·0.5 = 0.75
/// assert_eq!(cue.apply(Vec3A::ONE, 25.0), Vec3A::splat(0.75));
/// // in front of z_f and behind z_b the scale stays at s_f and s_b
/// assert_eq!(cue.s0(2.0f32), 1.0);
/// assert_eq!(cue.s0(100.0f32), 0.0);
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
    /// The scale `s0` at distance `z0`, for one point (`f32`) or a batch's lanes.
    #[must_use]
    #[inline(always)]
    pub fn s0<S: Lane>(&self, z0: S) -> S {
        let (lo, hi) = if self.z_front <= self.z_back {
            (self.z_front, self.z_back)
        } else {
            (self.z_back, self.z_front)
        };
        // f32::clamp(z0, lo, hi), NaN kept.
        let z0 = S::select(z0.lt(S::splat(lo)), S::splat(lo), z0);
        let z0 = S::select(z0.gt(S::splat(hi)), S::splat(hi), z0);
        let (z_f, z_b) = (S::splat(self.z_front), S::splat(self.z_back));
        let (s_f, s_b) = (S::splat(self.s_front), S::splat(self.s_back));
        let s0 = s_b + (z0 - z_b) * (s_f - s_b) / (z_f - z_b);
        // Scales near the f32 limit overflow the product above; the same interpolation as
        // weights in [0, 1] stays finite.
        let t = (z0 - z_b) / (z_f - z_b);
        let weighted = s_b * (S::splat(1.0) - t) + s_f * t;
        let finite = s0.lt(S::splat(f32::INFINITY)) & s0.gt(S::splat(f32::NEG_INFINITY));
        S::select(finite, s0, weighted)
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
        Vec3A::new(
            fade(s0, i.x, self.color.x),
            fade(s0, i.y, self.color.y),
            fade(s0, i.z, self.color.z),
        )
    }
}

/// The atmosphere's blend of one channel, `s·I + (1 − s)·C`: what remains of the colour `I`
/// at scale `s`, and the atmosphere's colour `C` in the rest. The depth cue's `s0` and fog's
/// `f` both fade this way.
///
/// ```
/// use illum_shading::fade;
/// assert_eq!(fade(0.25f32, 1.0, 0.5), 0.625); // 0.25·1 + 0.75·0.5
/// ```
#[must_use]
#[inline(always)]
pub fn fade<S: Lane>(s: S, i: S, c: f32) -> S {
    s * i + (S::splat(1.0) - s) * S::splat(c)
}
