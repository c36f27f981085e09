//! A lab request body → `illum_lab::request::apply_to_phong_grid`: the JSON parser, the shape
//! checks, the overrides on the scene text and the validator within the lab's limits. Any
//! bytes: never a panic; a refusal is a 400 or 413 with a message; an accepted request stays
//! within `Limits::lab()` (image side, samples, depth, lights), which bound the work it makes.
#![no_main]

use illum::Limits;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    match illum_lab::request::apply_to_phong_grid(data) {
        Ok(scene) => {
            let lab = Limits::lab();
            assert!(scene.image.width <= lab.max_image_side);
            assert!(scene.image.height <= lab.max_image_side);
            assert!(scene.image.samples <= lab.max_samples);
            assert!(scene.shading.max_depth <= lab.max_depth);
            assert!(scene.lights.len() <= lab.max_lights);
        }
        Err(r) => {
            assert!(matches!(r.status.as_u16(), 400 | 413), "{}", r.status);
            assert!(!r.message.is_empty());
        }
    }
});
