//! The specular exponent `n` of `(R·V)^n` and `(N·H)^n`: how a power is raised, the same way
//! for one point and for a batch.

use crate::lanes::Lane;

/// Exponents up to this are raised by repeated squaring; larger or fractional ones by `powf`.
pub const MAX_SQUARING_EXPONENT: f32 = 4096.0;

/// A specular exponent `n`, sorted by how `x^n` is raised.
///
/// A whole `n` up to [`MAX_SQUARING_EXPONENT`] is raised by repeated squaring: exact for
/// `x^0 = 1` (including `0^0`, as `powf`) and for powers of two of exactly representable
/// values, and within about `n` units in the last place of `powf` otherwise (each squaring
/// rounds once). Every other `n` goes through `powf`.
///
/// ```
/// use illum_shading::Exponent;
/// assert_eq!(Exponent::of(10.0), Exponent::Whole(10));
/// assert_eq!(Exponent::of(2.5), Exponent::Real(2.5));
/// // 0.5³ = 0.125 exactly: 0.5 · 0.5² by two products, both exact.
/// assert_eq!(Exponent::of(3.0).raise(0.5f32), 0.125);
/// // The README's pixel: 0.796935^10 = 0.10333.
/// assert!((Exponent::of(10.0).raise(0.796935f32) - 0.10333).abs() < 1e-5);
/// // n = 0: x^0 = 1, also for x = 0.
/// assert_eq!(Exponent::of(0.0).raise(0.0f32), 1.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exponent {
    /// A whole number up to [`MAX_SQUARING_EXPONENT`]: repeated squaring.
    Whole(u32),
    /// Anything else: `powf`.
    Real(f32),
}

impl Exponent {
    /// How `n` is raised.
    #[must_use]
    #[inline]
    pub fn of(n: f32) -> Exponent {
        if n.fract() == 0.0 && (0.0..=MAX_SQUARING_EXPONENT).contains(&n) {
            Exponent::Whole(n as u32)
        } else {
            Exponent::Real(n)
        }
    }

    /// `x^n` in every lane, for `x ≥ 0`.
    #[must_use]
    #[inline(always)]
    pub fn raise<S: Lane>(self, x: S) -> S {
        match self {
            Exponent::Whole(bits) => pow_whole(x, bits),
            Exponent::Real(n) => x.map(|x| x.powf(n)),
        }
    }
}

/// An exponent for every lane of `S`: one for all (an [`Exponent`], or an `f32` classified on
/// the spot), or, inside the batched kernel, one per lane.
pub trait Raise<S: Lane> {
    /// `x^n` lane by lane.
    fn raise(&self, x: S) -> S;
}

impl<S: Lane> Raise<S> for Exponent {
    #[inline(always)]
    fn raise(&self, x: S) -> S {
        Exponent::raise(*self, x)
    }
}

impl Raise<f32> for f32 {
    #[inline(always)]
    fn raise(&self, x: f32) -> f32 {
        Exponent::of(*self).raise(x)
    }
}

/// `x^bits` by repeated squaring: the result takes the power `x^(2^k)` for each bit `k` of
/// `bits` that is set, lowest first, and each power is the square of the one before. Unrolled:
/// each step's branch goes the same way for a whole batch, which the branch predictor learns,
/// where a loop's exit it mispredicts once per call.
#[inline(always)]
fn pow_whole<S: Lane>(x: S, bits: u32) -> S {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Repeated squaring, written as the loop the definition states, against the unrolled form.
    #[test]
    fn unrolled_squaring_equals_the_loop() {
        for bits in [0u32, 1, 2, 3, 7, 10, 27, 32, 200, 1000, 4095, 4096] {
            for x in [0.0f32, 0.3, 0.796_935, 0.999, 1.0] {
                let (mut r, mut p, mut b) = (1.0f32, x, bits);
                while b != 0 {
                    if b & 1 != 0 {
                        r *= p;
                    }
                    b >>= 1;
                    if b != 0 {
                        p *= p;
                    }
                }
                assert_eq!(pow_whole(x, bits).to_bits(), r.to_bits(), "{x}^{bits}");
                // And within n ulps of powf.
                let want = x.powf(bits as f32);
                assert!(
                    (r - want).abs() <= want * 1.2e-7 * (bits.max(1) as f32),
                    "{x}^{bits}"
                );
            }
        }
    }
}
