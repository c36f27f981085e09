//! `illum::gl` against Mesa and against the OpenGL 1.5 spec.
//!
//! * Every vertex of `tests/fixtures/gl/cases.json` (1,000 random cases, 10,000 vertices) is
//!   lit by illum and compared with Mesa's output in `mesa.json` (within 5e-5 per channel).
//! * Each documented Mesa deviation (D1–D5, `tools/gl-reference/DEVIATIONS.md`) pins both
//!   Mesa's value (from `deviations-mesa.json`) and illum's, derived by hand from the spec.
//! * Simple cases are derived by hand; the GL_INVALID_VALUE range checks are errors.

use illum::gl::{evaluate, parse_cases, CaseColors, GlError};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// The conformance tolerance of issue 6 (llvmpipe's `pow` is good to about 1e-5).
const TOL: f64 = 5e-5;

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/fixtures/gl")
}

fn read(name: &str) -> String {
    let p = fixtures().join(name);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Light every case of a JSON text.
fn illum(text: &str) -> Vec<CaseColors> {
    parse_cases(text)
        .unwrap_or_else(|e| panic!("{e}"))
        .iter()
        .map(evaluate)
        .collect()
}

/// One case, one vertex: (lit, color).
fn one(text: &str) -> ([f32; 4], [f32; 4]) {
    let out = illum(text);
    assert_eq!(out.len(), 1);
    (out[0].vertices[0].lit, out[0].vertices[0].color)
}

/// One vertex of an output file: (lit, color).
type Colors = ([f64; 4], [f64; 4]);

/// Mesa's output file: per case, its name and per vertex (lit, color) as f64 (NaN for null).
fn mesa_output(text: &str) -> Vec<(String, Vec<Colors>)> {
    let doc: Value = serde_json::from_str(text).unwrap();
    let four = |v: &Value| -> [f64; 4] {
        let a = v.as_array().expect("a list of 4");
        assert_eq!(a.len(), 4);
        std::array::from_fn(|i| a[i].as_f64().unwrap_or(f64::NAN))
    };
    doc["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let verts = c["vertices"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| (four(&v["lit"]), four(&v["color"])))
                .collect();
            (c["name"].as_str().unwrap().to_owned(), verts)
        })
        .collect()
}

#[track_caller]
fn close4(actual: [f32; 4], expected: [f64; 4], tol: f64) {
    for c in 0..4 {
        assert!(
            (f64::from(actual[c]) - expected[c]).abs() <= tol,
            "channel {c}: got {actual:?}, expected {expected:?} (±{tol:e})"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Against Mesa: the committed fixtures
// ---------------------------------------------------------------------------------------------

#[test]
fn every_fixture_vertex_matches_mesa_within_5e_5() {
    let ours = illum(&read("cases.json"));
    let mesa = mesa_output(&read("mesa.json"));
    assert_eq!(ours.len(), mesa.len(), "case count");
    // (difference, case, vertex, channel) of the worst channel, for lit and for color.
    let mut worst = [(0.0f64, 0, 0, 0); 2];
    let mut vertices = 0;
    for (ci, (o, (name, m))) in ours.iter().zip(&mesa).enumerate() {
        assert_eq!(&o.name, name, "case {ci}");
        assert_eq!(
            o.vertices.len(),
            m.len(),
            "case {ci} ({name}): vertex count"
        );
        for (vi, (ov, (m_lit, m_color))) in o.vertices.iter().zip(m).enumerate() {
            vertices += 1;
            for (k, (a, b)) in [(ov.lit, m_lit), (ov.color, m_color)]
                .into_iter()
                .enumerate()
            {
                for ch in 0..4 {
                    let d = (f64::from(a[ch]) - b[ch]).abs();
                    // A NaN on either side is a mismatch.
                    let d = if d.is_nan() { f64::INFINITY } else { d };
                    if d > worst[k].0 {
                        worst[k] = (d, ci, vi, ch);
                    }
                }
            }
        }
    }
    assert_eq!(vertices, 10_000);
    for (k, key) in ["lit", "color"].into_iter().enumerate() {
        let (d, ci, vi, ch) = worst[k];
        println!(
            "{key}: max |illum − Mesa| = {d:.3e} at case {ci} ({:?}), vertex {vi}, channel {}",
            ours[ci].name,
            ["r", "g", "b", "a"][ch]
        );
        assert!(
            d <= TOL,
            "{key}: illum and Mesa differ by {d:e} > {TOL:e} at case {ci}, vertex {vi}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// The documented Mesa deviations: Mesa's value and illum's (the spec's), both pinned
// ---------------------------------------------------------------------------------------------

struct Deviation {
    /// illum's output, per vertex.
    illum: Vec<([f32; 4], [f32; 4])>,
    /// Mesa's, per vertex.
    mesa: Vec<Colors>,
}

/// The case of `deviations.json` whose name starts with `prefix`, lit by illum, and Mesa's
/// output for it from `deviations-mesa.json`.
fn deviation(prefix: &str) -> Deviation {
    let ours = illum(&read("deviations.json"));
    let mesa = mesa_output(&read("deviations-mesa.json"));
    let i = ours
        .iter()
        .position(|c| c.name.starts_with(prefix))
        .unwrap_or_else(|| panic!("no case {prefix:?} in deviations.json"));
    assert_eq!(mesa[i].0, ours[i].name);
    Deviation {
        illum: ours[i].vertices.iter().map(|v| (v.lit, v.color)).collect(),
        mesa: mesa[i].1.clone(),
    }
}

fn grey(x: f64) -> [f64; 4] {
    [x, x, x, 1.0]
}

/// Mesa gives `mesa`, illum gives `spec`, and the two are further apart than the tolerance.
#[track_caller]
fn pinned(illum: [f32; 4], mesa: [f64; 4], illum_expected: [f64; 4], mesa_expected: [f64; 4]) {
    close4(illum, illum_expected, 1e-6);
    for c in 0..4 {
        assert!(
            (mesa[c] - mesa_expected[c]).abs() <= 1e-6,
            "Mesa's fixture: channel {c} is {mesa:?}, DEVIATIONS.md says {mesa_expected:?}"
        );
    }
    assert!(
        (0..3).any(|c| (f64::from(illum[c]) - mesa[c]).abs() > TOL),
        "illum {illum:?} and Mesa {mesa:?} no longer differ"
    );
}

#[test]
fn d1_shininess_0_attenuated_or_spot_light() {
    // Spec (§2.14.1), first case: a_cs = 0, material a = d = 0, s = 1, s_rm = 0; light 0
    // (white) at the origin, k_0 = 2 → att = 1/2; vertex (0,0,−5), n = (0.8, 0, 0.6),
    // VP = (0,0,1): n·VP = 0.6 ≠ 0 → f = 1, (n·ĥ)^0 = 1; colour = att·1·1 = 0.5.
    // Mesa: 0.5·0.6^0.6 = 0.368011.
    let d = deviation("D1 shininess 0, attenuated point light");
    pinned(d.illum[0].0, d.mesa[0].0, grey(0.5), grey(0.368_011));
    pinned(d.illum[0].1, d.mesa[0].1, grey(0.5), grey(0.368_011));
    // Second case: the same with a spot light at the origin, axis −z, cutoff 45, exponent 0,
    // k_0 = 1: the vertex is on the axis, spot = 1^0 = 1, att = 1 → 1·(n·ĥ)^0 = 1.
    // Mesa: 0.6^0.6 = 0.736022.
    let d = deviation("D1 shininess 0, spot light");
    pinned(d.illum[0].0, d.mesa[0].0, grey(1.0), grey(0.736_022));
}

#[test]
fn d2_two_sided_zero_shininess_face_with_n_dot_h_negative() {
    // Spec: two-sided, front vertex, front s_rm = 0; light 0 at infinity along +x, VP = (1,0,0),
    // infinite viewer: ĥ = normalize((1,0,0) + (0,0,1)) = (0.7071, 0, 0.7071).
    // n = (0.6, 0, −0.8): n·VP = 0.6 → f = 1; n⊙ĥ = max(−0.1414, 0) = 0, and 0^0 = 1
    // (the spec has no special case); material s = 1, d = a = 0 → colour 1. Mesa: 0.
    let d = deviation("D2 two-sided");
    pinned(d.illum[0].0, d.mesa[0].0, grey(1.0), grey(0.0));
}

#[test]
fn d3_spot_cone_boundary_is_inside() {
    // Spec: spot light at the origin, axis (0,0,−1), cutoff 0; vertex (0,0,−4) on the axis:
    // P_pli V · ŝ = 1 ≥ cos 0 = 1 → spot = 1^0 = 1; n = (0,0,1), n·VP = 1, d = 1 → colour 1.
    // Mesa tests > (strictly): 0.
    let d = deviation("D3 spot cutoff 0");
    pinned(d.illum[0].0, d.mesa[0].0, grey(1.0), grey(0.0));
    // Cutoff 90, light at (0,0,−4), axis +x, vertex (0,2,−4), n = (0,−1,0): VP = (0,−1,0),
    // P_pli V · ŝ = (0,1,0)·(1,0,0) = 0 ≥ cos 90° = 0 → spot = 0^0 = 1; n·VP = 1 → colour 1.
    // Mesa (cos 90° = 6.1e-17 and >): 0.
    let d = deviation("D3 spot cutoff 90");
    pinned(d.illum[0].0, d.mesa[0].0, grey(1.0), grey(0.0));
}

#[test]
fn d4_colour_sum_is_clamped() {
    // Spec: separate specular; material d = s = 1, s_rm = 1, a = 0, a_cs = 0; light 0 at +z,
    // n = VP = ĥ = (0,0,1): primary = clamp(1·1) = 1, secondary = clamp(1·1^1) = 1.
    // lit (feedback) = the primary = 1 on both sides.
    // §3.9: the sum 1 + 1 is clamped to [0, 1] → colour 1. Mesa: 2.
    let d = deviation("D4 separate specular, primary + secondary > 1, no fog");
    close4(d.illum[0].0, grey(1.0), 1e-6);
    close4(d.mesa[0].0.map(|x| x as f32), grey(1.0), 1e-6);
    pinned(d.illum[0].1, d.mesa[0].1, grey(1.0), grey(2.0));
    // With linear fog 0..10 at |z| = 5, f = 0.5, fog colour 0: 0.5·1 + 0.5·0 = 0.5.
    // Mesa fogs the unclamped 2: 1.0.
    let d = deviation("D4 separate specular, primary + secondary > 1, linear fog");
    pinned(d.illum[0].1, d.mesa[0].1, grey(0.5), grey(1.0));
}

#[test]
fn d5_linear_fog_with_start_equal_to_end() {
    // Spec (§3.10): f = (e − c)/(e − s) with s = e = 5 divides by zero. illum takes the IEEE
    // quotient and clamps it: c = 1: 4/0 = +∞ → f = 1; c = 5: 0/0 = NaN, which illum's fog
    // counts as f = 1 (no fog, docs/scene-format.md); c = 5.1: −∞ → 0; c = 6: −∞ → 0.
    // Emission 1, fog colour 0, so colour = f: illum 1, 1, 0, 0. Mesa: clamp(c − s) = 0, 0,
    // 0.1, 1 (the sides swapped).
    let d = deviation("D5 linear fog");
    let illum_f = [1.0, 1.0, 0.0, 0.0];
    let mesa_f = [0.0, 0.0, 0.1, 1.0];
    for i in 0..4 {
        close4(d.illum[i].0, grey(1.0), 1e-6);
        close4(d.illum[i].1, grey(illum_f[i]), 1e-6);
        close4(d.mesa[i].1.map(|x| x as f32), grey(mesa_f[i]), 1e-6);
    }
    // They differ everywhere but nowhere agree on the side of the plane that is fogged.
    for i in [0, 1, 2, 3] {
        assert!((f64::from(d.illum[i].1[0]) - d.mesa[i].1[0]).abs() > TOL);
    }
}

// ---------------------------------------------------------------------------------------------
// Hand-derived cases
// ---------------------------------------------------------------------------------------------

#[test]
fn directional_light_head_on() {
    // lit = e + a_m·a_global + a_m·a_l + d_m·d_l·(n·L) + s_m·s_l·(n·h)^s with n = L = h = z
    // (light 0 at infinity along +z, infinite viewer), per channel:
    //   r: 0.1 + 0.3·0.2 + 0.3·0.1 + 0.5·1·1    + 0.25·1·1 = 0.94
    //   g: 0   + 0.2·0.2 + 0.2·0.2 + 0.4·0.5·1  + 0.1·1·1  = 0.38
    //   b: 0   + 0.1·0.2 + 0.1·0.3 + 0.3·0.25·1 + 0·0.5    = 0.125
    //   a: the material's diffuse alpha, 0.6.
    let (lit, color) = one(
        r#"{"material": {"emission": [0.1, 0, 0, 1], "ambient": [0.3, 0.2, 0.1, 1],
                         "diffuse": [0.5, 0.4, 0.3, 0.6], "specular": [0.25, 0.1, 0, 1],
                         "shininess": 20},
            "lights": [{"ambient": [0.1, 0.2, 0.3, 1], "diffuse": [1, 0.5, 0.25, 1],
                        "specular": [1, 1, 0.5, 1]}],
            "vertices": [{"position": [0, 0, -5]}]}"#,
    );
    close4(lit, [0.94, 0.38, 0.125, 0.6], 1e-6);
    assert_eq!(lit, color, "no fog, no separate specular: color = lit");
}

#[test]
fn gl_defaults_light_0_white_other_lights_black() {
    // Default material (a = 0.2, d = 0.8, s = 0), a_cs = 0.2, light 0 from +z: 0.04 + 0.8 = 0.84.
    let (lit, _) = one(r#"{"lights": [{}], "vertices": [{"position": [0, 0, -5]}]}"#);
    close4(lit, grey(0.84), 1e-6);
    // No lights at all: only a_m·a_cs = 0.04.
    let (lit, _) = one(r#"{"vertices": [{"position": [0, 0, -5]}]}"#);
    close4(lit, grey(0.04), 1e-6);
    // Light 0 made black, light 1 left at its defaults — black too, so nothing is added.
    let (lit, _) = one(
        r#"{"lights": [{"diffuse": [0, 0, 0, 1]}, {}], "vertices": [{"position": [0, 0, -5]}]}"#,
    );
    close4(lit, grey(0.04), 1e-6);
    // Light 1 with a white diffuse and otherwise defaults: at +z at infinity like light 0.
    let (lit, _) = one(
        r#"{"lights": [{"diffuse": [0, 0, 0, 1]}, {"diffuse": [1, 1, 1, 1]}],
            "vertices": [{"position": [0, 0, -5]}]}"#,
    );
    close4(lit, grey(0.84), 1e-6);
}

#[test]
fn point_light_attenuation_is_not_clamped() {
    // Light at (6, 0, −2, 2) = (3, 0, −1); vertex (0, 0, −5): VP = (3, 0, 4)/5, d = 5;
    // k = (1, 0.1, 0.02): att = 1/(1 + 0.5 + 0.5) = 0.5. n = z: n·VP = 0.8; infinite viewer
    // ĥ = normalize(0.6, 0, 1.8): n·ĥ = 1.8/√3.6 = 0.948683, squared 0.9.
    // a_cs = 0, a_m = 0, d_m = 1, s_m = 0.5, s = 2: 0.5·(0.8 + 0.5·0.9) = 0.625.
    let (lit, _) = one(r#"{"light_model": {"ambient": [0, 0, 0, 1]},
            "material": {"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1],
                         "specular": [0.5, 0.5, 0.5, 1], "shininess": 2},
            "lights": [{"position": [6, 0, -2, 2], "constant_attenuation": 1,
                        "linear_attenuation": 0.1, "quadratic_attenuation": 0.02}],
            "vertices": [{"position": [0, 0, -5]}]}"#);
    close4(lit, grey(0.625), 1e-6);
    // k_0 = 0.5: att = 2, not min(1, 2): d_l = 0.25, head-on → 2·0.25 = 0.5.
    let (lit, _) = one(r#"{"light_model": {"ambient": [0, 0, 0, 1]},
            "material": {"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1]},
            "lights": [{"position": [0, 0, 0, 1], "constant_attenuation": 0.5,
                        "diffuse": [0.25, 0.25, 0.25, 1]}],
            "vertices": [{"position": [0, 0, -5]}]}"#);
    close4(lit, grey(0.5), 1e-6);
}

#[test]
fn local_viewer_moves_the_half_vector() {
    // Light 0 from +z (VP = z), n = z, vertex (3, 0, −4), material s = 0.5, s_rm = 2, nothing
    // else. Infinite viewer: ĥ = z → 0.5·1 = 0.5. Local viewer: VP_e = normalize(−P) =
    // (−0.6, 0, 0.8), ĥ = normalize(−0.6, 0, 1.8), n·ĥ = 0.948683, squared 0.9 → 0.45.
    let case = |local: bool| {
        format!(
            r#"{{"light_model": {{"ambient": [0, 0, 0, 1], "local_viewer": {local}}},
                "material": {{"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1],
                             "specular": [0.5, 0.5, 0.5, 1], "shininess": 2}},
                "lights": [{{}}], "vertices": [{{"position": [3, 0, -4]}}]}}"#
        )
    };
    close4(one(&case(false)).0, grey(0.5), 1e-6);
    close4(one(&case(true)).0, grey(0.45), 1e-6);
}

#[test]
fn spot_lights_positional_and_at_infinity() {
    // Spot at the origin, axis (0,0,−1), exponent 2; vertex (3, 0, −4), n = z:
    // VP = (−0.6, 0, 0.8), P_pli V · ŝ = 0.8. Cutoff 45: 0.8 ≥ 0.7071 → spot = 0.64;
    // n·VP = 0.8, d = 1 → 0.512. Cutoff 30: 0.8 < 0.8660 → 0.
    let case = |cutoff: u32, position: &str, axis: &str| {
        format!(
            r#"{{"light_model": {{"ambient": [0, 0, 0, 1]}},
                "material": {{"ambient": [0, 0, 0, 1], "diffuse": [1, 1, 1, 1]}},
                "lights": [{{"position": {position}, "spot_direction": {axis},
                            "spot_cutoff": {cutoff}, "spot_exponent": 2}}],
                "vertices": [{{"position": [3, 0, -4]}}]}}"#
        )
    };
    close4(
        one(&case(45, "[0, 0, 0, 1]", "[0, 0, -1]")).0,
        grey(0.512),
        1e-6,
    );
    close4(
        one(&case(30, "[0, 0, 0, 1]", "[0, 0, -1]")).0,
        grey(0.0),
        1e-6,
    );
    // At infinity (w = 0) along +z, axis (0, −0.6, −0.8) (given at twice its length: GL
    // normalizes it): VP = z, P_pli V · ŝ = 0.8 → spot = 0.64 at cutoff 45 (GL applies spot_i
    // to every light); n·VP = 1 → 0.64. At cutoff 30: outside → 0.
    close4(
        one(&case(45, "[0, 0, 1, 0]", "[0, -1.2, -1.6]")).0,
        grey(0.64),
        1e-6,
    );
    close4(
        one(&case(30, "[0, 0, 1, 0]", "[0, -1.2, -1.6]")).0,
        grey(0.0),
        1e-6,
    );
}

#[test]
fn two_sided_lighting_and_back_faces_without_it() {
    // Light 0 from +z; front material red, back material green (d only). A back vertex with
    // n = (0,0,−1): under two_side it takes the back material and −n = z → (0, 1, 0).
    // Without two_side it takes the front material and n as given: n·VP = −1 → black.
    let case = |two_side: bool, normal: &str, side: &str| {
        format!(
            r#"{{"light_model": {{"ambient": [0, 0, 0, 1], "two_side": {two_side}}},
                "material": {{"ambient": [0, 0, 0, 1], "diffuse": [1, 0, 0, 1]}},
                "back_material": {{"ambient": [0, 0, 0, 1], "diffuse": [0, 1, 0, 0.5]}},
                "lights": [{{}}],
                "vertices": [{{"position": [0, 0, -5], "normal": {normal}, "side": "{side}"}}]}}"#
        )
    };
    close4(
        one(&case(true, "[0, 0, -1]", "back")).0,
        [0.0, 1.0, 0.0, 0.5],
        1e-6,
    );
    close4(
        one(&case(false, "[0, 0, -1]", "back")).0,
        [0.0, 0.0, 0.0, 1.0],
        1e-6,
    );
    // A back vertex facing the light without two_side: front material, lit → (1, 0, 0).
    close4(
        one(&case(false, "[0, 0, 1]", "back")).0,
        [1.0, 0.0, 0.0, 1.0],
        1e-6,
    );
    // A front vertex under two_side: front material, n as given.
    close4(
        one(&case(true, "[0, 0, 1]", "front")).0,
        [1.0, 0.0, 0.0, 1.0],
        1e-6,
    );
}

#[test]
fn separate_specular_colour_sum_and_fog() {
    // Light 0 head-on: primary = d = 0.5, secondary = s·1^1 = 0.25. lit = 0.5 (feedback: no
    // specular); colour sum 0.75; linear fog 0..10 at |z| = 5: f = 0.5, fog colour
    // (1, 0.5, 0) → 0.5·0.75 + 0.5·(1, 0.5, 0) = (0.875, 0.625, 0.375); alpha stays 0.8.
    let fog = |f: &str| {
        format!(
            r#"{{"light_model": {{"ambient": [0, 0, 0, 1], "separate_specular": true}},
                "material": {{"ambient": [0, 0, 0, 1], "diffuse": [0.5, 0.5, 0.5, 0.8],
                             "specular": [0.25, 0.25, 0.25, 1], "shininess": 1}},
                "lights": [{{}}], "fog": {f},
                "vertices": [{{"position": [0, 0, -5]}}]}}"#
        )
    };
    let (lit, color) = one(&fog(
        r#"{"mode": "linear", "start": 0, "end": 10, "color": [1, 0.5, 0, 0.3]}"#,
    ));
    close4(lit, [0.5, 0.5, 0.5, 0.8], 1e-6);
    close4(color, [0.875, 0.625, 0.375, 0.8], 1e-6);
    // exp, density 0.1 at |z| = 5: f = e^−0.5 = 0.60653066; fog colour 0 → 0.75·f = 0.45489800.
    let (_, color) = one(&fog(r#"{"mode": "exp", "density": 0.1}"#));
    close4(color, [0.454_898, 0.454_898, 0.454_898, 0.8], 1e-6);
    // exp2: f = e^−(0.5²) = 0.77880078 → 0.58410059.
    let (_, color) = one(&fog(r#"{"mode": "exp2", "density": 0.1}"#));
    close4(color, [0.584_100_6, 0.584_100_6, 0.584_100_6, 0.8], 1e-6);
    // fog absent: the colour sum alone.
    let (_, color) = one(&fog("null"));
    close4(color, [0.75, 0.75, 0.75, 0.8], 1e-6);
    // Fog uses |z_e|, and the fog colour is clamped to [0, 1]: emission 1 only, linear 0..10,
    // vertex behind the eye at z = +3: f = 0.7; fog colour (2, −1, 0.5) → (1, 0, 0.5):
    // 0.7 + 0.3·(1, 0, 0.5) = (1, 0.7, 0.85).
    let (_, color) = one(r#"{"light_model": {"ambient": [0, 0, 0, 1]},
            "material": {"ambient": [0, 0, 0, 1], "diffuse": [0, 0, 0, 1], "emission": [1, 1, 1, 1]},
            "fog": {"mode": "linear", "start": 0, "end": 10, "color": [2, -1, 0.5, 1]},
            "vertices": [{"position": [0, 0, 3]}]}"#);
    close4(color, [1.0, 0.7, 0.85, 1.0], 1e-6); // alpha: the diffuse alpha, 1
}

#[test]
fn lit_colour_and_alpha_are_clamped_per_vertex() {
    // Emission (2, −1, 0.5) alone: clamped to (1, 0, 0.5); diffuse alpha 1.5 → 1.
    let (lit, color) = one(r#"{"light_model": {"ambient": [0, 0, 0, 1]},
            "material": {"emission": [2, -1, 0.5, 1], "diffuse": [0, 0, 0, 1.5]},
            "vertices": [{"position": [0, 0, -1]}]}"#);
    close4(lit, [1.0, 0.0, 0.5, 1.0], 0.0);
    assert_eq!(lit, color);
    let (lit, _) = one(
        r#"{"material": {"diffuse": [0, 0, 0, -0.5]}, "vertices": [{"position": [0, 0, -1]}]}"#,
    );
    assert_eq!(lit[3], 0.0);
}

#[test]
fn normals_are_normalized() {
    // GL_NORMALIZE: n = (0, 0, 7) lights like (0, 0, 1): default state, light 0 → 0.84.
    let (lit, _) =
        one(r#"{"lights": [{}], "vertices": [{"position": [0, 0, -5], "normal": [0, 0, 7]}]}"#);
    close4(lit, grey(0.84), 1e-6);
}

#[test]
fn one_case_or_a_list_and_names() {
    let a = illum(r#"{"name": "x", "vertices": [{"position": [0, 0, -1]}]}"#);
    let b = illum(
        r#"{"cases": [{"name": "x", "vertices": [{"position": [0, 0, -1]}]}, {"vertices": [{"position": [0, 0, -1]}]}]}"#,
    );
    assert_eq!(a[0], b[0]);
    assert_eq!(b[1].name, "case 1");
    assert!(illum(r#"{"cases": []}"#).is_empty());
}

// ---------------------------------------------------------------------------------------------
// Errors: GL_INVALID_VALUE and malformed input
// ---------------------------------------------------------------------------------------------

/// The input with `light` as the only light of the second case (named "bad").
fn with_light(light: &str) -> String {
    format!(
        r#"{{"cases": [{{"name": "ok", "vertices": [{{"position": [0, 0, -1]}}]}},
                      {{"name": "bad", "lights": [{{}}, {light}], "vertices": [{{"position": [0, 0, -1]}}]}}]}}"#
    )
}

#[track_caller]
fn invalid(text: &str, key: &str, message: &str) {
    match parse_cases(text) {
        Err(e @ GlError::Case { .. }) => {
            let GlError::Case {
                index,
                name,
                key: k,
                ..
            } = &e
            else {
                unreachable!()
            };
            assert_eq!(k.as_deref(), Some(key), "{e}");
            let shown = e.to_string();
            let label = match name {
                Some(n) => format!("case {index} (\"{n}\"): "),
                None => format!("case {index}: "),
            };
            assert!(shown.starts_with(&label), "{shown}");
            assert!(shown.contains(message), "{shown:?} lacks {message:?}");
        }
        other => panic!("expected an error about {key}, got {other:?}"),
    }
}

#[test]
fn out_of_range_values_are_gl_invalid_value() {
    let shininess = |m: &str, v: &str| {
        format!(
            r#"{{"name": "s", "{m}": {{"shininess": {v}}}, "vertices": [{{"position": [0, 0, -1]}}]}}"#
        )
    };
    invalid(
        &shininess("material", "128.5"),
        "material.shininess",
        "material.shininess = 128.5 is outside [0, 128] (GL_INVALID_VALUE)",
    );
    invalid(
        &shininess("material", "-1"),
        "material.shininess",
        "material.shininess = -1 is outside [0, 128]",
    );
    invalid(
        &shininess("back_material", "129"),
        "back_material.shininess",
        "back_material.shininess = 129 is outside [0, 128]",
    );
    assert!(parse_cases(&shininess("material", "128")).is_ok());
    assert!(parse_cases(&shininess("material", "0")).is_ok());

    for (light, key, msg) in [
        (
            r#"{"spot_cutoff": 91}"#,
            "lights[1].spot_cutoff",
            "lights[1].spot_cutoff = 91 is outside [0, 90] and not 180 (GL_INVALID_VALUE)",
        ),
        (
            r#"{"spot_cutoff": -0.5}"#,
            "lights[1].spot_cutoff",
            "= -0.5 is outside [0, 90] and not 180",
        ),
        (
            r#"{"spot_cutoff": 179}"#,
            "lights[1].spot_cutoff",
            "= 179 is outside [0, 90] and not 180",
        ),
        (
            r#"{"spot_exponent": 128.25}"#,
            "lights[1].spot_exponent",
            "lights[1].spot_exponent = 128.25 is outside [0, 128] (GL_INVALID_VALUE)",
        ),
        (
            r#"{"spot_exponent": -2}"#,
            "lights[1].spot_exponent",
            "= -2 is outside [0, 128]",
        ),
        (
            r#"{"constant_attenuation": -1}"#,
            "lights[1].constant_attenuation",
            "lights[1].constant_attenuation = -1 is negative (GL_INVALID_VALUE)",
        ),
        (
            r#"{"linear_attenuation": -0.1}"#,
            "lights[1].linear_attenuation",
            "= -0.1 is negative",
        ),
        (
            r#"{"quadratic_attenuation": -3}"#,
            "lights[1].quadratic_attenuation",
            "= -3 is negative",
        ),
    ] {
        invalid(&with_light(light), key, msg);
    }
    for ok in [
        r#"{"spot_cutoff": 180}"#,
        r#"{"spot_cutoff": 90}"#,
        r#"{"spot_cutoff": 0}"#,
        r#"{"spot_exponent": 128}"#,
        r#"{"constant_attenuation": 0, "linear_attenuation": 1}"#,
    ] {
        assert!(parse_cases(&with_light(ok)).is_ok(), "{ok}");
    }
    invalid(
        r#"{"fog": {"density": -0.5}, "vertices": [{"position": [0, 0, -1]}]}"#,
        "fog.density",
        "case 0: fog.density = -0.5 is negative (GL_INVALID_VALUE)",
    );
}

#[test]
fn other_input_errors_name_the_case_and_the_key() {
    let nine = ["{}"; 9].join(", ");
    invalid(
        &format!(r#"{{"lights": [{nine}], "vertices": [{{"position": [0, 0, -1]}}]}}"#),
        "lights",
        "lights has 9 entries; GL_MAX_LIGHTS is 8",
    );
    invalid(
        r#"{"name": "z", "vertices": [{"position": [0, 0, -1], "normal": [0, 0, 0]}]}"#,
        "vertices[0].normal",
        "vertices[0].normal is the zero vector",
    );
    invalid(
        r#"{"vertices": []}"#,
        "vertices",
        "vertices must be a non-empty list",
    );
    invalid(
        r#"{"material": {"ambient": [1e39, 0, 0, 1]}, "vertices": [{"position": [0, 0, -1]}]}"#,
        "material.ambient[0]",
        "must be finite",
    );
}

#[test]
fn unknown_keys_and_wrong_types_name_the_case_and_the_position() {
    let text = "{\"cases\": [\n  {\"vertices\": [{\"position\": [0, 0, -1]}]},\n  {\"name\": \"typo\", \"material\": {\"shinyness\": 3},\n   \"vertices\": [{\"position\": [0, 0, -1]}]}\n]}";
    let e = parse_cases(text).unwrap_err();
    let s = e.to_string();
    assert!(s.starts_with("case 1 (\"typo\"): line 3 column "), "{s}");
    assert!(s.contains("unknown field `shinyness`"), "{s}");
    for (case, what) in [
        (
            r#"{"vertices": [{"position": [0, 0]}]}"#,
            "invalid length 2",
        ),
        (
            r#"{"vertices": [{"position": [0, 0, "a"]}]}"#,
            "invalid type: string",
        ),
        (
            r#"{"vertices": [{"position": [0, 0, -1], "side": "left"}]}"#,
            "unknown variant `left`",
        ),
        (
            r#"{"light_model": {"two_side": 1}, "vertices": [{"position": [0, 0, -1]}]}"#,
            "invalid type: integer",
        ),
        (
            r#"{"material": null, "vertices": [{"position": [0, 0, -1]}]}"#,
            "invalid type: null",
        ),
        (
            r#"{"fog": {"mode": "fast"}, "vertices": [{"position": [0, 0, -1]}]}"#,
            "unknown variant `fast`",
        ),
        (
            r#"{"vertices": [{"normal": [0, 0, 1]}]}"#,
            "missing field `position`",
        ),
        (r#"{"name": "n"}"#, "missing field `vertices`"),
    ] {
        let e = parse_cases(case).unwrap_err();
        assert!(
            matches!(
                e,
                GlError::Case {
                    index: 0,
                    line: Some(1),
                    ..
                }
            ),
            "{case}: {e:?}"
        );
        assert!(e.to_string().contains(what), "{case}: {e}");
    }
}

#[test]
fn malformed_json_names_line_and_column() {
    let e = parse_cases("{\"cases\": [\n  {\"vertices\": [}\n]}").unwrap_err();
    assert!(
        matches!(
            e,
            GlError::Syntax {
                line: 2,
                column: 17,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("line 2 column 17: "), "{e}");
    assert!(matches!(parse_cases("[1, 2]"), Err(GlError::Shape(_))));
    assert!(matches!(
        parse_cases(r#"{"cases": 3}"#),
        Err(GlError::Shape(_))
    ));
    assert!(matches!(
        parse_cases(r#"{"cases": [], "extra": 1}"#),
        Err(GlError::Shape(_))
    ));
}
