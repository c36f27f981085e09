//! `illum shader`: GLSL and WGSL that compute what the fixed-function pipeline computes.
//!
//! From a GL state ([`Case`], the JSON of `illum shade`) this writes a vertex and fragment
//! shader pair for a core-profile GL, GL ES or WebGPU program that reproduces OpenGL 1.5
//! §2.14.1 lighting, the §2.14.6 clamp, the §3.9 colour sum and §3.10 fog:
//!
//! * per vertex, with the colours interpolated as GL 1.x does (Gouraud), or per fragment
//!   ([`Options::per_fragment`]) for the same equation at every pixel;
//! * [`Mode::Bake`] folds the state into constants (one program per state), [`Mode::Uniforms`]
//!   reads it from uniforms (one program for every state), whose values [`uniform_values`]
//!   gives in the block's layout;
//! * [`Match::Spec`] follows the specification, [`Match::Mesa`] the deviations of Mesa that
//!   `tools/gl-reference/DEVIATIONS.md` documents.
//!
//! # The interface
//!
//! | name | kind | what |
//! |---|---|---|
//! | `illum_Position` | vertex input `vec4`, location 0 | object-space position (eye space with `--bake` and no modelview in the state) |
//! | `illum_Normal` | vertex input `vec3`, location 1 | object-space normal |
//! | `illum_Color` | vertex input `vec4`, location 2 | the current colour, read by colour material |
//! | `illum_ModelView` | uniform `mat4` | `GL_MODELVIEW` (not with `--bake`: there the state's is a constant) |
//! | `illum_NormalMatrix` | uniform `mat3` | `transpose(inverse(mat3(illum_ModelView)))`, GL's normal matrix |
//! | `illum_Projection` | uniform `mat4` | `GL_PROJECTION` |
//! | `illum_State` | uniform block (`--uniforms`) | the GL state: [`uniform_values`] |
//! | `illum_FragColor` | fragment output `vec4`, location 0 | the colour (GLSL 1.20 and ES 1.00: `gl_FragColor`) |
//!
//! WGSL has no free uniforms: `illum_Transform` (group 0, binding 0) holds the three
//! matrices, `illum_State` (group 0, binding 1) the state; the entry points are
//! `illum_vertex` and `illum_fragment`.
//!
//! ```
//! use illum::gl::parse_states;
//! use illum::gl::shader::{generate, Mode, Options, Target};
//! let state = &parse_states(r#"{"lights": [{}]}"#).unwrap()[0];
//! let out = generate(state, &Options { target: Target::Glsl330, mode: Mode::Bake, ..Options::default() });
//! assert!(out.vertex.starts_with("#version 330 core\n"));
//! assert!(out.vertex.contains("in vec4 illum_Position;"));
//! assert!(out.fragment.contains("out vec4 illum_FragColor;"));
//! ```

mod dialect;
mod layout;
mod lighting;
mod scene;

pub use layout::uniform_values;
pub use scene::{scene_geometry, scene_shader, SceneShaderError, SceneShaders};

use super::case::{Case, ColorMaterialFace, ColorMaterialMode, GlFogMode, GlMaterial, MAX_LIGHTS};
use dialect::{float, Code, Dialect};
use lighting::{Known, LightQ, MatQ, Q};

/// The shading language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Target {
    /// GLSL 3.30, core profile.
    #[default]
    Glsl330,
    /// GLSL 1.20 (OpenGL 2.1): `attribute`/`varying`, plain uniforms.
    Glsl120,
    /// GLSL ES 1.00 (OpenGL ES 2.0, WebGL 1): plain uniforms, `highp` where available.
    Es100,
    /// GLSL ES 3.00 (OpenGL ES 3.0, WebGL 2).
    Es300,
    /// WGSL (WebGPU).
    Wgsl,
}

impl Target {
    /// Every target, in the order of the command line.
    pub const ALL: [Target; 5] = [
        Target::Glsl330,
        Target::Glsl120,
        Target::Es100,
        Target::Es300,
        Target::Wgsl,
    ];

    /// The name on the command line (`glsl330`, `glsl120`, `es100`, `es300`, `wgsl`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Target::Glsl330 => "glsl330",
            Target::Glsl120 => "glsl120",
            Target::Es100 => "es100",
            Target::Es300 => "es300",
            Target::Wgsl => "wgsl",
        }
    }

    /// The target with this name.
    ///
    /// ```
    /// use illum::gl::shader::Target;
    /// assert_eq!(Target::from_name("es300"), Some(Target::Es300));
    /// assert_eq!(Target::from_name("hlsl"), None);
    /// ```
    #[must_use]
    pub fn from_name(name: &str) -> Option<Target> {
        Target::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Whether the state goes in a uniform block (GLSL 3.30, ES 3.00: std140; WGSL: its
    /// uniform layout) rather than in plain uniforms.
    #[must_use]
    pub fn has_blocks(self) -> bool {
        matches!(self, Target::Glsl330 | Target::Es300 | Target::Wgsl)
    }
}

/// Where the state comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Mode {
    /// Folded into constants: one program per state, only the code the state needs.
    #[default]
    Bake,
    /// Read from uniforms: one program for every state.
    Uniforms,
}

/// Which GL the shader reproduces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Match {
    /// The OpenGL 1.5 specification.
    #[default]
    Spec,
    /// Mesa's fixed-function pipeline, deviations D1–D5 of DEVIATIONS.md included (D6, the
    /// garbage of `GL_BACK` colour material, is not reproducible).
    Mesa,
}

/// What to generate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Options {
    /// The language.
    pub target: Target,
    /// Constants or uniforms.
    pub mode: Mode,
    /// Light every fragment instead of every vertex.
    pub per_fragment: bool,
    /// The specification or Mesa.
    pub matching: Match,
}

/// A generated program. For WGSL `vertex` and `fragment` are the same module with both
/// entry points.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Shaders {
    /// The vertex shader.
    pub vertex: String,
    /// The fragment shader.
    pub fragment: String,
}

/// The state's `GL_LIGHT_MODEL`, material and light quantities as the generator sees them.
struct Source {
    bake: Option<Case>,
}

/// Write the shaders for `state` (with [`Mode::Uniforms`] the state only names the program:
/// every state gets the same one).
#[must_use]
pub fn generate(state: &Case, options: &Options) -> Shaders {
    let src = Source {
        bake: (options.mode == Mode::Bake).then(|| state.clone()),
    };
    let d = Dialect {
        target: options.target,
    };
    if d.wgsl() {
        let module = program(&src, options, d, None);
        return Shaders {
            vertex: module.clone(),
            fragment: module,
        };
    }
    Shaders {
        vertex: program(&src, options, d, Some(false)),
        fragment: program(&src, options, d, Some(true)),
    }
}

/// The header every file starts with.
fn header(code: &mut Code, src: &Source, options: &Options, stage: &str) {
    let how = if options.per_fragment {
        "per fragment (the same equation at every pixel)"
    } else {
        "per vertex, colours interpolated (Gouraud, as GL 1.x)"
    };
    let state = match &src.bake {
        Some(c) => format!(
            "the state of {} baked in",
            serde_json::to_string(&c.name).unwrap_or_default()
        ),
        None => "the state from uniforms (illum_State)".to_owned(),
    };
    let matching = match options.matching {
        Match::Spec => "the OpenGL 1.5 specification",
        Match::Mesa => "Mesa's fixed-function pipeline (tools/gl-reference/DEVIATIONS.md)",
    };
    code.comment(&format!(
        "illum shader {stage}: OpenGL 1.5 fixed-function lighting (2.14.1), the clamp\n\
         (2.14.6), the colour sum (3.9) and fog (3.10), {how};\n{state}; as {matching}.\n\
         Generated by illum {}. Interface: docs/port-fixed-function.md.",
        env!("CARGO_PKG_VERSION")
    ));
}

/// One GLSL stage (`Some(fragment?)`) or the whole WGSL module (`None`).
fn program(src: &Source, options: &Options, d: Dialect, stage: Option<bool>) -> String {
    let mut code = Code::default();
    let fragment = stage == Some(true);
    d.preamble(&mut code, fragment);
    header(
        &mut code,
        src,
        options,
        match stage {
            Some(true) => "fragment shader",
            Some(false) => "vertex shader",
            None => "module",
        },
    );
    code.line("");
    declarations(&mut code, src, options, d, stage);
    let lights_in_vertex = !options.per_fragment;
    if stage.is_none() || stage == Some(!lights_in_vertex) {
        code.line("");
        helpers(&mut code, src, options, d);
    }
    if stage != Some(true) {
        code.line("");
        vertex_main(&mut code, src, options, d);
    }
    if stage != Some(false) {
        code.line("");
        fragment_main(&mut code, src, options, d);
    }
    code.finish()
}

/// The varyings: name, GLSL type, WGSL location.
fn varyings(options: &Options, src: &Source, d: Dialect) -> Vec<(&'static str, &'static str)> {
    if options.per_fragment {
        vec![
            ("illum_EyePosition", "vec3"),
            ("illum_EyeNormal", "vec3"),
            ("illum_VertexColor", "vec4"),
        ]
    } else {
        let mut v = vec![
            ("illum_FrontPrimary", "vec4"),
            ("illum_FrontSecondary", "vec4"),
        ];
        if two_sided(src, d) != Known::No {
            v.push(("illum_BackPrimary", "vec4"));
            v.push(("illum_BackSecondary", "vec4"));
        }
        v.push(("illum_FogCoord", "float"));
        v
    }
}

fn two_sided(src: &Source, d: Dialect) -> Known {
    match &src.bake {
        Some(c) if c.light_model.two_side => Known::Yes,
        Some(_) => Known::No,
        None => Known::Run(format!("{} != 0", d.state("illum_TwoSide"))),
    }
}

fn declarations(code: &mut Code, src: &Source, options: &Options, d: Dialect, stage: Option<bool>) {
    let fragment = stage == Some(true);
    let uniforms = src.bake.is_none();
    let needs_state = uniforms;
    let baked_mv = src.bake.as_ref().is_some_and(|c| c.modelview.is_some());
    let _ = baked_mv;
    if uniforms {
        layout::declare_types(code, d);
        code.line("");
    }
    if d.wgsl() {
        d.struct_decl(
            code,
            "illum_Transforms",
            &[
                ("mat4", "illum_ModelView", "GL_MODELVIEW"),
                ("mat4", "illum_Projection", "GL_PROJECTION"),
                (
                    "mat3",
                    "illum_NormalMatrix",
                    "transpose(inverse(mat3(illum_ModelView)))",
                ),
            ],
        );
        code.line("@group(0) @binding(0) var<uniform> illum_Transform: illum_Transforms;");
        if needs_state {
            code.line("@group(0) @binding(1) var<uniform> illum_State: illum_StateBlock;");
        }
        code.line("");
        d.struct_decl(
            code,
            "illum_VertexInput",
            &[
                ("@location(0) vec4", "illum_Position", "object space"),
                ("@location(1) vec3", "illum_Normal", "object space"),
                ("@location(2) vec4", "illum_Color", "the current colour"),
            ],
        );
        let mut members: Vec<(String, String, String)> = vec![(
            "@builtin(position) vec4".into(),
            "position".into(),
            String::new(),
        )];
        for (i, (name, ty)) in varyings(options, src, d).into_iter().enumerate() {
            members.push((format!("@location({i}) {ty}"), name.into(), String::new()));
        }
        let m: Vec<(&str, &str, &str)> = members
            .iter()
            .map(|(a, b, c)| (a.as_str(), b.as_str(), c.as_str()))
            .collect();
        d.struct_decl(code, "illum_VertexOutput", &m);
        d.struct_decl(
            code,
            "illum_FragmentOutput",
            &[("@location(0) vec4", "illum_FragColor", "")],
        );
        return;
    }
    if !fragment {
        d.vertex_input_decl(code, "vec4", "illum_Position", "object space");
        d.vertex_input_decl(code, "vec3", "illum_Normal", "object space");
        d.vertex_input_decl(
            code,
            "vec4",
            "illum_Color",
            "the current colour, for colour material",
        );
        code.line("");
        if uniforms {
            code.line("uniform mat4 illum_ModelView;     // GL_MODELVIEW");
            code.line(
                "uniform mat3 illum_NormalMatrix;  // transpose(inverse(mat3(illum_ModelView)))",
            );
        }
        code.line("uniform mat4 illum_Projection;    // GL_PROJECTION");
    }
    if needs_state {
        code.line("");
        layout::declare_state(code, d);
    }
    code.line("");
    for (name, ty) in varyings(options, src, d) {
        d.varying_decl(code, fragment, ty, name);
    }
    if fragment {
        if d.legacy() {
            code.line("#define illum_FragColor gl_FragColor");
        } else {
            code.line("out vec4 illum_FragColor;");
        }
    }
}

/// `illum_pow` and the lighting function(s).
fn helpers(code: &mut Code, src: &Source, options: &Options, d: Dialect) {
    d.struct_decl(
        code,
        "illum_Lit",
        &[
            ("vec4", "primary", "clamped primary colour, alpha = d_cm's"),
            (
                "vec4",
                "secondary",
                "clamped secondary colour (separate specular)",
            ),
        ],
    );
    code.line("");
    code.comment("x^y with 0^0 = 1, as the specification (GLSL's pow(0, 0) is undefined)");
    code.open(d.func("float", "illum_pow", &[("float", "x"), ("float", "y")]));
    code.line(format!(
        "return {};",
        d.select("y == 0.0", "1.0", "pow(x, y)")
    ));
    code.close("}");
    code.line("");
    match &src.bake {
        None => {
            let m = MatQ {
                emission: Q::Code("m.emission".into()),
                ambient: Q::Code("m.ambient".into()),
                diffuse: Q::Code("m.diffuse".into()),
                specular: Q::Code("m.specular".into()),
                shininess: Q::Code("m.shininess".into()),
            };
            lighting_fn(code, src, options, d, "illum_lighting", &m, true);
        }
        Some(c) => {
            let front = baked_material(c, &c.material, super::case::Side::Front);
            lighting_fn(code, src, options, d, "illum_lighting_front", &front, false);
            if c.light_model.two_side {
                code.line("");
                let back = baked_material(c, &c.back_material, super::case::Side::Back);
                lighting_fn(code, src, options, d, "illum_lighting_back", &back, false);
            }
        }
    }
}

fn lit4(c: [f32; 4]) -> Q {
    Q::Lit(c.to_vec())
}

fn baked_material(c: &Case, m: &GlMaterial, side: super::case::Side) -> MatQ {
    let mut q = MatQ {
        emission: lit4(m.emission),
        ambient: lit4(m.ambient),
        diffuse: lit4(m.diffuse),
        specular: lit4(m.specular),
        shininess: Q::Lit(vec![m.shininess]),
    };
    if let Some(cm) = c.color_material.filter(|cm| cm.applies_to(side)) {
        let color = Q::Code("color".into());
        match cm.mode {
            ColorMaterialMode::Emission => q.emission = color,
            ColorMaterialMode::Ambient => q.ambient = color,
            ColorMaterialMode::Diffuse => q.diffuse = color,
            ColorMaterialMode::Specular => q.specular = color,
            ColorMaterialMode::AmbientAndDiffuse => {
                q.ambient = color.clone();
                q.diffuse = color;
            }
        }
    }
    q
}

/// `illum_Lit name(P_e, n, VP_e, m or color)`: every light's term, summed and clamped.
fn lighting_fn(
    code: &mut Code,
    src: &Source,
    options: &Options,
    d: Dialect,
    name: &str,
    m: &MatQ,
    uniforms: bool,
) {
    let last = if uniforms {
        ("illum_MaterialParameters", "m")
    } else {
        ("vec4", "color")
    };
    code.comment(
        "The lit colour of one face (2.14.1): P_e the eye-space position, n the normal\n\
         (negated for a back face), VP_e the unit vector towards the viewer.",
    );
    code.open(d.func(
        "illum_Lit",
        name,
        &[("vec3", "P_e"), ("vec3", "n"), ("vec3", "VP_e"), last],
    ));
    let scene = lighting::Scene {
        global_ambient: match &src.bake {
            Some(c) => Q::Lit(c.light_model.ambient[..3].to_vec()),
            None => Q::Code(format!("{}.xyz", d.state("illum_LightModelAmbient"))),
        },
        separate_specular: match &src.bake {
            Some(c) if c.light_model.separate_specular => Known::Yes,
            Some(_) => Known::No,
            None => Known::Run(format!("{} != 0", d.state("illum_SeparateSpecular"))),
        },
        mesa_zero_shininess: match &src.bake {
            Some(c) => {
                if c.material.shininess == 0.0
                    && (!c.light_model.two_side || c.back_material.shininess == 0.0)
                {
                    Known::Yes
                } else {
                    Known::No
                }
            }
            None => Known::Run(format!(
                "({}.shininess == 0.0 && ({} == 0 || {}.shininess == 0.0))",
                d.state("illum_FrontMaterial"),
                d.state("illum_TwoSide"),
                d.state("illum_BackMaterial")
            )),
        },
        matching: options.matching,
    };
    code.comment("e_cm + a_cm a_cs: emission and the global ambient");
    let ga = lighting::mul(d, &m.ambient.rgb(), &scene.global_ambient);
    let start = match (&m.emission.rgb(), &ga) {
        (Q::Lit(e), Q::Lit(g)) => Q::Lit(e.iter().zip(g).map(|(a, b)| a + b).collect()),
        (e, g) => Q::Code(format!("{} + {}", e.code(d), g.code(d))),
    };
    code.line(d.var("vec3", "primary", &start.code(d)));
    code.line(d.var("vec3", "specular", &d.vec(3, "0.0")));
    match &src.bake {
        None => {
            d.light_loop(code, MAX_LIGHTS, &d.state("illum_LightCount"));
            code.line(d.let_(
                "illum_LightParameters",
                "L",
                &format!("{}[i]", d.state("illum_LightSource")),
            ));
            let l = LightQ {
                label: "light i (2.14.1's sum over the enabled lights)".into(),
                infinite: Known::Run("L.position.w == 0.0".into()),
                direction: Q::Code("normalize(L.position.xyz)".into()),
                point: Q::Code("L.position.xyz / L.position.w".into()),
                spot: Known::Run("L.spotCutoff != 180.0".into()),
                spot_direction: Q::Code("L.spotDirection".into()),
                cos_cutoff: Q::Code("L.spotCosCutoff".into()),
                spot_exponent: Q::Code("L.spotExponent".into()),
                attenuation: Q::Code("L.attenuation".into()),
                mesa_attenuated: Known::Run(
                    "(L.spotCutoff != 180.0 || (L.position.w != 0.0 && (L.attenuation.x != 1.0 || L.attenuation.y != 0.0 || L.attenuation.z != 0.0)))"
                        .into(),
                ),
                ambient: Q::Code("L.ambient.xyz".into()),
                diffuse: Q::Code("L.diffuse.xyz".into()),
                specular: Q::Code("L.specular.xyz".into()),
            };
            lighting::light(code, d, &l, m, &scene);
            code.close("}");
        }
        Some(c) => {
            for (i, gl) in c.eye_lights().iter().enumerate() {
                let l = baked_light(i, gl, options.matching);
                code.open("{");
                lighting::light(code, d, &l, m, &scene);
                code.close("}");
            }
        }
    }
    code.comment("2.14.6: the lit colours are clamped to [0, 1]; alpha is d_cm's");
    let alpha = match m.diffuse.alpha() {
        Q::Lit(a) => float(a[0].clamp(0.0, 1.0)),
        q => format!("clamp({}, 0.0, 1.0)", q.code(d)),
    };
    let v4 = |rgb: &str, a: &str| d.vec(4, &format!("{rgb}, {a}"));
    let separate = v4("clamp(primary, vec3_0, vec3_1)", &alpha);
    let single = v4("clamp(primary + specular, vec3_0, vec3_1)", &alpha);
    let zero3 = d.vec(3, "0.0");
    let one3 = d.vec(3, "1.0");
    let fix = |s: String| s.replace("vec3_0", &zero3).replace("vec3_1", &one3);
    let sep_sec = fix(v4("clamp(specular, vec3_0, vec3_1)", "0.0"));
    let none_sec = d.vec(4, "0.0");
    match &scene.separate_specular {
        Known::Yes => {
            code.comment("separate specular: the specular terms are the secondary colour");
            code.line(format!("return illum_Lit({}, {sep_sec});", fix(separate)));
        }
        Known::No => code.line(format!("return illum_Lit({}, {none_sec});", fix(single))),
        Known::Run(cond) => {
            code.open(format!("if ({cond}) {{"));
            code.comment("separate specular: the specular terms are the secondary colour");
            code.line(format!("return illum_Lit({}, {sep_sec});", fix(separate)));
            code.close("}");
            code.line(format!("return illum_Lit({}, {none_sec});", fix(single)));
        }
    }
    code.close("}");
}

fn baked_light(i: usize, gl: &super::case::GlLight, matching: Match) -> LightQ {
    let [x, y, z, w] = gl.position;
    let spot = gl.spot_cutoff != 180.0;
    let spot_dir = glam::Vec3A::from(gl.spot_direction).normalize();
    let cos = match matching {
        Match::Spec => {
            illum_shading::Spot::new(gl.spot_direction.into(), gl.spot_cutoff, 0.0).cos_cutoff
        }
        Match::Mesa => mesa_cos_cutoff(gl.spot_cutoff),
    };
    let direction = glam::Vec3A::new(x, y, z).normalize();
    let att = [
        gl.constant_attenuation,
        gl.linear_attenuation,
        gl.quadratic_attenuation,
    ];
    let default_att = att == [1.0, 0.0, 0.0];
    let kind = if w == 0.0 {
        if spot {
            "a spot light at infinity"
        } else {
            "a directional light (w = 0)"
        }
    } else if spot {
        "a spot light"
    } else {
        "a point light"
    };
    LightQ {
        label: format!("GL_LIGHT{i}: {kind}"),
        infinite: if w == 0.0 { Known::Yes } else { Known::No },
        direction: Q::Lit(direction.to_array().to_vec()),
        point: Q::Lit(vec![x / w, y / w, z / w]),
        spot: if spot { Known::Yes } else { Known::No },
        spot_direction: Q::Lit(spot_dir.to_array().to_vec()),
        cos_cutoff: Q::Lit(vec![cos]),
        spot_exponent: Q::Lit(vec![gl.spot_exponent]),
        attenuation: Q::Lit(att.to_vec()),
        mesa_attenuated: if spot || (w != 0.0 && !default_att) {
            Known::Yes
        } else {
            Known::No
        },
        ambient: Q::Lit(gl.ambient[..3].to_vec()),
        diffuse: Q::Lit(gl.diffuse[..3].to_vec()),
        specular: Q::Lit(gl.specular[..3].to_vec()),
    }
}

/// Mesa's `cos(cutoff)`: the double cosine of the cutoff in radians, as a float (D3).
pub(crate) fn mesa_cos_cutoff(cutoff: f32) -> f32 {
    #[allow(clippy::cast_possible_truncation)] // GL stores floats
    let c = (f64::from(cutoff) * std::f64::consts::PI / 180.0).cos() as f32;
    if cutoff == 180.0 {
        -1.0
    } else {
        c
    }
}

fn mat_lit(d: Dialect, cols: &[f32], n: usize) -> String {
    let parts: Vec<String> = cols.iter().map(|&x| float(x)).collect();
    format!("{}({})", d.ty(&format!("mat{n}")), parts.join(", "))
}

/// The eye-space position, normal and VP_e: shared by both kinds of main.
fn eye_space(code: &mut Code, src: &Source, d: Dialect) {
    let pos = d.input("illum_Position");
    let nrm = d.input("illum_Normal");
    match &src.bake {
        None => {
            code.comment("Eye space (2.11): P_e = M P; n_e = n M^-1, GL's normal matrix");
            code.line(d.let_(
                "vec4",
                "eye",
                &format!("{} * {pos}", d.matrix("illum_ModelView")),
            ));
            code.line(d.var(
                "vec3",
                "n_e",
                &format!("{} * {nrm}", d.matrix("illum_NormalMatrix")),
            ));
            let mode = d.state("illum_NormalMode");
            code.comment("GL_NORMALIZE (1), or GL_RESCALE_NORMAL (2): f = 1/|3rd row of M^-1|");
            code.open(format!("if ({mode} == 1) {{"));
            code.line("n_e = normalize(n_e);");
            code.close("}");
            code.open(format!("if ({mode} == 2) {{"));
            code.line(format!(
                "n_e = n_e / length({}[2]);",
                d.matrix("illum_NormalMatrix")
            ));
            code.close("}");
        }
        Some(c) => {
            let t = c.eye_transform();
            match c.modelview {
                None => {
                    code.comment("No modelview in the state: positions and normals are eye space");
                    code.line(d.let_("vec4", "eye", &pos));
                    code.line(d.var("vec3", "n_e", &nrm));
                }
                Some(m) => {
                    code.comment(
                        "Eye space (2.11): P_e = M P, n_e = n M^-1, with the state's modelview",
                    );
                    code.line(d.let_("vec4", "eye", &format!("{} * {pos}", mat_lit(d, &m, 4))));
                    code.line(d.var(
                        "vec3",
                        "n_e",
                        &format!(
                            "{} * {nrm}",
                            mat_lit(d, &t.normal_matrix.to_cols_array(), 3)
                        ),
                    ));
                }
            }
            if c.normalize {
                code.comment("GL_NORMALIZE");
                code.line("n_e = normalize(n_e);");
            } else if c.rescale_normal {
                code.comment("GL_RESCALE_NORMAL: f = 1/|3rd row of M^-1|");
                code.line(format!("n_e = n_e * {};", float(t.rescale)));
            }
        }
    }
    code.line(d.let_("vec3", "P_e", "eye.xyz / eye.w"));
}

fn viewer(code: &mut Code, src: &Source, d: Dialect) {
    code.comment("VP_e: towards the eye (local viewer) or (0, 0, 1)");
    let local = d.vec(3, "0.0, 0.0, 1.0");
    let e = match &src.bake {
        Some(c) if c.light_model.local_viewer => "normalize(-P_e)".to_owned(),
        Some(_) => local,
        None => d.select(
            &format!("{} != 0", d.state("illum_LocalViewer")),
            "normalize(-P_e)",
            &local,
        ),
    };
    code.line(d.let_("vec3", "VP_e", &e));
}

/// The material (uniforms) of one face, with colour material applied.
fn uniform_material(code: &mut Code, d: Dialect, var: &str, face: &str, back: bool, color: &str) {
    code.line(d.var(
        "illum_MaterialParameters",
        var,
        &d.state(&format!("illum_{face}Material")),
    ));
    let mode = d.state("illum_ColorMaterialMode");
    let faces = d.state("illum_ColorMaterialFace");
    let other = if back { 1 } else { 2 };
    code.comment(&format!(
        "glColorMaterial (2.14.3): the current colour replaces the tracked {} colour",
        face.to_lowercase()
    ));
    code.open(format!("if ({mode} != 0 && {faces} != {other}) {{"));
    for (k, field) in [
        (1, "emission"),
        (2, "ambient"),
        (3, "diffuse"),
        (4, "specular"),
    ] {
        code.line(format!("if ({mode} == {k}) {{ {var}.{field} = {color}; }}"));
    }
    code.line(format!(
        "if ({mode} == 5) {{ {var}.ambient = {color}; {var}.diffuse = {color}; }}"
    ));
    code.close("}");
}

/// Both faces' lit colours at one point: `front` and `back` (`illum_Lit`).
fn light_both(code: &mut Code, src: &Source, d: Dialect, color: &str, only: Option<&str>) {
    if src.bake.is_none() {
        if only != Some("back") {
            uniform_material(code, d, "front_m", "Front", false, color);
        }
        if only != Some("front") {
            uniform_material(code, d, "back_m", "Back", true, color);
        }
    }
    let call = |face: &str, n: &str| match &src.bake {
        None => format!("illum_lighting(P_e, {n}, VP_e, {face}_m)"),
        Some(_) => format!("illum_lighting_{face}(P_e, {n}, VP_e, {color})"),
    };
    match only {
        Some("front") => code.line(d.let_("illum_Lit", "lit", &call("front", "n_e"))),
        Some(_) => code.line(d.let_("illum_Lit", "lit", &call("back", "-n_e"))),
        None => {
            code.line(d.let_("illum_Lit", "front", &call("front", "n_e")));
            match two_sided(src, d) {
                Known::Yes => {
                    code.comment("two-sided lighting: the back face has its material and -n");
                    code.line(d.let_("illum_Lit", "back", &call("back", "-n_e")));
                }
                Known::No => {}
                Known::Run(c) => {
                    code.comment(
                        "two-sided lighting: the back face has its material and -n;\n\
                         without it a back face shows the front colour",
                    );
                    code.line(d.var("illum_Lit", "back", "front"));
                    code.open(format!("if ({c}) {{"));
                    code.line(format!("back = {};", call("back", "-n_e")));
                    code.close("}");
                }
            }
        }
    }
}

fn vertex_main(code: &mut Code, src: &Source, options: &Options, d: Dialect) {
    if d.wgsl() {
        code.line("@vertex");
        code.open("fn illum_vertex(vin: illum_VertexInput) -> illum_VertexOutput {");
        code.line("var vout: illum_VertexOutput;");
    } else {
        code.open("void main() {");
    }
    eye_space(code, src, d);
    let out = |n: &str| d.varying(false, n);
    if options.per_fragment {
        code.line(format!("{} = P_e;", out("illum_EyePosition")));
        code.line(format!("{} = n_e;", out("illum_EyeNormal")));
        code.line(format!(
            "{} = {};",
            out("illum_VertexColor"),
            d.input("illum_Color")
        ));
    } else {
        viewer(code, src, d);
        light_both(code, src, d, &d.input("illum_Color"), None);
        code.line(format!("{} = front.primary;", out("illum_FrontPrimary")));
        code.line(format!(
            "{} = front.secondary;",
            out("illum_FrontSecondary")
        ));
        if two_sided(src, d) != Known::No {
            code.line(format!("{} = back.primary;", out("illum_BackPrimary")));
            code.line(format!("{} = back.secondary;", out("illum_BackSecondary")));
        }
        code.comment("3.10: the fog coordinate c = |z_e|");
        code.line(format!("{} = abs(P_e.z);", out("illum_FogCoord")));
    }
    let proj = d.matrix("illum_Projection");
    if d.wgsl() {
        code.line(format!("vout.position = {proj} * eye;"));
        code.line("return vout;");
    } else {
        code.line(format!("gl_Position = {proj} * eye;"));
    }
    code.close("}");
}

fn fragment_main(code: &mut Code, src: &Source, options: &Options, d: Dialect) {
    if d.wgsl() {
        code.line("@fragment");
        let mut params = "fin: illum_VertexOutput".to_owned();
        params.push_str(", @builtin(front_facing) front_facing: bool");
        code.open(format!(
            "fn illum_fragment({params}) -> illum_FragmentOutput {{"
        ));
    } else {
        code.open("void main() {");
    }
    let ff = if d.wgsl() {
        "front_facing"
    } else {
        d.front_facing()
    };
    let inp = |n: &str| d.varying(true, n);
    if options.per_fragment {
        code.line(d.let_("vec3", "P_e", &inp("illum_EyePosition")));
        code.line(d.var("vec3", "n_e", &inp("illum_EyeNormal")));
        let renorm = match &src.bake {
            Some(c) => {
                if c.normalize {
                    Known::Yes
                } else {
                    Known::No
                }
            }
            None => Known::Run(format!("{} == 1", d.state("illum_NormalMode"))),
        };
        match renorm {
            Known::Yes => {
                code.comment("GL_NORMALIZE: the interpolated normal made unit again");
                code.line("n_e = normalize(n_e);");
            }
            Known::No => {}
            Known::Run(c) => {
                code.comment("GL_NORMALIZE: the interpolated normal made unit again");
                code.line(format!("if ({c}) {{ n_e = normalize(n_e); }}"));
            }
        }
        viewer(code, src, d);
        let color = inp("illum_VertexColor");
        match two_sided(src, d) {
            Known::No => {
                light_both(code, src, d, &color, Some("front"));
                code.line(d.let_("vec4", "primary", "lit.primary"));
                code.line(d.let_("vec4", "secondary", "lit.secondary"));
            }
            Known::Yes => {
                code.line(
                    d.var(
                        "illum_Lit",
                        "lit",
                        "illum_Lit(vec4_0, vec4_0)"
                            .replace("vec4_0", &d.vec(4, "0.0"))
                            .as_str(),
                    ),
                );
                code.comment("two-sided lighting: a back face has the back material and -n");
                code.open(format!("if ({ff}) {{"));
                code.line(format!(
                    "lit = illum_lighting_front(P_e, n_e, VP_e, {color});"
                ));
                code.reopen("} else {");
                code.line(format!(
                    "lit = illum_lighting_back(P_e, -n_e, VP_e, {color});"
                ));
                code.close("}");
                code.line(d.let_("vec4", "primary", "lit.primary"));
                code.line(d.let_("vec4", "secondary", "lit.secondary"));
            }
            Known::Run(c) => {
                uniform_material(code, d, "front_m", "Front", false, &color);
                uniform_material(code, d, "back_m", "Back", true, &color);
                code.comment(
                    "two-sided lighting: a back face has the back material and -n;\n\
                     without it every face is lit as the front",
                );
                code.line(d.var(
                    "illum_Lit",
                    "lit",
                    "illum_lighting(P_e, n_e, VP_e, front_m)",
                ));
                code.open(format!("if (({c}) && !{ff}) {{"));
                code.line("lit = illum_lighting(P_e, -n_e, VP_e, back_m);");
                code.close("}");
                code.line(d.let_("vec4", "primary", "lit.primary"));
                code.line(d.let_("vec4", "secondary", "lit.secondary"));
            }
        }
        code.comment("3.10: the fog coordinate c = |z_e|");
        code.line(d.let_("float", "c", "abs(P_e.z)"));
    } else {
        match two_sided(src, d) {
            Known::No => {
                code.line(d.let_("vec4", "primary", &inp("illum_FrontPrimary")));
                code.line(d.let_("vec4", "secondary", &inp("illum_FrontSecondary")));
            }
            _ => {
                code.comment("the face's colours: a back face shows the back colours");
                code.line(d.let_(
                    "vec4",
                    "primary",
                    &d.select(ff, &inp("illum_FrontPrimary"), &inp("illum_BackPrimary")),
                ));
                code.line(d.let_(
                    "vec4",
                    "secondary",
                    &d.select(
                        ff,
                        &inp("illum_FrontSecondary"),
                        &inp("illum_BackSecondary"),
                    ),
                ));
            }
        }
        code.line(d.let_("float", "c", &inp("illum_FogCoord")));
    }
    // 3.9 colour sum and 3.10 fog.
    match options.matching {
        Match::Spec => {
            code.comment("3.9: the colour sum, clamped");
            code.line(d.var(
                "vec3",
                "rgb",
                &format!(
                    "clamp(primary.xyz + secondary.xyz, {}, {})",
                    d.vec(3, "0.0"),
                    d.vec(3, "1.0")
                ),
            ));
        }
        Match::Mesa => {
            code.comment("3.9: the colour sum; Mesa does not clamp it (DEVIATIONS.md D4)");
            code.line(d.var("vec3", "rgb", "primary.xyz + secondary.xyz"));
        }
    }
    fog(code, src, options, d);
    let out = format!("{}(rgb, primary.w)", d.ty("vec4"));
    if d.wgsl() {
        code.line(format!("return illum_FragmentOutput({out});"));
    } else {
        code.line(format!("illum_FragColor = {out};"));
    }
    code.close("}");
}

fn fog(code: &mut Code, src: &Source, options: &Options, d: Dialect) {
    let clamp01 = |x: &str| format!("clamp({x}, 0.0, 1.0)");
    let mesa = options.matching == Match::Mesa;
    let linear = |code: &mut Code, start: &str, end: &str, assign: bool| {
        let e = if mesa {
            code.comment(
                "f = (end - c)/(end - start), as Mesa computes it: c (-1/(end - start)) + end/(end - start),\n\
                 and f = c - end when start = end (DEVIATIONS.md D5)",
            );
            let a = d.select(
                &format!("{end} == {start}"),
                "1.0",
                &format!("-1.0 / ({end} - {start})"),
            );
            code.line(d.let_("float", "fog_a", &a));
            format!("c * fog_a + {end} * -fog_a")
        } else {
            code.comment(
                "f = (end - c)/(end - start); with start = end, 1 before the plane, 0 past it\n\
                 (the limit, and illum shade's answer)",
            );
            d.select(
                &format!("{end} == {start}"),
                &d.select(&format!("c <= {end}"), "1.0", "0.0"),
                &format!("({end} - c) / ({end} - {start})"),
            )
        };
        if assign {
            code.line(format!("f = {};", clamp01(&e)));
        } else {
            code.line(d.let_("float", "f", &clamp01(&e)));
        }
    };
    match &src.bake {
        Some(c) => {
            let Some(fog) = c.fog else { return };
            code.comment("3.10: fog, C = f C_r + (1 - f) C_f");
            match fog.mode {
                GlFogMode::Linear => linear(code, &float(fog.start), &float(fog.end), false),
                GlFogMode::Exp => {
                    code.comment("f = exp(-density c)");
                    code.line(d.let_(
                        "float",
                        "f",
                        &clamp01(&format!("exp(-{} * c)", paren_neg(fog.density))),
                    ));
                }
                GlFogMode::Exp2 => {
                    code.comment("f = exp(-(density c)^2)");
                    code.line(d.let_("float", "dc", &format!("{} * c", float(fog.density))));
                    code.line(d.let_("float", "f", &clamp01("exp(-(dc * dc))")));
                }
            }
            let cf = fog.to_fog().color;
            code.line(format!(
                "rgb = f * rgb + (1.0 - f) * {};",
                d.lit_vec(&cf.to_array())
            ));
        }
        None => {
            let mode = d.state("illum_FogMode");
            code.comment("3.10: fog (mode 1 linear, 2 exp, 3 exp2), C = f C_r + (1 - f) C_f");
            code.open(format!("if ({mode} != 0) {{"));
            code.line(d.var("float", "f", "1.0"));
            let start = d.state("illum_FogStart");
            let end = d.state("illum_FogEnd");
            let density = d.state("illum_FogDensity");
            code.open(format!("if ({mode} == 1) {{"));
            linear(code, &start, &end, true);
            code.close("}");
            code.open(format!("if ({mode} == 2) {{"));
            code.comment("f = exp(-density c)");
            code.line(format!("f = {};", clamp01(&format!("exp(-{density} * c)"))));
            code.close("}");
            code.open(format!("if ({mode} == 3) {{"));
            code.comment("f = exp(-(density c)^2)");
            code.line(d.let_("float", "dc", &format!("{density} * c")));
            code.line(format!("f = {};", clamp01("exp(-(dc * dc))")));
            code.close("}");
            code.comment("C_f is clamped to [0, 1] when it is uploaded");
            code.line(format!(
                "rgb = f * rgb + (1.0 - f) * {}.xyz;",
                d.state("illum_FogColor")
            ));
            code.close("}");
        }
    }
}

fn paren_neg(x: f32) -> String {
    let s = float(x);
    if s.starts_with('-') {
        format!("({s})")
    } else {
        s
    }
}

/// What GL_FOG_MODE etc. are in `illum_State`'s integers.
pub(crate) fn fog_mode_code(case: &Case) -> i32 {
    match case.fog.map(|f| f.mode) {
        None => 0,
        Some(GlFogMode::Linear) => 1,
        Some(GlFogMode::Exp) => 2,
        Some(GlFogMode::Exp2) => 3,
    }
}

pub(crate) fn color_material_codes(case: &Case) -> (i32, i32) {
    match case.color_material {
        None => (0, 3),
        Some(cm) => (
            match cm.mode {
                ColorMaterialMode::Emission => 1,
                ColorMaterialMode::Ambient => 2,
                ColorMaterialMode::Diffuse => 3,
                ColorMaterialMode::Specular => 4,
                ColorMaterialMode::AmbientAndDiffuse => 5,
            },
            match cm.face {
                ColorMaterialFace::Front => 1,
                ColorMaterialFace::Back => 2,
                ColorMaterialFace::FrontAndBack => 3,
            },
        ),
    }
}

pub(crate) fn normal_mode_code(case: &Case) -> i32 {
    if case.normalize {
        1
    } else if case.rescale_normal {
        2
    } else {
        0
    }
}
