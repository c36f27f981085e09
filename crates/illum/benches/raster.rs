//! Rasterizer benchmarks on the bunny and the teapot at 1920×1080: set-up (transform, clip,
//! snap, cull, bin), fill (edge functions and the top-left rule over every tile, no depth test,
//! no shading), and the whole render against the ray caster's.
//!
//! `cargo bench -p illum --bench raster`

use criterion::{criterion_group, criterion_main, Criterion};
use illum::raster::{raster_scene, Rasterizer};
use illum::scene::Backend;
use illum::{render, Scene};
use std::path::Path;
use std::time::Duration;

fn load(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../benches/scenes")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("the benchmark needs {}: {e}", path.display()))
}

fn benches(c: &mut Criterion) {
    for (label, file) in [
        ("bunny", "bunny-1080p.toml"),
        ("teapot", "teapot-1080p.toml"),
    ] {
        let scene = raster_scene(&load(file));
        let mut g = c.benchmark_group(label);
        g.sample_size(10).measurement_time(Duration::from_secs(8));
        g.bench_function("raster_setup", |b| b.iter(|| Rasterizer::new(&scene)));
        let raster = Rasterizer::new(&scene);
        g.bench_function("raster_fill", |b| b.iter(|| raster.coverage()));
        let mut raster_scene = scene.clone();
        raster_scene.backend = Backend::Raster;
        g.bench_function("raster_render", |b| b.iter(|| render(&raster_scene)));
        g.bench_function("raytrace_render", |b| b.iter(|| render(&scene)));
        g.finish();
    }
}

criterion_group!(raster, benches);
criterion_main!(raster);
