//! Bad input never crashes: every file of `tests/data/obj-edge-cases/` and every mutated
//! variant of every example scene of `scenes/` is either rejected with a located, non-empty
//! message or accepted and rendered (a tiny image) without NaN, and never panics.
//!
//! The mutations are deterministic: for each line of each scene, the line deleted; and for each
//! `key = value` line, the value swapped for one of another type, for out-of-range and boundary
//! numbers, for NaN and the infinities, and for huge numbers (beyond f32, and the largest f32).

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use illum::mesh::mtl::parse_mtl;
use illum::mesh::obj::load_obj;
use illum::{render, Scene};

/// What a `key = value` line's value is replaced with.
const REPLACEMENTS: &[&str] = &[
    // Types swapped.
    "\"text\"",
    "true",
    "[]",
    "[1, 2]",
    "[1, 2, 3, 4]",
    "{ x = 1 }",
    "[\"a\", \"b\", \"c\"]",
    // Out of range and boundaries.
    "0",
    "-1",
    "-0.5",
    "100000",
    "[0, 0, 0]",
    "[-1, -1, -1]",
    // NaN and the infinities.
    "nan",
    "-inf",
    "inf",
    "[nan, 1, 1]",
    // Huge numbers: beyond f32 (infinite once read), the largest f32, beyond i64.
    "1e39",
    "-1e300",
    "3.4e38",
    "[3.4e38, 3.4e38, 3.4e38]",
    "99999999999999999999",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `sub` of the repository's root, which must exist: the data is committed.
fn data_dir(sub: &str) -> PathBuf {
    let dir = root().join(sub);
    assert!(
        dir.is_dir(),
        "test data folder {} is missing: it is part of the repository",
        dir.display()
    );
    dir
}

fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    out.sort();
    out
}

/// Every mutated variant of `text`, with a description of each.
fn mutants(text: &str) -> Vec<(String, String)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() || line.trim_start().starts_with('#') {
            continue;
        }
        let with = |replacement: Option<String>| {
            let mut v: Vec<String> = Vec::with_capacity(lines.len());
            for (j, l) in lines.iter().enumerate() {
                if j != i {
                    v.push((*l).to_owned());
                } else if let Some(r) = &replacement {
                    v.push(r.clone());
                }
            }
            v.join("\n")
        };
        out.push((format!("line {} deleted", i + 1), with(None)));
        // `key = value` (a trailing comment is dropped with the value).
        let Some((key, _)) = line.split_once(" = ") else {
            continue;
        };
        for r in REPLACEMENTS {
            out.push((
                format!("line {}: {} = {r}", i + 1, key.trim()),
                with(Some(format!("{key} = {r}"))),
            ));
        }
    }
    out
}

/// Render `scene` at most 8 × 8 with one sample; the first NaN pixel, if any.
fn tiny_render_nan(mut scene: Scene) -> Option<(u32, u32)> {
    scene.image.width = scene.image.width.min(8);
    scene.image.height = scene.image.height.min(6);
    scene.image.samples = 1;
    let film = render(&scene);
    film.pixels
        .iter()
        .position(|c| c.is_nan())
        .map(|i| (i as u32 % film.width, i as u32 / film.width))
}

#[derive(Default)]
struct Tally {
    rejected: usize,
    accepted: usize,
    failures: Vec<String>,
}

impl Tally {
    fn check(
        &mut self,
        what: &str,
        file: &str,
        run: impl FnOnce() -> Result<Option<(u32, u32)>, String>,
    ) {
        match catch_unwind(AssertUnwindSafe(run)) {
            Err(_) => self.failures.push(format!("{what}: panicked")),
            Ok(Err(message)) => {
                self.rejected += 1;
                if message.trim().is_empty() || !message.contains(file) {
                    self.failures.push(format!(
                        "{what}: the message `{message}` does not name {file}"
                    ));
                }
            }
            Ok(Ok(None)) => self.accepted += 1,
            Ok(Ok(Some((x, y)))) => {
                self.accepted += 1;
                self.failures
                    .push(format!("{what}: accepted, but pixel ({x}, {y}) is NaN"));
            }
        }
    }

    fn assert_clean(&self, what: &str) {
        assert!(
            self.failures.is_empty(),
            "{} of the {what} failed:\n{}",
            self.failures.len(),
            self.failures
                .iter()
                .take(20)
                .cloned()
                .collect::<Vec<_>>()
                .join("\n")
        );
    }
}

#[test]
fn every_mutant_of_every_example_scene_is_rejected_with_a_message_or_renders() {
    let scenes = files(&root().join("scenes"), "toml");
    assert!(scenes.len() >= 10, "the example scenes are missing");
    let mut tally = Tally::default();
    let mut count = 0;
    for path in &scenes {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(path).unwrap();
        let base = path.parent().unwrap();
        for (what, mutant) in mutants(&text) {
            count += 1;
            tally.check(
                &format!("{name}, {what}"),
                &name,
                || match Scene::from_toml_in(&name, &mutant, base) {
                    Ok(scene) => Ok(tiny_render_nan(scene)),
                    Err(e) => Err(e.to_string()),
                },
            );
        }
    }
    tally.assert_clean("scene mutants");
    // The mutations do bite: most are rejected, and some (deleting an optional key, a value
    // still in range) are accepted.
    assert!(count > 3000, "only {count} mutants");
    assert!(
        tally.rejected > count / 2 && tally.accepted > 100,
        "{} rejected, {} accepted of {count}",
        tally.rejected,
        tally.accepted
    );
    println!(
        "{count} scene mutants: {} rejected, {} accepted",
        tally.rejected, tally.accepted
    );
}

#[test]
fn every_obj_and_mtl_edge_case_loads_or_is_rejected_with_a_message() {
    let dir = data_dir("tests/data/obj-edge-cases");
    let mut tally = Tally::default();
    let objs = files(&dir, "obj");
    let mtls = files(&dir, "mtl");
    assert!(
        objs.len() >= 40 && mtls.len() >= 20,
        "the edge cases are missing"
    );
    for path in &objs {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // Through a scene, as a user's mesh: load, validate, render.
        let scene = format!(
            "[image]\nwidth = 8\nheight = 6\n[[light]]\nkind = \"directional\"\n\
             direction = [-1, -1, -1]\n[[object]]\nkind = \"mesh\"\npath = {:?}\n",
            path.display().to_string()
        );
        tally.check(&name, &name, || {
            let model = load_obj(path).map_err(|e| e.to_string())?;
            if model.triangles.is_empty() {
                return Ok(None);
            }
            match Scene::from_toml("edge.toml", &scene) {
                Ok(scene) => Ok(tiny_render_nan(scene)),
                Err(e) => Err(e.to_string()),
            }
        });
    }
    for path in &mtls {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        tally.check(&name, &name, || {
            let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
            parse_mtl(&path.display().to_string(), &text)
                .map(|_| None)
                .map_err(|e| e.to_string())
        });
    }
    tally.assert_clean("OBJ and MTL edge cases");
    assert!(tally.rejected >= 3, "the invalid edge cases are rejected");
}
