//! OpenGL fog.

use crate::depth_cue::fade;
use crate::lanes::Lane;
use glam::Vec3A;

/// How the fog factor falls with distance (OpenGL 1.5 §3.10, `GL_FOG_MODE`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FogMode {
    /// `f = (end − z)/(end − start)`.
    Linear {
        /// `GL_FOG_START`.
        start: f32,
        /// `GL_FOG_END`.
        end: f32,
    },
    /// `f = exp(−density·z)`.
    Exp {
        /// `GL_FOG_DENSITY`.
        density: f32,
    },
    /// `f = exp(−(density·z)²)`.
    Exp2 {
        /// `GL_FOG_DENSITY`.
        density: f32,
    },
}

/// OpenGL fog: `C' = f·C + (1 − f)·C_fog`, with `f` clamped to [0, 1].
///
/// `z` is the eye-plane distance of the fragment (OpenGL's `|z_e|`). Fog blends towards the fog
/// colour like the lecture's depth cue, with the scale given by one of three curves.
///
/// ```
/// use illum_shading::{Fog, FogMode, Vec3A};
/// let fog = Fog { mode: FogMode::Linear { start: 10.0, end: 40.0 }, color: Vec3A::ZERO };
/// assert_eq!(fog.factor(25.0f32), 0.5); // (40 − 25)/(40 − 10)
/// let fog = Fog { mode: FogMode::Exp { density: 0.5 }, color: Vec3A::ZERO };
/// assert!((fog.factor(2.0f32) - (-1f32).exp()).abs() < 1e-7); // e^(−0.5·2)
/// let fog = Fog { mode: FogMode::Exp2 { density: 0.5 }, color: Vec3A::ZERO };
/// assert!((fog.factor(4.0f32) - (-4f32).exp()).abs() < 1e-7); // e^(−(0.5·4)²)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fog {
    /// The curve.
    pub mode: FogMode,
    /// `GL_FOG_COLOR`.
    pub color: Vec3A,
}

impl Fog {
    /// The fog factor `f` at eye-plane distance `z`, clamped to [0, 1] (NaN, an undefined
    /// curve, taken as 1: no fog), for one point (`f32`) or a batch's lanes. The exponential
    /// curves are evaluated lane by lane with `f32::exp`.
    #[must_use]
    #[inline(always)]
    pub fn factor<S: Lane>(&self, z: S) -> S {
        let f = match self.mode {
            FogMode::Linear { start, end } => (S::splat(end) - z) / S::splat(end - start),
            FogMode::Exp { density } => z.map(|z| (-density * z).exp()),
            FogMode::Exp2 { density } => z.map(|z| {
                let dz = density * z;
                (-dz * dz).exp()
            }),
        };
        clamp_factor(f)
    }

    /// [`Fog::apply`] for many colours: `colors[i] = self.apply(colors[i], z[i])`.
    ///
    /// ```
    /// use illum_shading::{Fog, FogMode, Vec3A};
    /// let fog = Fog { mode: FogMode::Linear { start: 10.0, end: 40.0 }, color: Vec3A::ZERO };
    /// let mut c = [Vec3A::ONE, Vec3A::ONE, Vec3A::ONE];
    /// // f = 1 before the start, (40 − 25)/30 = 0.5 halfway, 0 past the end.
    /// fog.apply_all(&[5.0, 25.0, 50.0], &mut c);
    /// assert_eq!(c, [Vec3A::ONE, Vec3A::splat(0.5), Vec3A::ZERO]);
    /// ```
    ///
    /// # Panics
    /// If `z` is shorter than `colors`.
    pub fn apply_all(&self, z: &[f32], colors: &mut [Vec3A]) {
        assert!(z.len() >= colors.len(), "fewer depths than colours");
        for (c, &z) in colors.iter_mut().zip(z) {
            *c = self.apply(*c, z);
        }
    }

    /// The fogged colour `f·C + (1 − f)·C_fog` at eye-plane distance `z`.
    #[must_use]
    #[inline]
    pub fn apply(&self, c: Vec3A, z: f32) -> Vec3A {
        let f = self.factor(z);
        Vec3A::new(
            fade(f, c.x, self.color.x),
            fade(f, c.y, self.color.y),
            fade(f, c.z, self.color.z),
        )
    }
}

/// A fog factor clamped to [0, 1], NaN taken as 1: `f32::clamp(f, 0, 1)` (which keeps a −0)
/// where `f` is a number.
#[inline(always)]
fn clamp_factor<S: Lane>(f: S) -> S {
    let (zero, one) = (S::splat(0.0), S::splat(1.0));
    let t = S::select(f.lt(zero), zero, f);
    let t = S::select(t.gt(one), one, t);
    // t is in [0, 1] unless f was NaN.
    S::select(t.lt(S::splat(2.0)), t, one)
}
