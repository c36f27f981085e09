//! GL state → the shading crate's types, and the per-vertex pipeline around
//! [`illum_shading::shade_each`]: two-sided selection, the lit-colour clamp, the colour sum and
//! fog.

use super::case::{Case, GlFog, GlFogMode, GlLight, GlMaterial, LightModel, Rgba, Side, Vertex};
use illum_shading::{
    shade_each, Attenuation, Fog, FogMode, Light, Material, Settings, SurfacePoint, Vec3A, Viewer,
};

fn rgb(c: Rgba) -> Vec3A {
    Vec3A::new(c[0], c[1], c[2])
}

impl LightModel {
    /// The shading settings: [`Settings::gl`] with this light model's global ambient `a_cs`.
    #[must_use]
    pub fn settings(&self) -> Settings {
        Settings::gl(rgb(self.ambient))
    }

    /// The viewer: at the eye (the origin of eye space) when `local_viewer`, else infinitely
    /// far along +z (OpenGL 1.5 §2.14.1: `VP_e = (0, 0, 1)`).
    #[must_use]
    pub fn viewer(&self) -> Viewer {
        if self.local_viewer {
            Viewer::Local { eye: Vec3A::ZERO }
        } else {
            Viewer::Infinite { v: Vec3A::Z }
        }
    }
}

impl GlMaterial {
    /// The material in the colour form ([`Material::colors`]: `k_a = a_cm`, `k_d = d_cm`,
    /// `O_s = s_cm`, `n = s_rm`) with `emission = e_cm`. Alpha is not part of it: see
    /// [`GlMaterial::alpha`].
    #[must_use]
    pub fn to_material(&self) -> Material {
        let mut m = Material::colors(
            rgb(self.ambient),
            rgb(self.diffuse),
            rgb(self.specular),
            self.shininess,
        );
        m.emission = rgb(self.emission);
        m
    }

    /// The lit alpha: the diffuse colour's alpha, clamped to [0, 1] (§2.14.1, §2.14.6).
    #[must_use]
    pub fn alpha(&self) -> f32 {
        self.diffuse[3].clamp(0.0, 1.0)
    }
}

impl GlLight {
    /// The light as the shading crate has it.
    ///
    /// * `w = 0`: a directional light travelling along `−(x, y, z)`, unattenuated
    ///   (`att_i = 1`); with a spot cutoff ≠ 180 it keeps its cone
    ///   ([`illum_shading::LightKind::DirectionalSpot`]), as GL applies `spot_i` to every light.
    /// * `w ≠ 0`: a point light at `(x, y, z)/w` (a spot light with a cutoff ≠ 180), with
    ///   [`Attenuation::OpenGl`] — `1/(k_0 + k_1 d + k_2 d²)`, no `min(1, ·)`.
    ///
    /// The three colours are the light's `ambient`, `diffuse` and `specular` (RGB).
    #[must_use]
    pub fn to_light(&self) -> Light {
        let [x, y, z, w] = self.position;
        let spot_dir = Vec3A::from(self.spot_direction);
        let cone = self.spot_cutoff != 180.0;
        let mut light = if w == 0.0 {
            let travel = -Vec3A::new(x, y, z);
            if cone {
                Light::directional_spot(
                    travel,
                    spot_dir,
                    self.spot_cutoff,
                    self.spot_exponent,
                    Vec3A::ONE,
                )
            } else {
                Light::directional(travel, Vec3A::ONE)
            }
        } else {
            let p = Vec3A::new(x / w, y / w, z / w);
            let light = if cone {
                Light::spot(
                    p,
                    spot_dir,
                    self.spot_cutoff,
                    self.spot_exponent,
                    Vec3A::ONE,
                )
            } else {
                Light::point(p, Vec3A::ONE)
            };
            light.with_attenuation(Attenuation::OpenGl {
                kc: self.constant_attenuation,
                kl: self.linear_attenuation,
                kq: self.quadratic_attenuation,
            })
        };
        light.ambient = rgb(self.ambient);
        light.diffuse = rgb(self.diffuse);
        light.specular = rgb(self.specular);
        light
    }
}

impl GlFog {
    /// The fog as the shading crate has it, its colour clamped to [0, 1] (§3.10).
    #[must_use]
    pub fn to_fog(&self) -> Fog {
        let mode = match self.mode {
            GlFogMode::Linear => FogMode::Linear {
                start: self.start,
                end: self.end,
            },
            GlFogMode::Exp => FogMode::Exp {
                density: self.density,
            },
            GlFogMode::Exp2 => FogMode::Exp2 {
                density: self.density,
            },
        };
        Fog {
            mode,
            color: rgb(self.color).clamp(Vec3A::ZERO, Vec3A::ONE),
        }
    }
}

/// What GL produces for one vertex.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct VertexColors {
    /// The primary colour after the per-vertex clamp (what feedback mode returns): with
    /// separate specular, without the specular term.
    pub lit: Rgba,
    /// The final colour: the colour sum `clamp(primary + secondary)` (§3.9), then fog (§3.10).
    pub color: Rgba,
}

/// The colours of every vertex of one case.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CaseColors {
    /// The case's name.
    pub name: String,
    /// One entry per vertex, in order.
    pub vertices: Vec<VertexColors>,
}

/// A case's state converted once, ready to light any number of vertices.
#[derive(Clone, Debug)]
pub struct Prepared {
    settings: Settings,
    viewer: Viewer,
    two_side: bool,
    separate_specular: bool,
    front: (Material, f32),
    back: (Material, f32),
    lights: Vec<Light>,
    fog: Option<Fog>,
}

impl Prepared {
    /// Convert `case`'s state.
    #[must_use]
    pub fn new(case: &Case) -> Prepared {
        let lm = &case.light_model;
        Prepared {
            settings: lm.settings(),
            viewer: lm.viewer(),
            two_side: lm.two_side,
            separate_specular: lm.separate_specular,
            front: (case.material.to_material(), case.material.alpha()),
            back: (case.back_material.to_material(), case.back_material.alpha()),
            lights: case.lights.iter().map(GlLight::to_light).collect(),
            fog: case.fog.as_ref().map(GlFog::to_fog),
        }
    }

    /// Light one vertex: OpenGL 1.5 §2.14.1 (by [`shade_each`], the renderer's shading core),
    /// §2.14.6 (clamp), §3.9 (colour sum) and §3.10 (fog on `|z_e|`).
    ///
    /// Under two-sided lighting a back vertex takes the back material and the negated normal;
    /// without it every vertex takes the front material and its own normal, whichever way it
    /// faces (as GL).
    #[must_use]
    pub fn shade(&self, vertex: &Vertex) -> VertexColors {
        let back = self.two_side && vertex.side == Side::Back;
        let (material, alpha) = if back { &self.back } else { &self.front };
        let p = Vec3A::from(vertex.position);
        let n = Vec3A::from(vertex.normal).normalize();
        let n = if back { -n } else { n };
        let point = SurfacePoint::new(p, n, self.viewer.v(p));
        let s = shade_each(
            &self.settings,
            material,
            &self.lights,
            &point,
            |_, _| 1.0,
            |_| {},
        );
        let unit = |c: Vec3A| c.clamp(Vec3A::ZERO, Vec3A::ONE);
        let (primary, secondary) = if self.separate_specular {
            (unit(s.emission + s.ambient + s.diffuse), unit(s.specular))
        } else {
            (unit(s.color()), Vec3A::ZERO)
        };
        let sum = unit(primary + secondary);
        let color = match &self.fog {
            Some(fog) => fog.apply(sum, p.z.abs()),
            None => sum,
        };
        VertexColors {
            lit: [primary.x, primary.y, primary.z, *alpha],
            color: [color.x, color.y, color.z, *alpha],
        }
    }
}

/// Light every vertex of `case`.
///
/// ```
/// use illum::gl::{evaluate, parse_cases};
/// // GL's defaults: light 0 white from +z, material a = 0.2, d = 0.8, global ambient 0.2.
/// // Head-on: 0.2·0.2 + 0.8·1·(n·L = 1) = 0.84.
/// let case = &parse_cases(r#"{"lights": [{}], "vertices": [{"position": [0, 0, -5]}]}"#).unwrap()[0];
/// let out = evaluate(case);
/// assert!((out.vertices[0].lit[0] - 0.84).abs() < 1e-6);
/// assert_eq!(out.vertices[0].lit[3], 1.0);
/// ```
#[must_use]
pub fn evaluate(case: &Case) -> CaseColors {
    let prepared = Prepared::new(case);
    CaseColors {
        name: case.name.clone(),
        vertices: case.vertices.iter().map(|v| prepared.shade(v)).collect(),
    }
}

/// The output JSON, `{"cases": [...]}` with one case a line (the layout of the reference
/// tool). Numbers are the shortest decimals that read back as the same f32; a NaN or an
/// infinity is written as `null`.
#[must_use]
pub fn to_json(results: &[CaseColors]) -> String {
    let lines: Vec<String> = results
        .iter()
        .map(|c| serde_json::to_string(c).unwrap_or_default())
        .collect();
    format!("{{\"cases\":[\n{}\n]}}\n", lines.join(",\n"))
}
