//! `illum grade --make-assignment`: a scene in which the catalogue's mistakes all look
//! different, so an assignment's reference image can tell them apart.

use super::catalogue::{Mistake, Variant};
use super::render_variant;
use crate::integrator::Integrator;
use crate::scene::Scene;
use glam::Vec3A;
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

/// `scene` (whose file's text is `text`, already checked) with what a grading scene needs and
/// it lacks, and the list of what was added: sRGB output (for `gamma-missing`), shadows (for
/// `shadow-acne`), a depth cue over the objects' depth range, a light ambient and a clamped
/// attenuation above 1 near the first point light (adding such a light if it has none), a
/// directional light from behind (for `specular-behind-surface`), a highlight over 1
/// (`byte-overflow`), a coloured material with a white highlight (`specular-times-od`,
/// `channels-bgr`), both Phong and Blinn-Phong materials, and a sphere of radius ≠ 1
/// (`normal-not-normalized`). What it has already is kept.
///
/// # Errors
/// When `text` is not a TOML table (the scene was checked, so only a bug).
pub fn augment(scene: &Scene, text: &str) -> Result<(String, Vec<&'static str>), String> {
    use illum_shading::{Attenuation, LightKind, Model};
    use toml::{Table, Value};
    let mut t: Table = toml::from_str(text).map_err(|e| e.to_string())?;
    let mut added = Vec::new();
    let float = |x: f32| Value::Float((f64::from(x) * 1000.0).round() / 1000.0);
    let vec3 = |v: glam::Vec3A| Value::Array(v.to_array().map(float).to_vec());
    let table = |t: &mut Table, key: &str| -> Table {
        t.get(key)
            .and_then(Value::as_table)
            .cloned()
            .unwrap_or_default()
    };

    if scene.image.encoding != crate::Encoding::Srgb {
        let mut image = table(&mut t, "image");
        image.insert("encoding".into(), "srgb".into());
        t.insert("image".into(), Value::Table(image));
        added.push("sRGB output (gamma-missing)");
    }
    if !scene.shading.shadows {
        let mut shading = table(&mut t, "shading");
        shading.insert("shadows".into(), true.into());
        t.insert("shading".into(), Value::Table(shading));
        added.push("shadows (shadow-acne)");
    }
    // The objects' depth range along the view.
    let frame = scene.camera.frame(scene.image.width, scene.image.height);
    let (mut near, mut far) = (f32::INFINITY, 0.0f32);
    let mut centre = Vec3A::ZERO;
    let mut bounded = 0.0;
    for o in &scene.objects {
        if let Some(b) = o.shape.bounds() {
            let c = (b.min + b.max) * 0.5;
            let r = (b.max - b.min).length() * 0.5;
            let z = (c - frame.eye).dot(frame.forward);
            near = near.min(z - r);
            far = far.max(z + r);
            centre += c;
            bounded += 1.0;
        }
    }
    let centre = if bounded > 0.0 {
        centre / bounded
    } else {
        scene.camera.look_at
    };
    if near.is_infinite() {
        let d = (scene.camera.look_at - frame.eye).length();
        (near, far) = (0.5 * d, 2.0 * d);
    }
    if scene.atmosphere.is_none() {
        let front = near.max(0.0);
        let back = far.max(front + 1e-3) + 0.5 * (far - near).max(1.0);
        let mut cue = Table::new();
        cue.insert("front".into(), float(front));
        cue.insert("back".into(), float(back));
        cue.insert("s_front".into(), float(1.0));
        cue.insert("s_back".into(), float(0.35));
        cue.insert("color".into(), vec3(Vec3A::new(0.1, 0.1, 0.15)));
        t.insert("depth_cue".into(), Value::Table(cue));
        added.push("a depth cue over the objects' depth (depth-cue-reversed)");
    }
    let mut lights: Vec<Value> = t
        .get("light")
        .and_then(Value::as_array)
        .cloned()
        .unwrap_or_default();
    let point = scene
        .lights
        .iter()
        .position(|l| matches!(l.kind, LightKind::Point { .. } | LightKind::Spot { .. }));
    let point = match point {
        Some(k) => k,
        None => {
            let position =
                frame.eye + (frame.up - frame.right) * (centre - frame.eye).length() * 0.4;
            let mut l = Table::new();
            l.insert("kind".into(), "point".into());
            l.insert("position".into(), vec3(position));
            l.insert("intensity".into(), float(1.0));
            lights.push(Value::Table(l));
            added.push("a point light");
            lights.len() - 1
        }
    };
    let position = match lights[point].get("position").and_then(Value::as_array) {
        Some(p) if p.len() == 3 => {
            let c = |i: usize| {
                p[i].as_float()
                    .or_else(|| p[i].as_integer().map(|x| x as f64))
            };
            Vec3A::new(
                c(0).unwrap_or(0.0) as f32,
                c(1).unwrap_or(0.0) as f32,
                c(2).unwrap_or(0.0) as f32,
            )
        }
        _ => frame.eye,
    };
    // The objects' size, for how near the light must be for its attenuation to show.
    let radius = scene
        .objects
        .iter()
        .filter_map(|o| o.shape.bounds())
        .map(|b| ((b.min + b.max) * 0.5 - centre).length() + (b.max - b.min).length() * 0.5)
        .fold(0.0f32, f32::max)
        .max(1e-3);
    if let Some(l) = lights[point].as_table_mut() {
        let mut position = position;
        if !scene
            .lights
            .iter()
            .any(|l| matches!(l.attenuation, Attenuation::Clamped { .. }))
        {
            // A light farther than twice the objects' size varies too little over them: moved
            // in along the same direction.
            if (position - centre).length() > 2.0 * radius {
                position = centre + (position - centre).normalize() * 2.0 * radius;
                l.insert("position".into(), vec3(position));
            }
            // min(1, 1/(0.2 + k_q d²)) with f_att = 0.8 at the objects' centre: over 1 (so
            // clamped) on their near side, about 0.4 on their far side.
            let d = (centre - position).length().max(1e-3);
            let mut a = Table::new();
            a.insert("kc".into(), float(0.2));
            a.insert("kl".into(), float(0.0));
            let kq = 1.05 / f64::from(d * d);
            let digits = 10f64.powi(3 - kq.log10().floor() as i32);
            a.insert("kq".into(), Value::Float((kq * digits).round() / digits));
            l.insert("attenuation".into(), Value::Table(a));
            added.push(
                "a clamped attenuation above 1 near the point light, which is brought within twice \
                 the objects' size (attenuation-missing, attenuation-not-clamped)",
            );
        }
        if scene.lights.iter().all(|l| l.ambient == Vec3A::ZERO) {
            l.insert("ambient".into(), float(0.3));
            added.push("a light ambient (light-ambient-not-attenuated)");
        }
        if scene.lights.iter().all(|l| l.diffuse.max_element() <= 1.0) {
            l.insert("intensity".into(), float(1.4));
            added.push("a brighter light, for highlights over 1 (byte-overflow)");
        }
    }
    // From behind the objects, up and to the right: the backs the camera sees the edges of.
    let mut back = Table::new();
    back.insert("kind".into(), "directional".into());
    back.insert(
        "direction".into(),
        vec3((-frame.forward - frame.up * 0.8 - frame.right * 0.6).normalize()),
    );
    back.insert("intensity".into(), float(0.5));
    lights.push(Value::Table(back));
    added.push("a directional light from behind (specular-behind-surface)");
    t.insert("light".into(), Value::Array(lights));

    // Materials: a coloured one with a white highlight; both specular models.
    let mut materials = table(&mut t, "material");
    let grey = |c: Vec3A| (c.max_element() - c.min_element()) < 0.05;
    let coloured = scene
        .materials
        .iter()
        .any(|m| !grey(m.material.o_d * m.material.k_d) && m.material.k_s.max_element() > 0.0);
    let names: Vec<String> = materials.keys().cloned().collect();
    if !coloured {
        // Every grey material coloured, in turn red, blue and green, with a white highlight.
        let palette = [
            Vec3A::new(0.85, 0.3, 0.12),
            Vec3A::new(0.15, 0.35, 0.9),
            Vec3A::new(0.2, 0.7, 0.3),
        ];
        let names = if names.is_empty() {
            vec!["default".to_owned()]
        } else {
            names.clone()
        };
        for (k, name) in names.iter().enumerate() {
            let mut m = materials
                .get(name)
                .and_then(Value::as_table)
                .cloned()
                .unwrap_or_default();
            let colour = palette[k % palette.len()];
            if m.contains_key("Kd") {
                m.insert("Kd".into(), vec3(colour * 0.8));
                if !m.contains_key("Ks") {
                    m.insert("Ks".into(), vec3(Vec3A::splat(0.6)));
                }
            } else {
                m.insert("color".into(), vec3(colour));
                if !m.contains_key("ks") {
                    m.insert("ks".into(), float(0.6));
                }
            }
            if !m.contains_key("Ns") && !m.contains_key("n") {
                m.insert("n".into(), float(12.0));
            }
            materials.insert(name.clone(), Value::Table(m));
        }
        added.push(
            "colour on every material, with a white highlight (specular-times-od, channels-bgr)",
        );
    }
    let model_of =
        |m: &crate::scene::NamedMaterial| m.model.unwrap_or(scene.shading.settings.model);
    let has = |x: Model| scene.materials.iter().any(|m| model_of(m) == x);
    if names.len() >= 2 && !(has(Model::Phong) && (has(Model::BlinnPhong) || has(Model::Gl))) {
        // Every other material of the other specular model.
        let other = if has(Model::Phong) {
            "blinn-phong"
        } else {
            "phong"
        };
        for name in names.iter().skip(1).step_by(2) {
            if let Some(m) = materials.get_mut(name).and_then(Value::as_table_mut) {
                m.insert("model".into(), other.into());
            }
        }
        added.push("every other material of the other specular model (halfway-instead-of-reflect, reflect-instead-of-halfway)");
    }
    t.insert("material".into(), Value::Table(materials));
    // A sphere of radius ≠ 1.
    let spheres: Vec<usize> = scene
        .objects
        .iter()
        .enumerate()
        .filter(|(_, o)| matches!(o.shape, crate::geometry::Shape::Sphere(_)))
        .map(|(k, _)| k)
        .collect();
    let all_unit = spheres.iter().all(|&k| match &scene.objects[k].shape {
        crate::geometry::Shape::Sphere(s) => (s.radius - 1.0).abs() < 1e-6,
        _ => false,
    });
    if !spheres.is_empty() && all_unit {
        if let Some(o) = t
            .get_mut("object")
            .and_then(Value::as_array_mut)
            .and_then(|a| a.get_mut(spheres[0]))
            .and_then(Value::as_table_mut)
        {
            o.insert("radius".into(), float(0.8));
            added.push("a sphere of radius 0.8 (normal-not-normalized)");
        }
    }
    let mut text = String::from(
        "# Proposed by `illum grade --make-assignment --from`: the scene it started from, with what\n\
         # a grading scene needs added (docs/grading.md).\n",
    );
    text += &toml::to_string(&t).map_err(|e| e.to_string())?;
    Ok((text, added))
}
