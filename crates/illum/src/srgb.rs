//! The sRGB curve (IEC 61966-2-1), both ways: the film encodes linear light with it and colour
//! textures are decoded with it. A leaf: imports nothing of the crate.
//! [`film`](crate::film) re-exports both functions, where they were first.

/// The sRGB transfer function (IEC 61966-2-1): `12.92 c` for `c ≤ 0.0031308`, else
/// `1.055 c^(1/2.4) − 0.055`, not clamped (above 1 it keeps rising).
///
/// ```
/// use illum::srgb::srgb_transfer;
/// assert!((srgb_transfer(0.001) - 0.01292).abs() < 1e-7);
/// assert!((srgb_transfer(0.5) - 0.735_357).abs() < 1e-6);
/// assert!((srgb_transfer(1.0) - 1.0).abs() < 1e-6);
/// ```
#[must_use]
#[inline]
pub fn srgb_transfer(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse of [`srgb_transfer`] on [0, 1]: `e/12.92` for `e ≤ 0.04045`, else
/// `((e + 0.055)/1.055)^2.4`: a byte of an sRGB image back to linear light.
///
/// ```
/// use illum::srgb::{srgb_decode, srgb_transfer};
/// assert!((srgb_decode(srgb_transfer(0.2)) - 0.2).abs() < 1e-6);
/// assert!((srgb_decode(188.0 / 255.0) - 0.5029).abs() < 1e-4);
/// ```
#[must_use]
#[inline]
pub fn srgb_decode(e: f32) -> f32 {
    if e <= 0.040_45 {
        e / 12.92
    } else {
        ((e + 0.055) / 1.055).powf(2.4)
    }
}
