//! The scenes the lab offers: the lecture's figures (built in), the example scenes found in a
//! folder (loaded when first picked, then kept), and the scene given on the command line; and
//! each scene described in scene-file terms for the page's controls.

use super::request::Rejection;
use crate::LabError;
use illum::scene::{Atmosphere, Interpolation, MeshCache, ObjModelFrame, ViewerMode};
use illum::Scene;
use illum_shading::{Attenuation, Light, LightKind, SpecularWeight, Vec3A};
use serde::Serialize;
use serde_json::{json, Map, Value as Json};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// A scene as a request changes it: its scene-file text (to which a request's overrides apply),
/// the folder its meshes are relative to, the scene read from it, and the meshes built for it
/// (so that each request's scene takes them instead of reading them again).
pub(crate) struct Base {
    /// What errors call the text.
    pub file: String,
    /// The scene file, with an empty table for each material it does not define itself (its
    /// meshes' MTL materials, the default material), so that a request reaches those too.
    pub text: String,
    /// The folder of relative mesh paths.
    pub dir: PathBuf,
    /// The scene as read from `text`.
    pub scene: Arc<Scene>,
    /// Its meshes, built once.
    pub meshes: MeshCache,
}

impl Base {
    /// Read `text` (named `file`, meshes relative to `dir`) within the command line's limits:
    /// the scenes the local user opens are theirs to choose.
    fn read(file: String, text: String, dir: PathBuf) -> Result<Base, illum::SceneError> {
        let meshes = MeshCache::default();
        let limits = illum::Limits::cli();
        let scene = Scene::from_toml_cached(&file, &text, &dir, &limits, &meshes)?;
        // Read again with the tables a request may patch, so that its scene and this one
        // number their materials alike.
        let text = with_material_tables(&text, &scene);
        let scene = Scene::from_toml_cached(&file, &text, &dir, &limits, &meshes)?;
        Ok(Base {
            file,
            text,
            dir,
            scene: Arc::new(scene),
            meshes,
        })
    }
}

/// `text` with an empty table for every material of `scene` that the text does not have as a
/// table: an MTL material's `[material."PATH#NAME"]` (an empty patch changes nothing) and
/// the default material's `[material.default]` (an empty table is the default), so that a
/// request reaches every material by the scene-file keys.
fn with_material_tables(text: &str, scene: &Scene) -> String {
    let names: Vec<&str> = scene
        .materials
        .iter()
        .map(|m| m.name.as_str())
        .filter(|n| n.contains('#') || *n == "default")
        .collect();
    if names.is_empty() {
        return text.to_owned();
    }
    let Ok(mut table) = text.parse::<toml::Table>() else {
        return text.to_owned();
    };
    let materials = table
        .entry("material")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if let toml::Value::Table(m) = materials {
        for name in names {
            m.entry(name.to_owned())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        }
    }
    toml::to_string(&table).unwrap_or_else(|_| text.to_owned())
}

/// The built-in scene (`scenes/phong-grid.toml`) as a request's base.
pub(crate) fn phong_grid_base() -> Base {
    // The built-in scene is valid: `illum render` with no scene renders it, and tests do.
    Base::read(
        "scenes/phong-grid.toml".to_owned(),
        illum::scene::PHONG_GRID_TOML.to_owned(),
        PathBuf::from("."),
    )
    .expect("the built-in scene is valid")
}

/// Where a scene comes from.
enum Source {
    /// Already read (a figure's panel, the command line's scene).
    Ready(Arc<Base>),
    /// A scene file, read on first use.
    File(PathBuf),
}

/// One entry of the picker.
#[derive(Clone, Serialize)]
pub(crate) struct Entry {
    /// What requests name it by.
    pub id: String,
    /// A line for the picker.
    pub title: String,
    /// The picker's group.
    pub group: &'static str,
    /// What it shows.
    pub caption: String,
}

/// The `/api/scenes` answer.
#[derive(Serialize)]
pub(crate) struct Listing<'a> {
    /// The scene to open first.
    pub default: &'a str,
    /// Every entry, in picker order.
    pub scenes: Vec<&'a Entry>,
}

/// Every scene the lab offers.
pub(crate) struct Catalog {
    entries: Vec<(Entry, Source)>,
    default: String,
    loaded: Mutex<HashMap<String, Arc<Base>>>,
}

/// The id of the lecture's Phong figure, the default scene.
pub(crate) const PHONG_GRID: &str = "figure:phong-grid";

/// Whether `path` names an OBJ model (by its extension).
fn is_obj(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
}

impl Catalog {
    /// The figures, the `*.toml` files of `folder` (if it exists) and `first` (opened first).
    ///
    /// # Errors
    /// If `first` cannot be loaded: bad input.
    pub(crate) fn new(first: Option<&Path>, folder: &Path) -> Result<Catalog, LabError> {
        let mut entries = Vec::new();
        let mut default = PHONG_GRID.to_owned();
        if let Some(path) = first {
            let bad = |m: String| LabError::BadInput(miette::miette!("{m}"));
            let base = if is_obj(path) {
                // Framed as `illum render model.obj` frames it.
                let frame =
                    ObjModelFrame::read(path, None, None).map_err(|e| bad(e.to_string()))?;
                let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
                let text = frame.scene_toml(&absolute.to_string_lossy());
                Base::read(
                    format!("(scene for {})", path.display()),
                    text,
                    PathBuf::from("."),
                )
            } else {
                let text = illum::limits::read_scene_text(path, &illum::Limits::cli())
                    .map_err(|e| bad(format!("{}: {e}", path.display())))?;
                let dir = path.parent().unwrap_or(Path::new(".")).to_owned();
                Base::read(path.display().to_string(), text, dir)
            }
            .map_err(|e| LabError::BadInput(e.into()))?;
            default = format!("file:{}", path.display());
            entries.push((
                Entry {
                    id: default.clone(),
                    title: path.display().to_string(),
                    group: "Your scene",
                    caption: String::new(),
                },
                Source::Ready(Arc::new(base)),
            ));
        }
        Catalog::add_figures(&mut entries);
        Catalog::add_folder(&mut entries, folder);
        Ok(Catalog {
            entries,
            default,
            loaded: Mutex::new(HashMap::new()),
        })
    }

    fn add_figures(entries: &mut Vec<(Entry, Source)>) {
        for figure in illum::figures::all() {
            let count = figure.panels.len();
            for (i, text) in figure.texts.into_iter().enumerate() {
                let (id, title) = if count == 1 {
                    (format!("figure:{}", figure.name), figure.title.to_owned())
                } else {
                    (
                        format!("figure:{}:{}", figure.name, i + 1),
                        format!("{} — panel {} of {count}", figure.title, i + 1),
                    )
                };
                let base = Base::read(format!("{id}.toml"), text, PathBuf::from("."))
                    .expect("the figures are valid scenes");
                entries.push((
                    Entry {
                        id,
                        title,
                        group: "The lecture's figures",
                        caption: figure.caption.clone(),
                    },
                    Source::Ready(Arc::new(base)),
                ));
            }
        }
    }

    fn add_folder(entries: &mut Vec<(Entry, Source)>, folder: &Path) {
        let Ok(dir) = std::fs::read_dir(folder) else {
            return;
        };
        let mut files: Vec<PathBuf> = dir
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "toml") && p.is_file())
            .collect();
        files.sort();
        for path in files {
            let name = path
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let caption = illum::limits::read_scene_text(&path, &illum::Limits::cli())
                .map(|t| leading_comment(&t))
                .unwrap_or_default();
            entries.push((
                Entry {
                    id: format!("scenes/{name}"),
                    title: name,
                    group: "Example scenes",
                    caption,
                },
                Source::File(path),
            ));
        }
    }

    /// How many scenes.
    pub(crate) fn len(&self) -> usize {
        self.entries.len()
    }

    /// The picker.
    pub(crate) fn listing(&self) -> Listing<'_> {
        Listing {
            default: &self.default,
            scenes: self.entries.iter().map(|(e, _)| e).collect(),
        }
    }

    /// The entry with this id.
    pub(crate) fn entry(&self, id: &str) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|(e, _)| e.id == id)
            .map(|(e, _)| e)
    }

    /// The scene with this id, reading it (off the async threads) the first time.
    pub(crate) async fn get(&self, id: &str) -> Result<Arc<Base>, Rejection> {
        let Some((_, source)) = self.entries.iter().find(|(e, _)| e.id == id) else {
            return Err(Rejection::bad(format!(
                "there is no scene `{id}`: expected an id from /api/scenes, e.g. {PHONG_GRID}"
            )));
        };
        match source {
            Source::Ready(s) => Ok(s.clone()),
            Source::File(path) => {
                if let Some(s) = self.lock().get(id) {
                    return Ok(s.clone());
                }
                let path = path.clone();
                let base = tokio::task::spawn_blocking(move || {
                    let text = illum::limits::read_scene_text(&path, &illum::Limits::cli())
                        .map_err(|e| format!("{}: {e}", path.display()))?;
                    let dir = path.parent().unwrap_or(Path::new(".")).to_owned();
                    Base::read(path.display().to_string(), text, dir).map_err(|e| e.to_string())
                })
                .await
                .map_err(|e| Rejection::bad(format!("loading `{id}` failed: {e}")))?
                .map_err(Rejection::bad)?;
                let base = Arc::new(base);
                self.lock().insert(id.to_owned(), base.clone());
                Ok(base)
            }
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<Base>>> {
        self.loaded.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The comment lines at the top of a scene file, joined.
fn leading_comment(text: &str) -> String {
    text.lines()
        .map_while(|l| l.trim().strip_prefix('#'))
        .map(str::trim)
        .collect::<Vec<_>>()
        .join(" ")
}

/// A scene's values, in scene-file form (the keys of `docs/scene-format.md`), to fill the
/// page's controls.
#[derive(Serialize)]
pub(crate) struct Description {
    /// The entry.
    pub id: String,
    /// The picker's line.
    pub title: String,
    /// What it shows.
    pub caption: String,
    /// `[image]`: the scene's own size.
    pub image: Json,
    /// `[shading]`.
    pub shading: Json,
    /// Whether some material has a model of its own (then the scene's model is not the only one).
    pub material_models: bool,
    /// `[[light]]`.
    pub light: Vec<Json>,
    /// `[depth_cue]`, if the scene has one.
    pub depth_cue: Option<Json>,
    /// Whether the scene has OpenGL fog (which the lab does not edit).
    pub fog: bool,
    /// A front and back plane to start a depth cue with: around the distance to `look_at`.
    pub depth_hint: [Json; 2],
    /// Every material, in the coefficient form (a colour coefficient shows as its largest
    /// channel).
    pub materials: Vec<Json>,
    /// Whether any object is a mesh (only then does interpolation matter).
    pub meshes: bool,
    /// The texture maps the scene's materials have, by key (`map_kd`, `norm`, ...), in the
    /// order of `MapKind::ALL`: what `shading.textures` can show alone.
    pub maps: Vec<&'static str>,
}

/// A number as JSON, written as the shortest decimal that reads back as the same `f32` (so
/// 0.45 is `0.45`, not `0.44999998807907104`, and the page sends back exactly the scene's value).
fn num(x: f32) -> Json {
    x.to_string()
        .parse::<f64>()
        .ok()
        .and_then(serde_json::Number::from_f64)
        .map_or(Json::Null, Json::Number)
}

fn rgb(v: Vec3A) -> Json {
    Json::Array(v.to_array().into_iter().map(num).collect())
}

/// Describe `scene` for the page.
pub(crate) fn describe(entry: Option<&Entry>, scene: &Scene) -> Description {
    let sh = &scene.shading;
    let shading = json!({
        "model": sh.settings.model.name(),
        "ambient": rgb(sh.settings.ambient),
        "specular_weight": match sh.settings.specular_weight {
            SpecularWeight::Constant => "constant",
            SpecularWeight::Fresnel => "fresnel",
        },
        "viewer": match sh.viewer { ViewerMode::Local => "local", ViewerMode::Infinite => "infinite" },
        "interpolation": match sh.interpolation {
            Interpolation::Flat => "flat",
            Interpolation::Gouraud => "gouraud",
            Interpolation::Phong => "phong",
        },
        "shadows": sh.shadows,
        "max_depth": sh.max_depth,
        "bailout": num(sh.bailout),
        "textures": sh.textures.name(),
        "texture_filter": sh.texture_filter.name(),
    });
    let depth_cue = match &scene.atmosphere {
        Some(Atmosphere::DepthCue(c, distance)) => Some(json!({
            "front": num(c.z_front),
            "back": num(c.z_back),
            "s_front": num(c.s_front),
            "s_back": num(c.s_back),
            "color": rgb(c.color),
            "distance": match distance {
                illum::scene::DepthDistance::EyePlane => "eye-plane",
                illum::scene::DepthDistance::Radial => "radial",
            },
        })),
        _ => None,
    };
    let d = (scene.camera.look_at - scene.camera.eye).length().max(1e-3);
    let materials = scene
        .materials
        .iter()
        .map(|m| {
            let k = &m.material;
            json!({
                "name": m.name,
                "ka": num(k.k_a.max_element()),
                "kd": num(k.k_d.max_element()),
                "ks": num(k.k_s.max_element()),
                "n": num(k.n),
                "color": rgb(k.o_d),
                "specular_color": rgb(k.o_s),
                "model": m.model.map(illum_shading::Model::name),
            })
        })
        .collect();
    Description {
        id: entry.map(|e| e.id.clone()).unwrap_or_default(),
        title: entry.map(|e| e.title.clone()).unwrap_or_default(),
        caption: entry.map(|e| e.caption.clone()).unwrap_or_default(),
        image: json!({
            "width": scene.image.width,
            "height": scene.image.height,
            "samples": scene.image.samples,
        }),
        shading,
        material_models: scene.materials.iter().any(|m| m.model.is_some()),
        light: scene.lights.iter().map(light_json).collect(),
        depth_cue,
        fog: matches!(scene.atmosphere, Some(Atmosphere::Fog(_))),
        depth_hint: [num(0.5 * d), num(2.0 * d)],
        materials,
        meshes: scene
            .objects
            .iter()
            .any(|o| matches!(o.shape, illum::geometry::Shape::Mesh(_))),
        maps: illum::texture::MapKind::ALL
            .into_iter()
            .filter(|&k| {
                scene
                    .materials
                    .iter()
                    .any(|m| m.maps.as_ref().is_some_and(|maps| maps.get(k).is_some()))
            })
            .map(illum::texture::MapKind::key)
            .collect(),
    }
}

/// A light as a `[[light]]` table.
fn light_json(l: &Light) -> Json {
    let mut m = Map::new();
    let mut directional = false;
    match l.kind {
        LightKind::Point { position } => {
            m.insert("kind".into(), json!("point"));
            m.insert("position".into(), rgb(position));
        }
        LightKind::Directional { direction } | LightKind::DirectionalSpot { direction, .. } => {
            directional = true;
            m.insert("kind".into(), json!("directional"));
            m.insert("direction".into(), rgb(direction));
        }
        LightKind::Spot { position, spot } => {
            m.insert("kind".into(), json!("spot"));
            m.insert("position".into(), rgb(position));
            m.insert("direction".into(), rgb(spot.direction));
            m.insert("cutoff".into(), num(spot.cutoff));
            m.insert("exponent".into(), num(spot.exponent));
        }
    }
    if l.diffuse == l.specular {
        m.insert("intensity".into(), rgb(l.diffuse));
    } else {
        m.insert("diffuse".into(), rgb(l.diffuse));
        m.insert("specular".into(), rgb(l.specular));
    }
    if l.ambient != Vec3A::ZERO {
        m.insert("ambient".into(), rgb(l.ambient));
    }
    if !directional {
        let a = match l.attenuation {
            Attenuation::None => json!("none"),
            Attenuation::Elementary { d0 } => json!({ "d0": num(d0) }),
            Attenuation::Clamped { kc, kl, kq } => {
                json!({ "kc": num(kc), "kl": num(kl), "kq": num(kq) })
            }
            Attenuation::OpenGl { kc, kl, kq } => {
                json!({ "kc": num(kc), "kl": num(kl), "kq": num(kq), "clamp": false })
            }
        };
        m.insert("attenuation".into(), a);
    }
    Json::Object(m)
}
