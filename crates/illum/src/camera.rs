//! Cameras: where primary rays start and which way they go.

use crate::geometry::Ray;
use glam::Vec3A;

/// Perspective or orthographic projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Rays from the eye through the image plane.
    Perspective {
        /// Vertical field of view in degrees, in (0, 180).
        fov_y: f32,
    },
    /// Parallel rays along the view direction.
    Orthographic {
        /// Height of the view in world units (the width follows the aspect ratio).
        height: f32,
    },
}

/// A camera in world space (right-handed, y up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The projection.
    pub projection: Projection,
    /// The eye position.
    pub eye: Vec3A,
    /// The point looked at.
    pub look_at: Vec3A,
    /// The up direction (need not be orthogonal to the view direction, only not parallel).
    pub up: Vec3A,
}

impl Default for Camera {
    /// the scene format's (docs/scene-format.md) default: perspective, eye (0, 0, 5), looking at the origin, fov_y 45°.
    fn default() -> Camera {
        Camera {
            projection: Projection::Perspective { fov_y: 45.0 },
            eye: Vec3A::new(0.0, 0.0, 5.0),
            look_at: Vec3A::ZERO,
            up: Vec3A::Y,
        }
    }
}

/// A camera set up for an image of a given size: an orthonormal basis and the half-extent of
/// the view, computed once per render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraFrame {
    /// The eye.
    pub eye: Vec3A,
    /// Unit view direction, `look_at − eye` normalised.
    pub forward: Vec3A,
    /// Unit vector to the right of the image.
    pub right: Vec3A,
    /// Unit vector to the top of the image.
    pub up: Vec3A,
    /// Half the width of the view: `tan(fov/2)·aspect` (perspective, at distance 1) or world units.
    pub half_width: f32,
    /// Half the height of the view.
    pub half_height: f32,
    /// Orthographic projection.
    pub orthographic: bool,
    width: f32,
    height: f32,
}

impl Camera {
    /// The frame for an image of `width × height` pixels.
    #[must_use]
    pub fn frame(&self, width: u32, height: u32) -> CameraFrame {
        let forward = (self.look_at - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let aspect = width as f32 / height as f32;
        let (half_height, orthographic) = match self.projection {
            Projection::Perspective { fov_y } => ((fov_y.to_radians() * 0.5).tan(), false),
            Projection::Orthographic { height } => (height * 0.5, true),
        };
        CameraFrame {
            eye: self.eye,
            forward,
            right,
            up,
            half_width: half_height * aspect,
            half_height,
            orthographic,
            width: width as f32,
            height: height as f32,
        }
    }
}

impl CameraFrame {
    /// The ray cone of one of a pixel's `samples` × `samples` samples, for the texture
    /// footprint ([`footprint`](crate::texture::footprint)): a sample is 2·h/(H·N) wide
    /// (h the half height of the view, H the image height in pixels), at distance 1 in
    /// perspective, where it is the cone's spread angle (Akenine-Möller et al.'s γ), or
    /// everywhere in orthographic, where it is the cone's constant width.
    ///
    /// ```
    /// use illum::camera::{Camera, Projection};
    /// use glam::Vec3A;
    /// let cam = Camera { projection: Projection::Orthographic { height: 8.0 }, ..Camera::default() };
    /// let c = cam.frame(960, 540).sample_cone(2);
    /// assert_eq!((c.width, c.spread), (8.0 / 1080.0, 0.0));
    /// ```
    #[must_use]
    pub fn sample_cone(&self, samples: u32) -> crate::texture::footprint::Cone {
        let size = 2.0 * self.half_height / (self.height * samples.max(1) as f32);
        if self.orthographic {
            crate::texture::footprint::Cone {
                width: size,
                spread: 0.0,
            }
        } else {
            crate::texture::footprint::Cone {
                width: 0.0,
                spread: size,
            }
        }
    }

    /// The ray through image position (`x`, `y`) in pixels, (0, 0) the top-left corner of the
    /// image: pixel (i, j)'s centre is (i + 0.5, j + 0.5). Its direction is a unit vector.
    #[must_use]
    #[inline]
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        let sx = (2.0 * x / self.width - 1.0) * self.half_width;
        let sy = (1.0 - 2.0 * y / self.height) * self.half_height;
        if self.orthographic {
            Ray::new(self.eye + sx * self.right + sy * self.up, self.forward)
        } else {
            Ray::new(
                self.eye,
                (self.forward + sx * self.right + sy * self.up).normalize(),
            )
        }
    }
}
