//! Visibility: what a ray hits and what blocks it. The [`Tracer`] answers the questions both
//! backends and the integrator ask — the closest hit along a ray, whether a shadow ray is
//! blocked and how much light gets through transparent surfaces — one ray at a time through a
//! BVH, or a packet of neighbouring rays at a time (`packet.rs`, `shadows.rs`) with exactly the
//! one-ray answers. It knows nothing of shading.

mod packet;
pub(crate) mod shadows;

use packet::ClosestPacket;
pub(crate) use packet::PACKET;

use crate::camera::CameraFrame;
use crate::geometry::{Bvh, Ray, Shape, ShapeHit, Sphere};
use crate::scene::Scene;
use glam::Vec4;
use illum_shading::Vec3A;

/// An object a block of camera rays may hit (see [`Tracer::camera_candidates`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Candidate {
    /// No ray of the block can hit the object before this `t`.
    pub near: f32,
    /// Index into [`Scene::objects`].
    pub object: u32,
    /// The object itself when it is a sphere, tested inline.
    pub sphere: Option<Sphere>,
}

/// Four candidate spheres as structure of arrays, for a bundle of shadow rays to sort out at
/// once: [`SphereQuad::near_segment`] tells which of them a capsule of rays can meet. Padding
/// lanes have radius 0 and are never reported.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SphereQuad {
    cx: Vec4,
    cy: Vec4,
    cz: Vec4,
    r: Vec4,
    /// The lanes holding a sphere (a bit mask).
    filled: u32,
}

impl SphereQuad {
    /// Pack the spheres among `candidates` four at a time into `quads`; the others (meshes)
    /// go to `others`.
    pub(crate) fn pack(
        candidates: &[Candidate],
        quads: &mut Vec<SphereQuad>,
        others: &mut Vec<Candidate>,
    ) {
        let mut lane = 4;
        for c in candidates {
            let Some(sp) = c.sphere else {
                others.push(*c);
                continue;
            };
            if lane == 4 {
                quads.push(SphereQuad {
                    cx: Vec4::ZERO,
                    cy: Vec4::ZERO,
                    cz: Vec4::ZERO,
                    r: Vec4::ZERO,
                    filled: 0,
                });
                lane = 0;
            }
            let q = quads.last_mut().expect("a quad was just pushed");
            q.cx[lane] = sp.center.x;
            q.cy[lane] = sp.center.y;
            q.cz[lane] = sp.center.z;
            q.r[lane] = sp.radius;
            q.filled |= 1 << lane;
            lane += 1;
        }
    }

    /// The lanes (a bit mask) whose sphere comes within `radius` of the segment from `center`
    /// along `dir` for `length`: those a capsule of shadow rays can meet. Conservative: a
    /// little slack covers the rounding of the distance.
    #[inline]
    pub(crate) fn near_segment(&self, center: Vec3A, radius: f32, dir: Vec3A, length: f32) -> u32 {
        let vx = self.cx - Vec4::splat(center.x);
        let vy = self.cy - Vec4::splat(center.y);
        let vz = self.cz - Vec4::splat(center.z);
        let (dx, dy, dz) = (Vec4::splat(dir.x), Vec4::splat(dir.y), Vec4::splat(dir.z));
        let t = (vx * dx + vy * dy + vz * dz)
            .max(Vec4::ZERO)
            .min(Vec4::splat(length));
        let (wx, wy, wz) = (vx - t * dx, vy - t * dy, vz - t * dz);
        let reach = self.r + Vec4::splat(radius);
        let d2 = wx * wx + wy * wy + wz * wz;
        let near = d2.cmple(reach * reach * 1.0001 + Vec4::splat(1e-12));
        near.bitmask() & self.filled
    }

    /// The sphere in lane `k`.
    #[inline]
    pub(crate) fn sphere(&self, k: usize) -> Sphere {
        Sphere {
            center: Vec3A::new(self.cx[k], self.cy[k], self.cz[k]),
            radius: self.r[k],
        }
    }
}

/// Whether a box (`lo`, `hi`) grown by `radius` meets the segment from `center` along `dir`
/// for `length`: a conservative test of the box against the capsule of that radius around the
/// segment (which holds a bundle of shadow rays).
#[inline]
fn capsule_reaches(
    center: Vec3A,
    radius: f32,
    dir: Vec3A,
    length: f32,
) -> impl Fn(Vec3A, Vec3A) -> bool {
    let inv = dir.recip();
    let grow = Vec3A::splat(radius);
    move |lo, hi| {
        let t0 = (lo - grow - center) * inv;
        let t1 = (hi + grow - center) * inv;
        // A zero direction component with the centre on a slab's face gives 0·∞ = NaN;
        // the comparison is then false and keeps the node, which is the safe answer.
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element().min(length);
        near.partial_cmp(&far) != Some(std::cmp::Ordering::Greater)
    }
}

/// The cone (or, orthographic, cylinder) holding a bundle of camera rays.
struct Reach {
    apex: Vec3A,
    axis: Vec3A,
    sin_a: f32,
    cos_a: f32,
    rho: f32,
}

impl Reach {
    /// Whether the sphere (`c`, `r`) may meet a ray of the bundle. `q·cos α − t·sin α` is at
    /// most the distance from `c` to the cone (or cylinder, with α = 0 and the disc's radius
    /// added); behind the apex nothing can be hit.
    #[inline]
    fn reaches(&self, c: Vec3A, r: f32) -> bool {
        let v = c - self.apex;
        let t = v.dot(self.axis);
        let q = (v.length_squared() - t * t).max(0.0).sqrt();
        q * self.cos_a - t * self.sin_a <= r + self.rho && t + r >= 0.0
    }
}

/// The closest intersection of a ray with the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Index into [`Scene::objects`].
    pub object: usize,
    /// For meshes: the triangle and the barycentrics of the hit.
    pub shape: ShapeHit,
}

/// The offset of secondary-ray origins, relative to the scene's extent: ε = 1e-5 · max(1,
/// extent). A hundred times f32's rounding of a hit point at that extent (2^-24 · extent · a
/// few), and small enough that shadow and reflection edges move by well under a pixel: with
/// 1e-4 the 1,000-sphere benchmark's shadow edges sat 0.2 px from POV-Ray's, which starts
/// shadow rays at P itself and skips hits closer than 1e-3.
pub const EPSILON_SCALE: f32 = 1e-5;

/// The offset of secondary-ray origins on spheres and planes, relative to the scene's extent:
/// ε_exact = 1e-6 · max(1, extent), ten times less than on meshes. Their hit points are within
/// a few units in the last place of the exact surface, which has no facets, so a shadow ray
/// barely above it does not meet its own surface again, and a shadow edge on it moves by the
/// offset only: with ε the 1,000-sphere benchmark disagreed with POV-Ray (which starts shadow
/// rays on the surface) on 483 pixels of its shadow edges, with ε_exact on 63. A mesh keeps ε:
/// its flat facets under interpolated normals shadow each other near the terminator when its
/// shadow rays start closer than that.
pub const EXACT_EPSILON_SCALE: f32 = 1e-6;

/// An offset of `epsilon` at least, grown far from the origin to [`OFFSET_PER_UNIT`] · the
/// largest coordinate of `p`.
#[inline]
fn grown(epsilon: f32, p: Vec3A) -> f32 {
    epsilon.max(p.abs().max_element() * OFFSET_PER_UNIT)
}

/// The part of a secondary ray's offset that grows with the distance of its origin from the
/// world's origin: 32 units in the last place of an f32 (2⁻²³ each), see [`Tracer::offset_at`].
pub const OFFSET_PER_UNIT: f32 = 32.0 / 8_388_608.0;

/// Traces rays through one scene. Cheap to create; shared by all threads of a render.
pub struct Tracer<'a> {
    pub(crate) scene: &'a Scene,
    pub(crate) frame: CameraFrame,
    /// Offset of secondary-ray origins along the normal, scaled to the scene.
    pub(crate) epsilon: f32,
    /// ε on spheres and planes ([`EXACT_EPSILON_SCALE`] · extent).
    pub(crate) exact_epsilon: f32,
    /// Whether any material transmits light (then shadow rays pass through it, attenuated).
    pub(crate) transparent: bool,
    /// Objects without bounds (planes), tested one by one.
    unbounded: Vec<usize>,
    /// A BVH over the bounded objects (spheres, meshes)...
    objects: Bvh,
    /// ...whose leaf position `i` holds object `bounded[i]`.
    bounded: Vec<usize>,
}

impl<'a> Tracer<'a> {
    /// A tracer for `scene` at its image size.
    #[must_use]
    pub fn new(scene: &'a Scene) -> Tracer<'a> {
        Tracer::cancellable(scene, None)
    }

    /// [`Tracer::new`], whose BVH build stops soon after `cancel` is set (the tracer then
    /// misses objects: only for a render being cancelled).
    #[must_use]
    pub fn cancellable(
        scene: &'a Scene,
        cancel: Option<&std::sync::atomic::AtomicBool>,
    ) -> Tracer<'a> {
        let frame = scene.camera.frame(scene.image.width, scene.image.height);
        let extent = scene
            .objects
            .iter()
            .map(|o| o.shape.extent())
            .fold(scene.camera.eye.abs().max_element(), f32::max);
        let (mut bounds, mut bounded, mut unbounded) = (Vec::new(), Vec::new(), Vec::new());
        for (i, o) in scene.objects.iter().enumerate() {
            match o.shape.bounds() {
                Some(b) => {
                    bounds.push(b);
                    bounded.push(i);
                }
                None => unbounded.push(i),
            }
        }
        let objects = Bvh::build_cancellable(&bounds, cancel);
        let bounded = objects
            .order()
            .iter()
            .map(|&k| bounded[k as usize])
            .collect();
        Tracer {
            unbounded,
            objects,
            bounded,
            scene,
            frame,
            epsilon: EPSILON_SCALE * extent.max(1.0),
            exact_epsilon: EXACT_EPSILON_SCALE * extent.max(1.0),
            transparent: scene
                .materials
                .iter()
                .any(|m| m.material.k_t != Vec3A::ZERO || cut_out(scene, m).is_some()),
        }
    }

    /// Whether the scene has unbounded objects (planes), which every ray may hit.
    #[must_use]
    pub(crate) fn has_unbounded(&self) -> bool {
        !self.unbounded.is_empty()
    }

    /// ε, the offset of secondary-ray origins along the normal ([`EPSILON_SCALE`] · extent).
    #[must_use]
    pub fn epsilon(&self) -> f32 {
        self.epsilon
    }

    /// The camera frame in use.
    #[must_use]
    pub fn frame(&self) -> &CameraFrame {
        &self.frame
    }

    /// The offset of secondary-ray origins at `p`: ε, or more far from the origin, where the
    /// rounding of `p` itself grows past ε (`OFFSET_PER_UNIT` · |p|, 32 units in the last place
    /// of p's largest coordinate). A plane seen at a grazing angle is hit 10⁴ units away, where
    /// p is only good to about 1e-3; with ε alone its shadow rays started below it.
    #[must_use]
    #[inline]
    pub fn offset_at(&self, p: Vec3A) -> f32 {
        grown(self.epsilon, p)
    }

    /// The offset of secondary-ray origins at `p` on `shape`: [`Tracer::offset_at`] on a
    /// mesh; on a sphere or a plane the same with ε_exact ([`EXACT_EPSILON_SCALE`]) for ε.
    #[must_use]
    #[inline]
    pub fn offset_on(&self, shape: &Shape, p: Vec3A) -> f32 {
        match shape {
            Shape::Mesh(_) => self.offset_at(p),
            Shape::Sphere(_) | Shape::Plane(_) => grown(self.exact_epsilon, p),
        }
    }

    /// The closest hit along `ray` with `t` in (`t_min`, `t_max`).
    #[must_use]
    #[inline]
    pub fn closest_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let objects = &self.scene.objects;
        let mut best: Option<Hit> = None;
        let mut t_far = t_max;
        for &object in &self.unbounded {
            if let Some(h) = objects[object].shape.intersect(ray, t_min, t_far) {
                t_far = h.t;
                best = Some(Hit {
                    t: h.t,
                    object,
                    shape: h,
                });
            }
        }
        self.objects.closest(ray, t_min, t_far, |i, t_far| {
            let object = self.bounded[i as usize];
            let h = objects[object].shape.intersect(ray, t_min, t_far)?;
            best = Some(Hit {
                t: h.t,
                object,
                shape: h,
            });
            Some(h.t)
        });
        best
    }

    /// Whether anything lies along `ray` with `t` in (0, `t_max`), trying the object in
    /// `last` first and leaving there the object that blocked the ray, if one did. Neighbouring
    /// shadow rays towards one light tend to be blocked by the same object (POV-Ray's light
    /// buffer works on the same observation); the answer is the same as [`Tracer::occluded`]'s.
    #[must_use]
    #[inline]
    pub(crate) fn occluded_from(&self, ray: &Ray, t_max: f32, last: &mut Option<u32>) -> bool {
        let objects = &self.scene.objects;
        if let Some(o) = *last {
            if objects[o as usize].shape.occludes(ray, 0.0, t_max) {
                return true;
            }
        }
        let mut blocker = None;
        let blocked = self.unbounded.iter().any(|&o| {
            let hit = objects[o].shape.occludes(ray, 0.0, t_max);
            if hit {
                blocker = Some(o as u32);
            }
            hit
        }) || self.objects.any(ray, 0.0, t_max, |i| {
            let o = self.bounded[i as usize];
            let hit = objects[o].shape.occludes(ray, 0.0, t_max);
            if hit {
                blocker = Some(o as u32);
            }
            hit
        });
        if blocked {
            *last = blocker;
        }
        blocked
    }

    /// The bounded objects a bundle of shadow rays can meet, into `out` (object indices): every
    /// ray of the bundle starts within `radius` of `center` and runs along `dir` for at most
    /// `length` (∞ for a directional light), ending within `radius` of `center + length·dir`.
    /// Such rays stay inside the capsule of that radius around the axis segment, so any object
    /// whose box, grown by `radius`, the axis misses is out of their reach. Returns `false`
    /// (and leaves `out` unspecified) past `limit` objects, where a list no longer pays.
    pub(crate) fn bundle_candidates(
        &self,
        center: Vec3A,
        radius: f32,
        dir: Vec3A,
        length: f32,
        limit: usize,
        out: &mut Vec<Candidate>,
    ) -> bool {
        out.clear();
        let over = std::cell::Cell::new(false);
        let objects = &self.scene.objects;
        let reaches = capsule_reaches(center, radius, dir, length);
        self.objects.collect(
            |lo, hi| !over.get() && reaches(lo, hi),
            |i| {
                if out.len() >= limit {
                    over.set(true);
                    return;
                }
                let object = self.bounded[i as usize];
                out.push(Candidate {
                    near: 0.0,
                    object: object as u32,
                    sphere: match &objects[object].shape {
                        Shape::Sphere(sp) => Some(*sp),
                        _ => None,
                    },
                });
            },
        );
        !over.get()
    }

    /// The unbounded objects (planes), tested one by one.
    pub(crate) fn unbounded(&self) -> impl Iterator<Item = &Shape> {
        self.unbounded.iter().map(|&o| &self.scene.objects[o].shape)
    }

    /// Where camera rays `rays` (a block of neighbouring samples, or a tile's corner rays) can
    /// go: in perspective they leave the eye inside a cone around their mean direction, in
    /// orthographic they run parallel from inside a disc. `None` for a cone too wide to help.
    fn camera_reach(&self, rays: &[Ray]) -> Option<Reach> {
        let first = rays.first()?;
        let forward = self.frame.forward;
        if self.frame.orthographic {
            let centre = rays.iter().fold(Vec3A::ZERO, |a, r| a + r.origin) / rays.len() as f32;
            let rho = rays
                .iter()
                .map(|r| (r.origin - centre).length())
                .fold(0.0, f32::max);
            let slack = 1e-5 * (centre.abs().max_element() + 1.0);
            return Some(Reach {
                apex: centre,
                axis: forward,
                sin_a: 0.0,
                cos_a: 1.0,
                rho: rho * 1.0001 + slack,
            });
        }
        let mean = rays
            .iter()
            .fold(Vec3A::ZERO, |a, r| a + r.dir)
            .normalize_or_zero();
        let cos = rays.iter().map(|r| r.dir.dot(mean)).fold(1.0, f32::min);
        // A little wider than the widest ray, for rounding.
        let angle = cos.clamp(-1.0, 1.0).acos() + 1e-4;
        if mean == Vec3A::ZERO || angle >= 1.4 {
            return None;
        }
        Some(Reach {
            apex: first.origin,
            axis: mean,
            sin_a: angle.sin(),
            cos_a: angle.cos(),
            rho: 0.0,
        })
    }

    /// The candidate entry for bounded object `object`, if `reach` can meet it.
    fn candidate(&self, object: usize, reach: &Reach) -> Option<Candidate> {
        let (eye, forward) = (self.frame.eye, self.frame.forward);
        let (sphere, near) = match &self.scene.objects[object].shape {
            Shape::Sphere(sp) => {
                if !reach.reaches(sp.center, sp.radius) {
                    return None;
                }
                // A hit lies beyond the sphere's nearest point, along any of the rays.
                let near = if self.frame.orthographic {
                    (sp.center - eye).dot(forward) - sp.radius
                } else {
                    (sp.center - eye).length() - sp.radius
                };
                (Some(*sp), near - 1e-4 * (near.abs() + 1.0))
            }
            _ => (None, f32::NEG_INFINITY),
        };
        Some(Candidate {
            near,
            object: object as u32,
            sphere,
        })
    }

    /// The objects the camera rays `rays` (a block of neighbouring samples, or a tile's
    /// corner rays, which bound all of its rays) can hit, into `out`, nearest possible hit
    /// first; `false` past `limit` objects (then use [`Tracer::closest_hit`]). A BVH node is
    /// kept when its bounding sphere reaches into the rays' cone or cylinder.
    pub(crate) fn camera_candidates(
        &self,
        rays: &[Ray],
        limit: usize,
        out: &mut Vec<Candidate>,
    ) -> bool {
        out.clear();
        let Some(reach) = self.camera_reach(rays) else {
            return false;
        };
        let over = std::cell::Cell::new(false);
        self.objects.collect(
            |lo, hi| !over.get() && reach.reaches((lo + hi) * 0.5, (hi - lo).length() * 0.5),
            |i| {
                if out.len() >= limit {
                    over.set(true);
                } else if let Some(c) = self.candidate(self.bounded[i as usize], &reach) {
                    out.push(c);
                }
            },
        );
        if over.get() {
            return false;
        }
        out.sort_by(|a, b| a.near.total_cmp(&b.near).then(a.object.cmp(&b.object)));
        true
    }

    /// [`Tracer::camera_candidates`] for rays inside the reach of a larger bundle whose
    /// candidates are `parent` (a block within a tile): those of `parent` the rays can meet,
    /// still nearest first.
    #[inline]
    pub(crate) fn camera_candidates_within(
        &self,
        rays: &[Ray],
        parent: &[Candidate],
        out: &mut Vec<Candidate>,
    ) {
        out.clear();
        match self.camera_reach(rays) {
            Some(reach) => out.extend(parent.iter().filter(|c| match &c.sphere {
                Some(sp) => reach.reaches(sp.center, sp.radius),
                None => true,
            })),
            None => out.extend_from_slice(parent),
        }
    }

    /// [`Tracer::closest_among`] for each of `rays` (a block's camera rays, which share
    /// `candidates`), pushed onto `out`: the same hits, found [`PACKET`] rays at a time.
    pub(crate) fn closest_among_each(
        &self,
        rays: &[Ray],
        candidates: &[Candidate],
        out: &mut Vec<Option<Hit>>,
        cancelled: impl Fn() -> bool,
    ) {
        if candidates.is_empty() && self.unbounded.is_empty() {
            out.extend(rays.iter().map(|_| None));
            return;
        }
        let objects = &self.scene.objects;
        for chunk in rays.chunks(PACKET) {
            // A packet through a dense mesh can take long: stop between packets when asked
            // (the hits are then meaningless, and the caller drops them).
            if cancelled() {
                out.extend(chunk.iter().map(|_| None));
                continue;
            }
            let mut packet = ClosestPacket::new(chunk);
            for &o in &self.unbounded {
                packet.shape(&objects[o].shape, o as u32);
            }
            for c in candidates {
                // Nearest first: past this one no ray can meet anything nearer.
                if packet.all_nearer_than(c.near) {
                    break;
                }
                match &c.sphere {
                    Some(sp) => packet.sphere(sp, c.object),
                    None => {
                        packet.shape_until(&objects[c.object as usize].shape, c.object, &cancelled)
                    }
                }
            }
            out.extend((0..chunk.len()).map(|i| {
                packet.hit(i).map(|(object, h)| Hit {
                    t: h.t,
                    object: object as usize,
                    shape: h,
                })
            }));
        }
    }

    #[cfg(test)]
    /// [`Tracer::closest_hit`] for a camera ray from t = 0 whose reachable bounded objects are
    /// `candidates` (from [`Tracer::camera_candidates`], nearest first): the same hit.
    #[must_use]
    #[inline]
    pub(crate) fn closest_among(&self, ray: &Ray, candidates: &[Candidate]) -> Option<Hit> {
        let objects = &self.scene.objects;
        let mut best: Option<Hit> = None;
        let mut t_far = f32::INFINITY;
        for &object in &self.unbounded {
            if let Some(h) = objects[object].shape.intersect(ray, 0.0, t_far) {
                t_far = h.t;
                best = Some(Hit {
                    t: h.t,
                    object,
                    shape: h,
                });
            }
        }
        for c in candidates {
            if c.near >= t_far {
                break;
            }
            let h = match &c.sphere {
                Some(sp) => sp.intersect(ray, 0.0, t_far).map(ShapeHit::at),
                None => objects[c.object as usize].shape.intersect(ray, 0.0, t_far),
            };
            if let Some(h) = h {
                t_far = h.t;
                best = Some(Hit {
                    t: h.t,
                    object: c.object as usize,
                    shape: h,
                });
            }
        }
        best
    }

    /// Whether anything lies along `ray` with `t` in (0, `t_max`).
    #[must_use]
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        let objects = &self.scene.objects;
        self.unbounded
            .iter()
            .any(|&o| objects[o].shape.occludes(ray, 0.0, t_max))
            || self.objects.any(ray, 0.0, t_max, |i| {
                objects[self.bounded[i as usize]]
                    .shape
                    .occludes(ray, 0.0, t_max)
            })
    }

    /// The index into [`Scene::materials`] of the material at a hit.
    #[inline]
    pub fn material_index(&self, hit: &Hit) -> usize {
        let object = &self.scene.objects[hit.object];
        match &object.shape {
            Shape::Mesh(mesh) => mesh.triangles[hit.shape.triangle as usize].material as usize,
            _ => object.material,
        }
    }

    /// The fraction of a light that reaches along a shadow ray: 1 if nothing is in the way, 0
    /// if an opaque surface is, and the product of the mean `k_t` of each transparent surface
    /// crossed otherwise — attenuated, not bent, as POV-Ray does. At most
    /// [`TRANSMITTANCE_SURFACES`] (16) surfaces are crossed; past that the ray counts as
    /// blocked.
    pub(crate) fn transmittance(&self, mut ray: Ray, mut t_max: f32) -> f32 {
        let mut fraction = 1.0;
        for _ in 0..TRANSMITTANCE_SURFACES {
            let Some(hit) = self.closest_hit(&ray, 0.0, t_max) else {
                return fraction;
            };
            match self.cross(&mut ray, &mut t_max, &hit) {
                Crossing::Blocked => return 0.0,
                Crossing::Through { clear, beyond } => {
                    fraction *= clear;
                    if !beyond {
                        return fraction;
                    }
                }
            }
        }
        0.0
    }

    /// A shadow ray reaching to `t_max` crosses the surface at `hit` ([`Tracer::transmittance`]'s
    /// step, also the packets'): how clear it is, and the ray going on from ε beyond it
    /// (written into `ray` and `t_max`).
    #[inline]
    pub(crate) fn cross(&self, ray: &mut Ray, t_max: &mut f32, hit: &Hit) -> Crossing {
        let named = &self.scene.materials[self.material_index(hit)];
        let p = ray.at(hit.t);
        let shape = &self.scene.objects[hit.object].shape;
        let normal = shape.normal_at(p, &hit.shape);
        let mut k_t = named.material.k_t;
        // A cut-out: k_t = 1 − (1 − k_t)·α, α the map's texel at the full-size level (a
        // shadow ray has no footprint), as the camera rays see it magnified.
        if let Some(map) = cut_out(self.scene, named) {
            if let Some(at) = shape.surface_uv(p, &hit.shape, normal, false) {
                let t = map.sample(at.uv, 0.0, self.scene.shading.texture_filter, &mut |_| {});
                let alpha = map.scalar(crate::texture::MapKind::D, t);
                k_t = Vec3A::ONE - (Vec3A::ONE - k_t) * alpha;
            }
        }
        let mean = (k_t.x + k_t.y + k_t.z) / 3.0;
        if mean <= 0.0 {
            return Crossing::Blocked;
        }
        // Go on from ε beyond the surface along its normal. (A step of ε along the ray
        // leaves a grazing ray within rounding of the surface, and it crossed the same
        // surface twice.)
        let beyond = if normal.dot(ray.dir) < 0.0 {
            -normal
        } else {
            normal
        };
        let origin = p + beyond * self.offset_at(p);
        let step = (origin - ray.origin).dot(ray.dir).max(hit.t);
        ray.origin = origin;
        *t_max -= step;
        Crossing::Through {
            clear: mean.min(1.0),
            beyond: *t_max > 0.0,
        }
    }
}

/// At most this many surfaces are crossed by one shadow ray ([`Tracer::transmittance`]); past
/// that it counts as blocked.
pub(crate) const TRANSMITTANCE_SURFACES: usize = 16;

/// What a shadow ray meets at a surface it crosses ([`Tracer::cross`]).
pub(crate) enum Crossing {
    /// An opaque surface (mean k_t ≤ 0): no light.
    Blocked,
    /// A clear one, letting `clear` (its mean k_t, at most 1) through; `beyond`: the ray
    /// still reaches on past it.
    Through { clear: f32, beyond: bool },
}

/// A material's `map_d`, when it applies (its transparency comes from `d`, and
/// `shading.textures` selects it).
pub(crate) fn cut_out<'s>(
    scene: &'s Scene,
    m: &'s crate::scene::NamedMaterial,
) -> Option<&'s crate::texture::TextureMap> {
    let maps = m.maps.as_deref()?;
    (maps.alpha && scene.shading.textures.applies(crate::texture::MapKind::D))
        .then(|| maps.get(crate::texture::MapKind::D))
        .flatten()
}

#[cfg(test)]
mod tests {
    use super::packet::{scene_walk, SceneAny, SceneWalk, PACKET};
    use super::Tracer;
    use crate::geometry::wide::{Sse4, WithWide, F16};
    use crate::geometry::Ray;
    use crate::Scene;
    use glam::Vec3A;
    use std::path::Path;

    /// The three ways the ray caster finds a camera ray's hit give the same hit: the BVH
    /// (`closest_hit`), the one-ray walk of a block's candidate list (`closest_among`, the
    /// statement of what the packets compute) and the packets of sixteen (`closest_among_each`,
    /// what renders use).
    #[test]
    fn packets_the_candidate_walk_and_the_bvh_find_the_same_hits() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut checked = (0usize, 0usize);
        for name in [
            "benches/scenes/spheres-1000-peer.toml",
            "scenes/phong-grid.toml",
            "scenes/teapot.toml",
            "scenes/cornell-box.toml",
            "scenes/glass-sphere.toml",
        ] {
            let mut scene = Scene::load(&root.join(name)).unwrap_or_else(|e| panic!("{e}"));
            (scene.image.width, scene.image.height) = (160, 90);
            let tracer = Tracer::new(&scene);
            let frame = tracer.frame;
            let (mut candidates, mut packed) = (Vec::new(), Vec::new());
            // Every 4 × 4 block of the image, as the ray caster's tiles form them.
            for by in (0..90).step_by(4) {
                for bx in (0..160).step_by(4) {
                    let rays: Vec<_> = (by..(by + 4).min(90))
                        .flat_map(|y| (bx..bx + 4).map(move |x| (x, y)))
                        .map(|(x, y)| frame.ray(x as f32 + 0.5, y as f32 + 0.5))
                        .collect();
                    if !tracer.camera_candidates(&rays, 64, &mut candidates) {
                        continue;
                    }
                    packed.clear();
                    tracer.closest_among_each(&rays, &candidates, &mut packed, || false);
                    assert_eq!(packed.len(), rays.len());
                    for (ray, &hit) in rays.iter().zip(&packed) {
                        let walked = tracer.closest_among(ray, &candidates);
                        let bvh = tracer.closest_hit(ray, 0.0, f32::INFINITY);
                        assert_eq!(hit, walked, "{name}: packet vs walk, {ray:?}");
                        assert_eq!(hit, bvh, "{name}: packet vs BVH, {ray:?}");
                        checked.0 += 1;
                        checked.1 += usize::from(hit.is_some());
                    }
                }
            }
        }
        // Hits and misses both, in numbers.
        assert!(
            checked.0 > 50_000 && checked.1 > checked.0 / 4,
            "{checked:?}"
        );
    }

    /// Scene `name` (from the repository's root) at `w × h`.
    fn scene_at(name: &str, w: u32, h: u32) -> Scene {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut scene = Scene::load(&root.join(name)).unwrap_or_else(|e| panic!("{e}"));
        (scene.image.width, scene.image.height) = (w, h);
        scene
    }

    /// Every pixel centre's camera hit, row by row: (pixel column, camera ray, hit point,
    /// geometric normal facing the ray, the offset of rays leaving there).
    fn camera_hits(tracer: &Tracer) -> Vec<(u32, Ray, Vec3A, Vec3A, f32)> {
        let (w, h) = (tracer.scene.image.width, tracer.scene.image.height);
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let ray = tracer.frame.ray(x as f32 + 0.5, y as f32 + 0.5);
                let Some(hit) = tracer.closest_hit(&ray, 0.0, f32::INFINITY) else {
                    continue;
                };
                let p = ray.at(hit.t);
                let shape = &tracer.scene.objects[hit.object].shape;
                let n = shape.normal_at(p, &hit.shape);
                let n = if n.dot(ray.dir) < 0.0 { n } else { -n };
                out.push((x, ray, p, n, tracer.offset_on(shape, p)));
            }
        }
        out
    }

    /// A shadow ray and its reach.
    type ShadowRay = (Ray, f32);

    /// Every camera hit's shadow ray towards every light, from the hit's offset origin as the
    /// scalar path casts it, and the same ray stopped short at `short(x)` of its reach (∞
    /// counted as 20; `x` the hit's column): inside a pane or a sphere, or before it.
    fn shadow_rays(tracer: &Tracer, short: impl Fn(u32) -> f32) -> Vec<ShadowRay> {
        let mut rays = Vec::new();
        for (x, _, p, n, off) in camera_hits(tracer) {
            let origin = p + n * off;
            for light in &tracer.scene.lights {
                let s = light.sample(p);
                let reach = if s.distance.is_finite() {
                    (s.distance - tracer.epsilon).max(0.0)
                } else {
                    f32::INFINITY
                };
                rays.push((Ray::new(origin, s.l), reach));
                let whole = if reach.is_finite() { reach } else { 20.0 };
                rays.push((Ray::new(origin, s.l), whole * short(x)));
            }
        }
        rays
    }

    /// `rays` sixteen at a time: each packet's lanes (all but those the packet's index modulo
    /// `every` leaves out, as bits), its rays padded with its first, and the rays themselves.
    fn packets(
        rays: &[ShadowRay],
        every: u16,
    ) -> impl Iterator<Item = (u16, [ShadowRay; PACKET], &[ShadowRay])> {
        rays.chunks(PACKET).enumerate().map(move |(c, chunk)| {
            let lanes = (u16::MAX >> (PACKET - chunk.len())) & !(c as u16 % every);
            let all = std::array::from_fn(|k| chunk.get(k).copied().unwrap_or(chunk[0]));
            (lanes, all, chunk)
        })
    }

    /// The secondary rays' packets (`closest_hits`) find `closest_hit`'s hits, to the bit, on
    /// scenes of spheres, planes and meshes: every camera hit's mirror ray, its ray through
    /// the surface and the camera ray going on from the hit point, in the order a level lists
    /// them, and the same rays shuffled (no
    /// coherence, mixed signs in every packet), from ε as the integrator traces them.
    #[test]
    fn secondary_packets_find_the_one_ray_hits() {
        let (mut checked, mut hits) = (0usize, 0usize);
        for name in [
            "benches/scenes/spheres-1000-glass.toml",
            "scenes/glass-sphere.toml",
            "scenes/mirror-ball.toml",
            "scenes/water-pane.toml",
            "scenes/teapot.toml",
            "scenes/cornell-box.toml",
            "scenes/spot.toml",
        ] {
            let scene = scene_at(name, 120, 68);
            let tracer = Tracer::new(&scene);
            let mut rays = Vec::new();
            for (_, ray, p, n, off) in camera_hits(&tracer) {
                let mirror = ray.dir - 2.0 * ray.dir.dot(n) * n;
                rays.push(Ray::new(p + n * off, mirror.normalize()));
                rays.push(Ray::new(p - n * off, ray.dir));
                // From the hit point itself: its own surface within rounding of t = 0, which
                // only t_min = ε keeps out.
                rays.push(Ray::new(p, ray.dir));
            }
            // The same rays in a scrambled order (a fixed stride through them).
            let stride = 7919 % rays.len().max(1);
            let scrambled: Vec<_> = (0..rays.len())
                .map(|i| rays[(i * stride.max(1)) % rays.len()])
                .collect();
            for set in [&rays, &scrambled] {
                let mut packed = Vec::new();
                tracer.closest_hits(set, tracer.epsilon, &mut packed);
                assert_eq!(packed.len(), set.len());
                // The baseline lanes too, whichever `wide::run` chose on this CPU.
                for (c, chunk) in set.chunks(PACKET).enumerate() {
                    let mut best = [None; PACKET];
                    scene_walk::<Sse4>(SceneWalk {
                        tracer: &tracer,
                        rays: chunk,
                        lanes: u16::MAX,
                        t_min: tracer.epsilon,
                        reach: &mut F16::splat(f32::INFINITY),
                        best: &mut best,
                    });
                    assert_eq!(
                        best[..chunk.len()],
                        packed[c * PACKET..c * PACKET + chunk.len()],
                        "{name}: SSE2 and {}",
                        crate::geometry::wide::instruction_set()
                    );
                }
                for (ray, hit) in set.iter().zip(&packed) {
                    let one = tracer.closest_hit(ray, tracer.epsilon, f32::INFINITY);
                    assert_eq!(*hit, one, "{name}: {ray:?}");
                    checked += 1;
                    hits += usize::from(one.is_some());
                }
            }
        }
        assert!(
            checked > 50_000 && hits > checked / 4 && hits < checked * 19 / 20,
            "{hits} hits of {checked}"
        );
    }

    /// Shadow rays through glass in packets (`transmittance_packet`) let through what
    /// `transmittance` lets through, to the bit: from every camera hit of the glass scenes
    /// towards every light, sixteen neighbouring rays a packet, some lanes left out.
    #[test]
    fn transmittance_packets_are_the_one_ray_fractions() {
        let (mut checked, mut partial) = (0usize, 0usize);
        for name in [
            "benches/scenes/spheres-1000-glass.toml",
            "scenes/glass-sphere.toml",
            "scenes/water-pane.toml",
        ] {
            let scene = scene_at(name, 160, 90);
            let tracer = Tracer::new(&scene);
            assert!(tracer.transparent, "{name}");
            let rays = shadow_rays(&tracer, |x| 0.05 * (1 + x % 7) as f32);
            for (lanes, all, chunk) in packets(&rays, 5) {
                let got = tracer.transmittance_packet(&all.map(|r| r.0), &all.map(|r| r.1), lanes);
                for (k, &(ray, reach)) in chunk.iter().enumerate() {
                    if lanes & (1 << k) == 0 {
                        continue;
                    }
                    let one = tracer.transmittance(ray, reach);
                    assert_eq!(
                        got[k].to_bits(),
                        one.to_bits(),
                        "{name}: {ray:?} to {reach}"
                    );
                    checked += 1;
                    partial += usize::from(one > 0.0 && one < 1.0);
                }
            }
        }
        // Rays through glass (neither all light nor none), in numbers.
        assert!(
            checked > 30_000 && partial > 1_000,
            "{partial} of {checked}"
        );
    }

    /// Shadow rays walking the objects' BVH together (`objects_block`, the shadow packets'
    /// way past `PACKET_LIMIT` candidates) are blocked exactly when one of the bounded objects
    /// lies across the ray alone (`Bvh::any` with `occludes`, the bounded part of `occluded`):
    /// from every camera hit towards every light, whole and stopped short, sixteen
    /// neighbouring rays a packet, some lanes left out; in the widest lanes and in SSE's.
    #[test]
    fn shadow_rays_walking_together_are_blocked_as_alone() {
        let (mut checked, mut blocked) = (0usize, 0usize);
        for name in [
            "benches/scenes/spheres-1000-peer.toml",
            "scenes/teapot.toml",
            "scenes/cornell-box.toml",
            "scenes/spot.toml",
        ] {
            let scene = scene_at(name, 160, 90);
            let tracer = Tracer::new(&scene);
            let rays = shadow_rays(&tracer, |x| 0.1 * (1 + x % 5) as f32);
            let objects = &tracer.scene.objects;
            for (lanes, all, chunk) in packets(&rays, 7) {
                let (rays, t_max) = (all.map(|r| r.0), F16(all.map(|r| r.1)));
                let got = tracer.objects_block(&rays, lanes, &t_max);
                let sse = SceneAny {
                    tracer: &tracer,
                    rays: &rays,
                    lanes,
                    t_max: &t_max,
                }
                .with::<Sse4>();
                assert_eq!(got, sse, "{name}: SSE2 and the widest lanes");
                assert_eq!(got & !lanes, 0, "{name}: a lane not asked about");
                for (k, &(ray, reach)) in chunk.iter().enumerate() {
                    if lanes & (1 << k) == 0 {
                        continue;
                    }
                    let one = tracer.objects.any(&ray, 0.0, reach, |i| {
                        objects[tracer.bounded[i as usize]]
                            .shape
                            .occludes(&ray, 0.0, reach)
                    });
                    assert_eq!(got & (1 << k) != 0, one, "{name}: {ray:?} to {reach}");
                    checked += 1;
                    blocked += usize::from(one);
                }
            }
        }
        assert!(
            checked > 50_000 && blocked > checked / 10 && blocked < checked * 9 / 10,
            "{blocked} blocked of {checked}"
        );
    }
}
