//! The batched kernel against the scalar reference: `shade_batch` must give what `shade` gives
//! for every point and ask for the same shadow tests, in its AVX2 copy and its baseline one
//! alike, and a point's colour must not depend on its neighbours in the batch; the batched
//! depths and atmosphere must give the per-point functions' bits.

use illum_shading::{
    shade, shade_batch, shade_batch_portable, Attenuation, DepthCue, Fog, FogMode, Light,
    LightKind, LightSample, Material, Model, PointBatch, Settings, SpecularWeight, SurfacePoint,
    Unshadowed, Vec3A,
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
    // The baseline kernel (no FMA, exact 1/√x) asks the same and is held to the same bound
    // below; the AVX2 one may differ from it in the last places.
    let mut portable = vec![Vec3A::ZERO; points.len()];
    let mut asked_portable = BTreeMap::new();
    shade_batch_portable(
        settings,
        materials,
        lights,
        &batch,
        |l, i, s: LightSample| {
            asked_portable.insert((l, i), s);
            fraction(l, i)
        },
        &mut portable,
    );
    assert_eq!(
        asked_scalar.keys().collect::<Vec<_>>(),
        asked_portable.keys().collect::<Vec<_>>(),
        "the baseline kernel asked for other shadow tests than the scalar path"
    );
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
    let worst = |batch: &[Vec3A]| {
        scalar
            .iter()
            .zip(batch)
            .map(|(s, b)| (*s - *b).abs().max_element() / s.abs().max_element().max(1.0))
            .fold(0.0, f32::max)
    };
    worst(&out).max(worst(&portable))
}

/// `cases` random scenes through [`compare`]; returns the worst relative difference. With
/// `fast`, only scenes the kernel's fast path takes: constant `k_s`, no point spot lights.
fn random_scenes(seed: u64, cases: usize, fast: bool) -> f32 {
    let mut rng = Rng(seed);
    let mut worst = 0.0f32;
    for case in 0..cases {
        let model = Model::ALL[case % Model::ALL.len()];
        let mut settings = Settings::new(model, rng.vec(0.0, 1.0));
        if case % 3 == 0 && !fast {
            settings.specular_weight = SpecularWeight::Fresnel;
        }
        let lights: Vec<Light> = (0..rng.pick(&[0, 1, 2, 4, 5]))
            .map(|_| loop {
                let l = random_light(&mut rng);
                if !fast || !matches!(l.kind, LightKind::Spot { .. }) {
                    break l;
                }
            })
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
    worst
}

#[test]
fn batch_equals_scalar_over_random_scenes() {
    let worst = random_scenes(0x1234_5678_9abc_def1, 3000, false);
    // Measured: 8.8e-6. The bound allows for n = 200 by repeated squaring, whose relative error
    // grows to about n ulps (200 · 6e-8 = 1.2e-5) against powf's one.
    eprintln!("batch vs scalar: worst relative difference {worst:e}");
    assert!(worst < 2e-5, "worst relative difference {worst}");
}

#[test]
fn the_fast_path_equals_scalar_over_random_scenes() {
    let worst = random_scenes(0x0bad_cafe_f00d_d00d, 2000, true);
    // Measured: 5.1e-6; the bound and its reason are the test's above.
    eprintln!("fast path vs scalar: worst relative difference {worst:e}");
    assert!(worst < 2e-5, "worst relative difference {worst}");
}

/// Case `case`'s settings (its model from the case number, `I_a` at random, a Fresnel weight
/// every `fresnel_every` cases), `lights` random lights and `materials` random materials,
/// drawn from `rng` in that order.
fn random_setup(
    rng: &mut Rng,
    case: usize,
    fresnel_every: usize,
    lights: &[usize],
    materials: &[usize],
) -> (Settings, Vec<Light>, Vec<Material>) {
    let model = Model::ALL[case % Model::ALL.len()];
    let mut settings = Settings::new(model, rng.vec(0.0, 1.0));
    if case % fresnel_every == 0 {
        settings.specular_weight = SpecularWeight::Fresnel;
    }
    let lights = (0..rng.pick(lights)).map(|_| random_light(rng)).collect();
    let materials = (0..rng.pick(materials))
        .map(|_| random_material(rng))
        .collect();
    (settings, lights, materials)
}

/// A point's colour does not depend on the points that share its block (the rasterizer's
/// batches and the ray caster's tiles must agree): the whole batch at once against every point
/// in a batch of its own. `V` is one vector for all points of a Blinn-Phong scene with lights
/// at infinity, where a block of uniform `V` shares one `H` by design.
#[test]
fn a_point_s_colour_does_not_depend_on_its_neighbours() {
    let mut rng = Rng(0x7e57_0000_0b10_c5ed);
    for case in 0..600 {
        let (settings, lights, materials) = random_setup(&mut rng, case, 4, &[1, 2, 4], &[1, 3]);
        let model = settings.model;
        let one_v = matches!(model, Model::BlinnPhong | Model::Gl) || rng.next() < 0.5;
        let v0 = rng.unit();
        let points: Vec<(SurfacePoint, u32)> = (0..rng.pick(&[9, 16, 33]))
            .map(|_| {
                let v = if one_v { v0 } else { rng.unit() };
                let m = (rng.next() * materials.len() as f32) as u32 % materials.len() as u32;
                (SurfacePoint::new(rng.vec(-5.0, 5.0), rng.unit(), v), m)
            })
            .collect();
        let mut batch = PointBatch::default();
        for (p, m) in &points {
            batch.push(p, *m);
        }
        let mut all = vec![Vec3A::ZERO; points.len()];
        shade_batch(&settings, &materials, &lights, &batch, Unshadowed, &mut all);
        for (i, (p, m)) in points.iter().enumerate() {
            let mut alone = PointBatch::default();
            alone.push(p, *m);
            let mut out = [Vec3A::ZERO];
            shade_batch(&settings, &materials, &lights, &alone, Unshadowed, &mut out);
            assert_eq!(out[0], all[i], "case {case}, point {i}");
        }
    }
}

/// `shade_batch_fog` is `shade_batch`, `PointBatch::depths` and `Fog::apply_all`, bit for bit,
/// in both kernels (spot lights and Fresnel weights take the general one) and every fog curve.
#[test]
fn fogged_batches_equal_shading_then_fog() {
    let mut rng = Rng(0x0f09_f09f_0000_0001);
    for case in 0..600 {
        let (settings, lights, materials) = random_setup(&mut rng, case, 3, &[0, 1, 4], &[1, 3]);
        let mut batch = PointBatch::default();
        for _ in 0..rng.pick(&[1, 8, 9, 16, 40]) {
            let m = (rng.next() * materials.len() as f32) as u32 % materials.len() as u32;
            batch.push(
                &SurfacePoint::new(rng.vec(-30.0, 30.0), rng.unit(), rng.unit()),
                m,
            );
        }
        let (start, end) = (rng.range(-10.0, 20.0), rng.range(-10.0, 50.0));
        let density = rng.range(0.0, 0.3);
        let mode = match case % 4 {
            0 => FogMode::Linear { start, end },
            1 => FogMode::Linear { start, end: start },
            2 => FogMode::Exp { density },
            _ => FogMode::Exp2 { density },
        };
        let fog = Fog {
            mode,
            color: rng.vec(0.0, 1.0),
        };
        let (eye, forward) = (rng.vec(-5.0, 5.0), rng.unit());
        let n = batch.len();
        let mut fused = vec![Vec3A::ZERO; n];
        illum_shading::shade_batch_fog(
            &settings, &materials, &lights, &batch, Unshadowed, &fog, eye, forward, &mut fused,
        );
        let mut apart = vec![Vec3A::ZERO; n];
        shade_batch(
            &settings, &materials, &lights, &batch, Unshadowed, &mut apart,
        );
        let mut z = vec![0.0; n];
        batch.depths(eye, forward, &mut z);
        fog.apply_all(&z, &mut apart);
        for i in 0..n {
            assert_eq!(
                fused[i].to_array().map(f32::to_bits),
                apart[i].to_array().map(f32::to_bits),
                "case {case} ({mode:?}), point {i}: {} vs {}",
                fused[i],
                apart[i]
            );
        }
    }
}

/// The batched depths and atmosphere give the bits of the per-point functions they replace.
#[test]
fn batched_depths_fog_and_depth_cue_equal_the_per_point_ones() {
    let mut rng = Rng(0x0005_eed0_ff06);
    for case in 0..200 {
        let count = rng.pick(&[1, 5, 16, 17, 40, 100]);
        let mut batch = PointBatch::default();
        let mut points = Vec::new();
        for _ in 0..count {
            let p = SurfacePoint::new(rng.vec(-50.0, 50.0), rng.unit(), rng.unit());
            batch.push(&p, 0);
            points.push(p);
        }
        let (eye, forward) = (rng.vec(-5.0, 5.0), rng.unit());
        let mut z = vec![f32::NAN; count + 3];
        batch.depths(eye, forward, &mut z);
        let mut r = vec![f32::NAN; count];
        batch.distances(eye, &mut r);
        for (i, p) in points.iter().enumerate() {
            assert_eq!(z[i].to_bits(), (p.p - eye).dot(forward).to_bits());
            assert_eq!(r[i].to_bits(), (p.p - eye).length().to_bits());
        }
        assert!(
            z[count..].iter().all(|z| z.is_nan()),
            "wrote past the batch"
        );
        let colors: Vec<Vec3A> = (0..count).map(|_| rng.vec(0.0, 2.0)).collect();
        let color = rng.vec(0.0, 1.0);
        let (start, end) = (rng.range(-10.0, 30.0), rng.range(-10.0, 60.0));
        let density = rng.range(0.0, 0.2);
        let mode = match case % 4 {
            0 => FogMode::Linear { start, end },
            // start = end: f = ±∞ or NaN, clamped.
            1 => FogMode::Linear { start, end: start },
            2 => FogMode::Exp { density },
            _ => FogMode::Exp2 { density },
        };
        let fog = Fog { mode, color };
        let mut fogged = colors.clone();
        fog.apply_all(&z, &mut fogged);
        let cue = DepthCue {
            z_front: start,
            z_back: start + rng.range(0.1, 40.0),
            s_front: rng.range(0.5, 1.0),
            s_back: rng.range(0.0, 0.5),
            color,
        };
        let mut cued = colors.clone();
        cue.apply_all(&r, &mut cued);
        for i in 0..count {
            assert_eq!(
                fogged[i],
                fog.apply(colors[i], z[i]),
                "{mode:?} at z = {}",
                z[i]
            );
            assert_eq!(cued[i], cue.apply(colors[i], r[i]));
        }
    }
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

/// A material index past the table is refused before anything is shaded, wherever it is in
/// the batch (here the last point of the second block), and a batch cleared of it is fine.
#[test]
fn a_material_index_past_the_table_is_refused_wherever_it_is() {
    let settings = Settings::new(Model::Phong, Vec3A::splat(0.2));
    let materials = [Material::lecture(0.1, 0.6, 0.4, 32.0, Vec3A::ONE); 2];
    let lights = [Light::point(Vec3A::new(0.0, 0.0, 5.0), Vec3A::ONE)];
    let point = SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Z);
    let mut batch = PointBatch::default();
    for i in 0..32 {
        batch.push(&point, if i == 31 { 2 } else { i % 2 });
    }
    let mut out = vec![Vec3A::ZERO; 32];
    let refused = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        shade_batch(&settings, &materials, &lights, &batch, Unshadowed, &mut out)
    }));
    let message = refused.expect_err("index 2 of a table of 2 must panic");
    let text = message
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| message.downcast_ref::<String>().cloned())
        .unwrap_or_default();
    assert!(text.contains("material index is out of range"), "{text}");
    assert!(out.iter().all(|&c| c == Vec3A::ZERO), "nothing was shaded");
    batch.clear();
    batch.push(&point, 1);
    shade_batch(&settings, &materials, &lights, &batch, Unshadowed, &mut out);
    assert!(out[0].x > 0.0);
}

/// A `Visibility` that answers eight points at once (`fractions`, as the renderer's does)
/// must give the colours of one that answers point by point: the kernel may ask either, and
/// the two answers are the same function of (light, point).
#[test]
fn answering_eight_points_at_once_gives_the_point_by_point_colours() {
    struct ByEight<'a> {
        calls: &'a std::cell::Cell<usize>,
    }
    impl illum_shading::Visibility for ByEight<'_> {
        fn fraction(&mut self, light: usize, point: usize, _: LightSample) -> f32 {
            fraction(light, point)
        }
        fn fractions(
            &mut self,
            light: usize,
            first: usize,
            lanes: u8,
            _sample: impl Fn(usize) -> LightSample,
            out: &mut [f32; 8],
        ) {
            self.calls.set(self.calls.get() + 1);
            for (k, o) in out.iter_mut().enumerate() {
                if lanes & (1 << k) != 0 {
                    *o = fraction(light, first + k);
                }
            }
        }
    }
    let mut rng = Rng(11);
    let settings = Settings::new(Model::Phong, Vec3A::splat(0.2));
    let materials = [random_material(&mut rng)];
    let lights: Vec<Light> = (0..3)
        .map(|i| Light::point(Vec3A::new(4.0 * i as f32 - 4.0, 3.0, 6.0), Vec3A::ONE))
        .collect();
    let mut batch = PointBatch::default();
    for _ in 0..40 {
        let n = rng.unit();
        batch.push(&SurfacePoint::new(rng.vec(-2.0, 2.0), n, Vec3A::Z), 0);
    }
    let mut by_point = vec![Vec3A::ZERO; 40];
    shade_batch(
        &settings,
        &materials,
        &lights,
        &batch,
        |l: usize, i: usize, _: LightSample| fraction(l, i),
        &mut by_point,
    );
    let mut by_eight = vec![Vec3A::ZERO; 40];
    let calls = std::cell::Cell::new(0);
    let v = ByEight { calls: &calls };
    shade_batch(&settings, &materials, &lights, &batch, v, &mut by_eight);
    assert_eq!(by_point, by_eight);
    // The fast kernel asked once per eight points and light (40 points: 5 groups of 8).
    assert_eq!(calls.get(), 5 * lights.len());
}
