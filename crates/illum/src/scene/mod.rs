//! Scenes: the file format of `docs/scene-format.md`, read in three steps — parse (TOML into
//! `raw` types with spans), validate (every value checked, errors with file, line and column),
//! and the checked [`Scene`] that renderers use.

mod auto;
mod builtin;
mod error;
mod keypath;
mod limits;
mod overrides;
pub(crate) mod raw;
mod sweep;
mod validate;
mod write;

pub use auto::{
    frame_model, guess_up, obj_scene_toml, AutoCamera, Axis, Framing, ModelFrame, ObjFrameError,
    ObjModelFrame, UpGuess, UpReason, View,
};
pub use error::{Invalid, Location, SceneError, Snippet, MAX_SHOWN_LINE};
pub use overrides::{
    apply_overrides, key_segment, load_with_overrides, Overridden, Override, SetError,
    MAX_KEY_DEPTH, PHONG_GRID_TOML,
};
pub use sweep::{Sweep, SweepScale};

use crate::camera::Camera;
use crate::geometry::Shape;
use illum_shading::{DepthCue, Fog, Light, Material, Settings, Vec3A};
use std::path::Path;
use std::sync::Arc;

/// How linear colour becomes an 8-bit value.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Encoding {
    /// `byte = round(255 · clamp(I, 0, 1))`, no colour-space chunk: the classic pipeline.
    #[default]
    Linear,
    /// The sRGB transfer function first, and an sRGB chunk in the PNG.
    Srgb,
}

/// The picture's size and what fills it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour of rays that hit nothing.
    pub background: Vec3A,
    /// 8-bit encoding.
    pub encoding: Encoding,
    /// N×N regular sub-pixel samples per pixel (box filter); 1 = the pixel centre.
    pub samples: u32,
}

/// Which visibility strategy finds what each pixel sees.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Backend {
    /// One ray per sample, closest hit.
    #[default]
    Raytrace,
    /// A z-buffer rasterizer for primary visibility (rays still do shadows, reflection and
    /// refraction).
    Raster,
}

impl Backend {
    /// Every backend, in the order the scene format lists them.
    pub const ALL: [Backend; 2] = [Backend::Raytrace, Backend::Raster];

    /// Its name as `render.backend` (and `--backend`) spells it.
    ///
    /// ```
    /// use illum::scene::Backend;
    /// assert_eq!(Backend::ALL.map(Backend::keyword), ["raytrace", "raster"]);
    /// ```
    #[must_use]
    pub const fn keyword(self) -> &'static str {
        match self {
            Backend::Raytrace => "raytrace",
            Backend::Raster => "raster",
        }
    }
}

/// Which triangles the rasterizer drops before drawing (`render.cull`). The ray caster draws
/// every face whatever this says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Cull {
    /// Draw both sides of every triangle.
    #[default]
    None,
    /// Drop triangles whose front (counter-clockwise, the face normal's side) faces away from
    /// the eye, as `glCullFace(GL_BACK)` does.
    Back,
}

/// Where `V` comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ViewerMode {
    /// Back along the ray that reached the point.
    #[default]
    Local,
    /// The constant `eye − look_at`, normalised, everywhere.
    Infinite,
}

/// How a mesh's shading is spread over its faces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// One evaluation per face, at its centroid with the face normal.
    Flat,
    /// Evaluations at the vertices, colours interpolated.
    Gouraud,
    /// Normals interpolated, one evaluation per sample.
    #[default]
    Phong,
}

/// How the depth cue measures distance.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DepthDistance {
    /// `(P − eye)·view_dir`, the depth along the view direction (as OpenGL).
    #[default]
    EyePlane,
    /// `|P − eye|`.
    Radial,
}

/// The default `shading.bailout`: 1/255, POV-Ray's `adc_bailout`. A secondary ray whose
/// accumulated weight (the product of the `k_r`, `k_t` and Fresnel factors along its path,
/// largest channel) is below it adds less than one 8-bit step per unit of the radiance it would
/// bring back, so it is not traced.
pub const DEFAULT_BAILOUT: f32 = 1.0 / 255.0;

/// The `[shading]` table, checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadingSettings {
    /// The model, the global ambient and the specular weight.
    pub settings: Settings,
    /// Where `V` comes from.
    pub viewer: ViewerMode,
    /// Meshes: flat, Gouraud or Phong.
    pub interpolation: Interpolation,
    /// Ray-traced hard shadows.
    pub shadows: bool,
    /// Reflection / refraction recursion limit.
    pub max_depth: u32,
    /// `shading.bailout`: the smallest accumulated weight a secondary ray may have and still
    /// be traced (its largest channel; 0 traces every ray to `max_depth`). Default
    /// [`DEFAULT_BAILOUT`].
    pub bailout: f32,
    /// Weight the ray-traced terms by Schlick's Fresnel for every material (off: `k_r` and
    /// `k_t` mean what the scene says).
    pub fresnel: bool,
    /// `shading.textures`: which texture maps apply (all, none, or one alone).
    pub textures: crate::texture::Selection,
    /// `shading.texture_filter`: how texels are filtered.
    pub texture_filter: crate::texture::Filter,
}

/// What distance fades a point, and towards what.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Atmosphere {
    /// The lecture's depth cue.
    DepthCue(DepthCue, DepthDistance),
    /// OpenGL fog on the eye-plane distance.
    Fog(Fog),
}

/// A named material.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedMaterial {
    /// The name in the file (`[material.NAME]`).
    pub name: String,
    /// The material.
    pub material: Material,
    /// A shading model for this material instead of the scene's (`model` in the table), so one
    /// picture can put Phong and Blinn-Phong side by side.
    pub model: Option<illum_shading::Model>,
    /// Whether the ray-traced terms are weighted by Fresnel (MTL `illum` 5 and 7).
    pub fresnel: bool,
    /// Its texture maps (the table's `map_*`, `bump` and `norm` keys, or the MTL's), shared.
    pub maps: Option<Arc<crate::texture::Maps>>,
}

/// A shape with a material.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// The geometry.
    pub shape: Shape,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A checked scene, ready to render.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// `[image]`.
    pub image: ImageSettings,
    /// `[camera]`.
    pub camera: Camera,
    /// `render.backend`.
    pub backend: Backend,
    /// `render.cull`.
    pub cull: Cull,
    /// `[shading]`.
    pub shading: ShadingSettings,
    /// `[depth_cue]` or `[fog]`, if any.
    pub atmosphere: Option<Atmosphere>,
    /// `[[light]]`.
    pub lights: Vec<Light>,
    /// `[material.*]`, in name order, plus the default material last if an object uses it.
    pub materials: Vec<NamedMaterial>,
    /// `[[object]]`.
    pub objects: Vec<Object>,
    /// `[grading]`: the points of each part for `illum grade --gradescope`.
    pub grading: Grading,
    /// `file:line: message` for what loading skipped and the render cannot show: an MTL's
    /// texture that could not be read (that material renders untextured, as modelling tools
    /// do), a map option not supported. Front ends print them.
    pub warnings: Vec<String>,
}

/// `[grading]`: how many points each part of the equation is worth when `illum grade` writes
/// Gradescope's results (docs/grading.md). Every part is worth 1 unless the scene says
/// otherwise; none changes a pixel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grading {
    /// The camera: rays through the pixel centres, the right way up, the right extent.
    pub camera: f32,
    /// The ambient term.
    pub ambient: f32,
    /// The diffuse term (and `N`, `L`).
    pub diffuse: f32,
    /// The specular term (and `R`, `H`, `V`, `n`).
    pub specular: f32,
    /// Distance attenuation.
    pub attenuation: f32,
    /// The depth cue.
    pub depth_cue: f32,
    /// Shadow rays.
    pub shadows: f32,
    /// Turning values into bytes: clamping, gamma, channel order.
    pub encoding: f32,
}

impl Default for Grading {
    fn default() -> Grading {
        Grading {
            camera: 1.0,
            ambient: 1.0,
            diffuse: 1.0,
            specular: 1.0,
            attenuation: 1.0,
            depth_cue: 1.0,
            shadows: 1.0,
            encoding: 1.0,
        }
    }
}

impl Scene {
    /// Read and check a scene file.
    ///
    /// # Errors
    /// [`SceneError::Io`] if it cannot be read, [`SceneError::Invalid`] with the location of the
    /// first problem otherwise.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        Scene::load_with_limits(path, &crate::Limits::cli())
    }

    /// [`Scene::load`] within `limits` ([`crate::limits`]): the file may have at most
    /// `max_scene_bytes` (the read stops there), and the scene and its meshes must keep within
    /// the rest.
    ///
    /// # Errors
    /// As [`Scene::load`]; a file over the size limit is [`SceneError::Io`] of kind
    /// [`std::io::ErrorKind::FileTooLarge`].
    pub fn load_with_limits(path: &Path, limits: &crate::Limits) -> Result<Scene, SceneError> {
        let text =
            crate::limits::read_scene_text(path, limits).map_err(|cause| SceneError::Io {
                path: path.to_owned(),
                cause,
            })?;
        let base = path.parent().unwrap_or(Path::new("."));
        Scene::from_toml_with_limits(&path.display().to_string(), &text, base, limits)
    }

    /// Parse and check a scene from TOML text; `file` names it in errors.
    ///
    /// ```
    /// let scene = illum::Scene::from_toml("inline.toml", "[image]\nwidth = 64\nheight = 32\n").unwrap();
    /// assert_eq!((scene.image.width, scene.image.height), (64, 32));
    /// let err = illum::Scene::from_toml("inline.toml", "[image]\nwidht = 64\n").unwrap_err();
    /// assert!(err.to_string().starts_with("inline.toml:2:1: unknown key `widht`"));
    /// ```
    ///
    /// # Errors
    /// [`SceneError::Invalid`] with the location of the first problem.
    pub fn from_toml(file: &str, text: &str) -> Result<Scene, SceneError> {
        Scene::from_toml_in(file, text, Path::new("."))
    }

    /// [`Scene::from_toml`] with mesh paths relative to `base` (the scene file's folder).
    ///
    /// # Errors
    /// [`SceneError::Invalid`] with the location of the first problem.
    pub fn from_toml_in(file: &str, text: &str, base: &Path) -> Result<Scene, SceneError> {
        Scene::from_toml_with_limits(file, text, base, &crate::Limits::cli())
    }

    /// [`Scene::from_toml_in`] within `limits` ([`crate::limits`]): the text's size, the image
    /// size, samples, lights, objects, depth, and the triangles and file sizes of its meshes.
    ///
    /// # Errors
    /// [`SceneError::Invalid`] with the location of the first problem, a limit included.
    pub fn from_toml_with_limits(
        file: &str,
        text: &str,
        base: &Path,
        limits: &crate::Limits,
    ) -> Result<Scene, SceneError> {
        limits::check_scene_text(limits, file, text)?;
        let text: Arc<str> = Arc::from(text);
        validate::validate(file, &text, base, limits, None)
    }

    /// [`Scene::from_toml_with_limits`], taking the meshes from `meshes` where they were built
    /// before from the same file, transform and materials (and keeping there those it builds):
    /// a scene validated again and again with other shading — each request of the lab, each
    /// frame of a sweep — reads and builds its meshes once.
    ///
    /// ```
    /// use illum::scene::{MeshCache, Scene};
    /// use illum::Limits;
    /// let text = "[[object]]\nkind = \"mesh\"\npath = \"scenes/models/teapot.obj\"\n";
    /// let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    /// let cache = MeshCache::default();
    /// let a = Scene::from_toml_cached("t.toml", text, &root, &Limits::cli(), &cache).unwrap();
    /// let b = Scene::from_toml_cached("t.toml", text, &root, &Limits::cli(), &cache).unwrap();
    /// let mesh = |s: &Scene| match &s.objects[0].shape {
    ///     illum::geometry::Shape::Mesh(m) => m.clone(),
    ///     _ => unreachable!(),
    /// };
    /// assert!(std::sync::Arc::ptr_eq(&mesh(&a), &mesh(&b)));
    /// ```
    ///
    /// # Errors
    /// As [`Scene::from_toml_with_limits`].
    pub fn from_toml_cached(
        file: &str,
        text: &str,
        base: &Path,
        limits: &crate::Limits,
        meshes: &MeshCache,
    ) -> Result<Scene, SceneError> {
        limits::check_scene_text(limits, file, text)?;
        let text: Arc<str> = Arc::from(text);
        validate::validate(file, &text, base, limits, Some(meshes))
    }

    /// The built-in scene: the lecture's Phong figure (docs/scene-format.md, "The built-in scene").
    #[must_use]
    pub fn phong_grid() -> Scene {
        builtin::phong_grid()
    }

    /// Shade everything with `model`, the scene's and every material's own (what `--model` does).
    ///
    /// # Errors
    /// [`GlShininessError`], naming the material, if `model` is `gl` and a material's exponent
    /// is beyond OpenGL's range [0, [`illum_shading::GL_MAX_EXPONENT`]].
    pub fn set_model(&mut self, model: illum_shading::Model) -> Result<(), GlShininessError> {
        if model == illum_shading::Model::Gl {
            let beyond = self
                .materials
                .iter()
                .find(|m| m.material.n > illum_shading::GL_MAX_EXPONENT);
            if let Some(m) = beyond {
                return Err(GlShininessError {
                    material: m.name.clone(),
                    n: m.material.n,
                });
            }
        }
        self.shading.settings.model = model;
        for m in &mut self.materials {
            m.model = None;
        }
        Ok(())
    }

    /// The material of an object.
    #[must_use]
    pub fn material_of(&self, object: &Object) -> &Material {
        &self.materials[object.material].material
    }

    /// The shading settings for an object: the scene's, with its material's model if it has one.
    #[must_use]
    pub fn settings_of(&self, object: &Object) -> Settings {
        self.settings_for(object.material)
    }

    /// The shading settings for material `index`: the scene's, with the material's own model.
    #[must_use]
    pub fn settings_for(&self, index: usize) -> Settings {
        let mut s = self.shading.settings;
        if let Some(m) = self.materials[index].model {
            s.model = m;
        }
        s
    }
}

/// Meshes already read and built, by what they were built from (see
/// [`Scene::from_toml_cached`]). Shared between threads; it keeps every mesh it is given.
#[derive(Default)]
pub struct MeshCache {
    meshes: std::sync::Mutex<std::collections::HashMap<MeshKey, BuiltMesh>>,
    /// The textures the scene files' materials name, read once (an MTL's are kept with its
    /// mesh): a lab request or a Python `set` does not decode them again.
    pub(crate) textures: std::sync::Mutex<crate::texture::TextureCache>,
}

impl MeshCache {
    fn get(&self, key: &MeshKey) -> Option<BuiltMesh> {
        let m = self.meshes.lock().unwrap_or_else(|e| e.into_inner());
        m.get(key).cloned()
    }

    fn put(&self, key: MeshKey, mesh: BuiltMesh) {
        let mut m = self.meshes.lock().unwrap_or_else(|e| e.into_inner());
        m.insert(key, mesh);
    }

    /// Keep only the meshes `scene` uses: a cache that follows one scene through change after
    /// change (a transform set again and again) stays the size of that scene's meshes.
    ///
    /// ```
    /// use illum::scene::{MeshCache, Scene};
    /// use illum::Limits;
    /// let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    /// let at = |x: f32| {
    ///     format!("[[object]]\nkind = \"mesh\"\npath = \"scenes/models/teapot.obj\"\ntransform = {{ translate = [{x}, 0, 0] }}\n")
    /// };
    /// let cache = MeshCache::default();
    /// for x in 0..3 {
    ///     let s = Scene::from_toml_cached("t.toml", &at(x as f32), &root, &Limits::cli(), &cache).unwrap();
    ///     cache.keep_only(&s);
    ///     assert_eq!(cache.len(), 1);
    /// }
    /// ```
    pub fn keep_only(&self, scene: &Scene) {
        let used: Vec<*const crate::geometry::Mesh> = scene
            .objects
            .iter()
            .filter_map(|o| match &o.shape {
                Shape::Mesh(m) => Some(Arc::as_ptr(m)),
                _ => None,
            })
            .collect();
        let mut m = self.meshes.lock().unwrap_or_else(|e| e.into_inner());
        m.retain(|_, b| used.contains(&Arc::as_ptr(&b.mesh)));
        let textures: Vec<*const crate::texture::Texture> = scene
            .materials
            .iter()
            .flat_map(|m| m.maps.iter().flat_map(|maps| maps.iter()))
            .map(|(_, map)| Arc::as_ptr(&map.texture))
            .collect();
        let mut t = self.textures.lock().unwrap_or_else(|e| e.into_inner());
        t.retain(|x| textures.contains(&std::ptr::from_ref(x)));
    }

    /// How many meshes the cache keeps.
    #[must_use]
    pub fn len(&self) -> usize {
        self.meshes.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    /// Whether the cache keeps no mesh.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What a mesh object is built from: the file, the transform (as bits), and how its faces
/// take materials (the object's `material`, and where the MTL materials start).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
struct MeshKey {
    path: std::path::PathBuf,
    transform: [u32; 9],
    overrides: bool,
    material: usize,
    first_mtl: usize,
}

impl MeshKey {
    fn new(
        path: &Path,
        t: &crate::geometry::Transform,
        overrides: bool,
        material: usize,
        first_mtl: usize,
    ) -> MeshKey {
        let [a, b, c] = [t.scale, t.rotate, t.translate].map(|v| v.to_array().map(f32::to_bits));
        MeshKey {
            path: path.to_owned(),
            transform: [a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]],
            overrides,
            material,
            first_mtl,
        }
    }
}

/// A built mesh and its MTL materials (before any patch of the scene's).
#[derive(Clone)]
struct BuiltMesh {
    mesh: Arc<crate::geometry::Mesh>,
    mtl: Vec<(String, crate::mesh::MtlShading)>,
    /// Each MTL material's maps (as `mtl`), read relative to its MTL file.
    mtl_maps: Vec<Option<Arc<crate::texture::Maps>>>,
    /// The OBJ's and its textures' warnings.
    warnings: Vec<String>,
}

/// A material's exponent is beyond what the `gl` model takes ([`Scene::set_model`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error, miette::Diagnostic)]
#[error(
    "material `{material}` has n = {n}: the gl model takes shininess in [0, {}]",
    illum_shading::GL_MAX_EXPONENT
)]
pub struct GlShininessError {
    /// The material's name.
    pub material: String,
    /// Its exponent.
    pub n: f32,
}
