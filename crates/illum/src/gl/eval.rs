//! GL state → the shading crate's types, and the per-vertex pipeline around
//! [`illum_shading::shade_each`]: two-sided selection, the lit-colour clamp, the colour sum and
//! fog.

use super::case::{
    Case, ColorMaterial, GlFog, GlFogMode, GlLight, GlMaterial, LightModel, Matrix, Rgba, Side,
    Vertex,
};
use glam::{Mat3, Mat4, Vec4};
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

/// The eye-space transform of a case: `GL_MODELVIEW` and what GL derives from it (§2.11.3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EyeTransform {
    /// The modelview matrix `M`.
    pub modelview: Mat4,
    /// The normal matrix `(M₃⁻¹)ᵀ`: `n_e = n M₃⁻¹` written as a column vector.
    pub normal_matrix: Mat3,
    /// `GL_RESCALE_NORMAL`'s `f = 1/√(m₃₁² + m₃₂² + m₃₃²)`, the `m` of `M⁻¹`.
    pub rescale: f32,
}

impl EyeTransform {
    /// The transform of `modelview` (`None`: the identity).
    ///
    /// ```
    /// use illum::gl::EyeTransform;
    /// // A uniform scale by 2: normals shrink by 1/2, and GL_RESCALE_NORMAL's f = 2 undoes it.
    /// let t = EyeTransform::new(Some([2.,0.,0.,0., 0.,2.,0.,0., 0.,0.,2.,0., 1.,2.,3.,1.]));
    /// assert_eq!(t.eye_position([1.0, 1.0, 1.0]).to_array(), [3.0, 4.0, 5.0]);
    /// assert_eq!(t.normal_matrix.z_axis.z, 0.5);
    /// assert_eq!(t.rescale, 2.0);
    /// ```
    #[must_use]
    pub fn new(modelview: Option<Matrix>) -> EyeTransform {
        let Some(m) = modelview else {
            return EyeTransform {
                modelview: Mat4::IDENTITY,
                normal_matrix: Mat3::IDENTITY,
                rescale: 1.0,
            };
        };
        let modelview = Mat4::from_cols_array(&m);
        let inverse = Mat3::from_mat4(modelview).inverse();
        // The third row of M⁻¹ is the third column of its transpose.
        let normal_matrix = inverse.transpose();
        EyeTransform {
            modelview,
            normal_matrix,
            rescale: 1.0 / normal_matrix.z_axis.length(),
        }
    }

    /// A point in eye space: `M (x, y, z, 1)` (the matrix is affine, so `w` stays 1).
    #[must_use]
    pub fn eye_position(&self, p: [f32; 3]) -> Vec3A {
        Vec3A::from(self.modelview.transform_point3(p.into()))
    }

    /// A normal in eye space as GL lights with it: `n M⁻¹`, then normalized
    /// (`GL_NORMALIZE`), rescaled (`GL_RESCALE_NORMAL`) or left as it is.
    #[must_use]
    pub fn eye_normal(&self, n: [f32; 3], normalize: bool, rescale: bool) -> Vec3A {
        let n = Vec3A::from(self.normal_matrix * glam::Vec3::from(n));
        if normalize {
            n.normalize()
        } else if rescale {
            n * self.rescale
        } else {
            n
        }
    }

    /// A light in eye space, as `glLight` stores it under this modelview: `M P` for the
    /// position (w kept), `M₃ s` for the spot direction.
    #[must_use]
    pub fn eye_light(&self, light: &GlLight) -> GlLight {
        let p = self.modelview * Vec4::from(light.position);
        let s = Mat3::from_mat4(self.modelview) * glam::Vec3::from(light.spot_direction);
        GlLight {
            position: p.to_array(),
            spot_direction: s.to_array(),
            ..*light
        }
    }
}

impl Case {
    /// The case's [`EyeTransform`].
    #[must_use]
    pub fn eye_transform(&self) -> EyeTransform {
        EyeTransform::new(self.modelview)
    }

    /// The enabled lights in eye space ([`EyeTransform::eye_light`]; as given without a
    /// modelview).
    #[must_use]
    pub fn eye_lights(&self) -> Vec<GlLight> {
        match self.modelview {
            None => self.lights.clone(),
            Some(_) => {
                let t = self.eye_transform();
                self.lights.iter().map(|l| t.eye_light(l)).collect()
            }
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
    gl_front: GlMaterial,
    gl_back: GlMaterial,
    color_material: Option<ColorMaterial>,
    transform: Option<EyeTransform>,
    normalize: bool,
    rescale: bool,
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
            gl_front: case.material,
            gl_back: case.back_material,
            color_material: case.color_material,
            transform: case.modelview.map(|m| EyeTransform::new(Some(m))),
            normalize: case.normalize,
            rescale: case.rescale_normal,
            lights: case.eye_lights().iter().map(GlLight::to_light).collect(),
            fog: case.fog.as_ref().map(GlFog::to_fog),
        }
    }

    /// Light one vertex: OpenGL 1.5 §2.14.1 (by [`shade_each`], the renderer's shading core),
    /// §2.14.6 (clamp), §3.9 (colour sum) and §3.10 (fog on `|z_e|`).
    ///
    /// Under two-sided lighting a back vertex takes the back material and the negated normal;
    /// without it every vertex takes the front material and its own normal, whichever way it
    /// faces (as GL). With a modelview the position and normal are moved to eye space first
    /// ([`EyeTransform`]); with colour material the vertex's colour replaces the tracked
    /// material colour of the face it is lit with (§2.14.3).
    #[must_use]
    pub fn shade(&self, vertex: &Vertex) -> VertexColors {
        let back = self.two_side && vertex.side == Side::Back;
        let tracked = self
            .color_material
            .filter(|cm| cm.applies_to(if back { Side::Back } else { Side::Front }));
        let own;
        let (material, alpha) = match tracked {
            Some(cm) => {
                let base = if back { self.gl_back } else { self.gl_front };
                let m = cm.apply(base, vertex.color);
                own = (m.to_material(), m.alpha());
                (&own.0, &own.1)
            }
            None if back => (&self.back.0, &self.back.1),
            None => (&self.front.0, &self.front.1),
        };
        let (p, n) = match &self.transform {
            None => {
                let n = Vec3A::from(vertex.normal);
                (
                    Vec3A::from(vertex.position),
                    if self.normalize { n.normalize() } else { n },
                )
            }
            Some(t) => (
                t.eye_position(vertex.position),
                t.eye_normal(vertex.normal, self.normalize, self.rescale),
            ),
        };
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
