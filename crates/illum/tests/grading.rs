//! `illum grade`: the catalogue's variants against numbers derived by hand from the lecture's
//! formulas, the grader's verdicts on images changed outside illum's code (flipped, channels
//! swapped, noise, edge pixels), and the assignment scene's separation of every pair.
//!
//! The independent wrong renderer (tools/grade/, NumPy) checks the diagnosis on the example
//! scenes; `.ci/checks/grading.sh` runs it.

use illum::film::Film;
use illum::integrator::Integrator;
use illum::teach::grade::{
    assignment, grade, render_variant, Mistake, StudentImage, Tolerance, Variant,
};
use illum::{Encoding, RenderOptions, Scene};
use std::path::Path;

/// One pixel of a 1×1 orthographic view of the plane z = 0 from +z: P = 0, N = V = (0, 0, 1).
/// Material k_a 0.2, k_d 0.5, k_s 0.4, n 2, O_d (1, 0.4, 0.2), O_s 1; I_a = I_p = 1; `light` is
/// the light's table.
fn plane_scene(model: &str, light: &str, extra: &str) -> Scene {
    let text = format!(
        r#"
[image]
width = 1
height = 1
[camera]
projection = "orthographic"
eye = [0, 0, 5]
look_at = [0, 0, 0]
height = 2
[shading]
model = "{model}"
ambient = 1
{extra}
[[light]]
{light}
[material.m]
ka = 0.2
kd = 0.5
ks = 0.4
n = 2
color = [1, 0.4, 0.2]
[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 0, 1]
material = "m"
"#
    );
    Scene::from_toml("plane.toml", &text).expect("the test scene is valid")
}

fn pixel(scene: &Scene, mistakes: &[Mistake]) -> [u8; 3] {
    let integrator = Integrator::new(scene);
    let v = Variant {
        mistakes: mistakes.to_vec(),
    };
    render_variant(scene, &integrator, &v, &[0])[0]
}

/// L = (0.6, 0, 0.8) (a directional light travelling along −L): N·L = 0.8, R = (−0.6, 0, 0.8),
/// R·V = 0.8, S = 0.64. The right pixel is 0.2 O_d + 0.5·0.8 O_d + 0.4·0.64
/// = 0.6 O_d + 0.256 = (0.856, 0.496, 0.376) → bytes (218, 126, 96).
const FRONT: &str = "kind = \"directional\"\ndirection = [-0.6, 0, -0.8]";

#[test]
fn the_variants_of_the_phong_terms_give_the_hand_derived_bytes() {
    let s = plane_scene("phong", FRONT, "");
    assert_eq!(pixel(&s, &[]), [218, 126, 96]);
    // R = L − 2N(N·L) = (0.6, 0, −0.8): R·V = −0.8, S = 0, leaving 0.6 O_d.
    assert_eq!(pixel(&s, &[Mistake::ReflectSign]), [153, 61, 31]);
    // V = (0, 0, −1): R·V = −0.8 as well. The same pixel: (−R)·V = R·(−V).
    assert_eq!(pixel(&s, &[Mistake::ViewVectorReversed]), [153, 61, 31]);
    // H = (0.6, 0, 1.8)/√3.6, N·H = 1.8/√3.6 = 0.94868, S = 0.9: 0.6 O_d + 0.36.
    assert_eq!(
        pixel(&s, &[Mistake::HalfwayInsteadOfReflect]),
        [245, 153, 122]
    );
    // Blinn's H in a Blinn scene: nothing changes.
    assert_eq!(
        pixel(&s, &[Mistake::ReflectInsteadOfHalfway]),
        [218, 126, 96]
    );
    // k_s O_d S: (0.6 + 0.256) O_d.
    assert_eq!(pixel(&s, &[Mistake::SpecularTimesOd]), [218, 87, 44]);
    // No ambient: 0.4 O_d + 0.256.
    assert_eq!(pixel(&s, &[Mistake::AmbientMissing]), [167, 106, 86]);
    // k_a I_a without O_d: 0.2 + 0.4 O_d + 0.256.
    assert_eq!(pixel(&s, &[Mistake::AmbientNotTimesOd]), [218, 157, 137]);
    // n = 4: S = 0.8^4 = 0.4096.
    assert_eq!(
        pixel(&s, &[Mistake::ExponentWrong { log2: 1 }]),
        [195, 103, 72]
    );
    // −L: N·L = −0.8, no diffuse, no specular: 0.2 O_d.
    assert_eq!(pixel(&s, &[Mistake::LightVectorReversed]), [51, 20, 10]);
    // And with N·L not clamped as well: 0.2 O_d − 0.4 O_d < 0, black.
    assert_eq!(
        pixel(
            &s,
            &[Mistake::LightVectorReversed, Mistake::NdotlNotClamped]
        ),
        [0, 0, 0]
    );
    // A plane lit from the front has N·L > 0: the clamp changes nothing.
    assert_eq!(pixel(&s, &[Mistake::NdotlNotClamped]), [218, 126, 96]);
}

#[test]
fn the_terms_behind_the_surface_give_the_hand_derived_bytes() {
    // The light behind the plane: L = (0.6, 0, −0.8), N·L = −0.8. Right: 0.2 O_d alone.
    let back = "kind = \"directional\"\ndirection = [-0.6, 0, 0.8]";
    let s = plane_scene("blinn-phong", back, "");
    assert_eq!(pixel(&s, &[]), [51, 20, 10]);
    // S not zeroed: H = (0.6, 0, 0.2)/√0.4, N·H = 0.2/√0.4 = 0.31623, S = 0.1:
    // 0.2 O_d + 0.4·0.1.
    assert_eq!(pixel(&s, &[Mistake::SpecularBehindSurface]), [61, 31, 20]);
    // k_d O_d N·L with N·L = −0.8: 0.2 O_d − 0.4 O_d < 0, black.
    assert_eq!(pixel(&s, &[Mistake::NdotlNotClamped]), [0, 0, 0]);
}

#[test]
fn the_attenuation_variants_give_the_hand_derived_bytes() {
    // A point light at (3, 0, 4): d = 5, L = (0.6, 0, 0.8) as above.
    // k_q = 0.02: 1/(0.02·25) = 2, clamped to 1: the unattenuated pixel.
    let near =
        "kind = \"point\"\nposition = [3, 0, 4]\nattenuation = { kc = 0, kl = 0, kq = 0.02 }";
    let s = plane_scene("phong", near, "");
    assert_eq!(pixel(&s, &[]), [218, 126, 96]);
    // Without the clamp f_att = 2: 0.2 O_d + 2 (0.4 O_d + 0.256) = O_d + 0.512.
    assert_eq!(
        pixel(&s, &[Mistake::AttenuationNotClamped]),
        [255, 233, 182]
    );
    // k_q = 0.08: f_att = 1/2. Right: 0.2 O_d + 0.5 (0.4 O_d + 0.256) = 0.4 O_d + 0.128.
    let far = "kind = \"point\"\nposition = [3, 0, 4]\nattenuation = { kc = 0, kl = 0, kq = 0.08 }";
    let s = plane_scene("phong", far, "");
    assert_eq!(pixel(&s, &[]), [135, 73, 53]);
    assert_eq!(pixel(&s, &[Mistake::AttenuationMissing]), [218, 126, 96]);
    // The global ambient inside the loop, halved: 0.1 O_d + 0.2 O_d + 0.128.
    assert_eq!(pixel(&s, &[Mistake::AttenuationOnAmbient]), [109, 63, 48]);
    // A light ambient of 0.5: right, 0.5·0.5·0.2 O_d = 0.05 O_d more; unattenuated, 0.1 O_d.
    let amb = format!("{far}\nambient = 0.5");
    let s = plane_scene("phong", &amb, "");
    assert_eq!(pixel(&s, &[]), [147, 79, 56]);
    assert_eq!(
        pixel(&s, &[Mistake::LightAmbientNotAttenuated]),
        [160, 84, 58]
    );
}

#[test]
fn an_unnormalised_sphere_normal_scales_n_dot_l_by_the_radius() {
    // A sphere of radius 2 seen head-on: P = (0, 0, 2), N = P − C = (0, 0, 2), L as above.
    // k_s = 0, k_d = 0.25: right 0.2 O_d + 0.25·0.8 O_d = 0.4 O_d; unnormalised N·L = 1.6:
    // 0.2 O_d + 0.25·1.6 O_d = 0.6 O_d.
    let text = r#"
[image]
width = 1
height = 1
[camera]
projection = "orthographic"
eye = [0, 0, 5]
height = 2
[[light]]
kind = "directional"
direction = [-0.6, 0, -0.8]
[material.m]
ka = 0.2
kd = 0.25
color = [1, 0.4, 0.2]
[[object]]
kind = "sphere"
center = [0, 0, 0]
radius = 2
material = "m"
"#;
    let s = Scene::from_toml("sphere.toml", text).unwrap();
    assert_eq!(pixel(&s, &[]), [102, 41, 20]);
    assert_eq!(pixel(&s, &[Mistake::NormalNotNormalized]), [153, 61, 31]);
}

#[test]
fn the_encoding_variants_follow_the_transfer_curve() {
    let v = |m: &[Mistake]| Variant {
        mistakes: m.to_vec(),
    };
    let grey = glam::Vec3A::splat(0.5);
    // sRGB of 0.5: 1.055·0.5^(1/2.4) − 0.055 = 0.73536 → 188; linear → 128 (127.5 rounds up).
    assert_eq!(v(&[]).encode(grey, Encoding::Srgb), [188; 3]);
    assert_eq!(
        v(&[Mistake::GammaMissing]).encode(grey, Encoding::Srgb),
        [128; 3]
    );
    // Twice: 1.055·0.73536^(1/2.4) − 0.055 = 0.87462 → 223.
    assert_eq!(
        v(&[Mistake::GammaTwice]).encode(grey, Encoding::Srgb),
        [223; 3]
    );
    // Once, in a linear scene.
    assert_eq!(
        v(&[Mistake::GammaTwice]).encode(grey, Encoding::Linear),
        [188; 3]
    );
    // 1.2 wraps: round(306) mod 256 = 50. In sRGB the transfer keeps rising past 1
    // (1.055·1.2^(1/2.4) − 0.055 = 1.0789, 275.1 of 255) before it wraps.
    let bright = glam::Vec3A::new(1.2, 0.5, 0.0);
    assert_eq!(
        v(&[Mistake::ByteOverflow]).encode(bright, Encoding::Linear),
        [50, 128, 0]
    );
    assert_eq!(
        v(&[Mistake::ByteOverflow]).encode(bright, Encoding::Srgb)[0],
        ((255.0f64 * (1.055 * 1.2f64.powf(1.0 / 2.4) - 0.055)).round() as u32 % 256) as u8
    );
    assert_eq!(
        v(&[Mistake::ChannelsBgr]).encode(glam::Vec3A::new(1.0, 0.5, 0.0), Encoding::Linear),
        [0, 128, 255]
    );
}

#[test]
fn without_mistakes_the_variant_shading_is_the_lectures() {
    // Mistaken with no mistake, forced through its scalar path, against the render: the same
    // bytes on every example scene (1/255 where the two evaluation orders round apart).
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let mut scenes: Vec<_> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    scenes.sort();
    assert!(scenes.len() >= 15);
    for path in scenes {
        let mut scene = Scene::load(&path).unwrap();
        scene.image.width = 48;
        scene.image.height = 27;
        scene.backend = illum::scene::Backend::Raytrace;
        let film: Film = illum::render(&scene);
        let reference = film.to_rgb8(scene.image.encoding);
        let integrator = Integrator::with_shading(
            &scene,
            illum::teach::grade::Mistaken::new(&Variant::default()),
        );
        let pixels: Vec<u32> = (0..48 * 27).collect();
        let mut off = 0;
        let bytes = render_variant_with(&integrator, &pixels);
        for (k, (a, b)) in bytes.iter().zip(reference.chunks_exact(3)).enumerate() {
            for c in 0..3 {
                let d = a[c].abs_diff(b[c]);
                assert!(d <= 1, "{}: pixel {k} differs by {d}", path.display());
                off += usize::from(d > 0);
            }
        }
        assert!(off <= 4, "{}: {off} channels differ by 1", path.display());
    }
}

/// The bytes of `integrator`'s own shading at `pixels` (the plain variant).
fn render_variant_with(
    integrator: &Integrator<illum::teach::grade::Mistaken>,
    pixels: &[u32],
) -> Vec<[u8; 3]> {
    let scene = integrator.scene();
    let w = scene.image.width;
    pixels
        .iter()
        .map(|&i| {
            let c = integrator.pixel(i % w, i / w);
            Variant::default().encode(c, scene.image.encoding)
        })
        .collect()
}

fn reference_image(scene: &Scene) -> StudentImage {
    let film = illum::render(scene);
    StudentImage {
        width: film.width,
        height: film.height,
        pixels: film
            .to_rgb8(scene.image.encoding)
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    }
}

fn small(path: &str, w: u32, h: u32) -> Scene {
    let mut s = Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap();
    s.image.width = w;
    s.image.height = h;
    s
}

fn run(scene: &Scene, image: &StudentImage) -> illum::teach::grade::Report {
    grade(
        scene,
        image,
        Tolerance::default(),
        &RenderOptions::default(),
    )
    .unwrap()
}

#[test]
fn illums_own_image_and_small_noise_match() {
    let scene = small("../../scenes/colored.toml", 160, 90);
    let mut image = reference_image(&scene);
    assert!(run(&scene, &image).matches());
    // ±1/255 noise, from a fixed linear congruential sequence.
    let mut x: u32 = 12345;
    for p in &mut image.pixels {
        for c in p.iter_mut() {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            let d = (x >> 16) % 3;
            *c = match d {
                0 => c.saturating_sub(1),
                1 => *c,
                _ => c.saturating_add(1),
            };
        }
    }
    let r = run(&scene, &image);
    assert!(r.matches(), "{}", r.to_text());
    assert!(r.max_difference <= 1);
}

#[test]
fn one_pixel_off_inside_a_sphere_is_a_mismatch_but_one_on_its_silhouette_is_not() {
    let scene = small("../../scenes/phong-grid.toml", 192, 108);
    let reference = reference_image(&scene);
    let w = 192usize;
    // The centre sphere's middle: (96, 54) is inside it.
    let mut inside = reference.clone();
    inside.pixels[54 * w + 96][0] ^= 0x40;
    let r = run(&scene, &inside);
    assert!(!r.matches());
    assert_eq!(r.pixels_off, 1);
    // Its silhouette: the first pixel of row 54 that hits the centre sphere.
    let row = &reference.pixels[54 * w..55 * w];
    let x = (80..96).find(|&x| row[x] != row[0]).unwrap();
    let mut edge = reference.clone();
    edge.pixels[54 * w + x][1] ^= 0x40;
    let r = run(&scene, &edge);
    assert!(r.matches(), "{}", r.to_text());
    assert_eq!((r.pixels_off, r.edge_pixels_off), (1, Some(1)));
    // With no share of edge pixels allowed it does not match.
    let strict = Tolerance {
        bytes: 2,
        fraction: 0.0,
    };
    assert!(!grade(&scene, &edge, strict, &RenderOptions::default())
        .unwrap()
        .matches());
}

#[test]
fn a_flipped_image_is_diagnosed_as_flipped_first() {
    let scene = small("../../scenes/phong-grid.toml", 192, 108);
    let mut image = reference_image(&scene);
    let w = 192;
    let rows: Vec<Vec<[u8; 3]>> = image.pixels.chunks(w).map(<[_]>::to_vec).collect();
    image.pixels = rows.into_iter().rev().flatten().collect();
    let r = run(&scene, &image);
    assert!(!r.matches());
    let first = &r.diagnoses[0];
    assert_eq!(first.ids, ["image-flipped-y"], "{}", r.to_text());
    assert!(
        first.confidence > 0.99 && first.margin > 0.2,
        "{}",
        r.to_text()
    );
    let results = r.gradescope(&scene.grading);
    let tests = results["tests"].as_array().unwrap();
    assert_eq!(tests.len(), 8);
    for t in tests {
        let failed = t["name"] == "camera";
        assert_eq!(t["status"], if failed { "failed" } else { "passed" }, "{t}");
    }
    assert_eq!(results["score"], 7.0);
}

#[test]
fn swapped_channels_are_diagnosed_on_a_coloured_scene() {
    let scene = small("../../scenes/colored.toml", 160, 90);
    let mut image = reference_image(&scene);
    for p in &mut image.pixels {
        p.swap(0, 2);
    }
    let r = run(&scene, &image);
    assert_eq!(r.diagnoses[0].ids, ["channels-bgr"], "{}", r.to_text());
}

#[test]
fn the_fit_names_a_missing_specular_term() {
    // The student's image: illum's passes summed without the specular one.
    use illum::teach::passes::{render_passes, Pass};
    let scene = small("../../scenes/phong-grid.toml", 192, 108);
    let passes = render_passes(
        &scene,
        &[
            Pass::Emission,
            Pass::Ambient,
            Pass::Diffuse,
            Pass::Background,
        ],
        &RenderOptions::default(),
    )
    .unwrap();
    let mut film = Film::new(192, 108);
    for (_, f) in &passes.passes {
        for (a, b) in film.pixels.iter_mut().zip(&f.pixels) {
            *a += *b;
        }
    }
    let image = StudentImage {
        width: 192,
        height: 108,
        pixels: film
            .to_rgb8(Encoding::Linear)
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    };
    let r = run(&scene, &image);
    let fit = r.fit.unwrap();
    assert!(fit.explained, "rms {}", fit.rms);
    assert_eq!(fit.off, ["specular"]);
    let spec = fit
        .coefficients
        .iter()
        .find(|(n, _)| *n == "specular")
        .unwrap()
        .1;
    assert!(spec.iter().all(|c| c.abs() < 0.02), "{spec:?}");
    let diffuse = fit
        .coefficients
        .iter()
        .find(|(n, _)| *n == "diffuse")
        .unwrap()
        .1;
    assert!(
        diffuse.iter().all(|c| (c - 1.0).abs() < 0.02),
        "{diffuse:?}"
    );
}

#[test]
fn the_assignment_scene_separates_every_pair_of_mistakes() {
    let scene = Scene::from_toml("assignment.toml", assignment::ASSIGNMENT).unwrap();
    let s = assignment::separation(&scene);
    assert!(s.separates_all(), "{}", s.to_text());
    let (_, _, share) = s.weakest.unwrap();
    assert!(share >= assignment::VISIBLE_SHARE);
}

#[test]
fn a_student_image_of_the_wrong_size_or_a_broken_ppm_is_a_clear_error() {
    let e = StudentImage::decode("s.ppm", b"P6\n10 10\n255\n", 4, 4).unwrap_err();
    assert!(
        e.to_string()
            .contains("is 10×10 pixels, but the scene renders 4×4"),
        "{e}"
    );
    let e = StudentImage::decode("s.ppm", b"P3\n2 1\n255\n1 2 3\n4 x 6\n", 2, 1).unwrap_err();
    assert_eq!(
        e.to_string(),
        "s.ppm:5:3: expected a sample value, found 'x'"
    );
    let e = StudentImage::decode("s.ppm", b"P3\n1 1\n100\n1 2 300\n", 1, 1).unwrap_err();
    assert_eq!(
        e.to_string(),
        "s.ppm:4:5: a sample value is 300: at most 100"
    );
    let e = StudentImage::decode("s.ppm", b"P6\n2 2\n255\n\x00\x01", 2, 2).unwrap_err();
    assert!(
        e.to_string()
            .contains("the raster ends after 2 of its 12 bytes"),
        "{e}"
    );
    let e = StudentImage::decode("s.jpg", b"\xff\xd8\xff\xe0", 2, 2).unwrap_err();
    assert!(e.to_string().starts_with("s.jpg: not a PNG or PPM"), "{e}");
    // A 16-bit PPM is scaled to 8 bits.
    let ok =
        StudentImage::decode("s.ppm", b"P6 1 1 65535\n\xff\xff\x80\x00\x00\x00", 1, 1).unwrap();
    assert_eq!(ok.pixels, [[255, 128, 0]]);
    // A PNG's size comes from its header, before it is inflated.
    let png = illum::film::encode_rgb8(
        3000,
        3000,
        &vec![0; 3000 * 3000 * 3],
        Encoding::Linear,
        illum::film::Compression::Fast,
    )
    .unwrap();
    let e = StudentImage::decode("big.png", &png, 4, 4).unwrap_err();
    assert!(e.to_string().contains("is 3000×3000 pixels"), "{e}");
}

#[test]
fn every_mistake_has_an_id_a_part_and_a_formula_and_parses_back() {
    for m in Mistake::ALL {
        assert!(!m.formula().is_empty());
        let text = match m {
            Mistake::ExponentWrong { log2 } => {
                format!("exponent-wrong:{}", 2f32.powi(i32::from(log2)))
            }
            Mistake::FovOrAspectWrong(illum::teach::grade::CameraSlip::AspectIgnored) => {
                "fov-or-aspect-wrong:aspect".to_owned()
            }
            Mistake::FovOrAspectWrong(_) => "fov-or-aspect-wrong:fov".to_owned(),
            m => m.id().to_owned(),
        };
        assert_eq!(Mistake::parse(&text), Ok(m), "{text}");
    }
    // The docs list every id.
    let docs = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/grading.md"),
    )
    .unwrap();
    for m in Mistake::ALL {
        assert!(docs.contains(&format!("| `{}` |", m.id())), "{}", m.id());
    }
}

#[test]
fn shadow_acne_only_darkens_and_only_with_shadows_on() {
    // A lit sphere on a plane: shadow rays from P itself hit P's own surface at t ≈ 0 where f32
    // rounds the hit inside, so some lit points shadow themselves. Only ever darker.
    let text = |shadows: bool| {
        format!(
            r#"
[image]
width = 96
height = 64
[camera]
eye = [0, 2, 6]
look_at = [0, 0.5, 0]
[shading]
shadows = {shadows}
[[light]]
kind = "point"
position = [3, 5, 4]
[material.m]
kd = 0.8
ks = 0.3
n = 10
[[object]]
kind = "sphere"
center = [0.3, 1.1, 0.2]
radius = 1.1
material = "m"
[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "m"
"#
        )
    };
    let scene = Scene::from_toml("acne.toml", &text(true)).unwrap();
    let integrator = Integrator::new(&scene);
    let pixels: Vec<u32> = (0..96 * 64).collect();
    let right = render_variant(&scene, &integrator, &Variant::default(), &pixels);
    let acne = render_variant(
        &scene,
        &integrator,
        &Variant::one(Mistake::ShadowAcne),
        &pixels,
    );
    let darker = right
        .iter()
        .zip(&acne)
        .filter(|(r, a)| (0..3).any(|c| u16::from(a[c]) + 2 < u16::from(r[c])))
        .count();
    let brighter = right
        .iter()
        .zip(&acne)
        .filter(|(r, a)| (0..3).any(|c| u16::from(a[c]) > u16::from(r[c]) + 1))
        .count();
    assert!(darker > pixels.len() / 100, "{darker} darker pixels");
    assert_eq!(brighter, 0);
    // Without shadows no shadow ray is cast: the variant is the scene itself.
    let scene = Scene::from_toml("acne.toml", &text(false)).unwrap();
    let integrator = Integrator::new(&scene);
    let right = render_variant(&scene, &integrator, &Variant::default(), &pixels);
    let acne = render_variant(
        &scene,
        &integrator,
        &Variant::one(Mistake::ShadowAcne),
        &pixels,
    );
    assert_eq!(right, acne);
}
