//! `illum`: scenes, geometry, a ray caster and film for the classic local-illumination models.
//!
//! The models themselves live in [`illum_shading`]; this crate finds what each pixel sees and
//! calls [`illum_shading::shade`] there. The pipeline runs one way:
//!
//! ```text
//! scene file (TOML) ──parse──▶ raw ──validate──▶ Scene ──render──▶ Film ──encode──▶ PNG
//! ```
//!
//! ```
//! use illum::{render, Scene};
//! let film = render(&Scene::phong_grid());
//! // Pixel (480, 270) sees the middle sphere (k_s = 0.25, n = 10) at P = (0.0074, −0.0074, 0.99995):
//! // N = P, V = (0, 0, 1), L = normalize((−20, 20, 40) − P) → N·L = 0.80322, R·V = 0.79694,
//! // I = 0.1 + 0.45·0.80322 + 0.25·0.79694^10 = 0.48728.
//! let c = film.get(480, 270);
//! assert!((c.x - 0.48728).abs() < 1e-5, "{c}");
//! ```
#![deny(missing_docs)]

pub mod camera;
mod control;
pub mod film;
pub mod geometry;
pub mod gl;
pub mod integrator;
pub mod limits;
pub mod memory;
pub mod mesh;
pub mod raster;

mod raycast;
pub mod render;
pub mod scene;
pub mod srgb;
pub mod teach;
#[cfg(test)]
mod test_rng;
pub mod texture;
pub mod visibility;

pub use teach::{explain, figures};
pub use visibility::Hit;

pub use film::Film;
pub use limits::Limits;
pub use render::{render, render_png, render_with, RenderOptions};
pub use scene::{Encoding, Scene, SceneError};

/// The README's Rust examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;
