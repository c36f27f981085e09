//! Watertight ray–triangle intersection.

use super::wide::{Wide, F16};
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

/// The shears of sixteen rays that share one permutation, in lanes `W`: lane by lane the
/// [`RayShear`] of each, so [`ShearWide::intersect`] can test one triangle on all of them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShearWide<W> {
    origin: [W; 3],
    /// sx, sy, sz.
    s: [W; 3],
    k: [usize; 3],
}

/// What [`ShearWide::intersect`] finds on sixteen lanes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LaneHits<W> {
    /// Lanes whose ray hits within its reach.
    pub hit: u16,
    /// Lanes on an edge in single precision (an edge function is 0), which the one-ray test
    /// decides in double: ask [`RayShear::intersect`] for them; `hit` leaves them out.
    pub edge: u16,
    /// Per lane, the hit's ray parameter.
    pub t: W,
    /// Weight of vertex `b`.
    pub u: W,
    /// Weight of vertex `c`.
    pub v: W,
}

impl<W: Wide> ShearWide<W> {
    /// The sixteen shears as lanes, if those of `lanes` share their permutation (a ray's
    /// largest direction component and its sign decide it: neighbouring camera rays nearly
    /// always share it). The other lanes are carried but must not be read.
    #[inline(always)]
    pub(crate) fn new(shears: &[RayShear; 16], lanes: u16) -> Option<ShearWide<W>> {
        let first = &shears[lanes.trailing_zeros() as usize % 16];
        let k = [first.kx, first.ky, first.kz];
        let mut rest = lanes;
        while rest != 0 {
            let s = &shears[rest.trailing_zeros() as usize];
            rest &= rest - 1;
            if [s.kx, s.ky, s.kz] != k {
                return None;
            }
        }
        // As memory first, then loaded outside any closure (see `intersect`).
        let mut at = [F16::splat(0.0); 6];
        for (i, s) in shears.iter().enumerate() {
            for (c, v) in at
                .iter_mut()
                .zip([s.origin.x, s.origin.y, s.origin.z, s.sx, s.sy, s.sz])
            {
                c.0[i] = v;
            }
        }
        Some(ShearWide {
            origin: [W::load(&at[0]), W::load(&at[1]), W::load(&at[2])],
            s: [W::load(&at[3]), W::load(&at[4]), W::load(&at[5])],
            k,
        })
    }

    /// [`RayShear::intersect`] on the sixteen lanes, each with its reach `t_max`: its float
    /// operations in its order, lane by lane, so a lane's hit, `t`, `u` and `v` are the
    /// one-ray test's to the bit. Lanes it decides in double are returned in `edge`.
    #[inline(always)]
    pub(crate) fn intersect(
        &self,
        a: Vec3A,
        b: Vec3A,
        c: Vec3A,
        t_min: f32,
        t_max: W,
    ) -> LaneHits<W> {
        // No closures: a closure is compiled without the caller's target features, so
        // AVX-512's operations in it would be calls.
        let [kx, ky, kz] = self.k;
        let [ox, oy, oz] = self.origin;
        let a = [W::splat(a.x) - ox, W::splat(a.y) - oy, W::splat(a.z) - oz];
        let b = [W::splat(b.x) - ox, W::splat(b.y) - oy, W::splat(b.z) - oz];
        let c = [W::splat(c.x) - ox, W::splat(c.y) - oy, W::splat(c.z) - oz];
        let [sx, sy, sz] = self.s;
        let ax = a[kx] - sx * a[kz];
        let ay = a[ky] - sy * a[kz];
        let bx = b[kx] - sx * b[kz];
        let by = b[ky] - sy * b[kz];
        let cx = c[kx] - sx * c[kz];
        let cy = c[ky] - sy * c[kz];
        let e0 = bx * cy - by * cx;
        let e1 = cx * ay - cy * ax;
        let e2 = ax * by - ay * bx;
        let zero = W::splat(0.0);
        let edge = e0.eq(zero) | e1.eq(zero) | e2.eq(zero);
        let negative = e0.lt(zero) | e1.lt(zero) | e2.lt(zero);
        let positive = e0.gt(zero) | e1.gt(zero) | e2.gt(zero);
        let det = e0 + e1 + e2;
        let az = sz * a[kz];
        let bz = sz * b[kz];
        let cz = sz * c[kz];
        let t_scaled = e0 * az + e1 * bz + e2 * cz;
        let inv = W::splat(1.0) / det;
        let t = t_scaled * inv;
        let inside = !(negative & positive) & det.ne(zero);
        let reach = t.gt(W::splat(t_min)) & t.lt(t_max);
        LaneHits {
            hit: inside & reach & !edge,
            edge,
            t,
            u: e1 * inv,
            v: e2 * inv,
        }
    }
}
