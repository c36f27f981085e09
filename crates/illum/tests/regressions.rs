//! Every input that once crashed or misrendered, kept in `tests/regressions/` with a comment
//! saying what it found and what fixed it (docs/reliability.md has the list):
//!
//! * `*.toml`: a scene; it must load and render with every pixel finite (no NaN, no infinity).
//! * `scene-*.bin`, `mtl-*.bin`, `obj-*.bin`: a fuzz target's input as libFuzzer saved it
//!   (fuzz/artifacts/); it must go through the same steps as in its target without a panic.
//!
//! And a test each that checks what the fix is about.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use illum::geometry::{Face, Mesh, Shape, Transform};
use illum::scene::Object;
use illum::{render, Film, Limits, Scene};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/regressions")
}

fn load(name: &str) -> Scene {
    Scene::load(&dir().join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn assert_finite(name: &str, film: &Film) {
    for (i, c) in film.pixels.iter().enumerate() {
        assert!(
            c.is_finite(),
            "{name}: pixel ({}, {}) is {c}",
            i as u32 % film.width,
            i as u32 / film.width
        );
    }
}

/// The steps of the fuzz targets of fuzz/fuzz_targets/, for their saved inputs.
fn replay(name: &str, data: &[u8]) {
    if name.starts_with("scene-") {
        let text = String::from_utf8_lossy(data);
        let base = Path::new("/nonexistent-illum-fuzz");
        if let Ok(mut scene) =
            Scene::from_toml_with_limits("fuzz.toml", &text, base, &Limits::lab())
        {
            scene.image.width = scene.image.width.min(8);
            scene.image.height = scene.image.height.min(8);
            scene.image.samples = 1;
            scene.shading.max_depth = scene.shading.max_depth.min(2);
            let _ = render(&scene);
        }
    } else if name.starts_with("mtl-") {
        if let Ok(materials) =
            illum::mesh::mtl::parse_mtl("fuzz.mtl", &String::from_utf8_lossy(data))
        {
            for m in &materials {
                let _ = illum::mesh::mtl_material(m);
            }
        }
    } else if name.starts_with("obj-") {
        let (obj, mtl) = match data.iter().position(|&b| b == 0) {
            Some(i) => (
                &data[..i],
                Some(String::from_utf8_lossy(&data[i + 1..]).into_owned()),
            ),
            None => (data, None),
        };
        let mut loader = |name: &str| mtl.clone().map(|t| (name.to_owned(), t));
        let limits = Limits {
            max_triangles: 100_000,
            ..Limits::lab()
        };
        let text = String::from_utf8_lossy(obj);
        let Ok(model) =
            illum::mesh::obj::parse_obj_with_limits("fuzz.obj", &text, &mut loader, &limits)
        else {
            return;
        };
        if model.triangles.is_empty() {
            return;
        }
        let faces: Vec<Face> = model
            .triangles
            .iter()
            .map(|t| Face {
                v: t.v,
                n: t.n,
                material: 0,
            })
            .collect();
        let mesh = Mesh::new(
            &model.positions,
            &model.normals,
            &faces,
            &Transform::default(),
            "fuzz.obj".into(),
        );
        let bounds = mesh.bounds;
        let mut scene = Scene::phong_grid();
        let center = (bounds.min + bounds.max) * 0.5;
        let size = (bounds.max - bounds.min).length().max(1.0);
        // A camera the validator would accept (finite, eye ≠ look_at); else the default.
        let eye = center + glam::Vec3A::new(0.3, 0.4, 1.0) * size;
        if eye.is_finite() && center.is_finite() && (eye - center).is_finite() && eye != center {
            scene.camera.look_at = center;
            scene.camera.eye = eye;
        }
        scene.image.width = 8;
        scene.image.height = 8;
        scene.shading.shadows = true;
        scene.objects = vec![Object {
            shape: Shape::Mesh(Arc::new(mesh)),
            material: 0,
        }];
        let _ = render(&scene);
    } else {
        panic!("{name}: a .bin regression must start with the name of its fuzz target");
    }
}

#[test]
fn every_regression_file_loads_and_renders_or_replays_without_a_panic() {
    let mut names: Vec<String> = std::fs::read_dir(dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 4, "{names:?}");
    for name in &names {
        let path = dir().join(name);
        if name.ends_with(".toml") {
            let film = render(&load(name));
            assert_finite(name, &film);
        } else if name.ends_with(".bin") {
            replay(name, &std::fs::read(&path).unwrap());
        }
    }
}

#[test]
fn a_head_on_ray_through_a_huge_or_tiny_index_goes_straight_on() {
    for name in ["huge-ior-head-on.toml", "tiny-ior-head-on.toml"] {
        let scene = load(name);
        let film = render(&scene);
        assert_finite(name, &film);
        // The centre sees the sphere head-on: its local colour plus what is behind (black).
        let c = film.get(8, 8);
        assert!(c.x > 0.0 && c.x < 1.0, "{name}: {c}");
    }
    // Off-centre rays leaving the index-3.4e38 sphere are totally reflected, never NaN.
    let t = illum_shading::refract(glam::Vec3A::new(0.6, -0.8, 0.0), glam::Vec3A::Y, 3.4e38);
    assert_eq!(t, None);
    let head_on = illum_shading::refract(-glam::Vec3A::Y, glam::Vec3A::Y, 3.4e38);
    assert_eq!(head_on, Some(-glam::Vec3A::Y));
}

#[test]
fn a_depth_cue_scale_near_the_f32_limit_interpolates_without_overflow() {
    let cue = illum_shading::DepthCue {
        z_front: 8.0,
        z_back: 40.0,
        s_front: 3.4e38,
        s_back: 0.0,
        color: glam::Vec3A::splat(0.5),
    };
    assert_eq!(cue.s0(40.0), 0.0);
    assert!(
        (cue.s0(24.0) / 1.7e38 - 1.0).abs() < 1e-6,
        "{}",
        cue.s0(24.0)
    );
    assert_eq!(cue.s0(8.0), 3.4e38);
    assert_finite(
        "huge-depth-cue-scale.toml",
        &render(&load("huge-depth-cue-scale.toml")),
    );
}

#[test]
fn a_grazing_shadow_ray_crosses_a_transparent_plane_once() {
    let scene = load("grazing-transmittance.toml");
    let film = render(&scene);
    // Every lit pixel sees plane 1 through plane 0 once: one flat green, k_t times the
    // unshadowed value, never k_t² of it.
    let lit: Vec<f32> = film
        .pixels
        .iter()
        .map(|c| c.y)
        .filter(|&g| g > 0.0)
        .collect();
    assert!(lit.len() > 100, "{} lit pixels", lit.len());
    let (lo, hi) = lit
        .iter()
        .fold((f32::MAX, 0.0f32), |(lo, hi), &g| (lo.min(g), hi.max(g)));
    assert!(hi - lo < 1e-4 * hi, "lit pixels range over [{lo}, {hi}]");
    assert!((lo - 0.029_369).abs() < 1e-4, "{lo}");
}
