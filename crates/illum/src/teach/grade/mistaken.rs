//! [`Mistaken`]: the lecture's equation with the shading mistakes of the catalogue in it, as
//! an implementation of the integrator's [`Shading`] parameter.

use super::catalogue::{Mistake, Variant};
use crate::geometry::{Shape, ShapeHit};
use crate::integrator::Shading;
use illum_shading::{
    ambient, lambert, n_dot_h, r_dot_v, schlick, schlick_f0, Attenuation, Exponent, Light,
    LightKind, LightSample, Material, Model, PointBatch, Record, Settings, Shade, SpecularWeight,
    SurfacePoint, Vec3A, Visibility,
};

/// The shading of a [`Variant`]: the lecture's equation point by point, term by term as
/// [`illum_shading::shade_each`] writes it, each catalogued shading mistake in place of the
/// right formula where the variant has it. Without mistakes it is the lecture's equation
/// (`tests/grading.rs` holds it to the render's bytes).
///
/// Shadow rays follow the scene format's rule with the variant's own vectors: one is cast
/// where `N·L > 0`, none elsewhere, so a term a mistake makes where `N·L ≤ 0` (a negative
/// diffuse, a highlight behind the surface) is not shadowed.
#[derive(Clone, Debug, Default)]
pub struct Mistaken {
    flags: Flags,
}

#[derive(Clone, Copy, Debug, Default)]
#[allow(
    clippy::struct_excessive_bools,
    reason = "one switch per catalogued mistake"
)]
struct Flags {
    ndotl_not_clamped: bool,
    specular_behind: bool,
    reflect_sign: bool,
    halfway_for_reflect: bool,
    reflect_for_halfway: bool,
    unnormalized: bool,
    light_reversed: bool,
    view_reversed: bool,
    specular_times_od: bool,
    ambient_missing: bool,
    ambient_not_od: bool,
    attenuation_missing: bool,
    attenuation_not_clamped: bool,
    attenuation_on_ambient: bool,
    light_ambient_unattenuated: bool,
    acne: bool,
}

impl Mistaken {
    /// The shading with `variant`'s shading mistakes (its others are not the shading's).
    #[must_use]
    pub fn new(variant: &Variant) -> Mistaken {
        let h = |m| variant.has(m);
        Mistaken {
            flags: Flags {
                ndotl_not_clamped: h(Mistake::NdotlNotClamped),
                specular_behind: h(Mistake::SpecularBehindSurface),
                reflect_sign: h(Mistake::ReflectSign),
                halfway_for_reflect: h(Mistake::HalfwayInsteadOfReflect),
                reflect_for_halfway: h(Mistake::ReflectInsteadOfHalfway),
                unnormalized: h(Mistake::NormalNotNormalized),
                light_reversed: h(Mistake::LightVectorReversed),
                view_reversed: h(Mistake::ViewVectorReversed),
                specular_times_od: h(Mistake::SpecularTimesOd),
                ambient_missing: h(Mistake::AmbientMissing),
                ambient_not_od: h(Mistake::AmbientNotTimesOd),
                attenuation_missing: h(Mistake::AttenuationMissing),
                attenuation_not_clamped: h(Mistake::AttenuationNotClamped),
                attenuation_on_ambient: h(Mistake::AttenuationOnAmbient),
                light_ambient_unattenuated: h(Mistake::LightAmbientNotAttenuated),
                acne: h(Mistake::ShadowAcne),
            },
        }
    }

    /// One point, as [`illum_shading::shade_each`] shades it but with the mistakes.
    fn point<F: FnMut(usize, LightSample) -> f32>(
        &self,
        settings: &Settings,
        m: &Material,
        lights: &[Light],
        point: &SurfacePoint,
        mut visible: F,
    ) -> Shade {
        let f = &self.flags;
        let o_d_ambient = if f.ambient_not_od { Vec3A::ONE } else { m.o_d };
        let k_a = if f.ambient_missing {
            Vec3A::ZERO
        } else {
            m.k_a
        };
        let global = ambient(k_a, settings.ambient, o_d_ambient);
        let mut out = Shade {
            emission: m.emission,
            ambient: if f.attenuation_on_ambient {
                Vec3A::ZERO
            } else {
                global
            },
            diffuse: Vec3A::ZERO,
            specular: Vec3A::ZERO,
        };
        let n = point.n;
        let v = if f.view_reversed { -point.v } else { point.v };
        let exponent = Exponent::of(m.n);
        for (index, light) in lights.iter().enumerate() {
            let mut sample = light.sample(point.p);
            if f.light_reversed {
                // The spot factor from this renderer's L as well: −L'·s with L' = −L.
                if let LightKind::Spot { spot, .. } | LightKind::DirectionalSpot { spot, .. } =
                    light.kind
                {
                    sample.spot = spot.factor(-sample.l);
                }
            }
            if f.attenuation_missing {
                sample.f_att = 1.0;
            } else if f.attenuation_not_clamped {
                if let Attenuation::Clamped { kc, kl, kq } = light.attenuation {
                    sample.f_att = Attenuation::OpenGl { kc, kl, kq }.factor(sample.distance);
                }
            }
            let scale = sample.f_att * sample.spot;
            if f.attenuation_on_ambient {
                out.ambient += scale * global;
            }
            let ambient_scale = if f.light_ambient_unattenuated {
                1.0
            } else {
                scale
            };
            out.ambient += ambient_scale * light.ambient * k_a * o_d_ambient;
            if settings.model == Model::Ambient {
                continue;
            }
            let l = if f.light_reversed {
                -sample.l
            } else {
                sample.l
            };
            let n_dot_l = n.dot(l);
            let lit = n_dot_l > 0.0;
            let diffuse_factor = if f.ndotl_not_clamped {
                n_dot_l
            } else {
                lambert(n_dot_l)
            };
            let (n_dot_v, l_dot_v) = (n.dot(v), l.dot(v));
            let phong = match settings.model {
                Model::Phong => !f.halfway_for_reflect,
                _ => f.reflect_for_halfway,
            };
            let spec = match settings.model {
                Model::Ambient | Model::Lambert => 0.0,
                _ if !lit && !f.specular_behind => 0.0,
                _ => {
                    let cos = if phong {
                        let c = r_dot_v(n_dot_l, n_dot_v, l_dot_v);
                        if f.reflect_sign {
                            -c
                        } else {
                            c
                        }
                    } else {
                        n_dot_h(n_dot_l, n_dot_v, l_dot_v)
                    };
                    exponent.raise(cos.max(0.0))
                }
            };
            if scale <= 0.0 || (diffuse_factor == 0.0 && spec == 0.0) {
                continue;
            }
            let weight = match settings.specular_weight {
                SpecularWeight::Constant => m.k_s,
                SpecularWeight::Fresnel => Vec3A::splat(schlick(n_dot_l, schlick_f0(1.0, m.ior))),
            };
            // As the scene format says, a shadow ray only where N·L > 0 — with this renderer's
            // N and L, towards where it thinks the light is; elsewhere none is cast, so what a
            // mistake lights there is not shadowed.
            let vis = if lit {
                visible(index, LightSample { l, ..sample })
            } else {
                1.0
            };
            let direct = scale * vis;
            let o_s = if f.specular_times_od { m.o_d } else { m.o_s };
            out.diffuse += direct * light.diffuse * m.k_d * m.o_d * diffuse_factor;
            out.specular += direct * light.specular * weight * o_s * spec;
        }
        out
    }
}

impl Shading for Mistaken {
    /// Shadow rays one by one, asked for whichever lights the mistakes light.
    const PACKET_SHADOWS: bool = false;

    fn shade<V: Visibility, R: Record>(
        &self,
        settings: &Settings,
        materials: &[Material],
        lights: &[Light],
        batch: &PointBatch,
        mut visible: V,
        out: &mut [Vec3A],
        record: &mut R,
    ) {
        for (i, out) in out[..batch.len()].iter_mut().enumerate() {
            let m = &materials[batch.material(i) as usize];
            let shade = self.point(settings, m, lights, &batch.point(i), |l, s| {
                visible.fraction(l, i, s)
            });
            record.point(i, &shade);
            *out = shade.color();
        }
    }

    fn normal(&self, shape: &Shape, hit: &ShapeHit, n: Vec3A) -> Vec3A {
        if !self.flags.unnormalized {
            return n;
        }
        match shape {
            // N = P − C, of length r.
            Shape::Sphere(s) => n * s.radius,
            // The interpolated normal's own length, below 1 between unlike vertex normals.
            Shape::Mesh(mesh) => {
                let [a, b, c] = mesh.corner_normals(hit.triangle);
                n * ((1.0 - hit.u - hit.v) * a + hit.u * b + hit.v * c).length()
            }
            Shape::Plane(_) => n,
        }
    }

    fn shadow_offset(&self) -> bool {
        !self.flags.acne
    }
}
