//! Shading throughput over a 1920×1080 buffer of points, in pixel-lights per second: the
//! scalar `shade` against the batched `shade_batch`, Phong's R·V against Blinn's N·H, on one
//! thread and on two (the buffer split in halves).
//!
//! `cargo bench -p illum-shading --bench shade`
//!
//! The points are a sphere seen head-on filling the frame (every pixel a surface point with
//! its own normal), `V = +z`, one material with n = 32, four point lights (or the same four
//! at infinity, where Blinn's `H` is constant), and linear fog
//! applied after the lighting as the renderer's atmosphere does — the workload of the
//! performance issue's hand-written kernel.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use illum_shading::{
    shade, shade_batch_fog, Fog, FogMode, Light, Material, Model, PointBatch, Settings,
    SurfacePoint, Unshadowed, Vec3A,
};
use std::time::Duration;

const W: usize = 1920;
const H: usize = 1080;

fn points() -> Vec<SurfacePoint> {
    let mut out = Vec::with_capacity(W * H);
    for y in 0..H {
        for x in 0..W {
            // A unit sphere's front hemisphere over [-1.78, 1.78] × [-1, 1], wrapped where the
            // pixel is off the disc so every point is a valid surface point.
            let u = (x as f32 + 0.5) / W as f32 * 2.0 - 1.0;
            let v = 1.0 - (y as f32 + 0.5) / H as f32 * 2.0;
            let (px, py) = (u * 0.99, v * 0.99);
            let r2 = (px * px + py * py).min(0.98);
            let s = if px * px + py * py > 0.98 {
                (0.98 / (px * px + py * py)).sqrt()
            } else {
                1.0
            };
            let n = Vec3A::new(px * s, py * s, (1.0 - r2).sqrt());
            out.push(SurfacePoint::new(
                n * 2.0 + Vec3A::new(0.0, 0.0, -6.0),
                n,
                Vec3A::Z,
            ));
        }
    }
    out
}

fn lights() -> Vec<Light> {
    vec![
        Light::point(Vec3A::new(-6.0, 5.0, 4.0), Vec3A::new(0.5, 0.4, 0.35)),
        Light::point(Vec3A::new(6.0, 4.0, 3.0), Vec3A::new(0.3, 0.35, 0.45)),
        Light::point(Vec3A::new(0.0, -6.0, 2.0), Vec3A::splat(0.2)),
        Light::point(Vec3A::new(1.0, 8.0, -2.0), Vec3A::splat(0.25)),
    ]
}

/// The same four lights at infinity (their directions from the centre of the sphere): with
/// `V` constant as well, `H` is one vector per light for the whole image.
fn directional_lights() -> Vec<Light> {
    lights()
        .into_iter()
        .map(|l| match l.kind {
            illum_shading::LightKind::Point { position } => {
                Light::directional(Vec3A::new(0.0, 0.0, -6.0) - position, l.diffuse)
            }
            _ => l,
        })
        .collect()
}

fn fog() -> Fog {
    Fog {
        mode: FogMode::Linear {
            start: 2.0,
            end: 12.0,
        },
        color: Vec3A::new(0.5, 0.55, 0.6),
    }
}

/// Shade `pts` into `out` with the scalar path, then fog.
fn scalar(
    settings: &Settings,
    m: &Material,
    lights: &[Light],
    pts: &[SurfacePoint],
    out: &mut [Vec3A],
) {
    let fog = fog();
    for (p, o) in pts.iter().zip(out) {
        let c = shade(settings, m, lights, p, |_, _| 1.0).color();
        let f = fog.factor(-p.p.z);
        *o = f * c + (1.0 - f) * fog.color;
    }
}

/// Shade `batch` into `out` with the batched path, fogged as the colours leave the kernel
/// (`shade_batch_fog`: the bits of `shade_batch`, `PointBatch::depths`, `Fog::apply_all`).
fn batched(
    settings: &Settings,
    m: &Material,
    lights: &[Light],
    batch: &PointBatch,
    out: &mut [Vec3A],
) {
    // The eye at the origin looking down −z: z = −p.z, as the scalar case.
    shade_batch_fog(
        settings,
        std::slice::from_ref(m),
        lights,
        batch,
        Unshadowed,
        &fog(),
        Vec3A::ZERO,
        -Vec3A::Z,
        out,
    );
}

/// The floor: a hand-written AVX2 + FMA kernel of exactly this workload — four point (or
/// directional) lights, Phong or Blinn-Phong with n = 32, linear fog — over the same points
/// stored as nine planes of `f32` (P, N, V), writing three planes of RGB. It knows everything
/// `shade_batch` has to find out at run time: one material, n = 32, no attenuation, no
/// shadows, no ambient per light, and fog after the lighting. It computes `1/|P_l − P|` and
/// `1/|L + V|` by `rsqrt` and one Newton step. `check` holds it to the scalar path.
#[cfg(target_arch = "x86_64")]
mod floor {
    use super::{Fog, FogMode, Light, Material, Settings, SurfacePoint, Vec3A};
    use illum_shading::LightKind;
    use std::arch::x86_64::*;

    /// The points as planes: `p[0]` is every x, and so on.
    pub struct Planes {
        pub p: [Vec<f32>; 3],
        pub n: [Vec<f32>; 3],
        pub v: [Vec<f32>; 3],
    }

    impl Planes {
        pub fn new(pts: &[SurfacePoint]) -> Planes {
            let plane = |f: &dyn Fn(&SurfacePoint) -> f32| pts.iter().map(f).collect::<Vec<_>>();
            Planes {
                p: [plane(&|s| s.p.x), plane(&|s| s.p.y), plane(&|s| s.p.z)],
                n: [plane(&|s| s.n.x), plane(&|s| s.n.y), plane(&|s| s.n.z)],
                v: [plane(&|s| s.v.x), plane(&|s| s.v.y), plane(&|s| s.v.z)],
            }
        }
    }

    /// Everything per light and per image the kernel needs, folded ahead.
    #[derive(Clone, Copy)]
    pub struct Setup {
        /// Position (point lights) or `L` (directional).
        at: [[f32; 3]; 4],
        /// `I_p k_d O_d` and `I_p k_s O_s` per light.
        diffuse: [[f32; 3]; 4],
        specular: [[f32; 3]; 4],
        /// `E + k_a I_a O_d`.
        base: [f32; 3],
        /// Fog: `f = clamp(p.z·fog_k + fog_c, 0, 1)` (z = −p.z), `C' = C_fog + f(C − C_fog)`.
        fog_k: f32,
        fog_c: f32,
        fog_color: [f32; 3],
        point: bool,
        blinn: bool,
    }

    impl Setup {
        pub fn new(settings: &Settings, m: &Material, lights: &[Light], fog: &Fog) -> Setup {
            assert_eq!(lights.len(), 4);
            assert_eq!(m.n, 32.0);
            let FogMode::Linear { start, end } = fog.mode else {
                panic!("linear fog")
            };
            let mut point = true;
            let at = std::array::from_fn(|i| match lights[i].kind {
                LightKind::Point { position } => position.to_array(),
                LightKind::Directional { direction } => {
                    point = false;
                    (-direction).to_array()
                }
                _ => panic!("point or directional lights"),
            });
            let base = m.emission + illum_shading::ambient(m.k_a, settings.ambient, m.o_d);
            Setup {
                at,
                diffuse: std::array::from_fn(|i| (lights[i].diffuse * m.k_d * m.o_d).to_array()),
                specular: std::array::from_fn(|i| (lights[i].specular * m.k_s * m.o_s).to_array()),
                base: base.to_array(),
                fog_k: 1.0 / (end - start),
                fog_c: end / (end - start),
                fog_color: fog.color.to_array(),
                point,
                blinn: matches!(settings.model, illum_shading::Model::BlinnPhong),
            }
        }
    }

    /// Shade points `range` of `src` into `out` (three planes as long as the range).
    pub fn shade(s: &Setup, src: &Planes, range: std::ops::Range<usize>, out: [&mut [f32]; 3]) {
        assert!(std::arch::is_x86_feature_detected!("avx2"));
        assert!(std::arch::is_x86_feature_detected!("fma"));
        assert!(range.len() % 8 == 0 && range.end <= src.p[0].len());
        assert!(out.iter().all(|o| o.len() == range.len()));
        // SAFETY: the CPU has AVX2 and FMA; every load and store is in bounds (asserted).
        unsafe {
            match (s.point, s.blinn) {
                (true, false) => kernel::<true, false>(s, src, range, out),
                (true, true) => kernel::<true, true>(s, src, range, out),
                (false, false) => kernel::<false, false>(s, src, range, out),
                (false, true) => kernel::<false, true>(s, src, range, out),
            }
        }
    }

    /// `1/√x` to within 3 ulps: `rsqrt` and one Newton step.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA (only `kernel`, behind `shade`'s checks, calls it).
    #[inline(always)]
    unsafe fn rsqrt_nr(x: __m256) -> __m256 {
        let r = _mm256_rsqrt_ps(x);
        let hx = _mm256_mul_ps(x, _mm256_set1_ps(0.5));
        // r (1.5 − x/2 r²)
        _mm256_mul_ps(
            r,
            _mm256_fnmadd_ps(_mm256_mul_ps(hx, r), r, _mm256_set1_ps(1.5)),
        )
    }

    /// `a·b` lane by lane, fused.
    ///
    /// # Safety
    /// As [`rsqrt_nr`].
    #[inline(always)]
    unsafe fn dot(a: [__m256; 3], b: [__m256; 3]) -> __m256 {
        _mm256_fmadd_ps(
            a[2],
            b[2],
            _mm256_fmadd_ps(a[1], b[1], _mm256_mul_ps(a[0], b[0])),
        )
    }

    /// The hand-written floor: the equation for `range`, eight points a step.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA, `range` must lie inside `src` in steps of eight and
    /// each of `out` must be `range.len()` long: what `shade` asserts before calling it.
    #[target_feature(enable = "avx2,fma")]
    unsafe fn kernel<const POINT: bool, const BLINN: bool>(
        s: &Setup,
        src: &Planes,
        range: std::ops::Range<usize>,
        out: [&mut [f32]; 3],
    ) {
        let splat = _mm256_set1_ps;
        let (zero, one) = (splat(0.0), splat(1.0));
        let ld = |plane: &[f32], i: usize| _mm256_loadu_ps(plane.as_ptr().add(i));
        let [o0, o1, o2] = out;
        for (j, i) in range.clone().step_by(8).enumerate() {
            let p = [ld(&src.p[0], i), ld(&src.p[1], i), ld(&src.p[2], i)];
            let n = [ld(&src.n[0], i), ld(&src.n[1], i), ld(&src.n[2], i)];
            let v = [ld(&src.v[0], i), ld(&src.v[1], i), ld(&src.v[2], i)];
            let n_dot_v = dot(n, v);
            let n_dot_v2 = _mm256_add_ps(n_dot_v, n_dot_v);
            let mut c = [splat(s.base[0]), splat(s.base[1]), splat(s.base[2])];
            for k in 0..4 {
                let at = s.at[k];
                let (n_dot_l, l_dot_v) = if POINT {
                    let t = [
                        _mm256_sub_ps(splat(at[0]), p[0]),
                        _mm256_sub_ps(splat(at[1]), p[1]),
                        _mm256_sub_ps(splat(at[2]), p[2]),
                    ];
                    let inv = rsqrt_nr(dot(t, t));
                    (_mm256_mul_ps(dot(n, t), inv), _mm256_mul_ps(dot(v, t), inv))
                } else {
                    let l = [splat(at[0]), splat(at[1]), splat(at[2])];
                    (dot(n, l), dot(v, l))
                };
                let cos = if BLINN {
                    // N·H = (N·L + N·V)/√(2 + 2 L·V)
                    let len2 = _mm256_fmadd_ps(l_dot_v, splat(2.0), splat(2.0));
                    _mm256_mul_ps(_mm256_add_ps(n_dot_l, n_dot_v), rsqrt_nr(len2))
                } else {
                    // R·V = 2 (N·L)(N·V) − L·V
                    _mm256_fmsub_ps(n_dot_l, n_dot_v2, l_dot_v)
                };
                // max(NaN, 0) is 0: maxps gives its second operand when either is NaN.
                let x = _mm256_max_ps(cos, zero);
                let x2 = _mm256_mul_ps(x, x);
                let x4 = _mm256_mul_ps(x2, x2);
                let x8 = _mm256_mul_ps(x4, x4);
                let x16 = _mm256_mul_ps(x8, x8);
                let x32 = _mm256_mul_ps(x16, x16);
                let spec = _mm256_and_ps(x32, _mm256_cmp_ps::<_CMP_GT_OQ>(n_dot_l, zero));
                let diff = _mm256_max_ps(n_dot_l, zero);
                for (ch, c) in c.iter_mut().enumerate() {
                    *c = _mm256_fmadd_ps(diff, splat(s.diffuse[k][ch]), *c);
                    *c = _mm256_fmadd_ps(spec, splat(s.specular[k][ch]), *c);
                }
            }
            // Linear fog at z = −p.z.
            let f = _mm256_min_ps(
                _mm256_max_ps(_mm256_fmadd_ps(p[2], splat(s.fog_k), splat(s.fog_c)), zero),
                one,
            );
            for (ch, o) in [&mut *o0, &mut *o1, &mut *o2].into_iter().enumerate() {
                let fc = splat(s.fog_color[ch]);
                let fogged = _mm256_fmadd_ps(f, _mm256_sub_ps(c[ch], fc), fc);
                _mm256_storeu_ps(o.as_mut_ptr().add(j * 8), fogged);
            }
        }
    }

    /// The largest difference between the floor and `reference` (the scalar path's colours),
    /// relative to max(1, |reference|).
    pub fn check(s: &Setup, src: &Planes, reference: &[Vec3A]) -> f32 {
        let len = reference.len();
        let mut out = [vec![0.0; len], vec![0.0; len], vec![0.0; len]];
        let [a, b, c] = &mut out;
        shade(s, src, 0..len, [a, b, c]);
        (0..len)
            .map(|i| {
                let got = Vec3A::new(out[0][i], out[1][i], out[2][i]);
                (got - reference[i]).abs().max_element() / reference[i].abs().max_element().max(1.0)
            })
            .fold(0.0, f32::max)
    }
}

fn benches(c: &mut Criterion) {
    let pts = points();
    let point_lights = lights();
    let directional = directional_lights();
    let m = Material::lecture(0.1, 0.6, 0.4, 32.0, Vec3A::new(0.8, 0.5, 0.3));
    // Batches of one 64-pixel-high band each, as a renderer would hand over a tile.
    let halves: Vec<&[SurfacePoint]> = pts.chunks(pts.len() / 2).collect();
    let bands = |part: &[SurfacePoint]| -> Vec<PointBatch> {
        part.chunks(W * 8)
            .map(|chunk| {
                let mut b = PointBatch::with_capacity(chunk.len());
                for p in chunk {
                    b.push(p, 0);
                }
                b
            })
            .collect()
    };
    let batches: Vec<Vec<PointBatch>> = halves.iter().map(|h| bands(h)).collect();
    #[cfg(target_arch = "x86_64")]
    let planes = floor::Planes::new(&pts);
    let mut g = c.benchmark_group("shade_1080p_4_lights");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .throughput(Throughput::Elements((W * H * point_lights.len()) as u64));
    for (kind, lights) in [("point", &point_lights), ("directional", &directional)] {
        for model in [Model::Phong, Model::BlinnPhong] {
            let settings = Settings::new(model, Vec3A::splat(0.2));
            #[cfg(target_arch = "x86_64")]
            let setup = {
                let setup = floor::Setup::new(&settings, &m, lights, &fog());
                let mut reference = vec![Vec3A::ZERO; W * H];
                scalar(&settings, &m, lights, &pts, &mut reference);
                let worst = floor::check(&setup, &planes, &reference);
                eprintln!(
                    "floor/{kind}/{}: worst relative difference from scalar {worst:e}",
                    model.name()
                );
                assert!(worst < 1e-5, "the floor kernel is off by {worst}");
                // The batched case too, band by band.
                let mut worst = 0.0f32;
                let mut out = vec![Vec3A::ZERO; W * 8];
                let mut at = 0;
                for batch in batches.iter().flatten() {
                    batched(&settings, &m, lights, batch, &mut out);
                    for (o, r) in out[..batch.len()].iter().zip(&reference[at..]) {
                        worst = worst
                            .max((*o - *r).abs().max_element() / r.abs().max_element().max(1.0));
                    }
                    at += batch.len();
                }
                eprintln!(
                    "batch/{kind}/{}: worst relative difference from scalar {worst:e}",
                    model.name()
                );
                assert!(
                    at == W * H && worst < 1e-5,
                    "the batched case is off by {worst}"
                );
                setup
            };
            for threads in [1usize, 2] {
                #[cfg(target_arch = "x86_64")]
                g.bench_function(
                    BenchmarkId::new(format!("floor/{kind}/{}", model.name()), threads),
                    |b| {
                        let mut out = [vec![0.0; W * H], vec![0.0; W * H], vec![0.0; W * H]];
                        let half = W * H / 2;
                        b.iter(|| {
                            let [r, g, bl] = &mut out;
                            if threads == 1 {
                                floor::shade(&setup, &planes, 0..W * H, [r, g, bl]);
                            } else {
                                let (r0, r1) = r.split_at_mut(half);
                                let (g0, g1) = g.split_at_mut(half);
                                let (b0, b1) = bl.split_at_mut(half);
                                let (setup, planes) = (&setup, &planes);
                                std::thread::scope(|s| {
                                    s.spawn(move || {
                                        floor::shade(setup, planes, 0..half, [r0, g0, b0])
                                    });
                                    floor::shade(setup, planes, half..W * H, [r1, g1, b1]);
                                });
                            }
                        });
                    },
                );
                g.bench_function(
                    BenchmarkId::new(format!("scalar/{kind}/{}", model.name()), threads),
                    |b| {
                        let mut out = vec![Vec3A::ZERO; W * H];
                        b.iter(|| {
                            if threads == 1 {
                                scalar(&settings, &m, lights, &pts, &mut out);
                            } else {
                                let (a, rest) = out.split_at_mut(halves[0].len());
                                std::thread::scope(|s| {
                                    s.spawn(|| scalar(&settings, &m, lights, halves[0], a));
                                    scalar(&settings, &m, lights, halves[1], rest);
                                });
                            }
                        });
                    },
                );
                g.bench_function(
                    BenchmarkId::new(format!("batch/{kind}/{}", model.name()), threads),
                    |b| {
                        let mut out = vec![Vec3A::ZERO; W * 8];
                        let mut out2 = vec![Vec3A::ZERO; W * 8];
                        b.iter(|| {
                            if threads == 1 {
                                for batch in batches.iter().flatten() {
                                    batched(&settings, &m, lights, batch, &mut out);
                                }
                            } else {
                                std::thread::scope(|s| {
                                    s.spawn(|| {
                                        for batch in &batches[0] {
                                            batched(&settings, &m, lights, batch, &mut out2);
                                        }
                                    });
                                    for batch in &batches[1] {
                                        batched(&settings, &m, lights, batch, &mut out);
                                    }
                                });
                            }
                        });
                    },
                );
            }
        }
    }
    g.finish();
}

criterion_group!(shading, benches);
criterion_main!(shading);
