//! `illum render model.obj` frames a model the right way up: each repository model, turned to
//! z-up in the test (nothing committed), is guessed z-up and framed as its y-up original is —
//! the camera and lights turned back equal the original's, and the rendered images agree.

use glam::Vec3A;
use illum::geometry::Aabb;
use illum::mesh::obj::load_obj;
use illum::scene::{frame_model, guess_up, obj_scene_toml, Axis, Framing, UpGuess, UpReason, View};
use illum::{render, Scene};
use std::path::{Path, PathBuf};

/// The repository's models and the step of the rule that decides the original and the z-up
/// copy (docs/scene-format.md, "OBJ files on the command line").
const MODELS: [(&str, UpReason, UpReason); 7] = [
    ("stanford-bunny", UpReason::Stands, UpReason::Stands),
    ("teapot", UpReason::Stands, UpReason::Stands),
    ("spot", UpReason::Stands, UpReason::Stands),
    ("cow", UpReason::Stands, UpReason::Stands),
    // A head stands on no side; it is 1.97 tall and 1.70 deep.
    ("suzanne", UpReason::Taller, UpReason::Taller),
    // A box stands on every side and sits at 0 along x, y and z; its copy at 0 along z only.
    ("cornell_box", UpReason::Convention, UpReason::Ground),
    // A slab 3 tall and 0.3 thick stands on both sides.
    ("pane", UpReason::Taller, UpReason::Taller),
];

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/models")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("illum-obj-framing-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// y-up to z-up: +90° about x, (x, y, z) → (x, −z, y).
fn to_z_up(p: Vec3A) -> Vec3A {
    Vec3A::new(p.x, -p.z, p.y)
}

/// Back: (x, y, z) → (x, z, −y).
fn from_z_up(p: Vec3A) -> Vec3A {
    Vec3A::new(p.x, p.z, -p.y)
}

/// The OBJ text turned to z-up: each `v` and `vn` line's (x, y, z) written as (x, −z, y) by
/// moving and negating the numbers' text, so the copy's coordinates are exact; every other
/// line as it was.
fn z_up_text(obj: &str) -> String {
    let neg = |t: &str| {
        t.strip_prefix('-')
            .map_or_else(|| format!("-{t}"), str::to_owned)
    };
    let mut out = String::with_capacity(obj.len() + obj.len() / 8);
    for line in obj.lines() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [kind @ ("v" | "vn"), x, y, z, rest @ ..] => {
                out.push_str(&format!("{kind} {x} {} {y}", neg(z)));
                for w in rest {
                    out.push(' ');
                    out.push_str(w);
                }
            }
            _ => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

/// The model and its z-up copy, written beside each other with the model's MTL files.
fn original_and_copy(name: &str, dir: &Path) -> (PathBuf, PathBuf) {
    let original = models().join(format!("{name}.obj"));
    let text = std::fs::read_to_string(&original).unwrap();
    let copy = dir.join(format!("{name}-z-up.obj"));
    std::fs::write(&copy, z_up_text(&text)).unwrap();
    for entry in std::fs::read_dir(models()).unwrap() {
        let path = entry.unwrap().path();
        // The materials and the textures they name.
        if path.extension().is_some_and(|e| e == "mtl" || e == "png") {
            std::fs::copy(&path, dir.join(path.file_name().unwrap())).unwrap();
        }
    }
    (original, copy)
}

/// The guess and the bounds, as `illum render` computes them.
fn guess_and_bounds(path: &Path) -> (UpGuess, Aabb, bool) {
    let model = load_obj(path).unwrap();
    let triangles: Vec<[u32; 3]> = model.triangles.iter().map(|t| t.v).collect();
    let bounds = model.positions.iter().fold(Aabb::EMPTY, |b, &p| b.grow(p));
    let clay = model.triangles.iter().all(|t| t.material.is_none());
    (guess_up(&model.positions, &triangles), bounds, clay)
}

fn close(a: Vec3A, b: Vec3A, scale: f32) -> bool {
    (a - b).length() <= 1e-5 * scale
}

#[test]
fn every_model_and_its_z_up_copy_are_guessed_right() {
    let dir = temp_dir("guess");
    for (name, original_reason, copy_reason) in MODELS {
        let (original, copy) = original_and_copy(name, &dir);
        let (g, bounds, _) = guess_and_bounds(&original);
        let (h, copy_bounds, _) = guess_and_bounds(&copy);
        assert_eq!((g.up, g.reason), (Axis::Y, original_reason), "{name}");
        assert_eq!((h.up, h.reason), (Axis::Z, copy_reason), "{name}, z-up");
        // The copy is the original turned: its bounds are the original's, turned.
        let turned = [bounds.min, bounds.max].map(to_z_up);
        assert_eq!(copy_bounds.min, turned[0].min(turned[1]), "{name}");
        assert_eq!(copy_bounds.max, turned[0].max(turned[1]), "{name}");
    }
    // Kept when an assertion fails, to look at.
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_z_up_copy_is_framed_as_the_original_in_every_view() {
    let dir = temp_dir("frame");
    for (name, ..) in MODELS {
        let (original, copy) = original_and_copy(name, &dir);
        let (g, bounds, _) = guess_and_bounds(&original);
        let (h, copy_bounds, _) = guess_and_bounds(&copy);
        let size = (bounds.max - bounds.min).length();
        for view in std::iter::once(None).chain(View::ALL.map(Some)) {
            let a = frame_model(&bounds, Framing { up: g, view });
            let b = frame_model(&copy_bounds, Framing { up: h, view });
            let what = format!("{name}, view {view:?}");
            // Turned back, the copy's camera and lights are the original's.
            assert!(
                close(from_z_up(b.eye), a.eye, size),
                "{what}: {b:?} vs {a:?}"
            );
            assert!(close(from_z_up(b.look_at), a.look_at, size), "{what}");
            assert!(close(from_z_up(b.up), a.up, 1.0), "{what}");
            assert!(close(from_z_up(b.key_light), a.key_light, 1.0), "{what}");
            assert!(close(from_z_up(b.fill_light), a.fill_light, 1.0), "{what}");
            assert_eq!(a.fov_y, b.fov_y);
        }
    }
    // Kept when an assertion fails, to look at.
    let _ = std::fs::remove_dir_all(&dir);
}

/// Render `path` framed with `up` at 64 × 48 (2 × 2 samples, as the auto-scene has).
fn render_framed(path: &Path, up: UpGuess) -> illum::Film {
    let (_, bounds, clay) = guess_and_bounds(path);
    let framing = Framing { up, view: None };
    let text = obj_scene_toml(&path.to_string_lossy(), &bounds, clay, framing);
    let mut scene = Scene::from_toml(&path.display().to_string(), &text).unwrap();
    scene.image.width = 64;
    scene.image.height = 48;
    render(&scene)
}

/// The share of pixels whose colours differ by more than 1/255 in some channel.
fn share_differing(a: &illum::Film, b: &illum::Film) -> f64 {
    let n = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| (**p - **q).abs().max_element() > 1.0 / 255.0)
        .count();
    n as f64 / a.pixels.len() as f64
}

/// The images agree: at most 0.5 % of the pixels differ by more than 1/255 (room for a
/// silhouette pixel that rounding tips one way; measured: none differ). Framed y-up, the copy
/// is seen from below or above, and most of its pixels differ: the comparison can fail.
#[test]
fn the_z_up_copy_renders_as_the_original() {
    let dir = temp_dir("render");
    for (name, ..) in MODELS {
        let (original, copy) = original_and_copy(name, &dir);
        let (g, ..) = guess_and_bounds(&original);
        let (h, ..) = guess_and_bounds(&copy);
        let a = render_framed(&original, g);
        let b = render_framed(&copy, h);
        let differ = share_differing(&a, &b);
        assert!(
            differ <= 0.005,
            "{name}: {:.2}% of pixels differ",
            100.0 * differ
        );
        let wrong = render_framed(&copy, UpGuess::given(Axis::Y));
        let differ = share_differing(&a, &wrong);
        assert!(
            differ > 0.05,
            "{name}: framed y-up, only {:.2}% differ",
            100.0 * differ
        );
    }
    // Kept when an assertion fails, to look at.
    let _ = std::fs::remove_dir_all(&dir);
}
