//! End-to-end renders checked against numbers derived by hand from the lecture's formulas.

use glam::Vec3A;
use illum::film::{encode_png, Compression};
use illum::{render, Encoding, Scene};
use std::path::{Path, PathBuf};

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

fn scene(text: &str) -> Scene {
    Scene::from_toml("test.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

fn close(a: f32, b: f64, tol: f64) -> bool {
    (f64::from(a) - b).abs() <= tol
}

#[test]
fn builtin_scene_equals_scenes_phong_grid_toml() {
    let file = Scene::load(&scenes_dir().join("phong-grid.toml")).unwrap();
    let builtin = Scene::phong_grid();
    let a = encode_png(&render(&builtin), Encoding::Linear, Compression::Fast).unwrap();
    let b = encode_png(&render(&file), file.image.encoding, Compression::Fast).unwrap();
    assert_eq!((file.image.width, file.image.height), (960, 540));
    assert!(
        a == b,
        "the built-in scene and scenes/phong-grid.toml render different bytes"
    );
}

/// Two pixels of the Phong figure, derived independently (double precision, the formulas written
/// out): orthographic view of height 8 over 960×540, so pixel (i, j) is at
/// x = (2(i + 0.5)/960 − 1)·(8·960/540)/2, y = (1 − 2(j + 0.5)/540)·4; the ray along −z meets the
/// unit sphere at z = √(1 − dx² − dy²); N = (dx, dy, z), V = (0, 0, 1),
/// L = normalize((−20, 20, 40) − P), R = 2N(N·L) − L, I = k_a I_a + I_p (k_d N·L + k_s (R·V)^n).
#[test]
fn phong_grid_pixels_match_the_formula() {
    let film = render(&Scene::phong_grid());
    // Pixel (480, 270): the middle sphere (k_s = 0.25, n = 10), P = (0.0074074, −0.0074074, 0.99995).
    // N·L = 0.80322, R·V = 0.79694 → I = 0.1 + 0.45·0.80322 + 0.25·0.79694^10 = 0.487282
    let c = film.get(480, 270);
    assert!(close(c.x, 0.487_281_854, 2e-6), "{c}");
    assert_eq!(
        (c.x, c.x),
        (c.y, c.z),
        "white light on a white sphere is grey"
    );
    // Pixel (142, 101): the top-left sphere (k_s = 0.1, n = 3), P = (−5, 2.496296, 0.999993).
    // N·L = 0.859430, R·V = 0.857981 → I = 0.1 + 0.45·0.859430 + 0.1·0.857981^3 = 0.549902
    let c = film.get(142, 101);
    assert!(close(c.x, 0.549_901_938, 2e-6), "{c}");
    // Encoded: round(255·0.487282) = 124, round(255·0.549902) = 140.
    let bytes = film.to_rgb8(Encoding::Linear);
    assert_eq!(bytes[(270 * 960 + 480) * 3], 124);
    assert_eq!(bytes[(101 * 960 + 142) * 3], 140);
    // The background is black.
    assert_eq!(film.get(0, 0), Vec3A::ZERO);
}

/// A plane facing an orthographic camera at distance 25, lit head-on by a directional light:
/// I = k_a I_a + k_d I_p N·L = 0.1 + 0.5·1 = 0.6 everywhere.
const WALL: &str = r#"
[image]
width = 8
height = 8
[camera]
projection = "orthographic"
eye = [0, 0, 0]
look_at = [0, 0, -1]
height = 2
[shading]
model = "lambert"
[[light]]
kind = "directional"
direction = [0, 0, -1]
[material.m]
ka = 0.1
kd = 0.5
[[object]]
kind = "plane"
point = [0, 0, -25]
normal = [0, 0, 1]
material = "m"
"#;

#[test]
fn depth_cue_on_a_wall() {
    let plain = render(&scene(WALL));
    assert!(close(plain.get(3, 3).x, 0.6, 1e-6));
    // z_f = 10, z_b = 40, s_f = 1, s_b = 0, z0 = 25: s0 = 0 + (25 − 40)(1 − 0)/(10 − 40) = 0.5
    // I' = 0.5·0.6 + 0.5·0.5 = 0.55
    let cued = render(&scene(&format!(
        "{WALL}\n[depth_cue]\nfront = 10\nback = 40\ncolor = 0.5\n"
    )));
    assert!(close(cued.get(3, 3).x, 0.55, 1e-6), "{}", cued.get(3, 3));
    // The wall beyond the back plane (z0 = 50 → clamped to 40 → s0 = 0): only the atmosphere.
    let far = WALL.replace("point = [0, 0, -25]", "point = [0, 0, -50]");
    let cued = render(&scene(&format!(
        "{far}\n[depth_cue]\nfront = 10\nback = 40\ncolor = 0.5\n"
    )));
    assert!(close(cued.get(3, 3).x, 0.5, 1e-6), "{}", cued.get(3, 3));
    // In front of the front plane (z0 = 5 → clamped to 10 → s0 = 1): unchanged, with s_f = 0.8
    // instead: I' = 0.8·0.6 + 0.2·0.5 = 0.58.
    let near = WALL.replace("point = [0, 0, -25]", "point = [0, 0, -5]");
    let cued = render(&scene(&format!(
        "{near}\n[depth_cue]\nfront = 10\nback = 40\ns_front = 0.8\ncolor = 0.5\n"
    )));
    assert!(close(cued.get(3, 3).x, 0.58, 1e-6), "{}", cued.get(3, 3));
}

#[test]
fn fog_on_a_wall() {
    // exp fog, density 0.02, z = 25: f = e^(−0.5) = 0.606531; C' = 0.6 f + 0.5 (1 − f) = 0.560653
    let fogged = render(&scene(&format!(
        "{WALL}\n[fog]\nmode = \"exp\"\ndensity = 0.02\ncolor = 0.5\n"
    )));
    assert!(
        close(fogged.get(3, 3).x, 0.560_653_066, 1e-6),
        "{}",
        fogged.get(3, 3)
    );
    // linear fog 0..50 at z = 25: f = 0.5 → 0.55
    let fogged = render(&scene(&format!(
        "{WALL}\n[fog]\nmode = \"linear\"\nstart = 0\nend = 50\ncolor = 0.5\n"
    )));
    assert!(close(fogged.get(3, 3).x, 0.55, 1e-6));
}

#[test]
fn background_is_never_depth_cued() {
    let text = WALL.replace(
        "kind = \"plane\"",
        "kind = \"sphere\"\ncenter = [100, 0, -25]\nradius = 1\n#",
    );
    let text = text.replace("point = [0, 0, -25]\nnormal = [0, 0, 1]\n", "");
    let s = scene(&format!(
        "{}\n[depth_cue]\nfront = 1\nback = 2\ncolor = 0.5\n",
        text.replace("height = 8\n", "height = 8\nbackground = [0.2, 0.3, 0.4]\n")
    ));
    assert_eq!(render(&s).get(3, 3), Vec3A::new(0.2, 0.3, 0.4));
}

#[test]
fn shadows_under_a_sphere() {
    // A unit sphere at height 2 above the floor y = 0, a light straight above at y = 10.
    let text = r#"
[image]
width = 61
height = 1
[camera]
projection = "orthographic"
eye = [0, 50, 0]
look_at = [0, 0, 0]
up = [0, 0, -1]
height = 0.1
[shading]
model = "lambert"
shadows = true
[[light]]
kind = "point"
position = [0, 10, 0]
[material.m]
ka = 0.1
kd = 0.5
[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "m"
[[object]]
kind = "sphere"
center = [0, 2, 0]
radius = 1
material = "m"
"#;
    // The view is 61 px over 0.1·61 = 6.1 units: pixel i is at x = (i + 0.5)·0.1 − 3.05.
    let film_of = |text: &str| {
        let mut s = scene(text);
        if let illum::camera::Projection::Orthographic { height } = &mut s.camera.projection {
            *height = 0.1;
        }
        render(&s)
    };
    // From above, pixel 30 (x = 0) sees the sphere's top (N = L = up): I = 0.1 + 0.5 = 0.6.
    assert!(close(film_of(text).get(30, 0).x, 0.6, 1e-5));
    // From just above the floor (eye at y = 0.5, under the sphere) the rays see the floor.
    let film = film_of(&text.replace("eye = [0, 50, 0]", "eye = [0, 0.5, 0]"));
    // x = 0: the shadow ray to the light passes through the sphere: I = k_a I_a = 0.1.
    assert!(
        close(film.get(30, 0).x, 0.1, 1e-6),
        "under the sphere: {}",
        film.get(30, 0)
    );
    // The shadow's edge: the ray from (x, 0, 0) to (0, 10, 0) passes the centre (0, 2, 0) at
    // distance 8x/√(x² + 100); it misses the unit sphere when that exceeds 1, i.e. x > 1.2599.
    // Pixel 42 (x = 1.2, distance 0.953) is in shadow, pixel 43 (x = 1.3, distance 1.031) is lit.
    assert!(close(film.get(42, 0).x, 0.1, 1e-6), "{}", film.get(42, 0));
    // x = 1.3: N·L = 10/√(1.3² + 100) = 0.991656, I = 0.1 + 0.5·0.991656 = 0.595828
    assert!(
        close(film.get(43, 0).x, 0.595_828, 1e-5),
        "{}",
        film.get(43, 0)
    );
    // x = 3 (pixel 60): N·L = 10/√109 = 0.957826, I = 0.578913.
    assert!(
        close(film.get(60, 0).x, 0.578_913, 1e-5),
        "{}",
        film.get(60, 0)
    );
    // Without shadows the point under the sphere is lit: N·L = 1, I = 0.6.
    let film = film_of(
        &text
            .replace("eye = [0, 50, 0]", "eye = [0, 0.5, 0]")
            .replace("shadows = true", "shadows = false"),
    );
    assert!(close(film.get(30, 0).x, 0.6, 1e-6));
}

#[test]
fn infinite_viewer_uses_one_view_vector() {
    // Perspective camera at z = 10 looking at a wall z = 0; a light far along the mirror
    // direction. With an infinite viewer V = (0, 0, 1) everywhere, so two points of the wall with
    // the same N and (directional) L get the same Phong value; with a local viewer they differ.
    let text = r#"
[image]
width = 16
height = 16
[camera]
eye = [0, 0, 10]
fov_y = 60
[shading]
model = "phong"
viewer = "infinite"
ambient = 0
[[light]]
kind = "directional"
direction = [0, 0, -1]
[material.m]
ka = 0
kd = 0
ks = 1
n = 50
[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "m"
"#;
    let film = render(&scene(text));
    // R = L = V = +z: (R·V)^50 = 1 at every pixel.
    assert!(close(film.get(0, 0).x, 1.0, 1e-5) && close(film.get(8, 8).x, 1.0, 1e-5));
    let local = render(&scene(&text.replace("\"infinite\"", "\"local\"")));
    // Local: at the corner pixel (0, 0) V is tilted from +z by the ray's angle, so R·V < 1.
    assert!(local.get(0, 0).x < 0.5, "{}", local.get(0, 0));
}

#[test]
fn same_image_for_any_thread_count() {
    let mut s = Scene::load(&scenes_dir().join("colored.toml")).unwrap();
    s.image.width = 160;
    s.image.height = 80;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| render(&s));
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap()
        .install(|| render(&s));
    let three = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| render(&s));
    assert!(one == two && two == three);
}

#[test]
fn every_example_scene_renders() {
    let mut count = 0;
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let mut s = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            s.image.width = (s.image.width / 8).max(1);
            s.image.height = (s.image.height / 8).max(1);
            let film = render(&s);
            assert!(
                film.pixels.iter().all(|p| p.is_finite()),
                "{} has non-finite pixels",
                path.display()
            );
            assert!(
                film.pixels.iter().any(|p| *p != s.image.background),
                "{} shows nothing but background",
                path.display()
            );
            count += 1;
        }
    }
    assert!(count >= 8, "only {count} scenes found");
}

#[test]
fn samples_average_a_regular_grid() {
    // samples = N: N×N sub-pixel positions (i + (a + 0.5)/N, j + (b + 0.5)/N), box filter.
    // On the silhouette of a sphere of the Phong grid, pixel (109, 54) straddles the edge (the middle sphere spans x = 96 ± 13.5 px).
    let mut s = Scene::phong_grid();
    s.image.width = 192;
    s.image.height = 108;
    s.image.samples = 2;
    let film = render(&s);
    let tracer = illum::integrator::Integrator::new(&s);
    let (i, j) = (109.0f32, 54.0f32);
    let expected = (tracer.color_at(i + 0.25, j + 0.25)
        + tracer.color_at(i + 0.75, j + 0.25)
        + tracer.color_at(i + 0.25, j + 0.75)
        + tracer.color_at(i + 0.75, j + 0.75))
        / 4.0;
    assert_eq!(film.get(109, 54), expected);
    // One sample through the pixel centre when samples = 1.
    let centre = tracer.color_at(i + 0.5, j + 0.5);
    let mut one = s.clone();
    one.image.samples = 1;
    assert_eq!(render(&one).get(109, 54), centre);
    // The pixel does straddle the silhouette: its samples are not all the same.
    assert_ne!(
        tracer.color_at(i + 0.25, j + 0.25),
        tracer.color_at(i + 0.75, j + 0.75)
    );
    // With a uniform wall, any N gives the wall's value.
    let mut w = scene(WALL);
    w.image.samples = 3;
    assert!(close(render(&w).get(2, 5).x, 0.6, 1e-6));
}

#[test]
fn srgb_encoding() {
    let film = render(&scene(WALL));
    // 0.6 → 1.055·0.6^(1/2.4) − 0.055 = 0.797738 → round(203.42) = 203
    assert_eq!(film.to_rgb8(Encoding::Srgb)[0], 203);
    assert_eq!(film.to_rgb8(Encoding::Linear)[0], 153); // round(255·0.6) = round(153.0)
}
