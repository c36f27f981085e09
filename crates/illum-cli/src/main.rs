//! `illum`: the command-line renderer. Thin: it parses arguments, shows progress, prints errors
//! and calls the `illum` library.

use clap::{Parser, Subcommand, ValueEnum};
use illum::film::{write_atomically, Compression};
use illum::scene::{Axis, UpReason, View};
use illum::{render_png, RenderOptions, Scene};
use illum_shading::Model;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

mod bench;
mod grade;
mod lab;
mod mesh_report;
mod scale;
mod shade;
mod shader;
mod shader_scene;
mod signals;
mod teach;

/// The system allocator with huge pages for large blocks: a large mesh's load faults in a few
/// hundred megabytes of fresh memory, and 4 KiB pages made that a quarter of its time (see
/// [`illum::memory`]).
#[global_allocator]
static ALLOCATOR: illum::memory::HugePages = illum::memory::HugePages;

/// Exit code for a failed render (I/O, encoding).
const EXIT_FAILED: u8 = 1;
/// Exit code for bad input (arguments, scene files).
const EXIT_BAD_INPUT: u8 = 2;

#[derive(Parser)]
#[command(name = "illum", version, about = "A renderer of the classic local illumination models", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Worker threads (default: all cores).
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    /// No progress bar, no summary.
    #[arg(long, short, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file (or, with none, the lecture's Phong figure) to a PNG.
    Render(RenderArgs),
    /// Light JSON cases of OpenGL state as OpenGL 1.5's fixed-function pipeline does, and
    /// print each vertex's lit and final colour as JSON (see README, "Check your port").
    Shade(shade::ShadeArgs),
    /// Write GLSL (3.30, 1.20, ES 1.00, ES 3.00) or WGSL that computes what the fixed-function
    /// pipeline computes for a GL state (JSON), or a scene's lecture model (TOML).
    Shader(shader::ShaderArgs),
    /// Render one of the lecture's figures (--list to see them), with its caption beside it.
    Figure(teach::FigureArgs),
    /// Explain one pixel: what it sees and the lecture's equation with every number.
    Explain(teach::ExplainArgs),
    /// Assemble the PNGs of `render --region` into the full image, checking that they tile it
    /// exactly; the bytes are those of the full render.
    Merge(scale::MergeArgs),
    /// The lighting lab: a local web page with sliders for every term of the lecture's
    /// equation; the picture follows at once, and a click explains a pixel.
    Lab(lab::LabArgs),
    /// Compare a student's image with illum's render of the scene: "matches", or which term
    /// of the lighting equation is wrong, from a catalogue of known mistakes (docs/grading.md).
    Grade(grade::GradeArgs),
    /// Time the benchmark scenes (default: benches/scenes/*.toml): load, render, PNG encode and
    /// write, in-process, the median of several runs each, as a table or JSON.
    Bench(bench::BenchArgs),
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The scene file (TOML), or a Wavefront OBJ model to frame and light automatically.
    /// Without one: the built-in Phong grid.
    scene: Option<PathBuf>,
    /// Write the scene that was rendered (for an OBJ: the one built for it) as a scene file,
    /// to edit and render again.
    #[arg(long, value_name = "FILE")]
    dump_scene: Option<PathBuf>,
    /// Where to write the PNG: replaced whole or not at all (a temporary beside it, renamed),
    /// keeping its permissions; through a symbolic link to its target. `-` is standard
    /// output; a device or FIFO is written straight through (neither is atomic).
    #[arg(short, long, default_value = "illum.png", value_name = "FILE")]
    output: PathBuf,
    /// Image width in pixels (overrides the scene).
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..=32768))]
    width: Option<u32>,
    /// Image height in pixels (overrides the scene).
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..=32768))]
    height: Option<u32>,
    /// Shading model (overrides the scene).
    #[arg(long, value_enum, value_name = "M")]
    model: Option<ModelArg>,
    /// Visibility: `raytrace` (one ray per sample) or `raster` (a z-buffer rasterizer; rays
    /// still do shadows, reflection and refraction). Overrides the scene's `render.backend`.
    #[arg(long, value_enum, value_name = "B")]
    backend: Option<BackendArg>,
    /// PNG compression: fast (default), default (zlib's level), best (smallest).
    #[arg(long, value_enum, default_value_t = CompressionArg::Fast)]
    compression: CompressionArg,
    /// Also write per-term passes, comma-separated (emission, ambient, diffuse, specular,
    /// reflected, transmitted, depth-cue, background, attenuation, s0, normal, depth, uv,
    /// albedo): each as
    /// OUT-NAME.png, and all with the beauty as layers of a float OUT.exr.
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    passes: Vec<String>,
    /// --up and --view, for an OBJ model.
    #[command(flatten)]
    obj: ObjArgs,
    /// --set, sweeps, frame ranges and regions (see docs/scale-out.md).
    #[command(flatten)]
    scale: scale::ScaleArgs,
}

/// How an OBJ model given alone is framed (docs/scene-format.md, "OBJ files on the command
/// line"). Errors with a scene file, which has its own camera.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub(crate) struct ObjArgs {
    /// For an OBJ model: which way is up, x, y, z, -x, -y or -z. Default: y or z, guessed from
    /// the model: the side it can stand on, else the axis its lowest point is at 0 along, else
    /// the one it is clearly taller along, else y. With z up, the front faces −y.
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true, value_parser = parse_axis)]
    up: Option<Axis>,
    /// For an OBJ model: where the camera looks from, front, back, left, right, top or iso.
    /// Default: from the front, a little above and to the right.
    #[arg(long, value_name = "VIEW", value_parser = parse_view)]
    view: Option<View>,
}

impl ObjArgs {
    /// An error unless `scene` is an OBJ model (or neither option is given).
    fn check(&self, scene: Option<&Path>) -> Result<(), Failure> {
        let given = match (self.up, self.view) {
            (Some(_), _) => "--up",
            (None, Some(_)) => "--view",
            (None, None) => return Ok(()),
        };
        if scene.is_some_and(is_obj) {
            return Ok(());
        }
        let what = scene.map_or_else(
            || "the built-in scene".to_owned(),
            |p| format!("the scene file {}", p.display()),
        );
        Err(Failure::bad_input(miette::miette!(
            "{given} frames an OBJ model given alone, but this is {what}: expected model.obj \
             (a scene file sets its own camera)"
        )))
    }
}

fn parse_axis(s: &str) -> Result<Axis, String> {
    s.parse()
}

fn parse_view(s: &str) -> Result<View, String> {
    s.parse()
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum BackendArg {
    Raytrace,
    Raster,
}

impl From<BackendArg> for illum::scene::Backend {
    fn from(b: BackendArg) -> Self {
        match b {
            BackendArg::Raytrace => illum::scene::Backend::Raytrace,
            BackendArg::Raster => illum::scene::Backend::Raster,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ModelArg {
    Ambient,
    Lambert,
    Phong,
    BlinnPhong,
    Gl,
}

impl From<ModelArg> for Model {
    fn from(m: ModelArg) -> Model {
        match m {
            ModelArg::Ambient => Model::Ambient,
            ModelArg::Lambert => Model::Lambert,
            ModelArg::Phong => Model::Phong,
            ModelArg::BlinnPhong => Model::BlinnPhong,
            ModelArg::Gl => Model::Gl,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum CompressionArg {
    Fast,
    Default,
    Best,
}

/// A failure and the exit code it maps to.
struct Failure {
    code: u8,
    /// What is printed; `None` for an outcome the command has already reported (a grade's
    /// mismatch).
    report: Option<miette::Report>,
}

impl Failure {
    fn bad_input(e: impl Into<miette::Report>) -> Failure {
        Failure {
            code: EXIT_BAD_INPUT,
            report: Some(e.into()),
        }
    }
    fn failed(e: impl Into<miette::Report>) -> Failure {
        Failure {
            code: EXIT_FAILED,
            report: Some(e.into()),
        }
    }
    /// Exit with `code`, printing nothing more.
    fn quiet(code: u8) -> Failure {
        Failure { code, report: None }
    }
}

/// Print `text` to standard output, ignoring a closed pipe (`illum grade … | head`), where
/// `print!` would panic.
fn print_stdout(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes());
    if !text.ends_with('\n') {
        let _ = out.write_all(b"\n");
    }
    let _ = out.flush();
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { EXIT_BAD_INPUT } else { 0 });
        }
    };
    if let Some(n) = cli.threads {
        let most = max_threads();
        if n == 0 || n > most {
            let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
            eprintln!(
                "illum: --threads {n}: expected 1 to {most} (this machine runs {cores} at \
                 once; more only add waiting)"
            );
            return ExitCode::from(EXIT_BAD_INPUT);
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("illum: cannot start {n} threads: {e}");
            return ExitCode::from(EXIT_FAILED);
        }
    }
    if matches!(cli.command, Command::Render(_) | Command::Grade(_)) {
        // Ctrl-C stops a render and exits 130 without writing (see signals.rs).
        signals::install();
    }
    let result = match &cli.command {
        Command::Render(args) => render_command(args, cli.quiet),
        Command::Shade(args) => shade::shade_command(args),
        Command::Shader(args) => shader::shader_command(args),
        Command::Figure(args) => teach::figure_command(args, cli.quiet),
        Command::Explain(args) => teach::explain_command(args),
        Command::Merge(args) => scale::merge_command(args, cli.quiet),
        Command::Lab(args) => lab::lab_command(args, cli.quiet),
        Command::Bench(args) => bench::bench_command(args, cli.quiet),
        Command::Grade(args) => grade::grade_command(args, cli.quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) if signals::interrupted() => {
            eprintln!("illum: interrupted; the file being rendered was not written");
            ExitCode::from(signals::exit_code())
        }
        Err(f) => {
            // Not eprintln!, which panics when stderr is a closed pipe (`… 2>&1 | head`).
            use std::io::Write;
            if let Some(report) = &f.report {
                let _ = writeln!(std::io::stderr(), "{report:?}");
            }
            ExitCode::from(f.code)
        }
    }
}

/// The most worker threads `--threads` may ask for: four per core the machine runs at once, and
/// at least 64 (starting 100,000 threads took the machine down).
fn max_threads() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |c| c.get());
    (4 * cores).max(64)
}

fn render_command(args: &RenderArgs, quiet: bool) -> Result<(), Failure> {
    args.obj.check(args.scene.as_deref())?;
    if args.scale.is_scaled() {
        return scale::render_scaled(args, quiet);
    }
    let load_start = Instant::now();
    let mut scene = match &args.scene {
        _ if !args.scale.overrides.set.is_empty() => scale::load_overridden(args, quiet)?,
        Some(path) if is_obj(path) => {
            let text = obj_scene_text(path, args.dump_scene.as_deref(), args.obj, quiet)?;
            obj_scene_from_text(path, &text)?
        }
        Some(path) => {
            // Read once, within the limits (a FIFO or /dev/zero is refused), checked before the
            // dump is written.
            let limits = illum::Limits::cli();
            let text = illum::limits::read_scene_text(path, &limits).map_err(|e| {
                Failure::bad_input(miette::miette!("{}: cannot read: {e}", path.display()))
            })?;
            let base = path
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let scene =
                Scene::from_toml_with_limits(&path.display().to_string(), &text, base, &limits)
                    .map_err(Failure::bad_input)?;
            if let Some(dump) = &args.dump_scene {
                write_atomically(dump, text.as_bytes()).map_err(|e| {
                    Failure::failed(miette::miette!("{}: cannot write: {e}", dump.display()))
                })?;
            }
            scene
        }
        None => {
            if let Some(dump) = &args.dump_scene {
                return Err(Failure::bad_input(miette::miette!(
                    "--dump-scene {}: the built-in scene is scenes/phong-grid.toml; copy that instead",
                    dump.display()
                )));
            }
            Scene::phong_grid()
        }
    };
    let loaded = load_start.elapsed();
    if !quiet {
        for w in &scene.warnings {
            eprintln!("illum: warning: {w}");
        }
    }
    apply_options(args, &mut scene)?;
    if !args.passes.is_empty() {
        let passes = teach::parse_passes(&args.passes)?;
        let written = with_progress(scene.image.height, quiet, |options| {
            teach::render_with_passes(
                &scene,
                &passes,
                &args.output,
                compression_of(args.compression),
                options,
            )
        })?;
        if !quiet {
            let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
            eprintln!("illum: wrote {}", names.join(", "));
        }
        return Ok(());
    }
    let start = Instant::now();
    let compression = compression_of(args.compression);
    let (width, height) = (scene.image.width, scene.image.height);
    let (bytes, rendered) = with_progress(height, quiet, |options| {
        render_png_timed(&scene, options, compression)
    })
    .map_err(Failure::failed)?;
    let (rendered, encoded) = (rendered - start, start.elapsed());
    signals::write_unless_interrupted(&args.output, &bytes).map_err(|e| {
        Failure::failed(miette::miette!(
            "{}: cannot write: {e}",
            args.output.display()
        ))
    })?;
    if !quiet {
        eprintln!(
            "illum: wrote {} ({width}×{height}; loaded in {:.0} ms, rendered in {:.0} ms, \
             the PNG done {:.0} ms later)",
            args.output.display(),
            loaded.as_secs_f64() * 1e3,
            rendered.as_secs_f64() * 1e3,
            (encoded - rendered).as_secs_f64() * 1e3
        );
    }
    Ok(())
}

/// [`render_png`], and when its last row was done: the PNG is encoded while the render goes
/// on, so that is where "rendered" ends (the time of the return if no row was reported).
/// `options`' progress is passed on.
pub(crate) fn render_png_timed(
    scene: &Scene,
    options: &RenderOptions,
    compression: Compression,
) -> Result<(Vec<u8>, Instant), illum::render::RenderPngError> {
    let height = scene.image.height;
    let finished = std::sync::OnceLock::new();
    let progress = |rows: u32| {
        if let Some(p) = options.progress {
            p(rows);
        }
        if rows == height {
            let _ = finished.set(Instant::now());
        }
    };
    let options = RenderOptions {
        progress: Some(&progress),
        cancel: options.cancel,
    };
    let bytes = render_png(scene, &options, compression)?;
    let rendered = finished.get().copied().unwrap_or_else(Instant::now);
    Ok((bytes, rendered))
}

/// The options that change a loaded scene (--width, --height, --model, --backend), in one
/// place so that every way of rendering (plain, sweeps, regions) applies the same ones.
/// `--width`, `--height` and `--model`, shared by the commands that take them.
fn apply_size_and_model(
    scene: &mut Scene,
    width: Option<u32>,
    height: Option<u32>,
    model: Option<ModelArg>,
) -> Result<(), Failure> {
    if let Some(w) = width {
        scene.image.width = w;
    }
    if let Some(h) = height {
        scene.image.height = h;
    }
    if let Some(m) = model {
        scene
            .set_model(m.into())
            .map_err(|e| Failure::bad_input(miette::miette!("--model: {e}")))?;
    }
    Ok(())
}

fn apply_options(args: &RenderArgs, scene: &mut Scene) -> Result<(), Failure> {
    apply_size_and_model(scene, args.width, args.height, args.model)?;
    if let Some(b) = args.backend {
        scene.backend = b.into();
    }
    Ok(())
}

fn compression_of(c: CompressionArg) -> Compression {
    match c {
        CompressionArg::Fast => Compression::Fast,
        CompressionArg::Default => Compression::Default,
        CompressionArg::Best => Compression::Best,
    }
}

fn is_obj(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"))
}

/// [`obj_scene_text`]'s scene, read.
fn obj_scene_from_text(path: &Path, text: &str) -> Result<Scene, Failure> {
    Scene::from_toml(&format!("(scene for {})", path.display()), text).map_err(Failure::bad_input)
}

/// The text of [`illum::scene::obj_scene_toml`] framed as `obj` says, its model path absolute (and the dump, as
/// there). Unless `quiet`, a guess of an up axis other than y is noted on
/// stderr, with how to choose another.
fn obj_scene_text(
    path: &Path,
    dump: Option<&Path>,
    obj: ObjArgs,
    quiet: bool,
) -> Result<String, Failure> {
    let frame = illum::scene::ObjModelFrame::read(path, obj.up, obj.view).map_err(|e| match e {
        illum::scene::ObjFrameError::Mesh(e) => Failure::bad_input(mesh_report::mesh_report(e)),
        other => Failure::bad_input(other),
    })?;
    let up = frame.framing.up;
    if !quiet && up.reason != UpReason::Given && up.up != Axis::Y {
        eprintln!(
            "illum: {}: framed with {} up ({}); --up y to frame it y-up",
            path.display(),
            up.up,
            up.explain()
        );
    }
    let absolute = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_owned());
    let text = frame.scene_toml(&absolute.to_string_lossy());
    if let Some(dump) = dump {
        let dir = dump
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let dir = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_owned());
        let shown = absolute.strip_prefix(&dir).map_or_else(
            |_| absolute.to_string_lossy().into_owned(),
            |r| r.to_string_lossy().into_owned(),
        );
        let dumped = frame.scene_toml(&shown);
        write_atomically(dump, dumped.as_bytes()).map_err(|e| {
            Failure::failed(miette::miette!("{}: cannot write: {e}", dump.display()))
        })?;
    }
    Ok(text)
}

/// Run a render with a progress bar on stderr that appears only if the render takes longer than
/// a moment (and never with `--quiet` or when stderr is not a terminal).
fn with_progress<T>(rows: u32, quiet: bool, run: impl FnOnce(&RenderOptions) -> T) -> T {
    let bar = ProgressBar::with_draw_target(Some(u64::from(rows)), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{spinner} rendering [{bar:40}] {percent:>3}% {eta} left")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let start = Instant::now();
    let shown = AtomicBool::new(false);
    let progress = |done: u32| {
        if quiet {
            return;
        }
        if !shown.load(Ordering::Relaxed)
            && start.elapsed() > Duration::from_millis(300)
            && !shown.swap(true, Ordering::Relaxed)
        {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_position(u64::from(done));
    };
    let options = RenderOptions {
        progress: Some(&progress),
        cancel: Some(signals::stop_flag()),
    };
    // While the render runs it looks at the flag; outside it a signal exits at once.
    let out = signals::polling(|| run(&options));
    bar.finish_and_clear();
    out
}
