//! The teaching commands: `illum figure`, `illum explain`, and `illum render --passes`.

use crate::{Failure, ModelArg};
use illum::film::{encode_exr, encode_png, write_output, Compression, Film};
use illum::teach::passes::{render_passes, Pass};
use illum::{RenderOptions, Scene};
use std::path::{Path, PathBuf};

/// `illum figure`.
#[derive(clap::Args)]
pub struct FigureArgs {
    /// The figure's name (see --list).
    name: Option<String>,
    /// List the figures and what each shows.
    #[arg(long)]
    list: bool,
    /// Where to write the PNG (default: NAME.png); the caption goes beside it as NAME.txt.
    #[arg(short, long, value_name = "FILE")]
    output: Option<PathBuf>,
}

/// `illum explain`.
#[derive(clap::Args)]
pub struct ExplainArgs {
    /// The scene file (TOML) or OBJ model; without one, the built-in Phong grid.
    scene: Option<PathBuf>,
    /// The pixel: column,row (0,0 is the top left).
    #[arg(long, value_name = "X,Y", value_parser = parse_pixel)]
    pixel: (u32, u32),
    /// Print JSON for programs instead of text.
    #[arg(long)]
    json: bool,
    /// Image width (overrides the scene).
    #[arg(long, value_name = "W", value_parser = clap::value_parser!(u32).range(1..=32768))]
    width: Option<u32>,
    /// Image height (overrides the scene).
    #[arg(long, value_name = "H", value_parser = clap::value_parser!(u32).range(1..=32768))]
    height: Option<u32>,
    /// Shading model (overrides the scene).
    #[arg(long, value_enum, value_name = "M")]
    model: Option<ModelArg>,
    /// --up and --view, for an OBJ model, as `render` takes them.
    #[command(flatten)]
    obj: crate::ObjArgs,
}

fn parse_pixel(s: &str) -> Result<(u32, u32), String> {
    let (x, y) = s
        .split_once(',')
        .ok_or_else(|| format!("`{s}`: expected X,Y (two integers, e.g. 480,270)"))?;
    let p = |t: &str| {
        t.trim()
            .parse::<u32>()
            .map_err(|_| format!("`{s}`: expected X,Y (two non-negative integers)"))
    };
    Ok((p(x)?, p(y)?))
}

pub fn figure_command(args: &FigureArgs, quiet: bool) -> Result<(), Failure> {
    let figures = illum::figures::all();
    if args.list || args.name.is_none() {
        for f in &figures {
            println!("{:<18} {}", f.name, f.title);
        }
        if args.name.is_none() && !args.list {
            eprintln!("illum figure: name a figure to render it, e.g. `illum figure phong-grid`");
        }
        return Ok(());
    }
    let name = args.name.as_deref().unwrap_or_default();
    let Some(figure) = illum::figures::get(name) else {
        let names: Vec<&str> = figures.iter().map(|f| f.name).collect();
        return Err(Failure::bad_input(miette::miette!(
            "no figure is called `{name}`: expected one of {}",
            names.join(", ")
        )));
    };
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{name}.png")));
    let film = illum::figures::render_figure(&figure, &RenderOptions::default())
        .map_err(Failure::failed)?;
    let encoding = figure.panels[0].image.encoding;
    let png = encode_png(&film, encoding, Compression::Fast).map_err(Failure::failed)?;
    write(&out, &png)?;
    let caption = format!("{}\n\n{}\n", figure.title, figure.caption);
    write(&out.with_extension("txt"), caption.as_bytes())?;
    if !quiet {
        eprintln!(
            "illum: wrote {} and its caption {}",
            out.display(),
            out.with_extension("txt").display()
        );
    }
    Ok(())
}

pub fn explain_command(args: &ExplainArgs) -> Result<(), Failure> {
    args.obj.check(args.scene.as_deref())?;
    let mut scene = match &args.scene {
        Some(p) if crate::is_obj(p) => {
            let text = crate::obj_scene_text(p, None, args.obj, true)?;
            crate::obj_scene_from_text(p, &text)?
        }
        Some(p) => Scene::load(p).map_err(Failure::bad_input)?,
        None => Scene::phong_grid(),
    };
    crate::apply_size_and_model(&mut scene, args.width, args.height, args.model)?;
    let (x, y) = args.pixel;
    if x >= scene.image.width || y >= scene.image.height {
        return Err(Failure::bad_input(miette::miette!(
            "--pixel {x},{y} is outside the {}×{} image",
            scene.image.width,
            scene.image.height
        )));
    }
    let e = illum::explain::explain(&scene, x, y);
    if args.json {
        let text = serde_json::to_string_pretty(&e)
            .map_err(|err| Failure::failed(miette::miette!("cannot write JSON: {err}")))?;
        println!("{text}");
    } else {
        print!("{}", e.to_text());
    }
    Ok(())
}

/// Parse `--passes` names; a pass named twice is an error (its file and its EXR layer would
/// be written twice).
pub fn parse_passes(names: &[String]) -> Result<Vec<Pass>, Failure> {
    let mut passes: Vec<Pass> = Vec::new();
    for n in names {
        let pass = Pass::from_name(n.trim()).ok_or_else(|| {
            let all: Vec<&str> = Pass::ALL.iter().map(|p| p.name()).collect();
            Failure::bad_input(miette::miette!(
                "--passes: no pass is called `{n}`: expected some of {}",
                all.join(", ")
            ))
        })?;
        if passes.contains(&pass) {
            return Err(Failure::bad_input(miette::miette!(
                "--passes: `{}` is named twice: expected each pass once",
                pass.name()
            )));
        }
        passes.push(pass);
    }
    Ok(passes)
}

/// Render `scene` with `passes`: the beauty image at `out`, each pass as `OUT-NAME.png`, and
/// all of them as layers of one float `OUT.exr`.
pub fn render_with_passes(
    scene: &Scene,
    passes: &[Pass],
    out: &Path,
    compression: Compression,
    options: &RenderOptions,
) -> Result<Vec<PathBuf>, Failure> {
    if out == Path::new("-") {
        return Err(Failure::bad_input(miette::miette!(
            "-o -: --passes writes several files named after -o: expected a file name"
        )));
    }
    let result = render_passes(scene, passes, options).map_err(Failure::failed)?;
    // Everything is encoded before anything is written, so a failure leaves no part behind.
    let mut files: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    let png =
        encode_png(&result.beauty, scene.image.encoding, compression).map_err(Failure::failed)?;
    files.push((out.to_owned(), png));
    let stem = out
        .file_stem()
        .map_or("illum".into(), |s| s.to_string_lossy().into_owned());
    for (pass, film) in &result.passes {
        let path = out.with_file_name(format!("{stem}-{}.png", pass.name()));
        let shown = displayable(*pass, film);
        let png = encode_png(&shown, scene.image.encoding, compression).map_err(Failure::failed)?;
        files.push((path, png));
    }
    let mut layers: Vec<(&str, &Film)> = vec![("beauty", &result.beauty)];
    layers.extend(result.passes.iter().map(|(p, f)| (p.name(), f)));
    let exr = encode_exr(&layers).map_err(|e| Failure::failed(miette::miette!("{e}")))?;
    files.push((out.with_extension("exr"), exr));
    for (path, bytes) in &files {
        if crate::signals::interrupted() {
            return Err(Failure::failed(miette::miette!(
                "interrupted before writing"
            )));
        }
        write(path, bytes)?;
    }
    Ok(files.into_iter().map(|(p, _)| p).collect())
}

/// A pass as a picture: colours as they are, normals mapped from [−1, 1] to [0, 1], depth
/// scaled by its maximum.
fn displayable(pass: Pass, film: &Film) -> Film {
    let mut f = film.clone();
    match pass {
        Pass::Normal => {
            for p in &mut f.pixels {
                if *p != illum_shading::Vec3A::ZERO {
                    *p = 0.5 * (*p + 1.0);
                }
            }
        }
        Pass::Depth => {
            let max = f.pixels.iter().map(|p| p.x).fold(0.0f32, f32::max);
            if max > 0.0 {
                for p in &mut f.pixels {
                    *p /= max;
                }
            }
        }
        _ => {}
    }
    f
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), Failure> {
    write_output(path, bytes)
        .map_err(|e| Failure::failed(miette::miette!("{}: cannot write: {e}", path.display())))
}
