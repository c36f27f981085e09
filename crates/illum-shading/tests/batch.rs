//! The batched kernel against the scalar reference: `shade_batch` must give what `shade` gives
//! for every point, ask for the same shadow tests, and give the same bits on every CPU.

use illum_shading::{
    shade, shade_batch, shade_batch_portable, Attenuation, Light, LightSample, Material, Model,
    PointBatch, Settings, SpecularWeight, SurfacePoint, Unshadowed, Vec3A,
};
use std::collections::BTreeMap;

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32) / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[((self.next() * xs.len() as f32) as usize).min(xs.len() - 1)]
    }
    fn vec(&mut self, lo: f32, hi: f32) -> Vec3A {
        Vec3A::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
    fn unit(&mut self) -> Vec3A {
        loop {
            let v = self.vec(-1.0, 1.0);
            if v.length_squared() > 0.01 {
                return v.normalize();
            }
        }
    }
}

fn random_light(rng: &mut Rng) -> Light {
    let i_p = rng.vec(0.0, 1.2);
    let position = rng.vec(-10.0, 10.0);
    let direction = rng.unit();
    let light = match rng.pick(&[0, 1, 2, 3]) {
        0 => Light::point(position, i_p),
        1 => Light::directional(direction, i_p),
        2 => Light::spot(
            position,
            direction,
            rng.pick(&[10.0, 45.0, 90.0, 180.0]),
            rng.pick(&[0.0, 1.0, 2.5, 16.0]),
            i_p,
        ),
        _ => Light::directional_spot(direction, rng.unit(), 60.0, 2.0, i_p),
    };
    let attenuation = match rng.pick(&[0, 1, 2, 3]) {
        0 => Attenuation::None,
        1 => Attenuation::Elementary {
            d0: rng.range(0.0, 3.0),
        },
        2 => Attenuation::Clamped {
            kc: rng.range(0.0, 1.0),
            kl: rng.range(0.0, 0.3),
            kq: rng.range(0.0, 0.05),
        },
        _ => Attenuation::OpenGl {
            kc: 1.0,
            kl: rng.range(0.0, 0.3),
            kq: rng.range(0.0, 0.05),
        },
    };
    let ambient = if rng.next() < 0.3 {
        rng.vec(0.0, 0.3)
    } else {
        Vec3A::ZERO
    };
    light.with_attenuation(attenuation).with_ambient(ambient)
}

fn random_material(rng: &mut Rng) -> Material {
    let mut m = Material::lecture(
        rng.range(0.0, 0.5),
        rng.range(0.0, 1.0),
        rng.range(0.0, 1.0),
        rng.pick(&[0.0, 1.0, 3.0, 5.0, 10.0, 27.0, 27.5, 100.0, 200.0, 0.3]),
        rng.vec(0.0, 1.0),
    );
    m.k_a = rng.vec(0.0, 0.5);
    m.o_s = rng.vec(0.0, 1.0);
    m.emission = if rng.next() < 0.2 {
        rng.vec(0.0, 0.2)
    } else {
        Vec3A::ZERO
    };
    m.ior = rng.range(1.0, 2.0);
    m
}

/// A visibility that depends on the light and the point only, so both paths see the same.
fn fraction(light: usize, point: usize) -> f32 {
    [1.0, 0.0, 0.5, 1.0, 0.25][(light * 7 + point * 3) % 5]
}

/// Shade `points` both ways; returns the largest error relative to max(1, |scalar|).
fn compare(
    settings: &Settings,
    materials: &[Material],
    lights: &[Light],
    points: &[(SurfacePoint, u32)],
) -> f32 {
    let mut batch = PointBatch::default();
    for (p, m) in points {
        batch.push(p, *m);
    }
    let mut asked_scalar = BTreeMap::new();
    let scalar: Vec<Vec3A> = points
        .iter()
        .enumerate()
        .map(|(i, (p, m))| {
            shade(settings, &materials[*m as usize], lights, p, |l, s| {
                asked_scalar.insert((l, i), *s);
                fraction(l, i)
            })
            .color()
        })
        .collect();
    let mut asked_batch = BTreeMap::new();
    let mut out = vec![Vec3A::ZERO; points.len()];
    shade_batch(
        settings,
        materials,
        lights,
        &batch,
        |l, i, s: LightSample| {
            asked_batch.insert((l, i), s);
            fraction(l, i)
        },
        &mut out,
    );
    assert_eq!(
        asked_scalar.keys().collect::<Vec<_>>(),
        asked_batch.keys().collect::<Vec<_>>(),
        "the batch asked for other shadow tests than the scalar path"
    );
    for (key, s) in &asked_scalar {
        let b = asked_batch[key];
        assert!(
            (s.l - b.l).abs().max_element() < 1e-6,
            "{key:?}: L {} vs {}",
            s.l,
            b.l
        );
        assert!(
            s.distance == b.distance
                || (s.distance - b.distance).abs() <= 1e-6 * s.distance.max(1.0)
        );
        assert!((s.f_att - b.f_att).abs() <= 1e-5 * s.f_att.max(1.0));
        assert!((s.spot - b.spot).abs() <= 1e-5);
    }
    let mut portable = vec![Vec3A::ZERO; points.len()];
    shade_batch_portable(
        settings,
        materials,
        lights,
        &batch,
        |l, i, _| fraction(l, i),
        &mut portable,
    );
    assert_eq!(out, portable, "the AVX2 and baseline kernels differ");
    // The no-shadow fast path is the closure that always answers 1.
    let mut ones = vec![Vec3A::ZERO; points.len()];
    shade_batch(
        settings,
        materials,
        lights,
        &batch,
        |_, _, _| 1.0,
        &mut ones,
    );
    let mut unshadowed = vec![Vec3A::ZERO; points.len()];
    shade_batch(
        settings,
        materials,
        lights,
        &batch,
        Unshadowed,
        &mut unshadowed,
    );
    assert_eq!(
        ones, unshadowed,
        "Unshadowed differs from a visibility of 1"
    );
    scalar
        .iter()
        .zip(&out)
        .map(|(s, b)| (*s - *b).abs().max_element() / s.abs().max_element().max(1.0))
        .fold(0.0, f32::max)
}

#[test]
fn batch_equals_scalar_over_random_scenes() {
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let mut worst = 0.0f32;
    for case in 0..3000 {
        let model = Model::ALL[case % Model::ALL.len()];
        let mut settings = Settings::new(model, rng.vec(0.0, 1.0));
        if case % 3 == 0 {
            settings.specular_weight = SpecularWeight::Fresnel;
        }
        let lights: Vec<Light> = (0..rng.pick(&[0, 1, 2, 4, 5]))
            .map(|_| random_light(&mut rng))
            .collect();
        let materials: Vec<Material> = (0..rng.pick(&[1, 2, 5]))
            .map(|_| random_material(&mut rng))
            .collect();
        let count = rng.pick(&[1, 7, 8, 9, 16, 23, 40]);
        let uniform = rng.next() < 0.5;
        let points: Vec<(SurfacePoint, u32)> = (0..count)
            .map(|_| {
                let n = rng.unit();
                // Mostly towards the viewer, sometimes away (back faces are shaded as given).
                let v = if rng.next() < 0.8 {
                    (n + rng.unit() * 0.9).normalize_or(n)
                } else {
                    rng.unit()
                };
                let m = if uniform {
                    0
                } else {
                    (rng.next() * materials.len() as f32) as u32 % materials.len() as u32
                };
                (SurfacePoint::new(rng.vec(-5.0, 5.0), n, v), m)
            })
            .collect();
        worst = worst.max(compare(&settings, &materials, &lights, &points));
    }
    // Measured: 8.8e-6. The bound allows for n = 200 by repeated squaring, whose relative error
    // grows to about n ulps (200 · 6e-8 = 1.2e-5) against powf's one.
    eprintln!("batch vs scalar: worst relative difference {worst:e}");
    assert!(worst < 2e-5, "worst relative difference {worst}");
}

/// The lecture's Phong grid pixel that `illum explain` shows (crates/illum/tests/teaching.rs),
/// derived by hand: N·L = 0.803220, R·V = 0.796935, (R·V)^10 = 0.103330, and
/// I = k_a I_a + I_p (k_d N·L + k_s (R·V)^10) = 0.1 + 0.45·0.803220 + 0.25·0.103330 = 0.487281.
#[test]
fn batch_reproduces_a_hand_derived_pixel() {
    // Sphere n = 10, k_s = 0.25 at (0, 0, 0) radius 1; light (-20, 20, 40); orthographic V = +z.
    // Build the point from N·L and R·V's own definitions: pick N, then check the numbers.
    let light = Light::point(Vec3A::new(-20.0, 20.0, 40.0), Vec3A::ONE);
    let m = Material::lecture(0.1, 0.45, 0.25, 10.0, Vec3A::ONE);
    let settings = Settings::new(Model::Phong, Vec3A::ONE);
    // Pixel (480, 270) of 960×540 with a view height 8: x = (0.5)·8/540, y = -(0.5)·8/540.
    let (x, y) = (0.5 * 8.0 / 540.0, -0.5 * 8.0 / 540.0);
    let z = (1.0f32 - x * x - y * y).sqrt();
    let p = Vec3A::new(x, y, z);
    let point = SurfacePoint::new(p, p, Vec3A::Z);
    let mut batch = PointBatch::default();
    batch.push(&point, 0);
    let mut out = [Vec3A::ZERO];
    shade_batch(&settings, &[m], &[light], &batch, Unshadowed, &mut out);
    assert!((out[0].x - 0.487281).abs() < 2e-6, "{}", out[0].x);
}
