//! Light sources: point, directional and spot.

use crate::attenuation::Attenuation;
use glam::Vec3A;

/// A spot light's cone, as OpenGL defines it (`GL_SPOT_DIRECTION`, `GL_SPOT_CUTOFF`,
/// `GL_SPOT_EXPONENT`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spot {
    /// The unit axis of the cone, the direction the light shines.
    pub direction: Vec3A,
    /// The half-angle of the cone in degrees: [0, 90], or 180 for no cone.
    pub cutoff: f32,
    /// `cos(cutoff)`, precomputed; `-1` for a cutoff of 180 (every direction is inside).
    pub cos_cutoff: f32,
    /// The falloff exponent towards the rim of the cone, [0, 128] in OpenGL.
    pub exponent: f32,
}

impl Spot {
    /// A cone around `direction` (normalised here) with half-angle `cutoff` degrees.
    ///
    /// `cos_cutoff` is exact where the cosine is: 1 at 0° and 0 at 90°. (In f32, `cos` of the
    /// rounded π/2 is −4.4·10⁻⁸, which would let a point exactly at 90° from the axis into a
    /// 90° cone only by a rounding accident; OpenGL 1.5 §2.14.1 compares with cos(c_rl) itself.)
    ///
    /// ```
    /// use illum_shading::{Spot, Vec3A};
    /// assert_eq!(Spot::new(-Vec3A::Z, 90.0, 0.0).cos_cutoff, 0.0);
    /// assert_eq!(Spot::new(-Vec3A::Z, 0.0, 0.0).cos_cutoff, 1.0);
    /// ```
    #[must_use]
    pub fn new(direction: Vec3A, cutoff: f32, exponent: f32) -> Spot {
        let cos_cutoff = if cutoff >= 180.0 {
            -1.0
        } else if cutoff == 90.0 {
            0.0
        } else {
            cutoff.to_radians().cos()
        };
        Spot {
            direction: direction.normalize(),
            cutoff,
            cos_cutoff,
            exponent,
        }
    }

    /// The spot factor for a unit vector `l` from the point towards the light:
    /// `max(−L·s, 0)^exponent` where `−L·s ≥ cos(cutoff)`, else 0; 1 when the cutoff is 180.
    ///
    /// Source: OpenGL 1.5 §2.14.1, `spot_i`.
    ///
    /// ```
    /// use illum_shading::{Spot, Vec3A};
    /// let spot = Spot::new(-Vec3A::Z, 30.0, 2.0);
    /// // on the axis: 1^2 = 1
    /// assert_eq!(spot.factor(Vec3A::Z), 1.0);
    /// // 20° off the axis: cos(20°)^2 = 0.883022
    /// let l = Vec3A::new(20f32.to_radians().sin(), 0.0, 20f32.to_radians().cos());
    /// assert!((spot.factor(l) - 0.883_022).abs() < 1e-6);
    /// // 40° off the axis: outside the 30° cone
    /// let l = Vec3A::new(40f32.to_radians().sin(), 0.0, 40f32.to_radians().cos());
    /// assert_eq!(spot.factor(l), 0.0);
    /// ```
    #[must_use]
    #[inline]
    pub fn factor(&self, l: Vec3A) -> f32 {
        if self.cutoff >= 180.0 {
            return 1.0;
        }
        let c = (-l).dot(self.direction);
        if c < self.cos_cutoff {
            0.0
        } else {
            c.max(0.0).powf(self.exponent)
        }
    }
}

/// Where a light is and how it shines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// A point light at a position, shining in every direction.
    Point {
        /// World-space position.
        position: Vec3A,
    },
    /// An infinitely far light: `L` is the same everywhere and it is never attenuated.
    Directional {
        /// The unit direction the light *travels* (so `L = −direction`).
        direction: Vec3A,
    },
    /// A directional light restricted to a cone: OpenGL's light at infinity (`w = 0`) with a
    /// spot cutoff other than 180. OpenGL 1.5 §2.14.1 defines `spot_i` for every light,
    /// whatever its `w`, from `P_pli V`, which for a light at infinity is the constant
    /// `−L`; so the factor is the same at every point, and either lights everything (the
    /// factor `(−L·s)^exponent`) or nothing. Never attenuated. Mesa does the same.
    DirectionalSpot {
        /// The unit direction the light *travels* (so `L = −direction`).
        direction: Vec3A,
        /// The cone.
        spot: Spot,
    },
    /// A point light restricted to a cone.
    Spot {
        /// World-space position.
        position: Vec3A,
        /// The cone.
        spot: Spot,
    },
}

/// A light source with its colours and attenuation.
///
/// The lecture's `I_p` is the light's intensity; OpenGL splits it into a diffuse and a specular
/// colour, which default to the same value. `ambient` is the light's own contribution to the
/// ambient term (OpenGL `GL_AMBIENT`), attenuated like the rest of the light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Position or direction.
    pub kind: LightKind,
    /// `I_p` for the diffuse term.
    pub diffuse: Vec3A,
    /// `I_p` for the specular term.
    pub specular: Vec3A,
    /// The light's own ambient intensity `I_a,l`.
    pub ambient: Vec3A,
    /// How it falls off with distance (ignored for directional lights).
    pub attenuation: Attenuation,
}

/// What a light does at one point: the direction to it, the distance, and the factors that
/// scale its contribution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightSample {
    /// Unit vector from the point towards the light.
    pub l: Vec3A,
    /// Distance to the light (`f32::INFINITY` for a directional light).
    pub distance: f32,
    /// The attenuation factor (1 for a directional light).
    pub f_att: f32,
    /// The spot factor (1 outside spot lights).
    pub spot: f32,
}

impl Light {
    /// A white-or-coloured point light with intensity `i_p`, no ambient, no attenuation.
    #[must_use]
    pub fn point(position: Vec3A, i_p: Vec3A) -> Light {
        Light::new(LightKind::Point { position }, i_p)
    }

    /// A directional light travelling along `direction` (normalised here).
    #[must_use]
    pub fn directional(direction: Vec3A, i_p: Vec3A) -> Light {
        Light::new(
            LightKind::Directional {
                direction: direction.normalize(),
            },
            i_p,
        )
    }

    /// A spot light at `position` shining along `direction` in a cone of half-angle `cutoff`
    /// degrees with falloff `exponent`.
    #[must_use]
    pub fn spot(
        position: Vec3A,
        direction: Vec3A,
        cutoff: f32,
        exponent: f32,
        i_p: Vec3A,
    ) -> Light {
        Light::new(
            LightKind::Spot {
                position,
                spot: Spot::new(direction, cutoff, exponent),
            },
            i_p,
        )
    }

    /// A directional light travelling along `direction` (normalised here) with OpenGL's spot
    /// cone around `spot_direction`: see [`LightKind::DirectionalSpot`].
    ///
    /// ```
    /// use illum_shading::{Light, Vec3A};
    /// // Light from +z (travelling −z), spot axis −z, cutoff 30°, exponent 2: −L·s = 1 → 1.
    /// let on = Light::directional_spot(-Vec3A::Z, -Vec3A::Z, 30.0, 2.0, Vec3A::ONE);
    /// assert_eq!(on.sample(Vec3A::ZERO).spot, 1.0);
    /// // Spot axis along −x: −L·s = 0 < cos 30°, outside the cone everywhere.
    /// let off = Light::directional_spot(-Vec3A::Z, -Vec3A::X, 30.0, 2.0, Vec3A::ONE);
    /// assert_eq!(off.sample(Vec3A::new(5.0, 1.0, 2.0)).spot, 0.0);
    /// ```
    #[must_use]
    pub fn directional_spot(
        direction: Vec3A,
        spot_direction: Vec3A,
        cutoff: f32,
        exponent: f32,
        i_p: Vec3A,
    ) -> Light {
        Light::new(
            LightKind::DirectionalSpot {
                direction: direction.normalize(),
                spot: Spot::new(spot_direction, cutoff, exponent),
            },
            i_p,
        )
    }

    fn new(kind: LightKind, i_p: Vec3A) -> Light {
        Light {
            kind,
            diffuse: i_p,
            specular: i_p,
            ambient: Vec3A::ZERO,
            attenuation: Attenuation::None,
        }
    }

    /// The same light with another attenuation.
    #[must_use]
    pub fn with_attenuation(mut self, attenuation: Attenuation) -> Light {
        self.attenuation = attenuation;
        self
    }

    /// The same light with its own ambient intensity.
    #[must_use]
    pub fn with_ambient(mut self, ambient: Vec3A) -> Light {
        self.ambient = ambient;
        self
    }

    /// Direction, distance, attenuation and spot factor of this light at point `p`.
    ///
    /// ```
    /// use illum_shading::{Attenuation, Light, Vec3A};
    /// let light = Light::point(Vec3A::new(0.0, 3.0, 4.0), Vec3A::ONE)
    ///     .with_attenuation(Attenuation::Elementary { d0: 5.0 });
    /// let s = light.sample(Vec3A::ZERO);
    /// assert_eq!(s.distance, 5.0);
    /// assert_eq!(s.l, Vec3A::new(0.0, 0.6, 0.8));
    /// assert_eq!(s.f_att, 0.1); // 1/(5 + 5)
    /// ```
    #[must_use]
    #[inline]
    pub fn sample(&self, p: Vec3A) -> LightSample {
        match self.kind {
            LightKind::Directional { direction } => LightSample {
                l: -direction,
                distance: f32::INFINITY,
                f_att: 1.0,
                spot: 1.0,
            },
            LightKind::DirectionalSpot { direction, spot } => LightSample {
                l: -direction,
                distance: f32::INFINITY,
                f_att: 1.0,
                spot: spot.factor(-direction),
            },
            LightKind::Point { position } => {
                let (l, distance) = towards(position, p);
                LightSample {
                    l,
                    distance,
                    f_att: self.attenuation.factor(distance),
                    spot: 1.0,
                }
            }
            LightKind::Spot { position, spot } => {
                let (l, distance) = towards(position, p);
                LightSample {
                    l,
                    distance,
                    f_att: self.attenuation.factor(distance),
                    spot: spot.factor(l),
                }
            }
        }
    }
}

/// Unit vector and distance from `p` to `position`. A point exactly at the light has no
/// direction to it; it gets +z, arbitrary but finite, so nothing downstream sees a NaN.
#[inline]
fn towards(position: Vec3A, p: Vec3A) -> (Vec3A, f32) {
    let to = position - p;
    let distance = to.length();
    if distance > 0.0 && distance.is_finite() {
        (to / distance, distance)
    } else {
        (Vec3A::Z, distance.min(f32::MAX))
    }
}
