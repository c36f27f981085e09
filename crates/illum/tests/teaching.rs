//! The teaching features: explain reproduces the render, passes sum to the beauty, every
//! figure renders.

use glam::Vec3A;
use illum::integrator::Integrator;
use illum::teach::passes::{render_passes, Pass};
use illum::{render, RenderOptions, Scene};
use std::path::Path;

fn example_scenes() -> Vec<(String, Scene)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut out = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let mut s = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            s.image.width = (s.image.width / 10).max(8);
            s.image.height = (s.image.height / 10).max(8);
            out.push((path.file_name().unwrap().to_string_lossy().into_owned(), s));
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

#[test]
fn passes_sum_to_the_beauty_image_for_every_example_scene() {
    for (name, scene) in example_scenes() {
        let additive: Vec<Pass> = Pass::ALL.into_iter().filter(|p| p.is_additive()).collect();
        let r = render_passes(&scene, &additive, &RenderOptions::default()).unwrap();
        // The beauty is the scalar path's, bit for bit, and the render's within rounding.
        let tracer = Integrator::new(&scene);
        let fast = render(&scene);
        for y in 0..scene.image.height {
            for x in 0..scene.image.width {
                let b = r.beauty.get(x, y);
                assert!(
                    b == tracer.pixel(x, y),
                    "{name}: beauty differs from Integrator::pixel"
                );
                let d = (b - fast.get(x, y)).abs().max_element();
                assert!(d < 2e-5, "{name}: beauty differs from render() by {d}");
            }
        }
        for (i, beauty) in r.beauty.pixels.iter().enumerate() {
            let sum = r
                .passes
                .iter()
                .fold(Vec3A::ZERO, |acc, (_, f)| acc + f.pixels[i]);
            let err = (sum - *beauty).abs().max_element();
            let scale = beauty.abs().max_element().max(1.0);
            assert!(
                err <= 1e-6 * scale * 4.0,
                "{name}: pixel {i}: passes sum to {sum}, beauty {beauty}"
            );
        }
    }
}

#[test]
fn extra_passes_hold_what_they_say() {
    let mut s = Scene::phong_grid();
    s.image.width = 96;
    s.image.height = 54;
    let r = render_passes(
        &s,
        &[Pass::Normal, Pass::Depth, Pass::S0, Pass::Attenuation],
        &RenderOptions::default(),
    )
    .unwrap();
    let [normal, depth, s0, att] = [0, 1, 2, 3].map(|i| &r.passes[i].1);
    // Pixel (48, 27) sees the middle sphere near its front: N ≈ (0, 0, 1), eye-plane depth ≈ 19
    // (the eye at z = 20, the sphere's front at z ≈ 1), no depth cue (s0 = 1), no attenuation (1).
    assert!(
        (normal.get(48, 27) - Vec3A::Z).length() < 0.15,
        "{}",
        normal.get(48, 27)
    );
    assert!(
        (depth.get(48, 27).x - 19.0).abs() < 0.05,
        "{}",
        depth.get(48, 27)
    );
    assert_eq!(s0.get(48, 27), Vec3A::ONE);
    assert_eq!(att.get(48, 27), Vec3A::ONE);
    // The background: no normal, no depth, no light.
    assert_eq!(
        (normal.get(0, 0), depth.get(0, 0), att.get(0, 0)),
        (Vec3A::ZERO, Vec3A::ZERO, Vec3A::ZERO)
    );
}

/// explain is the render: on every example scene at 64 pixels wide, ray caster, every pixel's
/// colour from explain is the rendered colour, bit for bit, and so are its bytes.
#[test]
fn explain_reproduces_every_rendered_pixel() {
    let mut pixels = 0;
    for (name, mut scene) in example_scenes() {
        let aspect = scene.image.height as f32 / scene.image.width as f32;
        scene.image.width = 64;
        scene.image.height = ((64.0 * aspect).round() as u32).max(1);
        scene.backend = illum::scene::Backend::Raytrace;
        let film = render(&scene);
        let bytes = film.to_rgb8(scene.image.encoding);
        let (w, h) = (scene.image.width, scene.image.height);
        let integrator = Integrator::new(&scene);
        for y in 0..h {
            for x in 0..w {
                let e = illum::explain::explain_with(&integrator, x, y);
                let c = Vec3A::from_array(e.color);
                assert_eq!(c, film.get(x, y), "{name} ({x}, {y})");
                let i = ((y * w + x) * 3) as usize;
                assert_eq!(
                    e.bytes,
                    [bytes[i], bytes[i + 1], bytes[i + 2]],
                    "{name} ({x}, {y})"
                );
                // Each sample's terms add up to the local colour the kernel summed.
                for s in &e.samples {
                    if let Some(t) = &s.terms {
                        let sum: Vec3A = [t.emission, t.ambient, t.diffuse, t.specular]
                            .map(Vec3A::from_array)
                            .iter()
                            .sum();
                        let local = Vec3A::from_array(t.local);
                        assert!(
                            (sum - local).abs().max_element()
                                <= 1e-6 * local.abs().max_element().max(1.0),
                            "{name} ({x}, {y}): terms {sum} vs local {local}"
                        );
                    }
                }
                pixels += 1;
            }
        }
    }
    assert!(pixels > 20_000, "{pixels} pixels explained");
}

#[test]
fn explain_gives_the_hand_derived_numbers() {
    // The built-in figure, pixel (480, 270): P = (0.0074074, −0.0074074, 0.9999451) on the middle
    // sphere (k_s = 0.25, n = 10); L = normalize((−20, 20, 40) − P) = (−0.415238, 0.415238,
    // 0.809416), d = √(20.0074² + 20.0074² + 39.0001²) = 48.18295; N·L = 0.803220;
    // R = 2N(N·L) − L = (0.427138, −0.427138, 0.796935); R·V = 0.796935; 0.796935^10 = 0.103330;
    // diffuse 0.45·0.803220 = 0.361449; specular 0.25·0.103330 = 0.025833; I = 0.487281 → 124.
    let e = illum::explain::explain(&Scene::phong_grid(), 480, 270);
    let s = &e.samples[0];
    let t = s.terms.as_ref().unwrap();
    let l = &t.lights[0];
    let close = |a: f32, b: f32| (a - b).abs() < 2e-6;
    assert!(
        close(l.distance, 48.182_95) || (l.distance - 48.182_95).abs() < 1e-4,
        "{}",
        l.distance
    );
    assert!(
        close(l.l[0], -0.415_238) && close(l.l[2], 0.809_416),
        "{:?}",
        l.l
    );
    assert!(close(l.n_dot_l, 0.803_220), "{}", l.n_dot_l);
    assert!(
        close(l.mirror[0], 0.427_138) && close(l.mirror[2], 0.796_935),
        "{:?}",
        l.mirror
    );
    assert!(close(l.cos_spec, 0.796_935), "{}", l.cos_spec);
    assert!((l.spec - 0.103_330).abs() < 2e-6, "{}", l.spec);
    assert!(close(l.diffuse[0], 0.361_449) && close(l.specular[0], 0.025_833));
    assert!(close(t.global_ambient[0], 0.1));
    assert!(close(s.color[0], 0.487_281));
    assert_eq!(e.bytes, [124, 124, 124]);
    let text = e.to_text();
    assert!(
        text.contains("R·V = 0.796935") && text.contains("= 0.487281"),
        "{text}"
    );
    // JSON for programs carries the same numbers.
    let json = serde_json::to_value(&e).unwrap();
    assert_eq!(json["bytes"], serde_json::json!([124, 124, 124]));
}

#[test]
fn every_figure_renders_and_has_a_caption() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("figures");
    std::fs::create_dir_all(&out).unwrap();
    let figures = illum::figures::all();
    assert!(figures.len() >= 9);
    for mut f in figures {
        for p in &mut f.panels {
            p.image.width = (p.image.width / 4).max(8);
            p.image.height = (p.image.height / 4).max(8);
        }
        let film = illum::figures::render_figure(&f, &RenderOptions::default()).unwrap();
        assert!(film.pixels.iter().all(|p| p.is_finite()), "{}", f.name);
        let distinct: std::collections::BTreeSet<[u8; 3]> = film
            .pixels
            .iter()
            .map(|p| {
                p.to_array()
                    .map(|c| illum::film::encode_channel(c, illum::Encoding::Linear))
            })
            .collect();
        assert!(distinct.len() > 2, "{} is blank", f.name);
        assert!(f.caption.len() > 60 && !f.title.is_empty(), "{}", f.name);
        let png = illum::film::encode_png(
            &film,
            illum::Encoding::Linear,
            illum::film::Compression::Fast,
        )
        .unwrap();
        std::fs::write(out.join(format!("{}.png", f.name)), png).unwrap();
    }
}

#[test]
fn attenuation_faces_figure_matches_its_caption() {
    // The caption's numbers: near face centre diffuse 0.75 in every panel; the far face centre
    // 0.737, 0.403, 0.178, 0.484 (d = 8.139, N·L = 0.98290).
    let f = illum::figures::get("attenuation-faces").unwrap();
    let far = Vec3A::new(-1.5, 0.0, -4.0);
    let near = Vec3A::ZERO;
    for (panel, expect_far) in f.panels.iter().zip([0.737, 0.403, 0.178, 0.484]) {
        let light = panel.lights[0];
        let m = panel.materials[0].material;
        let diffuse_at = |p: Vec3A| {
            let s = light.sample(p);
            s.f_att * light.diffuse.x * m.k_d.x * s.l.z.max(0.0)
        };
        assert!(
            (diffuse_at(near) - 0.75).abs() < 1e-3,
            "{}",
            diffuse_at(near)
        );
        assert!(
            (diffuse_at(far) - expect_far).abs() < 1e-3,
            "{} vs {expect_far}",
            diffuse_at(far)
        );
    }
}
