//! OpenGL fog.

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
/// assert_eq!(fog.factor(25.0), 0.5); // (40 − 25)/(40 − 10)
/// let fog = Fog { mode: FogMode::Exp { density: 0.5 }, color: Vec3A::ZERO };
/// assert!((fog.factor(2.0) - (-1f32).exp()).abs() < 1e-7); // e^(−0.5·2)
/// let fog = Fog { mode: FogMode::Exp2 { density: 0.5 }, color: Vec3A::ZERO };
/// assert!((fog.factor(4.0) - (-4f32).exp()).abs() < 1e-7); // e^(−(0.5·4)²)
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fog {
    /// The curve.
    pub mode: FogMode,
    /// `GL_FOG_COLOR`.
    pub color: Vec3A,
}

impl Fog {
    /// The fog factor `f` at eye-plane distance `z`, clamped to [0, 1].
    #[must_use]
    #[inline]
    pub fn factor(&self, z: f32) -> f32 {
        let f = match self.mode {
            FogMode::Linear { start, end } => (end - z) / (end - start),
            FogMode::Exp { density } => (-density * z).exp(),
            FogMode::Exp2 { density } => {
                let dz = density * z;
                (-dz * dz).exp()
            }
        };
        clamp_factor(f)
    }

    /// [`Fog::apply`] for many colours: `colors[i] = self.apply(colors[i], z[i])`, the same
    /// bits, with the factors of a run of points computed together (one loop per curve, which
    /// the compiler vectorises for the linear one).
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
        const RUN: usize = 64;
        for (z, colors) in z.chunks(RUN).zip(colors.chunks_mut(RUN)) {
            let mut f = [0.0f32; RUN];
            let f = &mut f[..colors.len()];
            match self.mode {
                FogMode::Linear { start, end } => {
                    for (f, &z) in f.iter_mut().zip(z) {
                        *f = (end - z) / (end - start);
                    }
                }
                FogMode::Exp { density } => {
                    for (f, &z) in f.iter_mut().zip(z) {
                        *f = (-density * z).exp();
                    }
                }
                FogMode::Exp2 { density } => {
                    for (f, &z) in f.iter_mut().zip(z) {
                        let dz = density * z;
                        *f = (-dz * dz).exp();
                    }
                }
            }
            for (c, &f) in colors.iter_mut().zip(f.iter()) {
                let f = clamp_factor(f);
                *c = f * *c + (1.0 - f) * self.color;
            }
        }
    }

    /// The fogged colour `f·C + (1 − f)·C_fog` at eye-plane distance `z`.
    #[must_use]
    #[inline]
    pub fn apply(&self, c: Vec3A, z: f32) -> Vec3A {
        let f = self.factor(z);
        f * c + (1.0 - f) * self.color
    }
}

/// A fog factor clamped to [0, 1], NaN (an undefined curve) taken as 1: no fog.
#[inline(always)]
fn clamp_factor(f: f32) -> f32 {
    if f.is_nan() {
        1.0
    } else {
        f.clamp(0.0, 1.0)
    }
}
