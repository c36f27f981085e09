//! Shading many points at once: the lecture's equation, as [`shade`](crate::shade) writes it,
//! evaluated eight points at a time over structure-of-arrays buffers.
//!
//! [`shade_batch`] gives every point of a [`PointBatch`] its colour. The terms are the formula
//! files' functions — [`lambert`], [`phong`] with [`r_dot_v`], [`blinn_phong`] with
//! [`n_dot_h`], [`Attenuation::factor`](crate::Attenuation::factor), [`Fog::factor`] — called
//! on eight lanes, so the renderer runs exactly the code those files show. Around them the
//! kernel does the bookkeeping a batch allows: `N·L` and `L·V` as `(N·(P_l − P))/d` without
//! forming `L`, each light's colours folded with the material's once per block, the
//! attenuation and visibility factors skipped where they are 1, and the terms summed into one
//! colour with fused multiply-adds where the CPU has them. [`shade_batch_recorded`] runs the
//! same kernel and also hands out every light's numbers — what `illum explain` prints — so an
//! explanation is the render's own arithmetic.
//!
//! The kernel is compiled twice on x86-64: for the baseline (SSE2, the [`Lane`] impl on
//! arrays) and with AVX2 and FMA, chosen at run time (`lanes::avx2`: the lanes exist only
//! after the CPU was found to have both). The two copies differ in the last places, where the
//! AVX2 one fuses; `tests/batch.rs` holds each to the scalar [`shade`](crate::shade), which
//! calls the same formulas on one point but samples the light by a division where the kernel
//! multiplies by a reciprocal. What does not change with the CPU is that a point's colour never
//! depends on the other points of its batch: padding lanes repeat a block's first point, and
//! the one shortcut that looks across points — `H` formed once for a light at infinity — is
//! taken only where the caller declares every point's `V` the same
//! ([`PointBatch::set_uniform_view`]).

// Lane loops index several arrays at once; iterators would hide that they are lanes.
#![allow(clippy::needless_range_loop)]

use crate::blinn_phong::{blinn_phong, halfway, n_dot_h};
use crate::exponent::{Exponent, Raise};
use crate::fog::Fog;
use crate::lambert::lambert;
use crate::lanes::avx2::{Avx2Fma, Store3, WithLanes};
use crate::lanes::{dot, splat3, Lane, Lanes3, Portable};
use crate::light::{Light, LightKind, LightSample, Spot};
use crate::material::Material;
use crate::model::{LightTerms, Model, Settings, Shade, SpecularWeight, SurfacePoint};
use crate::optics::{reflect, schlick, schlick_f0};
use crate::phong::{phong, r_dot_v};
use crate::Attenuation;
use glam::Vec3A;

/// Points per block of a [`PointBatch`]; the kernel shades a block as two halves of eight.
pub const LANES: usize = 16;

/// The kernel's lanes per step.
const HALF: usize = 8;

type Lanes16 = [f32; LANES];

/// Points to shade, stored as structure of arrays in blocks of [`LANES`]: position, normal,
/// view vector and a material index per point.
///
/// ```
/// use illum_shading::{PointBatch, SurfacePoint, Vec3A};
/// let mut batch = PointBatch::default();
/// batch.push(&SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Z), 0);
/// assert_eq!(batch.len(), 1);
/// assert_eq!(batch.point(0).n, Vec3A::Z);
/// ```
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointBatch {
    blocks: Vec<Block>,
    len: usize,
    /// The largest material index pushed (0 when empty), so that the kernel checks the
    /// indices against the material table once, not by a pass over every block.
    max_material: u32,
    /// `V` of every point, where the caller declares it one vector for all.
    uniform_view: Option<Vec3A>,
}

/// Sixteen points in lanes. Lanes past the batch's end repeat its block's first point.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Block {
    p: [Lanes16; 3],
    n: [Lanes16; 3],
    v: [Lanes16; 3],
    material: [u32; LANES],
    /// Whether the lanes have different materials (padding lanes repeat lane 0's).
    mixed: bool,
}

impl PointBatch {
    /// An empty batch with room for `capacity` points.
    #[must_use]
    pub fn with_capacity(capacity: usize) -> PointBatch {
        PointBatch {
            blocks: Vec::with_capacity(capacity.div_ceil(LANES)),
            len: 0,
            max_material: 0,
            uniform_view: None,
        }
    }

    /// Declare that every point's `V` is `v` (a viewer at infinity, or an orthographic camera's
    /// rays), or undo that with `None`. The kernel may then form Blinn's `H` once per light at
    /// infinity instead of per point — the one shortcut that looks across points, and it looks
    /// at this declaration, never at the data, so a point's colour does not depend on its
    /// neighbours. Kept by [`PointBatch::clear`].
    ///
    /// # Panics
    /// In debug builds, [`PointBatch::push`] panics on a point whose `V` is not `v`.
    pub fn set_uniform_view(&mut self, v: Option<Vec3A>) {
        self.uniform_view = v;
    }

    /// The declared uniform `V`, if any.
    #[must_use]
    pub fn uniform_view(&self) -> Option<Vec3A> {
        self.uniform_view
    }

    /// Add a point shaded with `materials[material]`.
    #[inline(always)]
    pub fn push(&mut self, point: &SurfacePoint, material: u32) {
        debug_assert!(
            self.uniform_view.is_none_or(|v| v == point.v),
            "a point's V differs from the batch's declared uniform V"
        );
        let k = self.len % LANES;
        if k == 0 {
            // Padding lanes repeat the first point, so a partial block is uniform wherever a
            // full one would be (the kernel's shortcuts then give every lane the same bits).
            let lanes = |v: Vec3A| [[v.x; LANES], [v.y; LANES], [v.z; LANES]];
            self.blocks.push(Block {
                p: lanes(point.p),
                n: lanes(point.n),
                v: lanes(point.v),
                material: [material; LANES],
                mixed: false,
            });
        }
        let b = self.blocks.last_mut().expect("a block was just pushed");
        b.mixed |= material != b.material[0];
        // Written out: a loop over (lanes, value) pairs compiles to more than the stores.
        b.p[0][k] = point.p.x;
        b.p[1][k] = point.p.y;
        b.p[2][k] = point.p.z;
        b.n[0][k] = point.n.x;
        b.n[1][k] = point.n.y;
        b.n[2][k] = point.n.z;
        b.v[0][k] = point.v.x;
        b.v[1][k] = point.v.y;
        b.v[2][k] = point.v.z;
        b.material[k] = material;
        self.max_material = self.max_material.max(material);
        self.len += 1;
    }

    /// Number of points.
    #[must_use]
    #[inline]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the batch has no points.
    #[must_use]
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Remove every point, keeping the memory and the declared uniform `V`.
    pub fn clear(&mut self) {
        self.blocks.clear();
        self.len = 0;
        self.max_material = 0;
    }

    /// The `i`-th point.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[must_use]
    pub fn point(&self, i: usize) -> SurfacePoint {
        assert!(i < self.len, "point {i} of a batch of {}", self.len);
        let (b, k) = (&self.blocks[i / LANES], i % LANES);
        let at = |a: &[Lanes16; 3]| Vec3A::new(a[0][k], a[1][k], a[2][k]);
        SurfacePoint::new(at(&b.p), at(&b.n), at(&b.v))
    }

    /// The eye-plane depth `(P − eye)·forward` of every point into `out[..self.len()]`, as
    /// `(p - eye).dot(forward)` computes it: the `z` that [`Fog::apply_all`] and
    /// [`DepthCue::apply_all`](crate::DepthCue::apply_all) take.
    ///
    /// ```
    /// use illum_shading::{PointBatch, SurfacePoint, Vec3A};
    /// let mut batch = PointBatch::default();
    /// batch.push(&SurfacePoint::new(Vec3A::new(1.0, 2.0, -5.0), Vec3A::Z, Vec3A::Z), 0);
    /// let mut z = [0.0];
    /// // Eye at the origin looking down −z: the depth is −p.z = 5.
    /// batch.depths(Vec3A::ZERO, -Vec3A::Z, &mut z);
    /// assert_eq!(z, [5.0]);
    /// ```
    ///
    /// # Panics
    /// If `out` is shorter than the batch.
    pub fn depths(&self, eye: Vec3A, forward: Vec3A, out: &mut [f32]) {
        assert!(out.len() >= self.len, "output shorter than the batch");
        for (i, o) in out[..self.len].iter_mut().enumerate() {
            let p = self.point(i).p;
            *o = eye_depth([p.x, p.y, p.z], eye, forward);
        }
    }

    /// The distance `|P − eye|` of every point into `out[..self.len()]`, as
    /// `(p - eye).length()` computes it (the depth cue's radial distance).
    ///
    /// ```
    /// use illum_shading::{PointBatch, SurfacePoint, Vec3A};
    /// let mut batch = PointBatch::default();
    /// batch.push(&SurfacePoint::new(Vec3A::new(3.0, 4.0, 0.0), Vec3A::Z, Vec3A::Z), 0);
    /// let mut d = [0.0];
    /// batch.distances(Vec3A::ZERO, &mut d);
    /// assert_eq!(d, [5.0]); // √(3² + 4²)
    /// ```
    ///
    /// # Panics
    /// If `out` is shorter than the batch.
    pub fn distances(&self, eye: Vec3A, out: &mut [f32]) {
        assert!(out.len() >= self.len, "output shorter than the batch");
        for (i, o) in out[..self.len].iter_mut().enumerate() {
            let d = self.point(i).p - eye;
            *o = (d.x * d.x + d.y * d.y + d.z * d.z).sqrt();
        }
    }

    /// The material index of the `i`-th point.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    #[must_use]
    pub fn material(&self, i: usize) -> u32 {
        assert!(i < self.len, "point {i} of a batch of {}", self.len);
        self.blocks[i / LANES].material[i % LANES]
    }
}

/// `(p − eye)·forward` in glam's order, `(x·x' + y·y') + z·z'`, two roundings a step: the
/// depth fog takes, in the kernel's lanes and point by point alike.
#[inline(always)]
fn eye_depth<S: Lane>(p: Lanes3<S>, eye: Vec3A, forward: Vec3A) -> S {
    let d = [
        p[0] - S::splat(eye.x),
        p[1] - S::splat(eye.y),
        p[2] - S::splat(eye.z),
    ];
    d[0] * S::splat(forward.x) + d[1] * S::splat(forward.y) + d[2] * S::splat(forward.z)
}

/// How much of each light arrives at each point: what [`shade_batch`] asks where
/// [`shade`](crate::shade) would call its `visible`.
///
/// Any `FnMut(light, point, LightSample) -> f32` is one; [`Unshadowed`] is the constant 1,
/// which lets the kernel skip the per-point questions altogether.
pub trait Visibility {
    /// `true` when [`Visibility::fraction`] is always 1 and need not be asked.
    const ALWAYS_VISIBLE: bool = false;
    /// The fraction of light `light` that reaches point `point` (1 unoccluded, 0 in shadow).
    fn fraction(&mut self, light: usize, point: usize, sample: LightSample) -> f32;

    /// [`Visibility::fraction`] for points `first + k`, for each bit `k` of `lanes`, into
    /// `out[k]`; `sample(k)` is point `first + k`'s sample. The kernel asks this once for
    /// eight neighbouring points instead of once a point. The default asks `fraction` lane by
    /// lane in order, and an implementation must give what that gives.
    #[inline(always)]
    fn fractions(
        &mut self,
        light: usize,
        first: usize,
        lanes: u8,
        sample: impl Fn(usize) -> LightSample,
        out: &mut [f32; 8],
    ) {
        let mut bits = lanes;
        while bits != 0 {
            let k = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            out[k] = self.fraction(light, first + k, sample(k));
        }
    }
}

impl<F: FnMut(usize, usize, LightSample) -> f32> Visibility for F {
    #[inline(always)]
    fn fraction(&mut self, light: usize, point: usize, sample: LightSample) -> f32 {
        self(light, point, sample)
    }
}

/// Every light reaches every point: no shadows.
#[derive(Clone, Copy, Debug, Default)]
pub struct Unshadowed;

impl Visibility for Unshadowed {
    const ALWAYS_VISIBLE: bool = true;
    #[inline(always)]
    fn fraction(&mut self, _: usize, _: usize, _: LightSample) -> f32 {
        1.0
    }
}

/// What [`shade_batch_recorded`] hands out besides the colours: each light's numbers at each
/// point ([`LightTerms`], in light order) and then each point's terms summed ([`Shade`]).
///
/// The numbers are the kernel's own: `N·L`, `R·V` or `N·H`, the power, `f_att`, the shadow
/// fraction and each light's three terms are the values that went into the point's colour.
/// `R` and `H` are formed for the record only (the kernel works from dot products), and each
/// light's terms are the products before the kernel sums them, so [`Shade::color`] of the
/// record equals the colour to within the rounding of that sum.
pub trait Record {
    /// `false` for [`NoRecord`]: the kernel then compiles without the recording.
    const ON: bool = true;
    /// Light `terms.index`'s numbers at point `point`.
    fn light(&mut self, point: usize, terms: &LightTerms);
    /// Point `point`'s terms, summed over the lights (after its last [`Record::light`]).
    fn point(&mut self, point: usize, shade: &Shade);
}

/// Records nothing: [`shade_batch`].
#[derive(Clone, Copy, Debug, Default)]
pub struct NoRecord;

impl Record for NoRecord {
    const ON: bool = false;
    #[inline(always)]
    fn light(&mut self, _: usize, _: &LightTerms) {}
    #[inline(always)]
    fn point(&mut self, _: usize, _: &Shade) {}
}

/// Shade every point of `batch`: `out[i]` is the colour of `batch.point(i)` with
/// `materials[batch.material(i)]` under `lights` — what [`shade`](crate::shade) gives for it, to
/// within a few units in the last place.
///
/// `visible` is asked exactly where `shade`'s `visible` would be — for each light that can
/// light point `i` directly — and its fraction scales that light's diffuse and specular terms;
/// a closure `|light, i, sample| fraction` or [`Unshadowed`].
///
/// ```
/// use illum_shading::{shade_batch, Light, Material, Model, PointBatch, Settings, SurfacePoint,
///     Unshadowed, Vec3A};
/// // The lecture's Phong at one point, head-on light and viewer:
/// // I = k_a I_a + I_p (k_d N·L + k_s (R·V)^n) = 0.1 + 0.5·1 + 0.3·1^10 = 0.9.
/// let settings = Settings::new(Model::Phong, Vec3A::ONE);
/// let m = Material::lecture(0.1, 0.5, 0.3, 10.0, Vec3A::ONE);
/// let light = Light::directional(-Vec3A::Z, Vec3A::ONE);
/// let mut batch = PointBatch::default();
/// batch.push(&SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Z), 0);
/// let mut out = [Vec3A::ZERO];
/// shade_batch(&settings, &[m], &[light], &batch, Unshadowed, &mut out);
/// assert!((out[0].x - 0.9).abs() < 1e-6);
/// ```
///
/// # Panics
/// If `out` is shorter than the batch or a material index is out of range.
pub fn shade_batch<V: Visibility>(
    settings: &Settings,
    materials: &[Material],
    lights: &[Light],
    batch: &PointBatch,
    visible: V,
    out: &mut [Vec3A],
) {
    let mut none = NoRecord;
    run(
        settings, materials, lights, batch, visible, None, &mut none, false, out,
    );
}

/// [`shade_batch`], also handing every light's numbers at every point, and every point's
/// summed terms, to `record`: the same kernel, so the numbers are those of the colours.
///
/// ```
/// use illum_shading::{shade_batch_recorded, Light, LightTerms, Material, Model, PointBatch,
///     Record, Settings, Shade, SurfacePoint, Unshadowed, Vec3A};
/// struct Keep(Vec<LightTerms>);
/// impl Record for Keep {
///     fn light(&mut self, _: usize, t: &LightTerms) { self.0.push(*t) }
///     fn point(&mut self, _: usize, _: &Shade) {}
/// }
/// // Light at 60° from the normal: N·L = 0.5, diffuse = k_d N·L = 0.8 · 0.5 = 0.4.
/// let l = Vec3A::new(60f32.to_radians().sin(), 0.0, 60f32.to_radians().cos());
/// let mut batch = PointBatch::default();
/// batch.push(&SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Z), 0);
/// let mut keep = Keep(Vec::new());
/// let mut out = [Vec3A::ZERO];
/// shade_batch_recorded(&Settings::new(Model::Lambert, Vec3A::ZERO),
///     &[Material::lecture(0.0, 0.8, 0.0, 1.0, Vec3A::ONE)], &[Light::directional(-l, Vec3A::ONE)],
///     &batch, Unshadowed, &mut out, &mut keep);
/// assert!((keep.0[0].n_dot_l - 0.5).abs() < 1e-6 && (keep.0[0].diffuse.x - 0.4).abs() < 1e-6);
/// assert_eq!(out[0], keep.0[0].diffuse);
/// ```
///
/// # Panics
/// As [`shade_batch`].
pub fn shade_batch_recorded<V: Visibility, R: Record>(
    settings: &Settings,
    materials: &[Material],
    lights: &[Light],
    batch: &PointBatch,
    visible: V,
    out: &mut [Vec3A],
    record: &mut R,
) {
    run(
        settings, materials, lights, batch, visible, None, record, false, out,
    );
}

/// [`shade_batch`], then [`Fog::apply`] to each colour at its eye-plane depth
/// `(P − eye)·forward`, in one pass: the colours leave the kernel fogged. The same bits as
/// `shade_batch`, [`PointBatch::depths`] and [`Fog::apply_all`] one after the other, without
/// the two extra passes over the colours — for a caller whose colour is the local model's and
/// nothing else (no reflection, refraction or clamp between the lighting and the fog).
///
/// ```
/// use illum_shading::{shade_batch_fog, Fog, FogMode, Light, Material, Model, PointBatch,
///     Settings, SurfacePoint, Unshadowed, Vec3A};
/// // Ambient only: I = k_a I_a = 0.5. The point is at depth 25 from the eye at the origin
/// // looking down −z, halfway into linear fog from 10 to 40: f = 0.5, C' = 0.5·0.5 + 0.5·1.
/// let settings = Settings::new(Model::Ambient, Vec3A::ONE);
/// let m = Material::lecture(0.5, 0.0, 0.0, 1.0, Vec3A::ONE);
/// let fog = Fog { mode: FogMode::Linear { start: 10.0, end: 40.0 }, color: Vec3A::ONE };
/// let mut batch = PointBatch::default();
/// batch.push(&SurfacePoint::new(Vec3A::new(0.0, 0.0, -25.0), Vec3A::Z, Vec3A::Z), 0);
/// let mut out = [Vec3A::ZERO];
/// let (eye, forward) = (Vec3A::ZERO, -Vec3A::Z);
/// shade_batch_fog(&settings, &[m], &[], &batch, Unshadowed, &fog, eye, forward, &mut out);
/// assert_eq!(out[0], Vec3A::splat(0.75));
/// ```
///
/// # Panics
/// As [`shade_batch`].
#[allow(clippy::too_many_arguments)]
pub fn shade_batch_fog<V: Visibility>(
    settings: &Settings,
    materials: &[Material],
    lights: &[Light],
    batch: &PointBatch,
    visible: V,
    fog: &Fog,
    eye: Vec3A,
    forward: Vec3A,
    out: &mut [Vec3A],
) {
    let fog = EyeFog {
        fog: *fog,
        eye,
        forward,
    };
    let mut none = NoRecord;
    run(
        settings,
        materials,
        lights,
        batch,
        visible,
        Some(&fog),
        &mut none,
        false,
        out,
    );
}

/// The instructions [`shade_batch`] and its kin run on this CPU: `"avx2+fma"` (eight `f32`
/// lanes in AVX2 registers, multiply-adds fused) where the CPU has both, found at run time, or
/// `"portable"` (the same eight lanes as an array, compiled for the baseline target: SSE2 on
/// x86-64). `illum bench` prints it.
///
/// ```
/// let set = illum_shading::kernel_instruction_set();
/// assert!(set == "avx2+fma" || set == "portable");
/// ```
#[must_use]
pub fn kernel_instruction_set() -> &'static str {
    match Avx2Fma::detect() {
        Some(_) => "avx2+fma",
        None => "portable",
    }
}

/// [`shade_batch`] with the kernel compiled for the baseline target whatever the CPU has: for
/// tests that hold both copies of the kernel to the scalar path.
#[doc(hidden)]
pub fn shade_batch_portable<V: Visibility>(
    settings: &Settings,
    materials: &[Material],
    lights: &[Light],
    batch: &PointBatch,
    visible: V,
    out: &mut [Vec3A],
) {
    let mut none = NoRecord;
    run(
        settings, materials, lights, batch, visible, None, &mut none, true, out,
    );
}

/// Fog as [`shade_batch_fog`] applies it.
#[derive(Clone, Copy)]
struct EyeFog {
    fog: Fog,
    eye: Vec3A,
    forward: Vec3A,
}

impl EyeFog {
    /// Fog the colours `c` of points `p`: [`Fog::apply`] at [`PointBatch::depths`]'s depth,
    /// operation for operation.
    #[inline(always)]
    fn apply<S: Lane>(&self, p: &Lanes3<S>, c: &mut Lanes3<S>) {
        let f = self.fog.factor(eye_depth(*p, self.eye, self.forward));
        for (ch, c) in c.iter_mut().enumerate() {
            *c = crate::depth_cue::fade(f, *c, self.fog.color[ch]);
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run<V: Visibility, R: Record>(
    settings: &Settings,
    materials: &[Material],
    lights: &[Light],
    batch: &PointBatch,
    mut visible: V,
    fog: Option<&EyeFog>,
    record: &mut R,
    portable: bool,
    out: &mut [Vec3A],
) {
    assert!(out.len() >= batch.len(), "output shorter than the batch");
    assert!(
        batch.is_empty() || (batch.max_material as usize) < materials.len(),
        "a material index is out of range"
    );
    let fresnel = settings.specular_weight == SpecularWeight::Fresnel;
    let factors: Vec<Factors> = materials
        .iter()
        .map(|m| Factors::of(m, settings, fresnel))
        .collect();
    let lights: Vec<KernelLight> = lights.iter().map(KernelLight::of).collect();
    let kernel = Kernel {
        model: settings.model,
        fresnel,
        factors: &factors,
        lights: &lights,
        batch,
        visible: &mut visible,
        fog,
        record,
        out,
    };
    match Avx2Fma::detect().filter(|_| !portable) {
        Some(token) => token.run(kernel),
        None => kernel.with::<Portable>(),
    }
}

/// A material's factors as the kernel reads them.
#[derive(Clone, Copy)]
struct Factors {
    /// `E + k_a I_a O_d`.
    base: Vec3A,
    /// `E` and `k_a I_a O_d` apart, for the record.
    emission: Vec3A,
    global_ambient: Vec3A,
    ka_od: Vec3A,
    kd_od: Vec3A,
    /// What multiplies a light's specular colour: `k_s O_s`, or `O_s` alone where `W(θ)`
    /// replaces `k_s`.
    specular: Vec3A,
    k_s: Vec3A,
    exponent: Exponent,
    /// Schlick's `F0` against air, for `W(θ)`.
    f0: f32,
}

impl Factors {
    fn of(m: &Material, settings: &Settings, fresnel: bool) -> Factors {
        let global_ambient = crate::ambient::ambient(m.k_a, settings.ambient, m.o_d);
        Factors {
            base: m.emission + global_ambient,
            emission: m.emission,
            global_ambient,
            ka_od: m.k_a * m.o_d,
            kd_od: m.k_d * m.o_d,
            specular: if fresnel { m.o_s } else { m.k_s * m.o_s },
            k_s: m.k_s,
            exponent: Exponent::of(m.n),
            f0: schlick_f0(1.0, m.ior),
        }
    }
}

/// A light as the kernel reads it.
#[derive(Clone, Copy)]
struct KernelLight {
    /// The position of a point light, or `L` of a light at infinity.
    at: Vec3A,
    point: bool,
    /// The spot factor of a light at infinity (1 without a cone; the same at every point); 1
    /// for a point light.
    spot: f32,
    /// A point light's cone, whose factor is found per point from `L`.
    cone: Option<Spot>,
    attenuation: Attenuation,
    diffuse: Vec3A,
    specular: Vec3A,
    ambient: Vec3A,
    /// No attenuation and no spot factor: `f_att · spot` is 1 everywhere.
    unit: bool,
    /// The light has an ambient colour of its own.
    has_ambient: bool,
}

impl KernelLight {
    fn of(light: &Light) -> KernelLight {
        let (at, point, spot, cone) = match light.kind {
            LightKind::Point { position } => (position, true, 1.0, None),
            LightKind::Spot { position, spot } => (position, true, 1.0, Some(spot)),
            LightKind::Directional { direction } => (-direction, false, 1.0, None),
            LightKind::DirectionalSpot { direction, spot } => {
                (-direction, false, spot.factor(-direction), None)
            }
        };
        // Lights at infinity are never attenuated.
        let attenuation = if point {
            light.attenuation
        } else {
            Attenuation::None
        };
        KernelLight {
            at,
            point,
            spot,
            cone,
            attenuation,
            diffuse: light.diffuse,
            specular: light.specular,
            ambient: light.ambient,
            unit: spot == 1.0 && cone.is_none() && attenuation == Attenuation::None,
            has_ambient: light.ambient != Vec3A::ZERO,
        }
    }
}

/// Everything one call shades, handed to the lanes the CPU has.
struct Kernel<'a, V, R> {
    model: Model,
    fresnel: bool,
    factors: &'a [Factors],
    lights: &'a [KernelLight],
    batch: &'a PointBatch,
    visible: &'a mut V,
    fog: Option<&'a EyeFog>,
    record: &'a mut R,
    out: &'a mut [Vec3A],
}

/// The models, as the kernel's const parameter.
const AMBIENT: u8 = 0;
const LAMBERT: u8 = 1;
const PHONG: u8 = 2;
const BLINN: u8 = 3;

impl<V: Visibility, R: Record> WithLanes for Kernel<'_, V, R> {
    type Output = ();
    #[inline(always)]
    fn with<S: Lane + Store3>(self) {
        // Direct calls (not a function pointer), so each inlines into its caller and is compiled
        // with the caller's target features.
        match self.model {
            Model::Ambient => blocks::<S, V, R, AMBIENT>(self),
            Model::Lambert => blocks::<S, V, R, LAMBERT>(self),
            Model::Phong => blocks::<S, V, R, PHONG>(self),
            Model::BlinnPhong | Model::Gl => blocks::<S, V, R, BLINN>(self),
        }
    }
}

#[inline(always)]
fn blocks<S: Lane + Store3, V: Visibility, R: Record, const MODEL: u8>(k: Kernel<'_, V, R>) {
    let batch = k.batch;
    // H per light at infinity, when every V is the declared one (Blinn-Phong).
    let halfway: Vec<Option<Vec3A>> = match batch.uniform_view {
        Some(v0) if MODEL == BLINN => k
            .lights
            .iter()
            .map(|l| (!l.point).then(|| halfway(l.at, v0)))
            .collect(),
        _ => Vec::new(),
    };
    let mut mixed = MixedLanes::new();
    // Per light, its colours times the material's (diffuse, specular, ambient), for the last
    // uniform block's material: read from memory by the kernel, not formed per block.
    let mut colors: Vec<[Vec3A; 3]> = Vec::new();
    let mut colors_of = None;
    let mut h = Half {
        model_lights: k.lights,
        fresnel: k.fresnel,
        factors: k.factors,
        halfway: &halfway,
        visible: k.visible,
        fog: k.fog,
        record: k.record,
    };
    for (i, block) in batch.blocks.iter().enumerate() {
        let start = i * LANES;
        let count = (batch.len - start).min(LANES);
        prefetch(batch.blocks.get(i + 2));
        let f = &k.factors[block.material[0] as usize];
        if block.mixed {
            mixed.gather(k.factors, &block.material);
        } else if colors_of != Some(block.material[0]) {
            colors.clear();
            colors.extend(k.lights.iter().map(|l| {
                [
                    fold(l.diffuse, f.kd_od),
                    fold(l.specular, f.specular),
                    fold(l.ambient, f.ka_od),
                ]
            }));
            colors_of = Some(block.material[0]);
        }
        for lo in (0..count).step_by(HALF) {
            let at = At {
                block,
                start,
                lo,
                count: (count - lo).min(HALF),
            };
            let out = &mut k.out[start + lo..start + lo + at.count];
            if block.mixed {
                shade_half::<S, V, R, MODEL, true>(&mut h, f, &mixed, &[], &at, out);
            } else {
                shade_half::<S, V, R, MODEL, false>(&mut h, f, &mixed, &colors, &at, out);
            }
        }
    }
}

/// What every half of a call shares.
struct Half<'a, V, R> {
    model_lights: &'a [KernelLight],
    fresnel: bool,
    factors: &'a [Factors],
    /// `H` of light `i` for the whole batch, where the batch's `V` is declared uniform and the
    /// light at infinity (Blinn-Phong); else empty or `None`.
    halfway: &'a [Option<Vec3A>],
    visible: &'a mut V,
    fog: Option<&'a EyeFog>,
    record: &'a mut R,
}

/// Which eight (or fewer) points of a block a half shades.
struct At<'a> {
    block: &'a Block,
    /// The block's first point in the batch.
    start: usize,
    /// The half's first lane in the block (0 or 8).
    lo: usize,
    /// Points in the half (1 to 8).
    count: usize,
}

impl At<'_> {
    /// Eight lanes of a block's array, from the half's first.
    #[inline(always)]
    fn lanes<S: Lane>(&self, a: &Lanes16) -> S {
        S::load(&a[self.lo..self.lo + HALF])
    }

    #[inline(always)]
    fn lanes3<S: Lane>(&self, a: &[Lanes16; 3]) -> Lanes3<S> {
        [self.lanes(&a[0]), self.lanes(&a[1]), self.lanes(&a[2])]
    }

    /// The material of lane `k`.
    #[inline(always)]
    fn material(&self, k: usize) -> usize {
        self.block.material[self.lo + k] as usize
    }
}

/// The exponents of a mixed block's lanes: each lane raised by its own material's rule, so a
/// lane's bits do not depend on the other lanes.
struct PerLane<'a>(&'a [Exponent; LANES], usize);

impl<S: Lane> Raise<S> for PerLane<'_> {
    #[inline(always)]
    fn raise(&self, x: S) -> S {
        let mut a = x.to_array();
        for (k, x) in a.as_mut().iter_mut().enumerate() {
            *x = self.0[self.1 + k].raise(*x);
        }
        S::from_array(a)
    }
}

/// A light's colour times the material's, for the half's lanes: read lane by lane from
/// `lanes_of` when the block has several materials (`mixed`), else the block's one `uniform`
/// product — the same product either way (`fold`'s, kept finite).
///
/// A function, not a closure in [`shade_half`]: a closure is compiled without the AVX2
/// copy's target features and called out of line with its intrinsics (ARCHITECTURE.md,
/// "Plain `[f32; 8]` lane loops").
#[inline(always)]
fn times<S: Lane>(
    mixed: bool,
    at: &At<'_>,
    light: Vec3A,
    uniform: &Vec3A,
    lanes_of: &[Lanes16; 3],
) -> Lanes3<S> {
    if mixed {
        let m = at.lanes3::<S>(lanes_of);
        let max = S::splat(f32::MAX);
        [
            (S::splat(light.x) * m[0]).min(max),
            (S::splat(light.y) * m[1]).min(max),
            (S::splat(light.z) * m[2]).min(max),
        ]
    } else {
        splat3(*uniform)
    }
}

/// `L` itself, for the spot, a shadow question or the record: `to · inv` where the lane's
/// distance is usable (`ok`), else (0, 0, 1); a light at infinity's
/// one direction `at`. A function for the reason [`times`] gives.
#[inline(always)]
fn l_of<S: Lane>(to_inv: &Option<(Lanes3<S>, S, S::Mask)>, at: Vec3A) -> Lanes3<S> {
    let (zero, one) = (S::splat(0.0), S::splat(1.0));
    match to_inv {
        Some((to, inv, ok)) => [
            S::select(*ok, to[0] * *inv, zero),
            S::select(*ok, to[1] * *inv, zero),
            S::select(*ok, to[2] * *inv, one),
        ],
        None => splat3(at),
    }
}

/// Shade one half-block: for each light `L`, `N·L` and `L·V`, the attenuation, the spot and
/// the shadow fraction, the formulas' diffuse and specular factors, and the three terms summed
/// into the colour (`E + k_a I_a O_d` first, then light by light ambient, diffuse, specular).
/// `MIXED`: the block has several materials, read lane by lane from `mixed`; else one, whose
/// products with each light's colours are `colors`.
#[inline(always)]
fn shade_half<S: Lane + Store3, V: Visibility, R: Record, const MODEL: u8, const MIXED: bool>(
    h: &mut Half<'_, V, R>,
    f: &Factors,
    mixed: &MixedLanes,
    colors: &[[Vec3A; 3]],
    at: &At<'_>,
    out: &mut [Vec3A],
) {
    let specular_model = MODEL == PHONG || MODEL == BLINN;
    let (zero, one) = (S::splat(0.0), S::splat(1.0));
    let block = at.block;
    let (p, n, v) = (
        at.lanes3::<S>(&block.p),
        at.lanes3::<S>(&block.n),
        at.lanes3::<S>(&block.v),
    );
    let n_dot_v = if specular_model { dot(&n, &v) } else { zero };
    let mut c = if MIXED {
        at.lanes3(&mixed.base)
    } else {
        splat3(f.base)
    };
    let exponent = PerLane(&mixed.exponent, at.lo);
    // By value: read once, kept in a register across the lights.
    let uniform_exponent = f.exponent;
    // The terms summed apart, for the record.
    let (mut ambient, mut diffuse, mut specular) = ([zero; 3], [zero; 3], [zero; 3]);
    for (index, light) in h.model_lights.iter().enumerate() {
        // N·L, L·V, and (for the spot, the shadow question and the record) L and d.
        let (n_dot_l, l_dot_v, to_inv, distance, f_att);
        let constant_h = h.halfway.get(index).copied().flatten();
        if light.point {
            let to = [
                S::splat(light.at.x) - p[0],
                S::splat(light.at.y) - p[1],
                S::splat(light.at.z) - p[2],
            ];
            // d > 0 and d < ∞ as d² is (d = √d², rounded).
            let d2 = dot(&to, &to);
            let finite = d2.lt(S::splat(f32::INFINITY));
            let ok = d2.gt(zero) & finite;
            let d = d2.sqrt();
            let inv = one / d;
            // L = (P_l − P)/d, or +z at the light and out of range (as `Light::sample`).
            n_dot_l = S::select(ok, dot(&n, &to) * inv, n[2]);
            l_dot_v = if specular_model {
                S::select(ok, dot(&to, &v) * inv, v[2])
            } else {
                zero
            };
            let needs_d = !V::ALWAYS_VISIBLE || R::ON || light.attenuation != Attenuation::None;
            distance = if needs_d {
                S::select(finite, d, S::splat(f32::MAX))
            } else {
                zero
            };
            f_att = light.attenuation.factor(distance);
            to_inv = Some((to, inv, ok));
        } else {
            let l = splat3::<S>(light.at);
            n_dot_l = dot(&n, &l);
            l_dot_v = if specular_model && constant_h.is_none() {
                dot(&l, &v)
            } else {
                zero
            };
            distance = S::splat(f32::INFINITY);
            f_att = one;
            to_inv = None;
        }
        let spot = match light.cone {
            Some(cone) => {
                let l = l_of(&to_inv, light.at);
                let l = [l[0].to_array(), l[1].to_array(), l[2].to_array()];
                let mut s = S::splat(0.0).to_array();
                for (k, s) in s.as_mut().iter_mut().enumerate() {
                    let lk = Vec3A::new(l[0].as_ref()[k], l[1].as_ref()[k], l[2].as_ref()[k]);
                    *s = cone.factor(lk);
                }
                S::from_array(s)
            }
            None => S::splat(light.spot),
        };
        let scale = f_att * spot;
        let facing = n_dot_l.gt(zero);

        // The specular factor: R·V (Phong) or N·H (Blinn-Phong), raised where N·L > 0.
        let (mut cos, mut spec) = (zero, zero);
        if specular_model {
            cos = if MODEL == PHONG {
                r_dot_v(n_dot_l, n_dot_v, l_dot_v)
            } else if let Some(h) = constant_h {
                dot(&n, &splat3(h))
            } else {
                n_dot_h(n_dot_l, n_dot_v, l_dot_v)
            };
            spec = match (MIXED, MODEL == PHONG) {
                (false, true) => phong(n_dot_l, cos, &uniform_exponent),
                (false, false) => blinn_phong(n_dot_l, cos, &uniform_exponent),
                (true, true) => phong(n_dot_l, cos, &exponent),
                (true, false) => blinn_phong(n_dot_l, cos, &exponent),
            };
        }

        // The fraction that arrives where the light can light the point.
        let (mut dn, mut ds) = (lambert(n_dot_l), spec);
        let mut fraction = [1.0f32; HALF];
        let mut lit_lanes = 0u8;
        if MODEL != AMBIENT && (!V::ALWAYS_VISIBLE || R::ON) {
            let (ndl, sl) = (n_dot_l.to_array(), scale.to_array());
            for k in 0..at.count {
                if ndl.as_ref()[k] > 0.0 && sl.as_ref()[k] > 0.0 {
                    lit_lanes |= 1 << k;
                }
            }
        }
        if MODEL != AMBIENT {
            if !V::ALWAYS_VISIBLE {
                let l = l_of(&to_inv, light.at);
                let l = [l[0].to_array(), l[1].to_array(), l[2].to_array()];
                let (dl, fl, spl) = (distance.to_array(), f_att.to_array(), spot.to_array());
                let sl = scale.to_array();
                let sample = |k: usize| LightSample {
                    l: Vec3A::new(l[0].as_ref()[k], l[1].as_ref()[k], l[2].as_ref()[k]),
                    distance: dl.as_ref()[k],
                    f_att: fl.as_ref()[k],
                    spot: spl.as_ref()[k],
                };
                h.visible
                    .fractions(index, at.start + at.lo, lit_lanes, sample, &mut fraction);
                let mut direct = S::splat(0.0).to_array();
                for (k, d) in direct.as_mut().iter_mut().enumerate() {
                    *d = if lit_lanes & (1 << k) != 0 {
                        sl.as_ref()[k] * fraction[k]
                    } else {
                        0.0
                    };
                }
                let direct = S::from_array(direct);
                dn = direct * dn;
                ds = direct * ds;
            } else {
                if !light.unit {
                    let direct = S::select(facing & scale.gt(zero), scale, zero);
                    dn = direct * dn;
                    ds = direct * ds;
                }
            }
        }
        // W(θ) in place of k_s: Schlick's Fresnel at the angle of incidence.
        if specular_model && h.fresnel {
            let mut w = n_dot_l.to_array();
            for (k, w) in w.as_mut().iter_mut().enumerate() {
                let f0 = if MIXED {
                    h.factors[at.material(k)].f0
                } else {
                    f.f0
                };
                *w = schlick(*w, f0);
            }
            ds = ds * S::from_array(w);
        }

        let ka = if light.has_ambient || R::ON {
            times(
                MIXED,
                at,
                light.ambient,
                product(colors, index, 2),
                &mixed.ka_od,
            )
        } else {
            [zero; 3]
        };
        let kd = times(
            MIXED,
            at,
            light.diffuse,
            product(colors, index, 0),
            &mixed.kd_od,
        );
        let ks = times(
            MIXED,
            at,
            light.specular,
            product(colors, index, 1),
            &mixed.specular,
        );
        if light.has_ambient {
            for ch in 0..3 {
                c[ch] = scale.mul_add(ka[ch], c[ch]);
            }
        }
        if MODEL != AMBIENT {
            for ch in 0..3 {
                c[ch] = dn.mul_add(kd[ch], c[ch]);
            }
        }
        if specular_model {
            for ch in 0..3 {
                c[ch] = ds.mul_add(ks[ch], c[ch]);
            }
        }
        if R::ON {
            let am = [scale * ka[0], scale * ka[1], scale * ka[2]];
            let di = if MODEL != AMBIENT {
                [dn * kd[0], dn * kd[1], dn * kd[2]]
            } else {
                [zero; 3]
            };
            let sp = if specular_model {
                [ds * ks[0], ds * ks[1], ds * ks[2]]
            } else {
                [zero; 3]
            };
            for ch in 0..3 {
                ambient[ch] = ambient[ch] + am[ch];
                diffuse[ch] = diffuse[ch] + di[ch];
                specular[ch] = specular[ch] + sp[ch];
            }
            let weight = if h.fresnel {
                None
            } else {
                Some(if MIXED { Vec3A::ZERO } else { f.k_s })
            };
            let lanes = Recorded {
                l: l_of(&to_inv, light.at),
                n: &n,
                v: &v,
                distance,
                f_att,
                spot,
                n_dot_l,
                cos,
                spec,
                terms: [am, di, sp],
            };
            for k in 0..at.count {
                let lit = lit_lanes & (1 << k) != 0;
                let specular_weight = match weight {
                    Some(_) if MIXED => h.factors[at.material(k)].k_s,
                    Some(ks) => ks,
                    None => {
                        let f0 = h.factors[at.material(k)].f0;
                        Vec3A::splat(schlick(lanes.n_dot_l.to_array().as_ref()[k], f0))
                    }
                };
                let visibility = (lit && MODEL != AMBIENT).then_some(fraction[k]);
                let terms = lanes.terms(index, k, MODEL, specular_weight, visibility);
                h.record.light(at.start + at.lo + k, &terms);
            }
        }
    }
    if R::ON {
        let lane = |a: &Lanes3<S>, k: usize| {
            let x = |s: S| s.to_array().as_ref()[k];
            Vec3A::new(x(a[0]), x(a[1]), x(a[2]))
        };
        for k in 0..at.count {
            let m = &h.factors[at.material(k)];
            let shade = Shade {
                emission: m.emission,
                ambient: m.global_ambient + lane(&ambient, k),
                diffuse: lane(&diffuse, k),
                specular: lane(&specular, k),
            };
            h.record.point(at.start + at.lo + k, &shade);
        }
    }
    if let Some(fog) = h.fog {
        fog.apply(&p, &mut c);
    }
    S::store3(&c, out);
}

/// One light's lanes at a half-block, as the record needs them.
struct Recorded<'a, S: Lane> {
    l: Lanes3<S>,
    n: &'a Lanes3<S>,
    v: &'a Lanes3<S>,
    distance: S,
    f_att: S,
    spot: S,
    n_dot_l: S,
    cos: S,
    spec: S,
    /// Ambient, diffuse and specular, per channel.
    terms: [Lanes3<S>; 3],
}

impl<S: Lane> Recorded<'_, S> {
    /// Lane `k`'s [`LightTerms`].
    fn terms(
        &self,
        index: usize,
        k: usize,
        model: u8,
        specular_weight: Vec3A,
        visibility: Option<f32>,
    ) -> LightTerms {
        let x = |s: S| s.to_array().as_ref()[k];
        let v3 = |a: &Lanes3<S>| Vec3A::new(x(a[0]), x(a[1]), x(a[2]));
        let (l, n, v) = (v3(&self.l), v3(self.n), v3(self.v));
        LightTerms {
            index,
            sample: LightSample {
                l,
                distance: x(self.distance),
                f_att: x(self.f_att),
                spot: x(self.spot),
            },
            n_dot_l: x(self.n_dot_l),
            mirror: match model {
                PHONG => reflect(n, l),
                BLINN => halfway(l, v),
                _ => Vec3A::ZERO,
            },
            cos_spec: x(self.cos),
            spec: x(self.spec),
            specular_weight,
            visibility,
            ambient: v3(&self.terms[0]),
            diffuse: v3(&self.terms[1]),
            specular: v3(&self.terms[2]),
        }
    }
}

/// Ask for `block`'s cache lines ahead of its use (a batch streams from memory).
#[inline(always)]
fn prefetch(block: Option<&Block>) {
    #[cfg(target_arch = "x86_64")]
    if let Some(block) = block {
        let at = (block as *const Block).cast::<i8>();
        for line in (0..std::mem::size_of::<Block>()).step_by(64) {
            // SAFETY: SSE is part of x86-64; a prefetch has no effect on memory, and the
            // address is inside `block`.
            unsafe {
                std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(at.add(line))
            };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = block;
}

/// A mixed block's material factors lane by lane, for [`shade_half`].
struct MixedLanes {
    base: [Lanes16; 3],
    ka_od: [Lanes16; 3],
    kd_od: [Lanes16; 3],
    specular: [Lanes16; 3],
    exponent: [Exponent; LANES],
}

impl MixedLanes {
    fn new() -> MixedLanes {
        MixedLanes {
            base: [[0.0; LANES]; 3],
            ka_od: [[0.0; LANES]; 3],
            kd_od: [[0.0; LANES]; 3],
            specular: [[0.0; LANES]; 3],
            exponent: [Exponent::Whole(0); LANES],
        }
    }

    fn gather(&mut self, factors: &[Factors], material: &[u32; LANES]) {
        for k in 0..LANES {
            let f = &factors[material[k] as usize];
            for (lanes, c) in [
                (&mut self.base, f.base),
                (&mut self.ka_od, f.ka_od),
                (&mut self.kd_od, f.kd_od),
                (&mut self.specular, f.specular),
            ] {
                lanes[0][k] = c.x;
                lanes[1][k] = c.y;
                lanes[2][k] = c.z;
            }
            self.exponent[k] = f.exponent;
        }
    }
}

/// A light's colour times a material's factor, as the kernel folds them once per block: the
/// product, kept finite (`f32::MAX` where it overflows), so that a point the light does not
/// reach gets 0 × it = 0 and not 0 × ∞ = NaN, as the unfolded product `(0 · I_p) · k_d O_d` would.
#[inline(always)]
fn fold(light: Vec3A, material: Vec3A) -> Vec3A {
    (light * material).min(Vec3A::splat(f32::MAX))
}

/// Light `index`'s colour `which` times the material's, or zero where there is no table (a
/// mixed block, which multiplies lane by lane).
#[inline(always)]
fn product(colors: &[[Vec3A; 3]], index: usize, which: usize) -> &Vec3A {
    colors.get(index).map_or(&Vec3A::ZERO, |c| &c[which])
}
