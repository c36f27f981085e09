//! `illum shader SCENE.toml`: the scene's lecture model as a shader (to come).

use crate::Failure;
use illum::gl::shader::Options;
use std::path::Path;

pub(crate) fn scene_files(
    source: &str,
    _text: &str,
    _options: &Options,
    _geometry: Option<&Path>,
) -> Result<Vec<(String, String)>, Failure> {
    Err(Failure::bad_input(miette::miette!("{source}: scenes are not supported yet")))
}
