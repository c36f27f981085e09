//! Invariants of the shading core over random (bounded, finite) inputs.

use illum_shading::{
    blinn_phong, halfway, n_dot_h, phong, r_dot_v, reflect, refract, schlick, schlick_f0, shade,
    shade_each, Attenuation, DepthCue, Fog, FogMode, Light, LightTerms, Material, Model, Settings,
    SpecularWeight, SurfacePoint, Vec3A,
};

/// The lecture's vector forms of the formulas, through the crate's own functions: `N·L`,
/// `R·V` and `N·H` from the vectors, then [`phong`] and [`blinn_phong`].
fn phong_v(n: Vec3A, l: Vec3A, v: Vec3A, e: f32) -> f32 {
    phong(n.dot(l), r_dot_v(n.dot(l), n.dot(v), l.dot(v)), &e)
}

fn blinn_v(n: Vec3A, l: Vec3A, v: Vec3A, e: f32) -> f32 {
    blinn_phong(n.dot(l), n_dot_h(n.dot(l), n.dot(v), l.dot(v)), &e)
}

use proptest::prelude::*;

/// A unit vector, uniform over the sphere (Archimedes: z uniform in [−1, 1], azimuth uniform).
fn unit() -> impl Strategy<Value = Vec3A> {
    (-1.0f32..=1.0, 0.0f32..std::f32::consts::TAU).prop_map(|(z, phi)| {
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3A::new(r * phi.cos(), r * phi.sin(), z).normalize()
    })
}

fn point() -> impl Strategy<Value = Vec3A> {
    (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3A::new(x, y, z))
}

fn colour(max: f32) -> impl Strategy<Value = Vec3A> {
    (0.0..=max, 0.0..=max, 0.0..=max).prop_map(|(r, g, b)| Vec3A::new(r, g, b))
}

fn any_model() -> impl Strategy<Value = Model> {
    prop::sample::select(Model::ALL.to_vec())
}

fn lit_model() -> impl Strategy<Value = Model> {
    prop::sample::select(vec![
        Model::Lambert,
        Model::Phong,
        Model::BlinnPhong,
        Model::Gl,
    ])
}

/// Any attenuation with non-negative coefficients (factors may exceed 1).
fn any_attenuation() -> impl Strategy<Value = Attenuation> {
    prop_oneof![
        Just(Attenuation::None),
        (0.0f32..10.0).prop_map(|d0| Attenuation::Elementary { d0 }),
        (0.0f32..5.0, 0.0f32..2.0, 0.0f32..1.0).prop_map(|(kc, kl, kq)| Attenuation::Clamped {
            kc,
            kl,
            kq
        }),
        (0.0f32..5.0, 0.0f32..2.0, 0.0f32..1.0).prop_map(|(kc, kl, kq)| Attenuation::OpenGl {
            kc,
            kl,
            kq
        }),
    ]
}

/// Attenuations whose factor is ≤ 1 at every distance: none, the clamped form, and
/// 1/(d + d0) with d0 ≥ 1 (so d + d0 ≥ 1).
fn attenuation_at_most_one() -> impl Strategy<Value = Attenuation> {
    prop_oneof![
        Just(Attenuation::None),
        (1.0f32..10.0).prop_map(|d0| Attenuation::Elementary { d0 }),
        (0.0f32..5.0, 0.0f32..2.0, 0.0f32..1.0).prop_map(|(kc, kl, kq)| Attenuation::Clamped {
            kc,
            kl,
            kq
        }),
    ]
}

fn cutoff() -> impl Strategy<Value = f32> {
    prop_oneof![0.0f32..=90.0, Just(180.0f32)]
}

/// A point, directional or spot light of intensity ≤ `max` with the given attenuation.
fn light(
    max: f32,
    attenuation: impl Strategy<Value = Attenuation>,
) -> impl Strategy<Value = Light> {
    let kind = prop_oneof![
        (point(), colour(max)).prop_map(|(p, i)| Light::point(2.0 * p, i)),
        (unit(), colour(max)).prop_map(|(d, i)| Light::directional(d, i)),
        (point(), unit(), cutoff(), 0.0f32..128.0, colour(max))
            .prop_map(|(p, d, c, e, i)| Light::spot(2.0 * p, d, c, e, i)),
    ];
    (kind, attenuation).prop_map(|(l, a)| l.with_attenuation(a))
}

/// The lecture's material with k_a + k_d ≤ 1 and every colour in [0, 1].
fn bounded_material() -> impl Strategy<Value = Material> {
    (
        0.0f32..=1.0,
        0.0f32..=1.0,
        0.0f32..=1.0,
        0.0f32..=200.0,
        colour(1.0),
        colour(1.0),
    )
        .prop_map(|(k_a, u, k_s, n, o_d, o_s)| {
            let mut m = Material::lecture(k_a, (1.0 - k_a) * u, k_s, n, o_d);
            m.o_s = o_s;
            m
        })
}

/// Any material with bounded non-negative coefficients.
fn any_material() -> impl Strategy<Value = Material> {
    (
        bounded_material(),
        colour(2.0),
        colour(1.0),
        1.0f32..3.0,
        any::<bool>(),
    )
        .prop_map(|(mut m, e, k_a, ior, colour_form)| {
            if colour_form {
                m = Material::colors(k_a, m.k_d * m.o_d, m.k_s * m.o_s, m.n);
            }
            m.emission = e;
            m.ior = ior;
            m
        })
}

fn weight() -> impl Strategy<Value = SpecularWeight> {
    prop_oneof![
        Just(SpecularWeight::Constant),
        Just(SpecularWeight::Fresnel)
    ]
}

fn in_01(x: f32) -> bool {
    (0.0..=1.0).contains(&x)
}

proptest! {
    #[test]
    fn finite_inputs_give_finite_outputs(
        model in any_model(),
        specular_weight in weight(),
        i_a in colour(1.0),
        m in any_material(),
        lights in prop::collection::vec(
            (light(2.0, any_attenuation()), colour(1.0)).prop_map(|(l, a)| l.with_ambient(a)),
            0..4,
        ),
        p in point(),
        n in unit(),
        v in unit(),
        vis in 0.0f32..=1.0,
        at_light in any::<bool>(),
    ) {
        let settings = Settings { model, ambient: i_a, specular_weight };
        // Sometimes put the point exactly at the first light.
        let p = match lights.first().map(|l| l.kind) {
            Some(illum_shading::LightKind::Point { position }) if at_light => position,
            Some(illum_shading::LightKind::Spot { position, .. }) if at_light => position,
            _ => p,
        };
        let sp = SurfacePoint::facing(p, n, v);
        let mut terms = Vec::new();
        let s = shade_each(&settings, &m, &lights, &sp, |_, _| vis, |t: &LightTerms| terms.push(*t));
        prop_assert!(s.color().is_finite(), "{s:?}");
        prop_assert!(s.ambient.is_finite() && s.diffuse.is_finite() && s.specular.is_finite());
        for t in &terms {
            prop_assert!(t.sample.l.is_finite() && t.sample.f_att.is_finite());
            prop_assert!(t.sample.spot.is_finite() && t.spec.is_finite());
            prop_assert!(t.ambient.is_finite() && t.diffuse.is_finite() && t.specular.is_finite());
            prop_assert!(t.ambient.min_element() >= 0.0);
            prop_assert!(t.diffuse.min_element() >= 0.0);
            prop_assert!(t.specular.min_element() >= 0.0);
        }
    }

    #[test]
    fn light_terms_sum_to_the_totals(
        model in any_model(),
        specular_weight in weight(),
        i_a in colour(1.0),
        m in any_material(),
        lights in prop::collection::vec(
            (light(1.0, any_attenuation()), colour(1.0)).prop_map(|(l, a)| l.with_ambient(a)),
            0..4,
        ),
        p in point(),
        n in unit(),
        v in unit(),
    ) {
        let settings = Settings { model, ambient: i_a, specular_weight };
        let sp = SurfacePoint::facing(p, n, v);
        let mut terms = Vec::new();
        let s = shade_each(&settings, &m, &lights, &sp, |_, _| 1.0, |t: &LightTerms| terms.push(*t));
        prop_assert_eq!(terms.len(), lights.len());
        // Global ambient k_a I_a O_d written out, then the recorded terms added in order.
        let mut ambient = m.k_a * i_a * m.o_d;
        let mut diffuse = Vec3A::ZERO;
        let mut specular = Vec3A::ZERO;
        for (i, t) in terms.iter().enumerate() {
            prop_assert_eq!(t.index, i);
            prop_assert_eq!(t.visibility.is_some(), model != Model::Ambient && t.n_dot_l > 0.0 && t.sample.f_att * t.sample.spot > 0.0);
            ambient += t.ambient;
            diffuse += t.diffuse;
            specular += t.specular;
        }
        let tol = |x: Vec3A| 1e-6 * x.abs().max_element().max(1.0);
        prop_assert!((s.ambient - ambient).abs().max_element() <= tol(ambient));
        prop_assert!((s.diffuse - diffuse).abs().max_element() <= tol(diffuse));
        prop_assert!((s.specular - specular).abs().max_element() <= tol(specular));
        // shade() is the same computation as shade_each().
        let plain = shade(&settings, &m, &lights, &sp, |_, _| 1.0);
        prop_assert_eq!(plain, s);
    }

    /// One light, I_p ≤ 1, I_a ≤ 1, k_a + k_d ≤ 1, colours ≤ 1, attenuation ≤ 1 and no light
    /// ambient: ambient + diffuse ∈ [0, 1] and specular ∈ [0, k_s].
    #[test]
    fn energy_is_bounded(
        model in lit_model(),
        i_a in colour(1.0),
        m in bounded_material(),
        light in light(1.0, attenuation_at_most_one()),
        p in point(),
        n in unit(),
        v in unit(),
        vis in 0.0f32..=1.0,
    ) {
        let settings = Settings::new(model, i_a);
        let sp = SurfacePoint::facing(p, n, v);
        let s = shade(&settings, &m, &[light], &sp, |_, _| vis);
        let ad = s.ambient + s.diffuse;
        let eps = 1e-6;
        prop_assert!(ad.min_element() >= 0.0, "{s:?}");
        prop_assert!(ad.max_element() <= 1.0 + eps, "{s:?}");
        prop_assert!(s.specular.min_element() >= 0.0, "{s:?}");
        for c in 0..3 {
            prop_assert!(s.specular[c] <= m.k_s[c] * (1.0 + eps), "{s:?} k_s = {}", m.k_s[c]);
        }
        // With the Fresnel weight W(θ) ∈ [F0, 1] the specular term is ≤ 1 instead.
        let fresnel = Settings { specular_weight: SpecularWeight::Fresnel, ..settings };
        let s = shade(&fresnel, &m, &[light], &sp, |_, _| vis);
        prop_assert!(s.specular.min_element() >= 0.0 && s.specular.max_element() <= 1.0 + eps);
    }

    #[test]
    fn specular_factors_in_unit_interval(l in unit(), v in unit(), n in unit(), e in 0.0f32..=200.0) {
        let p = phong_v(n, l, v, e);
        let b = blinn_v(n, l, v, e);
        prop_assert!(in_01(p), "phong {p}");
        prop_assert!(in_01(b), "blinn {b}");
        if n.dot(l) <= 0.0 {
            prop_assert_eq!(p, 0.0);
            prop_assert_eq!(b, 0.0);
        }
    }

    #[test]
    fn reflect_is_a_mirror(n in unit(), l in unit()) {
        let r = reflect(n, l);
        // |R| = 1, N·R = N·L, and R − L is along N (R + L = 2N(N·L)).
        prop_assert!((r.length() - 1.0).abs() < 1e-5);
        prop_assert!((n.dot(r) - n.dot(l)).abs() < 1e-5);
        prop_assert!((r + l).cross(n).length() < 1e-5);
        let h = halfway(l, r);
        if (l + r).length() > 1e-3 {
            prop_assert!((h.length() - 1.0).abs() < 1e-5);
        }
    }

    #[test]
    fn refract_obeys_snell(d in unit(), n in unit(), eta_i in 1.0f32..2.5, eta_t in 1.0f32..2.5) {
        // Make d travel into the surface: n·d < 0.
        let d = if n.dot(d) > 0.0 { -d } else { d };
        prop_assume!(n.dot(d) < -1e-3);
        let sin_i = d.cross(n).length();
        let eta = eta_i / eta_t;
        match refract(d, n, eta) {
            Some(t) => {
                prop_assert!((t.length() - 1.0).abs() < 1e-5, "|t| = {}", t.length());
                let sin_t = t.cross(n).length();
                prop_assert!((eta_i * sin_i - eta_t * sin_t).abs() < 1e-4,
                    "η_i sin θ_i = {} vs η_t sin θ_t = {}", eta_i * sin_i, eta_t * sin_t);
                // Through the surface, and in the plane of d and n.
                prop_assert!(t.dot(n) <= 1e-6);
                let plane = d.cross(n);
                if plane.length() > 1e-3 {
                    prop_assert!(t.dot(plane.normalize()).abs() < 1e-4);
                }
            }
            None => {
                // Only beyond the critical angle: (η_i/η_t) sin θ_i > 1.
                prop_assert!(eta * sin_i > 1.0 - 1e-5, "TIR at η sin θ_i = {}", eta * sin_i);
            }
        }
        if eta * sin_i < 1.0 - 1e-4 {
            prop_assert!(refract(d, n, eta).is_some());
        }
    }

    #[test]
    fn schlick_between_f0_and_one(cos in 0.0f32..=1.0, eta in 1.0f32..3.0) {
        let f0 = schlick_f0(1.0, eta);
        prop_assert!(in_01(f0));
        let f = schlick(cos, f0);
        prop_assert!(f >= f0 - 1e-7 && f <= 1.0 + 1e-7, "F = {f}, F0 = {f0}");
    }

    #[test]
    fn depth_cue_between_object_and_atmosphere(
        z_front in 0.0f32..50.0,
        depth in 0.1f32..100.0,
        s_front in 0.0f32..=1.0,
        s_back in 0.0f32..=1.0,
        i in colour(2.0),
        i_dc in colour(1.0),
        z0 in -50.0f32..300.0,
    ) {
        let cue = DepthCue { z_front, z_back: z_front + depth, s_front, s_back, color: i_dc };
        let s0 = cue.s0(z0);
        prop_assert!(s0 >= s_front.min(s_back) - 1e-6 && s0 <= s_front.max(s_back) + 1e-6, "s0 = {s0}");
        let out = cue.apply(i, z0);
        for c in 0..3 {
            let (lo, hi) = (i[c].min(i_dc[c]), i[c].max(i_dc[c]));
            prop_assert!(out[c] >= lo - 1e-5 && out[c] <= hi + 1e-5, "channel {c}: {out} not in [{lo}, {hi}]");
        }
    }

    #[test]
    fn fog_factor_in_unit_interval(
        start in 0.0f32..50.0,
        span in 0.01f32..100.0,
        density in 0.0f32..2.0,
        z in -10.0f32..1000.0,
        c in colour(2.0),
        fog_colour in colour(1.0),
    ) {
        for mode in [
            FogMode::Linear { start, end: start + span },
            FogMode::Exp { density },
            FogMode::Exp2 { density },
        ] {
            let fog = Fog { mode, color: fog_colour };
            let f = fog.factor(z);
            prop_assert!(in_01(f), "{mode:?}: f({z}) = {f}");
            let out = fog.apply(c, z);
            for k in 0..3 {
                prop_assert!(out[k] >= c[k].min(fog_colour[k]) - 1e-5);
                prop_assert!(out[k] <= c[k].max(fog_colour[k]) + 1e-5);
            }
        }
    }

    #[test]
    fn attenuation_forms(d in 0.0f32..100.0, kc in 0.0f32..5.0, kl in 0.0f32..2.0, kq in 0.0f32..1.0, d0 in 0.0f32..10.0) {
        // Clamped = min(1, OpenGL); both positive and finite; 1/(d + d0) written out.
        let gl = Attenuation::OpenGl { kc, kl, kq }.factor(d);
        let clamped = Attenuation::Clamped { kc, kl, kq }.factor(d);
        prop_assert!(gl.is_finite() && gl > 0.0);
        prop_assert_eq!(clamped, gl.min(1.0));
        let den = kc + kl * d + kq * d * d;
        if den >= 1e-3 {
            prop_assert!((gl - 1.0 / den).abs() <= 1e-6 * (1.0 / den));
        }
        let el = Attenuation::Elementary { d0 }.factor(d);
        if d + d0 >= 1e-3 {
            prop_assert!((el - 1.0 / (d + d0)).abs() <= 1e-6 * (1.0 / (d + d0)));
        }
        prop_assert!(el.is_finite() && el > 0.0);
    }
}
