//! A rectangle of an image: the unit a render is split into (`--region`) and merged from.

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
