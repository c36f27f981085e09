//! Infinite planes.

use super::Ray;
use glam::Vec3A;

/// The plane through `point` with unit `normal`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// A point on the plane.
    pub point: Vec3A,
    /// Its unit normal.
    pub normal: Vec3A,
}

impl Plane {
    /// The `t` in (`t_min`, `t_max`) where the ray meets the plane; `None` if it runs parallel.
    ///
    /// ```
    /// use illum::geometry::{Plane, Ray};
    /// use glam::Vec3A;
    /// let floor = Plane { point: Vec3A::new(0.0, -1.0, 0.0), normal: Vec3A::Y };
    /// let ray = Ray::new(Vec3A::new(0.0, 3.0, 0.0), -Vec3A::Y);
    /// assert_eq!(floor.intersect(&ray, 0.0, f32::INFINITY), Some(4.0));
    /// ```
    #[must_use]
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let denom = self.normal.dot(ray.dir);
        if denom == 0.0 {
            return None;
        }
        let t = (self.point - ray.origin).dot(self.normal) / denom;
        (t > t_min && t < t_max).then_some(t)
    }
}
