//! Sixteen lanes of `f32` for the packet walks of a BVH and their triangle tests: one trait,
//! [`Wide`], with the SSE2 baseline ([`Sse4`], four 4-lane registers) and, where the CPU has
//! it, AVX-512 (one 16-lane register, in the private [`avx512`] module; built by Rust 1.89 and
//! newer, whose intrinsics it needs).
//!
//! Every operation is the IEEE operation of a scalar `f32` (`+ − × ÷` round the same in a
//! lane as in a scalar register; nothing is fused), and `min`/`max` are SSE's (the second
//! operand when either is NaN, or when both are zeros), which AVX-512's `vminps`/`vmaxps`
//! share. So code generic over [`Wide`] gives the same bits with either, and the same as the
//! scalar code it repeats (the packet tests hold both to the one-ray path).

use glam::{BVec4A, Vec4};
use std::ops::{Add, Div, Mul, Sub};

/// Sixteen lanes as memory: a packet's coordinates, reaches and results.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub(crate) struct F16(pub(crate) [f32; 16]);

impl F16 {
    /// `x` in every lane.
    #[inline(always)]
    pub(crate) fn splat(x: f32) -> F16 {
        F16([x; 16])
    }

    /// Lanes `4g .. 4g + 4` as one SSE vector.
    #[inline(always)]
    pub(crate) fn group(&self, g: usize) -> Vec4 {
        Vec4::from_slice(&self.0[4 * g..4 * g + 4])
    }

    /// Set lanes `4g .. 4g + 4`.
    #[inline(always)]
    pub(crate) fn set_group(&mut self, g: usize, v: Vec4) {
        v.write_to_slice(&mut self.0[4 * g..4 * g + 4]);
    }
}

/// Sixteen lanes in registers, with the operations the packet walks use. `u16` masks carry
/// one bit per lane (bit `k`: lane `k`).
pub(crate) trait Wide:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// What this implementation's instructions are called (`illum bench` prints it).
    const NAME: &'static str;
    /// The lanes of `v`.
    fn load(v: &F16) -> Self;
    /// `x` in every lane.
    fn splat(x: f32) -> Self;
    /// The lanes as memory.
    fn store(self) -> F16;
    /// SSE's `minps`: `self < o ? self : o` lane by lane.
    fn min(self, o: Self) -> Self;
    /// SSE's `maxps`: `self > o ? self : o` lane by lane.
    fn max(self, o: Self) -> Self;
    /// The lanes where `self ≤ o` (false with a NaN).
    fn le(self, o: Self) -> u16;
    /// The lanes where `self < o`.
    fn lt(self, o: Self) -> u16;
    /// The lanes where `self > o`.
    fn gt(self, o: Self) -> u16;
    /// The lanes where `self == o`.
    fn eq(self, o: Self) -> u16;
    /// The lanes where `self ≠ o` (true with a NaN, as `!=`).
    fn ne(self, o: Self) -> u16;
    /// `-self`: the sign bit flipped, as `f32`'s `-` (so −(+0) = −0).
    fn neg(self) -> Self;
    /// The IEEE square root of each lane, as `f32::sqrt`.
    fn sqrt(self) -> Self;
    /// `self`'s magnitude with `sign`'s sign bit, as `f32::copysign`.
    fn copysign(self, sign: Self) -> Self;
    /// `a` in the lanes of `mask`, `b` elsewhere.
    fn select(mask: u16, a: Self, b: Self) -> Self;
}

/// The baseline: sixteen lanes as four SSE registers (x86-64's SSE2; glam's scalar fallback
/// elsewhere).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sse4([Vec4; 4]);

macro_rules! sse4_op {
    ($trait:ident, $method:ident) => {
        impl $trait for Sse4 {
            type Output = Sse4;
            #[inline(always)]
            fn $method(self, o: Sse4) -> Sse4 {
                Sse4(std::array::from_fn(|g| self.0[g].$method(o.0[g])))
            }
        }
    };
}
sse4_op!(Add, add);
sse4_op!(Sub, sub);
sse4_op!(Mul, mul);
sse4_op!(Div, div);

impl Sse4 {
    #[inline(always)]
    fn mask(self, o: Sse4, cmp: impl Fn(Vec4, Vec4) -> BVec4A) -> u16 {
        (0..4).fold(0, |m, g| {
            m | ((cmp(self.0[g], o.0[g]).bitmask() as u16) << (4 * g))
        })
    }
}

impl Wide for Sse4 {
    const NAME: &'static str = "sse2";
    #[inline(always)]
    fn load(v: &F16) -> Sse4 {
        Sse4(std::array::from_fn(|g| v.group(g)))
    }
    #[inline(always)]
    fn splat(x: f32) -> Sse4 {
        Sse4([Vec4::splat(x); 4])
    }
    #[inline(always)]
    fn store(self) -> F16 {
        let mut out = F16::splat(0.0);
        for g in 0..4 {
            out.set_group(g, self.0[g]);
        }
        out
    }
    #[inline(always)]
    fn min(self, o: Sse4) -> Sse4 {
        // glam's Vec4::min is `minps` on x86-64.
        Sse4(std::array::from_fn(|g| self.0[g].min(o.0[g])))
    }
    #[inline(always)]
    fn max(self, o: Sse4) -> Sse4 {
        Sse4(std::array::from_fn(|g| self.0[g].max(o.0[g])))
    }
    #[inline(always)]
    fn le(self, o: Sse4) -> u16 {
        self.mask(o, Vec4::cmple)
    }
    #[inline(always)]
    fn lt(self, o: Sse4) -> u16 {
        self.mask(o, Vec4::cmplt)
    }
    #[inline(always)]
    fn gt(self, o: Sse4) -> u16 {
        self.mask(o, Vec4::cmpgt)
    }
    #[inline(always)]
    fn eq(self, o: Sse4) -> u16 {
        self.mask(o, Vec4::cmpeq)
    }
    #[inline(always)]
    fn ne(self, o: Sse4) -> u16 {
        self.mask(o, Vec4::cmpne)
    }
    #[inline(always)]
    fn neg(self) -> Sse4 {
        Sse4([-self.0[0], -self.0[1], -self.0[2], -self.0[3]])
    }
    #[inline(always)]
    fn sqrt(self) -> Sse4 {
        Sse4([
            sqrt4(self.0[0]),
            sqrt4(self.0[1]),
            sqrt4(self.0[2]),
            sqrt4(self.0[3]),
        ])
    }
    #[inline(always)]
    fn copysign(self, sign: Sse4) -> Sse4 {
        let [a, b, c, d] = self.0;
        let [e, f, g, h] = sign.0;
        Sse4([a.copysign(e), b.copysign(f), c.copysign(g), d.copysign(h)])
    }
    #[inline(always)]
    fn select(mask: u16, a: Sse4, b: Sse4) -> Sse4 {
        let group = |g: usize| {
            let m = mask >> (4 * g);
            BVec4A::new(m & 1 != 0, m & 2 != 0, m & 4 != 0, m & 8 != 0)
        };
        Sse4([
            Vec4::select(group(0), a.0[0], b.0[0]),
            Vec4::select(group(1), a.0[1], b.0[1]),
            Vec4::select(group(2), a.0[2], b.0[2]),
            Vec4::select(group(3), a.0[3], b.0[3]),
        ])
    }
}

/// The lanes set in `mask`, lowest first: `for k in each_lane(mask)` visits each `k` whose bit is
/// set.
#[inline(always)]
pub(crate) fn each_lane(mask: impl Into<u32>) -> Lanes {
    Lanes(mask.into())
}

/// The iterator of [`each_lane`].
#[derive(Clone, Copy)]
pub(crate) struct Lanes(u32);

impl Iterator for Lanes {
    type Item = usize;

    // Always inlined: the walks that use it run with AVX-512 enabled, and a call left out of
    // line would be compiled without it.
    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        if self.0 == 0 {
            return None;
        }
        let k = self.0.trailing_zeros() as usize;
        self.0 &= self.0 - 1;
        Some(k)
    }
}

/// The square root of each lane (IEEE, as `f32::sqrt`).
#[inline(always)]
pub(crate) fn sqrt4(v: Vec4) -> Vec4 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE is part of the x86-64 baseline, so the instruction always exists.
        Vec4::from(unsafe { std::arch::x86_64::_mm_sqrt_ps(v.into()) })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        Vec4::new(v.x.sqrt(), v.y.sqrt(), v.z.sqrt(), v.w.sqrt())
    }
}

/// Code generic over the lanes, run by [`run`] with the widest lanes this CPU has (a closure
/// cannot be generic).
pub(crate) trait WithWide {
    /// What the code returns.
    type Output;
    /// The code, for lanes `W`.
    fn with<W: Wide>(self) -> Self::Output;
}

/// Run `f` with AVX-512's lanes where the CPU has AVX-512F, else with [`Sse4`].
#[inline(always)]
pub(crate) fn run<R>(f: impl WithWide<Output = R>) -> R {
    #[cfg(target_arch = "x86_64")]
    if let Some(token) = avx512::Avx512::detect() {
        return token.run(f);
    }
    f.with::<Sse4>()
}

/// The name of the lanes [`run`] uses on this CPU: `"avx512f"` or `"sse2"`.
#[must_use]
pub(crate) fn instruction_set() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    if avx512::Avx512::detect().is_some() {
        return avx512::NAME;
    }
    Sse4::NAME
}

/// AVX-512's sixteen lanes, and the token that proves the CPU has them.
///
/// The lane type is private to this module, so nothing else can make one: the only way in is
/// [`avx512::Avx512::run`], which takes an [`avx512::Avx512`], and the only way to get one of
/// those is [`avx512::Avx512::detect`], which makes it after `is_x86_feature_detected!` found
/// AVX-512F. That is what makes every intrinsic below sound.
#[cfg(target_arch = "x86_64")]
#[rustversion::since(1.89)]
// The intrinsics are stable from Rust 1.89; older compilers get the module below instead.
#[allow(clippy::incompatible_msrv)]
pub(crate) mod avx512 {
    use super::{Wide, WithWide, F16};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    /// The instruction set's name, as [`Wide::NAME`].
    pub(crate) const NAME: &str = "avx512f";

    /// Proof that this CPU has AVX-512F: made only by [`Avx512::detect`].
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx512(());

    impl Avx512 {
        /// The token, if the CPU has AVX-512F.
        #[inline]
        pub(crate) fn detect() -> Option<Avx512> {
            is_x86_feature_detected!("avx512f").then_some(Avx512(()))
        }

        /// Run `f` with this module's lanes, compiled with AVX-512F enabled.
        #[inline(always)]
        pub(crate) fn run<R>(self, f: impl WithWide<Output = R>) -> R {
            /// `f` inlined into a function compiled for AVX-512F.
            ///
            /// # Safety
            /// The CPU must have AVX-512F.
            #[target_feature(enable = "avx512f")]
            unsafe fn enabled<R>(f: impl WithWide<Output = R>) -> R {
                f.with::<Z16>()
            }
            // SAFETY: `self` exists only where `detect` found AVX-512F on this CPU.
            unsafe { enabled(f) }
        }
    }

    /// Sixteen lanes in one 512-bit register. Private: no code outside this module can name
    /// it, so none can make one without going through [`Avx512::run`].
    #[derive(Clone, Copy, Debug)]
    struct Z16(__m512);

    macro_rules! op {
        ($trait:ident, $method:ident, $intrinsic:ident) => {
            impl $trait for Z16 {
                type Output = Z16;
                #[inline(always)]
                fn $method(self, o: Z16) -> Z16 {
                    // SAFETY: a Z16 exists only on a CPU with AVX-512F (see the module).
                    Z16(unsafe { $intrinsic(self.0, o.0) })
                }
            }
        };
    }
    /// A comparison method of [`Wide`] as `vcmpps` with predicate `$p` (ordered: false with
    /// a NaN, as SSE's `cmpps` for the same comparison).
    macro_rules! cmp {
        ($method:ident, $p:ident) => {
            #[inline(always)]
            fn $method(self, o: Z16) -> u16 {
                // SAFETY: a Z16 exists only on a CPU with AVX-512F (see the module).
                unsafe { _mm512_cmp_ps_mask::<$p>(self.0, o.0) }
            }
        };
    }
    op!(Add, add, _mm512_add_ps);
    op!(Sub, sub, _mm512_sub_ps);
    op!(Mul, mul, _mm512_mul_ps);
    op!(Div, div, _mm512_div_ps);

    impl Wide for Z16 {
        const NAME: &'static str = NAME;
        #[inline(always)]
        fn load(v: &F16) -> Z16 {
            // SAFETY: AVX-512F is present (see the module); `F16` is 64 bytes, 64-aligned.
            Z16(unsafe { _mm512_load_ps(v.0.as_ptr()) })
        }
        #[inline(always)]
        fn splat(x: f32) -> Z16 {
            // SAFETY: AVX-512F is present (see the module).
            Z16(unsafe { _mm512_set1_ps(x) })
        }
        #[inline(always)]
        fn store(self) -> F16 {
            let mut out = F16::splat(0.0);
            // SAFETY: AVX-512F is present (see the module); `out` is 64 bytes, 64-aligned.
            unsafe { _mm512_store_ps(out.0.as_mut_ptr(), self.0) };
            out
        }
        #[inline(always)]
        fn min(self, o: Z16) -> Z16 {
            // SAFETY: AVX-512F is present (see the module). `vminps` returns the second
            // operand when either is NaN or both are zeros, as SSE's `minps`.
            Z16(unsafe { _mm512_min_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn max(self, o: Z16) -> Z16 {
            // SAFETY: as `min`.
            Z16(unsafe { _mm512_max_ps(self.0, o.0) })
        }
        cmp!(le, _CMP_LE_OQ);
        cmp!(lt, _CMP_LT_OQ);
        cmp!(gt, _CMP_GT_OQ);
        cmp!(eq, _CMP_EQ_OQ);
        // Unordered: true with a NaN, as `!=` and SSE's `cmpneqps`.
        cmp!(ne, _CMP_NEQ_UQ);
        #[inline(always)]
        fn neg(self) -> Z16 {
            // SAFETY: AVX-512F is present (see the module). The sign bit flipped, in the
            // integer domain (AVX-512F has no float xor).
            Z16(unsafe {
                _mm512_castsi512_ps(_mm512_xor_si512(
                    _mm512_castps_si512(self.0),
                    _mm512_set1_epi32(i32::MIN),
                ))
            })
        }
        #[inline(always)]
        fn sqrt(self) -> Z16 {
            // SAFETY: AVX-512F is present (see the module). IEEE square root.
            Z16(unsafe { _mm512_sqrt_ps(self.0) })
        }
        #[inline(always)]
        fn copysign(self, sign: Z16) -> Z16 {
            // SAFETY: AVX-512F is present (see the module). Magnitude bits of `self`, the
            // sign bit of `sign`.
            Z16(unsafe {
                let bits = _mm512_set1_epi32(i32::MIN);
                _mm512_castsi512_ps(_mm512_or_si512(
                    _mm512_andnot_si512(bits, _mm512_castps_si512(self.0)),
                    _mm512_and_si512(bits, _mm512_castps_si512(sign.0)),
                ))
            })
        }
        #[inline(always)]
        fn select(mask: u16, a: Z16, b: Z16) -> Z16 {
            // SAFETY: AVX-512F is present (see the module). Lanes of `mask` from `a`.
            Z16(unsafe { _mm512_mask_blend_ps(mask, b.0, a.0) })
        }
    }
}

/// Rust before 1.89 has no stable AVX-512 intrinsics: the token is never made, and the
/// packets use [`Sse4`].
#[cfg(target_arch = "x86_64")]
#[rustversion::before(1.89)]
pub(crate) mod avx512 {
    use super::WithWide;

    /// The instruction set's name.
    pub(crate) const NAME: &str = "avx512f";

    /// No value: this compiler cannot build the AVX-512 lanes.
    #[derive(Clone, Copy, Debug)]
    pub(crate) enum Avx512 {}

    impl Avx512 {
        /// Never: this compiler cannot build the AVX-512 lanes.
        #[inline]
        pub(crate) fn detect() -> Option<Avx512> {
            None
        }

        /// Unreachable: there is no token.
        #[inline(always)]
        pub(crate) fn run<R>(self, _: impl WithWide<Output = R>) -> R {
            match self {}
        }
    }
}
