//! The scene file as written: every key with its span, nothing checked yet.
//!
//! Tables are plain structs with `deny_unknown_fields`, never serde enums: tagged and untagged
//! enums buffer their input, which loses the spans that errors point with.

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;
use toml::Spanned;

/// A value with the byte range it came from.
pub type S<T> = Spanned<T>;

/// The whole file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    pub image: Option<S<RawImage>>,
    pub camera: Option<S<RawCamera>>,
    pub render: Option<S<RawRender>>,
    pub shading: Option<S<RawShading>>,
    pub depth_cue: Option<S<RawDepthCue>>,
    pub fog: Option<S<RawFog>>,
    #[serde(default)]
    pub light: Vec<S<RawLight>>,
    #[serde(default)]
    pub material: BTreeMap<String, S<RawMaterial>>,
    #[serde(default)]
    pub object: Vec<S<RawObject>>,
    pub grading: Option<S<RawGrading>>,
}

/// `[grading]`: the points of each part in `illum grade --gradescope`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGrading {
    pub camera: Option<S<f32>>,
    pub ambient: Option<S<f32>>,
    pub diffuse: Option<S<f32>>,
    pub specular: Option<S<f32>>,
    pub attenuation: Option<S<f32>>,
    pub depth_cue: Option<S<f32>>,
    pub shadows: Option<S<f32>>,
    pub encoding: Option<S<f32>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawImage {
    pub width: Option<S<i64>>,
    pub height: Option<S<i64>>,
    pub background: Option<S<Color>>,
    pub encoding: Option<S<String>>,
    pub samples: Option<S<i64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCamera {
    pub projection: Option<S<String>>,
    pub eye: Option<S<[f32; 3]>>,
    pub look_at: Option<S<[f32; 3]>>,
    pub up: Option<S<[f32; 3]>>,
    pub fov_y: Option<S<f32>>,
    pub height: Option<S<f32>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawRender {
    pub backend: Option<S<String>>,
    pub cull: Option<S<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawShading {
    pub model: Option<S<String>>,
    pub specular_weight: Option<S<String>>,
    pub viewer: Option<S<String>>,
    pub interpolation: Option<S<String>>,
    pub ambient: Option<S<Color>>,
    pub shadows: Option<S<bool>>,
    pub max_depth: Option<S<i64>>,
    pub bailout: Option<S<f32>>,
    pub fresnel: Option<S<bool>>,
    pub textures: Option<S<String>>,
    pub texture_filter: Option<S<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDepthCue {
    pub front: Option<S<f32>>,
    pub back: Option<S<f32>>,
    pub s_front: Option<S<f32>>,
    pub s_back: Option<S<f32>>,
    pub color: Option<S<Color>>,
    pub distance: Option<S<String>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFog {
    pub mode: Option<S<String>>,
    pub start: Option<S<f32>>,
    pub end: Option<S<f32>>,
    pub density: Option<S<f32>>,
    pub color: Option<S<Color>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLight {
    pub kind: Option<S<String>>,
    pub position: Option<S<[f32; 3]>>,
    pub direction: Option<S<[f32; 3]>>,
    pub intensity: Option<S<Color>>,
    pub diffuse: Option<S<Color>>,
    pub specular: Option<S<Color>>,
    pub ambient: Option<S<Color>>,
    pub attenuation: Option<S<RawAttenuation>>,
    pub cutoff: Option<S<f32>>,
    pub exponent: Option<S<f32>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    pub ka: Option<S<Color>>,
    pub kd: Option<S<Color>>,
    pub ks: Option<S<Color>>,
    pub n: Option<S<f32>>,
    pub color: Option<S<Color>>,
    pub specular_color: Option<S<Color>>,
    #[serde(rename = "Ka")]
    pub ka_color: Option<S<Color>>,
    #[serde(rename = "Kd")]
    pub kd_color: Option<S<Color>>,
    #[serde(rename = "Ks")]
    pub ks_color: Option<S<Color>>,
    #[serde(rename = "Ns")]
    pub ns: Option<S<f32>>,
    pub emission: Option<S<Color>>,
    pub kr: Option<S<Color>>,
    pub kt: Option<S<Color>>,
    pub ior: Option<S<f32>>,
    pub model: Option<S<String>>,
    // Texture maps: a file name, or a table `{ file, offset, scale, clamp, bm, channel,
    // colorspace }` (checked in validate.rs, which keeps the key's span for errors).
    pub map_ka: Option<S<toml::Value>>,
    pub map_kd: Option<S<toml::Value>>,
    pub map_ks: Option<S<toml::Value>>,
    pub map_ns: Option<S<toml::Value>>,
    pub map_d: Option<S<toml::Value>>,
    pub map_ke: Option<S<toml::Value>>,
    pub bump: Option<S<toml::Value>>,
    pub norm: Option<S<toml::Value>>,
}

impl RawMaterial {
    /// The map keys given, with their kinds.
    pub fn maps(&self) -> impl Iterator<Item = (crate::texture::MapKind, &S<toml::Value>)> {
        use crate::texture::MapKind as K;
        [
            (K::Ka, &self.map_ka),
            (K::Kd, &self.map_kd),
            (K::Ks, &self.map_ks),
            (K::Ns, &self.map_ns),
            (K::D, &self.map_d),
            (K::Ke, &self.map_ke),
            (K::Bump, &self.bump),
            (K::Norm, &self.norm),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.as_ref().map(|v| (k, v)))
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObject {
    pub kind: Option<S<String>>,
    pub center: Option<S<[f32; 3]>>,
    pub radius: Option<S<f32>>,
    pub point: Option<S<[f32; 3]>>,
    pub normal: Option<S<[f32; 3]>>,
    pub path: Option<S<String>>,
    pub obj: Option<S<String>>,
    pub material: Option<S<String>>,
    pub transform: Option<S<RawTransform>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawTransform {
    pub translate: Option<S<[f32; 3]>>,
    pub rotate: Option<S<[f32; 3]>>,
    pub scale: Option<S<Color>>,
}

/// A colour: three numbers, or one number meaning a grey.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Color(pub [f32; 3]);

impl<'de> Deserialize<'de> for Color {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Color, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Color;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of three numbers [r, g, b]")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Color, E> {
                Ok(Color([x as f32; 3]))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Color, E> {
                Ok(Color([x as f32; 3]))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Color, E> {
                Ok(Color([x as f32; 3]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Color, A::Error> {
                let mut c = [0.0f32; 3];
                for (i, slot) in c.iter_mut().enumerate() {
                    *slot = seq
                        .next_element::<f32>()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                if seq.next_element::<f32>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Color(c))
            }
        }
        d.deserialize_any(V)
    }
}

/// A light's attenuation: `"none"` or a table `{ d0 }` / `{ kc, kl, kq, clamp }`.
#[derive(Debug, Clone, PartialEq)]
pub enum RawAttenuation {
    Name(String),
    Table(RawAttenuationTable),
}

#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAttenuationTable {
    pub d0: Option<f32>,
    pub kc: Option<f32>,
    pub kl: Option<f32>,
    pub kq: Option<f32>,
    pub clamp: Option<bool>,
}

impl<'de> Deserialize<'de> for RawAttenuation {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<RawAttenuation, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = RawAttenuation;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(r#""none", { d0 = … } or { kc = …, kl = …, kq = … }"#)
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<RawAttenuation, E> {
                Ok(RawAttenuation::Name(s.to_owned()))
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<RawAttenuation, A::Error> {
                RawAttenuationTable::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(RawAttenuation::Table)
            }
        }
        d.deserialize_any(V)
    }
}
