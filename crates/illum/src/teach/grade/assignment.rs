//! `illum grade --make-assignment`: a scene in which the catalogue's mistakes all look
//! different, so an assignment's reference image can tell them apart.

use super::catalogue::{Mistake, Variant};
use super::render_variant;
use crate::integrator::Integrator;
use crate::scene::Scene;
use serde::Serialize;

/// The built-in assignment: two spheres of radius ≠ 1 (a Phong one, coloured, with a white
/// highlight over 1, and a Blinn-Phong one), a far Blinn-Phong sphere with a broad highlight,
/// a floor that takes their shadows, a close point light with a clamped attenuation above 1
/// near it and an ambient of its own, a directional light from behind (it lights the backs
/// the camera sees the edges of), a depth cue, and sRGB output.
pub const ASSIGNMENT: &str = r#"# An assignment scene from `illum grade --make-assignment`: every pair of the grader's
# catalogued mistakes gives visibly different images here (docs/grading.md).

[image]
width = 320
height = 240
encoding = "srgb"
background = [0.05, 0.08, 0.2]

[camera]
eye = [0.8, 1.8, 6.5]
look_at = [0, 0.7, 0]
fov_y = 40

[shading]
model = "phong"
ambient = 0.3
shadows = true

[depth_cue]
front = 4
back = 14
s_front = 1.0
s_back = 0.35
color = [0.1, 0.1, 0.15]

[[light]]
kind = "point"
position = [-2.5, 3.5, 2.5]
intensity = 1.4
ambient = 0.3
attenuation = { kc = 0.3, kl = 0.1, kq = 0.03 }

[[light]]
kind = "directional"
direction = [-0.6, -0.8, 1]
intensity = 0.5

[material.red]
color = [0.85, 0.25, 0.1]
ka = 0.3
kd = 0.6
ks = 0.7
n = 12

[material.blue]
model = "blinn-phong"
color = [0.15, 0.35, 0.9]
ka = 0.3
kd = 0.7
ks = 0.5
n = 10

[material.green]
model = "blinn-phong"
color = [0.2, 0.7, 0.3]
ka = 0.3
kd = 0.5
ks = 0.8
n = 3

[material.floor]
color = [0.7, 0.7, 0.55]
ka = 0.3
kd = 0.7
ks = 0.15
n = 4

[[object]]
kind = "sphere"
center = [-1.0, 1.3, 0]
radius = 1.3
material = "red"

[[object]]
kind = "sphere"
center = [1.4, 0.75, 0.9]
radius = 0.75
material = "blue"

[[object]]
kind = "sphere"
center = [0.9, 0.6, -4.5]
radius = 0.6
material = "green"

[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
"#;

/// Visibly different: at least this many 1/255 steps...
pub const VISIBLE_STEP: u8 = 8;
/// ...on at least this share of the pixels.
pub const VISIBLE_SHARE: f64 = 0.005;

/// How well a scene tells the catalogue's mistakes apart.
#[derive(Clone, Debug, Serialize)]
pub struct Separation {
    /// Mistakes whose variant is the scene's own image (the scene cannot show them).
    pub invisible: Vec<String>,
    /// Pairs of mistakes (that change the image) whose images differ by at least
    /// [`VISIBLE_STEP`] on less than [`VISIBLE_SHARE`] of the pixels, with that share.
    pub indistinct: Vec<(String, String, f64)>,
    /// The pair whose images are closest, with the share of pixels that differ visibly.
    pub weakest: Option<(String, String, f64)>,
}

impl Separation {
    /// Whether every mistake shows and every pair differs visibly.
    #[must_use]
    pub fn separates_all(&self) -> bool {
        self.invisible.is_empty() && self.indistinct.is_empty()
    }

    /// As a person reads it.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut t = String::new();
        if self.invisible.is_empty() {
            t += "every mistake of the catalogue changes this scene's image\n";
        } else {
            t += &format!("cannot show: {}\n", self.invisible.join(", "));
        }
        if self.indistinct.is_empty() {
            t += &format!(
                "every pair of mistakes that show differs by ≥ {VISIBLE_STEP}/255 on ≥ {} % of the pixels\n",
                100.0 * VISIBLE_SHARE
            );
        } else {
            t += "cannot tell apart:";
            for (a, b, s) in &self.indistinct {
                t += &format!(" {a} / {b} ({:.2} %);", 100.0 * s);
            }
            t += "\n";
        }
        if let Some((a, b, s)) = &self.weakest {
            t += &format!(
                "weakest pair: {a} / {b}, visibly different on {:.2} % of the pixels\n",
                100.0 * s
            );
        }
        t
    }
}

/// Render every mistake of the catalogue on `scene` (whole images) and compare them in pairs.
/// The forms of one mistake (the exponent's factors, the camera's extents) are not compared
/// with each other, and pairs the docs list as the same image by algebra are not counted as
/// indistinct.
#[must_use]
pub fn separation(scene: &Scene) -> Separation {
    let integrator = Integrator::new(scene);
    let pixels: Vec<u32> = (0..scene.image.width * scene.image.height).collect();
    let reference = render_variant(scene, &integrator, &Variant::default(), &pixels);
    let visible = |a: &[[u8; 3]], b: &[[u8; 3]]| -> f64 {
        let k = a
            .iter()
            .zip(b)
            .filter(|(x, y)| (0..3).any(|c| x[c].abs_diff(y[c]) >= VISIBLE_STEP))
            .count();
        k as f64 / a.len() as f64
    };
    let mut shown: Vec<(Mistake, Vec<[u8; 3]>)> = Vec::new();
    let mut invisible = Vec::new();
    for m in Mistake::ALL {
        let bytes = render_variant(scene, &integrator, &Variant::one(m), &pixels);
        if visible(&bytes, &reference) < VISIBLE_SHARE {
            if !invisible.contains(&m.label()) {
                invisible.push(m.label());
            }
        } else {
            shown.push((m, bytes));
        }
    }
    let mut indistinct = Vec::new();
    let mut weakest: Option<(String, String, f64)> = None;
    for i in 0..shown.len() {
        for j in i + 1..shown.len() {
            let (a, b) = (shown[i].0, shown[j].0);
            if a.id() == b.id() || same_by_algebra(scene, a, b) {
                continue;
            }
            let share = visible(&shown[i].1, &shown[j].1);
            if weakest.as_ref().is_none_or(|w| share < w.2) {
                weakest = Some((a.label(), b.label(), share));
            }
            if share < VISIBLE_SHARE {
                indistinct.push((a.label(), b.label(), share));
            }
        }
    }
    Separation {
        invisible,
        indistinct,
        weakest,
    }
}

/// Pairs that are one image by algebra (docs/grading.md): under Phong, `(−R)·V = R·(−V)`.
fn same_by_algebra(scene: &Scene, a: Mistake, b: Mistake) -> bool {
    let pair = |x, y| (a, b) == (x, y) || (a, b) == (y, x);
    let all_phong = scene
        .materials
        .iter()
        .all(|m| m.model.unwrap_or(scene.shading.settings.model) == illum_shading::Model::Phong);
    all_phong && pair(Mistake::ReflectSign, Mistake::ViewVectorReversed)
}
