//! `illum shade`: OpenGL fixed-function lighting for JSON cases, printed as JSON.

use crate::Failure;
use std::io::Write;
use std::path::PathBuf;

#[derive(clap::Args)]
pub(crate) struct ShadeArgs {
    /// The cases: `{"cases": [...]}` or one case object (JSON, eye space, colours RGBA).
    /// Standard input when absent or `-`.
    path: Option<PathBuf>,
}

/// Read the cases, light every vertex as OpenGL 1.5 does, print
/// `{"cases": [{"name": …, "vertices": [{"lit": [r,g,b,a], "color": [r,g,b,a]}]}]}`.
pub(crate) fn shade_command(args: &ShadeArgs) -> Result<(), Failure> {
    let (source, text) = match args.path.as_deref() {
        None => ("<stdin>".to_owned(), read_stdin()?),
        Some(p) if p.as_os_str() == "-" => ("<stdin>".to_owned(), read_stdin()?),
        Some(p) => {
            let limits = illum::Limits::cli();
            let bytes =
                illum::limits::read_limited(p, limits.max_scene_bytes, "a cases file", &limits)
                    .map_err(|e| {
                        Failure::bad_input(miette::miette!("{}: cannot read: {e}", p.display()))
                    })?;
            (
                p.display().to_string(),
                utf8(&p.display().to_string(), bytes)?,
            )
        }
    };
    let out = illum::gl::shade_json(&text)
        .map_err(|e| Failure::bad_input(miette::miette!("{source}: {e}")))?;
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(out.as_bytes())
        .and_then(|()| stdout.flush())
        .map_err(|e| Failure::failed(miette::miette!("cannot write the output: {e}")))
}

/// Standard input, within the size a cases file may have (`< /dev/zero` is an error once it
/// passes it, not a read until memory runs out).
fn read_stdin() -> Result<String, Failure> {
    let limits = illum::Limits::cli();
    let bytes = illum::limits::read_limited_from(
        std::io::stdin().lock(),
        limits.max_scene_bytes,
        "the cases",
        &limits,
    )
    .map_err(|e| Failure::bad_input(miette::miette!("<stdin>: cannot read: {e}")))?;
    utf8("<stdin>", bytes)
}

fn utf8(source: &str, bytes: Vec<u8>) -> Result<String, Failure> {
    String::from_utf8(bytes).map_err(|e| {
        Failure::bad_input(miette::miette!(
            "{source}: not UTF-8 text (byte {} is not valid UTF-8): expected JSON",
            e.utf8_error().valid_up_to() + 1
        ))
    })
}
