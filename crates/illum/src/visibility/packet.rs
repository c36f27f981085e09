//! Rays in packets of sixteen, tested against each object together, four lanes at a time:
//! the shadow rays of neighbouring hits towards one light ([`ShadowPacket`]) and a block's
//! camera rays ([`ClosestPacket`]).
//!
//! Every test gives, lane by lane, exactly the answer of the scalar test it replaces:
//! the sphere and plane tests repeat [`Sphere::intersect`]'s and [`Plane::intersect`]'s float
//! operations in the same order (IEEE operations give the same bits in a SIMD lane as in a
//! scalar register), and a mesh walks its BVH once for the packet (`Mesh::intersect_packet`,
//! `Mesh::occludes_packet`), each lane seeing the triangles its one-ray walk would. A packet
//! only saves the per-ray overhead and shares each object's loads among its rays.

use super::{Crossing, Hit, Tracer, TRANSMITTANCE_SURFACES};
use crate::geometry::wide::{self, each_lane, sqrt4, Wide, WithWide, F16};
use crate::geometry::{PacketRays, Plane, Ray, Shape, ShapeHit, Sphere};
use glam::{BVec4A, Vec3A, Vec4};

/// Rays per packet.
pub(crate) const PACKET: usize = crate::geometry::PACKET_LANES;

const GROUPS: usize = PACKET / 4;

/// Up to [`PACKET`] shadow rays as structure of arrays, each with its reach `t_max` (the ray
/// is blocked by anything with `t` in (0, `t_max`)), and which of them are blocked so far.
#[derive(Clone, Copy, Default)]
pub(super) struct ShadowPacket {
    lanes: RayLanes,
    t_max: [Vec4; GROUPS],
    /// Lanes holding a ray.
    rays: u16,
    /// Lanes holding a ray nothing has blocked yet.
    live: u16,
}

/// Up to [`PACKET`] rays as structure of arrays: per group of four lanes, the origins' and
/// the directions' x, y and z.
#[derive(Clone, Copy, Default)]
struct RayLanes {
    o: [[Vec4; 3]; GROUPS],
    d: [[Vec4; 3]; GROUPS],
}

impl RayLanes {
    /// `rays` in lanes `0..rays.len()`, the rest zero.
    #[inline]
    fn of(rays: &[Ray]) -> RayLanes {
        debug_assert!(rays.len() <= PACKET);
        let whole = rays.len() / 4;
        if whole == GROUPS {
            // Four rays' origins (and directions) as the columns of a matrix, transposed: its
            // rows are the four x, the four y, the four z (and the pad lanes, dropped).
            let lanes = |g: usize, v: fn(&Ray) -> Vec3A| {
                let q = &rays[4 * g..4 * g + 4];
                let col = |k: usize| v(&q[k]).extend(0.0);
                let t = glam::Mat4::from_cols(col(0), col(1), col(2), col(3)).transpose();
                [t.x_axis, t.y_axis, t.z_axis]
            };
            return RayLanes {
                o: std::array::from_fn(|g| lanes(g, |r| r.origin)),
                d: std::array::from_fn(|g| lanes(g, |r| r.dir)),
            };
        }
        // A partial packet (image edges, shadow blocks): gathered as plain floats, axis by
        // axis, then loaded (element stores into the vectors cost more). The transpose with
        // zero columns past the last ray gives the same lanes, but its per-column checks slow
        // the full packets down (BENCHMARKS.md, "Tried and dropped").
        let mut at = [[[0.0f32; 4]; GROUPS]; 6];
        for (i, r) in rays.iter().enumerate() {
            let (g, k) = (i / 4, i % 4);
            for (c, v) in at.iter_mut().zip([
                r.origin.x, r.origin.y, r.origin.z, r.dir.x, r.dir.y, r.dir.z,
            ]) {
                c[g][k] = v;
            }
        }
        let [ox, oy, oz, dx, dy, dz] = at.map(|c| c.map(Vec4::from_array));
        RayLanes {
            o: std::array::from_fn(|g| [ox[g], oy[g], oz[g]]),
            d: std::array::from_fn(|g| [dx[g], dy[g], dz[g]]),
        }
    }

    #[inline]
    fn set(&mut self, lane: usize, ray: &Ray) {
        let (g, k) = (lane / 4, lane % 4);
        for axis in 0..3 {
            self.o[g][axis][k] = ray.origin[axis];
            self.d[g][axis][k] = ray.dir[axis];
        }
    }

    #[inline]
    fn ray(&self, lane: usize) -> Ray {
        let (g, k) = (lane / 4, lane % 4);
        let at = |v: &[Vec4; 3]| Vec3A::new(v[0][k], v[1][k], v[2][k]);
        Ray {
            origin: at(&self.o[g]),
            dir: at(&self.d[g]),
        }
    }
}

/// `v` in every lane, by axis.
#[inline(always)]
fn splat3(v: Vec3A) -> [Vec4; 3] {
    [Vec4::splat(v.x), Vec4::splat(v.y), Vec4::splat(v.z)]
}

/// Up to [`PACKET`] hit points as structure of arrays, with their shading normals and the
/// origins of their shadow rays: a block's lanes, gathered once for all its lights.
#[derive(Clone, Copy)]
pub(super) struct PacketPoints {
    p: [[Vec4; 3]; GROUPS],
    n: [[Vec4; 3]; GROUPS],
    origin: [[Vec4; 3]; GROUPS],
    count: usize,
}

impl PacketPoints {
    /// The lanes `lane(0..count)` = (p, n, origin).
    #[inline]
    pub fn gather(count: usize, lane: impl Fn(usize) -> (Vec3A, Vec3A, Vec3A)) -> PacketPoints {
        debug_assert!(count <= PACKET);
        let mut at = [[[0.0f32; PACKET]; 3]; 3];
        for k in 0..count {
            let (p, n, o) = lane(k);
            for (c, v) in at.iter_mut().zip([p, n, o]) {
                c[0][k] = v.x;
                c[1][k] = v.y;
                c[2][k] = v.z;
            }
        }
        let split = |c: &[[f32; PACKET]; 3]| -> [[Vec4; 3]; GROUPS] {
            std::array::from_fn(|g| {
                std::array::from_fn(|axis| Vec4::from_slice(&c[axis][4 * g..4 * g + 4]))
            })
        };
        PacketPoints {
            p: split(&at[0]),
            n: split(&at[1]),
            origin: split(&at[2]),
            count,
        }
    }
}

/// [`Sphere::intersect`]'s steps on four rays (origins `o`, unit directions `d`) and a sphere
/// (centre `c`, radius² `r2`), in its order and with glam's dot product order ((x + y) + z):
/// f = o − c, b = −f·d, perp = f + b d, disc = r² − |perp|², and where disc > 0 the roots c/q
/// and q, q = b + signum(b)·√disc (√disc > 0, so copying b's sign is exact). `None` when no lane
/// of `lanes` (a 4-bit mask) has disc > 0.
#[inline(always)]
fn sphere_roots(
    o: [Vec4; 3],
    d: [Vec4; 3],
    c: [Vec4; 3],
    r2: Vec4,
    lanes: u32,
) -> Option<(BVec4A, Vec4, Vec4)> {
    let [dx, dy, dz] = d;
    let (fx, fy, fz) = (o[0] - c[0], o[1] - c[1], o[2] - c[2]);
    let b = -(fx * dx + fy * dy + fz * dz);
    let (px, py, pz) = (fx + b * dx, fy + b * dy, fz + b * dz);
    let disc = r2 - (px * px + py * py + pz * pz);
    let maybe = disc.cmpgt(Vec4::ZERO);
    if maybe.bitmask() & lanes == 0 {
        return None;
    }
    let cc = (fx * fx + fy * fy + fz * fz) - r2;
    let q = b + sqrt4(disc).copysign(b);
    Some((maybe, cc / q, q))
}

/// [`Sphere::intersect`] on four rays with reaches (`t_min`, `t_max`), `t_min ≥ 0`: the lanes
/// of `lanes` that hit and their `t`, the nearer root in reach, else the farther. Its roots
/// are c/q and q in either order; q = 0 gives the scalar (0, 0), which misses for t_min ≥ 0.
#[inline(always)]
fn sphere_nearest(
    o: [Vec4; 3],
    d: [Vec4; 3],
    s: &Sphere,
    t_min: Vec4,
    t_max: Vec4,
    lanes: u32,
) -> Option<(BVec4A, Vec4)> {
    let (c, r2) = (splat3(s.center), Vec4::splat(s.radius * s.radius));
    let (maybe, a, q) = sphere_roots(o, d, c, r2, lanes)?;
    let first = a.cmplt(q);
    let t0 = Vec4::select(first, a, q);
    let t1 = Vec4::select(first, q, a);
    let inside = |t: Vec4| t.cmpgt(t_min) & t.cmplt(t_max);
    let (in0, in1) = (inside(t0), inside(t1));
    let hit = maybe & q.cmpne(Vec4::ZERO) & (in0 | in1);
    Some((hit, Vec4::select(in0, t0, t1)))
}

/// [`Plane::intersect`]'s steps on four rays and a plane (normal `n` through `q`): where
/// `denom = n·d ≠ 0`, and `t = (q − o)·n / denom`.
#[inline(always)]
fn plane_t(o: [Vec4; 3], d: [Vec4; 3], n: [Vec4; 3], q: [Vec4; 3]) -> (BVec4A, Vec4) {
    let denom = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
    let t = ((q[0] - o[0]) * n[0] + (q[1] - o[1]) * n[1] + (q[2] - o[2]) * n[2]) / denom;
    (denom.cmpne(Vec4::ZERO), t)
}

/// The four lanes of group `g` of a 16-lane mask.
#[inline(always)]
fn group_bits(mask: u16, g: usize) -> u32 {
    u32::from(mask >> (4 * g)) & 0xF
}

impl ShadowPacket {
    /// Put `ray`, reaching to `t_max`, in lane `lane`.
    #[inline]
    pub fn set(&mut self, lane: usize, ray: &Ray, t_max: f32) {
        self.lanes.set(lane, ray);
        self.t_max[lane / 4][lane % 4] = t_max;
        self.rays |= 1 << lane;
        self.live |= 1 << lane;
    }

    /// Aim the rays of an empty packet at a point light at `position`, one per lane of
    /// `points`: lane `k`'s ray leaves its `origin` along `l = (position − p)/|position − p|`
    /// and reaches to `|position − p| − epsilon` (at least 0) — the ray the scalar path casts
    /// from `Light::sample(p)`, to the bit. Lanes whose normal `n` faces away (`n·l ≤ 0`, where
    /// no light is asked for) or whose distance is 0 or not finite get no ray.
    #[inline]
    pub fn aim_at_point(&mut self, position: Vec3A, epsilon: f32, points: &PacketPoints) {
        for g in 0..points.count.div_ceil(4) {
            let [px, py, pz] = points.p[g];
            let [nx, ny, nz] = points.n[g];
            // towards(): to = position − p, distance = |to| ((x² + y²) + z², then √),
            // l = to / distance.
            let tx = Vec4::splat(position.x) - px;
            let ty = Vec4::splat(position.y) - py;
            let tz = Vec4::splat(position.z) - pz;
            let distance = sqrt4(tx * tx + ty * ty + tz * tz);
            let (lx, ly, lz) = (tx / distance, ty / distance, tz / distance);
            let facing = (nx * lx + ny * ly + nz * lz).cmpgt(Vec4::ZERO);
            let ok =
                facing & distance.cmpgt(Vec4::ZERO) & distance.cmplt(Vec4::splat(f32::INFINITY));
            let lanes = (points.count - 4 * g).min(4);
            let bits = (ok.bitmask() & ((1 << lanes) - 1)) as u16;
            self.lanes.o[g] = points.origin[g];
            self.lanes.d[g] = [lx, ly, lz];
            self.t_max[g] = (distance - Vec4::splat(epsilon)).max(Vec4::ZERO);
            self.rays |= bits << (4 * g);
            self.live |= bits << (4 * g);
        }
    }

    /// The lanes holding a ray.
    #[inline]
    pub fn rays(&self) -> u16 {
        self.rays
    }

    /// The lanes whose ray nothing has blocked yet.
    #[inline]
    pub fn live(&self) -> u16 {
        self.live
    }

    /// The lanes whose ray is blocked.
    #[inline]
    pub fn blocked(&self) -> u16 {
        self.rays & !self.live
    }

    /// The ray in lane `lane` and its reach.
    #[inline]
    pub fn ray(&self, lane: usize) -> (Ray, f32) {
        (self.lanes.ray(lane), self.t_max[lane / 4][lane % 4])
    }

    #[inline(always)]
    fn block(&mut self, g: usize, hit: BVec4A) {
        self.live &= !((hit.bitmask() as u16) << (4 * g));
    }

    /// Block the live rays `shape` lies across.
    #[inline]
    pub fn shape(&mut self, shape: &Shape) {
        match shape {
            Shape::Sphere(s) => self.sphere(s),
            Shape::Plane(p) => self.plane(p),
            Shape::Mesh(m) => {
                if self.live == 0 {
                    return;
                }
                let (rays, t_max) = self.rays_and_reaches();
                self.live &= !m.occludes_packet(&rays, self.live, 0.0, &t_max.0);
            }
        }
    }

    /// Block the live rays that some bounded object of `tracer` lies across, in one walk of
    /// its objects' BVH for the whole packet ([`Tracer::objects_block`]).
    #[inline]
    pub(crate) fn objects(&mut self, tracer: &Tracer) {
        if self.live == 0 {
            return;
        }
        let (rays, t_max) = self.rays_and_reaches();
        self.live &= !tracer.objects_block(&rays, self.live, &t_max);
    }

    /// Every lane's ray and reach, one ray at a time (for the walks that take rays so).
    #[inline]
    fn rays_and_reaches(&self) -> ([Ray; PACKET], F16) {
        let lanes: [(Ray, f32); PACKET] = std::array::from_fn(|k| self.ray(k));
        (lanes.map(|(ray, _)| ray), F16(lanes.map(|(_, t)| t)))
    }

    /// Block the live rays `s.intersect(ray, 0, t_max)` finds a hit on.
    #[inline]
    pub fn sphere(&mut self, s: &Sphere) {
        let (c, r2) = (splat3(s.center), Vec4::splat(s.radius * s.radius));
        for g in 0..GROUPS {
            let live = group_bits(self.live, g);
            if live == 0 {
                continue;
            }
            let (o, d) = (self.lanes.o[g], self.lanes.d[g]);
            let Some((maybe, a, q)) = sphere_roots(o, d, c, r2, live) else {
                continue;
            };
            // The roots are c/q and q (in either order); q = 0 gives (0, 0), which misses.
            let t_max = self.t_max[g];
            let inside = |t: Vec4| t.cmpgt(Vec4::ZERO) & t.cmplt(t_max);
            let hit = maybe & q.cmpne(Vec4::ZERO) & (inside(a) | inside(q));
            self.block(g, hit);
        }
    }

    /// Block the live rays `p.intersect(ray, 0, t_max)` finds a hit on.
    #[inline]
    pub fn plane(&mut self, p: &Plane) {
        let (n, q) = (splat3(p.normal), splat3(p.point));
        for g in 0..GROUPS {
            if group_bits(self.live, g) == 0 {
                continue;
            }
            let (crosses, t) = plane_t(self.lanes.o[g], self.lanes.d[g], n, q);
            let hit = crosses & t.cmpgt(Vec4::ZERO) & t.cmplt(self.t_max[g]);
            self.block(g, hit);
        }
    }
}

/// The closest hits of up to [`PACKET`] camera rays from `t = 0`, found together: lane by
/// lane the hit `Shape::intersect` gives when each object is tried in turn with the reach
/// shrunk to the nearest hit so far (what `Tracer::closest_among` does ray by ray). Spheres
/// and planes are tested four lanes at a time with their scalar tests' float steps; meshes
/// by one walk of their BVH for the packet.
pub(super) struct ClosestPacket {
    lanes: RayLanes,
    /// The nearest hit so far (∞: none).
    t: [Vec4; GROUPS],
    /// Per lane: the object hit, and for a mesh the triangle and barycentrics.
    object: [u32; PACKET],
    shape: [ShapeHit; PACKET],
    count: usize,
}

impl ClosestPacket {
    /// A packet of `rays` (at most [`PACKET`]), nothing hit yet.
    #[inline]
    pub fn new(rays: &[Ray]) -> ClosestPacket {
        // Lanes past the rays reach nowhere (t < 0 never holds), so they never hold up
        // `all_nearer_than`.
        let mut t = [Vec4::splat(f32::INFINITY); GROUPS];
        for i in rays.len()..rays.len().div_ceil(4) * 4 {
            t[i / 4][i % 4] = 0.0;
        }
        ClosestPacket {
            lanes: RayLanes::of(rays),
            t,
            object: [u32::MAX; PACKET],
            shape: [ShapeHit::at(f32::INFINITY); PACKET],
            count: rays.len(),
        }
    }

    /// Whether no ray can still find a hit nearer than `near`.
    #[inline]
    pub fn all_nearer_than(&self, near: f32) -> bool {
        let near = Vec4::splat(near);
        (0..self.count.div_ceil(4)).all(|g| self.t[g].cmple(near).all())
    }

    /// Record the hits `hit` (with distances `t`) of group `g` on `object`.
    #[inline(always)]
    fn take(&mut self, g: usize, hit: BVec4A, t: Vec4, object: u32) {
        let bits = hit.bitmask();
        if bits == 0 {
            return;
        }
        self.t[g] = Vec4::select(hit, t, self.t[g]);
        for k in each_lane(bits) {
            self.object[4 * g + k] = object;
            self.shape[4 * g + k] = ShapeHit::at(t[k]);
        }
    }

    /// Try `shape` (object `object`) on every ray.
    #[inline]
    pub fn shape(&mut self, shape: &Shape, object: u32) {
        self.shape_until(shape, object, || false);
    }

    /// [`ClosestPacket::shape`], unless `cancelled()` before a mesh (a packet through a dense
    /// mesh can take milliseconds; the hits of a cancelled packet are meaningless).
    #[inline]
    pub fn shape_until(&mut self, shape: &Shape, object: u32, cancelled: impl Fn() -> bool) {
        match shape {
            Shape::Sphere(s) => self.sphere(s, object),
            Shape::Plane(p) => self.plane(p, object),
            Shape::Mesh(m) => {
                if cancelled() {
                    return;
                }
                let rays: [Ray; PACKET] = std::array::from_fn(|i| self.lanes.ray(i));
                let mut t: [f32; PACKET] = std::array::from_fn(|i| self.t[i / 4][i % 4]);
                let mut hits = [None; PACKET];
                m.intersect_packet(&rays[..self.count], u16::MAX, 0.0, &mut t, &mut hits);
                for (i, h) in hits.iter().enumerate() {
                    if let Some(h) = h {
                        self.t[i / 4][i % 4] = h.t;
                        self.object[i] = object;
                        self.shape[i] = ShapeHit::from(*h);
                    }
                }
            }
        }
    }

    /// Try sphere `s`: `s.intersect(ray, 0, t)` lane by lane.
    #[inline]
    pub fn sphere(&mut self, s: &Sphere, object: u32) {
        for g in 0..self.count.div_ceil(4) {
            let (o, d) = (self.lanes.o[g], self.lanes.d[g]);
            if let Some((hit, t)) = sphere_nearest(o, d, s, Vec4::ZERO, self.t[g], 0xF) {
                self.take(g, hit, t, object);
            }
        }
    }

    /// Try plane `p`: `p.intersect(ray, 0, t)` lane by lane.
    #[inline]
    pub fn plane(&mut self, p: &Plane, object: u32) {
        let (n, q) = (splat3(p.normal), splat3(p.point));
        for g in 0..self.count.div_ceil(4) {
            let (crosses, t) = plane_t(self.lanes.o[g], self.lanes.d[g], n, q);
            let hit = crosses & t.cmpgt(Vec4::ZERO) & t.cmplt(self.t[g]);
            self.take(g, hit, t, object);
        }
    }

    /// The hit of ray `i`, if it has one.
    #[inline]
    pub fn hit(&self, i: usize) -> Option<(u32, ShapeHit)> {
        if self.object[i] == u32::MAX {
            None
        } else {
            Some((self.object[i], self.shape[i]))
        }
    }
}

impl Tracer<'_> {
    /// [`Tracer::closest_hit`]`(rays[k], t_min, ∞)` for every ray, in packets of [`PACKET`]:
    /// the planes lane by lane in the same order, then one walk of the objects' BVH per packet
    /// and sign pattern ([`Bvh::closest_packet`]), each lane meeting the objects its one-ray
    /// walk would, in its order, with its reach: spheres on all sixteen lanes at once
    /// ([`Sphere::intersect`]'s steps, in the widest lanes, [`scene_walk`]), meshes with
    /// [`Mesh::intersect_packet`]. The hits are `closest_hit`'s to the bit (a test holds them
    /// to it). The secondary rays of a level go through here.
    ///
    /// [`Bvh::closest_packet`]: crate::geometry::Bvh
    /// [`Mesh::intersect_packet`]: crate::geometry::Mesh
    pub(crate) fn closest_hits(&self, rays: &[Ray], t_min: f32, out: &mut Vec<Option<Hit>>) {
        debug_assert!(t_min >= 0.0);
        for chunk in rays.chunks(PACKET) {
            let mut best = [None; PACKET];
            let mut reach = F16::splat(f32::INFINITY);
            self.closest_packet_hits(chunk, u16::MAX, t_min, &mut reach, &mut best);
            out.extend_from_slice(&best[..chunk.len()]);
        }
    }

    /// [`Tracer::transmittance`] of the rays of `lanes`, `rays[k]` reaching to `t_max[k]`,
    /// together: each step finds the next surface of every ray still going with one packet
    /// walk ([`Tracer::closest_hits`]'s), and crosses it lane by lane with the one-ray
    /// path's own step ([`Tracer::cross`]), so each fraction is `transmittance`'s.
    pub(crate) fn transmittance_packet(
        &self,
        rays: &[Ray; PACKET],
        t_max: &[f32; PACKET],
        lanes: u16,
    ) -> [f32; PACKET] {
        let (mut rays, mut t_max) = (*rays, *t_max);
        let mut fraction = [1.0f32; PACKET];
        let mut going = lanes;
        for _ in 0..TRANSMITTANCE_SURFACES {
            if going == 0 {
                return fraction;
            }
            let mut best = [None; PACKET];
            let mut reach = F16(t_max);
            self.closest_packet_hits(&rays, going, 0.0, &mut reach, &mut best);
            // The lanes going at the start of this crossing (the loop clears some).
            for k in each_lane(going) {
                let Some(hit) = best[k] else {
                    going &= !(1 << k);
                    continue;
                };
                match self.cross(&mut rays[k], &mut t_max[k], &hit) {
                    Crossing::Blocked => {
                        fraction[k] = 0.0;
                        going &= !(1 << k);
                    }
                    Crossing::Through { clear, beyond } => {
                        fraction[k] *= clear;
                        if !beyond {
                            going &= !(1 << k);
                        }
                    }
                }
            }
        }
        // Still crossing surfaces past the limit: blocked.
        for (k, f) in fraction.iter_mut().enumerate() {
            if going & (1 << k) != 0 {
                *f = 0.0;
            }
        }
        fraction
    }

    /// The lanes of `lanes` whose ray `rays[k]` some bounded object lies across within
    /// (0, `t_max[k]`): the bounded part of [`Tracer::occluded`], for sixteen rays in one walk
    /// of the objects' BVH ([`Bvh::any_packet`]), each object tested as `occludes` tests it
    /// (spheres on all lanes at once, [`sphere_wide`]; meshes with `Mesh::occludes_packet`).
    /// Whether something lies across a ray does not depend on the order objects are met in,
    /// so each lane's answer is `occluded`'s.
    ///
    /// [`Bvh::any_packet`]: crate::geometry::Bvh
    pub(crate) fn objects_block(&self, rays: &[Ray; PACKET], lanes: u16, t_max: &F16) -> u16 {
        wide::run(SceneAny {
            tracer: self,
            rays,
            lanes,
            t_max,
        })
    }

    /// The closest hits of the rays of `lanes` with `t` in (`t_min`, `reach[k]`), into
    /// `best` (a lane's `reach` shrinks to its hit): [`Tracer::closest_hit`]'s steps.
    fn closest_packet_hits(
        &self,
        rays: &[Ray],
        lanes: u16,
        t_min: f32,
        reach: &mut F16,
        best: &mut [Option<Hit>; PACKET],
    ) {
        wide::run(SceneWalk {
            tracer: self,
            rays,
            lanes,
            t_min,
            reach,
            best,
        });
    }
}

/// [`Tracer::closest_hits`]'s walk of the objects' BVH for one packet, run in the widest
/// lanes by [`wide::run`].
pub(super) struct SceneWalk<'a, 't> {
    pub(super) tracer: &'a Tracer<'t>,
    pub(super) rays: &'a [Ray],
    pub(super) lanes: u16,
    pub(super) t_min: f32,
    pub(super) reach: &'a mut F16,
    pub(super) best: &'a mut [Option<Hit>; PACKET],
}

impl WithWide for SceneWalk<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn with<W: Wide>(self) {
        scene_walk::<W>(self);
    }
}

/// [`Sphere::intersect`] on sixteen rays (origins `o`, unit directions `d`) with reaches
/// (`t_min`, `t_max`), `t_min ≥ 0`, in lanes `W`: the lanes that hit and their `t`. Its steps
/// in its order (those of [`sphere_roots`] and [`sphere_nearest`], lane by lane).
#[inline(always)]
fn sphere_wide<W: Wide>(o: &[W; 3], d: &[W; 3], s: &Sphere, t_min: W, t_max: W) -> (u16, W) {
    let [dx, dy, dz] = *d;
    let (fx, fy, fz) = (
        o[0] - W::splat(s.center.x),
        o[1] - W::splat(s.center.y),
        o[2] - W::splat(s.center.z),
    );
    let r2 = W::splat(s.radius * s.radius);
    let zero = W::splat(0.0);
    let b = (fx * dx + fy * dy + fz * dz).neg();
    let (px, py, pz) = (fx + b * dx, fy + b * dy, fz + b * dz);
    let disc = r2 - (px * px + py * py + pz * pz);
    let maybe = disc.gt(zero);
    if maybe == 0 {
        return (0, zero);
    }
    let cc = (fx * fx + fy * fy + fz * fz) - r2;
    let q = b + disc.sqrt().copysign(b);
    let a = cc / q;
    let first = a.lt(q);
    let t0 = W::select(first, a, q);
    let t1 = W::select(first, q, a);
    let in0 = t0.gt(t_min) & t0.lt(t_max);
    let in1 = t1.gt(t_min) & t1.lt(t_max);
    (maybe & q.ne(zero) & (in0 | in1), W::select(in0, t0, t1))
}

/// Up to sixteen rays as a packet walk takes them: for the BVH, and their origins and
/// directions in lanes `W`.
#[inline(always)]
fn loaded<W: Wide>(rays: &[Ray]) -> (PacketRays, [W; 3], [W; 3]) {
    let packet = PacketRays::new(rays);
    let mut dir = [F16::splat(0.0); 3];
    for (k, r) in rays.iter().enumerate() {
        for (c, v) in dir.iter_mut().zip([r.dir.x, r.dir.y, r.dir.z]) {
            c.0[k] = v;
        }
    }
    let [ox, oy, oz] = packet.origins();
    let o = [W::load(ox), W::load(oy), W::load(oz)];
    let d = [W::load(&dir[0]), W::load(&dir[1]), W::load(&dir[2])];
    (packet, o, d)
}

/// [`Tracer::objects_block`]'s walk, run in the widest lanes by [`wide::run`].
pub(super) struct SceneAny<'a, 't> {
    pub(super) tracer: &'a Tracer<'t>,
    pub(super) rays: &'a [Ray; PACKET],
    pub(super) lanes: u16,
    pub(super) t_max: &'a F16,
}

impl WithWide for SceneAny<'_, '_> {
    type Output = u16;
    #[inline(always)]
    fn with<W: Wide>(self) -> u16 {
        let SceneAny {
            tracer,
            rays,
            lanes,
            t_max,
        } = self;
        let objects = &tracer.scene.objects;
        let (packet, o, d) = loaded::<W>(rays);
        let (t_low, reach) = (W::splat(0.0), W::load(t_max));
        tracer.objects.any_packet::<W>(
            &packet,
            lanes,
            0.0,
            t_max,
            #[inline(always)]
            |i, mask| match &objects[tracer.bounded[i as usize]].shape {
                Shape::Sphere(s) => sphere_wide(&o, &d, s, t_low, reach).0 & mask,
                Shape::Mesh(m) => m.occludes_packet(rays, mask, 0.0, &t_max.0),
                shape @ Shape::Plane(_) => each_lane(mask)
                    .filter(|&k| shape.occludes(&rays[k], 0.0, t_max.0[k]))
                    .fold(0, |b, k| b | 1 << k),
            },
        )
    }
}

/// [`SceneWalk`] in lanes `W`: the planes lane by lane, then one walk of the objects' BVH per
/// sign pattern, each lane meeting the objects its one-ray walk would, in its order, with its
/// reach.
#[inline(always)]
pub(super) fn scene_walk<W: Wide>(w: SceneWalk) {
    let SceneWalk {
        tracer,
        rays,
        lanes,
        t_min,
        reach,
        best,
    } = w;
    let objects = &tracer.scene.objects;
    let lanes = lanes & (u16::MAX >> (PACKET - rays.len()));
    // The planes first, lane by lane, as `closest_hit` tries them.
    for &object in &tracer.unbounded {
        for (k, ray) in rays.iter().enumerate() {
            if lanes & (1 << k) == 0 {
                continue;
            }
            let far = &mut reach.0[k];
            if let Some(h) = objects[object].shape.intersect(ray, t_min, *far) {
                *far = h.t;
                best[k] = Some(Hit {
                    t: h.t,
                    object,
                    shape: h,
                });
            }
        }
    }
    // Loaded outside any closure: one left out of line loses the target features.
    let (packet, o, d) = loaded::<W>(rays);
    let t_low = W::splat(t_min);
    for signs in packet.signs(lanes) {
        tracer.objects.closest_packet::<W>(
            &packet,
            signs,
            t_min,
            reach,
            #[inline(always)]
            |i, mask, reach| {
                let object = tracer.bounded[i as usize];
                match &objects[object].shape {
                    Shape::Sphere(s) => {
                        let (hit, t) = sphere_wide(&o, &d, s, t_low, W::load(reach));
                        let bits = hit & mask;
                        if bits == 0 {
                            return;
                        }
                        let t = t.store();
                        for k in each_lane(bits) {
                            reach.0[k] = t.0[k];
                            best[k] = Some(Hit {
                                t: t.0[k],
                                object,
                                shape: ShapeHit::at(t.0[k]),
                            });
                        }
                    }
                    Shape::Mesh(m) => {
                        // The mesh shortens the reaches of the lanes it hits.
                        let mut hits = [None; PACKET];
                        m.intersect_packet(rays, mask, t_min, &mut reach.0, &mut hits);
                        for (k, h) in hits.iter().enumerate() {
                            if let Some(h) = *h {
                                best[k] = Some(Hit {
                                    t: h.t,
                                    object,
                                    shape: ShapeHit::from(h),
                                });
                            }
                        }
                    }
                    shape @ Shape::Plane(_) => {
                        for k in each_lane(mask) {
                            let far = &mut reach.0[k];
                            if let Some(h) = shape.intersect(&rays[k], t_min, *far) {
                                *far = h.t;
                                best[k] = Some(Hit {
                                    t: h.t,
                                    object,
                                    shape: h,
                                });
                            }
                        }
                    }
                }
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Face, Mesh, Transform};
    use std::sync::Arc;

    use crate::test_rng::Rng;

    /// A mesh of one triangle, (−1, −1, 0), (1, −1, 0), (0, 1, 0).
    fn triangle() -> Shape {
        let corners = [
            Vec3A::new(-1.0, -1.0, 0.0),
            Vec3A::new(1.0, -1.0, 0.0),
            Vec3A::new(0.0, 1.0, 0.0),
        ];
        let face = Face {
            v: [0, 1, 2],
            n: None,
            material: 0,
        };
        Shape::Mesh(Arc::new(Mesh::new(
            &corners,
            &[],
            &[face],
            &Transform::default(),
            "triangle".into(),
        )))
    }

    /// Random packets of rays aimed near spheres and planes, grazing, starting inside, on the
    /// surface, short and infinite: every lane's answer is the scalar `occludes`'s.
    #[test]
    fn packets_answer_as_the_scalar_tests() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mesh = triangle();
        let (mut checked, mut hits) = (0, 0);
        for round in 0..4000 {
            let sphere = Sphere {
                center: rng.v(3.0),
                radius: 0.05 + rng.f() * 2.0,
            };
            let shape = match round % 4 {
                0 | 1 => Shape::Sphere(sphere),
                2 => Shape::Plane(Plane {
                    point: rng.v(2.0),
                    normal: rng.dir(),
                }),
                _ => mesh.clone(),
            };
            let mut packet = ShadowPacket::default();
            let mut rays = Vec::new();
            for lane in 0..PACKET {
                if rng.f() < 0.1 {
                    continue; // an empty lane
                }
                let origin = match lane % 4 {
                    // On the sphere's surface, as a shadow ray leaving it.
                    0 => sphere.center + rng.dir() * sphere.radius,
                    _ => rng.v(5.0),
                };
                let dir = if lane % 3 == 0 {
                    // Towards the sphere, possibly grazing it.
                    (sphere.center + rng.v(sphere.radius * 1.2) - origin).normalize_or(Vec3A::Z)
                } else {
                    rng.dir()
                };
                let t_max = match lane % 5 {
                    0 => f32::INFINITY,
                    1 => 0.0,
                    _ => rng.f() * 10.0,
                };
                let ray = Ray { origin, dir };
                packet.set(lane, &ray, t_max);
                rays.push((lane, ray, t_max));
            }
            packet.shape(&shape);
            for (lane, ray, t_max) in rays {
                let expected = shape.occludes(&ray, 0.0, t_max);
                let blocked = packet.blocked() & (1 << lane) != 0;
                assert_eq!(
                    blocked, expected,
                    "round {round} lane {lane}: {ray:?} {t_max}"
                );
                assert_eq!(packet.ray(lane), (ray, t_max));
                checked += 1;
                hits += usize::from(expected);
            }
        }
        // Both answers, often: the test would see a lane that went wrong either way.
        assert!(checked > 50_000 && hits > checked / 10 && hits < checked * 9 / 10);
    }

    /// The rays aimed at a point light are, to the bit, those the scalar path builds from
    /// `Light::sample`, and only the lanes facing the light get one.
    #[test]
    fn rays_aimed_at_a_point_light_are_the_scalar_paths() {
        use illum_shading::Light;
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let epsilon = 1e-4;
        let (mut rays, mut none) = (0, 0);
        for _ in 0..2000 {
            let position = rng.v(20.0);
            let light = Light::point(position, Vec3A::ONE);
            let count = 1 + (rng.f() * PACKET as f32) as usize % PACKET;
            let lanes: Vec<(Vec3A, Vec3A, Vec3A)> = (0..count)
                .map(|k| {
                    // One lane exactly at the light: no direction, no ray.
                    let p = if k == 7 { position } else { rng.v(10.0) };
                    let n = rng.dir();
                    (p, n, p + n * 1e-3)
                })
                .collect();
            let mut packet = ShadowPacket::default();
            packet.aim_at_point(
                position,
                epsilon,
                &PacketPoints::gather(count, |k| lanes[k]),
            );
            for (k, &(p, n, origin)) in lanes.iter().enumerate() {
                let s = light.sample(p);
                let expected = (n.dot(s.l) > 0.0 && s.distance > 0.0).then(|| {
                    let ray = Ray::new(origin, s.l);
                    (ray, (s.distance - epsilon).max(0.0))
                });
                let got = (packet.rays() & (1 << k) != 0).then(|| packet.ray(k));
                assert_eq!(got, expected, "lane {k}");
                rays += usize::from(got.is_some());
                none += usize::from(got.is_none());
            }
            assert_eq!(
                u32::from(packet.rays()) >> count,
                0,
                "no ray past the count"
            );
            assert_eq!(packet.live(), packet.rays());
        }
        assert!(rays > 5000 && none > 5000);
    }

    /// Random rays against random spheres, planes and a mesh, tried in one order: each lane's
    /// hit is what trying the objects one by one with a shrinking reach gives.
    #[test]
    fn closest_packets_find_the_scalar_hits() {
        let mut rng = Rng(0x853c_49e6_748f_ea9b);
        let mesh = triangle();
        let (mut hits, mut rays_seen) = (0, 0);
        for round in 0..1500 {
            let shapes: Vec<Shape> = (0..6)
                .map(|k| match (round + k) % 5 {
                    0 => Shape::Plane(Plane {
                        point: rng.v(3.0),
                        normal: rng.dir(),
                    }),
                    4 => mesh.clone(),
                    _ => Shape::Sphere(Sphere {
                        center: rng.v(3.0),
                        radius: 0.1 + rng.f() * 1.5,
                    }),
                })
                .collect();
            let count = 1 + round % PACKET;
            let rays: Vec<Ray> = (0..count)
                .map(|_| {
                    let origin = rng.v(6.0);
                    let aim = rng.v(2.0);
                    Ray {
                        origin,
                        dir: (aim - origin).normalize_or(Vec3A::Z),
                    }
                })
                .collect();
            let mut packet = ClosestPacket::new(&rays);
            for (o, shape) in shapes.iter().enumerate() {
                packet.shape(shape, o as u32);
            }
            for (i, ray) in rays.iter().enumerate() {
                let mut expected = None;
                let mut t_far = f32::INFINITY;
                for (o, shape) in shapes.iter().enumerate() {
                    if let Some(h) = shape.intersect(ray, 0.0, t_far) {
                        t_far = h.t;
                        expected = Some((o as u32, h));
                    }
                }
                assert_eq!(packet.hit(i), expected, "round {round} ray {i}");
                hits += usize::from(expected.is_some());
                rays_seen += 1;
            }
            let nearest = (0..count)
                .filter_map(|i| packet.hit(i).map(|(_, h)| h.t))
                .fold(f32::INFINITY, f32::min);
            let farthest = (0..count)
                .map(|i| packet.hit(i).map_or(f32::INFINITY, |(_, h)| h.t))
                .fold(0.0, f32::max);
            assert!(packet.all_nearer_than(farthest));
            assert!(nearest == f32::INFINITY || !packet.all_nearer_than(nearest * 0.5));
        }
        assert!(
            hits > rays_seen / 20 && hits < rays_seen * 19 / 20,
            "{hits} of {rays_seen}"
        );
    }

    /// A hand-made case: a unit sphere at the origin, rays from (0, 0, 5) along −z (hit at
    /// t = 4), along +z (behind), offset by 1.5 (miss) and stopping at t = 3 (short).
    #[test]
    fn a_hand_made_packet() {
        let s = Sphere {
            center: Vec3A::ZERO,
            radius: 1.0,
        };
        let mut p = ShadowPacket::default();
        let o = Vec3A::new(0.0, 0.0, 5.0);
        p.set(0, &Ray::new(o, -Vec3A::Z), f32::INFINITY);
        p.set(1, &Ray::new(o, Vec3A::Z), f32::INFINITY);
        p.set(6, &Ray::new(o + Vec3A::X * 1.5, -Vec3A::Z), f32::INFINITY);
        p.set(13, &Ray::new(o, -Vec3A::Z), 3.0);
        p.sphere(&s);
        assert_eq!(p.rays(), 0b0010_0000_0100_0011);
        assert_eq!(p.blocked(), 0b0000_0000_0000_0001);
        assert_eq!(p.live(), 0b0010_0000_0100_0010);
    }
}
