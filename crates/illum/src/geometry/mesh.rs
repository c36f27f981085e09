//! Triangle meshes with per-vertex normals and a BVH.

use super::bvh::{PacketRays, PACKET_LANES};
use super::triangle::ShearWide;
use super::wide::{self, each_lane, Wide, WithWide, F16};
use super::{Aabb, Bvh, Ray, RayShear};
use crate::texture::SurfaceUv;
use glam::{Mat3A, Vec2, Vec3A, Vec4};
use rayon::prelude::*;
use std::ops::Range;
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

/// Where [`Mesh::from_faces`] reads a mesh's faces, by index.
pub(crate) trait Faces: Sync {
    /// How many faces there are.
    fn count(&self) -> usize;
    /// Face `i`.
    fn face(&self, i: usize) -> Face;
    /// Face `i`'s corners' indices into the texture coordinates, if it has them.
    fn texcoords(&self, i: usize) -> Option<[u32; 3]>;
}

/// Faces in a list, and their texture coordinates in a list as long or empty (none at all),
/// as [`Mesh::new_textured`] takes them.
impl Faces for (&[Face], &[Option<[u32; 3]>]) {
    fn count(&self) -> usize {
        self.0.len()
    }

    fn face(&self, i: usize) -> Face {
        self.0[i]
    }

    fn texcoords(&self, i: usize) -> Option<[u32; 3]> {
        self.1.get(i).copied().flatten()
    }
}

/// Faces per chunk of the smooth normals' sums (48 bytes each: 1.5 MiB a chunk).
const SMOOTH_CHUNK: usize = 1 << 15;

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
        Mesh::from_faces(
            positions,
            normals,
            texcoords,
            &(triangles, face_texcoords),
            transform,
            source,
        )
    }

    /// [`Mesh::new_textured`] over faces read one at a time from `faces`: a loaded model's
    /// triangles become faces as the build reads them, not first a list of their own (a
    /// large model's lists are tens of megabytes, and a fresh process pays a page fault for
    /// every new page).
    pub(crate) fn from_faces(
        positions: &[Vec3A],
        normals: &[Vec3A],
        texcoords: &[Vec2],
        faces: &impl Faces,
        transform: &Transform,
        source: String,
    ) -> Mesh {
        let count = faces.count();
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
        let needs_smooth = (0..count)
            .into_par_iter()
            .any(|i| faces.face(i).n.is_none());
        if needs_smooth {
            // Each face's weighted normal at its three corners, in parallel; then summed per
            // vertex in face order, so the sums are those of one thread. A degenerate face
            // adds zero vectors, which leave every sum as it is (a sum that starts at +0 is
            // never -0, so adding +0 changes no bit).
            let weighted = |i: usize| {
                let f = faces.face(i);
                let n = face(f.v);
                if n == Vec3A::ZERO {
                    return [Vec3A::ZERO; 3];
                }
                let p = f.v.map(|i| positions[i as usize]);
                // The corner angle at k between its two edges, each edge normalised once: the
                // edge into k is the negated edge out of k + 2 (`a - b = -(b - a)`, up to the
                // sign of a zero, which no angle below depends on).
                let out = [0, 1, 2].map(|k| (p[(k + 1) % 3] - p[k]).normalize_or_zero());
                [0, 1, 2].map(|k| {
                    let (e1, e2) = (out[k], -out[(k + 2) % 3]);
                    e1.dot(e2).clamp(-1.0, 1.0).acos() * n
                })
            };
            // In chunks, two buffers in turn: one chunk is summed (one thread) while the next
            // is computed (the others), and no list of every corner is made.
            let mut acc = vec![Vec3A::ZERO; positions.len()];
            let sum = |acc: &mut [Vec3A], chunk: Range<usize>, w: &[[Vec3A; 3]]| {
                for (i, w) in chunk.zip(w) {
                    let f = faces.face(i);
                    for k in 0..3 {
                        acc[f.v[k] as usize] += w[k];
                    }
                }
            };
            let chunks: Vec<Range<usize>> = (0..count)
                .step_by(SMOOTH_CHUNK)
                .map(|start| start..count.min(start + SMOOTH_CHUNK))
                .collect();
            let (mut done, mut next) = (Vec::new(), Vec::new());
            for (i, chunk) in chunks.iter().enumerate() {
                let previous = i.checked_sub(1).map(|p| chunks[p].clone());
                rayon::join(
                    || {
                        if let Some(p) = previous {
                            sum(&mut acc, p, &done);
                        }
                    },
                    || {
                        chunk
                            .clone()
                            .into_par_iter()
                            .map(weighted)
                            .collect_into_vec(&mut next);
                    },
                );
                std::mem::swap(&mut done, &mut next);
            }
            if let Some(last) = chunks.last() {
                sum(&mut acc, last.clone(), &done);
            }
            out_normals.par_extend(acc.into_par_iter().map(Vec3A::normalize_or_zero));
        }
        // A mirroring transform (negative determinant) reverses the winding, which would turn
        // the face normals inwards; swapping two corners keeps them outward, matching the
        // vertex normals (which the inverse transpose already transforms correctly).
        let mirrored = linear.determinant() < 0.0;
        // A zero normal (a zero vn in the file, or a vertex of degenerate faces only) falls back
        // to the face normal at shading time; see `Mesh::shading_normal`. The tree is built
        // over the faces' boxes (the corner swap below does not change a box), and the
        // triangles are then made straight in its leaf order.
        let bvh = Bvh::build_over(
            count,
            |i| {
                let mut v = faces.face(i).v;
                if mirrored {
                    v.swap(1, 2);
                }
                v.iter()
                    .fold(Aabb::EMPTY, |b, &i| b.grow(positions[i as usize]))
            },
            None,
        );
        let tris: Vec<MeshTriangle> = bvh
            .order()
            .par_iter()
            .map(|&i| {
                let f = faces.face(i as usize);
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
        // A face's texture coordinates index `texcoords`: without any, no face has them, and
        // a large untextured model's faces are not all read to find that out.
        let textured = !texcoords.is_empty()
            && (0..count)
                .into_par_iter()
                .any(|i| faces.texcoords(i).is_some());
        let triangle_texcoords = if textured {
            bvh.order()
                .par_iter()
                .map(|&i| {
                    faces.texcoords(i as usize).map(|mut t| {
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

    /// [`Mesh::intersect`] for the rays of `lanes` at once (up to [`PACKET_LANES`]), `rays[k]`
    /// reaching to `t_max[k]`: where lane `k` hits, `t_max[k]` becomes the hit's distance and
    /// `hits[k]` the hit, both what `intersect(&rays[k], t_min, t_max[k])` gives, to the bit;
    /// other lanes are left as they are. The BVH is walked once per sign pattern of the
    /// directions ([`Bvh::closest_packet`]), and each triangle is tested on the lanes that
    /// reach it, in the order the one-ray traversal would test it: all sixteen at once with
    /// [`RayShear::intersect`]'s operations ([`ShearWide`]) when they share its permutation,
    /// else (and for a lane on an edge, which that test decides in double) lane by lane. The
    /// lanes are AVX-512's where the CPU has it, else SSE2's ([`wide::run`]).
    #[inline]
    pub(crate) fn intersect_packet(
        &self,
        rays: &[Ray],
        lanes: u16,
        t_min: f32,
        t_max: &mut [f32; PACKET_LANES],
        hits: &mut [Option<MeshHit>; PACKET_LANES],
    ) {
        wide::run(ClosestWalk {
            mesh: self,
            rays,
            lanes,
            t_min,
            t_max,
            hits,
        });
    }

    /// [`Mesh::occludes`] for the rays of `lanes` at once, `rays[k]` reaching to `t_max[k]`:
    /// the lanes whose ray the mesh blocks, each as `occludes(&rays[k], t_min, t_max[k])`
    /// answers ([`Bvh::any_packet`], triangles as in [`Mesh::intersect_packet`]).
    #[inline]
    pub(crate) fn occludes_packet(
        &self,
        rays: &[Ray],
        lanes: u16,
        t_min: f32,
        t_max: &[f32; PACKET_LANES],
    ) -> u16 {
        wide::run(AnyWalk {
            mesh: self,
            rays,
            lanes,
            t_min,
            t_max,
        })
    }

    /// [`Mesh::intersect_packet`] in lanes `W`.
    #[inline(always)]
    fn closest_walk<W: Wide>(&self, w: ClosestWalk) {
        let Some(last) = w.rays.len().checked_sub(1) else {
            return;
        };
        let (t_min, hits) = (w.t_min, w.hits);
        let packet = PacketRays::new(w.rays);
        let shears: [RayShear; PACKET_LANES] =
            std::array::from_fn(|k| RayShear::new(&w.rays[k.min(last)]));
        let mut reach = F16(*w.t_max);
        let all = w.lanes & (u16::MAX >> (PACKET_LANES - w.rays.len()));
        for lanes in packet.signs(all) {
            let wide = ShearWide::<W>::new(&shears, lanes);
            self.bvh.closest_packet::<W>(
                &packet,
                lanes,
                t_min,
                &mut reach,
                #[inline(always)]
                |i, mask, reach| {
                    if self.face_normals[i as usize] == Vec3A::ZERO {
                        return;
                    }
                    let [a, b, c] = self.corners(i);
                    let one_by_one =
                        |lanes: u16,
                         reach: &mut F16,
                         hits: &mut [Option<MeshHit>; PACKET_LANES]| {
                            for k in each_lane(lanes) {
                                let far = &mut reach.0[k];
                                if let Some(h) = shears[k].intersect(a, b, c, t_min, *far) {
                                    *far = h.t;
                                    hits[k] = Some(MeshHit {
                                        t: h.t,
                                        triangle: i,
                                        u: h.u,
                                        v: h.v,
                                    });
                                }
                            }
                        };
                    let Some(wide) = &wide else {
                        one_by_one(mask, reach, hits);
                        return;
                    };
                    let r = wide.intersect(a, b, c, t_min, W::load(reach));
                    let hit = r.hit & mask;
                    if hit != 0 {
                        let (t, u, v) = (r.t.store(), r.u.store(), r.v.store());
                        for k in each_lane(hit) {
                            reach.0[k] = t.0[k];
                            hits[k] = Some(MeshHit {
                                t: t.0[k],
                                triangle: i,
                                u: u.0[k],
                                v: v.0[k],
                            });
                        }
                    }
                    if r.edge & mask != 0 {
                        one_by_one(r.edge & mask, reach, hits);
                    }
                },
            );
        }
        for (k, t) in w.t_max.iter_mut().enumerate() {
            if all & (1 << k) != 0 {
                *t = reach.0[k];
            }
        }
    }

    /// [`Mesh::occludes_packet`] in lanes `W`.
    #[inline(always)]
    fn any_walk<W: Wide>(&self, w: AnyWalk) -> u16 {
        let Some(last) = w.rays.len().checked_sub(1) else {
            return 0;
        };
        let (t_min, t_max) = (w.t_min, w.t_max);
        let lanes = w.lanes & (u16::MAX >> (PACKET_LANES - w.rays.len()));
        let packet = PacketRays::new(w.rays);
        let shears: [RayShear; PACKET_LANES] =
            std::array::from_fn(|k| RayShear::new(&w.rays[k.min(last)]));
        let wide = ShearWide::<W>::new(&shears, lanes);
        let reach = F16(*t_max);
        let reach_w = W::load(&reach);
        self.bvh.any_packet::<W>(
            &packet,
            lanes,
            t_min,
            &reach,
            #[inline(always)]
            |i, mask| {
                if self.face_normals[i as usize] == Vec3A::ZERO {
                    return 0;
                }
                let [a, b, c] = self.corners(i);
                let (mut blocked, one_by_one) = match &wide {
                    Some(wide) => {
                        let r = wide.intersect(a, b, c, t_min, reach_w);
                        (r.hit & mask, r.edge & mask)
                    }
                    None => (0, mask),
                };
                for k in each_lane(one_by_one) {
                    if shears[k].intersect(a, b, c, t_min, t_max[k]).is_some() {
                        blocked |= 1 << k;
                    }
                }
                blocked
            },
        )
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

/// [`Mesh::intersect_packet`]'s arguments, run in the widest lanes by [`wide::run`].
struct ClosestWalk<'a> {
    mesh: &'a Mesh,
    rays: &'a [Ray],
    lanes: u16,
    t_min: f32,
    t_max: &'a mut [f32; PACKET_LANES],
    hits: &'a mut [Option<MeshHit>; PACKET_LANES],
}

impl WithWide for ClosestWalk<'_> {
    type Output = ();
    #[inline(always)]
    fn with<W: Wide>(self) {
        self.mesh.closest_walk::<W>(self);
    }
}

/// [`Mesh::occludes_packet`]'s arguments, run in the widest lanes by [`wide::run`].
struct AnyWalk<'a> {
    mesh: &'a Mesh,
    rays: &'a [Ray],
    lanes: u16,
    t_min: f32,
    t_max: &'a [f32; PACKET_LANES],
}

impl WithWide for AnyWalk<'_> {
    type Output = u16;
    #[inline(always)]
    fn with<W: Wide>(self) -> u16 {
        self.mesh.any_walk::<W>(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::wide::Sse4;
    use crate::geometry::{uv_sphere, Shape};
    use std::path::Path;
    use std::sync::Arc;

    use crate::test_rng::Rng;

    /// The smooth normals and the triangles of a mesh larger than two chunks of the sums
    /// ([`SMOOTH_CHUNK`]), with degenerate faces (a repeated corner, a zero-length edge), against
    /// the rule written out plainly: each corner's angle (its two edges normalised on their
    /// own) times the face normal, summed over the faces in order and normalised; the
    /// triangles in the leaf order of a tree built over a list of their boxes. Bit for bit,
    /// with and without a mirroring transform.
    #[test]
    fn smooth_normals_and_leaf_order_are_the_plain_rule() {
        let mut rng = Rng(0x5eed_1234_abcd_0001);
        let positions: Vec<Vec3A> = (0..20_000).map(|_| rng.v(10.0)).collect();
        let pick = |rng: &mut Rng| (rng.f() * positions.len() as f32) as u32;
        let faces: Vec<Face> = (0..2 * SMOOTH_CHUNK + 1234)
            .map(|i| {
                let a = pick(&mut rng);
                let b = if i % 97 == 0 { a } else { pick(&mut rng) };
                Face {
                    v: [a, b, pick(&mut rng)],
                    n: None,
                    material: 0,
                }
            })
            .collect();
        for transform in [
            Transform::default(),
            Transform {
                scale: Vec3A::new(-1.0, 2.0, 0.5),
                rotate: Vec3A::new(10.0, 20.0, 30.0),
                translate: Vec3A::new(1.0, 2.0, 3.0),
            },
        ] {
            let m = Mesh::new(&positions, &[], &faces, &transform, "soup".into());
            let moved: Vec<Vec3A> = positions.iter().map(|&p| transform.point(p)).collect();
            let mut sums = vec![Vec3A::ZERO; moved.len()];
            for f in &faces {
                let p = f.v.map(|i| moved[i as usize]);
                let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
                if n == Vec3A::ZERO {
                    continue;
                }
                for k in 0..3 {
                    let e1 = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                    let e2 = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                    sums[f.v[k] as usize] += e1.dot(e2).clamp(-1.0, 1.0).acos() * n;
                }
            }
            let expected: Vec<Vec3A> = sums.iter().map(|s| s.normalize_or_zero()).collect();
            let bits = |v: &[Vec3A]| -> Vec<[u32; 3]> {
                v.iter().map(|n| n.to_array().map(f32::to_bits)).collect()
            };
            assert_eq!(bits(&m.normals), bits(&expected));
            let mirrored = transform.linear().determinant() < 0.0;
            let corners = |f: &Face| {
                let mut v = f.v;
                if mirrored {
                    v.swap(1, 2);
                }
                v
            };
            let boxes: Vec<Aabb> = faces
                .iter()
                .map(|f| {
                    corners(f)
                        .iter()
                        .fold(Aabb::EMPTY, |b, &i| b.grow(moved[i as usize]))
                })
                .collect();
            let order = Bvh::build(&boxes).order().to_vec();
            assert_eq!(m.bvh.order(), &order[..]);
            for (t, &i) in m.triangles.iter().zip(&order) {
                let f = &faces[i as usize];
                assert_eq!(t.v, corners(f));
                assert_eq!(t.n, corners(f)); // smooth normals are numbered as the vertices
            }
        }
    }

    /// A 16 × 16 grid of unit squares in z = 0, two triangles each: rays through its integer
    /// points and along its lines land exactly on shared edges and vertices.
    fn grid() -> Mesh {
        let n = 16u32;
        let positions: Vec<Vec3A> = (0..=n)
            .flat_map(|y| (0..=n).map(move |x| Vec3A::new(x as f32, y as f32, 0.0)))
            .collect();
        let at = |x: u32, y: u32| y * (n + 1) + x;
        let faces: Vec<Face> = (0..n)
            .flat_map(|y| (0..n).map(move |x| (x, y)))
            .flat_map(|(x, y)| {
                let f = |v| Face {
                    v,
                    n: None,
                    material: 0,
                };
                [
                    f([at(x, y), at(x + 1, y), at(x + 1, y + 1)]),
                    f([at(x, y), at(x + 1, y + 1), at(x, y + 1)]),
                ]
            })
            .collect();
        Mesh::new(
            &positions,
            &[],
            &faces,
            &Transform::default(),
            "grid".into(),
        )
    }

    fn bunny() -> Arc<Mesh> {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
        let scene = crate::Scene::load(&root.join("benches/scenes/bunny-4lights-1080p.toml"))
            .unwrap_or_else(|e| panic!("{e}"));
        scene
            .objects
            .iter()
            .find_map(|o| match &o.shape {
                Shape::Mesh(m) => Some(m.clone()),
                _ => None,
            })
            .expect("the bunny")
    }

    /// Packets of up to 16 rays against the bunny, a grid (rays through shared edges and
    /// vertices, and along the axes, whose zero direction components make the slab test's
    /// NaNs) and a sphere: every lane's hit (triangle, t, u, v) and shortened reach are what
    /// the one-ray `intersect` gives it, and every lane's shadow answer is `occludes`'s.
    /// Coherent bundles (a camera's 4 × 4 block), mixed direction signs in one packet, and
    /// random rays are all asked, with infinite, short and zero reaches.
    #[test]
    fn packets_find_the_one_ray_hits() {
        let bunny = bunny();
        let meshes = [
            (bunny.clone(), bunny.bounds),
            (Arc::new(grid()), grid().bounds),
            (
                Arc::new(uv_sphere(Vec3A::new(0.5, -0.25, 0.0), 1.5, 12, 24, 0)),
                Aabb {
                    min: Vec3A::splat(-2.0),
                    max: Vec3A::splat(2.0),
                },
            ),
        ];
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut lanes_seen, mut hits, mut blocked, mut mixed, mut edges) = (0, 0, 0, 0, 0);
        for round in 0..3000 {
            let (mesh, bounds) = &meshes[round % 3];
            let centre = bounds.center();
            let size = (bounds.max - bounds.min).max_element();
            let count = 1 + (round * 7) % PACKET_LANES;
            let eye = centre + rng.v(size * 2.0);
            let rays: Vec<Ray> = (0..count)
                .map(|k| match round % 5 {
                    // A camera's block: neighbouring directions from one eye.
                    0 | 1 => {
                        let aim = centre
                            + rng.v(size * 0.01)
                            + Vec3A::new(k as f32 % 4.0, (k / 4) as f32, 0.0) * size * 0.002;
                        Ray::new(eye, (aim - eye).normalize())
                    }
                    // Straight down onto the grid's integer points and lines: shared edges
                    // and vertices, and direction components of exactly zero.
                    2 if round % 3 == 1 => {
                        let x = (rng.f() * 16.0).floor() + [0.0, 0.5, 1.0][k % 3];
                        let y = (rng.f() * 16.0).floor() + [0.0, 0.5][k % 2];
                        let dir = if k % 4 == 3 {
                            Vec3A::new(1.0, 1.0, -1.0).normalize()
                        } else {
                            -Vec3A::Z
                        };
                        Ray::new(Vec3A::new(x, y, 3.0) - dir * 3.0 + Vec3A::Z * 0.0, dir)
                    }
                    // Axis-aligned rays through the box, either sign.
                    2 => {
                        let axis = k % 3;
                        let mut dir = Vec3A::ZERO;
                        dir[axis] = if rng.f() < 0.5 { 1.0 } else { -1.0 };
                        let o = centre + rng.v(size * 0.5) - dir * size * 2.0;
                        Ray::new(o, dir)
                    }
                    // Anything: mixed signs in one packet.
                    _ => Ray::new(
                        centre + rng.v(size),
                        (rng.v(1.0) + Vec3A::splat(0.01)).normalize(),
                    ),
                })
                .collect();
            let reach: [f32; PACKET_LANES] = std::array::from_fn(|k| match (round + k) % 7 {
                0 => size * rng.f(),
                1 => 0.0,
                _ => f32::INFINITY,
            });
            let t_min = if round % 4 == 0 { size * 1e-3 } else { 0.0 };
            let (mut t, mut got) = (reach, [None; PACKET_LANES]);
            let live = (rng.f() * 65536.0) as u16 | 1;
            let traced = if round % 2 == 0 { u16::MAX } else { live };
            mesh.intersect_packet(&rays, traced, t_min, &mut t, &mut got);
            let stopped = mesh.occludes_packet(&rays, live, t_min, &reach);
            // The baseline lanes too, whichever `wide::run` chose on this CPU.
            let (mut t_sse, mut got_sse) = (reach, [None; PACKET_LANES]);
            mesh.closest_walk::<Sse4>(ClosestWalk {
                mesh,
                rays: &rays,
                lanes: traced,
                t_min,
                t_max: &mut t_sse,
                hits: &mut got_sse,
            });
            let stopped_sse = mesh.any_walk::<Sse4>(AnyWalk {
                mesh,
                rays: &rays,
                lanes: live,
                t_min,
                t_max: &reach,
            });
            assert_eq!(
                (got_sse, t_sse),
                (got, t),
                "round {round}: SSE2 and {}",
                wide::instruction_set()
            );
            assert_eq!(
                stopped_sse,
                stopped,
                "round {round}: SSE2 and {}",
                wide::instruction_set()
            );
            let signs = PacketRays::new(&rays)
                .signs(u16::MAX >> (16 - count))
                .count();
            mixed += usize::from(signs > 1);
            for (k, ray) in rays.iter().enumerate() {
                let expected = if traced & (1 << k) != 0 {
                    mesh.intersect(ray, t_min, reach[k])
                } else {
                    None
                };
                assert_eq!(
                    got[k], expected,
                    "round {round} lane {k}: {ray:?} to {}",
                    reach[k]
                );
                assert_eq!(
                    t[k],
                    expected.map_or(reach[k], |h| h.t),
                    "round {round} lane {k}"
                );
                let occluded = live & (1 << k) != 0 && mesh.occludes(ray, t_min, reach[k]);
                assert_eq!(
                    stopped & (1 << k) != 0,
                    occluded,
                    "round {round} lane {k}: {ray:?}"
                );
                lanes_seen += 1;
                hits += usize::from(expected.is_some());
                blocked += usize::from(occluded);
                // A hit on a shared edge: a barycentric weight of exactly zero.
                edges += usize::from(
                    expected.is_some_and(|h| h.u == 0.0 || h.v == 0.0 || h.u + h.v == 1.0),
                );
            }
            for (k, &g) in got.iter().enumerate().skip(count) {
                assert_eq!(g, None, "lane {k} past the rays");
            }
        }
        // Each kind of case, in numbers: the test sees a lane that goes wrong either way.
        assert!(lanes_seen > 20_000, "{lanes_seen}");
        assert!(
            hits > lanes_seen / 5 && hits < lanes_seen * 4 / 5,
            "{hits} of {lanes_seen}"
        );
        assert!(blocked > lanes_seen / 10, "{blocked}");
        assert!(mixed > 500, "{mixed} packets of mixed signs");
        assert!(edges > 500, "{edges} hits on edges");
    }
}
