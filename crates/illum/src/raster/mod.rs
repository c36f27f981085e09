//! The z-buffer rasterizer: primary visibility by transform, clip, fill rule and depth test;
//! everything after that by [`Integrator::shade_samples`], the one pixel path the ray caster
//! shades through too.
//!
//! The stages, in the order a triangle meets them (each once per triangle, in `f64`):
//!
//! 1. **Transform** a corner to clip space in the camera's own basis (see `clip.rs`), so a
//!    point lands on exactly the image position whose [`CameraFrame::ray`] passes through it:
//!    pixel (i, j)'s centre is (i + 0.5, j + 0.5), row 0 at the top.
//! 2. **Clip** against the near plane (a triangle that crosses it is cut, not dropped) and a
//!    guard band twice the image's size (which keeps `w > 0` and the coordinates bounded).
//! 3. **Snap** the corners to a fixed-point grid of `2^bits` steps per sample (16 bits, fewer
//!    only for images too large for 64-bit edge functions), so every edge function is exact
//!    and a shared edge is the same line for both its triangles.
//! 4. **Cull** (`render.cull = "back"`) on the sign of the screen-space area, as OpenGL does.
//! 5. **Bin** into tiles of [`TILE`] × [`TILE`] pixels.
//!
//! Then each band of tiles (a row of them), in parallel, tile by tile and each on its own (one
//! writer per pixel, so the same bytes for any thread count): step three integer edge
//! functions across each triangle's bounding box, keep the samples the **top-left rule** gives
//! it (an edge's samples belong to exactly one of the two triangles sharing it), and
//! depth-test the survivors against an `f32` depth buffer of `1/z` (perspective; `−z`
//! orthographic), which is linear in screen space. Only the winning
//! triangle of each sample is interpolated: perspective-correct barycentrics
//! (`λ_i (1/w_i) / Σ λ_j (1/w_j)`), the ray parameter from the interpolated depth, and a
//! [`Hit`] handed to the integrator with the sample's camera ray.
//!
//! So the rasterizer decides primary visibility and rays do the rest: shadows, reflection and
//! refraction are the ray caster's secondary rays, cast in the same scene.

mod clip;
mod scene;

pub use scene::{raster_scene, SPHERE_SLICES, SPHERE_STACKS};

use crate::camera::CameraFrame;
use crate::control::{Cancelled, RenderOptions};
use crate::film::Film;
use crate::geometry::{Shape, ShapeHit};
use crate::integrator::{mean, Integrator, Scratch};
use crate::render::bands::{self, RasterBands};
use crate::scene::{Cull, Scene};
use crate::visibility::Hit;
use clip::{ClipVertex, Clipper, Polygon};
use glam::{DVec3, Vec3A};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Tile side in pixels: the unit of parallel work.
pub const TILE: u32 = 64;

/// The guard band: clip space is cut at `|x|, |y| ≤ GUARD·w`, i.e. one image-width beyond each
/// side. A clipped edge there is never seen.
const GUARD: f64 = 2.0;

/// Sub-sample precision of the fixed-point corners, when the image allows it.
const MAX_SUBSAMPLE_BITS: u32 = 16;

/// The perspective near plane, relative to the scene's size (the ray caster sees everything
/// with `t > 0`; the depth buffer holds `1/z`, whose precision does not depend on `near`).
const NEAR: f64 = 1e-6;

/// "No triangle" in the id buffer.
const NONE: u32 = u32::MAX;

/// A mesh's triangles are set up in parallel in chunks of this many.
const SETUP_CHUNK: usize = 4096;

/// The bits of a triangle id that index within its chunk: room for every triangle a chunk's
/// clipped triangles can fan into.
const ID_BITS: u32 = 15;
const _: () = assert!(SETUP_CHUNK * (clip::MAX_VERTICES - 2) <= 1 << ID_BITS);

/// A tile's triangle loop looks at the cancel flag every this many triangles.
const CANCEL_TRIANGLES: usize = 4096;

/// One triangle ready to draw.
#[derive(Clone, Copy, Debug)]
struct Setup {
    /// Fixed-point corners in the sample grid, counter-clockwise on screen (y down: positive
    /// area).
    p: [[i64; 2]; 3],
    /// `1/(2·area)`, the area in fixed-point units (> 0): corner `i`'s weight is `e_i` times
    /// this.
    inv_area: f64,
    /// Per edge (edge `i` is opposite corner `i`): 0 if it is a top or left edge, −1 if not, so
    /// `e_i + bias_i ≥ 0` is the top-left rule.
    bias: [i64; 3],
    /// Samples covered by the bounding box, inclusive, clamped to the image.
    min: [u32; 2],
    max: [u32; 2],
    /// The depth key is `Σ e_i k_i` (`k_i = key_i / (2·area)`); greater is nearer.
    k: [f32; 3],
    /// Per corner: `h/w` (perspective: `1/z`, 0 at infinity) or the view depth (orthographic).
    q: [f64; 3],
    /// Per corner: the source triangle's barycentrics (u, v).
    uv: [[f64; 2]; 3],
    /// Index into [`Scene::objects`].
    object: u32,
    /// Triangle index within the object's mesh (0 for a plane).
    triangle: u32,
}

impl Setup {
    /// Edge function `i` at fixed-point position (`x`, `y`): for edge a → b,
    /// `(b.x − a.x)(y − a.y) − (b.y − a.y)(x − a.x)`; `e_i / (2·area)` is corner `i`'s
    /// weight.
    #[inline]
    fn edge(&self, i: usize, x: i64, y: i64) -> i64 {
        let a = self.p[(i + 1) % 3];
        let b = self.p[(i + 2) % 3];
        (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
    }
}

/// A tile's sample rectangle, half-open.
#[derive(Clone, Copy, Debug)]
struct TileRect {
    x0: u32,
    y0: u32,
    x1: u32,
    y1: u32,
}

impl TileRect {
    fn width(&self) -> usize {
        (self.x1 - self.x0) as usize
    }
    fn len(&self) -> usize {
        self.width() * (self.y1 - self.y0) as usize
    }
}

/// The view: the camera frame in `f64`, and the map from clip space to the sample grid.
struct View {
    eye: DVec3,
    right: DVec3,
    up: DVec3,
    forward: DVec3,
    inv_half_width: f64,
    inv_half_height: f64,
    orthographic: bool,
    /// Half the sample grid's width and height.
    half_x: f64,
    half_y: f64,
    /// Fixed-point steps per sample.
    one: f64,
}

impl View {
    /// Clip-space coordinates of the homogeneous point (`p`, `h`), carrying barycentrics.
    #[inline]
    fn clip_vertex(&self, p: DVec3, h: f64, uv: [f64; 2]) -> ClipVertex {
        let d = p - h * self.eye;
        let z = d.dot(self.forward);
        ClipVertex {
            x: d.dot(self.right) * self.inv_half_width,
            y: d.dot(self.up) * self.inv_half_height,
            z,
            w: if self.orthographic { h } else { z },
            h,
            u: uv[0],
            v: uv[1],
        }
    }

    /// The fixed-point sample-grid position of a clip-space vertex: `CameraFrame::ray`'s map
    /// `sx = (2x/width − 1)·hw`, `sy = (1 − 2y/height)·hh` inverted, times the grid's scale.
    #[inline]
    fn snap(&self, c: &ClipVertex) -> [i64; 2] {
        let x = (c.x / c.w + 1.0) * self.half_x;
        let y = (1.0 - c.y / c.w) * self.half_y;
        [(x * self.one).round() as i64, (y * self.one).round() as i64]
    }
}

/// The rasterizer set up for one scene: every triangle transformed, clipped, snapped, culled
/// and binned to tiles. Planes are drawn whole (see [`raster_scene`]); spheres must be
/// tessellated first, by [`raster_scene`].
pub struct Rasterizer<'a> {
    scene: &'a Scene,
    frame: CameraFrame,
    /// Samples per pixel side.
    n: u32,
    /// The sample grid.
    width: u32,
    height: u32,
    tiles_x: u32,
    tiles_y: u32,
    /// Fixed-point steps per sample, and half of one.
    one: i64,
    half: i64,
    orthographic: bool,
    /// The triangles in drawing order, in chunks as they were set up (one per
    /// [`SETUP_CHUNK`] triangles of a mesh, one per plane): a chunk's triangle `i` has the id
    /// `chunk << ID_BITS | i` (`Rasterizer::setup`). Joining the chunks into one list cost
    /// the bunny more than setting its triangles up (13 MB copied, on one thread).
    triangles: Vec<Vec<Setup>>,
    /// Per tile, row-major: triangle ids, in drawing order.
    bins: Vec<Vec<u32>>,
}

impl<'a> Rasterizer<'a> {
    /// Set up `scene` for its image size and `image.samples`.
    ///
    /// # Panics
    /// If the scene has a sphere: pass it through [`raster_scene`] first.
    #[must_use]
    pub fn new(scene: &'a Scene) -> Rasterizer<'a> {
        assert!(
            scene
                .objects
                .iter()
                .all(|o| !matches!(o.shape, Shape::Sphere(_))),
            "the rasterizer draws triangles and planes: tessellate spheres with raster_scene first"
        );
        let (w, h) = (scene.image.width, scene.image.height);
        let n = scene.image.samples;
        let frame = scene.camera.frame(w, h);
        let (width, height) = (w * n, h * n);
        let (half_x, half_y) = (f64::from(width) / 2.0, f64::from(height) / 2.0);
        // Keep 2·(2·GUARD·half·one)² — the largest edge value — below 2^62.
        let span = (4.0 * GUARD * half_x.max(half_y)).log2();
        let bits = ((30.0 - span).floor().max(0.0) as u32).min(MAX_SUBSAMPLE_BITS);
        let one = 1i64 << bits;
        let extent = scene
            .objects
            .iter()
            .map(|o| o.shape.extent())
            .fold(scene.camera.eye.abs().max_element(), f32::max);
        let view = View {
            eye: frame.eye.as_dvec3(),
            right: frame.right.as_dvec3(),
            up: frame.up.as_dvec3(),
            forward: frame.forward.as_dvec3(),
            inv_half_width: 1.0 / f64::from(frame.half_width),
            inv_half_height: 1.0 / f64::from(frame.half_height),
            orthographic: frame.orthographic,
            half_x,
            half_y,
            one: one as f64,
        };
        let clipper = Clipper {
            near: if frame.orthographic {
                0.0
            } else {
                NEAR * f64::from(extent.max(1.0))
            },
            guard: GUARD,
        };
        let mut r = Rasterizer {
            scene,
            frame,
            n,
            width,
            height,
            tiles_x: w.div_ceil(TILE),
            tiles_y: h.div_ceil(TILE),
            one,
            half: one / 2,
            orthographic: frame.orthographic,
            triangles: Vec::new(),
            bins: Vec::new(),
        };
        r.triangles = r.set_up(&view, &clipper);
        r.bins = r.bin();
        r
    }

    /// How many triangles are drawn after clipping (a triangle through the near plane can
    /// become several) and culling.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.triangles.iter().map(Vec::len).sum()
    }

    /// Transform, clip, snap and cull every triangle of every object, in object order and
    /// triangle order (the drawing order, which breaks exact depth ties as the ray caster
    /// does: the earlier object wins).
    fn set_up(&self, view: &View, clipper: &Clipper) -> Vec<Vec<Setup>> {
        const CORNERS: [[f64; 2]; 3] = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let mut out = Vec::new();
        for (object, o) in self.scene.objects.iter().enumerate() {
            let object = object as u32;
            match &o.shape {
                Shape::Mesh(mesh) => {
                    let chunks = mesh
                        .triangles
                        .par_chunks(SETUP_CHUNK)
                        .enumerate()
                        .map(|(c, chunk)| {
                            let mut v = Vec::with_capacity(chunk.len());
                            for (i, t) in chunk.iter().enumerate() {
                                let tri = t.v.map(|k| mesh.positions[k as usize].as_dvec3());
                                let clip =
                                    [0, 1, 2].map(|k| view.clip_vertex(tri[k], 1.0, CORNERS[k]));
                                let triangle = (c * SETUP_CHUNK + i) as u32;
                                self.polygon(view, &clipper.clip(clip), object, triangle, &mut v);
                            }
                            v
                        })
                        .collect::<Vec<_>>();
                    out.extend(chunks);
                }
                Shape::Plane(plane) => {
                    // Four triangles from the eye's foot point to the plane's points at
                    // infinity along ±t1, ±t2, counter-clockwise about the normal.
                    let normal = plane.normal.as_dvec3();
                    let point = plane.point.as_dvec3();
                    let foot = view.eye - (view.eye - point).dot(normal) * normal;
                    let t1 = normal.any_orthonormal_vector();
                    let t2 = normal.cross(t1);
                    let dirs = [t1, t2, -t1, -t2];
                    let origin = view.clip_vertex(foot, 1.0, [0.0; 2]);
                    let mut v = Vec::new();
                    for k in 0..4 {
                        let a = view.clip_vertex(dirs[k], 0.0, [0.0; 2]);
                        let b = view.clip_vertex(dirs[(k + 1) % 4], 0.0, [0.0; 2]);
                        self.polygon(view, &clipper.clip([origin, a, b]), object, 0, &mut v);
                    }
                    out.push(v);
                }
                Shape::Sphere(_) => unreachable!("checked in Rasterizer::new"),
            }
        }
        out
    }

    /// Fan a clipped polygon into triangles and set each up.
    fn polygon(
        &self,
        view: &View,
        poly: &Polygon,
        object: u32,
        triangle: u32,
        out: &mut Vec<Setup>,
    ) {
        let vs = &poly.v[..poly.len];
        // The far side: nothing at or behind the eye plane reaches the divide.
        if vs
            .iter()
            .any(|c| c.w.is_nan() || c.w <= 0.0 || !c.x.is_finite() || !c.y.is_finite())
        {
            return;
        }
        let mut snapped = [[0i64; 2]; clip::MAX_VERTICES];
        for (s, c) in snapped.iter_mut().zip(vs) {
            *s = view.snap(c);
        }
        for i in 1..poly.len.saturating_sub(1) {
            let idx = [0, i, i + 1];
            if let Some(s) = self.triangle(
                idx.map(|k| snapped[k]),
                idx.map(|k| &vs[k]),
                object,
                triangle,
            ) {
                out.push(s);
            }
        }
    }

    /// Set up one screen-space triangle: orientation, culling, edges, bounds, depth plane.
    fn triangle(
        &self,
        mut p: [[i64; 2]; 3],
        mut c: [&ClipVertex; 3],
        object: u32,
        triangle: u32,
    ) -> Option<Setup> {
        let area = |p: &[[i64; 2]; 3]| {
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0])
        };
        let mut area2 = area(&p);
        if area2 == 0 {
            return None;
        }
        // With y down, a triangle counter-clockwise as seen (its front) has negative area.
        let front = area2 < 0;
        if self.scene.cull == Cull::Back && !front {
            return None;
        }
        if area2 < 0 {
            p.swap(1, 2);
            c.swap(1, 2);
            area2 = -area2;
        }
        let mut bias = [0i64; 3];
        for (i, b) in bias.iter_mut().enumerate() {
            let a = p[(i + 1) % 3];
            let e = p[(i + 2) % 3];
            let (dx, dy) = (e[0] - a[0], e[1] - a[1]);
            // Top edge: horizontal with the inside below; left edge: going up.
            let top_left = (dy == 0 && dx > 0) || dy < 0;
            *b = if top_left { 0 } else { -1 };
        }
        // The samples whose centres (X·one + half) can lie inside.
        let lo = |v: i64| (v - self.half + self.one - 1).div_euclid(self.one);
        let hi = |v: i64| (v - self.half).div_euclid(self.one);
        let min_x = lo(p[0][0].min(p[1][0]).min(p[2][0])).max(0);
        let max_x = hi(p[0][0].max(p[1][0]).max(p[2][0])).min(i64::from(self.width) - 1);
        let min_y = lo(p[0][1].min(p[1][1]).min(p[2][1])).max(0);
        let max_y = hi(p[0][1].max(p[1][1]).max(p[2][1])).min(i64::from(self.height) - 1);
        if min_x > max_x || min_y > max_y {
            return None;
        }
        let q = c.map(|c| {
            if self.orthographic {
                c.z / c.w
            } else {
                c.h / c.w
            }
        });
        let key = q.map(|q| if self.orthographic { -q } else { q });
        let inv_area = 1.0 / area2 as f64;
        Some(Setup {
            p,
            inv_area,
            bias,
            min: [min_x as u32, min_y as u32],
            max: [max_x as u32, max_y as u32],
            k: key.map(|k| (k * inv_area) as f32),
            q,
            uv: c.map(|c| [c.u, c.v]),
            object,
            triangle,
        })
    }

    /// The triangle whose id is `id` (see the field `triangles`).
    #[inline]
    fn setup(&self, id: u32) -> &Setup {
        &self.triangles[(id >> ID_BITS) as usize][(id & ((1 << ID_BITS) - 1)) as usize]
    }

    /// The sample rectangle of tile `t`.
    fn tile_rect(&self, t: usize) -> TileRect {
        let side = TILE * self.n;
        let (tx, ty) = (t as u32 % self.tiles_x, t as u32 / self.tiles_x);
        TileRect {
            x0: tx * side,
            y0: ty * side,
            x1: ((tx + 1) * side).min(self.width),
            y1: ((ty + 1) * side).min(self.height),
        }
    }

    /// Every triangle into the bins of the tiles its bounding box touches, in drawing order.
    fn bin(&self) -> Vec<Vec<u32>> {
        let side = TILE * self.n;
        let mut bins = vec![Vec::new(); (self.tiles_x * self.tiles_y) as usize];
        for (c, chunk) in self.triangles.iter().enumerate() {
            let first = u32::try_from(c << ID_BITS)
                .expect("at most 2^17 chunks of triangles (536 million triangles)");
            for (i, s) in chunk.iter().enumerate() {
                for ty in s.min[1] / side..=s.max[1] / side {
                    for tx in s.min[0] / side..=s.max[0] / side {
                        bins[(ty * self.tiles_x + tx) as usize].push(first | i as u32);
                    }
                }
            }
        }
        bins
    }

    /// Step the edge functions over triangle `s`'s bounding box within `tile` and call
    /// `fragment(index in the tile, [e0, e1, e2])` for every sample the top-left rule gives it.
    #[inline]
    fn scan(&self, s: &Setup, tile: &TileRect, mut fragment: impl FnMut(usize, [i64; 3])) {
        let x0 = s.min[0].max(tile.x0);
        let x1 = s.max[0].min(tile.x1 - 1);
        let y0 = s.min[1].max(tile.y0);
        let y1 = s.max[1].min(tile.y1 - 1);
        if x0 > x1 || y0 > y1 {
            return;
        }
        let (fx, fy) = (
            i64::from(x0) * self.one + self.half,
            i64::from(y0) * self.one + self.half,
        );
        let mut row = [0i64; 3];
        let mut step_x = [0i64; 3];
        let mut step_y = [0i64; 3];
        for i in 0..3 {
            let a = s.p[(i + 1) % 3];
            let b = s.p[(i + 2) % 3];
            row[i] = s.edge(i, fx, fy) + s.bias[i];
            step_x[i] = -(b[1] - a[1]) * self.one;
            step_y[i] = (b[0] - a[0]) * self.one;
        }
        let stride = tile.width();
        for y in y0..=y1 {
            let mut e = row;
            let base = (y - tile.y0) as usize * stride + (x0 - tile.x0) as usize;
            for i in base..=base + (x1 - x0) as usize {
                if (e[0] | e[1] | e[2]) >= 0 {
                    fragment(i, [e[0] - s.bias[0], e[1] - s.bias[1], e[2] - s.bias[2]]);
                }
                for k in 0..3 {
                    e[k] += step_x[k];
                }
            }
            for k in 0..3 {
                row[k] += step_y[k];
            }
        }
    }

    /// Depth-test every triangle of tile `t`: `ids` gets the nearest triangle of each sample.
    fn visibility(&self, t: usize, depth: &mut Vec<f32>, ids: &mut Vec<u32>) -> TileRect {
        self.visibility_until(t, depth, ids, None)
    }

    /// [`Rasterizer::visibility`], stopping when `cancel` is set (looked at every
    /// [`CANCEL_TRIANGLES`] triangles: a tile may hold millions).
    fn visibility_until(
        &self,
        t: usize,
        depth: &mut Vec<f32>,
        ids: &mut Vec<u32>,
        cancel: Option<&AtomicBool>,
    ) -> TileRect {
        let tile = self.tile_rect(t);
        depth.clear();
        depth.resize(tile.len(), f32::NEG_INFINITY);
        ids.clear();
        ids.resize(tile.len(), NONE);
        for (k, &id) in self.bins[t].iter().enumerate() {
            if k % CANCEL_TRIANGLES == 0 && cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
                break;
            }
            let s = self.setup(id);
            self.scan(s, &tile, |i, e| {
                let key = e[0] as f32 * s.k[0] + e[1] as f32 * s.k[1] + e[2] as f32 * s.k[2];
                if key > depth[i] {
                    depth[i] = key;
                    ids[i] = id;
                }
            });
        }
        tile
    }

    /// The image position of sample (`sx`, `sy`) of the sample grid, computed as the ray
    /// caster computes its sample positions (`x + (a + 0.5)/N`), so the camera ray is the same.
    #[inline]
    fn position(&self, sx: u32, sy: u32) -> (f32, f32) {
        self.sample_position((sx / self.n, sx % self.n), (sy / self.n, sy % self.n))
    }

    /// [`Rasterizer::position`] of sample (`a`, `b`) of pixel (`x`, `y`), for a caller that
    /// has them (four integer divisions a sample were a tenth of a tile's time).
    #[inline]
    fn sample_position(&self, (x, a): (u32, u32), (y, b): (u32, u32)) -> (f32, f32) {
        let step = 1.0 / self.n as f32;
        (
            x as f32 + (a as f32 + 0.5) * step,
            y as f32 + (b as f32 + 0.5) * step,
        )
    }

    /// The hit of triangle `id` at sample (`sx`, `sy`), seen along `ray`: perspective-correct
    /// barycentrics and the ray parameter from the interpolated depth.
    #[inline]
    fn hit(&self, id: u32, sx: u32, sy: u32, ray: &crate::geometry::Ray) -> Option<Hit> {
        let s = self.setup(id);
        let (x, y) = (
            i64::from(sx) * self.one + self.half,
            i64::from(sy) * self.one + self.half,
        );
        let l = [0, 1, 2].map(|i| s.edge(i, x, y) as f64 * s.inv_area);
        let (w, z) = if self.orthographic {
            (l, l[0] * s.q[0] + l[1] * s.q[1] + l[2] * s.q[2])
        } else {
            // λ_i/w_i, normalised: the weights of the corners in space, not on screen.
            let lq = [0, 1, 2].map(|i| l[i] * s.q[i]);
            let sum = lq[0] + lq[1] + lq[2];
            (lq.map(|x| x / sum), 1.0 / sum)
        };
        let t = if self.orthographic {
            z as f32
        } else {
            (z / f64::from(ray.dir.dot(self.frame.forward))) as f32
        };
        if !(t.is_finite() && t > 0.0) {
            return None;
        }
        let u = (w[0] * s.uv[0][0] + w[1] * s.uv[1][0] + w[2] * s.uv[2][0]) as f32;
        let v = (w[0] * s.uv[0][1] + w[1] * s.uv[1][1] + w[2] * s.uv[2][1]) as f32;
        Some(Hit {
            t,
            object: s.object as usize,
            shape: ShapeHit {
                t,
                triangle: s.triangle,
                u,
                v,
            },
        })
    }

    /// What every sample sees, row-major over the sample grid (`width·N × height·N`): the
    /// rasterizer's answer to the ray caster's closest hit for each camera ray.
    #[must_use]
    pub fn hits(&self) -> Vec<Option<Hit>> {
        let tiles: Vec<(TileRect, Vec<Option<Hit>>)> = (0..self.bins.len())
            .into_par_iter()
            .map_init(
                || (Vec::new(), Vec::new()),
                |(depth, ids), t| {
                    let tile = self.visibility(t, depth, ids);
                    let mut out = Vec::with_capacity(tile.len());
                    for sy in tile.y0..tile.y1 {
                        for sx in tile.x0..tile.x1 {
                            let id = ids[out.len()];
                            let (x, y) = self.position(sx, sy);
                            let ray = self.frame.ray(x, y);
                            out.push((id != NONE).then(|| self.hit(id, sx, sy, &ray)).flatten());
                        }
                    }
                    (tile, out)
                },
            )
            .collect();
        self.assemble(tiles, None)
    }

    /// How many triangles cover each sample by the fill rule, before the depth test, row-major
    /// over the sample grid: the test hook for the top-left rule (a pixel on an edge shared by
    /// two triangles counts 1, not 0 or 2).
    #[must_use]
    pub fn coverage(&self) -> Vec<u32> {
        let tiles: Vec<(TileRect, Vec<u32>)> = (0..self.bins.len())
            .into_par_iter()
            .map(|t| {
                let tile = self.tile_rect(t);
                let mut count = vec![0u32; tile.len()];
                for &id in &self.bins[t] {
                    self.scan(self.setup(id), &tile, |i, _| count[i] += 1);
                }
                (tile, count)
            })
            .collect();
        self.assemble(tiles, 0)
    }

    /// Per-tile sample buffers into one row-major sample-grid buffer.
    fn assemble<T: Copy>(&self, tiles: Vec<(TileRect, Vec<T>)>, fill: T) -> Vec<T> {
        let mut out = vec![fill; self.width as usize * self.height as usize];
        for (tile, values) in tiles {
            for (row, chunk) in values.chunks(tile.width()).enumerate() {
                let start = (tile.y0 as usize + row) * self.width as usize + tile.x0 as usize;
                out[start..start + chunk.len()].copy_from_slice(chunk);
            }
        }
        out
    }

    /// Render the image: each band of tiles by `Rasterizer::render_band`, in parallel, into
    /// the film (`render::bands::film`).
    ///
    /// # Errors
    /// [`Cancelled`] if the cancel flag was set before the last tile finished.
    pub fn render(&self, options: &RenderOptions) -> Result<Film, Cancelled> {
        let integrator = Integrator::cancellable(self.scene, options.cancel);
        let bands = RasterBands {
            raster: self,
            integrator: &integrator,
        };
        let (w, h) = (self.scene.image.width, self.scene.image.height);
        bands::film(&bands, w, h, options)
    }

    /// Render band `band`, the image's rows `TILE · band` on (`rows` holds them, whole rows):
    /// tile by tile, the visibility, then the tile's samples shaded together by `integrator`
    /// (made for the same scene: [`Integrator::shade_samples`]) and the `N × N` samples of a
    /// pixel averaged as the ray caster averages them (same positions, same order). Returns
    /// the band's number of rows, or `None` if the cancel flag was set (looked at before each
    /// tile and within its triangle loop).
    pub(crate) fn render_band(
        &self,
        integrator: &Integrator,
        band: usize,
        rows: &mut [Vec3A],
        s: &mut TileScratch,
        options: &RenderOptions,
    ) -> Option<u32> {
        let w = self.scene.image.width;
        let n = self.n;
        let band_h = (rows.len() / w as usize) as u32;
        let tiles_x = self.tiles_x as usize;
        for t in band * tiles_x..(band + 1) * tiles_x {
            if options.cancelled() {
                return None;
            }
            let tile = self.visibility_until(t, &mut s.depth, &mut s.ids, options.cancel);
            let stride = tile.width();
            let (px0, py0) = (tile.x0 / n, tile.y0 / n);
            let (px1, py1) = (tile.x1 / n, tile.y1 / n);
            s.rays.clear();
            s.hits.clear();
            // A sample that sees nothing is shaded as a miss, which reads no ray: it gets a
            // placeholder instead of its camera ray.
            let unused = crate::geometry::Ray {
                origin: Vec3A::ZERO,
                dir: Vec3A::Z,
            };
            for py in py0..py1 {
                for px in px0..px1 {
                    for b in 0..n {
                        for a in 0..n {
                            let (sx, sy) = (px * n + a, py * n + b);
                            let i = (sy - tile.y0) as usize * stride + (sx - tile.x0) as usize;
                            let (ray, hit) = match s.ids[i] {
                                NONE => (unused, None),
                                id => {
                                    let (x, y) = self.sample_position((px, a), (py, b));
                                    let ray = self.frame.ray(x, y);
                                    (ray, self.hit(id, sx, sy, &ray))
                                }
                            };
                            s.hits.push(hit);
                            s.rays.push(ray);
                        }
                    }
                }
            }
            s.shaded.resize(s.rays.len(), Vec3A::ZERO);
            integrator.shade_samples(&s.rays, &s.hits, &mut s.shaded, &mut s.shade);
            let per_pixel = (n * n) as usize;
            let tw = (px1 - px0) as usize;
            // The tile's rows are the band's first rows.
            for (row, samples) in s.shaded.chunks(tw * per_pixel).enumerate() {
                let start = row * w as usize + px0 as usize;
                let out = &mut rows[start..start + tw];
                // One sample is its own mean: without `chunks(1)`, as the ray caster.
                if per_pixel == 1 {
                    out.copy_from_slice(samples);
                } else {
                    for (o, c) in out.iter_mut().zip(samples.chunks(per_pixel)) {
                        *o = mean(c);
                    }
                }
            }
        }
        // A tile stopped part-way has meaningless pixels: never report it done.
        (!options.cancelled()).then_some(band_h)
    }
}

/// A thread's buffers for [`Rasterizer::render_band`], kept across tiles so the hot loop
/// allocates nothing after the first one.
#[derive(Default)]
pub(crate) struct TileScratch {
    depth: Vec<f32>,
    ids: Vec<u32>,
    rays: Vec<crate::geometry::Ray>,
    hits: Vec<Option<Hit>>,
    shaded: Vec<Vec3A>,
    shade: Scratch,
}

/// Render `scene` with the rasterizer: [`raster_scene`], then [`Rasterizer::render`].
///
/// # Errors
/// [`Cancelled`] if the cancel flag was set before the last tile finished.
pub fn render_raster(scene: &Scene, options: &RenderOptions) -> Result<Film, Cancelled> {
    let derived = raster_scene(scene);
    Rasterizer::new(&derived).render(options)
}
