//! The `illum` binary as a user runs it: outputs, exit codes, messages.

mod common;

use common::{illum, temp_dir};
use std::path::Path;
use std::process::Output;

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    (info.width, info.height)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn render_without_arguments_writes_the_phong_figure() {
    let d = temp_dir("default");
    let o = illum(&d, &["render", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&d.join("illum.png")), (960, 540));
    // No temporary file is left behind.
    let names: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn size_and_output_options() {
    let d = temp_dir("size");
    let o = illum(
        &d,
        &[
            "render",
            "-q",
            "--width",
            "64",
            "--height",
            "40",
            "-o",
            "small.png",
            "--model",
            "blinn-phong",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&d.join("small.png")), (64, 40));
}

#[test]
fn bad_scene_exits_2_with_file_line_column() {
    let d = temp_dir("bad");
    std::fs::write(
        d.join("bad.toml"),
        "[[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1\n",
    )
    .unwrap();
    let o = illum(&d, &["render", "bad.toml"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(
        e.contains("bad.toml:4:10: `object[0].radius` is -1: expected a number > 0"),
        "{e}"
    );
    assert!(!d.join("illum.png").exists());
    for (text, needle) in [
        ("[image\n", "bad.toml:1:"),
        ("[image]\nwidht = 3\n", "bad.toml:2:1: unknown key `widht`"),
        (
            "[image]\nwidth = 2.5\n",
            "bad.toml:2:9: `image.width`: wrong type",
        ),
        (
            "[material.m]\nn = -1\n",
            "bad.toml:2:5: `material.m.n` is -1",
        ),
        (
            "[material.m]\nkd = nan\n",
            "bad.toml:2:6: `material.m.kd` is [NaN, NaN, NaN]",
        ),
    ] {
        std::fs::write(d.join("bad.toml"), text).unwrap();
        let o = illum(&d, &["render", "bad.toml"]);
        assert_eq!(o.status.code(), Some(2), "{text}");
        assert!(stderr(&o).contains(needle), "{text}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
    }
}

#[test]
fn missing_scene_file_exits_2_naming_the_path() {
    let d = temp_dir("missing");
    let o = illum(&d, &["render", "no-such-scene.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("no-such-scene.toml: cannot read"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn unwritable_output_exits_1() {
    let d = temp_dir("unwritable");
    let o = illum(
        &d,
        &[
            "render",
            "-q",
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            "no/such/dir/out.png",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("no/such/dir/out.png: cannot write"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bad_arguments_exit_2_and_help_version_exit_0() {
    let d = temp_dir("args");
    assert_eq!(
        illum(&d, &["render", "--width", "0"]).status.code(),
        Some(2)
    );
    assert_eq!(
        illum(&d, &["render", "--model", "fong"]).status.code(),
        Some(2)
    );
    assert_eq!(illum(&d, &["frobnicate"]).status.code(), Some(2));
    let h = illum(&d, &["--help"]);
    assert_eq!(h.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&h.stdout).contains("render"));
    let v = illum(&d, &["--version"]);
    assert_eq!(v.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&v.stdout).contains(env!("CARGO_PKG_VERSION")));
}

#[test]
fn every_example_scene_renders_from_the_command_line() {
    let d = temp_dir("scenes");
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for entry in std::fs::read_dir(&scenes).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let out = d.join(path.file_stem().unwrap()).with_extension("png");
            let o = illum(
                &d,
                &[
                    "render",
                    "-q",
                    path.to_str().unwrap(),
                    "--width",
                    "48",
                    "--height",
                    "27",
                    "-o",
                    out.to_str().unwrap(),
                ],
            );
            assert!(o.status.success(), "{}: {}", path.display(), stderr(&o));
            assert_eq!(png_size(&out), (48, 27));
        }
    }
}

#[test]
fn an_obj_alone_is_framed_lit_and_can_be_dumped_as_a_scene() {
    let d = temp_dir("obj");
    let teapot = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/models/teapot.obj");
    std::fs::copy(&teapot, d.join("teapot.obj")).unwrap();
    let o = illum(
        &d,
        &[
            "render",
            "-q",
            "teapot.obj",
            "--width",
            "96",
            "--height",
            "72",
            "-o",
            "a.png",
            "--dump-scene",
            "teapot.toml",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&d.join("a.png")), (96, 72));
    let dumped = std::fs::read_to_string(d.join("teapot.toml")).unwrap();
    // The model path is relative to the dumped file, and the model gets the clay material.
    assert!(dumped.contains("path = \"teapot.obj\""), "{dumped}");
    assert!(dumped.contains("[material.clay]"), "{dumped}");
    // Rendering the dumped scene gives the same bytes.
    let o = illum(
        &d,
        &[
            "render",
            "-q",
            "teapot.toml",
            "--width",
            "96",
            "--height",
            "72",
            "-o",
            "b.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(d.join("a.png")).unwrap(),
        std::fs::read(d.join("b.png")).unwrap()
    );
}

/// Whether `err` shows a miette source pointer like a scene file's: a header naming `at`, the
/// line `line`, and under it a marker starting below `token`.
fn assert_points_at(err: &str, at: &str, line: &str, token: &str) {
    assert!(
        err.contains(&format!("{at}]")),
        "no pointer header `[{at}]`:\n{err}"
    );
    let lines: Vec<&str> = err.lines().collect();
    let i = lines
        .iter()
        .position(|l| l.ends_with(line))
        .unwrap_or_else(|| panic!("the line `{line}` is not shown:\n{err}"));
    let column = lines[i].chars().count() - line.chars().count()
        + line[..line.find(token).unwrap()].chars().count();
    let marker: Vec<char> = lines[i + 1].chars().collect();
    assert!(
        marker.get(column).is_some_and(|c| !c.is_whitespace())
            && marker.get(column - 1).is_some_and(|c| c.is_whitespace()),
        "no marker under `{token}` of `{line}`:\n{err}"
    );
}

#[test]
fn a_broken_obj_exits_2_naming_file_and_line() {
    let d = temp_dir("badobj");
    std::fs::write(d.join("bad.obj"), "v 0 0 0\nv 1 0 nan\n").unwrap();
    let o = illum(&d, &["render", "bad.obj"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("bad.obj:2:7:"), "{}", stderr(&o));
    assert_points_at(&stderr(&o), "bad.obj:2:7", "v 1 0 nan", "nan");
    // So does a face error in a file with a byte-order mark and CRLF lines, and one in the
    // OBJ edge cases (committed in tests/data/).
    std::fs::write(
        d.join("crlf.obj"),
        "\u{feff}v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 0\r\n",
    )
    .unwrap();
    let o = illum(&d, &["render", "crlf.obj"]);
    assert_eq!(o.status.code(), Some(2));
    assert_points_at(&stderr(&o), "crlf.obj:4:7", "f 1 2 0", "0");
    let zero = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/data/obj-edge-cases/issue-140-zero-face-idx.obj");
    assert!(
        zero.is_file(),
        "{} is missing: it is part of the repository",
        zero.display()
    );
    let o = illum(&d, &["render", zero.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert_points_at(
        &stderr(&o),
        "issue-140-zero-face-idx.obj:16:3",
        "f 0/0/0 1/1/0 3/3/0",
        "0/0/0",
    );
    std::fs::write(d.join("empty.obj"), "v 0 0 0\n").unwrap();
    let o = illum(&d, &["render", "empty.obj"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no faces"), "{}", stderr(&o));
}

#[test]
fn explain_prints_the_equation_with_numbers() {
    let d = temp_dir("explain");
    let o = illum(&d, &["explain", "--pixel", "480,270"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    for needle in [
        "N·L = 0.80322",
        "R·V = 0.796935",
        "0.796935^10 = 0.10333",
        "= 0.487281",
        "[124, 124, 124]",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in:\n{text}");
    }
    let o = illum(&d, &["explain", "--pixel", "480,270", "--json"]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(json["bytes"], serde_json::json!([124, 124, 124]));
    assert!(
        (json["samples"][0]["terms"]["lights"][0]["n_dot_l"]
            .as_f64()
            .unwrap()
            - 0.80322)
            .abs()
            < 1e-5
    );
    assert_eq!(
        illum(&d, &["explain", "--pixel", "960,0"]).status.code(),
        Some(2)
    );
    assert_eq!(
        illum(&d, &["explain", "--pixel", "12"]).status.code(),
        Some(2)
    );
}

#[test]
fn figures_are_listed_and_rendered_with_captions() {
    let d = temp_dir("figure");
    let o = illum(&d, &["figure", "--list"]);
    let list = String::from_utf8_lossy(&o.stdout);
    assert!(
        list.lines().count() >= 9
            && list.contains("phong-grid")
            && list.contains("attenuation-faces"),
        "{list}"
    );
    let o = illum(&d, &["figure", "-q", "phong-vs-blinn", "-o", "f.png"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(png_size(&d.join("f.png")).0 > 100);
    let caption = std::fs::read_to_string(d.join("f.txt")).unwrap();
    assert!(caption.contains("4n"), "{caption}");
    let o = illum(&d, &["figure", "no-such-figure"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("expected one of"), "{}", stderr(&o));
}

#[test]
fn passes_are_written_as_pngs_and_one_exr() {
    let d = temp_dir("passes");
    let o = illum(
        &d,
        &[
            "render",
            "-q",
            "--width",
            "32",
            "--height",
            "18",
            "--passes",
            "diffuse,specular,normal",
            "-o",
            "p.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["p.png", "p-diffuse.png", "p-specular.png", "p-normal.png"] {
        assert_eq!(png_size(&d.join(f)), (32, 18), "{f}");
    }
    let exr = std::fs::read(d.join("p.exr")).unwrap();
    assert_eq!(&exr[..4], &[0x76, 0x2f, 0x31, 0x01], "OpenEXR magic number");
    let o = illum(&d, &["render", "-q", "--passes", "diffuse,shine"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`shine`"), "{}", stderr(&o));
}
