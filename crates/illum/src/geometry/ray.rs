//! Rays.

use glam::Vec3A;

/// A ray `origin + t·dir`, `t ≥ 0`, with a unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where it starts.
    pub origin: Vec3A,
    /// Unit direction of travel.
    pub dir: Vec3A,
}

impl Ray {
    /// A ray from `origin` along the unit vector `dir`.
    #[must_use]
    #[inline]
    pub fn new(origin: Vec3A, dir: Vec3A) -> Ray {
        debug_assert!(
            dir.is_normalized(),
            "ray direction {dir} is not a unit vector"
        );
        Ray { origin, dir }
    }

    /// The point at parameter `t`.
    #[must_use]
    #[inline]
    pub fn at(&self, t: f32) -> Vec3A {
        self.origin + t * self.dir
    }
}
