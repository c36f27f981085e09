//! Mesh benchmarks: reading and building the Stanford bunny (69,451 triangles, from
//! `scenes/models/`) and, where `illum bench --prepare` has written it, the 1,000,000-triangle
//! displaced sphere of `benches/scenes/mesh-1m.toml`: its parse (in parts, in parallel), its
//! mesh and BVH, the BVH alone, and the BVH's SAH cost (printed).
//!
//! `cargo bench -p illum --bench mesh`

use criterion::{criterion_group, criterion_main, Criterion};
use illum::geometry::{Aabb, Bvh, Face, Mesh, Transform};
use std::path::Path;
use std::time::Duration;

fn bunny() -> illum::mesh::obj::ObjModel {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/models/stanford-bunny.obj");
    illum::mesh::obj::load_obj(&path)
        .unwrap_or_else(|e| panic!("the benchmark needs {}: {e}", path.display()))
}

fn build(model: &illum::mesh::obj::ObjModel) -> Mesh {
    build_named(model, "bunny")
}

fn build_named(model: &illum::mesh::obj::ObjModel, name: &str) -> Mesh {
    let faces: Vec<Face> = model
        .triangles
        .iter()
        .map(|t| Face {
            v: t.v,
            n: t.n,
            material: 0,
        })
        .collect();
    Mesh::new(
        &model.positions,
        &model.normals,
        &faces,
        &Transform::default(),
        name.into(),
    )
}

fn benches(c: &mut Criterion) {
    let model = bunny();
    let mut g = c.benchmark_group("bunny");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    g.bench_function("load_obj", |b| b.iter(bunny));
    g.bench_function("mesh_and_bvh_build", |b| b.iter(|| build(&model)));
    g.finish();

    let big = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/bench-data/displaced-sphere-1m.obj");
    if !big.exists() {
        eprintln!("mesh1m skipped: run `illum bench --prepare` first");
        return;
    }
    let model = illum::mesh::obj::load_obj(&big).expect("the 1M-triangle mesh");
    let bounds: Vec<Aabb> = model
        .triangles
        .iter()
        .map(|t| {
            t.v.iter()
                .fold(Aabb::EMPTY, |b, &i| b.grow(model.positions[i as usize]))
        })
        .collect();
    let bvh = Bvh::build(&bounds);
    eprintln!(
        "mesh1m: {} triangles, {} BVH nodes, SAH cost {:.4}",
        bounds.len(),
        bvh.node_count(),
        bvh.sah_cost()
    );
    let mut g = c.benchmark_group("mesh1m");
    g.sample_size(10).measurement_time(Duration::from_secs(8));
    g.bench_function("load_obj", |b| {
        b.iter(|| illum::mesh::obj::load_obj(&big).unwrap())
    });
    g.bench_function("mesh_and_bvh_build", |b| {
        b.iter(|| build_named(&model, "mesh-1m"))
    });
    g.bench_function("bvh_build", |b| b.iter(|| Bvh::build(&bounds)));
    g.finish();
}

criterion_group!(mesh, benches);
criterion_main!(mesh);
