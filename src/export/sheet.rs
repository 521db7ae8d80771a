//! Contact sheets: rendered tiles in a grid, each labelled underneath (`fbaview sheet`, which
//! writes the six Annex 3 expressions and the fourteen Annex 2 visemes of the default avatar to
//! `docs/expressions.png`). Labels are set in egui's Ubuntu Light with `ab_glyph`.

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use image::{Rgba, RgbaImage};

/// One tile: a picture and the lines under it.
#[derive(Debug, Clone)]
pub struct Tile {
    /// The picture (every tile of a sheet has the first tile's size).
    pub image: RgbaImage,
    /// Its caption, one or more lines.
    pub lines: Vec<String>,
}

/// Label colours and sizes.
const BACKGROUND: Rgba<u8> = Rgba([30, 31, 35, 255]);
const TEXT: [u8; 3] = [235, 235, 235];
const GAP: u32 = 6;

/// Lays `tiles` out `columns` wide, each with its caption under it in `font_px` pixel type.
/// Tiles of another size than the first are fitted into its cell (cropped or padded).
pub fn compose(tiles: &[Tile], columns: u32, font_px: f32) -> RgbaImage {
    let font = FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT)
        .expect("egui's bundled Ubuntu Light is a valid TrueType font");
    let (w, h) = tiles.first().map_or((1, 1), |t| t.image.dimensions());
    let lines = tiles.iter().map(|t| t.lines.len()).max().unwrap_or(0) as u32;
    let line_h = (font_px * 1.25).ceil() as u32;
    let cell_h = h + GAP + lines * line_h + GAP;
    let columns = columns.max(1);
    let rows = (tiles.len() as u32).div_ceil(columns).max(1);
    let mut out = RgbaImage::from_pixel(
        columns * (w + GAP) + GAP,
        rows * (cell_h + GAP) + GAP,
        BACKGROUND,
    );
    for (i, t) in tiles.iter().enumerate() {
        let (cx, cy) = (
            GAP + (i as u32 % columns) * (w + GAP),
            GAP + (i as u32 / columns) * (cell_h + GAP),
        );
        for (x, y, p) in t.image.enumerate_pixels() {
            if x < w && y < h {
                out.put_pixel(cx + x, cy + y, *p);
            }
        }
        for (k, line) in t.lines.iter().enumerate() {
            let baseline = cy + h + GAP + k as u32 * line_h;
            draw_text(&mut out, &font, font_px, line, (cx, baseline), w);
        }
    }
    out
}

/// Draws `text` centred in a cell `width` wide whose top-left corner is `at`.
fn draw_text(img: &mut RgbaImage, font: &FontRef, px: f32, text: &str, at: (u32, u32), width: u32) {
    let scaled = font.as_scaled(PxScale::from(px));
    let advance: f32 = text
        .chars()
        .map(|c| scaled.h_advance(font.glyph_id(c)))
        .sum();
    let mut x = at.0 as f32 + ((width as f32 - advance) * 0.5).max(0.0);
    let y = at.1 as f32 + scaled.ascent();
    for c in text.chars() {
        let id = font.glyph_id(c);
        let glyph = id.with_scale_and_position(PxScale::from(px), point(x, y));
        x += scaled.h_advance(id);
        let Some(outline) = font.outline_glyph(glyph) else {
            continue;
        };
        let b = outline.px_bounds();
        outline.draw(|gx, gy, coverage| {
            let (px_x, px_y) = (
                b.min.x as i64 + i64::from(gx),
                b.min.y as i64 + i64::from(gy),
            );
            if px_x < 0 || px_y < 0 || px_x >= img.width() as i64 || px_y >= img.height() as i64 {
                return;
            }
            let p = img.get_pixel_mut(px_x as u32, px_y as u32);
            let a = coverage.clamp(0.0, 1.0);
            for (c, t) in p.0.iter_mut().zip(TEXT) {
                *c = (f32::from(*c) * (1.0 - a) + f32::from(t) * a).round() as u8;
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tiles_sit_in_a_grid_with_their_captions_under_them() {
        let red = RgbaImage::from_pixel(20, 10, Rgba([255, 0, 0, 255]));
        let tiles: Vec<Tile> = (0..5)
            .map(|i| Tile {
                image: red.clone(),
                lines: vec![format!("tile {i}")],
            })
            .collect();
        let sheet = compose(&tiles, 3, 12.0);
        let line_h = 15;
        let cell_h = 10 + GAP + line_h + GAP;
        assert_eq!(sheet.width(), 3 * (20 + GAP) + GAP);
        assert_eq!(sheet.height(), 2 * (cell_h + GAP) + GAP);
        // The fifth tile: second row, second column.
        let (x, y) = (GAP + (20 + GAP) + 3, GAP + (cell_h + GAP) + 4);
        assert_eq!(sheet.get_pixel(x, y).0, [255, 0, 0, 255]);
        // Its caption put light pixels on the background under it; the sixth cell is empty.
        let lit = |x0: u32, y0: u32| {
            (x0..x0 + 20)
                .flat_map(|x| (y0..y0 + line_h).map(move |y| (x, y)))
                .filter(|&(x, y)| sheet.get_pixel(x, y).0[0] > 120)
                .count()
        };
        let caption_y = GAP + (cell_h + GAP) + 10 + GAP;
        assert!(lit(GAP + (20 + GAP), caption_y) > 5);
        assert_eq!(lit(GAP + 2 * (20 + GAP), caption_y), 0);
    }
}
