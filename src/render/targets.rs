//! The multisampled colour and depth attachments of one image size. The resolve target is the
//! caller's: an offscreen texture (read back) or, in a window, the surface texture.

use super::pipeline::{DEPTH_FORMAT, SAMPLE_COUNT};

/// Multisampled colour + depth attachments, created once per size.
pub struct Targets {
    width: u32,
    height: u32,
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
}

impl Targets {
    /// Attachments of `width × height` for a colour target of `format` (the caller has checked
    /// the size against the device limits).
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        width: u32,
        height: u32,
    ) -> Self {
        let texture = |label, format| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width,
                        height,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: SAMPLE_COUNT,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                    view_formats: &[],
                })
                .create_view(&wgpu::TextureViewDescriptor::default())
        };
        Self {
            width,
            height,
            color: texture("msaa colour", format),
            depth: texture("msaa depth", DEPTH_FORMAT),
        }
    }

    /// Size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The multisampled colour attachment.
    pub fn color(&self) -> &wgpu::TextureView {
        &self.color
    }

    /// The multisampled depth attachment.
    pub fn depth(&self) -> &wgpu::TextureView {
        &self.depth
    }
}
