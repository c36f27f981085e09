//! Shadow rays in packets: the shadow rays of sixteen neighbouring shading points towards one
//! light, cast as one packet against the objects the points' capsule can meet (through the
//! objects' BVH together when they are many), with exactly the answers of the
//! one-ray-at-a-time [`Tracer::occluded`] and [`Tracer::transmittance`].
//! [`Shadows::packets`] answers the batched kernel's [`Visibility`] questions this way;
//! [`Shadows::one_by_one`] casts every ray alone (the scalar reference).

use super::packet::{PacketPoints, ShadowPacket, PACKET};
use super::{Candidate, SphereQuad, Tracer};
use crate::geometry::wide::each_lane;
use crate::geometry::{Ray, Shape, Sphere};
use illum_shading::{LightKind, LightSample, Vec3A, Visibility, LANES};

/// The shadow rays of a group's hits, tested in packets: one per block of [`LANES`]
/// neighbouring hits and light, against the objects the block's capsule can meet.
#[derive(Default)]
pub(crate) struct Shadows {
    /// Per (block, light): not tested yet, or which lanes were tested and which are blocked.
    state: Vec<Answer>,
    /// Per (block, light), once a lane needs it: how much light each blocked lane's ray lets
    /// through transparent surfaces (scenes with transparency only).
    through: Vec<Option<[f32; PACKET]>>,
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
    /// Per light: the object that last blocked a shadow ray towards it (for the rays that
    /// go one by one).
    last_occluder: Vec<Option<u32>>,
}

/// The spans of [`Shadows::quads`] and [`Shadows::others`] (start, length, start, length)
/// holding a tile's candidates towards one light.
type TileList = (u32, u32, u32, u32);

#[derive(Clone, Copy)]
enum Answer {
    Untested,
    /// Bit masks over the block's lanes: the rays cast, and those found blocked. A lane
    /// without a ray (its light was behind the surface) is answered by a ray of its own if
    /// the kernel asks.
    Tested {
        rays: u16,
        blocked: u16,
    },
}

/// Past this many objects within a block's reach its rays walk the BVH together
/// ([`ShadowPacket::objects`]) instead of meeting every object (the walk skips what a ray
/// cannot meet). Measured on spheres-1000-peer at 960×540 (callgrind, one thread): 8, 16, 32
/// and 64 took 770.7, 756.4, 766.3 and 797.2 M instructions...
const PACKET_LIMIT: usize = 16;

/// ...and past this many a tile's list towards a light is not kept (its blocks' rays walk the
/// BVH together).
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
    fn of(entries: &[ShadowEntry]) -> Spread {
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

/// Where a shading point's shadow rays start.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShadowEntry {
    /// The point.
    pub(crate) p: Vec3A,
    /// The origin of its shadow rays: `p` moved ε (`Tracer::offset_on`) along the shading
    /// normal.
    pub(crate) origin: Vec3A,
    /// That offset.
    pub(crate) offset: f32,
    /// The shading normal.
    pub(crate) n: Vec3A,
}

impl ShadowEntry {
    /// The shadow rays of point `p` on `shape` with shading normal `n`.
    #[inline]
    pub(crate) fn at(tracer: &Tracer, shape: &Shape, p: Vec3A, n: Vec3A) -> ShadowEntry {
        let offset = tracer.offset_on(shape, p);
        ShadowEntry {
            p,
            origin: p + n * offset,
            offset,
            n,
        }
    }

    /// The shadow rays of point `p` started at `p` itself, with no offset: what a renderer
    /// with shadow acne casts (the grader's `shadow-acne` variant).
    #[inline]
    pub(crate) fn on_surface(p: Vec3A, n: Vec3A) -> ShadowEntry {
        ShadowEntry {
            p,
            origin: p,
            offset: 0.0,
            n,
        }
    }
}

impl Shadows {
    /// The kernel's [`Visibility`] for the points `entries` (the batch's, in its order): each
    /// block of [`LANES`] entries and light answered by one packet on first use.
    pub(crate) fn packets<'s>(
        &'s mut self,
        tracer: &'s Tracer<'s>,
        entries: &'s [ShadowEntry],
    ) -> PacketShadows<'s> {
        let lights = tracer.scene.lights.len();
        let blocks = entries.len().div_ceil(LANES);
        self.state.clear();
        self.state.resize(blocks * lights, Answer::Untested);
        self.through.clear();
        if tracer.transparent {
            self.through.resize(blocks * lights, None);
        }
        self.quads.clear();
        self.others.clear();
        self.tile.clear();
        self.tile.resize(lights, None);
        self.group = None;
        self.blocks.clear();
        self.blocks.resize(blocks, None);
        self.points.clear();
        self.points.resize(blocks, None);
        self.last_occluder.resize(lights, None);
        PacketShadows {
            tracer,
            entries,
            shadows: self,
            lights,
        }
    }

    /// A [`Visibility`] that casts every shadow ray of `entries` alone through the BVH, with
    /// no packet and no cache of the last blocker: the scalar reference the packets are held to.
    pub(crate) fn one_by_one<'s>(
        &'s self,
        tracer: &'s Tracer<'s>,
        entries: &'s [ShadowEntry],
    ) -> impl Visibility + 's {
        move |_: usize, i: usize, s: LightSample| {
            let (ray, t_max) = tracer.shadow_ray(entries[i].origin, &s);
            if !tracer.occluded(&ray, t_max) {
                1.0
            } else if tracer.transparent {
                tracer.transmittance(ray, t_max)
            } else {
                0.0
            }
        }
    }
}

impl Tracer<'_> {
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
        entries: &[ShadowEntry],
        block: usize,
        light: usize,
        sh: &mut Shadows,
    ) -> Answer {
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
            return Answer::Tested {
                rays: 0,
                blocked: 0,
            };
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
            // The block's own capsule, where the tile has a list to narrow by it.
            let listed = sh.tile[light].flatten().and_then(|list| {
                let spread = *sh.blocks[block].get_or_insert_with(|| Spread::of(part));
                Some((list, Capsule::around(self, &spread, light)?))
            });
            match listed {
                Some(((qs, ql, os, ol), c)) => {
                    // The spheres within the block's reach, then the others.
                    sh.near.clear();
                    for q in &sh.quads[qs as usize..(qs + ql) as usize] {
                        let near = q.near_segment(c.center, c.radius, c.dir, c.length);
                        for k in each_lane(near) {
                            sh.near.push(q.sphere(k));
                        }
                    }
                    if sh.near.len() > PACKET_LIMIT {
                        packet.objects(self);
                    } else {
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
                }
                // Too many for the tile's list, or no finite capsule: the block's rays walk
                // the BVH together.
                None => packet.objects(self),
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
pub(crate) struct PacketShadows<'s> {
    tracer: &'s Tracer<'s>,
    entries: &'s [ShadowEntry],
    shadows: &'s mut Shadows,
    lights: usize,
}

impl PacketShadows<'_> {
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
            self.tracer.shadow_fraction(
                self.entries[i].origin,
                &sample(),
                &mut self.shadows.last_occluder[light],
            )
        } else if blocked & bit == 0 {
            1.0
        } else if self.tracer.transparent {
            // Something is in the way: which surfaces, and how clear (along the rays the
            // packet cast, all the block's blocked lanes at once).
            let (block, key) = (i / LANES, (i / LANES) * self.lights + light);
            let through = match self.shadows.through[key] {
                Some(f) => f,
                None => {
                    let f = self.through(block, light, blocked);
                    self.shadows.through[key] = Some(f);
                    f
                }
            };
            through[i % LANES]
        } else {
            0.0
        }
    }
}

impl PacketShadows<'_> {
    /// The transmittance of the `blocked` lanes of block `block` towards `light`, along the
    /// rays the packet cast ([`Tracer::transmittance_packet`]; the other lanes repeat a
    /// blocked one's ray, so the packet's groups share their shear, and are not asked).
    fn through(&self, block: usize, light: usize, blocked: u16) -> [f32; PACKET] {
        let first = block * LANES;
        let entries = &self.entries[first..(first + LANES).min(self.entries.len())];
        let aim = |k: usize| {
            let e = &entries[k];
            let s = self.tracer.scene.lights[light].sample(e.p);
            self.tracer.shadow_ray(e.origin, &s)
        };
        let fill = aim(blocked.trailing_zeros() as usize);
        let lanes: [(Ray, f32); PACKET] = std::array::from_fn(|k| {
            if blocked & (1 << k) != 0 {
                aim(k)
            } else {
                fill
            }
        });
        self.tracer
            .transmittance_packet(&lanes.map(|l| l.0), &lanes.map(|l| l.1), blocked)
    }
}

impl Visibility for PacketShadows<'_> {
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
        for k in each_lane(lanes) {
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
