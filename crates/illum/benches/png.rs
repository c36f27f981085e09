//! Film encoding benchmarks at 1920×1080: `Film::to_rgb8` alone (linear and sRGB), and the
//! whole PNG encode (`encode_png`: the 8-bit conversion plus deflate) with the fast
//! compression (the CLI's default) and zlib's default level. The film is the Phong grid of
//! `benches/scenes/phong-grid-1080p.toml`, rendered once, so deflate sees a real picture.
//! `to_rgb8_round_reference` is the conversion as it was before the fast path (`f32::round`
//! per channel), kept to measure the difference; the bytes are the same (a test in
//! `film/mod.rs` checks every float of [0, 1]).
//!
//! `cargo bench -p illum --bench png`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use illum::film::{encode_png, encode_rgb8, Compression};
use illum::{render, Encoding, Film, Scene};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn film() -> Film {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../benches/scenes/phong-grid-1080p.toml");
    let scene = Scene::load(&path)
        .unwrap_or_else(|e| panic!("the benchmark needs {}: {e}", path.display()));
    render(&scene)
}

/// `Film::to_rgb8(Linear)` as it was written before the fast path.
fn to_rgb8_round_reference(film: &Film) -> Vec<u8> {
    let mut out = Vec::with_capacity(film.pixels.len() * 3);
    for p in &film.pixels {
        for i in p.to_array() {
            let c = if i.is_nan() { 0.0 } else { i.clamp(0.0, 1.0) };
            out.push((255.0 * c).round() as u8);
        }
    }
    out
}

fn benches(c: &mut Criterion) {
    let film = film();
    let pixels = film.pixels.len() as u64;
    let mut g = c.benchmark_group("png_1080p");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(pixels));
    g.bench_function("to_rgb8_linear", |b| {
        b.iter(|| black_box(&film).to_rgb8(Encoding::Linear))
    });
    g.bench_function("to_rgb8_round_reference", |b| {
        b.iter(|| to_rgb8_round_reference(black_box(&film)))
    });
    g.bench_function("to_rgb8_srgb", |b| {
        b.iter(|| black_box(&film).to_rgb8(Encoding::Srgb))
    });
    let bytes = film.to_rgb8(Encoding::Linear);
    assert_eq!(bytes, to_rgb8_round_reference(&film));
    for (name, compression) in [
        ("fast", Compression::Fast),
        ("default", Compression::Default),
    ] {
        g.bench_function(format!("encode_png_{name}"), |b| {
            b.iter(|| encode_png(black_box(&film), Encoding::Linear, compression))
        });
        g.bench_function(format!("deflate_only_{name}"), |b| {
            b.iter(|| {
                encode_rgb8(
                    film.width,
                    film.height,
                    black_box(&bytes),
                    Encoding::Linear,
                    compression,
                )
            })
        });
    }
    g.finish();
}

criterion_group!(png, benches);
criterion_main!(png);
