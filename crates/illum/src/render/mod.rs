//! Rendering: a scene to a film or a PNG, whole, in part, or shaded again with new materials.
//!
//! The entry points of the library. [`render`] and [`render_with`] pick the scene's backend —
//! the ray caster (`raycast`) or the rasterizer (`raster`) — both of which shade through the one
//! pixel path of [`crate::integrator`]; [`render_png`] streams either backend's bands straight
//! into a PNG; [`render_region`] renders a rectangle of the image; [`KeptHits`] keeps what
//! every sample hits so that a change of materials or lights is re-shaded without searching
//! for the hits again.

pub(crate) mod bands;
mod png;
mod region;
mod reshade;

pub use crate::film::Region;
pub use png::{render_png, RenderPngError};
pub use region::{crop, render_region};
pub use reshade::KeptHits;

pub use crate::control::{Cancelled, RenderOptions};

use crate::film::Film;
use crate::scene::Scene;

/// Which instructions each of the renderer's vector kernels runs on this CPU, as
/// `(kernel, instructions)`: the shading kernel
/// ([`illum_shading::kernel_instruction_set`]: AVX2 with FMA or the portable copy, chosen at
/// run time), the camera and shadow packets' sphere and plane tests (four lanes of SSE2, the
/// x86-64 baseline, or scalar lanes elsewhere), the packets that walk a BVH (a mesh's, with
/// its triangle tests, and the objects' for secondary rays and shadow rays through glass,
/// with their sphere tests: sixteen lanes of AVX-512F where the CPU has it, else SSE2's
/// four-lane groups, chosen at run time) and the 8-bit conversion of the film (AVX2 or SSE2,
/// chosen at run time). `illum bench` prints them.
///
/// ```
/// let sets = illum::render::instruction_sets();
/// assert_eq!(
///     sets.map(|(k, _)| k),
///     ["shading", "packets", "BVH packets", "8-bit conversion"]
/// );
/// ```
#[must_use]
pub fn instruction_sets() -> [(&'static str, &'static str); 4] {
    let (packets, walks) = if cfg!(target_arch = "x86_64") {
        ("sse2", crate::geometry::wide::instruction_set())
    } else {
        ("scalar", "scalar")
    };
    [
        ("shading", illum_shading::kernel_instruction_set()),
        ("packets", packets),
        ("BVH packets", walks),
        ("8-bit conversion", crate::film::rgb8_instruction_set()),
    ]
}

/// Render the whole image with the scene's backend (the ray caster unless `render.backend`
/// says "raster").
///
/// Each pixel is computed on its own from the scene alone, so the result is the same whatever
/// the number of threads.
#[must_use]
pub fn render(scene: &Scene) -> Film {
    match render_with(scene, &RenderOptions::default()) {
        Ok(film) => film,
        // Without a cancel flag nothing can cancel the render.
        Err(Cancelled) => unreachable!("a render without a cancel flag was cancelled"),
    }
}

/// [`render`] with progress reports and cancellation.
///
/// # Errors
/// [`Cancelled`] if the cancel flag was set before the last row finished.
pub fn render_with(scene: &Scene, options: &RenderOptions) -> Result<Film, Cancelled> {
    if scene.backend == crate::scene::Backend::Raster {
        return crate::raster::render_raster(scene, options);
    }
    crate::raycast::trace_rect(
        scene,
        Region::full(scene.image.width, scene.image.height),
        options,
    )
}
