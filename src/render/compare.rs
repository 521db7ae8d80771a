//! Comparing a rendered image with a reference (golden) image.
//!
//! `docs/GRAPHICS.md` §2.1: lavapipe is bit-exact run to run, Vulkan and GL differ by one level
//! on a handful of pixels, a 0.06° pose change moves dozens of edge pixels by more than 16. So a
//! pixel "differs" when any channel is off by more than [`Tolerance::per_channel`] (default 2),
//! and an image passes when at most [`Tolerance::max_differing_fraction`] of its pixels differ
//! (default 0.05 %). The diff image shows where.

use std::path::Path;

use image::{Rgba, RgbaImage};

/// When two images count as equal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Largest per-channel difference (0..=255) that still counts as the same pixel.
    pub per_channel: u8,
    /// Fraction (0..=1) of pixels that may differ.
    pub max_differing_fraction: f64,
    /// How far (pixels, in x and y) a pixel may be from the reference pixel it matches: 0 for
    /// the same place.
    pub shift: u32,
}

impl Tolerance {
    /// Bit-exact.
    pub const EXACT: Self = Self {
        per_channel: 0,
        max_differing_fraction: 0.0,
        shift: 0,
    };

    /// For a render on another rasteriser (a browser's SwiftShader against lavapipe, issue
    /// #18): each pixel may match a reference pixel one pixel aside, and differ from it by up to
    /// 16 levels, the "something moved" threshold (multisampled edges and lines are covered
    /// differently, a few levels along their whole length); the same fraction of pixels as
    /// [`Tolerance::default`] may differ beyond that.
    pub fn across_rasterisers() -> Self {
        Self {
            per_channel: 16,
            shift: 1,
            ..Self::default()
        }
    }
}

impl Default for Tolerance {
    /// Accepts a backend change (Vulkan↔GL), a Mesa update's edge noise; catches a pose change
    /// of a tenth of a degree.
    fn default() -> Self {
        Self {
            per_channel: 2,
            max_differing_fraction: 0.0005,
            shift: 0,
        }
    }
}

/// The images have different sizes.
#[derive(Debug, thiserror::Error)]
#[error("image sizes differ: {actual:?} rendered, {expected:?} expected")]
pub struct SizeMismatch {
    /// Size of the rendered image.
    pub actual: (u32, u32),
    /// Size of the reference.
    pub expected: (u32, u32),
}

/// The result of [`compare`].
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The tolerance compared with.
    pub tolerance: Tolerance,
    /// Pixels compared.
    pub pixels: usize,
    /// Pixels with a channel off by more than the tolerance.
    pub differing: usize,
    /// Pixels with a channel off by more than 16 (the "something moved" count).
    pub over_16: usize,
    /// Largest channel difference anywhere.
    pub max_delta: u8,
    /// The reference dimmed to grey, with pixels over the tolerance in yellow (up to 16) and
    /// red (more).
    pub diff: RgbaImage,
}

impl Comparison {
    /// Fraction of pixels that differ.
    pub fn differing_fraction(&self) -> f64 {
        if self.pixels == 0 {
            0.0
        } else {
            self.differing as f64 / self.pixels as f64
        }
    }

    /// Whether the images are equal within the tolerance.
    pub fn passed(&self) -> bool {
        self.differing_fraction() <= self.tolerance.max_differing_fraction
    }

    /// One line: counts, fraction, maximum difference.
    pub fn summary(&self) -> String {
        let aside = match self.tolerance.shift {
            0 => String::new(),
            n => format!(" (from every reference pixel within {n} px)"),
        };
        format!(
            "{} of {} pixels differ by more than {}{aside} ({:.4} %, {:.4} % allowed), {} by more \
             than 16, max difference {}",
            self.differing,
            self.pixels,
            self.tolerance.per_channel,
            self.differing_fraction() * 100.0,
            self.tolerance.max_differing_fraction * 100.0,
            self.over_16,
            self.max_delta
        )
    }
}

/// Compares `actual` with `expected` pixel by pixel (all four channels), each pixel with the
/// closest reference pixel within [`Tolerance::shift`].
pub fn compare(
    actual: &RgbaImage,
    expected: &RgbaImage,
    tolerance: Tolerance,
) -> Result<Comparison, SizeMismatch> {
    if actual.dimensions() != expected.dimensions() {
        return Err(SizeMismatch {
            actual: actual.dimensions(),
            expected: expected.dimensions(),
        });
    }
    let (width, height) = expected.dimensions();
    let mut diff = RgbaImage::new(width, height);
    let (mut differing, mut over_16, mut max_delta) = (0, 0, 0u8);
    let r = tolerance.shift as i64;
    for (x, y, d) in diff.enumerate_pixels_mut() {
        let (a, e) = (actual.get_pixel(x, y), expected.get_pixel(x, y));
        let off = |e: &Rgba<u8>| (0..4).map(|c| a[c].abs_diff(e[c])).max().unwrap_or(0);
        // The closest reference pixel within the shift.
        let mut delta = off(e);
        for dy in -r..=r {
            for dx in -r..=r {
                let (nx, ny) = (i64::from(x) + dx, i64::from(y) + dy);
                if delta > tolerance.per_channel
                    && (0..i64::from(width)).contains(&nx)
                    && (0..i64::from(height)).contains(&ny)
                {
                    delta = delta.min(off(expected.get_pixel(nx as u32, ny as u32)));
                }
            }
        }
        max_delta = max_delta.max(delta);
        *d = if delta <= tolerance.per_channel {
            let luma = (u16::from(e[0]) * 3 + u16::from(e[1]) * 6 + u16::from(e[2])) / 10;
            let grey = (luma / 4) as u8 + 32;
            Rgba([grey, grey, grey, 255])
        } else {
            differing += 1;
            if delta > 16 {
                over_16 += 1;
                Rgba([255, 0, 0, 255])
            } else {
                Rgba([255, 210, 0, 255])
            }
        };
    }
    Ok(Comparison {
        tolerance,
        pixels: (width as usize) * (height as usize),
        differing,
        over_16,
        max_delta,
        diff,
    })
}

/// Writes the comparison's diff image as PNG, creating the directory if needed.
pub fn write_diff(comparison: &Comparison, path: &Path) -> Result<(), image::ImageError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(image::ImageError::IoError)?;
    }
    comparison.diff.save(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flat(w: u32, h: u32, v: u8) -> RgbaImage {
        RgbaImage::from_pixel(w, h, Rgba([v, v, v, 255]))
    }

    /// A vertical line one pixel aside matches across rasterisers, not by default; two pixels
    /// aside, or in another colour, it differs either way.
    #[test]
    fn a_shift_lets_an_edge_move_one_pixel() {
        let line = |x: u32, v: u8| {
            let mut img = flat(40, 40, 50);
            for y in 0..40 {
                img.put_pixel(x, y, Rgba([v, v, v, 255]));
            }
            img
        };
        let expected = line(20, 200);
        let across = Tolerance {
            max_differing_fraction: 0.0,
            ..Tolerance::across_rasterisers()
        };
        let exact_place = Tolerance {
            max_differing_fraction: 0.0,
            ..Tolerance::default()
        };
        let aside = compare(&line(21, 210), &expected, across).expect("size");
        assert!(aside.passed(), "{}", aside.summary());
        assert!(
            !compare(&line(21, 200), &expected, exact_place)
                .expect("size")
                .passed()
        );
        let far = compare(&line(22, 200), &expected, across).expect("size");
        assert_eq!(far.differing, 40, "{}", far.summary());
        let other = compare(&line(20, 120), &expected, across).expect("size");
        assert_eq!(other.differing, 40, "{}", other.summary());
    }

    #[test]
    fn identical_images_pass_exactly() {
        let c = compare(&flat(8, 8, 90), &flat(8, 8, 90), Tolerance::EXACT).expect("same size");
        assert!(c.passed());
        assert_eq!((c.differing, c.max_delta), (0, 0));
    }

    #[test]
    fn small_noise_is_tolerated_large_changes_are_not() {
        let expected = flat(100, 100, 100);
        let mut noisy = expected.clone();
        noisy.put_pixel(3, 3, Rgba([102, 100, 99, 255]));
        assert!(
            compare(&noisy, &expected, Tolerance::default())
                .expect("size")
                .passed()
        );

        let mut moved = expected.clone();
        for x in 0..10 {
            moved.put_pixel(x, 50, Rgba([200, 100, 100, 255]));
        }
        let c = compare(&moved, &expected, Tolerance::default()).expect("size");
        assert!(!c.passed(), "{}", c.summary());
        assert_eq!((c.differing, c.over_16, c.max_delta), (10, 10, 100));
        assert_eq!(*c.diff.get_pixel(0, 50), Rgba([255, 0, 0, 255]));
        assert_ne!(*c.diff.get_pixel(0, 49), Rgba([255, 0, 0, 255]));
    }

    #[test]
    fn sizes_must_match() {
        assert!(compare(&flat(4, 4, 0), &flat(4, 5, 0), Tolerance::default()).is_err());
    }
}
