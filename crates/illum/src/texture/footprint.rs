//! The level of detail of a texture look-up: the one function both backends use.
//!
//! A sample's footprint comes from its ray cone (Akenine-Möller et al., "Texture Level of
//! Detail Strategies for Real-Time Ray Tracing", Ray Tracing Gems, 2019, ch. 20): a camera
//! sample's cone starts with width `w₀` (orthographic: the sample's size) and spreads by the
//! angle `γ` per unit of distance (perspective: the sample's angle, 2·tan(fov_y/2)/(height·N)
//! for N × N samples per pixel), so at distance `t` it is `w = w₀ + γ t` wide, and a
//! reflected or refracted ray carries its cone on (curvature ignored: mirrors count as flat).
//! The rasterizer hands the integrator the same rays and hits, so it gets the same footprint.
//!
//! On a surface met at angle θ the cone covers `w/|cos θ|` along the slope. With `ρ` the
//! texture-space area per unit of surface area (a triangle's uv area over its world area; a
//! plane's 1; the sphere's at that latitude) and a `W × H` texture scaled by `-s (sᵤ, sᵥ)`,
//! one unit of surface holds `W H |sᵤ sᵥ| ρ` texels, and the level of detail is
//!
//! ```text
//! λ = log₂( (w/|cos θ|) · √(W H |sᵤ sᵥ| ρ) )
//! ```
//!
//! the level whose texels are as wide as the footprint: λ ≤ 0 magnifies (bilinear on the full
//! size), λ = k picks level k, whose texels are 2ᵏ of the full size's.

use super::TextureMap;

/// The ray cone of a camera sample: the width at its origin and its spread per unit of distance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cone {
    /// Width at the origin, world units.
    pub width: f32,
    /// Growth of the width per unit of distance (the spread angle, radians).
    pub spread: f32,
}

impl Cone {
    /// The width at distance `t` along the ray: `w₀ + γ t`.
    ///
    /// ```
    /// # use illum::texture::footprint::Cone;
    /// let c = Cone { width: 0.0, spread: 0.01 };
    /// assert_eq!(c.at(50.0), 0.5);
    /// ```
    #[must_use]
    #[inline]
    pub fn at(&self, t: f32) -> f32 {
        self.width + self.spread * t
    }
}

/// The footprint of a cone of width `width` meeting a surface whose unit normal `n` makes
/// `cos θ = |n · dir|` with the ray: `width / |cos θ|`, with |cos θ| at least 1/256 (a ray
/// grazing at 89.8° counts as 89.78°, so the footprint stays finite).
///
/// ```
/// # use illum::texture::footprint::on_surface;
/// assert_eq!(on_surface(0.5, 1.0), 0.5);
/// assert_eq!(on_surface(0.5, -0.5), 1.0);
/// ```
#[must_use]
#[inline]
pub fn on_surface(width: f32, cos_theta: f32) -> f32 {
    width / cos_theta.abs().max(1.0 / 256.0)
}

/// λ for a look-up of `map` with footprint `footprint` (world units, [`on_surface`]) on a
/// surface with texture-space area `density` per unit area: `log₂(footprint · √(W H |sᵤ
/// sᵥ| ρ))`. `-∞` for a zero footprint (magnified).
///
/// A 256 × 256 texture over a plane (ρ = 1, one repeat per unit) seen with a footprint of
/// 1/64 unit has 256 texels per unit, 4 to the footprint: λ = log₂ 4 = 2.
///
/// ```
/// use illum::texture::{footprint::lod, MapOptions, Texture, TextureMap};
/// use glam::Vec4;
/// use std::sync::Arc;
/// let t = Texture::from_linear(256, 256, vec![Vec4::ONE; 256 * 256], false, "t");
/// let map = TextureMap { texture: Arc::new(t), options: MapOptions::default() };
/// assert_eq!(lod(1.0 / 64.0, 1.0, &map), 2.0);
/// ```
#[must_use]
#[inline]
pub fn lod(footprint: f32, density: f32, map: &TextureMap) -> f32 {
    let (w, h) = map.texture.size();
    let s = map.options.scale;
    let texels = w as f32 * h as f32 * (s.x * s.y).abs() * density;
    (footprint * texels.sqrt()).log2()
}
