//! Where the viewer is, for the view vector V.

use glam::Vec3A;

/// How the view vector `V` is found at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Viewer {
    /// A viewer at a position: `V = (eye − P)/|eye − P|` per point.
    Local {
        /// The eye position.
        eye: Vec3A,
    },
    /// A viewer infinitely far away: `V` is the same unit vector everywhere. The lecture's
    /// "the light source and the observer are sufficiently far from the object" approximation,
    /// and OpenGL's default (`GL_LIGHT_MODEL_LOCAL_VIEWER` false, `V = (0, 0, 1)` in eye space).
    Infinite {
        /// The unit vector towards the viewer.
        v: Vec3A,
    },
}

impl Viewer {
    /// The unit view vector at `p`.
    ///
    /// ```
    /// use illum_shading::{Viewer, Vec3A};
    /// let local = Viewer::Local { eye: Vec3A::new(0.0, 0.0, 10.0) };
    /// assert_eq!(local.v(Vec3A::new(0.0, 0.0, 2.0)), Vec3A::Z);
    /// let far = Viewer::Infinite { v: Vec3A::Y };
    /// assert_eq!(far.v(Vec3A::new(5.0, 0.0, 2.0)), Vec3A::Y);
    /// ```
    #[must_use]
    #[inline]
    pub fn v(&self, p: Vec3A) -> Vec3A {
        match *self {
            Viewer::Local { eye } => (eye - p).normalize_or(Vec3A::Z),
            Viewer::Infinite { v } => v,
        }
    }
}
