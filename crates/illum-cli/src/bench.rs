//! `illum bench`: render the committed benchmark scenes in-process, several times each, through
//! the library calls `illum render` makes (load and validate the scene, `render_png` with the
//! default fast compression, atomic write), and print the median time of each stage. The PNG is
//! compressed while the render goes on, so "render" ends when the last row is done and
//! "encode+write" is what is left of the encoding, and the write. `--backend` renders every
//! scene with the one backend named. Also the benchmark data that is too big to commit: the
//! 1,000,000-triangle mesh of `benches/scenes/mesh-1m.toml`, generated when missing
//! ([`ensure_bench_data`]).

use crate::Failure;
use illum::film::{write_atomically, Compression};
use illum::scene::Backend;
use illum::{RenderOptions, Scene};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where the benchmark scenes are, relative to the directory `illum bench` runs in.
const SCENES_DIR: &str = "benches/scenes";
/// The scene that uses the generated mesh.
const MESH_1M_SCENE: &str = "mesh-1m.toml";
/// The generated mesh, relative to the scenes' directory (as `mesh-1m.toml` refers to it).
const MESH_1M_OBJ: &str = "../../target/bench-data/displaced-sphere-1m.obj";
/// The mesh's tessellation: `SLICES` around, `STACKS` from pole to pole, so
/// `(STACKS − 1)·SLICES + 2 = 500,002` vertices and `2·SLICES·(STACKS − 1) = 1,000,000`
/// triangles.
const SLICES: usize = 1000;
const STACKS: usize = 501;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene files to benchmark (default: every *.toml in benches/scenes/, sorted).
    scenes: Vec<PathBuf>,
    /// Runs per scene; the table shows the medians.
    #[arg(long, default_value_t = 5, value_name = "N",
          value_parser = clap::value_parser!(u32).range(1..=10_000))]
    runs: u32,
    /// Where to write the PNGs, one per scene (default: a temporary directory, removed after).
    #[arg(long, value_name = "DIR")]
    output_dir: Option<PathBuf>,
    /// Print JSON (every run's times and the medians) instead of the table.
    #[arg(long)]
    json: bool,
    /// Visibility for every scene, `raytrace` or `raster`, as `illum render --backend` (default:
    /// each scene's `render.backend`).
    #[arg(long, value_enum, value_name = "B")]
    backend: Option<crate::BackendArg>,
    /// Only write the benchmark data that is not committed (the 1M-triangle mesh of
    /// benches/scenes/mesh-1m.toml, into target/bench-data/) if it is missing, and exit.
    #[arg(long)]
    prepare: bool,
}

/// One run's times in milliseconds.
#[derive(Clone, Copy, Default)]
struct Times {
    load: f64,
    render: f64,
    encode_write: f64,
    total: f64,
}

/// A scene's results.
struct Row {
    path: PathBuf,
    backend: Backend,
    width: u32,
    height: u32,
    /// Camera rays per render: width · height · samples².
    rays: u64,
    runs: Vec<Times>,
}

pub fn bench_command(args: &BenchArgs, quiet: bool) -> Result<(), Failure> {
    if args.prepare {
        let path = ensure_bench_data(Path::new(SCENES_DIR), quiet)?;
        if !quiet {
            eprintln!("illum bench: {} is ready", path.display());
        }
        return Ok(());
    }
    let scenes = if args.scenes.is_empty() {
        default_scenes()?
    } else {
        args.scenes.clone()
    };
    for scene in &scenes {
        if scene.file_name().is_some_and(|n| n == MESH_1M_SCENE) {
            let dir = scene.parent().unwrap_or(Path::new(""));
            ensure_bench_data(dir, quiet)?;
        }
    }
    let (dir, temporary) = match &args.output_dir {
        Some(d) => (d.clone(), false),
        None => (
            std::env::temp_dir().join(format!("illum-bench-{}", std::process::id())),
            true,
        ),
    };
    std::fs::create_dir_all(&dir)
        .map_err(|e| Failure::failed(miette::miette!("{}: cannot create: {e}", dir.display())))?;
    let backend = args.backend.map(Backend::from);
    let result = run_all(&scenes, args.runs, backend, &dir, quiet);
    if temporary {
        let _ = std::fs::remove_dir_all(&dir);
    }
    let rows = result?;
    let threads = rayon::current_num_threads();
    if args.json {
        println!("{}", json(&rows, threads, args.runs));
    } else {
        print!("{}", table(&rows, threads, args.runs));
    }
    Ok(())
}

/// Every `*.toml` of `benches/scenes/`, sorted.
fn default_scenes() -> Result<Vec<PathBuf>, Failure> {
    let entries = std::fs::read_dir(SCENES_DIR).map_err(|e| {
        Failure::bad_input(miette::miette!(
            "{SCENES_DIR}: cannot read: {e} (run `illum bench` in the repository's root, or \
             name the scene files)"
        ))
    })?;
    let mut scenes: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml") && p.is_file())
        .collect();
    scenes.sort();
    if scenes.is_empty() {
        return Err(Failure::bad_input(miette::miette!(
            "{SCENES_DIR}: no *.toml scenes"
        )));
    }
    Ok(scenes)
}

fn run_all(
    scenes: &[PathBuf],
    runs: u32,
    backend: Option<Backend>,
    dir: &Path,
    quiet: bool,
) -> Result<Vec<Row>, Failure> {
    let mut rows = Vec::with_capacity(scenes.len());
    for (k, path) in scenes.iter().enumerate() {
        if !quiet {
            eprintln!(
                "illum bench: [{}/{}] {} ({runs} runs)",
                k + 1,
                scenes.len(),
                path.display()
            );
        }
        let stem = path.file_stem().map_or_else(
            || format!("scene-{k}"),
            |s| s.to_string_lossy().into_owned(),
        );
        let output = dir.join(format!("{k:02}-{stem}.png"));
        let mut row = None;
        for _ in 0..runs {
            let (times, scene) = run_once(path, backend, &output)?;
            let row = row.get_or_insert_with(|| {
                let s = u64::from(scene.image.samples);
                Row {
                    path: path.clone(),
                    backend: scene.backend,
                    width: scene.image.width,
                    height: scene.image.height,
                    rays: u64::from(scene.image.width) * u64::from(scene.image.height) * s * s,
                    runs: Vec::new(),
                }
            });
            row.runs.push(times);
            // The scene (its meshes, BVHs) is dropped here, outside the timed part.
            drop(scene);
        }
        rows.extend(row);
    }
    Ok(rows)
}

/// One render of `path` to `output` (with `backend`, if given), as `illum render` does it.
fn run_once(
    path: &Path,
    backend: Option<Backend>,
    output: &Path,
) -> Result<(Times, Scene), Failure> {
    let start = Instant::now();
    let mut scene = Scene::load(path).map_err(Failure::bad_input)?;
    if let Some(b) = backend {
        scene.backend = b;
    }
    let loaded = Instant::now();
    let (bytes, rendered) =
        crate::render_png_timed(&scene, &RenderOptions::default(), Compression::Fast)
            .map_err(Failure::failed)?;
    write_atomically(output, &bytes)
        .map_err(|e| Failure::failed(miette::miette!("{}: cannot write: {e}", output.display())))?;
    let written = Instant::now();
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    let times = Times {
        load: ms(start, loaded),
        render: ms(loaded, rendered),
        encode_write: ms(rendered, written),
        total: ms(start, written),
    };
    Ok((times, scene))
}

/// The median (the mean of the middle two for an even count).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

impl Row {
    fn median_of(&self, f: impl Fn(&Times) -> f64) -> f64 {
        median(self.runs.iter().map(f).collect())
    }
    fn medians(&self) -> Times {
        Times {
            load: self.median_of(|t| t.load),
            render: self.median_of(|t| t.render),
            encode_write: self.median_of(|t| t.encode_write),
            total: self.median_of(|t| t.total),
        }
    }
    /// Million camera rays per second of the median render.
    fn mrays_per_s(&self) -> f64 {
        self.rays as f64 / (self.medians().render * 1e3)
    }
}

fn table(rows: &[Row], threads: usize, runs: u32) -> String {
    let names: Vec<String> = rows.iter().map(|r| r.path.display().to_string()).collect();
    let w = names
        .iter()
        .map(|n| n.chars().count())
        .max()
        .unwrap_or(0)
        .max(5);
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# illum bench: {threads} thread{}, medians of {runs} run{}; times in ms; Mrays/s = camera rays / render time",
        if threads == 1 { "" } else { "s" },
        if runs == 1 { "" } else { "s" }
    );
    let sets: Vec<String> = illum::render::instruction_sets()
        .iter()
        .map(|(kernel, set)| format!("{kernel} {set}"))
        .collect();
    let _ = writeln!(out, "# instructions: {}", sets.join(", "));
    let _ = writeln!(
        out,
        "{:<w$}  {:>11}  {:>9}  {:>9}  {:>12}  {:>9}  {:>8}",
        "scene", "size", "load", "render", "encode+write", "total", "Mrays/s"
    );
    for (row, name) in rows.iter().zip(&names) {
        let m = row.medians();
        let _ = writeln!(
            out,
            "{name:<w$}  {:>11}  {:>9.1}  {:>9.1}  {:>12.1}  {:>9.1}  {:>8.2}",
            format!("{}x{}", row.width, row.height),
            m.load,
            m.render,
            m.encode_write,
            m.total,
            row.mrays_per_s()
        );
    }
    out
}

fn json(rows: &[Row], threads: usize, runs: u32) -> String {
    let round = |x: f64| (x * 1e3).round() / 1e3;
    let scenes: Vec<serde_json::Value> = rows
        .iter()
        .map(|row| {
            let m = row.medians();
            let each = |f: fn(&Times) -> f64| -> Vec<f64> {
                row.runs.iter().map(|t| round(f(t))).collect()
            };
            serde_json::json!({
                "scene": row.path.display().to_string(),
                "backend": row.backend.keyword(),
                "width": row.width,
                "height": row.height,
                "camera_rays": row.rays,
                "load_ms": round(m.load),
                "render_ms": round(m.render),
                "encode_write_ms": round(m.encode_write),
                "total_ms": round(m.total),
                "mrays_per_s": round(row.mrays_per_s()),
                "runs": {
                    "load_ms": each(|t| t.load),
                    "render_ms": each(|t| t.render),
                    "encode_write_ms": each(|t| t.encode_write),
                    "total_ms": each(|t| t.total),
                },
            })
        })
        .collect();
    serde_json::json!({
        "threads": threads,
        "runs": runs,
        "compression": "fast",
        "instruction_sets": illum::render::instruction_sets()
            .iter()
            .map(|(kernel, set)| (kernel.to_string(), serde_json::json!(set)))
            .collect::<serde_json::Map<_, _>>(),
        "scenes": scenes,
    })
    .to_string()
}

/// Make sure the benchmark data that is not committed exists: the mesh of `mesh-1m.toml` in
/// `scenes_dir`, at `scenes_dir/../../target/bench-data/displaced-sphere-1m.obj` (the path the
/// scene gives, relative to itself). Generated deterministically when missing (about 38 MB);
/// returns its path.
///
/// # Errors
/// If the file cannot be written.
pub fn ensure_bench_data(scenes_dir: &Path, quiet: bool) -> Result<PathBuf, Failure> {
    let path = scenes_dir.join(MESH_1M_OBJ);
    if path.is_file() {
        return Ok(path);
    }
    if !quiet {
        eprintln!(
            "illum bench: writing {} (1,000,000 triangles)",
            path.display()
        );
    }
    let fail = |e: std::io::Error| {
        Failure::failed(miette::miette!("{}: cannot write: {e}", path.display()))
    };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(fail)?;
    }
    write_atomically(
        &path,
        illum::geometry::displaced_sphere_obj(SLICES, STACKS).as_bytes(),
    )
    .map_err(fail)?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_medians_of_odd_and_even_counts() {
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(vec![7.0]), 7.0);
    }

    #[test]
    fn the_full_mesh_has_a_million_triangles() {
        assert_eq!((STACKS - 1) * SLICES + 2, 500_002);
        assert_eq!(2 * SLICES * (STACKS - 1), 1_000_000);
    }
}
