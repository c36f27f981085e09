//! The Whitted integrator: the one way a sample's colour is made.
//!
//! Every driver — the ray caster's tiles, the streamed PNG, the rasterizer, passes, the lab's
//! re-shading and `explain` — finds what its camera samples hit in its own way and hands the
//! rays and hits to [`Integrator::shade_samples`], which composes each sample in one order:
//!
//! 1. **the hit** → the surface: the point, its normal turned to the ray (outside `gl`), the
//!    material; the points the local model is evaluated at (the hit itself, a mesh face's
//!    centroid under flat interpolation, or its three corners under Gouraud);
//! 2. **local shading** of all those points at once, grouped by model, by the [`Shading`] —
//!    [`Lecture`], the batched kernel of `illum_shading`, unless a caller supplies another —
//!    with shadow rays answered in packets; under `gl` each evaluation is clamped to [0, 1]
//!    as OpenGL clamps per vertex; Gouraud's three are interpolated;
//! 3. **the secondary rays**, `I = I_local + k_r I_reflected + k_t I_transmitted`, below
//!    `shading.max_depth`: all reflection and refraction rays of a level traced together and
//!    shaded by this same function one level down;
//! 4. **the atmosphere** on camera samples: [`DepthCue::apply`](illum_shading::DepthCue::apply)
//!    or [`Fog::apply`](illum_shading::Fog::apply).
//!
//! and [`mean`] averages a pixel's samples. A sample's colour depends on nothing but its own
//! ray and hit — the kernel's lanes do not look at their neighbours, shadow packets give the
//! one-ray answers — so a tile, a row, a rasterizer bin or a pixel alone get the same bytes,
//! and `explain`, which shades one pixel's samples with a recorder
//! ([`Integrator::shade_samples_recorded`]), prints the render's own numbers.

use crate::camera::CameraFrame;
use crate::geometry::{Ray, Shape, ShapeHit};
use crate::scene::{Atmosphere, DepthDistance, Interpolation, Scene, ViewerMode};
use crate::texture::footprint::{on_surface, Cone};
use crate::texture::{perturb_normal, Lookups, Maps};
use crate::visibility::shadows::{ShadowEntry, Shadows};
use crate::visibility::{Hit, Tracer};
use illum_shading::{
    reflect_dir, refract, schlick, schlick_f0, shade_batch_recorded, shade_each, Light, LightTerms,
    Material, Model, NoRecord, PointBatch, Record, Settings, Shade, SurfacePoint, Unshadowed,
    Vec3A, Visibility,
};
use std::sync::atomic::{AtomicBool, Ordering};

/// How the local model is evaluated at a batch of points: the parameter of the one pixel path.
///
/// The renderer is generic over it, so a variant of the lecture's equation (the teaching
/// layer's, say) replaces the shading without a flag anywhere in the renderer. Every point of
/// a call has the model `settings.model`.
pub trait Shading: Sync {
    /// Whether the shadow rays go in packets (`true`, the render) or one by one through the
    /// BVH (the scalar reference). The answers are the same either way.
    const PACKET_SHADOWS: bool = true;

    /// `out[i]`: the local colour of `batch.point(i)` with `materials[batch.material(i)]` under
    /// `lights`, asking `visible` which fraction of each light arrives, and handing each
    /// light's numbers and each point's terms to `record`.
    #[allow(clippy::too_many_arguments)]
    fn shade<V: Visibility, R: Record>(
        &self,
        settings: &Settings,
        materials: &[Material],
        lights: &[Light],
        batch: &PointBatch,
        visible: V,
        out: &mut [Vec3A],
        record: &mut R,
    );

    /// The shading normal of a hit shaded at its own point, given the renderer's unit normal
    /// `n` (a mesh's interpolated one, already turned to the side being shaded): `n` itself
    /// for the lecture. A teaching variant may return another (an unnormalised one, say).
    #[inline(always)]
    fn normal(&self, shape: &Shape, hit: &ShapeHit, n: Vec3A) -> Vec3A {
        let _ = (shape, hit);
        n
    }

    /// Whether shadow rays start ε off the surface, as the scene format says (`true`), or at
    /// the shaded point itself (a teaching variant's shadow acne).
    #[inline(always)]
    fn shadow_offset(&self) -> bool {
        true
    }
}

/// The lecture's equation by the batched kernel ([`shade_batch_recorded`]): what renders use.
#[derive(Clone, Copy, Debug, Default)]
pub struct Lecture;

impl Shading for Lecture {
    #[inline]
    fn shade<V: Visibility, R: Record>(
        &self,
        settings: &Settings,
        materials: &[Material],
        lights: &[Light],
        batch: &PointBatch,
        visible: V,
        out: &mut [Vec3A],
        record: &mut R,
    ) {
        shade_batch_recorded(settings, materials, lights, batch, visible, out, record);
    }
}

/// The scalar reference: [`shade_each`] point by point, every shadow ray cast alone. The fast
/// path is tested against it (`tests/fast_path.rs`).
#[derive(Clone, Copy, Debug, Default)]
pub struct OnePoint;

impl Shading for OnePoint {
    const PACKET_SHADOWS: bool = false;

    fn shade<V: Visibility, R: Record>(
        &self,
        settings: &Settings,
        materials: &[Material],
        lights: &[Light],
        batch: &PointBatch,
        mut visible: V,
        out: &mut [Vec3A],
        record: &mut R,
    ) {
        for (i, out) in out[..batch.len()].iter_mut().enumerate() {
            let m = &materials[batch.material(i) as usize];
            let shade = shade_each(
                settings,
                m,
                lights,
                &batch.point(i),
                |l, s| visible.fraction(l, i, *s),
                |t| record.light(i, t),
            );
            record.point(i, &shade);
            *out = shade.color();
        }
    }
}

/// Everything about one camera sample: what `explain` prints and `--passes` sums.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The camera ray.
    pub ray: Ray,
    /// What it hit, if anything.
    pub hit: Option<Hit>,
    /// The point the local model was evaluated at (a face's centroid under flat
    /// interpolation), its normal on the side being shaded, and `V`.
    pub point: Option<SurfacePoint>,
    /// The geometric normal before it was turned towards the ray.
    pub normal: Vec3A,
    /// The terms of the lighting equation (Gouraud: interpolated from the corners).
    pub shade: Shade,
    /// Per-light numbers, in light order (empty under Gouraud, evaluated at the corners).
    pub lights: Vec<LightTerms>,
    /// The distance the depth cue or fog uses (eye-plane or radial).
    pub depth: f32,
    /// `s0` of the depth cue or `f` of fog; 1 without either.
    pub s0: f32,
    /// The local model's colour as the shading computed it (Gouraud: interpolated), the sum of
    /// `shade`'s terms to within their rounding.
    pub local: Vec3A,
    /// The colour after lighting (and the per-vertex clamp under `gl`), before the rest.
    pub lit: Vec3A,
    /// `k_r I_reflected`.
    pub reflected: Vec3A,
    /// `k_t I_transmitted`.
    pub transmitted: Vec3A,
    /// The final colour of the sample.
    pub color: Vec3A,
    /// The texture look-ups at the hit: (u, v), the footprint, each map's level of detail,
    /// texels and value (`None`: the material has no maps, or they are switched off).
    pub texture: Option<Lookups>,
    /// The material as shaded at the hit, its maps applied (under flat and Gouraud, O_d and
    /// O_s are the texels that multiply the interpolated terms); `None` where nothing is hit.
    pub material: Option<Material>,
}

/// The mean of a pixel's samples, in their order: the sample itself when there is one, else
/// their sum (left to right) divided by their number. Every driver averages with this.
///
/// ```
/// use illum::integrator::mean;
/// use glam::Vec3A;
/// assert_eq!(mean(&[Vec3A::splat(0.25)]), Vec3A::splat(0.25));
/// assert_eq!(mean(&[Vec3A::ZERO, Vec3A::ONE, Vec3A::ONE, Vec3A::ZERO]), Vec3A::splat(0.5));
/// ```
#[must_use]
#[inline]
pub fn mean(samples: &[Vec3A]) -> Vec3A {
    match samples {
        [one] => *one,
        _ => samples.iter().fold(Vec3A::ZERO, |a, &b| a + b) / samples.len() as f32,
    }
}

/// Composes samples' colours for one scene: the shading, and the rays it needs.
pub struct Integrator<'a, S: Shading = Lecture> {
    pub(crate) tracer: Tracer<'a>,
    shading: S,
    /// The scene's materials, contiguous, as the shading reads them.
    materials: Vec<Material>,
    /// `V` for an infinite viewer.
    v_infinite: Vec3A,
    /// Whether a hit can spawn a secondary ray: some material reflects or transmits, and
    /// `max_depth > 0`.
    any_secondary: bool,
    /// Whether some hit is shaded at a triangle's three corners (Gouraud on a mesh).
    any_gouraud: bool,
    /// Whether some material has texture maps that apply (`shading.textures`).
    any_textured: bool,
    /// Whether some textured hit is lit per vertex or per face (flat or Gouraud on a mesh),
    /// its texels multiplying the interpolated terms.
    any_modulated: bool,
    /// Per scene material with maps that apply (`None` for the others: what says a material
    /// is textured): the indices in `materials` of its variants without O_s and without O_d
    /// (both without E), whose per-vertex or per-face terms the texels multiply under flat and
    /// Gouraud interpolation.
    modulate: Vec<Option<[u32; 2]>>,
    /// The ray cone of a camera sample, for the texture footprint.
    cone: Cone,
    /// Set to stop: the ray tree's levels look at it before each chunk of secondary rays, so
    /// even an exponential tree (glass between mirrors at depth 64) stops at once. The
    /// colours of a stopped call are not meaningful; the driver reports the cancellation.
    cancel: Option<&'a AtomicBool>,
}

/// A thread's buffers for [`Integrator::shade_samples`], one set per level of the ray tree,
/// kept across calls so the hot loop allocates nothing after the first tile.
#[derive(Default)]
pub struct Scratch {
    levels: Vec<Level>,
}

#[derive(Default)]
struct Level {
    /// One group of points per shading model (indexed like `Model::ALL`).
    groups: Vec<Group>,
    /// Per sample of the level: what its colour is made of.
    samples: Vec<State>,
    /// The next level's rays, with the sample each belongs to and its weight.
    next: Vec<Next>,
    next_rays: Vec<Ray>,
    /// The next level's rays' accumulated weights (see [`Next::throughput`]).
    next_throughput: Vec<Vec3A>,
    /// The next level's rays' cone widths at their origins (with textures only).
    next_widths: Vec<f32>,
    next_hits: Vec<Option<Hit>>,
    next_colors: Vec<Vec3A>,
    shadows: Shadows,
    /// With textures: the integrator's materials, then one per textured point of the level.
    materials: Vec<Material>,
}

/// A ray of the next level.
#[derive(Clone, Copy)]
struct Next {
    ray: Ray,
    /// The sample of this level it belongs to.
    sample: u32,
    /// Its weight in that sample's colour: `k_r` or `k_t` (with Fresnel, F's share).
    weight: Vec3A,
    /// The term it feeds.
    branch: Branch,
    /// The product of the weights along its whole path from the camera: what one unit of
    /// the radiance it brings back adds to the pixel. `shading.bailout` compares its
    /// largest channel.
    throughput: Vec3A,
}

/// Which secondary term a ray of the next level feeds.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Branch {
    Reflected,
    Transmitted,
}

#[derive(Default)]
struct Group {
    batch: PointBatch,
    /// Per point of the batch: its sample and weight.
    points: Vec<Point>,
    /// Per point, where its shadow rays start (only with shadows).
    shadow: Vec<ShadowEntry>,
    colors: Vec<Vec3A>,
}

impl Group {
    /// Add `point` of sample `sample` with material `material` (and, with `shadows`, where
    /// its shadow rays start: ε off the surface, or with `false` at the point itself).
    #[inline(always)]
    fn add(
        &mut self,
        point: SurfacePoint,
        material: usize,
        sample: usize,
        weight: Option<f32>,
        shadows: Option<(&Tracer, &Shape, bool)>,
    ) {
        self.batch.push(&point, material as u32);
        self.points.push(Point {
            sample: sample as u32,
            weight,
            tint: Vec3A::ONE,
        });
        match shadows {
            Some((tracer, shape, true)) => {
                self.shadow
                    .push(ShadowEntry::at(tracer, shape, point.p, point.n));
            }
            Some((_, _, false)) => self.shadow.push(ShadowEntry::on_surface(point.p, point.n)),
            None => {}
        }
    }
}

/// A point of a group's batch: the sample it belongs to and how it counts.
#[derive(Clone, Copy)]
struct Point {
    sample: u32,
    /// `None`: the sample's only evaluation (its lit colour is this one); `Some(w)`: one of
    /// Gouraud's three corners, weighted `w`, or a part of a textured flat or Gouraud
    /// evaluation.
    weight: Option<f32>,
    /// What the weighted colour is multiplied by: 1, or the texel that modulates this part
    /// (O_d's for the part without O_s, O_s's for the part without O_d).
    tint: Vec3A,
}

/// One sample of a level, as it is put together.
#[derive(Clone, Copy, Default)]
struct State {
    hit: bool,
    p: Vec3A,
    lit: Vec3A,
    reflected: Vec3A,
    transmitted: Vec3A,
}

/// Points a level traces at once at most; beyond, its secondary rays go in chunks, so the
/// memory of a deep ray tree stays bounded.
const CHUNK: usize = 4096;

impl<'a> Integrator<'a> {
    /// An integrator for `scene` with the lecture's shading.
    #[must_use]
    pub fn new(scene: &'a Scene) -> Integrator<'a> {
        Integrator::with_shading(scene, Lecture)
    }

    /// An integrator for a render that `cancel` may stop: its BVH build and its ray trees
    /// look at the flag ([`Integrator::cancelled`]).
    #[must_use]
    pub fn cancellable(scene: &'a Scene, cancel: Option<&'a AtomicBool>) -> Integrator<'a> {
        let mut i = Integrator::build(scene, Lecture, cancel);
        i.cancel = cancel;
        i
    }
}

impl<'a, S: Shading> Integrator<'a, S> {
    /// An integrator for `scene` with `shading` in place of the lecture's.
    #[must_use]
    pub fn with_shading(scene: &'a Scene, shading: S) -> Integrator<'a, S> {
        Integrator::build(scene, shading, None)
    }

    fn build(scene: &'a Scene, shading: S, cancel: Option<&AtomicBool>) -> Integrator<'a, S> {
        let tracer = Tracer::cancellable(scene, cancel);
        let v_infinite = -tracer.frame.forward;
        let selection = scene.shading.textures;
        let any_mesh = scene
            .objects
            .iter()
            .any(|o| matches!(o.shape, Shape::Mesh(_)));
        let mut materials: Vec<Material> = scene.materials.iter().map(|m| m.material).collect();
        let mut modulate = Vec::with_capacity(scene.materials.len());
        let mut any_textured = false;
        for m in &scene.materials {
            let textured = m
                .maps
                .as_ref()
                .is_some_and(|maps| maps.iter().any(|(k, _)| selection.applies(k)));
            any_textured |= textured;
            modulate.push(textured.then(|| {
                let base = m.material;
                let at = materials.len() as u32;
                materials.push(Material {
                    o_s: Vec3A::ZERO,
                    emission: Vec3A::ZERO,
                    ..base
                });
                materials.push(Material {
                    o_d: Vec3A::ZERO,
                    emission: Vec3A::ZERO,
                    ..base
                });
                [at, at + 1]
            }));
        }
        let cone = tracer.frame.sample_cone(scene.image.samples);
        Integrator {
            tracer,
            shading,
            materials,
            v_infinite,
            any_secondary: scene.shading.max_depth > 0
                && scene.materials.iter().any(|m| {
                    // A cut-out can make a surface transmit where its material alone does not.
                    m.material.k_r != Vec3A::ZERO
                        || m.material.k_t != Vec3A::ZERO
                        || crate::visibility::cut_out(scene, m).is_some()
                }),
            any_gouraud: scene.shading.interpolation == Interpolation::Gouraud && any_mesh,
            any_textured,
            any_modulated: any_textured
                && any_mesh
                && scene.shading.interpolation != Interpolation::Phong,
            modulate,
            cone,
            cancel: None,
        }
    }

    /// Whether the render this integrator serves has been asked to stop.
    #[must_use]
    #[inline]
    pub fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// The scene.
    #[must_use]
    pub fn scene(&self) -> &'a Scene {
        self.tracer.scene
    }

    /// The camera frame: where each image position's ray goes.
    #[must_use]
    pub fn frame(&self) -> &CameraFrame {
        &self.tracer.frame
    }

    /// The image positions of pixel (`x`, `y`)'s samples, row by row: `(x + (a + 0.5)/N,
    /// y + (b + 0.5)/N)` for `N = image.samples`; the centre alone when `N = 1`.
    pub fn sample_positions(&self, x: u32, y: u32) -> impl Iterator<Item = (f32, f32)> {
        let n = self.scene().image.samples;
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

    /// The closest hit of a camera ray (from t = 0), one ray through the BVH: what the ray
    /// caster's packets find for it.
    #[must_use]
    pub fn camera_hit(&self, ray: &Ray) -> Option<Hit> {
        self.tracer.closest_hit(ray, 0.0, f32::INFINITY)
    }

    /// The colour of one sample at image position (`x`, `y`) in pixels (pixel (i, j)'s centre
    /// is (i + 0.5, j + 0.5)): its ray, its closest hit, [`Integrator::shade_samples`].
    #[must_use]
    pub fn color_at(&self, x: f32, y: f32) -> Vec3A {
        let ray = self.frame().ray(x, y);
        let mut out = [Vec3A::ZERO];
        self.shade_samples(
            &[ray],
            &[self.camera_hit(&ray)],
            &mut out,
            &mut Scratch::default(),
        );
        out[0]
    }

    /// The colour of pixel (`x`, `y`) by itself: its samples' rays, their closest hits one by
    /// one, [`Integrator::shade_samples`], [`mean`]. The same bytes as a render's pixel.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Vec3A {
        let rays: Vec<Ray> = self
            .sample_positions(x, y)
            .map(|(sx, sy)| self.frame().ray(sx, sy))
            .collect();
        let hits: Vec<Option<Hit>> = rays.iter().map(|r| self.camera_hit(r)).collect();
        let mut colors = vec![Vec3A::ZERO; rays.len()];
        self.shade_samples(&rays, &hits, &mut colors, &mut Scratch::default());
        mean(&colors)
    }

    /// The colours of camera samples: `out[i]` is what `rays[i]` sees, given that it hits
    /// `hits[i]` (`None`: the background; the ray is then not read).
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn shade_samples(
        &self,
        rays: &[Ray],
        hits: &[Option<Hit>],
        out: &mut [Vec3A],
        scratch: &mut Scratch,
    ) {
        assert!(rays.len() == hits.len() && hits.len() == out.len());
        let levels = self.levels(scratch);
        if self.plain(0) {
            self.level::<false, true>(0, rays, hits, &[], &[], out, levels, &mut []);
        } else {
            self.level::<false, false>(0, rays, hits, &[], &[], out, levels, &mut []);
        }
    }

    /// A level of scratch for each depth of the ray tree.
    fn levels<'s>(&self, scratch: &'s mut Scratch) -> &'s mut [Level] {
        let depths = self.scene().shading.max_depth as usize + 1;
        if scratch.levels.len() < depths {
            scratch.levels.resize_with(depths, Level::default);
        }
        &mut scratch.levels[..depths]
    }

    /// [`Integrator::shade_samples`], also giving every sample's [`Sample`]: the same
    /// computation, so the numbers are those of the colours.
    ///
    /// # Panics
    /// If the slices differ in length.
    pub fn shade_samples_recorded(
        &self,
        rays: &[Ray],
        hits: &[Option<Hit>],
        out: &mut [Vec3A],
        scratch: &mut Scratch,
    ) -> Vec<Sample> {
        assert!(rays.len() == hits.len() && hits.len() == out.len());
        let mut samples: Vec<Sample> = rays
            .iter()
            .zip(hits)
            .map(|(ray, hit)| Sample {
                ray: *ray,
                hit: *hit,
                point: None,
                normal: Vec3A::ZERO,
                shade: Shade::default(),
                lights: Vec::new(),
                depth: f32::INFINITY,
                s0: 1.0,
                local: Vec3A::ZERO,
                lit: Vec3A::ZERO,
                reflected: Vec3A::ZERO,
                transmitted: Vec3A::ZERO,
                color: Vec3A::ZERO,
                texture: None,
                material: None,
            })
            .collect();
        let levels = self.levels(scratch);
        self.level::<true, false>(0, rays, hits, &[], &[], out, levels, &mut samples);
        samples
    }

    /// Whether a level at `depth` is nothing but the local model: no secondary rays, no
    /// atmosphere (camera rays), no Gouraud corners to sum; then the shading's colours are the
    /// samples' colours, written straight out.
    fn plain(&self, depth: u32) -> bool {
        !self.any_secondary
            && !self.any_gouraud
            && !self.any_modulated
            && (depth > 0 || self.scene().atmosphere.is_none())
    }

    /// Shade one level of the ray tree: `rays` and their `hits` at recursion depth `depth`
    /// (0: camera rays) into `out`. With `RECORD` (camera rays only), `records[i]` gets
    /// sample `i`'s numbers. `PLAIN` is [`Integrator::plain`]`(depth)`, as a constant so that
    /// its level compiles to the lighting alone. `widths[i]` is ray `i`'s cone width at its
    /// origin (textures only; camera rays: empty, the camera's cone). `throughput[i]` is ray
    /// `i`'s accumulated weight ([`Next::throughput`]; camera rays: empty, 1).
    #[allow(clippy::too_many_arguments)]
    fn level<const RECORD: bool, const PLAIN: bool>(
        &self,
        depth: u32,
        rays: &[Ray],
        hits: &[Option<Hit>],
        widths: &[f32],
        throughput: &[Vec3A],
        out: &mut [Vec3A],
        levels: &mut [Level],
        records: &mut [Sample],
    ) {
        let scene = self.scene();
        let (lv, deeper) = levels
            .split_first_mut()
            .expect("a level of scratch for every depth up to max_depth");
        if lv.groups.len() != Model::ALL.len() {
            lv.groups = (0..Model::ALL.len()).map(|_| Group::default()).collect();
        }
        let primary = depth == 0;
        let shadows = scene.shading.shadows;
        // Nothing but the local model (no secondary rays, no atmosphere, nothing recorded):
        // the kernel's colours are the samples' colours, written straight out.
        debug_assert!(!PLAIN || (!RECORD && self.plain(depth)));
        // The declared uniform V of a camera level, for Blinn's H formed once per light.
        let uniform_view = match scene.shading.viewer {
            _ if !primary => None,
            ViewerMode::Infinite => Some(self.v_infinite),
            ViewerMode::Local if self.frame().orthographic => Some(-self.frame().forward),
            ViewerMode::Local => None,
        };
        for g in &mut lv.groups {
            g.batch.clear();
            g.batch.set_uniform_view(uniform_view);
            g.points.clear();
            g.shadow.clear();
        }
        lv.samples.clear();
        if !PLAIN {
            lv.samples.resize(rays.len(), State::default());
        }
        lv.next.clear();
        lv.next_widths.clear();
        // The integrator's materials stay at the front of the level's list (they never
        // change); the last call's per-point ones are dropped.
        if self.any_textured {
            if lv.materials.len() < self.materials.len() {
                lv.materials.clear();
                lv.materials.extend_from_slice(&self.materials);
            }
            lv.materials.truncate(self.materials.len());
        }

        // 1. The points each hit is evaluated at.
        for (i, (ray, hit)) in rays.iter().zip(hits).enumerate() {
            let Some(hit) = hit else {
                out[i] = scene.image.background;
                if RECORD {
                    records[i].lit = scene.image.background;
                    records[i].color = scene.image.background;
                }
                continue;
            };
            let sf = self.surface(ray, hit);
            let shape = &scene.objects[hit.object].shape;
            let g = &mut lv.groups[model_index(sf.settings.model)];
            let tracer = shadows.then_some((&self.tracer, shape, self.shading.shadow_offset()));
            let interpolation = match shape {
                Shape::Mesh(_) => scene.shading.interpolation,
                _ => Interpolation::Phong,
            };
            // The ray cone's width at the hit, and the texture look-ups there when its
            // material has maps that apply.
            let cone = self
                .any_textured
                .then(|| self.cone_width(widths.get(i).copied(), hit.t));
            let textured = cone.and_then(|width| {
                self.textured(
                    ray,
                    hit,
                    &sf,
                    width,
                    interpolation,
                    RECORD.then(|| &mut records[i].texture),
                )
            });
            // The material as shaded here (its maps applied).
            let shaded = textured
                .as_ref()
                .map_or(&self.materials[sf.material], |t| &t.material);
            let mut material = sf.material;
            let mut lit = Vec3A::ZERO;
            let mut tints = None;
            if let Some(t) = &textured {
                match (self.modulate[sf.material], interpolation) {
                    (Some([d, s]), Interpolation::Flat | Interpolation::Gouraud) => {
                        lit = t.material.emission;
                        tints = Some([(d, t.material.o_d), (s, t.material.o_s)]);
                    }
                    _ => {
                        material = lv.materials.len();
                        lv.materials.push(t.material);
                    }
                }
            }
            let mut add = |point: SurfacePoint, weight: Option<f32>| {
                match tints {
                    None => g.add(point, material, i, weight, tracer),
                    // Textured, per vertex or per face: the part without O_s and the part
                    // without O_d, each multiplied by its texel when summed.
                    Some(parts) => {
                        for (m, tint) in parts {
                            g.add(point, m as usize, i, Some(weight.unwrap_or(1.0)), tracer);
                            g.points.last_mut().expect("just added").tint = tint;
                        }
                    }
                }
                point
            };
            let point = match (shape, interpolation) {
                (Shape::Mesh(mesh), Interpolation::Flat) => {
                    let [a, b, c] = mesh.corners(hit.shape.triangle);
                    let centroid = (a + b + c) / 3.0;
                    let v = self.view_at(centroid, ray, primary);
                    add(SurfacePoint::new(centroid, sf.facing * sf.normal, v), None)
                }
                (Shape::Mesh(mesh), Interpolation::Gouraud) => {
                    let tri = hit.shape.triangle;
                    let corners = mesh.corners(tri);
                    let normals = mesh.corner_normals(tri);
                    let w = [1.0 - hit.shape.u - hit.shape.v, hit.shape.u, hit.shape.v];
                    for k in 0..3 {
                        let v = self.view_at(corners[k], ray, primary);
                        add(
                            SurfacePoint::new(corners[k], sf.facing * normals[k], v),
                            Some(w[k]),
                        );
                    }
                    let n = sf.facing * mesh.shading_normal(tri, hit.shape.u, hit.shape.v);
                    SurfacePoint::new(sf.p, n, self.view_at(sf.p, ray, primary))
                }
                (shape, _) => {
                    let n = textured
                        .as_ref()
                        .and_then(|t| t.normal)
                        .unwrap_or_else(|| self.smooth_normal(shape, hit, sf.facing, sf.normal));
                    add(
                        SurfacePoint::new(sf.p, n, self.view_at(sf.p, ray, primary)),
                        None,
                    )
                }
            };
            if !PLAIN {
                lv.samples[i] = State {
                    hit: true,
                    p: sf.p,
                    lit,
                    ..State::default()
                };
            }
            if RECORD {
                records[i].point = Some(point);
                records[i].normal = sf.normal;
                records[i].local = lit;
                records[i].material = Some(*shaded);
            }
            // The secondary rays this hit sends, if any.
            if !PLAIN && depth < scene.shading.max_depth && self.any_secondary {
                self.secondary(
                    ray,
                    (sf.p, self.tracer.offset_on(shape, sf.p)),
                    sf.side * sf.normal,
                    sf.normal,
                    shaded,
                    scene.materials[sf.material].fresnel,
                    (i, throughput.get(i).copied().unwrap_or(Vec3A::ONE)),
                    &mut lv.next,
                );
                if let Some(w) = cone {
                    lv.next_widths.resize(lv.next.len(), w);
                }
            }
        }

        // 2. Local shading, model by model.
        for (k, g) in lv.groups.iter_mut().enumerate() {
            if g.batch.is_empty() {
                continue;
            }
            let model = Model::ALL[k];
            let mut settings = scene.shading.settings;
            settings.model = model;
            g.colors.resize(g.batch.len(), Vec3A::ZERO);
            let (batch, colors) = (&g.batch, &mut g.colors);
            let materials = if self.any_textured {
                &lv.materials[..]
            } else {
                &self.materials[..]
            };
            if RECORD {
                let mut rec = SampleRecorder {
                    points: &g.points,
                    records: &mut *records,
                };
                self.shade_group(
                    &settings,
                    materials,
                    batch,
                    &g.shadow,
                    &mut lv.shadows,
                    colors,
                    &mut rec,
                );
            } else {
                self.shade_group(
                    &settings,
                    materials,
                    batch,
                    &g.shadow,
                    &mut lv.shadows,
                    colors,
                    &mut NoRecord,
                );
            }
            for (pt, &raw) in g.points.iter().zip(colors.iter()) {
                let c = if model == Model::Gl {
                    raw.clamp(Vec3A::ZERO, Vec3A::ONE)
                } else {
                    raw
                };
                if PLAIN {
                    out[pt.sample as usize] = c;
                    continue;
                }
                let s = &mut lv.samples[pt.sample as usize];
                match pt.weight {
                    None => s.lit = c,
                    Some(w) => s.lit += w * pt.tint * c,
                }
                if RECORD {
                    let r = &mut records[pt.sample as usize];
                    match pt.weight {
                        None => r.local = raw,
                        Some(w) => r.local += w * pt.tint * raw,
                    }
                }
            }
        }

        // 3. The secondary rays, a level at a time (in chunks for a deep tree).
        if !lv.next.is_empty() {
            for (c, chunk) in lv.next.chunks(CHUNK).enumerate() {
                if self.cancelled() {
                    break;
                }
                lv.next_rays.clear();
                lv.next_rays.extend(chunk.iter().map(|n| n.ray));
                lv.next_throughput.clear();
                lv.next_throughput
                    .extend(chunk.iter().map(|n| n.throughput));
                let start = c * CHUNK;
                let widths = lv
                    .next_widths
                    .get(start..start + chunk.len())
                    .unwrap_or(&[]);
                lv.next_hits.clear();
                self.tracer
                    .closest_hits(&lv.next_rays, self.tracer.epsilon, &mut lv.next_hits);
                lv.next_colors.resize(chunk.len(), Vec3A::ZERO);
                let colors = &mut lv.next_colors[..chunk.len()];
                if self.plain(depth + 1) {
                    self.level::<false, true>(
                        depth + 1,
                        &lv.next_rays,
                        &lv.next_hits,
                        widths,
                        &lv.next_throughput,
                        colors,
                        deeper,
                        &mut [],
                    );
                } else {
                    self.level::<false, false>(
                        depth + 1,
                        &lv.next_rays,
                        &lv.next_hits,
                        widths,
                        &lv.next_throughput,
                        colors,
                        deeper,
                        &mut [],
                    );
                }
                for (n, &c) in chunk.iter().zip(colors.iter()) {
                    let s = &mut lv.samples[n.sample as usize];
                    match n.branch {
                        Branch::Reflected => s.reflected = n.weight * c,
                        Branch::Transmitted => s.transmitted = n.weight * c,
                    }
                }
            }
        }

        // 4. The sum, then the atmosphere on camera samples.
        if PLAIN {
            return;
        }
        for (i, s) in lv.samples.iter().enumerate() {
            if !s.hit {
                continue;
            }
            let total = s.lit + s.reflected + s.transmitted;
            let (z, s0, color) = if primary {
                self.atmosphere(s.p, total)
            } else {
                (hits[i].map_or(0.0, |h| h.t), 1.0, total)
            };
            out[i] = color;
            if RECORD {
                let r = &mut records[i];
                r.depth = z;
                r.s0 = s0;
                r.lit = s.lit;
                r.reflected = s.reflected;
                r.transmitted = s.transmitted;
                r.color = color;
            }
        }
    }

    /// Shade one group (one model) with the visibility the scene and the shading ask for.
    #[allow(clippy::too_many_arguments)]
    fn shade_group<R: Record>(
        &self,
        settings: &Settings,
        materials: &[Material],
        batch: &PointBatch,
        shadow: &[ShadowEntry],
        shadows: &mut Shadows,
        out: &mut [Vec3A],
        record: &mut R,
    ) {
        let scene = self.scene();
        let lights = &scene.lights[..];
        if !scene.shading.shadows || settings.model == Model::Ambient {
            self.shading
                .shade(settings, materials, lights, batch, Unshadowed, out, record);
        } else if S::PACKET_SHADOWS {
            let visible = shadows.packets(&self.tracer, shadow);
            self.shading
                .shade(settings, materials, lights, batch, visible, out, record);
        } else {
            let visible = shadows.one_by_one(&self.tracer, shadow);
            self.shading
                .shade(settings, materials, lights, batch, visible, out, record);
        }
    }
}

/// What [`Integrator::textured`] gives: the material with its maps applied (under flat and
/// Gouraud, with O_d and O_s the texels themselves, which multiply the interpolated parts),
/// and the tilted normal, if a map tilts it.
struct Textured {
    material: Material,
    normal: Option<Vec3A>,
}

/// What [`Integrator::surface`] finds at a hit.
struct Surface {
    p: Vec3A,
    /// The shape's outward geometric normal.
    normal: Vec3A,
    /// The side the ray came from: 1 outside, −1 inside.
    side: f32,
    material: usize,
    settings: Settings,
    /// The sign the shading normal gets (see [`Integrator::surface`]).
    facing: f32,
}

impl<S: Shading> Integrator<'_, S> {
    /// The surface a ray's hit shades: the point, the outward normal, the side the ray came
    /// from (±1), the material and its settings, and `facing`, the sign the shading normal gets:
    /// turned to the ray, outside `gl`, whose one-sided lighting shades a back face with its
    /// front normal as OpenGL does.
    #[inline]
    fn surface(&self, ray: &Ray, hit: &Hit) -> Surface {
        let scene = self.scene();
        let shape = &scene.objects[hit.object].shape;
        let p = ray.at(hit.t);
        let normal = shape.normal_at(p, &hit.shape);
        let side = if normal.dot(ray.dir) > 0.0 { -1.0 } else { 1.0 };
        let material = self.tracer.material_index(hit);
        let settings = scene.settings_for(material);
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
    /// interpolated normal, another shape's `normal`, times `facing`, as [`Shading::normal`]
    /// has it.
    #[inline]
    fn smooth_normal(&self, shape: &Shape, hit: &Hit, facing: f32, normal: Vec3A) -> Vec3A {
        match shape {
            Shape::Mesh(mesh) => self.shading.normal(
                shape,
                &hit.shape,
                facing * mesh.shading_normal(hit.shape.triangle, hit.shape.u, hit.shape.v),
            ),
            _ => self.shading.normal(shape, &hit.shape, facing * normal),
        }
    }

    /// A ray's cone width at distance `t` from its origin, `width` its width there (`None`:
    /// a camera ray, the camera's cone).
    #[inline]
    fn cone_width(&self, width: Option<f32>, t: f32) -> f32 {
        width.unwrap_or(self.cone.width) + self.cone.spread * t
    }

    /// The textured material at a hit whose material has maps that apply, and the normal a
    /// bump or normal map tilts (shaded at its own point only: under flat and Gouraud
    /// interpolation the texels multiply the interpolated terms, and the normal stays).
    /// `width` is the ray's cone width at the hit; `record` gets the look-ups.
    fn textured(
        &self,
        ray: &Ray,
        hit: &Hit,
        sf: &Surface,
        width: f32,
        interpolation: Interpolation,
        record: Option<&mut Option<Lookups>>,
    ) -> Option<Textured> {
        // Only materials with a map the selection applies (those have modulated variants).
        self.modulate[sf.material]?;
        let scene = self.scene();
        let maps: &Maps = scene.materials[sf.material].maps.as_deref()?;
        let selection = scene.shading.textures;
        let shape = &scene.objects[hit.object].shape;
        let own_point = interpolation == Interpolation::Phong;
        let tilt = own_point && maps.perturbs_normal(selection);
        let outward = match shape {
            Shape::Mesh(mesh) if tilt => {
                mesh.shading_normal(hit.shape.triangle, hit.shape.u, hit.shape.v)
            }
            _ => sf.normal,
        };
        let at = shape.surface_uv(sf.p, &hit.shape, outward, tilt)?;
        let footprint = on_surface(width, sf.normal.dot(ray.dir));
        let filter = scene.shading.texture_filter;
        let mut lookups = record.is_some().then(|| Lookups {
            uv: at.uv,
            footprint,
            maps: Vec::new(),
        });
        let base = &self.materials[sf.material];
        let base = if own_point {
            *base
        } else {
            Material {
                o_d: Vec3A::ONE,
                o_s: Vec3A::ONE,
                ..*base
            }
        };
        let material = maps.apply(&base, &at, footprint, filter, selection, lookups.as_mut());
        let normal = tilt.then(|| {
            let n = self.smooth_normal(shape, hit, sf.facing, sf.normal);
            perturb_normal(
                maps,
                n,
                sf.facing,
                &at,
                footprint,
                filter,
                selection,
                lookups.as_mut(),
            )
        });
        if let (Some(r), Some(l)) = (record, lookups) {
            *r = Some(l);
        }
        Some(Textured { material, normal })
    }

    /// `V` at `p`: back along the camera ray for a local viewer (towards the eye in
    /// perspective, the constant view direction in orthographic), the constant for an infinite
    /// one. For a secondary ray it is always back along that ray.
    #[inline]
    fn view_at(&self, p: Vec3A, ray: &Ray, primary: bool) -> Vec3A {
        match self.scene().shading.viewer {
            _ if !primary => -ray.dir,
            ViewerMode::Infinite => self.v_infinite,
            ViewerMode::Local if self.frame().orthographic => -ray.dir,
            ViewerMode::Local => (self.frame().eye - p).normalize_or(-ray.dir),
        }
    }

    /// The reflected and transmitted rays of a hit at `p` (starting `offset` off the surface,
    /// [`Tracer::offset_on`]) and their weights `k_r` and `k_t`,
    /// onto `next` for sample `sample`; `n` is the geometric normal on the side the ray came
    /// from and `outward` the shape's outward normal. Inside/outside is the sign of
    /// `outward·d`: entering, `η = 1/ior`; leaving, `η = ior`. Total internal reflection sends
    /// the transmitted share into the reflected ray. With Fresnel (MTL illum 5 and 7, or
    /// `shading.fresnel`), Schlick's F splits the energy: reflected `F (k_r + k_t)`,
    /// transmitted `(1 − F) k_t`. `throughput` is the hit's ray's accumulated weight; a ray
    /// whose own (`throughput · w`, largest channel) is below `shading.bailout` is not traced:
    /// its term is 0.
    #[allow(clippy::too_many_arguments)]
    fn secondary(
        &self,
        ray: &Ray,
        (p, offset): (Vec3A, f32),
        n: Vec3A,
        outward: Vec3A,
        material: &Material,
        fresnel: bool,
        (sample, throughput): (usize, Vec3A),
        next: &mut Vec<Next>,
    ) {
        let (k_r, k_t) = (material.k_r, material.k_t);
        if k_r == Vec3A::ZERO && k_t == Vec3A::ZERO {
            return;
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
        if fresnel || self.scene().shading.fresnel {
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
        let sample = sample as u32;
        let bailout = self.scene().shading.bailout;
        // Traced: a non-zero weight whose accumulated weight reaches the bailout.
        let traced = |w: Vec3A| {
            let through = throughput * w;
            (w != Vec3A::ZERO && through.max_element() >= bailout).then_some(through)
        };
        if let Some(throughput) = traced(w_r) {
            let r = Ray::new(p + n * offset, reflect_dir(ray.dir, n).normalize());
            next.push(Next {
                ray: r,
                sample,
                weight: w_r,
                branch: Branch::Reflected,
                throughput,
            });
        }
        if let Some(t) = refracted {
            if let Some(throughput) = traced(w_t) {
                let r = Ray::new(p - n * offset, t);
                next.push(Next {
                    ray: r,
                    sample,
                    weight: w_t,
                    branch: Branch::Transmitted,
                    throughput,
                });
            }
        }
    }

    /// Depth cue or fog on a camera sample's colour: the distance used, the scale, the result.
    fn atmosphere(&self, p: Vec3A, c: Vec3A) -> (f32, f32, Vec3A) {
        let frame = self.frame();
        let eye_plane = (p - frame.eye).dot(frame.forward);
        match &self.scene().atmosphere {
            None => (eye_plane, 1.0, c),
            Some(Atmosphere::DepthCue(cue, distance)) => {
                let z0 = match distance {
                    DepthDistance::EyePlane => eye_plane,
                    DepthDistance::Radial => (p - frame.eye).length(),
                };
                (z0, cue.s0(z0), cue.apply(c, z0))
            }
            Some(Atmosphere::Fog(fog)) => {
                (eye_plane, fog.factor(eye_plane), fog.apply(c, eye_plane))
            }
        }
    }
}

/// Records camera samples' local terms as the kernel hands them out: a point's lights and
/// terms go to its sample, Gouraud's three corners' terms weighted (their lights are not kept).
struct SampleRecorder<'r> {
    points: &'r [Point],
    records: &'r mut [Sample],
}

impl Record for SampleRecorder<'_> {
    fn light(&mut self, point: usize, terms: &LightTerms) {
        let pt = self.points[point];
        if pt.weight.is_none() {
            self.records[pt.sample as usize].lights.push(*terms);
        }
    }

    fn point(&mut self, point: usize, shade: &Shade) {
        let pt = self.points[point];
        let s = &mut self.records[pt.sample as usize].shade;
        match pt.weight {
            None => *s = *shade,
            Some(w) => {
                let w = w * pt.tint;
                s.emission += w * shade.emission;
                s.ambient += w * shade.ambient;
                s.diffuse += w * shade.diffuse;
                s.specular += w * shade.specular;
            }
        }
    }
}

fn model_index(model: Model) -> usize {
    Model::ALL
        .iter()
        .position(|&m| m == model)
        .expect("Model::ALL lists every model")
}
