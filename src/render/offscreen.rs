//! [`OffscreenRenderer`]: frames rendered headless into an `Rgba8UnormSrgb` texture and read
//! back as [`image::RgbaImage`]s (golden tests, PNG sequences, thumbnails).

use image::RgbaImage;

use super::frame::FrameInput;
use super::mesh::{MeshData, MeshId};
use super::pipeline::SAMPLE_COUNT;
use super::readback::{PendingRead, Readback};
use super::scene::SceneRenderer;
use super::targets::{Targets, texture_2d};
use super::{Gpu, RenderError};

/// The colour format rendered offscreen: 8-bit sRGB, so shading happens in linear light and the
/// read-back bytes are ready for a PNG.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// A headless renderer of a fixed image size.
///
/// Everything is created up front (pipelines, attachments, the read-back buffer); a frame only
/// writes buffers, records one render pass and one copy, and waits for the copy.
pub struct OffscreenRenderer {
    scene: SceneRenderer,
    size: Attachments,
}

/// What depends on the image size.
struct Attachments {
    targets: Targets,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    readback: Readback,
}

impl Attachments {
    fn new(gpu: &Gpu, width: u32, height: u32, samples: u32) -> Result<Self, RenderError> {
        let max = gpu.device().limits().max_texture_dimension_2d;
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::InvalidSize { width, height, max });
        }
        let device = gpu.device();
        gpu.scoped("creating the render targets", || {
            let resolve = texture_2d(
                device,
                "resolved colour",
                (width, height),
                1,
                OFFSCREEN_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            );
            Self {
                targets: Targets::with_samples(device, OFFSCREEN_FORMAT, width, height, samples),
                resolve_view: resolve.create_view(&wgpu::TextureViewDescriptor::default()),
                resolve,
                readback: Readback::new(device, width, height),
            }
        })
    }
}

impl OffscreenRenderer {
    /// Opens the default headless device ([`Gpu::headless`]) and a renderer of
    /// `width × height` pixels.
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        Self::with_gpu(&Gpu::headless()?, width, height)
    }

    /// A renderer on an already open device (several renderers can share one).
    pub fn with_gpu(gpu: &Gpu, width: u32, height: u32) -> Result<Self, RenderError> {
        Self::with_samples(gpu, width, height, SAMPLE_COUNT)
    }

    /// [`Self::with_gpu`] with `samples` per pixel instead of [`SAMPLE_COUNT`] (1 or 4).
    pub fn with_samples(
        gpu: &Gpu,
        width: u32,
        height: u32,
        samples: u32,
    ) -> Result<Self, RenderError> {
        let scene = SceneRenderer::with_samples(gpu, OFFSCREEN_FORMAT, samples)?;
        let size = Attachments::new(gpu, width, height, samples)?;
        Ok(Self { scene, size })
    }

    /// The device.
    pub fn gpu(&self) -> &Gpu {
        self.scene.gpu()
    }

    /// The scene renderer (meshes and pipelines).
    pub fn scene(&self) -> &SceneRenderer {
        &self.scene
    }

    /// Image size in pixels.
    pub fn size(&self) -> (u32, u32) {
        self.size.targets.size()
    }

    /// Width / height, for the camera's framing helpers.
    pub fn aspect(&self) -> f32 {
        let (w, h) = self.size();
        w as f32 / h as f32
    }

    /// Changes the image size (recreates the attachments and the read-back buffer; the meshes
    /// and pipelines stay).
    pub fn resize(&mut self, width: u32, height: u32) -> Result<(), RenderError> {
        if self.size() != (width, height) {
            self.size = Attachments::new(self.scene.gpu(), width, height, self.scene.samples())?;
        }
        Ok(())
    }

    /// Validates and uploads a mesh for later frames.
    pub fn upload_mesh(&mut self, data: &MeshData) -> Result<MeshId, RenderError> {
        self.scene.upload_mesh(data)
    }

    /// Uploads a mesh with a reduced level of detail
    /// ([`SceneRenderer::upload_mesh_with_reduction`]).
    pub fn upload_mesh_with_reduction(&mut self, data: &MeshData) -> Result<MeshId, RenderError> {
        self.scene.upload_mesh_with_reduction(data)
    }

    /// How far the reduced level of detail of `mesh` may stray (m); `None` without one.
    pub fn reduction_error(&self, mesh: MeshId) -> Option<f32> {
        self.scene.reduction_error(mesh)
    }

    /// Renders one frame and reads it back.
    pub fn render(&mut self, frame: &FrameInput<'_>) -> Result<RgbaImage, RenderError> {
        let mut image = RgbaImage::new(0, 0);
        self.render_into(frame, &mut image)?;
        Ok(image)
    }

    /// Renders one frame into `image` (reusing its allocation when the size matches).
    pub fn render_into(
        &mut self,
        frame: &FrameInput<'_>,
        image: &mut RgbaImage,
    ) -> Result<(), RenderError> {
        self.encode_and_submit(frame)?;
        let gpu = self.scene.gpu();
        self.size.readback.read_into(gpu.device(), image)
    }

    /// Renders one frame and asks for it to be read back, without waiting (a page, which
    /// cannot block: issue #18). [`Self::try_read_into`] takes the image once it is there.
    pub fn submit(&mut self, frame: &FrameInput<'_>) -> Result<PendingRead, RenderError> {
        self.encode_and_submit(frame)?;
        Ok(self.size.readback.request())
    }

    /// The frame [`Self::submit`] rendered, once the GPU has copied it (`None`: not yet; poll
    /// again on a later turn of the event loop).
    pub fn try_read_into(
        &self,
        pending: &PendingRead,
        image: &mut RgbaImage,
    ) -> Option<Result<(), RenderError>> {
        let device = self.scene.gpu().device();
        self.size.readback.try_read_into(device, pending, image)
    }

    /// Records the frame's render pass and the copy into the read-back buffer, and submits them.
    fn encode_and_submit(&mut self, frame: &FrameInput<'_>) -> Result<(), RenderError> {
        self.scene.check(frame)?;
        let gpu = self.scene.gpu().clone();
        let a = &self.size;
        let scene = &mut self.scene;
        gpu.scoped("rendering a frame", || {
            let mut encoder =
                gpu.device()
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("frame"),
                    });
            scene.encode(&mut encoder, &a.targets, &a.resolve_view, frame)?;
            a.readback.encode_copy(&mut encoder, &a.resolve);
            gpu.queue().submit([encoder.finish()]);
            Ok::<_, RenderError>(())
        })?
    }
}
