//! Textures, in-process: reading Spot's 1024 × 1024 sRGB PNG (decode, sRGB to linear, all mip
//! levels), the mip levels alone, and a million trilinear look-ups, at scattered (u, v) and
//! levels of detail (nearly every one a cache miss) and in rows (as a render reads them). The
//! renders of textured Spot at 1080p are `illum bench`'s
//! (benches/scenes/spot-*-1080p*.toml; BENCHMARKS.md, "Textures").
//!
//! `cargo bench -p illum --bench textures`

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{Vec2, Vec4};
use illum::texture::{decode_texture, ColorSpace, Filter, MapOptions, Texture, TextureMap};
use illum::Limits;
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

fn benches(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/models/spot_texture.png");
    let bytes = std::fs::read(&path).expect("Spot's texture");
    let limits = Limits::cli();
    let mut g = c.benchmark_group("textures");
    g.sample_size(20).measurement_time(Duration::from_secs(8));
    g.bench_function("spot_texture.png: decode, sRGB, mip levels", |b| {
        b.iter(|| decode_texture(black_box(&bytes), "spot", ColorSpace::Srgb, &limits).unwrap())
    });
    let decoded = decode_texture(&bytes, "spot", ColorSpace::Srgb, &limits).unwrap();
    let level0: Vec<Vec4> = (0..1024)
        .flat_map(|y| (0..1024).map(move |x| (x, y)))
        .map(|(x, y)| decoded.levels()[0].texel(x, y))
        .collect();
    g.bench_function("1024 × 1024: mip levels alone", |b| {
        b.iter(|| Texture::from_linear(1024, 1024, black_box(level0.clone()), false, "spot"))
    });
    let map = TextureMap {
        texture: Arc::new(decoded),
        options: MapOptions::default(),
    };
    // A fixed scatter of (u, v, λ): a linear congruential sequence, the same every run.
    let mut seed = 12345u32;
    let mut next = || {
        seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (seed >> 8) as f32 / (1 << 24) as f32
    };
    let probes: Vec<(Vec2, f32)> = (0..1_000_000)
        .map(|_| (Vec2::new(next(), next()), 6.0 * next()))
        .collect();
    let look_ups = |probes: &[(Vec2, f32)]| {
        probes.iter().fold(Vec4::ZERO, |acc, &(uv, lod)| {
            acc + map.sample(uv, lod, Filter::Trilinear, &mut |_| {})
        })
    };
    g.bench_function("1M trilinear look-ups, scattered", |b| {
        b.iter(|| look_ups(black_box(&probes)))
    });
    // As a render reads them: row after row of a 1000 × 1000 sweep over the texture, λ = 0.5.
    let rows: Vec<(Vec2, f32)> = (0..1_000_000)
        .map(|i| {
            let (x, y) = ((i % 1000) as f32, (i / 1000) as f32);
            (Vec2::new((x + 0.5) / 1000.0, 1.0 - (y + 0.5) / 1000.0), 0.5)
        })
        .collect();
    g.bench_function("1M trilinear look-ups, in rows", |b| {
        b.iter(|| look_ups(black_box(&rows)))
    });
    g.finish();
}

criterion_group!(textures, benches);
criterion_main!(textures);
