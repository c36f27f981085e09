//! A scene's settings written back in the scene format: every table but the objects, every key
//! written out (no defaults left implicit), numbers in the shortest form that reads back to the
//! same `f32`. One canonical text per set of settings: what a region's sidecar hashes, so parts
//! rendered with different settings never merge.

use super::{Atmosphere, Cull, DepthDistance, Encoding, Interpolation, Scene, ViewerMode};
use crate::camera::Projection;
use glam::Vec3A;
use illum_shading::{Attenuation, FogMode, LightKind, SpecularWeight};
use std::fmt::Write as _;

/// A number as TOML: the shortest decimal that reads back to the same `f32`.
fn num(x: f32) -> String {
    if x.is_nan() {
        "nan".to_owned()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.to_owned()
    } else {
        format!("{x:?}")
    }
}

fn vec3(v: Vec3A) -> String {
    format!("[{}, {}, {}]", num(v.x), num(v.y), num(v.z))
}

/// A TOML basic string.
fn string(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

impl Scene {
    /// The scene's settings as scene-file text: `[image]`, `[camera]`, `[render]`,
    /// `[shading]`, `[depth_cue]` or `[fog]`, every `[[light]]` and every material as
    /// `[material.NAME]` in the coefficient form (meshes' MTL materials under their
    /// `PATH#NAME`), in that order, with every key given. Not the objects. Equal settings give
    /// equal texts.
    ///
    /// ```
    /// let text = illum::Scene::phong_grid().settings_toml();
    /// assert!(text.starts_with("[image]\nwidth = 960\nheight = 540\n"));
    /// assert!(text.contains("[material.ks0_n0]\nka = [0.1, 0.1, 0.1]\n"));
    /// ```
    #[must_use]
    pub fn settings_toml(&self) -> String {
        let mut t = String::new();
        let i = &self.image;
        let _ = write!(
            t,
            "[image]\nwidth = {}\nheight = {}\nbackground = {}\nencoding = {}\nsamples = {}\n",
            i.width,
            i.height,
            vec3(i.background),
            string(match i.encoding {
                Encoding::Linear => "linear",
                Encoding::Srgb => "srgb",
            }),
            i.samples
        );
        let c = &self.camera;
        let projection = match c.projection {
            Projection::Perspective { fov_y } => {
                format!("projection = \"perspective\"\nfov_y = {}\n", num(fov_y))
            }
            Projection::Orthographic { height } => {
                format!("projection = \"orthographic\"\nheight = {}\n", num(height))
            }
        };
        let _ = write!(
            t,
            "\n[camera]\n{projection}eye = {}\nlook_at = {}\nup = {}\n",
            vec3(c.eye),
            vec3(c.look_at),
            vec3(c.up)
        );
        let _ = write!(
            t,
            "\n[render]\nbackend = {}\ncull = {}\n",
            string(self.backend.keyword()),
            string(match self.cull {
                Cull::None => "none",
                Cull::Back => "back",
            })
        );
        let s = &self.shading;
        let _ = write!(
            t,
            "\n[shading]\nmodel = {}\nambient = {}\nspecular_weight = {}\nviewer = {}\n\
             interpolation = {}\nshadows = {}\nmax_depth = {}\nbailout = {}\nfresnel = {}\ntextures = {}\n\
             texture_filter = {}\n",
            string(s.settings.model.name()),
            vec3(s.settings.ambient),
            string(match s.settings.specular_weight {
                SpecularWeight::Constant => "constant",
                SpecularWeight::Fresnel => "fresnel",
            }),
            string(match s.viewer {
                ViewerMode::Local => "local",
                ViewerMode::Infinite => "infinite",
            }),
            string(match s.interpolation {
                Interpolation::Flat => "flat",
                Interpolation::Gouraud => "gouraud",
                Interpolation::Phong => "phong",
            }),
            s.shadows,
            s.max_depth,
            num(s.bailout),
            s.fresnel,
            string(s.textures.name()),
            string(s.texture_filter.name())
        );
        match &self.atmosphere {
            None => {}
            Some(Atmosphere::DepthCue(cue, distance)) => {
                let _ = write!(
                    t,
                    "\n[depth_cue]\nfront = {}\nback = {}\ns_front = {}\ns_back = {}\ncolor = {}\ndistance = {}\n",
                    num(cue.z_front),
                    num(cue.z_back),
                    num(cue.s_front),
                    num(cue.s_back),
                    vec3(cue.color),
                    string(match distance {
                        DepthDistance::EyePlane => "eye-plane",
                        DepthDistance::Radial => "radial",
                    })
                );
            }
            Some(Atmosphere::Fog(fog)) => {
                let mode = match fog.mode {
                    FogMode::Linear { start, end } => format!(
                        "mode = \"linear\"\nstart = {}\nend = {}\n",
                        num(start),
                        num(end)
                    ),
                    FogMode::Exp { density } => {
                        format!("mode = \"exp\"\ndensity = {}\n", num(density))
                    }
                    FogMode::Exp2 { density } => {
                        format!("mode = \"exp2\"\ndensity = {}\n", num(density))
                    }
                };
                let _ = write!(t, "\n[fog]\n{mode}color = {}\n", vec3(fog.color));
            }
        }
        for l in &self.lights {
            let place = match l.kind {
                LightKind::Point { position } => {
                    format!("kind = \"point\"\nposition = {}\n", vec3(position))
                }
                LightKind::Directional { direction } => {
                    format!("kind = \"directional\"\ndirection = {}\n", vec3(direction))
                }
                LightKind::Spot { position, spot } => format!(
                    "kind = \"spot\"\nposition = {}\ndirection = {}\ncutoff = {}\nexponent = {}\n",
                    vec3(position),
                    vec3(spot.direction),
                    num(spot.cutoff),
                    num(spot.exponent)
                ),
                // OpenGL's cone on a light at infinity (`illum shade` cases; no scene file key
                // makes one): written as the directional light with its cone.
                LightKind::DirectionalSpot { direction, spot } => format!(
                    "kind = \"directional\"\ndirection = {}\ncutoff = {}\nexponent = {}\n",
                    vec3(direction),
                    num(spot.cutoff),
                    num(spot.exponent)
                ),
            };
            let attenuation = match l.attenuation {
                Attenuation::None => "\"none\"".to_owned(),
                Attenuation::Elementary { d0 } => format!("{{ d0 = {} }}", num(d0)),
                Attenuation::Clamped { kc, kl, kq } => {
                    format!("{{ kc = {}, kl = {}, kq = {} }}", num(kc), num(kl), num(kq))
                }
                Attenuation::OpenGl { kc, kl, kq } => format!(
                    "{{ kc = {}, kl = {}, kq = {}, clamp = false }}",
                    num(kc),
                    num(kl),
                    num(kq)
                ),
            };
            // A light at infinity is never attenuated, and takes no `attenuation` key.
            let attenuation = match l.kind {
                LightKind::Point { .. } | LightKind::Spot { .. } => {
                    format!("attenuation = {attenuation}\n")
                }
                _ => String::new(),
            };
            let _ = write!(
                t,
                "\n[[light]]\n{place}diffuse = {}\nspecular = {}\nambient = {}\n{attenuation}",
                vec3(l.diffuse),
                vec3(l.specular),
                vec3(l.ambient)
            );
        }
        for m in &self.materials {
            let x = &m.material;
            let _ = write!(
                t,
                "\n[material.{}]\nka = {}\nkd = {}\nks = {}\nn = {}\ncolor = {}\nspecular_color = {}\n\
                 emission = {}\nkr = {}\nkt = {}\nior = {}\n",
                toml_key(&m.name),
                vec3(x.k_a),
                vec3(x.k_d),
                vec3(x.k_s),
                num(x.n),
                vec3(x.o_d),
                vec3(x.o_s),
                vec3(x.emission),
                vec3(x.k_r),
                vec3(x.k_t),
                num(x.ior)
            );
            if let Some(model) = m.model {
                let _ = writeln!(t, "model = {}", string(model.name()));
            }
            // Each map with every option given: its file as the scene named it (an MTL's, as
            // the MTL's folder joined with its name).
            for (kind, map) in m.maps.iter().flat_map(|maps| maps.iter()) {
                let o = &map.options;
                let channel = match o.channel {
                    Some(c) => format!(", channel = {}", string(c.name())),
                    None => String::new(),
                };
                let space = o.color_space.unwrap_or(kind.default_color_space());
                let _ = writeln!(
                    t,
                    "{} = {{ file = {}, offset = [{}, {}], scale = [{}, {}], clamp = {}, bm = {}{channel}, colorspace = {} }}",
                    kind.key(),
                    string(&map.texture.source),
                    num(o.offset.x),
                    num(o.offset.y),
                    num(o.scale.x),
                    num(o.scale.y),
                    o.clamp,
                    num(o.bump_multiplier),
                    string(space.name())
                );
            }
        }
        t
    }
}

/// A table key: bare if it can be, else quoted.
fn toml_key(name: &str) -> String {
    if !name.is_empty() && name.chars().all(super::overrides::is_bare_key_char) {
        name.to_owned()
    } else {
        string(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The settings read back are the settings written, for every example scene: the scene's
    /// objects with the written settings validate to the same scene (the Fresnel flag and the
    /// meshes' MTL materials aside, which only the objects' files give).
    #[test]
    fn settings_read_back_equal() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let mut checked = 0;
        for entry in std::fs::read_dir(root.join("scenes")).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let scene = Scene::load(&path).unwrap();
            // Textures are named relative to the scene's folder, which the text read back
            // from here does not have.
            if scene
                .materials
                .iter()
                .any(|m| m.name.contains('#') || m.name == "default" || m.maps.is_some())
            {
                continue;
            }
            let text = scene.settings_toml();
            let back = Scene::from_toml("settings.toml", &text)
                .unwrap_or_else(|e| panic!("{}: {e}\n{text}", path.display()));
            assert_eq!(back.image, scene.image, "{}", path.display());
            assert_eq!(back.camera, scene.camera, "{}", path.display());
            assert_eq!(back.shading, scene.shading, "{}", path.display());
            assert_eq!(back.atmosphere, scene.atmosphere, "{}", path.display());
            // Directions are normalised again as they are read: to within an ulp or two.
            assert_eq!(back.lights.len(), scene.lights.len());
            for (b, s) in back.lights.iter().zip(&scene.lights) {
                let dir = |l: &illum_shading::Light| match l.kind {
                    LightKind::Directional { direction } => direction,
                    LightKind::Spot { spot, .. } => spot.direction,
                    _ => Vec3A::ZERO,
                };
                assert!(
                    (dir(b) - dir(s)).abs().max_element() < 1e-6,
                    "{}",
                    path.display()
                );
                assert_eq!(
                    (b.diffuse, b.specular, b.ambient, b.attenuation),
                    (s.diffuse, s.specular, s.ambient, s.attenuation)
                );
            }
            assert_eq!(back.materials, scene.materials, "{}", path.display());
            checked += 1;
        }
        assert!(checked >= 8, "{checked} scenes checked");
    }
}
