//! The ray-traced terms — mirror reflection, refraction by Snell's law, total internal
//! reflection, transparency in shadows — checked against closed forms.

use glam::Vec3A;
use illum::{render, Scene};

fn scene(text: &str) -> Scene {
    Scene::from_toml("test.toml", text).unwrap_or_else(|e| panic!("{e}"))
}

/// Materials used below: an emissive "lamp" colour seen only where rays reach it, and a clear
/// glass with no local colour of its own, so a pixel is exactly what the ray finally reaches.
const MATERIALS: &str = r#"
[material.red]
ka = 0
kd = 0
emission = [1, 0, 0]
[material.green]
ka = 0
kd = 0
emission = [0, 1, 0]
[material.blue]
ka = 0
kd = 0
emission = [0, 0, 1]
[material.glass]
ka = 0
kd = 0
kt = 1
ior = 1.5
[material.mirror]
ka = 0
kd = 0
kr = 1
"#;

fn ortho(width: u32, height: u32, view: f32, eye: [f32; 3], look_at: [f32; 3]) -> String {
    format!(
        "[image]\nwidth = {width}\nheight = {height}\n[camera]\nprojection = \"orthographic\"\neye = {eye:?}\nlook_at = {look_at:?}\nheight = {view}\n[shading]\nmodel = \"phong\"\nambient = 0\n{MATERIALS}"
    )
}

/// The mean x (in world units) of the pixels whose channel `c` is > 0.5.
fn centroid_x(film: &illum::Film, view_width: f32, c: usize) -> f32 {
    let (mut sum, mut n) = (0.0, 0);
    for y in 0..film.height {
        for x in 0..film.width {
            if film.get(x, y).to_array()[c] > 0.5 {
                sum += (x as f32 + 0.5) / film.width as f32 * view_width - view_width / 2.0;
                n += 1;
            }
        }
    }
    assert!(n > 0, "nothing of colour {c} is visible");
    sum / n as f32
}

#[test]
fn a_glass_slab_shifts_rays_parallel_by_the_known_offset() {
    // A slab of thickness h = 2 (η = 1.5) tilted 30° about y, between an orthographic camera
    // looking along −z and a small red lamp at the origin's far side. Each ray enters at
    // θ_i = 30°, bends to θ_t = asin(sin 30°/1.5) = 19.4712°, and leaves parallel to itself
    // (the two faces are parallel), displaced by h·sin(θ_i − θ_t)/cos θ_t = 0.387628 towards −x:
    // so the lamp at x = 0 is seen at x = +0.387628.
    let n = Vec3A::new(30f32.to_radians().sin(), 0.0, 30f32.to_radians().cos());
    let back = -2.0 * n;
    let mut text = ortho(400, 100, 0.5, [0.0, 0.0, 20.0], [0.0, 0.0, 0.0]);
    text += &format!(
        "[[object]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [{}, 0, {}]\nmaterial = \"glass\"\n",
        n.x, n.z
    );
    text += &format!(
        "[[object]]\nkind = \"plane\"\npoint = [{}, 0, {}]\nnormal = [{}, 0, {}]\nmaterial = \"glass\"\n",
        back.x, back.z, -n.x, -n.z
    );
    text +=
        "[[object]]\nkind = \"sphere\"\ncenter = [0, 0, -10]\nradius = 0.1\nmaterial = \"red\"\n";
    let film = render(&scene(&text));
    let view_width = 0.5 * 4.0;
    let x = centroid_x(&film, view_width, 0);
    assert!((x - 0.387_628).abs() < 2e-3, "lamp seen at x = {x}");
    // The lamp is seen at full strength: k_t = 1, no Fresnel, nothing lost on the way.
    let brightest = film.pixels.iter().map(|p| p.x).fold(0.0, f32::max);
    assert!((brightest - 1.0).abs() < 1e-6, "{brightest}");
    // Without the slab it is at x = 0.
    let plain = ortho(400, 100, 0.5, [0.0, 0.0, 20.0], [0.0, 0.0, 0.0])
        + "[[object]]\nkind = \"sphere\"\ncenter = [0, 0, -10]\nradius = 0.1\nmaterial = \"red\"\n";
    assert!(centroid_x(&render(&scene(&plain)), view_width, 0).abs() < 2e-3);
}

#[test]
fn total_internal_reflection_past_the_critical_angle() {
    // Inside glass (η = 1.5) below the surface y = 0, looking up at angle θ from the normal: a red
    // lamp fills the sky above, a green one the floor below. For θ below the critical angle
    // asin(1/1.5) = 41.8103° the ray leaves (red); past it the ray is totally reflected and,
    // since k_t's share goes into the reflection, sees the green floor at full strength.
    for (theta, expect) in [
        (40.8f32, Vec3A::X),
        (42.8, Vec3A::Y),
        (20.0, Vec3A::X),
        (70.0, Vec3A::Y),
    ] {
        let d = Vec3A::new(theta.to_radians().sin(), theta.to_radians().cos(), 0.0);
        let eye = Vec3A::new(0.0, -1.0, 0.0) - 0.5 * d;
        let look = eye + d;
        let mut text = ortho(4, 4, 0.01, eye.to_array(), look.to_array());
        text += "[[object]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\nmaterial = \"glass\"\n";
        text += "[[object]]\nkind = \"plane\"\npoint = [0, 50, 0]\nnormal = [0, -1, 0]\nmaterial = \"red\"\n";
        text += "[[object]]\nkind = \"plane\"\npoint = [0, -50, 0]\nnormal = [0, 1, 0]\nmaterial = \"green\"\n";
        let c = render(&scene(&text)).get(2, 2);
        assert!((c - expect).abs().max_element() < 1e-6, "θ = {theta}°: {c}");
    }
}

#[test]
fn a_glass_sphere_seen_head_on_inverts_the_scene_behind_it() {
    // A glass ball (R = 1, η = 1.5) at the origin; far behind, a red lamp on the right
    // (x ∈ [0.5, 5.5]) and a blue one on the left (x ∈ [−5.5, −0.5]). A ray entering the ball at
    // x = +0.2 crosses the axis and reaches z = −20 at x = −2.5198 (Snell at both surfaces, worked
    // out in double precision): blue. At x = −0.2 it sees red. Without the ball both see nothing.
    let mut text = ortho(200, 2, 0.02, [0.0, 0.0, 20.0], [0.0, 0.0, 0.0]);
    text +=
        "[[object]]\nkind = \"sphere\"\ncenter = [3, 0, -20]\nradius = 2.5\nmaterial = \"red\"\n";
    text +=
        "[[object]]\nkind = \"sphere\"\ncenter = [-3, 0, -20]\nradius = 2.5\nmaterial = \"blue\"\n";
    let without = render(&scene(&text));
    let with = render(&scene(&(text + "[[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"glass\"\n")));
    // The view is 2 units wide over 200 px: x = +0.2 is pixel 120, x = −0.2 is pixel 80.
    assert_eq!(without.get(120, 0), Vec3A::ZERO);
    assert_eq!(without.get(80, 0), Vec3A::ZERO);
    assert!(
        (with.get(120, 0) - Vec3A::Z).abs().max_element() < 1e-6,
        "{}",
        with.get(120, 0)
    );
    assert!(
        (with.get(80, 0) - Vec3A::X).abs().max_element() < 1e-6,
        "{}",
        with.get(80, 0)
    );
}

#[test]
fn a_mirror_at_45_degrees_shows_a_known_object_at_the_known_pixel() {
    // The mirror y + z = 0 (normal (0, 1, 1)/√2) turns the camera's rays (0, 0, −1) into (0, 1, 0).
    // A ray from image point (x, y) meets the mirror at (x, y, −y) and goes up; a green lamp of
    // radius 0.5 at (2, 10, −1) is met by those with x ∈ 2 ± 0.5 and −y ∈ −1 ± 0.5: it is seen
    // centred at image point (2, 1).
    let mut text = ortho(200, 200, 8.0, [0.0, 0.0, 20.0], [0.0, 0.0, 0.0]);
    text += "[[object]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 1]\nmaterial = \"mirror\"\n";
    text +=
        "[[object]]\nkind = \"sphere\"\ncenter = [2, 10, -1]\nradius = 0.5\nmaterial = \"green\"\n";
    let film = render(&scene(&text));
    // 8 units over 200 px: image point (2, 1) is pixel (150, 75).
    assert!(
        (film.get(150, 75) - Vec3A::Y).abs().max_element() < 1e-6,
        "{}",
        film.get(150, 75)
    );
    assert_eq!(film.get(150, 100), Vec3A::ZERO); // image point (2, 0): the ray goes past it
    let (mut cx, mut cy, mut n) = (0.0, 0.0, 0);
    for y in 0..200 {
        for x in 0..200 {
            if film.get(x, y).y > 0.5 {
                cx += (x as f32 + 0.5) / 25.0 - 4.0;
                cy += 4.0 - (y as f32 + 0.5) / 25.0;
                n += 1;
            }
        }
    }
    let (cx, cy) = (cx / n as f32, cy / n as f32);
    assert!(
        (cx - 2.0).abs() < 0.02 && (cy - 1.0).abs() < 0.02,
        "seen at ({cx}, {cy})"
    );
    // max_depth = 0 turns the ray-traced terms off: the mirror is black.
    let film = render(&scene(
        &text.replace("ambient = 0\n", "ambient = 0\nmax_depth = 0\n"),
    ));
    assert_eq!(film.get(150, 75), Vec3A::ZERO);
}

#[test]
fn glass_of_index_one_is_invisible() {
    // η = 1 bends nothing: a clear sphere with k_t = 1 changes no pixel of the scene behind it.
    let base = Scene::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/colored.toml"),
    )
    .unwrap();
    let mut plain = base.clone();
    plain.image.width = 180;
    plain.image.height = 90;
    let mut with = plain.clone();
    let glass = illum::scene::NamedMaterial {
        name: "clear".into(),
        material: illum_shading::Material {
            k_a: Vec3A::ZERO,
            k_d: Vec3A::ZERO,
            k_s: Vec3A::ZERO,
            k_t: Vec3A::ONE,
            ior: 1.0,
            ..illum_shading::Material::default()
        },
        model: None,
        fresnel: false,
        maps: None,
    };
    with.materials.push(glass);
    with.objects.push(illum::scene::Object {
        shape: illum::geometry::Shape::Sphere(illum::geometry::Sphere {
            center: Vec3A::new(0.0, 0.0, 4.0),
            radius: 1.5,
        }),
        material: with.materials.len() - 1,
    });
    let (a, b) = (render(&plain), render(&with));
    let worst = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| (*p - *q).abs().max_element())
        .fold(0.0, f32::max);
    assert!(worst < 1e-3, "η = 1 glass changed a pixel by {worst}");
}

#[test]
fn transparent_objects_cast_attenuated_shadows() {
    // A floor lit from straight above; a pane with k_t = 0.25 between: the floor under it gets
    // k_a I_a + 0.25·k_d I_p = 0.1 + 0.25·0.5 = 0.225 (attenuated, not bent); an opaque pane gives 0.1.
    let text = |kt: f32| {
        format!(
            r#"
[image]
width = 3
height = 3
[camera]
projection = "orthographic"
eye = [0, 0.5, 0]
look_at = [0, 0, 0]
up = [0, 0, -1]
height = 0.1
[shading]
model = "lambert"
shadows = true
[[light]]
kind = "directional"
direction = [0, -1, 0]
[material.floor]
ka = 0.1
kd = 0.5
[material.pane]
ka = 0
kd = 0
kt = {kt}
[[object]]
kind = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]
material = "floor"
[[object]]
kind = "plane"
point = [0, 2, 0]
normal = [0, 1, 0]
material = "pane"
"#
        )
    };
    assert!((render(&scene(&text(0.25))).get(1, 1).x - 0.225).abs() < 1e-6);
    assert!((render(&scene(&text(0.0))).get(1, 1).x - 0.1).abs() < 1e-6);
}

#[test]
fn no_nan_for_grazing_rays_and_rays_on_surfaces() {
    // A glass and a mirror sphere resting on a mirror floor, rendered at a resolution where
    // many rays graze the silhouettes; the eye sits exactly on the floor plane.
    let mut text = String::from("[image]\nwidth = 160\nheight = 120\n[camera]\neye = [0, 0, 8]\nlook_at = [0, 0, 0]\n[shading]\nshadows = true\nmax_depth = 8\n[[light]]\nkind = \"point\"\nposition = [3, 5, 5]\n");
    text += MATERIALS;
    text += "[[object]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\nmaterial = \"mirror\"\n";
    text +=
        "[[object]]\nkind = \"sphere\"\ncenter = [-1, 1, 0]\nradius = 1\nmaterial = \"glass\"\n";
    text +=
        "[[object]]\nkind = \"sphere\"\ncenter = [1.2, 1, 0]\nradius = 1\nmaterial = \"mirror\"\n";
    let film = render(&scene(&text));
    assert!(film.pixels.iter().all(|p| p.is_finite()));
}

/// A plane seen at a grazing angle is hit about 10⁴ units away, where a hit point's f32
/// coordinates are only good to about 1e-3: the shadow-ray offset must grow with |P| or the
/// plane shadows itself in a salt-and-pepper pattern (found by the rigid-motion property test,
/// proptest seed 5e54a747…). Every pixel here sees the lit plane: the same value, the plane's
/// Lambert term I_p k_d N·L with N·L = n_z/|n| = 0.55632824/1.0862 = 0.512029, under the light
/// (0, 0, 0.9395072): 0.9395072 · 0.8 · 0.512029 = 0.384844 → byte 98 in blue.
#[test]
fn a_plane_hit_far_away_does_not_shadow_itself() {
    let s = scene(
        r#"
[image]
width = 24
height = 24
[camera]
projection = "orthographic"
height = 2.5
eye = [1.5361266, -1.3219696, 2.2119474]
look_at = [0, 0, 0]
[shading]
model = "lambert"
ambient = 0.0
shadows = true
[[light]]
kind = "directional"
direction = [0, 0, -0.33624136]
intensity = [0, 0, 0.9395072]
[[object]]
kind = "plane"
point = [14.380336, 0, 0]
normal = [-0.9222198, -0.14327419, 0.55632824]
"#,
    );
    let film = render(&s);
    for (i, p) in film.pixels.iter().enumerate() {
        assert!((p.z - 0.384844).abs() < 2e-5, "pixel {i}: {p}");
    }
}

/// Two facing mirrors with a glow of their own: plane A (z = 0) and plane B (z = 10), each
/// emitting 0.25 and reflecting k_r = 0.5. A camera ray between them hits A, its reflection
/// B, that one's A again, and so on: the ray of depth k carries the weight 0.5^k, so the pixel
/// is 0.25 · Σ 0.5^k over the depths traced.
fn facing_mirrors(max_depth: u32, bailout: Option<f32>) -> f32 {
    let mut text = ortho(4, 4, 1.0, [0.0, 0.0, 5.0], [0.0, 0.0, 0.0]);
    text = text.replace(
        "ambient = 0\n",
        &format!("ambient = 0\nmax_depth = {max_depth}\n"),
    );
    if let Some(b) = bailout {
        text = text.replace("ambient = 0\n", &format!("ambient = 0\nbailout = {b}\n"));
    }
    text += "[material.glow]\nka = 0\nkd = 0\nemission = 0.25\nkr = 0.5\n";
    text += "[[object]]\nkind = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 1]\nmaterial = \"glow\"\n";
    text += "[[object]]\nkind = \"plane\"\npoint = [0, 0, 10]\nnormal = [0, 0, -1]\nmaterial = \"glow\"\n";
    render(&scene(&text)).get(1, 2).x
}

#[test]
fn the_bailout_stops_rays_whose_accumulated_weight_is_below_it() {
    // Default 1/255: depth 7 (0.5^7 = 1/128) is traced, depth 8 (1/256 < 1/255) is not, so
    // with max_depth 8 the sum stops at k = 7: 0.25 · (2 − 2^−7) = 255/512 = 0.498046875.
    assert_eq!(facing_mirrors(8, None), 255.0 / 512.0);
    // 0 traces every ray to max_depth: 0.25 · (2 − 2^−8) = 511/1024 = 0.4990234375.
    assert_eq!(facing_mirrors(8, Some(0.0)), 511.0 / 1024.0);
    // max_depth still counts bounces: with max_depth 3 the bailout never acts,
    // 0.25 · (2 − 2^−3) = 0.46875.
    assert_eq!(facing_mirrors(3, None), 0.468_75);
    assert_eq!(facing_mirrors(3, Some(0.0)), 0.468_75);
    // A weight equal to the bailout is traced (≥): bailout 0.25 keeps depth 2 (0.25) and
    // drops depth 3 (0.125): 0.25 · (1 + 0.5 + 0.25) = 0.4375.
    assert_eq!(facing_mirrors(8, Some(0.25)), 0.4375);
    // Above k_r itself, nothing is reflected: the glow alone.
    assert_eq!(facing_mirrors(8, Some(0.6)), 0.25);
}

#[test]
fn the_bailout_is_checked_and_written_back() {
    let bad = ortho(4, 4, 1.0, [0.0, 0.0, 5.0], [0.0, 0.0, 0.0])
        .replace("ambient = 0\n", "ambient = 0\nbailout = 1.5\n");
    let e = Scene::from_toml("test.toml", &bad).unwrap_err().to_string();
    assert!(
        e.contains("`shading.bailout` is 1.5: expected a weight in [0, 1]"),
        "{e}"
    );
    let negative = bad.replace("bailout = 1.5", "bailout = -0.1");
    let e = Scene::from_toml("test.toml", &negative)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`shading.bailout` is -0.1: expected a number ≥ 0"),
        "{e}"
    );
    // The default, and a value, survive the canonical settings text.
    let s = scene(&ortho(4, 4, 1.0, [0.0, 0.0, 5.0], [0.0, 0.0, 0.0]));
    assert_eq!(s.shading.bailout, 1.0 / 255.0);
    let again = Scene::from_toml("again.toml", &s.settings_toml()).unwrap();
    assert_eq!(again.shading.bailout, 1.0 / 255.0);
}
