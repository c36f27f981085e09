//! `shade()` with arbitrary floats. Any input: never a panic. Finite inputs in the ranges the
//! scene format accepts (non-negative colours and coefficients, unit N and V, positions and
//! magnitudes up to 1e6, exponents up to 1e6, cutoffs in [0, 90] or 180): a finite colour.
#![no_main]

use arbitrary::Arbitrary;
use illum_shading::{
    shade, Attenuation, Light, Material, Model, Settings, SpecularWeight, SurfacePoint, Vec3A,
};
use libfuzzer_sys::fuzz_target;

#[derive(Arbitrary, Debug)]
struct V3([f32; 3]);

#[derive(Arbitrary, Debug)]
enum Kind {
    Point,
    Directional,
    Spot {
        cutoff: f32,
        exponent: f32,
    },
    DirectionalSpot {
        cutoff: f32,
        exponent: f32,
        axis: V3,
    },
}

#[derive(Arbitrary, Debug)]
enum Att {
    None,
    Elementary(f32),
    Clamped(f32, f32, f32),
    OpenGl(f32, f32, f32),
}

#[derive(Arbitrary, Debug)]
struct L {
    kind: Kind,
    at: V3,
    diffuse: V3,
    specular: V3,
    ambient: V3,
    att: Att,
}

#[derive(Arbitrary, Debug)]
struct Input {
    model: u8,
    fresnel: bool,
    ambient: V3,
    k_a: V3,
    k_d: V3,
    k_s: V3,
    o_d: V3,
    o_s: V3,
    n: f32,
    emission: V3,
    ior: f32,
    p: V3,
    normal: V3,
    view: V3,
    lights: Vec<L>,
    visibility: f32,
}

const BIG: f32 = 1e6;

fn v(x: &V3) -> Vec3A {
    Vec3A::from_array(x.0)
}

fn in_range(x: f32, lo: f32, hi: f32) -> bool {
    x.is_finite() && (lo..=hi).contains(&x)
}

fn colour_ok(x: &V3) -> bool {
    x.0.iter().all(|&c| in_range(c, 0.0, BIG))
}

fn vec_ok(x: &V3) -> bool {
    x.0.iter().all(|&c| in_range(c, -BIG, BIG))
}

fn cutoff_ok(c: f32, e: f32) -> bool {
    (in_range(c, 0.0, 90.0) || c == 180.0) && in_range(e, 0.0, BIG)
}

fn light(l: &L) -> (Light, bool) {
    let i = v(&l.diffuse);
    let mut ok = colour_ok(&l.diffuse) && colour_ok(&l.specular) && colour_ok(&l.ambient);
    ok &= vec_ok(&l.at);
    let mut light = match &l.kind {
        Kind::Point => Light::point(v(&l.at), i),
        Kind::Directional => {
            ok &= v(&l.at).length() > 1e-6;
            Light::directional(v(&l.at), i)
        }
        Kind::Spot { cutoff, exponent } => {
            ok &= cutoff_ok(*cutoff, *exponent);
            // The axis is the position's direction from the origin (any non-zero vector).
            ok &= v(&l.at).length() > 1e-6;
            Light::spot(v(&l.at), v(&l.at), *cutoff, *exponent, i)
        }
        Kind::DirectionalSpot {
            cutoff,
            exponent,
            axis,
        } => {
            ok &= cutoff_ok(*cutoff, *exponent) && vec_ok(axis);
            ok &= v(&l.at).length() > 1e-6 && v(axis).length() > 1e-6;
            Light::directional_spot(v(&l.at), v(axis), *cutoff, *exponent, i)
        }
    };
    light.specular = v(&l.specular);
    light = light.with_ambient(v(&l.ambient));
    let k = |x: f32| in_range(x, 0.0, BIG);
    let att = match l.att {
        Att::None => Attenuation::None,
        Att::Elementary(d0) => {
            ok &= k(d0);
            Attenuation::Elementary { d0 }
        }
        Att::Clamped(kc, kl, kq) => {
            ok &= k(kc) && k(kl) && k(kq) && kc + kl + kq > 0.0;
            Attenuation::Clamped { kc, kl, kq }
        }
        Att::OpenGl(kc, kl, kq) => {
            ok &= k(kc) && k(kl) && k(kq) && kc + kl + kq > 0.0;
            Attenuation::OpenGl { kc, kl, kq }
        }
    };
    (light.with_attenuation(att), ok)
}

fuzz_target!(|input: Input| {
    let model = Model::ALL[usize::from(input.model) % Model::ALL.len()];
    let mut settings = Settings::new(model, v(&input.ambient));
    if input.fresnel {
        settings.specular_weight = SpecularWeight::Fresnel;
    }
    let material = Material {
        k_a: v(&input.k_a),
        k_d: v(&input.k_d),
        k_s: v(&input.k_s),
        o_d: v(&input.o_d),
        o_s: v(&input.o_s),
        n: input.n,
        emission: v(&input.emission),
        k_r: Vec3A::ZERO,
        k_t: Vec3A::ZERO,
        ior: input.ior,
    };
    let (lights, lights_ok): (Vec<Light>, Vec<bool>) =
        input.lights.iter().take(8).map(light).unzip();
    // Any floats at all: the raw N and V, NaN included. Must not panic.
    let raw = SurfacePoint::new(v(&input.p), v(&input.normal), v(&input.view));
    let vis = input.visibility;
    let _ = shade(&settings, &material, &lights, &raw, |_, _| vis);

    // The contract: unit N and V, and values in the ranges the scene format accepts.
    let (Some(n), Some(view)) = (
        v(&input.normal).try_normalize(),
        v(&input.view).try_normalize(),
    ) else {
        return;
    };
    let valid = lights_ok.iter().all(|&ok| ok)
        && [
            &input.ambient,
            &input.k_a,
            &input.k_d,
            &input.k_s,
            &input.o_d,
            &input.o_s,
            &input.emission,
        ]
        .into_iter()
        .all(colour_ok)
        && vec_ok(&input.p)
        && in_range(input.n, 0.0, BIG)
        && in_range(input.ior, 1e-6, BIG)
        && in_range(vis, 0.0, 1.0);
    if !valid {
        return;
    }
    let point = SurfacePoint::new(v(&input.p), n, view);
    let c = shade(&settings, &material, &lights, &point, |_, _| vis).color();
    assert!(c.is_finite(), "{c} from {input:?}");
});
