//! `--set`, sweeps, frame ranges, regions and `illum merge`: every unit of work independent
//! and deterministic, so an existing scheduler (Slurm arrays, Kubernetes Indexed Jobs, GNU
//! parallel) can spread it over machines. See docs/scale-out.md.

use crate::{is_obj, obj_scene_text, with_progress, Failure, ObjArgs, RenderArgs};
use illum::film::{
    encode_png, merge_files, sidecar_path, write_atomically, write_output, ApngWriter, PartInfo,
};
use illum::render::{render_region, Region};
use illum::scene::{load_with_overrides, Overridden, Override, Sweep, SweepScale, PHONG_GRID_TOML};
use illum::{render_with, Scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `--set KEY=VALUE`, for any command that reads a scene.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct SetArgs {
    /// Override a scene key by its dotted path, with the same checks as the file
    /// (repeatable): `material.white.n=27`, `light.0.position=[1,2,3]`,
    /// `shading.model=blinn-phong`.
    /// VALUE is a TOML value; a bare word is a string.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

impl SetArgs {
    /// The parsed overrides.
    pub fn overrides(&self) -> Result<Vec<Override>, Failure> {
        self.set
            .iter()
            .map(|s| Override::parse(s).map_err(Failure::bad_input))
            .collect()
    }
}

/// `--sweep-scale`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum SweepScaleArg {
    /// FROM + (TO − FROM)·i/(N − 1).
    Linear,
    /// FROM·(TO/FROM)^(i/(N − 1)): even steps in the logarithm, for exponents.
    Log,
}

/// The scale-out options of `render`.
#[derive(clap::Args, Clone, Debug)]
pub struct ScaleArgs {
    #[command(flatten)]
    pub overrides: SetArgs,
    /// Render a sweep of one key: frame i of N takes FROM + (TO − FROM)·i/(N − 1), written as
    /// OUT-0000.png, OUT-0001.png, … (from -o). FROM and TO are numbers or arrays of numbers.
    #[arg(long, value_name = "KEY=FROM..TO", requires = "frames")]
    pub sweep: Option<String>,
    /// The number of frames of the sweep.
    #[arg(long, value_name = "N", requires = "sweep",
          value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub frames: Option<u32>,
    /// How the sweep steps from FROM to TO: linear, or log (geometric: for exponents).
    #[arg(long, value_enum, value_name = "SCALE", default_value_t = SweepScaleArg::Linear)]
    pub sweep_scale: SweepScaleArg,
    /// Render only frames A to B of the sweep (inclusive, 0-based), e.g. one slice per job.
    #[arg(long, value_name = "A..B", requires = "sweep")]
    pub frame_range: Option<String>,
    /// Render only columns X0..X1−1 and rows Y0..Y1−1, as a PNG of that size plus a sidecar
    /// OUT.json for `illum merge`.
    #[arg(long, value_name = "X0,Y0,X1,Y1")]
    pub region: Option<String>,
    /// Write the sweep's frames (or the --frame-range) as one animated PNG to FILE instead of
    /// one PNG per frame.
    #[arg(
        long,
        value_name = "FILE",
        requires = "sweep",
        conflicts_with = "region"
    )]
    pub apng: Option<PathBuf>,
    /// Frames per second of the --apng animation.
    #[arg(long, value_name = "N", default_value_t = 12,
          value_parser = clap::value_parser!(u16).range(1..=1000))]
    pub fps: u16,
}

impl ScaleArgs {
    /// Whether this render is a sweep or a region (and so goes through [`render_scaled`]).
    pub fn is_scaled(&self) -> bool {
        self.sweep.is_some() || self.region.is_some()
    }
}

/// A scene's text before overrides, with the name and folder it is read with.
pub struct SceneSource {
    /// The name errors give (the file's path).
    pub label: String,
    /// The TOML text.
    pub text: String,
    /// The folder mesh paths are relative to.
    pub base: PathBuf,
}

/// The text of the scene `render` was given: a file, the scene built for an OBJ (framed as
/// `obj` says), or the built-in scene as scenes/phong-grid.toml (which renders the same bytes).
pub fn scene_source(
    scene: Option<&Path>,
    obj: ObjArgs,
    quiet: bool,
) -> Result<SceneSource, Failure> {
    match scene {
        None => Ok(SceneSource {
            label: "scenes/phong-grid.toml (the built-in scene)".to_owned(),
            text: PHONG_GRID_TOML.to_owned(),
            base: PathBuf::from("."),
        }),
        Some(path) if is_obj(path) => Ok(SceneSource {
            label: format!("(scene for {})", path.display()),
            text: obj_scene_text(path, None, obj, quiet)?,
            base: PathBuf::from("."),
        }),
        Some(path) => {
            let limits = illum::Limits::cli();
            let text = illum::limits::read_scene_text(path, &limits).map_err(|e| {
                Failure::bad_input(miette::miette!("{}: cannot read: {e}", path.display()))
            })?;
            Ok(SceneSource {
                label: path.display().to_string(),
                text,
                base: path
                    .parent()
                    .filter(|d| !d.as_os_str().is_empty())
                    .unwrap_or(Path::new("."))
                    .to_owned(),
            })
        }
    }
}

/// `render --set …` without a sweep or a region: the scene with its overrides; with
/// `--dump-scene`, the overridden scene is what is written.
pub fn load_overridden(args: &RenderArgs, quiet: bool) -> Result<Scene, Failure> {
    let overrides = args.scale.overrides.overrides()?;
    let source = scene_source(args.scene.as_deref(), args.obj, quiet)?;
    let done = load_with_overrides(&source.label, &source.text, &source.base, &overrides)
        .map_err(Failure::bad_input)?;
    if let Some(dump) = &args.dump_scene {
        write_atomically(dump, done.text.as_bytes()).map_err(|e| {
            Failure::failed(miette::miette!("{}: cannot write: {e}", dump.display()))
        })?;
    }
    Ok(done.scene)
}

/// `out.png` → `out-0003.png` (at least four digits; more for sweeps of 10 000 frames or more).
pub fn frame_path(output: &Path, i: u32, frames: u32) -> PathBuf {
    let digits = (frames.saturating_sub(1)).to_string().len().max(4);
    let stem = output
        .file_stem()
        .map_or_else(|| "illum".into(), |s| s.to_string_lossy().into_owned());
    let name = match output.extension() {
        Some(ext) => format!("{stem}-{i:0digits$}.{}", ext.to_string_lossy()),
        None => format!("{stem}-{i:0digits$}"),
    };
    output.with_file_name(name)
}

/// `render` with `--sweep` and/or `--region`.
pub fn render_scaled(args: &RenderArgs, quiet: bool) -> Result<(), Failure> {
    let bad = |m: String| Failure::bad_input(miette::miette!("{m}"));
    if !args.passes.is_empty() {
        return Err(bad(
            "--passes cannot be combined with --sweep or --region yet: render the passes of one frame or the whole image".into(),
        ));
    }
    let s = &args.scale;
    let overrides = s.overrides.overrides()?;
    let sweep = match (&s.sweep, s.frames) {
        (Some(arg), Some(n)) => {
            let scale = match s.sweep_scale {
                SweepScaleArg::Linear => SweepScale::Linear,
                SweepScaleArg::Log => SweepScale::Log,
            };
            Some(Sweep::parse(arg, n, scale).map_err(bad)?)
        }
        _ => None,
    };
    if sweep.is_some() && args.dump_scene.is_some() {
        return Err(bad(
            "--dump-scene cannot be combined with --sweep: dump one frame with --set KEY=VALUE"
                .into(),
        ));
    }
    let frames: Vec<Option<u32>> = match &sweep {
        Some(sw) => match &s.frame_range {
            Some(r) => sw.frame_range(r).map_err(bad)?.map(Some).collect(),
            None => (0..sw.frames).map(Some).collect(),
        },
        None => vec![None],
    };
    let region = s
        .region
        .as_deref()
        .map(|r| Region::parse(r).map_err(|m| bad(format!("--region {m}"))))
        .transpose()?;
    let source = scene_source(args.scene.as_deref(), args.obj, quiet)?;
    let compression = crate::compression_of(args.compression);
    if args.output == Path::new("-") && (sweep.is_some() || region.is_some()) {
        return Err(bad(
            "-o -: a sweep or a region writes files named after -o: expected a file name".into(),
        ));
    }
    // A frame's scene: the overrides and the frame's value applied, checked, the options on it
    // and the region inside it.
    let prepare = |frame: Option<u32>| -> Result<(Scene, String, Region), Failure> {
        let mut all = overrides.clone();
        if let (Some(sw), Some(i)) = (&sweep, frame) {
            all.push(Override::new(&sw.key, sw.value(i)).map_err(Failure::bad_input)?);
        }
        let Overridden { mut scene, text } =
            load_with_overrides(&source.label, &source.text, &source.base, &all)
                .map_err(Failure::bad_input)?;
        crate::apply_options(args, &mut scene)?;
        let (w, h) = (scene.image.width, scene.image.height);
        let r = region.unwrap_or(Region::full(w, h));
        r.check_inside(w, h)
            .map_err(|m| bad(format!("--region {m}")))?;
        Ok((scene, text, r))
    };
    // Every frame is checked before any is rendered or written: a bad frame 7 leaves no
    // frames 0 to 6 behind.
    if frames.len() > 1 {
        for &frame in &frames {
            prepare(frame)?;
        }
    }
    // One unit of work: frame `frame` of the sweep (or the one image), the region or all of it.
    let job = |frame: Option<u32>| -> Result<Rendered, Failure> {
        let (scene, text, r) = prepare(frame)?;
        if frame.is_none() {
            if let Some(dump) = &args.dump_scene {
                write_file(dump, text.as_bytes())?;
            }
        }
        let start = Instant::now();
        let film = with_progress(r.height(), quiet, |options| {
            if region.is_some() {
                render_region(&scene, r, options)
            } else {
                render_with(&scene, options)
            }
        })
        .map_err(Failure::failed)?;
        let about = match (&sweep, frame) {
            (Some(sw), Some(i)) => {
                format!(", frame {i} of {}: {}={}", sw.frames, sw.key, sw.value(i))
            }
            _ => String::new(),
        };
        Ok(Rendered {
            scene,
            text,
            film,
            region: r,
            about,
            ms: start.elapsed().as_secs_f64() * 1e3,
        })
    };

    if let Some(path) = &s.apng {
        let mut bytes = Vec::new();
        let mut todo = frames.iter().copied();
        let first = job(todo.next().expect("at least one frame"))?;
        let (w, h) = (first.film.width, first.film.height);
        let mut writer = ApngWriter::new(
            &mut bytes,
            w,
            h,
            frames.len() as u32,
            s.fps,
            first.scene.image.encoding,
            compression,
        )
        .map_err(Failure::failed)?;
        let mut add = |done: &Rendered| -> Result<(), Failure> {
            writer.write_frame(&done.film).map_err(|e| {
                bad(format!(
                    "--apng {}: {e}: expected every frame at the first frame's size",
                    path.display()
                ))
            })?;
            Ok(())
        };
        add(&first)?;
        for frame in todo {
            add(&job(frame)?)?;
        }
        writer.finish().map_err(Failure::failed)?;
        write_file(path, &bytes)?;
        if !quiet {
            eprintln!(
                "illum: wrote {} ({w}×{h}, {} frames at {} fps)",
                path.display(),
                frames.len(),
                s.fps
            );
        }
        return Ok(());
    }

    for frame in frames.iter().copied() {
        let done = job(frame)?;
        let out = match (&sweep, frame) {
            (Some(sw), Some(i)) => frame_path(&args.output, i, sw.frames),
            _ => args.output.clone(),
        };
        let scene = &done.scene;
        let bytes =
            encode_png(&done.film, scene.image.encoding, compression).map_err(Failure::failed)?;
        write_file(&out, &bytes)?;
        let (w, h) = (scene.image.width, scene.image.height);
        if region.is_some() {
            let info = PartInfo {
                region: done.region,
                width: w,
                height: h,
                scene_hash: illum::film::scene_hash(&done.text, scene),
                encoding: scene.image.encoding,
                compression,
            };
            write_file(&sidecar_path(&out), info.to_json().as_bytes())?;
        }
        if !quiet {
            eprintln!(
                "illum: wrote {} ({}×{}{}{}; rendered in {:.0} ms)",
                out.display(),
                done.film.width,
                done.film.height,
                region.map_or(String::new(), |r| format!(", region {r} of {w}×{h}")),
                done.about,
                done.ms
            );
        }
    }
    Ok(())
}

/// One rendered unit of work.
struct Rendered {
    scene: Scene,
    text: String,
    film: illum::Film,
    region: Region,
    about: String,
    ms: f64,
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    write_output(path, bytes)
        .map_err(|e| Failure::failed(miette::miette!("{}: cannot write: {e}", path.display())))
}

/// `illum merge`.
#[derive(clap::Args, Clone, Debug)]
pub struct MergeArgs {
    /// The parts: PNGs written by `render --region`, each with its sidecar PART.json beside it.
    #[arg(required = true, value_name = "PARTS")]
    pub parts: Vec<PathBuf>,
    /// Where to write the full image.
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
}

/// Check that the parts tile one image exactly and write it, encoded as the full render is.
pub fn merge_command(args: &MergeArgs, quiet: bool) -> Result<(), Failure> {
    let bytes = merge_files(&args.parts).map_err(Failure::bad_input)?;
    write_file(&args.output, &bytes)?;
    if !quiet {
        eprintln!(
            "illum: merged {} parts into {}",
            args.parts.len(),
            args.output.display()
        );
    }
    Ok(())
}
