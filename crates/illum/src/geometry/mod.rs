//! Shapes and their intersection with rays.

mod aabb;
mod bvh;
mod mesh;
mod plane;
mod ray;
mod sphere;
mod tessellate;
mod triangle;
pub(crate) mod wide;

pub use aabb::Aabb;
pub use bvh::Bvh;
pub(crate) use bvh::{PacketRays, PACKET_LANES};
pub(crate) use mesh::Faces;
pub use mesh::{Face, Mesh, MeshHit, MeshTriangle, Transform};
pub use plane::Plane;
pub use ray::Ray;
pub use sphere::Sphere;
pub use tessellate::{displaced_sphere_obj, uv_sphere};
pub use triangle::{RayShear, TriangleHit};

use crate::texture::SurfaceUv;
use glam::{Vec2, Vec3A};
use std::sync::Arc;

/// A shape that rays can hit.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
    /// A triangle mesh (shared: several objects may use one).
    Mesh(Arc<Mesh>),
}

/// Where a ray meets a shape: the ray parameter and, for meshes, which triangle where.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapeHit {
    /// Ray parameter.
    pub t: f32,
    /// Triangle index (meshes; 0 otherwise).
    pub triangle: u32,
    /// Barycentric weight of the triangle's second vertex.
    pub u: f32,
    /// Barycentric weight of its third vertex.
    pub v: f32,
}

impl ShapeHit {
    /// A hit at `t` on a sphere or a plane (no triangle, no barycentrics).
    #[must_use]
    #[inline(always)]
    pub(crate) const fn at(t: f32) -> ShapeHit {
        ShapeHit {
            t,
            triangle: 0,
            u: 0.0,
            v: 0.0,
        }
    }
}

impl From<MeshHit> for ShapeHit {
    #[inline(always)]
    fn from(h: MeshHit) -> ShapeHit {
        ShapeHit {
            t: h.t,
            triangle: h.triangle,
            u: h.u,
            v: h.v,
        }
    }
}

/// A plane's texture axes ([`Shape::surface_uv`]): e_u = N × a (a = −y when |N_z| > 0.9,
/// else +z), e_v = N × e_u.
#[must_use]
pub fn plane_axes(n: Vec3A) -> (Vec3A, Vec3A) {
    let a = if n.z.abs() > 0.9 { -Vec3A::Y } else { Vec3A::Z };
    let e_u = n.cross(a).normalize();
    (e_u, n.cross(e_u))
}

impl Shape {
    /// The nearest hit in (`t_min`, `t_max`).
    #[must_use]
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<ShapeHit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max).map(ShapeHit::at),
            Shape::Plane(p) => p.intersect(ray, t_min, t_max).map(ShapeHit::at),
            Shape::Mesh(m) => m.intersect(ray, t_min, t_max).map(ShapeHit::from),
        }
    }

    /// Whether the shape lies along the ray within (`t_min`, `t_max`).
    #[must_use]
    #[inline(always)]
    pub fn occludes(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_min, t_max).is_some(),
            Shape::Plane(p) => p.intersect(ray, t_min, t_max).is_some(),
            Shape::Mesh(m) => m.occludes(ray, t_min, t_max),
        }
    }

    /// The outward geometric unit normal at a hit point `p`.
    #[must_use]
    #[inline]
    pub fn normal_at(&self, p: Vec3A, hit: &ShapeHit) -> Vec3A {
        match self {
            Shape::Sphere(s) => s.normal_at(p),
            Shape::Plane(pl) => pl.normal,
            Shape::Mesh(m) => m.face_normals[hit.triangle as usize],
        }
    }

    /// Where a point `p` of the shape lies in texture space, with the tangent frame when
    /// `tangents` is asked for (docs/scene-format.md, "Textures"); `n` is the unit shading
    /// normal on the outside (a mesh's interpolated one). `None` for a mesh triangle without
    /// texture coordinates.
    ///
    /// * **Sphere**, centre c, radius r, d = (p − c)/r: u = ½ + atan2(d_x, d_z)/2π (u = ½
    ///   faces +z, rising towards +x), v = ½ + asin(d_y)/π (1 at the +y pole); T = (d_z, 0,
    ///   −d_x) normalised, B = N × T; ρ = 1/(2π² r² sin θ), sin θ = √(1 − d_y²).
    /// * **Plane** through q with normal N: e_u = N × a with a = −y when |N_z| > 0.9, else +z,
    ///   normalised; e_v = N × e_u; u = e_u·(p − q), v = e_v·(p − q): one repeat per world
    ///   unit (`-s` scales). The floor y = 0 (N = +y) has e_u = +x, e_v = −z; a wall facing +z
    ///   has e_u = +x, e_v = +y. ρ = 1.
    /// * **Mesh**: [`Mesh::surface_uv`].
    ///
    /// ```
    /// use illum::geometry::{Plane, Shape, ShapeHit, Sphere};
    /// use glam::{Vec2, Vec3A};
    /// let hit = ShapeHit { t: 1.0, triangle: 0, u: 0.0, v: 0.0 };
    /// let s = Shape::Sphere(Sphere { center: Vec3A::ZERO, radius: 2.0 });
    /// let at = s.surface_uv(Vec3A::new(0.0, 0.0, 2.0), &hit, Vec3A::Z, true).unwrap();
    /// assert_eq!(at.uv, Vec2::new(0.5, 0.5));
    /// assert_eq!((at.tangent, at.bitangent), (Vec3A::X, Vec3A::Y));
    /// let floor = Shape::Plane(Plane { point: Vec3A::ZERO, normal: Vec3A::Y });
    /// let at = floor.surface_uv(Vec3A::new(0.25, 0.0, -3.0), &hit, Vec3A::Y, true).unwrap();
    /// assert_eq!(at.uv, Vec2::new(0.25, 3.0));
    /// ```
    #[must_use]
    pub fn surface_uv(
        &self,
        p: Vec3A,
        hit: &ShapeHit,
        n: Vec3A,
        tangents: bool,
    ) -> Option<SurfaceUv> {
        use std::f32::consts::PI;
        match self {
            Shape::Sphere(s) => {
                let d = ((p - s.center) / s.radius).normalize_or_zero();
                let uv = Vec2::new(
                    0.5 + d.x.atan2(d.z) / (2.0 * PI),
                    0.5 + d.y.clamp(-1.0, 1.0).asin() / PI,
                );
                let sin_theta = (1.0 - d.y * d.y).max(0.0).sqrt().max(1e-3);
                // ∂P/∂u's direction, unit (its length sin θ would fade a normal map towards
                // the poles); zero at the poles themselves, where u has no direction.
                let tangent = Vec3A::new(d.z, 0.0, -d.x).normalize_or_zero();
                Some(SurfaceUv {
                    uv,
                    density: 1.0 / (2.0 * PI * PI * s.radius * s.radius * sin_theta),
                    tangent,
                    bitangent: n.cross(tangent),
                })
            }
            Shape::Plane(pl) => {
                let (e_u, e_v) = plane_axes(pl.normal);
                let q = p - pl.point;
                Some(SurfaceUv {
                    uv: Vec2::new(e_u.dot(q), e_v.dot(q)),
                    density: 1.0,
                    tangent: e_u,
                    bitangent: e_v,
                })
            }
            Shape::Mesh(m) => m.surface_uv(hit.triangle, hit.u, hit.v, n, tangents),
        }
    }

    /// The shape's bounding box; `None` for an unbounded plane.
    #[must_use]
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere(s) => Some(Aabb {
                min: s.center - Vec3A::splat(s.radius),
                max: s.center + Vec3A::splat(s.radius),
            }),
            Shape::Plane(_) => None,
            Shape::Mesh(m) => Some(m.bounds),
        }
    }

    /// A bound on how far the shape reaches from the origin (for epsilon scaling); planes count
    /// by their anchor point.
    #[must_use]
    pub fn extent(&self) -> f32 {
        match self {
            Shape::Sphere(s) => s.center.abs().max_element() + s.radius,
            Shape::Plane(p) => p.point.abs().max_element(),
            Shape::Mesh(m) => m.bounds.min.abs().max(m.bounds.max.abs()).max_element(),
        }
    }
}
