//! `Limits` on every input path (scene text, scene files, OBJ and MTL files, meshes in scenes),
//! each with a message naming the key, what was found and the limit; and degenerate geometry,
//! handled explicitly: zero-area triangles, zero-radius spheres, zero-length normals.

use std::path::{Path, PathBuf};

use illum::mesh::obj::{load_obj, load_obj_with_limits, parse_obj_with_limits};
use illum::mesh::MeshError;
use illum::{render, Film, Limits, Scene, SceneError};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("illum-limits-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn lab_error(text: &str) -> String {
    Scene::from_toml_with_limits("lab.toml", text, Path::new("."), &Limits::lab())
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

#[test]
fn lab_limits_reject_what_the_command_line_accepts_with_the_key_and_the_limit() {
    let cases = [
        ("[image]\nwidth = 2048\n", "lab.toml:2:9: `image.width` is 2048: expected at most 1024 pixels (the lab limit)"),
        ("[image]\nheight = 1025\n", "lab.toml:2:10: `image.height` is 1025: expected at most 1024 pixels (the lab limit)"),
        ("[image]\nsamples = 8\n", "lab.toml:2:11: `image.samples` is 8: expected at most 4 (4 × 4 rays per pixel) (the lab limit)"),
        ("[shading]\nmax_depth = 20\n", "lab.toml:2:13: `shading.max_depth` is 20: expected at most 8 bounces (the lab limit)"),
    ];
    for (text, message) in cases {
        assert!(Scene::from_toml("cli.toml", text).is_ok(), "{text}");
        assert_eq!(lab_error(text), message);
    }
    let lights = "[[light]]\nkind = \"directional\"\ndirection = [0, 0, -1]\n".repeat(9);
    assert!(Scene::from_toml("cli.toml", &lights).is_ok());
    assert_eq!(
        lab_error(&lights),
        "lab.toml:25:1: `light[8]`: the scene has 9 lights, expected at most 8 (the lab limit)"
    );
    let objects = "[[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n".repeat(65);
    assert!(Scene::from_toml("cli.toml", &objects).is_ok());
    assert!(lab_error(&objects)
        .contains("`object[64]`: the scene has 65 objects, expected at most 64 (the lab limit)"));
}

#[test]
fn scene_text_and_files_over_the_size_limit_are_refused_before_parsing() {
    let big = format!("# {}\n", "x".repeat(70 * 1024));
    assert_eq!(
        lab_error(&big),
        "lab.toml:1:1: the scene is 70.0 KiB, more than the 64 KiB allowed for a scene (the lab limit)"
    );
    let d = temp_dir("scene-size");
    let path = d.join("big.toml");
    std::fs::write(&path, &big).unwrap();
    let e = Scene::load_with_limits(&path, &Limits::lab()).unwrap_err();
    assert!(
        matches!(&e, SceneError::Io { cause, .. } if cause.kind() == std::io::ErrorKind::FileTooLarge)
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}: cannot read: the file is 70.0 KiB, more than the 64 KiB allowed for a scene file (the lab limit)",
            path.display()
        )
    );
    assert!(
        Scene::load(&path).is_ok(),
        "the command line's limit is 64 MiB"
    );
    // A scene "file" that never ends is refused before it is read (issue 24: a device or a
    // FIFO is not a scene file; the read of a regular file stops at the limit).
    if Path::new("/dev/zero").exists() {
        let e = Scene::load_with_limits(Path::new("/dev/zero"), &Limits::lab()).unwrap_err();
        assert!(
            e.to_string().contains("it is a device, not a regular file"),
            "{e}"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";

#[test]
fn the_triangle_limit_holds_while_reading_and_over_all_the_meshes_of_a_scene() {
    let two = Limits {
        max_triangles: 2,
        ..Limits::lab()
    };
    let three = Limits {
        max_triangles: 3,
        ..Limits::lab()
    };
    // A quad is two triangles: it fits in 2; a second face crosses the limit at its line.
    assert!(parse_obj_with_limits("q.obj", QUAD, &mut |_| None, &two).is_ok());
    let e = parse_obj_with_limits("q.obj", &format!("{QUAD}f 1 3 4\n"), &mut |_| None, &two)
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "q.obj:6:1: `f`: this face makes more than 2 triangles: expected at most 2 (the lab limit)"
    );
    // In a scene, the limit is for all meshes together.
    let d = temp_dir("triangles");
    std::fs::write(d.join("quad.obj"), QUAD).unwrap();
    let mesh = "[[object]]\nkind = \"mesh\"\npath = \"quad.obj\"\n";
    let one = Scene::from_toml_with_limits("s.toml", mesh, &d, &three);
    assert!(one.is_ok());
    let e = Scene::from_toml_with_limits("s.toml", &mesh.repeat(2), &d, &three).unwrap_err();
    let m = e.to_string();
    assert!(m.starts_with("s.toml:6:8: cannot load the mesh: "), "{m}");
    assert!(
        m.contains("quad.obj:5:1: `f`: this face makes more than 1 triangles"),
        "{m}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn obj_and_mtl_files_over_the_size_limit_are_errors_not_warnings() {
    let d = temp_dir("mesh-size");
    let small = Limits {
        max_mesh_bytes: 100,
        ..Limits::lab()
    };
    let obj = d.join("m.obj");
    std::fs::write(&obj, format!("mtllib m.mtl\nusemtl a\n{QUAD}")).unwrap();
    std::fs::write(
        d.join("m.mtl"),
        format!("newmtl a\nKd 1 0 0\n# {}\n", "x".repeat(200)),
    )
    .unwrap();
    assert!(load_obj(&obj).is_ok());
    let e = load_obj_with_limits(&obj, &small).unwrap_err();
    assert!(
        matches!(&e, MeshError::Io { cause, .. } if cause.kind() == std::io::ErrorKind::FileTooLarge)
    );
    assert_eq!(
        e.to_string(),
        format!(
            "{}: cannot read: the file is 221 bytes, more than the 100 bytes allowed for an MTL file (the lab limit)",
            d.join("m.mtl").display()
        )
    );
    std::fs::write(&obj, format!("{QUAD}# {}\n", "x".repeat(200))).unwrap();
    let e = load_obj_with_limits(&obj, &small).unwrap_err();
    assert!(
        e.to_string()
            .ends_with("more than the 100 bytes allowed for an OBJ file (the lab limit)"),
        "{e}"
    );
    // A device is refused at once, not read.
    if Path::new("/dev/zero").exists() {
        let e = load_obj(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/dev/zero: cannot read: not a regular file (a model must be an OBJ file on disk)"
        );
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn the_command_line_limits_let_big_models_through() {
    let l = Limits::cli();
    assert!(l.max_triangles >= 50_000_000);
    assert!(l.max_mesh_bytes >= 2 << 30);
    // 100 000 triangles parse under the default limits (parse_obj uses them).
    let mut text = String::from("v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    text.push_str(&"f 1 2 3\n".repeat(100_000));
    let m = illum::mesh::obj::parse_obj("big.obj", &text, &mut |_| None).unwrap();
    assert_eq!(m.triangles.len(), 100_000);
}

// Degenerate geometry.

fn mesh_scene(dir: &Path, obj: &str, interpolation: &str) -> Film {
    std::fs::write(dir.join("m.obj"), obj).unwrap();
    let text = format!(
        "[image]\nwidth = 24\nheight = 24\n[camera]\neye = [0.5, 0.5, 3]\nlook_at = [0.5, 0.5, 0]\n\
         [shading]\ninterpolation = \"{interpolation}\"\n[[light]]\nkind = \"point\"\nposition = [2, 3, 4]\n\
         [material.m]\nks = 0.5\nn = 20\n[[object]]\nkind = \"mesh\"\npath = \"m.obj\"\nmaterial = \"m\"\n"
    );
    let scene = Scene::from_toml_in("m.toml", &text, dir).unwrap_or_else(|e| panic!("{e}"));
    let film = render(&scene);
    assert!(film.pixels.iter().all(|c| c.is_finite()));
    film
}

#[test]
fn zero_length_normals_fall_back_to_the_face_normal_end_to_end() {
    let d = temp_dir("zero-normal");
    let quad_faces = "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n";
    let verts = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
    for interpolation in ["flat", "gouraud", "phong"] {
        let without = mesh_scene(&d, &format!("{verts}f 1 2 3\nf 1 3 4\n"), interpolation);
        let zero = mesh_scene(&d, &format!("{verts}vn 0 0 0\n{quad_faces}"), interpolation);
        let true_normal = mesh_scene(&d, &format!("{verts}vn 0 0 1\n{quad_faces}"), interpolation);
        assert!(without.pixels.iter().any(|c| c.x > 0.3), "the quad is lit");
        assert_eq!(
            zero.pixels, true_normal.pixels,
            "{interpolation}: vn 0 0 0 is the face normal"
        );
        assert_eq!(zero.pixels, without.pixels, "{interpolation}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn zero_area_triangles_are_kept_never_hit_and_change_nothing() {
    let d = temp_dir("zero-area");
    let verts = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 0\n";
    let clean = mesh_scene(&d, &format!("{verts}f 1 2 3\nf 1 3 4\n"), "phong");
    // A repeated vertex, three collinear points (1, 3, 5 lie on y = x), and all three equal.
    let degenerate = "f 1 1 2\nf 1 3 5\nf 2 2 2\n";
    let with = mesh_scene(
        &d,
        &format!("{verts}f 1 2 3\n{degenerate}f 1 3 4\n"),
        "phong",
    );
    assert_eq!(with.pixels, clean.pixels);
    let m = load_obj(&d.join("m.obj")).unwrap();
    assert_eq!(
        m.triangles.len(),
        5,
        "degenerate faces are kept (and never hit)"
    );
    // A model of degenerate faces only loads and shows nothing but the background.
    let only = mesh_scene(&d, &format!("{verts}{degenerate}"), "gouraud");
    assert!(only.pixels.iter().all(|c| *c == glam::Vec3A::ZERO));
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn zero_and_negative_radius_spheres_are_rejected_at_the_value() {
    for (r, shown) in [("0", "0"), ("-1", "-1"), ("0.0", "0"), ("1e-50", "0")] {
        let text = format!("[[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = {r}\n");
        let e = Scene::from_toml("s.toml", &text).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("s.toml:4:10: `object[0].radius` is {shown}: expected a number > 0")
        );
    }
}
