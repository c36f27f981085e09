//! Shading many camera hits at once: the fast path of a render.
//!
//! [`Tracer::shade_hits`] gives every camera sample the colour [`Tracer::shade_hit`] gives it
//! (within a few units in the last place: see `illum_shading::shade_batch`), but it first
//! gathers the hits of a tile into structure-of-arrays batches, one per shading model, and
//! evaluates the lecture's equation sixteen points at a time. Shadow rays, reflection,
//! refraction and the atmosphere are the scalar path's own functions, called per hit.
//! `explain` and `--passes` keep the scalar path, which records every term.

use super::packet::{PacketPoints, ShadowPacket, PACKET};
use super::raycast::{Candidate, Hit, SphereQuad, Tracer};
use crate::geometry::{Ray, Shape, Sphere};
use crate::scene::Interpolation;
use illum_shading::{
    shade_batch, LightKind, LightSample, Material, Model, PointBatch, SurfacePoint, Unshadowed,
    Vec3A, Visibility, LANES,
};

/// Reusable buffers for [`Tracer::shade_hits`]: one per thread, kept across tiles so the hot
/// loop allocates nothing after the first tile.
#[derive(Default)]
pub struct ShadeScratch {
    /// One group per shading model (indexed like `Model::ALL`).
    groups: Vec<Group>,
    /// Per light: the object that last blocked a shadow ray towards it (for the rays that
    /// fall back to one-by-one tests).
    last_occluder: Vec<Option<u32>>,
    /// Shadow-ray answers per (block of [`LANES`] entries, light), found on first use.
    shadows: Shadows,
}

/// The shadow rays of a group's hits, tested in packets: one per block of [`LANES`]
/// neighbouring hits and light, against the objects the block's capsule can meet.
#[derive(Default)]
struct Shadows {
    /// Per (block, light): not tested yet, or which lanes were tested and which are blocked.
    state: Vec<Answer>,
    /// Per light: the spans of `quads` and `others` holding every object the group's (a
    /// tile's) rays towards it can meet, once found (`Some(None)`: too many; then each block
    /// walks the BVH).
    tile: Vec<Option<Option<TileList>>>,
    quads: Vec<SphereQuad>,
    others: Vec<Candidate>,
    scratch: Vec<Candidate>,
    /// The spheres of a tile's list within a block's reach.
    near: Vec<Sphere>,
    /// The spread of the group's shadow-ray origins, and per block its own, once found.
    group: Option<Spread>,
    blocks: Vec<Option<Spread>>,
    /// Per block, its lanes gathered for aiming at point lights, once needed.
    points: Vec<Option<PacketPoints>>,
}

/// The spans of [`Shadows::quads`] and [`Shadows::others`] (start, length, start, length)
/// holding a tile's candidates towards one light.
type TileList = (u32, u32, u32, u32);

#[derive(Clone, Copy)]
enum Answer {
    Untested,
    /// Bit masks over the block's lanes: the rays cast, and those found blocked. A lane
    /// without a ray (its light was behind the surface, or its capsule was not finite) is
    /// answered by a ray of its own if the kernel asks.
    Tested {
        rays: u16,
        blocked: u16,
    },
}

/// Past this many objects within a block's reach its rays are cast one by one, through the
/// BVH (a packet tests every ray against every object; the BVH stops each at its first
/// blocker and skips what it cannot meet)...
const PACKET_LIMIT: usize = 32;

/// ...and past this many a tile's list towards a light is not kept (its blocks walk the
/// BVH themselves).
const TILE_BUNDLE_LIMIT: usize = 128;

const _: () = assert!(
    PACKET == LANES,
    "a packet holds one block of the shading batch"
);

/// The capsule holding the shadow rays of some hits towards one light: every ray starts within
/// `radius` of `center`, runs along `dir` for at most `length` (∞ for a directional light) and
/// ends within `radius` of `center + length·dir`, so it stays inside the capsule around that
/// axis segment.
struct Capsule {
    center: Vec3A,
    radius: f32,
    dir: Vec3A,
    length: f32,
}

/// Where some hits' shadow rays start, whatever the light: within `radius` of `center`, each
/// `offset` at most from its hit point.
#[derive(Clone, Copy)]
struct Spread {
    center: Vec3A,
    radius: f32,
    offset: f32,
}

impl Spread {
    /// The spread of the shadow-ray origins of `entries`.
    fn of(entries: &[Entry]) -> Spread {
        let (lo, hi, offset) = entries.iter().fold(
            (
                Vec3A::splat(f32::INFINITY),
                Vec3A::splat(f32::NEG_INFINITY),
                0.0f32,
            ),
            |(lo, hi, o), e| (lo.min(e.origin), hi.max(e.origin), o.max(e.offset)),
        );
        let center = (lo + hi) * 0.5;
        // Every origin lies within the box's half-diagonal of its centre.
        let slack = 1e-5 * (center.abs().max_element() + 1.0);
        Spread {
            center,
            radius: (hi - lo).length() * 0.5 + slack,
            offset,
        }
    }
}

impl Capsule {
    /// The capsule of the shadow rays from origins spread as `spread` towards light `light`;
    /// `None` if it is not finite.
    fn around(tracer: &Tracer, spread: &Spread, light: usize) -> Option<Capsule> {
        let (center, mut radius) = (spread.center, spread.radius);
        // A ray towards a point light ends within offset + ε of the light (it aims from P,
        // starts at P + offset·N, stops ε short).
        let (dir, length) = match tracer.scene.lights[light].kind {
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                let to = position - center;
                let length = to.length();
                radius += spread.offset + tracer.epsilon + 1e-5 * length;
                (to / length, length)
            }
            LightKind::Directional { direction } | LightKind::DirectionalSpot { direction, .. } => {
                (-direction, f32::INFINITY)
            }
        };
        (radius.is_finite() && dir.is_finite()).then_some(Capsule {
            center,
            radius,
            dir,
            length,
        })
    }
}

#[derive(Default)]
struct Group {
    batch: PointBatch,
    /// Per point, what its colour needs besides the kernel's...
    entries: Vec<Entry>,
    /// ...or, when it needs nothing more, its sample's index alone.
    samples: Vec<u32>,
    colors: Vec<Vec3A>,
}

/// What the colour of a batched hit needs besides the local model.
struct Entry {
    /// Index of the sample in the caller's slices.
    sample: usize,
    /// The hit point.
    p: Vec3A,
    /// The origin of shadow rays: `p` moved ε (`Tracer::offset_at`) along the shading normal.
    origin: Vec3A,
    /// That offset.
    offset: f32,
    /// The shading normal.
    n: Vec3A,
    /// The geometric normal on the side the ray came from.
    geometric: Vec3A,
    /// The shape's outward geometric normal.
    outward: Vec3A,
    /// Index into the scene's materials.
    material: usize,
}

impl Tracer<'_> {
    /// The colours of camera samples: `out[i]` is `shade_hit(&rays[i], hits[i], 0, false).color`
    /// to within a few units in the last place, the local model evaluated for all hits at once.
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn shade_hits(
        &self,
        rays: &[Ray],
        hits: &[Option<Hit>],
        out: &mut [Vec3A],
        scratch: &mut ShadeScratch,
    ) {
        assert!(rays.len() == hits.len() && hits.len() == out.len());
        let scene = self.scene;
        if scratch.groups.len() != Model::ALL.len() {
            scratch.groups = (0..Model::ALL.len()).map(|_| Group::default()).collect();
        }
        scratch.last_occluder.resize(scene.lights.len(), None);
        for g in &mut scratch.groups {
            g.batch.clear();
            g.entries.clear();
            g.samples.clear();
        }
        // Without shadows, secondary rays or an atmosphere, a hit's colour needs nothing but
        // the kernel's (clamped under `gl`): then only the sample's index is kept.
        let plain = !scene.shading.shadows && !self.any_secondary && scene.atmosphere.is_none();
        // Flat and Gouraud shade a mesh at its centroid or corners: the scalar path.
        let at_the_point = !matches!(
            scene.shading.interpolation,
            Interpolation::Flat | Interpolation::Gouraud
        );
        for (i, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            let Some(hit) = hit else {
                out[i] = scene.image.background;
                continue;
            };
            let shape = &scene.objects[hit.object].shape;
            if !at_the_point && matches!(shape, Shape::Mesh(_)) {
                out[i] = self.shade_hit(ray, Some(*hit), 0, false).color;
                continue;
            }
            let sf = self.surface(ray, hit);
            let (p, model) = (sf.p, sf.settings.model);
            let n = self.smooth_normal(shape, hit, sf.facing, sf.normal);
            let point = SurfacePoint::new(p, n, self.view_at(p, ray, true));
            let g = &mut scratch.groups[model_index(model)];
            g.batch.push(&point, sf.material as u32);
            if plain {
                g.samples.push(i as u32);
                continue;
            }
            // Only shadow rays start off the surface.
            let (origin, offset) = if scene.shading.shadows {
                let offset = self.offset_at(p);
                (p + n * offset, offset)
            } else {
                (p, 0.0)
            };
            g.entries.push(Entry {
                sample: i,
                p,
                origin,
                offset,
                n,
                geometric: sf.side * sf.normal,
                outward: sf.normal,
                material: sf.material,
            });
        }
        for (k, g) in scratch.groups.iter_mut().enumerate() {
            if g.batch.is_empty() {
                continue;
            }
            let model = Model::ALL[k];
            let mut settings = scene.shading.settings;
            settings.model = model;
            g.colors.resize(g.batch.len(), Vec3A::ZERO);
            let materials: &[Material] = &self.materials;
            if scene.shading.shadows && model != Model::Ambient {
                let (entries, last) = (&g.entries, &mut scratch.last_occluder);
                let lights = scene.lights.len();
                let shadows = &mut scratch.shadows;
                shadows.state.clear();
                shadows
                    .state
                    .resize(entries.len().div_ceil(LANES) * lights, Answer::Untested);
                shadows.quads.clear();
                shadows.others.clear();
                shadows.tile.clear();
                shadows.tile.resize(lights, None);
                shadows.group = None;
                shadows.blocks.clear();
                shadows.blocks.resize(entries.len().div_ceil(LANES), None);
                shadows.points.clear();
                shadows.points.resize(entries.len().div_ceil(LANES), None);
                let visible = PacketShadows {
                    tracer: self,
                    entries,
                    shadows,
                    last,
                    lights,
                };
                shade_batch(
                    &settings,
                    materials,
                    &scene.lights,
                    &g.batch,
                    visible,
                    &mut g.colors,
                );
            } else {
                shade_batch(
                    &settings,
                    materials,
                    &scene.lights,
                    &g.batch,
                    Unshadowed,
                    &mut g.colors,
                );
            }
            if plain {
                // The lit colour is the sample's colour.
                for (&i, &c) in g.samples.iter().zip(&g.colors) {
                    out[i as usize] = if model == Model::Gl {
                        c.clamp(Vec3A::ZERO, Vec3A::ONE)
                    } else {
                        c
                    };
                }
                continue;
            }
            for (e, &c) in g.entries.iter().zip(&g.colors) {
                let lit = if model == Model::Gl {
                    c.clamp(Vec3A::ZERO, Vec3A::ONE)
                } else {
                    c
                };
                let named = &scene.materials[e.material];
                let ray = &rays[e.sample];
                let m = &named.material;
                let mirror_or_glass = m.k_r != Vec3A::ZERO || m.k_t != Vec3A::ZERO;
                let (reflected, transmitted) = if scene.shading.max_depth > 0 && mirror_or_glass {
                    self.secondary(
                        ray,
                        e.p,
                        e.geometric,
                        e.outward,
                        &named.material,
                        named.fresnel,
                        0,
                    )
                } else {
                    (Vec3A::ZERO, Vec3A::ZERO)
                };
                out[e.sample] = self.atmosphere(e.p, lit + reflected + transmitted).2;
            }
        }
    }

    /// The shadow ray from `origin` towards a light and its reach, as the scalar path's
    /// `evaluate` casts it.
    #[inline]
    fn shadow_ray(&self, origin: Vec3A, s: &LightSample) -> (Ray, f32) {
        let t_max = if s.distance.is_finite() {
            (s.distance - self.epsilon).max(0.0)
        } else {
            f32::INFINITY
        };
        (Ray::new(origin, s.l), t_max)
    }

    /// The shadow rays of entries `block·LANES ..` towards `light`, cast as one packet: the
    /// rays the scalar path would cast (from each hit's `origin` along `Light::sample(p)`), for
    /// the hits the light is in front of, and which of them something blocks.
    fn shadow_packet(
        &self,
        entries: &[Entry],
        block: usize,
        light: usize,
        sh: &mut Shadows,
    ) -> Answer {
        let untested = Answer::Tested {
            rays: 0,
            blocked: 0,
        };
        let part = &entries[block * LANES..((block + 1) * LANES).min(entries.len())];
        let mut packet = ShadowPacket::default();
        let source = &self.scene.lights[light];
        if let LightKind::Point { position } = source.kind {
            let points = sh.points[block].get_or_insert_with(|| {
                PacketPoints::gather(part.len(), |k| (part[k].p, part[k].n, part[k].origin))
            });
            packet.aim_at_point(position, self.epsilon, points);
        } else {
            for (k, e) in part.iter().enumerate() {
                let s = source.sample(e.p);
                if e.n.dot(s.l) > 0.0 && s.spot > 0.0 {
                    let (ray, t_max) = self.shadow_ray(e.origin, &s);
                    packet.set(k, &ray, t_max);
                }
            }
        }
        if packet.rays() == 0 {
            return untested;
        }
        for shape in self.unbounded() {
            packet.shape(shape);
        }
        if packet.live() != 0 {
            // First the whole group's (a tile's) candidates towards this light, once; then
            // those of them the block's own, narrower capsule reaches.
            if sh.tile[light].is_none() {
                let spread = *sh.group.get_or_insert_with(|| Spread::of(entries));
                let fits = Capsule::around(self, &spread, light).is_some_and(|c| {
                    self.bundle_candidates(
                        c.center,
                        c.radius,
                        c.dir,
                        c.length,
                        TILE_BUNDLE_LIMIT,
                        &mut sh.scratch,
                    )
                });
                let (qs, os) = (sh.quads.len() as u32, sh.others.len() as u32);
                if fits {
                    SphereQuad::pack(&sh.scratch, &mut sh.quads, &mut sh.others);
                }
                sh.tile[light] = Some(fits.then(|| {
                    (
                        qs,
                        sh.quads.len() as u32 - qs,
                        os,
                        sh.others.len() as u32 - os,
                    )
                }));
            }
            let spread = *sh.blocks[block].get_or_insert_with(|| Spread::of(part));
            let Some(c) = Capsule::around(self, &spread, light) else {
                return untested;
            };
            match sh.tile[light].flatten() {
                Some((qs, ql, os, ol)) => {
                    // The spheres within the block's reach, then the others.
                    sh.near.clear();
                    for q in &sh.quads[qs as usize..(qs + ql) as usize] {
                        let mut near = q.near_segment(c.center, c.radius, c.dir, c.length);
                        while near != 0 {
                            let k = near.trailing_zeros() as usize;
                            near &= near - 1;
                            sh.near.push(q.sphere(k));
                        }
                    }
                    if sh.near.len() > PACKET_LIMIT {
                        return untested;
                    }
                    for sphere in &sh.near {
                        packet.sphere(sphere);
                        if packet.live() == 0 {
                            break;
                        }
                    }
                    for o in &sh.others[os as usize..(os + ol) as usize] {
                        if packet.live() == 0 {
                            break;
                        }
                        packet.shape(&self.scene.objects[o.object as usize].shape);
                    }
                }
                None => {
                    if !self.bundle_candidates(
                        c.center,
                        c.radius,
                        c.dir,
                        c.length,
                        PACKET_LIMIT,
                        &mut sh.scratch,
                    ) {
                        return untested;
                    }
                    for o in &sh.scratch {
                        if packet.live() == 0 {
                            break;
                        }
                        match &o.sphere {
                            Some(sphere) => packet.sphere(sphere),
                            None => packet.shape(&self.scene.objects[o.object as usize].shape),
                        }
                    }
                }
            }
        }
        Answer::Tested {
            rays: packet.rays(),
            blocked: packet.blocked(),
        }
    }

    /// The fraction of a light arriving at a point whose shadow rays start at `origin`, as
    /// the scalar path's `evaluate` computes it.
    #[inline]
    fn shadow_fraction(&self, origin: Vec3A, s: &LightSample, last: &mut Option<u32>) -> f32 {
        let (ray, t_max) = self.shadow_ray(origin, s);
        if !self.occluded_from(&ray, t_max, last) {
            // Nothing in the way (what transmittance would find first, by the cheaper
            // any-hit search).
            1.0
        } else if self.transparent {
            self.transmittance(ray, t_max)
        } else {
            0.0
        }
    }
}

/// The shadows of one group's hits as the kernel asks for them: each (block, light) is
/// answered by one packet, found on first use, and read lane by lane.
struct PacketShadows<'a, 'b> {
    tracer: &'b Tracer<'a>,
    entries: &'b [Entry],
    shadows: &'b mut Shadows,
    last: &'b mut [Option<u32>],
    lights: usize,
}

impl PacketShadows<'_, '_> {
    /// Which lanes of block `block` the packet towards `light` cast a ray for, and which of
    /// those it found blocked.
    #[inline]
    fn answer(&mut self, block: usize, light: usize) -> (u16, u16) {
        let key = block * self.lights + light;
        if let Answer::Untested = self.shadows.state[key] {
            self.shadows.state[key] =
                self.tracer
                    .shadow_packet(self.entries, block, light, self.shadows);
        }
        let Answer::Tested { rays, blocked } = self.shadows.state[key] else {
            unreachable!("the block was just tested")
        };
        (rays, blocked)
    }

    /// Entry `i`'s fraction of `light`, given its block's answer.
    #[inline]
    fn lane(
        &mut self,
        light: usize,
        i: usize,
        (rays, blocked): (u16, u16),
        sample: impl FnOnce() -> LightSample,
    ) -> f32 {
        let bit = 1 << (i % LANES);
        if rays & bit == 0 {
            self.tracer
                .shadow_fraction(self.entries[i].origin, &sample(), &mut self.last[light])
        } else if blocked & bit == 0 {
            1.0
        } else if self.tracer.transparent {
            // Something is in the way: which surfaces, and how clear (along the ray the
            // packet cast).
            let e = &self.entries[i];
            let s = self.tracer.scene.lights[light].sample(e.p);
            let (ray, t_max) = self.tracer.shadow_ray(e.origin, &s);
            self.tracer.transmittance(ray, t_max)
        } else {
            0.0
        }
    }
}

impl Visibility for PacketShadows<'_, '_> {
    fn fraction(&mut self, light: usize, i: usize, sample: LightSample) -> f32 {
        let answer = self.answer(i / LANES, light);
        self.lane(light, i, answer, || sample)
    }

    /// One answer per block for all the lanes asked (the kernel's eight lie in one block).
    #[inline]
    fn fractions(
        &mut self,
        light: usize,
        first: usize,
        lanes: u8,
        sample: impl Fn(usize) -> LightSample,
        out: &mut [f32; 8],
    ) {
        let mut answer: Option<(usize, (u16, u16))> = None;
        let mut bits = lanes;
        while bits != 0 {
            let k = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let (i, block) = (first + k, (first + k) / LANES);
            let a = match answer {
                Some((b, a)) if b == block => a,
                _ => {
                    let a = self.answer(block, light);
                    answer = Some((block, a));
                    a
                }
            };
            out[k] = self.lane(light, i, a, || sample(k));
        }
    }
}

fn model_index(model: Model) -> usize {
    Model::ALL
        .iter()
        .position(|&m| m == model)
        .expect("Model::ALL lists every model")
}
