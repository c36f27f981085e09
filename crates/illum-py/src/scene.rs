//! `illum.Scene` and `illum.Mesh`.
//!
//! A `Scene` is what the command line has of a scene: the file's text, its name for messages
//! and the folder its meshes are found in, and the checked [`illum::Scene`] made from them.
//! `set` overrides the text with [`load_with_overrides`] — the function behind `--set` — so a
//! value set from Python meets the file's checks and gets the CLI's message. Meshes made from
//! NumPy arrays are kept beside the text (they have no text) and added to the checked scene
//! each time it is made.

use crate::errors::scene_error;
use illum::geometry::{Face, Mesh, Shape, Transform};
use illum::scene::{
    apply_overrides, load_with_overrides, MeshCache, NamedMaterial, Object, Override,
    PHONG_GRID_TOML,
};
use illum::Limits;
use illum_shading::{Material, Vec3A};
use numpy::{AllowTypeChange, PyArrayLike2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The name the built-in scene has in messages, as on the command line.
const BUILTIN_LABEL: &str = "scenes/phong-grid.toml (the built-in scene)";

/// The name of the material an array mesh without one gets, as an object without one does.
const DEFAULT_MATERIAL: &str = "default";

/// A triangle mesh from NumPy arrays, to add to a scene: ``scene.add(mesh, material="name")``.
///
/// ``positions`` is V×3 (world space), ``faces`` F×3 indices into it (counter-clockwise is the
/// front), ``normals`` None (angle-weighted vertex normals are computed, as for an OBJ file
/// without ``vn``) or V×3, one per position. The mesh is shaded as a scene's meshes are, with
/// ``shading.interpolation``.
///
/// >>> tetra = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
/// ...              [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
/// >>> len(tetra)
/// 4
#[pyclass(name = "Mesh", module = "illum", frozen)]
pub(crate) struct PyMesh {
    positions: Vec<Vec3A>,
    normals: Option<Vec<Vec3A>>,
    faces: Vec<[u32; 3]>,
}

#[pymethods]
impl PyMesh {
    /// Check the arrays and keep them (see the class).
    #[new]
    #[pyo3(signature = (positions, faces, normals = None))]
    fn new(
        positions: PyArrayLike2<'_, f32, AllowTypeChange>,
        faces: PyArrayLike2<'_, i64, AllowTypeChange>,
        normals: Option<PyArrayLike2<'_, f32, AllowTypeChange>>,
    ) -> PyResult<PyMesh> {
        let positions = vectors("positions", &positions)?;
        let limits = Limits::cli();
        if faces.shape()[1] != 3 {
            return Err(PyValueError::new_err(format!(
                "faces has shape {:?}: expected F×3 vertex indices (triangles)",
                faces.shape()
            )));
        }
        let f = faces.as_array();
        if f.nrows() == 0 {
            return Err(PyValueError::new_err(
                "faces is empty: expected a mesh with at least one triangle",
            ));
        }
        if f.nrows() > limits.max_triangles {
            return Err(PyValueError::new_err(format!(
                "faces has {} triangles: expected at most {} (the {} limit)",
                f.nrows(),
                limits.max_triangles,
                limits.name
            )));
        }
        let mut out = Vec::with_capacity(f.nrows());
        for (i, row) in f.rows().into_iter().enumerate() {
            let mut t = [0u32; 3];
            for (k, &v) in row.iter().enumerate() {
                if v < 0 || v as u64 >= positions.len() as u64 {
                    return Err(PyValueError::new_err(format!(
                        "faces[{i}][{k}] is {v}: expected an index of positions, 0 to {}",
                        positions.len().saturating_sub(1)
                    )));
                }
                t[k] = v as u32;
            }
            out.push(t);
        }
        let normals = match normals {
            Some(n) => {
                let n = vectors("normals", &n)?;
                if n.len() != positions.len() {
                    return Err(PyValueError::new_err(format!(
                        "normals has {} rows and positions {}: expected one normal per position",
                        n.len(),
                        positions.len()
                    )));
                }
                Some(n)
            }
            None => None,
        };
        Ok(PyMesh {
            positions,
            normals,
            faces: out,
        })
    }

    /// The number of triangles.
    fn __len__(&self) -> usize {
        self.faces.len()
    }

    /// ``illum.Mesh(V positions, F triangles, … normals)``.
    fn __repr__(&self) -> String {
        format!(
            "illum.Mesh({} positions, {} triangles, {} normals)",
            self.positions.len(),
            self.faces.len(),
            if self.normals.is_some() {
                "given"
            } else {
                "computed"
            }
        )
    }
}

impl PyMesh {
    /// The mesh ready to render, its triangles all of material `material`.
    fn build(&self, material: u32) -> Mesh {
        let faces: Vec<Face> = self
            .faces
            .iter()
            .map(|&v| Face {
                v,
                n: self.normals.as_ref().map(|_| v),
                material,
            })
            .collect();
        Mesh::new(
            &self.positions,
            self.normals.as_deref().unwrap_or(&[]),
            &faces,
            &Transform::default(),
            "(a mesh from arrays)".to_owned(),
        )
    }
}

/// Rows of an N×3 array as vectors, every value finite.
fn vectors(name: &str, a: &PyArrayLike2<'_, f32, AllowTypeChange>) -> PyResult<Vec<Vec3A>> {
    if a.shape()[1] != 3 {
        return Err(PyValueError::new_err(format!(
            "{name} has shape {:?}: expected N×3",
            a.shape()
        )));
    }
    let a = a.as_array();
    let mut out = Vec::with_capacity(a.nrows());
    for (i, row) in a.rows().into_iter().enumerate() {
        let v = Vec3A::new(row[0], row[1], row[2]);
        if !v.is_finite() {
            return Err(PyValueError::new_err(format!(
                "{name}[{i}] is [{}, {}, {}]: expected finite numbers",
                row[0], row[1], row[2]
            )));
        }
        out.push(v);
    }
    Ok(out)
}

/// A mesh from arrays in a scene, with the material it was added with.
#[derive(Clone)]
struct ArrayObject {
    material: Option<String>,
    /// The mesh as last built, and the material index its triangles carry.
    built: Arc<Mesh>,
    index: u32,
}

/// A scene, as ``illum render`` reads it: a scene file's text and the checked scene made from
/// it, plus the meshes added from arrays.
///
/// Make one with ``Scene.load(path)``, ``Scene.from_toml(text)`` or ``Scene.phong_grid()``;
/// change it with ``set`` (the keys and checks of ``--set``); render it with
/// ``illum.render``. Every error is a ``SceneError`` with the CLI's ``file:line:col`` message.
#[pyclass(name = "Scene", module = "illum")]
pub(crate) struct PyScene {
    /// The name in messages.
    file: String,
    /// The scene file's text (after the overrides set so far).
    text: String,
    /// The folder mesh paths are relative to.
    base: PathBuf,
    arrays: Vec<ArrayObject>,
    /// The meshes of the text, built once for every `set`: shared by copies, it keeps those
    /// of the scene last set (a copy set to other geometry builds its own again once).
    meshes: Arc<MeshCache>,
    /// The checked scene, with the array meshes last among its objects.
    pub(crate) scene: illum::Scene,
}

impl PyScene {
    fn from_parts(py: Python<'_>, file: String, text: String, base: PathBuf) -> PyResult<PyScene> {
        let meshes = Arc::new(MeshCache::default());
        let scene = py
            .detach(|| illum::Scene::from_toml_cached(&file, &text, &base, &Limits::cli(), &meshes))
            .map_err(|e| scene_error(py, &e))?;
        Ok(PyScene {
            file,
            text,
            base,
            arrays: Vec::new(),
            meshes,
            scene,
        })
    }

    /// Add the array meshes to `scene` (just checked from the text), building again those
    /// whose material's index changed.
    fn add_arrays(scene: &mut illum::Scene, arrays: &mut [ArrayObject]) -> PyResult<()> {
        for a in arrays {
            let index = material_index(scene, a.material.as_deref())?;
            if index != a.index {
                let mut mesh = (*a.built).clone();
                for t in &mut mesh.triangles {
                    t.material = index;
                }
                a.built = Arc::new(mesh);
                a.index = index;
            }
            scene.objects.push(Object {
                shape: Shape::Mesh(Arc::clone(&a.built)),
                material: index as usize,
            });
        }
        Ok(())
    }

    /// The scene with `overrides` applied to the text, checked as `--set` checks it, the array
    /// meshes added; and the new text. The meshes of the text come from the scene's
    /// [`MeshCache`] where they were built before.
    ///
    /// Rebuilding an array mesh for a new material index is kept even if a later one fails:
    /// each remembers the index it was built for.
    fn overridden(
        &mut self,
        py: Python<'_>,
        overrides: &[Override],
    ) -> PyResult<(illum::Scene, String)> {
        let (file, text, base, meshes) = (&self.file, &self.text, &self.base, &*self.meshes);
        let checked = py.detach(|| {
            let new_text = apply_overrides(file, text, overrides)?;
            match illum::Scene::from_toml_cached(file, &new_text, base, &Limits::cli(), meshes) {
                Ok(scene) => {
                    // Meshes of earlier texts go: a loop setting a transform again and again
                    // keeps one mesh, not one for every value it took.
                    meshes.keep_only(&scene);
                    Ok((scene, new_text))
                }
                // `load_with_overrides` names the override to blame, as the CLI does.
                Err(e) => Err(load_with_overrides(file, text, base, overrides)
                    .err()
                    .unwrap_or(e)),
            }
        });
        let (mut scene, new_text) = checked.map_err(|e| scene_error(py, &e))?;
        PyScene::add_arrays(&mut scene, &mut self.arrays)?;
        Ok((scene, new_text))
    }

    /// Copy for a scene that then changes on its own.
    pub(crate) fn duplicate(&self) -> PyScene {
        PyScene {
            file: self.file.clone(),
            text: self.text.clone(),
            base: self.base.clone(),
            arrays: self.arrays.to_vec(),
            meshes: Arc::clone(&self.meshes),
            scene: self.scene.clone(),
        }
    }
}

/// The index of material `name` in `scene` (`None`: the default material, added if the scene
/// has none yet).
fn material_index(scene: &mut illum::Scene, name: Option<&str>) -> PyResult<u32> {
    let wanted = name.unwrap_or(DEFAULT_MATERIAL);
    let user_names = || -> Vec<&str> {
        scene
            .materials
            .iter()
            .map(|m| m.name.as_str())
            .filter(|n| !n.contains('#') && *n != DEFAULT_MATERIAL)
            .collect()
    };
    if let Some(i) = scene.materials.iter().position(|m| m.name == wanted) {
        return Ok(i as u32);
    }
    if name.is_some() {
        let known = user_names();
        return Err(PyValueError::new_err(format!(
            "material = \"{wanted}\", which no [material.*] table defines{}",
            if known.is_empty() {
                String::new()
            } else {
                format!(" (defined: {})", known.join(", "))
            }
        )));
    }
    scene.materials.push(NamedMaterial {
        name: DEFAULT_MATERIAL.to_owned(),
        material: Material::default(),
        model: None,
        fresnel: false,
        maps: None,
    });
    Ok((scene.materials.len() - 1) as u32)
}

/// A Python value as a TOML value: numbers, booleans, strings, lists and tuples (arrays),
/// dicts (tables), and anything with `tolist()` (NumPy arrays and scalars).
fn toml_value(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(list) = v.cast::<PyList>() {
        return list
            .iter()
            .map(|x| toml_value(&x))
            .collect::<PyResult<_>>()
            .map(toml::Value::Array);
    }
    if let Ok(t) = v.cast::<PyTuple>() {
        return t
            .iter()
            .map(|x| toml_value(&x))
            .collect::<PyResult<_>>()
            .map(toml::Value::Array);
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, x) in d.iter() {
            let k: String = k
                .extract()
                .map_err(|_| PyTypeError::new_err("a table's keys must be strings"))?;
            table.insert(k, toml_value(&x)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return toml_value(&plain);
        }
    }
    Err(PyTypeError::new_err(format!(
        "cannot set a value of type {}: expected a number, a bool, a string, a list or a dict",
        v.get_type().name()?
    )))
}

/// The overrides `set` takes: `("KEY=VALUE",)` as on the command line, or a key and a value.
fn overrides_of(key: &str, value: Option<&Bound<'_, PyAny>>, py: Python<'_>) -> PyResult<Override> {
    match value {
        None => Override::parse(key).map_err(|e| scene_error(py, &e)),
        Some(v) => Override::new(key, toml_value(v)?).map_err(|e| scene_error(py, &e)),
    }
}

#[pymethods]
impl PyScene {
    /// Read and check the scene file at ``path`` (TOML; meshes relative to its folder).
    ///
    /// Raises ``FileNotFoundError``/``OSError`` if it cannot be read, ``SceneError`` at the
    /// first problem in it.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<PyScene> {
        let limits = Limits::cli();
        let text = illum::limits::read_scene_text(&path, &limits).map_err(|cause| {
            scene_error(
                py,
                &illum::SceneError::Io {
                    path: path.clone(),
                    cause,
                },
            )
        })?;
        let base = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."))
            .to_owned();
        PyScene::from_parts(py, path.display().to_string(), text, base)
    }

    /// Check a scene from TOML text; ``name`` names it in messages, ``base`` is the folder its
    /// mesh paths are relative to (default: the working directory).
    ///
    /// >>> Scene.from_toml("[image]\nwidth = 64\nheight = 32\n").width
    /// 64
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>", base = None))]
    fn from_toml(
        py: Python<'_>,
        text: String,
        name: &str,
        base: Option<PathBuf>,
    ) -> PyResult<PyScene> {
        PyScene::from_parts(
            py,
            name.to_owned(),
            text,
            base.unwrap_or_else(|| PathBuf::from(".")),
        )
    }

    /// The built-in scene: the lecture's Phong figure, 960×540 — ``illum render`` with no
    /// arguments. ``I_a = I_p = 1``, ``k_a = 0.1``, ``k_d = 0.45``; left to right ``n = 3, 5,
    /// 10, 27, 200``, top to bottom ``k_s = 0.1, 0.25, 0.5`` (materials ``ks0_n0`` …
    /// ``ks2_n4``). Its text is ``scenes/phong-grid.toml``.
    #[staticmethod]
    fn phong_grid() -> PyScene {
        PyScene {
            file: BUILTIN_LABEL.to_owned(),
            text: PHONG_GRID_TOML.to_owned(),
            base: PathBuf::from("."),
            arrays: Vec::new(),
            meshes: Arc::default(),
            scene: illum::Scene::phong_grid(),
        }
    }

    /// Set the value at dotted key ``key`` — ``scene.set("material.white.n", 27)``, or
    /// ``scene.set("light.0.position=[0, 20, 40]")`` as on the command line — with the checks
    /// and messages of ``illum render --set``: the whole scene is checked again, and a value
    /// the file could not have raises ``SceneError`` (the scene is then unchanged).
    ///
    /// Keys are the file's keys joined by dots: ``shading.model``, ``light.0.position`` (an
    /// index into ``[[light]]``), ``camera.eye.1`` (one element of an array). Values are
    /// numbers, bools, strings, lists and dicts (TOML tables), or NumPy values.
    #[pyo3(signature = (key, value = None))]
    fn set(&mut self, py: Python<'_>, key: &str, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let o = overrides_of(key, value, py)?;
        let (scene, text) = self.overridden(py, std::slice::from_ref(&o))?;
        self.text = text;
        self.scene = scene;
        Ok(())
    }

    /// A new scene: this one with every ``(key, value)`` of ``sets`` set in order, checked as
    /// ``set`` checks them, the meshes taken from those already built. What the lab's
    /// controls re-shade with.
    fn _shaded(&self, py: Python<'_>, sets: Vec<(String, Bound<'_, PyAny>)>) -> PyResult<PyScene> {
        let overrides = sets
            .iter()
            .map(|(k, v)| overrides_of(k, Some(v), py))
            .collect::<PyResult<Vec<_>>>()?;
        let mut out = self.duplicate();
        let (scene, text) = out.overridden(py, &overrides)?;
        out.text = text;
        out.scene = scene;
        Ok(out)
    }

    /// Add ``mesh`` (an ``illum.Mesh``) as an object of material ``material`` (the name of a
    /// ``[material.NAME]`` table; None: the default material, as for an object without one).
    /// Meshes from arrays are kept through ``set`` but are not part of ``to_toml()``.
    #[pyo3(signature = (mesh, material = None))]
    fn add(
        &mut self,
        py: Python<'_>,
        mesh: &Bound<'_, PyMesh>,
        material: Option<String>,
    ) -> PyResult<()> {
        let limits = Limits::cli();
        if self.scene.objects.len() >= limits.max_objects {
            return Err(PyValueError::new_err(format!(
                "the scene has {} objects: expected at most {} (the {} limit)",
                self.scene.objects.len(),
                limits.max_objects,
                limits.name
            )));
        }
        let mut scene = self.scene.clone();
        let index = material_index(&mut scene, material.as_deref())?;
        let m = mesh.get();
        let built = Arc::new(py.detach(|| m.build(index)));
        scene.objects.push(Object {
            shape: Shape::Mesh(Arc::clone(&built)),
            material: index as usize,
        });
        self.arrays.push(ArrayObject {
            material,
            built,
            index,
        });
        self.scene = scene;
        Ok(())
    }

    /// The scene file's text, with every ``set`` applied (then written back from the parsed
    /// table, so comments are gone): what ``illum render --dump-scene`` writes.
    fn to_toml(&self) -> String {
        self.text.clone()
    }

    /// An independent copy (meshes are shared, not copied: they do not change).
    fn copy(&self) -> PyScene {
        self.duplicate()
    }

    /// ``copy.copy(scene)``: ``scene.copy()``.
    fn __copy__(&self) -> PyScene {
        self.duplicate()
    }

    /// ``copy.deepcopy(scene)``: ``scene.copy()``.
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyScene {
        self.duplicate()
    }

    /// The scene's name in messages: its path, or the name given to ``from_toml``.
    #[getter]
    fn name(&self) -> &str {
        &self.file
    }

    /// ``image.width``, in pixels.
    #[getter]
    fn width(&self) -> u32 {
        self.scene.image.width
    }

    /// ``image.height``, in pixels.
    #[getter]
    fn height(&self) -> u32 {
        self.scene.image.height
    }

    /// ``image.samples``: N×N sub-pixel samples a pixel.
    #[getter]
    fn samples(&self) -> u32 {
        self.scene.image.samples
    }

    /// ``image.encoding``: "linear" or "srgb", how the image becomes 8-bit.
    #[getter]
    fn encoding(&self) -> &'static str {
        encoding_name(self.scene.image.encoding)
    }

    /// The names of the scene's materials, in the order objects index them (``[material.*]``
    /// in name order, then "default" if an object uses it, then those of meshes' MTL files).
    #[getter]
    fn materials(&self) -> Vec<String> {
        self.scene
            .materials
            .iter()
            .map(|m| m.name.clone())
            .collect()
    }

    /// What the lab's controls start from: the shading, lights and materials in scene-file
    /// words.
    fn _controls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.scene;
        let d = PyDict::new(py);
        let rgb = |v: Vec3A| [v.x, v.y, v.z];
        d.set_item("model", s.shading.settings.model.name())?;
        d.set_item("ambient", rgb(s.shading.settings.ambient))?;
        d.set_item(
            "viewer",
            match s.shading.viewer {
                illum::scene::ViewerMode::Local => "local",
                illum::scene::ViewerMode::Infinite => "infinite",
            },
        )?;
        let lights = PyList::empty(py);
        for l in &s.lights {
            let ld = PyDict::new(py);
            match l.kind {
                illum_shading::LightKind::Point { position }
                | illum_shading::LightKind::Spot { position, .. } => {
                    ld.set_item("position", rgb(position))?;
                }
                illum_shading::LightKind::Directional { direction }
                | illum_shading::LightKind::DirectionalSpot { direction, .. } => {
                    ld.set_item("direction", rgb(direction))?;
                }
            }
            ld.set_item("intensity", rgb(l.diffuse))?;
            lights.append(ld)?;
        }
        d.set_item("lights", lights)?;
        let materials = PyDict::new(py);
        for m in &s.materials {
            if m.name.contains('#') || m.name == DEFAULT_MATERIAL {
                continue;
            }
            let md = PyDict::new(py);
            let k = &m.material;
            md.set_item("ka", k.k_a.x)?;
            md.set_item("kd", k.k_d.x)?;
            md.set_item("ks", k.k_s.x)?;
            md.set_item("n", k.n)?;
            md.set_item("color", rgb(k.o_d))?;
            md.set_item("specular_color", rgb(k.o_s))?;
            materials.set_item(&m.name, md)?;
        }
        d.set_item("materials", materials)?;
        Ok(d)
    }

    /// ``illum.Scene("name": W×H, … lights, … objects, … materials)``.
    fn __repr__(&self) -> String {
        let s = &self.scene;
        format!(
            "illum.Scene({:?}: {}×{}, {} lights, {} objects, {} materials)",
            self.file,
            s.image.width,
            s.image.height,
            s.lights.len(),
            s.objects.len(),
            s.materials.len()
        )
    }
}

/// `linear` or `srgb`.
pub(crate) fn encoding_name(e: illum::Encoding) -> &'static str {
    match e {
        illum::Encoding::Linear => "linear",
        illum::Encoding::Srgb => "srgb",
    }
}
