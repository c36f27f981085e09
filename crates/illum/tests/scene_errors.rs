//! Bad scene input: each error names file:line:column and says what was expected.

use illum::{Scene, SceneError};

/// Parse `text` and return the error's one-line message, which must start with `file:line:col`.
fn error(text: &str) -> String {
    match Scene::from_toml("bad.toml", text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn location(text: &str) -> (usize, usize) {
    match Scene::from_toml("bad.toml", text) {
        Err(SceneError::Invalid(e)) => (e.location.line, e.location.column),
        other => panic!("expected a located error, got {other:?}"),
    }
}

#[test]
fn toml_syntax_error() {
    let text = "[image]\nwidth = 512\nheight = = 3\n";
    let e = error(text);
    assert!(e.starts_with("bad.toml:3:"), "{e}");
    assert_eq!(location(text).0, 3);
}

#[test]
fn unknown_key_is_an_error_naming_the_key() {
    let text = "[image]\nwidth = 512\nhieght = 3\n";
    let e = error(text);
    assert!(e.starts_with("bad.toml:3:1: unknown key `hieght`"), "{e}");
    // serde's list of valid keys comes along
    assert!(e.contains("height"), "{e}");
}

#[test]
fn unknown_table_is_an_error() {
    let e = error("[camra]\neye = [0, 0, 1]\n");
    assert!(e.starts_with("bad.toml:1:"), "{e}");
    assert!(e.contains("camra"), "{e}");
}

#[test]
fn wrong_type() {
    let text = "[image]\nwidth = \"wide\"\n";
    let e = error(text);
    assert!(e.starts_with("bad.toml:2:9"), "{e}");
    assert!(e.contains("expected an integer"), "{e}");
}

#[test]
fn negative_radius() {
    let text = "[[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1\n";
    let e = error(text);
    assert!(
        e.starts_with("bad.toml:4:10: `object[0].radius` is -1"),
        "{e}"
    );
    assert!(e.contains("expected a number > 0"), "{e}");
}

#[test]
fn zero_radius_is_degenerate() {
    let e = error("[[object]]\nkind = \"sphere\"\ncenter = [0, 0, 0]\nradius = 0\n");
    assert!(e.contains("`object[0].radius` is 0"), "{e}");
}

#[test]
fn negative_exponent() {
    let text = "[material.m]\nka = 0.1\nn = -3\n";
    let e = error(text);
    assert!(e.starts_with("bad.toml:3:5: `material.m.n` is -3"), "{e}");
    assert!(e.contains("≥ 0"), "{e}");
}

#[test]
fn nan_is_rejected() {
    let text = "[[light]]\nkind = \"point\"\nposition = [0, nan, 0]\n";
    let e = error(text);
    assert!(e.starts_with("bad.toml:3:12: `light[0].position`"), "{e}");
    assert!(e.contains("finite"), "{e}");
    let e = error("[material.m]\nkd = nan\n");
    assert!(e.starts_with("bad.toml:2:6: `material.m.kd`"), "{e}");
    let e = error("[camera]\nfov_y = inf\n");
    assert!(e.starts_with("bad.toml:2:9: `camera.fov_y` is inf"), "{e}");
}

#[test]
fn unknown_choice_lists_the_valid_ones() {
    let e = error("[shading]\nmodel = \"fong\"\n");
    assert!(
        e.starts_with("bad.toml:2:9: `shading.model` is \"fong\""),
        "{e}"
    );
    assert!(
        e.contains("\"phong\"") && e.contains("\"blinn-phong\""),
        "{e}"
    );
}

#[test]
fn missing_material_names_the_defined_ones() {
    let e = error("[material.white]\nkd = 0.5\n[[object]]\nkind = \"sphere\"\ncenter = [0,0,0]\nradius = 1\nmaterial = \"whit\"\n");
    assert!(e.starts_with("bad.toml:7:12:"), "{e}");
    assert!(e.contains("(defined: white)"), "{e}");
}

#[test]
fn mixed_material_forms() {
    let e = error("[material.m]\nkd = 0.5\nKd = [0.5, 0.5, 0.5]\n");
    assert!(e.starts_with("bad.toml:3:6:"), "{e}");
    assert!(e.contains("mixes"), "{e}");
}

#[test]
fn keys_that_do_not_apply() {
    let e = error("[[object]]\nkind = \"plane\"\npoint = [0,0,0]\nnormal = [0,1,0]\nradius = 2\n");
    assert!(
        e.contains("`object[0].radius` does not apply to a plane"),
        "{e}"
    );
    let e = error(
        "[[light]]\nkind = \"directional\"\ndirection = [0,-1,0]\nattenuation = { d0 = 1 }\n",
    );
    assert!(e.contains("never attenuated"), "{e}");
}

#[test]
fn zero_normal_and_camera_degenerate() {
    let e = error("[[object]]\nkind = \"plane\"\npoint = [0,0,0]\nnormal = [0,0,0]\n");
    assert!(e.contains("non-zero"), "{e}");
    let e = error("[camera]\neye = [1, 2, 3]\nlook_at = [1, 2, 3]\n");
    assert!(e.contains("equals `camera.eye`"), "{e}");
    let e = error("[camera]\neye = [0, 5, 0]\nlook_at = [0, 0, 0]\n");
    assert!(e.contains("parallel"), "{e}");
}

#[test]
fn attenuation_forms() {
    let e = error("[[light]]\nkind = \"point\"\nposition = [0,0,0]\nattenuation = { kc = -1 }\n");
    assert!(e.contains("`light[0].attenuation.kc` is -1"), "{e}");
    let e = error(
        "[[light]]\nkind = \"point\"\nposition = [0,0,0]\nattenuation = { d0 = 1, kq = 1 }\n",
    );
    assert!(e.contains("mixes"), "{e}");
    let e = error("[[light]]\nkind = \"point\"\nposition = [0,0,0]\nattenuation = { kd = 1 }\n");
    assert!(e.contains("unknown key `kd`"), "{e}");
    let e = error("[[light]]\nkind = \"point\"\nposition = [0,0,0]\nattenuation = \"quadratic\"\n");
    assert!(e.contains("expected \"none\""), "{e}");
}

#[test]
fn spot_cutoff_range() {
    let e = error(
        "[[light]]\nkind = \"spot\"\nposition = [0,0,0]\ndirection = [0,0,-1]\ncutoff = 120\n",
    );
    assert!(e.starts_with("bad.toml:5:10:"), "{e}");
    assert!(e.contains("[0, 90], or 180"), "{e}");
}

#[test]
fn depth_cue_planes_in_order() {
    let e = error("[depth_cue]\nfront = 40\nback = 10\n");
    assert!(e.starts_with("bad.toml:3:8:"), "{e}");
    let e = error("[depth_cue]\nfront = 1\nback = 2\n[fog]\nmode = \"exp\"\n");
    assert!(e.contains("not both"), "{e}");
}

#[test]
fn columns_count_characters_not_bytes() {
    // "# é\n" then a bad value: the column is counted in characters.
    let text = "[material.m] # é\nkd = \"x\"\n";
    assert_eq!(location(text), (2, 6));
    let text = "[material.m]\n# ééé\nks = -1 # ééé\n";
    assert_eq!(location(text), (3, 6));
}

#[test]
fn missing_file_names_the_path() {
    let e = Scene::load(std::path::Path::new("/no/such/scene.toml")).unwrap_err();
    assert!(matches!(e, SceneError::Io { .. }));
    assert!(
        e.to_string()
            .starts_with("/no/such/scene.toml: cannot read"),
        "{e}"
    );
}

#[test]
fn defaults_follow_scene_md() {
    let s = Scene::from_toml("empty.toml", "").unwrap();
    assert_eq!(
        (s.image.width, s.image.height, s.image.samples),
        (512, 512, 1)
    );
    assert_eq!(s.shading.settings.model, illum_shading::Model::Phong);
    assert_eq!(s.shading.settings.ambient, glam::Vec3A::ONE);
    assert!(!s.shading.shadows);
    assert_eq!(s.shading.max_depth, 5);
    assert_eq!(s.camera.eye, glam::Vec3A::new(0.0, 0.0, 5.0));
    assert!(s.lights.is_empty() && s.objects.is_empty());
    // A light with only kind and position: intensity 1, ambient 0, no attenuation.
    let s = Scene::from_toml(
        "l.toml",
        "[[light]]\nkind = \"point\"\nposition = [1, 2, 3]\n",
    )
    .unwrap();
    let l = s.lights[0];
    assert_eq!(
        (l.diffuse, l.specular, l.ambient),
        (glam::Vec3A::ONE, glam::Vec3A::ONE, glam::Vec3A::ZERO)
    );
    assert_eq!(l.attenuation, illum_shading::Attenuation::None);
    // An object without a material gets OpenGL's default material.
    let s = Scene::from_toml(
        "o.toml",
        "[[object]]\nkind = \"sphere\"\ncenter = [0,0,0]\nradius = 1\n",
    )
    .unwrap();
    let m = s.material_of(&s.objects[0]);
    assert_eq!((m.k_a.x, m.k_d.x, m.k_s.x, m.n), (0.2, 0.8, 0.0, 0.0));
}

#[test]
fn colour_form_equals_coefficient_form() {
    // Ka = ka·color, Kd = kd·color, Ks = ks·specular_color (docs/scene-format.md)
    let a = Scene::from_toml("a.toml", "[material.m]\nka = 0.1\nkd = 0.5\nks = 0.4\nn = 9\ncolor = [1, 0.5, 0.25]\nspecular_color = [0.5, 1, 1]\n").unwrap();
    let b = Scene::from_toml("b.toml", "[material.m]\nKa = [0.1, 0.05, 0.025]\nKd = [0.5, 0.25, 0.125]\nKs = [0.2, 0.4, 0.4]\nNs = 9\n").unwrap();
    let (ma, mb) = (a.materials[0].material, b.materials[0].material);
    assert_eq!(ma.k_a * ma.o_d, mb.k_a * mb.o_d);
    assert_eq!(ma.k_d * ma.o_d, mb.k_d * mb.o_d);
    assert!((ma.k_s * ma.o_s - mb.k_s * mb.o_s).abs().max_element() < 1e-7);
    assert_eq!(ma.n, mb.n);
}

#[test]
fn readme_scene_example_is_valid() {
    let readme = include_str!("../../../README.md");
    let start = readme.find("```toml\n").expect("README has a TOML example") + 8;
    let end = start + readme[start..].find("```").unwrap();
    let s = Scene::from_toml("README.md", &readme[start..end]).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.objects.len(), 1);
}
