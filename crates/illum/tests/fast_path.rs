//! The render's fast path against the scalar reference, on every example and benchmark scene:
//! `render()` (camera rays in packets, shadow rays in packets, the batched SIMD kernel) against
//! [`Integrator::pixel`] with the [`OnePoint`] shading (every camera and shadow ray alone
//! through the BVH, `shade_each` point by point). Both compose samples by the same integrator,
//! so this holds the visibility packets and the kernel to their one-at-a-time forms.
//!
//! The one tolerance, stated here once: every channel within [`TOLERANCE`] relative to
//! max(1, |reference|), and the same byte in at least 99.99 % of pixels. The two paths run the
//! same formulas; what differs is the light's direction (a division in `Light::sample`, a
//! reciprocal and products in the kernel) and the AVX2 kernel's fused multiply-adds, a few
//! units in the last place, which the specular power multiplies by up to n.

use illum::integrator::{Integrator, OnePoint};
use illum::render::render;
use illum::Scene;
use std::path::{Path, PathBuf};

/// Relative to max(1, |reference|): a `cos` of about 1 one unit in the last place apart
/// (2⁻²⁴ = 6e-8 relative) raised to the power n = 300, the mirror ball's, is 300 × 6e-8 =
/// 1.8e-5. Measured: 1.6e-5 (mirror-ball.toml), every other scene below 1.1e-5.
const TOLERANCE: f32 = 2e-5;

/// The share of pixels whose bytes must be equal (DESIGN.md: ≥ 99.99 %).
const SAME_BYTES: f64 = 0.9999;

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

/// Largest relative difference of any channel between the fast path and the reference, and
/// the number of pixels whose 8-bit value differs.
fn compare(scene: &Scene) -> (f32, usize) {
    let film = render(scene);
    let reference = Integrator::with_shading(scene, OnePoint);
    let (mut worst, mut bytes) = (0.0f32, 0usize);
    for y in 0..scene.image.height {
        for x in 0..scene.image.width {
            let fast = film.get(x, y);
            let slow = reference.pixel(x, y);
            let rel = (fast - slow).abs().max_element() / slow.abs().max_element().max(1.0);
            worst = worst.max(rel);
            let q = |c: glam::Vec3A| (c.clamp(glam::Vec3A::ZERO, glam::Vec3A::ONE) * 255.0).round();
            if q(fast) != q(slow) {
                bytes += 1;
            }
        }
    }
    (worst, bytes)
}

#[test]
fn the_fast_path_equals_the_scalar_reference_on_every_scene() {
    let files = scene_files();
    assert!(files.len() >= 20, "found {} scenes", files.len());
    let (mut worst_all, mut bytes_all, mut pixels_all) = (0.0f32, 0usize, 0usize);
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
            assert!(
                worst <= TOLERANCE,
                "{name}: worst relative difference {worst}"
            );
            worst_all = worst_all.max(worst);
            bytes_all += bytes;
            pixels_all += (scene.image.width * scene.image.height) as usize;
        }
    }
    let same = 1.0 - bytes_all as f64 / pixels_all as f64;
    eprintln!(
        "worst over all scenes: {worst_all:.2e}; {bytes_all} of {pixels_all} pixels differ by a byte"
    );
    assert!(
        same >= SAME_BYTES,
        "only {:.4} % of pixels have the same bytes",
        same * 100.0
    );
}
