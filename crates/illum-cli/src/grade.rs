//! `illum grade`: compare a student's image with illum's render and say which term is wrong
//! (docs/grading.md). The grading itself is `illum::teach::grade`.

use crate::scale::SetArgs;
use crate::{with_progress, Failure};
use illum::film::{encode_rgb8, write_output, Compression};
use illum::scene::load_with_overrides;
use illum::teach::grade::{
    assignment, grade, render_variant, Mistake, StudentImage, Tolerance, Variant,
};
use illum::{Encoding, Scene};
use std::path::{Path, PathBuf};

/// Exit code when the image does not match (0 when it does; 1 and 2 are failures and bad
/// input, as for every command).
pub const EXIT_MISMATCH: u8 = 3;

/// The largest student image read, in bytes.
const MAX_IMAGE_BYTES: u64 = 512 * 1024 * 1024;

/// `illum grade`.
#[derive(clap::Args)]
#[command(
    after_help = "Exit status: 0 the image matches, 3 it does not, 2 bad input, 1 a \
failure (writing an output). See docs/grading.md for the catalogue of mistakes and the JSON."
)]
pub struct GradeArgs {
    /// The scene file (TOML) the student rendered.
    #[arg(required_unless_present = "make_assignment")]
    scene: Option<PathBuf>,
    /// The student's image: PNG, or PPM (P3 or P6), at the scene's size.
    #[arg(required_unless_present_any = ["make_assignment", "mistake"])]
    student: Option<PathBuf>,
    /// Print the report as JSON (schema in docs/grading.md).
    #[arg(long)]
    json: bool,
    /// Write a heat map of the difference as a PNG (×8, white from 32/255; edges blue).
    #[arg(long, value_name = "OUT.png")]
    heatmap: Option<PathBuf>,
    /// When an image matches: BYTES,PERCENT (default 2/255,0.5%): no pixel off by more than
    /// BYTES except on at most PERCENT of the pixels, on silhouettes and shadow edges.
    #[arg(long, value_name = "T", value_parser = Tolerance::parse)]
    tolerance: Option<Tolerance>,
    /// Write Gradescope's autograder results.json: one test per part of the equation.
    #[arg(long, value_name = "results.json")]
    gradescope: Option<PathBuf>,
    /// Write a scene in which the catalogue's mistakes all look different, and report its
    /// weakest pair (no grading; `-` prints it).
    #[arg(long, value_name = "OUT.toml", conflicts_with_all = ["student", "json", "heatmap", "gradescope", "tolerance"])]
    make_assignment: Option<PathBuf>,
    /// With --make-assignment: start from this scene instead of the built-in assignment, add
    /// what it lacks (sRGB, shadows, a depth cue, an attenuated light with an ambient, a back
    /// light, a coloured material, …), write it and report the pairs it still cannot tell
    /// apart (exit 3 if any).
    #[arg(long, value_name = "SCENE", requires = "make_assignment")]
    from: Option<PathBuf>,
    /// Instead of grading, render the scene as a renderer with these mistakes would
    /// (comma-separated ids; `exponent-wrong` takes its factor as `exponent-wrong:0.5`) to the
    /// --output PNG: what each mistake looks like.
    #[arg(long, value_name = "IDS", value_delimiter = ',', requires = "output",
          conflicts_with_all = ["student", "json", "heatmap", "gradescope", "tolerance", "make_assignment"])]
    mistake: Vec<String>,
    /// The PNG --mistake writes.
    #[arg(short, long, value_name = "OUT.png", requires = "mistake")]
    output: Option<PathBuf>,
    /// --set KEY=VALUE overrides, applied to the scene before it is rendered.
    #[command(flatten)]
    overrides: SetArgs,
}

fn load(path: &Path, overrides: &SetArgs) -> Result<(Scene, String), Failure> {
    let limits = illum::Limits::cli();
    let text = illum::limits::read_scene_text(path, &limits)
        .map_err(|e| Failure::bad_input(miette::miette!("{}: cannot read: {e}", path.display())))?;
    let base = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let done = load_with_overrides(
        &path.display().to_string(),
        &text,
        base,
        &overrides.overrides()?,
    )
    .map_err(Failure::bad_input)?;
    Ok((done.scene, done.text))
}

pub fn grade_command(args: &GradeArgs, quiet: bool) -> Result<(), Failure> {
    if let Some(out) = &args.make_assignment {
        return make_assignment(args, out, quiet);
    }
    if let (Some(scene_path), Some(out)) = (&args.scene, &args.output) {
        return render_mistakes(scene_path, &args.mistake, out, &args.overrides);
    }
    let (Some(scene_path), Some(student_path)) = (&args.scene, &args.student) else {
        return Err(Failure::bad_input(miette::miette!(
            "expected SCENE.toml STUDENT.png (or --make-assignment OUT.toml)"
        )));
    };
    let (scene, _) = load(scene_path, &args.overrides)?;
    let student = StudentImage::read(
        student_path,
        scene.image.width,
        scene.image.height,
        MAX_IMAGE_BYTES,
    )
    .map_err(Failure::bad_input)?;
    let tolerance = args.tolerance.unwrap_or_default();
    let report = with_progress(scene.image.height, quiet, |options| {
        grade(&scene, &student, tolerance, options)
    })
    .map_err(Failure::failed)?;
    if let Some(path) = &args.heatmap {
        let png = encode_rgb8(
            report.width,
            report.height,
            &report.heatmap(),
            Encoding::Linear,
            Compression::Fast,
        )
        .map_err(Failure::failed)?;
        write_output(path, &png).map_err(|e| {
            Failure::failed(miette::miette!("{}: cannot write: {e}", path.display()))
        })?;
    }
    if let Some(path) = &args.gradescope {
        let json = serde_json::to_string_pretty(&report.gradescope(&scene.grading))
            .map_err(|e| Failure::failed(miette::miette!("{e}")))?;
        write_output(path, json.as_bytes()).map_err(|e| {
            Failure::failed(miette::miette!("{}: cannot write: {e}", path.display()))
        })?;
    }
    let text = if args.json {
        let mut value =
            serde_json::to_value(&report).map_err(|e| Failure::failed(miette::miette!("{e}")))?;
        value["scene"] = serde_json::Value::String(scene_path.display().to_string());
        serde_json::to_string_pretty(&value).map_err(|e| Failure::failed(miette::miette!("{e}")))?
    } else {
        report.to_text()
    };
    crate::print_stdout(&text);
    if report.matches() {
        Ok(())
    } else {
        Err(Failure::quiet(EXIT_MISMATCH))
    }
}

fn make_assignment(args: &GradeArgs, out: &Path, quiet: bool) -> Result<(), Failure> {
    let (scene, text, added) = match &args.from {
        Some(path) => {
            // The scene as given (with --set), then what it lacks added, and checked again.
            let (given, text) = load(path, &args.overrides)?;
            let (proposed, added) = assignment::augment(&given, &text)
                .map_err(|e| Failure::failed(miette::miette!("{e}")))?;
            let base = path
                .parent()
                .filter(|d| !d.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            let scene = Scene::from_toml_in(&path.display().to_string(), &proposed, base)
                .map_err(Failure::failed)?;
            (scene, proposed, added)
        }
        None => {
            let done = load_with_overrides(
                "the built-in assignment",
                assignment::ASSIGNMENT,
                Path::new("."),
                &args.overrides.overrides()?,
            )
            .map_err(Failure::bad_input)?;
            (done.scene, done.text, Vec::new())
        }
    };
    if !quiet {
        eprintln!(
            "illum grade: rendering the {} mistakes of the catalogue at {}×{}",
            illum::teach::grade::Mistake::ALL.len(),
            scene.image.width,
            scene.image.height
        );
    }
    let separation = assignment::separation(&scene);
    let mut report = String::new();
    if !added.is_empty() {
        report += "added to the scene:\n";
        for a in &added {
            report += &format!("  {a}\n");
        }
    }
    report += &separation.to_text();
    if out == Path::new("-") {
        crate::print_stdout(&text);
        eprint!("{report}");
    } else {
        print!("{report}");
        write_output(out, text.as_bytes()).map_err(|e| {
            Failure::failed(miette::miette!("{}: cannot write: {e}", out.display()))
        })?;
        println!("wrote {}", out.display());
    }
    if separation.separates_all() {
        Ok(())
    } else {
        Err(Failure::quiet(EXIT_MISMATCH))
    }
}

fn render_mistakes(
    scene_path: &Path,
    ids: &[String],
    out: &Path,
    overrides: &SetArgs,
) -> Result<(), Failure> {
    let (scene, _) = load(scene_path, overrides)?;
    let mut variant = Variant::default();
    for id in ids {
        let m =
            Mistake::parse(id).map_err(|e| Failure::bad_input(miette::miette!("--mistake {e}")))?;
        variant.mistakes.push(m);
    }
    let integrator = illum::integrator::Integrator::new(&scene);
    let pixels: Vec<u32> = (0..scene.image.width * scene.image.height).collect();
    let bytes: Vec<u8> = render_variant(&scene, &integrator, &variant, &pixels)
        .into_iter()
        .flatten()
        .collect();
    let png = encode_rgb8(
        scene.image.width,
        scene.image.height,
        &bytes,
        scene.image.encoding,
        Compression::Fast,
    )
    .map_err(Failure::failed)?;
    write_output(out, &png)
        .map_err(|e| Failure::failed(miette::miette!("{}: cannot write: {e}", out.display())))
}
