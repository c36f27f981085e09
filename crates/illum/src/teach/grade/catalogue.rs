//! The catalogue of mistakes: what each one gets wrong, and the variant of the scene that
//! makes it (docs/grading.md lists them with their formulas).

use crate::camera::{CameraFrame, Projection};
use crate::film::{encode_channel, srgb_transfer};
use crate::scene::{Atmosphere, Encoding, Scene};
use glam::Vec3A;
use std::borrow::Cow;

/// The parts of the lighting equation (and of the picture around it) a mistake belongs to: one
/// Gradescope test each.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// Where the rays go: pixel centres, orientation, extent.
    Camera,
    /// `k_a I_a O_d` and the lights' own ambient.
    Ambient,
    /// `k_d O_d max(N·L, 0)`, and the vectors `N` and `L`.
    Diffuse,
    /// `k_s O_s S`, and `R`, `H`, `V`, `n`.
    Specular,
    /// `f_att`.
    Attenuation,
    /// The depth cue.
    DepthCue,
    /// Shadow rays.
    Shadows,
    /// Values to bytes: clamping, gamma, channel order.
    Encoding,
}

impl Part {
    /// Every part, in the order Gradescope lists them.
    pub const ALL: [Part; 8] = [
        Part::Camera,
        Part::Ambient,
        Part::Diffuse,
        Part::Specular,
        Part::Attenuation,
        Part::DepthCue,
        Part::Shadows,
        Part::Encoding,
    ];

    /// Its name in reports, JSON and Gradescope's results.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Part::Camera => "camera",
            Part::Ambient => "ambient",
            Part::Diffuse => "diffuse",
            Part::Specular => "specular",
            Part::Attenuation => "attenuation",
            Part::DepthCue => "depth-cue",
            Part::Shadows => "shadows",
            Part::Encoding => "encoding",
        }
    }

    /// Its points in `scene`'s `[grading]` table.
    #[must_use]
    pub fn points(self, grading: &crate::scene::Grading) -> f32 {
        match self {
            Part::Camera => grading.camera,
            Part::Ambient => grading.ambient,
            Part::Diffuse => grading.diffuse,
            Part::Specular => grading.specular,
            Part::Attenuation => grading.attenuation,
            Part::DepthCue => grading.depth_cue,
            Part::Shadows => grading.shadows,
            Part::Encoding => grading.encoding,
        }
    }
}

/// How a camera gets its extent wrong (the `fov-or-aspect-wrong` mistake).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CameraSlip {
    /// The width's half-extent taken equal to the height's: the aspect ratio ignored.
    AspectIgnored,
    /// `tan(fov_y)` for `tan(fov_y/2)` (perspective), or `height` taken as the half-height
    /// (orthographic).
    FovNotHalved,
}

/// A mistake of the catalogue.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mistake {
    /// `k_d O_d (N·L)` without `max(·, 0)`.
    NdotlNotClamped,
    /// `S` not zeroed where `N·L ≤ 0`.
    SpecularBehindSurface,
    /// `R = L − 2N(N·L)`, i.e. `−R`.
    ReflectSign,
    /// `(N·H)^n` in a Phong scene.
    HalfwayInsteadOfReflect,
    /// `(R·V)^n` in a Blinn-Phong (or `gl`) scene.
    ReflectInsteadOfHalfway,
    /// A sphere's `N = P − C`, a mesh's interpolated normal not renormalised.
    NormalNotNormalized,
    /// `−L` everywhere `L` is used.
    LightVectorReversed,
    /// `−V`.
    ViewVectorReversed,
    /// `k_s O_d S`.
    SpecularTimesOd,
    /// No ambient at all.
    AmbientMissing,
    /// `k_a I_a` without `O_d`.
    AmbientNotTimesOd,
    /// `f_att = 1`.
    AttenuationMissing,
    /// `min(1, ·)` missing from the clamped form.
    AttenuationNotClamped,
    /// The global ambient inside the light loop, attenuated.
    AttenuationOnAmbient,
    /// A light's own ambient not attenuated.
    LightAmbientNotAttenuated,
    /// `n` times `2^k`.
    ExponentWrong {
        /// `k`: the exponent is multiplied by `2^k` (±1 or ±2).
        log2: i8,
    },
    /// `s_f` and `s_b` swapped.
    DepthCueReversed,
    /// Shadow rays from the point itself.
    ShadowAcne,
    /// Linear bytes where sRGB was asked.
    GammaMissing,
    /// The sRGB transfer applied once too often.
    GammaTwice,
    /// `round(255 I) mod 256`.
    ByteOverflow,
    /// Red and blue swapped.
    ChannelsBgr,
    /// Row 0 at the bottom.
    ImageFlippedY,
    /// Samples at the pixel's corner, not its centre.
    HalfPixelOffset,
    /// The wrong extent.
    FovOrAspectWrong(CameraSlip),
}

impl Mistake {
    /// Every mistake the grader tries, in the catalogue's order (the exponent and the camera
    /// extent in each of their forms).
    pub const ALL: [Mistake; 29] = [
        Mistake::ImageFlippedY,
        Mistake::HalfPixelOffset,
        Mistake::FovOrAspectWrong(CameraSlip::AspectIgnored),
        Mistake::FovOrAspectWrong(CameraSlip::FovNotHalved),
        Mistake::ChannelsBgr,
        Mistake::NdotlNotClamped,
        Mistake::SpecularBehindSurface,
        Mistake::ReflectSign,
        Mistake::HalfwayInsteadOfReflect,
        Mistake::ReflectInsteadOfHalfway,
        Mistake::NormalNotNormalized,
        Mistake::LightVectorReversed,
        Mistake::ViewVectorReversed,
        Mistake::SpecularTimesOd,
        Mistake::AmbientMissing,
        Mistake::AmbientNotTimesOd,
        Mistake::AttenuationMissing,
        Mistake::AttenuationNotClamped,
        Mistake::AttenuationOnAmbient,
        Mistake::LightAmbientNotAttenuated,
        Mistake::ExponentWrong { log2: 1 },
        Mistake::ExponentWrong { log2: -1 },
        Mistake::ExponentWrong { log2: 2 },
        Mistake::ExponentWrong { log2: -2 },
        Mistake::DepthCueReversed,
        Mistake::ShadowAcne,
        Mistake::GammaMissing,
        Mistake::GammaTwice,
        Mistake::ByteOverflow,
    ];

    /// The catalogue's id (docs/grading.md).
    #[must_use]
    pub fn id(self) -> &'static str {
        match self {
            Mistake::NdotlNotClamped => "ndotl-not-clamped",
            Mistake::SpecularBehindSurface => "specular-behind-surface",
            Mistake::ReflectSign => "reflect-sign",
            Mistake::HalfwayInsteadOfReflect => "halfway-instead-of-reflect",
            Mistake::ReflectInsteadOfHalfway => "reflect-instead-of-halfway",
            Mistake::NormalNotNormalized => "normal-not-normalized",
            Mistake::LightVectorReversed => "light-vector-reversed",
            Mistake::ViewVectorReversed => "view-vector-reversed",
            Mistake::SpecularTimesOd => "specular-times-od",
            Mistake::AmbientMissing => "ambient-missing",
            Mistake::AmbientNotTimesOd => "ambient-not-times-od",
            Mistake::AttenuationMissing => "attenuation-missing",
            Mistake::AttenuationNotClamped => "attenuation-not-clamped",
            Mistake::AttenuationOnAmbient => "attenuation-on-ambient",
            Mistake::LightAmbientNotAttenuated => "light-ambient-not-attenuated",
            Mistake::ExponentWrong { .. } => "exponent-wrong",
            Mistake::DepthCueReversed => "depth-cue-reversed",
            Mistake::ShadowAcne => "shadow-acne",
            Mistake::GammaMissing => "gamma-missing",
            Mistake::GammaTwice => "gamma-twice",
            Mistake::ByteOverflow => "byte-overflow",
            Mistake::ChannelsBgr => "channels-bgr",
            Mistake::ImageFlippedY => "image-flipped-y",
            Mistake::HalfPixelOffset => "half-pixel-offset",
            Mistake::FovOrAspectWrong(_) => "fov-or-aspect-wrong",
        }
    }

    /// The id with the form, where a mistake has several: `exponent-wrong (n × 2)`.
    #[must_use]
    pub fn label(self) -> String {
        match self {
            Mistake::ExponentWrong { log2 } if log2 > 0 => {
                format!("exponent-wrong (n × {})", 1 << log2)
            }
            Mistake::ExponentWrong { log2 } => format!("exponent-wrong (n ÷ {})", 1 << -log2),
            Mistake::FovOrAspectWrong(CameraSlip::AspectIgnored) => {
                "fov-or-aspect-wrong (aspect ratio ignored)".to_owned()
            }
            Mistake::FovOrAspectWrong(CameraSlip::FovNotHalved) => {
                "fov-or-aspect-wrong (field of view not halved)".to_owned()
            }
            m => m.id().to_owned(),
        }
    }

    /// The wrong formula, in words.
    #[must_use]
    pub fn formula(self) -> &'static str {
        match self {
            Mistake::NdotlNotClamped => "k_d O_d (N·L) without max(N·L, 0)",
            Mistake::SpecularBehindSurface => "S not set to 0 where N·L ≤ 0",
            Mistake::ReflectSign => "R = L − 2N(N·L): R mirrored the wrong way",
            Mistake::HalfwayInsteadOfReflect => "max(N·H, 0)^n where Phong's max(R·V, 0)^n belongs",
            Mistake::ReflectInsteadOfHalfway => "max(R·V, 0)^n where Blinn's max(N·H, 0)^n belongs",
            Mistake::NormalNotNormalized => {
                "N not normalised: a sphere's N = P − C, a mesh's interpolated normal"
            }
            Mistake::LightVectorReversed => "L from the light to the point (−L)",
            Mistake::ViewVectorReversed => "V from the eye to the point (−V)",
            Mistake::SpecularTimesOd => "k_s O_d S where k_s O_s S belongs",
            Mistake::AmbientMissing => "no ambient term",
            Mistake::AmbientNotTimesOd => "k_a I_a without O_d",
            Mistake::AttenuationMissing => "f_att = 1",
            Mistake::AttenuationNotClamped => "1/(k_c + k_l d + k_q d²) without min(1, ·)",
            Mistake::AttenuationOnAmbient => {
                "the global ambient inside the light loop: Σ f_att·spot·k_a I_a O_d"
            }
            Mistake::LightAmbientNotAttenuated => "a light's ambient not scaled by f_att·spot",
            Mistake::ExponentWrong { .. } => "the specular exponent n off by a factor",
            Mistake::DepthCueReversed => "s_f and s_b swapped",
            Mistake::ShadowAcne => "shadow rays start at P itself, with no offset",
            Mistake::GammaMissing => "linear bytes where the scene asks for sRGB",
            Mistake::GammaTwice => "the sRGB transfer applied twice",
            Mistake::ByteOverflow => "round(255 I) mod 256: values over 1 wrap",
            Mistake::ChannelsBgr => "red and blue swapped",
            Mistake::ImageFlippedY => "row 0 at the bottom of the image",
            Mistake::HalfPixelOffset => "pixel (i, j) sampled at (i, j), not (i + ½, j + ½)",
            Mistake::FovOrAspectWrong(CameraSlip::AspectIgnored) => {
                "the view's half-width taken equal to its half-height"
            }
            Mistake::FovOrAspectWrong(CameraSlip::FovNotHalved) => {
                "tan(fov_y) for tan(fov_y/2), or an orthographic height taken as the half-height"
            }
        }
    }

    /// The part of the equation it belongs to.
    #[must_use]
    pub fn part(self) -> Part {
        match self {
            Mistake::ImageFlippedY | Mistake::HalfPixelOffset | Mistake::FovOrAspectWrong(_) => {
                Part::Camera
            }
            Mistake::AmbientMissing | Mistake::AmbientNotTimesOd => Part::Ambient,
            Mistake::NdotlNotClamped
            | Mistake::NormalNotNormalized
            | Mistake::LightVectorReversed => Part::Diffuse,
            Mistake::SpecularBehindSurface
            | Mistake::ReflectSign
            | Mistake::HalfwayInsteadOfReflect
            | Mistake::ReflectInsteadOfHalfway
            | Mistake::ViewVectorReversed
            | Mistake::SpecularTimesOd
            | Mistake::ExponentWrong { .. } => Part::Specular,
            Mistake::AttenuationMissing
            | Mistake::AttenuationNotClamped
            | Mistake::AttenuationOnAmbient
            | Mistake::LightAmbientNotAttenuated => Part::Attenuation,
            Mistake::DepthCueReversed => Part::DepthCue,
            Mistake::ShadowAcne => Part::Shadows,
            Mistake::GammaMissing
            | Mistake::GammaTwice
            | Mistake::ByteOverflow
            | Mistake::ChannelsBgr => Part::Encoding,
        }
    }

    /// The terms (passes) whose values it changes; empty for the camera and encoding mistakes,
    /// which change the whole colour.
    #[must_use]
    pub fn terms(self) -> &'static [&'static str] {
        match self.part() {
            Part::Camera | Part::Encoding => &[],
            Part::Ambient => &["ambient"],
            Part::Diffuse => &["diffuse", "specular"],
            Part::Specular => &["specular"],
            Part::Attenuation => &["ambient", "diffuse", "specular"],
            Part::DepthCue => &["depth-cue"],
            Part::Shadows => &["diffuse", "specular"],
        }
    }

    /// Whether it is a mistake of the local shading, made by [`super::Mistaken`].
    #[must_use]
    pub fn is_shading(self) -> bool {
        matches!(
            self.part(),
            Part::Ambient | Part::Diffuse | Part::Attenuation | Part::Shadows
        ) || (self.part() == Part::Specular && !matches!(self, Mistake::ExponentWrong { .. }))
    }

    /// The mistake a command line names: an id, with `exponent-wrong:F` for the factor F (2,
    /// 0.5, 4 or 0.25; 2 without one) and `fov-or-aspect-wrong:aspect` or `:fov` for the form
    /// (`aspect` without one).
    ///
    /// ```
    /// use illum::teach::grade::Mistake;
    /// assert_eq!(Mistake::parse("exponent-wrong:0.5"), Ok(Mistake::ExponentWrong { log2: -1 }));
    /// assert_eq!(Mistake::parse("reflect-sign"), Ok(Mistake::ReflectSign));
    /// assert!(Mistake::parse("reflect-sing").unwrap_err().contains("reflect-sign"));
    /// ```
    ///
    /// # Errors
    /// A message listing the ids.
    pub fn parse(text: &str) -> Result<Mistake, String> {
        let (id, form) = match text.split_once(':') {
            Some((i, f)) => (i, Some(f)),
            None => (text, None),
        };
        let bad_form = |what: &str| format!("{text:?}: expected {id}:{what}");
        match (id, form) {
            ("exponent-wrong", f) => {
                let log2 = match f.unwrap_or("2") {
                    "2" => 1,
                    "0.5" => -1,
                    "4" => 2,
                    "0.25" => -2,
                    _ => return Err(bad_form("2, 0.5, 4 or 0.25")),
                };
                Ok(Mistake::ExponentWrong { log2 })
            }
            ("fov-or-aspect-wrong", f) => match f.unwrap_or("aspect") {
                "aspect" => Ok(Mistake::FovOrAspectWrong(CameraSlip::AspectIgnored)),
                "fov" => Ok(Mistake::FovOrAspectWrong(CameraSlip::FovNotHalved)),
                _ => Err(bad_form("aspect or fov")),
            },
            (id, None) => Mistake::from_id(id).ok_or_else(|| {
                let mut ids: Vec<&str> = Mistake::ALL.iter().map(|m| m.id()).collect();
                ids.dedup();
                format!(
                    "{text:?} is not a mistake of the catalogue: expected one of {}",
                    ids.join(", ")
                )
            }),
            (_, Some(_)) => Err(format!(
                "{text:?}: only exponent-wrong and fov-or-aspect-wrong take a form"
            )),
        }
    }

    /// The mistake with this id (the first form of one with several).
    #[must_use]
    pub fn from_id(id: &str) -> Option<Mistake> {
        Mistake::ALL.into_iter().find(|m| m.id() == id)
    }
}

/// One or more mistakes made at once, and how they change the scene, its rays, its shading and
/// its bytes.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default)]
pub struct Variant {
    /// The mistakes, in catalogue order.
    pub mistakes: Vec<Mistake>,
}

impl Variant {
    /// The variant of one mistake.
    #[must_use]
    pub fn one(m: Mistake) -> Variant {
        Variant { mistakes: vec![m] }
    }

    /// Whether it has `m`.
    #[must_use]
    pub fn has(&self, m: Mistake) -> bool {
        self.mistakes.contains(&m)
    }

    /// The ids joined by `+`.
    #[must_use]
    pub fn label(&self) -> String {
        let labels: Vec<String> = self.mistakes.iter().map(|m| m.label()).collect();
        labels.join(" + ")
    }

    /// The scene the variant renders: the exponents scaled, the depth cue's scales swapped.
    #[must_use]
    pub fn scene<'s>(&self, scene: &'s Scene) -> Cow<'s, Scene> {
        let exponent = self.mistakes.iter().find_map(|m| match m {
            Mistake::ExponentWrong { log2 } => Some(*log2),
            _ => None,
        });
        let reversed = self.has(Mistake::DepthCueReversed)
            && matches!(scene.atmosphere, Some(Atmosphere::DepthCue(..)));
        if exponent.is_none() && !reversed {
            return Cow::Borrowed(scene);
        }
        let mut s = scene.clone();
        if let Some(k) = exponent {
            let factor = 2f32.powi(i32::from(k));
            for m in &mut s.materials {
                m.material.n *= factor;
            }
        }
        if let Some(Atmosphere::DepthCue(cue, _)) = &mut s.atmosphere {
            if reversed {
                std::mem::swap(&mut cue.s_front, &mut cue.s_back);
            }
        }
        Cow::Owned(s)
    }

    /// The camera frame its rays come from: `frame`, or the wrong extent.
    #[must_use]
    pub fn frame(&self, scene: &Scene, frame: &CameraFrame) -> CameraFrame {
        let mut f = *frame;
        for m in &self.mistakes {
            match m {
                Mistake::FovOrAspectWrong(CameraSlip::AspectIgnored) => {
                    f.half_width = f.half_height;
                }
                Mistake::FovOrAspectWrong(CameraSlip::FovNotHalved) => {
                    let aspect = f.half_width / f.half_height;
                    let wrong = match scene.camera.projection {
                        Projection::Perspective { fov_y } => fov_y.to_radians().tan().abs(),
                        Projection::Orthographic { height } => height,
                    };
                    f.half_height = wrong;
                    f.half_width = wrong * aspect;
                }
                _ => {}
            }
        }
        f
    }

    /// The sample offset, in pixels, of a pixel's samples: −½ of the sub-pixel step with the
    /// half-pixel mistake (samples at the corners of their cells), else 0.
    #[must_use]
    pub fn sample_offset(&self, samples: u32) -> f32 {
        if self.has(Mistake::HalfPixelOffset) {
            -0.5 / samples as f32
        } else {
            0.0
        }
    }

    /// The row pixel row `y` of an image `height` tall is rendered from.
    #[must_use]
    pub fn source_row(&self, y: u32, height: u32) -> u32 {
        if self.has(Mistake::ImageFlippedY) {
            height - 1 - y
        } else {
            y
        }
    }

    /// The terms (passes) its mistakes change, each once; empty when one of them changes the
    /// whole colour (a camera or encoding mistake).
    #[must_use]
    pub fn terms(&self) -> Vec<&'static str> {
        if self.mistakes.iter().any(|m| m.terms().is_empty()) {
            return Vec::new();
        }
        let mut t: Vec<&'static str> = Vec::new();
        for name in self.mistakes.iter().flat_map(|m| m.terms()) {
            if !t.contains(name) {
                t.push(name);
            }
        }
        t
    }

    /// Whether its shading differs from the lecture's.
    #[must_use]
    pub fn changes_shading(&self) -> bool {
        self.mistakes.iter().any(|m| m.is_shading())
    }

    /// A pixel's mean colour as the variant writes it: its bytes under the scene's `encoding`.
    #[must_use]
    pub fn encode(&self, c: Vec3A, encoding: Encoding) -> [u8; 3] {
        let channel = |i: f32| -> u8 {
            let i = if i.is_nan() { 0.0 } else { i };
            if self.has(Mistake::ByteOverflow) {
                let c = i.max(0.0);
                let e = match (encoding, self.has(Mistake::GammaMissing)) {
                    (Encoding::Srgb, false) => srgb_transfer(c),
                    _ => c,
                };
                // Wraps as a C cast of a value past 255 to an 8-bit unsigned does.
                return ((255.0 * e).round() as u32 % 256) as u8;
            }
            match (
                encoding,
                self.has(Mistake::GammaMissing),
                self.has(Mistake::GammaTwice),
            ) {
                (Encoding::Srgb, true, _) => encode_channel(i, Encoding::Linear),
                (Encoding::Srgb, false, true) => {
                    encode_channel(srgb_transfer(i.clamp(0.0, 1.0)), Encoding::Srgb)
                }
                (Encoding::Linear, _, true) => encode_channel(i, Encoding::Srgb),
                (e, _, _) => encode_channel(i, e),
            }
        };
        let rgb = [channel(c.x), channel(c.y), channel(c.z)];
        if self.has(Mistake::ChannelsBgr) {
            [rgb[2], rgb[1], rgb[0]]
        } else {
            rgb
        }
    }
}
