//! Watertight ray–triangle intersection.

use super::Ray;
use glam::Vec3A;

/// Where a ray meets a triangle: the ray parameter and the barycentric weights of the second
/// and third vertices (`P = (1 − u − v)·a + u·b + v·c`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Weight of vertex `b`.
    pub u: f32,
    /// Weight of vertex `c`.
    pub v: f32,
}

/// What a ray precomputes once for all its triangle tests: the permutation that makes its
/// largest direction component z, and the shear that maps its direction to +z (Woop, Benthin
/// and Wald, "Watertight ray/triangle intersection", JCGT 2(1), 2013).
#[derive(Clone, Copy, Debug)]
pub struct RayShear {
    origin: Vec3A,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f32,
    sy: f32,
    sz: f32,
}

impl RayShear {
    /// The shear for `ray`.
    #[must_use]
    #[inline]
    pub fn new(ray: &Ray) -> RayShear {
        let d = ray.dir;
        let a = d.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        RayShear {
            origin: ray.origin,
            kx,
            ky,
            kz,
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            sz: 1.0 / d[kz],
        }
    }

    /// Intersect the triangle (`a`, `b`, `c`) with `t` in (`t_min`, `t_max`).
    ///
    /// Watertight: a ray through a shared edge or vertex hits at least one of the triangles
    /// sharing it, never neither. Degenerate (zero-area) triangles are never hit.
    ///
    /// ```
    /// use illum::geometry::{Ray, RayShear};
    /// use glam::Vec3A;
    /// let ray = Ray::new(Vec3A::new(0.25, 0.25, 5.0), -Vec3A::Z);
    /// let hit = RayShear::new(&ray)
    ///     .intersect(Vec3A::ZERO, Vec3A::X, Vec3A::Y, 0.0, f32::INFINITY)
    ///     .unwrap();
    /// assert_eq!((hit.t, hit.u, hit.v), (5.0, 0.25, 0.25));
    /// ```
    #[must_use]
    #[inline]
    pub fn intersect(
        &self,
        a: Vec3A,
        b: Vec3A,
        c: Vec3A,
        t_min: f32,
        t_max: f32,
    ) -> Option<TriangleHit> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let a = a - self.origin;
        let b = b - self.origin;
        let c = c - self.origin;
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        let mut e0 = bx * cy - by * cx;
        let mut e1 = cx * ay - cy * ax;
        let mut e2 = ax * by - ay * bx;
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            // On an edge in single precision: decide in double, as the paper prescribes.
            let (ax, ay, bx, by, cx, cy) = (
                f64::from(ax),
                f64::from(ay),
                f64::from(bx),
                f64::from(by),
                f64::from(cx),
                f64::from(cy),
            );
            e0 = (bx * cy - by * cx) as f32;
            e1 = (cx * ay - cy * ax) as f32;
            e2 = (ax * by - ay * bx) as f32;
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let az = self.sz * a[kz];
        let bz = self.sz * b[kz];
        let cz = self.sz * c[kz];
        let t_scaled = e0 * az + e1 * bz + e2 * cz;
        let inv = 1.0 / det;
        let t = t_scaled * inv;
        if !(t > t_min && t < t_max) {
            return None;
        }
        Some(TriangleHit {
            t,
            u: e1 * inv,
            v: e2 * inv,
        })
    }
}
