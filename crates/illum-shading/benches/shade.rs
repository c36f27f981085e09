//! Shading throughput over a 1920×1080 buffer of points, in pixel-lights per second: the
//! scalar `shade` against the batched `shade_batch`, Phong's R·V against Blinn's N·H, on one
//! thread and on two (the buffer split in halves).
//!
//! `cargo bench -p illum-shading --bench shade`
//!
//! The points are a sphere seen head-on filling the frame (every pixel a surface point with
//! its own normal), `V = +z`, one material with n = 32, four point lights (or the same four
//! at infinity, where Blinn's `H` is constant), and linear fog
//! applied after the lighting as the renderer's atmosphere does — the workload of the
//! performance issue's hand-written kernel.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use illum_shading::{
    shade, shade_batch, Fog, FogMode, Light, Material, Model, PointBatch, Settings, SurfacePoint,
    Unshadowed, Vec3A,
};
use std::time::Duration;

const W: usize = 1920;
const H: usize = 1080;

fn points() -> Vec<SurfacePoint> {
    let mut out = Vec::with_capacity(W * H);
    for y in 0..H {
        for x in 0..W {
            // A unit sphere's front hemisphere over [-1.78, 1.78] × [-1, 1], wrapped where the
            // pixel is off the disc so every point is a valid surface point.
            let u = (x as f32 + 0.5) / W as f32 * 2.0 - 1.0;
            let v = 1.0 - (y as f32 + 0.5) / H as f32 * 2.0;
            let (px, py) = (u * 0.99, v * 0.99);
            let r2 = (px * px + py * py).min(0.98);
            let s = if px * px + py * py > 0.98 {
                (0.98 / (px * px + py * py)).sqrt()
            } else {
                1.0
            };
            let n = Vec3A::new(px * s, py * s, (1.0 - r2).sqrt());
            out.push(SurfacePoint::new(
                n * 2.0 + Vec3A::new(0.0, 0.0, -6.0),
                n,
                Vec3A::Z,
            ));
        }
    }
    out
}

fn lights() -> Vec<Light> {
    vec![
        Light::point(Vec3A::new(-6.0, 5.0, 4.0), Vec3A::new(0.5, 0.4, 0.35)),
        Light::point(Vec3A::new(6.0, 4.0, 3.0), Vec3A::new(0.3, 0.35, 0.45)),
        Light::point(Vec3A::new(0.0, -6.0, 2.0), Vec3A::splat(0.2)),
        Light::point(Vec3A::new(1.0, 8.0, -2.0), Vec3A::splat(0.25)),
    ]
}

/// The same four lights at infinity (their directions from the centre of the sphere): with
/// `V` constant as well, `H` is one vector per light for the whole image.
fn directional_lights() -> Vec<Light> {
    lights()
        .into_iter()
        .map(|l| match l.kind {
            illum_shading::LightKind::Point { position } => {
                Light::directional(Vec3A::new(0.0, 0.0, -6.0) - position, l.diffuse)
            }
            _ => l,
        })
        .collect()
}

fn fog() -> Fog {
    Fog {
        mode: FogMode::Linear {
            start: 2.0,
            end: 12.0,
        },
        color: Vec3A::new(0.5, 0.55, 0.6),
    }
}

/// Shade `pts` into `out` with the scalar path, then fog.
fn scalar(
    settings: &Settings,
    m: &Material,
    lights: &[Light],
    pts: &[SurfacePoint],
    out: &mut [Vec3A],
) {
    let fog = fog();
    for (p, o) in pts.iter().zip(out) {
        let c = shade(settings, m, lights, p, |_, _| 1.0).color();
        let f = fog.factor(-p.p.z);
        *o = f * c + (1.0 - f) * fog.color;
    }
}

/// Shade `batch` into `out` with the batched path, then fog.
fn batched(
    settings: &Settings,
    m: &Material,
    lights: &[Light],
    batch: &PointBatch,
    out: &mut [Vec3A],
) {
    shade_batch(
        settings,
        std::slice::from_ref(m),
        lights,
        batch,
        Unshadowed,
        out,
    );
    let fog = fog();
    for (i, o) in out.iter_mut().take(batch.len()).enumerate() {
        let f = fog.factor(-batch.point(i).p.z);
        *o = f * *o + (1.0 - f) * fog.color;
    }
}

fn benches(c: &mut Criterion) {
    let pts = points();
    let point_lights = lights();
    let directional = directional_lights();
    let m = Material::lecture(0.1, 0.6, 0.4, 32.0, Vec3A::new(0.8, 0.5, 0.3));
    // Batches of one 64-pixel-high band each, as a renderer would hand over a tile.
    let halves: Vec<&[SurfacePoint]> = pts.chunks(pts.len() / 2).collect();
    let bands = |part: &[SurfacePoint]| -> Vec<PointBatch> {
        part.chunks(W * 8)
            .map(|chunk| {
                let mut b = PointBatch::with_capacity(chunk.len());
                for p in chunk {
                    b.push(p, 0);
                }
                b
            })
            .collect()
    };
    let batches: Vec<Vec<PointBatch>> = halves.iter().map(|h| bands(h)).collect();
    let mut g = c.benchmark_group("shade_1080p_4_lights");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .throughput(Throughput::Elements((W * H * point_lights.len()) as u64));
    for (kind, lights) in [("point", &point_lights), ("directional", &directional)] {
        for model in [Model::Phong, Model::BlinnPhong] {
            let settings = Settings::new(model, Vec3A::splat(0.2));
            for threads in [1usize, 2] {
                g.bench_function(
                    BenchmarkId::new(format!("scalar/{kind}/{}", model.name()), threads),
                    |b| {
                        let mut out = vec![Vec3A::ZERO; W * H];
                        b.iter(|| {
                            if threads == 1 {
                                scalar(&settings, &m, lights, &pts, &mut out);
                            } else {
                                let (a, rest) = out.split_at_mut(halves[0].len());
                                std::thread::scope(|s| {
                                    s.spawn(|| scalar(&settings, &m, lights, halves[0], a));
                                    scalar(&settings, &m, lights, halves[1], rest);
                                });
                            }
                        });
                    },
                );
                g.bench_function(
                    BenchmarkId::new(format!("batch/{kind}/{}", model.name()), threads),
                    |b| {
                        let mut out = vec![Vec3A::ZERO; W * 8];
                        let mut out2 = vec![Vec3A::ZERO; W * 8];
                        b.iter(|| {
                            if threads == 1 {
                                for batch in batches.iter().flatten() {
                                    batched(&settings, &m, lights, batch, &mut out);
                                }
                            } else {
                                std::thread::scope(|s| {
                                    s.spawn(|| {
                                        for batch in &batches[0] {
                                            batched(&settings, &m, lights, batch, &mut out2);
                                        }
                                    });
                                    for batch in &batches[1] {
                                        batched(&settings, &m, lights, batch, &mut out);
                                    }
                                });
                            }
                        });
                    },
                );
            }
        }
    }
    g.finish();
}

criterion_group!(shading, benches);
criterion_main!(shading);
