//! Spheres.

use super::Ray;
use glam::Vec3A;

/// A sphere with a centre and a radius > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3A,
    /// Radius.
    pub radius: f32,
}

impl Sphere {
    /// The nearest `t` in (`t_min`, `t_max`) where the ray meets the sphere.
    ///
    /// Solves `|o + t d − c|² = r²` for unit `d`. The discriminant is computed as
    /// `r² − |f − (f·d)d|²` with `f = o − c` (the squared distance from the centre to the line),
    /// which stays accurate when the sphere is small and far away, and the smaller root as
    /// `c/q` to avoid cancellation (Haines et al., *Ray Tracing Gems*, ch. 7). A ray exactly
    /// tangent to the sphere (discriminant 0) misses it, as in POV-Ray: it touches a single point,
    /// and counting it made an orthographic pixel centre on a silhouette depend on whether a
    /// bounding box's slab test (which meets the same tangent as 0·∞) let the ray through.
    ///
    /// ```
    /// use illum::geometry::{Ray, Sphere};
    /// use glam::Vec3A;
    /// let s = Sphere { center: Vec3A::ZERO, radius: 1.0 };
    /// let ray = Ray::new(Vec3A::new(0.0, 0.0, 5.0), -Vec3A::Z);
    /// assert_eq!(s.intersect(&ray, 0.0, f32::INFINITY), Some(4.0));
    /// ```
    #[must_use]
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
        let f = ray.origin - self.center;
        let b = -f.dot(ray.dir);
        let perp = f + b * ray.dir;
        let r2 = self.radius * self.radius;
        let disc = r2 - perp.length_squared();
        if disc <= 0.0 {
            return None;
        }
        let c = f.length_squared() - r2;
        let q = b + b.signum() * disc.sqrt();
        let (t0, t1) = if q == 0.0 {
            (0.0, 0.0)
        } else {
            let (a, b) = (c / q, q);
            if a < b {
                (a, b)
            } else {
                (b, a)
            }
        };
        if t0 > t_min && t0 < t_max {
            Some(t0)
        } else if t1 > t_min && t1 < t_max {
            Some(t1)
        } else {
            None
        }
    }

    /// The outward unit normal at `p`: `(p − c)/r`, which is unit for a point on the surface
    /// (to rounding, and then returned as it is, to the bit). A hit point that rounding left
    /// far off the surface (coordinates of 10^11 against a radius of 0.2, say) gives a longer
    /// vector, which is normalised so that the directions made from it are unit too.
    ///
    /// ```
    /// use glam::Vec3A;
    /// use illum::geometry::Sphere;
    /// let s = Sphere { center: Vec3A::new(1.0, 0.0, 0.0), radius: 2.0 };
    /// assert_eq!(s.normal_at(Vec3A::new(1.0, 2.0, 0.0)), Vec3A::Y); // on the surface: (0, 2, 0)/2
    /// assert_eq!(s.normal_at(Vec3A::new(1.0, 0.0, 8.0)), Vec3A::Z); // off it: (0, 0, 8)/2 = 4·z
    /// ```
    #[must_use]
    #[inline]
    pub fn normal_at(&self, p: Vec3A) -> Vec3A {
        let n = (p - self.center) / self.radius;
        if n.is_normalized() {
            n
        } else {
            n.normalize_or_zero()
        }
    }
}
