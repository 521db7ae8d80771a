//! F12: the whole window (3D view and panels) drawn once more into an offscreen texture, read
//! back and written as a PNG. Surfaces may not allow copies (GL: `docs/GRAPHICS.md` §3), so the
//! screenshot never reads the swapchain.

use std::path::{Path, PathBuf};

use image::RgbaImage;

use crate::render::readback::{PendingRead, Readback};
use crate::render::targets::texture_2d;
use crate::render::{Gpu, RenderError};

use super::gui_painter::GuiPainter;

/// A screenshot asked for and not yet read back: a page cannot wait for its GPU (issue #18), so
/// it asks on later frames ([`super::platform::screenshot_ready`]); the desktop waits at once.
pub struct PendingShot {
    readback: Readback,
    pending: PendingRead,
    format: wgpu::TextureFormat,
}

impl PendingShot {
    /// The picture, once copied (`None`: not yet): a page's way.
    #[cfg(target_arch = "wasm32")]
    pub fn try_take(&self, gpu: &Gpu) -> Option<Result<RgbaImage, RenderError>> {
        let mut image = RgbaImage::new(0, 0);
        let done = self
            .readback
            .try_read_into(gpu.device(), &self.pending, &mut image)?;
        Some(done.map(|()| self.to_rgba(image)))
    }

    /// Waits for the picture (the desktop's way; a page cannot block).
    #[cfg(not(target_arch = "wasm32"))]
    pub fn wait(&self, gpu: &Gpu) -> Result<RgbaImage, RenderError> {
        let mut image = RgbaImage::new(0, 0);
        self.readback
            .wait_into(gpu.device(), &self.pending, &mut image)?;
        Ok(self.to_rgba(image))
    }

    /// Opaque RGBA from the texture's bytes (BGRA swapped).
    fn to_rgba(&self, mut image: RgbaImage) -> RgbaImage {
        if matches!(
            self.format,
            wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
        ) {
            for p in image.pixels_mut() {
                p.0.swap(0, 2);
            }
        }
        for p in image.pixels_mut() {
            p.0[3] = 255;
        }
        image
    }
}

/// Draws `jobs` (already uploaded by `update_buffers`) into a texture of `format` and `size`
/// and asks for it to be read back as RGBA.
pub fn capture(
    gpu: &Gpu,
    painter: &GuiPainter,
    size_in_pixels: [u32; 2],
    format: wgpu::TextureFormat,
) -> PendingShot {
    let [width, height] = size_in_pixels;
    let device = gpu.device();
    let texture = texture_2d(
        device,
        "screenshot",
        (width, height),
        1,
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("screenshot"),
    });
    {
        let mut pass = encoder
            .begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("screenshot"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            })
            .forget_lifetime();
        painter.paint(&mut pass);
    }
    gpu.queue().submit([encoder.finish()]);
    request_texture(gpu, &texture, format)
}

/// Reads a submitted frame of `format` (8-bit RGBA or BGRA, `COPY_SRC`) back as RGBA (the
/// render tests' readback of the 3D view).
#[cfg(all(feature = "testing", not(target_arch = "wasm32")))]
pub fn read_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    format: wgpu::TextureFormat,
) -> Result<RgbaImage, RenderError> {
    request_texture(gpu, texture, format).wait(gpu)
}

/// Asks for a submitted frame of `format` (8-bit RGBA or BGRA, `COPY_SRC`) to be read back.
pub fn request_texture(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    format: wgpu::TextureFormat,
) -> PendingShot {
    let device = gpu.device();
    let (width, height) = (texture.width(), texture.height());
    let readback = Readback::new(device, width, height);
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("screenshot copy"),
    });
    readback.encode_copy(&mut encoder, texture);
    gpu.queue().submit([encoder.finish()]);
    let pending = readback.request();
    PendingShot {
        readback,
        pending,
        format,
    }
}

/// `fbaview-YYYYMMDD-HHMMSS-N.png`-like name in `dir`: seconds since the epoch and a counter,
/// never an existing file.
pub fn next_path(dir: &Path) -> PathBuf {
    let secs = web_time::SystemTime::now()
        .duration_since(web_time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    (0u32..)
        .map(|n| dir.join(format!("fbaview-{secs}-{n}.png")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| dir.join("fbaview.png"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_path_skips_existing_files() {
        let d = tempfile::tempdir().unwrap();
        let a = next_path(d.path());
        std::fs::write(&a, b"x").unwrap();
        let b = next_path(d.path());
        assert_ne!(a, b);
        assert_eq!(b.extension().unwrap(), "png");
    }
}
