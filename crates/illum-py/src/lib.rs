//! `illum._illum`: the native half of the Python package `illum`.
//!
//! The Python modules in `python/illum/` are the public face (docstrings, NumPy broadcasting,
//! the `Image` array type, the widgets); this crate is what they call, each function a thin
//! wrapper of the library's own API:
//!
//! * [`scene`]: `Scene` (a scene file's text and the checked [`illum::Scene`] made from it,
//!   overridden with [`illum::scene::load_with_overrides`], as `--set` is) and `Mesh`;
//! * [`render`]: [`illum::render_with`], [`illum::teach::passes::render_passes`],
//!   [`illum::explain::explain`] and [`illum::render::KeptHits`], run on a thread of their own
//!   while the calling thread, the GIL released, watches for Python signals
//!   ([`watch::run_cancellable`]); films are handed to NumPy without a copy;
//! * [`shade`]: [`illum_shading::shade_batch`] over NumPy arrays, and [`illum_shading::shade`]
//!   point by point for comparison;
//! * [`mod@gl`]: `illum.gl.shade`, by [`illum::gl::shade_json`].
//!
//! Errors become Python exceptions with the CLI's message ([`errors`]).
#![deny(missing_docs)]
// The crate documents itself for its maintainers: its items are private to the extension.
#![allow(rustdoc::private_intra_doc_links)]

mod errors;
mod gl;
mod pools;
mod render;
mod scene;
mod shade;
mod watch;

use pyo3::prelude::*;

/// The module `illum._illum`.
#[pymodule]
fn _illum(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("SceneError", py.get_type::<errors::SceneError>())?;
    m.add("GlError", py.get_type::<errors::GlError>())?;
    m.add_class::<scene::PyScene>()?;
    m.add_class::<scene::PyMesh>()?;
    m.add_class::<render::PyKeptHits>()?;
    m.add_class::<render::FilmBuffer>()?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(render::explain, m)?)?;
    m.add_function(wrap_pyfunction!(render::to_rgb8, m)?)?;
    m.add_function(wrap_pyfunction!(render::encode_png, m)?)?;
    m.add_function(wrap_pyfunction!(render::pass_names, m)?)?;
    m.add_function(wrap_pyfunction!(render::render_timed, m)?)?;
    m.add_function(wrap_pyfunction!(shade::shade_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(gl::gl_shade_json, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
