//! The 3D view rendered with the shared [`SceneRenderer`] into a texture that egui shows: an
//! `Rgba8Unorm` texture written through an sRGB view (the renderer shades in linear light and
//! encodes on write) and sampled by egui through its plain view (egui works in gamma space).

use crate::character::Character;
use crate::render::targets::Targets;
use crate::render::{
    FrameInput, Gpu, LineSegment, MeshId, MeshInstance, Point, RenderError, SceneRenderer,
};
use crate::stage::{self, StageFrame};

use super::app::App;
use super::viewport;

/// What the renderer writes through.
const WRITE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// What egui samples.
const SAMPLE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The attachments of one view size.
struct Attachments {
    width: u32,
    height: u32,
    targets: Targets,
    texture: wgpu::Texture,
    write_view: wgpu::TextureView,
    /// Kept with the texture it views (egui samples it).
    _sample_view: wgpu::TextureView,
}

/// The 3D view's GPU side.
pub struct ViewportRenderer {
    scene: SceneRenderer,
    meshes: Vec<MeshId>,
    stage: StageFrame,
    lines: Vec<LineSegment>,
    points: Vec<Point>,
    sized: Option<Attachments>,
    texture_id: Option<egui::TextureId>,
}

impl ViewportRenderer {
    /// Pipelines on `gpu` and the character's meshes uploaded.
    pub fn new(gpu: &Gpu, character: Option<&Character>) -> Result<Self, RenderError> {
        let mut scene = SceneRenderer::new(gpu, WRITE_FORMAT)?;
        let meshes = match character {
            Some(c) => stage::mesh_data(&c.avatar)
                .iter()
                .map(|m| scene.upload_mesh(m))
                .collect::<Result<Vec<_>, _>>()?,
            None => Vec::new(),
        };
        Ok(ViewportRenderer {
            scene,
            meshes,
            stage: StageFrame::default(),
            lines: Vec::new(),
            points: Vec::new(),
            sized: None,
            texture_id: None,
        })
    }

    /// The texture the last frame went into (for screenshots of the 3D view alone).
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.sized.as_ref().map(|s| &s.texture)
    }

    /// Records the 3D view of `app` into `encoder`, at the size the view was laid out at, and
    /// points `app.viewport.texture` at it.
    pub fn render(
        &mut self,
        app: &mut App,
        encoder: &mut wgpu::CommandEncoder,
        egui_renderer: &mut egui_wgpu::Renderer,
    ) -> Result<(), RenderError> {
        let Some(rect) = app.viewport.rect else {
            return Ok(());
        };
        let ppp = app.viewport.pixels_per_point.max(0.1);
        let max = self.scene.gpu().device().limits().max_texture_dimension_2d;
        let width = ((rect.width() * ppp).round() as u32).clamp(1, max);
        let height = ((rect.height() * ppp).round() as u32).clamp(1, max);
        self.ensure_size(width, height, egui_renderer);
        app.viewport.texture = self.texture_id;
        let Some(sized) = &self.sized else {
            return Ok(());
        };

        self.lines.clear();
        self.points.clear();
        if let Some(s) = &app.scene {
            self.stage.update(&s.character, &s.posed, app.view.overlays);
            self.lines.extend_from_slice(&self.stage.lines);
            self.points.extend_from_slice(&self.stage.points);
        }
        viewport::overlay_extras(app, &mut self.lines, &mut self.points);
        let instances: Vec<MeshInstance<'_>> = if app.scene.is_some() {
            self.meshes
                .iter()
                .zip(&self.stage.offsets)
                .map(|(&id, off)| {
                    if off.is_empty() {
                        MeshInstance::new(id)
                    } else {
                        MeshInstance::with_offsets(id, off)
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let frame = FrameInput {
            camera: app.orbit.camera(),
            meshes: &instances,
            joint_matrices: if app.scene.is_some() {
                &self.stage.palette
            } else {
                &[]
            },
            lines: &self.lines,
            points: &self.points,
            grid: app.view.overlays.grid,
            ..FrameInput::default()
        };
        self.scene
            .encode(encoder, &sized.targets, &sized.write_view, &frame)
    }

    fn ensure_size(&mut self, width: u32, height: u32, egui_renderer: &mut egui_wgpu::Renderer) {
        if self
            .sized
            .as_ref()
            .is_some_and(|s| (s.width, s.height) == (width, height))
        {
            return;
        }
        let device = self.scene.gpu().device();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("3d view"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SAMPLE_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[WRITE_FORMAT],
        });
        let write_view = texture.create_view(&wgpu::TextureViewDescriptor {
            format: Some(WRITE_FORMAT),
            ..Default::default()
        });
        let sample_view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        match self.texture_id {
            Some(id) => egui_renderer.update_egui_texture_from_wgpu_texture(
                device,
                &sample_view,
                wgpu::FilterMode::Nearest,
                id,
            ),
            None => {
                self.texture_id = Some(egui_renderer.register_native_texture(
                    device,
                    &sample_view,
                    wgpu::FilterMode::Nearest,
                ));
            }
        }
        self.sized = Some(Attachments {
            width,
            height,
            targets: Targets::new(device, WRITE_FORMAT, width, height),
            texture,
            write_view,
            _sample_view: sample_view,
        });
    }
}
