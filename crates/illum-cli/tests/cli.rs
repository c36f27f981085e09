//! The `illum` binary as a user runs it: outputs, exit codes, messages.

mod common;

use common::{illum, temp_dir};
use std::path::Path;
use std::process::{Command, Output};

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

/// A box from (1, 2, 3) to (3, 4, 5): its centre C is (2, 3, 4) and half its diagonal r is √3,
/// so every view puts the eye at distance d = 0.9·√3 / sin 20° from C (docs/scene-format.md,
/// "OBJ files on the command line").
const BOX_OBJ: &str = "v 1 2 3\nv 3 2 3\nv 3 4 3\nv 1 4 3\nv 1 2 5\nv 3 2 5\nv 3 4 5\nv 1 4 5\n\
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 4 8 7 3\nf 1 5 8 4\nf 2 3 7 6\n";

/// The dumped scene's `[camera]` eye, look_at and up and its two lights' directions.
fn dumped_frame(path: &Path) -> [[f64; 3]; 5] {
    let text = std::fs::read_to_string(path).unwrap();
    let v: toml::Value = toml::from_str(&text).unwrap();
    let vec3 = |x: &toml::Value| -> [f64; 3] {
        let a = x.as_array().unwrap();
        [0, 1, 2].map(|i| {
            a[i].as_float()
                .or(a[i].as_integer().map(|n| n as f64))
                .unwrap()
        })
    };
    let camera = &v["camera"];
    let lights = v["light"].as_array().unwrap();
    [
        vec3(&camera["eye"]),
        vec3(&camera["look_at"]),
        vec3(&camera["up"]),
        vec3(&lights[0]["direction"]),
        vec3(&lights[1]["direction"]),
    ]
}

fn assert_near(what: &str, got: [f64; 3], expected: [f64; 3]) {
    let off = (0..3)
        .map(|i| (got[i] - expected[i]).abs())
        .fold(0.0, f64::max);
    assert!(off < 1e-4, "{what}: got {got:?}, expected {expected:?}");
}

#[test]
fn up_and_view_put_the_camera_where_the_docs_say() {
    let d = temp_dir("views");
    std::fs::write(d.join("box.obj"), BOX_OBJ).unwrap();
    let dist = 0.9 * 3f64.sqrt() / 20f64.to_radians().sin();
    let s = dist / 3f64.sqrt();
    // (arguments, eye, camera up): each worked out from the frame of the axis (y: right x,
    // front z; z: right x, front −y; −z: x, +y; −y: x, −z; x: right −y, front z; −x: y, z)
    // and the view (front: along front; back: −front; left: −right; right: +right; top: up,
    // with −front as the camera's up; iso: right + up + front).
    let cases: [(&[&str], [f64; 3], [f64; 3]); 8] = [
        (
            &["--up", "y", "--view", "right"],
            [2.0 + dist, 3.0, 4.0],
            [0.0, 1.0, 0.0],
        ),
        (
            &["--up", "z", "--view", "front"],
            [2.0, 3.0 - dist, 4.0],
            [0.0, 0.0, 1.0],
        ),
        (
            &["--up=-z", "--view", "left"],
            [2.0 - dist, 3.0, 4.0],
            [0.0, 0.0, -1.0],
        ),
        (
            &["--up", "-y", "--view", "back"],
            [2.0, 3.0, 4.0 + dist],
            [0.0, -1.0, 0.0],
        ),
        (
            &["--up", "x", "--view", "top"],
            [2.0 + dist, 3.0, 4.0],
            [0.0, 0.0, -1.0],
        ),
        (
            &["--up", "-x", "--view", "front"],
            [2.0, 3.0, 4.0 + dist],
            [-1.0, 0.0, 0.0],
        ),
        (
            &["--up", "z", "--view", "iso"],
            [2.0 + s, 3.0 - s, 4.0 + s],
            [0.0, 0.0, 1.0],
        ),
        (
            &["--up", "Z", "--view", "TOP"],
            [2.0, 3.0, 4.0 + dist],
            [0.0, 1.0, 0.0],
        ),
    ];
    for (extra, eye, up) in cases {
        let mut args = vec!["render", "-q", "box.obj", "--width", "8", "--height", "6"];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--dump-scene", "box.toml"]);
        let o = illum(&d, &args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        let [got_eye, look_at, got_up, ..] = dumped_frame(&d.join("box.toml"));
        assert_near(&format!("{extra:?}: eye"), got_eye, eye);
        assert_near(&format!("{extra:?}: look_at"), look_at, [2.0, 3.0, 4.0]);
        assert_near(&format!("{extra:?}: up"), got_up, up);
    }
    // The lights turn with the view: z up, front view, the key light travels
    // 0.5·right − 0.6·up − 0.6·front = 0.5·x − 0.6·z + 0.6·y, the fill light
    // −0.8·x − 0.1·z + 0.4·y.
    let o = illum(
        &d,
        &[
            "render", "-q", "box.obj", "--width", "8", "--height", "6", "--up", "z", "--view",
            "front",
        ]
        .iter()
        .copied()
        .chain(["--dump-scene", "box.toml"])
        .collect::<Vec<_>>(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let [.., key, fill] = dumped_frame(&d.join("box.toml"));
    assert_near("key light", key, [0.5, 0.6, -0.6]);
    assert_near("fill light", fill, [-0.8, 0.4, -0.1]);
    let text = std::fs::read_to_string(d.join("box.toml")).unwrap();
    assert!(text.contains("# Up: z (given with --up).\n"), "{text}");
    assert!(
        text.contains("# View: front (given with --view).\n"),
        "{text}"
    );
}

#[test]
fn the_dump_of_a_framed_obj_renders_the_same_picture_and_regions_merge_to_it() {
    let d = temp_dir("framed");
    std::fs::write(d.join("box.obj"), BOX_OBJ).unwrap();
    let framing = [
        "--up", "x", "--view", "iso", "--width", "48", "--height", "36",
    ];
    let run = |extra: &[&str]| {
        let mut args = vec!["render", "-q", "box.obj"];
        args.extend_from_slice(&framing);
        args.extend_from_slice(extra);
        let o = illum(&d, &args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
    };
    run(&["-o", "full.png", "--dump-scene", "box.toml"]);
    run(&["--region", "0,0,48,20", "-o", "top.png"]);
    run(&["--region", "0,20,48,36", "-o", "bottom.png"]);
    let o = illum(
        &d,
        &[
            "render",
            "-q",
            "box.toml",
            "--width",
            "48",
            "--height",
            "36",
            "-o",
            "dumped.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let o = illum(
        &d,
        &["merge", "-q", "top.png", "bottom.png", "-o", "merged.png"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let full = std::fs::read(d.join("full.png")).unwrap();
    assert_eq!(full, std::fs::read(d.join("dumped.png")).unwrap());
    assert_eq!(full, std::fs::read(d.join("merged.png")).unwrap());
    // And the framing mattered: the default framing is another picture.
    let o = illum(
        &d,
        &[
            "render",
            "-q",
            "box.obj",
            "--width",
            "48",
            "--height",
            "36",
            "-o",
            "default.png",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(full, std::fs::read(d.join("default.png")).unwrap());
}

#[test]
fn a_z_up_obj_is_guessed_and_the_guess_is_said() {
    let d = temp_dir("guessed");
    // A square pyramid on its base at z = 0, apex at z = 2: it stands on its −z side only.
    std::fs::write(
        d.join("pyramid.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nv 0 0 2\nf 1 3 2\nf 1 4 3\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n",
    )
    .unwrap();
    let o = illum(
        &d,
        &[
            "render",
            "pyramid.obj",
            "--width",
            "8",
            "--height",
            "6",
            "--dump-scene",
            "p.toml",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("pyramid.obj: framed with z up (guessed: it stands on its −z side, not on its −y side); --up y to frame it y-up"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(d.join("p.toml")).unwrap();
    assert!(
        text.contains(
            "# Up: z (guessed: it stands on its −z side, not on its −y side; --up to choose).\n"
        ),
        "{text}"
    );
    assert!(text.contains("up = [0, 0, 1]"), "{text}");
    // With --up, or y-up, nothing is said.
    let o = illum(
        &d,
        &[
            "render",
            "pyramid.obj",
            "--width",
            "8",
            "--height",
            "6",
            "--up",
            "z",
        ],
    );
    assert!(
        o.status.success() && !stderr(&o).contains("framed with"),
        "{}",
        stderr(&o)
    );
    std::fs::write(d.join("cube.obj"), BOX_OBJ).unwrap();
    let o = illum(&d, &["render", "cube.obj", "--width", "8", "--height", "6"]);
    assert!(
        o.status.success() && !stderr(&o).contains("framed with"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn up_and_view_are_checked() {
    let d = temp_dir("upcheck");
    std::fs::write(d.join("box.obj"), BOX_OBJ).unwrap();
    let o = illum(&d, &["render", "box.obj", "--up", "w"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`w`: expected an axis: x, y, z, -x, -y or -z"),
        "{}",
        stderr(&o)
    );
    let o = illum(&d, &["render", "box.obj", "--view", "side"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("`side`: expected a view: front, back, left, right, top or iso"),
        "{}",
        stderr(&o)
    );
    std::fs::write(d.join("s.toml"), "").unwrap();
    for (args, what) in [
        (
            &["render", "s.toml", "--up", "z"][..],
            "--up frames an OBJ model given alone, but this is the scene file s.toml",
        ),
        (
            &["render", "--view", "top"][..],
            "--view frames an OBJ model given alone, but this is the built-in scene",
        ),
        (
            &["explain", "s.toml", "--pixel", "0,0", "--up", "-z"][..],
            "--up frames an OBJ model",
        ),
    ] {
        let o = illum(&d, args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(what), "{args:?}: {}", stderr(&o));
    }
    let o = illum(&d, &["render", "--help"]);
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(
        help.contains("--up <AXIS>") && help.contains("x, y, z, -x, -y or -z"),
        "{help}"
    );
    assert!(
        help.contains("--view <VIEW>") && help.contains("front, back, left, right, top or iso"),
        "{help}"
    );
}

#[test]
fn explain_takes_the_same_framing_as_render() {
    let d = temp_dir("explainframe");
    std::fs::write(d.join("box.obj"), BOX_OBJ).unwrap();
    // From the top with x up, the centre pixel sees the box's +x face (x = 3).
    let o = illum(
        &d,
        &[
            "explain", "box.obj", "--width", "9", "--height", "9", "--pixel", "4,4", "--up", "x",
            "--view", "top", "--json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    fn find<'a>(v: &'a serde_json::Value, key: &str) -> Option<&'a serde_json::Value> {
        match v {
            serde_json::Value::Object(m) => {
                m.get(key).or_else(|| m.values().find_map(|x| find(x, key)))
            }
            serde_json::Value::Array(a) => a.iter().find_map(|x| find(x, key)),
            _ => None,
        }
    }
    let normal = find(&e, "geometric_normal").unwrap_or_else(|| panic!("no normal in {e}"));
    assert_eq!(normal, &serde_json::json!([1.0, 0.0, 0.0]), "{e}");
}

/// Issue 24: a clean error (exit 1 or 2, never a panic's 101 or an abort's 134) with `needle`
/// in its message.
fn refused_with(o: &Output, needle: &str) {
    // miette wraps the headline: join its lines (`  │ …`) and collapse the spaces.
    let e: String = stderr(o)
        .lines()
        .map(|l| l.trim_start().trim_start_matches(['│', '×']).trim())
        .collect::<Vec<_>>()
        .join(" ")
        .split(' ')
        .filter(|w| !w.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    assert!(
        matches!(o.status.code(), Some(1 | 2)),
        "{:?}: {e}",
        o.status
    );
    assert!(e.contains(needle), "expected {needle:?} in: {e}");
}

#[cfg(unix)]
#[test]
fn issue_24_output_keeps_modes_follows_links_and_writes_devices_through() {
    use std::os::unix::fs::PermissionsExt;
    let d = temp_dir("issue24-output");
    let small = ["render", "-q", "--width", "8", "--height", "8", "-o"];
    let run = |out: &str| {
        let mut args = small.to_vec();
        args.push(out);
        let o = illum(&d, &args);
        assert!(o.status.success(), "-o {out}: {}", stderr(&o));
    };
    // A 600 file stays 600.
    std::fs::write(d.join("private.png"), b"old").unwrap();
    std::fs::set_permissions(
        d.join("private.png"),
        std::fs::Permissions::from_mode(0o600),
    )
    .unwrap();
    run("private.png");
    let meta = std::fs::metadata(d.join("private.png")).unwrap();
    assert_eq!(meta.permissions().mode() & 0o777, 0o600);
    assert_eq!(png_size(&d.join("private.png")), (8, 8));
    // A symlink stays a link; its target gets the image.
    std::fs::create_dir(d.join("real")).unwrap();
    std::os::unix::fs::symlink("real/target.png", d.join("link.png")).unwrap();
    run("link.png");
    assert!(std::fs::symlink_metadata(d.join("link.png"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(png_size(&d.join("real/target.png")), (8, 8));
    // A FIFO is written through, not replaced.
    let fifo = d.join("out.fifo");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        let reader = std::thread::spawn({
            let fifo = fifo.clone();
            move || std::fs::read(fifo).unwrap()
        });
        run("out.fifo");
        let bytes = reader.join().unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG"),
            "the PNG went through the FIFO"
        );
        use std::os::unix::fs::FileTypeExt;
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }
    // `-o -` is standard output.
    let mut args = small.to_vec();
    args.push("-");
    let o = illum(&d, &args);
    assert!(o.status.success() && o.stdout.starts_with(b"\x89PNG"));
    // Names of 245 to 255 bytes.
    for len in [245, 255] {
        let name = format!("{}.png", "n".repeat(len - 4));
        run(&name);
        assert_eq!(png_size(&d.join(&name)), (8, 8), "{len} bytes");
    }
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// A PNG with this IHDR and one small IDAT (not a valid image past its header).
fn png_with_header(w: u32, h: u32) -> Vec<u8> {
    fn chunk(out: &mut Vec<u8>, kind: &[u8], data: &[u8]) {
        out.extend((data.len() as u32).to_be_bytes());
        let start = out.len();
        out.extend(kind);
        out.extend(data);
        let crc = crc32(&out[start..]);
        out.extend(crc.to_be_bytes());
    }
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 2, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(
        &mut out,
        b"IDAT",
        &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01],
    );
    chunk(&mut out, b"IEND", &[]);
    out
}

fn sidecar(region: [u32; 4], w: u32, h: u32) -> String {
    format!(
        "{{\"format\": \"illum-region-1\", \"region\": [{}, {}, {}, {}], \"width\": {w}, \
         \"height\": {h}, \"scene_hash\": \"0000000000000000\", \"encoding\": \"linear\", \
         \"compression\": \"fast\"}}",
        region[0], region[1], region[2], region[3]
    )
}

#[test]
fn issue_24_merge_bounds_headers_regions_and_sidecars_before_allocating() {
    let d = temp_dir("issue24-merge");
    // A 74-byte PNG whose header claims 100000 × 100000 (30 GB of pixels).
    std::fs::write(d.join("huge.png"), png_with_header(100_000, 100_000)).unwrap();
    std::fs::write(d.join("huge.png.json"), sidecar([0, 0, 64, 32], 64, 32)).unwrap();
    let o = illum(&d, &["merge", "huge.png", "-o", "m.png"]);
    refused_with(
        &o,
        "the PNG is 100000×100000 but its sidecar's region 0,0,64,32 is 64×32",
    );
    // A sidecar whose region is backwards names it as written, not as 4294967291×32.
    std::fs::write(d.join("huge.png.json"), sidecar([10, 0, 5, 32], 64, 32)).unwrap();
    let o = illum(&d, &["merge", "huge.png", "-o", "m.png"]);
    refused_with(
        &o,
        "`region` is [10, 0, 5, 32]: expected X0 < X1 and Y0 < Y1",
    );
    assert!(!stderr(&o).contains("4294967291"));
    // An image larger than any render.
    std::fs::write(
        d.join("huge.png.json"),
        sidecar([0, 0, 100_000, 100_000], 100_000, 100_000),
    )
    .unwrap();
    refused_with(
        &illum(&d, &["merge", "huge.png", "-o", "m.png"]),
        "expected 1 to 32768 pixels a side",
    );
    // A sidecar is read within a bound.
    std::fs::write(d.join("huge.png.json"), vec![b' '; 65 * 1024]).unwrap();
    refused_with(
        &illum(&d, &["merge", "huge.png", "-o", "m.png"]),
        "more than the 64 KiB allowed for a sidecar",
    );
    assert!(!d.join("m.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn issue_24_an_error_past_column_65535_is_reported_not_a_panic() {
    let d = temp_dir("issue24-column");
    let long = format!("[image]\nwidth = 8 {}x\n", " ".repeat(70_000));
    std::fs::write(d.join("long.toml"), long).unwrap();
    for args in [
        &["render", "long.toml"][..],
        &["explain", "long.toml", "--pixel", "0,0"],
    ] {
        refused_with(&illum(&d, args), "long.toml:2:70011:");
    }
    let value = format!("image.width={}", "9".repeat(70_000));
    refused_with(&illum(&d, &["render", "--set", &value]), "image.width");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn issue_24_a_set_key_5000_levels_deep_is_refused_early() {
    let d = temp_dir("issue24-deep");
    let key = format!("{}=1", vec!["a"; 5000].join("."));
    let o = illum(&d, &["render", "--set", &key]);
    refused_with(&o, "is more than 16 keys deep");
    assert!(
        stderr(&o).len() < 8000,
        "the headline and the excerpt are cut"
    );
    let key = format!("light{}=1", "[0]".repeat(5000));
    refused_with(
        &illum(&d, &["render", "--set", &key]),
        "is more than 16 keys deep",
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[cfg(unix)]
#[test]
fn issue_24_dev_zero_and_fifo_inputs_are_refused_not_read() {
    let d = temp_dir("issue24-inputs");
    if Path::new("/dev/zero").exists() {
        refused_with(
            &illum(&d, &["shade", "/dev/zero"]),
            "it is a device, not a regular file",
        );
        let o = illum(&d, &["render", "/dev/zero", "--dump-scene", "x.toml"]);
        refused_with(&o, "it is a device, not a regular file");
        assert!(!d.join("x.toml").exists());
        // Standard input is read within the size a cases file may have.
        let o = Command::new(env!("CARGO_BIN_EXE_illum"))
            .arg("shade")
            .stdin(std::fs::File::open("/dev/zero").unwrap())
            .output()
            .unwrap();
        refused_with(&o, "larger than the 64 MiB allowed for the cases");
    }
    let fifo = d.join("scene.toml");
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        for args in [
            &["render", "scene.toml"][..],
            &["explain", "scene.toml", "--pixel", "0,0"],
            &["shade", "scene.toml"],
            &["lab", "scene.toml", "--port", "0"],
        ] {
            refused_with(
                &illum(&d, args),
                "it is a FIFO (named pipe), not a regular file",
            );
        }
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn issue_24_an_absurd_thread_count_is_refused() {
    let d = temp_dir("issue24-threads");
    for n in ["100000", "0"] {
        let o = illum(
            &d,
            &["--threads", n, "render", "--width", "8", "--height", "8"],
        );
        refused_with(&o, &format!("--threads {n}: expected 1 to "));
    }
    assert!(!d.join("illum.png").exists());
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn issue_24_mtllib_of_a_foreign_file_quotes_the_statement_not_the_file() {
    let d = temp_dir("issue24-mtllib");
    std::fs::write(d.join("secret.txt"), "root:hunter2:0:0\nsecond line\n").unwrap();
    std::fs::write(
        d.join("m.obj"),
        "mtllib secret.txt\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let o = illum(&d, &["render", "m.obj"]);
    refused_with(&o, "m.obj:1:8: `mtllib secret.txt`: ");
    assert!(!stderr(&o).contains("hunter2"), "{}", stderr(&o));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn issue_24_nothing_is_written_before_everything_is_checked() {
    let d = temp_dir("issue24-partial");
    let small = ["render", "-q", "--width", "8", "--height", "8"];
    let mut args = small.to_vec();
    args.extend(["--passes", "normal,normal,depth", "-o", "p.png"]);
    refused_with(&illum(&d, &args), "`normal` is named twice");
    let mut args = small.to_vec();
    args.extend([
        "--sweep",
        "shading.max_depth=0..100",
        "--frames",
        "3",
        "-o",
        "s.png",
    ]);
    refused_with(&illum(&d, &args), "expected at most 64");
    let written: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
    assert!(written.is_empty(), "{written:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn issue_24_huge_coordinates_and_a_tiny_camera_distance_are_named_for_what_they_are() {
    let d = temp_dir("issue24-numbers");
    std::fs::write(
        d.join("big.obj"),
        "v 0 0 0\nv 3.4e38 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let o = illum(&d, &["render", "big.obj"]);
    refused_with(
        &o,
        "big.obj: the model reaches 3.4e38 units from the origin",
    );
    assert!(!stderr(&o).contains("(scene for"), "{}", stderr(&o));
    std::fs::write(
        d.join("eye.toml"),
        "[camera]\neye = [0, 0, 1e-30]\nlook_at = [0, 0, 0]\n",
    )
    .unwrap();
    let o = illum(&d, &["render", "eye.toml"]);
    refused_with(&o, "`camera.look_at` is 1e-30 from `camera.eye`: too close");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn an_obj_error_is_drawn_under_the_files_own_line_numbers() {
    // The error is on line 6; the reader reads back lines 5 to 7 only, and they must be
    // numbered as in the file, not from 1.
    let d = temp_dir("obj-lines");
    std::fs::write(
        d.join("bad.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n# c\nv 0 0 1\nf 1 2 x\nf 1 2 3\n",
    )
    .unwrap();
    let o = illum(&d, &["render", "bad.obj"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("bad.obj:6:7:"), "{e}");
    for line in ["5 │ v 0 0 1", "6 │ f 1 2 x", "7 │ f 1 2 3"] {
        assert!(e.contains(line), "{line:?} in {e}");
    }
    assert!(!e.contains("1 │ v 0 0 0"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}
