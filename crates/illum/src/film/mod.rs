//! The film: a linear floating-point image, and its encodings.

mod apng;
mod atomic;
mod exr;
mod merge;
mod png;
mod region;
mod stale;

pub use crate::srgb::{srgb_decode, srgb_transfer};
pub use apng::ApngWriter;
pub use atomic::{write_atomically, write_output};
pub use exr::encode_exr;
pub use merge::{
    fnv1a64, merge_files, merge_parts, read_part, scene_hash, sidecar_path, MergeError, Part,
    PartInfo, SIDECAR_FORMAT,
};
pub(crate) use png::FastRows;
pub use png::{encode_png, encode_rgb8, Compression, PngError};
pub use region::Region;

use crate::scene::Encoding;
use glam::Vec3A;

/// A linear RGB image, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` colours, row-major.
    pub pixels: Vec<Vec3A>,
}

impl Film {
    /// A black film.
    #[must_use]
    pub fn new(width: u32, height: u32) -> Film {
        Film {
            width,
            height,
            pixels: zeroed(width as usize * height as usize),
        }
    }

    /// The colour at column `x`, row `y`.
    #[must_use]
    pub fn get(&self, x: u32, y: u32) -> Vec3A {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// The 8-bit RGB bytes of the image, row-major: [`encode_channel`] of every channel. Large
    /// images are converted in parallel, in runs of [`RGB8_RUN`] pixels.
    #[must_use]
    pub fn to_rgb8(&self, encoding: Encoding) -> Vec<u8> {
        use rayon::prelude::*;
        let mut out = vec![0; self.pixels.len() * 3];
        out.par_chunks_mut(3 * RGB8_RUN)
            .zip(self.pixels.par_chunks(RGB8_RUN))
            .for_each(|(out, pixels)| rgb8_into(pixels, out, encoding));
        out
    }
}

/// [`encode_channel`] of every channel of `pixels` into `out` as RGBA, four bytes a pixel
/// with alpha 255 (a canvas's `ImageData`): the bytes of [`Film::to_rgb8`] with an alpha.
///
/// # Panics
/// If `out` is not four bytes per pixel.
pub fn rgba8_into(pixels: &[Vec3A], out: &mut [u8], encoding: Encoding) {
    assert_eq!(out.len(), pixels.len() * 4, "four bytes per pixel");
    const RUN: usize = 1024;
    let mut rgb = [0u8; 3 * RUN];
    for (pixels, out) in pixels.chunks(RUN).zip(out.chunks_mut(4 * RUN)) {
        let rgb = &mut rgb[..3 * pixels.len()];
        rgb8_into(pixels, rgb, encoding);
        for (px, c) in out.chunks_exact_mut(4).zip(rgb.chunks_exact(3)) {
            px[..3].copy_from_slice(c);
            px[3] = 255;
        }
    }
}

/// [`encode_channel`] of every channel of `pixels` into `out` (three bytes a pixel): the
/// conversion [`Film::to_rgb8`] makes, for a part of an image (a renderer's band of rows).
///
/// # Panics
/// If `out` is not three bytes per pixel.
pub(crate) fn rgb8_into(pixels: &[Vec3A], out: &mut [u8], encoding: Encoding) {
    assert_eq!(out.len(), pixels.len() * 3, "three bytes per pixel");
    match encoding {
        Encoding::Linear => linear_rgb8_into(pixels, out),
        Encoding::Srgb => {
            for (o, p) in out.chunks_exact_mut(3).zip(pixels) {
                o[0] = encode_channel(p.x, encoding);
                o[1] = encode_channel(p.y, encoding);
                o[2] = encode_channel(p.z, encoding);
            }
        }
    }
}

/// Pixels per parallel run of [`Film::to_rgb8`] (a 1080p image is 32 runs).
pub const RGB8_RUN: usize = 1 << 16;

/// `n` zero colours, from zeroed memory: the allocator hands out fresh pages already zero, so a
/// large film costs no pass of stores before the render (which then touches its pages from all
/// threads at once) — `vec![Vec3A::ZERO; n]` stores every pixel on one thread first.
fn zeroed(n: usize) -> Vec<Vec3A> {
    if n == 0 {
        return Vec::new();
    }
    let layout = std::alloc::Layout::array::<Vec3A>(n).expect("a film fits in memory");
    // SAFETY: the layout has a non-zero size (n > 0, Vec3A is 16 bytes); all-zero bytes are a
    // valid Vec3A (0.0, 0.0, 0.0 and a zero padding lane); the pointer comes from the global
    // allocator with exactly the layout Vec<Vec3A> uses for capacity n, so the Vec may own and
    // free it.
    unsafe {
        let ptr = std::alloc::alloc_zeroed(layout).cast::<Vec3A>();
        if ptr.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(ptr, n, n)
    }
}

/// The instructions [`linear_rgb8_into`] runs on this CPU: `"avx2"` (eight pixels a step)
/// where detected, `"sse2"` (four) on other x86-64, `"scalar"` elsewhere.
pub(crate) fn rgb8_instruction_set() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            "avx2"
        } else {
            "sse2"
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        "scalar"
    }
}

/// `Linear` bytes of `pixels`: [`linear_byte`] of each channel. On x86-64 in SIMD: eight
/// pixels a step in AVX2 where the CPU has it, then four a step in SSE2 (which every x86-64
/// has), the same steps on a pixel's four lanes at once, packed to bytes, the pad lane dropped;
/// the last pixels one by one.
fn linear_rgb8_into(pixels: &[Vec3A], out: &mut [u8]) {
    #[cfg(target_arch = "x86_64")]
    let avx2 = std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = false;
    linear_rgb8_with(pixels, out, avx2);
}

/// [`linear_rgb8_into`], with the AVX2 steps or without (the tests take both).
fn linear_rgb8_with(pixels: &[Vec3A], out: &mut [u8], avx2: bool) {
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    {
        if avx2 {
            // SAFETY: the caller found AVX2 on this CPU.
            done = unsafe { linear_rgb8_avx2(pixels, out) };
        }
        // SAFETY: SSE2 is part of x86-64: every CPU that runs this build has it.
        done += unsafe { linear_rgb8_sse2(&pixels[done..], &mut out[3 * done..]) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = avx2;
    for (o, p) in out[3 * done..].chunks_exact_mut(3).zip(&pixels[done..]) {
        o[0] = linear_byte(p.x);
        o[1] = linear_byte(p.y);
        o[2] = linear_byte(p.z);
    }
}

/// Groups of eight pixels of [`linear_rgb8_into`] in AVX2, two pixels a register; returns how
/// many pixels it did. Each group's 24 bytes go out as two 16-byte stores at 0 and 12, the
/// second overwriting the first's 4 spare bytes and leaving 4 of its own for the next group to
/// overwrite, so a group runs only where 4 bytes follow its own (the last is left to SSE2).
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn linear_rgb8_avx2(pixels: &[Vec3A], out: &mut [u8]) -> usize {
    use std::arch::x86_64::{
        __m256, __m256i, _mm256_add_ps, _mm256_and_si256, _mm256_castps_si256,
        _mm256_castsi256_si128, _mm256_cmp_ps, _mm256_extracti128_si256, _mm256_max_ps,
        _mm256_min_ps, _mm256_mul_ps, _mm256_packs_epi32, _mm256_packus_epi16,
        _mm256_permutevar8x32_epi32, _mm256_set1_epi32, _mm256_set1_ps, _mm256_set_m128,
        _mm256_setr_epi32, _mm256_setr_epi8, _mm256_setzero_ps, _mm256_shuffle_epi8,
        _mm256_sub_epi32, _mm256_sub_ps, _mm_storeu_si128, _CMP_EQ_OQ,
    };
    // As `linear_rgb8_sse2`'s `bytes`, on two pixels.
    #[target_feature(enable = "avx2")]
    fn bytes(p: __m256) -> __m256i {
        let c = _mm256_min_ps(_mm256_max_ps(p, _mm256_setzero_ps()), _mm256_set1_ps(1.0));
        let x = _mm256_mul_ps(c, _mm256_set1_ps(255.0));
        let z = _mm256_add_ps(x, _mm256_set1_ps(TWO_23));
        let t = _mm256_sub_ps(z, _mm256_set1_ps(TWO_23));
        let tie = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_EQ_OQ>(
            _mm256_sub_ps(x, t),
            _mm256_set1_ps(0.5),
        ));
        _mm256_sub_epi32(
            _mm256_and_si256(_mm256_castps_si256(z), _mm256_set1_epi32(0xff)),
            tie,
        )
    }
    let groups = if out.len() >= 4 {
        ((out.len() - 4) / 24).min(pixels.len() / 8)
    } else {
        0
    };
    // After the packs, the low half holds pixels 0 2 4 6 and the high half 1 3 5 7 (four
    // bytes each): put them in order, then drop each pixel's pad byte within each half.
    let order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
    #[rustfmt::skip]
    let squeeze = _mm256_setr_epi8(
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 14, -1, -1, -1, -1,
    );
    for g in 0..groups {
        let p = &pixels[8 * g..8 * g + 8];
        let pair = |k: usize| bytes(_mm256_set_m128(p[k + 1].into(), p[k].into()));
        let packed = _mm256_packus_epi16(
            _mm256_packs_epi32(pair(0), pair(2)),
            _mm256_packs_epi32(pair(4), pair(6)),
        );
        let rgb = _mm256_shuffle_epi8(_mm256_permutevar8x32_epi32(packed, order), squeeze);
        let dst = &mut out[24 * g..24 * g + 28];
        // SAFETY: both 16-byte stores are inside `dst` (at 0 and 12 of its 28 bytes).
        unsafe {
            _mm_storeu_si128(dst.as_mut_ptr().cast(), _mm256_castsi256_si128(rgb));
            _mm_storeu_si128(
                dst.as_mut_ptr().add(12).cast(),
                _mm256_extracti128_si256::<1>(rgb),
            );
        }
    }
    8 * groups
}

/// The whole groups of four pixels of [`linear_rgb8_into`]; returns how many pixels it did.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "sse2")]
fn linear_rgb8_sse2(pixels: &[Vec3A], out: &mut [u8]) -> usize {
    use std::arch::x86_64::{
        __m128i, _mm_add_ps, _mm_and_si128, _mm_castps_si128, _mm_cmpeq_ps, _mm_cvtsi128_si32,
        _mm_max_ps, _mm_min_ps, _mm_mul_ps, _mm_packs_epi32, _mm_packus_epi16, _mm_set1_epi32,
        _mm_set1_ps, _mm_setzero_ps, _mm_srli_si128, _mm_sub_epi32, _mm_sub_ps,
    };
    // `unit_to_byte(min(max(c, 0), 1))` on all lanes: max first, whose NaN operand yields the
    // second (0), as `f32::max` does; the tie mask is −1, so subtracting it adds one.
    #[target_feature(enable = "sse2")]
    fn bytes(p: Vec3A) -> __m128i {
        let c = _mm_min_ps(_mm_max_ps(p.into(), _mm_setzero_ps()), _mm_set1_ps(1.0));
        let x = _mm_mul_ps(c, _mm_set1_ps(255.0));
        let z = _mm_add_ps(x, _mm_set1_ps(TWO_23));
        let t = _mm_sub_ps(z, _mm_set1_ps(TWO_23));
        let tie = _mm_castps_si128(_mm_cmpeq_ps(_mm_sub_ps(x, t), _mm_set1_ps(0.5)));
        _mm_sub_epi32(
            _mm_and_si128(_mm_castps_si128(z), _mm_set1_epi32(0xff)),
            tie,
        )
    }
    for (o, p) in out.chunks_exact_mut(12).zip(pixels.chunks_exact(4)) {
        // Sixteen bytes, r g b pad four times (every value is in 0..=255, which the
        // saturating packs keep).
        let packed = _mm_packus_epi16(
            _mm_packs_epi32(bytes(p[0]), bytes(p[1])),
            _mm_packs_epi32(bytes(p[2]), bytes(p[3])),
        );
        let words = [
            _mm_cvtsi128_si32(packed),
            _mm_cvtsi128_si32(_mm_srli_si128::<4>(packed)),
            _mm_cvtsi128_si32(_mm_srli_si128::<8>(packed)),
            _mm_cvtsi128_si32(_mm_srli_si128::<12>(packed)),
        ];
        for (k, w) in words.iter().enumerate() {
            o[3 * k..3 * k + 3].copy_from_slice(&w.to_le_bytes()[..3]);
        }
    }
    pixels.len() / 4 * 4
}

/// 2²³: from there up, `f32`s are the integers.
const TWO_23: f32 = 8_388_608.0;

/// `round(255 · c)`, half away from zero, for `c` in [0, 1] (or a little above, as the sRGB
/// curve may give).
///
/// `f32::round` is a libm call on baseline x86-64 (no SSE4.1), about 5 ns a channel, and a
/// saturating `as` cast compiles to compares and branches. Instead, with `x = 255 c` in [0, 256): the
/// sum `z = x + 2²³` rounds to an integer, ties to even, exactly, so `t = z − 2²³` is
/// round-half-even of `x` and the low byte of `z`'s bits is `t`. That differs from rounding
/// half away from zero only at a tie above an even `t` (`x = t + ½`; `x − t` is exact), where
/// we add one. All of it is branch-free and vectorizes. The tests compare it with `f32::round`
/// over ties, thresholds and a dense sweep of [0, 1]; an ignored one takes every float there.
#[inline]
fn unit_to_byte(c: f32) -> u8 {
    let x = 255.0 * c;
    let z = x + TWO_23;
    let t = z - TWO_23;
    // The low 8 bits of z = 2²³ + t are t (t ≤ 255 for every c below 255.5/255 = 1.00196).
    (z.to_bits() as u8).wrapping_add(u8::from(x - t == 0.5))
}

/// [`encode_channel`] for `Linear`, branch-free: `max` and `min` take NaN to 0 as `f32::max`
/// returns the operand that is not NaN.
#[inline]
#[allow(
    clippy::manual_clamp,
    reason = "clamp keeps NaN; max and min make it 0"
)]
fn linear_byte(i: f32) -> u8 {
    unit_to_byte(i.max(0.0).min(1.0))
}

/// One channel to a byte: `round(255 · clamp(I, 0, 1))`, half away from zero, after the sRGB
/// transfer function when asked. NaN becomes 0.
///
/// ```
/// use illum::film::encode_channel;
/// use illum::Encoding;
/// assert_eq!(encode_channel(0.5, Encoding::Linear), 128);  // 127.5 rounds up
/// assert_eq!(encode_channel(1.7, Encoding::Linear), 255);
/// assert_eq!(encode_channel(-0.2, Encoding::Linear), 0);
/// assert_eq!(encode_channel(0.5, Encoding::Srgb), 188);    // 1.055·0.5^(1/2.4) − 0.055 = 0.7354
/// ```
#[must_use]
#[inline]
pub fn encode_channel(i: f32, encoding: Encoding) -> u8 {
    match encoding {
        Encoding::Linear => linear_byte(i),
        Encoding::Srgb => {
            let c = if i.is_nan() { 0.0 } else { i.clamp(0.0, 1.0) };
            unit_to_byte(srgb_transfer(c))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    /// `encode_channel` as it was written before the fast path: `f32::round`.
    fn reference(i: f32, encoding: Encoding) -> u8 {
        let c = if i.is_nan() { 0.0 } else { i.clamp(0.0, 1.0) };
        let c = match encoding {
            Encoding::Linear => c,
            Encoding::Srgb => {
                if c <= 0.003_130_8 {
                    12.92 * c
                } else {
                    1.055 * c.powf(1.0 / 2.4) - 0.055
                }
            }
        };
        (255.0 * c).round() as u8
    }

    /// The floats that matter beyond [0, 1]: NaNs, infinities, negatives, zeros, > 1.
    fn specials() -> Vec<f32> {
        let mut v = vec![
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7f80_0001),
            f32::from_bits(0xffc0_1234),
            f32::INFINITY,
            f32::NEG_INFINITY,
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::from_bits(1),
            -f32::from_bits(1),
            f32::MAX,
            f32::MIN,
            -1.0,
            -0.5,
            1.0,
            1.0 + f32::EPSILON,
            1.7,
            255.0,
            1e30,
        ];
        // Ties (k + ½)/255 and the thresholds of every byte, with 4096 floats either side.
        for k in 0..=255u32 {
            for centre in [(k as f32 + 0.5) / 255.0, k as f32 / 255.0] {
                let b = centre.to_bits();
                v.extend((b.saturating_sub(4096)..=b + 4096).map(f32::from_bits));
            }
        }
        v
    }

    fn check(values: impl ParallelIterator<Item = f32>) {
        let bad = values
            .flat_map_iter(|i| {
                [Encoding::Linear, Encoding::Srgb]
                    .into_iter()
                    .filter(move |&e| encode_channel(i, e) != reference(i, e))
                    .map(move |e| (i, e))
            })
            .take_any(10)
            .collect::<Vec<_>>();
        assert!(
            bad.is_empty(),
            "fast encode differs from f32::round at {:?}",
            bad.iter()
                .map(|&(i, e)| (i, i.to_bits(), e, encode_channel(i, e), reference(i, e)))
                .collect::<Vec<_>>()
        );
    }

    #[test]
    fn fast_byte_equals_round_at_ties_thresholds_and_specials() {
        check(specials().into_par_iter());
    }

    #[test]
    fn fast_byte_equals_round_on_a_dense_sweep_of_the_unit_interval() {
        // Every 61st float in [0, 1] (17 million), and the same sweep negated.
        let one = 1.0f32.to_bits();
        check(
            (0..=one / 61)
                .into_par_iter()
                .flat_map_iter(|k| [f32::from_bits(k * 61), -f32::from_bits(k * 61)]),
        );
    }

    #[test]
    #[ignore = "every float in [0, 1] (1.07 billion), both encodings: 41 s on 2 cores"]
    fn fast_byte_equals_round_on_every_float_of_the_unit_interval() {
        check((0..=1.0f32.to_bits()).into_par_iter().map(f32::from_bits));
    }

    #[test]
    fn to_rgb8_is_encode_channel_of_every_channel() {
        let values = specials();
        let pixels: Vec<Vec3A> = values
            .chunks_exact(3)
            .map(|c| Vec3A::new(c[0], c[1], c[2]))
            .collect();
        let film = Film {
            width: pixels.len() as u32,
            height: 1,
            pixels,
        };
        for encoding in [Encoding::Linear, Encoding::Srgb] {
            let expected: Vec<u8> = film
                .pixels
                .iter()
                .flat_map(|p| p.to_array().map(|c| reference(c, encoding)))
                .collect();
            assert_eq!(film.to_rgb8(encoding), expected, "{encoding:?}");
        }
    }

    /// The eight-pixel AVX2 path, the four-pixel SSE2 path and the scalar tail against `f32::round`, on every special
    /// value, tie and threshold and a sweep of [0, 1.01] (every 4,099th float), with the values
    /// shifted through each of the four positions of a group; the pad lane holds NaN, ∞ or
    /// junk, which must not leak into the bytes.
    #[test]
    fn linear_bytes_in_groups_of_four_equal_round() {
        let mut values = specials();
        let top = 1.01f32.to_bits();
        values.extend((0..=top / 4099).map(|k| f32::from_bits(k * 4099)));
        let pads = [f32::NAN, f32::INFINITY, -3.0, 1e30];
        for shift in 0..4 {
            let v = &values[shift..];
            let pixels: Vec<Vec3A> = v
                .chunks_exact(3)
                .enumerate()
                .map(|(i, c)| {
                    let p = glam::Vec4::new(c[0], c[1], c[2], pads[i % 4]);
                    Vec3A::from_vec4(p)
                })
                .collect();
            let expected: Vec<u8> = v[..pixels.len() * 3]
                .iter()
                .map(|&c| reference(c, Encoding::Linear))
                .collect();
            let mut out = vec![7u8; pixels.len() * 3];
            rgb8_into(&pixels, &mut out, Encoding::Linear);
            assert!(out == expected, "shift {shift}");
            // Each SIMD path on its own, and short runs (no whole AVX2 group, one, a tail).
            #[cfg(target_arch = "x86_64")]
            let avx2 = [false, std::arch::is_x86_feature_detected!("avx2")];
            #[cfg(not(target_arch = "x86_64"))]
            let avx2 = [false];
            for with in avx2 {
                for len in [pixels.len(), 1, 3, 4, 7, 8, 9, 11, 16, 17, 27] {
                    let mut out = vec![7u8; len * 3];
                    linear_rgb8_with(&pixels[..len], &mut out, with);
                    assert!(
                        out == expected[..len * 3],
                        "shift {shift}, avx2 {with}, {len} pixels"
                    );
                }
            }
        }
    }

    /// Across the parallel runs: a film of 2.5 runs of distinct values, each pixel's bytes
    /// where the reference puts them.
    #[test]
    fn to_rgb8_keeps_every_pixel_in_place_across_runs() {
        let n = RGB8_RUN * 5 / 2;
        let film = Film {
            width: n as u32,
            height: 1,
            pixels: (0..n)
                .map(|i| {
                    Vec3A::new(
                        (i % 256) as f32 / 255.0,
                        (i / 256 % 256) as f32 / 255.0,
                        0.5,
                    )
                })
                .collect(),
        };
        let bytes = film.to_rgb8(Encoding::Linear);
        assert_eq!(bytes.len(), 3 * n);
        for i in [
            0,
            1,
            RGB8_RUN - 1,
            RGB8_RUN,
            RGB8_RUN + 1,
            2 * RGB8_RUN,
            n - 1,
        ] {
            assert_eq!(
                bytes[3 * i..3 * i + 3],
                [(i % 256) as u8, (i / 256 % 256) as u8, 128],
                "pixel {i}"
            );
        }
    }

    #[test]
    fn a_new_film_is_black() {
        let film = Film::new(1920, 3);
        assert_eq!(film.pixels.len(), 1920 * 3);
        assert!(film.pixels.iter().all(|&p| p == Vec3A::ZERO));
        assert!(Film::new(0, 7).pixels.is_empty());
        assert_eq!(Film::new(2, 2).get(1, 1), Vec3A::ZERO);
    }
}
