//! Textures against closed forms: a texel of known value lands on the pixel the uv
//! arithmetic predicts, the sRGB curve, the v-flip, `-o`/`-s`, mip levels of odd sizes, normal
//! maps that leave N alone or tilt it by a computed angle, a cut-out's shadow, MTL maps and
//! their warnings. The textures are the generated set in scenes/textures/
//! (tools/textures/make_textures.py), whose texel values are known by construction.

use glam::{Vec2, Vec3A, Vec4};
use illum::texture::{
    footprint, perturb_normal, Filter, MapKind, MapOptions, Maps, Selection, SurfaceUv, Texture,
    TextureMap,
};
use illum::{render, Limits, Scene};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scene_in(dir: &Path, text: &str) -> Scene {
    Scene::from_toml_with_limits("t.toml", text, dir, &Limits::cli())
        .unwrap_or_else(|e| panic!("{e}"))
}

/// A byte as the linear encoding makes it: round half away from zero of 255·v.
fn byte(v: f32) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0 + 0.5).floor() as u8
}

/// An orthographic 64 × 64 view of the square [−4, 4]² on z = 0, one pixel 1/8 unit, shaded
/// ambient-only with I_a = 1 (then `rest`: materials and objects).
fn ambient_view(filter: &str, rest: &str) -> String {
    format!(
        r#"
[image]
width = 64
height = 64
encoding = "linear"
[camera]
projection = "orthographic"
eye = [0, 0, 10]
look_at = [0, 0, 0]
height = 8
[shading]
model = "ambient"
ambient = 1
texture_filter = "{filter}"
{rest}"#
    )
}

/// [`ambient_view`] of a quad covering the view with k_a = 1, so a pixel is its texel
/// (linear encoding).
fn quad_scene(map: &str, filter: &str) -> String {
    ambient_view(
        filter,
        &format!(
            r#"
[material.t]
ka = 1
kd = 0
map_kd = {map}
[[object]]
kind = "mesh"
material = "t"
obj = """
v -4 -4 0
v 4 -4 0
v 4 4 0
v -4 4 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 1/1 2/2 3/3
f 1/1 3/3 4/4
"""
"#
        ),
    )
}

/// ramp-5x3.png: texel (i, j), column i from the left and row j from the top, is the bytes
/// (50 i, 100 j, 200).
fn ramp(i: u32, j: u32) -> [u8; 3] {
    [50 * i as u8, 100 * j as u8, 200]
}

#[test]
fn a_texel_lands_on_the_pixel_the_uv_arithmetic_predicts_v_flipped() {
    // Pixel (x, y)'s centre is at u = (x + ½)/64, v = 1 − (y + ½)/64 on the quad (vt (0, 0) at
    // the bottom-left corner), so nearest picks column ⌊5u⌋ and row ⌊3(1 − v)⌋: the top rows of
    // the image show the texture's top row (OBJ's v = 0 is the image's bottom row).
    let dir = root().join("scenes");
    let text = quad_scene(
        r#"{ file = "textures/ramp-5x3.png", colorspace = "linear" }"#,
        "nearest",
    );
    let film = render(&scene_in(&dir, &text));
    let rgb = film.to_rgb8(illum::Encoding::Linear);
    for y in 0..64u32 {
        for x in 0..64u32 {
            let (i, j) = ((5 * (2 * x + 1)) / 128, (3 * (2 * y + 1)) / 128);
            let k = ((y * 64 + x) * 3) as usize;
            assert_eq!(rgb[k..k + 3], ramp(i, j), "pixel ({x}, {y})");
        }
    }
}

#[test]
fn bilinear_at_a_texel_centre_is_the_texel_and_between_two_the_mean() {
    // Magnified (λ = log₂(⅛ · √(5·3/64)) < 0), bilinear at the full-size level. Texel (1, 1)'s
    // centre u = 1.5/5 = 0.3, v = 1 − 1.5/3 = 0.5 → x = −4 + 8·0.3 = −1.6, y = 0; the pixel
    // whose centre is there does not exist on a 1/8 grid, so ask the integrator directly.
    let dir = root().join("scenes");
    let text = quad_scene(
        r#"{ file = "textures/ramp-5x3.png", colorspace = "linear" }"#,
        "bilinear",
    );
    let scene = scene_in(&dir, &text);
    let integ = illum::integrator::Integrator::new(&scene);
    // Image position of world (x, y): px = (x + 4)·8, py = (4 − y)·8.
    let at = |x: f32, y: f32| integ.color_at((x + 4.0) * 8.0, (4.0 - y) * 8.0);
    let c = at(-1.6, 0.0);
    let t = ramp(1, 1).map(|b| b as f32 / 255.0);
    assert!((c - Vec3A::from_array(t)).abs().max_element() < 1e-5, "{c}");
    // Half way between the centres of texels (1, 1) and (2, 1): u = 0.4.
    let c = at(-0.8, 0.0);
    let mean = Vec3A::new(75.0, 100.0, 200.0) / 255.0;
    assert!((c - mean).abs().max_element() < 1e-5, "{c}");
}

#[test]
fn colour_maps_decode_from_srgb_and_the_override_reads_them_linear() {
    // The same file, decoded by the sRGB curve ((e + 0.055)/1.055)^2.4 (e > 0.04045), written
    // here independently of the library: ramp texel (2, 1) = (100, 100, 200) → linear
    // (0.12744, 0.12744, 0.57758) → bytes (32, 32, 147).
    let decode = |b: u8| {
        let e = f64::from(b) / 255.0;
        if e <= 0.04045 {
            e / 12.92
        } else {
            ((e + 0.055) / 1.055).powf(2.4)
        }
    };
    assert_eq!(
        [100u8, 100, 200].map(|b| (decode(b) * 255.0 + 0.5).floor() as u8),
        [32, 32, 147]
    );
    let dir = root().join("scenes");
    let srgb = render(&scene_in(
        &dir,
        &quad_scene(r#""textures/ramp-5x3.png""#, "nearest"),
    ));
    let linear = render(&scene_in(
        &dir,
        &quad_scene(
            r#"{ file = "textures/ramp-5x3.png", colorspace = "linear" }"#,
            "nearest",
        ),
    ));
    // Pixel (30, 30): column ⌊5·60.5/64⌋... = (5·61)/128 = 2, row (3·61)/128 = 1.
    let (s, l) = (srgb.get(30, 30), linear.get(30, 30));
    for c in 0..3 {
        let b = ramp(2, 1)[c];
        assert!((l.to_array()[c] - b as f32 / 255.0).abs() < 1e-6);
        assert!(
            (s.to_array()[c] as f64 - decode(b)).abs() < 1e-6,
            "{s} vs {b}"
        );
    }
}

#[test]
fn offset_and_scale_move_the_texture_as_the_mtl_spec_says() {
    // (u, v) ← (u, v)·s + o: with o = (0.2, 0), column ⌊5(u + 0.2)⌋ mod 5 = ⌊5u⌋ + 1 (mod 5);
    // with s = (2, 1), ⌊10u⌋ mod 5.
    let dir = root().join("scenes");
    let shifted = render(&scene_in(
        &dir,
        &quad_scene(
            r#"{ file = "textures/ramp-5x3.png", colorspace = "linear", offset = [0.2, 0] }"#,
            "nearest",
        ),
    ))
    .to_rgb8(illum::Encoding::Linear);
    let scaled = render(&scene_in(
        &dir,
        &quad_scene(
            r#"{ file = "textures/ramp-5x3.png", colorspace = "linear", scale = [2, 1] }"#,
            "nearest",
        ),
    ))
    .to_rgb8(illum::Encoding::Linear);
    for y in [3u32, 31, 60] {
        for x in [1u32, 10, 13, 26, 40, 63] {
            let k = ((y * 64 + x) * 3) as usize;
            let u = (2 * x + 1) as f64 / 128.0;
            let j = (3 * (2 * y + 1)) / 128;
            let col = |u: f64| ((5.0 * u).floor() as i64).rem_euclid(5) as u32;
            // Texel centres are never at a pixel centre here, so the floors are exact.
            assert_eq!(
                shifted[k..k + 3],
                ramp(col(u + 0.2), j),
                "offset, pixel ({x}, {y})"
            );
            assert_eq!(
                scaled[k..k + 3],
                ramp(col(2.0 * u), j),
                "scale, pixel ({x}, {y})"
            );
        }
    }
}

#[test]
fn mip_levels_of_odd_sizes_are_exact_box_averages() {
    // 5 × 3 → 2 × 1 → 1 × 1. Level 1's texel (0, 0) covers columns [0, 2.5) and all three
    // rows: red = (0.4·0 + 0.4·50 + 0.2·100)/255 = 40/255, green = (0 + 100 + 200)/3/255 =
    // 100/255, blue 200/255; texel (1, 0): red = (0.2·100 + 0.4·150 + 0.4·200)/255 = 160/255.
    let texels: Vec<Vec4> = (0..3)
        .flat_map(|j| (0..5).map(move |i| (i, j)))
        .map(|(i, j)| {
            let [r, g, b] = ramp(i, j);
            Vec4::new(r as f32, g as f32, b as f32, 255.0) / 255.0
        })
        .collect();
    let t = Texture::from_linear(5, 3, texels, false, "ramp");
    let levels = t.levels();
    assert_eq!(
        levels
            .iter()
            .map(|l| (l.width, l.height))
            .collect::<Vec<_>>(),
        [(5, 3), (2, 1), (1, 1)]
    );
    let close = |a: Vec4, b: [f32; 3]| {
        (Vec3A::new(a.x, a.y, a.z) * 255.0 - Vec3A::from_array(b))
            .abs()
            .max_element()
            < 1e-3
    };
    assert!(
        close(levels[1].texel(0, 0), [40.0, 100.0, 200.0]),
        "{}",
        levels[1].texel(0, 0)
    );
    assert!(
        close(levels[1].texel(1, 0), [160.0, 100.0, 200.0]),
        "{}",
        levels[1].texel(1, 0)
    );
    // The 1 × 1 level is the mean of everything: red (0 + 50 + … + 200)/5 = 100.
    assert!(close(levels[2].texel(0, 0), [100.0, 100.0, 200.0]));
}

#[test]
fn the_level_of_detail_follows_the_footprint() {
    // 256 × 256 over one unit: a footprint of 1/256 is one texel (λ = 0); each doubling is
    // one level more; a -s 2 2 scale (two repeats per unit) is one level more again.
    let t = Arc::new(Texture::from_linear(
        256,
        256,
        vec![Vec4::ONE; 256 * 256],
        false,
        "t",
    ));
    let mut map = TextureMap {
        texture: t,
        options: MapOptions::default(),
    };
    assert_eq!(footprint::lod(1.0 / 256.0, 1.0, &map), 0.0);
    assert_eq!(footprint::lod(1.0 / 64.0, 1.0, &map), 2.0);
    map.options.scale = Vec2::splat(2.0);
    assert_eq!(footprint::lod(1.0 / 64.0, 1.0, &map), 3.0);
    // Seen at 60° the footprint doubles along the slope.
    assert!((footprint::on_surface(0.5, 0.5) - 1.0).abs() < 1e-7);
}

fn one_texel_map(kind: MapKind, t: Vec4) -> Maps {
    let mut maps = Maps::new(true);
    let texture = Arc::new(Texture::from_linear(1, 1, vec![t], false, "t"));
    maps.set(
        kind,
        TextureMap {
            texture,
            options: MapOptions::default(),
        },
    );
    maps
}

#[test]
fn a_flat_normal_map_texel_leaves_n_and_a_tilted_one_turns_it_by_the_computed_angle() {
    let at = SurfaceUv {
        uv: Vec2::splat(0.5),
        density: 1.0,
        tangent: Vec3A::X,
        bitangent: Vec3A::Y,
    };
    let n = Vec3A::Z;
    let tilt = |t: Vec4| {
        perturb_normal(
            &one_texel_map(MapKind::Norm, t),
            n,
            1.0,
            &at,
            0.0,
            Filter::Trilinear,
            Selection::All,
            None,
        )
    };
    // (0.5, 0.5, 1) decodes to (0, 0, 1): N itself.
    assert_eq!(tilt(Vec4::new(0.5, 0.5, 1.0, 1.0)), n);
    // (0.5 + 0.5 sin 30°, 0.5, 0.5 + 0.5 cos 30°) is 30° towards +u: with L = (sin 30°, 0,
    // cos 30°) (the light along the tilted normal), N·L goes from cos 30° = 0.866025 to 1.
    let (s, c) = (30f32.to_radians().sin(), 30f32.to_radians().cos());
    let n2 = tilt(Vec4::new(0.5 + 0.5 * s, 0.5, 0.5 + 0.5 * c, 1.0));
    let l = Vec3A::new(s, 0.0, c);
    assert!((n.dot(l) - 0.866_025).abs() < 1e-6);
    assert!((n2.dot(l) - 1.0).abs() < 1e-6, "{n2}");
    // Switched off, the map does nothing.
    let off = perturb_normal(
        &one_texel_map(MapKind::Norm, Vec4::new(1.0, 0.5, 0.5, 1.0)),
        n,
        1.0,
        &at,
        0.0,
        Filter::Trilinear,
        Selection::None,
        None,
    );
    assert_eq!(off, n);
}

/// A wall z = 0 facing the camera (e_u = +x, e_v = +y), lit by a directional light of 0.6
/// along −z (L = +z), Lambert with k_d = 1: I = 0.6 (N·L), byte 153 for N·L = 1.
fn lit_wall(norm: &str) -> String {
    format!(
        r#"
[image]
width = 8
height = 8
encoding = "linear"
[camera]
projection = "orthographic"
eye = [0, 0, 10]
look_at = [0, 0, 0]
height = 2
[shading]
model = "lambert"
ambient = 0
[[light]]
kind = "directional"
direction = [0, 0, -1]
intensity = 0.6
[material.wall]
ka = 0
kd = 1
{norm}
[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "wall"
"#
    )
}

#[test]
fn normal_map_files_change_n_dot_l_by_the_decoded_amount() {
    // normal-flat-2x2.png is (128, 128, 255): n_t = (0.003922, 0.003922, 1), N·L =
    // 1/√(1 + 2·0.003922²) = 0.999985 → 0.6·0.999985 = 0.599991 → byte 153, as without a
    // map. normal-tilt-2x2.png is (218, 128, 218): n_t = (0.709804, 0.003922, 0.709804),
    // |n_t| = 1.003822, N·L = 0.709804/1.003822 = 0.707101 → 0.424261 → byte 108.
    let dir = root().join("scenes");
    let plain = render(&scene_in(&dir, &lit_wall("")));
    let flat = render(&scene_in(
        &dir,
        &lit_wall(r#"norm = "textures/normal-flat-2x2.png""#),
    ));
    let tilted = render(&scene_in(
        &dir,
        &lit_wall(r#"norm = "textures/normal-tilt-2x2.png""#),
    ));
    for (x, y) in [(0, 0), (3, 4), (7, 7)] {
        assert_eq!(byte(plain.get(x, y).x), 153);
        assert_eq!(byte(flat.get(x, y).x), 153);
        assert!(
            (flat.get(x, y).x - 0.599_991).abs() < 2e-6,
            "{}",
            flat.get(x, y)
        );
        assert!(
            (tilted.get(x, y).x - 0.424_261).abs() < 2e-6,
            "{}",
            tilted.get(x, y)
        );
        assert_eq!(byte(tilted.get(x, y).x), 108);
    }
}

#[test]
fn a_cut_out_lets_the_shadow_through_exactly_where_alpha_says() {
    // A 2 × 2 quad at y = 1 over x, z ∈ [−1, 1], its map_d rgba-cutout-4x4.png: alpha 1 on
    // the left half (u < ½, x < 0), 0 on the right. The light travels along (2, −1, 0), so a
    // point (x, 1, z) of the quad shades the floor at (x + 2, 0, z): the floor is dark for
    // x ∈ [1, 2] (the opaque half) and lit for x ∈ [2, 3] (the clear half), where Lambert gives
    // N·L = 1/√5 = 0.447214. The camera looks straight down at x ∈ [1, 3], beside the quad.
    let text = r#"
[image]
width = 64
height = 16
encoding = "linear"
[camera]
projection = "orthographic"
eye = [2, 5, 0]
look_at = [2, 0, 0]
up = [0, 0, -1]
height = 0.5
[shading]
model = "lambert"
ambient = 0
shadows = true
texture_filter = "nearest"
[[light]]
kind = "directional"
direction = [2, -1, 0]
[material.floor]
ka = 0
kd = 1
[material.leaf]
ka = 0
kd = 1
map_d = "textures/rgba-cutout-4x4.png"
[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
[[object]]
kind = "mesh"
material = "leaf"
obj = """
v -1 1 1
v 1 1 1
v 1 1 -1
v -1 1 -1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
f 1/1 2/2 3/3
f 1/1 3/3 4/4
"""
"#;
    let film = render(&scene_in(&root().join("scenes"), text));
    // 64 pixels over x ∈ [1, 3]: pixel i's centre at x = 1 + (i + ½)/32.
    for i in 0..64u32 {
        let x = 1.0 + (i as f32 + 0.5) / 32.0;
        let expect = if x < 2.0 { 0.0 } else { 1.0 / 5f32.sqrt() };
        let got = film.get(i, 8).x;
        assert!(
            (got - expect).abs() < 1e-5,
            "x = {x}: {got} (expected {expect})"
        );
    }
}

#[test]
fn mtl_maps_load_with_their_options_and_a_missing_texture_is_a_warning_naming_the_line() {
    let dir = std::env::temp_dir().join(format!("illum-mtl-maps-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        root().join("scenes/textures/ramp-5x3.png"),
        dir.join("ramp.png"),
    )
    .unwrap();
    std::fs::write(
        dir.join("quad.mtl"),
        "newmtl r\nKa 1 1 1\nKd 0 0 0\nillum 1\nmap_Kd -o 0.2 0 0 -colorspace linear ramp.png\n\
         map_Ks -mm 0 1 missing.png\ndisp d.png\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("quad.obj"),
        "mtllib quad.mtl\nusemtl r\nv -4 -4 0\nv 4 -4 0\nv 4 4 0\nv -4 4 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n",
    )
    .unwrap();
    let text = ambient_view(
        "nearest",
        "[[object]]\nkind = \"mesh\"\npath = \"quad.obj\"\n",
    );
    let scene = scene_in(&dir, &text);
    let mtl = dir.join("quad.mtl").display().to_string();
    let w = scene.warnings.join("\n");
    assert!(
        w.contains(&format!(
            "{mtl}:6: `map_Ks`: `-mm` (range remapping) is not supported"
        )),
        "{w}"
    );
    assert!(
        w.contains(&format!("{mtl}:6: `map_Ks`: cannot read the texture")),
        "{w}"
    );
    assert!(
        w.contains(&format!("{mtl}:7: `disp`: not supported")),
        "{w}"
    );
    // The map that loaded applies, with its -o: the ambient is I_a Ka O_d = the texel.
    let rgb = render(&scene).to_rgb8(illum::Encoding::Linear);
    let (x, y) = (20u32, 50u32);
    let u = (2 * x + 1) as f64 / 128.0;
    let col = ((5.0 * (u + 0.2)).floor() as u32) % 5;
    let k = ((y * 64 + x) * 3) as usize;
    assert_eq!(rgb[k..k + 3], ramp(col, (3 * (2 * y + 1)) / 128));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_scene_file_texture_that_cannot_be_read_is_an_error_at_its_key() {
    let dir = root().join("scenes");
    let text = quad_scene(r#""textures/no-such.png""#, "trilinear");
    let e = Scene::from_toml_with_limits("t.toml", &text, &dir, &Limits::cli()).unwrap_err();
    let m = e.to_string();
    assert!(
        m.starts_with(
            "t.toml:19:10: `material.t.map_kd`: cannot read the texture textures/no-such.png"
        ),
        "{m}"
    );
    // A bad option is an error too, at the key.
    let text = quad_scene(
        r#"{ file = "textures/ramp-5x3.png", scale = [0, 1] }"#,
        "trilinear",
    );
    let e = Scene::from_toml_with_limits("t.toml", &text, &dir, &Limits::cli()).unwrap_err();
    assert!(
        e.to_string()
            .contains("`material.t.map_kd.scale` must not be 0"),
        "{e}"
    );
    // And the lab's limit on texels holds before the image is decoded.
    let lab = Limits {
        max_texture_pixels: 14,
        ..Limits::lab()
    };
    let text = quad_scene(r#""textures/ramp-5x3.png""#, "trilinear");
    let e = Scene::from_toml_with_limits("t.toml", &text, &dir, &lab).unwrap_err();
    assert!(
        e.to_string()
            .contains("5 × 3 texels: expected at most 14 texels (the lab limit)"),
        "{e}"
    );
}

#[test]
fn textures_off_renders_the_untextured_material() {
    let dir = root().join("scenes");
    let mut textured = scene_in(&dir, &quad_scene(r#""textures/ramp-5x3.png""#, "nearest"));
    textured.shading.textures = Selection::None;
    let plain = render(&textured);
    // O_d = 1 without the map: the ambient is exactly 1.
    assert_eq!(plain.get(10, 10), Vec3A::ONE);
    textured.shading.textures = Selection::Only(MapKind::Ks);
    assert_eq!(render(&textured).get(10, 10), Vec3A::ONE);
    textured.shading.textures = Selection::Only(MapKind::Kd);
    assert_ne!(render(&textured).get(10, 10), Vec3A::ONE);
}

#[test]
fn a_mesh_cache_keeps_the_textures_so_a_scene_read_again_shares_them() {
    // What the lab and Python do on every change: read the scene text again with the cache.
    let dir = root().join("scenes");
    let text = std::fs::read_to_string(dir.join("textures-bump-normal.toml")).unwrap();
    let cache = illum::scene::MeshCache::default();
    let load = || {
        Scene::from_toml_cached("t.toml", &text, &dir, &Limits::cli(), &cache)
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let texture = |s: &Scene| {
        let m = s.materials.iter().find(|m| m.name == "bumped").unwrap();
        m.maps
            .as_ref()
            .unwrap()
            .get(MapKind::Bump)
            .unwrap()
            .texture
            .clone()
    };
    let (a, b) = (load(), load());
    assert!(Arc::ptr_eq(&texture(&a), &texture(&b)));
    // Without the cache, a second read decodes the file again: equal, not shared.
    let c = scene_in(&dir, &text);
    assert!(!Arc::ptr_eq(&texture(&a), &texture(&c)));
    assert_eq!(*texture(&a), *texture(&c));
}

#[test]
fn sixteen_bit_textures_read_their_full_precision() {
    // ramp16-4x2.png: texel (i, j) = (16384 i, 65535 j, 32768) of 65535, read linear.
    let dir = root().join("scenes");
    let film = render(&scene_in(
        &dir,
        &quad_scene(
            r#"{ file = "textures/ramp16-4x2.png", colorspace = "linear" }"#,
            "nearest",
        ),
    ));
    for (x, y) in [(0u32, 0u32), (20, 40), (63, 63), (40, 10)] {
        let (i, j) = ((4 * (2 * x + 1)) / 128, (2 * (2 * y + 1)) / 128);
        let expect = Vec3A::new(16384.0 * i as f32, 65535.0 * j as f32, 32768.0) / 65535.0;
        assert!(
            (film.get(x, y) - expect).abs().max_element() < 1e-6,
            "pixel ({x}, {y}): {} vs {expect}",
            film.get(x, y)
        );
    }
}

#[test]
fn under_gouraud_and_flat_the_texel_multiplies_the_interpolated_terms() {
    // A quad facing the camera lit head-on by a directional light of 0.5 (N·L = 1 at every
    // corner), Lambert with k_d = 1 and no ambient: each corner's term without O_s is 0.5, so
    // the pixel is 0.5 · T_d, T_d its own texel, under flat and Gouraud alike; the same as
    // per-pixel (Phong) shading, which evaluates 0.5 · O_d with O_d = T_d.
    let dir = root().join("scenes");
    let base = quad_scene(r#"{ file = "textures/ramp-5x3.png", colorspace = "linear" }"#, "nearest")
        .replace("model = \"ambient\"\nambient = 1", "model = \"lambert\"\nambient = 0")
        .replace(
            "[material.t]\nka = 1\nkd = 0",
            "[[light]]\nkind = \"directional\"\ndirection = [0, 0, -1]\nintensity = 0.5\n[material.t]\nka = 0\nkd = 1",
        );
    for interpolation in ["flat", "gouraud", "phong"] {
        let text = base.replace(
            "[shading]",
            &format!("[shading]\ninterpolation = \"{interpolation}\""),
        );
        let film = render(&scene_in(&dir, &text));
        for (x, y) in [(3u32, 3u32), (30, 30), (60, 50)] {
            let (i, j) = ((5 * (2 * x + 1)) / 128, (3 * (2 * y + 1)) / 128);
            let t = Vec3A::from_array(ramp(i, j).map(|b| b as f32 / 255.0));
            assert!(
                (film.get(x, y) - 0.5 * t).abs().max_element() < 1e-6,
                "{interpolation}, pixel ({x}, {y}): {}",
                film.get(x, y)
            );
        }
    }
}

#[test]
fn explain_and_the_passes_show_the_texels_that_made_the_pixel() {
    let dir = root().join("scenes");
    let scene = scene_in(
        &dir,
        &quad_scene(
            r#"{ file = "textures/ramp-5x3.png", colorspace = "linear" }"#,
            "bilinear",
        ),
    );
    // Pixel (30, 30): u = 61/128, v = 1 − 61/128; texel position x = 5u − ½ = 1.883, y =
    // 3(1 − v) − ½ = 0.930: texels (1, 0), (2, 0), (1, 1), (2, 1) with weights
    // 0.117·0.070, 0.883·0.070, 0.117·0.930, 0.883·0.930.
    let e = illum::explain::explain(&scene, 30, 30);
    let t = e.samples[0].texture.as_ref().expect("the look-ups");
    assert!((t.uv[0] - 61.0 / 128.0).abs() < 1e-6 && (t.uv[1] - 67.0 / 128.0).abs() < 1e-6);
    let m = &t.maps[0];
    assert_eq!((m.map, m.feeds), ("map_kd", "O_d"));
    let texels: Vec<(u32, u32)> = m.texels.iter().map(|f| (f.x, f.y)).collect();
    assert_eq!(texels, [(1, 0), (2, 0), (1, 1), (2, 1)]);
    let (fx, fy) = (5.0 * 61.0 / 128.0 - 0.5, 3.0 * 61.0 / 128.0 - 0.5 - 0.0);
    let (fx, fy) = (fx - 1.0, fy);
    let weights = [
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    ];
    for (f, w) in m.texels.iter().zip(weights) {
        assert!((f.weight - w as f32).abs() < 1e-5, "{} vs {w}", f.weight);
    }
    // The filtered value is the weighted sum, and it is the O_d the equation used.
    let sum: [f32; 3] = [0, 1, 2].map(|c| m.texels.iter().map(|f| f.weight * f.value[c]).sum());
    let terms = e.samples[0].terms.as_ref().unwrap();
    for (o_d, s) in terms.o_d.iter().zip(sum) {
        assert!((o_d - s).abs() < 1e-6, "{o_d} vs {s}");
    }
    // The passes: uv is (u, v) and albedo k_d O_d (k_d = 0 here, so 0; ambient = O_d).
    use illum::teach::passes::{render_passes, Pass};
    let p = render_passes(
        &scene,
        &[Pass::Uv, Pass::Albedo, Pass::Ambient],
        &illum::RenderOptions::default(),
    )
    .unwrap();
    let uv = p.passes[0].1.get(30, 30);
    assert!(
        (uv.x - 61.0 / 128.0).abs() < 1e-6 && (uv.y - 67.0 / 128.0).abs() < 1e-6,
        "{uv}"
    );
    assert_eq!(p.passes[1].1.get(30, 30), Vec3A::ZERO);
    let ambient = p.passes[2].1.get(30, 30);
    assert!((ambient - Vec3A::from_array(sum)).abs().max_element() < 1e-6);
}
