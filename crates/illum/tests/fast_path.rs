//! The render's fast path against the scalar reference: `render()` (tiles, hits shaded in
//! batches by `Tracer::shade_hits`) must give every pixel the colour `Tracer::pixel` (one
//! sample at a time through `shade_hit`) gives it, on every example and benchmark scene.

use illum::render::{render, Tracer};
use illum::Scene;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scene_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for dir in ["scenes", "benches/scenes"] {
        for e in std::fs::read_dir(root().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|e| e == "toml") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

/// Largest difference of any channel between the fast and the scalar path, and the number
/// of pixels whose 8-bit value differs.
fn compare(scene: &Scene) -> (f32, usize) {
    let film = render(scene);
    let tracer = Tracer::new(scene);
    let (mut worst, mut bytes) = (0.0f32, 0usize);
    for y in 0..scene.image.height {
        for x in 0..scene.image.width {
            let fast = film.get(x, y);
            let scalar = tracer.pixel(x, y);
            worst = worst.max((fast - scalar).abs().max_element());
            let q = |c: glam::Vec3A| (c.clamp(glam::Vec3A::ZERO, glam::Vec3A::ONE) * 255.0).round();
            if q(fast) != q(scalar) {
                bytes += 1;
            }
        }
    }
    (worst, bytes)
}

#[test]
fn batched_render_equals_the_scalar_path_on_every_scene() {
    let files = scene_files();
    assert!(files.len() >= 20, "found {} scenes", files.len());
    let mut worst_all = 0.0f32;
    for file in &files {
        let Ok(base) = Scene::load(file) else {
            // Benchmark data not generated (the 1M-triangle mesh): nothing to compare.
            assert!(
                file.to_string_lossy().contains("mesh-1m"),
                "{} does not load",
                file.display()
            );
            continue;
        };
        // The scene's own models at 1 and 2 samples, and the OpenGL model (per-vertex clamp)
        // where its materials allow it (shininess ≤ 128).
        let mut gl = base.clone();
        let gl = gl.set_model(illum_shading::Model::Gl).is_ok().then_some(gl);
        for (samples, base) in [(1, Some(&base)), (2, Some(&base)), (1, gl.as_ref())] {
            let Some(base) = base else { continue };
            let mut scene = base.clone();
            let aspect = scene.image.height as f32 / scene.image.width as f32;
            scene.image.width = 96;
            scene.image.height = ((96.0 * aspect).round() as u32).max(1);
            scene.image.samples = samples;
            let (worst, bytes) = compare(&scene);
            let name = file.file_name().unwrap().to_string_lossy();
            let model = scene.shading.settings.model.name();
            eprintln!(
                "{name:<28} {model:<11} samples {samples}: worst {worst:.2e}, {bytes} bytes differ"
            );
            // Measured: worst 1.2e-6; a byte may flip where a value sits on a rounding edge.
            assert!(worst < 2e-5, "{name}: worst difference {worst}");
            assert!(
                bytes * 1000 <= (scene.image.width * scene.image.height) as usize,
                "{name}: {bytes} pixels differ by a byte"
            );
            worst_all = worst_all.max(worst);
        }
    }
    eprintln!("worst over all scenes: {worst_all:.2e}");
}
