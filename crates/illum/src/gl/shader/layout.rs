//! The state as uniforms (`--uniforms`): the types and block the shaders declare, their
//! layout (std140 for GLSL 3.30 and ES 3.00, WGSL's uniform layout rules, which give the
//! same offsets for these members), and the values to upload for each state.

use super::dialect::{Code, Dialect};
use super::{color_material_codes, fog_mode_code, mesa_cos_cutoff, normal_mode_code};
use super::{Match, Options, Target};
use crate::gl::case::{Case, GlMaterial, MAX_LIGHTS};
use serde_json::{json, Value};

/// `(GLSL type, member, what it is)`.
type Member = (&'static str, &'static str, &'static str);

const LIGHT: &[Member] = &[
    ("vec4", "ambient", "a_cli"),
    ("vec4", "diffuse", "d_cli"),
    ("vec4", "specular", "s_cli"),
    ("vec4", "position", "P_pli in eye space; w = 0: at infinity"),
    ("vec3", "spotDirection", "s_dli, unit, eye space"),
    ("float", "spotExponent", "s_rli"),
    ("vec3", "attenuation", "k_0i, k_1i, k_2i"),
    ("float", "spotCosCutoff", "cos(c_rli)"),
    ("float", "spotCutoff", "c_rli in degrees; 180: no cone"),
];

const MATERIAL: &[Member] = &[
    ("vec4", "emission", "e_cm"),
    ("vec4", "ambient", "a_cm"),
    ("vec4", "diffuse", "d_cm; its alpha is the lit alpha"),
    ("vec4", "specular", "s_cm"),
    ("float", "shininess", "s_rm"),
];

const STATE: &[Member] = &[
    (
        "illum_MaterialParameters",
        "illum_FrontMaterial",
        "GL_FRONT",
    ),
    ("illum_MaterialParameters", "illum_BackMaterial", "GL_BACK"),
    (
        "illum_LightParameters[8]",
        "illum_LightSource",
        "GL_LIGHT0 .. GL_LIGHT7, eye space",
    ),
    ("vec4", "illum_LightModelAmbient", "a_cs"),
    ("vec4", "illum_FogColor", "C_f, clamped to [0, 1]"),
    ("float", "illum_FogStart", "GL_FOG_START"),
    ("float", "illum_FogEnd", "GL_FOG_END"),
    ("float", "illum_FogDensity", "GL_FOG_DENSITY"),
    ("int", "illum_FogMode", "0 no fog, 1 linear, 2 exp, 3 exp2"),
    (
        "int",
        "illum_LightCount",
        "lights 0 .. count - 1 are enabled",
    ),
    ("int", "illum_LocalViewer", "GL_LIGHT_MODEL_LOCAL_VIEWER"),
    ("int", "illum_TwoSide", "GL_LIGHT_MODEL_TWO_SIDE"),
    (
        "int",
        "illum_SeparateSpecular",
        "GL_SEPARATE_SPECULAR_COLOR",
    ),
    (
        "int",
        "illum_ColorMaterialMode",
        "0 off, 1 emission, 2 ambient, 3 diffuse, 4 specular, 5 ambient and diffuse",
    ),
    (
        "int",
        "illum_ColorMaterialFace",
        "1 front, 2 back, 3 front and back",
    ),
    (
        "int",
        "illum_NormalMode",
        "0 as given, 1 GL_NORMALIZE, 2 GL_RESCALE_NORMAL",
    ),
];

const TRANSFORMS: &[Member] = &[
    ("mat4", "illum_ModelView", "GL_MODELVIEW"),
    ("mat4", "illum_Projection", "GL_PROJECTION"),
    (
        "mat3",
        "illum_NormalMatrix",
        "transpose(inverse(mat3(illum_ModelView)))",
    ),
];

fn wgsl_member_type(d: Dialect, ty: &str) -> String {
    match ty.strip_suffix("[8]") {
        Some(base) => format!("array<{}, {MAX_LIGHTS}>", d.ty(base)),
        None => d.ty(ty),
    }
}

fn decl_struct(code: &mut Code, d: Dialect, name: &str, members: &[Member]) {
    code.open(format!("struct {name} {{"));
    for (ty, m, note) in members {
        if d.wgsl() {
            code.line(format!("{m}: {},  // {note}", wgsl_member_type(d, ty)));
        } else {
            match ty.strip_suffix("[8]") {
                Some(base) => code.line(format!("{base} {m}[{MAX_LIGHTS}];  // {note}")),
                None => code.line(format!("{ty} {m};  // {note}")),
            }
        }
    }
    code.close(if d.wgsl() { "}" } else { "};" });
}

/// The two struct types of the state.
pub(crate) fn declare_types(code: &mut Code, d: Dialect) {
    code.comment("One enabled light (GL_LIGHTi), in eye space, as 2.14.1 names it");
    decl_struct(code, d, "illum_LightParameters", LIGHT);
    code.comment("One face's material (glMaterial)");
    decl_struct(code, d, "illum_MaterialParameters", MATERIAL);
    if d.wgsl() {
        code.comment(
            "The GL state (illum_State, group 0, binding 1): values from illum shader --uniforms",
        );
        decl_struct(code, d, "illum_StateBlock", STATE);
    }
}

/// The state: a std140 block (GLSL 3.30, ES 3.00) or plain uniforms (GLSL 1.20, ES 1.00).
pub(crate) fn declare_state(code: &mut Code, d: Dialect) {
    if d.legacy() {
        code.comment("The GL state: values from illum shader --uniforms");
        for (ty, m, note) in STATE {
            match ty.strip_suffix("[8]") {
                Some(base) => code.line(format!("uniform {base} {m}[{MAX_LIGHTS}];  // {note}")),
                None => code.line(format!("uniform {ty} {m};  // {note}")),
            }
        }
    } else {
        code.comment("The GL state, std140: values and offsets from illum shader --uniforms");
        code.open("layout(std140) uniform illum_State {");
        for (ty, m, note) in STATE {
            match ty.strip_suffix("[8]") {
                Some(base) => code.line(format!("{base} {m}[{MAX_LIGHTS}];  // {note}")),
                None => code.line(format!("{ty} {m};  // {note}")),
            }
        }
        code.close("};");
    }
}

/// (alignment, size) in bytes under std140 / WGSL uniform rules.
fn align_size(ty: &str) -> (usize, usize) {
    match ty {
        "float" | "int" => (4, 4),
        "vec3" => (16, 12),
        "vec4" => (16, 16),
        "mat3" => (16, 48),
        "mat4" => (16, 64),
        "illum_LightParameters" => (16, struct_size(LIGHT)),
        "illum_MaterialParameters" => (16, struct_size(MATERIAL)),
        other => match other.strip_suffix("[8]") {
            Some(base) => {
                let (a, s) = align_size(base);
                (16, MAX_LIGHTS * round_up(s, a.max(16)))
            }
            None => unreachable!("no layout for {other}"),
        },
    }
}

fn round_up(x: usize, to: usize) -> usize {
    x.div_ceil(to) * to
}

/// Offsets of `members` from the start of their struct.
fn offsets(members: &[Member]) -> Vec<usize> {
    let mut at = 0;
    members
        .iter()
        .map(|(ty, _, _)| {
            let (a, s) = align_size(ty);
            at = round_up(at, a);
            let o = at;
            at += s;
            o
        })
        .collect()
}

fn struct_size(members: &[Member]) -> usize {
    let o = offsets(members);
    let (ty, _, _) = members[members.len() - 1];
    round_up(o[o.len() - 1] + align_size(ty).1, 16)
}

fn offset_of(members: &[Member], name: &str) -> usize {
    let i = members
        .iter()
        .position(|(_, m, _)| *m == name)
        .unwrap_or_else(|| unreachable!("no member {name}"));
    offsets(members)[i]
}

/// A number as the shortest decimal that reads back as the same `f32`.
fn num(x: f32) -> Value {
    let s = format!("{x:?}");
    s.parse::<f64>()
        .ok()
        .and_then(serde_json::Number::from_f64)
        .map_or(Value::Null, Value::Number)
}

fn nums(v: &[f32]) -> Value {
    Value::Array(v.iter().map(|&x| num(x)).collect())
}

struct Entries {
    block: Option<&'static str>,
    list: Vec<Value>,
}

impl Entries {
    fn push(&mut self, name: String, ty: &str, offset: usize, value: Value) {
        let mut e = json!({"name": name, "type": ty, "value": value});
        if let Some(b) = self.block {
            e["block"] = json!(b);
            e["offset"] = json!(offset);
        }
        self.list.push(e);
    }
}

fn material(e: &mut Entries, name: &str, base: usize, m: &GlMaterial) {
    let at = |k: &str| base + offset_of(MATERIAL, k);
    e.push(
        format!("{name}.emission"),
        "vec4",
        at("emission"),
        nums(&m.emission),
    );
    e.push(
        format!("{name}.ambient"),
        "vec4",
        at("ambient"),
        nums(&m.ambient),
    );
    e.push(
        format!("{name}.diffuse"),
        "vec4",
        at("diffuse"),
        nums(&m.diffuse),
    );
    e.push(
        format!("{name}.specular"),
        "vec4",
        at("specular"),
        nums(&m.specular),
    );
    e.push(
        format!("{name}.shininess"),
        "float",
        at("shininess"),
        num(m.shininess),
    );
}

/// The values of one state's uniforms.
fn case_uniforms(case: &Case, options: &Options) -> Vec<Value> {
    let target = options.target;
    let t = case.eye_transform();
    let mut list = Vec::new();
    // The matrices: plain uniforms in GLSL, illum_Transform in WGSL.
    let mut mats = Entries {
        block: (target == Target::Wgsl).then_some("illum_Transform"),
        list: Vec::new(),
    };
    mats.push(
        "illum_ModelView".into(),
        "mat4",
        offset_of(TRANSFORMS, "illum_ModelView"),
        nums(&t.modelview.to_cols_array()),
    );
    mats.push(
        "illum_NormalMatrix".into(),
        "mat3",
        offset_of(TRANSFORMS, "illum_NormalMatrix"),
        nums(&t.normal_matrix.to_cols_array()),
    );
    list.extend(mats.list);
    let mut e = Entries {
        block: target.has_blocks().then_some("illum_State"),
        list: Vec::new(),
    };
    material(
        &mut e,
        "illum_FrontMaterial",
        offset_of(STATE, "illum_FrontMaterial"),
        &case.material,
    );
    material(
        &mut e,
        "illum_BackMaterial",
        offset_of(STATE, "illum_BackMaterial"),
        &case.back_material,
    );
    let lights_at = offset_of(STATE, "illum_LightSource");
    let stride = align_size("illum_LightParameters").1;
    for (i, l) in case.eye_lights().iter().enumerate() {
        let at = |k: &str| lights_at + i * stride + offset_of(LIGHT, k);
        let n = |k: &str| format!("illum_LightSource[{i}].{k}");
        let dir = glam::Vec3A::from(l.spot_direction).normalize();
        let cos = match options.matching {
            Match::Spec => {
                illum_shading::Spot::new(l.spot_direction.into(), l.spot_cutoff, 0.0).cos_cutoff
            }
            Match::Mesa => mesa_cos_cutoff(l.spot_cutoff),
        };
        e.push(n("ambient"), "vec4", at("ambient"), nums(&l.ambient));
        e.push(n("diffuse"), "vec4", at("diffuse"), nums(&l.diffuse));
        e.push(n("specular"), "vec4", at("specular"), nums(&l.specular));
        e.push(n("position"), "vec4", at("position"), nums(&l.position));
        e.push(
            n("spotDirection"),
            "vec3",
            at("spotDirection"),
            nums(&dir.to_array()),
        );
        e.push(
            n("spotExponent"),
            "float",
            at("spotExponent"),
            num(l.spot_exponent),
        );
        e.push(
            n("attenuation"),
            "vec3",
            at("attenuation"),
            nums(&[
                l.constant_attenuation,
                l.linear_attenuation,
                l.quadratic_attenuation,
            ]),
        );
        e.push(n("spotCosCutoff"), "float", at("spotCosCutoff"), num(cos));
        e.push(
            n("spotCutoff"),
            "float",
            at("spotCutoff"),
            num(l.spot_cutoff),
        );
    }
    let at = |k: &str| offset_of(STATE, k);
    let lm = &case.light_model;
    e.push(
        "illum_LightModelAmbient".into(),
        "vec4",
        at("illum_LightModelAmbient"),
        nums(&lm.ambient),
    );
    let fog = case.fog.unwrap_or_default();
    let fc = fog.color.map(|c| c.clamp(0.0, 1.0));
    e.push(
        "illum_FogColor".into(),
        "vec4",
        at("illum_FogColor"),
        nums(&fc),
    );
    e.push(
        "illum_FogStart".into(),
        "float",
        at("illum_FogStart"),
        num(fog.start),
    );
    e.push(
        "illum_FogEnd".into(),
        "float",
        at("illum_FogEnd"),
        num(fog.end),
    );
    e.push(
        "illum_FogDensity".into(),
        "float",
        at("illum_FogDensity"),
        num(fog.density),
    );
    let (cm_mode, cm_face) = color_material_codes(case);
    for (k, v) in [
        ("illum_FogMode", fog_mode_code(case)),
        (
            "illum_LightCount",
            i32::try_from(case.lights.len()).unwrap_or(0),
        ),
        ("illum_LocalViewer", i32::from(lm.local_viewer)),
        ("illum_TwoSide", i32::from(lm.two_side)),
        ("illum_SeparateSpecular", i32::from(lm.separate_specular)),
        ("illum_ColorMaterialMode", cm_mode),
        ("illum_ColorMaterialFace", cm_face),
        ("illum_NormalMode", normal_mode_code(case)),
    ] {
        e.push(k.into(), "int", at(k), json!(v));
    }
    list.extend(e.list);
    list
}

/// The uniform values of `--uniforms` for every state: JSON naming each uniform, its type,
/// its value and, inside a block, the block and its byte offset, with a header describing
/// the blocks. `mat3` values are 3 columns of 3 (in a block each column takes 16 bytes);
/// `illum_Projection` is the engine's, so it has no value here. Disabled lights have no
/// entries.
///
/// ```
/// use illum::gl::parse_states;
/// use illum::gl::shader::{uniform_values, Mode, Options, Target};
/// let states = parse_states(r#"{"lights": [{"position": [0, 0, 2, 1]}]}"#).unwrap();
/// let json = uniform_values(&states, &Options { target: Target::Glsl330, mode: Mode::Uniforms, ..Options::default() });
/// let v: serde_json::Value = serde_json::from_str(&json).unwrap();
/// assert_eq!(v["blocks"][0]["size"], 1136);
/// let u = &v["cases"][0]["uniforms"];
/// let pos = u.as_array().unwrap().iter().find(|e| e["name"] == "illum_LightSource[0].position").unwrap();
/// assert_eq!(pos["offset"], 160 + 48);
/// assert_eq!(pos["value"], serde_json::json!([0.0, 0.0, 2.0, 1.0]));
/// ```
#[must_use]
pub fn uniform_values(states: &[Case], options: &Options) -> String {
    let target = options.target;
    let mut blocks = Vec::new();
    if target == Target::Wgsl {
        blocks.push(json!({"name": "illum_Transform", "type": "illum_Transforms", "layout": "wgsl", "group": 0, "binding": 0, "size": struct_size(TRANSFORMS)}));
        blocks.push(json!({"name": "illum_State", "type": "illum_StateBlock", "layout": "wgsl", "group": 0, "binding": 1, "size": struct_size(STATE)}));
    } else if target.has_blocks() {
        blocks.push(json!({"name": "illum_State", "layout": "std140", "size": struct_size(STATE)}));
    }
    let head = json!({
        "target": target.name(),
        "per_fragment": options.per_fragment,
        "match": match options.matching { Match::Spec => "spec", Match::Mesa => "mesa" },
        "blocks": blocks,
    });
    let mut head = serde_json::to_string(&head).unwrap_or_default();
    head.pop(); // the closing brace: the cases follow
    let lines: Vec<String> = states
        .iter()
        .map(|c| {
            serde_json::to_string(&json!({"name": c.name, "uniforms": case_uniforms(c, options)}))
                .unwrap_or_default()
        })
        .collect();
    format!("{head},\"cases\":[\n{}\n]}}\n", lines.join(",\n"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn std140_offsets_by_hand() {
        // vec4 ×4 = 64, then spotDirection (vec3) at 64, spotExponent packed after it at 76,
        // attenuation at 80, spotCosCutoff at 92, spotCutoff at 96: 100 → 112.
        assert_eq!(offsets(LIGHT), [0, 16, 32, 48, 64, 76, 80, 92, 96]);
        assert_eq!(struct_size(LIGHT), 112);
        assert_eq!(struct_size(MATERIAL), 80);
        // 2 materials (160) + 8 lights (896) = 1056, two vec4s, 3 floats, 8 ints: 1132 → 1136.
        assert_eq!(offset_of(STATE, "illum_LightModelAmbient"), 1056);
        assert_eq!(offset_of(STATE, "illum_NormalMode"), 1128);
        assert_eq!(struct_size(STATE), 1136);
        assert_eq!(offset_of(TRANSFORMS, "illum_NormalMatrix"), 128);
    }
}
