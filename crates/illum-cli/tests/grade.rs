//! `illum grade` as a teacher runs it: exit codes, the text, the JSON schema, the heat map,
//! Gradescope's results, --mistake and --make-assignment.

mod common;

use common::{illum, temp_dir};
use std::path::Path;

fn scenes() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes"))
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn a_mistaken_image_is_graded_with_its_evidence_and_exit_status_3() {
    let d = temp_dir("grade-mistake");
    let scene = scenes().join("colored.toml");
    let scene = scene.to_str().unwrap();
    let size = ["--set", "image.width=160", "--set", "image.height=90"];
    // What a renderer that forgets O_d on the highlight draws.
    let mut args = vec![
        "grade",
        scene,
        "--mistake",
        "specular-times-od",
        "-o",
        "s.png",
    ];
    args.extend(size);
    let o = illum(&d, &args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let mut args = vec![
        "grade",
        scene,
        "s.png",
        "--json",
        "--heatmap",
        "heat.png",
        "--gradescope",
        "results.json",
    ];
    args.extend(size);
    let o = illum(&d, &args);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "mismatch");
    let first = &v["diagnoses"][0];
    assert_eq!(first["id"], "specular-times-od", "{v:#}");
    assert_eq!(first["parts"][0], "specular");
    for key in [
        "confidence",
        "margin",
        "terms",
        "pixel",
        "expected",
        "observed",
    ] {
        assert!(!first[key].is_null(), "{key} missing: {first}");
    }
    assert!(first["confidence"].as_f64().unwrap() > 0.9);
    // The heat map is the image's size; Gradescope fails the specular part alone.
    let heat = png::Decoder::new(std::fs::File::open(d.join("heat.png")).unwrap())
        .read_info()
        .unwrap();
    assert_eq!((heat.info().width, heat.info().height), (160, 90));
    let results: serde_json::Value =
        serde_json::from_slice(&std::fs::read(d.join("results.json")).unwrap()).unwrap();
    let failed: Vec<&str> = results["tests"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["status"] == "failed")
        .map(|t| t["name"].as_str().unwrap())
        .collect();
    assert_eq!(failed, ["specular"]);
    assert_eq!(results["score"], 7.0);
    assert_eq!(results["max_score"], 8.0);
    // The text names the mistake, its formula and explains the pixel.
    let mut args = vec!["grade", scene, "s.png"];
    args.extend(size);
    let o = illum(&d, &args);
    let out = text(&o.stdout);
    assert!(out.contains("1. specular-times-od"), "{out}");
    assert!(out.contains("k_s O_d S where k_s O_s S belongs"), "{out}");
    assert!(out.contains("illum's explanation of that pixel"), "{out}");
}

#[test]
fn illums_own_render_matches_and_a_wrong_size_is_bad_input() {
    let d = temp_dir("grade-match");
    let scene = scenes().join("depth-cue.toml");
    let scene = scene.to_str().unwrap();
    let o = illum(
        &d,
        &[
            "render", scene, "--width", "120", "--height", "80", "-o", "r.png", "-q",
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let size = ["--set", "image.width=120", "--set", "image.height=80"];
    let mut args = vec!["grade", scene, "r.png"];
    args.extend(size);
    let o = illum(&d, &args);
    assert!(o.status.success(), "{}{}", text(&o.stdout), text(&o.stderr));
    assert!(text(&o.stdout).starts_with("matches"));
    let o = illum(&d, &["grade", scene, "r.png"]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("r.png is 120×80 pixels, but the scene renders"),
        "{e}"
    );
    let o = illum(&d, &["grade", scene, "r.png", "--tolerance", "2"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("expected BYTES,PERCENT"));
}

#[test]
fn make_assignment_writes_a_scene_that_loads_and_separates_every_pair() {
    let d = temp_dir("grade-assignment");
    let o = illum(&d, &["grade", "--make-assignment", "a.toml", "-q"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("every mistake of the catalogue changes this scene's image"),
        "{out}"
    );
    assert!(out.contains("weakest pair:"), "{out}");
    let o = illum(&d, &["render", "a.toml", "-o", "a.png", "-q"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    // From an example scene: what it lacks added, written, and what still cannot be told
    // apart reported (exit 3 when something is left).
    let grid = scenes().join("phong-grid.toml");
    let o = illum(
        &d,
        &[
            "grade",
            "--make-assignment",
            "b.toml",
            "--from",
            grid.to_str().unwrap(),
            "--set",
            "image.width=320",
            "--set",
            "image.height=180",
            "-q",
        ],
    );
    let out = text(&o.stdout);
    assert!(out.contains("added to the scene:"), "{out}");
    assert!(out.contains("sRGB output (gamma-missing)"), "{out}");
    let left = out.contains("cannot show:") || out.contains("cannot tell apart:");
    assert_eq!(o.status.code(), Some(if left { 3 } else { 0 }), "{out}");
    let written = std::fs::read_to_string(d.join("b.toml")).unwrap();
    assert!(written.contains("encoding = \"srgb\""), "{written}");
    assert!(written.contains("[depth_cue]"), "{written}");
    // The proposed scene renders (its meshes, if any, are relative to the original's folder).
    let o = illum(&d, &["render", "b.toml", "-o", "b.png", "-q"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}
