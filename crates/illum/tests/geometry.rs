//! Ray–triangle, BVH and tessellation, checked against closed forms and brute force.

use glam::Vec3A;
use illum::geometry::{uv_sphere, Face, Mesh, Ray, RayShear, Shape, Sphere, Transform};
use proptest::prelude::*;

#[test]
fn ray_hits_a_known_triangle_at_the_known_t_and_barycentrics() {
    // The triangle a = (1, 0, 0), b = (0, 2, 0), c = (0, 0, 3) lies in the plane
    // x + y/2 + z/3 = 1. The ray from the origin along (1, 1, 1)/√3 meets it where
    // s(1 + 1/2 + 1/3) = 1, s = 6/11, at t = s√3 = 0.944755. P = (6/11)(1, 1, 1) =
    // w_a·a + w_b·b + w_c·c gives w_a = 6/11, 2w_b = 6/11 → w_b = 3/11, 3w_c = 6/11 → w_c = 2/11.
    let (a, b, c) = (Vec3A::X, 2.0 * Vec3A::Y, 3.0 * Vec3A::Z);
    let ray = Ray::new(Vec3A::ZERO, Vec3A::ONE.normalize());
    let h = RayShear::new(&ray)
        .intersect(a, b, c, 0.0, f32::INFINITY)
        .unwrap();
    assert!((h.t - 6.0 / 11.0 * 3f32.sqrt()).abs() < 1e-6, "{h:?}");
    assert!(
        (h.u - 3.0 / 11.0).abs() < 1e-6 && (h.v - 2.0 / 11.0).abs() < 1e-6,
        "{h:?}"
    );
    // Beyond t_max, or behind the origin: no hit.
    assert!(RayShear::new(&ray).intersect(a, b, c, 0.0, 0.9).is_none());
    let back = Ray::new(Vec3A::ZERO, -Vec3A::ONE.normalize());
    assert!(RayShear::new(&back)
        .intersect(a, b, c, 0.0, f32::INFINITY)
        .is_none());
    // Both windings are hit (no culling).
    assert!(RayShear::new(&ray)
        .intersect(a, c, b, 0.0, f32::INFINITY)
        .is_some());
    // A degenerate triangle is never hit.
    assert!(RayShear::new(&ray)
        .intersect(a, a, c, 0.0, f32::INFINITY)
        .is_none());
}

#[test]
fn shared_edges_are_watertight() {
    // A quad split along its diagonal; rays exactly through the diagonal (and through the
    // shared vertices) must hit at least one of the two triangles.
    let p = [
        Vec3A::new(-1.0, -1.0, 0.0),
        Vec3A::new(1.0, -1.0, 0.0),
        Vec3A::new(1.0, 1.0, 0.0),
        Vec3A::new(-1.0, 1.0, 0.0),
    ];
    let mut misses = 0;
    // Interior points of the diagonal only: at its ends (the quad's outer corners) a ray may
    // rightly miss both, as it may miss any triangle at an edge no other triangle shares.
    for i in 1..1000 {
        let s = -1.0 + 2.0 * i as f32 / 1000.0;
        let origin = Vec3A::new(s * 0.7 + 0.13, s * 0.7 + 0.13, 3.0);
        let target = Vec3A::new(s, s, 0.0);
        let ray = Ray::new(origin, (target - origin).normalize());
        let sh = RayShear::new(&ray);
        let hit1 = sh.intersect(p[0], p[1], p[2], 0.0, f32::INFINITY).is_some();
        let hit2 = sh.intersect(p[0], p[2], p[3], 0.0, f32::INFINITY).is_some();
        if !(hit1 || hit2) {
            misses += 1;
        }
    }
    assert_eq!(misses, 0);
}

fn random_soup(seed: u64, n: usize) -> Vec<[Vec3A; 3]> {
    // A small xorshift, so the test needs no RNG crate.
    let mut x = seed | 1;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 40) as f32 / (1u64 << 24) as f32
    };
    (0..n)
        .map(|_| {
            let c = Vec3A::new(next(), next(), next()) * 10.0 - 5.0;
            let mut d = || Vec3A::new(next(), next(), next()) - 0.5;
            [c + d(), c + d(), c + d()]
        })
        .collect()
}

fn soup_mesh(tris: &[[Vec3A; 3]]) -> Mesh {
    let positions: Vec<Vec3A> = tris.iter().flatten().copied().collect();
    let faces: Vec<_> = (0..tris.len() as u32)
        .map(|i| Face {
            v: [3 * i, 3 * i + 1, 3 * i + 2],
            n: None,
            material: 0,
        })
        .collect();
    Mesh::new(
        &positions,
        &[],
        &faces,
        &Transform::default(),
        "soup".into(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn bvh_closest_hit_equals_brute_force(seed in 1u64.., ox in -8f32..8.0, oy in -8f32..8.0, oz in -8f32..8.0,
                                          dx in -1f32..1.0, dy in -1f32..1.0, dz in -1f32..1.0) {
        let d = Vec3A::new(dx, dy, dz);
        prop_assume!(d.length() > 0.1);
        let tris = random_soup(seed, 300);
        let mesh = soup_mesh(&tris);
        let ray = Ray::new(Vec3A::new(ox, oy, oz), d.normalize());
        let sh = RayShear::new(&ray);
        let brute = tris.iter().filter_map(|t| sh.intersect(t[0], t[1], t[2], 0.0, f32::INFINITY)).map(|h| h.t).fold(f32::INFINITY, f32::min);
        let bvh = mesh.intersect(&ray, 0.0, f32::INFINITY).map_or(f32::INFINITY, |h| h.t);
        prop_assert_eq!(brute, bvh);
        prop_assert_eq!(brute.is_finite(), mesh.occludes(&ray, 0.0, f32::INFINITY));
    }
}

#[test]
fn transforms_scale_then_rotate_then_translate() {
    // scale 2, rotate 90° about z, translate (1, 0, 0): (1, 0, 0) → (2, 0, 0) → (0, 2, 0) → (1, 2, 0)
    let t = Transform {
        scale: Vec3A::splat(2.0),
        rotate: Vec3A::new(0.0, 0.0, 90.0),
        translate: Vec3A::X,
    };
    assert!((t.point(Vec3A::X) - Vec3A::new(1.0, 2.0, 0.0)).length() < 1e-6);
    // Rotations apply about x first, then y, then z: (0, 1, 0) rotated 90° about x is (0, 0, 1),
    // then 90° about y is (1, 0, 0).
    let t = Transform {
        scale: Vec3A::ONE,
        rotate: Vec3A::new(90.0, 90.0, 0.0),
        translate: Vec3A::ZERO,
    };
    assert!(
        (t.point(Vec3A::Y) - Vec3A::X).length() < 1e-6,
        "{}",
        t.point(Vec3A::Y)
    );
}

#[test]
fn smooth_normals_are_angle_weighted() {
    // The corner of a cube: three faces meet at the origin with a right angle each, so the
    // angle-weighted normal there is (−1, −1, −1)/√3 whatever the triangulation; split one face
    // into two triangles (angles 45° + 45°) and the result must not change.
    let p = [
        Vec3A::ZERO,
        Vec3A::X,
        Vec3A::Y,
        Vec3A::Z,
        Vec3A::new(1.0, 1.0, 0.0),
    ];
    let faces = vec![
        Face {
            v: [0, 2, 4],
            n: None,
            material: 0,
        }, // z = 0 face, split in two (outward normal −z)
        Face {
            v: [0, 4, 1],
            n: None,
            material: 0,
        },
        Face {
            v: [0, 1, 3],
            n: None,
            material: 0,
        }, // y = 0 face (−y)
        Face {
            v: [0, 3, 2],
            n: None,
            material: 0,
        }, // x = 0 face (−x)
    ];
    let m = Mesh::new(&p, &[], &faces, &Transform::default(), "corner".into());
    let n = m.normals[m.triangles[0].n[0] as usize];
    assert!((n - Vec3A::splat(-1.0).normalize()).length() < 1e-6, "{n}");
}

/// Mean |difference| of the Phong-shaded tessellated sphere against the analytic sphere, over the
/// pixels both cover.
fn tessellation_error(stacks: u32) -> f32 {
    let mut analytic = illum::Scene::phong_grid();
    analytic.image.width = 120;
    analytic.image.height = 120;
    analytic.camera.projection = illum::camera::Projection::Orthographic { height: 2.4 };
    analytic.objects.truncate(1);
    analytic.objects[0].shape = Shape::Sphere(Sphere {
        center: Vec3A::ZERO,
        radius: 1.0,
    });
    analytic.objects[0].material = 13; // k_s = 0.5, n = 27
    let mut mesh = analytic.clone();
    mesh.objects[0].shape = Shape::Mesh(std::sync::Arc::new(uv_sphere(
        Vec3A::ZERO,
        1.0,
        stacks,
        2 * stacks,
        13,
    )));
    let a = illum::render(&analytic);
    let m = illum::render(&mesh);
    let (mut sum, mut n) = (0.0, 0);
    for (pa, pm) in a.pixels.iter().zip(&m.pixels) {
        if *pa != Vec3A::ZERO && *pm != Vec3A::ZERO {
            sum += (pa.x - pm.x).abs();
            n += 1;
        }
    }
    sum / n as f32
}

#[test]
fn tessellated_sphere_converges_to_the_analytic_sphere() {
    let errors: Vec<f32> = [8, 16, 32, 64]
        .iter()
        .map(|&s| tessellation_error(s))
        .collect();
    for w in errors.windows(2) {
        assert!(
            w[1] < w[0],
            "the error must shrink as the tessellation refines: {errors:?}"
        );
    }
    assert!(errors[3] < 2e-3, "{errors:?}");
}
