//! Meshes in scenes: OBJ files, MTL materials, interpolation modes, errors.

use glam::Vec3A;
use illum::{render, Scene};
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("illum-meshes-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A unit square in z = 0 split into two triangles, with a normal per vertex leaning outward
/// (so Phong and Gouraud differ from flat), seen head-on by an orthographic camera.
const SQUARE: &str = "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvn -0.5 -0.5 1\nvn 0.5 -0.5 1\nvn 0.5 0.5 1\nvn -0.5 0.5 1\nf 1//1 2//2 3//3\nf 1//1 3//3 4//4\n";

fn square_scene(dir: &Path, interpolation: &str) -> Scene {
    std::fs::write(dir.join("square.obj"), SQUARE).unwrap();
    let text = format!(
        r#"
[image]
width = 64
height = 64
[camera]
projection = "orthographic"
eye = [0, 0, 10]
height = 2
[shading]
model = "lambert"
interpolation = "{interpolation}"
ambient = 0
[[light]]
kind = "directional"
direction = [0, 0, -1]
[material.m]
kd = 1
[[object]]
kind = "mesh"
path = "square.obj"
material = "m"
"#
    );
    Scene::from_toml_in("square.toml", &text, dir).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn flat_shades_each_face_once_with_its_face_normal() {
    let d = temp_dir("flat");
    let film = render(&square_scene(&d, "flat"));
    // Face normal (0, 0, 1) = L: N·L = 1 everywhere, whatever the vertex normals say.
    for p in &film.pixels {
        assert!((p.x - 1.0).abs() < 1e-6, "{p}");
    }
}

#[test]
fn phong_interpolates_normals_and_gouraud_interpolates_colours() {
    let d = temp_dir("interp");
    let phong = render(&square_scene(&d, "phong"));
    let gouraud = render(&square_scene(&d, "gouraud"));
    // At the centre of the square (between pixels 31 and 32, take pixel (32, 31), at
    // x = 0.015625, y = 0.015625), the interpolated normal is nearly (0, 0, 1): N·L ≈ 1. Each
    // vertex normal (±0.5, ±0.5, 1)/√1.5 has N·L = 1/√1.5 = 0.816497, so Gouraud gives that
    // value everywhere (a weighted mean of four equal colours).
    let c = phong.get(32, 31).x;
    assert!(c > 0.999, "{c}");
    for p in &gouraud.pixels {
        assert!((p.x - 0.816_497).abs() < 1e-5, "{p}");
    }
    // Near a corner Phong's normal approaches the vertex normal: pixel (0, 63) is at
    // (−0.984, −0.984), on the diagonal, where vertex 1 weighs 0.992: N·L is just above 0.8165.
    let corner = phong.get(0, 63).x;
    assert!(corner > 0.8165 && corner < 0.83, "{corner}");
}

#[test]
fn cornell_box_uses_its_mtl_materials() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/cornell-box.toml");
    let mut s = Scene::load(&path).unwrap();
    s.image.width = 60;
    s.image.height = 60;
    s.image.samples = 1;
    let film = render(&s);
    // The left wall is `red` (Kd 1 0 0), the right `green`, both with Ka 0 and lit by the point
    // light: red and green only. The ceiling light panel has Ka 20: k_a I_a = 20 → white.
    let left = film.get(4, 30);
    assert!(left.x > 0.1 && left.y == 0.0 && left.z == 0.0, "{left}");
    let right = film.get(55, 30);
    assert!(right.y > 0.1 && right.x == 0.0 && right.z == 0.0, "{right}");
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert!(names.contains(&"models/cornell_box.obj#light"), "{names:?}");
    let light = s
        .materials
        .iter()
        .find(|m| m.name.ends_with("#light"))
        .unwrap();
    assert_eq!(light.material.k_a * light.material.o_d, Vec3A::splat(20.0));
}

#[test]
fn a_missing_or_broken_mesh_names_both_files() {
    let d = temp_dir("broken");
    std::fs::write(d.join("bad.obj"), "v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap();
    let scene = "[[object]]\nkind = \"mesh\"\npath = \"bad.obj\"\n";
    let e = Scene::from_toml_in("s.toml", scene, &d)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("s.toml:3:8: cannot load the mesh: "), "{e}");
    assert!(
        e.contains("bad.obj:3:7: `f` refers to vertex 3, but only 2 vertices"),
        "{e}"
    );
    let e = Scene::from_toml_in("s.toml", &scene.replace("bad.obj", "none.obj"), &d)
        .unwrap_err()
        .to_string();
    assert!(e.contains("none.obj: cannot read"), "{e}");
    let e = Scene::from_toml_in("s.toml", "[[object]]\nkind = \"mesh\"\n", &d)
        .unwrap_err()
        .to_string();
    assert!(e.contains("needs `path`"), "{e}");
    let e = Scene::from_toml_in(
        "s.toml",
        "[[object]]\nkind = \"mesh\"\npath = \"bad.obj\"\nradius = 1\n",
        &d,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("`object[0].radius` does not apply to a mesh"),
        "{e}"
    );
    let e = Scene::from_toml_in(
        "s.toml",
        "[[object]]\nkind = \"mesh\"\npath = \"bad.obj\"\ntransform = { scale = 0 }\n",
        &d,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("non-zero scale"), "{e}");
}

#[test]
fn transform_moves_the_mesh() {
    let d = temp_dir("transform");
    let mut s = square_scene(&d, "flat");
    let film = render(&s);
    assert!(film.get(32, 32).x > 0.5);
    // Scale 0.25 and translate by 0.6 right: the square now spans x ∈ [0.35, 0.85], so the
    // centre pixel sees nothing and pixel (54, 32) (x = 0.703) sees the square.
    let text = std::fs::read_to_string(d.join("square.obj")).unwrap();
    assert!(!text.is_empty());
    s = Scene::from_toml_in(
        "t.toml",
        "[image]\nwidth = 64\nheight = 64\n[camera]\nprojection = \"orthographic\"\neye = [0, 0, 10]\nheight = 2\n[shading]\nmodel = \"lambert\"\ninterpolation = \"flat\"\nambient = 0\n[[light]]\nkind = \"directional\"\ndirection = [0, 0, -1]\n[[object]]\nkind = \"mesh\"\npath = \"square.obj\"\ntransform = { scale = 0.25, translate = [0.6, 0, 0] }\n",
        &d,
    )
    .unwrap();
    let film = render(&s);
    assert_eq!(film.get(32, 32), Vec3A::ZERO);
    // The default material: k_d = 0.8, N·L = 1.
    assert!(
        (film.get(54, 32).x - 0.8).abs() < 1e-6,
        "{}",
        film.get(54, 32)
    );
}

#[test]
fn gl_lights_back_faces_with_the_front_normal() {
    // A plane facing away from the camera, lit from the camera's side. Outside `gl` its visible
    // (back) side is shaded with the normal turned towards the viewer: lit. In `gl`, one-sided
    // lighting keeps the front normal, which faces away from the light: only ambient.
    let text = |model: &str| {
        format!("[image]\nwidth = 4\nheight = 4\n[camera]\nprojection = \"orthographic\"\neye = [0, 0, 10]\nheight = 2\n[shading]\nmodel = \"{model}\"\nambient = 0.2\n[[light]]\nkind = \"directional\"\ndirection = [0, 0, -1]\n[[object]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, -1]\n")
    };
    let lit = render(&Scene::from_toml("a.toml", &text("blinn-phong")).unwrap())
        .get(1, 1)
        .x;
    let gl = render(&Scene::from_toml("b.toml", &text("gl")).unwrap())
        .get(1, 1)
        .x;
    // default material k_a = 0.2, k_d = 0.8: 0.2·0.2 + 0.8 = 0.84 versus 0.2·0.2 = 0.04
    assert!((lit - 0.84).abs() < 1e-6, "{lit}");
    assert!((gl - 0.04).abs() < 1e-6, "{gl}");
}

#[test]
fn mtl_illum_models_map_onto_the_shading_switches() {
    use illum::mesh::{mtl::parse_mtl, mtl_material};
    use illum_shading::Model;
    let text = "newmtl m\nKa 0.1\nKd 0.6 0.5 0.4\nKs 0.3\nNs 20\nNi 1.5\nd 0.25\nTf 0.5 0.6 0.7\nKe 0.05\n";
    let with = |illum: u32| {
        mtl_material(&parse_mtl("m.mtl", &format!("{text}illum {illum}\n")).unwrap()[0])
    };
    // 0: unlit, the colour is Kd (+ Ke) as emission.
    let m = with(0);
    assert_eq!(m.model, None);
    assert!(
        (m.material.emission - Vec3A::new(0.65, 0.55, 0.45))
            .abs()
            .max_element()
            < 1e-6
    );
    assert_eq!(m.material.k_d * m.material.o_d, Vec3A::ZERO);
    // 1: ambient + Lambert, no highlight.
    let m = with(1);
    assert_eq!(m.model, Some(Model::Lambert));
    assert_eq!(m.material.k_s * m.material.o_s, Vec3A::ZERO);
    // 2: Blinn-Phong with Ks and Ns; no ray-traced terms.
    let m = with(2);
    assert_eq!(m.model, Some(Model::BlinnPhong));
    assert_eq!(
        (m.material.k_s * m.material.o_s, m.material.n),
        (Vec3A::splat(0.3), 20.0)
    );
    assert_eq!((m.material.k_r, m.material.k_t), (Vec3A::ZERO, Vec3A::ZERO));
    // 3 and 8: mirror weighted by Ks.
    for i in [3, 8] {
        assert_eq!(with(i).material.k_r, Vec3A::splat(0.3));
    }
    // 4 and 9: glass, transparency 1 − d = 0.75.
    for i in [4, 9] {
        assert_eq!(with(i).material.k_t, Vec3A::splat(0.75));
    }
    // 5 and 7 are Fresnel-weighted; 6 and 7 refract with Tf and η = Ni.
    assert!(with(5).fresnel && with(7).fresnel && !with(6).fresnel && !with(3).fresnel);
    let m = with(6);
    assert_eq!(
        (m.material.k_t, m.material.ior),
        (Vec3A::new(0.5, 0.6, 0.7), 1.5)
    );
    // 10: its local part.
    assert_eq!(with(10).model, Some(Model::Lambert));
    // Emission is Ke everywhere else; Ka stays the ambient coefficient.
    let m = with(2);
    assert_eq!(
        (m.material.emission, m.material.k_a * m.material.o_d),
        (Vec3A::splat(0.05), Vec3A::splat(0.1))
    );
}
