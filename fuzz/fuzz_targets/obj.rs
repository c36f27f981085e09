//! OBJ text (up to the first NUL byte) → `parse_obj`, with every `mtllib` answered by the text
//! after the NUL; then the model is built as a mesh and rendered 8 × 8 from outside its
//! bounds. Never a panic; positions the reader accepts give a mesh the renderer can cast rays
//! at, however large or degenerate.
#![no_main]

use std::sync::Arc;

use illum::geometry::{Face, Mesh, Shape, Transform};
use illum::scene::Object;
use illum::{render, Limits, Scene};
use illum_shading::Vec3A;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], Some(&data[i + 1..])),
        None => (data, None),
    };
    let obj = String::from_utf8_lossy(obj);
    let mtl = mtl.map(|m| String::from_utf8_lossy(m).into_owned());
    let mut loader = |name: &str| mtl.clone().map(|t| (name.to_owned(), t));
    let limits = Limits {
        max_triangles: 100_000,
        ..Limits::lab()
    };
    let model =
        match illum::mesh::obj::parse_obj_with_limits("fuzz.obj", &obj, &mut loader, &limits) {
            Ok(m) => m,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                return;
            }
        };
    if model.triangles.is_empty() {
        return;
    }
    let faces: Vec<Face> = model
        .triangles
        .iter()
        .map(|t| Face {
            v: t.v,
            n: t.n,
            material: 0,
        })
        .collect();
    let mesh = Mesh::new(
        &model.positions,
        &model.normals,
        &faces,
        &Transform::default(),
        "fuzz.obj".into(),
    );
    let bounds = mesh.bounds;
    let mut scene = Scene::phong_grid();
    // Look at the model from outside its bounds.
    let center = (bounds.min + bounds.max) * 0.5;
    let size = (bounds.max - bounds.min).length().max(1.0);
    // A camera the validator would accept (finite, eye ≠ look_at); else the default.
    let eye = center + Vec3A::new(0.3, 0.4, 1.0) * size;
    if eye.is_finite() && center.is_finite() && (eye - center).is_finite() && eye != center {
        scene.camera.look_at = center;
        scene.camera.eye = eye;
    }
    scene.image.width = 8;
    scene.image.height = 8;
    scene.shading.shadows = true;
    scene.objects = vec![Object {
        shape: Shape::Mesh(Arc::new(mesh)),
        material: 0,
    }];
    let film = render(&scene);
    assert_eq!(film.pixels.len(), 64);
});
