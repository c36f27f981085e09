//! `illum grade` at 960×540, in-process: a student's image that matches (the render, the edge
//! check), and two that do not — the Phong grid with R mirrored, and the built-in assignment
//! (shadows, two lights, a depth cue, sRGB) with L reversed — where every mistake of the
//! catalogue is rendered at the compared pixels, the best in pairs, and the fit and the
//! evidence are made. The bound is 2 s on 2 cores.
//!
//! `cargo bench -p illum --bench grade`

use criterion::{criterion_group, criterion_main, Criterion};
use illum::integrator::Integrator;
use illum::teach::grade::{
    assignment, grade, render_variant, Mistake, StudentImage, Tolerance, Variant,
};
use illum::{RenderOptions, Scene};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn student(scene: &Scene, mistakes: &[Mistake]) -> StudentImage {
    let integrator = Integrator::new(scene);
    let pixels: Vec<u32> = (0..scene.image.width * scene.image.height).collect();
    let v = Variant {
        mistakes: mistakes.to_vec(),
    };
    StudentImage {
        width: scene.image.width,
        height: scene.image.height,
        pixels: render_variant(scene, &integrator, &v, &pixels),
    }
}

fn benches(c: &mut Criterion) {
    let grid =
        Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/phong-grid.toml"))
            .expect("the example scene");
    let mut task = Scene::from_toml("assignment.toml", assignment::ASSIGNMENT).expect("valid");
    task.image.width = 960;
    task.image.height = 540;
    let cases = [
        ("phong-grid/match", &grid, student(&grid, &[])),
        (
            "phong-grid/reflect-sign",
            &grid,
            student(&grid, &[Mistake::ReflectSign]),
        ),
        (
            "assignment/light-vector-reversed",
            &task,
            student(&task, &[Mistake::LightVectorReversed]),
        ),
    ];
    let mut g = c.benchmark_group("grade-960x540");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    for (name, scene, image) in &cases {
        g.bench_function(*name, |b| {
            b.iter(|| {
                grade(
                    black_box(scene),
                    black_box(image),
                    Tolerance::default(),
                    &RenderOptions::default(),
                )
                .expect("not cancelled")
            });
        });
    }
    g.finish();
}

criterion_group!(grading, benches);
criterion_main!(grading);
