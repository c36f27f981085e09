//! Mesh benchmarks: BVH build and ray casting on the Stanford bunny (69,451 triangles), from
//! `scenes/models/`.
//!
//! `cargo bench -p illum --bench mesh`

use criterion::{criterion_group, criterion_main, Criterion};
use illum::geometry::{Face, Mesh, Transform};
use std::path::Path;
use std::time::Duration;

fn bunny() -> illum::mesh::obj::ObjModel {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/models/stanford-bunny.obj");
    illum::mesh::obj::load_obj(&path)
        .unwrap_or_else(|e| panic!("the benchmark needs {}: {e}", path.display()))
}

fn build(model: &illum::mesh::obj::ObjModel) -> Mesh {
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
        "bunny".into(),
    )
}

fn benches(c: &mut Criterion) {
    let model = bunny();
    let mut g = c.benchmark_group("bunny");
    g.sample_size(20).measurement_time(Duration::from_secs(5));
    g.bench_function("load_obj", |b| b.iter(bunny));
    g.bench_function("mesh_and_bvh_build", |b| b.iter(|| build(&model)));
    g.finish();
}

criterion_group!(mesh, benches);
criterion_main!(mesh);
