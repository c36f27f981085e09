//! Clipping in homogeneous clip space (Sutherland–Hodgman): the near plane, which keeps every
//! vertex in front of the eye (`w > 0`), and a guard band around the image, which bounds the
//! screen coordinates so that the rasterizer's fixed-point edge functions cannot overflow.
//!
//! Clip space here is the view basis of [`crate::camera::CameraFrame`], not OpenGL's matrix
//! stack: for a homogeneous world point `(P, h)` (`h = 1` a point, `h = 0` a point at infinity,
//! i.e. a direction) and `D = P − h·eye`,
//!
//! ```text
//! x = D·right / half_width     y = D·up / half_height     z = D·forward (view depth · h)
//! w = z (perspective)   or   h (orthographic)
//! ```
//!
//! so `x/w, y/w` are the `sx/hw, sy/hh` of `CameraFrame::ray`, in [−1, 1] across the image.

/// Clip-space vertex with the attributes the rasterizer carries through clipping.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct ClipVertex {
    /// `D·right / half_width`.
    pub x: f64,
    /// `D·up / half_height`.
    pub y: f64,
    /// `D·forward`: the view depth times `h`.
    pub z: f64,
    /// The divisor: `z` in perspective, `h` in orthographic.
    pub w: f64,
    /// Homogeneous weight: 1 for a point, 0 for a point at infinity.
    pub h: f64,
    /// Barycentric weight of the source triangle's second corner.
    pub u: f64,
    /// Barycentric weight of its third corner.
    pub v: f64,
}

impl ClipVertex {
    /// `self + t (other − self)`, every component (all are linear in clip space).
    #[inline]
    fn lerp(&self, other: &ClipVertex, t: f64) -> ClipVertex {
        let l = |a: f64, b: f64| a + t * (b - a);
        ClipVertex {
            x: l(self.x, other.x),
            y: l(self.y, other.y),
            z: l(self.z, other.z),
            w: l(self.w, other.w),
            h: l(self.h, other.h),
            u: l(self.u, other.u),
            v: l(self.v, other.v),
        }
    }
}

/// The most vertices a clipped triangle can have: three, plus one per clipping plane.
pub(crate) const MAX_VERTICES: usize = 3 + PLANES;

/// Near, and the four sides of the guard band.
const PLANES: usize = 5;

/// A convex polygon of at most [`MAX_VERTICES`] vertices, kept on the stack.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Polygon {
    /// The vertices, `len` of them used, in the source triangle's winding.
    pub v: [ClipVertex; MAX_VERTICES],
    /// How many are used; 0 if nothing is left.
    pub len: usize,
}

impl Polygon {
    const EMPTY: Polygon = Polygon {
        v: [ClipVertex {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 0.0,
            h: 0.0,
            u: 0.0,
            v: 0.0,
        }; MAX_VERTICES],
        len: 0,
    };

    #[inline]
    fn push(&mut self, c: ClipVertex) {
        debug_assert!(
            self.len < MAX_VERTICES,
            "a clipped triangle has too many vertices"
        );
        self.v[self.len] = c;
        self.len += 1;
    }
}

/// The clipping volume of one camera.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Clipper {
    /// The near plane `z ≥ near·h`: a small positive distance in perspective, 0 (the plane
    /// through the eye, where orthographic rays start) in orthographic.
    pub near: f64,
    /// The guard band: `|x|, |y| ≤ guard·w`. Beyond 1 so that its edges fall outside the image
    /// and never decide a visible pixel.
    pub guard: f64,
}

impl Clipper {
    /// Signed distance of `c` to plane `k`: ≥ 0 inside.
    #[inline]
    fn distance(&self, k: usize, c: &ClipVertex) -> f64 {
        match k {
            0 => c.z - self.near * c.h,
            1 => self.guard * c.w - c.x,
            2 => self.guard * c.w + c.x,
            3 => self.guard * c.w - c.y,
            _ => self.guard * c.w + c.y,
        }
    }

    /// Clip a triangle to the volume. A triangle wholly inside comes back unchanged (no
    /// arithmetic touches it); one wholly outside a plane comes back empty.
    ///
    /// An edge that crosses a plane is cut at a point computed *from its inside end*, whichever
    /// way the polygon runs along it, so the two triangles sharing the edge get bit-identical
    /// new vertices and stay watertight after clipping.
    #[must_use]
    pub fn clip(&self, tri: [ClipVertex; 3]) -> Polygon {
        let mut all_inside = true;
        for k in 0..PLANES {
            let d = tri.map(|c| self.distance(k, &c));
            if d.iter().all(|&d| d < 0.0) {
                return Polygon::EMPTY;
            }
            all_inside &= d.iter().all(|&d| d >= 0.0);
        }
        let mut poly = Polygon::EMPTY;
        for c in tri {
            poly.push(c);
        }
        if all_inside {
            return poly;
        }
        for k in 0..PLANES {
            let mut out = Polygon::EMPTY;
            for i in 0..poly.len {
                let a = poly.v[i];
                let b = poly.v[(i + 1) % poly.len];
                let (da, db) = (self.distance(k, &a), self.distance(k, &b));
                match (da >= 0.0, db >= 0.0) {
                    (true, true) => out.push(b),
                    (true, false) => out.push(a.lerp(&b, da / (da - db))),
                    (false, true) => {
                        out.push(b.lerp(&a, db / (db - da)));
                        out.push(b);
                    }
                    (false, false) => {}
                }
            }
            poly = out;
            if poly.len < 3 {
                return Polygon::EMPTY;
            }
        }
        poly
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(x: f64, y: f64, z: f64) -> ClipVertex {
        ClipVertex {
            x,
            y,
            z,
            w: z,
            h: 1.0,
            u: 0.0,
            v: 0.0,
        }
    }

    const CLIPPER: Clipper = Clipper {
        near: 0.1,
        guard: 2.0,
    };

    #[test]
    fn inside_is_untouched_and_outside_is_empty() {
        let tri = [
            point(0.0, 0.0, 1.0),
            point(0.5, 0.0, 1.0),
            point(0.0, 0.5, 1.0),
        ];
        let p = CLIPPER.clip(tri);
        assert_eq!(p.len, 3);
        assert_eq!(&p.v[..3], &tri);
        let behind = [
            point(0.0, 0.0, -1.0),
            point(0.5, 0.0, -1.0),
            point(0.0, 0.5, -2.0),
        ];
        assert_eq!(CLIPPER.clip(behind).len, 0);
    }

    #[test]
    fn a_triangle_through_the_near_plane_becomes_a_quad_in_front_of_it() {
        // One corner behind the eye: two edges cross z = 0.1, the result has four vertices (all
        // inside the guard band |x|, |y| ≤ 2w).
        let tri = [
            point(0.0, 0.0, -1.0),
            point(0.05, 0.0, 1.0),
            point(0.0, 0.05, 1.0),
        ];
        let p = CLIPPER.clip(tri);
        assert_eq!(p.len, 4);
        for c in &p.v[..p.len] {
            assert!(c.z >= 0.1 - 1e-12, "{c:?}");
        }
    }

    #[test]
    fn shared_edges_get_identical_cut_points() {
        // a is behind the near plane, b in front: both triangles cut a–b from b's side, though
        // one runs a → b and the other b → a.
        let (a, b) = (point(0.03, 0.02, -1.0), point(0.04, -0.03, 2.0));
        let (da, db) = (a.z - 0.1, b.z - 0.1);
        let cut = b.lerp(&a, db / (db - da));
        let left = CLIPPER.clip([a, b, point(-0.05, 0.01, 1.0)]);
        let right = CLIPPER.clip([b, a, point(0.09, 0.01, 1.0)]);
        for p in [left, right] {
            assert!(p.v[..p.len].contains(&cut), "{:?}", &p.v[..p.len]);
        }
    }
}
