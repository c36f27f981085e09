//! "Explain this pixel": what a pixel sees and the lecture's equation with every number filled
//! in, from the render's own computation: the pixel's samples go through the one pixel path
//! ([`Integrator::shade_samples_recorded`]) with the kernel's recorder on, so every number is
//! the one that made the pixel, and the bytes are the render's.

use crate::film::encode_channel;
use crate::geometry::{Ray, Shape};
use crate::integrator::{mean, Integrator, Sample, Scratch};
use crate::scene::{Atmosphere, Scene};
use illum_shading::{Attenuation, LightKind, Model, Vec3A};
use serde::Serialize;
use std::fmt::Write as _;

/// Everything about one pixel: its samples explained, and the value and bytes the render writes.
#[derive(Clone, Debug, Serialize)]
pub struct Explanation {
    /// Column and row.
    pub pixel: [u32; 2],
    /// The samples whose mean is the pixel (one, through the centre, unless `image.samples > 1`).
    pub samples: Vec<SampleExplanation>,
    /// The pixel's linear colour: the mean of the samples' colours.
    pub color: [f32; 3],
    /// The 8-bit values written: `round(255 · clamp(I, 0, 1))` (after the sRGB curve with `srgb`).
    pub bytes: [u8; 3],
    /// `linear` or `srgb`.
    pub encoding: &'static str,
}

/// One camera sample.
#[derive(Clone, Debug, Serialize)]
pub struct SampleExplanation {
    /// Image position in pixels.
    pub position: [f32; 2],
    /// Ray origin.
    pub origin: [f32; 3],
    /// Unit ray direction.
    pub direction: [f32; 3],
    /// What the ray hit; `None`: the background.
    pub hit: Option<HitExplanation>,
    /// The terms of the equation at the hit.
    pub terms: Option<Terms>,
    /// `k_r I_reflected`.
    pub reflected: [f32; 3],
    /// `k_t I_transmitted`.
    pub transmitted: [f32; 3],
    /// `I`: the lit colour plus the ray-traced terms, before the atmosphere.
    pub before_atmosphere: [f32; 3],
    /// The atmosphere: `none`, `depth cue` or `fog`.
    pub atmosphere: &'static str,
    /// The distance the atmosphere uses (eye-plane or radial).
    pub depth: f32,
    /// `s0` (depth cue) or `f` (fog); 1 without either.
    pub s0: f32,
    /// `I_dc` or the fog colour.
    pub atmosphere_color: [f32; 3],
    /// The sample's final colour: `s0·I + (1 − s0)·I_dc`.
    pub color: [f32; 3],
    /// The texture look-ups at the hit, if its material has maps that apply.
    pub texture: Option<TextureExplanation>,
}

/// What the maps read at a sample's hit.
#[derive(Clone, Debug, Serialize)]
pub struct TextureExplanation {
    /// The surface's (u, v).
    pub uv: [f32; 2],
    /// The footprint: the ray cone's width at the hit over |cos θ|, world units.
    pub footprint: f32,
    /// Each map read.
    pub maps: Vec<MapExplanation>,
}

/// One map's look-up: its level of detail, the texels read and what the filtered value fed.
#[derive(Clone, Debug, Serialize)]
pub struct MapExplanation {
    /// The map's key (`map_kd`, `bump`, ...).
    pub map: &'static str,
    /// The file.
    pub file: String,
    /// The term it feeds (`O_d`, `N (normal map)`, ...).
    pub feeds: &'static str,
    /// λ, the level of detail (≤ 0: magnified).
    pub lod: f32,
    /// The filtered value, linear RGBA.
    pub value: [f32; 4],
    /// The texels: level, column, row, weight, linear RGBA.
    pub texels: Vec<TexelExplanation>,
}

/// One texel read.
#[derive(Clone, Debug, Serialize)]
pub struct TexelExplanation {
    /// Mip level.
    pub level: u32,
    /// Column.
    pub x: u32,
    /// Row from the top.
    pub y: u32,
    /// Weight in the filtered value.
    pub weight: f32,
    /// Linear RGBA, decoded.
    pub value: [f32; 4],
}

/// What a ray hit.
#[derive(Clone, Debug, Serialize)]
pub struct HitExplanation {
    /// Index into the scene's objects.
    pub object: usize,
    /// `sphere`, `plane` or `mesh`.
    pub kind: &'static str,
    /// The triangle, for meshes.
    pub triangle: Option<u32>,
    /// The material's name.
    pub material: String,
    /// Ray parameter (the distance along the ray).
    pub t: f32,
    /// The point `P` (for flat shading: the face's centroid, where it is evaluated).
    pub point: [f32; 3],
    /// The shading normal `N`, on the side facing the ray.
    pub normal: [f32; 3],
    /// The shape's geometric normal (outward).
    pub geometric_normal: [f32; 3],
    /// `V`.
    pub view: [f32; 3],
}

/// The material's numbers and the equation's terms at one point.
#[derive(Clone, Debug, Serialize)]
pub struct Terms {
    /// The model evaluated.
    pub model: &'static str,
    /// How mesh shading was spread (`phong`, `flat`, `gouraud`; `phong` for other shapes).
    pub interpolation: &'static str,
    /// `k_a`, `k_d`, `k_s` per channel.
    pub k_a: [f32; 3],
    /// `k_d`.
    pub k_d: [f32; 3],
    /// `k_s` (the lecture's constant; a Fresnel `W(θ)` shows per light).
    pub k_s: [f32; 3],
    /// `O_d`.
    pub o_d: [f32; 3],
    /// `O_s`.
    pub o_s: [f32; 3],
    /// `n`.
    pub n: f32,
    /// `E`.
    pub emission: [f32; 3],
    /// `I_a`.
    pub i_a: [f32; 3],
    /// `k_a I_a O_d`.
    pub global_ambient: [f32; 3],
    /// Each light's numbers (empty for Gouraud, which evaluates at the vertices).
    pub lights: Vec<LightExplanation>,
    /// The sum of the ambient terms (global and lights').
    pub ambient: [f32; 3],
    /// The sum of the diffuse terms.
    pub diffuse: [f32; 3],
    /// The sum of the specular terms.
    pub specular: [f32; 3],
    /// `E + ambient + diffuse + specular`, as the kernel summed it (the terms above add up to
    /// it to within their rounding).
    pub local: [f32; 3],
    /// After the `gl` per-vertex clamp (equal to `local` otherwise).
    pub lit: [f32; 3],
}

/// One light's numbers at the point.
#[derive(Clone, Debug, Serialize)]
pub struct LightExplanation {
    /// Index in the scene's lights.
    pub index: usize,
    /// `point`, `directional` or `spot`.
    pub kind: &'static str,
    /// The attenuation form, as in the scene file.
    pub attenuation: String,
    /// `L`.
    pub l: [f32; 3],
    /// `d` (infinite for a directional light).
    pub distance: f32,
    /// `f_att`.
    pub f_att: f32,
    /// The spot factor.
    pub spot: f32,
    /// `N·L`.
    pub n_dot_l: f32,
    /// `R` or `H`.
    pub mirror_name: &'static str,
    /// Its value.
    pub mirror: [f32; 3],
    /// `R·V` or `N·H`.
    pub cos_spec: f32,
    /// `max(·, 0)^n`, 0 where `N·L ≤ 0`.
    pub spec: f32,
    /// `k_s` or `W(θ)`.
    pub specular_weight: [f32; 3],
    /// The shadow ray's verdict: 1 lit, 0 blocked, between: through transparent surfaces;
    /// `None` when no shadow ray was needed.
    pub visibility: Option<f32>,
    /// `I_p` for the diffuse term.
    pub i_p_diffuse: [f32; 3],
    /// `I_p` for the specular term.
    pub i_p_specular: [f32; 3],
    /// `f_att · spot · k_a I_a,l O_d`.
    pub ambient: [f32; 3],
    /// `f_att · spot · vis · I_p k_d O_d max(N·L, 0)`.
    pub diffuse: [f32; 3],
    /// `f_att · spot · vis · I_p k_s O_s S`.
    pub specular: [f32; 3],
}

fn a(v: Vec3A) -> [f32; 3] {
    v.to_array()
}

/// Explain pixel (`x`, `y`) of `scene`.
///
/// ```
/// let scene = illum::Scene::phong_grid();
/// let e = illum::explain::explain(&scene, 480, 270);
/// assert_eq!(e.bytes, [124, 124, 124]);
/// let l = &e.samples[0].terms.as_ref().unwrap().lights[0];
/// assert!((l.n_dot_l - 0.80322).abs() < 1e-4 && (l.cos_spec - 0.79694).abs() < 1e-4);
/// ```
///
/// # Panics
/// If the pixel is outside the image.
#[must_use]
pub fn explain(scene: &Scene, x: u32, y: u32) -> Explanation {
    explain_with(&Integrator::new(scene), x, y)
}

/// [`explain`] with an integrator already made for the scene (to explain many pixels).
///
/// # Panics
/// If the pixel is outside the image.
#[must_use]
pub fn explain_with(integrator: &Integrator, x: u32, y: u32) -> Explanation {
    let scene = integrator.scene();
    assert!(
        x < scene.image.width && y < scene.image.height,
        "pixel ({x}, {y}) is outside the image"
    );
    let positions: Vec<(f32, f32)> = integrator.sample_positions(x, y).collect();
    let rays: Vec<Ray> = positions
        .iter()
        .map(|&(sx, sy)| integrator.frame().ray(sx, sy))
        .collect();
    let hits: Vec<_> = rays.iter().map(|r| integrator.camera_hit(r)).collect();
    let mut colors = vec![Vec3A::ZERO; rays.len()];
    let recorded =
        integrator.shade_samples_recorded(&rays, &hits, &mut colors, &mut Scratch::default());
    let mean = mean(&colors);
    let samples = positions
        .iter()
        .zip(&recorded)
        .map(|(&(sx, sy), s)| explain_sample(scene, integrator, sx, sy, s))
        .collect();
    let encoding = scene.image.encoding;
    Explanation {
        pixel: [x, y],
        samples,
        color: a(mean),
        bytes: mean.to_array().map(|c| encode_channel(c, encoding)),
        encoding: match encoding {
            crate::Encoding::Linear => "linear",
            crate::Encoding::Srgb => "srgb",
        },
    }
}

fn explain_sample(
    scene: &Scene,
    integrator: &Integrator,
    sx: f32,
    sy: f32,
    s: &Sample,
) -> SampleExplanation {
    let (hit, terms) = match (s.hit, s.point) {
        (Some(hit), Some(point)) => {
            let object = &scene.objects[hit.object];
            let index = integrator.tracer.material_index(&hit);
            let named = &scene.materials[index];
            // The material as shaded: its maps applied at this point.
            let m = s.material.as_ref().unwrap_or(&named.material);
            let settings = scene.settings_for(index);
            let kind = match object.shape {
                Shape::Sphere(_) => "sphere",
                Shape::Plane(_) => "plane",
                Shape::Mesh(_) => "mesh",
            };
            let mesh = matches!(object.shape, Shape::Mesh(_));
            let interpolation = if mesh {
                match scene.shading.interpolation {
                    crate::scene::Interpolation::Flat => "flat",
                    crate::scene::Interpolation::Gouraud => "gouraud",
                    crate::scene::Interpolation::Phong => "phong",
                }
            } else {
                "phong"
            };
            let mirror_name = match settings.model {
                Model::Phong => "R",
                Model::BlinnPhong | Model::Gl => "H",
                Model::Ambient | Model::Lambert => "-",
            };
            let lights = s
                .lights
                .iter()
                .map(|t| {
                    let light = &scene.lights[t.index];
                    LightExplanation {
                        index: t.index,
                        kind: match light.kind {
                            LightKind::Point { .. } => "point",
                            LightKind::Directional { .. } => "directional",
                            LightKind::Spot { .. } => "spot",
                            LightKind::DirectionalSpot { .. } => "directional spot",
                        },
                        attenuation: match light.attenuation {
                            Attenuation::None => "none".into(),
                            Attenuation::Elementary { d0 } => format!("1/(d + d0), d0 = {d0}"),
                            Attenuation::Clamped { kc, kl, kq } => {
                                format!("min(1, 1/(kc + kl·d + kq·d²)), kc = {kc}, kl = {kl}, kq = {kq}")
                            }
                            Attenuation::OpenGl { kc, kl, kq } => {
                                format!("1/(kc + kl·d + kq·d²), kc = {kc}, kl = {kl}, kq = {kq}")
                            }
                        },
                        l: a(t.sample.l),
                        distance: t.sample.distance,
                        f_att: t.sample.f_att,
                        spot: t.sample.spot,
                        n_dot_l: t.n_dot_l,
                        mirror_name,
                        mirror: a(t.mirror),
                        cos_spec: t.cos_spec,
                        spec: t.spec,
                        specular_weight: a(t.specular_weight),
                        visibility: t.visibility,
                        i_p_diffuse: a(light.diffuse),
                        i_p_specular: a(light.specular),
                        ambient: a(t.ambient),
                        diffuse: a(t.diffuse),
                        specular: a(t.specular),
                    }
                })
                .collect();
            let hit_info = HitExplanation {
                object: hit.object,
                kind,
                triangle: mesh.then_some(hit.shape.triangle),
                material: named.name.clone(),
                t: hit.t,
                point: a(point.p),
                normal: a(point.n),
                geometric_normal: a(s.normal),
                view: a(point.v),
            };
            let terms = Terms {
                model: settings.model.name(),
                interpolation,
                k_a: a(m.k_a),
                k_d: a(m.k_d),
                k_s: a(m.k_s),
                o_d: a(m.o_d),
                o_s: a(m.o_s),
                n: m.n,
                emission: a(s.shade.emission),
                i_a: a(settings.ambient),
                global_ambient: a(m.k_a * settings.ambient * m.o_d),
                lights,
                ambient: a(s.shade.ambient),
                diffuse: a(s.shade.diffuse),
                specular: a(s.shade.specular),
                local: a(s.local),
                lit: a(s.lit),
            };
            (Some(hit_info), Some(terms))
        }
        _ => (None, None),
    };
    let (atmosphere, atmosphere_color) = match &scene.atmosphere {
        None => ("none", Vec3A::ZERO),
        Some(Atmosphere::DepthCue(c, _)) => ("depth cue", c.color),
        Some(Atmosphere::Fog(f)) => ("fog", f.color),
    };
    SampleExplanation {
        position: [sx, sy],
        origin: a(s.ray.origin),
        direction: a(s.ray.dir),
        hit,
        terms,
        reflected: a(s.reflected),
        transmitted: a(s.transmitted),
        before_atmosphere: a(s.lit + s.reflected + s.transmitted),
        atmosphere: if s.hit.is_some() {
            atmosphere
        } else {
            "none (background)"
        },
        depth: s.depth,
        s0: s.s0,
        atmosphere_color: a(atmosphere_color),
        color: a(s.color),
        texture: s.texture.as_ref().map(|t| TextureExplanation {
            uv: t.uv.to_array(),
            footprint: t.footprint,
            maps: t
                .maps
                .iter()
                .map(|l| MapExplanation {
                    map: l.kind.key(),
                    file: l.source.clone(),
                    feeds: l.kind.feeds(),
                    lod: l.lod,
                    value: l.value.to_array(),
                    texels: l
                        .fetches
                        .iter()
                        .map(|f| TexelExplanation {
                            level: f.level,
                            x: f.x,
                            y: f.y,
                            weight: f.weight,
                            value: f.value.to_array(),
                        })
                        .collect(),
                })
                .collect(),
        }),
    }
}

/// A number or a colour, briefly: one value when the three channels agree.
fn c(v: [f32; 3]) -> String {
    if v[0] == v[1] && v[1] == v[2] {
        g(v[0])
    } else {
        format!("({}, {}, {})", g(v[0]), g(v[1]), g(v[2]))
    }
}

fn c4(v: [f32; 4]) -> String {
    format!("({}, {}, {}, {})", g(v[0]), g(v[1]), g(v[2]), g(v[3]))
}

fn g(x: f32) -> String {
    if x.is_infinite() {
        return if x > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    let s = format!("{x:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_owned()
    }
}

fn v3(v: [f32; 3]) -> String {
    format!("({}, {}, {})", g(v[0]), g(v[1]), g(v[2]))
}

impl Explanation {
    /// The explanation as text for a person: the lecture's equation with every number.
    #[must_use]
    pub fn to_text(&self) -> String {
        let mut o = String::new();
        let [x, y] = self.pixel;
        let _ = writeln!(
            o,
            "pixel ({x}, {y}): {} sample(s), box filter",
            self.samples.len()
        );
        for (i, s) in self.samples.iter().enumerate() {
            let _ = writeln!(o);
            if self.samples.len() > 1 {
                let _ = writeln!(o, "── sample {i} ──");
            }
            s.write_text(&mut o);
        }
        let _ = writeln!(o);
        if self.samples.len() > 1 {
            let _ = writeln!(o, "pixel = mean of the samples = {}", c(self.color));
        }
        let _ = writeln!(
            o,
            "byte = round(255 · clamp(I, 0, 1)){} = {:?}",
            if self.encoding == "srgb" {
                " after the sRGB curve"
            } else {
                ""
            },
            self.bytes
        );
        o
    }
}

impl SampleExplanation {
    fn write_text(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "ray from {} along {}  (image position {}, {})",
            v3(self.origin),
            v3(self.direction),
            g(self.position[0]),
            g(self.position[1])
        );
        let (Some(h), Some(t)) = (&self.hit, &self.terms) else {
            let _ = writeln!(o, "hits nothing: the background, I = {}", c(self.color));
            return;
        };
        let tri = h
            .triangle
            .map_or(String::new(), |t| format!(", triangle {t}"));
        let _ = writeln!(
            o,
            "hits object {} ({}{tri}), material \"{}\", at t = {}",
            h.object,
            h.kind,
            h.material,
            g(h.t)
        );
        let _ = writeln!(
            o,
            "  P = {}   N = {}   V = {}",
            v3(h.point),
            v3(h.normal),
            v3(h.view)
        );
        if let Some(tx) = &self.texture {
            let _ = writeln!(
                o,
                "  texture: uv = ({}, {}), footprint = {} (the ray cone's width / |cos θ|)",
                g(tx.uv[0]),
                g(tx.uv[1]),
                g(tx.footprint)
            );
            for m in &tx.maps {
                let lod = if m.lod <= 0.0 {
                    format!("λ = {} (magnified: the full-size level)", g(m.lod))
                } else {
                    format!("λ = {}", g(m.lod))
                };
                let _ = writeln!(
                    o,
                    "    {} {} → {}: {lod}, filtered = {}",
                    m.map,
                    m.file,
                    m.feeds,
                    c4(m.value)
                );
                for t in &m.texels {
                    let _ = writeln!(
                        o,
                        "      level {} texel ({}, {}) × {} = {}",
                        t.level,
                        t.x,
                        t.y,
                        g(t.weight),
                        c4(t.value)
                    );
                }
            }
        }
        let spec_term = match t.model {
            "phong" => " + k_s O_s (R·V)^n",
            "blinn-phong" | "gl" => " + k_s O_s (N·H)^n",
            _ => "",
        };
        let diffuse_term = if t.model == "ambient" {
            ""
        } else {
            "k_d O_d max(N·L, 0)"
        };
        let _ = writeln!(o);
        let _ = writeln!(
            o,
            "model {} ({} interpolation):  I = E + k_a I_a O_d + Σ f_att·spot·[k_a I_a,l O_d + I_p ({diffuse_term}{spec_term})]",
            t.model, t.interpolation
        );
        let _ = writeln!(
            o,
            "  k_a = {}  k_d = {}  k_s = {}  O_d = {}  O_s = {}  n = {}",
            c(t.k_a),
            c(t.k_d),
            c(t.k_s),
            c(t.o_d),
            c(t.o_s),
            g(t.n)
        );
        let _ = writeln!(o, "  E                = {}", c(t.emission));
        let _ = writeln!(
            o,
            "  k_a I_a O_d      = {} · {} · {} = {}",
            c(t.k_a),
            c(t.i_a),
            c(t.o_d),
            c(t.global_ambient)
        );
        if t.interpolation == "gouraud" {
            let _ = writeln!(o, "  (Gouraud: the terms below are interpolated from the three vertices' evaluations)");
        }
        for l in &t.lights {
            let _ = writeln!(
                o,
                "  light {} ({}, attenuation {}):",
                l.index, l.kind, l.attenuation
            );
            let _ = writeln!(
                o,
                "    L = {}   d = {}   f_att = {}   spot = {}   N·L = {}",
                v3(l.l),
                g(l.distance),
                g(l.f_att),
                g(l.spot),
                g(l.n_dot_l)
            );
            if l.mirror_name != "-" {
                let dot = if l.mirror_name == "R" { "R·V" } else { "N·H" };
                let _ = writeln!(
                    o,
                    "    {} = {}   {dot} = {}   max({dot}, 0)^n = {}^{} = {}",
                    l.mirror_name,
                    v3(l.mirror),
                    g(l.cos_spec),
                    g(l.cos_spec.max(0.0)),
                    g(t.n),
                    g(l.spec)
                );
            }
            let vis = l.visibility.map_or("not needed (N·L ≤ 0)".into(), g);
            let _ = writeln!(o, "    shadow ray: {vis}");
            let _ = writeln!(
                o,
                "    ambient  = f_att·spot·k_a I_a,l O_d              = {}",
                c(l.ambient)
            );
            let _ = writeln!(
                o,
                "    diffuse  = f_att·spot·vis·I_p k_d O_d max(N·L,0) = {} · {} · {} · {} · {} · {} · {} = {}",
                g(l.f_att),
                g(l.spot),
                g(l.visibility.unwrap_or(0.0)),
                c(l.i_p_diffuse),
                c(t.k_d),
                c(t.o_d),
                g(l.n_dot_l.max(0.0)),
                c(l.diffuse)
            );
            if l.mirror_name != "-" {
                let _ = writeln!(
                    o,
                    "    specular = f_att·spot·vis·I_p k_s O_s S          = {} · {} · {} · {} · {} · {} · {} = {}",
                    g(l.f_att),
                    g(l.spot),
                    g(l.visibility.unwrap_or(0.0)),
                    c(l.i_p_specular),
                    c(l.specular_weight),
                    c(t.o_s),
                    g(l.spec),
                    c(l.specular)
                );
            }
        }
        let _ = writeln!(
            o,
            "  I_local = E + ambient + diffuse + specular = {} + {} + {} + {} = {}",
            c(t.emission),
            c(t.ambient),
            c(t.diffuse),
            c(t.specular),
            c(t.local)
        );
        if t.lit != t.local {
            let _ = writeln!(o, "  clamped per vertex (gl): {}", c(t.lit));
        }
        if self.reflected != [0.0; 3] || self.transmitted != [0.0; 3] {
            let _ = writeln!(
                o,
                "  + k_r I_reflected = {}   + k_t I_transmitted = {}   → I = {}",
                c(self.reflected),
                c(self.transmitted),
                c(self.before_atmosphere)
            );
        }
        match self.atmosphere {
            "depth cue" => {
                let _ = writeln!(
                    o,
                    "  depth cue: z0 = {} → s0 = {}   I' = s0·I + (1 − s0)·I_dc = {} · {} + {} · {} = {}",
                    g(self.depth),
                    g(self.s0),
                    g(self.s0),
                    c(self.before_atmosphere),
                    g(1.0 - self.s0),
                    c(self.atmosphere_color),
                    c(self.color)
                );
            }
            "fog" => {
                let _ = writeln!(
                    o,
                    "  fog: z = {} → f = {}   C' = f·C + (1 − f)·C_fog = {}",
                    g(self.depth),
                    g(self.s0),
                    c(self.color)
                );
            }
            _ => {
                let _ = writeln!(o, "  no depth cue: I' = I = {}", c(self.color));
            }
        }
    }
}
