//! A lab request: the page's state as JSON, checked, and applied to the scene it names.
//!
//! ```json
//! { "scene": "figure:phong-grid",
//!   "image": { "width": 512, "height": 288 },
//!   "shading": { "model": "blinn-phong", "ambient": [1, 1, 1], "viewer": "infinite" },
//!   "light": [{ "kind": "point", "position": [-20, 20, 40], "intensity": 1,
//!               "attenuation": { "kc": 1, "kl": 0.05, "kq": 0.01 } }],
//!   "depth_cue": { "front": 10, "back": 40, "s_front": 1, "s_back": 0, "color": [0.5, 0.5, 0.5] },
//!   "material": [{ "target": null, "set": { "ks": 0.5, "n": 27 } },
//!                { "target": "ks1_n2", "set": { "color": [1, 0, 0] } }] }
//! ```
//!
//! Every key but `scene` may be left out, and then the scene keeps its own value: the request
//! is a patch on the scene. `image`, `shading`, each `light` and `depth_cue` are the scene
//! file's tables of the same names (`docs/scene-format.md`), with the same keys; `light`, when
//! given, replaces all the scene's lights; `depth_cue` may also be `false` (no depth cue).
//! Each patch of `material` takes the material keys of the coefficient form (`ka`, `kd`, `ks`,
//! `n`, `color`, `specular_color`, `emission`, `kr`, `kt`, `ior`) in `set` and sets them on the
//! material named `target`, or on every material when `target` is null or absent; the patches
//! apply in order, each material named at most once.
//!
//! The checks, in order: the JSON's shape (unknown keys are errors); the lab's limits
//! ([`MAX_SIDE`], [`MAX_EXPONENT`], [`MAX_LIGHTS`], [`MAX_DEPTH`]); then the values go into a
//! small scene document, written as TOML, that [`illum::Scene::from_toml`] validates — the
//! same validation, and the same messages, as a scene file. Only then are the checked values
//! copied into the scene (whose geometry, with its meshes, is loaded once and shared).

use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use illum::scene::Atmosphere;
use illum::{Scene, SceneError};
use illum_shading::Model;
use serde::Deserialize;
use serde_json::{Map, Value as Json};
use toml::Value as Toml;

/// The largest request body accepted, in bytes.
pub(crate) const MAX_BODY: usize = 64 * 1024;
/// The largest image side the lab renders.
pub(crate) const MAX_SIDE: u32 = 1024;
/// The largest specular exponent `n` a request may set.
pub(crate) const MAX_EXPONENT: f64 = 1000.0;
/// The most lights a request may give.
pub(crate) const MAX_LIGHTS: usize = 8;
/// The largest `shading.max_depth` (reflection and refraction bounces) a request may set.
pub(crate) const MAX_DEPTH: f64 = 8.0;

/// The material keys `material.set` takes.
const MATERIAL_KEYS: [&str; 10] = [
    "ka",
    "kd",
    "ks",
    "n",
    "color",
    "specular_color",
    "emission",
    "kr",
    "kt",
    "ior",
];

/// The name the checked material has in the document that is validated, when the request
/// sets every material.
const EVERY: &str = "*";

/// A request refused: the HTTP status and a message for the person at the page.
#[derive(Debug)]
pub(crate) struct Rejection {
    /// 400, 413, 409, …
    pub status: StatusCode,
    /// What is wrong and what was expected.
    pub message: String,
}

impl Rejection {
    /// A `400 Bad Request`.
    pub(crate) fn bad(message: impl Into<String>) -> Rejection {
        Rejection {
            status: StatusCode::BAD_REQUEST,
            message: message.into(),
        }
    }
}

impl IntoResponse for Rejection {
    fn into_response(self) -> Response {
        let body = serde_json::json!({ "error": self.message }).to_string();
        (
            self.status,
            [(axum::http::header::CONTENT_TYPE, "application/json")],
            body,
        )
            .into_response()
    }
}

/// The page's state: which scene, and what to change in it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct LabRequest {
    /// An id from `/api/scenes`.
    pub scene: String,
    /// `[image]`: `width` and `height` only.
    #[serde(default)]
    pub image: Option<Map<String, Json>>,
    /// `[shading]`.
    #[serde(default)]
    pub shading: Option<Map<String, Json>>,
    /// `[[light]]`: replaces the scene's lights.
    #[serde(default)]
    pub light: Option<Vec<Json>>,
    /// `[depth_cue]`, or `false` for none.
    #[serde(default)]
    pub depth_cue: Option<Json>,
    /// Material values to set, applied in order (so a patch of every material first, then
    /// patches of single ones).
    #[serde(default)]
    pub material: Option<Vec<MaterialPatch>>,
}

/// `material`: the keys to set and on which material.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct MaterialPatch {
    /// A material's name; `None`: every material.
    #[serde(default)]
    pub target: Option<String>,
    /// Keys of a `[material.NAME]` table (the coefficient form).
    #[serde(default)]
    pub set: Map<String, Json>,
}

/// `/api/explain`'s body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ExplainRequest {
    /// The state the picture was rendered with.
    pub state: LabRequest,
    /// Column.
    pub x: u32,
    /// Row.
    pub y: u32,
}

fn parse_json<'a, T: Deserialize<'a>>(bytes: &'a [u8]) -> Result<T, Rejection> {
    serde_json::from_slice(bytes).map_err(|e| Rejection::bad(format!("bad request JSON: {e}")))
}

impl ExplainRequest {
    /// Parse and check the shape and the limits.
    pub(crate) fn parse(bytes: &[u8]) -> Result<ExplainRequest, Rejection> {
        let req: ExplainRequest = parse_json(bytes)?;
        req.state.check_limits()?;
        Ok(req)
    }
}

impl LabRequest {
    /// Parse and check the shape and the limits (not yet the values: [`LabRequest::apply`]).
    pub(crate) fn parse(bytes: &[u8]) -> Result<LabRequest, Rejection> {
        let req: LabRequest = parse_json(bytes)?;
        req.check_limits()?;
        Ok(req)
    }

    /// The lab's own limits, on the values as sent (the validator checks the rest).
    fn check_limits(&self) -> Result<(), Rejection> {
        if let Some(image) = &self.image {
            for (k, v) in image {
                if k != "width" && k != "height" {
                    return Err(Rejection::bad(format!(
                        "`image.{k}`: the lab sets only image.width and image.height"
                    )));
                }
                if v.as_f64().is_some_and(|x| x > f64::from(MAX_SIDE)) {
                    return Err(Rejection::bad(format!(
                        "`image.{k}` is {v}: the lab renders at most {MAX_SIDE}×{MAX_SIDE} pixels"
                    )));
                }
            }
        }
        if let Some(d) = self
            .shading
            .as_ref()
            .and_then(|s| s.get("max_depth"))
            .filter(|d| d.as_f64().is_some_and(|x| x > MAX_DEPTH))
        {
            return Err(Rejection::bad(format!(
                "`shading.max_depth` is {d}: the lab allows at most {MAX_DEPTH} bounces"
            )));
        }
        if let Some(lights) = &self.light {
            if lights.len() > MAX_LIGHTS {
                return Err(Rejection::bad(format!(
                    "`light` has {} lights: the lab allows at most {MAX_LIGHTS}",
                    lights.len()
                )));
            }
            if let Some((i, l)) = lights.iter().enumerate().find(|(_, l)| !l.is_object()) {
                return Err(Rejection::bad(format!(
                    "`light[{i}]` is {l}: expected a table like {{\"kind\": \"point\", \"position\": [x, y, z]}}"
                )));
            }
        }
        match &self.depth_cue {
            None | Some(Json::Object(_)) | Some(Json::Bool(false)) => {}
            Some(other) => {
                return Err(Rejection::bad(format!(
                    "`depth_cue` is {other}: expected a table {{front, back, s_front, s_back, color}} or false"
                )))
            }
        }
        let patches = self.material.as_deref().unwrap_or_default();
        for (i, m) in patches.iter().enumerate() {
            if patches[..i].iter().any(|p| p.target == m.target) {
                return Err(Rejection::bad(format!(
                    "`material[{i}]` names {} again: give each material once",
                    m.target
                        .as_ref()
                        .map_or("every material".to_owned(), |t| format!("`{t}`"))
                )));
            }
            for (k, v) in &m.set {
                if !MATERIAL_KEYS.contains(&k.as_str()) {
                    return Err(Rejection::bad(format!(
                        "`material.set.{k}`: the lab sets the material keys {}",
                        MATERIAL_KEYS.join(", ")
                    )));
                }
                if k == "n" && v.as_f64().is_some_and(|x| x > MAX_EXPONENT) {
                    return Err(Rejection::bad(format!(
                        "`material.n` is {v}: the lab takes n ≤ {MAX_EXPONENT}"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The document the request's values are validated in: its tables under the scene
    /// file's names, no camera and no objects.
    fn document(&self) -> Result<toml::Table, Rejection> {
        let mut doc = toml::Table::new();
        if let Some(image) = &self.image {
            doc.insert("image".into(), table("image", image)?);
        }
        if let Some(shading) = &self.shading {
            doc.insert("shading".into(), table("shading", shading)?);
        }
        if let Some(lights) = &self.light {
            let lights = lights
                .iter()
                .enumerate()
                .map(|(i, l)| to_toml(&format!("light[{i}]"), l))
                .collect::<Result<Vec<_>, _>>()?;
            doc.insert("light".into(), Toml::Array(lights));
        }
        if let Some(Json::Object(cue)) = &self.depth_cue {
            doc.insert("depth_cue".into(), table("depth_cue", cue)?);
        }
        if let Some(patches) = &self.material {
            let mut materials = toml::Table::new();
            for m in patches {
                let name = m.target.as_deref().unwrap_or(EVERY);
                materials.insert(name.to_owned(), table(&format!("material.{name}"), &m.set)?);
            }
            doc.insert("material".into(), Toml::Table(materials));
        }
        Ok(doc)
    }

    /// Check every value as a scene file's and return `base` with them applied.
    pub(crate) fn apply(&self, base: &Scene) -> Result<Scene, Rejection> {
        let text = toml::to_string(&self.document()?)
            .map_err(|e| Rejection::bad(format!("the request cannot be written as TOML: {e}")))?;
        let checked = Scene::from_toml("lab request", &text).map_err(|e| {
            Rejection::bad(match e {
                // The validator names the key in its messages, except for TOML's own (a wrong
                // type), which point at it: name it from the place pointed at.
                SceneError::Invalid(inv) if inv.message.starts_with('`') => inv.message,
                SceneError::Invalid(inv) => match key_at(&text, inv.at.offset()) {
                    Some(key) => format!("`{key}`: {}", inv.message),
                    None => inv.message,
                },
                other => other.to_string(),
            })
        })?;
        let mut scene = base.clone();
        if let Some(image) = &self.image {
            if image.contains_key("width") {
                scene.image.width = checked.image.width;
            }
            if image.contains_key("height") {
                scene.image.height = checked.image.height;
            }
        }
        for m in self.material.as_deref().unwrap_or_default() {
            let name = m.target.as_deref().unwrap_or(EVERY);
            let patch = checked
                .materials
                .iter()
                .find(|x| x.name == name)
                .map(|x| x.material)
                .ok_or_else(|| Rejection::bad("the material did not validate"))?;
            let targets: Vec<usize> = match &m.target {
                None => (0..scene.materials.len()).collect(),
                Some(t) => match scene.materials.iter().position(|x| &x.name == t) {
                    Some(i) => vec![i],
                    None => {
                        let known: Vec<&str> =
                            scene.materials.iter().map(|x| x.name.as_str()).collect();
                        return Err(Rejection::bad(format!(
                            "the scene has no material `{t}`: expected one of {}",
                            known.join(", ")
                        )));
                    }
                },
            };
            for i in targets {
                let mat = &mut scene.materials[i].material;
                for key in m.set.keys() {
                    match key.as_str() {
                        "ka" => mat.k_a = patch.k_a,
                        "kd" => mat.k_d = patch.k_d,
                        "ks" => mat.k_s = patch.k_s,
                        "n" => mat.n = patch.n,
                        "color" => mat.o_d = patch.o_d,
                        "specular_color" => mat.o_s = patch.o_s,
                        "emission" => mat.emission = patch.emission,
                        "kr" => mat.k_r = patch.k_r,
                        "kt" => mat.k_t = patch.k_t,
                        "ior" => mat.ior = patch.ior,
                        _ => {}
                    }
                }
            }
        }
        if let Some(shading) = &self.shading {
            let c = &checked.shading;
            for key in shading.keys() {
                match key.as_str() {
                    "model" => scene
                        .set_model(c.settings.model)
                        .map_err(|e| Rejection::bad(format!("`shading.model`: {e}")))?,
                    "ambient" => scene.shading.settings.ambient = c.settings.ambient,
                    "specular_weight" => {
                        scene.shading.settings.specular_weight = c.settings.specular_weight;
                    }
                    "viewer" => scene.shading.viewer = c.viewer,
                    "interpolation" => scene.shading.interpolation = c.interpolation,
                    "shadows" => scene.shading.shadows = c.shadows,
                    "max_depth" => scene.shading.max_depth = c.max_depth,
                    "fresnel" => scene.shading.fresnel = c.fresnel,
                    _ => {}
                }
            }
        }
        if self.light.is_some() {
            scene.lights = checked.lights;
        }
        match &self.depth_cue {
            Some(Json::Object(_)) => scene.atmosphere = checked.atmosphere,
            Some(_) => {
                if matches!(scene.atmosphere, Some(Atmosphere::DepthCue(..))) {
                    scene.atmosphere = None;
                }
            }
            None => {}
        }
        // What the file validator checks across tables: the gl model's shininess range.
        for (i, m) in scene.materials.iter().enumerate() {
            if scene.settings_for(i).model == Model::Gl && m.material.n > 128.0 {
                return Err(Rejection::bad(format!(
                    "`material.{}.n` is {}: the gl model takes shininess in [0, 128]",
                    m.name, m.material.n
                )));
            }
        }
        let (w, h) = (scene.image.width, scene.image.height);
        if w > MAX_SIDE || h > MAX_SIDE {
            return Err(Rejection::bad(format!(
                "the image is {w}×{h}: the lab renders at most {MAX_SIDE}×{MAX_SIDE} pixels \
                 (set image.width and image.height)"
            )));
        }
        Ok(scene)
    }
}

/// A JSON object as a TOML table; `path` names it in messages.
fn table(path: &str, map: &Map<String, Json>) -> Result<Toml, Rejection> {
    let mut t = toml::Table::new();
    for (k, v) in map {
        t.insert(k.clone(), to_toml(&format!("{path}.{k}"), v)?);
    }
    Ok(Toml::Table(t))
}

/// A JSON value as a TOML value. JSON's `null` has no TOML form: leaving a key out keeps the
/// scene's value.
fn to_toml(path: &str, v: &Json) -> Result<Toml, Rejection> {
    Ok(match v {
        Json::Null => {
            return Err(Rejection::bad(format!(
                "`{path}` is null: expected a value (leave the key out to keep the scene's)"
            )))
        }
        Json::Bool(b) => Toml::Boolean(*b),
        Json::Number(n) => match n.as_i64() {
            Some(i) => Toml::Integer(i),
            None => Toml::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Json::String(s) => Toml::String(s.clone()),
        Json::Array(a) => Toml::Array(
            a.iter()
                .enumerate()
                .map(|(i, x)| to_toml(&format!("{path}[{i}]"), x))
                .collect::<Result<_, _>>()?,
        ),
        Json::Object(o) => table(path, o)?,
    })
}

/// The dotted key of the line at byte `offset` of a TOML document written by `toml`:
/// its table header (`[[light]]` headers counted into `light[i]`) and the key before `=`.
fn key_at(text: &str, offset: usize) -> Option<String> {
    let before = text.get(..offset)?;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line = text[line_start..].lines().next()?;
    let key = line.split_once('=')?.0.trim().trim_matches('"');
    let mut table = String::new();
    let mut lights = 0usize;
    for l in before[..line_start].lines() {
        let l = l.trim();
        if l == "[[light]]" {
            lights += 1;
            table = format!("light[{}]", lights - 1);
        } else if let Some(h) = l.strip_prefix('[').and_then(|h| h.strip_suffix(']')) {
            table = h.replace('"', "");
        }
    }
    Some(if table.is_empty() {
        key.to_owned()
    } else {
        format!("{table}.{key}")
    })
}
