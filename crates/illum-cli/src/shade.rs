//! `illum shade`: OpenGL fixed-function lighting for JSON cases, printed as JSON.

use crate::Failure;
use std::io::{Read, Write};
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
            let text = std::fs::read_to_string(p).map_err(|e| {
                Failure::bad_input(miette::miette!("{}: cannot read: {e}", p.display()))
            })?;
            (p.display().to_string(), text)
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

fn read_stdin() -> Result<String, Failure> {
    let mut text = String::new();
    std::io::stdin()
        .read_to_string(&mut text)
        .map_err(|e| Failure::bad_input(miette::miette!("<stdin>: cannot read: {e}")))?;
    Ok(text)
}
