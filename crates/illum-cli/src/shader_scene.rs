//! `illum shader SCENE.toml`: the scene's lecture model as a shader, its materials' uniform
//! values, and with `--geometry` the triangles illum draws.

use crate::Failure;
use illum::film::write_atomically;
use illum::gl::shader::{scene_geometry, scene_shader, Mode, Options};
use illum::Scene;
use std::path::Path;

/// The files of a scene's shader (`illum.vert`/`illum.frag` or `illum.wgsl`, and
/// `illum.materials.json`); writes the geometry too when asked.
pub(crate) fn scene_files(
    source: &str,
    path: &Path,
    options: &Options,
    geometry: Option<&Path>,
) -> Result<Vec<(String, String)>, Failure> {
    if options.mode == Mode::Uniforms {
        return Err(Failure::bad_input(miette::miette!(
            "--uniforms: a scene's shader bakes its lights and viewer and takes each \
             material as uniforms already (illum.materials.json); leave --uniforms out"
        )));
    }
    let scene = Scene::load(path).map_err(Failure::bad_input)?;
    let out = scene_shader(&scene, options)
        .map_err(|e| Failure::bad_input(miette::miette!("{source}: {e}")))?;
    if let Some(obj) = geometry {
        let text = scene_geometry(&scene)
            .map_err(|e| Failure::bad_input(miette::miette!("{source}: {e}")))?;
        write_atomically(obj, text.as_bytes()).map_err(|e| {
            Failure::failed(miette::miette!("{}: cannot write: {e}", obj.display()))
        })?;
        eprintln!("wrote {}", obj.display());
    }
    let mut files = crate::shader::program_files("illum", &out.shaders, options.target);
    files.push(("illum.materials.json".to_owned(), out.materials));
    Ok(files)
}
