//! Rendering a lab frame, fast enough to follow a slider.
//!
//! A slider changes shading, never geometry, camera or image size; so what each camera
//! sample hits is found once ([`Tracer::closest_hit`], about half of a frame's time) and kept,
//! and the next frames only shade those hits ([`Tracer::shade_hit`]). Both are the ray
//! caster's own steps in its own order, so a frame has the bytes of [`illum::render`] (a test
//! says so). Scenes rendered by the rasterizer, or too large to keep, are rendered whole.

use illum::film::{encode_channel, encode_png, Compression};
use illum::geometry::Ray;
use illum::render::{render_with, Hit, RenderOptions, ShadeScratch, Tracer};
use illum::{Film, Scene};
use illum_shading::Vec3A;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The most camera samples whose hits are kept (a hit is about 40 bytes).
const MAX_CACHED_SAMPLES: usize = 1 << 20;

/// An encoded frame and where its time went.
pub(crate) struct Frame {
    /// RGBA8 row-major, or a PNG.
    pub bytes: Vec<u8>,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Finding what each sample hits (zero when the hits were kept).
    pub visibility: Duration,
    /// Shading (with the RGBA encode, which is done row by row as each row is shaded).
    pub shade: Duration,
    /// Encoding the film, when it is not fused with shading (PNG, or scenes rendered whole).
    pub encode: Duration,
    /// Whether the hits were kept from an earlier frame.
    pub cached: bool,
}

/// The hits of one scene's samples at one image size.
struct Hits {
    /// The scene whose geometry and camera they belong to.
    base: Arc<Scene>,
    width: u32,
    height: u32,
    samples: u32,
    /// `samples²` per pixel, pixel-major, row-major.
    hits: Vec<Option<Hit>>,
}

/// The last frame's hits.
#[derive(Default)]
pub(crate) struct HitCache {
    last: Mutex<Option<Arc<Hits>>>,
}

impl HitCache {
    /// Render `scene` (`base` with shading changed; same geometry and camera) and encode it;
    /// `None` if `cancel` was set meanwhile.
    pub(crate) fn render(
        &self,
        base: &Arc<Scene>,
        scene: &Scene,
        cancel: &AtomicBool,
        png: bool,
    ) -> Option<Frame> {
        let start = Instant::now();
        let (w, h, n) = (scene.image.width, scene.image.height, scene.image.samples);
        let count = w as usize * h as usize * (n * n) as usize;
        let encoding = scene.image.encoding;
        let mut frame = Frame {
            bytes: Vec::new(),
            width: w,
            height: h,
            visibility: Duration::ZERO,
            shade: Duration::ZERO,
            encode: Duration::ZERO,
            cached: false,
        };
        let hits = if scene.backend == illum::scene::Backend::Raster || count > MAX_CACHED_SAMPLES {
            None
        } else if let Some(hits) = self.lookup(base, w, h, n) {
            frame.cached = true;
            Some(hits)
        } else {
            let hits = Arc::new(find_hits(base, scene, cancel)?);
            *self.last.lock().unwrap_or_else(|e| e.into_inner()) = Some(hits.clone());
            frame.visibility = start.elapsed();
            Some(hits)
        };
        let shading = Instant::now();
        match (&hits, png) {
            // The page's path: shade and encode each row in one pass, no film in between.
            (Some(hits), false) => {
                frame.bytes = shade_rgba(scene, &hits.hits, cancel)?;
                frame.shade = shading.elapsed();
            }
            _ => {
                let film = match &hits {
                    Some(hits) => shade(scene, &hits.hits, cancel)?,
                    None => render_with(
                        scene,
                        &RenderOptions {
                            progress: None,
                            cancel: Some(cancel),
                        },
                    )
                    .ok()?,
                };
                frame.shade = shading.elapsed();
                let encoding_start = Instant::now();
                frame.bytes = if png {
                    encode_png(&film, encoding, Compression::Fast).ok()?
                } else {
                    rgba8(&film, encoding)
                };
                frame.encode = encoding_start.elapsed();
            }
        }
        Some(frame)
    }

    fn lookup(&self, base: &Arc<Scene>, w: u32, h: u32, n: u32) -> Option<Arc<Hits>> {
        let last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        last.as_ref()
            .filter(|c| Arc::ptr_eq(&c.base, base) && (c.width, c.height, c.samples) == (w, h, n))
            .cloned()
    }
}

/// What every camera sample of `scene` hits, as the ray caster finds it.
fn find_hits(base: &Arc<Scene>, scene: &Scene, cancel: &AtomicBool) -> Option<Hits> {
    let tracer = Tracer::new(scene);
    let (w, h, n) = (scene.image.width, scene.image.height, scene.image.samples);
    let per_row = w as usize * (n * n) as usize;
    let mut hits = vec![None; per_row * h as usize];
    hits.par_chunks_mut(per_row)
        .enumerate()
        .for_each(|(y, row)| {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            let mut k = 0;
            for x in 0..w {
                for (sx, sy) in tracer.sample_positions(x, y as u32) {
                    let ray = tracer.frame().ray(sx, sy);
                    row[k] = tracer.closest_hit(&ray, 0.0, f32::INFINITY);
                    k += 1;
                }
            }
        });
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    Some(Hits {
        base: base.clone(),
        width: w,
        height: h,
        samples: n,
        hits,
    })
}

/// Row `y`'s pixels from its samples' kept hits: [`Tracer::pixel`]'s values with the
/// closest-hit search already done, shaded together as `render` shades a tile's hits
/// ([`Tracer::shade_hits`]), so a frame has the bytes of `illum render`.
fn shade_row(
    tracer: &Tracer,
    n: u32,
    y: u32,
    row_hits: &[Option<Hit>],
    scratch: &mut (Vec<Ray>, Vec<Vec3A>, ShadeScratch),
    mut put: impl FnMut(usize, Vec3A),
) {
    let (rays, colors, shade) = scratch;
    let per_pixel = (n * n) as usize;
    rays.clear();
    for x in 0..(row_hits.len() / per_pixel) as u32 {
        rays.extend(
            tracer
                .sample_positions(x, y)
                .map(|(sx, sy)| tracer.frame().ray(sx, sy)),
        );
    }
    colors.resize(rays.len(), Vec3A::ZERO);
    tracer.shade_hits(rays, row_hits, colors, shade);
    for (x, c) in colors.chunks(per_pixel).enumerate() {
        put(
            x,
            if per_pixel == 1 {
                c[0]
            } else {
                c.iter().fold(Vec3A::ZERO, |a, &b| a + b) / per_pixel as f32
            },
        );
    }
}

/// Shade the kept hits into a film.
fn shade(scene: &Scene, hits: &[Option<Hit>], cancel: &AtomicBool) -> Option<Film> {
    let tracer = Tracer::new(scene);
    let (w, h, n) = (scene.image.width, scene.image.height, scene.image.samples);
    let per_pixel = (n * n) as usize;
    let mut film = Film::new(w, h);
    film.pixels
        .par_chunks_mut(w as usize)
        .zip(hits.par_chunks(w as usize * per_pixel))
        .enumerate()
        .for_each_init(Default::default, |scratch, (y, (row, row_hits))| {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            shade_row(&tracer, n, y as u32, row_hits, scratch, |x, c| row[x] = c);
        });
    (!cancel.load(Ordering::Relaxed)).then_some(film)
}

/// Shade the kept hits straight into RGBA8, each channel as [`encode_channel`] writes it.
fn shade_rgba(scene: &Scene, hits: &[Option<Hit>], cancel: &AtomicBool) -> Option<Vec<u8>> {
    let tracer = Tracer::new(scene);
    let (w, n) = (scene.image.width, scene.image.samples);
    let encoding = scene.image.encoding;
    let per_pixel = (n * n) as usize;
    let mut out = vec![255u8; w as usize * scene.image.height as usize * 4];
    out.par_chunks_mut(w as usize * 4)
        .zip(hits.par_chunks(w as usize * per_pixel))
        .enumerate()
        .for_each_init(Default::default, |scratch, (y, (row, row_hits))| {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            shade_row(&tracer, n, y as u32, row_hits, scratch, |x, c| {
                row[4 * x] = encode_channel(c.x, encoding);
                row[4 * x + 1] = encode_channel(c.y, encoding);
                row[4 * x + 2] = encode_channel(c.z, encoding);
            });
        });
    (!cancel.load(Ordering::Relaxed)).then_some(out)
}

/// The film as RGBA8 for a canvas's `ImageData`: each channel as the PNG would have it, alpha
/// 255.
pub(crate) fn rgba8(film: &Film, encoding: illum::Encoding) -> Vec<u8> {
    let mut out = vec![255u8; film.pixels.len() * 4];
    let w = film.width as usize;
    out.par_chunks_mut(w * 4)
        .zip(film.pixels.par_chunks(w))
        .for_each(|(bytes, row)| {
            for (px, c) in bytes.chunks_exact_mut(4).zip(row) {
                px[0] = encode_channel(c.x, encoding);
                px[1] = encode_channel(c.y, encoding);
                px[2] = encode_channel(c.z, encoding);
            }
        });
    out
}
