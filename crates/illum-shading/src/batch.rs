//! Shading many points at once: the same equation as [`shade`](crate::shade), evaluated
//! sixteen points at a time over structure-of-arrays buffers.
//!
//! [`shade_batch`] gives, for every point of a [`PointBatch`], the colour
//! [`shade`](crate::shade) gives for it — the same terms summed in the same order — so the
//! renderer can shade a tile of hits in one call and `illum explain` can still show the
//! scalar numbers. The two agree to a few units in the last place, not bit for bit: the batch
//! normalises `L` by one reciprocal and three products where the scalar path divides, forms
//! `R·V` and `N·H` from dot products without building `R` or `H` (see [`shade_batch`]), and
//! raises to an integer power `n` by repeated squaring where the scalar path calls `powf`.
//! `tests/batch.rs` holds the two paths together over random scenes.
//!
//! The kernel is written as loops over `[f32; 8]` lanes that the compiler turns into SIMD
//! code. On x86-64 it is compiled twice, once for the baseline (SSE2, two 4-wide halves) and
//! once with AVX2 and FMA (8-wide registers), and the AVX2 copy is chosen at run time when the
//! CPU has both. The general kernel forms no fused multiply-adds (Rust never contracts
//! `a * b + c`), so its two copies give the same bits. The fast kernel (below) fuses its dot
//! products and sums in the AVX2 copy, where the baseline copy rounds every product, so the
//! two differ in the last places; `tests/batch.rs` holds each copy to the scalar path, with
//! the same bound and the same shadow questions, rather than to the other's bits. What does
//! not change with the CPU's choice is that a point's colour never depends on the other points
//! of its batch. (`rsqrt` with a Newton step in place of the square root and the division was
//! tried and dropped: its 2.4 ulps, raised to the power `n`, took the renderer's glass sphere
//! past the 2·10⁻⁵ that `crates/illum/tests/fast_path.rs` allows.)
//!
//! A batch is shaded by one of two kernels, chosen for the whole call. The fast one takes what
//! most renders give it: a constant `k_s` and no point spot light (whose factor needs `powf`
//! per point). It works on eight points at a time, so a point's P, N, V and colour stay in
//! registers; folds each light's colours with the material's once per block (lane by lane in
//! a block of several materials, the same products); computes `N·L` and `L·V` as
//! `(N·(P_l − P))/d` without forming `L`; skips the attenuation and visibility factors where
//! they are 1; and sums the terms into one colour. Other calls go through the general kernel.
//! Either way a point's colour does not depend on which points share its block — the
//! renderer's tiles and the rasterizer's batches give the same bits — except through `H`, which
//! is one vector for a block whose `V` is uniform.

// Lane loops index several arrays at once; iterators would hide that they are lanes.
#![allow(clippy::needless_range_loop)]

use crate::fog::{Fog, FogMode};
use crate::light::{Light, LightKind, LightSample};
use crate::material::Material;
use crate::model::{Model, Settings, SpecularWeight, SurfacePoint};
use crate::optics::{schlick, schlick_f0};
use glam::Vec3A;
use std::ops::{Add, BitAnd, Div, Mul, Sub};

/// Points per step of the kernel.
pub const LANES: usize = 16;

type Lanes = [f32; LANES];

/// Exponents up to this are raised by repeated squaring; larger or fractional ones by `powf`.
const MAX_SQUARING_EXPONENT: f32 = 4096.0;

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
}

/// Sixteen points in lanes. Lanes past the batch's end repeat its block's first point.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Block {
    p: [Lanes; 3],
    n: [Lanes; 3],
    v: [Lanes; 3],
    material: [u32; LANES],
    /// Whether the lanes have different materials (padding lanes repeat lane 0's).
    mixed: bool,
    /// Whether the lanes' `V` are not all the same (or one is NaN).
    mixed_v: bool,
}

impl PointBatch {
    /// An empty batch with room for `capacity` points.
    #[must_use]
    pub fn with_capacity(capacity: usize) -> PointBatch {
        PointBatch {
            blocks: Vec::with_capacity(capacity.div_ceil(LANES)),
            len: 0,
            max_material: 0,
        }
    }

    /// Add a point shaded with `materials[material]`.
    #[inline]
    pub fn push(&mut self, point: &SurfacePoint, material: u32) {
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
                #[allow(clippy::eq_op)] // NaN
                mixed_v: point.v != point.v,
            });
        }
        let b = self.blocks.last_mut().expect("a block was just pushed");
        b.mixed |= material != b.material[0];
        b.mixed_v |= point.v != Vec3A::new(b.v[0][0], b.v[1][0], b.v[2][0]);
        // Written out: a loop over (lanes, value) pairs cost twice the stores' instructions.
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

    /// Remove every point, keeping the memory.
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
        let at = |a: &[Lanes; 3]| Vec3A::new(a[0][k], a[1][k], a[2][k]);
        SurfacePoint::new(at(&b.p), at(&b.n), at(&b.v))
    }

    /// The eye-plane depth `(P − eye)·forward` of every point into `out[..self.len()]`, as
    /// `(p - eye).dot(forward)` computes it: the `z` that [`Fog::apply_all`](crate::Fog::apply_all)
    /// and [`DepthCue::apply_all`](crate::DepthCue::apply_all) take.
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
        let out = &mut out[..self.len];
        for (block, out) in self.blocks.iter().zip(out.chunks_mut(LANES)) {
            let mut z = [0.0; LANES];
            for k in 0..LANES {
                // glam's order: (x·x' + y·y') + z·z'.
                let d = [
                    block.p[0][k] - eye.x,
                    block.p[1][k] - eye.y,
                    block.p[2][k] - eye.z,
                ];
                z[k] = d[0] * forward.x + d[1] * forward.y + d[2] * forward.z;
            }
            out.copy_from_slice(&z[..out.len()]);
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
        let out = &mut out[..self.len];
        for (block, out) in self.blocks.iter().zip(out.chunks_mut(LANES)) {
            let mut r = [0.0; LANES];
            for k in 0..LANES {
                let d = [
                    block.p[0][k] - eye.x,
                    block.p[1][k] - eye.y,
                    block.p[2][k] - eye.z,
                ];
                r[k] = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            }
            out.copy_from_slice(&r[..out.len()]);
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

/// A material's factors as the kernel reads them.
#[derive(Clone, Copy)]
struct Factors {
    /// `E + k_a I_a O_d`.
    base: Vec3A,
    ka_od: Vec3A,
    kd_od: Vec3A,
    ks_os: Vec3A,
    o_s: Vec3A,
    n: f32,
    /// `n` when it is a whole number that [`pow`] raises by repeated squaring.
    exponent: Option<u32>,
    f0: f32,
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

/// Shade every point of `batch`: `out[i]` is the colour [`shade`](crate::shade) gives for
/// `batch.point(i)` with `materials[batch.material(i)]`, to within a few units in the last place.
///
/// `visible` is asked exactly where `shade`'s `visible` would be — for each light that can
/// light point `i` directly — and its fraction scales that light's diffuse and specular terms;
/// a closure `|light, i, sample| fraction` or [`Unshadowed`].
///
/// The kernel evaluates the lecture's terms in forms that cost fewer operations and mean the
/// same: `R·V = 2(N·L)(N·V) − L·V` (no `R` is formed), `N·H = (N·L + N·V)/|L + V|`, and `H` once
/// for all points when `L` and `V` are the same for all (a directional light seen by an
/// infinite viewer, the case where the lecture says Blinn's form saves work).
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
    run(
        settings, materials, lights, batch, visible, None, false, out,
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
    run(
        settings,
        materials,
        lights,
        batch,
        visible,
        Some(&fog),
        false,
        out,
    );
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
    run(settings, materials, lights, batch, visible, None, true, out);
}

#[allow(clippy::too_many_arguments)]
fn run<V: Visibility>(
    settings: &Settings,
    materials: &[Material],
    lights: &[Light],
    batch: &PointBatch,
    mut visible: V,
    fog: Option<&EyeFog>,
    portable: bool,
    out: &mut [Vec3A],
) {
    let factors = prepare(settings, materials, batch, out);
    #[cfg(target_arch = "x86_64")]
    {
        if !portable
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
        {
            // SAFETY: the CPU has AVX2 and FMA, the features the function enables.
            unsafe { shade_avx2(settings, &factors, lights, batch, &mut visible, fog, out) };
            return;
        }
    }
    let _ = portable;
    shade_all::<Portable, Portable<8>, V>(
        settings,
        &factors,
        lights,
        batch,
        &mut visible,
        fog,
        out,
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
    /// Fog the colours `c` of points `p`, eight at a time: [`Fog::apply`] at
    /// [`PointBatch::depths`]'s depth, operation for operation.
    #[inline(always)]
    fn apply<S: Simd8>(&self, p: &V3x<S>, c: &mut V3x<S>) {
        let (e, fw) = (self.eye, self.forward);
        let z = (p[0] - S::splat(e.x)) * S::splat(fw.x)
            + (p[1] - S::splat(e.y)) * S::splat(fw.y)
            + (p[2] - S::splat(e.z)) * S::splat(fw.z);
        let f = match self.fog.mode {
            FogMode::Linear { start, end } => (S::splat(end) - z) / S::splat(end - start),
            _ => {
                let zs = z.to_array();
                S::load(&std::array::from_fn(|k| self.fog.factor(zs[k])))
            }
        };
        // NaN → 1, else f32::clamp(f, 0, 1) (which keeps a −0).
        let (zero, one) = (S::splat(0.0), S::splat(1.0));
        let t = S::select(f.lt(zero), zero, f);
        let t = S::select(t.gt(one), one, t);
        // t is in [0, 1] unless f was NaN.
        let f = S::select(t.lt(S::splat(2.0)), t, one);
        let g = one - f;
        let color = self.fog.color;
        c[0] = f * c[0] + g * S::splat(color.x);
        c[1] = f * c[1] + g * S::splat(color.y);
        c[2] = f * c[2] + g * S::splat(color.z);
    }
}

fn prepare(
    settings: &Settings,
    materials: &[Material],
    batch: &PointBatch,
    out: &[Vec3A],
) -> Vec<Factors> {
    assert!(out.len() >= batch.len(), "output shorter than the batch");
    assert!(
        batch.is_empty() || (batch.max_material as usize) < materials.len(),
        "a material index is out of range"
    );
    materials
        .iter()
        .map(|m| Factors {
            base: m.emission + crate::ambient::ambient(m.k_a, settings.ambient, m.o_d),
            ka_od: m.k_a * m.o_d,
            kd_od: m.k_d * m.o_d,
            ks_os: m.k_s * m.o_s,
            o_s: m.o_s,
            n: m.n,
            exponent: match Exponent::of([m.n; LANES]) {
                Exponent::Uniform(bits) => Some(bits),
                _ => None,
            },
            f0: schlick_f0(1.0, m.ior),
        })
        .collect()
}

/// The kernel compiled with AVX2 and FMA.
///
/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn shade_avx2<V: Visibility>(
    settings: &Settings,
    factors: &[Factors],
    lights: &[Light],
    batch: &PointBatch,
    visible: &mut V,
    fog: Option<&EyeFog>,
    out: &mut [Vec3A],
) {
    shade_all::<avx2::F8, avx2::F1, V>(settings, factors, lights, batch, visible, fog, out);
}

/// Every block: by [`shade_block_fast`] where it applies, else by [`shade_block`].
#[inline(always)]
fn shade_all<S: Simd, S8: Simd8, V: Visibility>(
    settings: &Settings,
    factors: &[Factors],
    lights: &[Light],
    batch: &PointBatch,
    visible: &mut V,
    fog: Option<&EyeFog>,
    out: &mut [Vec3A],
) {
    let fast = if settings.specular_weight == SpecularWeight::Constant {
        lights.iter().map(FastLight::of).collect::<Option<Vec<_>>>()
    } else {
        None
    };
    let fast = fast.as_deref();
    // Direct calls (not a function pointer), so each inlines into its caller and is compiled
    // with the caller's target features.
    let args = (settings, factors, lights, fast, batch, visible, fog, out);
    match settings.model {
        Model::Ambient => blocks::<S, S8, V, AMBIENT>(args),
        Model::Lambert => blocks::<S, S8, V, LAMBERT>(args),
        Model::Phong => blocks::<S, S8, V, PHONG>(args),
        Model::BlinnPhong | Model::Gl => blocks::<S, S8, V, BLINN>(args),
    }
}

/// What [`blocks`] needs.
type BlockArgs<'a, V> = (
    &'a Settings,
    &'a [Factors],
    &'a [Light],
    Option<&'a [FastLight]>,
    &'a PointBatch,
    &'a mut V,
    Option<&'a EyeFog>,
    &'a mut [Vec3A],
);

#[inline(always)]
fn blocks<S: Simd, S8: Simd8, V: Visibility, const MODEL: u8>(args: BlockArgs<'_, V>) {
    let (settings, factors, lights, fast, batch, visible, fog, out) = args;
    // H per light at infinity for the last uniform V seen (Blinn-Phong).
    let mut halfway: Vec<Option<Vec3A>> = Vec::new();
    let mut halfway_v = None;
    let at_infinity = fast.is_some_and(|f| f.iter().any(|l| !l.point));
    let mut mixed = MixedLanes::new();
    // Per light, its colours times the material's (diffuse, specular, ambient), for the last
    // uniform block's material: read from memory by the kernel, not formed per block.
    let mut colors: Vec<[Vec3A; 3]> = Vec::new();
    let mut colors_of = None;
    for (i, block) in batch.blocks.iter().enumerate() {
        let start = i * LANES;
        let count = (batch.len - start).min(LANES);
        prefetch(batch.blocks.get(i + 2));
        let f = &factors[block.material[0] as usize];
        if let Some(fast) = fast {
            let h: &[Option<Vec3A>] = if MODEL == BLINN && at_infinity && !block.mixed_v {
                let v0 = Vec3A::new(block.v[0][0], block.v[1][0], block.v[2][0]);
                if halfway_v != Some(v0) {
                    halfway.clear();
                    halfway.extend(
                        fast.iter()
                            .map(|l| (!l.point).then(|| (l.at + v0).normalize_or_zero())),
                    );
                    halfway_v = Some(v0);
                }
                &halfway
            } else {
                &[]
            };
            let bits = if MODEL == PHONG || MODEL == BLINN {
                f.exponent
            } else {
                Some(0)
            };
            if block.mixed {
                mixed.gather(factors, &block.material);
                shade_block_fast::<S8, V, MODEL, true>(
                    fast,
                    f,
                    bits,
                    &mixed,
                    &[],
                    h,
                    block,
                    start,
                    count,
                    visible,
                    fog,
                    out,
                );
            } else {
                if colors_of != Some(block.material[0]) {
                    colors.clear();
                    colors.extend(fast.iter().map(|l| {
                        [
                            l.diffuse * f.kd_od,
                            l.specular * f.ks_os,
                            l.ambient * f.ka_od,
                        ]
                    }));
                    colors_of = Some(block.material[0]);
                }
                shade_block_fast::<S8, V, MODEL, false>(
                    fast, f, bits, &mixed, &colors, h, block, start, count, visible, fog, out,
                );
            }
        } else {
            let color =
                shade_block::<S, V>(settings, factors, lights, block, start, count, visible);
            let out = &mut out[start..start + count];
            S::store3(&color, out);
            if let Some(fog) = fog {
                for (k, o) in out.iter_mut().enumerate() {
                    let p = Vec3A::new(block.p[0][k], block.p[1][k], block.p[2][k]);
                    *o = fog.fog.apply(*o, (p - fog.eye).dot(fog.forward));
                }
            }
        }
    }
}

/// Sixteen `f32` lanes and the operations the kernel needs, each with the IEEE result of the
/// scalar operation lane by lane (so every implementation gives the same bits).
trait Simd:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// Lanes past the end of a comparison.
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    fn splat(x: f32) -> Self;
    fn from_array(a: Lanes) -> Self;
    fn to_array(self) -> Lanes;
    fn sqrt(self) -> Self;
    /// `if self > other { self } else { other }` (so a NaN `self` gives `other`).
    fn max(self, other: Self) -> Self;
    fn gt(self, other: Self) -> Self::Mask;
    /// `self < other`: `other > self`, the same ordered comparison.
    #[inline(always)]
    fn lt(self, other: Self) -> Self::Mask {
        other.gt(self)
    }
    /// `if mask { a } else { b }` lane by lane.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// Write lanes `0..out.len()` of three channels as colours (`out.len() ≤ LANES`).
    #[inline(always)]
    fn store3(c: &[Self; 3], out: &mut [Vec3A]) {
        let c = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
        for (k, o) in out.iter_mut().enumerate() {
            *o = Vec3A::new(c[0][k], c[1][k], c[2][k]);
        }
    }
}

/// The portable lanes: plain arrays, which the compiler vectorises as it can (`N` is
/// [`LANES`] for [`Simd`], 8 for [`Simd8`]).
#[derive(Clone, Copy)]
struct Portable<const N: usize = LANES>([f32; N]);

macro_rules! portable_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const N: usize> $trait for Portable<N> {
            type Output = Portable<N>;
            #[inline(always)]
            fn $method(self, o: Portable<N>) -> Portable<N> {
                let mut r = [0.0; N];
                for k in 0..N {
                    r[k] = self.0[k] $op o.0[k];
                }
                Portable(r)
            }
        }
    };
}
portable_op!(Add, add, +);
portable_op!(Sub, sub, -);
portable_op!(Mul, mul, *);
portable_op!(Div, div, /);

/// A lane mask of the portable lanes.
#[derive(Clone, Copy)]
struct PortableMask<const N: usize = LANES>([bool; N]);

impl<const N: usize> BitAnd for PortableMask<N> {
    type Output = PortableMask<N>;
    #[inline(always)]
    fn bitand(self, o: PortableMask<N>) -> PortableMask<N> {
        let mut r = [false; N];
        for k in 0..N {
            r[k] = self.0[k] & o.0[k];
        }
        PortableMask(r)
    }
}

impl<const N: usize> Portable<N> {
    #[inline(always)]
    fn lanes_max(self, o: Portable<N>) -> Portable<N> {
        let mut r = [0.0; N];
        for k in 0..N {
            r[k] = if self.0[k] > o.0[k] {
                self.0[k]
            } else {
                o.0[k]
            };
        }
        Portable(r)
    }
    #[inline(always)]
    fn lanes_gt(self, o: Portable<N>) -> PortableMask<N> {
        let mut r = [false; N];
        for k in 0..N {
            r[k] = self.0[k] > o.0[k];
        }
        PortableMask(r)
    }
    #[inline(always)]
    fn lanes_select(mask: PortableMask<N>, a: Portable<N>, b: Portable<N>) -> Portable<N> {
        let mut r = [0.0; N];
        for k in 0..N {
            r[k] = if mask.0[k] { a.0[k] } else { b.0[k] };
        }
        Portable(r)
    }
}

impl Simd for Portable {
    type Mask = PortableMask;
    #[inline(always)]
    fn splat(x: f32) -> Portable {
        Portable([x; LANES])
    }
    #[inline(always)]
    fn from_array(a: Lanes) -> Portable {
        Portable(a)
    }
    #[inline(always)]
    fn to_array(self) -> Lanes {
        self.0
    }
    #[inline(always)]
    fn sqrt(self) -> Portable {
        Portable(self.0.map(f32::sqrt))
    }
    #[inline(always)]
    fn max(self, o: Portable) -> Portable {
        self.lanes_max(o)
    }
    #[inline(always)]
    fn gt(self, o: Portable) -> PortableMask {
        self.lanes_gt(o)
    }
    #[inline(always)]
    fn select(mask: PortableMask, a: Portable, b: Portable) -> Portable {
        Portable::lanes_select(mask, a, b)
    }
}

/// Eight `f32` lanes: what the fast kernel ([`shade_block_fast`]) works in, half a block at a
/// time, so that a point's P, N, V and colour stay in registers. Each operation gives the IEEE
/// result of the scalar operation lane by lane, as [`Simd`].
trait Simd8:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    fn splat(x: f32) -> Self;
    fn load(a: &[f32; 8]) -> Self;
    fn to_array(self) -> [f32; 8];
    fn sqrt(self) -> Self;
    /// `if self > other { self } else { other }` (so a NaN `self` gives `other`).
    fn max(self, other: Self) -> Self;
    /// `if self < other { self } else { other }` (so a NaN `self` gives `other`).
    fn min(self, other: Self) -> Self;
    fn gt(self, other: Self) -> Self::Mask;
    #[inline(always)]
    fn lt(self, other: Self) -> Self::Mask {
        other.gt(self)
    }
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// `self·b + c`: fused (one rounding) where the lanes have FMA, else two roundings.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// Write lanes `0..out.len()` of three channels as colours (`out.len() ≤ 8`).
    #[inline(always)]
    fn store3(c: &[Self; 3], out: &mut [Vec3A]) {
        let c = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
        for (k, o) in out.iter_mut().enumerate() {
            *o = Vec3A::new(c[0][k], c[1][k], c[2][k]);
        }
    }
}

impl Simd8 for Portable<8> {
    type Mask = PortableMask<8>;
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Portable([x; 8])
    }
    #[inline(always)]
    fn load(a: &[f32; 8]) -> Self {
        Portable(*a)
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        self.0
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Portable(self.0.map(f32::sqrt))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.lanes_max(o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        let mut r = [0.0; 8];
        for k in 0..8 {
            r[k] = if self.0[k] < o.0[k] {
                self.0[k]
            } else {
                o.0[k]
            };
        }
        Portable(r)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> PortableMask<8> {
        self.lanes_gt(o)
    }
    #[inline(always)]
    fn select(mask: PortableMask<8>, a: Self, b: Self) -> Self {
        Portable::lanes_select(mask, a, b)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        self * b + c
    }
}

/// AVX2 lanes: two 256-bit registers.
///
/// Only [`shade_avx2`], which runs after the CPU was found to have AVX2 and FMA, makes these values;
/// that is what makes the intrinsics below sound.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Lanes, Simd, Simd8, LANES};
    use glam::Vec3A;
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, Div, Mul, Sub};

    /// Two registers: two independent chains of operations for the out-of-order core to
    /// overlap (a light's square root, division and powers are long chains).
    #[derive(Clone, Copy)]
    pub(super) struct F8([__m256; 2]);

    /// A lane mask: all ones or all zeros per lane.
    #[derive(Clone, Copy)]
    pub(super) struct M8([__m256; 2]);

    const _: () = assert!(LANES == 16);

    macro_rules! avx_op {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for F8 {
                type Output = F8;
                #[inline(always)]
                fn $method(self, o: F8) -> F8 {
                    // SAFETY: F8 exists only where AVX2 is available (see the type).
                    unsafe { F8([$intrinsic(self.0[0], o.0[0]), $intrinsic(self.0[1], o.0[1])]) }
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_ps);
    avx_op!(Sub, sub, _mm256_sub_ps);
    avx_op!(Mul, mul, _mm256_mul_ps);
    avx_op!(Div, div, _mm256_div_ps);

    impl BitAnd for M8 {
        type Output = M8;
        #[inline(always)]
        fn bitand(self, o: M8) -> M8 {
            // SAFETY: as above.
            unsafe {
                M8([
                    _mm256_and_ps(self.0[0], o.0[0]),
                    _mm256_and_ps(self.0[1], o.0[1]),
                ])
            }
        }
    }

    // SAFETY (every method): F8 exists only where AVX2 is available.
    impl Simd for F8 {
        type Mask = M8;
        /// Half by half, as [`F1`] does it.
        #[inline(always)]
        fn store3(c: &[F8; 3], out: &mut [Vec3A]) {
            let half = |h: usize| [F1(c[0].0[h]), F1(c[1].0[h]), F1(c[2].0[h])];
            let split = out.len().min(8);
            let (lo, hi) = out.split_at_mut(split);
            F1::store3(&half(0), lo);
            if !hi.is_empty() {
                F1::store3(&half(1), hi);
            }
        }
        #[inline(always)]
        fn splat(x: f32) -> F8 {
            unsafe { F8([_mm256_set1_ps(x); 2]) }
        }
        #[inline(always)]
        fn from_array(a: Lanes) -> F8 {
            unsafe {
                F8([
                    _mm256_loadu_ps(a.as_ptr()),
                    _mm256_loadu_ps(a.as_ptr().add(8)),
                ])
            }
        }
        #[inline(always)]
        fn to_array(self) -> Lanes {
            let mut a = [0.0; LANES];
            unsafe {
                _mm256_storeu_ps(a.as_mut_ptr(), self.0[0]);
                _mm256_storeu_ps(a.as_mut_ptr().add(8), self.0[1]);
            }
            a
        }
        #[inline(always)]
        fn sqrt(self) -> F8 {
            unsafe { F8([_mm256_sqrt_ps(self.0[0]), _mm256_sqrt_ps(self.0[1])]) }
        }
        #[inline(always)]
        fn max(self, o: F8) -> F8 {
            // maxps returns its second operand unless the first is greater: the trait's rule.
            unsafe {
                F8([
                    _mm256_max_ps(self.0[0], o.0[0]),
                    _mm256_max_ps(self.0[1], o.0[1]),
                ])
            }
        }
        #[inline(always)]
        fn gt(self, o: F8) -> M8 {
            unsafe {
                M8([
                    _mm256_cmp_ps::<_CMP_GT_OQ>(self.0[0], o.0[0]),
                    _mm256_cmp_ps::<_CMP_GT_OQ>(self.0[1], o.0[1]),
                ])
            }
        }
        #[inline(always)]
        fn select(mask: M8, a: F8, b: F8) -> F8 {
            unsafe {
                F8([
                    _mm256_blendv_ps(b.0[0], a.0[0], mask.0[0]),
                    _mm256_blendv_ps(b.0[1], a.0[1], mask.0[1]),
                ])
            }
        }
    }
    /// One register of eight lanes, for [`Simd8`].
    #[derive(Clone, Copy)]
    pub(super) struct F1(__m256);

    /// Its lane mask.
    #[derive(Clone, Copy)]
    pub(super) struct M1(__m256);

    macro_rules! avx_op1 {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for F1 {
                type Output = F1;
                #[inline(always)]
                fn $method(self, o: F1) -> F1 {
                    // SAFETY: F1 exists only where AVX2 and FMA are available (as F8).
                    unsafe { F1($intrinsic(self.0, o.0)) }
                }
            }
        };
    }
    avx_op1!(Add, add, _mm256_add_ps);
    avx_op1!(Sub, sub, _mm256_sub_ps);
    avx_op1!(Mul, mul, _mm256_mul_ps);
    avx_op1!(Div, div, _mm256_div_ps);

    impl BitAnd for M1 {
        type Output = M1;
        #[inline(always)]
        fn bitand(self, o: M1) -> M1 {
            // SAFETY: as above.
            unsafe { M1(_mm256_and_ps(self.0, o.0)) }
        }
    }

    // SAFETY (every method): F1 exists only where AVX2 is available.
    impl Simd8 for F1 {
        type Mask = M1;
        #[inline(always)]
        fn splat(x: f32) -> F1 {
            unsafe { F1(_mm256_set1_ps(x)) }
        }
        #[inline(always)]
        fn load(a: &[f32; 8]) -> F1 {
            unsafe { F1(_mm256_loadu_ps(a.as_ptr())) }
        }
        #[inline(always)]
        fn to_array(self) -> [f32; 8] {
            let mut a = [0.0; 8];
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn sqrt(self) -> F1 {
            unsafe { F1(_mm256_sqrt_ps(self.0)) }
        }
        #[inline(always)]
        fn max(self, o: F1) -> F1 {
            // maxps returns its second operand unless the first is greater: the trait's rule.
            unsafe { F1(_mm256_max_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn min(self, o: F1) -> F1 {
            // minps returns its second operand unless the first is less.
            unsafe { F1(_mm256_min_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn gt(self, o: F1) -> M1 {
            unsafe { M1(_mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0)) }
        }
        #[inline(always)]
        fn select(mask: M1, a: F1, b: F1) -> F1 {
            unsafe { F1(_mm256_blendv_ps(b.0, a.0, mask.0)) }
        }
        #[inline(always)]
        fn mul_add(self, b: F1, c: F1) -> F1 {
            // SAFETY: F1 exists only where AVX2 and FMA are available.
            unsafe { F1(_mm256_fmadd_ps(self.0, b.0, c.0)) }
        }
        /// A transpose in registers: `to_array` and eight scalar reads per channel would each
        /// wait for a store to be forwarded to a narrower load.
        #[inline(always)]
        fn store3(c: &[F1; 3], out: &mut [Vec3A]) {
            if out.len() != 8 {
                let c = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
                for (k, o) in out.iter_mut().enumerate() {
                    *o = Vec3A::new(c[0][k], c[1][k], c[2][k]);
                }
                return;
            }
            unsafe {
                let (r, g, b) = (c[0].0, c[1].0, c[2].0);
                let zero = _mm256_setzero_ps();
                // r0 g0 r1 g1 | r4 g4 r5 g5, and so on.
                let rg_lo = _mm256_unpacklo_ps(r, g);
                let rg_hi = _mm256_unpackhi_ps(r, g);
                let b_lo = _mm256_unpacklo_ps(b, zero);
                let b_hi = _mm256_unpackhi_ps(b, zero);
                // Points k and k + 4 in the two 128-bit halves: r g b 0.
                let p = [
                    _mm256_shuffle_ps::<0x44>(rg_lo, b_lo),
                    _mm256_shuffle_ps::<0xEE>(rg_lo, b_lo),
                    _mm256_shuffle_ps::<0x44>(rg_hi, b_hi),
                    _mm256_shuffle_ps::<0xEE>(rg_hi, b_hi),
                ];
                // Vec3A is one 16-byte SSE register, x y z in its first three floats.
                let dst = out.as_mut_ptr().cast::<f32>();
                for (k, q) in p.into_iter().enumerate() {
                    _mm_storeu_ps(dst.add(k * 4), _mm256_castps256_ps128(q));
                    _mm_storeu_ps(dst.add((k + 4) * 4), _mm256_extractf128_ps::<1>(q));
                }
            }
        }
    }
}

/// Three lanes of vectors.
type V3<S> = [S; 3];

#[inline(always)]
fn load3<S: Simd>(a: &[Lanes; 3]) -> V3<S> {
    [
        S::from_array(a[0]),
        S::from_array(a[1]),
        S::from_array(a[2]),
    ]
}

#[inline(always)]
fn splat3<S: Simd>(v: Vec3A) -> V3<S> {
    [S::splat(v.x), S::splat(v.y), S::splat(v.z)]
}

#[inline(always)]
fn dot<S: Simd>(a: &V3<S>, b: &V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// One colour of each lane's material.
#[inline(always)]
fn gather<S: Simd>(
    factors: &[Factors],
    material: &[u32; LANES],
    mixed: bool,
    pick: impl Fn(&Factors) -> Vec3A,
) -> V3<S> {
    if !mixed {
        return splat3(pick(&factors[material[0] as usize]));
    }
    let mut out = [[0.0; LANES]; 3];
    for k in 0..LANES {
        let c = pick(&factors[material[k] as usize]);
        out[0][k] = c.x;
        out[1][k] = c.y;
        out[2][k] = c.z;
    }
    load3(&out)
}

#[inline(always)]
fn shade_block<S: Simd, V: Visibility>(
    settings: &Settings,
    factors: &[Factors],
    lights: &[Light],
    block: &Block,
    start: usize,
    count: usize,
    visible: &mut V,
) -> V3<S> {
    // Padding lanes use material 0 (the table is not empty when there is a point).
    let material = &block.material;
    let base = gather::<S>(factors, material, block.mixed, |f| f.base);
    let kd_od = gather::<S>(factors, material, block.mixed, |f| f.kd_od);
    let exponent = match factors[material[0] as usize].exponent {
        Some(bits) if !block.mixed => Exponent::Uniform(bits),
        _ => {
            let mut n_exp = [0.0; LANES];
            for k in 0..LANES {
                n_exp[k] = factors[material[k] as usize].n;
            }
            Exponent::of(n_exp)
        }
    };
    let has_specular = !matches!(settings.model, Model::Ambient | Model::Lambert);
    let blinn = matches!(settings.model, Model::BlinnPhong | Model::Gl);
    let fresnel = settings.specular_weight == SpecularWeight::Fresnel;
    let lit_model = settings.model != Model::Ambient;
    // k_s O_s, or O_s alone when W(θ) replaces k_s.
    let spec_color = if fresnel {
        gather::<S>(factors, material, block.mixed, |f| f.o_s)
    } else {
        gather::<S>(factors, material, block.mixed, |f| f.ks_os)
    };
    let p = load3::<S>(&block.p);
    let n = load3::<S>(&block.n);
    let v = load3::<S>(&block.v);
    let n_dot_v = dot(&n, &v);
    // A uniform V only matters to Blinn-Phong with a directional light (one H for all lanes).
    let view = if blinn
        && lights.iter().any(|l| {
            matches!(
                l.kind,
                LightKind::Directional { .. } | LightKind::DirectionalSpot { .. }
            )
        }) {
        (!block.mixed_v).then(|| Vec3A::new(block.v[0][0], block.v[1][0], block.v[2][0]))
    } else {
        None
    };
    let zero = S::splat(0.0);
    // k_a O_d for the lights' own ambient, gathered once for all lights that have one.
    let ka_od = if lights.iter().any(|l| l.ambient != Vec3A::ZERO) {
        gather::<S>(factors, material, block.mixed, |f| f.ka_od)
    } else {
        [zero; 3]
    };
    let mut ambient = [zero; 3];
    let mut diffuse = [zero; 3];
    let mut specular = [zero; 3];

    for (index, light) in lights.iter().enumerate() {
        // L, d, f_att and the spot factor, as `Light::sample`.
        let one = S::splat(1.0);
        let (l, distance, f_att, spot, constant_l) = match light.kind {
            LightKind::Directional { direction } => {
                let d = S::splat(f32::INFINITY);
                (splat3::<S>(-direction), d, one, one, Some(-direction))
            }
            LightKind::DirectionalSpot { direction, spot } => {
                let (d, s) = (S::splat(f32::INFINITY), S::splat(spot.factor(-direction)));
                (splat3::<S>(-direction), d, one, s, Some(-direction))
            }
            LightKind::Point { position } | LightKind::Spot { position, .. } => {
                let to = [
                    S::splat(position.x) - p[0],
                    S::splat(position.y) - p[1],
                    S::splat(position.z) - p[2],
                ];
                let d = dot(&to, &to).sqrt();
                let finite = d.lt(S::splat(f32::INFINITY));
                let ok = d.gt(zero) & finite;
                let inv = one / d;
                let l = [
                    S::select(ok, to[0] * inv, zero),
                    S::select(ok, to[1] * inv, zero),
                    S::select(ok, to[2] * inv, one),
                ];
                // A point at the light or out of range: d, or f32::MAX for ∞ and NaN.
                let distance = S::select(finite, d, S::splat(f32::MAX));
                let mut f_att = one;
                if light.attenuation != crate::Attenuation::None {
                    let dl = distance.to_array();
                    let mut fa = [0.0; LANES];
                    for k in 0..LANES {
                        fa[k] = light.attenuation.factor(dl[k]);
                    }
                    f_att = S::from_array(fa);
                }
                let mut spot = one;
                if let LightKind::Spot { spot: s, .. } = light.kind {
                    let ll = [l[0].to_array(), l[1].to_array(), l[2].to_array()];
                    spot = S::from_array(std::array::from_fn(|k| {
                        s.factor(Vec3A::new(ll[0][k], ll[1][k], ll[2][k]))
                    }));
                }
                (l, distance, f_att, spot, None)
            }
        };
        let scale = f_att * spot;
        let n_dot_l = dot(&n, &l);
        let facing = n_dot_l.gt(zero);

        // R·V (Phong) or N·H (Blinn-Phong), then S = max(·, 0)^n where N·L > 0.
        let mut spec = zero;
        if has_specular {
            let cos = match (blinn, constant_l.zip(view)) {
                // One H for every lane.
                (true, Some((l0, v0))) => dot(&n, &splat3((l0 + v0).normalize_or_zero())),
                (true, None) => {
                    // |L + V|² = 2 + 2 L·V for unit L and V.
                    let len = (S::splat(2.0) + S::splat(2.0) * dot(&l, &v))
                        .max(zero)
                        .sqrt();
                    S::select(len.gt(zero), (n_dot_l + n_dot_v) / len, zero)
                }
                (false, _) => S::splat(2.0) * n_dot_l * n_dot_v - dot(&l, &v),
            };
            let raised = pow::<S>(cos.max(zero), &exponent);
            spec = S::select(facing, raised, zero);
        }

        // The fraction that arrives, asked only where the light can light the point.
        let lit = facing & scale.gt(zero);
        let mut direct = zero;
        if lit_model {
            if V::ALWAYS_VISIBLE {
                direct = S::select(lit, scale, zero);
            } else {
                let (ll, dl, fl, spl) = (
                    [l[0].to_array(), l[1].to_array(), l[2].to_array()],
                    distance.to_array(),
                    f_att.to_array(),
                    spot.to_array(),
                );
                let (sl, ndl) = (scale.to_array(), n_dot_l.to_array());
                let mut d = [0.0; LANES];
                for k in 0..count {
                    if ndl[k] > 0.0 && sl[k] > 0.0 {
                        let sample = LightSample {
                            l: Vec3A::new(ll[0][k], ll[1][k], ll[2][k]),
                            distance: dl[k],
                            f_att: fl[k],
                            spot: spl[k],
                        };
                        d[k] = sl[k] * visible.fraction(index, start + k, sample);
                    }
                }
                direct = S::from_array(d);
            }
        }

        if light.ambient != Vec3A::ZERO {
            for ch in 0..3 {
                ambient[ch] = ambient[ch] + scale * S::splat(light.ambient[ch]) * ka_od[ch];
            }
        }
        if lit_model {
            let dn = direct * n_dot_l.max(zero);
            for ch in 0..3 {
                diffuse[ch] = diffuse[ch] + dn * S::splat(light.diffuse[ch]) * kd_od[ch];
            }
        }
        if has_specular {
            let mut ds = direct * spec;
            if fresnel {
                let ndl = n_dot_l.to_array();
                let w: Lanes =
                    std::array::from_fn(|k| schlick(ndl[k], factors[material[k] as usize].f0));
                ds = ds * S::from_array(w);
            }
            for ch in 0..3 {
                specular[ch] = specular[ch] + ds * S::splat(light.specular[ch]) * spec_color[ch];
            }
        }
    }

    [
        base[0] + ambient[0] + diffuse[0] + specular[0],
        base[1] + ambient[1] + diffuse[1] + specular[1],
        base[2] + ambient[2] + diffuse[2] + specular[2],
    ]
}

/// The exponents `n` of a block's lanes, sorted by how they can be raised.
enum Exponent {
    /// One whole number for every lane (one material): repeated squaring, no selects.
    Uniform(u32),
    /// Whole numbers that differ: repeated squaring lane by lane.
    Whole([u32; LANES]),
    /// Some exponent is fractional or larger than [`MAX_SQUARING_EXPONENT`]: `powf` for
    /// those lanes, repeated squaring for the others.
    Real(Lanes),
}

impl Exponent {
    #[inline(always)]
    fn of(n: Lanes) -> Exponent {
        let (mut whole, mut same) = (true, true);
        for k in 0..LANES {
            let e = n[k];
            whole &= e.fract() == 0.0 && (0.0..=MAX_SQUARING_EXPONENT).contains(&e);
            same &= e == n[0];
        }
        if !whole {
            Exponent::Real(n)
        } else if same {
            Exponent::Uniform(n[0] as u32)
        } else {
            let mut bits = [0u32; LANES];
            for k in 0..LANES {
                bits[k] = n[k] as u32;
            }
            Exponent::Whole(bits)
        }
    }
}

/// `x^n` lane by lane for `x ≥ 0`: by repeated squaring where `n` is a whole number up to
/// [`MAX_SQUARING_EXPONENT`] (`x^0 = 1`, as `powf`), else by `powf`.
#[inline(always)]
fn pow<S: Simd>(x: S, n: &Exponent) -> S {
    match n {
        &Exponent::Uniform(mut bits) => {
            let mut result = S::splat(1.0);
            let mut power = x;
            while bits != 0 {
                if bits & 1 != 0 {
                    result = result * power;
                }
                bits >>= 1;
                if bits != 0 {
                    power = power * power;
                }
            }
            result
        }
        Exponent::Whole(bits) => {
            let xs = x.to_array();
            S::from_array(std::array::from_fn(|k| powi_by_squaring(xs[k], bits[k])))
        }
        Exponent::Real(n) => {
            // Each lane by its own exponent's rule, so a lane's bits do not depend on the
            // exponents of the other lanes of its block.
            let xs = x.to_array();
            S::from_array(std::array::from_fn(|k| match whole(n[k]) {
                Some(bits) => powi_by_squaring(xs[k], bits),
                None => xs[k].powf(n[k]),
            }))
        }
    }
}

/// `n` as the bits [`pow`] squares by, if it is a whole number up to [`MAX_SQUARING_EXPONENT`].
#[inline(always)]
fn whole(n: f32) -> Option<u32> {
    (n.fract() == 0.0 && (0.0..=MAX_SQUARING_EXPONENT).contains(&n)).then_some(n as u32)
}

/// `x^n` by the same squarings as the uniform path of [`pow`], one lane.
#[inline(always)]
fn powi_by_squaring(x: f32, mut bits: u32) -> f32 {
    let (mut result, mut power) = (1.0, x);
    while bits != 0 {
        if bits & 1 != 0 {
            result *= power;
        }
        bits >>= 1;
        if bits != 0 {
            power *= power;
        }
    }
    result
}

/// The models the fast kernel is compiled for, as const parameters.
const AMBIENT: u8 = 0;
const LAMBERT: u8 = 1;
const PHONG: u8 = 2;
const BLINN: u8 = 3;

/// A light as the fast kernel reads it: a point light or a light at infinity (with its spot
/// factor, the same at every point), nothing per point that needs `powf`.
#[derive(Clone, Copy)]
struct FastLight {
    /// The position of a point light, or `L` of a light at infinity.
    at: Vec3A,
    point: bool,
    /// The spot factor of a light at infinity (1 without a cone); 1 for a point light.
    spot: f32,
    attenuation: crate::Attenuation,
    diffuse: Vec3A,
    specular: Vec3A,
    ambient: Vec3A,
}

impl FastLight {
    /// The light in the fast kernel's terms, if it has them: every light but a point spot.
    fn of(light: &Light) -> Option<FastLight> {
        let (at, point, spot) = match light.kind {
            LightKind::Point { position } => (position, true, 1.0),
            LightKind::Directional { direction } => (-direction, false, 1.0),
            LightKind::DirectionalSpot { direction, spot } => {
                (-direction, false, spot.factor(-direction))
            }
            LightKind::Spot { .. } => return None,
        };
        Some(FastLight {
            at,
            point,
            spot,
            attenuation: if point {
                light.attenuation
            } else {
                crate::Attenuation::None
            },
            diffuse: light.diffuse,
            specular: light.specular,
            ambient: light.ambient,
        })
    }
}

/// `f_att` lane by lane: [`crate::Attenuation::factor`]'s operations in its order.
#[inline(always)]
fn attenuate<S: Simd8>(a: crate::Attenuation, d: S) -> S {
    use crate::{Attenuation, MIN_DENOMINATOR};
    let (one, min) = (S::splat(1.0), S::splat(MIN_DENOMINATOR));
    match a {
        Attenuation::None => one,
        Attenuation::Elementary { d0 } => one / (d + S::splat(d0)).max(min),
        Attenuation::Clamped { kc, kl, kq } => {
            let q = S::splat(kc) + S::splat(kl) * d + S::splat(kq) * d * d;
            (one / q.max(min)).min(one)
        }
        Attenuation::OpenGl { kc, kl, kq } => {
            one / (S::splat(kc) + S::splat(kl) * d + S::splat(kq) * d * d).max(min)
        }
    }
}

/// `x^bits` by repeated squaring, the squarings of [`pow`]'s uniform case in the same order
/// (so the same bits), unrolled: each step's branch then goes the same way for a whole call,
/// which the branch predictor learns, where a loop's exit it mispredicts once per light.
#[inline(always)]
fn pow_uniform<S: Simd8>(x: S, bits: u32) -> S {
    const _: () = assert!(MAX_SQUARING_EXPONENT < (1u32 << 13) as f32);
    let mut result = S::splat(1.0);
    let mut power = x;
    macro_rules! step {
        ($($k:literal)*) => {$(
            let rest = bits >> $k;
            if rest & 1 != 0 {
                result = result * power;
            }
            if rest >> 1 == 0 {
                return result;
            }
            power = power * power;
        )*};
    }
    step!(0 1 2 3 4 5 6 7 8 9 10 11);
    // Bit 12, the last.
    if bits >> 12 & 1 != 0 {
        result = result * power;
    }
    result
}

/// [`shade_block`] for a block of one material with a whole exponent `bits`, lights that
/// [`FastLight::of`] takes and a constant `k_s`: the same terms, half a block at a time, each
/// light's colours folded with the material's once per block, and the terms summed into one
/// colour per point (`E + k_a I_a O_d` first, then light by light ambient, diffuse, specular).
/// `halfway[i]` is `H` of light `i` for the whole block when the block's `V` is uniform and the
/// light at infinity (the model Blinn-Phong), else `None`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn shade_block_fast<S: Simd8, V: Visibility, const MODEL: u8, const MIXED: bool>(
    lights: &[FastLight],
    f: &Factors,
    bits: Option<u32>,
    mixed: &MixedLanes,
    colors: &[[Vec3A; 3]],
    halfway: &[Option<Vec3A>],
    block: &Block,
    start: usize,
    count: usize,
    visible: &mut V,
    fog: Option<&EyeFog>,
    out: &mut [Vec3A],
) {
    let specular_model = MODEL == PHONG || MODEL == BLINN;
    let (zero, one) = (S::splat(0.0), S::splat(1.0));
    for half in 0..count.div_ceil(8) {
        let lo = half * 8;
        let lanes = |a: &[Lanes; 3]| -> V3x<S> {
            let at = |c: &Lanes| S::load(c[lo..lo + 8].try_into().expect("8 lanes"));
            [at(&a[0]), at(&a[1]), at(&a[2])]
        };
        let (p, n, v) = (lanes(&block.p), lanes(&block.n), lanes(&block.v));
        let n_dot_v = if specular_model { dot8(&n, &v) } else { zero };
        let mut c = if MIXED {
            lanes(&mixed.base)
        } else {
            [S::splat(f.base.x), S::splat(f.base.y), S::splat(f.base.z)]
        };
        // A light's colour times the material's: the same product lane by lane either way.
        let times = |light: Vec3A, uniform: &Vec3A, lanes_of: &[Lanes; 3]| -> V3x<S> {
            if MIXED {
                let m = lanes(lanes_of);
                [
                    S::splat(light.x) * m[0],
                    S::splat(light.y) * m[1],
                    S::splat(light.z) * m[2],
                ]
            } else {
                [
                    S::splat(uniform.x),
                    S::splat(uniform.y),
                    S::splat(uniform.z),
                ]
            }
        };
        for (index, light) in lights.iter().enumerate() {
            // N·L, L·V, and (for the shadow question) L and d.
            let (n_dot_l, l_dot_v, to_inv, distance, f_att);
            if light.point {
                let to = [
                    S::splat(light.at.x) - p[0],
                    S::splat(light.at.y) - p[1],
                    S::splat(light.at.z) - p[2],
                ];
                // d > 0 and d < ∞ as d² is (d = √d², rounded).
                let d2 = dot8(&to, &to);
                let finite = d2.lt(S::splat(f32::INFINITY));
                let ok = d2.gt(zero) & finite;
                let d = d2.sqrt();
                let inv = one / d;
                // L = (P_l − P)/d, or +z at the light and out of range (as `Light::sample`).
                n_dot_l = S::select(ok, dot8(&n, &to) * inv, n[2]);
                l_dot_v = if specular_model {
                    S::select(ok, dot8(&to, &v) * inv, v[2])
                } else {
                    zero
                };
                let needs_d = !V::ALWAYS_VISIBLE || light.attenuation != crate::Attenuation::None;
                distance = if needs_d {
                    S::select(finite, d, S::splat(f32::MAX))
                } else {
                    zero
                };
                f_att = attenuate(light.attenuation, distance);
                to_inv = Some((to, inv, ok));
            } else {
                let l = [
                    S::splat(light.at.x),
                    S::splat(light.at.y),
                    S::splat(light.at.z),
                ];
                n_dot_l = dot8(&n, &l);
                let constant_h = halfway.get(index).copied().flatten().is_some();
                l_dot_v = if specular_model && !constant_h {
                    dot8(&l, &v)
                } else {
                    zero
                };
                distance = S::splat(f32::INFINITY);
                f_att = one;
                to_inv = None;
            }
            let scale = f_att * S::splat(light.spot);
            let facing = n_dot_l.gt(zero);

            let mut spec = zero;
            if specular_model {
                let cos = if MODEL == PHONG {
                    S::splat(2.0) * n_dot_l * n_dot_v - l_dot_v
                } else if let Some(h) = halfway.get(index).copied().flatten() {
                    dot8(&n, &[S::splat(h.x), S::splat(h.y), S::splat(h.z)])
                } else {
                    // |L + V|² = 2 + 2 L·V for unit L and V.
                    let len = l_dot_v
                        .mul_add(S::splat(2.0), S::splat(2.0))
                        .max(zero)
                        .sqrt();
                    S::select(len.gt(zero), (n_dot_l + n_dot_v) / len, zero)
                };
                let x = cos.max(zero);
                let raised = match bits {
                    Some(bits) if !MIXED => pow_uniform(x, bits),
                    _ => {
                        // Lane by lane, each lane by its own exponent's rule (as `pow`).
                        let xs = x.to_array();
                        S::load(&std::array::from_fn(|k| {
                            let (e, n) = if MIXED {
                                (mixed.bits[lo + k], mixed.n[lo + k])
                            } else {
                                (bits, f.n)
                            };
                            match e {
                                Some(e) => powi_by_squaring(xs[k], e),
                                None => xs[k].powf(n),
                            }
                        }))
                    }
                };
                spec = S::select(facing, raised, zero);
            }

            // The fraction that arrives where the light can light the point.
            let unit = light.spot == 1.0 && light.attenuation == crate::Attenuation::None;
            let (mut dn, mut ds) = (n_dot_l.max(zero), spec);
            if MODEL != AMBIENT {
                if !V::ALWAYS_VISIBLE {
                    let (ndl, sl) = (n_dot_l.to_array(), scale.to_array());
                    let (dl, fl) = (distance.to_array(), f_att.to_array());
                    let l: [[f32; 8]; 3] = match to_inv {
                        Some((to, inv, ok)) => {
                            let z = S::select(ok, to[2] * inv, one);
                            [
                                S::select(ok, to[0] * inv, zero).to_array(),
                                S::select(ok, to[1] * inv, zero).to_array(),
                                z.to_array(),
                            ]
                        }
                        None => [[light.at.x; 8], [light.at.y; 8], [light.at.z; 8]],
                    };
                    let mut lanes = 0u8;
                    for k in 0..(count - lo).min(8) {
                        if ndl[k] > 0.0 && sl[k] > 0.0 {
                            lanes |= 1 << k;
                        }
                    }
                    let mut fraction = [0.0; 8];
                    let sample = |k: usize| LightSample {
                        l: Vec3A::new(l[0][k], l[1][k], l[2][k]),
                        distance: dl[k],
                        f_att: fl[k],
                        spot: light.spot,
                    };
                    visible.fractions(index, start + lo, lanes, sample, &mut fraction);
                    for k in 0..8 {
                        fraction[k] = if lanes & (1 << k) != 0 {
                            sl[k] * fraction[k]
                        } else {
                            0.0
                        };
                    }
                    let direct = S::load(&fraction);
                    dn = direct * dn;
                    ds = direct * ds;
                } else if !unit {
                    let direct = S::select(facing & scale.gt(zero), scale, zero);
                    dn = direct * dn;
                    ds = direct * ds;
                }
            }

            if light.ambient != Vec3A::ZERO {
                let ka = times(light.ambient, product(colors, index, 2), &mixed.ka_od);
                for ch in 0..3 {
                    c[ch] = scale.mul_add(ka[ch], c[ch]);
                }
            }
            if MODEL != AMBIENT {
                let kd = times(light.diffuse, product(colors, index, 0), &mixed.kd_od);
                for ch in 0..3 {
                    c[ch] = dn.mul_add(kd[ch], c[ch]);
                }
            }
            if specular_model {
                let ks = times(light.specular, product(colors, index, 1), &mixed.ks_os);
                for ch in 0..3 {
                    c[ch] = ds.mul_add(ks[ch], c[ch]);
                }
            }
        }
        if let Some(fog) = fog {
            fog.apply(&p, &mut c);
        }
        let end = (count - lo).min(8);
        S::store3(&c, &mut out[start + lo..start + lo + end]);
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

/// A mixed block's material factors lane by lane, for [`shade_block_fast`].
struct MixedLanes {
    base: [Lanes; 3],
    ka_od: [Lanes; 3],
    kd_od: [Lanes; 3],
    ks_os: [Lanes; 3],
    /// The exponent as a whole number [`pow`] raises by squaring, if it is one.
    bits: [Option<u32>; LANES],
    n: Lanes,
}

impl MixedLanes {
    fn new() -> MixedLanes {
        MixedLanes {
            base: [[0.0; LANES]; 3],
            ka_od: [[0.0; LANES]; 3],
            kd_od: [[0.0; LANES]; 3],
            ks_os: [[0.0; LANES]; 3],
            bits: [None; LANES],
            n: [0.0; LANES],
        }
    }

    fn gather(&mut self, factors: &[Factors], material: &[u32; LANES]) {
        for k in 0..LANES {
            let f = &factors[material[k] as usize];
            for (lanes, c) in [
                (&mut self.base, f.base),
                (&mut self.ka_od, f.ka_od),
                (&mut self.kd_od, f.kd_od),
                (&mut self.ks_os, f.ks_os),
            ] {
                lanes[0][k] = c.x;
                lanes[1][k] = c.y;
                lanes[2][k] = c.z;
            }
            self.bits[k] = f.exponent;
            self.n[k] = f.n;
        }
    }
}

/// Light `index`'s colour `which` times the material's, or zero where there is no table (a
/// mixed block, which multiplies lane by lane).
#[inline(always)]
fn product(colors: &[[Vec3A; 3]], index: usize, which: usize) -> &Vec3A {
    colors.get(index).map_or(&Vec3A::ZERO, |c| &c[which])
}

/// Three lanes of vectors, eight points.
type V3x<S> = [S; 3];

#[inline(always)]
fn dot8<S: Simd8>(a: &V3x<S>, b: &V3x<S>) -> S {
    a[2].mul_add(b[2], a[1].mul_add(b[1], a[0] * b[0]))
}
