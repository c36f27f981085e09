//! The scene as the rasterizer sees it: triangles, and planes.

use crate::geometry::{uv_sphere, Shape};
use crate::scene::Scene;
use rayon::prelude::*;
use std::sync::Arc;

/// Latitude bands of a tessellated sphere.
pub const SPHERE_STACKS: u32 = 64;
/// Longitude slices of a tessellated sphere.
pub const SPHERE_SLICES: u32 = 128;

/// The scene the rasterizer draws, and the one its shading rays are cast in.
///
/// * Every **sphere** becomes a [`uv_sphere`] of [`SPHERE_STACKS`] × [`SPHERE_SLICES`]
///   (16,128 triangles) with the sphere's material and its exact vertex normals. A facet then
///   spans at most 2.8° of latitude or longitude: the silhouette of a sphere of radius `r`
///   pixels is off by at most `r (1 − cos(π/128)) ≈ 3·10⁻⁴ r` pixels (0.16 px for a sphere as
///   tall as a 1080p image). As it is a mesh, `shading.interpolation` applies to it: flat
///   shows the facets, as OpenGL would draw a `gluSphere`.
/// * **Planes** stay planes. The rasterizer draws each as the four triangles from the eye's
///   foot point on the plane to the plane's points at infinity (homogeneous `h = 0`), clipped to
///   the view frustum — exactly the visible part of the infinite plane, up to its horizon —
///   and the shading sees the plane itself, so its shadows, reflections and per-pixel shading
///   are the ray caster's. (A finite quad would end short of the horizon and would be shaded
///   as a mesh: once under flat interpolation, at four far-away corners under Gouraud.)
/// * **Meshes** are shared, not copied.
///
/// Ray-casting this scene and rasterizing it give the same image up to silhouettes: that is
/// the cross-backend test.
///
/// ```
/// use illum::raster::raster_scene;
/// use illum::geometry::Shape;
/// let scene = raster_scene(&illum::Scene::phong_grid());
/// assert!(scene.objects.iter().all(|o| matches!(o.shape, Shape::Mesh(_))));
/// ```
#[must_use]
pub fn raster_scene(scene: &Scene) -> Scene {
    let objects = scene
        .objects
        .par_iter()
        .map(|o| {
            let mut o = o.clone();
            if let Shape::Sphere(s) = &o.shape {
                let mesh = uv_sphere(
                    s.center,
                    s.radius,
                    SPHERE_STACKS,
                    SPHERE_SLICES,
                    o.material as u32,
                );
                o.shape = Shape::Mesh(Arc::new(mesh));
            }
            o
        })
        .collect();
    Scene {
        objects,
        ..scene.clone()
    }
}
