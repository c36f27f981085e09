//! `--set` overrides, sweeps, regions and part sidecars, through the library.

use illum::film::{Compression, PartInfo};
use illum::render::{crop, render_region, Region};
use illum::scene::{load_with_overrides, Override, SceneError, Sweep, SweepScale, PHONG_GRID_TOML};
use illum::{render, Encoding, RenderOptions, Scene};
use std::path::Path;

fn sets(args: &[&str]) -> Vec<Override> {
    args.iter().map(|a| Override::parse(a).unwrap()).collect()
}

fn load(text: &str, args: &[&str]) -> Result<Scene, SceneError> {
    load_with_overrides("s.toml", text, Path::new("."), &sets(args)).map(|o| o.scene)
}

const SCENE: &str = r#"
[image]
width = 32
height = 24

[camera]
eye = [0, 0, 10]
fov_y = 30

[[light]]
kind = "point"
position = [-10, 10, 10]

[[light]]
kind = "directional"
direction = [0, 0, -1]
intensity = 0.5

[material.white]
ka = 0.1
kd = 0.45
ks = 0.5
n = 27

[[object]]
kind = "sphere"
center = [0, 0, 0]
radius = 1
material = "white"
"#;

#[test]
fn overriding_the_built_in_text_keeps_its_pixels() {
    // A no-op override goes through parse → table → TOML → validate and must not change a bit.
    let s = load(PHONG_GRID_TOML, &["shading.model=phong", "image.width=960"]).unwrap();
    assert_eq!(s, Scene::phong_grid());
}

#[test]
fn paths_reach_every_kind_of_key() {
    let s = load(
        SCENE,
        &[
            "material.white.n=64",
            "light.0.position=[1, 2, 3]",
            "light[1].intensity=0.25",
            "camera.eye.2=20",
            "shading.model=blinn-phong",
            "material.\"white\".ks=0.75",
            "image.background=[0.1, 0.2, 0.3]",
            "light.0.attenuation={ d0 = 1 }",
            "object.0.radius=2",
        ],
    )
    .unwrap();
    let m = &s.materials[0].material;
    assert_eq!(m.n, 64.0);
    assert_eq!(m.k_s.x, 0.75);
    assert_eq!(s.shading.settings.model, illum_shading::Model::BlinnPhong);
    assert_eq!(s.camera.eye.z, 20.0);
    assert_eq!(s.image.background.y, 0.2);
    assert_eq!(s.lights[1].diffuse.x, 0.25);
    let moved = load(SCENE, &["light.0.position=[1, 2, 3]"]).unwrap();
    let edited = Scene::from_toml(
        "e.toml",
        &SCENE.replace("position = [-10, 10, 10]", "position = [1, 2, 3]"),
    )
    .unwrap();
    assert_eq!(moved, edited);
}

#[test]
fn missing_keys_and_sections_are_added_for_the_validator() {
    let s = load(SCENE, &["shading.shadows=true", "image.samples=2"]).unwrap();
    assert!(s.shading.shadows);
    assert_eq!(s.image.samples, 2);
    let s = load(SCENE, &["depth_cue.front=5", "depth_cue.back=20"]).unwrap();
    assert!(s.atmosphere.is_some());
    // A new section that is not in the format is an unknown key.
    let e = load(SCENE, &["fogg.start=1"]).unwrap_err().to_string();
    assert!(
        e.starts_with("--set fogg.start=1: unknown key `fogg`"),
        "{e}"
    );
}

#[test]
fn later_overrides_win_and_the_text_is_reproducible() {
    let a = load_with_overrides(
        "s.toml",
        SCENE,
        Path::new("."),
        &sets(&["material.white.n=3", "material.white.n=5"]),
    )
    .unwrap();
    assert_eq!(a.scene.materials[0].material.n, 5.0);
    let b = load_with_overrides(
        "s.toml",
        SCENE,
        Path::new("."),
        &sets(&["material.white.n=5"]),
    )
    .unwrap();
    assert_eq!(a.text, b.text);
}

#[test]
fn errors_name_the_argument() {
    let cases = [
        ("material.white.n=-1", "--set material.white.n=-1: `material.white.n` is -1: expected a number ≥ 0"),
        ("image.width=0", "--set image.width=0: `image.width` is 0: expected an integer in 1..=32768"),
        ("image.width=64.5", "--set image.width=64.5: wrong type: found floating point `64.5`, expected an integer"),
        ("camera.fov_y=fast", "--set camera.fov_y=fast: wrong type: found string \"fast\", expected a number"),
        ("material.white.nn=1", "--set material.white.nn=1: unknown key `nn`"),
        ("material.black.n=1", "--set material.black.n=1: the scene has no material `black`: expected one of the scene's materials (white)"),
        ("light.2.position=[0,0,0]", "--set light.2.position=[0,0,0]: `light` has 2 entries: expected an index from 0 to 1"),
        ("light.x.position=[0,0,0]", "--set light.x.position=[0,0,0]: `light` is an array: expected an index"),
        ("camera.eye.x=1", "--set camera.eye.x=1: `camera.eye` is an array: expected an index"),
        ("image.width.x=1", "--set image.width.x=1: `image.width` is the integer 32, not a table"),
        ("object.0.kind=plane", "--set object.0.kind=plane: `object[0].center` does not apply to a plane"),
    ];
    for (arg, want) in cases {
        let e = load(SCENE, &[arg]).unwrap_err();
        assert!(matches!(e, SceneError::Set(_)), "{arg}: {e:?}");
        let m = e.to_string();
        assert!(m.starts_with(want), "--set {arg}\n got: {m}\nwant: {want}");
    }
    for (arg, want) in [
        ("image.width", "--set image.width: expected KEY=VALUE"),
        ("=3", "--set =3: `` is not a key path"),
        (
            "a..b=3",
            "--set a..b=3: `a..b` is not a key path (an empty name)",
        ),
        ("image.width=", "--set image.width=: no value after `=`"),
        (
            "image.width=[1,",
            "--set image.width=[1,: `[1,` is not a TOML value",
        ),
    ] {
        let m = Override::parse(arg).unwrap_err().to_string();
        assert!(m.starts_with(want), "{arg}: {m}");
    }
}

#[test]
fn the_first_override_that_breaks_the_scene_is_blamed() {
    let e = load(
        SCENE,
        &[
            "material.white.n=5",
            "material.white.ks=-1",
            "image.width=0",
        ],
    )
    .unwrap_err()
    .to_string();
    assert!(e.starts_with("--set material.white.ks=-1:"), "{e}");
}

#[test]
fn a_broken_file_is_reported_at_its_own_line() {
    let text = SCENE.replace("radius = 1", "radius = -1");
    let e = load(&text, &["material.white.n=5"]).unwrap_err();
    let loc = e.location().expect("a file location");
    let line = text.lines().position(|l| l == "radius = -1").unwrap() + 1;
    assert_eq!((loc.file.as_str(), loc.line), ("s.toml", line));
    let e = load("[image\n", &["image.width=3"]).unwrap_err();
    assert_eq!(e.location().unwrap().line, 1);
}

#[test]
fn bare_words_are_strings_and_toml_values_are_values() {
    let v = |arg: &str| Override::parse(arg).unwrap().value().clone();
    assert_eq!(
        v("k=blinn-phong"),
        toml::Value::String("blinn-phong".into())
    );
    assert_eq!(
        v("k=models/teapot.obj"),
        toml::Value::String("models/teapot.obj".into())
    );
    assert_eq!(v("k=\"27\""), toml::Value::String("27".into()));
    assert_eq!(v("k=27"), toml::Value::Integer(27));
    assert_eq!(v("k=2.5"), toml::Value::Float(2.5));
    assert_eq!(v("k=true"), toml::Value::Boolean(true));
    assert_eq!(v("k = [1, 2, 3]").as_array().unwrap().len(), 3);
}

#[test]
fn sweep_values_depend_on_the_index_alone() {
    let lin = Sweep::parse("material.white.ks=0..1", 5, SweepScale::Linear).unwrap();
    let got: Vec<String> = (0..5).map(|i| lin.value(i).to_string()).collect();
    assert_eq!(got, ["0", "0.25", "0.5", "0.75", "1"]);
    // Linear: FROM + (TO − FROM)·i/(N − 1), computed from i, N, FROM and TO alone.
    let s = Sweep::parse("k=0.1..0.3", 7, SweepScale::Linear).unwrap();
    for i in 1..6 {
        let want = 0.1 + (0.3 - 0.1) * f64::from(i) / 6.0;
        assert_eq!(s.value(i).as_float(), Some(want));
    }
    assert_eq!(
        s.value(6).as_float(),
        Some(0.3),
        "the last frame is TO exactly"
    );
    // Log: equal ratios between frames.
    let log = Sweep::parse("material.white.n=1..200", 4, SweepScale::Log).unwrap();
    let n: Vec<f64> = (0..4)
        .map(|i| match log.value(i) {
            toml::Value::Integer(k) => k as f64,
            toml::Value::Float(x) => x,
            other => panic!("{other}"),
        })
        .collect();
    assert_eq!((n[0], n[3]), (1.0, 200.0));
    assert!((n[1] - 200f64.powf(1.0 / 3.0)).abs() < 1e-12, "{n:?}");
    assert!((n[2] / n[1] - n[1] / n[0]).abs() < 1e-9, "{n:?}");
    // One frame: FROM.
    let one = Sweep::parse("k=3..9", 1, SweepScale::Linear).unwrap();
    assert_eq!(one.value(0), toml::Value::Integer(3));
    // Arrays, element by element.
    let arr = Sweep::parse(
        "light.0.position=[-20,20,40]..[20,20,40]",
        3,
        SweepScale::Linear,
    )
    .unwrap();
    assert_eq!(arr.value(1).to_string(), "[0, 20, 40]");
}

#[test]
fn sweep_arguments_are_checked() {
    for (arg, scale, want) in [
        ("k=1", SweepScale::Linear, "no `..`"),
        ("k=a..b", SweepScale::Linear, "`a` is not a number"),
        (
            "k=[1,2]..3",
            SweepScale::Linear,
            "expected two numbers or two arrays of one length",
        ),
        ("k=0..200", SweepScale::Log, "expected FROM and TO > 0"),
        ("k", SweepScale::Linear, "expected KEY=FROM..TO"),
    ] {
        let e = Sweep::parse(arg, 4, scale).unwrap_err();
        assert!(
            e.starts_with(&format!("--sweep {arg}")) && e.contains(want),
            "{e}"
        );
    }
    let s = Sweep::parse("k=1..2", 8, SweepScale::Linear).unwrap();
    assert_eq!(s.frame_range("0..7").unwrap(), 0..=7);
    assert_eq!(s.frame_range("4..=4").unwrap(), 4..=4);
    for bad in ["5..3", "0..8", "x..2", "3"] {
        assert!(s.frame_range(bad).is_err(), "{bad}");
    }
}

#[test]
fn a_region_is_the_crop_of_the_full_render_for_any_thread_count() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut scene = Scene::load(&scenes.join("teapot.toml")).unwrap();
    (scene.image.width, scene.image.height) = (40, 30);
    let full = render(&scene);
    let r = Region {
        x0: 7,
        y0: 3,
        x1: 29,
        y1: 26,
    };
    for threads in [1, 2, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let part = pool
            .install(|| render_region(&scene, r, &RenderOptions::default()))
            .unwrap();
        assert_eq!(part, crop(&full, r), "{threads} threads");
    }
    assert_eq!(
        render_region(&scene, Region::full(40, 30), &RenderOptions::default()).unwrap(),
        full
    );
    // The rasterizer: the crop of its own full render.
    scene.backend = illum::scene::Backend::Raster;
    let full = render(&scene);
    let part = render_region(&scene, r, &RenderOptions::default()).unwrap();
    assert_eq!(part, crop(&full, r));
}

#[test]
fn sidecars_round_trip_and_refuse_strangers() {
    let info = PartInfo {
        region: Region {
            x0: 16,
            y0: 0,
            x1: 32,
            y1: 16,
        },
        width: 64,
        height: 48,
        scene_hash: 0xfeed_beef_0000_0001,
        encoding: Encoding::Srgb,
        compression: Compression::Best,
    };
    assert_eq!(PartInfo::from_json(&info.to_json()).unwrap(), info);
    let other = info.to_json().replace("illum-region-1", "something-else");
    assert!(PartInfo::from_json(&other)
        .unwrap_err()
        .contains("expected \"illum-region-1\""));
    let short = info.to_json().replace("feedbeef00000001", "feed");
    assert!(PartInfo::from_json(&short)
        .unwrap_err()
        .contains("16 hexadecimal digits"));
    assert!(PartInfo::from_json("{}").is_err());
}
