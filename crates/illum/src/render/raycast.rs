//! The ray caster: closest hits, shadow rays, and the shading of what a ray sees.

use crate::camera::CameraFrame;
use crate::geometry::{Ray, Shape, ShapeHit};
use crate::scene::{Atmosphere, DepthDistance, Interpolation, Scene, ViewerMode};
use illum_shading::{
    shade_each, LightTerms, Material, Model, Settings, Shade, SurfacePoint, Vec3A,
};

/// The closest intersection of a ray with the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Index into [`Scene::objects`].
    pub object: usize,
    /// For meshes: the triangle and the barycentrics of the hit.
    pub shape: ShapeHit,
}

/// Everything about the shading of one camera sample, for explanations and passes.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The primary ray.
    pub ray: Ray,
    /// What it hit, if anything.
    pub hit: Option<Hit>,
    /// The shaded point (normal on the side facing the ray).
    pub point: Option<SurfacePoint>,
    /// The geometric normal before it was turned towards the ray.
    pub normal: Vec3A,
    /// The terms of the lighting equation.
    pub shade: Shade,
    /// Per-light numbers, in light order.
    pub lights: Vec<LightTerms>,
    /// Distance used by the depth cue or fog (eye-plane or radial).
    pub depth: f32,
    /// `s0` of the depth cue or `f` of fog; 1 without either.
    pub s0: f32,
    /// The colour after lighting (and the per-vertex clamp in `gl`), before the atmosphere.
    pub lit: Vec3A,
    /// The final colour of the sample.
    pub color: Vec3A,
}

/// Traces rays through one scene. Cheap to create; shared by all threads of a render.
pub struct Tracer<'a> {
    scene: &'a Scene,
    frame: CameraFrame,
    /// `V` for an infinite viewer.
    v_infinite: Vec3A,
    /// Offset of secondary-ray origins along the normal, scaled to the scene.
    epsilon: f32,
}

impl<'a> Tracer<'a> {
    /// A tracer for `scene` at its image size.
    #[must_use]
    pub fn new(scene: &'a Scene) -> Tracer<'a> {
        let frame = scene.camera.frame(scene.image.width, scene.image.height);
        let extent = scene
            .objects
            .iter()
            .map(|o| o.shape.extent())
            .fold(scene.camera.eye.abs().max_element(), f32::max);
        Tracer {
            scene,
            frame,
            v_infinite: -frame.forward,
            epsilon: 1e-4 * extent.max(1.0),
        }
    }

    /// The camera frame in use.
    #[must_use]
    pub fn frame(&self) -> &CameraFrame {
        &self.frame
    }

    /// The closest hit along `ray` with `t` in (`t_min`, `t_max`).
    #[must_use]
    #[inline]
    pub fn closest_hit(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        let mut t_far = t_max;
        for (object, o) in self.scene.objects.iter().enumerate() {
            if let Some(h) = o.shape.intersect(ray, t_min, t_far) {
                t_far = h.t;
                best = Some(Hit {
                    t: h.t,
                    object,
                    shape: h,
                });
            }
        }
        best
    }

    /// Whether anything lies along `ray` with `t` in (0, `t_max`).
    #[must_use]
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f32) -> bool {
        self.scene
            .objects
            .iter()
            .any(|o| o.shape.occludes(ray, 0.0, t_max))
    }

    /// The colour of pixel (`x`, `y`): the mean of its N×N regular sub-pixel samples.
    #[must_use]
    pub fn pixel(&self, x: u32, y: u32) -> Vec3A {
        let n = self.scene.image.samples;
        if n == 1 {
            return self.color(x as f32 + 0.5, y as f32 + 0.5);
        }
        let step = 1.0 / n as f32;
        let mut sum = Vec3A::ZERO;
        for b in 0..n {
            for a in 0..n {
                let sx = x as f32 + (a as f32 + 0.5) * step;
                let sy = y as f32 + (b as f32 + 0.5) * step;
                sum += self.color(sx, sy);
            }
        }
        sum / (n * n) as f32
    }

    /// The colour seen at image position (`x`, `y`) in pixels.
    #[must_use]
    #[inline]
    pub fn color(&self, x: f32, y: f32) -> Vec3A {
        self.trace(&self.frame.ray(x, y), false).color
    }

    /// Everything about the sample at image position (`x`, `y`): what `explain` prints. The
    /// colour is the one [`Tracer::color`] returns, computed by the same code.
    #[must_use]
    pub fn sample(&self, x: f32, y: f32) -> Sample {
        self.trace(&self.frame.ray(x, y), true)
    }

    fn trace(&self, ray: &Ray, record: bool) -> Sample {
        let scene = self.scene;
        let Some(hit) = self.closest_hit(ray, 0.0, f32::INFINITY) else {
            return Sample {
                ray: *ray,
                hit: None,
                point: None,
                normal: Vec3A::ZERO,
                shade: Shade::default(),
                lights: Vec::new(),
                depth: f32::INFINITY,
                s0: 1.0,
                lit: scene.image.background,
                color: scene.image.background,
            };
        };
        let object = &scene.objects[hit.object];
        let p = ray.at(hit.t);
        let normal = object.shape.normal_at(p, &hit.shape);
        // Shade the side that faces the ray.
        let facing = if normal.dot(ray.dir) > 0.0 { -1.0 } else { 1.0 };
        let mut lights = Vec::new();
        let (point, shade, lit) = match (&object.shape, scene.shading.interpolation) {
            (Shape::Mesh(mesh), interpolation) => {
                let tri = hit.shape.triangle;
                let material_index = mesh.triangles[tri as usize].material as usize;
                let settings = scene.settings_for(material_index);
                let material = &scene.materials[material_index].material;
                match interpolation {
                    Interpolation::Phong => {
                        let n = facing * mesh.shading_normal(tri, hit.shape.u, hit.shape.v);
                        let point = SurfacePoint::new(p, n, self.view_at(p, ray));
                        let (shade, lit) = self.evaluate(
                            &settings,
                            material,
                            &point,
                            record.then_some(&mut lights),
                        );
                        (point, shade, lit)
                    }
                    Interpolation::Flat => {
                        let [a, b, c] = mesh.corners(tri);
                        let centroid = (a + b + c) / 3.0;
                        let n = facing * normal;
                        let point = SurfacePoint::new(centroid, n, self.view_at(centroid, ray));
                        let (shade, lit) = self.evaluate(
                            &settings,
                            material,
                            &point,
                            record.then_some(&mut lights),
                        );
                        (point, shade, lit)
                    }
                    Interpolation::Gouraud => {
                        let corners = mesh.corners(tri);
                        let normals = mesh.corner_normals(tri);
                        let w = [1.0 - hit.shape.u - hit.shape.v, hit.shape.u, hit.shape.v];
                        let mut shade = Shade::default();
                        let mut lit = Vec3A::ZERO;
                        for k in 0..3 {
                            let vp = SurfacePoint::new(
                                corners[k],
                                facing * normals[k],
                                self.view_at(corners[k], ray),
                            );
                            let (s, l) = self.evaluate(&settings, material, &vp, None);
                            shade.emission += w[k] * s.emission;
                            shade.ambient += w[k] * s.ambient;
                            shade.diffuse += w[k] * s.diffuse;
                            shade.specular += w[k] * s.specular;
                            lit += w[k] * l;
                        }
                        let n = facing * mesh.shading_normal(tri, hit.shape.u, hit.shape.v);
                        (SurfacePoint::new(p, n, self.view_at(p, ray)), shade, lit)
                    }
                }
            }
            _ => {
                let settings = scene.settings_of(object);
                let material = scene.material_of(object);
                let point = SurfacePoint::new(p, facing * normal, self.view_at(p, ray));
                let (shade, lit) =
                    self.evaluate(&settings, material, &point, record.then_some(&mut lights));
                (point, shade, lit)
            }
        };
        let (depth, s0, color) = match &scene.atmosphere {
            None => (self.eye_plane_depth(p), 1.0, lit),
            Some(Atmosphere::DepthCue(cue, distance)) => {
                let z0 = match distance {
                    DepthDistance::EyePlane => self.eye_plane_depth(p),
                    DepthDistance::Radial => (p - self.frame.eye).length(),
                };
                let s0 = cue.s0(z0);
                (z0, s0, s0 * lit + (1.0 - s0) * cue.color)
            }
            Some(Atmosphere::Fog(fog)) => {
                let z = self.eye_plane_depth(p);
                let f = fog.factor(z);
                (z, f, f * lit + (1.0 - f) * fog.color)
            }
        };
        Sample {
            ray: *ray,
            hit: Some(hit),
            point: Some(point),
            normal,
            shade,
            lights,
            depth,
            s0,
            lit,
            color,
        }
    }

    /// `V` at `p`: back along the primary ray for a local viewer (towards the eye in
    /// perspective, the constant view direction in orthographic), the constant for an infinite one.
    #[inline]
    fn view_at(&self, p: Vec3A, ray: &Ray) -> Vec3A {
        match self.scene.shading.viewer {
            ViewerMode::Infinite => self.v_infinite,
            ViewerMode::Local if self.frame.orthographic => -ray.dir,
            ViewerMode::Local => (self.frame.eye - p).normalize_or(-ray.dir),
        }
    }

    /// Shade one point, with shadow rays if the scene asks; returns the terms and the lit colour
    /// (clamped per evaluation under `gl`, as OpenGL clamps per vertex).
    #[inline]
    fn evaluate(
        &self,
        settings: &Settings,
        material: &Material,
        point: &SurfacePoint,
        record: Option<&mut Vec<LightTerms>>,
    ) -> (Shade, Vec3A) {
        let scene = self.scene;
        let origin = point.p + point.n * self.epsilon;
        let shadows = scene.shading.shadows;
        let mut record = record;
        let shade = shade_each(
            settings,
            material,
            &scene.lights,
            point,
            |_, s| {
                if !shadows {
                    return 1.0;
                }
                let t_max = if s.distance.is_finite() {
                    (s.distance - self.epsilon).max(0.0)
                } else {
                    f32::INFINITY
                };
                if self.occluded(&Ray::new(origin, s.l), t_max) {
                    0.0
                } else {
                    1.0
                }
            },
            |t| {
                if let Some(r) = record.as_deref_mut() {
                    r.push(*t);
                }
            },
        );
        let mut lit = shade.color();
        if settings.model == Model::Gl {
            lit = lit.clamp(Vec3A::ZERO, Vec3A::ONE);
        }
        (shade, lit)
    }

    #[inline]
    fn eye_plane_depth(&self, p: Vec3A) -> f32 {
        (p - self.frame.eye).dot(self.frame.forward)
    }
}
