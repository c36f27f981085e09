//! The built-in scene, built in code from the scene format's (docs/scene-format.md) description (not read from
//! `scenes/phong-grid.toml`), so a test comparing the two checks both.

use super::*;
use crate::camera::{Camera, Projection};
use crate::geometry::{Shape, Sphere};
use illum_shading::{Model, Settings};

/// The specular exponents of the lecture's Phong figure, left to right.
pub const PHONG_GRID_N: [f32; 5] = [3.0, 5.0, 10.0, 27.0, 200.0];
/// Its specular coefficients, top to bottom.
pub const PHONG_GRID_KS: [f32; 3] = [0.1, 0.25, 0.5];

pub(super) fn phong_grid() -> Scene {
    let xs = [-5.0, -2.5, 0.0, 2.5, 5.0];
    let ys = [2.5, 0.0, -2.5];
    let mut materials = Vec::new();
    let mut objects = Vec::new();
    for (row, (&y, &k_s)) in ys.iter().zip(&PHONG_GRID_KS).enumerate() {
        for (col, (&x, &n)) in xs.iter().zip(&PHONG_GRID_N).enumerate() {
            materials.push(NamedMaterial {
                name: format!("ks{row}_n{col}"),
                material: Material::lecture(0.1, 0.45, k_s, n, Vec3A::ONE),
                model: None,
                fresnel: false,
                maps: None,
            });
            objects.push(Object {
                shape: Shape::Sphere(Sphere {
                    center: Vec3A::new(x, y, 0.0),
                    radius: 1.0,
                }),
                material: materials.len() - 1,
            });
        }
    }
    Scene {
        image: ImageSettings {
            width: 960,
            height: 540,
            background: Vec3A::ZERO,
            encoding: Encoding::Linear,
            samples: 1,
        },
        camera: Camera {
            projection: Projection::Orthographic { height: 8.0 },
            eye: Vec3A::new(0.0, 0.0, 20.0),
            look_at: Vec3A::ZERO,
            up: Vec3A::Y,
        },
        backend: Backend::Raytrace,
        cull: Cull::None,
        shading: ShadingSettings {
            settings: Settings::new(Model::Phong, Vec3A::ONE),
            viewer: ViewerMode::Local,
            interpolation: Interpolation::Phong,
            shadows: false,
            max_depth: 5,
            bailout: super::DEFAULT_BAILOUT,
            fresnel: false,
            textures: crate::texture::Selection::All,
            texture_filter: crate::texture::Filter::Trilinear,
        },
        atmosphere: None,
        lights: vec![Light::point(Vec3A::new(-20.0, 20.0, 40.0), Vec3A::ONE)],
        materials,
        objects,
        grading: Grading::default(),
        warnings: Vec::new(),
    }
}
