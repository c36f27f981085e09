//! Re-shading with new materials and lights: what every camera sample hits is found once and
//! kept; each change of shading is then only shaded, through the one pixel path.

use super::{Cancelled, RenderOptions};
use crate::film::{rgba8_into, Film};
use crate::geometry::Ray;
use crate::integrator::{mean, Integrator, Scratch};
use crate::scene::{Encoding, Scene};
use crate::visibility::Hit;
use glam::Vec3A;
use rayon::prelude::*;

/// What every camera sample of a scene hits, kept so that the scene can be shaded again with
/// other materials, lights, shading settings or atmosphere at about half the cost of a render
/// (finding the hits is the other half). What is shaded has the bytes of [`crate::render()`] of
/// the changed scene: the hits are the ray caster's, and the shading is the integrator's.
///
/// The hits belong to the geometry, the camera and the image size and samples of the scene
/// they were found in; [`KeptHits::shade`] takes a scene that differs from it in shading only
/// (it checks the image size and samples, and the number of objects).
///
/// ```
/// use illum::render::{KeptHits, RenderOptions};
/// use illum::{render, Scene};
/// let mut scene = Scene::phong_grid();
/// (scene.image.width, scene.image.height) = (48, 27);
/// let kept = KeptHits::find(&scene, &RenderOptions::default()).unwrap();
/// // A brighter ambient: shaded from the kept hits, the same as a whole render.
/// scene.shading.settings.ambient *= 2.0;
/// let film = kept.shade(&scene, &RenderOptions::default()).unwrap();
/// assert_eq!(film.pixels, render(&scene).pixels);
/// ```
pub struct KeptHits {
    width: u32,
    height: u32,
    samples: u32,
    objects: usize,
    /// `samples²` per pixel, pixel-major, row-major.
    hits: Vec<Option<Hit>>,
}

impl KeptHits {
    /// Find what every camera sample of `scene` hits (one ray at a time through the BVH, which
    /// finds what the ray caster's packets find).
    ///
    /// # Errors
    /// [`Cancelled`] if the cancel flag was set.
    pub fn find(scene: &Scene, options: &RenderOptions) -> Result<KeptHits, Cancelled> {
        let integrator = Integrator::cancellable(scene, options.cancel);
        let (w, h, n) = (scene.image.width, scene.image.height, scene.image.samples);
        let per_row = w as usize * (n * n) as usize;
        let mut hits = vec![None; per_row * h as usize];
        hits.par_chunks_mut(per_row)
            .enumerate()
            .for_each(|(y, row)| {
                if options.cancelled() {
                    return;
                }
                let positions = (0..w).flat_map(|x| integrator.sample_positions(x, y as u32));
                for (hit, (sx, sy)) in row.iter_mut().zip(positions) {
                    if integrator.cancelled() {
                        return;
                    }
                    *hit = integrator.camera_hit(&integrator.frame().ray(sx, sy));
                }
            });
        if options.cancelled() {
            return Err(Cancelled);
        }
        Ok(KeptHits {
            width: w,
            height: h,
            samples: n,
            objects: scene.objects.len(),
            hits,
        })
    }

    /// The number of samples kept.
    #[must_use]
    pub fn len(&self) -> usize {
        self.hits.len()
    }

    /// Whether no sample is kept (an empty image).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.hits.is_empty()
    }

    /// Whether these hits can be shaded under `scene`: the same image size, samples and
    /// number of objects as the scene they were found in.
    #[must_use]
    pub fn fits(&self, scene: &Scene) -> bool {
        (self.width, self.height, self.samples, self.objects)
            == (
                scene.image.width,
                scene.image.height,
                scene.image.samples,
                scene.objects.len(),
            )
    }

    /// Shade the kept hits under `scene` (the scene they were found in, shaded otherwise) into
    /// a film: the pixels of [`crate::render()`]`(scene)`.
    ///
    /// # Errors
    /// [`Cancelled`] if the cancel flag was set.
    ///
    /// # Panics
    /// If the hits do not [fit](KeptHits::fits) `scene`.
    pub fn shade(&self, scene: &Scene, options: &RenderOptions) -> Result<Film, Cancelled> {
        let mut film = Film::new(self.width, self.height);
        let w = self.width as usize;
        self.shade_rows(scene, options, &mut film.pixels, w, |row, colors| {
            row.copy_from_slice(colors)
        })?;
        Ok(film)
    }

    /// [`KeptHits::shade`] straight into RGBA8 (a canvas's `ImageData`), each channel as the
    /// PNG would have it ([`crate::film::encode_channel`]), alpha 255, with no film between.
    ///
    /// # Errors
    /// [`Cancelled`] if the cancel flag was set.
    ///
    /// # Panics
    /// As [`KeptHits::shade`].
    pub fn shade_rgba8(
        &self,
        scene: &Scene,
        encoding: Encoding,
        options: &RenderOptions,
    ) -> Result<Vec<u8>, Cancelled> {
        let mut out = vec![255u8; self.width as usize * self.height as usize * 4];
        let w = self.width as usize * 4;
        self.shade_rows(scene, options, &mut out, w, |row, colors| {
            rgba8_into(colors, row, encoding)
        })?;
        Ok(out)
    }

    /// Shade every row and hand its pixels to `put` with the row's `stride` elements of `out`.
    fn shade_rows<T: Send>(
        &self,
        scene: &Scene,
        options: &RenderOptions,
        out: &mut [T],
        stride: usize,
        put: impl Fn(&mut [T], &[Vec3A]) + Sync,
    ) -> Result<(), Cancelled> {
        assert!(
            self.fits(scene),
            "the kept hits are of another scene or image size"
        );
        let integrator = Integrator::cancellable(scene, options.cancel);
        let n = self.samples;
        let per_pixel = (n * n) as usize;
        let per_row = self.width as usize * per_pixel;
        if per_row == 0 {
            return Ok(());
        }
        out.par_chunks_mut(stride)
            .zip(self.hits.par_chunks(per_row))
            .enumerate()
            .for_each_init(
                || {
                    (
                        Vec::<Ray>::new(),
                        Vec::new(),
                        Vec::new(),
                        Scratch::default(),
                    )
                },
                |(rays, colors, pixels, scratch), (y, (row, hits))| {
                    if options.cancelled() {
                        return;
                    }
                    rays.clear();
                    for x in 0..self.width {
                        rays.extend(
                            integrator
                                .sample_positions(x, y as u32)
                                .map(|(sx, sy)| integrator.frame().ray(sx, sy)),
                        );
                    }
                    colors.resize(rays.len(), Vec3A::ZERO);
                    integrator.shade_samples(rays, hits, colors, scratch);
                    pixels.clear();
                    pixels.extend(colors.chunks(per_pixel).map(mean));
                    put(row, pixels);
                },
            );
        if options.cancelled() {
            return Err(Cancelled);
        }
        Ok(())
    }
}
