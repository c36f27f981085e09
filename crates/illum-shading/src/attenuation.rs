//! Attenuation of a light with distance.

use crate::lanes::Lane;

/// Denominators below this are taken as this, so that a point exactly at a light (d = 0 with
/// `d0 = 0` or `kc = 0`) gets a large finite factor instead of infinity.
pub const MIN_DENOMINATOR: f32 = 1e-6;

/// How a light's contribution falls off with the distance `d` from the shaded point to the light.
///
/// Which terms it scales: a light's diffuse and specular contributions (the lecture) and that
/// light's own ambient (OpenGL: "all contributions of the light source GL_LIGHT0 will be
/// attenuated, ie, specular, diffuse and even the ambient!"), never the global ambient
/// `k_a I_a O_d`. With a light ambient of 0 (the default) the lecture's forms hold exactly.
/// Directional lights are never attenuated.
///
/// Every denominator is clamped below at [`MIN_DENOMINATOR`] (1e-6), so a point exactly at a
/// light gets a factor of 10⁶ instead of infinity; for the inverse-square law that flattens the
/// curve only below d ≈ 10⁻³.
///
/// ```
/// use illum_shading::Attenuation;
/// assert_eq!(Attenuation::None.factor(10.0f32), 1.0);
/// assert_eq!(Attenuation::Elementary { d0: 1.0 }.factor(3.0f32), 0.25);          // 1/(3 + 1)
/// let f_att = Attenuation::Clamped { kc: 1.0, kl: 0.5, kq: 0.25 };
/// assert_eq!(f_att.factor(2.0f32), 1.0 / 3.0);                                    // 1/(1 + 1 + 1)
/// assert_eq!(Attenuation::Clamped { kc: 0.5, kl: 0.0, kq: 0.0 }.factor(2.0f32), 1.0); // min(1, 2)
/// assert_eq!(Attenuation::OpenGl { kc: 0.5, kl: 0.0, kq: 0.0 }.factor(2.0f32), 2.0);  // no clamp
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Attenuation {
    /// No attenuation: the factor is 1 at every distance.
    None,
    /// The lecture's elementary model, `1/(d + d0)`: "I = k_d I_p cos θ / (d + d0)".
    /// `d0 ≥ 0` keeps near objects from blowing up. Not clamped, as the lecture writes it.
    Elementary {
        /// The distance offset `d0`.
        d0: f32,
    },
    /// The lecture's improved model (Foley et al.), `f_att = min(1, 1/(k_c + k_l d + k_q d²))`.
    Clamped {
        /// Constant coefficient `k_c` (the book's `c1`).
        kc: f32,
        /// Linear coefficient `k_l` (`c2`).
        kl: f32,
        /// Quadratic coefficient `k_q` (`c3`).
        kq: f32,
    },
    /// OpenGL's `1/(k_c + k_l d + k_q d²)` without the `min(1, ·)` clamp (OpenGL 1.5 §2.14.1).
    /// The physical inverse-square law is `{ kc: 0, kl: 0, kq: 1 }`.
    OpenGl {
        /// `GL_CONSTANT_ATTENUATION`.
        kc: f32,
        /// `GL_LINEAR_ATTENUATION`.
        kl: f32,
        /// `GL_QUADRATIC_ATTENUATION`.
        kq: f32,
    },
}

impl Attenuation {
    /// The attenuation factor at distance `d ≥ 0`, for one point (`f32`) or a batch's lanes:
    /// the function the scalar path and every lane of the batched kernel call.
    #[must_use]
    #[inline(always)]
    pub fn factor<S: Lane>(&self, d: S) -> S {
        let (one, min) = (S::splat(1.0), S::splat(MIN_DENOMINATOR));
        match *self {
            Attenuation::None => one,
            Attenuation::Elementary { d0 } => one / (d + S::splat(d0)).max(min),
            Attenuation::Clamped { kc, kl, kq } => {
                (one / quadratic(kc, kl, kq, d).max(min)).min(one)
            }
            Attenuation::OpenGl { kc, kl, kq } => one / quadratic(kc, kl, kq, d).max(min),
        }
    }
}

/// `k_c + k_l d + k_q d²`, summed left to right.
#[inline(always)]
fn quadratic<S: Lane>(kc: f32, kl: f32, kq: f32, d: S) -> S {
    S::splat(kc) + S::splat(kl) * d + S::splat(kq) * d * d
}
