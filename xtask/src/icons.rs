//! `cargo xtask icons`: the desktop icon (issue #17), generated from a render of the default
//! avatar: the face at a gentle smile (Annex 3 joy at 40/63), cut into a disc with a soft rim,
//! rendered once at 1024 px and reduced to the freedesktop hicolor sizes under
//! `packaging/icons/hicolor/NxN/apps/fbaview.png`.

use std::path::Path;

use anyhow::{Context, Result};
use fbaview::anim::{Expression, Frame};
use fbaview::character::Character;
use fbaview::render_job::{Renderer, View};
use fbaview::stage::{CameraPreset, Overlays};
use image::{Rgba, RgbaImage, imageops};

/// The sizes the hicolor theme lists for applications (the Icon Theme Specification's usual set).
pub const SIZES: [u32; 8] = [16, 24, 32, 48, 64, 128, 256, 512];

/// The master's size: four times the largest icon, so every size is a clean reduction.
const MASTER: u32 = 1024;

/// The rim around the disc (sRGB), a light warm grey that reads on dark and light panels.
const RIM: [f32; 3] = [232.0, 226.0, 218.0];

/// Writes every size under `root/packaging/icons/hicolor`.
pub fn write(root: &Path) -> Result<()> {
    let c = Character::default_avatar(Default::default()).context("the default avatar")?;
    let mut r = Renderer::new(&c, MASTER, MASTER).context("the offscreen renderer")?;
    let mut frame = Frame::neutral(0.0);
    frame.expression = Expression {
        select1: 1, // joy (Annex 3, Table "Values for expression_select")
        intensity1: 40,
        ..Expression::default()
    };
    let mut posed = c.new_posed();
    c.pose_into(&frame, &mut posed);
    let view = View {
        camera: CameraPreset::Face,
        overlays: Overlays::default(),
    };
    let render = r
        .render(&c, &posed, view, c.avatar.bounds())
        .context("rendering the icon")?;
    let master = disc(&render);
    for size in SIZES {
        let icon = imageops::resize(&master, size, size, imageops::FilterType::Lanczos3);
        let path = root.join(format!(
            "packaging/icons/hicolor/{size}x{size}/apps/fbaview.png"
        ));
        fbaview::export::images::write_png(&path, &icon)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The render inside a disc: transparent outside, a rim 2.5 % of the size wide, edges
/// anti-aliased over one master pixel.
fn disc(render: &RgbaImage) -> RgbaImage {
    let (w, h) = render.dimensions();
    let n = w.min(h) as f32;
    let (cx, cy) = (w as f32 * 0.5, h as f32 * 0.5);
    let outer = n * 0.5 - 1.0;
    let inner = outer - n * 0.025;
    let mut out = RgbaImage::new(w, h);
    for (x, y, p) in render.enumerate_pixels() {
        let d = ((x as f32 + 0.5 - cx).powi(2) + (y as f32 + 0.5 - cy).powi(2)).sqrt();
        let alpha = (outer - d + 0.5).clamp(0.0, 1.0);
        let rim = (d - inner + 0.5).clamp(0.0, 1.0);
        let mut c = [0u8; 4];
        for k in 0..3 {
            c[k] = (f32::from(p.0[k]) * (1.0 - rim) + RIM[k] * rim).round() as u8;
        }
        c[3] = (alpha * 255.0).round() as u8;
        out.put_pixel(x, y, Rgba(c));
    }
    out
}
