//! MTL text → `parse_mtl`, then every material through `mtl_material`. Never a panic; an error
//! always has a message.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match illum::mesh::mtl::parse_mtl("fuzz.mtl", &text) {
        Ok(materials) => {
            for m in &materials {
                let s = illum::mesh::mtl_material(m);
                let _ = s.material.k_d;
            }
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
});
