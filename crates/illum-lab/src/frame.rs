//! Rendering a lab frame, fast enough to follow a slider.
//!
//! A slider changes shading, never geometry, camera or image size; so what each camera
//! sample hits is found once and kept ([`KeptHits`]), and the next frames only shade those
//! hits, through the render's own pixel path: a frame has the bytes of [`illum::render`]
//! (a test says so). Scenes rendered by the rasterizer, or too large to keep, are rendered
//! whole.

use illum::film::{encode_png, rgba8_into, Compression};
use illum::render::{render_with, KeptHits, RenderOptions};
use illum::Scene;
use std::sync::atomic::AtomicBool;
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
struct Kept {
    /// The scene whose geometry and camera they belong to.
    base: Arc<Scene>,
    hits: KeptHits,
}

/// The last frame's hits.
#[derive(Default)]
pub(crate) struct HitCache {
    last: Mutex<Option<Arc<Kept>>>,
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
        let options = RenderOptions {
            progress: None,
            cancel: Some(cancel),
        };
        let mut frame = Frame {
            bytes: Vec::new(),
            width: w,
            height: h,
            visibility: Duration::ZERO,
            shade: Duration::ZERO,
            encode: Duration::ZERO,
            cached: false,
        };
        let kept = if scene.backend == illum::scene::Backend::Raster || count > MAX_CACHED_SAMPLES {
            None
        } else if let Some(kept) = self.lookup(base, scene) {
            frame.cached = true;
            Some(kept)
        } else {
            let hits = KeptHits::find(scene, &options).ok()?;
            let kept = Arc::new(Kept {
                base: base.clone(),
                hits,
            });
            *self.last.lock().unwrap_or_else(|e| e.into_inner()) = Some(kept.clone());
            frame.visibility = start.elapsed();
            Some(kept)
        };
        let shading = Instant::now();
        match (&kept, png) {
            // The page's path: shade and encode each row in one pass, no film in between.
            (Some(kept), false) => {
                frame.bytes = kept.hits.shade_rgba8(scene, encoding, &options).ok()?;
                frame.shade = shading.elapsed();
            }
            _ => {
                let film = match &kept {
                    Some(kept) => kept.hits.shade(scene, &options).ok()?,
                    None => render_with(scene, &options).ok()?,
                };
                frame.shade = shading.elapsed();
                let encoding_start = Instant::now();
                frame.bytes = if png {
                    encode_png(&film, encoding, Compression::Fast).ok()?
                } else {
                    let mut out = vec![0u8; film.pixels.len() * 4];
                    rgba8_into(&film.pixels, &mut out, encoding);
                    out
                };
                frame.encode = encoding_start.elapsed();
            }
        }
        Some(frame)
    }

    fn lookup(&self, base: &Arc<Scene>, scene: &Scene) -> Option<Arc<Kept>> {
        let last = self.last.lock().unwrap_or_else(|e| e.into_inner());
        last.as_ref()
            .filter(|c| Arc::ptr_eq(&c.base, base) && c.hits.fits(scene))
            .cloned()
    }
}
