//! `illum shader`: GLSL or WGSL that reproduces a fixed-function GL state (a JSON of
//! `illum shade`), or a scene's lecture model (a TOML scene file).

use crate::Failure;
use illum::film::write_atomically;
use illum::gl::shader::{generate, uniform_values, Match, Mode, Options, Target};
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, clap::ValueEnum)]
enum TargetArg {
    Glsl330,
    Glsl120,
    Es100,
    Es300,
    Wgsl,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum StageArg {
    Vertex,
    Fragment,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum MatchArg {
    Spec,
    Mesa,
}

#[derive(clap::Args)]
pub(crate) struct ShaderArgs {
    /// A GL state (`.json`, the input of `illum shade`; vertices may be left out) or a scene
    /// file (`.toml`).
    input: PathBuf,
    /// The shading language.
    #[arg(long, value_enum)]
    target: TargetArg,
    /// Write only this stage (GLSL targets; a WGSL module holds both).
    #[arg(long, value_enum)]
    stage: Option<StageArg>,
    /// Fold the state into constants: one program per state (the default).
    #[arg(long, conflicts_with = "uniforms")]
    bake: bool,
    /// Read the state from uniforms: one program for every state, and
    /// `illum.uniforms.json` with each state's values in the block's layout.
    #[arg(long)]
    uniforms: bool,
    /// Light every fragment instead of every vertex.
    #[arg(long)]
    per_fragment: bool,
    /// Follow the specification (default) or reproduce Mesa's documented deviations.
    #[arg(long = "match", value_enum, default_value = "spec")]
    matching: MatchArg,
    /// The folder to write into (`-`: standard output).
    #[arg(short, long, default_value = ".", value_name = "DIR")]
    output: PathBuf,
    /// Scenes: also write the triangles illum draws, with normals and the camera, as OBJ.
    #[arg(long, value_name = "OUT.obj")]
    geometry: Option<PathBuf>,
}

/// Generate the shaders and write them.
pub(crate) fn shader_command(args: &ShaderArgs) -> Result<(), Failure> {
    let target = match args.target {
        TargetArg::Glsl330 => Target::Glsl330,
        TargetArg::Glsl120 => Target::Glsl120,
        TargetArg::Es100 => Target::Es100,
        TargetArg::Es300 => Target::Es300,
        TargetArg::Wgsl => Target::Wgsl,
    };
    if target == Target::Wgsl && args.stage.is_some() {
        return Err(Failure::bad_input(miette::miette!(
            "--stage: a WGSL module holds both entry points (illum_vertex, illum_fragment); \
             leave --stage out"
        )));
    }
    let options = Options {
        target,
        mode: if args.uniforms {
            Mode::Uniforms
        } else {
            Mode::Bake
        },
        per_fragment: args.per_fragment,
        matching: match args.matching {
            MatchArg::Spec => Match::Spec,
            MatchArg::Mesa => Match::Mesa,
        },
    };
    let source = args.input.display().to_string();
    let files = if args.input.extension().is_some_and(|e| e == "toml") {
        crate::shader_scene::scene_files(&source, &args.input, &options, args.geometry.as_deref())?
    } else {
        if args.geometry.is_some() {
            return Err(Failure::bad_input(miette::miette!(
                "--geometry: a GL state has no geometry; it is for scene files (.toml)"
            )));
        }
        let limits = illum::Limits::cli();
        let text = illum::limits::read_scene_text(&args.input, &limits)
            .map_err(|e| Failure::bad_input(miette::miette!("{source}: cannot read: {e}")))?;
        state_files(&source, &text, &options)?
    };
    let files: Vec<(String, String)> = files
        .into_iter()
        .filter(|(name, _)| match args.stage {
            Some(StageArg::Vertex) => !name.ends_with(".frag"),
            Some(StageArg::Fragment) => !name.ends_with(".vert"),
            None => true,
        })
        .collect();
    write_files(&args.output, &files)
}

/// `illum.vert`/`illum.frag` or `illum.wgsl` (numbered `illum.I.*` for several baked states),
/// and `illum.uniforms.json`.
fn state_files(
    source: &str,
    text: &str,
    options: &Options,
) -> Result<Vec<(String, String)>, Failure> {
    let states = illum::gl::parse_states(text)
        .map_err(|e| Failure::bad_input(miette::miette!("{source}: {e}")))?;
    let mut files = Vec::new();
    let programs: Vec<(String, &illum::gl::Case)> = match options.mode {
        Mode::Uniforms => vec![("illum".to_owned(), &states[0])],
        Mode::Bake if states.len() == 1 => vec![("illum".to_owned(), &states[0])],
        Mode::Bake => states
            .iter()
            .enumerate()
            .map(|(i, s)| (format!("illum.{i}"), s))
            .collect(),
    };
    for (stem, state) in programs {
        files.extend(program_files(
            &stem,
            &generate(state, options),
            options.target,
        ));
    }
    if options.mode == Mode::Uniforms {
        files.push((
            "illum.uniforms.json".to_owned(),
            uniform_values(&states, options),
        ));
    }
    Ok(files)
}

/// The files of one program.
pub(crate) fn program_files(
    stem: &str,
    shaders: &illum::gl::shader::Shaders,
    target: Target,
) -> Vec<(String, String)> {
    if target == Target::Wgsl {
        vec![(format!("{stem}.wgsl"), shaders.vertex.clone())]
    } else {
        vec![
            (format!("{stem}.vert"), shaders.vertex.clone()),
            (format!("{stem}.frag"), shaders.fragment.clone()),
        ]
    }
}

fn write_files(dir: &Path, files: &[(String, String)]) -> Result<(), Failure> {
    if dir.as_os_str() == "-" {
        let many = files.len() > 1;
        for (name, text) in files {
            if many {
                println!("// ==== {name} ====");
            }
            print!("{text}");
        }
        return Ok(());
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| Failure::failed(miette::miette!("{}: cannot create: {e}", dir.display())))?;
    for (name, text) in files {
        let path = dir.join(name);
        write_atomically(&path, text.as_bytes()).map_err(|e| {
            Failure::failed(miette::miette!("{}: cannot write: {e}", path.display()))
        })?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
