//! `illum.gl.shade`: OpenGL 1.x fixed-function lighting of GL state, as `illum shade` does.

use crate::errors::gl_error;
use pyo3::prelude::*;

/// The output JSON of `illum shade` for the input JSON `text` ([`illum::gl::shade_json`]).
#[pyfunction]
pub(crate) fn gl_shade_json(py: Python<'_>, text: &str) -> PyResult<String> {
    py.detach(|| illum::gl::shade_json(text))
        .map_err(|e| gl_error(&e))
}
