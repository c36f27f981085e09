//! A scene for an OBJ model given alone: `illum render model.obj`.

use crate::geometry::Aabb;
use glam::Vec3A;

/// The scene `illum render model.obj` renders, as scene-file text: a perspective camera that
/// frames the model's bounding sphere from the front, a little above and to the right; a key
/// light from the upper left and a dimmer fill from the right (directional, so the model's size
/// does not matter); and, when the model brings no materials, the "clay" of docs/scene-format.md (`ka 0.1, kd 0.7,
/// ks 0.3, n 32`, white). `model_path` is written as given; paths in a scene file are relative
/// to the file.
///
/// ```
/// use illum::geometry::Aabb;
/// use glam::Vec3A;
/// let bounds = Aabb { min: Vec3A::splat(-1.0), max: Vec3A::splat(1.0) };
/// let text = illum::scene::obj_scene_toml("bunny.obj", &bounds, true);
/// assert!(text.contains("path = \"bunny.obj\"") && text.contains("[material.clay]"));
/// ```
#[must_use]
pub fn obj_scene_toml(model_path: &str, bounds: &Aabb, clay: bool) -> String {
    let center = bounds.center();
    let radius = (0.5 * (bounds.max - bounds.min).length()).max(1e-6);
    let fov_y: f32 = 40.0;
    let distance = 0.9 * radius / (0.5 * fov_y).to_radians().sin();
    let eye = center + distance * Vec3A::new(0.35, 0.3, 1.0).normalize();
    let v = |p: Vec3A| format!("[{}, {}, {}]", p.x, p.y, p.z);
    let quoted = toml_string(model_path);
    let material = if clay {
        "\n[material.clay]                 # the default for a model without materials\nka = 0.1\nkd = 0.7\nks = 0.3\nn = 32\n"
    } else {
        ""
    };
    let object_material = if clay { "material = \"clay\"\n" } else { "" };
    format!(
        r#"# Made by `illum render {model_path}`: edit it and render it with `illum render THIS.toml`.

[image]
width = 960
height = 720
samples = 2

[camera]
projection = "perspective"
eye = {eye}
look_at = {center}
up = [0, 1, 0]
fov_y = {fov_y}

[shading]
model = "phong"
interpolation = "phong"
ambient = 1.0

[[light]]                       # key light, from the upper left
kind = "directional"
direction = [0.5, -0.6, -0.6]
intensity = 0.85

[[light]]                       # fill light, from the right
kind = "directional"
direction = [-0.8, -0.1, -0.4]
intensity = 0.3
{material}
[[object]]
kind = "mesh"
path = {quoted}
{object_material}"#,
        eye = v(eye),
        center = v(center),
    )
}

/// A TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}
