//! MTL materials onto the shading switches: the `illum` models 0–10.

use super::mtl::MtlMaterial;
use illum_shading::{Material, Model, Vec3A};

/// What an MTL material becomes: the material, the shading model its `illum` asks for, and the
/// `illum` number itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MtlShading {
    /// The material in the colour form (`Ka`, `Kd`, `Ks`, `Ns`).
    pub material: Material,
    /// The model for this material (Lambert for `illum 1`, Blinn-Phong for 2–10; `None` for 0,
    /// which is unlit and looks the same under every model).
    pub model: Option<Model>,
    /// Whether the ray-traced terms should be weighted by Fresnel (`illum` 5 and 7).
    pub fresnel: bool,
    /// The `illum` number as given (2 when absent).
    pub illum: u32,
    /// Whether the transparency `k_t` comes from `d` (`illum` 4 and 9, and 6 and 7 without
    /// `Tf`): where a `map_d` scales it ([`Maps::alpha`](crate::texture::Maps::alpha)).
    pub transparent_by_d: bool,
}

/// Map an MTL material onto illum's shading (docs/scene-format.md, "Meshes"):
///
/// | `illum` | meaning in the MTL spec | here |
/// |---|---|---|
/// | 0 | colour on, ambient off | unlit: the colour is `Kd` (as emission), no light terms |
/// | 1 | colour on, ambient on | ambient + Lambert (`Ks` ignored) |
/// | 2 | highlight on | Blinn-Phong with `Ks`, `Ns` |
/// | 3, 8 | reflection on (8: no ray trace) | Blinn-Phong, mirror reflection `k_r = Ks` |
/// | 4, 9 | glass: transparency on (9: no ray trace) | Blinn-Phong, `k_r = Ks`, `k_t = 1 − d` |
/// | 5 | Fresnel reflection | as 3, the reflection weighted by Schlick's Fresnel |
/// | 6 | refraction on | Blinn-Phong, `k_r = Ks`, `k_t = Tf` (or `1 − d` without `Tf`), `η = Ni` |
/// | 7 | refraction + Fresnel | as 6, weighted by Fresnel |
/// | 10 | shadow matte | its local part: ambient + Lambert |
///
/// `Ke` is the emission in every model; absent colours are black except `Kd`, which is 0.8 grey
/// (OpenGL's default diffuse) so a material with no colours is still visible. `Ns` defaults to 0.
/// `Ni` (index of refraction) defaults to 1. The MTL spec gives no Fresnel formula; Schlick is
/// our choice. Models 3–9 need the ray-traced terms; their local part is what renders without them.
///
/// ```
/// use illum::mesh::{mtl::parse_mtl, mtl_material};
/// use illum_shading::{Model, Vec3A};
/// let m = &parse_mtl("m.mtl", "newmtl red\nKd 1 0 0\nKs 0.5\nNs 40\nillum 2\n").unwrap()[0];
/// let s = mtl_material(m);
/// assert_eq!(s.model, Some(Model::BlinnPhong));
/// assert_eq!(s.material.k_d * s.material.o_d, Vec3A::new(1.0, 0.0, 0.0));
/// assert_eq!(s.material.k_s * s.material.o_s, Vec3A::splat(0.5));
/// assert_eq!(s.material.n, 40.0);
/// ```
#[must_use]
pub fn mtl_material(m: &MtlMaterial) -> MtlShading {
    let color =
        |c: Option<[f32; 3]>, default: f32| c.map_or(Vec3A::splat(default), Vec3A::from_array);
    let ka = color(m.ka, 0.0);
    let kd = color(m.kd, 0.8);
    let ks = color(m.ks, 0.0);
    let illum = m.illum.unwrap_or(2);
    let mut material = Material::colors(ka, kd, ks, m.ns.unwrap_or(0.0));
    material.emission = color(m.ke, 0.0);
    material.ior = m.ni.filter(|&n| n > 0.0).unwrap_or(1.0);
    let transmission = Vec3A::splat(1.0 - m.opacity());
    let mut model = Some(Model::BlinnPhong);
    match illum {
        0 => {
            material = Material::colors(Vec3A::ZERO, Vec3A::ZERO, Vec3A::ZERO, 0.0);
            material.emission = kd + color(m.ke, 0.0);
            model = None;
        }
        1 | 10 => {
            material.o_s = Vec3A::ZERO;
            model = Some(Model::Lambert);
        }
        3 | 5 | 8 => material.k_r = ks,
        4 | 9 => {
            material.k_r = ks;
            material.k_t = transmission;
        }
        6 | 7 => {
            material.k_r = ks;
            material.k_t = m.tf.map_or(transmission, Vec3A::from_array);
        }
        _ => {}
    }
    MtlShading {
        material,
        model,
        fresnel: matches!(illum, 5 | 7),
        illum,
        transparent_by_d: match illum {
            4 | 9 => true,
            6 | 7 => m.tf.is_none(),
            _ => false,
        },
    }
}
