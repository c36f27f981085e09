//! Property tests over the whole pipeline, scene text → parse → validate → render:
//!
//! * random valid scenes (spheres, planes, every kind of light and attenuation, both material
//!   forms, reflection and refraction, depth cue or fog, both projections, small images) parse
//!   and render with every pixel finite;
//! * random mutations of those scenes (a line deleted, a value's type swapped, a value out of
//!   range, NaN, infinity, huge numbers) give an error with a message or a scene that renders,
//!   never a panic;
//! * the image is invariant under a rigid motion of the whole scene (camera, lights and objects
//!   rotated and translated together), within the tolerance derived at [`TOLERANCE`].

use std::fmt::Write as _;
use std::panic::{catch_unwind, AssertUnwindSafe};

use glam::{Quat, Vec3};
use illum::{render, Scene};
use proptest::prelude::*;

/// Coordinates of the generated scenes lie within ±20, with translations up to ±10.
const SPAN: f32 = 20.0;

#[derive(Clone, Debug)]
enum Atten {
    None,
    D0(f32),
    K {
        kc: f32,
        kl: f32,
        kq: f32,
        clamp: bool,
    },
}

#[derive(Clone, Debug)]
enum LightKind {
    Point {
        position: Vec3,
    },
    Directional {
        direction: Vec3,
    },
    Spot {
        position: Vec3,
        direction: Vec3,
        cutoff: f32,
        exponent: f32,
    },
}

#[derive(Clone, Debug)]
struct LightSpec {
    kind: LightKind,
    intensity: [f32; 3],
    ambient: f32,
    attenuation: Atten,
}

#[derive(Clone, Debug)]
struct MaterialSpec {
    colour_form: bool,
    a: [f32; 3],
    d: [f32; 3],
    s: [f32; 3],
    n: f32,
    emission: f32,
    kr: f32,
    kt: f32,
    ior: f32,
    model: Option<&'static str>,
}

#[derive(Clone, Debug)]
enum Shape {
    Sphere { center: Vec3, radius: f32 },
    Plane { point: Vec3, normal: Vec3 },
}

#[derive(Clone, Debug)]
struct ObjectSpec {
    shape: Shape,
    material: Option<usize>,
}

#[derive(Clone, Debug)]
enum Atmosphere {
    DepthCue {
        front: f32,
        back: f32,
        s_front: f32,
        s_back: f32,
        radial: bool,
    },
    Fog {
        mode: &'static str,
        a: f32,
        b: f32,
    },
}

#[derive(Clone, Debug)]
struct Spec {
    width: u32,
    height: u32,
    samples: u32,
    background: f32,
    ortho: bool,
    eye: Vec3,
    look_at: Vec3,
    up: Vec3,
    fov_or_height: f32,
    model: &'static str,
    specular_weight: &'static str,
    viewer: &'static str,
    ambient: f32,
    shadows: bool,
    max_depth: u32,
    fresnel: bool,
    atmosphere: Option<Atmosphere>,
    lights: Vec<LightSpec>,
    materials: Vec<MaterialSpec>,
    objects: Vec<ObjectSpec>,
}

fn f(x: f32) -> String {
    // Debug prints a float TOML reads back as a float (`1.0`, `1e-5`), exactly.
    format!("{x:?}")
}

fn v3(v: Vec3) -> String {
    format!("[{}, {}, {}]", f(v.x), f(v.y), f(v.z))
}

fn c3(c: [f32; 3]) -> String {
    format!("[{}, {}, {}]", f(c[0]), f(c[1]), f(c[2]))
}

impl Spec {
    fn toml(&self) -> String {
        let mut s = String::new();
        let w = &mut s;
        writeln!(
            w,
            "[image]\nwidth = {}\nheight = {}",
            self.width, self.height
        )
        .unwrap();
        writeln!(
            w,
            "samples = {}\nbackground = {}",
            self.samples,
            f(self.background)
        )
        .unwrap();
        writeln!(w, "\n[camera]").unwrap();
        if self.ortho {
            writeln!(
                w,
                "projection = \"orthographic\"\nheight = {}",
                f(self.fov_or_height)
            )
            .unwrap();
        } else {
            writeln!(
                w,
                "projection = \"perspective\"\nfov_y = {}",
                f(self.fov_or_height)
            )
            .unwrap();
        }
        writeln!(
            w,
            "eye = {}\nlook_at = {}\nup = {}",
            v3(self.eye),
            v3(self.look_at),
            v3(self.up)
        )
        .unwrap();
        writeln!(w, "\n[shading]\nmodel = \"{}\"", self.model).unwrap();
        writeln!(
            w,
            "specular_weight = \"{}\"\nviewer = \"{}\"",
            self.specular_weight, self.viewer
        )
        .unwrap();
        writeln!(
            w,
            "ambient = {}\nshadows = {}",
            f(self.ambient),
            self.shadows
        )
        .unwrap();
        writeln!(
            w,
            "max_depth = {}\nfresnel = {}",
            self.max_depth, self.fresnel
        )
        .unwrap();
        match &self.atmosphere {
            None => {}
            Some(Atmosphere::DepthCue {
                front,
                back,
                s_front,
                s_back,
                radial,
            }) => {
                writeln!(
                    w,
                    "\n[depth_cue]\nfront = {}\nback = {}",
                    f(*front),
                    f(*back)
                )
                .unwrap();
                writeln!(w, "s_front = {}\ns_back = {}", f(*s_front), f(*s_back)).unwrap();
                writeln!(w, "color = [0.5, 0.6, 0.7]").unwrap();
                let d = if *radial { "radial" } else { "eye-plane" };
                writeln!(w, "distance = \"{d}\"").unwrap();
            }
            Some(Atmosphere::Fog { mode, a, b }) => {
                writeln!(w, "\n[fog]\nmode = \"{mode}\"\ncolor = 0.5").unwrap();
                if *mode == "linear" {
                    writeln!(w, "start = {}\nend = {}", f(*a), f(*a + *b)).unwrap();
                } else {
                    writeln!(w, "density = {}", f(*b * 0.02)).unwrap();
                }
            }
        }
        for l in &self.lights {
            writeln!(w, "\n[[light]]").unwrap();
            match &l.kind {
                LightKind::Point { position } => {
                    writeln!(w, "kind = \"point\"\nposition = {}", v3(*position)).unwrap();
                }
                LightKind::Directional { direction } => {
                    writeln!(w, "kind = \"directional\"\ndirection = {}", v3(*direction)).unwrap();
                }
                LightKind::Spot {
                    position,
                    direction,
                    cutoff,
                    exponent,
                } => {
                    writeln!(w, "kind = \"spot\"\nposition = {}", v3(*position)).unwrap();
                    writeln!(w, "direction = {}", v3(*direction)).unwrap();
                    writeln!(w, "cutoff = {}\nexponent = {}", f(*cutoff), f(*exponent)).unwrap();
                }
            }
            writeln!(
                w,
                "intensity = {}\nambient = {}",
                c3(l.intensity),
                f(l.ambient)
            )
            .unwrap();
            if !matches!(l.kind, LightKind::Directional { .. }) {
                match &l.attenuation {
                    Atten::None => writeln!(w, "attenuation = \"none\"").unwrap(),
                    Atten::D0(d0) => writeln!(w, "attenuation = {{ d0 = {} }}", f(*d0)).unwrap(),
                    Atten::K { kc, kl, kq, clamp } => writeln!(
                        w,
                        "attenuation = {{ kc = {}, kl = {}, kq = {}, clamp = {clamp} }}",
                        f(*kc),
                        f(*kl),
                        f(*kq)
                    )
                    .unwrap(),
                }
            }
        }
        for (i, m) in self.materials.iter().enumerate() {
            writeln!(w, "\n[material.m{i}]").unwrap();
            if m.colour_form {
                writeln!(
                    w,
                    "Ka = {}\nKd = {}\nKs = {}\nNs = {}",
                    c3(m.a),
                    c3(m.d),
                    c3(m.s),
                    f(m.n)
                )
                .unwrap();
            } else {
                writeln!(
                    w,
                    "ka = {}\nkd = {}\nks = {}",
                    f(m.a[0]),
                    f(m.d[0]),
                    f(m.s[0])
                )
                .unwrap();
                writeln!(
                    w,
                    "color = {}\nspecular_color = {}\nn = {}",
                    c3(m.d),
                    c3(m.s),
                    f(m.n)
                )
                .unwrap();
            }
            writeln!(
                w,
                "emission = {}\nkr = {}\nkt = {}",
                f(m.emission),
                f(m.kr),
                f(m.kt)
            )
            .unwrap();
            writeln!(w, "ior = {}", f(m.ior)).unwrap();
            if let Some(model) = m.model {
                writeln!(w, "model = \"{model}\"").unwrap();
            }
        }
        for o in &self.objects {
            writeln!(w, "\n[[object]]").unwrap();
            match &o.shape {
                Shape::Sphere { center, radius } => {
                    writeln!(w, "kind = \"sphere\"\ncenter = {}", v3(*center)).unwrap();
                    writeln!(w, "radius = {}", f(*radius)).unwrap();
                }
                Shape::Plane { point, normal } => {
                    writeln!(
                        w,
                        "kind = \"plane\"\npoint = {}\nnormal = {}",
                        v3(*point),
                        v3(*normal)
                    )
                    .unwrap();
                }
            }
            if let Some(m) = o.material {
                writeln!(w, "material = \"m{}\"", m % self.materials.len().max(1)).unwrap();
            }
        }
        s
    }

    /// The same scene moved rigidly: every point p becomes R·p + t, every direction R·d.
    fn moved(&self, r: Quat, t: Vec3) -> Spec {
        let p = |x: Vec3| r * x + t;
        let d = |x: Vec3| r * x;
        let mut s = self.clone();
        s.eye = p(self.eye);
        s.look_at = p(self.look_at);
        s.up = d(self.up);
        for l in &mut s.lights {
            l.kind = match l.kind.clone() {
                LightKind::Point { position } => LightKind::Point {
                    position: p(position),
                },
                LightKind::Directional { direction } => LightKind::Directional {
                    direction: d(direction),
                },
                LightKind::Spot {
                    position,
                    direction,
                    cutoff,
                    exponent,
                } => LightKind::Spot {
                    position: p(position),
                    direction: d(direction),
                    cutoff,
                    exponent,
                },
            };
        }
        for o in &mut s.objects {
            o.shape = match o.shape.clone() {
                Shape::Sphere { center, radius } => Shape::Sphere {
                    center: p(center),
                    radius,
                },
                Shape::Plane { point, normal } => Shape::Plane {
                    point: p(point),
                    normal: d(normal),
                },
            };
        }
        s
    }
}

fn coord() -> impl Strategy<Value = f32> {
    -SPAN..SPAN
}

fn point() -> impl Strategy<Value = Vec3> {
    (coord(), coord(), coord()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn direction() -> impl Strategy<Value = Vec3> {
    (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)
        .prop_map(|(x, y, z)| Vec3::new(x, y, z))
        .prop_filter("a direction is non-zero", |v| v.length() > 0.1)
}

fn colour(max: f32) -> impl Strategy<Value = [f32; 3]> {
    [0.0f32..max, 0.0f32..max, 0.0f32..max]
}

fn light() -> impl Strategy<Value = LightSpec> {
    let kind = prop_oneof![
        point().prop_map(|position| LightKind::Point { position }),
        direction().prop_map(|direction| LightKind::Directional { direction }),
        (
            point(),
            direction(),
            prop_oneof![0.0f32..=90.0, Just(180.0)],
            0.0f32..64.0
        )
            .prop_map(|(position, direction, cutoff, exponent)| LightKind::Spot {
                position,
                direction,
                cutoff,
                exponent
            }),
    ];
    let attenuation = prop_oneof![
        Just(Atten::None),
        (0.0f32..4.0).prop_map(Atten::D0),
        (0.0f32..2.0, 0.0f32..0.5, 0.0f32..0.1, any::<bool>())
            .prop_filter("not all zero", |(kc, kl, kq, _)| kc + kl + kq > 1e-3)
            .prop_map(|(kc, kl, kq, clamp)| Atten::K { kc, kl, kq, clamp }),
    ];
    (kind, colour(3.0), 0.0f32..0.3, attenuation).prop_map(
        |(kind, intensity, ambient, attenuation)| LightSpec {
            kind,
            intensity,
            ambient,
            attenuation,
        },
    )
}

fn material() -> impl Strategy<Value = MaterialSpec> {
    (
        any::<bool>(),
        (colour(1.0), colour(1.0), colour(1.0)),
        0.0f32..128.0,
        0.0f32..0.5,
        (0.0f32..1.0, 0.0f32..1.0, 1.0f32..2.5),
        prop_oneof![
            Just(None),
            Just(Some("phong")),
            Just(Some("blinn-phong")),
            Just(Some("gl")),
            Just(Some("lambert")),
        ],
    )
        .prop_map(
            |(colour_form, (a, d, s), n, emission, (kr, kt, ior), model)| MaterialSpec {
                colour_form,
                a,
                d,
                s,
                n,
                emission,
                kr,
                kt,
                ior,
                model,
            },
        )
}

fn object() -> impl Strategy<Value = ObjectSpec> {
    let shape = prop_oneof![
        3 => (point(), 0.2f32..4.0).prop_map(|(center, radius)| Shape::Sphere { center, radius }),
        1 => (point(), direction()).prop_map(|(point, normal)| Shape::Plane { point, normal }),
    ];
    (shape, proptest::option::of(0usize..4))
        .prop_map(|(shape, material)| ObjectSpec { shape, material })
}

fn atmosphere() -> impl Strategy<Value = Option<Atmosphere>> {
    prop_oneof![
        2 => Just(None),
        1 => (0.0f32..20.0, 1.0f32..40.0, 0.0f32..1.5, -0.5f32..1.0, any::<bool>()).prop_map(
            |(front, extra, s_front, s_back, radial)| Some(Atmosphere::DepthCue {
                front,
                back: front + extra,
                s_front,
                s_back,
                radial
            })
        ),
        1 => (prop_oneof![Just("linear"), Just("exp"), Just("exp2")], 0.0f32..10.0, 1.0f32..40.0)
            .prop_map(|(mode, a, b)| Some(Atmosphere::Fog { mode, a, b })),
    ]
}

prop_compose! {
    fn spec(max_side: u32)(
        (width, height, samples) in (4..=max_side, 4..=max_side, 1u32..=2),
        background in 0.0f32..1.0,
        (ortho, look_at, offset, fov_or_height) in (any::<bool>(), point(), direction(), 10.0f32..100.0),
        distance in 3.0f32..25.0,
        (model, specular_weight, viewer) in (
            prop_oneof![Just("ambient"), Just("lambert"), Just("phong"), Just("blinn-phong"), Just("gl")],
            prop_oneof![Just("constant"), Just("fresnel")],
            prop_oneof![Just("local"), Just("infinite")],
        ),
        (ambient, shadows, max_depth, fresnel) in (0.0f32..1.0, any::<bool>(), 0u32..=3, any::<bool>()),
        atmosphere in atmosphere(),
        lights in proptest::collection::vec(light(), 0..4),
        materials in proptest::collection::vec(material(), 1..4),
        objects in proptest::collection::vec(object(), 1..6),
    ) -> Spec {
        let eye = look_at + offset.normalize() * distance;
        // `up` must not be parallel to the view: take y, or x when the view is nearly along y.
        let up = if offset.normalize().y.abs() > 0.9 { Vec3::X } else { Vec3::Y };
        Spec {
            width, height, samples, background, ortho, eye, look_at, up,
            fov_or_height: if ortho { fov_or_height / 4.0 } else { fov_or_height },
            model, specular_weight, viewer, ambient, shadows, max_depth, fresnel, atmosphere,
            lights, materials, objects,
        }
    }
}

fn load(text: &str) -> Scene {
    Scene::from_toml("random.toml", text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// Every channel of every pixel, with its position, that is NaN or infinite.
fn non_finite(scene: &Scene) -> Option<(u32, u32, glam::Vec3A)> {
    let film = render(scene);
    film.pixels
        .iter()
        .enumerate()
        .find(|(_, c)| !c.is_finite())
        .map(|(i, c)| (i as u32 % film.width, i as u32 / film.width, *c))
}

/// A mutation of a scene's text: what it does to one line.
#[derive(Clone, Debug)]
enum Mutation {
    Delete,
    /// The value becomes one of another type.
    Swap(&'static str),
    /// The value becomes a number the format rejects or that stresses it.
    Value(&'static str),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        Just(Mutation::Delete),
        prop_oneof![
            Just("\"text\""),
            Just("true"),
            Just("[1, 2]"),
            Just("{ x = 1 }"),
            Just("7"),
            Just("[\"a\", \"b\", \"c\"]")
        ]
        .prop_map(Mutation::Swap),
        prop_oneof![
            Just("nan"),
            Just("-nan"),
            Just("inf"),
            Just("-inf"),
            Just("1e300"),
            Just("-1e300"),
            Just("1e39"),
            Just("3.4e38"),
            Just("-3.4e38"),
            Just("0"),
            Just("-1"),
            Just("0.0"),
            Just("1e-45"),
            Just("9223372036854775807"),
            Just("-9223372036854775808"),
            Just("100000"),
            Just("[nan, 0, 0]"),
            Just("[1e38, 1e38, 1e38]"),
            Just("[0, 0, 0]"),
        ]
        .prop_map(Mutation::Value),
    ]
}

fn mutate(text: &str, line: usize, m: &Mutation) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let i = line % lines.len();
    let mut out = Vec::with_capacity(lines.len());
    for (j, l) in lines.iter().enumerate() {
        if j != i {
            out.push((*l).to_owned());
            continue;
        }
        match m {
            Mutation::Delete => {}
            Mutation::Swap(v) | Mutation::Value(v) => match l.split_once(" = ") {
                Some((key, _)) => out.push(format!("{key} = {v}")),
                None => out.push((*l).to_owned()),
            },
        }
    }
    out.join("\n")
}

/// The tolerance of the rigid-motion test, per channel: `|a − b| ≤ TOLERANCE · max(1, |a|)`.
///
/// A rotation and a translation in f32 move every coordinate (|x| ≤ 40 here) by a few units in
/// the last place, about 1e-5 absolute, and every dot product by about 1e-6 relative. The
/// steepest function of them in the equation is the specular power `x^n` with n ≤ 128, whose
/// relative error is n times that of x: about 1.3e-4; attenuation, spot factors, fog and the
/// depth cue are smooth and add less. 1e-3 leaves a margin of almost ten for the sum of lights
/// and bounces.
const TOLERANCE: f32 = 1e-3;

/// The share of pixels allowed beyond [`TOLERANCE`]: those whose sample lies within about 1e-5
/// of a discontinuity (a silhouette, a shadow edge, a spot's cone, total internal reflection)
/// can flip to the other side, and so can shadow and secondary rays near a contact, whose
/// offset ε = 1e-4·max(1, extent) changes with the translation (docs/scene-format.md). A
/// discontinuity crosses a pixel's sample that closely with a chance of about 1e-5 / pixel
/// size (~1e-3 here) per edge pixel, so 2% is generous for a handful of edges in 24 × 24.
const PIXEL_FRACTION: f64 = 0.02;

/// With refraction (a material with `kt` and `max_depth` > 0) there is one more kind of place
/// where the tolerance cannot hold: where a refracted ray meets an interface near the critical
/// angle, dθ_t/dθ_i = cos θ_i/(η cos θ_t) grows without bound, so a 1e-6 change of the
/// incident angle becomes any change of the transmitted one. Those places are curves on the
/// image (a band about a pixel wide in 24 × 24, seen through curved glass, several of them
/// after bounces), so up to [`REFRACTION_PIXEL_FRACTION`] of the pixels may differ by more
/// than [`TOLERANCE`], and still at most [`PIXEL_FRACTION`] by more than
/// [`REFRACTION_TOLERANCE`]. Measured over 3,000 cases: with refraction at most 19 of 576
/// pixels (3.3%) beyond 1e-3 and 2 (0.35%) beyond 2e-2; without, at most 1 (0.17%).
const REFRACTION_PIXEL_FRACTION: f64 = 0.06;
/// See [`REFRACTION_PIXEL_FRACTION`].
const REFRACTION_TOLERANCE: f32 = 2e-2;

fn differs_by(a: glam::Vec3A, b: glam::Vec3A, tolerance: f32) -> bool {
    (0..3).any(|k| (a[k] - b[k]).abs() > tolerance * a[k].abs().max(1.0))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn valid_scenes_render_without_nan_or_infinity(s in spec(16)) {
        let text = s.toml();
        let scene = load(&text);
        if let Some((x, y, c)) = non_finite(&scene) {
            prop_assert!(false, "pixel ({x}, {y}) is {c} in\n{text}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1024))]

    #[test]
    fn invalid_scenes_give_an_error_never_a_panic(
        s in spec(8),
        mutations in proptest::collection::vec((any::<usize>(), mutation()), 1..4),
    ) {
        let mut text = s.toml();
        for (line, m) in &mutations {
            text = mutate(&text, *line, m);
        }
        let result = catch_unwind(AssertUnwindSafe(|| match Scene::from_toml("mutant.toml", &text) {
            Ok(scene) => {
                let _ = render(&scene);
                None
            }
            Err(e) => Some(e.to_string()),
        }));
        match result {
            Err(_) => prop_assert!(false, "panic on\n{text}"),
            Ok(Some(message)) => {
                prop_assert!(message.starts_with("mutant.toml:"), "{message}");
                prop_assert!(message.len() > "mutant.toml:1:1: ".len(), "{message}");
            }
            Ok(None) => {}
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn shading_is_invariant_under_a_rigid_motion(
        mut s in spec(24),
        axis in direction(),
        angle in -180.0f32..180.0,
        t in (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0),
    ) {
        s.width = 24;
        s.height = 24;
        s.samples = 1;
        let r = Quat::from_axis_angle(axis.normalize(), angle.to_radians());
        let moved = s.moved(r, Vec3::new(t.0, t.1, t.2));
        let a = render(&load(&s.toml()));
        let b = render(&load(&moved.toml()));
        let refracts = s.max_depth > 0 && s.materials.iter().any(|m| m.kt > 0.0);
        let count = |tolerance| {
            a.pixels.iter().zip(&b.pixels).filter(|(p, q)| differs_by(**p, **q, tolerance)).count()
        };
        let n = a.pixels.len() as f64;
        let checks = if refracts {
            vec![(TOLERANCE, REFRACTION_PIXEL_FRACTION), (REFRACTION_TOLERANCE, PIXEL_FRACTION)]
        } else {
            vec![(TOLERANCE, PIXEL_FRACTION)]
        };
        for (tolerance, fraction) in checks {
            let off = count(tolerance);
            let allowed = (fraction * n).floor() as usize;
            prop_assert!(
                off <= allowed,
                "{off} of {n} pixels differ beyond {tolerance} (allowed {allowed}) in\n{}",
                s.toml()
            );
        }
    }
}
