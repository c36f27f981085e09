//! The library's errors as Python exceptions, with the messages the CLI prints.

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::BoundObject;

pyo3::create_exception!(
    illum,
    SceneError,
    PyValueError,
    "A scene that cannot be used: bad TOML, an unknown key, a wrong type or an out-of-range \
value, or a `set` that names nothing in the scene or makes it invalid.\n\n\
`str(e)` is the CLI's headline, `file:line:col: message` (or `--set KEY=VALUE: message`); \
`e.file`, `e.line` and `e.column` locate it (None for a `set`), `e.message` is the part after \
the location and `e.report` is the CLI's whole report, with the pointer into the file."
);

pyo3::create_exception!(
    illum,
    GlError,
    PyValueError,
    "GL state that `illum.gl.shade` refuses, with the message of `illum shade`: JSON syntax \
(with line and column), a wrong shape, or a value GL refuses with GL_INVALID_VALUE."
);

/// The CLI's report of a diagnostic: its headline and the pointer into the file, without
/// colour and wrapped at 80 columns (what `illum render` prints to a pipe).
pub(crate) fn report(diagnostic: &dyn miette::Diagnostic) -> String {
    let mut out = String::new();
    let handler =
        miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
            .with_width(80);
    if handler.render_report(&mut out, diagnostic).is_err() {
        return diagnostic.to_string();
    }
    out
}

/// A [`illum::SceneError`] as a Python exception: `OSError` (`FileNotFoundError`) for a file
/// that cannot be read, [`SceneError`] otherwise.
pub(crate) fn scene_error(py: Python<'_>, e: &illum::SceneError) -> PyErr {
    let text = e.to_string();
    let (file, line, column, message) = match e {
        illum::SceneError::Io { cause, .. } => {
            return if cause.kind() == std::io::ErrorKind::NotFound {
                PyFileNotFoundError::new_err(text)
            } else {
                PyOSError::new_err(text)
            };
        }
        illum::SceneError::Invalid(inv) => (
            obj(py, inv.location.file.clone()),
            obj(py, inv.location.line),
            obj(py, inv.location.column),
            inv.message.clone(),
        ),
        illum::SceneError::Set(set) => (
            py.None().into_bound(py),
            py.None().into_bound(py),
            py.None().into_bound(py),
            set.message.clone(),
        ),
    };
    let err = SceneError::new_err(text);
    let value = err.value(py);
    let attributes = [
        ("file", file),
        ("line", line),
        ("column", column),
        ("message", obj(py, message)),
        ("report", obj(py, report(e))),
    ];
    for (name, v) in attributes {
        if let Err(e) = value.setattr(name, v) {
            return e;
        }
    }
    err
}

/// A value that always converts (a string, a number) as a Python object.
pub(crate) fn obj<'py, T>(py: Python<'py>, v: T) -> Bound<'py, PyAny>
where
    T: IntoPyObject<'py, Error = std::convert::Infallible>,
{
    let Ok(v) = v.into_pyobject(py);
    v.into_any().into_bound()
}

/// A [`illum::gl::GlError`] as a Python [`GlError`], with `illum shade`'s message.
pub(crate) fn gl_error(e: &illum::gl::GlError) -> PyErr {
    GlError::new_err(e.to_string())
}
