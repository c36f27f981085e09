//! Ray throughput through the public `Tracer`: primary rays (`Tracer::closest_hit`, one per
//! pixel centre) and shadow rays (`Tracer::occluded`, from each primary hit towards each light
//! the point faces, as the renderer casts them), on one thread, reported in rays per second.
//! Scenes: `benches/scenes/spheres-1000-peer.toml` (1,000 spheres and a floor plane) and
//! `benches/scenes/bunny-1080p.toml` (69,451 triangles), both at 480×270; and, when it has been
//! generated (`illum bench --prepare`), `benches/scenes/mesh-1m.toml` (1,000,000 triangles).
//! Also the object BVH build over the 1,000 spheres' bounds. The bunny's mesh and BVH build is
//! `cargo bench -p illum --bench mesh -- bunny/mesh_and_bvh_build`, not repeated here.
//!
//! `cargo bench -p illum --bench rays`

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use illum::geometry::{Bvh, Ray};
use illum::visibility::Tracer;
use illum::Scene;
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

const WIDTH: u32 = 480;
const HEIGHT: u32 = 270;

fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../benches/scenes")
        .join(name)
}

fn load(name: &str) -> Scene {
    let path = scene_path(name);
    let mut scene = Scene::load(&path)
        .unwrap_or_else(|e| panic!("the benchmark needs {}: {e}", path.display()));
    scene.image.width = WIDTH;
    scene.image.height = HEIGHT;
    scene
}

/// One ray through every pixel centre, row by row.
fn primary_rays(tracer: &Tracer) -> Vec<Ray> {
    let frame = tracer.frame();
    (0..HEIGHT)
        .flat_map(|y| (0..WIDTH).map(move |x| frame.ray(x as f32 + 0.5, y as f32 + 0.5)))
        .collect()
}

/// The shadow rays the renderer would cast from the primary hits: from `p + ε n` towards
/// every light with `N·L > 0`, up to the light's distance less ε.
fn shadow_rays(scene: &Scene, tracer: &Tracer, primary: &[Ray]) -> Vec<(Ray, f32)> {
    let eps = tracer.epsilon();
    let mut out = Vec::new();
    for ray in primary {
        let Some(hit) = tracer.closest_hit(ray, 0.0, f32::INFINITY) else {
            continue;
        };
        let p = ray.at(hit.t);
        let mut n = scene.objects[hit.object].shape.normal_at(p, &hit.shape);
        if n.dot(ray.dir) > 0.0 {
            n = -n;
        }
        let origin = p + n * eps;
        for light in &scene.lights {
            let s = light.sample(p);
            if n.dot(s.l) <= 0.0 {
                continue;
            }
            let t_max = if s.distance.is_finite() {
                (s.distance - eps).max(0.0)
            } else {
                f32::INFINITY
            };
            out.push((Ray::new(origin, s.l), t_max));
        }
    }
    out
}

fn throughput(c: &mut Criterion, label: &str, scene: &Scene) {
    let tracer = Tracer::new(scene);
    let primary = primary_rays(&tracer);
    let shadow = shadow_rays(scene, &tracer, &primary);
    let hits = primary
        .iter()
        .filter(|r| tracer.closest_hit(r, 0.0, f32::INFINITY).is_some())
        .count();
    eprintln!(
        "{label}: {} primary rays ({hits} hit), {} shadow rays",
        primary.len(),
        shadow.len()
    );
    let mut g = c.benchmark_group(label);
    g.sample_size(10).measurement_time(Duration::from_secs(5));
    g.throughput(Throughput::Elements(primary.len() as u64));
    g.bench_function("primary_closest_hit", |b| {
        b.iter(|| {
            primary
                .iter()
                .filter(|r| tracer.closest_hit(r, 0.0, f32::INFINITY).is_some())
                .count()
        })
    });
    g.throughput(Throughput::Elements(shadow.len() as u64));
    g.bench_function("shadow_occluded", |b| {
        b.iter(|| {
            shadow
                .iter()
                .filter(|(r, t_max)| tracer.occluded(r, *t_max))
                .count()
        })
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    let spheres = load("spheres-1000-peer.toml");
    throughput(c, "spheres1000_480x270", &spheres);
    let bounds: Vec<_> = spheres
        .objects
        .iter()
        .filter_map(|o| o.shape.bounds())
        .collect();
    let mut g = c.benchmark_group("spheres1000");
    g.sample_size(20).measurement_time(Duration::from_secs(3));
    g.throughput(Throughput::Elements(bounds.len() as u64));
    g.bench_function("object_bvh_build", |b| {
        b.iter(|| Bvh::build(black_box(&bounds)))
    });
    g.finish();

    throughput(c, "bunny_480x270", &load("bunny-1080p.toml"));

    let mesh_1m = scene_path("mesh-1m.toml");
    if mesh_1m.exists() && scene_path("../../target/bench-data/displaced-sphere-1m.obj").exists() {
        throughput(c, "mesh1m_480x270", &load("mesh-1m.toml"));
    } else {
        eprintln!("rays: skipping mesh-1m (run `illum bench --prepare` to generate its mesh)");
    }
}

criterion_group!(rays, benches);
criterion_main!(rays);
