//! `illum shader` as a user runs it: files written, what goes to stdout, exit codes, and the
//! same errors as `illum shade`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn illum(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_illum"))
        .args(args)
        .output()
        .expect("cannot run illum")
}

/// The error message on stderr as one line: miette wraps long messages and draws a gutter.
fn message(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr)
        .lines()
        .map(|l| l.trim().trim_start_matches(['×', '│']).trim())
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

fn temp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("shader-cli-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn repo(p: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(p)
        .display()
        .to_string()
}

#[test]
fn writes_a_vertex_and_fragment_shader_and_the_uniform_values() {
    let dir = temp("files");
    let state = dir.join("state.json");
    std::fs::write(&state, r#"{"lights": [{"position": [0, 0, 2, 1]}]}"#).unwrap();
    let s = state.to_str().unwrap();
    let out = dir.join("out");
    let o = illum(&[
        "shader",
        s,
        "--target",
        "es300",
        "--uniforms",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", message(&o));
    let vert = std::fs::read_to_string(out.join("illum.vert")).unwrap();
    assert!(vert.starts_with("#version 300 es\n"));
    assert!(std::fs::read_to_string(out.join("illum.frag"))
        .unwrap()
        .contains("illum_FragColor"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("illum.uniforms.json")).unwrap())
            .unwrap();
    assert_eq!(json["blocks"][0]["layout"], "std140");
    // WGSL: one module; --stage is refused for it.
    let o = illum(&["shader", s, "--target", "wgsl", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", message(&o));
    assert!(std::fs::read_to_string(out.join("illum.wgsl"))
        .unwrap()
        .contains("@vertex"));
    let o = illum(&[
        "shader", s, "--target", "wgsl", "--stage", "vertex", "-o", "-",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        message(&o).contains("a WGSL module holds both entry points"),
        "{}",
        message(&o)
    );
}

#[test]
fn one_stage_to_standard_output() {
    let dir = temp("stdout");
    let state = dir.join("state.json");
    std::fs::write(&state, r#"{"lights": [{}]}"#).unwrap();
    let o = illum(&[
        "shader",
        state.to_str().unwrap(),
        "--target",
        "glsl120",
        "--stage",
        "fragment",
        "-o",
        "-",
    ]);
    assert!(o.status.success(), "{}", message(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.starts_with("#version 120\n"), "{text}");
    assert!(text.contains("#define illum_FragColor gl_FragColor"));
    assert!(!text.contains("attribute"), "only the fragment shader");
}

#[test]
fn bad_state_gets_illum_shades_error() {
    let dir = temp("bad");
    let state = dir.join("bad.json");
    let text = r#"{"cases": [{"name": "shiny", "material": {"shininess": 200},
        "vertices": [{"position": [0, 0, -1]}]}]}"#;
    std::fs::write(&state, text).unwrap();
    let p = state.to_str().unwrap();
    let shader = illum(&["shader", p, "--target", "glsl330", "-o", "-"]);
    let shade = illum(&["shade", p]);
    assert_eq!(shader.status.code(), Some(2));
    assert_eq!(shade.status.code(), Some(2));
    let want = format!(
        "{p}: case 0 (\"shiny\"): material.shininess = 200 is outside [0, 128] (GL_INVALID_VALUE)"
    );
    assert_eq!(message(&shader), want);
    assert_eq!(message(&shade), want);
    assert!(shader.stdout.is_empty());
}

#[test]
fn a_scene_and_its_geometry() {
    let dir = temp("scene");
    let obj = dir.join("grid.obj");
    let o = illum(&[
        "shader",
        &repo("scenes/phong-grid.toml"),
        "--target",
        "glsl330",
        "--geometry",
        obj.to_str().unwrap(),
        "-o",
        dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", message(&o));
    let text = std::fs::read_to_string(&obj).unwrap();
    // 15 spheres of 64 stacks × 128 slices: 2 · 128 · 63 triangles each (the polar rows are
    // fans), one `usemtl` each.
    let faces = text.lines().filter(|l| l.starts_with("f ")).count();
    assert_eq!(faces, 15 * 2 * 128 * 63);
    assert_eq!(
        text.lines().filter(|l| l.starts_with("usemtl ")).count(),
        15
    );
    // The orthographic camera: height 8 at 960 × 540, so x' = x / (8 · 960/540 / 2) = 0.140625 x.
    let proj = text
        .lines()
        .find(|l| l.starts_with("# illum_Projection "))
        .unwrap();
    assert!(
        proj.starts_with("# illum_Projection 0.140625 0.0 0.0 0.0 0.0 0.25 "),
        "{proj}"
    );
    let materials = std::fs::read_to_string(dir.join("illum.materials.json")).unwrap();
    assert!(materials.contains("\"ks2_n4\""));
    // What a shader cannot do is refused, naming the key.
    let scene = dir.join("shadows.toml");
    std::fs::write(
        &scene,
        "[shading]\nshadows = true\n[[light]]\nkind = \"point\"\nposition = [0, 5, 5]\n\
         [[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n",
    )
    .unwrap();
    let o = illum(&[
        "shader",
        scene.to_str().unwrap(),
        "--target",
        "glsl330",
        "-o",
        "-",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        message(&o).contains("shading.shadows: a shader casts no shadow rays"),
        "{}",
        message(&o)
    );
}
