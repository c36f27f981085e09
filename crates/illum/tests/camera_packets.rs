//! The three ways the ray caster finds a camera ray's hit give the same hit: the BVH
//! (`closest_hit`), the one-ray walk of a block's candidate list (`closest_among`, the
//! statement of what the packets compute) and the packets of sixteen (`closest_among_each`,
//! what renders use).

use illum::render::Tracer;
use illum::Scene;
use std::path::Path;

#[test]
fn packets_the_candidate_walk_and_the_bvh_find_the_same_hits() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut checked = (0usize, 0usize);
    for name in [
        "benches/scenes/spheres-1000-peer.toml",
        "scenes/phong-grid.toml",
        "scenes/teapot.toml",
        "scenes/cornell-box.toml",
        "scenes/glass-sphere.toml",
    ] {
        let mut scene = Scene::load(&root.join(name)).unwrap_or_else(|e| panic!("{e}"));
        (scene.image.width, scene.image.height) = (160, 90);
        let tracer = Tracer::new(&scene);
        let frame = tracer.frame();
        let (mut candidates, mut packed) = (Vec::new(), Vec::new());
        // Every 4 × 4 block of the image, as render_tile forms them.
        for by in (0..90).step_by(4) {
            for bx in (0..160).step_by(4) {
                let rays: Vec<_> = (by..(by + 4).min(90))
                    .flat_map(|y| (bx..bx + 4).map(move |x| (x, y)))
                    .map(|(x, y)| frame.ray(x as f32 + 0.5, y as f32 + 0.5))
                    .collect();
                if !tracer.camera_candidates(&rays, 64, &mut candidates) {
                    continue;
                }
                packed.clear();
                tracer.closest_among_each(&rays, &candidates, &mut packed);
                assert_eq!(packed.len(), rays.len());
                for (ray, &hit) in rays.iter().zip(&packed) {
                    let walked = tracer.closest_among(ray, &candidates);
                    let bvh = tracer.closest_hit(ray, 0.0, f32::INFINITY);
                    assert_eq!(hit, walked, "{name}: packet vs walk, {ray:?}");
                    assert_eq!(hit, bvh, "{name}: packet vs BVH, {ray:?}");
                    checked.0 += 1;
                    checked.1 += usize::from(hit.is_some());
                }
            }
        }
    }
    // Hits and misses both, in numbers.
    assert!(
        checked.0 > 50_000 && checked.1 > checked.0 / 4,
        "{checked:?}"
    );
}
