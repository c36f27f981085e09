//! Lanes: what the formulas compute on. A formula of this crate is written once, generic over
//! [`Lane`], and runs on one point (`f32`) or on eight at a time (the batched kernel's SIMD
//! lanes), with the same operations in the same order.
//!
//! Every operation gives, lane by lane, the IEEE result of the scalar operation: `+ − × ÷` and
//! `sqrt` are correctly rounded everywhere, so one point gets the same bits whether it is
//! shaded alone or in a batch — with one exception, [`Lane::mul_add`], which is fused (one
//! rounding) where the lanes have FMA and two roundings elsewhere (`f32` and the baseline
//! lanes). The kernel's AVX2 copy and its baseline copy therefore differ in the last places;
//! `tests/batch.rs` holds each of them to the scalar path.

// Lane loops index several arrays at once; iterators would hide that they are lanes.
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

/// A value of one or more `f32` lanes, with the operations the lighting equation needs.
///
/// Implemented for `f32` (one lane: the scalar path and the public one-point API) and, inside
/// the crate, for the batched kernel's eight-lane SIMD types.
///
/// ```
/// use illum_shading::Lane;
/// // The lanes' max keeps its second operand unless the first is greater, so a NaN gives the
/// // other operand when it comes first: max(NaN, 0) = 0, as the clamp max(N·L, 0) needs.
/// assert_eq!(Lane::max(f32::NAN, 0.0), 0.0);
/// assert_eq!(<f32 as Lane>::select(2.0f32.gt(1.0), 5.0, 6.0), 5.0);
/// ```
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// The result of a comparison, lane by lane.
    type Mask: Copy + BitAnd<Output = Self::Mask> + BitOr<Output = Self::Mask>;
    /// The lanes as an array, for the operations done one lane at a time (`powf`, `exp`).
    type Array: Copy + AsRef<[f32]> + AsMut<[f32]>;
    /// Every lane `x`.
    fn splat(x: f32) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> Self::Array;
    /// Lanes from an array.
    fn from_array(a: Self::Array) -> Self;
    /// Lanes from the start of `a`.
    ///
    /// # Panics
    /// If `a` is shorter than the lanes.
    fn load(a: &[f32]) -> Self;
    /// `√x`, correctly rounded.
    fn sqrt(self) -> Self;
    /// `if self > other { self } else { other }` (so a NaN `self` gives `other`).
    fn max(self, other: Self) -> Self;
    /// `if self < other { self } else { other }` (so a NaN `self` gives `other`).
    fn min(self, other: Self) -> Self;
    /// `self > other`, false where either is NaN.
    fn gt(self, other: Self) -> Self::Mask;
    /// `self < other`: `other > self`, the same ordered comparison.
    #[inline(always)]
    fn lt(self, other: Self) -> Self::Mask {
        other.gt(self)
    }
    /// `if mask { a } else { b }`, lane by lane.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// `self · b + c`: fused (one rounding) where the lanes have FMA, else two roundings.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// `f(x)` lane by lane: for what has no lane form (`powf`, `exp`), so a lane gets
    /// exactly the scalar function's bits.
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut a = self.to_array();
        for x in a.as_mut() {
            *x = f(*x);
        }
        Self::from_array(a)
    }
}

impl Lane for f32 {
    type Mask = bool;
    type Array = [f32; 1];
    #[inline(always)]
    fn splat(x: f32) -> f32 {
        x
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 1] {
        [self]
    }
    #[inline(always)]
    fn from_array(a: [f32; 1]) -> f32 {
        a[0]
    }
    #[inline(always)]
    fn load(a: &[f32]) -> f32 {
        a[0]
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: f32) -> f32 {
        if self > other {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn min(self, other: f32) -> f32 {
        if self < other {
            self
        } else {
            other
        }
    }
    #[inline(always)]
    fn gt(self, other: f32) -> bool {
        self > other
    }
    #[inline(always)]
    fn select(mask: bool, a: f32, b: f32) -> f32 {
        if mask {
            a
        } else {
            b
        }
    }
    /// Two roundings, as the baseline lanes: the scalar path and the baseline kernel then
    /// give the same bits.
    #[inline(always)]
    fn mul_add(self, b: f32, c: f32) -> f32 {
        self * b + c
    }
}

/// Three lanes of a vector: x, y, z.
pub type Lanes3<S> = [S; 3];

/// `a·b` in glam's order, `(a.x·b.x + a.y·b.y) + a.z·b.z`, the last two steps fused where
/// the lanes have FMA.
#[inline(always)]
pub fn dot<S: Lane>(a: &Lanes3<S>, b: &Lanes3<S>) -> S {
    a[2].mul_add(b[2], a[1].mul_add(b[1], a[0] * b[0]))
}

/// Every lane of a vector `v`.
#[inline(always)]
pub fn splat3<S: Lane>(v: glam::Vec3A) -> Lanes3<S> {
    [S::splat(v.x), S::splat(v.y), S::splat(v.z)]
}

/// The baseline lanes: eight `f32` in an array, each operation a loop the compiler vectorises
/// for SSE2 (x86-64's baseline) or whatever the target has; `mul_add` is two roundings.
#[derive(Clone, Copy, Debug)]
#[repr(align(32))]
pub(crate) struct Portable(pub(crate) [f32; 8]);

/// A mask of the baseline lanes: all ones or all zeros per lane, so that a select is three
/// bitwise operations (measured: a `[bool; 8]` mask made the kernel's selects branchy).
#[derive(Clone, Copy, Debug)]
#[repr(align(32))]
pub(crate) struct PortableMask([u32; 8]);

impl Portable {
    /// `f` on each pair of lanes: the one loop every lane-wise operation below is.
    #[inline(always)]
    fn zip_with(self, o: Portable, f: impl Fn(f32, f32) -> f32) -> Portable {
        let mut r = [0.0; 8];
        for k in 0..8 {
            r[k] = f(self.0[k], o.0[k]);
        }
        Portable(r)
    }
}

impl PortableMask {
    /// `f` on each pair of mask lanes.
    #[inline(always)]
    fn zip_with(self, o: PortableMask, f: impl Fn(u32, u32) -> u32) -> PortableMask {
        let mut r = [0; 8];
        for k in 0..8 {
            r[k] = f(self.0[k], o.0[k]);
        }
        PortableMask(r)
    }
}

macro_rules! lane_wise {
    ($lanes:ident, $trait:ident, $method:ident, $op:tt) => {
        impl $trait for $lanes {
            type Output = $lanes;
            #[inline(always)]
            fn $method(self, o: $lanes) -> $lanes {
                self.zip_with(o, |x, y| x $op y)
            }
        }
    };
}
lane_wise!(Portable, Add, add, +);
lane_wise!(Portable, Sub, sub, -);
lane_wise!(Portable, Mul, mul, *);
lane_wise!(Portable, Div, div, /);
lane_wise!(PortableMask, BitAnd, bitand, &);
lane_wise!(PortableMask, BitOr, bitor, |);

impl Lane for Portable {
    type Mask = PortableMask;
    type Array = [f32; 8];
    #[inline(always)]
    fn splat(x: f32) -> Portable {
        Portable([x; 8])
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 8] {
        self.0
    }
    #[inline(always)]
    fn from_array(a: [f32; 8]) -> Portable {
        Portable(a)
    }
    #[inline(always)]
    fn load(a: &[f32]) -> Portable {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        Portable(r)
    }
    #[inline(always)]
    fn sqrt(self) -> Portable {
        self.zip_with(self, |x, _| x.sqrt())
    }
    #[inline(always)]
    fn max(self, o: Portable) -> Portable {
        self.zip_with(o, Lane::max)
    }
    #[inline(always)]
    fn min(self, o: Portable) -> Portable {
        self.zip_with(o, Lane::min)
    }
    #[inline(always)]
    fn gt(self, o: Portable) -> PortableMask {
        let mut r = [0; 8];
        for k in 0..8 {
            r[k] = if self.0[k] > o.0[k] { u32::MAX } else { 0 };
        }
        PortableMask(r)
    }
    #[inline(always)]
    fn select(mask: PortableMask, a: Portable, b: Portable) -> Portable {
        let mut r = [0.0; 8];
        for k in 0..8 {
            let m = mask.0[k];
            r[k] = f32::from_bits((a.0[k].to_bits() & m) | (b.0[k].to_bits() & !m));
        }
        Portable(r)
    }
    #[inline(always)]
    fn mul_add(self, b: Portable, c: Portable) -> Portable {
        self * b + c
    }
}

/// The AVX2 + FMA lanes, and the token that proves the CPU has them.
///
/// The lane type is private to this module, so nothing else can make one: the only way in is
/// [`avx2::Avx2Fma::run`], which takes an [`avx2::Avx2Fma`], and the only way to get one of
/// those is [`avx2::Avx2Fma::detect`], which makes it after `is_x86_feature_detected!` found
/// both features. That is what makes every intrinsic below sound: code that holds the lanes
/// runs on a CPU with AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
pub(crate) mod avx2 {
    use super::Lane;
    use std::arch::x86_64::*;
    use std::ops::{Add, BitAnd, BitOr, Div, Mul, Sub};

    /// Proof that this CPU has AVX2 and FMA: made only by [`Avx2Fma::detect`].
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx2Fma(());

    impl Avx2Fma {
        /// The token, if the CPU has AVX2 and FMA.
        #[inline]
        pub(crate) fn detect() -> Option<Avx2Fma> {
            (is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"))
                .then_some(Avx2Fma(()))
        }

        /// Run `f` with this module's lanes, compiled with AVX2 and FMA enabled.
        #[inline(always)]
        pub(crate) fn run<R>(self, f: impl WithLanes<Output = R>) -> R {
            /// `f` inlined into a function compiled for AVX2 and FMA.
            ///
            /// # Safety
            /// The CPU must have AVX2 and FMA.
            #[target_feature(enable = "avx2,fma")]
            unsafe fn enabled<R>(f: impl WithLanes<Output = R>) -> R {
                f.with::<F8>()
            }
            // SAFETY: `self` exists only where `detect` found AVX2 and FMA on this CPU.
            unsafe { enabled(f) }
        }
    }

    /// Code generic over the lanes, run by [`Avx2Fma::run`] (a closure cannot be generic).
    pub(crate) trait WithLanes {
        /// What the code returns.
        type Output;
        /// The code, for lanes `S`.
        fn with<S: super::Lane + Store3>(self) -> Self::Output;
    }

    /// Eight lanes in one 256-bit register. Private: no code outside this module can name it,
    /// so none can make one without going through [`Avx2Fma::run`].
    #[derive(Clone, Copy, Debug)]
    struct F8(__m256);

    /// Its mask: all ones or all zeros per lane.
    #[derive(Clone, Copy, Debug)]
    struct M8(__m256);

    macro_rules! op {
        ($ty:ident, $trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $method(self, o: $ty) -> $ty {
                    // SAFETY: a value of this module's lanes exists only on a CPU with AVX2
                    // and FMA (see the module).
                    $ty(unsafe { $intrinsic(self.0, o.0) })
                }
            }
        };
    }
    op!(F8, Add, add, _mm256_add_ps);
    op!(F8, Sub, sub, _mm256_sub_ps);
    op!(F8, Mul, mul, _mm256_mul_ps);
    op!(F8, Div, div, _mm256_div_ps);
    op!(M8, BitAnd, bitand, _mm256_and_ps);
    op!(M8, BitOr, bitor, _mm256_or_ps);

    impl Lane for F8 {
        type Mask = M8;
        type Array = [f32; 8];
        #[inline(always)]
        fn splat(x: f32) -> F8 {
            // SAFETY: only reached with AVX2 and FMA (see the module).
            F8(unsafe { _mm256_set1_ps(x) })
        }
        #[inline(always)]
        fn to_array(self) -> [f32; 8] {
            let mut a = [0.0; 8];
            // SAFETY: AVX2 as above; the store writes the eight floats of `a`.
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_array(a: [f32; 8]) -> F8 {
            // SAFETY: AVX2 as above; the load reads the eight floats of `a`.
            F8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn load(a: &[f32]) -> F8 {
            let a = &a[..8];
            // SAFETY: AVX2 as above; `a` holds (at least, and here exactly) eight floats.
            F8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn sqrt(self) -> F8 {
            // SAFETY: AVX2 as above.
            F8(unsafe { _mm256_sqrt_ps(self.0) })
        }
        #[inline(always)]
        fn max(self, o: F8) -> F8 {
            // maxps returns its second operand unless the first is greater: the trait's rule.
            // SAFETY: AVX2 as above.
            F8(unsafe { _mm256_max_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn min(self, o: F8) -> F8 {
            // minps returns its second operand unless the first is less.
            // SAFETY: AVX2 as above.
            F8(unsafe { _mm256_min_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn gt(self, o: F8) -> M8 {
            // SAFETY: AVX2 as above.
            M8(unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn select(mask: M8, a: F8, b: F8) -> F8 {
            // SAFETY: AVX2 as above.
            F8(unsafe { _mm256_blendv_ps(b.0, a.0, mask.0) })
        }
        #[inline(always)]
        fn mul_add(self, b: F8, c: F8) -> F8 {
            // SAFETY: FMA as above.
            F8(unsafe { _mm256_fmadd_ps(self.0, b.0, c.0) })
        }
    }

    /// Writing eight lanes of three channels as colours.
    pub(crate) trait Store3: Lane {
        /// Lanes `0..out.len()` of `c` (one lane array per channel) into `out` as `Vec3A`s.
        #[inline(always)]
        fn store3(c: &[Self; 3], out: &mut [glam::Vec3A]) {
            let c = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
            let (r, g, b) = (c[0].as_ref(), c[1].as_ref(), c[2].as_ref());
            for (k, o) in out.iter_mut().enumerate() {
                *o = glam::Vec3A::new(r[k], g[k], b[k]);
            }
        }
    }

    impl Store3 for super::Portable {}

    impl Store3 for F8 {
        /// A transpose in registers: `to_array` and eight scalar reads per channel would each
        /// wait for a store to be forwarded to a narrower load.
        #[inline(always)]
        fn store3(c: &[F8; 3], out: &mut [glam::Vec3A]) {
            if out.len() != 8 {
                let c = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
                for (k, o) in out.iter_mut().enumerate() {
                    *o = glam::Vec3A::new(c[0][k], c[1][k], c[2][k]);
                }
                return;
            }
            let (r, g, b) = (c[0].0, c[1].0, c[2].0);
            // SAFETY: AVX2 as above.
            let p = unsafe {
                let zero = _mm256_setzero_ps();
                // r0 g0 r1 g1 | r4 g4 r5 g5, and so on.
                let rg_lo = _mm256_unpacklo_ps(r, g);
                let rg_hi = _mm256_unpackhi_ps(r, g);
                let b_lo = _mm256_unpacklo_ps(b, zero);
                let b_hi = _mm256_unpackhi_ps(b, zero);
                // Points k and k + 4 in the two 128-bit halves: r g b 0.
                [
                    _mm256_shuffle_ps::<0x44>(rg_lo, b_lo),
                    _mm256_shuffle_ps::<0xEE>(rg_lo, b_lo),
                    _mm256_shuffle_ps::<0x44>(rg_hi, b_hi),
                    _mm256_shuffle_ps::<0xEE>(rg_hi, b_hi),
                ]
            };
            // Vec3A is one 16-byte SSE register, x y z in its first three floats.
            let dst = out.as_mut_ptr().cast::<f32>();
            for (k, q) in p.into_iter().enumerate() {
                // SAFETY: AVX2 as above; `out` holds eight `Vec3A`s of 16 bytes, so both
                // 16-byte stores (at points k and k + 4, k < 4) are inside it.
                unsafe {
                    _mm_storeu_ps(dst.add(k * 4), _mm256_castps256_ps128(q));
                    _mm_storeu_ps(dst.add((k + 4) * 4), _mm256_extractf128_ps::<1>(q));
                }
            }
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
pub(crate) mod avx2 {
    //! No AVX2 outside x86-64: the token is never made.

    /// Never made: there is no AVX2 on this architecture.
    #[derive(Clone, Copy, Debug)]
    pub(crate) enum Avx2Fma {}

    impl Avx2Fma {
        /// Never: no AVX2 here.
        pub(crate) fn detect() -> Option<Avx2Fma> {
            None
        }
        /// Unreachable: no token exists.
        pub(crate) fn run<R>(self, _: impl WithLanes<Output = R>) -> R {
            match self {}
        }
    }

    /// As on x86-64.
    pub(crate) trait WithLanes {
        /// What the code returns.
        type Output;
        /// The code, for lanes `S`.
        fn with<S: super::Lane + Store3>(self) -> Self::Output;
    }

    /// As on x86-64.
    pub(crate) trait Store3: super::Lane {
        /// As on x86-64.
        #[inline(always)]
        fn store3(c: &[Self; 3], out: &mut [glam::Vec3A]) {
            let c = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
            let (r, g, b) = (c[0].as_ref(), c[1].as_ref(), c[2].as_ref());
            for (k, o) in out.iter_mut().enumerate() {
                *o = glam::Vec3A::new(r[k], g[k], b[k]);
            }
        }
    }

    impl Store3 for super::Portable {}
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The baseline lanes and `f32` agree bit for bit on every operation, NaN and −0 included.
    #[test]
    fn baseline_lanes_equal_f32_lane_by_lane() {
        let xs = [
            0.0,
            -0.0,
            1.0,
            -1.5,
            f32::NAN,
            f32::INFINITY,
            -f32::INFINITY,
            3.0e-39,
        ];
        let ys = [-0.0, 0.0, f32::NAN, 2.0, 1.0, 1.0, -0.5, 7.25];
        let (a, b) = (Portable(xs), Portable(ys));
        let same = |p: Portable, f: &dyn Fn(f32, f32) -> f32| {
            for k in 0..8 {
                let want = f(xs[k], ys[k]);
                assert!(
                    p.0[k].to_bits() == want.to_bits() || (p.0[k].is_nan() && want.is_nan()),
                    "lane {k}: {} vs {want}",
                    p.0[k]
                );
            }
        };
        same(a + b, &|x, y| x + y);
        same(a - b, &|x, y| x - y);
        same(a * b, &|x, y| x * y);
        same(a / b, &|x, y| x / y);
        same(Lane::max(a, b), &|x, y| Lane::max(x, y));
        same(Lane::min(a, b), &|x, y| Lane::min(x, y));
        same(a.mul_add(b, b), &|x, y| x.mul_add(y, y));
        same(Lane::sqrt(a), &|x, _| x.sqrt());
        same(Portable::select(a.gt(b), a, b), &|x, y| {
            if x > y {
                x
            } else {
                y
            }
        });
        // Ordered: false where either is NaN (so not `x != y`).
        #[allow(clippy::double_comparisons)]
        same(Portable::select(a.lt(b) | a.gt(b), a, b), &|x, y| {
            if x < y || x > y {
                x
            } else {
                y
            }
        });
    }

    /// Where the CPU has them, the AVX2 lanes equal the baseline lanes on every operation
    /// but `mul_add`, which they fuse.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_lanes_equal_the_baseline_lanes_but_fused_mul_add() {
        use super::avx2::{Avx2Fma, Store3, WithLanes};
        let Some(token) = Avx2Fma::detect() else {
            eprintln!("no AVX2 and FMA on this CPU: the baseline lanes are the only ones");
            return;
        };
        struct Ops([f32; 8], [f32; 8]);
        impl WithLanes for Ops {
            type Output = Vec<[f32; 8]>;
            fn with<S: Lane + Store3>(self) -> Vec<[f32; 8]> {
                let arr = |s: S| {
                    let mut o = [0.0; 8];
                    o.copy_from_slice(s.to_array().as_ref());
                    o
                };
                let load = |a: [f32; 8]| {
                    let mut x = S::splat(0.0).to_array();
                    x.as_mut().copy_from_slice(&a);
                    S::from_array(x)
                };
                let (a, b) = (load(self.0), load(self.1));
                let mut out = vec![
                    arr(a + b),
                    arr(a - b),
                    arr(a * b),
                    arr(a / b),
                    arr(a.max(b)),
                    arr(a.min(b)),
                    arr(a.sqrt()),
                    arr(S::select(a.gt(b), a, b)),
                    arr(a.mul_add(b, a)),
                ];
                let mut v = [glam::Vec3A::ZERO; 8];
                S::store3(&[a, b, a + b], &mut v);
                out.push(std::array::from_fn(|k| {
                    v[k].x + v[k].y * 2.0 + v[k].z * 4.0
                }));
                out
            }
        }
        let xs = [0.5, -0.0, 1.0e30, -1.5, f32::NAN, 3.0, -2.0, 1.0e-39];
        let ys = [0.25, 0.0, 1.0e-30, 2.0, 1.0, f32::NAN, -0.5, 7.25];
        let fast = token.run(Ops(xs, ys));
        let base = Ops(xs, ys).with::<Portable>();
        for (i, (f, b)) in fast.iter().zip(&base).enumerate() {
            for k in 0..8 {
                let fused = xs[k].mul_add(ys[k], xs[k]);
                let want = if i == 8 { fused } else { b[k] };
                assert!(
                    f[k].to_bits() == want.to_bits() || (f[k].is_nan() && want.is_nan()),
                    "operation {i}, lane {k}: {} vs {want}",
                    f[k]
                );
            }
        }
    }
}
