//! OpenGL fixed-function lighting, case by case: the engine behind `illum shade`.
//!
//! A *case* is a complete GL lighting state in eye space — `glLightModel`, `glMaterial` for the
//! front and back faces, up to eight `glLight`s, `glFog` — and vertices to light with it. This
//! module reads cases in the JSON vocabulary of `tools/gl-reference/` ([`parse_cases`]), lights
//! each vertex with the renderer's own shading core ([`illum_shading::shade_each`] with
//! [`illum_shading::Model::Gl`], never a second copy of the equation), and gives what GL gives
//! ([`evaluate`]):
//!
//! * `lit`: the primary colour after the per-vertex clamp, what feedback mode returns —
//!   OpenGL 1.5 §2.14.1 and §2.14.6;
//! * `color`: the colour sum (§3.9, clamped) and fog (§3.10, on `|z_e|`).
//!
//! How GL state maps onto the shading crate: see [`GlLight::to_light`],
//! [`GlMaterial::to_material`], [`LightModel::settings`] and [`LightModel::viewer`]. Where Mesa
//! departs from the spec, this module follows the spec (`docs/gl-conformance.md`).
//!
//! ```
//! use illum::gl::{evaluate, parse_cases, to_json};
//! // One directional light head-on, separate specular off, no fog:
//! // lit = e + a_m·a_global + a_m·a_l + d_m·d_l·(n·L) + s_m·s_l·(n·h)^s
//! //     = 0.1 + 0.2·0.2 + 0.2·0.1 + 0.5·1·1 + 0.25·1·1 = 0.91
//! let text = r#"{"name": "head-on",
//!   "material": {"emission": [0.1, 0.1, 0.1, 1], "diffuse": [0.5, 0.5, 0.5, 0.75],
//!                "specular": [0.25, 0.25, 0.25, 1], "shininess": 20},
//!   "lights": [{"ambient": [0.1, 0.1, 0.1, 1]}],
//!   "vertices": [{"position": [0, 0, -5]}]}"#;
//! let out = evaluate(&parse_cases(text).unwrap()[0]);
//! assert!((out.vertices[0].lit[0] - 0.91).abs() < 1e-6);
//! assert_eq!(out.vertices[0].lit[3], 0.75); // alpha: the material's diffuse alpha
//! assert!(to_json(&[out]).starts_with("{\"cases\":[\n{\"name\":\"head-on\",\"vertices\":[{\"lit\":["));
//! ```

mod case;
mod eval;
pub mod shader;

pub use case::{
    parse_cases, parse_states, Case, ColorMaterial, ColorMaterialFace, ColorMaterialMode, GlError,
    GlFog, GlFogMode, GlLight, GlMaterial, LightModel, Matrix, Rgba, Side, Vertex, MAX_EXPONENT,
    MAX_LIGHTS,
};
pub use eval::{evaluate, to_json, CaseColors, EyeTransform, Prepared, VertexColors};

/// Read cases from JSON text and light them: the output JSON of `illum shade`.
///
/// # Errors
/// As [`parse_cases`].
pub fn shade_json(text: &str) -> Result<String, GlError> {
    let cases = parse_cases(text)?;
    let results: Vec<CaseColors> = cases.iter().map(evaluate).collect();
    Ok(to_json(&results))
}
