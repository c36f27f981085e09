//! Texture filtering against a real peer and against a supersampled reference, on the
//! committed fixture `tests/fixtures/texture-quad/`: a 256 × 256 checkerboard (squares of 16
//! texels, bytes 0 and 255) on the plane y = 0, receding to the horizon, shaded ambient-only
//! with k_a = 1 so a pixel's byte is its filtered texel's.
//!
//! * **Mesa** (`gl.png`, llvmpipe's `GL_LINEAR_MIPMAP_LINEAR` through OSMesa, made by
//!   tools/gl-reference/texture_quad.py; its README gives the Mesa version). The filter
//!   footprints are not the same: GL takes one λ per 2 × 2 quad from the *larger* of the two
//!   uv-derivative lengths (the footprint's major axis), illum an isotropic ray cone stretched
//!   by 1/|cos θ|, so where the plane is seen at a grazing angle illum reads a finer level
//!   than GL. The differences sit in the band where the squares shrink through one to a few
//!   pixels (rows 80–132); at the horizon both are the uniform 0.5 of the coarse levels, and
//!   near the camera both magnify bilinearly.
//! * **16 × 16 supersampling** (`image.samples = 16`, each sample's cone 1/16 of the pixel's,
//!   so it reads the full-size level): the reference a one-sample filtered render is held to.
//!   Filtering blurs where the reference still resolves squares, so the per-pixel error in the
//!   far field is large by design; what must not be there is moiré, low-frequency structure
//!   the reference lacks, measured on 8 × 8 block means. Bilinear without mip levels, the same
//!   measure's failing case, shows it.

use illum::{render, Encoding, Limits, Scene};
use std::path::{Path, PathBuf};

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/texture-quad")
}

fn fixture_scene(overrides: &[&str]) -> Scene {
    let dir = fixture();
    let text = std::fs::read_to_string(dir.join("scene.toml")).unwrap();
    let overrides: Vec<illum::scene::Override> = overrides
        .iter()
        .map(|s| illum::scene::Override::parse(s).unwrap_or_else(|e| panic!("{e}")))
        .collect();
    let text = illum::scene::apply_overrides("scene.toml", &text, &overrides)
        .unwrap_or_else(|e| panic!("{e}"));
    Scene::from_toml_with_limits("scene.toml", &text, &dir, &Limits::cli())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// An 8-bit RGB PNG: its size and its pixels, row by row.
fn read_rgb(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    let rgb = buf[..info.buffer_size()]
        .chunks(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    (info.width, info.height, rgb)
}

fn rgb_of(scene: &Scene) -> Vec<[u8; 3]> {
    render(scene)
        .to_rgb8(Encoding::Linear)
        .chunks(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// The red channel (the quad is grey: all three are equal there).
fn red(rgb: &[[u8; 3]]) -> Vec<u8> {
    rgb.iter().map(|p| p[0]).collect()
}

fn red_of(scene: &Scene) -> Vec<u8> {
    red(&rgb_of(scene))
}

/// Mean and largest absolute difference over rows `rows`.
fn band(a: &[u8], b: &[u8], width: usize, rows: std::ops::Range<usize>) -> (f64, u8) {
    let (mut sum, mut max, mut n) = (0u64, 0u8, 0u64);
    for y in rows {
        for x in 0..width {
            let d = a[y * width + x].abs_diff(b[y * width + x]);
            sum += u64::from(d);
            max = max.max(d);
            n += 1;
        }
    }
    (sum as f64 / n as f64, max)
}

#[test]
fn the_checkerboard_to_the_horizon_agrees_with_llvmpipe_within_the_stated_bounds() {
    let (w, h, gl_rgb) = read_rgb(&fixture().join("gl.png"));
    let scene = fixture_scene(&[]);
    assert_eq!((scene.image.width, scene.image.height), (w, h));
    let ours_rgb = rgb_of(&scene);
    let w = w as usize;
    // Coverage: the background is (51, 102, 204), the quad grey; it covers rows 56–239 whole
    // (its far edge is at y = 55.94, the horizon at 55.66).
    for y in 0..h as usize {
        for x in 0..w {
            let covered = y >= 56;
            let grey = |p: [u8; 3]| p[0] == p[1] && p[1] == p[2];
            assert_eq!(
                grey(ours_rgb[y * w + x]),
                covered,
                "illum, pixel ({x}, {y})"
            );
            assert_eq!(
                grey(gl_rgb[y * w + x]),
                covered,
                "llvmpipe, pixel ({x}, {y})"
            );
            if !covered {
                assert_eq!(ours_rgb[y * w + x], [51, 102, 204]);
            }
        }
    }
    let (ours, gl) = (red(&ours_rgb), red(&gl_rgb));
    // The bounds, and what was measured when they were set, are in bounds.json, which the
    // live check (.ci/checks/gl-mesa.sh) holds a fresh llvmpipe picture to as well.
    let bounds: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture().join("bounds.json")).unwrap())
            .unwrap();
    let bands = bounds["bands"].as_array().unwrap();
    assert_eq!(bands.len(), 5);
    for b in bands {
        let name = b["name"].as_str().unwrap();
        let rows = b["rows"][0].as_u64().unwrap() as usize..b["rows"][1].as_u64().unwrap() as usize;
        let (mean_bound, max_bound) = (b["mean"].as_f64().unwrap(), b["max"].as_u64().unwrap());
        let (mean, max) = band(&ours, &gl, w, rows.clone());
        assert!(
            mean <= mean_bound && u64::from(max) <= max_bound,
            "{name} rows {rows:?}: mean {mean:.2} (bound {mean_bound}), max {max} (bound {max_bound})"
        );
    }
    // Where both are flat grey (GL's levels 5–8 hold 0.5, stored as 128), illum is 128 too.
    for x in 0..w {
        assert!(
            ours[60 * w + x].abs_diff(128) <= 1,
            "row 60, x = {x}: {}",
            ours[60 * w + x]
        );
    }
}

/// 8 × 8 block means of rows `rows`.
fn block_means(img: &[u8], width: usize, rows: std::ops::Range<usize>) -> Vec<f64> {
    let mut out = Vec::new();
    for by in rows.step_by(8) {
        for bx in (0..width).step_by(8) {
            let sum: u64 = (by..by + 8)
                .flat_map(|y| (bx..bx + 8).map(move |x| u64::from(img[y * width + x])))
                .sum();
            out.push(sum as f64 / 64.0);
        }
    }
    out
}

#[test]
fn one_filtered_sample_has_no_moire_against_sixteen_by_sixteen_supersampling() {
    let reference = red_of(&fixture_scene(&["image.samples=16"]));
    let filtered = red_of(&fixture_scene(&[]));
    let aliased = red_of(&fixture_scene(&[r#"shading.texture_filter="bilinear""#]));
    let w = 320;
    // The far field, rows 56–135 (ten rows of blocks), where a square is a pixel or less.
    let far = 56..136;
    let r = block_means(&reference, w, far.clone());
    let worst = |img: &[u8]| {
        let b = block_means(img, w, far.clone());
        let d: Vec<f64> = b.iter().zip(&r).map(|(x, y)| (x - y).abs()).collect();
        (
            d.iter().sum::<f64>() / d.len() as f64,
            d.iter().copied().fold(0.0, f64::max),
        )
    };
    // Measured: trilinear (1.54, 9.3), bilinear (8.3, 34.1) in bytes of block mean.
    let (mean, max) = worst(&filtered);
    assert!(
        mean < 2.5 && max < 12.0,
        "trilinear: block means off by {mean:.2} (max {max:.2})"
    );
    let (mean_aliased, max_aliased) = worst(&aliased);
    assert!(
        mean_aliased > 3.0 * mean && max_aliased > 25.0,
        "bilinear without mip levels should show moiré: {mean_aliased:.2} (max {max_aliased:.2})"
    );
    // The per-pixel far-field error is the filter's blur, reported, not a defect: measured
    // 22.9 mean in rows 80–132 (llvmpipe's own: 19.6).
    let (pixel_mean, _) = band(&filtered, &reference, w, 80..133);
    assert!(pixel_mean < 30.0, "rows 80–132: mean {pixel_mean:.2}");
    // Near the camera, magnified, the one sample is the reference's to within a byte on average.
    let (near_mean, _) = band(&filtered, &reference, w, 186..240);
    assert!(near_mean < 1.0, "rows 186–239: mean {near_mean:.2}");
}
