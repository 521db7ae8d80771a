//! The colour and depth attachments of one image size. Multisampled, the colour attachment is
//! resolved into the caller's view: an offscreen texture (read back) or, in a window, the
//! surface texture. Single-sampled, the caller's view is drawn into directly.

use super::pipeline::{DEPTH_FORMAT, SAMPLE_COUNT};

/// A 2D texture with one mip level: `samples` per pixel, of `format`, for `usage`.
pub fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    samples: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// Colour (when multisampled) and depth attachments, created once per size.
pub struct Targets {
    width: u32,
    height: u32,
    samples: u32,
    color: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
}

impl Targets {
    /// [`SAMPLE_COUNT`]-sampled attachments of `width × height` for a colour target of
    /// `format` (the caller has checked the size against the device limits).
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
    ) -> Self {
        Self::with_samples(device, format, width, height, SAMPLE_COUNT)
    }

    /// Attachments with `samples` per pixel (one of
    /// [`SUPPORTED_SAMPLE_COUNTS`](super::SUPPORTED_SAMPLE_COUNTS); it must match the
    /// [`SceneRenderer`](super::SceneRenderer) that draws into them).
    pub fn with_samples(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Self {
        let texture = |label, format| {
            texture_2d(
                device,
                label,
                (width, height),
                samples,
                format,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&wgpu::TextureViewDescriptor::default())
        };
        Self {
            width,
            height,
            samples,
            color: (samples > 1).then(|| texture("msaa colour", format)),
            depth: texture("depth", DEPTH_FORMAT),
        }
    }

    /// Size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Samples per pixel.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// The multisampled colour attachment (`None` when single-sampled: the frame is drawn
    /// straight into the caller's view).
    pub fn color(&self) -> Option<&wgpu::TextureView> {
        self.color.as_ref()
    }

    /// The depth attachment.
    pub fn depth(&self) -> &wgpu::TextureView {
        &self.depth
    }
}
