//! Shapes and their intersection with rays.

mod plane;
mod ray;
mod sphere;

pub use plane::Plane;
pub use ray::Ray;
pub use sphere::Sphere;

use glam::Vec3A;

/// A shape that rays can hit.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
}

impl Shape {
    /// The nearest ray parameter `t` in (`t_min`, `t_max`) where `ray` meets the shape.
    #[must_use]
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max),
            Shape::Plane(p) => p.intersect(ray, t_min, t_max),
        }
    }

    /// The outward unit normal at a point `p` on the surface.
    #[must_use]
    #[inline]
    pub fn normal_at(&self, p: Vec3A) -> Vec3A {
        match self {
            Shape::Sphere(s) => s.normal_at(p),
            Shape::Plane(pl) => pl.normal,
        }
    }
}
