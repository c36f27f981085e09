//! Scene text → `Scene::from_toml_with_limits` → a tiny render. Any bytes: never a panic; an
//! accepted scene renders (at most 8 × 8, one sample, depth ≤ 2) without a panic.
#![no_main]

use illum::{render, Limits, Scene};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    // Mesh paths resolve against a folder that does not exist, so the fuzzer cannot reach
    // files of the machine through relative paths.
    let base = std::path::Path::new("/nonexistent-illum-fuzz");
    match Scene::from_toml_with_limits("fuzz.toml", &text, base, &Limits::lab()) {
        Ok(mut scene) => {
            scene.image.width = scene.image.width.min(8);
            scene.image.height = scene.image.height.min(8);
            scene.image.samples = 1;
            scene.shading.max_depth = scene.shading.max_depth.min(2);
            let film = render(&scene);
            assert_eq!(film.pixels.len(), (film.width * film.height) as usize);
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
