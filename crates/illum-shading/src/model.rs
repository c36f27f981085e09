//! The lighting equation: one function, [`shade`], for every model.

use crate::ambient::ambient;
use crate::blinn_phong::{blinn_phong, halfway, n_dot_h};
use crate::exponent::Exponent;
use crate::lambert::lambert;
use crate::light::{Light, LightSample};
use crate::material::Material;
use crate::optics::{reflect, schlick, schlick_f0};
use crate::phong::{phong, r_dot_v};
use glam::Vec3A;

/// Which terms of the lecture's equation are evaluated, and which specular factor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Model {
    /// Ambient only: `E + k_a I_a O_d` (plus the lights' own ambient). Every face looks the same.
    Ambient,
    /// Ambient and Lambert diffuse: `+ f_att I_p k_d O_d max(N·L, 0)`.
    Lambert,
    /// Ambient, diffuse and Phong's `(R·V)^n`.
    Phong,
    /// Ambient, diffuse and Blinn's `(N·H)^n`.
    BlinnPhong,
    /// OpenGL 1.x fixed-function lighting: Blinn-Phong with the lights' ambient, emission and
    /// global ambient, as in OpenGL 1.5 §2.14.1. The per-vertex clamp is the renderer's.
    Gl,
}

impl Model {
    /// Every model, in the order of the lecture.
    pub const ALL: [Model; 5] = [
        Model::Ambient,
        Model::Lambert,
        Model::Phong,
        Model::BlinnPhong,
        Model::Gl,
    ];

    /// The name used in scene files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Model::Ambient => "ambient",
            Model::Lambert => "lambert",
            Model::Phong => "phong",
            Model::BlinnPhong => "blinn-phong",
            Model::Gl => "gl",
        }
    }

    /// The model with this name, if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Model> {
        Model::ALL.into_iter().find(|m| m.name() == name)
    }
}

/// The largest specular exponent (and spot exponent) OpenGL 1.x takes: `GL_SHININESS` and
/// `GL_SPOT_EXPONENT` outside [0, 128] are `GL_INVALID_VALUE` (OpenGL 1.5 §2.14.1, Table 2.11).
/// The `gl` model refuses a material beyond it, as OpenGL would.
pub const GL_MAX_EXPONENT: f32 = 128.0;

/// What multiplies the specular term in place of a constant `k_s`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum SpecularWeight {
    /// The material's `k_s` (the lecture's model).
    #[default]
    Constant,
    /// The lecture's `W(θ)`: Schlick's Fresnel approximation with `F0` from the material's
    /// index of refraction (against air), at the angle of incidence θ (`cos θ = N·L`). It
    /// replaces `k_s`; `O_s` still colours the highlight.
    Fresnel,
}

/// The scene-wide settings the equation needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Which terms and which specular factor.
    pub model: Model,
    /// The global ambient intensity `I_a`.
    pub ambient: Vec3A,
    /// `k_s` or `W(θ)`.
    pub specular_weight: SpecularWeight,
}

impl Settings {
    /// Settings for `model` with global ambient `i_a` and a constant `k_s`.
    #[must_use]
    pub fn new(model: Model, i_a: Vec3A) -> Settings {
        Settings {
            model,
            ambient: i_a,
            specular_weight: SpecularWeight::Constant,
        }
    }

    /// The OpenGL fixed-function preset: [`Model::Gl`] with the light model's global ambient
    /// `a_cs` (`GL_LIGHT_MODEL_AMBIENT`, whose default is 0.2 grey) and a constant `k_s`.
    ///
    /// With it, [`shade`] computes OpenGL 1.5 §2.14.1's lit colour for a material made with
    /// [`Material::colors`] (`a_cm`, `d_cm`, `s_cm`, `s_rm`) plus `emission` (`e_cm`), lights
    /// with [`crate::Attenuation::OpenGl`] and the viewer's `V` (`(0, 0, 1)` in eye space for
    /// the default non-local viewer):
    /// `e_cm + a_cm·a_cs + Σ att_i·spot_i·[a_cm·a_cli + (n·L) d_cm·d_cli + f_i (n·h)^s_rm s_cm·s_cli]`.
    /// The clamp to [0, 1] (§2.14.6), the colour sum (§3.9) and fog (§3.10) are the caller's.
    ///
    /// ```
    /// use illum_shading::{shade, Light, Material, Settings, SurfacePoint, Vec3A};
    /// // GL's defaults: global ambient 0.2, material a = 0.2, d = 0.8, s = 0; light 0 white
    /// // from +z. Head-on: 0.2·0.2 + 0.8·1 = 0.84.
    /// let settings = Settings::gl(Vec3A::splat(0.2));
    /// let m = Material::colors(Vec3A::splat(0.2), Vec3A::splat(0.8), Vec3A::ZERO, 0.0);
    /// let light0 = Light::directional(-Vec3A::Z, Vec3A::ONE);
    /// let p = SurfacePoint::new(Vec3A::new(0.0, 0.0, -5.0), Vec3A::Z, Vec3A::Z);
    /// let c = shade(&settings, &m, &[light0], &p, |_, _| 1.0).color();
    /// assert!((c.x - 0.84).abs() < 1e-6);
    /// ```
    #[must_use]
    pub fn gl(global_ambient: Vec3A) -> Settings {
        Settings::new(Model::Gl, global_ambient)
    }
}

/// The geometry of one shaded point: position, normal and view vector, all in one space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Position `P`.
    pub p: Vec3A,
    /// Unit normal `N`, on the side being shaded.
    pub n: Vec3A,
    /// Unit vector `V` towards the viewer.
    pub v: Vec3A,
}

impl SurfacePoint {
    /// A point with normal `n` and view vector `v` as given.
    #[must_use]
    pub fn new(p: Vec3A, n: Vec3A, v: Vec3A) -> SurfacePoint {
        SurfacePoint { p, n, v }
    }

    /// A point shaded on the side that faces the viewer: `n` is negated when `n·v < 0`, so a
    /// plane or an open mesh looks the same from both sides.
    ///
    /// ```
    /// use illum_shading::{SurfacePoint, Vec3A};
    /// let sp = SurfacePoint::facing(Vec3A::ZERO, Vec3A::Z, -Vec3A::Z);
    /// assert_eq!(sp.n, -Vec3A::Z);
    /// ```
    #[must_use]
    pub fn facing(p: Vec3A, n: Vec3A, v: Vec3A) -> SurfacePoint {
        let n = if n.dot(v) < 0.0 { -n } else { n };
        SurfacePoint { p, n, v }
    }
}

/// The shaded colour split into its terms. [`Shade::color`] is their sum.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Shade {
    /// `E`, the material's emission.
    pub emission: Vec3A,
    /// `k_a I_a O_d` plus each light's attenuated own ambient.
    pub ambient: Vec3A,
    /// The Lambert terms of all lights.
    pub diffuse: Vec3A,
    /// The specular terms of all lights.
    pub specular: Vec3A,
}

impl Shade {
    /// The colour: `emission + ambient + diffuse + specular`, in that order.
    #[must_use]
    #[inline]
    pub fn color(&self) -> Vec3A {
        self.emission + self.ambient + self.diffuse + self.specular
    }
}

/// Every number one light contributes at one point: what `illum explain` prints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTerms {
    /// The light's index in the slice given to [`shade_each`].
    pub index: usize,
    /// Direction `L`, distance `d`, `f_att`, spot factor.
    pub sample: LightSample,
    /// `N·L`, unclamped.
    pub n_dot_l: f32,
    /// `R` (Phong) or `H` (Blinn-Phong, `gl`); zero for the ambient and Lambert models.
    pub mirror: Vec3A,
    /// `R·V` or `N·H`, unclamped.
    pub cos_spec: f32,
    /// The specular factor `S = max(·, 0)^n`, 0 where `N·L ≤ 0`.
    pub spec: f32,
    /// `k_s`, or `W(θ)` with a Fresnel specular weight.
    pub specular_weight: Vec3A,
    /// The fraction of the light that reaches the point (shadows), or `None` when it was not
    /// asked because the light cannot light the point directly (`N·L ≤ 0`, or a zero factor).
    pub visibility: Option<f32>,
    /// `f_att · spot · k_a I_a,l O_d`.
    pub ambient: Vec3A,
    /// `f_att · spot · visibility · I_p k_d O_d max(N·L, 0)`.
    pub diffuse: Vec3A,
    /// `f_att · spot · visibility · I_p k_s O_s S`.
    pub specular: Vec3A,
}

/// Shade one point: the lecture's lighting equation summed over `lights`.
///
/// `visible(i, sample)` is asked, for each light `i` that can light the point directly, which
/// fraction of it arrives (1 = unoccluded, 0 = in shadow); it scales that light's diffuse and
/// specular terms, not its ambient. Pass `|_, _| 1.0` for no shadows.
///
/// ```
/// use illum_shading::{shade, Attenuation, Light, Material, Model, Settings, SurfacePoint, Vec3A};
/// // A point on a plane z = 0, light at (0, 3, 4) — d = 5, N·L = 0.8 — with 1/(d + d0), d0 = 5:
/// // I = k_a I_a + I_p k_d N·L / (d + d0) = 0.1 + 0.5·0.8/10 = 0.14
/// let light = Light::point(Vec3A::new(0.0, 3.0, 4.0), Vec3A::ONE)
///     .with_attenuation(Attenuation::Elementary { d0: 5.0 });
/// let m = Material::lecture(0.1, 0.5, 0.0, 1.0, Vec3A::ONE);
/// let sp = SurfacePoint::new(Vec3A::ZERO, Vec3A::Z, Vec3A::Z);
/// let c = shade(&Settings::new(Model::Lambert, Vec3A::ONE), &m, &[light], &sp, |_, _| 1.0).color();
/// assert!((c.x - 0.14).abs() < 1e-6);
/// ```
#[must_use]
#[inline]
pub fn shade<F>(
    settings: &Settings,
    material: &Material,
    lights: &[Light],
    point: &SurfacePoint,
    visible: F,
) -> Shade
where
    F: FnMut(usize, &LightSample) -> f32,
{
    shade_each(settings, material, lights, point, visible, |_| {})
}

/// [`shade`], also handing each light's [`LightTerms`] to `record` — the same computation, so
/// an explanation always matches the render.
#[inline]
pub fn shade_each<F, R>(
    settings: &Settings,
    material: &Material,
    lights: &[Light],
    point: &SurfacePoint,
    mut visible: F,
    mut record: R,
) -> Shade
where
    F: FnMut(usize, &LightSample) -> f32,
    R: FnMut(&LightTerms),
{
    let mut out = Shade {
        emission: material.emission,
        ambient: ambient(material.k_a, settings.ambient, material.o_d),
        diffuse: Vec3A::ZERO,
        specular: Vec3A::ZERO,
    };
    for (index, light) in lights.iter().enumerate() {
        let t = light_terms(settings, material, light, index, point, &mut visible);
        out.ambient += t.ambient;
        out.diffuse += t.diffuse;
        out.specular += t.specular;
        record(&t);
    }
    out
}

#[inline]
fn light_terms<F>(
    settings: &Settings,
    m: &Material,
    light: &Light,
    index: usize,
    point: &SurfacePoint,
    visible: &mut F,
) -> LightTerms
where
    F: FnMut(usize, &LightSample) -> f32,
{
    let sample = light.sample(point.p);
    let scale = sample.f_att * sample.spot;
    let n_dot_l = point.n.dot(sample.l);
    let lit = n_dot_l > 0.0 && scale > 0.0;

    // The formulas the batched kernel runs, on one point: R·V and N·H from dot products, the
    // exponent raised as `Exponent` says. `R` and `H` themselves are only for the record.
    let (n_dot_v, l_dot_v) = (point.n.dot(point.v), sample.l.dot(point.v));
    let exponent = Exponent::of(m.n);
    let (mirror, cos_spec, spec) = match settings.model {
        Model::Ambient | Model::Lambert => (Vec3A::ZERO, 0.0, 0.0),
        Model::Phong => {
            let cos = r_dot_v(n_dot_l, n_dot_v, l_dot_v);
            (
                reflect(point.n, sample.l),
                cos,
                phong(n_dot_l, cos, &exponent),
            )
        }
        Model::BlinnPhong | Model::Gl => {
            let cos = n_dot_h(n_dot_l, n_dot_v, l_dot_v);
            (
                halfway(sample.l, point.v),
                cos,
                blinn_phong(n_dot_l, cos, &exponent),
            )
        }
    };
    let specular_weight = match settings.specular_weight {
        SpecularWeight::Constant => m.k_s,
        SpecularWeight::Fresnel => Vec3A::splat(schlick(n_dot_l, schlick_f0(1.0, m.ior))),
    };

    let visibility = if lit && settings.model != Model::Ambient {
        Some(visible(index, &sample))
    } else {
        None
    };
    let direct = scale * visibility.unwrap_or(0.0);
    let ambient = scale * light.ambient * m.k_a * m.o_d;
    let diffuse = if settings.model == Model::Ambient {
        Vec3A::ZERO
    } else {
        direct * light.diffuse * m.k_d * m.o_d * lambert(n_dot_l)
    };
    let specular = direct * light.specular * specular_weight * m.o_s * spec;
    LightTerms {
        index,
        sample,
        n_dot_l,
        mirror,
        cos_spec,
        spec,
        specular_weight,
        visibility,
        ambient,
        diffuse,
        specular,
    }
}
