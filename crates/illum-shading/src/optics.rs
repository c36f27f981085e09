//! Reflection, refraction by Snell's law, and Schlick's Fresnel approximation.

use glam::Vec3A;

/// The mirror direction of `l` about `n`: `R = 2N(N·L) − L`.
///
/// Both vectors point away from the surface, so `R` does too (for `N·L > 0`). This is the
/// lecture's `R` ("Calculating the vector R"): from `L + R = 2N|R|cos θ` with `|R| = 1`.
///
/// ```
/// use illum_shading::{reflect, Vec3A};
/// let s = std::f32::consts::FRAC_1_SQRT_2;
/// let r = reflect(Vec3A::Z, Vec3A::new(-s, 0.0, s));
/// assert!((r - Vec3A::new(s, 0.0, s)).length() < 1e-6);
/// ```
#[must_use]
#[inline]
pub fn reflect(n: Vec3A, l: Vec3A) -> Vec3A {
    2.0 * n * n.dot(l) - l
}

/// Mirror a travelling direction `d` (pointing *into* the surface) about `n`: `d − 2N(N·d)`.
///
/// This is what a reflected ray does; it equals `reflect(n, −d)`.
///
/// ```
/// use illum_shading::{reflect_dir, Vec3A};
/// let d = Vec3A::new(1.0, -1.0, 0.0).normalize();
/// let r = reflect_dir(d, Vec3A::Y);
/// assert!((r - Vec3A::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
/// ```
#[must_use]
#[inline]
pub fn reflect_dir(d: Vec3A, n: Vec3A) -> Vec3A {
    d - 2.0 * n * n.dot(d)
}

/// Refract the travelling direction `d` through a surface with normal `n` by Snell's law,
/// `η_i sin θ_i = η_t sin θ_t`, where `eta = η_i/η_t`.
///
/// `d` points into the surface and `n` against it (`n·d ≤ 0`, the side `d` comes from); both are
/// unit vectors. The result is the unit transmitted direction, or `None` on total internal
/// reflection (`sin θ_t > 1`, possible only when `eta > 1`). At exactly the critical angle
/// (`sin θ_t = 1`) the transmitted ray grazes the surface and is returned.
///
/// Source: the lecture, "d) Refraction": `sin θ_r = (η_i/η_r) sin θ_i`.
///
/// ```
/// use illum_shading::{refract, Vec3A};
/// // Air to water (η = 1.33) at 45°: sin θ_t = sin 45° / 1.33 = 0.53166
/// let d = Vec3A::new(1.0, -1.0, 0.0).normalize();
/// let t = refract(d, Vec3A::Y, 1.0 / 1.33).unwrap();
/// assert!((t.x - 0.531_66).abs() < 1e-5);
/// // Water to air at 60° is past the critical angle arcsin(1/1.33) = 48.75°: reflected.
/// let d = Vec3A::new(60f32.to_radians().sin(), -60f32.to_radians().cos(), 0.0);
/// assert!(refract(d, Vec3A::Y, 1.33).is_none());
/// ```
#[must_use]
#[inline]
pub fn refract(d: Vec3A, n: Vec3A, eta: f32) -> Option<Vec3A> {
    let cos_i = -n.dot(d);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t > 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let t = (eta * d + (eta * cos_i - cos_t) * n).normalize();
    if t.is_finite() {
        Some(t)
    } else {
        // Only for an η so large (or small) that η² overflows: then a ray that is not head-on
        // was reflected above, and a head-on ray (sin θ_i = 0, where η²·0 is NaN) goes straight
        // on, as Snell's law says for sin θ_i = 0.
        Some(d)
    }
}

/// Reflectance at normal incidence for an interface between indices `eta_i` and `eta_t`:
/// `F0 = ((η_t − η_i)/(η_t + η_i))²`.
///
/// ```
/// use illum_shading::schlick_f0;
/// // glass in air: (0.5 / 2.5)^2 = 0.04
/// assert!((schlick_f0(1.0, 1.5) - 0.04).abs() < 1e-7);
/// ```
#[must_use]
#[inline]
pub fn schlick_f0(eta_i: f32, eta_t: f32) -> f32 {
    let r = (eta_t - eta_i) / (eta_t + eta_i);
    r * r
}

/// Schlick's approximation of the Fresnel reflectance, `F(θ) = F0 + (1 − F0)(1 − cos θ)^5`.
///
/// `cos_theta` is the cosine of the angle of incidence (clamped to [0, 1]). This is the
/// weight the lecture calls `W(θ)` ("Strictly speaking, we should use a function W(θ) instead of
/// K_s"); the MTL spec names Fresnel for illum 5 and 7 but gives no formula, so Schlick is our
/// choice. Source: C. Schlick, "An inexpensive BRDF model for physically-based rendering",
/// Computer Graphics Forum 13(3), 1994.
///
/// ```
/// use illum_shading::schlick;
/// assert!((schlick(1.0, 0.04) - 0.04).abs() < 1e-7); // head-on: F0
/// assert!((schlick(0.0, 0.04) - 1.0).abs() < 1e-7);  // grazing: everything reflects
/// assert!((schlick(0.5, 0.0) - 0.03125).abs() < 1e-7); // (1 − 0.5)^5
/// ```
#[must_use]
#[inline]
pub fn schlick(cos_theta: f32, f0: f32) -> f32 {
    let m = (1.0 - cos_theta.clamp(0.0, 1.0)).max(0.0);
    let m2 = m * m;
    f0 + (1.0 - f0) * m2 * m2 * m
}
