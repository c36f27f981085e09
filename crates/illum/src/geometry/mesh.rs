//! Triangle meshes with per-vertex normals and a BVH.

use super::{Aabb, Bvh, Ray, RayShear};
use crate::texture::SurfaceUv;
use glam::{Mat3A, Vec2, Vec3A, Vec4};
use rayon::prelude::*;
use std::sync::OnceLock;

/// One triangle: position indices, normal indices, and its material (an index into the scene's
/// materials).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshTriangle {
    /// Indices into [`Mesh::positions`].
    pub v: [u32; 3],
    /// Indices into [`Mesh::normals`].
    pub n: [u32; 3],
    /// Index into the scene's materials.
    pub material: u32,
}

/// A triangle as given to [`Mesh::new`]: position indices, optional normal indices (`None`:
/// use smooth normals computed from the faces), and a material index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Face {
    /// Indices into the positions.
    pub v: [u32; 3],
    /// Indices into the normals, if the corners have them.
    pub n: Option<[u32; 3]>,
    /// Index into the scene's materials.
    pub material: u32,
}

/// Where a ray meets a mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshHit {
    /// Ray parameter.
    pub t: f32,
    /// Index into [`Mesh::triangles`].
    pub triangle: u32,
    /// Barycentric weight of the triangle's second vertex.
    pub u: f32,
    /// Barycentric weight of its third vertex.
    pub v: f32,
}

/// A triangle mesh ready for ray casting: world-space positions, unit normals, triangles in
/// BVH leaf order.
#[derive(Clone, Debug)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<Vec3A>,
    /// Unit vertex normals.
    pub normals: Vec<Vec3A>,
    /// Triangles, in the order of the BVH's leaves.
    pub triangles: Vec<MeshTriangle>,
    /// Unit geometric normal of each triangle (`(b − a) × (c − a)`, counter-clockwise front),
    /// zero for a degenerate one.
    pub face_normals: Vec<Vec3A>,
    /// The bounds of all positions.
    pub bounds: Aabb,
    /// Where the mesh came from, for messages and `--dump-scene`.
    pub source: String,
    /// Texture coordinates (OBJ `vt`: v = 0 at the image's bottom row).
    pub texcoords: Vec<Vec2>,
    /// Per triangle (in [`Mesh::triangles`]' order), its corners' indices into
    /// [`Mesh::texcoords`], when every corner had one; empty when the mesh has none.
    pub triangle_texcoords: Vec<Option<[u32; 3]>>,
    /// MikkTSpace tangents of each triangle's corners (xyz, and w the bitangent's sign),
    /// computed the first time a normal or bump map asks.
    tangents: OnceLock<Vec<[Vec4; 3]>>,
    bvh: Bvh,
}

impl PartialEq for Mesh {
    fn eq(&self, other: &Mesh) -> bool {
        self.positions == other.positions
            && self.normals == other.normals
            && self.triangles == other.triangles
            && self.texcoords == other.texcoords
            && self.triangle_texcoords == other.triangle_texcoords
    }
}

/// A mesh as MikkTSpace reads it: triangles of positions, shading normals and (u, v).
struct MikkGeometry<'m> {
    mesh: &'m Mesh,
    out: Vec<[Vec4; 3]>,
}

impl bevy_mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.triangles.len()
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.corners(face as u32)[vert].to_array()
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.mesh.corner_normals(face as u32)[vert].to_array()
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        match self.mesh.triangle_texcoords.get(face).copied().flatten() {
            Some(t) => self.mesh.texcoords[t[vert] as usize].to_array(),
            None => [0.0, 0.0],
        }
    }

    fn set_tangent(
        &mut self,
        tangent_space: Option<bevy_mikktspace::TangentSpace>,
        face: usize,
        vert: usize,
    ) {
        if let Some(t) = tangent_space {
            self.out[face][vert] = Vec4::from_array(t.tangent_encoded());
        }
    }
}

/// Scale, then rotate about x, y and z in that order (degrees), then translate (docs/scene-format.md).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Per-axis scale (all components non-zero).
    pub scale: Vec3A,
    /// Rotation angles about x, y, z in degrees.
    pub rotate: Vec3A,
    /// Translation.
    pub translate: Vec3A,
}

impl Default for Transform {
    fn default() -> Transform {
        Transform {
            scale: Vec3A::ONE,
            rotate: Vec3A::ZERO,
            translate: Vec3A::ZERO,
        }
    }
}

impl Transform {
    /// The linear part `R·S` (rotation after scale).
    #[must_use]
    pub fn linear(&self) -> Mat3A {
        let r = Mat3A::from_rotation_z(self.rotate.z.to_radians())
            * Mat3A::from_rotation_y(self.rotate.y.to_radians())
            * Mat3A::from_rotation_x(self.rotate.x.to_radians());
        r * Mat3A::from_diagonal(self.scale.into())
    }

    /// Transform a point.
    #[must_use]
    pub fn point(&self, p: Vec3A) -> Vec3A {
        self.linear() * p + self.translate
    }
}

impl Mesh {
    /// Build a mesh from positions, optional per-corner normals, and per-triangle materials,
    /// applying `transform`. Corners without a normal (`None` for the triangle) get the
    /// angle-weighted average of the face normals around their position: each face counts with
    /// its interior angle at that vertex (Thürmer and Wüthrich, 1998), which does not depend on
    /// how the surface happens to be triangulated.
    #[must_use]
    pub fn new(
        positions: &[Vec3A],
        normals: &[Vec3A],
        triangles: &[Face],
        transform: &Transform,
        source: String,
    ) -> Mesh {
        Mesh::new_textured(positions, normals, &[], triangles, &[], transform, source)
    }

    /// [`Mesh::new`] with texture coordinates: `face_texcoords[i]` are triangle `i`'s corners'
    /// indices into `texcoords` (or `None`); an empty `face_texcoords` means none at all.
    ///
    /// # Panics
    /// If `face_texcoords` is neither empty nor as long as `triangles`.
    #[must_use]
    pub fn new_textured(
        positions: &[Vec3A],
        normals: &[Vec3A],
        texcoords: &[Vec2],
        triangles: &[Face],
        face_texcoords: &[Option<[u32; 3]>],
        transform: &Transform,
        source: String,
    ) -> Mesh {
        assert!(face_texcoords.is_empty() || face_texcoords.len() == triangles.len());
        let linear = transform.linear();
        let normal_matrix = linear.inverse().transpose();
        // Every per-vertex and per-triangle step below is a parallel map whose elements do not
        // depend on each other, so the mesh is the same on any number of threads.
        let positions: Vec<Vec3A> = positions
            .par_iter()
            .map(|&p| linear * p + transform.translate)
            .collect();
        let mut out_normals: Vec<Vec3A> = normals
            .par_iter()
            .map(|&n| (normal_matrix * n).normalize_or_zero())
            .collect();
        let face = |v: [u32; 3]| {
            let [a, b, c] = v.map(|i| positions[i as usize]);
            (b - a).cross(c - a).normalize_or_zero()
        };
        // Smooth normals for the corners that have none.
        let smooth_base = out_normals.len() as u32;
        let needs_smooth = triangles.iter().any(|t| t.n.is_none());
        if needs_smooth {
            // Each face's weighted normal at its three corners, in parallel; then summed per
            // vertex in face order, so the sums are those of one thread.
            let weighted: Vec<Option<[Vec3A; 3]>> = triangles
                .par_iter()
                .map(|f| {
                    let n = face(f.v);
                    if n == Vec3A::ZERO {
                        return None;
                    }
                    let p = f.v.map(|i| positions[i as usize]);
                    Some([0, 1, 2].map(|k| {
                        let e1 = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                        let e2 = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                        e1.dot(e2).clamp(-1.0, 1.0).acos() * n
                    }))
                })
                .collect();
            let mut acc = vec![Vec3A::ZERO; positions.len()];
            for (f, w) in triangles.iter().zip(&weighted) {
                if let Some(w) = w {
                    for k in 0..3 {
                        acc[f.v[k] as usize] += w[k];
                    }
                }
            }
            out_normals.par_extend(acc.into_par_iter().map(Vec3A::normalize_or_zero));
        }
        // A mirroring transform (negative determinant) reverses the winding, which would turn
        // the face normals inwards; swapping two corners keeps them outward, matching the
        // vertex normals (which the inverse transpose already transforms correctly).
        let mirrored = linear.determinant() < 0.0;
        let tris: Vec<MeshTriangle> = triangles
            .par_iter()
            .map(|f| {
                let mut v = f.v;
                let mut n = f.n.unwrap_or_else(|| f.v.map(|i| smooth_base + i));
                if mirrored {
                    v.swap(1, 2);
                    n.swap(1, 2);
                }
                MeshTriangle {
                    v,
                    n,
                    material: f.material,
                }
            })
            .collect();
        // A zero normal (a zero vn in the file, or a vertex of degenerate faces only) falls back
        // to the face normal at shading time; see `Mesh::shading_normal`.
        let bounds_of = |t: &MeshTriangle| {
            t.v.iter()
                .fold(Aabb::EMPTY, |b, &i| b.grow(positions[i as usize]))
        };
        let tri_bounds: Vec<Aabb> = tris.par_iter().map(bounds_of).collect();
        let bvh = Bvh::build(&tri_bounds);
        let tris: Vec<MeshTriangle> = bvh.order().par_iter().map(|&i| tris[i as usize]).collect();
        let triangle_texcoords = if face_texcoords.iter().any(Option::is_some) {
            bvh.order()
                .par_iter()
                .map(|&i| {
                    face_texcoords[i as usize].map(|mut t| {
                        if mirrored {
                            t.swap(1, 2);
                        }
                        t
                    })
                })
                .collect()
        } else {
            Vec::new()
        };
        let face_normals = tris.par_iter().map(|t| face(t.v)).collect();
        let bounds = positions
            .par_iter()
            .fold(|| Aabb::EMPTY, |b, &p| b.grow(p))
            .reduce(|| Aabb::EMPTY, Aabb::union);
        Mesh {
            positions,
            normals: out_normals,
            triangles: tris,
            face_normals,
            bounds,
            source,
            texcoords: if triangle_texcoords.is_empty() {
                Vec::new()
            } else {
                texcoords.to_vec()
            },
            triangle_texcoords,
            tangents: OnceLock::new(),
            bvh,
        }
    }

    /// Whether some triangle has texture coordinates.
    #[must_use]
    pub fn has_texcoords(&self) -> bool {
        !self.triangle_texcoords.is_empty()
    }

    /// Where barycentrics (`u`, `v`) of `triangle` lie in texture space, for texturing (see
    /// [`SurfaceUv`]): the corners' (u, v) interpolated, the triangle's uv area over its world
    /// area, and, when `tangents` is asked for, the interpolated MikkTSpace tangent and
    /// bitangent `sign · n × t` for the unit shading normal `n`. `None` for a triangle without
    /// texture coordinates.
    ///
    /// ```
    /// use illum::geometry::{Face, Mesh, Transform};
    /// use glam::{Vec2, Vec3A};
    /// // A right triangle of area 2 with uv area 0.5: density 1/4.
    /// let p = [Vec3A::ZERO, Vec3A::new(2.0, 0.0, 0.0), Vec3A::new(0.0, 2.0, 0.0)];
    /// let uv = [Vec2::ZERO, Vec2::X, Vec2::Y];
    /// let f = [Face { v: [0, 1, 2], n: None, material: 0 }];
    /// let m = Mesh::new_textured(&p, &[], &uv, &f, &[Some([0, 1, 2])], &Transform::default(), "t".into());
    /// let at = m.surface_uv(0, 0.5, 0.25, Vec3A::Z, true).unwrap();
    /// assert_eq!(at.uv, Vec2::new(0.5, 0.25));
    /// assert_eq!(at.density, 0.25);
    /// assert!((at.tangent - Vec3A::X).length() < 1e-6 && (at.bitangent - Vec3A::Y).length() < 1e-6);
    /// ```
    #[must_use]
    pub fn surface_uv(
        &self,
        triangle: u32,
        u: f32,
        v: f32,
        n: Vec3A,
        tangents: bool,
    ) -> Option<SurfaceUv> {
        let t = (*self.triangle_texcoords.get(triangle as usize)?)?;
        let [ta, tb, tc] = t.map(|k| self.texcoords[k as usize]);
        let w = 1.0 - u - v;
        let uv = w * ta + u * tb + v * tc;
        let [a, b, c] = self.corners(triangle);
        let world = (b - a).cross(c - a).length();
        let tex = (tb - ta).perp_dot(tc - ta).abs();
        let density = if world > 0.0 { tex / world } else { 0.0 };
        let (tangent, bitangent) = if tangents {
            let [ka, kb, kc] = self.tangents()[triangle as usize];
            let t4 = w * ka + u * kb + v * kc;
            let t = Vec3A::new(t4.x, t4.y, t4.z);
            let sign = if ka.w < 0.0 { -1.0 } else { 1.0 };
            (t, sign * n.cross(t))
        } else {
            (Vec3A::ZERO, Vec3A::ZERO)
        };
        Some(SurfaceUv {
            uv,
            density,
            tangent,
            bitangent,
        })
    }

    /// The MikkTSpace tangents of every triangle's corners, computed once (Mikkelsen, "Simulation
    /// of Wrinkled Surfaces Revisited", 2008; the `bevy_mikktspace` port of the reference code,
    /// which gives the bakers' bytes).
    #[must_use]
    pub fn tangents(&self) -> &[[Vec4; 3]] {
        self.tangents.get_or_init(|| {
            let mut g = MikkGeometry {
                mesh: self,
                out: vec![[Vec4::new(1.0, 0.0, 0.0, 1.0); 3]; self.triangles.len()],
            };
            // The reference implementation fails only on an empty mesh.
            let _ = bevy_mikktspace::generate_tangents(&mut g);
            g.out
        })
    }

    /// Number of BVH nodes.
    #[must_use]
    pub fn bvh_nodes(&self) -> usize {
        self.bvh.node_count()
    }

    /// The closest hit with `t` in (`t_min`, `t_max`).
    #[must_use]
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<MeshHit> {
        let shear = RayShear::new(ray);
        let mut best = None;
        self.bvh.closest(ray, t_min, t_max, |i, t_far| {
            // A zero-area triangle (no face normal) is never hit: sheared into ray space, a
            // collinear one is only nearly degenerate and would be hit along its line.
            if self.face_normals[i as usize] == Vec3A::ZERO {
                return None;
            }
            let t = &self.triangles[i as usize];
            let [a, b, c] = t.v.map(|k| self.positions[k as usize]);
            let h = shear.intersect(a, b, c, t_min, t_far)?;
            best = Some(MeshHit {
                t: h.t,
                triangle: i,
                u: h.u,
                v: h.v,
            });
            Some(h.t)
        });
        best
    }

    /// Whether anything of the mesh lies along the ray within (`t_min`, `t_max`).
    #[must_use]
    #[inline]
    pub fn occludes(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        let shear = RayShear::new(ray);
        self.bvh.any(ray, t_min, t_max, |i| {
            if self.face_normals[i as usize] == Vec3A::ZERO {
                return false;
            }
            let t = &self.triangles[i as usize];
            let [a, b, c] = t.v.map(|k| self.positions[k as usize]);
            shear.intersect(a, b, c, t_min, t_max).is_some()
        })
    }

    /// The three corner positions of a triangle.
    #[must_use]
    #[inline]
    pub fn corners(&self, triangle: u32) -> [Vec3A; 3] {
        self.triangles[triangle as usize]
            .v
            .map(|k| self.positions[k as usize])
    }

    /// The three corner normals of a triangle, each falling back to the face normal if zero.
    #[must_use]
    #[inline]
    pub fn corner_normals(&self, triangle: u32) -> [Vec3A; 3] {
        let f = self.face_normals[triangle as usize];
        self.triangles[triangle as usize].n.map(|k| {
            let n = self.normals[k as usize];
            if n == Vec3A::ZERO {
                f
            } else {
                n
            }
        })
    }

    /// The interpolated unit normal at barycentrics (`u`, `v`) (Phong interpolation), or the
    /// face normal where the interpolation cancels out.
    #[must_use]
    #[inline]
    pub fn shading_normal(&self, triangle: u32, u: f32, v: f32) -> Vec3A {
        let [na, nb, nc] = self.corner_normals(triangle);
        let n = (1.0 - u - v) * na + u * nb + v * nc;
        n.try_normalize()
            .unwrap_or(self.face_normals[triangle as usize])
    }
}
