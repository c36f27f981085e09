//! The state of issue 20 in `illum shade`: glColorMaterial, a modelview with GL_NORMALIZE and
//! GL_RESCALE_NORMAL. Hand-derived cases, and the 1,000 extended random states of
//! `tests/fixtures/shader/cases-extended.json` against Mesa's output for them.

use illum::gl::{evaluate, parse_cases, parse_states};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures")
}

fn lit(text: &str) -> Vec<[f32; 4]> {
    let cases = parse_cases(text).unwrap_or_else(|e| panic!("{e}"));
    evaluate(&cases[0]).vertices.iter().map(|v| v.lit).collect()
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() < 1e-6
}

// No ambient, a white light straight down the normal (n.L = 1), no specular: lit = d_cm.
const HEAD_ON: &str = r#""light_model": {"ambient": [0, 0, 0, 1]},
    "material": {"ambient": [0, 0, 0, 1], "diffuse": [0.5, 0.5, 0.5, 1]},
    "lights": [{"position": [0, 0, 1, 0]}]"#;

#[test]
fn colour_material_diffuse_takes_the_vertex_colour() {
    let text = format!(
        r#"{{{HEAD_ON}, "color_material": {{"mode": "diffuse"}},
        "vertices": [{{"position": [0, 0, -5], "color": [1, 0.25, 0, 0.5]}},
                     {{"position": [0, 0, -5]}}]}}"#
    );
    let out = lit(&text);
    assert_eq!(out[0], [1.0, 0.25, 0.0, 0.5]); // d_cm = the colour, alpha its alpha
    assert_eq!(out[1], [1.0, 1.0, 1.0, 1.0]); // no colour given: GL's initial white
}

#[test]
fn colour_material_modes_replace_their_own_colour() {
    // emission = colour: lit = 0.25 + 0.5 (diffuse) = 0.75 in red.
    let e = format!(
        r#"{{{HEAD_ON}, "color_material": {{"mode": "emission"}},
        "vertices": [{{"position": [0, 0, -5], "color": [0.25, 0, 0, 1]}}]}}"#
    );
    assert!(close(lit(&e)[0][0], 0.75));
    assert!(close(lit(&e)[0][1], 0.5));
    // ambient = colour with a_cs = 0.5: lit = 0.5·0.5 + 0.5.
    let a = r#"{"light_model": {"ambient": [0.5, 0.5, 0.5, 1]},
        "material": {"diffuse": [0.5, 0.5, 0.5, 1]}, "lights": [{"position": [0, 0, 1, 0]}],
        "color_material": {"mode": "ambient"},
        "vertices": [{"position": [0, 0, -5], "color": [0.5, 0, 0, 1]}]}"#;
    assert!(close(lit(a)[0][0], 0.75));
    assert!(close(lit(a)[0][1], 0.5));
}

#[test]
fn colour_material_follows_its_face() {
    // Two-sided, tracking the front only: a back vertex keeps the back material's d = 0.5.
    let text = r#"{"light_model": {"ambient": [0, 0, 0, 1], "two_side": true},
        "material": {"ambient": [0, 0, 0, 1], "diffuse": [0.5, 0.5, 0.5, 1]},
        "lights": [{"position": [0, 0, 1, 0]}],
        "color_material": {"face": "front", "mode": "diffuse"},
        "vertices": [{"position": [0, 0, -5], "color": [1, 0, 0, 1]},
                     {"position": [0, 0, -5], "normal": [0, 0, -1], "side": "back",
                      "color": [1, 0, 0, 1]}]}"#;
    let out = lit(text);
    assert_eq!(out[0], [1.0, 0.0, 0.0, 1.0]);
    assert_eq!(out[1], [0.5, 0.5, 0.5, 1.0]); // −n faces the light: n.L = 1
}

#[test]
fn modelview_moves_vertices_normals_and_lights_to_eye_space() {
    // A translation by (0, 0, −5): the vertex at the origin is at z_e = −5; a point light
    // given at (0, 0, 3) in object space is at z_e = −2, distance 3: att = 1/(1 + 1·3).
    let text = r#"{"light_model": {"ambient": [0, 0, 0, 1]},
        "material": {"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1]},
        "lights": [{"position": [0, 0, 3, 1], "linear_attenuation": 1}],
        "modelview": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,-5,1],
        "fog": {"mode": "linear", "start": 0, "end": 10},
        "vertices": [{"position": [0, 0, 0]}]}"#;
    let cases = parse_cases(text).unwrap();
    let out = evaluate(&cases[0]);
    assert!(close(out.vertices[0].lit[0], 0.25));
    // fog on |z_e| = 5: f = (10 − 5)/10 = 0.5, fog colour 0.
    assert!(close(out.vertices[0].color[0], 0.125));
}

#[test]
fn normal_scaling_as_gl_normalize_and_rescale_define_it() {
    // A uniform scale by 2: n M⁻¹ halves the normal, so n.L = 0.5 without normalization,
    // 1 with GL_NORMALIZE, and 1 with GL_RESCALE_NORMAL (f = 2).
    let make = |normalize: bool, rescale: bool| {
        format!(
            r#"{{"light_model": {{"ambient": [0, 0, 0, 1]}},
            "material": {{"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1]}},
            "lights": [{{"position": [0, 0, 1, 0]}}],
            "modelview": [2,0,0,0, 0,2,0,0, 0,0,2,0, 0,0,-5,1],
            "normalize": {normalize}, "rescale_normal": {rescale},
            "vertices": [{{"position": [0, 0, 0], "normal": [0, 0, 1]}}]}}"#
        )
    };
    assert!(close(lit(&make(false, false))[0][0], 0.5));
    assert!(close(lit(&make(true, false))[0][0], 1.0));
    assert!(close(lit(&make(false, true))[0][0], 1.0));
    // Without GL_NORMALIZE a short normal stays short: n = (0, 0, 0.25), n.L = 0.25.
    let short = r#"{"light_model": {"ambient": [0, 0, 0, 1]},
        "material": {"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1]},
        "lights": [{"position": [0, 0, 1, 0]}], "normalize": false,
        "vertices": [{"position": [0, 0, -1], "normal": [0, 0, 0.25]}]}"#;
    assert!(close(lit(short)[0][0], 0.25));
}

#[test]
fn a_spot_direction_turns_with_the_modelview() {
    // Rotate 90° about y (x → −z): a spot given pointing along +x in object space points
    // down −z in eye space, at the vertex straight ahead: inside its 10° cone.
    let text = r#"{"light_model": {"ambient": [0, 0, 0, 1]},
        "material": {"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1]},
        "lights": [{"position": [0, 0, 0, 1], "spot_direction": [1, 0, 0], "spot_cutoff": 10}],
        "modelview": [0,0,-1,0, 0,1,0,0, 1,0,0,0, 0,0,0,1],
        "vertices": [{"position": [5, 0, 0], "normal": [-1, 0, 0]}]}"#;
    // The vertex (5, 0, 0) is at (0, 0, −5); its normal (−1, 0, 0) is (0, 0, 1): n.L = 1.
    assert!(close(lit(text)[0][0], 1.0));
}

#[test]
fn bad_new_state_is_named() {
    for (text, message) in [
        (
            r#"{"modelview": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,2], "vertices": [{"position": [0,0,-1]}]}"#,
            "modelview's last row is (0, 0, 0, 2), not (0, 0, 0, 1)",
        ),
        (
            r#"{"modelview": [1,0,0,0, 0,1,0,0, 0,0,0,0, 0,0,0,1], "vertices": [{"position": [0,0,-1]}]}"#,
            "modelview's upper 3 × 3 is singular",
        ),
        (
            r#"{"color_material": {"mode": "shiny"}, "vertices": [{"position": [0,0,-1]}]}"#,
            "unknown variant `shiny`",
        ),
        (
            r#"{"vertices": [{"position": [0,0,-1], "color": [1, 0, 0]}]}"#,
            "invalid length 3",
        ),
    ] {
        let e = parse_cases(text).unwrap_err().to_string();
        assert!(e.starts_with("case 0: "), "{e}");
        assert!(e.contains(message), "{e}");
        // The shader reads states with the same checks.
        assert_eq!(parse_states(text).unwrap_err().to_string(), e);
    }
    // Without GL_NORMALIZE a zero normal is no error: n.L = 0 everywhere.
    let zero = r#"{"normalize": false, "lights": [{}], "vertices": [{"position": [0,0,-1], "normal": [0,0,0]}]}"#;
    assert!(close(lit(zero)[0][0], 0.2 * 0.2));
}

/// Per case, per vertex: `color` as f64.
fn colors(v: &Value, key: &str) -> Vec<Vec<[f64; 4]>> {
    v["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            c["vertices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| std::array::from_fn(|i| x[key][i].as_f64().unwrap_or(f64::NAN)))
                .collect()
        })
        .collect()
}

#[test]
fn extended_random_states_match_mesa() {
    let read = |n: &str| std::fs::read_to_string(fixtures().join(n)).unwrap();
    let cases = parse_cases(&read("shader/cases-extended.json")).unwrap();
    let mesa: Value = serde_json::from_str(&read("shader/mesa-extended.json")).unwrap();
    let (mesa_lit, mesa_color) = (colors(&mesa, "lit"), colors(&mesa, "color"));
    let mut worst = (0.0f64, 0usize, 0usize);
    let mut with = [0usize; 3]; // colour material, modelview, normalize off
    for (ci, case) in cases.iter().enumerate() {
        with[0] += usize::from(case.color_material.is_some());
        with[1] += usize::from(case.modelview.is_some());
        with[2] += usize::from(!case.normalize);
        for (vi, v) in evaluate(case).vertices.iter().enumerate() {
            for ch in 0..4 {
                for (ours, theirs) in [(v.lit, &mesa_lit), (v.color, &mesa_color)] {
                    // A NaN on either side counts as infinitely far.
                    let d = (f64::from(ours[ch]) - theirs[ci][vi][ch]).abs();
                    let d = if d.is_nan() { f64::INFINITY } else { d };
                    if d > worst.0 {
                        worst = (d, ci, vi);
                    }
                }
            }
        }
    }
    println!(
        "extended states: max |illum − Mesa| = {:.3e} (case {}, vertex {}); {} with colour \
         material, {} with a modelview, {} without GL_NORMALIZE",
        worst.0, worst.1, worst.2, with[0], with[1], with[2]
    );
    assert!(worst.0 <= 5e-5, "{worst:?}");
    // The fixture covers what it is for.
    assert!(with.iter().all(|&n| n > 200), "{with:?}");
}
