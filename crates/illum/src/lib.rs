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
//! let mut scene = Scene::phong_grid();
//! scene.image.width = 96;
//! scene.image.height = 54;
//! let film = render(&scene);
//! // The centre pixel sees the middle sphere (k_s = 0.25, n = 10) near its centre.
//! let c = film.get(48, 27);
//! assert!(c.x > 0.5 && c.x < 1.0);
//! ```
#![deny(missing_docs)]

pub mod camera;
pub mod film;
pub mod geometry;
pub mod render;
pub mod scene;

pub use film::Film;
pub use render::{render, render_with, RenderOptions};
pub use scene::{Encoding, Scene, SceneError};
