//! A lab request: the page's state as JSON, turned into the overrides `--set` takes and applied
//! to the scene it names.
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
//! A request becomes a list of [`Override`]s, the `--set KEY=VALUE` of the command line
//! (`image.width`, `shading.model`, `light`, `material.*.ks`, `material."NAME".color`), applied
//! by the same function to the scene's text ([`apply_overrides`]), and the text is read by the
//! same validator as a scene file ([`Scene::from_toml_cached`], with the scene's meshes built
//! once) within the lab's limits, [`Limits::lab`] — widened only to admit what the scene the
//! user opened already has (its objects, lights and triangles). A scene whose samples or
//! depth exceed the lab's limits is rendered at the limit. The JSON's shape is checked first:
//! unknown keys, keys the page may not set and material keys outside the list are errors.

use crate::catalog::Base;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};
use illum::scene::{apply_overrides, Override};
use illum::{Limits, Scene, SceneError};
use serde::Deserialize;
use serde_json::{Map, Value as Json};
use toml::Value as Toml;

/// The largest request body accepted, in bytes: the lab's bound on scene text
/// ([`Limits::lab`]'s `max_scene_bytes`), since a request is a patch of one.
pub const MAX_BODY: usize = Limits::lab().max_scene_bytes as usize;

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

/// A request refused: the HTTP status and a message for the person at the page.
#[derive(Debug)]
pub struct Rejection {
    /// 400, 413, 409, …
    pub status: StatusCode,
    /// What is wrong and what was expected.
    pub message: String,
}

impl Rejection {
    /// A `400 Bad Request`.
    pub fn bad(message: impl Into<String>) -> Rejection {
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
pub struct LabRequest {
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
pub struct MaterialPatch {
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
pub struct ExplainRequest {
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
    /// Parse and check the shape.
    ///
    /// # Errors
    /// A 400 naming what is wrong.
    pub fn parse(bytes: &[u8]) -> Result<ExplainRequest, Rejection> {
        let req: ExplainRequest = parse_json(bytes)?;
        req.state.check_shape()?;
        Ok(req)
    }
}

impl LabRequest {
    /// Parse and check the shape (not yet the values, which applying the request checks).
    ///
    /// # Errors
    /// A 400 naming what is wrong.
    pub fn parse(bytes: &[u8]) -> Result<LabRequest, Rejection> {
        let req: LabRequest = parse_json(bytes)?;
        req.check_shape()?;
        Ok(req)
    }

    /// What the page may send, beyond the JSON's types: which keys of `image`, which material
    /// keys, a table per light, each material once.
    fn check_shape(&self) -> Result<(), Rejection> {
        if let Some(image) = &self.image {
            if let Some(k) = image.keys().find(|k| *k != "width" && *k != "height") {
                return Err(Rejection::bad(format!(
                    "`image.{k}`: the lab sets only image.width and image.height"
                )));
            }
        }
        if let Some(lights) = &self.light {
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
            if let Some(k) = m.set.keys().find(|k| !MATERIAL_KEYS.contains(&k.as_str())) {
                return Err(Rejection::bad(format!(
                    "`material.set.{k}`: the lab sets the material keys {}",
                    MATERIAL_KEYS.join(", ")
                )));
            }
        }
        Ok(())
    }

    /// The request as the overrides of `--set`, for the scene `base`: each key the page sent
    /// at its scene-file path, and the samples and depth of a scene beyond the lab's limits
    /// brought down to them.
    ///
    /// # Errors
    /// A 400 for a value that has no TOML form (JSON's `null`).
    fn overrides(&self, base: &Scene) -> Result<Vec<Override>, Rejection> {
        let lab = Limits::lab();
        let mut out = Vec::new();
        let set = |out: &mut Vec<Override>, key: String, value: Toml| -> Result<(), Rejection> {
            out.push(Override::new(&key, value).map_err(set_message)?);
            Ok(())
        };
        if base.image.samples > lab.max_samples {
            set(
                &mut out,
                "image.samples".into(),
                Toml::Integer(lab.max_samples.into()),
            )?;
        }
        if base.shading.max_depth > lab.max_depth {
            set(
                &mut out,
                "shading.max_depth".into(),
                Toml::Integer(lab.max_depth.into()),
            )?;
        }
        // A scene larger than the lab's frames is shown at the largest size that fits, its
        // aspect kept, unless the request names a size (which the limits then check).
        let (w, h) = (base.image.width, base.image.height);
        let side = lab.max_image_side;
        let sized = self
            .image
            .as_ref()
            .is_some_and(|i| i.contains_key("width") || i.contains_key("height"));
        if (w > side || h > side) && !sized {
            let scale = f64::from(side) / f64::from(w.max(h));
            let fit = |n: u32| ((f64::from(n) * scale).round() as i64).clamp(1, side.into());
            set(&mut out, "image.width".into(), Toml::Integer(fit(w)))?;
            set(&mut out, "image.height".into(), Toml::Integer(fit(h)))?;
        }
        for (k, v) in self.image.iter().flatten() {
            set(
                &mut out,
                format!("image.{k}"),
                to_toml(&format!("image.{k}"), v)?,
            )?;
        }
        for (k, v) in self.shading.iter().flatten() {
            let value = to_toml(&format!("shading.{k}"), v)?;
            if k == "model" && base.materials.iter().any(|m| m.model.is_some()) {
                // As `--model`: the model of every material too, its own included.
                set(&mut out, "material.*.model".into(), value.clone())?;
            }
            set(&mut out, format!("shading.{k}"), value)?;
        }
        if let Some(lights) = &self.light {
            let lights = lights
                .iter()
                .enumerate()
                .map(|(i, l)| to_toml(&format!("light[{i}]"), l))
                .collect::<Result<Vec<_>, _>>()?;
            set(&mut out, "light".into(), Toml::Array(lights))?;
        }
        match &self.depth_cue {
            Some(Json::Object(cue)) => {
                out.push(Override::remove("fog").map_err(set_message)?);
                out.push(
                    Override::new("depth_cue", table("depth_cue", cue)?).map_err(set_message)?,
                );
            }
            Some(_) => out.push(Override::remove("depth_cue").map_err(set_message)?),
            None => {}
        }
        for m in self.material.as_deref().unwrap_or_default() {
            let at = match &m.target {
                None => "material.*".to_owned(),
                Some(t) => {
                    if !base.materials.iter().any(|x| &x.name == t) {
                        let known: Vec<&str> =
                            base.materials.iter().map(|x| x.name.as_str()).collect();
                        return Err(Rejection::bad(format!(
                            "the scene has no material `{t}`: expected one of {}",
                            known.join(", ")
                        )));
                    }
                    format!("material.{}", illum::scene::key_segment(t))
                }
            };
            for (k, v) in &m.set {
                let key = format!("{at}.{k}");
                let value = to_toml(&key, v)?;
                set(&mut out, key, value)?;
            }
        }
        Ok(out)
    }

    /// Apply the request to `base`: its overrides on the scene's text, read by the scene
    /// validator within the lab's limits, the scene's meshes taken from those built already.
    ///
    /// # Errors
    /// A 400 with the validator's message (what was expected) for a value it refuses.
    pub(crate) fn apply(&self, base: &Base) -> Result<Scene, Rejection> {
        let overrides = self.overrides(&base.scene)?;
        let text = apply_overrides(&base.file, &base.text, &overrides).map_err(set_message)?;
        let scene = &base.scene;
        let triangles = scene
            .objects
            .iter()
            .map(|o| match &o.shape {
                illum::geometry::Shape::Mesh(m) => m.triangles.len(),
                _ => 0,
            })
            .sum();
        let limits = Limits::lab().admitting(
            scene.objects.len(),
            scene.lights.len(),
            triangles,
            base.text.len() as u64 + MAX_BODY as u64,
        );
        Scene::from_toml_cached("lab request", &text, &base.dir, &limits, &base.meshes).map_err(
            |e| {
                Rejection::bad(match e {
                    // The validator names the key in its messages, but for TOML's own (a wrong
                    // type), which point at it: name it from the place pointed at.
                    SceneError::Invalid(inv) if inv.message.starts_with('`') => inv.message,
                    SceneError::Invalid(inv) => match key_at(&text, inv.location.span.start) {
                        Some(key) => format!("`{key}`: {}", inv.message),
                        None => inv.message,
                    },
                    other => other.to_string(),
                })
            },
        )
    }
}

/// The whole path a render request's bytes take short of the render, on the built-in scene
/// (`scenes/phong-grid.toml`): [`LabRequest::parse`], its overrides on the figure's
/// text, the validator within the lab's limits. The fuzz target `lab_request` and tests call
/// it; the `scene` the request names is ignored.
///
/// # Errors
/// The 400 (or 413) the lab would answer.
pub fn apply_to_phong_grid(bytes: &[u8]) -> Result<Scene, Rejection> {
    static BASE: std::sync::OnceLock<Base> = std::sync::OnceLock::new();
    let base = BASE.get_or_init(crate::catalog::phong_grid_base);
    if bytes.len() > MAX_BODY {
        return Err(Rejection {
            status: StatusCode::PAYLOAD_TOO_LARGE,
            message: format!("the request body is larger than {} KiB", MAX_BODY / 1024),
        });
    }
    LabRequest::parse(bytes)?.apply(base)
}

/// An override's own message, without the `--set` of the command line.
fn set_message(e: SceneError) -> Rejection {
    Rejection::bad(match e {
        SceneError::Set(s) => s.message,
        other => other.to_string(),
    })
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
