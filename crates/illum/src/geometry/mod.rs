//! Shapes and their intersection with rays.

mod aabb;
mod bvh;
mod mesh;
mod plane;
mod ray;
mod sphere;
mod tessellate;
mod triangle;

pub use aabb::Aabb;
pub use bvh::Bvh;
pub use mesh::{Face, Mesh, MeshHit, MeshTriangle, Transform};
pub use plane::Plane;
pub use ray::Ray;
pub use sphere::Sphere;
pub use tessellate::{displaced_sphere_obj, uv_sphere};
pub use triangle::{RayShear, TriangleHit};

use glam::Vec3A;
use std::sync::Arc;

/// A shape that rays can hit.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
    /// A triangle mesh (shared: several objects may use one).
    Mesh(Arc<Mesh>),
}

/// Where a ray meets a shape: the ray parameter and, for meshes, which triangle where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    /// Ray parameter.
    pub t: f32,
    /// Triangle index (meshes; 0 otherwise).
    pub triangle: u32,
    /// Barycentric weight of the triangle's second vertex.
    pub u: f32,
    /// Barycentric weight of its third vertex.
    pub v: f32,
}

impl Shape {
    /// The nearest hit in (`t_min`, `t_max`).
    #[must_use]
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        let simple = |t: f32| ShapeHit {
            t,
            triangle: 0,
            u: 0.0,
            v: 0.0,
        };
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max).map(simple),
            Shape::Plane(p) => p.intersect(ray, t_min, t_max).map(simple),
            Shape::Mesh(m) => m.intersect(ray, t_min, t_max).map(|h| ShapeHit {
                t: h.t,
                triangle: h.triangle,
                u: h.u,
                v: h.v,
            }),
        }
    }

    /// Whether the shape lies along the ray within (`t_min`, `t_max`).
    #[must_use]
    #[inline(always)]
    pub fn occludes(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max).is_some(),
            Shape::Plane(p) => p.intersect(ray, t_min, t_max).is_some(),
            Shape::Mesh(m) => m.occludes(ray, t_min, t_max),
        }
    }

    /// The outward geometric unit normal at a hit point `p`.
    #[must_use]
    #[inline]
    pub fn normal_at(&self, p: Vec3A, hit: &ShapeHit) -> Vec3A {
        match self {
            Shape::Sphere(s) => s.normal_at(p),
            Shape::Plane(pl) => pl.normal,
            Shape::Mesh(m) => m.face_normals[hit.triangle as usize],
        }
    }

    /// The shape's bounding box; `None` for an unbounded plane.
    #[must_use]
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(s) => Some(Aabb {
                min: s.center - Vec3A::splat(s.radius),
                max: s.center + Vec3A::splat(s.radius),
            }),
            Shape::Plane(_) => None,
            Shape::Mesh(m) => Some(m.bounds),
        }
    }

    /// A bound on how far the shape reaches from the origin (for epsilon scaling); planes count
    /// by their anchor point.
    #[must_use]
    pub fn extent(&self) -> f32 {
        match self {
            Shape::Sphere(s) => s.center.abs().max_element() + s.radius,
            Shape::Plane(p) => p.point.abs().max_element(),
            Shape::Mesh(m) => m.bounds.min.abs().max(m.bounds.max.abs()).max_element(),
        }
    }
}
