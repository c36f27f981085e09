//! The classic *local illumination* models, exact to the formula.
//!
//! This crate is the shading core of `illum`: ambient light, Lambert's diffuse law, Phong's
//! `(R·V)^n` and Blinn's `(N·H)^n` specular terms, the distance attenuation forms, coloured
//! lights and materials, depth cueing and OpenGL fog, and the optics of reflection and of
//! refraction by Snell's law. It has no I/O, no geometry and no threads; it depends on
//! [`glam`] only, so a program can embed it and call [`shade`] on its own points.
//!
//! # Conventions
//!
//! All vectors are unit vectors pointing *away* from the shaded point:
//!
//! * `n` — the surface normal, on the side being lit;
//! * `l` — towards the light (`L` in the lecture);
//! * `v` — towards the viewer (`V`);
//! * `r = 2n(n·l) − l` — the mirror direction of `l` ([`reflect`]);
//! * `h = (l + v)/|l + v|` — the halfway vector ([`halfway`]).
//!
//! Colours are linear RGB in a [`Vec3A`] (x = R, y = G, z = B), never clamped here: clamping
//! belongs to the film. Distances are in world units; angles are in degrees at the edges
//! (constructors) and cosines inside.
//!
//! # The lighting equation
//!
//! Per colour channel λ, with `S` the specular factor of the chosen [`Model`]:
//!
//! ```text
//! I_λ = E_λ + k_aλ I_aλ O_dλ
//!     + Σ_lights f_att · spot · [ k_aλ I_a,lλ O_dλ + I_pλ ( k_dλ O_dλ max(N·L, 0) + k_sλ O_sλ S ) ]
//! S = max(R·V, 0)^n  (Phong)   or   max(N·H, 0)^n  (Blinn-Phong),    S = 0 where N·L ≤ 0
//! ```
//!
//! # Example
//!
//! The lecture's Phong figure, one sphere point lit head-on (`N = L = V`), `k_a = 0.1`,
//! `k_d = 0.45`, `k_s = 0.5`, `I_a = I_p = 1`: `0.1 + 0.45 + 0.5 = 1.05`.
//!
//! ```
//! use illum_shading::{shade, Light, Material, Model, Settings, SurfacePoint};
//! use glam::Vec3A;
//!
//! let material = Material::lecture(0.1, 0.45, 0.5, 27.0, Vec3A::ONE);
//! let light = Light::point(Vec3A::new(0.0, 0.0, 10.0), Vec3A::ONE);
//! let point = SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Z);
//! let settings = Settings::new(Model::Phong, Vec3A::ONE);
//! let shaded = shade(&settings, &material, &[light], &point, |_, _| 1.0);
//! assert!((shaded.color().x - 1.05).abs() < 1e-6);
//! ```
#![deny(missing_docs)]

mod ambient;
mod attenuation;
mod batch;
mod blinn_phong;
mod depth_cue;
mod exponent;
mod fog;
mod lambert;
mod lanes;
mod light;
mod material;
mod model;
mod optics;
mod phong;
mod viewer;

pub use ambient::ambient;
pub use attenuation::{Attenuation, MIN_DENOMINATOR};
pub use batch::{
    kernel_instruction_set, shade_batch, shade_batch_fog, shade_batch_portable,
    shade_batch_recorded, NoRecord, PointBatch, Record, Unshadowed, Visibility, LANES,
};
pub use blinn_phong::{blinn_phong, halfway, n_dot_h};
pub use depth_cue::{fade, DepthCue};
pub use exponent::{Exponent, Raise, MAX_SQUARING_EXPONENT};
pub use fog::{Fog, FogMode};
pub use glam::Vec3A;
pub use lambert::lambert;
pub use lanes::{dot, splat3, Lane, Lanes3};
pub use light::{Light, LightKind, LightSample, Spot};
pub use material::Material;
pub use model::{
    shade, shade_each, LightTerms, Model, Settings, Shade, SpecularWeight, SurfacePoint,
    GL_MAX_EXPONENT,
};
pub use optics::{reflect, reflect_dir, refract, schlick, schlick_f0};
pub use phong::{phong, r_dot_v};
pub use viewer::Viewer;
