//! Raw scene → checked [`Scene`]: every value checked, defaults filled in, errors located.

use super::raw::{
    Color, RawAttenuation, RawLight, RawMaterial, RawObject, RawScene, RawTransform, S,
};
use super::*;
use crate::camera::{Camera, Projection};
use crate::geometry::{Face, Mesh, Plane, Shape, Sphere, Transform};
use crate::texture::{Channel, ColorSpace, MapKind, MapOptions, Maps, TextureCache, TextureMap};
use illum_shading::{Attenuation, FogMode, LightKind, Model, SpecularWeight, Spot};
use std::collections::BTreeMap;
use std::ops::Range;

type Result<T> = std::result::Result<T, SceneError>;

/// Largest image side accepted from a scene file.
pub const MAX_IMAGE_SIDE: i64 = 32_768;
/// Largest `samples` (N×N per pixel).
pub const MAX_SAMPLES: i64 = 16;
/// Largest `max_depth`.
pub const MAX_DEPTH: i64 = 64;

struct Cx<'a> {
    file: &'a str,
    text: &'a Arc<str>,
    /// The scene file's folder: relative paths start there.
    base: &'a std::path::Path,
    /// What the input may ask for, and the triangles its meshes have used so far.
    limits: &'a crate::Limits,
    triangles: std::cell::Cell<usize>,
    /// The textures read so far: one file, read once, shared.
    textures: std::cell::RefCell<TextureCache>,
    /// What loading skipped ([`Scene::warnings`]).
    warnings: std::cell::RefCell<Vec<String>>,
}

impl Cx<'_> {
    fn err(&self, span: Range<usize>, message: impl Into<String>) -> SceneError {
        SceneError::at(self.file, self.text, span, message)
    }

    fn finite(&self, v: &S<f32>, key: &str) -> Result<f32> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                format!("`{key}` is {x}: expected a finite number"),
            ))
        }
    }

    fn at_least(&self, v: &S<f32>, key: &str, min: f32) -> Result<f32> {
        let x = self.finite(v, key)?;
        if x >= min {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                format!("`{key}` is {x}: expected a number ≥ {min}"),
            ))
        }
    }

    fn positive(&self, v: &S<f32>, key: &str) -> Result<f32> {
        let x = self.finite(v, key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(v.span(), format!("`{key}` is {x}: expected a number > 0")))
        }
    }

    fn int(&self, v: &S<i64>, key: &str, lo: i64, hi: i64) -> Result<u32> {
        let x = *v.get_ref();
        if (lo..=hi).contains(&x) {
            Ok(x as u32)
        } else {
            Err(self.err(
                v.span(),
                format!("`{key}` is {x}: expected an integer in {lo}..={hi}"),
            ))
        }
    }

    fn vec3(&self, v: &S<[f32; 3]>, key: &str) -> Result<Vec3A> {
        let a = *v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(Vec3A::from_array(a))
        } else {
            Err(self.err(
                v.span(),
                format!("`{key}` is {a:?}: expected three finite numbers"),
            ))
        }
    }

    fn direction(&self, v: &S<[f32; 3]>, key: &str) -> Result<Vec3A> {
        let d = self.vec3(v, key)?;
        d.try_normalize().ok_or_else(|| {
            self.err(
                v.span(),
                format!("`{key}` is {d}: expected a non-zero vector"),
            )
        })
    }

    /// A colour with non-negative channels.
    fn color(&self, v: &S<Color>, key: &str) -> Result<Vec3A> {
        let Color(a) = *v.get_ref();
        if a.iter().all(|x| x.is_finite() && *x >= 0.0) {
            Ok(Vec3A::from_array(a))
        } else {
            Err(self.err(
                v.span(),
                format!(
                    "`{key}` is {a:?}: expected finite non-negative values (a number or [r, g, b])"
                ),
            ))
        }
    }

    fn choice<T: Copy>(&self, v: &S<String>, key: &str, options: &[(&str, T)]) -> Result<T> {
        let name = v.get_ref().as_str();
        options
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| {
                let list: Vec<String> = options.iter().map(|(n, _)| format!("\"{n}\"")).collect();
                self.err(
                    v.span(),
                    format!("`{key}` is \"{name}\": expected one of {}", list.join(", ")),
                )
            })
    }

    fn need<'v, T>(
        &self,
        v: &'v Option<S<T>>,
        span: &Range<usize>,
        what: &str,
        key: &str,
    ) -> Result<&'v S<T>> {
        v.as_ref()
            .ok_or_else(|| self.err(span.clone(), format!("{what} needs `{key}`")))
    }

    fn not_for<T>(&self, v: &Option<S<T>>, key: &str, what: &str) -> Result<()> {
        match v {
            Some(v) => Err(self.err(v.span(), format!("`{key}` does not apply to {what}"))),
            None => Ok(()),
        }
    }
}

/// The material of an object that names none: the scene's `[material.default]` if it has one.
const DEFAULT_MATERIAL: &str = "default";

pub(super) fn validate(
    file: &str,
    text: &Arc<str>,
    base: &std::path::Path,
    limits: &crate::Limits,
    meshes: Option<&super::MeshCache>,
) -> Result<Scene> {
    let cx = Cx {
        file,
        text,
        base,
        limits,
        triangles: std::cell::Cell::new(0),
        textures: std::cell::RefCell::new(meshes.map_or_else(Default::default, |m| {
            m.textures.lock().unwrap_or_else(|e| e.into_inner()).clone()
        })),
        warnings: std::cell::RefCell::default(),
    };
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        let message = super::keypath::with_key(text, &span, friendly_toml_message(e.message()));
        cx.err(span, message)
    })?;
    super::limits::check_raw_scene(cx.limits, file, text, &raw)?;

    let image = image(&cx, &raw)?;
    let camera = camera(&cx, &raw)?;
    let backend = match &raw.render {
        Some(r) => match &r.get_ref().backend {
            Some(b) => cx.choice(b, "render.backend", &Backend::ALL.map(|b| (b.keyword(), b)))?,
            None => Backend::Raytrace,
        },
        None => Backend::Raytrace,
    };
    let cull = match raw.render.as_ref().and_then(|r| r.get_ref().cull.as_ref()) {
        Some(c) => cx.choice(
            c,
            "render.cull",
            &[("none", Cull::None), ("back", Cull::Back)],
        )?,
        None => Cull::None,
    };
    let shading = shading(&cx, &raw)?;
    let atmosphere = atmosphere(&cx, &raw)?;
    let lights = raw
        .light
        .iter()
        .enumerate()
        .map(|(i, l)| light(&cx, i, l))
        .collect::<Result<Vec<_>>>()?;
    let (mut materials, index, patches) = materials(&cx, &raw.material, shading.settings.model)?;
    let mut patched = BTreeMap::new();
    let mut default_material = None;
    let mut objects = Vec::with_capacity(raw.object.len());
    for (i, o) in raw.object.iter().enumerate() {
        let shape = object_shape(&cx, i, o)?;
        let material = match &o.get_ref().material {
            Some(name) => *index.get(name.get_ref()).ok_or_else(|| {
                let known: Vec<&str> = index.keys().map(String::as_str).collect();
                cx.err(
                    name.span(),
                    format!(
                        "`object[{i}].material` is \"{}\", which no [material.*] table defines{}",
                        name.get_ref(),
                        if known.is_empty() {
                            String::new()
                        } else {
                            format!(" (defined: {})", known.join(", "))
                        }
                    ),
                )
            })?,
            // The scene's `[material.default]`, else OpenGL's default material.
            None => match index.get(DEFAULT_MATERIAL) {
                Some(&i) => i,
                None => *default_material.get_or_insert_with(|| {
                    materials.push(NamedMaterial {
                        name: DEFAULT_MATERIAL.to_owned(),
                        material: Material::default(),
                        model: None,
                        fresnel: false,
                        maps: None,
                    });
                    materials.len() - 1
                }),
            },
        };
        let shape = match shape {
            Some(shape) => shape,
            // A mesh: its triangles use the object's material if it names one, else their MTL
            // materials (added to the scene's), else the default material.
            None => {
                let overrides = o.get_ref().material.is_some();
                let mtl = Mtl {
                    patches: &patches,
                    patched: &mut patched,
                    model: shading.settings.model,
                };
                let mesh = mesh_object(
                    &cx,
                    i,
                    o,
                    base,
                    material,
                    overrides,
                    &mut materials,
                    mtl,
                    meshes,
                )?;
                Shape::Mesh(mesh)
            }
        };
        objects.push(Object { shape, material });
    }
    // A patch must name an MTL material some mesh has.
    if let Some((name, m)) = patches.iter().find(|(n, _)| !patched.contains_key(*n)) {
        return Err(cx.err(
            m.span(),
            format!(
                "`material.\"{name}\"` patches an MTL material, but no mesh of this scene has one \
                 named so: expected PATH#NAME, PATH a mesh's `path` as written and NAME a material \
                 of its MTL file"
            ),
        ));
    }

    let grading = grading(&cx, &raw)?;
    Ok(Scene {
        image,
        camera,
        backend,
        cull,
        shading,
        atmosphere,
        lights,
        materials,
        objects,
        grading,
        warnings: cx.warnings.take(),
    })
    .inspect(|_| {
        if let Some(m) = meshes {
            *m.textures.lock().unwrap_or_else(|e| e.into_inner()) = cx.textures.take();
        }
    })
}

/// `[grading]`: each part's points, ≥ 0 (1 unless given).
fn grading(cx: &Cx, raw: &RawScene) -> Result<Grading> {
    let Some(g) = &raw.grading else {
        return Ok(Grading::default());
    };
    let g = g.get_ref();
    let points = |v: &Option<S<f32>>, key: &str| match v {
        Some(v) => cx.at_least(v, &format!("grading.{key}"), 0.0),
        None => Ok(1.0),
    };
    Ok(Grading {
        camera: points(&g.camera, "camera")?,
        ambient: points(&g.ambient, "ambient")?,
        diffuse: points(&g.diffuse, "diffuse")?,
        specular: points(&g.specular, "specular")?,
        attenuation: points(&g.attenuation, "attenuation")?,
        depth_cue: points(&g.depth_cue, "depth_cue")?,
        shadows: points(&g.shadows, "shadows")?,
        encoding: points(&g.encoding, "encoding")?,
    })
}

/// toml's and serde's messages, in the words of this format.
/// serde's list of valid keys ("expected one of …") is kept: it is the most useful part.
fn friendly_toml_message(message: &str) -> String {
    message
        .trim()
        .replace("unknown field", "unknown key")
        .replace("invalid type: ", "wrong type: found ")
        .replace("expected i64", "expected an integer")
        .replace("expected f32", "expected a number")
        .replace("expected a sequence", "expected an array")
        .replace("expected a boolean", "expected true or false")
}

fn image(cx: &Cx, raw: &RawScene) -> Result<ImageSettings> {
    let mut out = ImageSettings {
        width: 512,
        height: 512,
        background: Vec3A::ZERO,
        encoding: Encoding::Linear,
        samples: 1,
    };
    if let Some(t) = &raw.image {
        let t = t.get_ref();
        if let Some(w) = &t.width {
            out.width = cx.int(w, "image.width", 1, MAX_IMAGE_SIDE)?;
        }
        if let Some(h) = &t.height {
            out.height = cx.int(h, "image.height", 1, MAX_IMAGE_SIDE)?;
        }
        if let Some(b) = &t.background {
            out.background = cx.color(b, "image.background")?;
        }
        if let Some(e) = &t.encoding {
            out.encoding = cx.choice(
                e,
                "image.encoding",
                &[("linear", Encoding::Linear), ("srgb", Encoding::Srgb)],
            )?;
        }
        if let Some(s) = &t.samples {
            out.samples = cx.int(s, "image.samples", 1, MAX_SAMPLES)?;
        }
    }
    Ok(out)
}

fn camera(cx: &Cx, raw: &RawScene) -> Result<Camera> {
    let mut cam = Camera::default();
    let Some(t) = &raw.camera else {
        return Ok(cam);
    };
    let span = t.span();
    let t = t.get_ref();
    let ortho = match &t.projection {
        Some(p) => cx.choice(
            p,
            "camera.projection",
            &[("perspective", false), ("orthographic", true)],
        )?,
        None => false,
    };
    if ortho {
        cx.not_for(
            &t.fov_y,
            "camera.fov_y",
            "an orthographic camera (use `height`)",
        )?;
        let height = match &t.height {
            Some(h) => cx.positive(h, "camera.height")?,
            None => 2.0,
        };
        cam.projection = Projection::Orthographic { height };
    } else {
        cx.not_for(
            &t.height,
            "camera.height",
            "a perspective camera (use `fov_y`)",
        )?;
        let fov_y = match &t.fov_y {
            Some(f) => {
                let x = cx.finite(f, "camera.fov_y")?;
                if !(x > 0.0 && x < 180.0) {
                    return Err(cx.err(
                        f.span(),
                        format!("`camera.fov_y` is {x}: expected degrees in (0, 180)"),
                    ));
                }
                x
            }
            None => 45.0,
        };
        cam.projection = Projection::Perspective { fov_y };
    }
    if let Some(e) = &t.eye {
        cam.eye = cx.vec3(e, "camera.eye")?;
    }
    if let Some(l) = &t.look_at {
        cam.look_at = cx.vec3(l, "camera.look_at")?;
    }
    if let Some(u) = &t.up {
        cam.up = cx.direction(u, "camera.up")?;
    }
    let forward = cam.look_at - cam.eye;
    if cam.look_at != cam.eye && forward.is_finite() && forward.length_squared() < f32::MIN_POSITIVE
    {
        // Apart, but so little that |look_at − eye|² underflows: no direction in f32.
        let s = t.look_at.as_ref().map_or(span.clone(), |l| l.span());
        return Err(cx.err(
            s,
            format!(
                "`camera.look_at` is {:e} from `camera.eye`: too close to give the camera a \
                 direction; expected them at least 1e-18 apart",
                forward.abs().max_element()
            ),
        ));
    }
    if forward.length_squared() == 0.0 || !forward.is_finite() {
        let s = t.look_at.as_ref().map_or(span.clone(), |l| l.span());
        return Err(cx.err(
            s,
            "`camera.look_at` equals `camera.eye`: the camera looks nowhere",
        ));
    }
    if forward.normalize().cross(cam.up).length_squared() < 1e-12 {
        let s = t.up.as_ref().map_or(span, |u| u.span());
        return Err(cx.err(
            s,
            "`camera.up` is parallel to the view direction: expected a vector not along look_at − eye",
        ));
    }
    Ok(cam)
}

fn shading(cx: &Cx, raw: &RawScene) -> Result<ShadingSettings> {
    let mut out = ShadingSettings {
        settings: illum_shading::Settings::new(Model::Phong, Vec3A::ONE),
        viewer: ViewerMode::Local,
        interpolation: Interpolation::Phong,
        shadows: false,
        max_depth: 5,
        bailout: super::DEFAULT_BAILOUT,
        fresnel: false,
        textures: crate::texture::Selection::All,
        texture_filter: crate::texture::Filter::Trilinear,
    };
    let Some(t) = &raw.shading else {
        return Ok(out);
    };
    let t = t.get_ref();
    if let Some(m) = &t.model {
        let options: Vec<(&str, Model)> = Model::ALL.iter().map(|m| (m.name(), *m)).collect();
        out.settings.model = cx.choice(m, "shading.model", &options)?;
    }
    if let Some(w) = &t.specular_weight {
        out.settings.specular_weight = cx.choice(
            w,
            "shading.specular_weight",
            &[
                ("constant", SpecularWeight::Constant),
                ("fresnel", SpecularWeight::Fresnel),
            ],
        )?;
    }
    if let Some(v) = &t.viewer {
        out.viewer = cx.choice(
            v,
            "shading.viewer",
            &[
                ("local", ViewerMode::Local),
                ("infinite", ViewerMode::Infinite),
            ],
        )?;
    }
    if let Some(i) = &t.interpolation {
        out.interpolation = cx.choice(
            i,
            "shading.interpolation",
            &[
                ("flat", Interpolation::Flat),
                ("gouraud", Interpolation::Gouraud),
                ("phong", Interpolation::Phong),
            ],
        )?;
    }
    if let Some(a) = &t.ambient {
        out.settings.ambient = cx.color(a, "shading.ambient")?;
    }
    if let Some(s) = &t.shadows {
        out.shadows = *s.get_ref();
    }
    if let Some(f) = &t.fresnel {
        out.fresnel = *f.get_ref();
    }
    if let Some(d) = &t.max_depth {
        out.max_depth = cx.int(d, "shading.max_depth", 0, MAX_DEPTH)?;
    }
    if let Some(b) = &t.bailout {
        out.bailout = cx.at_least(b, "shading.bailout", 0.0)?;
        if out.bailout > 1.0 {
            return Err(cx.err(
                b.span(),
                format!(
                    "`shading.bailout` is {}: expected a weight in [0, 1] (0 traces every \
                     secondary ray; the default is 1/255)",
                    out.bailout
                ),
            ));
        }
    }
    if let Some(v) = &t.textures {
        use crate::texture::{MapKind, Selection};
        let mut options = vec![("on", Selection::All), ("off", Selection::None)];
        options.extend(MapKind::ALL.iter().map(|&k| (k.key(), Selection::Only(k))));
        out.textures = cx.choice(v, "shading.textures", &options)?;
    }
    if let Some(v) = &t.texture_filter {
        use crate::texture::Filter;
        out.texture_filter = cx.choice(
            v,
            "shading.texture_filter",
            &[
                ("trilinear", Filter::Trilinear),
                ("bilinear", Filter::Bilinear),
                ("nearest", Filter::Nearest),
            ],
        )?;
    }
    Ok(out)
}

fn atmosphere(cx: &Cx, raw: &RawScene) -> Result<Option<Atmosphere>> {
    match (&raw.depth_cue, &raw.fog) {
        (Some(_), Some(f)) => Err(cx.err(
            f.span(),
            "a scene has either [depth_cue] or [fog], not both",
        )),
        (Some(d), None) => {
            let span = d.span();
            let d = d.get_ref();
            let front = d
                .front
                .as_ref()
                .ok_or_else(|| cx.err(span.clone(), "[depth_cue] needs `front` (z_f)"))?;
            let back = d
                .back
                .as_ref()
                .ok_or_else(|| cx.err(span.clone(), "[depth_cue] needs `back` (z_b)"))?;
            let z_front = cx.finite(front, "depth_cue.front")?;
            let z_back = cx.finite(back, "depth_cue.back")?;
            if z_front >= z_back {
                return Err(cx.err(
                    back.span(),
                    format!("`depth_cue.back` is {z_back}: expected a distance beyond `front` ({z_front})"),
                ));
            }
            let cue = illum_shading::DepthCue {
                z_front,
                z_back,
                s_front: match &d.s_front {
                    Some(s) => cx.finite(s, "depth_cue.s_front")?,
                    None => 1.0,
                },
                s_back: match &d.s_back {
                    Some(s) => cx.finite(s, "depth_cue.s_back")?,
                    None => 0.0,
                },
                color: match &d.color {
                    Some(c) => cx.color(c, "depth_cue.color")?,
                    None => Vec3A::ZERO,
                },
            };
            let distance = match &d.distance {
                Some(s) => cx.choice(
                    s,
                    "depth_cue.distance",
                    &[
                        ("eye-plane", DepthDistance::EyePlane),
                        ("radial", DepthDistance::Radial),
                    ],
                )?,
                None => DepthDistance::EyePlane,
            };
            Ok(Some(Atmosphere::DepthCue(cue, distance)))
        }
        (None, Some(f)) => {
            let span = f.span();
            let f = f.get_ref();
            let mode = f.mode.as_ref().ok_or_else(|| {
                cx.err(span, "[fog] needs `mode`: \"linear\", \"exp\" or \"exp2\"")
            })?;
            let kind = cx.choice(mode, "fog.mode", &[("linear", 0), ("exp", 1), ("exp2", 2)])?;
            let start = match &f.start {
                Some(s) => cx.finite(s, "fog.start")?,
                None => 0.0,
            };
            let end = match &f.end {
                Some(s) => cx.finite(s, "fog.end")?,
                None => 1.0,
            };
            let density = match &f.density {
                Some(s) => cx.at_least(s, "fog.density", 0.0)?,
                None => 1.0,
            };
            let what = format!("{} fog", mode.get_ref());
            if kind == 0 {
                cx.not_for(&f.density, "fog.density", &what)?;
            } else {
                cx.not_for(&f.start, "fog.start", &what)?;
                cx.not_for(&f.end, "fog.end", &what)?;
            }
            let mode = match kind {
                0 => {
                    if start == end {
                        let s = f.end.as_ref().map_or(mode.span(), |e| e.span());
                        return Err(cx.err(
                            s,
                            "`fog.end` equals `fog.start`: linear fog needs end ≠ start",
                        ));
                    }
                    FogMode::Linear { start, end }
                }
                1 => FogMode::Exp { density },
                _ => FogMode::Exp2 { density },
            };
            let color = match &f.color {
                Some(c) => cx.color(c, "fog.color")?,
                None => Vec3A::ZERO,
            };
            Ok(Some(Atmosphere::Fog(illum_shading::Fog { mode, color })))
        }
        (None, None) => Ok(None),
    }
}

fn light(cx: &Cx, i: usize, l: &S<RawLight>) -> Result<Light> {
    let span = l.span();
    let t = l.get_ref();
    let key = |k: &str| format!("light[{i}].{k}");
    let kind = t.kind.as_ref().ok_or_else(|| {
        cx.err(
            span.clone(),
            format!("`light[{i}]` needs `kind`: \"point\", \"directional\" or \"spot\""),
        )
    })?;
    let k = cx.choice(
        kind,
        &key("kind"),
        &[("point", 0), ("directional", 1), ("spot", 2)],
    )?;
    let owner = format!("`light[{i}]` of kind \"{}\"", kind.get_ref());
    let need = |v, name| cx.need(v, &span, &owner, name);
    let what = format!("a {} light", kind.get_ref());
    let lk = match k {
        0 => {
            cx.not_for(&t.direction, &key("direction"), &what)?;
            cx.not_for(&t.cutoff, &key("cutoff"), &what)?;
            cx.not_for(&t.exponent, &key("exponent"), &what)?;
            LightKind::Point {
                position: cx.vec3(need(&t.position, "position")?, &key("position"))?,
            }
        }
        1 => {
            cx.not_for(&t.position, &key("position"), &what)?;
            cx.not_for(&t.cutoff, &key("cutoff"), &what)?;
            cx.not_for(&t.exponent, &key("exponent"), &what)?;
            cx.not_for(
                &t.attenuation,
                &key("attenuation"),
                "a directional light (it is never attenuated)",
            )?;
            LightKind::Directional {
                direction: cx.direction(need(&t.direction, "direction")?, &key("direction"))?,
            }
        }
        _ => {
            let cutoff = match &t.cutoff {
                Some(c) => {
                    let x = cx.finite(c, &key("cutoff"))?;
                    if !((0.0..=90.0).contains(&x) || x == 180.0) {
                        return Err(cx.err(
                            c.span(),
                            format!(
                                "`{}` is {x}: expected degrees in [0, 90], or 180 for no cone",
                                key("cutoff")
                            ),
                        ));
                    }
                    x
                }
                None => 180.0,
            };
            let exponent = match &t.exponent {
                Some(e) => cx.at_least(e, &key("exponent"), 0.0)?,
                None => 0.0,
            };
            LightKind::Spot {
                position: cx.vec3(need(&t.position, "position")?, &key("position"))?,
                spot: Spot::new(
                    cx.direction(need(&t.direction, "direction")?, &key("direction"))?,
                    cutoff,
                    exponent,
                ),
            }
        }
    };
    let intensity = match &t.intensity {
        Some(c) => cx.color(c, &key("intensity"))?,
        None => Vec3A::ONE,
    };
    let diffuse = match &t.diffuse {
        Some(c) => cx.color(c, &key("diffuse"))?,
        None => intensity,
    };
    let specular = match &t.specular {
        Some(c) => cx.color(c, &key("specular"))?,
        None => intensity,
    };
    let ambient = match &t.ambient {
        Some(c) => cx.color(c, &key("ambient"))?,
        None => Vec3A::ZERO,
    };
    let attenuation = match &t.attenuation {
        Some(a) => attenuation(cx, a, &key("attenuation"))?,
        None => Attenuation::None,
    };
    Ok(Light {
        kind: lk,
        diffuse,
        specular,
        ambient,
        attenuation,
    })
}

fn attenuation(cx: &Cx, a: &S<RawAttenuation>, key: &str) -> Result<Attenuation> {
    let span = a.span();
    let bad = |msg: String| cx.err(span.clone(), msg);
    let coeff = |v: Option<f32>, name: &str| -> Result<f32> {
        let x = v.unwrap_or(0.0);
        if x.is_finite() && x >= 0.0 {
            Ok(x)
        } else {
            Err(bad(format!(
                "`{key}.{name}` is {x}: expected a finite number ≥ 0"
            )))
        }
    };
    match a.get_ref() {
        RawAttenuation::Name(n) if n == "none" => Ok(Attenuation::None),
        RawAttenuation::Name(n) => Err(bad(format!(
            "`{key}` is \"{n}\": expected \"none\", {{ d0 = … }} or {{ kc = …, kl = …, kq = … }}"
        ))),
        RawAttenuation::Table(t) => {
            let any_k = t.kc.is_some() || t.kl.is_some() || t.kq.is_some();
            match (t.d0, any_k) {
                (Some(_), true) => Err(bad(format!(
                    "`{key}` mixes `d0` with `kc`/`kl`/`kq`: give one form"
                ))),
                (Some(d0), false) => {
                    if t.clamp.is_some() {
                        return Err(bad(format!("`{key}.clamp` applies to the {{ kc, kl, kq }} form only")));
                    }
                    Ok(Attenuation::Elementary { d0: coeff(Some(d0), "d0")? })
                }
                (None, true) => {
                    let kc = coeff(t.kc, "kc")?;
                    let kl = coeff(t.kl, "kl")?;
                    let kq = coeff(t.kq, "kq")?;
                    if kc == 0.0 && kl == 0.0 && kq == 0.0 {
                        return Err(bad(format!("`{key}` has kc = kl = kq = 0: the factor would be infinite")));
                    }
                    Ok(if t.clamp.unwrap_or(true) {
                        Attenuation::Clamped { kc, kl, kq }
                    } else {
                        Attenuation::OpenGl { kc, kl, kq }
                    })
                }
                (None, false) => Err(bad(format!(
                    "`{key}` is an empty table: expected {{ d0 = … }} or {{ kc = …, kl = …, kq = … }}"
                ))),
            }
        }
    }
}

/// The scene's materials and their indices by name, and the patches of MTL materials (the
/// tables whose name has a `#`: `PATH#NAME`, the name a mesh's MTL material gets).
#[allow(clippy::type_complexity)]
fn materials<'r>(
    cx: &Cx,
    raw: &'r BTreeMap<String, S<RawMaterial>>,
    model: Model,
) -> Result<(
    Vec<NamedMaterial>,
    BTreeMap<String, usize>,
    BTreeMap<String, &'r S<RawMaterial>>,
)> {
    let mut out = Vec::with_capacity(raw.len() + 1);
    let mut index = BTreeMap::new();
    let mut patches = BTreeMap::new();
    for (name, m) in raw {
        if name.contains('#') {
            patches.insert(name.clone(), m);
            continue;
        }
        let own_model = match &m.get_ref().model {
            Some(v) => {
                let options: Vec<(&str, Model)> =
                    Model::ALL.iter().map(|m| (m.name(), *m)).collect();
                Some(cx.choice(v, &format!("material.{name}.model"), &options)?)
            }
            None => None,
        };
        let material = material(cx, name, m, own_model.unwrap_or(model), Material::default())?;
        let maps = scene_maps(cx, name, m.get_ref(), None, true)?;
        index.insert(name.clone(), out.len());
        out.push(NamedMaterial {
            name: name.clone(),
            material,
            model: own_model,
            fresnel: false,
            maps,
        });
    }
    Ok((out, index, patches))
}

/// The material a `[material.NAME]` table gives: `base` with the table's keys in place of its
/// values (`base` is OpenGL's default material for a table of its own, an MTL material's
/// values for a patch of one).
fn material(
    cx: &Cx,
    name: &str,
    m: &S<RawMaterial>,
    model: Model,
    base: Material,
) -> Result<Material> {
    let t = m.get_ref();
    let key = |k: &str| format!("material.{name}.{k}");
    let lecture_keys = [&t.ka, &t.kd, &t.ks, &t.color, &t.specular_color];
    let color_keys = [&t.ka_color, &t.kd_color, &t.ks_color];
    let first_lecture = lecture_keys.iter().find_map(|k| k.as_ref());
    let first_color = color_keys.iter().find_map(|k| k.as_ref());
    if let (Some(_), Some(c)) = (first_lecture, first_color) {
        return Err(cx.err(
            c.span(),
            format!("`material.{name}` mixes the coefficient form (ka, kd, ks, color, specular_color) with the colour form (Ka, Kd, Ks): use one"),
        ));
    }
    if let (Some(n), Some(ns)) = (&t.n, &t.ns) {
        let _ = n;
        return Err(cx.err(
            ns.span(),
            format!("`material.{name}` gives both `n` and `Ns`: use one"),
        ));
    }
    let col = |v: &Option<S<Color>>, k: &str, default: Vec3A| -> Result<Vec3A> {
        match v {
            Some(c) => cx.color(c, &key(k)),
            None => Ok(default),
        }
    };
    let d = base;
    let mut mat = if first_color.is_some() {
        Material {
            n: d.n,
            emission: d.emission,
            k_r: d.k_r,
            k_t: d.k_t,
            ior: d.ior,
            ..Material::colors(
                col(&t.ka_color, "Ka", d.k_a * d.o_d)?,
                col(&t.kd_color, "Kd", d.k_d * d.o_d)?,
                col(&t.ks_color, "Ks", d.k_s * d.o_s)?,
                0.0,
            )
        }
    } else {
        Material {
            k_a: col(&t.ka, "ka", d.k_a)?,
            k_d: col(&t.kd, "kd", d.k_d)?,
            k_s: col(&t.ks, "ks", d.k_s)?,
            o_d: col(&t.color, "color", d.o_d)?,
            o_s: col(&t.specular_color, "specular_color", d.o_s)?,
            ..d
        }
    };
    let exponent =
        t.n.as_ref()
            .map(|n| (n, "n"))
            .or(t.ns.as_ref().map(|n| (n, "Ns")));
    if let Some((n, k)) = exponent {
        let x = cx.at_least(n, &key(k), 0.0)?;
        if x > cx.limits.max_exponent {
            return Err(cx.err(
                n.span(),
                format!(
                    "`{}` is {x}: expected at most {} {}",
                    key(k),
                    cx.limits.max_exponent,
                    cx.limits.which()
                ),
            ));
        }
        if model == Model::Gl && x > illum_shading::GL_MAX_EXPONENT {
            return Err(cx.err(
                n.span(),
                format!(
                    "`{}` is {x}: the gl model takes shininess in [0, {}]",
                    key(k),
                    illum_shading::GL_MAX_EXPONENT
                ),
            ));
        }
        mat.n = x;
    }
    mat.emission = col(&t.emission, "emission", d.emission)?;
    mat.k_r = col(&t.kr, "kr", d.k_r)?;
    mat.k_t = col(&t.kt, "kt", d.k_t)?;
    if let Some(ior) = &t.ior {
        mat.ior = cx.positive(ior, &key("ior"))?;
    }
    Ok(mat)
}

/// The shape of a sphere or plane; `None` for a mesh, which [`mesh_object`] builds.
fn object_shape(cx: &Cx, i: usize, o: &S<RawObject>) -> Result<Option<Shape>> {
    let span = o.span();
    let t = o.get_ref();
    let key = |k: &str| format!("object[{i}].{k}");
    let kind = t.kind.as_ref().ok_or_else(|| {
        cx.err(
            span.clone(),
            format!("`object[{i}]` needs `kind`: \"sphere\", \"plane\" or \"mesh\""),
        )
    })?;
    let k = cx.choice(
        kind,
        &key("kind"),
        &[("sphere", 0), ("plane", 1), ("mesh", 2)],
    )?;
    let owner = format!("`object[{i}]` of kind \"{}\"", kind.get_ref());
    let need = |v, name| cx.need(v, &span, &owner, name);
    match k {
        0 => {
            let what = "a sphere";
            cx.not_for(&t.point, &key("point"), what)?;
            cx.not_for(&t.normal, &key("normal"), what)?;
            cx.not_for(&t.path, &key("path"), what)?;
            cx.not_for(&t.obj, &key("obj"), what)?;
            cx.not_for(&t.transform, &key("transform"), what)?;
            let center = cx.vec3(need(&t.center, "center")?, &key("center"))?;
            let radius = cx.need(&t.radius, &span, &owner, "radius")?;
            let radius = cx.positive(radius, &key("radius"))?;
            Ok(Some(Shape::Sphere(Sphere { center, radius })))
        }
        1 => {
            let what = "a plane";
            cx.not_for(&t.center, &key("center"), what)?;
            cx.not_for(&t.radius, &key("radius"), what)?;
            cx.not_for(&t.path, &key("path"), what)?;
            cx.not_for(&t.obj, &key("obj"), what)?;
            cx.not_for(&t.transform, &key("transform"), what)?;
            let point = cx.vec3(need(&t.point, "point")?, &key("point"))?;
            let normal = cx.direction(need(&t.normal, "normal")?, &key("normal"))?;
            Ok(Some(Shape::Plane(Plane { point, normal })))
        }
        _ => {
            let what = "a mesh";
            cx.not_for(&t.center, &key("center"), what)?;
            cx.not_for(&t.radius, &key("radius"), what)?;
            cx.not_for(&t.point, &key("point"), what)?;
            cx.not_for(&t.normal, &key("normal"), what)?;
            if t.obj.is_none() {
                cx.need(&t.path, &span, &owner, "path")?;
            }
            Ok(None)
        }
    }
}

fn transform(cx: &Cx, i: usize, t: &S<RawTransform>) -> Result<Transform> {
    let key = |k: &str| format!("object[{i}].transform.{k}");
    let t = t.get_ref();
    let mut out = Transform::default();
    if let Some(v) = &t.translate {
        out.translate = cx.vec3(v, &key("translate"))?;
    }
    if let Some(v) = &t.rotate {
        out.rotate = cx.vec3(v, &key("rotate"))?;
    }
    if let Some(v) = &t.scale {
        let Color(a) = *v.get_ref();
        if !a.iter().all(|x| x.is_finite() && *x != 0.0) {
            return Err(cx.err(
                v.span(),
                format!(
                    "`{}` is {a:?}: expected finite, non-zero scale factors",
                    key("scale")
                ),
            ));
        }
        out.scale = Vec3A::from_array(a);
    }
    Ok(out)
}

/// What a mesh object needs of the scene's MTL patches: the patch tables by name, those used
/// so far, and the scene's model (for the `gl` shininess range).
struct Mtl<'a, 'r> {
    patches: &'a BTreeMap<String, &'r S<RawMaterial>>,
    patched: &'a mut BTreeMap<String, ()>,
    model: Model,
}

/// Load an OBJ mesh object. Its triangles take `material` (the object's, or the default) when
/// the object names one (`overrides`) or the triangle has no MTL material; otherwise their MTL
/// material, which is added to `materials` as `PATH#NAME` — with the keys of a
/// `[material."PATH#NAME"]` table of the scene, if it has one, in place of the MTL's. With
/// `meshes`, a mesh built before from the same file, transform and materials is taken from it.
#[allow(clippy::too_many_arguments)]
fn mesh_object(
    cx: &Cx,
    i: usize,
    o: &S<RawObject>,
    base: &std::path::Path,
    material: usize,
    overrides: bool,
    materials: &mut Vec<NamedMaterial>,
    mtl: Mtl<'_, '_>,
    meshes: Option<&super::MeshCache>,
) -> Result<Arc<Mesh>> {
    let t = o.get_ref();
    let span = o.span();
    // The OBJ: a file (`path`, relative to the scene's folder), or its text inline (`obj`).
    let (path, inline) = match (&t.path, &t.obj) {
        (Some(_), Some(obj)) => {
            return Err(cx.err(
                obj.span(),
                format!("`object[{i}]` gives both `path` and `obj`: use one"),
            ))
        }
        (None, Some(obj)) => (obj, true),
        _ => (
            cx.need(
                &t.path,
                &span,
                &format!("`object[{i}]` of kind \"mesh\""),
                "path",
            )?,
            false,
        ),
    };
    let transform = match &t.transform {
        Some(tr) => transform(cx, i, tr)?,
        None => Transform::default(),
    };
    let full = if inline {
        std::path::PathBuf::from(format!("object[{i}].obj"))
    } else {
        base.join(path.get_ref())
    };
    let first_mtl = materials.len();
    // An inline OBJ is keyed by its text, a file by its path.
    let keyed = if inline {
        std::path::PathBuf::from(format!("inline:{}", path.get_ref()))
    } else {
        full.clone()
    };
    let key = super::MeshKey::new(&keyed, &transform, overrides, material, first_mtl);
    let built = match meshes.and_then(|m| m.get(&key)) {
        Some(built) => {
            // The budget counts a kept mesh as if it were read again.
            let used = cx.triangles.get() + built.mesh.triangles.len();
            if used > cx.limits.max_triangles {
                return Err(cx.err(
                    path.span(),
                    format!(
                        "cannot load the mesh: the scene's meshes have {used} triangles: at most {} {}",
                        cx.limits.max_triangles,
                        cx.limits.which()
                    ),
                ));
            }
            cx.triangles.set(used);
            built
        }
        None => {
            let source = if inline {
                MeshSource::Inline(path.get_ref())
            } else {
                MeshSource::File(&full)
            };
            let built = build_mesh(cx, path, source, &transform, material, overrides, first_mtl)?;
            if let Some(m) = meshes {
                m.put(key, built.clone());
            }
            built
        }
    };
    cx.warnings
        .borrow_mut()
        .extend(built.warnings.iter().cloned());
    if !overrides {
        for ((name, s), maps) in built.mtl.iter().zip(&built.mtl_maps) {
            let name = format!("{}#{}", path.get_ref(), name);
            let (mut material, mut model, mut maps) = (s.material, s.model, maps.clone());
            if let Some(patch) = mtl.patches.get(&name) {
                if let Some(v) = &patch.get_ref().model {
                    let options: Vec<(&str, Model)> =
                        Model::ALL.iter().map(|m| (m.name(), *m)).collect();
                    model = Some(cx.choice(v, &format!("material.{name}.model"), &options)?);
                }
                material = self::material(cx, &name, patch, model.unwrap_or(mtl.model), material)?;
                maps = scene_maps(cx, &name, patch.get_ref(), maps, s.transparent_by_d)?;
                mtl.patched.insert(name.clone(), ());
            }
            materials.push(NamedMaterial {
                name,
                material,
                model,
                fresnel: s.fresnel,
                maps,
            });
        }
    }
    Ok(built.mesh)
}

/// Where a mesh object's OBJ comes from.
enum MeshSource<'a> {
    /// A file on disk.
    File(&'a std::path::Path),
    /// The text of the `obj` key (no `mtllib` is read).
    Inline(&'a str),
}

/// Read an OBJ mesh within the scene's triangle budget and build it.
#[allow(clippy::too_many_arguments)]
fn build_mesh(
    cx: &Cx,
    path: &S<String>,
    source: MeshSource<'_>,
    transform: &Transform,
    material: usize,
    overrides: bool,
    first_mtl: usize,
) -> Result<super::BuiltMesh> {
    let left = crate::Limits {
        max_triangles: cx.limits.max_triangles.saturating_sub(cx.triangles.get()),
        ..*cx.limits
    };
    let (model, name) = match source {
        MeshSource::File(full) => (
            crate::mesh::obj::load_obj_with_limits(full, &left),
            full.display().to_string(),
        ),
        MeshSource::Inline(text) => (
            crate::mesh::obj::parse_obj_with_limits("(inline obj)", text, &mut |_| None, &left),
            "(inline obj)".to_owned(),
        ),
    };
    let model = model.map_err(|e| cx.err(path.span(), format!("cannot load the mesh: {e}")))?;
    cx.triangles.set(cx.triangles.get() + model.triangles.len());
    if model.triangles.is_empty() {
        return Err(cx.err(
            path.span(),
            format!("{name} has no faces: expected a mesh with at least one triangle"),
        ));
    }
    // The model's triangles become the mesh's faces as the build reads them.
    let faces = ModelFaces {
        model: &model,
        material: material as u32,
        overrides,
        first_mtl: first_mtl as u32,
    };
    let mesh = Mesh::from_faces(
        &model.positions,
        &model.normals,
        &model.texcoords,
        &faces,
        transform,
        name,
    );
    let mtl: Vec<(String, crate::mesh::MtlShading)> = model
        .materials
        .iter()
        .map(|m| (m.name.clone(), crate::mesh::mtl_material(m)))
        .collect();
    // The MTL's maps, unless the object's own material replaces the MTL's.
    let mut warnings = Vec::new();
    let mtl_maps = model
        .materials
        .iter()
        .zip(&mtl)
        .map(|(m, (_, s))| {
            (!overrides)
                .then(|| mtl_maps(cx, m, s.transparent_by_d, &mut warnings))
                .flatten()
        })
        .collect();
    Ok(super::BuiltMesh {
        mesh: Arc::new(mesh),
        mtl,
        mtl_maps,
        warnings,
    })
}

/// A loaded model's triangles as a mesh's faces: each takes its MTL material (numbered after
/// the scene's own, from `first_mtl`) or, when it has none or `overrides` is set, the object's
/// `material`.
struct ModelFaces<'m> {
    model: &'m crate::mesh::obj::ObjModel,
    material: u32,
    overrides: bool,
    first_mtl: u32,
}

impl crate::geometry::Faces for ModelFaces<'_> {
    fn count(&self) -> usize {
        self.model.triangles.len()
    }

    fn face(&self, i: usize) -> Face {
        let tri = &self.model.triangles[i];
        Face {
            v: tri.v,
            n: tri.n,
            material: match (self.overrides, tri.material) {
                (false, Some(m)) => self.first_mtl + m,
                _ => self.material,
            },
        }
    }

    fn texcoords(&self, i: usize) -> Option<[u32; 3]> {
        self.model.triangles[i].t
    }
}

/// An MTL material's texture maps, read relative to its MTL file. A map that cannot be read
/// is a warning naming the MTL file and line, and the material renders without it, as
/// modelling tools do; so is a map illum does not apply (`disp`, `decal`, `refl`, and `map_d`
/// on a material whose `illum` has no transparency).
fn mtl_maps(
    cx: &Cx,
    m: &crate::mesh::mtl::MtlMaterial,
    alpha: bool,
    warnings: &mut Vec<String>,
) -> Option<Arc<Maps>> {
    let folder = std::path::Path::new(&m.file)
        .parent()
        .unwrap_or(std::path::Path::new(""));
    let mut maps = Maps::new(alpha);
    for ((statement, _), (line, parsed)) in m.maps.iter().zip(&m.map_statements) {
        let at = format!("{}:{line}: `{statement}`", m.file);
        let Some(kind) = MapKind::from_name(statement) else {
            warnings.push(format!("{at}: not supported (illum reads map_Ka, map_Kd, map_Ks, map_Ns, map_d, map_Ke, bump and norm); ignored"));
            continue;
        };
        if kind == MapKind::D && !alpha {
            warnings.push(format!(
                "{at}: `illum {}` has no transparency (a scalar `d` is used by illum 4, 6, 7 and 9), so neither has the map; ignored",
                m.illum.unwrap_or(2)
            ));
            continue;
        }
        for (_, w) in &parsed.warnings {
            warnings.push(format!("{at}: {w}"));
        }
        let space = parsed
            .options
            .color_space
            .unwrap_or(kind.default_color_space());
        let path = folder.join(&parsed.file);
        match cx
            .textures
            .borrow_mut()
            .load(&path, &path.display().to_string(), space, cx.limits)
        {
            Ok(texture) => maps.set(
                kind,
                TextureMap {
                    texture,
                    options: parsed.options,
                },
            ),
            Err(e) => warnings.push(format!(
                "{at}: cannot read the texture: {e}; the material renders without this map"
            )),
        }
    }
    (!maps.is_empty()).then(|| Arc::new(maps))
}

/// A scene-file material's maps (`map_kd = "wood.png"` or `map_kd = { file = "wood.png",
/// scale = [4, 4], ... }`) on top of `base` (an MTL material's, for a patch). `alpha`: whether
/// `map_d` applies ([`Maps::alpha`]; always for a table of its own, the MTL's `illum` rule for
/// a patch). A texture that cannot be read is an error at its key.
fn scene_maps(
    cx: &Cx,
    name: &str,
    t: &RawMaterial,
    base: Option<Arc<Maps>>,
    alpha: bool,
) -> Result<Option<Arc<Maps>>> {
    if t.maps().next().is_none() {
        return Ok(base);
    }
    let mut maps = base.map_or_else(|| Maps::new(alpha), |m| (*m).clone());
    for (kind, value) in t.maps() {
        let key = format!("material.{name}.{}", kind.key());
        let (file, options) = map_value(cx, &key, value)?;
        let space = options.color_space.unwrap_or(kind.default_color_space());
        let path = cx.base.join(&file);
        let texture = cx
            .textures
            .borrow_mut()
            .load(&path, &file, space, cx.limits)
            .map_err(|e| {
                cx.err(
                    value.span(),
                    format!("`{key}`: cannot read the texture {}: {}", e.path, e.message),
                )
            })?;
        maps.set(kind, TextureMap { texture, options });
    }
    Ok(Some(Arc::new(maps)))
}

/// A map key's value: a file name, or a table of `file` and the options (docs/scene-format.md,
/// "Textures").
fn map_value(cx: &Cx, key: &str, value: &S<toml::Value>) -> Result<(String, MapOptions)> {
    let span = value.span();
    let err = |m: String| cx.err(span.clone(), m);
    let mut options = MapOptions::default();
    let table = match value.get_ref() {
        toml::Value::String(f) if !f.is_empty() => return Ok((f.clone(), options)),
        toml::Value::Table(t) => t,
        _ => {
            return Err(err(format!(
                "`{key}` expects a file name or a table {{ file = \"...\", ... }}"
            )))
        }
    };
    let pair = |k: &str, v: &toml::Value| -> Result<glam::Vec2> {
        let a = v.as_array().filter(|a| a.len() == 2);
        let n = |x: &toml::Value| x.as_float().or(x.as_integer().map(|i| i as f64));
        match a.and_then(|a| Some(glam::Vec2::new(n(&a[0])? as f32, n(&a[1])? as f32))) {
            Some(p) if p.is_finite() => Ok(p),
            _ => Err(err(format!("`{key}.{k}` expects [u, v], two numbers"))),
        }
    };
    let mut file = None;
    for (k, v) in table {
        match k.as_str() {
            "file" => match v.as_str() {
                Some(f) if !f.is_empty() => file = Some(f.to_string()),
                _ => return Err(err(format!("`{key}.file` expects a file name"))),
            },
            "offset" => options.offset = pair(k, v)?,
            "scale" => {
                options.scale = pair(k, v)?;
                if options.scale.x == 0.0 || options.scale.y == 0.0 {
                    return Err(err(format!("`{key}.scale` must not be 0")));
                }
            }
            "clamp" => {
                options.clamp = v
                    .as_bool()
                    .ok_or_else(|| err(format!("`{key}.clamp` expects true or false")))?;
            }
            "bm" => {
                options.bump_multiplier = v
                    .as_float()
                    .or(v.as_integer().map(|i| i as f64))
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| err(format!("`{key}.bm` expects a number")))?
                    as f32;
            }
            "channel" => {
                options.channel = Some(v.as_str().and_then(Channel::from_name).ok_or_else(|| {
                    err(format!(
                        "`{key}.channel` expects \"r\", \"g\", \"b\", \"m\" (alpha) or \"l\" (luminance)"
                    ))
                })?);
            }
            "colorspace" => {
                options.color_space =
                    Some(v.as_str().and_then(ColorSpace::from_name).ok_or_else(|| {
                        err(format!("`{key}.colorspace` expects \"srgb\" or \"linear\""))
                    })?);
            }
            other => {
                return Err(err(format!(
                    "`{key}` has no key `{other}` (expected file, offset, scale, clamp, bm, channel, colorspace)"
                )))
            }
        }
    }
    let file = file.ok_or_else(|| err(format!("`{key}` needs `file`")))?;
    Ok((file, options))
}
