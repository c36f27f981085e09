//! `render_png` (bands converted and compressed as they finish, in both backends) writes the
//! bytes of the film path: `encode_png(&render(scene), encoding, compression)`. Both paths
//! render the same bands, so this holds the streaming — band order, 8-bit conversion, the
//! in-order deflate, progress and cancellation — to the film's encoder; the pixels are held to
//! an independent path by `tests/raster.rs` (the rasterizer against the ray caster) and
//! `tests/fast_path.rs` (the ray caster against the scalar reference).

use illum::film::{encode_png, Compression};
use illum::render::RenderPngError;
use illum::scene::Backend;
use illum::{render, render_png, Encoding, RenderOptions, Scene};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

fn film_path(scene: &Scene, compression: Compression) -> Vec<u8> {
    encode_png(&render(scene), scene.image.encoding, compression).unwrap()
}

fn streamed(scene: &Scene, compression: Compression) -> Vec<u8> {
    render_png(scene, &RenderOptions::default(), compression).unwrap()
}

fn sized(mut scene: Scene, width: u32, height: u32) -> Scene {
    scene.image.width = width;
    scene.image.height = height;
    scene
}

#[test]
fn every_example_scene_streams_the_bytes_of_the_film_path() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    for path in names {
        let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
        // Small, and a height that is not a whole number of bands (16 rows for the ray
        // caster, 64 for the rasterizer).
        let mut scene = sized(scene, 120, 70);
        for backend in [Backend::Raytrace, Backend::Raster] {
            scene.backend = backend;
            assert!(
                streamed(&scene, Compression::Fast) == film_path(&scene, Compression::Fast),
                "{} {backend:?}",
                path.display()
            );
        }
    }
}

#[test]
fn samples_srgb_other_levels_odd_sizes_and_the_rasterizer_stream_the_same_bytes() {
    let grid = Scene::phong_grid();
    let mut cases = vec![
        sized(grid.clone(), 1, 1),
        sized(grid.clone(), 1, 40),
        sized(grid.clone(), 333, 16),
        sized(grid.clone(), 200, 17),
    ];
    let mut srgb = sized(grid.clone(), 160, 90);
    srgb.image.encoding = Encoding::Srgb;
    cases.push(srgb);
    let mut samples = sized(grid.clone(), 96, 54);
    samples.image.samples = 3;
    cases.push(samples);
    for (w, h, samples) in [(160, 90, 1), (1, 1, 1), (70, 129, 2), (300, 64, 1)] {
        let mut raster = sized(grid.clone(), w, h);
        raster.image.samples = samples;
        raster.backend = Backend::Raster;
        cases.push(raster);
    }
    for scene in &cases {
        let what = format!(
            "{}×{} {:?} samples {} {:?}",
            scene.image.width,
            scene.image.height,
            scene.image.encoding,
            scene.image.samples,
            scene.backend
        );
        for compression in [Compression::Fast, Compression::Default] {
            assert!(
                streamed(scene, compression) == film_path(scene, compression),
                "{what} {compression:?}"
            );
        }
    }
}

#[test]
fn progress_reaches_every_row_and_a_cancelled_render_returns_cancelled() {
    let mut scene = sized(Scene::phong_grid(), 64, 100);
    for backend in [Backend::Raytrace, Backend::Raster] {
        scene.backend = backend;
        let most = AtomicU32::new(0);
        let progress = |rows: u32| {
            most.fetch_max(rows, Ordering::Relaxed);
        };
        let options = RenderOptions {
            progress: Some(&progress),
            cancel: None,
        };
        render_png(&scene, &options, Compression::Fast).unwrap();
        assert_eq!(most.load(Ordering::Relaxed), 100, "{backend:?}");

        let stop = AtomicBool::new(true);
        let options = RenderOptions {
            progress: None,
            cancel: Some(&stop),
        };
        assert!(
            matches!(
                render_png(&scene, &options, Compression::Fast),
                Err(RenderPngError::Cancelled(_))
            ),
            "{backend:?}"
        );
    }
}
