//! Shading many camera hits at once: the fast path of a render.
//!
//! [`Tracer::shade_hits`] gives every camera sample the colour [`Tracer::shade_hit`] gives it
//! (within a few units in the last place: see `illum_shading::shade_batch`), but it first
//! gathers the hits of a tile into structure-of-arrays batches, one per shading model, and
//! evaluates the lecture's equation sixteen points at a time. Shadow rays, reflection,
//! refraction and the atmosphere are the scalar path's own functions, called per hit.
//! `explain` and `--passes` keep the scalar path, which records every term.

use super::raycast::{Candidate, Hit, SphereQuad, Tracer};
use crate::geometry::{Ray, Shape};
use crate::scene::Interpolation;
use illum_shading::{
    shade_batch, LightKind, LightSample, Material, Model, PointBatch, SurfacePoint, Unshadowed,
    Vec3A, LANES,
};

/// Reusable buffers for [`Tracer::shade_hits`]: one per thread, kept across tiles so the hot
/// loop allocates nothing after the first tile.
#[derive(Default)]
pub struct ShadeScratch {
    /// One group per shading model (indexed like `Model::ALL`).
    groups: Vec<Group>,
    /// Per light: the object that last blocked a shadow ray towards it.
    last_occluder: Vec<Option<u32>>,
    /// Shadow-ray candidates per (block of [`LANES`] entries, light), built on first use.
    bundles: Bundles,
}

/// The objects each bundle of shadow rays can meet: the rays of one block of [`LANES`]
/// neighbouring hits towards one light.
#[derive(Default)]
struct Bundles {
    /// Per (block, light): not built yet, the span of `objects` to test, or too many (use the BVH).
    state: Vec<Bundle>,
    /// Per light: the span of `tile_objects` every ray of the group can meet, once built
    /// (`Some(None)`: too many).
    tile: Vec<Option<Option<(u32, u32)>>>,
    tile_objects: Vec<Candidate>,
    quads: Vec<SphereQuad>,
    objects: Vec<Candidate>,
    scratch: Vec<Candidate>,
}

#[derive(Clone, Copy)]
enum Bundle {
    Unbuilt,
    /// Spans of `quads` and of `objects`.
    List(u32, u32, u32, u32),
    TooMany,
}

/// Past this many candidates a bundle's rays use the BVH...
const BUNDLE_LIMIT: usize = 48;

/// ...and a tile's list towards a light is not kept (its blocks walk the BVH themselves).
const TILE_BUNDLE_LIMIT: usize = 512;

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

impl Capsule {
    /// The capsule of the shadow rays from `entries` towards light `light`; `None` if it is
    /// not finite.
    fn around(tracer: &Tracer, entries: &[Entry], light: usize) -> Option<Capsule> {
        let (lo, hi, offset) = entries.iter().fold(
            (
                Vec3A::splat(f32::INFINITY),
                Vec3A::splat(f32::NEG_INFINITY),
                0.0f32,
            ),
            |(lo, hi, o), e| (lo.min(e.origin), hi.max(e.origin), o.max(e.offset)),
        );
        let center = (lo + hi) * 0.5;
        // Every origin lies within the box's half-diagonal of its centre; a ray towards a point
        // light ends within offset + ε of the light (it aims from P, starts at P + offset·N,
        // stops ε short).
        let slack = 1e-5 * (center.abs().max_element() + 1.0);
        let mut radius = (hi - lo).length() * 0.5 + slack;
        let (dir, length) = match tracer.scene.lights[light].kind {
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                let to = position - center;
                let length = to.length();
                radius += offset + tracer.epsilon + 1e-5 * length;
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

    /// Whether the sphere (`c`, `r`) comes within the capsule: its centre within `r + radius`
    /// of the axis segment.
    #[inline]
    fn reaches(&self, c: Vec3A, r: f32) -> bool {
        let v = c - self.center;
        let t = v.dot(self.dir).clamp(0.0, self.length);
        let reach = r + self.radius;
        // A little slack for the rounding of the distance (the test must not miss).
        (v - t * self.dir).length_squared() <= reach * reach * 1.0001 + 1e-12
    }
}

#[derive(Default)]
struct Group {
    batch: PointBatch,
    entries: Vec<Entry>,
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
        }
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
            let offset = self.offset_at(p);
            g.entries.push(Entry {
                sample: i,
                p,
                origin: p + n * offset,
                offset,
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
                let bundles = &mut scratch.bundles;
                bundles.state.clear();
                bundles
                    .state
                    .resize(entries.len().div_ceil(LANES) * lights, Bundle::Unbuilt);
                bundles.objects.clear();
                bundles.quads.clear();
                bundles.tile.clear();
                bundles.tile_objects.clear();
                let visible = |light: usize, i: usize, s: LightSample| {
                    let key = (i / LANES) * lights + light;
                    if let Bundle::Unbuilt = bundles.state[key] {
                        bundles.state[key] = self.bundle(entries, i / LANES, light, bundles);
                    }
                    match bundles.state[key] {
                        Bundle::List(qs, ql, os, ol) => {
                            let quads = &bundles.quads[qs as usize..(qs + ql) as usize];
                            let others = &bundles.objects[os as usize..(os + ol) as usize];
                            let (ray, t_max) = self.shadow_ray(entries[i].origin, &s);
                            if !self.occluded_among(&ray, t_max, quads, others, &mut last[light]) {
                                1.0
                            } else if self.transparent {
                                // Something is in the way: which surfaces, and how clear.
                                self.transmittance(ray, t_max)
                            } else {
                                0.0
                            }
                        }
                        _ => self.shadow_fraction(entries[i].origin, &s, &mut last[light]),
                    }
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
            for (e, &c) in g.entries.iter().zip(&g.colors) {
                let lit = if model == Model::Gl {
                    c.clamp(Vec3A::ZERO, Vec3A::ONE)
                } else {
                    c
                };
                let named = &scene.materials[e.material];
                let ray = &rays[e.sample];
                let (reflected, transmitted) = if scene.shading.max_depth > 0 {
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

    /// The candidates of the shadow rays of entries `block·LANES ..` towards `light`.
    fn bundle(&self, entries: &[Entry], block: usize, light: usize, b: &mut Bundles) -> Bundle {
        // First the whole group's (a tile's) candidates towards this light, once; then the
        // block's, filtered from them by its own, narrower capsule.
        if b.tile.len() <= light {
            b.tile.resize(light + 1, None);
        }
        if b.tile[light].is_none() {
            let fits = Capsule::around(self, entries, light).is_some_and(|c| {
                self.bundle_candidates(
                    c.center,
                    c.radius,
                    c.dir,
                    c.length,
                    TILE_BUNDLE_LIMIT,
                    &mut b.scratch,
                )
            });
            let start = b.tile_objects.len() as u32;
            if fits {
                b.tile_objects.extend_from_slice(&b.scratch);
            }
            b.tile[light] = Some(fits.then_some((start, b.scratch.len() as u32)));
        }
        let part = &entries[block * LANES..((block + 1) * LANES).min(entries.len())];
        let Some(capsule) = Capsule::around(self, part, light) else {
            return Bundle::TooMany;
        };
        b.scratch.clear();
        match b.tile[light].flatten() {
            Some((start, len)) => {
                let tile = &b.tile_objects[start as usize..(start + len) as usize];
                b.scratch.extend(tile.iter().filter(|c| match &c.sphere {
                    Some(sp) => capsule.reaches(sp.center, sp.radius),
                    None => true,
                }));
                if b.scratch.len() > BUNDLE_LIMIT {
                    return Bundle::TooMany;
                }
            }
            None => {
                let fits = self.bundle_candidates(
                    capsule.center,
                    capsule.radius,
                    capsule.dir,
                    capsule.length,
                    BUNDLE_LIMIT,
                    &mut b.scratch,
                );
                if !fits {
                    return Bundle::TooMany;
                }
            }
        }
        let (qs, os) = (b.quads.len() as u32, b.objects.len() as u32);
        SphereQuad::pack(&b.scratch, &mut b.quads, &mut b.objects);
        Bundle::List(
            qs,
            b.quads.len() as u32 - qs,
            os,
            b.objects.len() as u32 - os,
        )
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

fn model_index(model: Model) -> usize {
    Model::ALL
        .iter()
        .position(|&m| m == model)
        .expect("Model::ALL lists every model")
}
