//! A scene for an OBJ model given alone: `illum render model.obj`, framed the right way up.
//!
//! A model has its own frame: *up*, *front* (the side the default camera faces) and *right*.
//! OBJ files are y-up by convention with the front towards +z, but scans and CAD exports are
//! often z-up with the front towards −y (Blender's convention); [`guess_up`] tells the two
//! apart, and [`Axis::frame`] gives the frame for any of the six axes. [`frame_model`] puts the
//! camera and the lights in that frame, so a model rotated to z-up frames exactly as its y-up
//! original does.

use crate::geometry::Aabb;
use glam::{DVec2, DVec3, Vec3A};
use std::fmt;
use std::str::FromStr;

/// A signed coordinate axis: which way is up in a model (`--up x|y|z|-x|-y|-z`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Axis {
    /// +x.
    X,
    /// +y, the OBJ convention.
    Y,
    /// +z, as in many scans and CAD files.
    Z,
    /// −x.
    NegX,
    /// −y.
    NegY,
    /// −z.
    NegZ,
}

impl Axis {
    /// The six axes, in the order `--up` lists them.
    pub const ALL: [Axis; 6] = [
        Axis::X,
        Axis::Y,
        Axis::Z,
        Axis::NegX,
        Axis::NegY,
        Axis::NegZ,
    ];

    /// The name `--up` takes: `x`, `y`, `z`, `-x`, `-y`, `-z`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Axis::X => "x",
            Axis::Y => "y",
            Axis::Z => "z",
            Axis::NegX => "-x",
            Axis::NegY => "-y",
            Axis::NegZ => "-z",
        }
    }

    /// The unit vector.
    #[must_use]
    pub fn vector(self) -> Vec3A {
        match self {
            Axis::X => Vec3A::X,
            Axis::Y => Vec3A::Y,
            Axis::Z => Vec3A::Z,
            Axis::NegX => Vec3A::NEG_X,
            Axis::NegY => Vec3A::NEG_Y,
            Axis::NegZ => Vec3A::NEG_Z,
        }
    }

    /// The model's frame when this axis is up: the frame of a y-up model (right +x, up +y,
    /// front +z) turned by the quarter or half turn that takes +y to this axis — about x for
    /// z, −z and −y, about z for x and −x. So `z` has its front at −y (Blender's front view),
    /// `-z` at +y, `-y` at −z, and `x` and `-x` keep theirs at +z.
    ///
    /// ```
    /// use illum::scene::Axis;
    /// use glam::Vec3A;
    /// let f = Axis::Z.frame();
    /// assert_eq!((f.right, f.up, f.front), (Vec3A::X, Vec3A::Z, Vec3A::NEG_Y));
    /// assert_eq!(f.right.cross(f.up), f.front); // right-handed, as every frame is
    /// ```
    #[must_use]
    pub fn frame(self) -> ModelFrame {
        let (right, front) = match self {
            Axis::Y => (Vec3A::X, Vec3A::Z),
            Axis::NegY => (Vec3A::X, Vec3A::NEG_Z),
            Axis::Z => (Vec3A::X, Vec3A::NEG_Y),
            Axis::NegZ => (Vec3A::X, Vec3A::Y),
            Axis::X => (Vec3A::NEG_Y, Vec3A::Z),
            Axis::NegX => (Vec3A::Y, Vec3A::Z),
        };
        ModelFrame {
            right,
            up: self.vector(),
            front,
        }
    }
}

impl fmt::Display for Axis {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Axis {
    type Err = String;

    /// `x`, `y`, `z`, `-x`, `-y`, `-z` (also `+x`, and in capitals).
    fn from_str(s: &str) -> Result<Axis, String> {
        let lower = s.trim().to_ascii_lowercase();
        let name = lower.strip_prefix('+').unwrap_or(&lower);
        Axis::ALL
            .into_iter()
            .find(|a| a.name() == name)
            .ok_or_else(|| format!("`{s}`: expected an axis: x, y, z, -x, -y or -z"))
    }
}

/// A model's own frame, in world coordinates: three orthonormal vectors with
/// `right × up = front`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelFrame {
    /// The model's right, as seen from its front.
    pub right: Vec3A,
    /// The model's up.
    pub up: Vec3A,
    /// Out of the model's front, towards the front view's camera.
    pub front: Vec3A,
}

impl ModelFrame {
    /// World coordinates of a vector given in this frame: `v.x·right + v.y·up + v.z·front`.
    #[must_use]
    pub fn to_world(&self, v: Vec3A) -> Vec3A {
        self.right * v.x + self.up * v.y + self.front * v.z
    }
}

/// Where the camera of `illum render model.obj` looks from (`--view`). Every view looks at
/// the centre of the model's bounding box from the same distance; only the direction changes.
/// Without `--view` the camera is in the default three-quarter position (see [`frame_model`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum View {
    /// From the front: the camera on the model's front axis, its up the model's up.
    Front,
    /// From behind.
    Back,
    /// From the left of the front view (−x for a y-up model).
    Left,
    /// From the right of the front view (+x for a y-up model).
    Right,
    /// From above, the model's front at the bottom of the picture.
    Top,
    /// Isometric: from the front, the right and above at once, along right + up + front.
    Iso,
}

impl View {
    /// The six views, in the order `--view` lists them.
    pub const ALL: [View; 6] = [
        View::Front,
        View::Back,
        View::Left,
        View::Right,
        View::Top,
        View::Iso,
    ];

    /// The name `--view` takes.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Back => "back",
            View::Left => "left",
            View::Right => "right",
            View::Top => "top",
            View::Iso => "iso",
        }
    }
}

impl fmt::Display for View {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for View {
    type Err = String;

    fn from_str(s: &str) -> Result<View, String> {
        let lower = s.trim().to_ascii_lowercase();
        View::ALL
            .into_iter()
            .find(|v| v.name() == lower)
            .ok_or_else(|| format!("`{s}`: expected a view: front, back, left, right, top or iso"))
    }
}

/// Why a model's up axis is the one it is: `--up`, or the step of [`guess_up`]'s rule that
/// decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpReason {
    /// Given with `--up`.
    Given,
    /// 1: the model stands on its −up side and not on the other candidate's.
    Stands,
    /// 2: its lowest point is at 0 along this axis and not along the other.
    Ground,
    /// 3: it is at least 10 % taller along this axis than along the other.
    Taller,
    /// 4: nothing above decided: y, the OBJ convention.
    Convention,
}

/// An up axis and why.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UpGuess {
    /// The up axis.
    pub up: Axis,
    /// The reason.
    pub reason: UpReason,
}

impl UpGuess {
    /// `--up AXIS`.
    #[must_use]
    pub fn given(up: Axis) -> UpGuess {
        UpGuess {
            up,
            reason: UpReason::Given,
        }
    }

    /// The reason in words, for the scene file's header and the CLI's note: "given with
    /// --up", "guessed: it stands on its −z side, not on its −y side", ….
    #[must_use]
    pub fn explain(&self) -> String {
        let other = if self.up == Axis::Z { "y" } else { "z" };
        let up = self.up.name();
        match self.reason {
            UpReason::Given => "given with --up".to_owned(),
            UpReason::Stands => {
                format!("guessed: it stands on its −{up} side, not on its −{other} side")
            }
            UpReason::Ground => format!(
                "guessed: it stands on both sides or neither, and its lowest point is at {up} = 0, not at {other} = 0"
            ),
            UpReason::Taller => format!(
                "guessed: it stands on both sides or neither, and is at least 10% taller along {up} than along {other}"
            ),
            UpReason::Convention => {
                "guessed: nothing tells y from z apart, so y, the OBJ convention".to_owned()
            }
        }
    }
}

/// The footprint a model rests on: vertices within this share of its height of the lowest.
const BASE_BAND: f64 = 0.01;
/// How much taller along one axis than the other decides step 3 of [`guess_up`].
const TALLER: f64 = 1.1;
/// How close to 0 a lowest point must be for step 2, as a share of the bounding box diagonal.
const GROUND: f64 = 1e-4;

/// Guess which way is up in a model: y (the OBJ convention) or z (scans, CAD, Blender's own
/// axes). Only these two are guessed; `--up` takes any axis. The rule, in order, the first
/// step that tells them apart deciding (only the faces' vertices count):
///
/// 1. **It stands on one side only.** The model *stands on its −a side* when the centre of
///    its surface (area-weighted over the triangles) lies, seen along a, strictly inside the
///    convex hull of its base: the vertices within 1 % of its height along a of the lowest
///    one. A model that can stand on its −y side but not on its −z side is y-up, and the
///    other way round.
/// 2. **It was placed on the ground.** Its lowest point is at 0 along one axis and not the
///    other (within 10⁻⁴ of the bounding box's diagonal): modelling and CAD tools put a
///    model's base on the ground plane of their up axis.
/// 3. **It is clearly taller one way.** At least 10 % taller along one axis than the other:
///    a bust, a statue, a figure, a pane standing on its edge.
/// 4. Otherwise **y**.
///
/// Measured on the repository's seven models (`scenes/models/*.obj`) and a z-up copy of each
/// (turned +90° about x, so y goes to z): all fourteen right; the bunny, the teapot, Spot and
/// the cow by step 1, the Cornell box's copy by step 2 and the original by step 4 (a box
/// stands on every side), Suzanne (who stands on no side: 1.97 tall, 1.70 deep) and the pane
/// (3 tall, 0.3 thick, standing on both sides) by step 3. So a flat slab is taken to stand on
/// its edge; pass `--up` for one lying flat.
///
/// ```
/// use illum::scene::{guess_up, Axis, UpReason};
/// use glam::Vec3A;
/// // A square pyramid, base at y = 0, apex at y = 1: it stands on its base only.
/// let p = [[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0], [0.0, 1.0, 0.0]]
///     .map(Vec3A::from_array);
/// let t = [[0, 2, 1], [0, 3, 2], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
/// let g = guess_up(&p, &t);
/// assert_eq!((g.up, g.reason), (Axis::Y, UpReason::Stands));
/// // Turned to z-up, (x, y, z) → (x, −z, y):
/// let q = p.map(|v| Vec3A::new(v.x, -v.z, v.y));
/// assert_eq!(guess_up(&q, &t).up, Axis::Z);
/// ```
#[must_use]
pub fn guess_up(positions: &[Vec3A], triangles: &[[u32; 3]]) -> UpGuess {
    let guess = |up, reason| UpGuess { up, reason };
    let mut used = vec![false; positions.len()];
    for t in triangles {
        for &i in t {
            if let Some(u) = used.get_mut(i as usize) {
                *u = true;
            }
        }
    }
    let points: Vec<DVec3> = positions
        .iter()
        .zip(&used)
        .filter(|(_, &u)| u)
        .map(|(p, _)| p.as_dvec3())
        .collect();
    if points.is_empty() {
        return guess(Axis::Y, UpReason::Convention);
    }
    let (lo, hi) = points
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let centre = surface_centre(positions, triangles).unwrap_or((lo + hi) * 0.5);

    // 1. Where it stands.
    let stands_y = stands(&points, centre, lo, hi, 1);
    let stands_z = stands(&points, centre, lo, hi, 2);
    if stands_y != stands_z {
        let up = if stands_y { Axis::Y } else { Axis::Z };
        return guess(up, UpReason::Stands);
    }
    // 2. On the ground.
    let size = (hi - lo).length();
    let ground_y = lo.y.abs() <= GROUND * size;
    let ground_z = lo.z.abs() <= GROUND * size;
    if ground_y != ground_z {
        let up = if ground_y { Axis::Y } else { Axis::Z };
        return guess(up, UpReason::Ground);
    }
    // 3. Taller.
    let (height_y, height_z) = (hi.y - lo.y, hi.z - lo.z);
    if height_z >= TALLER * height_y && height_z > 0.0 {
        return guess(Axis::Z, UpReason::Taller);
    }
    if height_y >= TALLER * height_z && height_y > 0.0 {
        return guess(Axis::Y, UpReason::Taller);
    }
    guess(Axis::Y, UpReason::Convention)
}

/// The area-weighted centre of the triangles, `None` if they have no area.
fn surface_centre(positions: &[Vec3A], triangles: &[[u32; 3]]) -> Option<DVec3> {
    let (mut area, mut sum) = (0.0, DVec3::ZERO);
    for t in triangles {
        let [Some(a), Some(b), Some(c)] = t.map(|i| positions.get(i as usize)) else {
            continue;
        };
        let (a, b, c) = (a.as_dvec3(), b.as_dvec3(), c.as_dvec3());
        let w = 0.5 * (b - a).cross(c - a).length();
        area += w;
        sum += w * (a + b + c) / 3.0;
    }
    (area > 0.0).then(|| sum / area)
}

/// Whether the model stands on its low side along `axis` (1 = y, 2 = z): the centre, seen
/// along the axis, strictly inside the convex hull of the base (the points within
/// [`BASE_BAND`] of the height of the lowest).
fn stands(points: &[DVec3], centre: DVec3, lo: DVec3, hi: DVec3, axis: usize) -> bool {
    let (u, v) = match axis {
        1 => (2, 0), // seen along y: (z, x)
        _ => (0, 1), // seen along z: (x, y)
    };
    let top = lo[axis] + BASE_BAND * (hi[axis] - lo[axis]);
    let base: Vec<DVec2> = points
        .iter()
        .filter(|p| p[axis] <= top)
        .map(|p| DVec2::new(p[u], p[v]))
        .collect();
    let hull = convex_hull(base);
    let c = DVec2::new(centre[u], centre[v]);
    hull.len() >= 3
        && (0..hull.len()).all(|i| {
            let (a, b) = (hull[i], hull[(i + 1) % hull.len()]);
            (b - a).perp_dot(c - a) > 0.0
        })
}

/// The convex hull, counter-clockwise, without collinear points (Andrew's monotone chain).
fn convex_hull(mut points: Vec<DVec2>) -> Vec<DVec2> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let turn = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(2 * points.len());
    // The lower chain left to right, then the upper chain right to left; each drops its last
    // point, which starts the other chain.
    let chain = |hull: &mut Vec<DVec2>, p: DVec2, start: usize| {
        while hull.len() >= start + 2 && turn(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
        {
            hull.pop();
        }
        hull.push(p);
    };
    for &p in &points {
        chain(&mut hull, p, 0);
    }
    hull.pop();
    let start = hull.len();
    for &p in points.iter().rev() {
        chain(&mut hull, p, start);
    }
    hull.pop();
    hull
}

/// How the auto-scene frames a model: its up axis (and why) and the view, `None` for the
/// default three-quarter view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Framing {
    /// The model's up axis.
    pub up: UpGuess,
    /// `--view`, or `None`.
    pub view: Option<View>,
}

/// The camera and lights of the auto-scene, in world coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutoCamera {
    /// The eye.
    pub eye: Vec3A,
    /// What it looks at: the centre of the bounding box.
    pub look_at: Vec3A,
    /// The camera's up vector.
    pub up: Vec3A,
    /// The vertical field of view in degrees.
    pub fov_y: f32,
    /// The direction the key light travels (from the upper left of the picture).
    pub key_light: Vec3A,
    /// The direction the fill light travels (from the right of the picture).
    pub fill_light: Vec3A,
}

/// The default view's direction, in the model's frame (right, up, front): from the front, a
/// little above and to the right.
const DEFAULT_EYE: Vec3A = Vec3A::new(0.35, 0.3, 1.0);
/// The key light's direction of travel in the view's frame (right, up, towards the camera).
const KEY_LIGHT: Vec3A = Vec3A::new(0.5, -0.6, -0.6);
/// The fill light's.
const FILL_LIGHT: Vec3A = Vec3A::new(-0.8, -0.1, -0.4);

/// Frame a model with bounding box `bounds`: with r half the box's diagonal and C its centre,
/// a 40° perspective camera at distance `0.9·r / sin 20°` from C (the bounding sphere fills
/// 90 % of the picture's height), looking at C.
///
/// Directions are in the model's frame ([`Axis::frame`]: right R, up U, front F). Each view
/// has a frame of its own (right, up, towards the camera): front (R, U, F), back (−R, U, −F),
/// left (F, U, −R), right (−F, U, R), top (R, −F, U); the camera sits along the third vector
/// with the second as its up. The default view and `iso` use the front's frame, the camera
/// along normalize(0.35, 0.3, 1) (a little above and to the right) and normalize(1, 1, 1).
/// The two directional lights are fixed in the view's frame, so every view is lit alike: a
/// key light travelling (0.5, −0.6, −0.6), intensity 0.85, and a fill light travelling
/// (−0.8, −0.1, −0.4), intensity 0.3 — for a y-up model's default view, the world directions
/// `[0.5, -0.6, -0.6]` and `[-0.8, -0.1, -0.4]`.
///
/// ```
/// use illum::geometry::Aabb;
/// use illum::scene::{frame_model, Axis, Framing, UpGuess, View};
/// use glam::Vec3A;
/// let bounds = Aabb { min: Vec3A::splat(-1.0), max: Vec3A::splat(1.0) };
/// let top = Framing { up: UpGuess::given(Axis::Z), view: Some(View::Top) };
/// let c = frame_model(&bounds, top);
/// let d = 0.9 * 3f32.sqrt() / 20f32.to_radians().sin();
/// assert!((c.eye - Vec3A::new(0.0, 0.0, d)).length() < 1e-5);
/// assert_eq!(c.up, Vec3A::Y); // z-up's front is −y: it is at the bottom of the picture
/// ```
#[must_use]
pub fn frame_model(bounds: &Aabb, framing: Framing) -> AutoCamera {
    let center = bounds.center();
    let radius = (0.5 * (bounds.max - bounds.min).length()).max(1e-6);
    let fov_y: f32 = 40.0;
    let distance = 0.9 * radius / (0.5 * fov_y).to_radians().sin();
    let m = framing.up.up.frame();
    let (r, u, f) = (m.right, m.up, m.front);
    let (view, eye) = match framing.view {
        None => ((r, u, f), DEFAULT_EYE.normalize()),
        Some(View::Iso) => ((r, u, f), Vec3A::ONE.normalize()),
        Some(View::Front) => ((r, u, f), Vec3A::Z),
        Some(View::Back) => ((-r, u, -f), Vec3A::Z),
        Some(View::Left) => ((f, u, -r), Vec3A::Z),
        Some(View::Right) => ((-f, u, r), Vec3A::Z),
        Some(View::Top) => ((r, -f, u), Vec3A::Z),
    };
    let frame = ModelFrame {
        right: view.0,
        up: view.1,
        front: view.2,
    };
    AutoCamera {
        eye: center + distance * frame.to_world(eye),
        look_at: center,
        up: frame.up,
        fov_y,
        key_light: frame.to_world(KEY_LIGHT),
        fill_light: frame.to_world(FILL_LIGHT),
    }
}

/// The scene `illum render model.obj` renders, as scene-file text: the camera and lights of
/// [`frame_model`]; 960 × 720 with 2 × 2 samples, Phong shading with Phong interpolation; and,
/// when the model brings no materials, the "clay" of docs/scene-format.md (`ka 0.1, kd 0.7,
/// ks 0.3, n 32`, white). The header says how the model was framed (up axis and why, view).
/// `model_path` is written as given; paths in a scene file are relative to the file.
///
/// ```
/// use illum::geometry::Aabb;
/// use illum::scene::{obj_scene_toml, Axis, Framing, UpGuess};
/// use glam::Vec3A;
/// let bounds = Aabb { min: Vec3A::splat(-1.0), max: Vec3A::splat(1.0) };
/// let y_up = Framing { up: UpGuess::given(Axis::Y), view: None };
/// let text = obj_scene_toml("bunny.obj", &bounds, true, y_up);
/// assert!(text.contains("path = \"bunny.obj\"") && text.contains("[material.clay]"));
/// assert!(text.contains("up = [0, 1, 0]"));
/// ```
#[must_use]
pub fn obj_scene_toml(model_path: &str, bounds: &Aabb, clay: bool, framing: Framing) -> String {
    let camera = frame_model(bounds, framing);
    // `+ 0.0` makes a −0 (from negating a frame's zeros) print as 0.
    let v = |p: Vec3A| {
        let p = p + Vec3A::ZERO;
        format!(
            "[{}, {}, {}]",
            toml_float(p.x),
            toml_float(p.y),
            toml_float(p.z)
        )
    };
    let quoted = toml_string(model_path);
    let material = if clay {
        "\n[material.clay]                 # the default for a model without materials\nka = 0.1\nkd = 0.7\nks = 0.3\nn = 32\n"
    } else {
        ""
    };
    let object_material = if clay { "material = \"clay\"\n" } else { "" };
    let view = match framing.view {
        Some(view) => format!("{view} (given with --view)"),
        None => "the default, from the front, a little above and to the right (--view to choose)"
            .to_owned(),
    };
    let why = match framing.up.reason {
        UpReason::Given => framing.up.explain(),
        _ => format!("{}; --up to choose", framing.up.explain()),
    };
    format!(
        r#"# Made by `illum render {model_path}`: edit it and render it with `illum render THIS.toml`.
# Up: {up} ({why}).
# View: {view}.

[image]
width = 960
height = 720
samples = 2

[camera]
projection = "perspective"
eye = {eye}
look_at = {center}
up = {camera_up}
fov_y = {fov_y}

[shading]
model = "phong"
interpolation = "phong"
ambient = 1.0

[[light]]                       # key light, from the upper left
kind = "directional"
direction = {key}
intensity = 0.85

[[light]]                       # fill light, from the right
kind = "directional"
direction = {fill}
intensity = 0.3
{material}
[[object]]
kind = "mesh"
path = {quoted}
{object_material}"#,
        up = framing.up.up,
        eye = v(camera.eye),
        center = v(camera.look_at),
        camera_up = v(camera.up),
        fov_y = camera.fov_y,
        key = v(camera.key_light),
        fill = v(camera.fill_light),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_frame_is_right_handed_with_up_the_axis() {
        for a in Axis::ALL {
            let f = a.frame();
            assert_eq!(f.up, a.vector(), "{a}");
            assert_eq!(f.right.cross(f.up), f.front, "{a}");
            assert_eq!(a.name().parse::<Axis>(), Ok(a));
        }
        assert_eq!("+Z".parse::<Axis>(), Ok(Axis::Z));
        assert!("w"
            .parse::<Axis>()
            .unwrap_err()
            .contains("expected an axis"));
    }

    #[test]
    fn the_hull_drops_inner_and_collinear_points() {
        let p = [
            (0.0, 0.0),
            (2.0, 0.0),
            (1.0, 0.0),
            (2.0, 2.0),
            (0.0, 2.0),
            (1.0, 1.0),
        ]
        .map(|(x, y)| DVec2::new(x, y))
        .to_vec();
        let h = convex_hull(p);
        assert_eq!(
            h,
            [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (0.0, 2.0)].map(|(x, y)| DVec2::new(x, y))
        );
    }

    #[test]
    fn a_model_stands_only_if_its_centre_is_over_its_base() {
        // The base of a plank 4 long (x) and 0.1 wide (z) lying on y = 0.
        let p = [
            [0.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [4.0, 0.0, 0.1],
            [0.0, 0.0, 0.1],
        ]
        .map(DVec3::from_array);
        let (lo, hi) = (DVec3::ZERO, DVec3::new(4.0, 1.0, 0.1));
        assert!(stands(&p, DVec3::new(1.4, 0.3, 0.05), lo, hi, 1));
        // A centre beyond the base's end does not.
        assert!(!stands(&p, DVec3::new(4.5, 0.3, 0.05), lo, hi, 1));
        // On the hull's edge is not inside.
        assert!(!stands(&p, DVec3::new(4.0, 0.3, 0.05), lo, hi, 1));
    }
}

/// An OBJ model made ready to frame: its bounds, whether it has no materials of its own (then
/// it is shaded in clay), and its framing (`up` given, or guessed from its geometry).
#[derive(Clone, Copy, Debug)]
pub struct ObjModelFrame {
    /// The model's bounding box.
    pub bounds: Aabb,
    /// No face has an MTL material.
    pub clay: bool,
    /// The up axis (given or guessed) and the view.
    pub framing: Framing,
}

/// Why an OBJ model cannot be framed.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum ObjFrameError {
    /// The file cannot be read or parsed.
    #[error(transparent)]
    Mesh(#[from] crate::mesh::MeshError),
    /// It has no faces.
    #[error("{path}: no faces: expected a mesh with at least one triangle")]
    NoFaces {
        /// The file.
        path: String,
    },
    /// Its coordinates are too large to place a camera and lights around it in `f32`.
    #[error(
        "{path}: the model reaches {extent:e} units from the origin: too large to frame \
         automatically (the camera would be placed at infinity); expected coordinates of \
         magnitude at most {MAX_FRAMED_EXTENT:e}, or a scene file with its own camera"
    )]
    TooLarge {
        /// The file.
        path: String,
        /// The largest coordinate magnitude of its bounds.
        extent: f32,
    },
}

/// The largest coordinate magnitude a model framed automatically may have: its camera stands
/// a few model sizes away, which must stay finite in `f32` (whose largest value is 3.4e38).
pub const MAX_FRAMED_EXTENT: f32 = 1e30;

/// `x` as a TOML float: as Rust writes it, but an integral value of 10¹⁵ or more in
/// exponent form (`1.7e38`), which TOML would otherwise read as an integer out of range.
fn toml_float(x: f32) -> String {
    if x.is_finite() && x.fract() == 0.0 && x.abs() >= 1e15 {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

impl ObjModelFrame {
    /// Read the OBJ at `path` and frame it: `up` as given, or [`guess_up`]'s guess; `view` as
    /// given, or the default.
    ///
    /// # Errors
    /// [`ObjFrameError`] if the model cannot be read or has no faces.
    pub fn read(
        path: &std::path::Path,
        up: Option<Axis>,
        view: Option<View>,
    ) -> Result<ObjModelFrame, ObjFrameError> {
        let model = crate::mesh::obj::load_obj(path)?;
        if model.triangles.is_empty() {
            return Err(ObjFrameError::NoFaces {
                path: path.display().to_string(),
            });
        }
        let bounds = model.positions.iter().fold(Aabb::EMPTY, |b, &p| b.grow(p));
        let extent = bounds.min.abs().max(bounds.max.abs()).max_element();
        // NaN (a NaN coordinate) is refused too.
        if extent.is_nan() || extent > MAX_FRAMED_EXTENT {
            return Err(ObjFrameError::TooLarge {
                path: path.display().to_string(),
                extent,
            });
        }
        let clay = model.triangles.iter().all(|t| t.material.is_none());
        let up = up.map_or_else(
            || {
                let triangles: Vec<[u32; 3]> = model.triangles.iter().map(|t| t.v).collect();
                guess_up(&model.positions, &triangles)
            },
            UpGuess::given,
        );
        Ok(ObjModelFrame {
            bounds,
            clay,
            framing: Framing { up, view },
        })
    }

    /// The scene file for the model, with its path written as `model_path` ([`obj_scene_toml`]).
    #[must_use]
    pub fn scene_toml(&self, model_path: &str) -> String {
        obj_scene_toml(model_path, &self.bounds, self.clay, self.framing)
    }
}
