//! `illum bench`: the table, the JSON, the PNGs it writes, and its errors.

mod common;

use common::{illum, temp_dir};
use std::path::PathBuf;

const SMALL: &str = r#"
[image]
width = 64
height = 32

[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
fov_y = 40

[[light]]
kind = "point"
position = [5, 5, 5]
intensity = 1

[[object]]
kind = "sphere"
center = [0, 0, 0]
radius = 1
"#;

/// A directory laid out as the repository: `benches/scenes/` with two small scenes.
fn repo_like(name: &str) -> PathBuf {
    let d = temp_dir(name);
    std::fs::create_dir_all(d.join("benches/scenes")).unwrap();
    std::fs::write(d.join("benches/scenes/b.toml"), SMALL).unwrap();
    std::fs::write(
        d.join("benches/scenes/a.toml"),
        SMALL.replace("width = 64", "width = 48"),
    )
    .unwrap();
    d
}

#[test]
fn the_default_scenes_in_order_as_a_table() {
    let d = repo_like("table");
    let o = illum(&d, &["bench", "--runs", "2", "--threads", "1", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 5, "{out}");
    assert!(
        lines[0].contains("1 thread,") && lines[0].contains("2 runs"),
        "{out}"
    );
    // The instructions each kernel ran, as this CPU reports its features.
    #[cfg(target_arch = "x86_64")]
    let (shading, mesh, convert) = {
        let avx2 = std::arch::is_x86_feature_detected!("avx2");
        let fma = std::arch::is_x86_feature_detected!("fma");
        let avx512 = std::arch::is_x86_feature_detected!("avx512f");
        (
            if avx2 && fma { "avx2+fma" } else { "portable" },
            if avx512 { "avx512f" } else { "sse2" },
            if avx2 { "avx2" } else { "sse2" },
        )
    };
    #[cfg(target_arch = "x86_64")]
    assert_eq!(
        lines[1],
        format!(
            "# instructions: shading {shading}, packets sse2, BVH packets {mesh}, \
             8-bit conversion {convert}"
        ),
        "{out}"
    );
    let lines = [&lines[..1], &lines[2..]].concat();
    for word in [
        "scene",
        "size",
        "load",
        "render",
        "encode+write",
        "total",
        "Mrays/s",
    ] {
        assert!(lines[1].contains(word), "{out}");
    }
    assert!(lines[2].starts_with("benches/scenes/a.toml") && lines[2].contains("48x32"));
    assert!(lines[3].starts_with("benches/scenes/b.toml") && lines[3].contains("64x32"));
    assert!(o.stderr.is_empty(), "--quiet printed progress");
}

#[test]
fn json_with_every_run_and_the_pngs_in_the_output_dir() {
    let d = repo_like("json");
    let o = illum(
        &d,
        &[
            "bench",
            "benches/scenes/b.toml",
            "--runs",
            "3",
            "--json",
            "--output-dir",
            "out",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["runs"], 3);
    let sets = v["instruction_sets"].as_object().unwrap();
    assert_eq!(
        sets.keys().collect::<Vec<_>>(),
        ["8-bit conversion", "BVH packets", "packets", "shading"]
    );
    let scenes = v["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 1);
    let s = &scenes[0];
    assert_eq!(s["scene"], "benches/scenes/b.toml");
    assert_eq!(s["backend"], "raytrace");
    assert_eq!(
        (s["width"].as_u64(), s["height"].as_u64()),
        (Some(64), Some(32))
    );
    assert_eq!(s["camera_rays"], 64 * 32);
    for key in ["load_ms", "render_ms", "encode_write_ms", "total_ms"] {
        let runs = s["runs"][key].as_array().unwrap();
        assert_eq!(runs.len(), 3, "{key}");
        let mut sorted: Vec<f64> = runs.iter().map(|x| x.as_f64().unwrap()).collect();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(s[key].as_f64(), Some(sorted[1]), "{key} is not the median");
    }
    let png = std::fs::read(d.join("out/00-b.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    // The same bytes as `illum render` writes.
    let o = illum(
        &d,
        &["render", "benches/scenes/b.toml", "-o", "r.png", "--quiet"],
    );
    assert!(o.status.success());
    assert_eq!(std::fs::read(d.join("r.png")).unwrap(), png);
}

#[test]
fn backend_raster_renders_what_illum_render_backend_raster_writes() {
    let d = repo_like("backend");
    let o = illum(
        &d,
        &[
            "bench",
            "benches/scenes/b.toml",
            "--backend",
            "raster",
            "--runs",
            "1",
            "--json",
            "--output-dir",
            "out",
            "--quiet",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scenes"][0]["backend"], "raster");
    let png = std::fs::read(d.join("out/00-b.png")).unwrap();
    let render = |backend: &str, out: &str| {
        let args = [
            "render",
            "benches/scenes/b.toml",
            "--backend",
            backend,
            "-o",
            out,
        ];
        let o = illum(&d, &[&args[..], &["--quiet"]].concat());
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(d.join(out)).unwrap()
    };
    assert_eq!(render("raster", "r.png"), png);
    // The backend did change what was drawn (the rasterizer's spheres are tessellated).
    assert_ne!(render("raytrace", "t.png"), png);
}

#[test]
fn a_bad_scene_is_bad_input_and_no_scenes_dir_says_where_to_run() {
    let d = repo_like("bad");
    std::fs::write(d.join("bad.toml"), "[image]\nwidth = -1\n").unwrap();
    let o = illum(&d, &["bench", "bad.toml", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.toml"));
    let empty = temp_dir("empty");
    let o = illum(&empty, &["bench", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("benches/scenes"));
}
