//! Every formula of the lecture ("Models of Local Illumination") and of the semantics in
//! `docs/scene-format.md`, checked against values derived by hand.
//!
//! Each expected number is written out in a comment and either typed in as a literal or
//! computed from the closed form in f64 — never by calling the crate. Geometry is chosen from
//! 3-4-5 triangles so that most cosines are exact decimals: a light at (3, 0, 4) seen from the
//! origin is at distance d = 5 in direction L = (0.6, 0, 0.8), and with N = (0, 0, 1):
//! N·L = 0.8 and R = 2N(N·L) − L = (0, 0, 1.6) − (0.6, 0, 0.8) = (−0.6, 0, 0.8).

use illum_shading::{
    ambient, blinn_phong, halfway, lambert, n_dot_h, phong, r_dot_v, reflect, reflect_dir, refract,
    schlick, schlick_f0, shade, shade_each, Attenuation, DepthCue, Fog, FogMode, Light, LightTerms,
    Material, Model, Settings, Shade, SpecularWeight, Spot, SurfacePoint, Vec3A, Viewer,
};

/// The lecture's vector forms of the formulas, through the crate's own functions: `N·L`,
/// `R·V` and `N·H` from the vectors, then [`lambert`], [`phong`] and [`blinn_phong`].
fn lambert_v(n: Vec3A, l: Vec3A) -> f32 {
    lambert(n.dot(l))
}

fn phong_v(n: Vec3A, l: Vec3A, v: Vec3A, e: f32) -> f32 {
    phong(n.dot(l), r_dot_v(n.dot(l), n.dot(v), l.dot(v)), &e)
}

fn blinn_v(n: Vec3A, l: Vec3A, v: Vec3A, e: f32) -> f32 {
    blinn_phong(n.dot(l), n_dot_h(n.dot(l), n.dot(v), l.dot(v)), &e)
}

/// Relative tolerance for f32 results (with a tiny absolute floor for values near 0).
const REL: f64 = 1e-6;

#[track_caller]
fn close(actual: f32, expected: f64) {
    let tol = REL * expected.abs() + 1e-9;
    assert!(
        (f64::from(actual) - expected).abs() <= tol,
        "got {actual}, expected {expected} (±{tol:e})"
    );
}

#[track_caller]
fn close_tol(actual: f32, expected: f64, rel: f64) {
    let tol = rel * expected.abs() + 1e-9;
    assert!(
        (f64::from(actual) - expected).abs() <= tol,
        "got {actual}, expected {expected} (±{tol:e})"
    );
}

#[track_caller]
fn close3(actual: Vec3A, expected: [f64; 3]) {
    for (i, e) in expected.into_iter().enumerate() {
        let tol = REL * e.abs() + 1e-7;
        assert!(
            (f64::from(actual[i]) - e).abs() <= tol,
            "channel {i}: got {actual}, expected {expected:?}"
        );
    }
}

fn grey(x: f64) -> [f64; 3] {
    [x, x, x]
}

/// Unit vector in the xz-plane at `deg` degrees from +z, towards +x.
fn at_angle(deg: f32) -> Vec3A {
    let r = deg.to_radians();
    Vec3A::new(r.sin(), 0.0, r.cos())
}

fn no_shadows(_: usize, _: &illum_shading::LightSample) -> f32 {
    1.0
}

fn shade1(model: Model, i_a: Vec3A, m: &Material, lights: &[Light], sp: &SurfacePoint) -> Shade {
    shade(&Settings::new(model, i_a), m, lights, sp, no_shadows)
}

fn origin_up(v: Vec3A) -> SurfacePoint {
    SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, v)
}

/// The light of the 3-4-5 triangle: at (3, 0, 4), d = 5 from the origin, L = (0.6, 0, 0.8).
fn light_345(i_p: f32) -> Light {
    Light::point(Vec3A::new(3.0, 0.0, 4.0), Vec3A::splat(i_p))
}

// ---------------------------------------------------------------------------------------------
// a) Ambient lighting: I = k_a I_a
// ---------------------------------------------------------------------------------------------

#[test]
fn ambient_grey() {
    // k_a = 0.3, I_a = 0.5, O_d = 1 → I = 0.3 · 0.5 = 0.15
    close3(
        ambient(Vec3A::splat(0.3), Vec3A::splat(0.5), Vec3A::ONE),
        grey(0.15),
    );
    // Through shade(): the lecture's figure values k_a = 0.1, I_a = 1 → 0.1 on every face,
    // whatever the normal, the light or the viewer ("the edges are not distinguished").
    let m = Material::lecture(0.1, 0.45, 0.5, 27.0, Vec3A::ONE);
    let lights = [light_345(1.0)];
    for n in [Vec3A::Z, Vec3A::X, -Vec3A::Z, at_angle(60.0)] {
        let sp = SurfacePoint::new(Vec3A::ZERO, n, Vec3A::Y);
        let s = shade1(Model::Ambient, Vec3A::ONE, &m, &lights, &sp);
        close3(s.color(), grey(0.1));
        assert_eq!(s.diffuse, Vec3A::ZERO);
        assert_eq!(s.specular, Vec3A::ZERO);
    }
}

#[test]
fn ambient_coloured() {
    // k_a = 0.2, I_a = (1, 0.5, 0.25), O_d = (0.5, 1, 0.8)
    // → I = (0.2·1·0.5, 0.2·0.5·1, 0.2·0.25·0.8) = (0.1, 0.1, 0.04)
    let i_a = Vec3A::new(1.0, 0.5, 0.25);
    let o_d = Vec3A::new(0.5, 1.0, 0.8);
    close3(ambient(Vec3A::splat(0.2), i_a, o_d), [0.1, 0.1, 0.04]);
    let m = Material::lecture(0.2, 0.7, 0.3, 10.0, o_d);
    let s = shade1(Model::Ambient, i_a, &m, &[], &origin_up(Vec3A::Z));
    close3(s.color(), [0.1, 0.1, 0.04]);
}

// ---------------------------------------------------------------------------------------------
// b) Diffuse reflection: I = k_d I_p cos θ / (d + d0), cos θ = N·L
// ---------------------------------------------------------------------------------------------

#[test]
fn lambert_factor_is_cos_theta() {
    // N = (0,0,1): L along N → cos 0° = 1; L at 60° → cos 60° = 0.5; at 90° → 0.
    close(lambert_v(Vec3A::Z, Vec3A::Z), 1.0);
    close(lambert_v(Vec3A::Z, at_angle(60.0)), 0.5);
    assert_eq!(lambert_v(Vec3A::Z, Vec3A::X), 0.0);
}

#[test]
fn lambert_with_elementary_distance() {
    // N = (0,0,1), light at 60° at distance d = 3: position 3·(sin 60°, 0, cos 60°).
    // N·L = cos 60° = 0.5; k_d = 0.45, I_p = 1, d = 3, d0 = 1 → 0.45·0.5/(3 + 1) = 0.05625
    let light = Light::point(3.0 * at_angle(60.0), Vec3A::ONE)
        .with_attenuation(Attenuation::Elementary { d0: 1.0 });
    let m = Material::lecture(0.0, 0.45, 0.0, 1.0, Vec3A::ONE);
    let s = shade1(
        Model::Lambert,
        Vec3A::ONE,
        &m,
        &[light],
        &origin_up(Vec3A::Z),
    );
    close3(s.diffuse, grey(0.05625));
    close3(s.ambient, grey(0.0));
    close3(s.color(), grey(0.05625));
    // The diffuse term does not depend on the viewer: V at 70° gives the same number.
    let s = shade1(
        Model::Lambert,
        Vec3A::ONE,
        &m,
        &[light],
        &origin_up(at_angle(-70.0)),
    );
    close3(s.color(), grey(0.05625));
}

#[test]
fn ambient_plus_diffuse() {
    // I = k_a I_a + k_d I_p N·L / (d + d0)
    // light at (3,0,4): d = 5, N·L = 0.8; k_a = 0.1, I_a = 1, k_d = 0.45, I_p = 1, d0 = 1
    // → 0.1 + 0.45·0.8/6 = 0.1 + 0.06 = 0.16
    let light = light_345(1.0).with_attenuation(Attenuation::Elementary { d0: 1.0 });
    let m = Material::lecture(0.1, 0.45, 0.5, 27.0, Vec3A::ONE);
    let s = shade1(
        Model::Lambert,
        Vec3A::ONE,
        &m,
        &[light],
        &origin_up(Vec3A::Z),
    );
    close3(s.ambient, grey(0.1));
    close3(s.diffuse, grey(0.06));
    assert_eq!(s.specular, Vec3A::ZERO, "lambert has no specular term");
    close3(s.color(), grey(0.16));
}

// ---------------------------------------------------------------------------------------------
// c) Specular reflection / Phong: I_s = k_s I_p (R·V)^n / (d + d0), R = 2N(N·L) − L
// ---------------------------------------------------------------------------------------------

#[test]
fn reflect_vector_by_hand() {
    // N = (0,0,1), L = (0.6, 0, 0.8): N·L = 0.8, R = 2·0.8·(0,0,1) − (0.6,0,0.8) = (−0.6, 0, 0.8)
    close3(
        reflect(Vec3A::Z, Vec3A::new(0.6, 0.0, 0.8)),
        [-0.6, 0.0, 0.8],
    );
    // Tilted normal N = (0, 0.6, 0.8), L = (0, 0, 1): N·L = 0.8,
    // R = 1.6·(0, 0.6, 0.8) − (0,0,1) = (0, 0.96, 0.28)
    close3(
        reflect(Vec3A::new(0.0, 0.6, 0.8), Vec3A::Z),
        [0.0, 0.96, 0.28],
    );
    // A travelling ray d = (0.6, 0, −0.8) mirrored about N = z: d − 2N(N·d) = (0.6, 0, 0.8)
    close3(
        reflect_dir(Vec3A::new(0.6, 0.0, -0.8), Vec3A::Z),
        [0.6, 0.0, 0.8],
    );
}

#[test]
fn phong_specular_by_hand() {
    let l = Vec3A::new(0.6, 0.0, 0.8);
    // R = (−0.6, 0, 0.8) (see reflect_vector_by_hand). V = (0,0,1): R·V = 0.8, n = 3 → 0.512
    close(phong_v(Vec3A::Z, l, Vec3A::Z, 3.0), 0.512);
    // V exactly along R = (−0.6, 0, 0.8): R·V = 1 → 1 for any n
    close(phong_v(Vec3A::Z, l, Vec3A::new(-0.6, 0.0, 0.8), 27.0), 1.0);
    // V = (0.6, 0, 0.8) (the viewer beside the light): R·V = −0.36 + 0.64 = 0.28, n = 2 → 0.0784
    close(phong_v(Vec3A::Z, l, Vec3A::new(0.6, 0.0, 0.8), 2.0), 0.0784);
    // V = (0.8, 0, 0.6): R·V = −0.48 + 0.48 = 0 → 0; V = (1, 0, 0): R·V = −0.6 < 0 → clamped to 0
    close(phong_v(Vec3A::Z, l, Vec3A::new(0.8, 0.0, 0.6), 1.0), 0.0);
    assert_eq!(phong_v(Vec3A::Z, l, Vec3A::X, 1.0), 0.0);

    // Through shade() with the elementary denominator: d = 5, d0 = 1, k_s = 0.5, I_p = 1, n = 3
    // → I_s = 0.5 · 0.512 / 6 = 0.04266666…
    let light = light_345(1.0).with_attenuation(Attenuation::Elementary { d0: 1.0 });
    let m = Material::lecture(0.0, 0.0, 0.5, 3.0, Vec3A::ONE);
    let s = shade1(Model::Phong, Vec3A::ONE, &m, &[light], &origin_up(Vec3A::Z));
    close3(s.specular, grey(0.5 * 0.512 / 6.0));
    close3(s.diffuse, grey(0.0));
}

#[test]
fn full_elementary_model() {
    // I = k_a I_a + I_p [ k_d/(d+d0) N·L + k_s/(d+d0) (R·V)^n ]
    // k_a = 0.1, I_a = 1, k_d = 0.45, k_s = 0.5, n = 10, I_p = 0.8, light at (3,0,4): d = 5,
    // d0 = 5 → d + d0 = 10; N·L = 0.8; local viewer at (0,0,7) → V = (0,0,1), R·V = 0.8,
    // 0.8^10 = 0.1073741824.
    // I = 0.1 + 0.8·[0.045·0.8 + 0.05·0.1073741824] = 0.1 + 0.8·[0.036 + 0.00536870912]
    //   = 0.1 + 0.8·0.04136870912 = 0.133094967296
    let light = light_345(0.8).with_attenuation(Attenuation::Elementary { d0: 5.0 });
    let m = Material::lecture(0.1, 0.45, 0.5, 10.0, Vec3A::ONE);
    let viewer = Viewer::Local {
        eye: Vec3A::new(0.0, 0.0, 7.0),
    };
    let sp = origin_up(viewer.v(Vec3A::ZERO));
    let s = shade1(Model::Phong, Vec3A::ONE, &m, &[light], &sp);
    close3(s.ambient, grey(0.1));
    close3(s.diffuse, grey(0.8 * 0.036));
    close3(s.specular, grey(0.8 * 0.05 * 0.107_374_182_4));
    close3(s.color(), grey(0.133_094_967_296));
}

#[test]
fn lecture_phong_figure_head_on() {
    // The lecture's figure: I_a = I_p = 1, k_a = 0.1, k_d = 0.45, lit head-on (N = L = V,
    // R = V): I = 0.1 + 0.45 + k_s for every n; k_s ∈ {0.1, 0.25, 0.5} → 0.65, 0.8, 1.05
    let light = Light::point(Vec3A::new(0.0, 0.0, 30.0), Vec3A::ONE);
    for (k_s, expected) in [(0.1, 0.65), (0.25, 0.8), (0.5, 1.05)] {
        for n in [3.0, 5.0, 10.0, 27.0, 200.0] {
            let m = Material::lecture(0.1, 0.45, k_s, n, Vec3A::ONE);
            let s = shade1(Model::Phong, Vec3A::ONE, &m, &[light], &origin_up(Vec3A::Z));
            close3(s.color(), grey(expected));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Blinn-Phong: (N·H)^n, H = (L + V)/|L + V|, and the sum over lights
// ---------------------------------------------------------------------------------------------

#[test]
fn halfway_by_hand() {
    // L = (0.6, 0, 0.8), V = (0, 0, 1): L + V = (0.6, 0, 1.8), |L + V| = √3.6 = 1.8973666
    // H = (0.6/√3.6, 0, 1.8/√3.6) = (0.31622777, 0, 0.94868330)
    let s = 3.6f64.sqrt();
    let h = halfway(Vec3A::new(0.6, 0.0, 0.8), Vec3A::Z);
    close3(h, [0.6 / s, 0.0, 1.8 / s]);
    // L = (1,0,0), V = (0,1,0): H = (1,1,0)/√2
    close3(
        halfway(Vec3A::X, Vec3A::Y),
        [0.5f64.sqrt(), 0.5f64.sqrt(), 0.0],
    );
}

#[test]
fn blinn_phong_by_hand() {
    // N·H = 1.8/√3.6 = √0.9, so (N·H)^10 = 0.9^5 = 0.59049
    let l = Vec3A::new(0.6, 0.0, 0.8);
    close(blinn_v(Vec3A::Z, l, Vec3A::Z, 10.0), 0.59049);
    // N·H^2 = 0.9
    close(blinn_v(Vec3A::Z, l, Vec3A::Z, 2.0), 0.9);
    // Mirror configuration L = (−0.6,0,0.8), V = (0.6,0,0.8): H = (0,0,1.6)/1.6 = N → 1
    close(
        blinn_v(
            Vec3A::Z,
            Vec3A::new(-0.6, 0.0, 0.8),
            Vec3A::new(0.6, 0.0, 0.8),
            200.0,
        ),
        1.0,
    );
    // The same geometry in Phong is R·V = 0.8 (not √0.9): the two models differ.
    close(phong_v(Vec3A::Z, l, Vec3A::Z, 10.0), 0.107_374_182_4);

    // The lecture's formula with one light, no attenuation:
    // I = k_a I_a + [k_d N·L + k_s (N·H)^n] I_ls = 0.1 + 0.45·0.8 + 0.5·0.59049 = 0.755245
    let m = Material::lecture(0.1, 0.45, 0.5, 10.0, Vec3A::ONE);
    let s = shade1(
        Model::BlinnPhong,
        Vec3A::ONE,
        &m,
        &[light_345(1.0)],
        &origin_up(Vec3A::Z),
    );
    close3(s.specular, grey(0.295_245));
    close3(s.color(), grey(0.755_245));
}

#[test]
fn sum_over_three_lights() {
    // I = k_a I_a + Σ_ls [k_d (N·L_ls) + k_s (N·H_ls)^n] I_ls, k_a = 0.1, I_a = 1, k_d = 0.45,
    // k_s = 0.5, n = 10, N = V = (0,0,1), no attenuation.
    // light 1: point at (3,0,4), L = (0.6,0,0.8), I = 1: N·L = 0.8, (N·H)^10 = 0.9^5 = 0.59049
    //          → 0.36 + 0.295245 = 0.655245
    // light 2: directional travelling (0,0,−1), L = (0,0,1) = V, H = N, I = 0.5
    //          → (0.45 + 0.5)·0.5 = 0.475
    // light 3: point at (0,−4,3), L = (0,−0.8,0.6), I = 0.25: N·L = 0.6,
    //          L + V = (0,−0.8,1.6), N·H = 1.6/√3.2 = √0.8, (N·H)^10 = 0.8^5 = 0.32768
    //          → (0.27 + 0.16384)·0.25 = 0.10846
    // I = 0.1 + 0.655245 + 0.475 + 0.10846 = 1.338705
    let lights = [
        light_345(1.0),
        Light::directional(-Vec3A::Z, Vec3A::splat(0.5)),
        Light::point(Vec3A::new(0.0, -4.0, 3.0), Vec3A::splat(0.25)),
    ];
    let m = Material::lecture(0.1, 0.45, 0.5, 10.0, Vec3A::ONE);
    let s = shade1(
        Model::BlinnPhong,
        Vec3A::ONE,
        &m,
        &lights,
        &origin_up(Vec3A::Z),
    );
    close3(s.diffuse, grey(0.36 + 0.225 + 0.0675));
    close3(s.specular, grey(0.295_245 + 0.25 + 0.040_96));
    close3(s.color(), grey(1.338_705));

    // Two lights with Phong: light 1 (R·V = 0.8, 0.8^10 = 0.1073741824) and light 2 (R = V):
    // I = 0.1 + (0.36 + 0.0536870912) + (0.45 + 0.5)·0.5 = 0.9886870912
    let s = shade1(
        Model::Phong,
        Vec3A::ONE,
        &m,
        &lights[..2],
        &origin_up(Vec3A::Z),
    );
    close3(s.color(), grey(0.988_687_091_2));
}

// ---------------------------------------------------------------------------------------------
// Attenuation: f_att = min(1, 1/(kc + kl d + kq d²)), and OpenGL's unclamped form
// ---------------------------------------------------------------------------------------------

#[test]
fn f_att_clamped() {
    let f = Attenuation::Clamped {
        kc: 1.0,
        kl: 0.1,
        kq: 0.01,
    };
    // d = 10: 1 + 1 + 1 = 3 → 1/3;  d = 5: 1 + 0.5 + 0.25 = 1.75 → 4/7;  d = 0: 1/1 = 1
    close(f.factor(10.0), 1.0 / 3.0);
    close(f.factor(5.0), 4.0 / 7.0);
    close(f.factor(0.0), 1.0);
    // Clamping at 1: kc = 0.5, kl = 0.25 → d = 1: 1/0.75 = 1.33 → 1; d = 2: 1/1 = 1;
    // d = 4: 1/1.5 = 0.6667
    let f = Attenuation::Clamped {
        kc: 0.5,
        kl: 0.25,
        kq: 0.0,
    };
    assert_eq!(f.factor(1.0), 1.0);
    assert_eq!(f.factor(0.0), 1.0); // 1/0.5 = 2 → 1
    close(f.factor(2.0), 1.0);
    close(f.factor(4.0), 1.0 / 1.5);

    // In the improved model I = k_a I_a + f_att [k_d N·L + k_s (V·R)^n] I_ls:
    // light at (6,0,8): d = 10, L = (0.6,0,0.8), f_att = 1/3 (as above); V = (0,0,1), R·V = 0.8,
    // n = 3 → 0.512; k_a = 0.1, k_d = 0.45, k_s = 0.5
    // I = 0.1 + (0.36 + 0.256)/3 = 0.1 + 0.205333… = 0.305333…
    let light = Light::point(Vec3A::new(6.0, 0.0, 8.0), Vec3A::ONE).with_attenuation(
        Attenuation::Clamped {
            kc: 1.0,
            kl: 0.1,
            kq: 0.01,
        },
    );
    let m = Material::lecture(0.1, 0.45, 0.5, 3.0, Vec3A::ONE);
    let s = shade1(Model::Phong, Vec3A::ONE, &m, &[light], &origin_up(Vec3A::Z));
    close3(s.color(), grey(0.1 + 0.616 / 3.0));
    // A light close enough that 1/(…) > 1 is clamped: kc = 0.5 at d = 5 → min(1, 2) = 1
    // → I = 0.1 + 0.36 + 0.256 = 0.716
    let light = light_345(1.0).with_attenuation(Attenuation::Clamped {
        kc: 0.5,
        kl: 0.0,
        kq: 0.0,
    });
    let s = shade1(Model::Phong, Vec3A::ONE, &m, &[light], &origin_up(Vec3A::Z));
    close3(s.color(), grey(0.716));
}

#[test]
fn f_att_opengl_unclamped() {
    // kc = 0.5: 1/0.5 = 2, no min(1, ·)
    close(
        Attenuation::OpenGl {
            kc: 0.5,
            kl: 0.0,
            kq: 0.0,
        }
        .factor(3.0),
        2.0,
    );
    // Physical inverse square {0, 0, 1}: d = 4 → 1/16 = 0.0625; d = 0.5 → 1/0.25 = 4
    let inv_sq = Attenuation::OpenGl {
        kc: 0.0,
        kl: 0.0,
        kq: 1.0,
    };
    close(inv_sq.factor(4.0), 0.0625);
    close(inv_sq.factor(0.5), 4.0);
    // Same coefficients as the clamped form where it would not clamp: 1/(1 + 1 + 1) = 1/3
    close(
        Attenuation::OpenGl {
            kc: 1.0,
            kl: 0.1,
            kq: 0.01,
        }
        .factor(10.0),
        1.0 / 3.0,
    );
    // Through shade(): light at (0,0,0.5) above the origin, inverse square → f_att = 4;
    // k_d = 0.45, N·L = 1 → diffuse = 4·0.45 = 1.8 (never clamped in the shading core)
    let light = Light::point(Vec3A::new(0.0, 0.0, 0.5), Vec3A::ONE).with_attenuation(inv_sq);
    let m = Material::lecture(0.0, 0.45, 0.0, 1.0, Vec3A::ONE);
    let s = shade1(
        Model::Lambert,
        Vec3A::ONE,
        &m,
        &[light],
        &origin_up(Vec3A::Z),
    );
    close3(s.color(), grey(1.8));
}

#[test]
fn none_and_elementary_attenuation() {
    assert_eq!(Attenuation::None.factor(0.0), 1.0);
    assert_eq!(Attenuation::None.factor(1e30), 1.0);
    // 1/(d + d0): d = 3, d0 = 1 → 0.25; d = 0, d0 = 2 → 0.5 (not clamped: d = 0, d0 = 0.5 → 2)
    close(Attenuation::Elementary { d0: 1.0 }.factor(3.0), 0.25);
    close(Attenuation::Elementary { d0: 2.0 }.factor(0.0), 0.5);
    close(Attenuation::Elementary { d0: 0.5 }.factor(0.0), 2.0);
}

// ---------------------------------------------------------------------------------------------
// 2. Colour: I_λ = k_a I_aλ O_dλ + f_att I_pλ [k_d O_dλ N·L + k_s O_sλ (R·V)^n]
// ---------------------------------------------------------------------------------------------

#[test]
fn coloured_per_channel_equations() {
    // O_d = (1, 0.5, 0.25), O_s = (0.5, 1, 1), I_a = (0.2, 0.4, 1), I_p = (1, 0.5, 0.8),
    // k_a = 0.1, k_d = 0.45, k_s = 0.5, n = 3; light at (3,0,4): d = 5, N·L = 0.8, V = z,
    // R·V = 0.8, 0.8^3 = 0.512; f_att = min(1, 1/(1 + 0.1·5 + 0.01·25)) = 1/1.75 = 4/7.
    // I_R = 0.1·0.2·1    + 4/7·1  ·[0.45·1   ·0.8 + 0.5·0.5·0.512] = 0.02  + 4/7·0.488
    //     = 0.298857142857
    // I_G = 0.1·0.4·0.5  + 4/7·0.5·[0.45·0.5 ·0.8 + 0.5·1  ·0.512] = 0.02  + 2/7·0.436
    //     = 0.144571428571
    // I_B = 0.1·1·0.25   + 4/7·0.8·[0.45·0.25·0.8 + 0.5·1  ·0.512] = 0.025 + 3.2/7·0.346
    //     = 0.183171428571
    let expected = [
        0.02 + 4.0 / 7.0 * 0.488,
        0.02 + 2.0 / 7.0 * 0.436,
        0.025 + 3.2 / 7.0 * 0.346,
    ];
    let o_d = Vec3A::new(1.0, 0.5, 0.25);
    let o_s = Vec3A::new(0.5, 1.0, 1.0);
    let i_a = Vec3A::new(0.2, 0.4, 1.0);
    let att = Attenuation::Clamped {
        kc: 1.0,
        kl: 0.1,
        kq: 0.01,
    };
    let light =
        Light::point(Vec3A::new(3.0, 0.0, 4.0), Vec3A::new(1.0, 0.5, 0.8)).with_attenuation(att);
    let mut m = Material::lecture(0.1, 0.45, 0.5, 3.0, o_d);
    m.o_s = o_s;
    let s = shade1(Model::Phong, i_a, &m, &[light], &origin_up(Vec3A::Z));
    close3(s.color(), expected);

    // The MTL/OpenGL colour form with Ka = k_a O_d, Kd = k_d O_d, Ks = k_s O_s means the same:
    // Ka = (0.1, 0.05, 0.025), Kd = (0.45, 0.225, 0.1125), Ks = (0.25, 0.5, 0.5)
    let m = Material::colors(
        Vec3A::new(0.1, 0.05, 0.025),
        Vec3A::new(0.45, 0.225, 0.1125),
        Vec3A::new(0.25, 0.5, 0.5),
        3.0,
    );
    let s = shade1(Model::Phong, i_a, &m, &[light], &origin_up(Vec3A::Z));
    close3(s.color(), expected);
}

#[test]
fn separate_light_diffuse_and_specular_colours() {
    // OpenGL splits I_p into GL_DIFFUSE and GL_SPECULAR. diffuse = (1, 0, 0), specular =
    // (0, 0, 1); k_d = 0.45, k_s = 0.5, N·L = 0.8, R·V = 0.8, n = 3 → 0.512
    // → diffuse = (0.36, 0, 0), specular = (0, 0, 0.256)
    let mut light = light_345(1.0);
    light.diffuse = Vec3A::X;
    light.specular = Vec3A::Z;
    let m = Material::lecture(0.0, 0.45, 0.5, 3.0, Vec3A::ONE);
    let s = shade1(Model::Phong, Vec3A::ONE, &m, &[light], &origin_up(Vec3A::Z));
    close3(s.diffuse, [0.36, 0.0, 0.0]);
    close3(s.specular, [0.0, 0.0, 0.256]);
}

#[test]
fn emission_is_added_unlit() {
    // E = (0.1, 0.2, 0.3) with k_a = 0 and no lights → I = E
    let mut m = Material::lecture(0.0, 0.45, 0.5, 3.0, Vec3A::ONE);
    m.emission = Vec3A::new(0.1, 0.2, 0.3);
    let s = shade1(Model::Ambient, Vec3A::ONE, &m, &[], &origin_up(Vec3A::Z));
    close3(s.color(), [0.1, 0.2, 0.3]);
    // With the light behind the surface and k_a = 0 only E remains, in every model.
    let behind = Light::point(Vec3A::new(0.0, 0.0, -5.0), Vec3A::ONE);
    for model in Model::ALL {
        let s = shade1(model, Vec3A::ONE, &m, &[behind], &origin_up(Vec3A::Z));
        close3(s.emission, [0.1, 0.2, 0.3]);
        close3(s.color(), [0.1, 0.2, 0.3]);
    }
    // Added to the rest: E + k_a I_a + k_d N·L = (0.1,0.2,0.3) + 0.1 + 0.45·0.8
    m.k_a = Vec3A::splat(0.1);
    let s = shade1(
        Model::Lambert,
        Vec3A::ONE,
        &m,
        &[light_345(1.0)],
        &origin_up(Vec3A::Z),
    );
    close3(s.color(), [0.56, 0.66, 0.76]);
}

// ---------------------------------------------------------------------------------------------
// 3. Atmospheric attenuation: I' = s0 I + (1 − s0) I_dc,
//    s0 = s_b + (z0 − z_b)(s_f − s_b)/(z_f − z_b), z0 clamped to [z_f, z_b]
// ---------------------------------------------------------------------------------------------

#[test]
fn depth_cue_typical_scales() {
    let cue = DepthCue {
        z_front: 10.0,
        z_back: 40.0,
        s_front: 1.0,
        s_back: 0.0,
        color: Vec3A::splat(0.5),
    };
    // z0 = 16: s0 = 0 + (16 − 40)(1 − 0)/(10 − 40) = −24/−30 = 0.8
    close(cue.s0(16.0), 0.8);
    // I = (1, 0.5, 0): I' = 0.8·I + 0.2·0.5 = (0.9, 0.5, 0.1)
    close3(cue.apply(Vec3A::new(1.0, 0.5, 0.0), 16.0), [0.9, 0.5, 0.1]);
    // at the planes: z0 = z_f → s_f = 1, z0 = z_b → s_b = 0
    close(cue.s0(10.0), 1.0);
    close(cue.s0(40.0), 0.0);
    // z0 = 5 is in front of z_f: clamped to z_f → s0 = 1 → I' = I
    close(cue.s0(5.0), 1.0);
    close3(cue.apply(Vec3A::new(1.0, 0.5, 0.0), 5.0), [1.0, 0.5, 0.0]);
    // z0 = 100 is behind z_b: clamped to z_b → s0 = 0 → I' = I_dc
    close(cue.s0(100.0), 0.0);
    close3(cue.apply(Vec3A::new(1.0, 0.5, 0.0), 100.0), grey(0.5));
    // Acts on the unclamped value: I = 3 at z0 = 16 → 0.8·3 + 0.2·0.5 = 2.5
    close3(cue.apply(Vec3A::splat(3.0), 16.0), grey(2.5));
}

#[test]
fn depth_cue_other_scales() {
    let cue = DepthCue {
        z_front: 10.0,
        z_back: 40.0,
        s_front: 0.9,
        s_back: 0.2,
        color: Vec3A::new(0.0, 0.0, 1.0),
    };
    // z0 = 20: s0 = 0.2 + (20 − 40)(0.9 − 0.2)/(10 − 40) = 0.2 + (−20)(0.7)/(−30) = 0.6666667
    close(cue.s0(20.0), 0.2 + 14.0 / 30.0);
    // z0 = 2 (in front) → s_f = 0.9; z0 = 50 (behind) → s_b = 0.2
    close(cue.s0(2.0), 0.9);
    close(cue.s0(50.0), 0.2);
    // I = (1,1,0), I_dc = (0,0,1): in front I' = (0.9, 0.9, 0.1); behind I' = (0.2, 0.2, 0.8)
    close3(cue.apply(Vec3A::new(1.0, 1.0, 0.0), 2.0), [0.9, 0.9, 0.1]);
    close3(cue.apply(Vec3A::new(1.0, 1.0, 0.0), 50.0), [0.2, 0.2, 0.8]);
    // at z0 = 20: I' = (2/3, 2/3, 1/3)
    close3(
        cue.apply(Vec3A::new(1.0, 1.0, 0.0), 20.0),
        [2.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0],
    );
}

#[test]
fn fog_linear_exp_exp2() {
    let black = Vec3A::ZERO;
    let linear = Fog {
        mode: FogMode::Linear {
            start: 10.0,
            end: 40.0,
        },
        color: Vec3A::splat(0.5),
    };
    // f = (end − z)/(end − start): z = 16 → 24/30 = 0.8; z = 5 → 35/30 → clamped to 1;
    // z = 50 → −10/30 → clamped to 0; z = 40 → 0; z = 10 → 1
    close(linear.factor(16.0), 0.8);
    assert_eq!(linear.factor(5.0), 1.0);
    assert_eq!(linear.factor(50.0), 0.0);
    close(linear.factor(40.0), 0.0);
    close(linear.factor(10.0), 1.0);
    // C' = f C + (1 − f) C_fog: C = (1, 0, 0.5), f = 0.8 → (0.9, 0.1, 0.5)
    close3(
        linear.apply(Vec3A::new(1.0, 0.0, 0.5), 16.0),
        [0.9, 0.1, 0.5],
    );
    // exp: e^(−0.1·10) = e^−1 = 0.36787944
    let exp = Fog {
        mode: FogMode::Exp { density: 0.1 },
        color: black,
    };
    close(exp.factor(10.0), (-1.0f64).exp());
    close(exp.factor(0.0), 1.0);
    // exp2: e^(−(0.1·20)²) = e^−4 = 0.018315639
    let exp2 = Fog {
        mode: FogMode::Exp2 { density: 0.1 },
        color: black,
    };
    close(exp2.factor(20.0), (-4.0f64).exp());
    // fog to black: C' = e^−4 · C
    close3(exp2.apply(Vec3A::ONE, 20.0), grey((-4.0f64).exp()));
}

// ---------------------------------------------------------------------------------------------
// Lights: spot cone and exponent, directional, the light's own ambient
// ---------------------------------------------------------------------------------------------

#[test]
fn spot_cutoff_and_exponent() {
    // Spot at (0,0,5) shining down −z, cutoff 30°, exponent 2; points on the plane z = 0.
    let spot = Spot::new(-Vec3A::Z, 30.0, 2.0);
    // cos 30° = √3/2 = 0.8660254
    close(spot.cos_cutoff, 0.75f64.sqrt());
    // On the axis: −L·s = 1 → 1² = 1
    close(spot.factor(Vec3A::Z), 1.0);
    // 20° off the axis: −L·s = cos 20°, factor cos²20° = 0.88302222
    close(
        spot.factor(at_angle(20.0)),
        20f64.to_radians().cos().powi(2),
    );
    // 40° off: outside the 30° cone → 0
    assert_eq!(spot.factor(at_angle(40.0)), 0.0);
    // 30.5° off: just outside → 0
    assert_eq!(spot.factor(at_angle(30.5)), 0.0);
    // 29.5° off: just inside → cos²29.5° = 0.75748
    close(
        spot.factor(at_angle(29.5)),
        29.5f64.to_radians().cos().powi(2),
    );

    // Exactly at the boundary, −L·s = cos(cutoff): inside (SCENE: "where −L·s ≥ cos(cutoff)"),
    // factor cos²30° = 0.75. Build L with L·(0,0,1) equal to the stored cosine bit for bit
    // (−L·s = L.z exactly for s = −z). One ulp further out is outside.
    let c = spot.cos_cutoff;
    let l = Vec3A::new((1.0 - c * c).sqrt(), 0.0, c);
    close_tol(spot.factor(l), 0.75, 1e-6);
    let c_out = f32::from_bits(c.to_bits() - 1);
    let l_out = Vec3A::new((1.0 - c_out * c_out).sqrt(), 0.0, c_out);
    assert_eq!(spot.factor(l_out), 0.0);

    // Exponent 0: uniform inside the cone.
    let flat = Spot::new(-Vec3A::Z, 30.0, 0.0);
    close(flat.factor(at_angle(20.0)), 1.0);
    assert_eq!(flat.factor(at_angle(40.0)), 0.0);
    // Exponent 10 on the 20° ray: cos^10 20° = 0.53810
    let sharp = Spot::new(-Vec3A::Z, 30.0, 10.0);
    close(
        sharp.factor(at_angle(20.0)),
        20f64.to_radians().cos().powi(10),
    );
    // Cutoff 180: no cone, factor 1 in every direction (even behind the spot).
    let all = Spot::new(-Vec3A::Z, 180.0, 5.0);
    close(all.factor(at_angle(20.0)), 1.0);
    close(all.factor(-Vec3A::Z), 1.0);
}

#[test]
fn spot_light_in_shade() {
    // Spot at (0,0,5) pointing down, cutoff 30°, exponent 2. The point P at (5 tan 20°, 0, 0)
    // sees it 20° off the axis: L = (−sin 20°, 0, cos 20°), N·L = cos 20°, −L·s = cos 20°.
    // k_d = 1, I_p = 1, no attenuation → diffuse = spot · N·L = cos³20° = 0.82976
    let light = Light::spot(Vec3A::new(0.0, 0.0, 5.0), -Vec3A::Z, 30.0, 2.0, Vec3A::ONE);
    let m = Material::lecture(0.0, 1.0, 0.0, 1.0, Vec3A::ONE);
    let p = Vec3A::new(5.0 * 20f32.to_radians().tan(), 0.0, 0.0);
    let sp = SurfacePoint::new(p, Vec3A::Z, Vec3A::Z);
    let s = shade1(Model::Lambert, Vec3A::ONE, &m, &[light], &sp);
    close3(s.diffuse, grey(20f64.to_radians().cos().powi(3)));
    // At 40° (P = (5 tan 40°, 0, 0)): outside the cone → no light at all
    let p = Vec3A::new(5.0 * 40f32.to_radians().tan(), 0.0, 0.0);
    let sp = SurfacePoint::new(p, Vec3A::Z, Vec3A::Z);
    let s = shade1(Model::Lambert, Vec3A::ONE, &m, &[light], &sp);
    assert_eq!(s.diffuse, Vec3A::ZERO);
}

#[test]
fn directional_spot_light_opengl() {
    // OpenGL 1.5 §2.14.1 applies spot_i to lights at infinity too: P_pli V = −L is constant.
    // Light travelling along (0, −0.6, −0.8) (L = (0, 0.6, 0.8)), spot axis −z, cutoff 45°,
    // exponent 3: −L·s = 0.8 ≥ cos 45° = 0.7071, spot = 0.8³ = 0.512. With N = z, k_d = 1,
    // I_p = 1: diffuse = 0.512 · N·L = 0.512 · 0.8 = 0.4096, at every point.
    let light = Light::directional_spot(
        Vec3A::new(0.0, -0.6, -0.8),
        -Vec3A::Z,
        45.0,
        3.0,
        Vec3A::ONE,
    );
    let m = Material::lecture(0.0, 1.0, 0.0, 1.0, Vec3A::ONE);
    for p in [Vec3A::ZERO, Vec3A::new(7.0, -3.0, 2.0)] {
        let s = light.sample(p);
        assert_eq!(s.f_att, 1.0);
        assert_eq!(s.distance, f32::INFINITY);
        close(s.spot, 0.512);
        let sp = SurfacePoint::new(p, Vec3A::Z, Vec3A::Z);
        close3(
            shade1(Model::Gl, Vec3A::ZERO, &m, &[light], &sp).diffuse,
            grey(0.4096),
        );
    }
    // Cutoff 30°: 0.8 < cos 30° = 0.8660, outside the cone, no light anywhere (not even the
    // light's own ambient, which the spot factor scales too).
    let outside = Light::directional_spot(
        Vec3A::new(0.0, -0.6, -0.8),
        -Vec3A::Z,
        30.0,
        3.0,
        Vec3A::ONE,
    )
    .with_ambient(Vec3A::ONE);
    let sp = SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Z);
    let m = Material::lecture(1.0, 1.0, 0.0, 1.0, Vec3A::ONE);
    let s = shade1(Model::Gl, Vec3A::ZERO, &m, &[outside], &sp);
    assert_eq!(s.color(), Vec3A::ZERO);
    // Cutoff 180: the plain directional light.
    let plain = Light::directional_spot(
        Vec3A::new(0.0, -0.6, -0.8),
        -Vec3A::X,
        180.0,
        3.0,
        Vec3A::ONE,
    );
    assert_eq!(plain.sample(Vec3A::ZERO).spot, 1.0);
}

#[test]
fn spot_cutoff_90_is_exactly_perpendicular() {
    // cos 90° = 0 exactly, so a direction exactly perpendicular to the axis is on the cone
    // (−L·s = 0 ≥ 0) and gets 0^0 = 1 with exponent 0 (OpenGL 1.5 §2.14.1), 0 with exponent 2;
    // one step further back is outside.
    let spot = Spot::new(-Vec3A::Z, 90.0, 0.0);
    assert_eq!(spot.cos_cutoff, 0.0);
    assert_eq!(spot.factor(Vec3A::X), 1.0);
    assert_eq!(Spot::new(-Vec3A::Z, 90.0, 2.0).factor(Vec3A::X), 0.0);
    let behind = Vec3A::new(1.0, 0.0, -1e-6).normalize();
    assert_eq!(spot.factor(behind), 0.0);
}

#[test]
fn directional_light_is_never_attenuated() {
    // Travelling (−0.6, 0, −0.8) → L = (0.6, 0, 0.8), N·L = 0.8 everywhere; with any
    // attenuation f_att = 1, so k_d = 0.45 → diffuse 0.36 at the origin and far away.
    for att in [
        Attenuation::Elementary { d0: 0.0 },
        Attenuation::Clamped {
            kc: 10.0,
            kl: 1.0,
            kq: 1.0,
        },
        Attenuation::OpenGl {
            kc: 0.0,
            kl: 0.0,
            kq: 1.0,
        },
    ] {
        let light =
            Light::directional(Vec3A::new(-0.6, 0.0, -0.8), Vec3A::ONE).with_attenuation(att);
        let sample = light.sample(Vec3A::new(1e6, 0.0, 0.0));
        assert_eq!(sample.f_att, 1.0);
        assert_eq!(sample.spot, 1.0);
        assert_eq!(sample.distance, f32::INFINITY);
        close3(sample.l, [0.6, 0.0, 0.8]);
        let m = Material::lecture(0.0, 0.45, 0.0, 1.0, Vec3A::ONE);
        for p in [Vec3A::ZERO, Vec3A::new(1e4, -3e3, 2e4)] {
            let sp = SurfacePoint::new(p, Vec3A::Z, Vec3A::Z);
            let s = shade1(Model::Lambert, Vec3A::ONE, &m, &[light], &sp);
            close3(s.color(), grey(0.36));
        }
    }
}

#[test]
fn infinite_versus_local_viewer() {
    // Directional light L = (0.6,0,0.8), N = z → R = (−0.6, 0, 0.8). k_s = 1, n = 10.
    let light = Light::directional(Vec3A::new(-0.6, 0.0, -0.8), Vec3A::ONE);
    let m = Material::lecture(0.0, 0.0, 1.0, 10.0, Vec3A::ONE);
    let p = Vec3A::new(5.0, 0.0, 0.0);
    // Local viewer at eye (0,0,10): V = (−5, 0, 10)/√125 = (−1, 0, 2)/√5
    // R·V = (0.6 + 1.6)/√5 = 2.2/√5 = 0.98386991, (R·V)^10 = (4.84/5)^5 = 0.968^5 = 0.84991753
    let local = Viewer::Local {
        eye: Vec3A::new(0.0, 0.0, 10.0),
    };
    let v = local.v(p);
    close3(v, [-1.0 / 5f64.sqrt(), 0.0, 2.0 / 5f64.sqrt()]);
    let s = shade1(
        Model::Phong,
        Vec3A::ONE,
        &m,
        &[light],
        &SurfacePoint::new(p, Vec3A::Z, v),
    );
    close3(s.specular, grey(0.968f64.powi(5)));
    // Infinite viewer along z: V = (0,0,1) at every point → R·V = 0.8, 0.8^10 = 0.1073741824
    let far = Viewer::Infinite { v: Vec3A::Z };
    for q in [p, Vec3A::new(-5.0, 3.0, 0.0)] {
        let v = far.v(q);
        assert_eq!(v, Vec3A::Z);
        let s = shade1(
            Model::Phong,
            Vec3A::ONE,
            &m,
            &[light],
            &SurfacePoint::new(q, Vec3A::Z, v),
        );
        close3(s.specular, grey(0.107_374_182_4));
    }
    // The local viewer makes the highlight vary over the flat face: at (−5,0,0)
    // V = (1, 0, 2)/√5, R·V = (−0.6 + 1.6)/√5 = 1/√5 → (1/5)^5 = 0.00032
    let q = Vec3A::new(-5.0, 0.0, 0.0);
    let s = shade1(
        Model::Phong,
        Vec3A::ONE,
        &m,
        &[light],
        &SurfacePoint::new(q, Vec3A::Z, local.v(q)),
    );
    close3(s.specular, grey(0.000_32));
}

#[test]
fn light_ambient_attenuated_and_spotted_global_never() {
    // Global: k_a I_a O_d = 0.1·1·1 = 0.1. Light ambient I_a,l = 0.5 at (0,0,4), d = 4,
    // elementary d0 = 1 → f_att = 1/5 = 0.2 → light's ambient = 0.2·0.1·0.5·1 = 0.01.
    // Ambient total = 0.11.
    let m = Material::lecture(0.1, 0.45, 0.0, 1.0, Vec3A::ONE);
    let light = Light::point(Vec3A::new(0.0, 0.0, 4.0), Vec3A::ONE)
        .with_attenuation(Attenuation::Elementary { d0: 1.0 })
        .with_ambient(Vec3A::splat(0.5));
    let s = shade1(
        Model::Ambient,
        Vec3A::ONE,
        &m,
        &[light],
        &origin_up(Vec3A::Z),
    );
    close3(s.ambient, grey(0.11));
    // The light's ambient is there even when it is behind the surface (N = −z: N·L = −1):
    // ambient 0.11, diffuse 0
    let sp = SurfacePoint::new(Vec3A::ZERO, -Vec3A::Z, -Vec3A::Z);
    let s = shade1(Model::Lambert, Vec3A::ONE, &m, &[light], &sp);
    close3(s.ambient, grey(0.11));
    assert_eq!(s.diffuse, Vec3A::ZERO);

    // Spot, cutoff 30°, exponent 2, at (0,0,5) with I_a,l = 0.5, no attenuation:
    // P 20° off the axis → spot = cos²20° → ambient = 0.1 + 0.1·0.5·cos²20° = 0.1441511
    let spot = Light::spot(Vec3A::new(0.0, 0.0, 5.0), -Vec3A::Z, 30.0, 2.0, Vec3A::ONE)
        .with_ambient(Vec3A::splat(0.5));
    let p = Vec3A::new(5.0 * 20f32.to_radians().tan(), 0.0, 0.0);
    let s = shade1(
        Model::Ambient,
        Vec3A::ONE,
        &m,
        &[spot],
        &SurfacePoint::new(p, Vec3A::Z, Vec3A::Z),
    );
    close3(
        s.ambient,
        grey(0.1 + 0.05 * 20f64.to_radians().cos().powi(2)),
    );
    // Outside the cone (40°) the light's ambient is gone; the global 0.1 stays.
    let p = Vec3A::new(5.0 * 40f32.to_radians().tan(), 0.0, 0.0);
    let s = shade1(
        Model::Ambient,
        Vec3A::ONE,
        &m,
        &[spot],
        &SurfacePoint::new(p, Vec3A::Z, Vec3A::Z),
    );
    close3(s.ambient, grey(0.1));

    // The global ambient is never attenuated: a light with f_att ≈ 1/(1 + 10⁴·…) far away and
    // light ambient 0 leaves exactly k_a I_a = 0.1.
    let faint = Light::point(Vec3A::new(0.0, 0.0, 1000.0), Vec3A::ONE).with_attenuation(
        Attenuation::OpenGl {
            kc: 1.0,
            kl: 10.0,
            kq: 10.0,
        },
    );
    let s = shade1(Model::Phong, Vec3A::ONE, &m, &[faint], &origin_up(Vec3A::Z));
    close3(s.ambient, grey(0.1));
}

// ---------------------------------------------------------------------------------------------
// d) Refraction: sin θ_t = (η_i/η_t) sin θ_i; total internal reflection
// ---------------------------------------------------------------------------------------------

/// A ray travelling down onto the plane y = 0 at `deg` from the normal: (sin θ, −cos θ, 0).
fn incoming(deg: f64) -> Vec3A {
    let r = deg.to_radians();
    Vec3A::new(r.sin() as f32, -r.cos() as f32, 0.0)
}

#[test]
fn snell_air_to_water() {
    // η_i = 1, η_t = 1.33, θ_i = 45°: sin θ_t = sin 45°/1.33 = 0.70710678/1.33 = 0.53165923,
    // θ_t = 32.1176°, cos θ_t = √(1 − 0.53165923²) = 0.84695836.
    // Transmitted direction (continues in +x, goes down): (0.53165923, −0.84695836, 0)
    let t = refract(incoming(45.0), Vec3A::Y, 1.0 / 1.33).expect("no TIR from air");
    let sin_t = 45f64.to_radians().sin() / 1.33;
    close3(t, [sin_t, -(1.0 - sin_t * sin_t).sqrt(), 0.0]);
    close(t.length(), 1.0);
}

#[test]
fn snell_air_to_glass() {
    // η_t = 1.5, θ_i = 60°: sin θ_t = (√3/2)/1.5 = 1/√3 = 0.57735027, cos θ_t = √(2/3)
    // = 0.81649658, θ_t = 35.26°
    let t = refract(incoming(60.0), Vec3A::Y, 1.0 / 1.5).expect("no TIR from air");
    close3(t, [1.0 / 3f64.sqrt(), -(2.0f64 / 3.0).sqrt(), 0.0]);
    // Normal incidence: undeviated
    let t = refract(-Vec3A::Y, Vec3A::Y, 1.0 / 1.5).unwrap();
    close3(t, [0.0, -1.0, 0.0]);
    // Equal indices (η = 1): undeviated at any angle
    let t = refract(incoming(50.0), Vec3A::Y, 1.0).unwrap();
    close3(
        t,
        [50f64.to_radians().sin(), -50f64.to_radians().cos(), 0.0],
    );
}

#[test]
fn total_internal_reflection() {
    // η_i/η_t = 2 (from an η = 2 medium into air): critical angle arcsin(1/2) = 30°.
    // At exactly 30°: d = (1/2, −√3/2, 0), with √3/2 the f32 0.8660254, whose square rounds
    // to exactly 0.75 in f32, so η² sin² θ_i = 4·0.25 = 1 exactly: sin θ_t = 1, the
    // transmitted ray grazes the surface: t = 2d + (2·cos θ_i − 0)·N = (1, 0, 0).
    let cos_i: f32 = 0.866_025_4;
    assert_eq!(cos_i * cos_i, 0.75, "precondition of the construction");
    let t = refract(Vec3A::new(0.5, -cos_i, 0.0), Vec3A::Y, 2.0).expect("grazing ray at θ_c");
    close3(t, [1.0, 0.0, 0.0]);
    // Just past: cos θ_i one ulp smaller → sin² θ_t = 4(1 − 0.7499999) > 1 → None
    let cos_past = f32::from_bits(cos_i.to_bits() - 1);
    let sin_past = (1.0 - cos_past * cos_past).sqrt();
    assert!(refract(Vec3A::new(sin_past, -cos_past, 0.0), Vec3A::Y, 2.0).is_none());
    // 30.5° → None; 29.5° → Some, sin θ_t = 2 sin 29.5° = 0.98481
    assert!(refract(incoming(30.5), Vec3A::Y, 2.0).is_none());
    let t = refract(incoming(29.5), Vec3A::Y, 2.0).unwrap();
    close_tol(t.x, 2.0 * 29.5f64.to_radians().sin(), 2e-6);

    // Glass to air, η = 1.5: θ_c = arcsin(1/1.5) = 41.81°.
    // 41.5°: 1.5·sin 41.5° = 0.99393 < 1 → transmitted with sin θ_t = 0.99393
    let t = refract(incoming(41.5), Vec3A::Y, 1.5).expect("below the critical angle");
    close_tol(t.x, 1.5 * 41.5f64.to_radians().sin(), 2e-6);
    // 42°: 1.5·sin 42° = 1.0037 > 1 → None
    assert!(refract(incoming(42.0), Vec3A::Y, 1.5).is_none());
    // Water to air at 60° (θ_c = 48.75°): None
    assert!(refract(incoming(60.0), Vec3A::Y, 1.33).is_none());
}

#[test]
fn schlick_f0_and_grazing() {
    // F0 = ((η_t − η_i)/(η_t + η_i))²: glass (0.5/2.5)² = 0.04; water (0.33/2.33)² = 0.0200593;
    // symmetric in the two indices; equal indices → 0
    close(schlick_f0(1.0, 1.5), 0.04);
    close(schlick_f0(1.5, 1.0), 0.04);
    close(schlick_f0(1.0, 1.33), (0.33f64 / 2.33).powi(2));
    assert_eq!(schlick_f0(1.0, 1.0), 0.0);
    // F(θ) = F0 + (1 − F0)(1 − cos θ)^5: head-on F0; grazing 1;
    // cos θ = 0.5: 0.04 + 0.96·0.03125 = 0.07
    close(schlick(1.0, 0.04), 0.04);
    close(schlick(0.0, 0.04), 1.0);
    close(schlick(0.5, 0.04), 0.07);
    // cos θ = 0.8: 0.04 + 0.96·0.2^5 = 0.04 + 0.96·0.00032 = 0.0403072
    close(schlick(0.8, 0.04), 0.040_307_2);
    // cos θ is clamped to [0, 1] (documented): −0.5 acts as grazing (1), 1.5 as head-on (F0)
    close(schlick(-0.5, 0.04), 1.0);
    close(schlick(1.5, 0.04), 0.04);
}

#[test]
fn specular_weight_fresnel_replaces_k_s() {
    // ior = 1.5 → F0 = 0.04. L at 60° (N·L = cos θ = 0.5) → W(θ) = 0.07 (see above).
    // V along R = (−sin 60°, 0, cos 60°) → R·V = 1 → S = 1 for n = 27.
    // k_s = 0.9 is replaced by W; O_s = (1, 0.5, 0.25) still colours it; I_p = 1:
    // specular = 0.07·O_s = (0.07, 0.035, 0.0175)
    let mut m = Material::lecture(0.0, 0.0, 0.9, 27.0, Vec3A::ONE);
    m.o_s = Vec3A::new(1.0, 0.5, 0.25);
    m.ior = 1.5;
    let light = Light::directional(-at_angle(60.0), Vec3A::ONE);
    let sp = origin_up(at_angle(-60.0));
    let mut settings = Settings::new(Model::Phong, Vec3A::ONE);
    settings.specular_weight = SpecularWeight::Fresnel;
    let mut terms = Vec::new();
    let s = shade_each(&settings, &m, &[light], &sp, no_shadows, |t| terms.push(*t));
    // R·V = 2(N·L)(N·V) − L·V (and N·H below) is 1 to within an ulp (1.2e-7), and the power
    // multiplies that by n = 27: 3.2e-6 relative at most.
    let within_27_ulps = |s: Vec3A| {
        for (c, e) in s.to_array().into_iter().zip([0.07, 0.035, 0.0175]) {
            close_tol(c, e, 27.0 * 1.2e-7);
        }
    };
    within_27_ulps(s.specular);
    close3(terms[0].specular_weight, grey(0.07));
    // The constant weight gives k_s O_s = 0.9·O_s = (0.9, 0.45, 0.225)
    settings.specular_weight = SpecularWeight::Constant;
    let s = shade(&settings, &m, &[light], &sp, no_shadows);
    close3(s.specular, [0.9, 0.45, 0.225]);
    // Blinn-Phong: L at 60° on one side and V at 60° on the other → H = N, S = 1; same W.
    settings.model = Model::BlinnPhong;
    settings.specular_weight = SpecularWeight::Fresnel;
    let s = shade(&settings, &m, &[light], &sp, no_shadows);
    within_27_ulps(s.specular);
}

// ---------------------------------------------------------------------------------------------
// Edge cases
// ---------------------------------------------------------------------------------------------

#[test]
fn light_behind_gives_no_diffuse_and_no_highlight() {
    // Light at (3,0,−4): L = (0.6, 0, −0.8), N·L = −0.8 < 0.
    // R = 2N(N·L) − L = (0,0,−1.6) − (0.6,0,−0.8) = (−0.6, 0, −0.8).
    // V = (−0.96, 0, 0.28) (unit, in front): R·V = 0.576 − 0.224 = 0.352 > 0, yet no highlight.
    let n = Vec3A::Z;
    let l = Vec3A::new(0.6, 0.0, -0.8);
    let v = Vec3A::new(-0.96, 0.0, 0.28);
    close(reflect(n, l).dot(v), 0.352);
    assert_eq!(phong_v(n, l, v, 3.0), 0.0);
    assert_eq!(
        phong_v(n, l, v, 0.0),
        0.0,
        "n = 0 must not turn into 0^0 = 1 here"
    );
    assert_eq!(lambert_v(n, l), 0.0);
    // Blinn: V = z → L + V = (0.6, 0, 0.2), N·H = 0.2/√0.4 = 0.316 > 0, yet no highlight.
    assert!(n.dot(halfway(l, Vec3A::Z)) > 0.0);
    assert_eq!(blinn_v(n, l, Vec3A::Z, 3.0), 0.0);
    assert_eq!(blinn_v(n, l, Vec3A::Z, 0.0), 0.0);

    let light = Light::point(Vec3A::new(3.0, 0.0, -4.0), Vec3A::ONE);
    let m = Material::lecture(0.1, 0.45, 0.5, 3.0, Vec3A::ONE);
    for (model, vv) in [
        (Model::Phong, v),
        (Model::BlinnPhong, Vec3A::Z),
        (Model::Gl, Vec3A::Z),
    ] {
        let mut terms = Vec::new();
        let mut asked = 0;
        let s = shade_each(
            &Settings::new(model, Vec3A::ONE),
            &m,
            &[light],
            &origin_up(vv),
            |_, _| {
                asked += 1;
                1.0
            },
            |t| terms.push(*t),
        );
        assert_eq!(asked, 0, "{model:?}: visibility asked for a light behind");
        assert_eq!(s.diffuse, Vec3A::ZERO);
        assert_eq!(s.specular, Vec3A::ZERO);
        close3(s.color(), grey(0.1));
        close(terms[0].n_dot_l, -0.8);
        assert!(
            terms[0].cos_spec > 0.0,
            "{model:?}: the raw cosine is recorded"
        );
        assert_eq!(terms[0].spec, 0.0);
        assert_eq!(terms[0].visibility, None);
    }
}

#[test]
fn n_dot_l_exactly_zero() {
    // Directional light travelling −x: L = (1,0,0), N·L = 0 exactly: grazing, no light,
    // not even with n = 0 (which would make 0^0 = 1).
    let light = Light::directional(-Vec3A::X, Vec3A::ONE);
    let m = Material::lecture(0.1, 0.45, 0.5, 0.0, Vec3A::ONE);
    assert_eq!(lambert_v(Vec3A::Z, Vec3A::X), 0.0);
    assert_eq!(phong_v(Vec3A::Z, Vec3A::X, Vec3A::Z, 0.0), 0.0);
    assert_eq!(blinn_v(Vec3A::Z, Vec3A::X, Vec3A::Z, 0.0), 0.0);
    for model in [Model::Lambert, Model::Phong, Model::BlinnPhong, Model::Gl] {
        let s = shade(
            &Settings::new(model, Vec3A::ONE),
            &m,
            &[light],
            &origin_up(Vec3A::Z),
            |_, _| panic!("visibility asked at N·L = 0"),
        );
        assert_eq!(s.diffuse, Vec3A::ZERO);
        assert_eq!(s.specular, Vec3A::ZERO);
        close3(s.color(), grey(0.1));
    }
}

#[test]
fn exponent_zero_gives_k_s_wherever_lit() {
    // n = 0: S = max(cos, 0)^0 = 1 wherever N·L > 0, even where R·V ≤ 0 (0^0 = 1):
    // specular = k_s I_p = 0.5.
    let l = Vec3A::new(0.6, 0.0, 0.8);
    // V = (0.8, 0, 0.6): R·V = 0; V = (1, 0, 0)... (V must be unit) R·V = −0.6
    for v in [
        Vec3A::Z,
        Vec3A::new(0.8, 0.0, 0.6),
        Vec3A::X,
        at_angle(-30.0),
    ] {
        close(phong_v(Vec3A::Z, l, v, 0.0), 1.0);
        close(blinn_v(Vec3A::Z, l, v, 0.0), 1.0);
        let m = Material::lecture(0.0, 0.0, 0.5, 0.0, Vec3A::ONE);
        for model in [Model::Phong, Model::BlinnPhong] {
            let s = shade1(model, Vec3A::ONE, &m, &[light_345(1.0)], &origin_up(v));
            close3(s.specular, grey(0.5));
        }
    }
}

#[test]
fn exponent_200() {
    // "200 for perfectly polished faces". N = L = z → R = z; V = (√(1 − z²), 0, z) with
    // z = 0.9921875 = 1 − 2⁻⁷ (exact in f32): R·V = 0.9921875 exactly,
    // 0.9921875^200 = e^(200 ln 0.9921875) = 0.20832926.
    let z: f32 = 0.992_187_5;
    let v = Vec3A::new((1.0 - z * z).sqrt(), 0.0, z);
    close(
        phong_v(Vec3A::Z, Vec3A::Z, v, 200.0),
        0.992_187_5f64.powi(200),
    );
    // R·V = 0.75 → 0.75^200 = 1.0206e−25: tiny but still a normal f32 (no flush to 0)
    let v = Vec3A::new((1.0f32 - 0.5625).sqrt(), 0.0, 0.75);
    let s = phong_v(Vec3A::Z, Vec3A::Z, v, 200.0);
    close(s, 0.75f64.powi(200));
    // Head-on the highlight is 1 whatever n.
    close(phong_v(Vec3A::Z, Vec3A::Z, Vec3A::Z, 200.0), 1.0);
    // Blinn: L = z, V as above with z-component 0.9921875 → N·H = cos(α/2) where
    // cos α = 0.9921875: cos(α/2) = √((1 + cos α)/2) = √0.99609375 → ^200 = 0.99609375^100
    let v = Vec3A::new((1.0 - z * z).sqrt(), 0.0, z);
    close_tol(
        blinn_v(Vec3A::Z, Vec3A::Z, v, 200.0),
        0.996_093_75f64.powi(100),
        2e-6,
    );
}

#[test]
fn small_and_zero_denominators() {
    // d0 = 0.001 with the point at the light (d = 0): 1/(0 + 0.001) = 1000.
    let el = Attenuation::Elementary { d0: 0.001 };
    close(el.factor(0.0), 1000.0);
    // d = 0.001: 1/0.002 = 500
    close(el.factor(0.001), 500.0);
    // A zero denominator (d = d0 = 0, or kc = 0 at d = 0) is clamped at MIN_DENOMINATOR
    // = 1e-6 (a private constant of the crate): the factor is 1e6, large but finite.
    close(Attenuation::Elementary { d0: 0.0 }.factor(0.0), 1e6);
    let inv_sq = Attenuation::OpenGl {
        kc: 0.0,
        kl: 0.0,
        kq: 1.0,
    };
    close(inv_sq.factor(0.0), 1e6);
    // d = 1e-4: d² = 1e-8 < 1e-6 → also clamped to 1e6 (not 1e8)
    close(inv_sq.factor(1e-4), 1e6);
    // The clamped form: min(1, 1e6) = 1
    assert_eq!(
        Attenuation::Clamped {
            kc: 0.0,
            kl: 0.0,
            kq: 1.0
        }
        .factor(0.0),
        1.0
    );
    // Through shade(): light 0.001 above the point, d0 = 0.001 → f_att = 500, N·L = 1,
    // k_d = 0.45 → diffuse = 225 (unclamped in the core).
    let light = Light::point(Vec3A::new(0.0, 0.0, 0.001), Vec3A::ONE).with_attenuation(el);
    let m = Material::lecture(0.0, 0.45, 0.0, 1.0, Vec3A::ONE);
    let s = shade1(
        Model::Lambert,
        Vec3A::ONE,
        &m,
        &[light],
        &origin_up(Vec3A::Z),
    );
    close_tol(s.diffuse.x, 225.0, 2e-6);
}

#[test]
fn halfway_when_light_opposite_viewer() {
    // L = −V: L + V = 0, H is undefined; the crate returns H = 0, so N·H = 0.
    let l = Vec3A::new(0.6, 0.0, 0.8);
    assert_eq!(halfway(l, -l), Vec3A::ZERO);
    // N·L = 0.8 > 0 but the viewer is behind the surface (V = −L): no highlight for n > 0 …
    assert_eq!(blinn_v(Vec3A::Z, l, -l, 3.0), 0.0);
    // … and 0^0 = 1 for n = 0 (documented: "n = 0 gives 1 wherever the light is in front").
    assert_eq!(blinn_v(Vec3A::Z, l, -l, 0.0), 1.0);
    // In shade() it stays finite: k_a = 0.1, k_d = 0.45, k_s = 0.5, n = 3:
    // 0.1 + 0.45·0.8 + 0 = 0.46
    let m = Material::lecture(0.1, 0.45, 0.5, 3.0, Vec3A::ONE);
    let s = shade1(
        Model::BlinnPhong,
        Vec3A::ONE,
        &m,
        &[light_345(1.0)],
        &origin_up(-l),
    );
    close3(s.color(), grey(0.46));
}

#[test]
fn point_exactly_at_the_light_is_finite() {
    // The crate picks L = +z when P is at the light (d = 0), so with N = z: N·L = 1.
    let m = Material::lecture(0.1, 0.45, 0.5, 10.0, Vec3A::ONE);
    let atts = [
        Attenuation::None,
        Attenuation::Elementary { d0: 0.0 },
        Attenuation::Elementary { d0: 1.0 },
        Attenuation::Clamped {
            kc: 0.0,
            kl: 0.0,
            kq: 1.0,
        },
        Attenuation::OpenGl {
            kc: 0.0,
            kl: 1.0,
            kq: 0.0,
        },
    ];
    for att in atts {
        for light in [
            Light::point(Vec3A::ZERO, Vec3A::ONE),
            Light::spot(Vec3A::ZERO, -Vec3A::Z, 30.0, 2.0, Vec3A::ONE),
        ] {
            let light = light.with_attenuation(att).with_ambient(Vec3A::splat(0.2));
            let sample = light.sample(Vec3A::ZERO);
            assert_eq!(sample.distance, 0.0);
            assert!(sample.l.is_finite() && sample.f_att.is_finite() && sample.spot.is_finite());
            for model in Model::ALL {
                for n in [Vec3A::Z, -Vec3A::Z, Vec3A::X] {
                    let sp = SurfacePoint::new(Vec3A::ZERO, n, Vec3A::Z);
                    let s = shade1(model, Vec3A::ONE, &m, &[light], &sp);
                    assert!(s.color().is_finite(), "{model:?} {att:?}: {s:?}");
                }
            }
        }
    }
    // Value for N = z, point light, 1/(d + d0) with d0 = 1 → f_att = 1, Lambert:
    // 0.1 + 0.1·0.2 (light ambient) + 0.45·1 = 0.57
    let light = Light::point(Vec3A::ZERO, Vec3A::ONE)
        .with_attenuation(Attenuation::Elementary { d0: 1.0 })
        .with_ambient(Vec3A::splat(0.2));
    let s = shade1(
        Model::Lambert,
        Vec3A::ONE,
        &m,
        &[light],
        &origin_up(Vec3A::Z),
    );
    close3(s.color(), grey(0.57));
    // The viewer exactly at the point is finite too (V falls back to +z).
    let v = Viewer::Local { eye: Vec3A::ONE }.v(Vec3A::ONE);
    assert!(v.is_finite());
    close(v.length(), 1.0);
}

// ---------------------------------------------------------------------------------------------
// shade_each: the per-light terms
// ---------------------------------------------------------------------------------------------

fn three_lights() -> [Light; 3] {
    [
        light_345(1.0)
            .with_attenuation(Attenuation::Elementary { d0: 5.0 })
            .with_ambient(Vec3A::splat(0.3)),
        Light::directional(-Vec3A::Z, Vec3A::new(0.5, 0.25, 1.0)),
        Light::spot(
            Vec3A::new(0.0, -4.0, 3.0),
            Vec3A::new(0.0, 0.8, -0.6),
            45.0,
            3.0,
            Vec3A::splat(0.25),
        )
        .with_attenuation(Attenuation::Clamped {
            kc: 0.5,
            kl: 0.1,
            kq: 0.0,
        })
        .with_ambient(Vec3A::new(0.1, 0.2, 0.3)),
    ]
}

#[test]
fn light_terms_sum_to_the_shade() {
    let mut m = Material::lecture(0.1, 0.45, 0.5, 10.0, Vec3A::new(1.0, 0.8, 0.6));
    m.emission = Vec3A::new(0.01, 0.02, 0.03);
    let lights = three_lights();
    let i_a = Vec3A::new(0.9, 0.8, 0.7);
    for model in Model::ALL {
        let mut terms: Vec<LightTerms> = Vec::new();
        let s = shade_each(
            &Settings::new(model, i_a),
            &m,
            &lights,
            &origin_up(Vec3A::Z),
            no_shadows,
            |t| terms.push(*t),
        );
        assert_eq!(terms.iter().map(|t| t.index).collect::<Vec<_>>(), [0, 1, 2]);
        // global ambient k_a I_a O_d = 0.1·(0.9, 0.8, 0.7)·(1, 0.8, 0.6) = (0.09, 0.064, 0.042)
        let global = [0.09, 0.064, 0.042];
        let mut amb = global;
        let mut dif = [0.0; 3];
        let mut spe = [0.0; 3];
        for t in &terms {
            for c in 0..3 {
                amb[c] += f64::from(t.ambient[c]);
                dif[c] += f64::from(t.diffuse[c]);
                spe[c] += f64::from(t.specular[c]);
            }
        }
        close3(s.ambient, amb);
        close3(s.diffuse, dif);
        close3(s.specular, spe);
        close3(s.emission, [0.01, 0.02, 0.03]);
        let total: Vec<f64> = (0..3)
            .map(|c| 0.01 * (c as f64 + 1.0) + amb[c] + dif[c] + spe[c])
            .collect();
        close3(s.color(), [total[0], total[1], total[2]]);
    }

    // And the terms of light 0 in Phong by hand: d = 5, d0 = 5 → f_att = 0.1; N·L = 0.8;
    // R = (−0.6,0,0.8), R·V = 0.8, S = 0.8^10 = 0.1073741824;
    // ambient = 0.1·0.3·0.1·O_d = 0.003·(1, 0.8, 0.6); diffuse = 0.1·0.45·0.8·O_d = 0.036·O_d;
    // specular = 0.1·0.5·0.1073741824 = 0.00536870912 (O_s = 1)
    let mut terms: Vec<LightTerms> = Vec::new();
    let _ = shade_each(
        &Settings::new(Model::Phong, i_a),
        &m,
        &lights,
        &origin_up(Vec3A::Z),
        no_shadows,
        |t| terms.push(*t),
    );
    let t = &terms[0];
    close(t.sample.distance, 5.0);
    close(t.sample.f_att, 0.1);
    close(t.n_dot_l, 0.8);
    close3(t.mirror, [-0.6, 0.0, 0.8]);
    close(t.cos_spec, 0.8);
    close(t.spec, 0.107_374_182_4);
    assert_eq!(t.visibility, Some(1.0));
    close3(t.ambient, [0.003, 0.0024, 0.0018]);
    close3(t.diffuse, [0.036, 0.0288, 0.0216]);
    close3(t.specular, grey(0.005_368_709_12));
}

#[test]
fn visibility_asked_only_for_lit_lights_and_scales_direct_terms_only() {
    // light 0: (3,0,4), in front (N·L = 0.8), light ambient 0.2
    // light 1: (3,0,−4), behind (N·L = −0.8)
    // light 2: directional along −x, grazing (N·L = 0)
    // light 3: spot in front but the point is outside its cone (spot factor 0)
    // light 4: directional from +z, in front (N·L = 1)
    let lights = [
        light_345(1.0).with_ambient(Vec3A::splat(0.2)),
        Light::point(Vec3A::new(3.0, 0.0, -4.0), Vec3A::ONE),
        Light::directional(-Vec3A::X, Vec3A::ONE),
        Light::spot(Vec3A::new(0.0, 0.0, 5.0), Vec3A::X, 10.0, 0.0, Vec3A::ONE),
        Light::directional(-Vec3A::Z, Vec3A::ONE),
    ];
    let m = Material::lecture(0.1, 0.45, 0.5, 3.0, Vec3A::ONE);
    for model in [Model::Lambert, Model::Phong, Model::BlinnPhong, Model::Gl] {
        let mut asked = Vec::new();
        let mut terms: Vec<LightTerms> = Vec::new();
        let s = shade_each(
            &Settings::new(model, Vec3A::ONE),
            &m,
            &lights[..1],
            &origin_up(Vec3A::Z),
            |i, sample| {
                asked.push(i);
                // the closure gets the light's own sample: d = 5 to light 0
                assert!((sample.distance - 5.0).abs() < 1e-6);
                0.5
            },
            |t| terms.push(*t),
        );
        assert_eq!(asked, [0]);
        assert_eq!(terms[0].visibility, Some(0.5));
        // visibility 0.5 halves diffuse and specular, not the light's ambient:
        // ambient = 0.1 + 0.1·0.2 = 0.12; diffuse = 0.5·0.45·0.8 = 0.18;
        // Phong specular = 0.5·0.5·0.8³ = 0.128; Blinn = 0.5·0.5·(√0.9)³ = 0.25·0.9^1.5
        close3(s.ambient, grey(0.12));
        close3(s.diffuse, grey(0.18));
        match model {
            Model::Lambert => assert_eq!(s.specular, Vec3A::ZERO),
            Model::Phong => close3(s.specular, grey(0.128)),
            _ => close3(s.specular, grey(0.25 * 0.9f64.powf(1.5))),
        }

        let mut asked = Vec::new();
        let mut terms: Vec<LightTerms> = Vec::new();
        let _ = shade_each(
            &Settings::new(model, Vec3A::ONE),
            &m,
            &lights,
            &origin_up(Vec3A::Z),
            |i, _| {
                asked.push(i);
                0.0
            },
            |t| terms.push(*t),
        );
        assert_eq!(asked, [0, 4], "{model:?}");
        let vis: Vec<_> = terms.iter().map(|t| t.visibility).collect();
        assert_eq!(vis, [Some(0.0), None, None, None, Some(0.0)]);
        // In full shadow the light's own ambient remains (0.1·0.2 = 0.02) and nothing else.
        close3(terms[0].ambient, grey(0.02));
        assert_eq!(terms[0].diffuse, Vec3A::ZERO);
        assert_eq!(terms[0].specular, Vec3A::ZERO);
    }
    // The ambient model never asks.
    let _ = shade(
        &Settings::new(Model::Ambient, Vec3A::ONE),
        &m,
        &lights,
        &origin_up(Vec3A::Z),
        |_, _| panic!("ambient model asked for visibility"),
    );
}

#[test]
fn facing_flips_the_normal_towards_the_viewer() {
    // Plane seen from below: N = z, V = −z → shaded with N = −z. A light below at (3,0,−4)
    // then has N·L = 0.8: 0.1 + 0.45·0.8 = 0.46 (Lambert).
    let sp = SurfacePoint::facing(Vec3A::ZERO, Vec3A::Z, -Vec3A::Z);
    assert_eq!(sp.n, -Vec3A::Z);
    let m = Material::lecture(0.1, 0.45, 0.5, 3.0, Vec3A::ONE);
    let light = Light::point(Vec3A::new(3.0, 0.0, -4.0), Vec3A::ONE);
    let s = shade1(Model::Lambert, Vec3A::ONE, &m, &[light], &sp);
    close3(s.color(), grey(0.46));
    // N·V = 0 is not flipped; N·V > 0 is kept.
    assert_eq!(
        SurfacePoint::facing(Vec3A::ZERO, Vec3A::Z, Vec3A::X).n,
        Vec3A::Z
    );
    assert_eq!(
        SurfacePoint::facing(Vec3A::ZERO, Vec3A::Z, Vec3A::Z).n,
        Vec3A::Z
    );
}

#[test]
fn model_names_round_trip() {
    for (model, name) in [
        (Model::Ambient, "ambient"),
        (Model::Lambert, "lambert"),
        (Model::Phong, "phong"),
        (Model::BlinnPhong, "blinn-phong"),
        (Model::Gl, "gl"),
    ] {
        assert_eq!(model.name(), name);
        assert_eq!(Model::from_name(name), Some(model));
    }
    assert_eq!(Model::from_name("Phong"), None);
}

#[test]
fn gl_model_matches_the_opengl_equation() {
    // OpenGL 1.5 §2.14.1 with Material::colors: c = e + a_cm·a_cs
    //   + Σ att·spot·[a_cm a_cl + (n·L) d_cm d_cl + (n·h)^s s_cm s_cl]
    // e = 0.05, a_cm = 0.2, a_cs = 0.2 (global), d_cm = 0.8, s_cm = 0.5, s = 10;
    // light at (3,0,4), a_cl = 0.1, d_cl = s_cl = 1, att = 1/(1 + 0.1·5) = 2/3 (OpenGL form);
    // non-local viewer V = z: n·L = 0.8, (n·h)^10 = 0.9^5 = 0.59049.
    // c = 0.05 + 0.04 + 2/3·[0.02 + 0.64 + 0.295245] = 0.09 + 2/3·0.955245 = 0.72683
    let mut m = Material::colors(
        Vec3A::splat(0.2),
        Vec3A::splat(0.8),
        Vec3A::splat(0.5),
        10.0,
    );
    m.emission = Vec3A::splat(0.05);
    let light = light_345(1.0)
        .with_attenuation(Attenuation::OpenGl {
            kc: 1.0,
            kl: 0.1,
            kq: 0.0,
        })
        .with_ambient(Vec3A::splat(0.1));
    let v = Viewer::Infinite { v: Vec3A::Z }.v(Vec3A::ZERO);
    let s = shade1(Model::Gl, Vec3A::splat(0.2), &m, &[light], &origin_up(v));
    close3(s.color(), grey(0.09 + 2.0 / 3.0 * 0.955_245));
}

#[test]
fn default_material_is_opengls() {
    // docs/scene-format.md defaults: ka 0.2, kd 0.8, ks 0, n 0, white. Lit head-on with I_a = I_p = 1:
    // 0.2·1 + 0.8·1 + 0·1 = 1.0 (n = 0 must not leak a highlight through k_s = 0).
    let m = Material::default();
    close3(m.k_a * m.o_d, grey(0.2));
    close3(m.k_d * m.o_d, grey(0.8));
    close3(m.k_s * m.o_s, grey(0.0));
    assert_eq!(m.n, 0.0);
    assert_eq!(m.ior, 1.0);
    let light = Light::point(Vec3A::new(0.0, 0.0, 3.0), Vec3A::ONE);
    let s = shade1(Model::Phong, Vec3A::ONE, &m, &[light], &origin_up(Vec3A::Z));
    close3(s.color(), grey(1.0));
    assert_eq!(s.specular, Vec3A::ZERO);
}
