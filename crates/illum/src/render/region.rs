//! Rendering part of the image: a half-open pixel rectangle, so several machines can share one
//! picture and `illum merge` can put it back together.
//!
//! A pixel's colour depends only on the scene and the pixel's coordinates, so a region is
//! exactly the crop of the full render at the same place, whatever the number of threads.

use super::{render_with, Cancelled, RenderOptions};
use crate::film::Film;
use crate::scene::{Backend, Scene};

/// Columns `x0..x1` and rows `y0..y1` of an image (half-open, row 0 at the top).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Region {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Region {
    /// The whole of a `width × height` image.
    #[must_use]
    pub fn full(width: u32, height: u32) -> Region {
        Region {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Parse `X0,Y0,X1,Y1` (what `--region` takes).
    ///
    /// ```
    /// use illum::render::Region;
    /// let r = Region::parse("0,10,64,20").unwrap();
    /// assert_eq!((r.width(), r.height()), (64, 10));
    /// assert!(Region::parse("10,0,10,5").unwrap_err().contains("expected X0 < X1"));
    /// ```
    ///
    /// # Errors
    /// A message saying what was expected if `s` is not four integers with `X0 < X1` and
    /// `Y0 < Y1`.
    pub fn parse(s: &str) -> Result<Region, String> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let nums: Option<Vec<u32>> = parts.iter().map(|p| p.parse().ok()).collect();
        let (Some(n), 4) = (nums, parts.len()) else {
            return Err(format!(
                "`{s}`: expected four non-negative integers X0,Y0,X1,Y1 (columns X0..X1−1, rows Y0..Y1−1)"
            ));
        };
        let r = Region {
            x0: n[0],
            y0: n[1],
            x1: n[2],
            y1: n[3],
        };
        if r.x0 >= r.x1 || r.y0 >= r.y1 {
            return Err(format!(
                "`{s}` is empty: expected X0 < X1 and Y0 < Y1 (the region is half-open)"
            ));
        }
        Ok(r)
    }

    /// Whether the region is non-empty and lies inside a `width × height` image; a message
    /// saying what was expected if not.
    ///
    /// # Errors
    /// The message.
    pub fn check_inside(&self, width: u32, height: u32) -> Result<(), String> {
        if self.x0 >= self.x1 || self.y0 >= self.y1 {
            return Err(format!(
                "{self} is empty: expected X0 < X1 and Y0 < Y1 (the region is half-open)"
            ));
        }
        if self.x1 > width || self.y1 > height {
            return Err(format!(
                "{self} reaches beyond the {width}×{height} image: expected X1 ≤ {width} and Y1 ≤ {height}"
            ));
        }
        Ok(())
    }

    /// Columns.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    /// Rows.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }

    /// Pixels.
    #[must_use]
    pub fn area(&self) -> u64 {
        u64::from(self.width()) * u64::from(self.height())
    }

    /// The pixels both regions cover, if any.
    #[must_use]
    pub fn intersection(&self, other: &Region) -> Option<Region> {
        let r = Region {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (r.x0 < r.x1 && r.y0 < r.y1).then_some(r)
    }
}

impl std::fmt::Display for Region {
    /// `X0,Y0,X1,Y1`, as `--region` takes it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x0, self.y0, self.x1, self.y1)
    }
}

/// Render `region` of the scene's image: a film of the region's size whose pixel (x, y) is the
/// full render's pixel (`region.x0 + x`, `region.y0 + y`). Rows run in parallel; progress counts
/// the region's rows.
///
/// ```
/// use illum::render::{render_region, Region};
/// use illum::{render, RenderOptions, Scene};
/// let mut scene = Scene::phong_grid();
/// (scene.image.width, scene.image.height) = (96, 54);
/// let full = render(&scene);
/// let r = Region { x0: 40, y0: 20, x1: 60, y1: 30 };
/// let part = render_region(&scene, r, &RenderOptions::default()).unwrap();
/// assert_eq!((part.width, part.height), (20, 10));
/// assert_eq!(part.get(3, 4), full.get(43, 24));
/// ```
///
/// # Errors
/// [`Cancelled`] if the cancel flag was set before the last row finished.
///
/// # Panics
/// If the region is empty or reaches beyond the image ([`Region::check_inside`]).
pub fn render_region(
    scene: &Scene,
    region: Region,
    options: &RenderOptions,
) -> Result<Film, Cancelled> {
    if let Err(e) = region.check_inside(scene.image.width, scene.image.height) {
        panic!("render_region: {e}");
    }
    if region == Region::full(scene.image.width, scene.image.height) {
        return render_with(scene, options);
    }
    match scene.backend {
        Backend::Raytrace => trace_region(scene, region, options),
        // Any other backend: the full render, cropped (exact, not faster).
        _ => render_with(scene, options).map(|full| crop(&full, region)),
    }
}

fn trace_region(scene: &Scene, r: Region, options: &RenderOptions) -> Result<Film, Cancelled> {
    crate::raycast::trace_rect(scene, r, options)
}

/// The part of `film` inside `r`.
///
/// # Panics
/// If `r` reaches beyond the film.
#[must_use]
pub fn crop(film: &Film, r: Region) -> Film {
    assert!(
        r.x1 <= film.width && r.y1 <= film.height,
        "crop {r} of a {}×{} film",
        film.width,
        film.height
    );
    let mut out = Film::new(r.width(), r.height());
    for (j, row) in out.pixels.chunks_mut(r.width() as usize).enumerate() {
        let start = (r.y0 as usize + j) * film.width as usize + r.x0 as usize;
        row.copy_from_slice(&film.pixels[start..start + r.width() as usize]);
    }
    out
}
