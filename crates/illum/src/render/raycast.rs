//! The ray caster: closest hits, shadow rays, and the shading of what a ray sees.

use super::packet::{ClosestPacket, PACKET};
use crate::camera::CameraFrame;
use crate::geometry::{Bvh, Ray, Shape, ShapeHit, Sphere};
use crate::scene::{Atmosphere, DepthDistance, Interpolation, Scene, ViewerMode};
use glam::Vec4;
use illum_shading::{
    reflect_dir, refract, schlick, schlick_f0, shade_each, LightTerms, Material, Model, Settings,
    Shade, SurfacePoint, Vec3A,
};

/// What [`Tracer::surface`] finds at a hit.
pub(super) struct Surface {
    pub(super) p: Vec3A,
    pub(super) normal: Vec3A,
    pub(super) side: f32,
    pub(super) material: usize,
    pub(super) settings: Settings,
    pub(super) facing: f32,
}

/// An object a block of camera rays may hit (see [`Tracer::camera_candidates`]).
#[derive(Clone, Copy, Debug)]
pub struct Candidate {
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
pub struct SphereQuad {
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
    pub fn pack(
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
    pub(super) fn near_segment(&self, center: Vec3A, radius: f32, dir: Vec3A, length: f32) -> u32 {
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
    pub(super) fn sphere(&self, k: usize) -> Sphere {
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

/// Everything about the shading of one camera sample, for explanations and passes.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The primary ray.
    pub ray: Ray,
    /// What it hit, if anything.
    pub hit: Option<Hit>,
    /// The shaded point (normal on the side facing the ray).
    pub point: Option<SurfacePoint>,
    /// The geometric normal before it was turned towards the ray.
    pub normal: Vec3A,
    /// The terms of the lighting equation.
    pub shade: Shade,
    /// Per-light numbers, in light order.
    pub lights: Vec<LightTerms>,
    /// Distance used by the depth cue or fog (eye-plane or radial).
    pub depth: f32,
    /// `s0` of the depth cue or `f` of fog; 1 without either.
    pub s0: f32,
    /// The colour after lighting (and the per-vertex clamp in `gl`), before the atmosphere.
    pub lit: Vec3A,
    /// `k_r I_reflected` (weighted, before the atmosphere).
    pub reflected: Vec3A,
    /// `k_t I_transmitted` (weighted, before the atmosphere).
    pub transmitted: Vec3A,
    /// The final colour of the sample.
    pub color: Vec3A,
}

/// The offset of secondary-ray origins, relative to the scene's extent: ε = 1e-5 · max(1,
/// extent). A hundred times f32's rounding of a hit point at that extent (2^-24 · extent · a
/// few), and small enough that shadow and reflection edges move by well under a pixel: with
/// 1e-4 the 1,000-sphere benchmark's shadow edges sat 0.2 px from POV-Ray's, which starts
/// shadow rays at P itself and skips hits closer than 1e-3.
pub const EPSILON_SCALE: f32 = 1e-5;

/// The part of a secondary ray's offset that grows with the distance of its origin from the
/// world's origin: 32 units in the last place of an f32 (2⁻²³ each), see [`Tracer::offset_at`].
pub const OFFSET_PER_UNIT: f32 = 32.0 / 8_388_608.0;

/// Traces rays through one scene. Cheap to create; shared by all threads of a render.
pub struct Tracer<'a> {
    pub(super) scene: &'a Scene,
    pub(super) frame: CameraFrame,
    /// `V` for an infinite viewer.
    v_infinite: Vec3A,
    /// Offset of secondary-ray origins along the normal, scaled to the scene.
    pub(super) epsilon: f32,
    /// Whether any material transmits light (then shadow rays pass through it, attenuated).
    pub(super) transparent: bool,
    /// Whether a camera hit can spawn a secondary ray: some material reflects or transmits,
    /// and `max_depth > 0`.
    pub(super) any_secondary: bool,
    /// Objects without bounds (planes), tested one by one.
    unbounded: Vec<usize>,
    /// A BVH over the bounded objects (spheres, meshes)...
    objects: Bvh,
    /// ...whose leaf position `i` holds object `bounded[i]`.
    bounded: Vec<usize>,
    /// The scene's materials, contiguous, as the batched shading reads them.
    pub(super) materials: Vec<Material>,
}

impl<'a> Tracer<'a> {
    /// A tracer for `scene` at its image size.
    #[must_use]
    pub fn new(scene: &'a Scene) -> Tracer<'a> {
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
        let objects = Bvh::build(&bounds);
        let bounded = objects
            .order()
            .iter()
            .map(|&k| bounded[k as usize])
            .collect();
        Tracer {
            materials: scene.materials.iter().map(|m| m.material).collect(),
            unbounded,
            objects,
            bounded,
            scene,
            frame,
            v_infinite: -frame.forward,
            epsilon: EPSILON_SCALE * extent.max(1.0),
            transparent: scene
                .materials
                .iter()
                .any(|m| m.material.k_t != Vec3A::ZERO),
            any_secondary: scene.shading.max_depth > 0
                && scene
                    .materials
                    .iter()
                    .any(|m| m.material.k_r != Vec3A::ZERO || m.material.k_t != Vec3A::ZERO),
        }
    }

    /// Whether the scene has unbounded objects (planes), which every ray may hit.
    #[must_use]
    pub(super) fn has_unbounded(&self) -> bool {
        !self.unbounded.is_empty()
    }

    /// ε, the offset of secondary-ray origins along the normal ([`EPSILON_SCALE`] · extent).
    #[must_use]
    pub fn epsilon(&self) -> f32 {
        self.epsilon
    }

    /// The offset of secondary-ray origins at `p`: ε, or more far from the origin, where the
    /// rounding of `p` itself grows past ε (`OFFSET_PER_UNIT` · |p|, 32 units in the last place
    /// of p's largest coordinate). A plane seen at a grazing angle is hit 10⁴ units away, where
    /// p is only good to about 1e-3; with ε alone its shadow rays started below it.
    #[must_use]
    #[inline]
    pub fn offset_at(&self, p: Vec3A) -> f32 {
        self.epsilon.max(p.abs().max_element() * OFFSET_PER_UNIT)
    }

    /// The camera frame in use.
    #[must_use]
    pub fn frame(&self) -> &CameraFrame {
        &self.frame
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
    pub fn occluded_from(&self, ray: &Ray, t_max: f32, last: &mut Option<u32>) -> bool {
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
    pub fn bundle_candidates(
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
    pub(super) fn unbounded(&self) -> impl Iterator<Item = &Shape> {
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
    pub fn camera_candidates(&self, rays: &[Ray], limit: usize, out: &mut Vec<Candidate>) -> bool {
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
    pub fn camera_candidates_within(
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
    pub fn closest_among_each(
        &self,
        rays: &[Ray],
        candidates: &[Candidate],
        out: &mut Vec<Option<Hit>>,
    ) {
        if candidates.is_empty() && self.unbounded.is_empty() {
            out.extend(rays.iter().map(|_| None));
            return;
        }
        let objects = &self.scene.objects;
        for chunk in rays.chunks(PACKET) {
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
                    None => packet.shape(&objects[c.object as usize].shape, c.object),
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

    /// [`Tracer::closest_hit`] for a camera ray from t = 0 whose reachable bounded objects are
    /// `candidates` (from [`Tracer::camera_candidates`], nearest first): the same hit.
    #[must_use]
    #[inline]
    pub fn closest_among(&self, ray: &Ray, candidates: &[Candidate]) -> Option<Hit> {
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
                Some(sp) => sp.intersect(ray, 0.0, t_far).map(|t| ShapeHit {
                    t,
                    triangle: 0,
                    u: 0.0,
                    v: 0.0,
                }),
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

    /// The colour of pixel (`x`, `y`): the mean of its N×N regular sub-pixel samples.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Vec3A {
        let n = self.scene.image.samples;
        if n == 1 {
            return self.color(x as f32 + 0.5, y as f32 + 0.5);
        }
        let mut sum = Vec3A::ZERO;
        for (sx, sy) in self.sample_positions(x, y) {
            sum += self.color(sx, sy);
        }
        sum / (n * n) as f32
    }

    /// The image positions of pixel (`x`, `y`)'s samples, row by row: `(x + (a + 0.5)/N,
    /// y + (b + 0.5)/N)` for `N = image.samples`; the centre alone when `N = 1`.
    pub fn sample_positions(&self, x: u32, y: u32) -> impl Iterator<Item = (f32, f32)> {
        let n = self.scene.image.samples;
        let step = 1.0 / n as f32;
        (0..n).flat_map(move |b| {
            (0..n).map(move |a| {
                (
                    x as f32 + (a as f32 + 0.5) * step,
                    y as f32 + (b as f32 + 0.5) * step,
                )
            })
        })
    }

    /// The colour seen at image position (`x`, `y`) in pixels.
    #[must_use]
    #[inline]
    pub fn color(&self, x: f32, y: f32) -> Vec3A {
        self.trace(&self.frame.ray(x, y), false).color
    }

    /// Everything about the sample at image position (`x`, `y`): what `explain` prints. The
    /// colour is the one [`Tracer::color`] returns, computed by the same code.
    #[must_use]
    pub fn sample(&self, x: f32, y: f32) -> Sample {
        self.trace(&self.frame.ray(x, y), true)
    }

    fn trace(&self, ray: &Ray, record: bool) -> Sample {
        self.trace_at(ray, 0, record)
    }

    /// The sample seen along `ray` at recursion `depth` (0 for camera rays).
    fn trace_at(&self, ray: &Ray, depth: u32, record: bool) -> Sample {
        let t_min = if depth == 0 { 0.0 } else { self.epsilon };
        let hit = self.closest_hit(ray, t_min, f32::INFINITY);
        self.shade_hit(ray, hit, depth, record)
    }

    /// Shade what a ray found: the local model at the hit, the ray-traced terms below
    /// `max_depth`, and (for camera rays, `depth` 0) the depth cue or fog. `None` is the
    /// background. This is where any visibility strategy hands over: the ray caster finds
    /// `hit` by [`Tracer::closest_hit`], the rasterizer by its depth buffer, and both get the
    /// same colour from here. With `record`, the sample keeps every light's numbers.
    #[must_use]
    pub fn shade_hit(&self, ray: &Ray, hit: Option<Hit>, depth: u32, record: bool) -> Sample {
        let scene = self.scene;
        let Some(hit) = hit else {
            return Sample {
                ray: *ray,
                hit: None,
                point: None,
                normal: Vec3A::ZERO,
                shade: Shade::default(),
                lights: Vec::new(),
                depth: f32::INFINITY,
                s0: 1.0,
                lit: scene.image.background,
                reflected: Vec3A::ZERO,
                transmitted: Vec3A::ZERO,
                color: scene.image.background,
            };
        };
        let primary = depth == 0;
        let object = &scene.objects[hit.object];
        let Surface {
            p,
            normal,
            side,
            material: material_index,
            settings,
            facing,
        } = self.surface(ray, &hit);
        let named = &scene.materials[material_index];
        let material = &named.material;
        let mut lights = Vec::new();
        let record_lights = record.then_some(&mut lights);
        let (point, shade, lit) = match (&object.shape, scene.shading.interpolation) {
            (Shape::Mesh(mesh), Interpolation::Flat) => {
                let [a, b, c] = mesh.corners(hit.shape.triangle);
                let centroid = (a + b + c) / 3.0;
                let v = self.view_at(centroid, ray, primary);
                let point = SurfacePoint::new(centroid, facing * normal, v);
                let (shade, lit) = self.evaluate(&settings, material, &point, record_lights);
                (point, shade, lit)
            }
            (Shape::Mesh(mesh), Interpolation::Gouraud) => {
                let tri = hit.shape.triangle;
                let corners = mesh.corners(tri);
                let normals = mesh.corner_normals(tri);
                let w = [1.0 - hit.shape.u - hit.shape.v, hit.shape.u, hit.shape.v];
                let mut shade = Shade::default();
                let mut lit = Vec3A::ZERO;
                for k in 0..3 {
                    let v = self.view_at(corners[k], ray, primary);
                    let vertex = SurfacePoint::new(corners[k], facing * normals[k], v);
                    let (s, l) = self.evaluate(&settings, material, &vertex, None);
                    shade.emission += w[k] * s.emission;
                    shade.ambient += w[k] * s.ambient;
                    shade.diffuse += w[k] * s.diffuse;
                    shade.specular += w[k] * s.specular;
                    lit += w[k] * l;
                }
                let n = facing * mesh.shading_normal(tri, hit.shape.u, hit.shape.v);
                (
                    SurfacePoint::new(p, n, self.view_at(p, ray, primary)),
                    shade,
                    lit,
                )
            }
            (shape, _) => {
                let n = self.smooth_normal(shape, &hit, facing, normal);
                let point = SurfacePoint::new(p, n, self.view_at(p, ray, primary));
                let (shade, lit) = self.evaluate(&settings, material, &point, record_lights);
                (point, shade, lit)
            }
        };
        // The ray-traced terms: I = I_local + k_r I_reflected + k_t I_transmitted.
        let geometric = side * normal;
        let (reflected, transmitted) = if depth < scene.shading.max_depth {
            self.secondary(ray, p, geometric, normal, material, named.fresnel, depth)
        } else {
            (Vec3A::ZERO, Vec3A::ZERO)
        };
        let total = lit + reflected + transmitted;
        let (z, s0, color) = if primary {
            self.atmosphere(p, total)
        } else {
            (hit.t, 1.0, total)
        };
        Sample {
            ray: *ray,
            hit: Some(hit),
            point: Some(point),
            normal,
            shade,
            lights,
            depth: z,
            s0,
            lit,
            reflected,
            transmitted,
            color,
        }
    }

    /// The surface a ray's hit shades: the point, the outward normal, the side the ray came
    /// from (±1), the material and its settings, and `facing`, the sign the shading normal gets:
    /// turned to the ray, outside `gl`, whose one-sided lighting shades a back face with its
    /// front normal as OpenGL does. [`Tracer::shade_hit`] and `shade_hits` both start here.
    #[inline]
    pub(super) fn surface(&self, ray: &Ray, hit: &Hit) -> Surface {
        let shape = &self.scene.objects[hit.object].shape;
        let p = ray.at(hit.t);
        let normal = shape.normal_at(p, &hit.shape);
        let side = if normal.dot(ray.dir) > 0.0 { -1.0 } else { 1.0 };
        let material = self.material_index(hit);
        let settings = self.scene.settings_for(material);
        let facing = if settings.model == Model::Gl {
            1.0
        } else {
            side
        };
        Surface {
            p,
            normal,
            side,
            material,
            settings,
            facing,
        }
    }

    /// The shading normal of a hit shaded at its own point (not flat or Gouraud): a mesh's
    /// interpolated normal, another shape's `normal`, times `facing`.
    #[inline]
    pub(super) fn smooth_normal(
        &self,
        shape: &Shape,
        hit: &Hit,
        facing: f32,
        normal: Vec3A,
    ) -> Vec3A {
        match shape {
            Shape::Mesh(mesh) => {
                facing * mesh.shading_normal(hit.shape.triangle, hit.shape.u, hit.shape.v)
            }
            _ => facing * normal,
        }
    }

    /// The reflected and transmitted contributions `k_r I_r` and `k_t I_t` at `p`, where
    /// `n` is the geometric normal on the side the ray came from and `outward` the shape's
    /// outward normal. Inside/outside is the sign of `outward·d`: entering, `η = 1/ior`;
    /// leaving, `η = ior`. Total internal reflection sends the transmitted share into the
    /// reflected ray. With Fresnel (MTL illum 5 and 7, or `shading.fresnel`), Schlick's F
    /// splits the energy: reflected `F (k_r + k_t)`, transmitted `(1 − F) k_t`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn secondary(
        &self,
        ray: &Ray,
        p: Vec3A,
        n: Vec3A,
        outward: Vec3A,
        material: &Material,
        fresnel: bool,
        depth: u32,
    ) -> (Vec3A, Vec3A) {
        let (k_r, k_t) = (material.k_r, material.k_t);
        if k_r == Vec3A::ZERO && k_t == Vec3A::ZERO {
            return (Vec3A::ZERO, Vec3A::ZERO);
        }
        let entering = outward.dot(ray.dir) < 0.0;
        let eta = if entering {
            1.0 / material.ior
        } else {
            material.ior
        };
        let cos_i = (-ray.dir.dot(n)).clamp(0.0, 1.0);
        // The refracted direction, also needed for the Fresnel angle when nothing transmits.
        let direction = refract(ray.dir, n, eta);
        let refracted = if k_t == Vec3A::ZERO { None } else { direction };
        let (mut w_r, mut w_t) = (k_r, k_t);
        if fresnel || self.scene.shading.fresnel {
            let (eta_i, eta_t) = if entering {
                (1.0, material.ior)
            } else {
                (material.ior, 1.0)
            };
            let f = match direction {
                // Total internal reflection: everything reflects.
                None => 1.0,
                // Schlick's form takes the angle on the side of the lower index.
                Some(t) => {
                    let cos = if eta_i > eta_t {
                        t.dot(-n).abs()
                    } else {
                        cos_i
                    };
                    schlick(cos, schlick_f0(eta_i, eta_t))
                }
            };
            w_r = f * (k_r + k_t);
            w_t = (1.0 - f) * k_t;
        }
        if direction.is_none() {
            // Total internal reflection: the transmitted share goes into the reflection.
            w_r += w_t;
            w_t = Vec3A::ZERO;
        }
        let reflected = if w_r == Vec3A::ZERO {
            Vec3A::ZERO
        } else {
            let r = Ray::new(
                p + n * self.offset_at(p),
                reflect_dir(ray.dir, n).normalize(),
            );
            w_r * self.trace_at(&r, depth + 1, false).color
        };
        let transmitted = match refracted {
            Some(t) if w_t != Vec3A::ZERO => {
                let r = Ray::new(p - n * self.offset_at(p), t);
                w_t * self.trace_at(&r, depth + 1, false).color
            }
            _ => Vec3A::ZERO,
        };
        (reflected, transmitted)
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
    /// crossed otherwise — attenuated, not bent, as POV-Ray does. At most 16 surfaces are
    /// crossed; past that the ray counts as blocked.
    pub(super) fn transmittance(&self, mut ray: Ray, mut t_max: f32) -> f32 {
        let mut fraction = 1.0;
        for _ in 0..16 {
            let Some(hit) = self.closest_hit(&ray, 0.0, t_max) else {
                return fraction;
            };
            let k_t = self.scene.materials[self.material_index(&hit)].material.k_t;
            let mean = (k_t.x + k_t.y + k_t.z) / 3.0;
            if mean <= 0.0 {
                return 0.0;
            }
            fraction *= mean.min(1.0);
            // Go on from ε beyond the surface along its normal. (A step of ε along the ray
            // leaves a grazing ray within rounding of the surface, and it crossed the same
            // surface twice.)
            let p = ray.at(hit.t);
            let normal = self.scene.objects[hit.object]
                .shape
                .normal_at(p, &hit.shape);
            let beyond = if normal.dot(ray.dir) < 0.0 {
                -normal
            } else {
                normal
            };
            let origin = p + beyond * self.offset_at(p);
            let step = (origin - ray.origin).dot(ray.dir).max(hit.t);
            ray.origin = origin;
            t_max -= step;
            if t_max <= 0.0 {
                return fraction;
            }
        }
        0.0
    }

    /// Depth cue or fog on a camera ray's colour: the distance used, the scale, the result.
    pub(super) fn atmosphere(&self, p: Vec3A, c: Vec3A) -> (f32, f32, Vec3A) {
        match &self.scene.atmosphere {
            None => (self.eye_plane_depth(p), 1.0, c),
            Some(Atmosphere::DepthCue(cue, distance)) => {
                let z0 = match distance {
                    DepthDistance::EyePlane => self.eye_plane_depth(p),
                    DepthDistance::Radial => (p - self.frame.eye).length(),
                };
                let s0 = cue.s0(z0);
                (z0, s0, s0 * c + (1.0 - s0) * cue.color)
            }
            Some(Atmosphere::Fog(fog)) => {
                let z = self.eye_plane_depth(p);
                let f = fog.factor(z);
                (z, f, f * c + (1.0 - f) * fog.color)
            }
        }
    }

    /// `V` at `p`: back along the primary ray for a local viewer (towards the eye in
    /// perspective, the constant view direction in orthographic), the constant for an infinite one.
    /// For a secondary ray it is always back along that ray.
    #[inline]
    pub(super) fn view_at(&self, p: Vec3A, ray: &Ray, primary: bool) -> Vec3A {
        match self.scene.shading.viewer {
            _ if !primary => -ray.dir,
            ViewerMode::Infinite => self.v_infinite,
            ViewerMode::Local if self.frame.orthographic => -ray.dir,
            ViewerMode::Local => (self.frame.eye - p).normalize_or(-ray.dir),
        }
    }

    /// Shade one point, with shadow rays if the scene asks; returns the terms and the lit colour
    /// (clamped per evaluation under `gl`, as OpenGL clamps per vertex).
    #[inline]
    fn evaluate(
        &self,
        settings: &Settings,
        material: &Material,
        point: &SurfacePoint,
        record: Option<&mut Vec<LightTerms>>,
    ) -> (Shade, Vec3A) {
        let scene = self.scene;
        let origin = point.p + point.n * self.offset_at(point.p);
        let shadows = scene.shading.shadows;
        let mut record = record;
        let shade = shade_each(
            settings,
            material,
            &scene.lights,
            point,
            |_, s| {
                if !shadows {
                    return 1.0;
                }
                let t_max = if s.distance.is_finite() {
                    (s.distance - self.epsilon).max(0.0)
                } else {
                    f32::INFINITY
                };
                let ray = Ray::new(origin, s.l);
                // Unoccluded rays (most) need only the any-hit search; with transparent
                // surfaces an occluded one then finds how much gets through.
                if !self.occluded(&ray, t_max) {
                    1.0
                } else if self.transparent {
                    self.transmittance(ray, t_max)
                } else {
                    0.0
                }
            },
            |t| {
                if let Some(r) = record.as_deref_mut() {
                    r.push(*t);
                }
            },
        );
        let mut lit = shade.color();
        if settings.model == Model::Gl {
            lit = lit.clamp(Vec3A::ZERO, Vec3A::ONE);
        }
        (shade, lit)
    }

    #[inline]
    fn eye_plane_depth(&self, p: Vec3A) -> f32 {
        (p - self.frame.eye).dot(self.frame.forward)
    }
}
