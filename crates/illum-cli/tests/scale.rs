//! Scale-out as a scheduler runs it: each region and each frame its own `illum` process, then
//! `illum merge`; the bytes must be those of one full render.

mod common;

use common::{illum, temp_dir};
use std::path::{Path, PathBuf};

fn ok(dir: &Path, args: &[&str]) {
    let o = illum(dir, args);
    assert!(
        o.status.success(),
        "illum {args:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Run illum expecting bad input (exit 2); its stderr on one line, without miette's wrapping.
fn bad(dir: &Path, args: &[&str]) -> String {
    let o = illum(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "illum {args:?}: {err}");
    err.split_whitespace()
        .filter(|w| *w != "│")
        .collect::<Vec<_>>()
        .join(" ")
}

fn scenes() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(v.len() >= 10, "{v:?}");
    v
}

/// The 4×3 grid of a 64×48 image, uneven on purpose in neither direction: 16×16 tiles.
fn grid(w: u32, h: u32, cols: u32, rows: u32) -> Vec<String> {
    let mut out = Vec::new();
    for j in 0..rows {
        for i in 0..cols {
            out.push(format!(
                "{},{},{},{}",
                i * w / cols,
                j * h / rows,
                (i + 1) * w / cols,
                (j + 1) * h / rows
            ));
        }
    }
    out
}

fn regions_merge_to_the_full_render(threads: &str) {
    let d = temp_dir(&format!("grid{threads}"));
    for scene in scenes() {
        let s = scene.to_str().unwrap();
        let name = scene.file_stem().unwrap().to_str().unwrap();
        let size = ["--width", "64", "--height", "48"];
        let full = format!("{name}-full.png");
        let mut args = vec!["render", "-q", "--threads", threads, s, "-o", &full];
        args.extend(size);
        ok(&d, &args);
        let mut parts = Vec::new();
        for (k, r) in grid(64, 48, 4, 3).iter().enumerate() {
            let part = format!("{name}-part{k}.png");
            let mut args = vec![
                "render",
                "-q",
                "--threads",
                threads,
                s,
                "--region",
                r,
                "-o",
                &part,
            ];
            args.extend(size);
            ok(&d, &args);
            parts.push(part);
        }
        let merged = format!("{name}-merged.png");
        let mut args = vec!["merge", "-q"];
        args.extend(parts.iter().map(String::as_str));
        args.extend(["-o", &merged]);
        ok(&d, &args);
        assert!(
            std::fs::read(d.join(&merged)).unwrap() == std::fs::read(d.join(&full)).unwrap(),
            "{name}: the merged regions differ from the full render ({threads} threads)"
        );
    }
}

#[test]
fn a_4x3_grid_of_regions_merges_to_the_full_render_1_thread() {
    regions_merge_to_the_full_render("1");
}

#[test]
fn a_4x3_grid_of_regions_merges_to_the_full_render_2_threads() {
    regions_merge_to_the_full_render("2");
}

#[test]
fn a_frame_range_gives_the_frames_of_the_whole_sweep() {
    let d = temp_dir("frames");
    std::fs::create_dir_all(d.join("all")).unwrap();
    std::fs::create_dir_all(d.join("slice")).unwrap();
    let sweep = [
        "render",
        "-q",
        "--width",
        "40",
        "--height",
        "24",
        "--sweep",
        "material.ks2_n4.n=1..200",
        "--sweep-scale",
        "log",
        "--frames",
        "8",
    ];
    let mut all = sweep.to_vec();
    all.extend(["-o", "all/sweep.png"]);
    ok(&d, &all);
    let mut slice = sweep.to_vec();
    slice.extend(["--frame-range", "3..5", "-o", "slice/sweep.png"]);
    ok(&d, &slice);
    let mut names: Vec<String> = std::fs::read_dir(d.join("slice"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    assert_eq!(
        names,
        ["sweep-0003.png", "sweep-0004.png", "sweep-0005.png"]
    );
    for n in &names {
        assert!(
            std::fs::read(d.join("slice").join(n)).unwrap()
                == std::fs::read(d.join("all").join(n)).unwrap(),
            "{n} differs between the slice and the whole sweep"
        );
    }
    // The sweep really changes the picture, and its last frame is the built-in scene's n = 200.
    let frame = |i: u32| std::fs::read(d.join(format!("all/sweep-000{i}.png"))).unwrap();
    assert!(frame(0) != frame(7));
    ok(
        &d,
        &[
            "render",
            "-q",
            "--width",
            "40",
            "--height",
            "24",
            "-o",
            "builtin.png",
        ],
    );
    assert!(frame(7) == std::fs::read(d.join("builtin.png")).unwrap());
    // Out of range.
    let mut wrong = sweep.to_vec();
    wrong.extend(["--frame-range", "6..8"]);
    let err = bad(&d, &wrong);
    assert!(
        err.contains("--frame-range 6..8") && err.contains("A ≤ B ≤ 7"),
        "{err}"
    );
}

#[test]
fn a_sweep_as_an_animated_png() {
    let d = temp_dir("apng");
    ok(
        &d,
        &[
            "render",
            "-q",
            "--width",
            "32",
            "--height",
            "18",
            "--sweep",
            "light.0.position=[-20,20,40]..[20,20,40]",
            "--frames",
            "5",
            "--apng",
            "anim.png",
            "--fps",
            "10",
        ],
    );
    let decoder = png::Decoder::new(std::fs::File::open(d.join("anim.png")).unwrap());
    let reader = decoder.read_info().unwrap();
    let actl = reader.info().animation_control.expect("an animated PNG");
    assert_eq!((actl.num_frames, actl.num_plays), (5, 0));
    assert_eq!((reader.info().width, reader.info().height), (32, 18));
    // Only the animation is written.
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
}

/// Three parts of a 64×48 render; returns their names.
fn three_parts(d: &Path, extra: &[&str], prefix: &str) -> Vec<String> {
    let mut names = Vec::new();
    for r in ["0,0,64,16", "0,16,32,48", "32,16,64,48"] {
        let name = format!("{prefix}{}.png", names.len());
        let mut args = vec![
            "render", "-q", "--width", "64", "--height", "48", "--region", r, "-o", &name,
        ];
        args.extend(extra);
        ok(d, &args);
        names.push(name);
    }
    names
}

#[test]
fn merge_refuses_overlapping_missing_and_mismatched_parts() {
    let d = temp_dir("merge-errors");
    let p = three_parts(&d, &[], "p");
    ok(&d, &["merge", "-q", &p[0], &p[1], &p[2], "-o", "ok.png"]);

    // Missing: no part covers the bottom right.
    let err = bad(&d, &["merge", &p[0], &p[1], "-o", "out.png"]);
    assert!(
        err.contains("no part covers region 32,16,64,48") && err.contains("is a part missing?"),
        "{err}"
    );
    // Overlapping.
    ok(
        &d,
        &[
            "render",
            "-q",
            "--width",
            "64",
            "--height",
            "48",
            "--region",
            "16,0,48,32",
            "-o",
            "over.png",
        ],
    );
    let err = bad(
        &d,
        &["merge", &p[0], &p[1], &p[2], "over.png", "-o", "out.png"],
    );
    assert!(
        err.contains(
            "p0.png (region 0,0,64,16) and over.png (region 16,0,48,32) overlap in 16,0,48,16"
        ),
        "{err}"
    );
    // The same part twice.
    let err = bad(&d, &["merge", &p[0], &p[0], &p[1], &p[2], "-o", "out.png"]);
    assert!(err.contains("overlap"), "{err}");
    // Another scene: the hash differs.
    let q = three_parts(&d, &["--set", "shading.model=blinn-phong"], "q");
    let err = bad(&d, &["merge", &p[0], &p[1], &q[2], "-o", "out.png"]);
    assert!(
        err.contains("p0.png and q2.png were rendered from different scenes"),
        "{err}"
    );
    // --model changes the scene as much as --set does.
    let m = three_parts(&d, &["--model", "lambert"], "m");
    let err = bad(&d, &["merge", &p[0], &p[1], &m[2], "-o", "out.png"]);
    assert!(err.contains("different scenes"), "{err}");
    // Another full size.
    ok(
        &d,
        &[
            "render",
            "-q",
            "--width",
            "64",
            "--height",
            "50",
            "--region",
            "32,16,64,48",
            "-o",
            "tall.png",
        ],
    );
    let err = bad(&d, &["merge", &p[0], &p[1], "tall.png", "-o", "out.png"]);
    assert!(
        err.contains(
            "p0.png and tall.png are parts of different images: p0.png of 64×48, tall.png of 64×50"
        ),
        "{err}"
    );
    // No sidecar.
    std::fs::copy(d.join(&p[2]), d.join("bare.png")).unwrap();
    let err = bad(&d, &["merge", &p[0], &p[1], "bare.png", "-o", "out.png"]);
    assert!(
        err.contains("bare.png: cannot read its sidecar bare.png.json"),
        "{err}"
    );
    // A sidecar that does not match its PNG.
    std::fs::copy(d.join(format!("{}.json", p[0])), d.join("bare.png.json")).unwrap();
    let err = bad(&d, &["merge", &p[0], &p[1], "bare.png", "-o", "out.png"]);
    assert!(
        err.contains("bare.png: the PNG is 32×32 but its sidecar's region 0,0,64,16 is 64×16"),
        "{err}"
    );
    // Nothing was written by the failed merges.
    assert!(!d.join("out.png").exists());
}

#[test]
fn region_arguments_are_checked() {
    let d = temp_dir("region-args");
    let err = bad(
        &d,
        &[
            "render",
            "--width",
            "64",
            "--height",
            "48",
            "--region",
            "0,0,65,10",
        ],
    );
    assert!(
        err.contains("--region 0,0,65,10 reaches beyond the 64×48 image: expected X1 ≤ 64"),
        "{err}"
    );
    let err = bad(&d, &["render", "--region", "10,0,10,5"]);
    assert!(err.contains("expected X0 < X1"), "{err}");
    let err = bad(&d, &["render", "--region", "1,2,3"]);
    assert!(err.contains("expected four non-negative integers"), "{err}");
}

#[test]
fn set_errors_name_the_argument_and_what_was_expected() {
    let d = temp_dir("set-errors");
    let cases = [
        // Unknown key.
        (
            "image.widht=64",
            "--set image.widht=64: unknown key `widht`, expected one of `width`",
        ),
        // Wrong type.
        (
            "image.width=wide",
            "--set image.width=wide: wrong type: found string \"wide\", expected an integer",
        ),
        (
            "material.ks0_n0.n=[1,2]",
            "--set material.ks0_n0.n=[1,2]: wrong type",
        ),
        // Out of range.
        (
            "material.ks0_n0.n=-1",
            "--set material.ks0_n0.n=-1: `material.ks0_n0.n` is -1: expected a number ≥ 0",
        ),
        (
            "shading.model=phongg",
            "--set shading.model=phongg: `shading.model` is \"phongg\": expected one of",
        ),
        // Paths that name nothing.
        (
            "material.white.n=27",
            "--set material.white.n=27: the scene has no material `white`",
        ),
        (
            "light.1.position=[0,0,1]",
            "--set light.1.position=[0,0,1]: `light` has 1 entry: expected an index from 0 to 0",
        ),
        (
            "image.width.x=1",
            "--set image.width.x=1: `image.width` is the integer 960, not a table",
        ),
        ("image.width", "--set image.width: expected KEY=VALUE"),
    ];
    for (arg, want) in cases {
        let err = bad(&d, &["render", "--set", arg]);
        assert!(err.contains(want), "--set {arg}:\n{err}");
    }
    // The same checks on a sweep's values.
    let err = bad(
        &d,
        &[
            "render",
            "--sweep",
            "image.width=10..11",
            "--frames",
            "3",
            "-o",
            "s.png",
        ],
    );
    assert!(
        err.contains(
            "--set image.width=10.5: wrong type: found floating point `10.5`, expected an integer"
        ),
        "{err}"
    );
}

#[test]
fn set_on_a_file_equals_editing_the_file() {
    let d = temp_dir("set-file");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/colored.toml");
    let text = std::fs::read_to_string(&src).unwrap();
    let s = src.to_str().unwrap();
    ok(
        &d,
        &[
            "render",
            "-q",
            s,
            "--width",
            "48",
            "--height",
            "27",
            "--set",
            "shading.ambient=0.5",
            "-o",
            "set.png",
            "--dump-scene",
            "dumped.toml",
        ],
    );
    let dumped = std::fs::read_to_string(d.join("dumped.toml")).unwrap();
    assert!(dumped.contains("ambient = 0.5"), "{dumped}");
    let edited = text.replace("ambient = 0.15", "ambient = 0.5");
    assert_ne!(edited, text, "colored.toml changed: update this test");
    std::fs::write(d.join("edited.toml"), edited).unwrap();
    ok(
        &d,
        &[
            "render",
            "-q",
            "edited.toml",
            "--width",
            "48",
            "--height",
            "27",
            "-o",
            "edited.png",
        ],
    );
    assert!(
        std::fs::read(d.join("set.png")).unwrap() == std::fs::read(d.join("edited.png")).unwrap()
    );
}
