//! Surface materials in the lecture's notation and in the OpenGL / MTL colour notation.

use glam::Vec3A;

/// How a surface reflects light.
///
/// The lecture writes each term as a scalar coefficient times a colour — `k_a O_d`, `k_d O_d`,
/// `k_s O_s` — and notes that the coefficients "can be decomposed into color components", so
/// here every coefficient is per channel. The two notations map onto it as follows:
///
/// | notation | `k_a` | `k_d` | `k_s` | `o_d` | `o_s` |
/// |---|---|---|---|---|---|
/// | lecture ([`Material::lecture`]) | `ka` (grey) | `kd` (grey) | `ks` (grey) | colour | specular colour |
/// | OpenGL / MTL ([`Material::colors`]) | `Ka` | `Kd` | 1 | 1 | `Ks` |
///
/// Either way the products `k_a O_d`, `k_d O_d` and `k_s O_s` are what the equation uses. In the
/// colour form the specular colour lives in `o_s` so that a Fresnel weight `W(θ)`, which replaces
/// `k_s`, keeps the colour of `Ks`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Ambient reflection coefficient `k_a`, per channel, usually in [0, 1].
    pub k_a: Vec3A,
    /// Diffuse reflection coefficient `k_d`.
    pub k_d: Vec3A,
    /// Specular reflection coefficient `k_s`.
    pub k_s: Vec3A,
    /// The diffuse colour `O_d` (scales the ambient and diffuse terms).
    pub o_d: Vec3A,
    /// The specular colour `O_s`.
    pub o_s: Vec3A,
    /// The specular exponent `n` (OpenGL's shininess, MTL's `Ns`), ≥ 0.
    pub n: f32,
    /// Emitted light `E`, added unlit.
    pub emission: Vec3A,
    /// Mirror reflection weight `k_r` (ray-traced term).
    pub k_r: Vec3A,
    /// Transmission weight `k_t` (ray-traced term).
    pub k_t: Vec3A,
    /// Index of refraction `η` of the material (1 = air).
    pub ior: f32,
}

impl Default for Material {
    /// OpenGL's default material: `k_a = 0.2`, `k_d = 0.8`, `k_s = 0`, `n = 0`, white.
    fn default() -> Material {
        Material::lecture(0.2, 0.8, 0.0, 0.0, Vec3A::ONE)
    }
}

impl Material {
    /// The lecture's form: scalar `k_a`, `k_d`, `k_s`, exponent `n`, diffuse colour `O_d`, and a
    /// white specular colour `O_s` (set `o_s` afterwards for another).
    ///
    /// ```
    /// use illum_shading::{Material, Vec3A};
    /// let m = Material::lecture(0.1, 0.45, 0.5, 27.0, Vec3A::new(1.0, 0.0, 0.0));
    /// assert_eq!(m.k_d * m.o_d, Vec3A::new(0.45, 0.0, 0.0));
    /// ```
    #[must_use]
    pub fn lecture(k_a: f32, k_d: f32, k_s: f32, n: f32, o_d: Vec3A) -> Material {
        Material {
            k_a: Vec3A::splat(k_a),
            k_d: Vec3A::splat(k_d),
            k_s: Vec3A::splat(k_s),
            o_d,
            o_s: Vec3A::ONE,
            n,
            emission: Vec3A::ZERO,
            k_r: Vec3A::ZERO,
            k_t: Vec3A::ZERO,
            ior: 1.0,
        }
    }

    /// The OpenGL / MTL colour form: `Ka`, `Kd`, `Ks` colours and exponent `Ns`.
    ///
    /// ```
    /// use illum_shading::{Material, Vec3A};
    /// let m = Material::colors(Vec3A::splat(0.1), Vec3A::splat(0.45), Vec3A::splat(0.5), 27.0);
    /// assert_eq!(m.k_s * m.o_s, Vec3A::splat(0.5));
    /// assert_eq!(m.k_a * m.o_d, Vec3A::splat(0.1));
    /// ```
    #[must_use]
    pub fn colors(ka: Vec3A, kd: Vec3A, ks: Vec3A, ns: f32) -> Material {
        Material {
            k_a: ka,
            k_d: kd,
            k_s: Vec3A::ONE,
            o_d: Vec3A::ONE,
            o_s: ks,
            n: ns,
            emission: Vec3A::ZERO,
            k_r: Vec3A::ZERO,
            k_t: Vec3A::ZERO,
            ior: 1.0,
        }
    }
}
