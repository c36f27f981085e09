//! `illum shader SCENE.toml`: the lecture's models (`ambient`, `lambert`, `phong`,
//! `blinn-phong`, every attenuation form, spot lights, the depth cue and fog) as the shader a
//! student writes for the lecture, with the scene's lights and viewer baked in and each
//! material's coefficients as uniforms, and the triangles illum's rasterizer draws
//! ([`scene_geometry`]), so a GL harness draws the picture `illum render --backend raster`
//! draws.

use super::dialect::{float, Code, Dialect};
use super::{Options, Shaders, Target};
use crate::geometry::Shape;
use crate::raster::raster_scene;
use crate::scene::{Atmosphere, DepthDistance, Encoding, Interpolation, Scene, ViewerMode};
use illum_shading::{Attenuation, FogMode, LightKind, Model, SpecularWeight, Vec3A};
use serde_json::{json, Value};
use std::fmt::Write;

/// Why a scene has no shader: the key at fault and what a shader cannot do.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct SceneShaderError {
    /// The scene key (`shading.shadows`, `material.glass.kr`, …).
    pub key: String,
    /// What a shader would need.
    pub message: String,
}

fn refuse(key: impl Into<String>, message: impl Into<String>) -> SceneShaderError {
    SceneShaderError {
        key: key.into(),
        message: message.into(),
    }
}

/// A scene's program and the uniform values of each of its materials.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneShaders {
    /// The program.
    pub shaders: Shaders,
    /// JSON: the material uniforms' layout and, per material (by name, as the geometry's
    /// `usemtl`), their values.
    pub materials: String,
}

/// Check that a shader can draw `scene` as illum does.
fn check(scene: &Scene) -> Result<(), SceneShaderError> {
    let sh = &scene.shading;
    if sh.shadows {
        return Err(refuse(
            "shading.shadows",
            "a shader casts no shadow rays; set it to false",
        ));
    }
    if sh.settings.specular_weight == SpecularWeight::Fresnel {
        return Err(refuse(
            "shading.specular_weight",
            "\"fresnel\" is not written by illum shader; use \"constant\"",
        ));
    }
    if sh.interpolation == Interpolation::Flat {
        return Err(refuse(
            "shading.interpolation",
            "\"flat\" shades each triangle at its centroid, which a vertex shader does not see; \
             use \"phong\" or \"gouraud\"",
        ));
    }
    if scene.image.samples != 1 {
        return Err(refuse(
            "image.samples",
            "the harness draws one sample a pixel; set it to 1",
        ));
    }
    for (i, m) in scene.materials.iter().enumerate() {
        let model = m.model.unwrap_or(sh.settings.model);
        if model == Model::Gl {
            return Err(refuse(
                format!("material.{}.model", m.name),
                "\"gl\" is OpenGL's: write its state as JSON for illum shader STATE.json",
            ));
        }
        if sh.max_depth > 0 && (m.material.k_r != Vec3A::ZERO || m.material.k_t != Vec3A::ZERO) {
            return Err(refuse(
                format!("material.{}", m.name),
                format!(
                    "kr/kt: reflection and refraction are ray-traced; a local-illumination shader \
                     has neither (material {i})"
                ),
            ));
        }
        if m.fresnel {
            return Err(refuse(
                format!("material.{}", m.name),
                "Fresnel weights are ray-traced",
            ));
        }
    }
    if sh.settings.model == Model::Gl {
        return Err(refuse(
            "shading.model",
            "\"gl\" is OpenGL's: write its state as JSON for illum shader STATE.json",
        ));
    }
    for (i, l) in scene.lights.iter().enumerate() {
        if matches!(l.kind, LightKind::DirectionalSpot { .. }) {
            return Err(refuse(
                format!("light[{i}]"),
                "a spot light at infinity is the gl model's",
            ));
        }
    }
    for (i, o) in scene.objects.iter().enumerate() {
        if matches!(o.shape, Shape::Plane(_)) {
            return Err(refuse(
                format!("object[{i}]"),
                "a plane reaches to infinity, which --geometry's triangles do not; use a mesh",
            ));
        }
    }
    Ok(())
}

fn v3(d: Dialect, v: Vec3A) -> String {
    d.lit_vec(&v.to_array())
}

/// The program for `scene`'s model (`options.mode` does not apply: the lights are baked, the
/// materials are uniforms).
///
/// ```
/// use illum::Scene;
/// use illum::gl::shader::{scene_shader, Options, Target};
/// let s = scene_shader(&Scene::phong_grid(), &Options { target: Target::Glsl330, per_fragment: true, ..Options::default() }).unwrap();
/// assert!(s.shaders.fragment.contains("R = 2N(N.L) - L"));
/// assert!(s.materials.contains("\"ks1_n2\""));
/// ```
///
/// # Errors
/// [`SceneShaderError`] for what a shader does not do: shadows, reflection and refraction,
/// Fresnel weights, flat interpolation, several samples a pixel, the `gl` model, planes.
pub fn scene_shader(scene: &Scene, options: &Options) -> Result<SceneShaders, SceneShaderError> {
    check(scene)?;
    let d = Dialect {
        target: options.target,
    };
    let per_vertex = scene.shading.interpolation == Interpolation::Gouraud;
    let shaders = if d.wgsl() {
        let m = program(scene, d, None, per_vertex);
        Shaders {
            vertex: m.clone(),
            fragment: m,
        }
    } else {
        Shaders {
            vertex: program(scene, d, Some(false), per_vertex),
            fragment: program(scene, d, Some(true), per_vertex),
        }
    };
    Ok(SceneShaders {
        shaders,
        materials: material_values(scene, options.target),
    })
}

const MATERIAL: &[(&str, &str, &str)] = &[
    ("vec4", "illum_Ka", "k_a"),
    ("vec4", "illum_Kd", "k_d"),
    ("vec4", "illum_Ks", "k_s"),
    ("vec4", "illum_Od", "O_d"),
    ("vec4", "illum_Os", "O_s"),
    ("vec4", "illum_Emission", "E"),
    ("float", "illum_N", "n, the specular exponent"),
    (
        "int",
        "illum_Model",
        "0 ambient, 1 lambert, 2 phong, 3 blinn-phong",
    ),
];

fn model_code(m: Model) -> i32 {
    match m {
        Model::Ambient => 0,
        Model::Lambert => 1,
        Model::Phong => 2,
        Model::BlinnPhong | Model::Gl => 3,
    }
}

fn material_values(scene: &Scene, target: Target) -> String {
    let block = target.has_blocks();
    let mut offset = 0;
    let offsets: Vec<usize> = MATERIAL
        .iter()
        .map(|(ty, _, _)| {
            let o = offset;
            offset += if *ty == "vec4" { 16 } else { 4 };
            o
        })
        .collect();
    let size = offset.div_ceil(16) * 16;
    let mut materials = Vec::new();
    for (i, m) in scene.materials.iter().enumerate() {
        let mat = &m.material;
        let model = model_code(scene.settings_for(i).model);
        let v4 = |v: Vec3A| json!([v.x, v.y, v.z, 0.0]);
        let values = [
            v4(mat.k_a),
            v4(mat.k_d),
            v4(mat.k_s),
            v4(mat.o_d),
            v4(mat.o_s),
            v4(mat.emission),
            json!(mat.n),
            json!(model),
        ];
        let uniforms: Vec<Value> = MATERIAL
            .iter()
            .zip(values)
            .zip(&offsets)
            .map(|(((ty, name, _), value), &o)| {
                let mut e = json!({"name": name, "type": ty, "value": value});
                if block {
                    e["block"] = json!("illum_Material");
                    e["offset"] = json!(o);
                }
                e
            })
            .collect();
        materials.push(json!({"name": m.name, "uniforms": uniforms}));
    }
    let mut blocks = Vec::new();
    if target == Target::Wgsl {
        blocks.push(json!({"name": "illum_Transform", "type": "illum_Transforms", "layout": "wgsl", "group": 0, "binding": 0, "size": 176}));
        blocks.push(json!({"name": "illum_Material", "type": "illum_MaterialBlock", "layout": "wgsl", "group": 0, "binding": 1, "size": size}));
    } else if block {
        blocks.push(json!({"name": "illum_Material", "layout": "std140", "size": size}));
    }
    let v = json!({"target": target.name(), "blocks": blocks, "materials": materials});
    let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
    s.push('\n');
    s
}

fn declare_material(code: &mut Code, d: Dialect) {
    if d.wgsl() {
        code.open("struct illum_MaterialBlock {");
        for (ty, n, note) in MATERIAL {
            code.line(format!("{n}: {},  // {note}", d.ty(ty)));
        }
        code.close("}");
        code.line("@group(0) @binding(1) var<uniform> illum_Material: illum_MaterialBlock;");
    } else if d.legacy() {
        code.comment("The material of the object being drawn (illum.materials.json)");
        for (ty, n, note) in MATERIAL {
            code.line(format!("uniform {ty} {n};  // {note}"));
        }
    } else {
        code.comment("The material of the object being drawn (illum.materials.json), std140");
        code.open("layout(std140) uniform illum_Material {");
        for (ty, n, note) in MATERIAL {
            code.line(format!("{ty} {n};  // {note}"));
        }
        code.close("};");
    }
}

fn mat(d: Dialect, name: &str) -> String {
    if d.wgsl() {
        format!("illum_Material.{name}")
    } else {
        name.to_owned()
    }
}

/// `illum_local(p, n, V)`: the lecture's equation at one point (world space).
fn local_fn(code: &mut Code, scene: &Scene, d: Dialect) {
    let sh = &scene.shading;
    code.comment(
        "The lecture's equation at one point, per colour channel:\n\
         I = E + k_a I_a O_d + sum over lights f_att spot [k_a I_a,l O_d\n\
             + I_p (k_d O_d max(N.L, 0) + k_s O_s S)],\n\
         S = max(R.V, 0)^n, R = 2N(N.L) - L (phong), or max(N.H, 0)^n, H = (L + V)/|L + V|\n\
         (blinn-phong); S = 0 where N.L <= 0.",
    );
    code.open(d.func(
        "vec3",
        "illum_local",
        &[("vec3", "p"), ("vec3", "N"), ("vec3", "V")],
    ));
    let m = |n: &str| format!("{}.xyz", mat(d, n));
    code.line(d.let_("int", "model", &mat(d, "illum_Model")));
    code.line(d.let_(
        "vec3",
        "k_a_O_d",
        &format!("{} * {}", m("illum_Ka"), m("illum_Od")),
    ));
    code.line(d.let_(
        "vec3",
        "k_d_O_d",
        &format!("{} * {}", m("illum_Kd"), m("illum_Od")),
    ));
    code.line(d.let_(
        "vec3",
        "k_s_O_s",
        &format!("{} * {}", m("illum_Ks"), m("illum_Os")),
    ));
    code.comment("E + k_a I_a O_d");
    code.line(d.var(
        "vec3",
        "I",
        &format!(
            "{} + k_a_O_d * {}",
            m("illum_Emission"),
            v3(d, sh.settings.ambient)
        ),
    ));
    for (i, light) in scene.lights.iter().enumerate() {
        code.open("{");
        let (kind, pos) = match light.kind {
            LightKind::Point { position } => ("a point light", Some((position, None))),
            LightKind::Spot { position, spot } => ("a spot light", Some((position, Some(spot)))),
            LightKind::Directional { .. } | LightKind::DirectionalSpot { .. } => {
                ("a directional light", None)
            }
        };
        code.comment(&format!("light {i}: {kind}"));
        let mut has_att = false;
        let mut has_spot = false;
        match pos {
            Some((position, spot)) => {
                code.comment("L towards the light, d its distance");
                code.line(d.let_("vec3", "to", &format!("{} - p", v3(d, position))));
                code.line(d.let_("float", "d", "length(to)"));
                code.line(d.let_(
                    "vec3",
                    "L",
                    &d.select("d > 0.0", "to / d", &d.vec(3, "0.0, 0.0, 1.0")),
                ));
                let e = match light.attenuation {
                    Attenuation::None => None,
                    Attenuation::Elementary { d0 } => {
                        code.comment("f_att = 1/(d + d0)");
                        Some(format!("1.0 / (d + {})", float(d0)))
                    }
                    Attenuation::Clamped { kc, kl, kq } => {
                        code.comment("f_att = min(1, 1/(kc + kl d + kq d^2))");
                        Some(format!(
                            "min(1.0, 1.0 / ({} + {} * d + {} * d * d))",
                            float(kc),
                            float(kl),
                            float(kq)
                        ))
                    }
                    Attenuation::OpenGl { kc, kl, kq } => {
                        code.comment("f_att = 1/(kc + kl d + kq d^2), as OpenGL");
                        Some(format!(
                            "1.0 / ({} + {} * d + {} * d * d)",
                            float(kc),
                            float(kl),
                            float(kq)
                        ))
                    }
                };
                if let Some(e) = e {
                    code.line(d.let_("float", "f_att", &e));
                    has_att = true;
                }
                if let Some(s) = spot {
                    if s.cutoff < 180.0 {
                        code.comment(&format!(
                            "spot: (-L.D)^{} inside the {}-degree cone, else 0",
                            float(s.exponent),
                            float(s.cutoff)
                        ));
                        code.line(d.let_(
                            "float",
                            "c",
                            &format!("dot(-L, {})", v3(d, s.direction)),
                        ));
                        code.line(d.let_(
                            "float",
                            "spot",
                            &d.select(
                                &format!("c < {}", float(s.cos_cutoff)),
                                "0.0",
                                &format!("illum_pow(max(c, 0.0), {})", float(s.exponent)),
                            ),
                        ));
                        has_spot = true;
                    }
                }
            }
            None => {
                let LightKind::Directional { direction } = light.kind else {
                    unreachable!("checked")
                };
                code.comment("L: against the light's direction of travel");
                code.line(d.let_("vec3", "L", &v3(d, -direction)));
            }
        }
        let scale = match (has_att, has_spot) {
            (false, false) => None,
            (true, false) => Some("f_att"),
            (false, true) => Some("spot"),
            (true, true) => Some("f_att * spot"),
        };
        let scaled = |t: String| match scale {
            Some(s) => format!("{s} * {t}"),
            None => t,
        };
        code.line(d.let_("float", "N_L", "dot(N, L)"));
        if light.ambient != Vec3A::ZERO {
            code.comment("the light's own ambient: f_att spot k_a I_a,l O_d");
            code.line(format!(
                "I = I + {};",
                scaled(format!("k_a_O_d * {}", v3(d, light.ambient)))
            ));
        }
        let lit = match scale {
            Some(s) => format!("N_L > 0.0 && {s} > 0.0"),
            None => "N_L > 0.0".to_owned(),
        };
        code.open(format!("if (model != 0 && {lit}) {{"));
        code.comment("R.V (phong) or N.H (blinn-phong)");
        code.line(d.var("float", "cos_s", "0.0"));
        code.open("if (model == 2) {");
        code.comment("R = 2N(N.L) - L");
        code.line("cos_s = dot(2.0 * N * N_L - L, V);");
        code.close("}");
        code.open("if (model == 3) {");
        code.comment("H = (L + V)/|L + V|, 0 where L + V = 0");
        code.line(d.let_("vec3", "LV", "L + V"));
        code.line(format!(
            "cos_s = {};",
            d.select("dot(LV, LV) > 0.0", "dot(N, normalize(LV))", "0.0")
        ));
        code.close("}");
        code.line(d.let_(
            "float",
            "S",
            &d.select(
                "model >= 2",
                &format!("illum_pow(max(cos_s, 0.0), {})", mat(d, "illum_N")),
                "0.0",
            ),
        ));
        code.comment("I_p (k_d O_d max(N.L, 0) + k_s O_s S)");
        let diffuse = format!("{} * (k_d_O_d * N_L)", v3(d, light.diffuse));
        let specular = format!("{} * (k_s_O_s * S)", v3(d, light.specular));
        code.line(format!(
            "I = I + {};",
            scaled(format!("({diffuse} + {specular})"))
        ));
        code.close("}");
        code.close("}");
    }
    code.line("return I;");
    code.close("}");
}

fn program(scene: &Scene, d: Dialect, stage: Option<bool>, per_vertex: bool) -> String {
    let frame = scene.camera.frame(scene.image.width, scene.image.height);
    let mut code = Code::default();
    let fragment = stage == Some(true);
    d.preamble(&mut code, fragment);
    let model = scene.shading.settings.model.name();
    code.comment(&format!(
        "illum shader {}: the lecture's local illumination (shading.model = \"{model}\"),\n\
         {}, with the scene's lights and viewer baked in and the\n\
         material as uniforms. Generated by illum {}; docs/port-fixed-function.md.",
        match stage {
            Some(true) => "fragment shader",
            Some(false) => "vertex shader",
            None => "module",
        },
        if per_vertex {
            "per vertex with the colours interpolated (shading.interpolation = \"gouraud\")"
        } else {
            "per pixel with the normal interpolated (shading.interpolation = \"phong\")"
        },
        env!("CARGO_PKG_VERSION")
    ));
    code.line("");
    let varyings: &[(&str, &str)] = if per_vertex {
        &[
            ("illum_WorldPosition", "vec3"),
            ("illum_FrontColor", "vec3"),
            ("illum_BackColor", "vec3"),
        ]
    } else {
        &[
            ("illum_WorldPosition", "vec3"),
            ("illum_WorldNormal", "vec3"),
        ]
    };
    if d.wgsl() {
        code.open("struct illum_Transforms {");
        code.line("illum_ModelView: mat4x4<f32>,  // the camera's view matrix");
        code.line("illum_Projection: mat4x4<f32>,");
        code.line("illum_NormalMatrix: mat3x3<f32>,  // unused: positions are world space");
        code.close("}");
        code.line("@group(0) @binding(0) var<uniform> illum_Transform: illum_Transforms;");
        declare_material(&mut code, d);
        code.open("struct illum_VertexInput {");
        code.line("@location(0) illum_Position: vec4<f32>,  // world space");
        code.line("@location(1) illum_Normal: vec3<f32>,  // world space");
        code.close("}");
        code.open("struct illum_VertexOutput {");
        code.line("@builtin(position) position: vec4<f32>,");
        for (i, (n, ty)) in varyings.iter().enumerate() {
            code.line(format!("@location({i}) {n}: {},", d.ty(ty)));
        }
        code.close("}");
        code.open("struct illum_FragmentOutput {");
        code.line("@location(0) illum_FragColor: vec4<f32>,");
        code.close("}");
    } else {
        if !fragment {
            d.vertex_input_decl(&mut code, "vec4", "illum_Position", "world space");
            d.vertex_input_decl(&mut code, "vec3", "illum_Normal", "world space");
            code.line("uniform mat4 illum_ModelView;   // the camera's view matrix");
            code.line("uniform mat4 illum_Projection;");
        }
        if fragment != per_vertex {
            declare_material(&mut code, d);
        }
        for (n, ty) in varyings {
            d.varying_decl(&mut code, fragment, ty, n);
        }
        if fragment {
            if d.legacy() {
                code.line("#define illum_FragColor gl_FragColor");
            } else {
                code.line("out vec4 illum_FragColor;");
            }
        }
    }
    code.line("");
    let lighting_here = stage.is_none() || stage == Some(!per_vertex);
    if lighting_here {
        code.comment("x^y with 0^0 = 1 (GLSL's pow(0, 0) is undefined)");
        code.open(d.func("float", "illum_pow", &[("float", "x"), ("float", "y")]));
        code.line(format!(
            "return {};",
            d.select("y == 0.0", "1.0", "pow(x, y)")
        ));
        code.close("}");
        code.line("");
        local_fn(&mut code, scene, d);
        code.line("");
    }
    // V at a point.
    let view = |code: &mut Code| {
        let e = match scene.shading.viewer {
            ViewerMode::Local if !frame.orthographic => {
                code.comment("V: towards the eye (local viewer)");
                format!("normalize({} - p)", v3(d, frame.eye))
            }
            ViewerMode::Local => {
                code.comment("V: back along the view direction (orthographic camera)");
                v3(d, -frame.forward)
            }
            ViewerMode::Infinite => {
                code.comment("V: the constant view direction (infinite viewer)");
                v3(d, -frame.forward)
            }
        };
        code.line(d.let_("vec3", "V", &e));
    };
    if stage != Some(true) {
        let inp = |n: &str| d.input(n);
        let out = |n: &str| d.varying(false, n);
        if d.wgsl() {
            code.line("@vertex");
            code.open("fn illum_vertex(vin: illum_VertexInput) -> illum_VertexOutput {");
            code.line("var vout: illum_VertexOutput;");
        } else {
            code.open("void main() {");
        }
        code.line(d.let_(
            "vec3",
            "p",
            &format!(
                "{}.xyz / {}.w",
                inp("illum_Position"),
                inp("illum_Position")
            ),
        ));
        code.line(format!("{} = p;", out("illum_WorldPosition")));
        if per_vertex {
            code.line(d.let_("vec3", "N", &format!("normalize({})", inp("illum_Normal"))));
            view(&mut code);
            code.comment("both sides: the fragment takes the one it shows");
            code.line(format!(
                "{} = illum_local(p, N, V);",
                out("illum_FrontColor")
            ));
            code.line(format!(
                "{} = illum_local(p, -N, V);",
                out("illum_BackColor")
            ));
        } else {
            code.line(format!(
                "{} = {};",
                out("illum_WorldNormal"),
                inp("illum_Normal")
            ));
        }
        let clip = format!(
            "{} * ({} * {})",
            d.matrix("illum_Projection"),
            d.matrix("illum_ModelView"),
            inp("illum_Position")
        );
        if d.wgsl() {
            code.line(format!("vout.position = {clip};"));
            code.line("return vout;");
        } else {
            code.line(format!("gl_Position = {clip};"));
        }
        code.close("}");
        code.line("");
    }
    if stage != Some(false) {
        let inp = |n: &str| d.varying(true, n);
        let ff = if d.wgsl() {
            "front_facing"
        } else {
            "gl_FrontFacing"
        };
        if d.wgsl() {
            code.line("@fragment");
            code.open("fn illum_fragment(fin: illum_VertexOutput, @builtin(front_facing) front_facing: bool) -> illum_FragmentOutput {");
        } else {
            code.open("void main() {");
        }
        code.line(d.let_("vec3", "p", &inp("illum_WorldPosition")));
        if per_vertex {
            code.line(d.var(
                "vec3",
                "I",
                &d.select(ff, &inp("illum_FrontColor"), &inp("illum_BackColor")),
            ));
        } else {
            code.comment("the interpolated normal, on the side the viewer sees");
            code.line(d.let_(
                "vec3",
                "n_i",
                &format!("normalize({})", inp("illum_WorldNormal")),
            ));
            code.line(d.let_("vec3", "N", &d.select(ff, "n_i", "-n_i")));
            view(&mut code);
            code.line(d.var("vec3", "I", "illum_local(p, N, V)"));
        }
        let depth = format!("dot(p - {}, {})", v3(d, frame.eye), v3(d, frame.forward));
        match &scene.atmosphere {
            None => {}
            Some(Atmosphere::DepthCue(cue, distance)) => {
                let z0 = match distance {
                    DepthDistance::EyePlane => depth.clone(),
                    DepthDistance::Radial => format!("length(p - {})", v3(d, frame.eye)),
                };
                let (lo, hi) = if cue.z_front <= cue.z_back {
                    (cue.z_front, cue.z_back)
                } else {
                    (cue.z_back, cue.z_front)
                };
                code.comment(
                    "depth cue: s0 = s_b + (z0 - z_b)(s_f - s_b)/(z_f - z_b), I' = s0 I + (1 - s0) I_dc",
                );
                code.line(d.let_(
                    "float",
                    "z0",
                    &format!("clamp({z0}, {}, {})", float(lo), float(hi)),
                ));
                code.line(d.let_(
                    "float",
                    "s0",
                    &format!(
                        "{} + (z0 - {}) * ({} - {}) / ({} - {})",
                        float(cue.s_back),
                        float(cue.z_back),
                        float(cue.s_front),
                        float(cue.s_back),
                        float(cue.z_front),
                        float(cue.z_back)
                    ),
                ));
                code.line(format!("I = s0 * I + (1.0 - s0) * {};", v3(d, cue.color)));
            }
            Some(Atmosphere::Fog(fog)) => {
                code.line(d.let_("float", "z", &depth));
                let f = match fog.mode {
                    FogMode::Linear { start, end } => {
                        code.comment("fog: f = (end - z)/(end - start)");
                        format!("({} - z) / ({} - {})", float(end), float(end), float(start))
                    }
                    FogMode::Exp { density } => {
                        code.comment("fog: f = exp(-density z)");
                        format!("exp(-{} * z)", float(density))
                    }
                    FogMode::Exp2 { density } => {
                        code.comment("fog: f = exp(-(density z)^2)");
                        format!("exp(-({0} * z) * ({0} * z))", float(density))
                    }
                };
                code.line(d.let_("float", "f", &format!("clamp({f}, 0.0, 1.0)")));
                code.line(format!("I = f * I + (1.0 - f) * {};", v3(d, fog.color)));
            }
        }
        code.comment("the film: clamp to [0, 1]");
        code.line(format!(
            "I = clamp(I, {}, {});",
            d.vec(3, "0.0"),
            d.vec(3, "1.0")
        ));
        if scene.image.encoding == Encoding::Srgb {
            code.comment("image.encoding = \"srgb\"");
            let srgb = |c: &str| {
                d.select(
                    &format!("{c} <= 0.0031308"),
                    &format!("12.92 * {c}"),
                    &format!("1.055 * pow({c}, 1.0 / 2.4) - 0.055"),
                )
            };
            code.line(format!(
                "I = {};",
                d.vec(
                    3,
                    &format!("{}, {}, {}", srgb("I.x"), srgb("I.y"), srgb("I.z"))
                )
            ));
        }
        let out = format!("{}(I, 1.0)", d.ty("vec4"));
        if d.wgsl() {
            code.line(format!("return illum_FragmentOutput({out});"));
        } else {
            code.line(format!("illum_FragColor = {out};"));
        }
        code.close("}");
    }
    code.finish()
}

/// The triangles illum's rasterizer draws for `scene` (meshes as they are, spheres as its
/// uv-spheres), in world space, as OBJ: `v`, `vn`, `f v//vn` wound counter-clockwise about
/// the face normal (so GL's front face is illum's), a `usemtl` per material, and comment lines
/// with the camera's `illum_ModelView` and `illum_Projection` (column-major), the image size
/// and background, and the depth range the projection's near and far planes take from the
/// geometry.
///
/// # Errors
/// As [`scene_shader`].
pub fn scene_geometry(scene: &Scene) -> Result<String, SceneShaderError> {
    check(scene)?;
    let drawn = raster_scene(scene);
    let frame = scene.camera.frame(scene.image.width, scene.image.height);
    let (mut zmin, mut zmax) = (f32::INFINITY, f32::NEG_INFINITY);
    for o in &drawn.objects {
        if let Shape::Mesh(m) = &o.shape {
            for p in &m.positions {
                let z = (*p - frame.eye).dot(frame.forward);
                zmin = zmin.min(z);
                zmax = zmax.max(z);
            }
        }
    }
    let (near, far) = if frame.orthographic {
        let margin = 0.01 * (zmax - zmin).max(1.0);
        (zmin - margin, zmax + margin)
    } else {
        let near = if zmin > 0.0 {
            0.5 * zmin
        } else {
            1e-3 * zmax.max(1.0)
        };
        (near, 2.0 * zmax.max(near * 2.0))
    };
    let (r, u, f, e) = (frame.right, frame.up, frame.forward, frame.eye);
    let view = [
        r.x,
        u.x,
        -f.x,
        0.0,
        r.y,
        u.y,
        -f.y,
        0.0,
        r.z,
        u.z,
        -f.z,
        0.0,
        -r.dot(e),
        -u.dot(e),
        f.dot(e),
        1.0,
    ];
    let (hw, hh) = (frame.half_width, frame.half_height);
    let proj = if frame.orthographic {
        [
            1.0 / hw,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0 / hh,
            0.0,
            0.0,
            0.0,
            0.0,
            -2.0 / (far - near),
            0.0,
            0.0,
            0.0,
            -(far + near) / (far - near),
            1.0,
        ]
    } else {
        [
            1.0 / hw,
            0.0,
            0.0,
            0.0,
            0.0,
            1.0 / hh,
            0.0,
            0.0,
            0.0,
            0.0,
            (far + near) / (near - far),
            -1.0,
            0.0,
            0.0,
            2.0 * far * near / (near - far),
            0.0,
        ]
    };
    let list = |m: &[f32]| {
        m.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut out = String::new();
    let bg = scene.image.background;
    let _ = writeln!(
        out,
        "# illum shader --geometry: the triangles illum render --backend raster draws"
    );
    let _ = writeln!(out, "# illum_ModelView {}", list(&view));
    let _ = writeln!(out, "# illum_Projection {}", list(&proj));
    let _ = writeln!(out, "# image {} {}", scene.image.width, scene.image.height);
    let _ = writeln!(out, "# background {:?} {:?} {:?}", bg.x, bg.y, bg.z);
    let _ = writeln!(out, "# depth {near:?} {far:?}");
    let (mut vbase, mut nbase) = (1, 1);
    for (oi, o) in drawn.objects.iter().enumerate() {
        let Shape::Mesh(m) = &o.shape else { continue };
        let _ = writeln!(out, "o object{oi}");
        for p in &m.positions {
            let _ = writeln!(out, "v {:?} {:?} {:?}", p.x, p.y, p.z);
        }
        // One normal per corner (a zero normal falls back to the face normal, as illum).
        for t in 0..m.triangles.len() {
            for n in m.corner_normals(u32::try_from(t).unwrap_or(u32::MAX)) {
                let _ = writeln!(out, "vn {:?} {:?} {:?}", n.x, n.y, n.z);
            }
        }
        let mut current = usize::MAX;
        for (t, tri) in m.triangles.iter().enumerate() {
            if tri.material as usize != current {
                current = tri.material as usize;
                let _ = writeln!(out, "usemtl {}", scene.materials[current].name);
            }
            let v = tri.v.map(|k| vbase + k as usize);
            let n = [0, 1, 2].map(|k| nbase + 3 * t + k);
            let _ = writeln!(
                out,
                "f {}//{} {}//{} {}//{}",
                v[0], n[0], v[1], n[1], v[2], n[2]
            );
        }
        vbase += m.positions.len();
        nbase += 3 * m.triangles.len();
    }
    Ok(out)
}
