//! Rendering, passes, "explain this pixel", re-shading and the hand-over of films to NumPy.
//!
//! A film ([`illum::Film`]) is a `Vec<Vec3A>`: 16 bytes a pixel, x y z and a padding lane.
//! NumPy gets it without a copy, as an H×W×3 `float32` view whose pixel stride is 16 bytes,
//! owned by a [`FilmBuffer`] that keeps the memory alive.

use crate::scene::PyScene;
use crate::watch::{run_cancellable, Cancelled};
use illum::film::{encode_channel, encode_rgb8, Compression};
use illum::render::KeptHits;
use illum::scene::Backend;
use illum::teach::passes::{render_passes, Pass};
use illum::{Encoding, Film, Limits};
use illum_shading::Vec3A;
use numpy::ndarray::{ArrayView3, ShapeBuilder};
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyTuple};
use std::sync::Arc;

/// The pixels of a film, owned for the NumPy arrays that view them (their base object).
#[pyclass(module = "illum._illum", frozen)]
pub(crate) struct FilmBuffer {
    width: usize,
    height: usize,
    pixels: Vec<Vec3A>,
}

/// `film` as an H×W×3 `float32` NumPy array over its own memory (no copy).
fn film_array(py: Python<'_>, film: Film) -> PyResult<Bound<'_, PyArray3<f32>>> {
    let (w, h) = (film.width as usize, film.height as usize);
    let owner = Bound::new(
        py,
        FilmBuffer {
            width: w,
            height: h,
            pixels: film.pixels,
        },
    )?;
    let buffer = owner.get();
    let floats = std::mem::size_of::<Vec3A>() / std::mem::size_of::<f32>();
    // SAFETY: a Vec3A is 16 bytes, 16-aligned, x y z the first three f32 (glam's layout,
    // `#[repr(C)]` or an `__m128` whose lanes are x y z w in memory order). The view covers
    // h·w pixels of `floats` f32 each, three of them read, all inside the Vec (or none, for an
    // empty film, where the dangling pointer is never read).
    let view = unsafe {
        ArrayView3::from_shape_ptr(
            (buffer.height, buffer.width, 3).strides((buffer.width * floats, floats, 1)),
            buffer.pixels.as_ptr().cast::<f32>(),
        )
    };
    // SAFETY: `owner` becomes the array's base object, so the Vec lives as long as the array;
    // the buffer is frozen: the Vec is never changed or reallocated after this.
    Ok(unsafe { PyArray3::borrow_from_array(&view, owner.into_any()) })
}

/// `linear`/`srgb` → the encoding.
fn encoding_of(name: &str) -> PyResult<Encoding> {
    match name {
        "linear" => Ok(Encoding::Linear),
        "srgb" => Ok(Encoding::Srgb),
        other => Err(PyValueError::new_err(format!(
            "encoding = {other:?}: expected \"linear\" or \"srgb\""
        ))),
    }
}

/// The scene with the options of a render applied, as `illum render --width … --backend …`
/// applies its own; each checked against the scene format's range.
fn with_options(
    scene: &illum::Scene,
    width: Option<i64>,
    height: Option<i64>,
    samples: Option<i64>,
    backend: Option<&str>,
) -> PyResult<illum::Scene> {
    let limits = Limits::cli();
    let mut s = scene.clone();
    let side = |name: &str, v: i64| -> PyResult<u32> {
        if (1..=i64::from(limits.max_image_side)).contains(&v) {
            Ok(v as u32)
        } else {
            Err(PyValueError::new_err(format!(
                "{name} = {v}: expected 1 to {} pixels",
                limits.max_image_side
            )))
        }
    };
    if let Some(w) = width {
        s.image.width = side("width", w)?;
    }
    if let Some(h) = height {
        s.image.height = side("height", h)?;
    }
    if let Some(n) = samples {
        if !(1..=i64::from(limits.max_samples)).contains(&n) {
            return Err(PyValueError::new_err(format!(
                "samples = {n}: expected 1 to {} (N×N samples a pixel)",
                limits.max_samples
            )));
        }
        s.image.samples = n as u32;
    }
    if let Some(b) = backend {
        s.backend = Backend::ALL
            .into_iter()
            .find(|k| k.keyword() == b)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "backend = {b:?}: expected \"raytrace\" or \"raster\""
                ))
            })?;
    }
    Ok(s)
}

/// The passes named, as `--passes` reads them.
fn passes_of(names: &[String]) -> PyResult<Vec<Pass>> {
    names
        .iter()
        .map(|n| {
            Pass::from_name(n.trim()).ok_or_else(|| {
                let all: Vec<&str> = Pass::ALL.iter().map(|p| p.name()).collect();
                PyValueError::new_err(format!(
                    "no pass is called `{n}`: expected some of {}",
                    all.join(", ")
                ))
            })
        })
        .collect()
}

/// Render `scene`: the film, or the beauty and the passes when some are named.
#[pyfunction]
#[pyo3(signature = (scene, width = None, height = None, samples = None, backend = None, passes = Vec::new(), threads = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn render<'py>(
    py: Python<'py>,
    scene: PyRef<'_, PyScene>,
    width: Option<i64>,
    height: Option<i64>,
    samples: Option<i64>,
    backend: Option<&str>,
    passes: Vec<String>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = with_options(&scene.scene, width, height, samples, backend)?;
    drop(scene);
    let pool = crate::pools::pool(threads)?;
    let rows = s.image.height;
    if passes.is_empty() {
        let film = run_cancellable(py, pool.as_deref(), rows, move |options| {
            Ok(illum::render_with(&s, options)?)
        })?;
        return Ok(film_array(py, film)?.into_any());
    }
    let wanted = passes_of(&passes)?;
    let out = run_cancellable(py, pool.as_deref(), rows, move |options| {
        render_passes(&s, &wanted, options).map_err(Cancelled::from)
    })?;
    let dict = PyDict::new(py);
    for (pass, film) in out.passes {
        dict.set_item(pass.name(), film_array(py, film)?)?;
    }
    let beauty = film_array(py, out.beauty)?;
    Ok(PyTuple::new(py, [beauty.into_any(), dict.into_any()])?.into_any())
}

/// [`render`] without passes, timed for `tools/bench/python_bench.py`: the film, the seconds
/// the library's render took, called as a Rust program calls it ([`illum::render()`] on this
/// thread, which waits for the pool; no watcher, no Ctrl-C), and the seconds the hand-over to
/// NumPy took.
#[pyfunction]
#[pyo3(signature = (scene, width = None, height = None, threads = None))]
pub(crate) fn render_timed<'py>(
    py: Python<'py>,
    scene: PyRef<'_, PyScene>,
    width: Option<i64>,
    height: Option<i64>,
    threads: Option<usize>,
) -> PyResult<(Bound<'py, PyArray3<f32>>, f64, f64)> {
    let s = with_options(&scene.scene, width, height, None, None)?;
    drop(scene);
    let pool = crate::pools::pool(threads)?;
    // As a Rust program calls the library: on this thread, waiting for the pool.
    let (film, rendered) = py.detach(|| {
        crate::pools::install(pool.as_deref(), || {
            let start = std::time::Instant::now();
            let film = illum::render(&s);
            (film, start.elapsed().as_secs_f64())
        })
    });
    let start = std::time::Instant::now();
    let array = film_array(py, film)?;
    Ok((array, rendered, start.elapsed().as_secs_f64()))
}

/// The names of the passes, in order.
#[pyfunction]
pub(crate) fn pass_names() -> Vec<&'static str> {
    Pass::ALL.iter().map(|p| p.name()).collect()
}

/// `illum explain --json`'s object for pixel (x, y), as JSON text.
#[pyfunction]
#[pyo3(signature = (scene, x, y, width = None, height = None))]
pub(crate) fn explain(
    py: Python<'_>,
    scene: PyRef<'_, PyScene>,
    x: i64,
    y: i64,
    width: Option<i64>,
    height: Option<i64>,
) -> PyResult<(String, String)> {
    let s = with_options(&scene.scene, width, height, None, None)?;
    drop(scene);
    let (w, h) = (s.image.width, s.image.height);
    if x < 0 || y < 0 || x >= i64::from(w) || y >= i64::from(h) {
        return Err(PyValueError::new_err(format!(
            "pixel ({x}, {y}) is outside the {w}×{h} image"
        )));
    }
    let e = py.detach(|| illum::explain::explain(&s, x as u32, y as u32));
    let json = serde_json::to_string(&e)
        .map_err(|err| PyValueError::new_err(format!("cannot write JSON: {err}")))?;
    Ok((json, e.to_text()))
}

/// `image` (H×W×3, any strides) to 8-bit RGB as the PNG has it: `round(255·clamp(I, 0, 1))`,
/// after the sRGB curve for `srgb` (`illum::film::encode_channel`).
#[pyfunction]
pub(crate) fn to_rgb8<'py>(
    py: Python<'py>,
    image: PyReadonlyArray3<'py, f32>,
    encoding: &str,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    let encoding = encoding_of(encoding)?;
    let shape = image.shape().to_vec();
    if shape[2] != 3 {
        return Err(PyValueError::new_err(format!(
            "image has shape {shape:?}: expected H×W×3"
        )));
    }
    let view = image.as_array();
    let bytes = py.detach(|| {
        let mut out = Vec::with_capacity(view.len());
        match view.as_slice() {
            Some(s) => out.extend(s.iter().map(|&c| encode_channel(c, encoding))),
            None => out.extend(view.iter().map(|&c| encode_channel(c, encoding))),
        }
        out
    });
    PyArray1::from_vec(py, bytes).reshape([shape[0], shape[1], 3])
}

/// The PNG of 8-bit RGB `rgb` (H×W×3), as `illum render` writes it (fast compression; an sRGB
/// chunk for `srgb`).
#[pyfunction]
pub(crate) fn encode_png<'py>(
    py: Python<'py>,
    rgb: PyReadonlyArray3<'py, u8>,
    encoding: &str,
) -> PyResult<Bound<'py, PyBytes>> {
    let encoding = encoding_of(encoding)?;
    let shape = rgb.shape().to_vec();
    if shape[2] != 3 || shape[0] == 0 || shape[1] == 0 {
        return Err(PyValueError::new_err(format!(
            "image has shape {shape:?}: expected H×W×3 with H, W ≥ 1"
        )));
    }
    let (h, w) = (u32::try_from(shape[0]), u32::try_from(shape[1]));
    let (Ok(h), Ok(w)) = (h, w) else {
        return Err(PyValueError::new_err("image is too large for a PNG"));
    };
    let view = rgb.as_array();
    let owned;
    let data = match view.as_slice() {
        Some(s) => s,
        None => {
            owned = view.iter().copied().collect::<Vec<u8>>();
            &owned
        }
    };
    let png = py
        .detach(|| encode_rgb8(w, h, data, encoding, Compression::Fast))
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(PyBytes::new(py, &png))
}

/// What every camera sample of a scene hits, kept to shade it again (``illum::render::KeptHits``);
/// ``illum.KeptHits`` wraps it.
#[pyclass(name = "KeptHits", module = "illum", frozen)]
pub(crate) struct PyKeptHits {
    kept: Arc<KeptHits>,
    threads: Option<usize>,
    rows: u32,
}

#[pymethods]
impl PyKeptHits {
    /// Find what every camera sample of ``scene`` hits, with ``threads`` workers.
    #[new]
    #[pyo3(signature = (scene, *, threads = None))]
    fn new(py: Python<'_>, scene: PyRef<'_, PyScene>, threads: Option<usize>) -> PyResult<Self> {
        let s = scene.scene.clone();
        drop(scene);
        let pool = crate::pools::pool(threads)?;
        let rows = s.image.height;
        let kept = run_cancellable(py, pool.as_deref(), rows, move |options| {
            Ok(KeptHits::find(&s, options)?)
        })?;
        Ok(PyKeptHits {
            kept: Arc::new(kept),
            threads,
            rows,
        })
    }

    /// Whether the hits can be shaded under `scene`.
    fn fits(&self, scene: PyRef<'_, PyScene>) -> bool {
        self.kept.fits(&scene.scene)
    }

    /// Shade the kept hits under `scene`.
    fn shade<'py>(
        &self,
        py: Python<'py>,
        scene: PyRef<'_, PyScene>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        if !self.kept.fits(&scene.scene) {
            let s = &scene.scene;
            return Err(PyValueError::new_err(format!(
                "the hits were found in another scene or image size: {}×{} with {} samples and {} \
                 objects do not fit them; find them again with illum.KeptHits(scene)",
                s.image.width,
                s.image.height,
                s.image.samples,
                s.objects.len()
            )));
        }
        let s = scene.scene.clone();
        drop(scene);
        let pool = crate::pools::pool(self.threads)?;
        let kept = Arc::clone(&self.kept);
        let film = run_cancellable(py, pool.as_deref(), self.rows, move |options| {
            Ok(kept.shade(&s, options)?)
        })?;
        film_array(py, film)
    }

    /// The number of samples kept.
    fn __len__(&self) -> usize {
        self.kept.len()
    }
}
