//! The 3D view rendered with the shared [`SceneRenderer`] at the size it was laid out at, into
//! a resolve texture of its own, and only again when what it shows changed. From there it goes
//! onto the screen one of two ways:
//!
//! - [`Placement::Frame`]: copied into the window's frame at the view's position, under the
//!   egui panels (egui draws nothing there but labels): no shading work for the biggest area of
//!   the window, which matters on a software rasteriser.
//! - [`Placement::Egui`]: copied into an `Rgba8Unorm` texture that egui shows as an image (where
//!   the window cannot take copies, e.g. GL surfaces). egui works in gamma space and wants plain
//!   `Rgba8Unorm`; the renderer shades in linear light into an sRGB target, and a copy between
//!   the two keeps the sRGB-encoded bytes, which is what egui expects.
//!
//! While the view moves (single-sampled frames, [`Antialiasing::WhenStill`]) two things keep a
//! frame cheap on a software rasteriser: each frame starts from a copy of the backdrop
//! (background and grid, drawn again only when the camera moves), and the avatar is drawn from
//! its reduced level of detail ([`crate::render::lod`]) wherever that deviates by at most
//! [`MAX_REDUCTION_PX`] from the full mesh.

use std::sync::Arc;

use crate::character::Character;
use crate::render::SAMPLE_COUNT;
use crate::render::targets::{Targets, texture_2d};
use crate::render::{FrameInput, Gpu, LineSegment, MeshId, Point, RenderError, SceneRenderer};
use crate::stage::{self, Overlays, StageFrame};

use super::gui_painter::GuiPainter;
use super::lanes::Lanes;
use super::picking::Pick;
pub use super::session::Antialiasing;
use super::session::{Scene, ViewportLink};
use super::viewport::{self, ViewportPanel};

/// What the 3D view draws, lent by the viewer for one frame: the view's own state (its camera
/// and options read, its link to egui written) and what it shows.
pub struct ViewState<'a> {
    /// The 3D view's panel.
    pub panel: &'a mut ViewportPanel,
    /// The posed character.
    pub scene: Option<&'a Scene>,
    /// What is selected.
    pub selection: Option<&'a Pick>,
    /// The document's key ([`super::app::App::doc_key`]), the frame at the playhead and the
    /// lanes: with the camera and options, what decides whether the picture changed.
    pub doc_key: (usize, u64),
    /// The frame at the playhead.
    pub frame: u64,
    /// The lanes in effect.
    pub lanes: Lanes,
}

/// The largest deviation (pixels) of a reduced mesh ([`crate::render::lod`]) from the full one
/// that a moving view may show.
pub const MAX_REDUCTION_PX: f32 = 0.5;

/// The format of the copy egui shows: the view's sRGB-encoded bytes as they are. On the desktop
/// a linear-typed texture (egui samples it as gamma-space values); WebGL2 copies an sRGB image
/// only into an sRGB one (`glCopyTexSubImage2D`), so there the copy is `Rgba8UnormSrgb` and the
/// GUI painter encodes what its sampling decodes (`fs_srgb`).
#[cfg(not(target_arch = "wasm32"))]
const SAMPLED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
#[cfg(target_arch = "wasm32")]
const SAMPLED_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// Where the 3D view ends up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// Copied into a frame texture of this (8-bit, non-sRGB) format.
    Frame(wgpu::TextureFormat),
    /// Shown by egui as an image.
    Egui,
}

/// The sRGB twin of an 8-bit format (what the renderer writes through).
fn srgb_of(format: wgpu::TextureFormat) -> Option<wgpu::TextureFormat> {
    match format {
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb => {
            Some(wgpu::TextureFormat::Bgra8UnormSrgb)
        }
        wgpu::TextureFormat::Rgba8Unorm | wgpu::TextureFormat::Rgba8UnormSrgb => {
            Some(wgpu::TextureFormat::Rgba8UnormSrgb)
        }
        _ => None,
    }
}

/// What a rendered image depends on: when it is unchanged, the last image is reused.
#[derive(Debug, Clone, PartialEq)]
struct Shown {
    size: (u32, u32),
    samples: u32,
    doc: (usize, u64),
    frame: u64,
    lanes: Lanes,
    overlays: Overlays,
    fap_vectors: bool,
    camera: [f32; 6],
    selection: Option<Pick>,
    /// The character drawn: another model, or the same read with other conventions.
    character: Option<Drawn>,
}

/// A character compared by identity. It is held, not only its address taken, so that a new
/// character cannot reuse the address of the one drawn before it and pass for it.
#[derive(Debug, Clone)]
struct Drawn(Arc<Character>);

impl PartialEq for Drawn {
    fn eq(&self, other: &Drawn) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

/// The attachments of one view size.
struct Attachments {
    width: u32,
    height: u32,
    /// Multisampled attachments for [`ViewportRenderer::fine`].
    fine: Targets,
    /// Single-sampled (depth only) attachments for [`ViewportRenderer::fast`].
    fast: Targets,
    resolve: wgpu::Texture,
    resolve_view: wgpu::TextureView,
    /// [`Placement::Egui`]: the texture egui samples.
    sampled: Option<wgpu::Texture>,
    /// The single-sampled frames' backdrop (background and grid), copied into `resolve` at
    /// the start of each; redrawn when its [`Backdrop`] changes.
    backdrop: wgpu::Texture,
    backdrop_view: wgpu::TextureView,
}

/// What a backdrop depends on.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Backdrop {
    camera: crate::render::Camera,
    grid: bool,
}

/// The 3D view's GPU side: the same meshes uploaded to a multisampled renderer and to a
/// single-sampled one (pipelines are built for one sample count), used as
/// [`Antialiasing`] asks.
pub struct ViewportRenderer {
    fine: SceneRenderer,
    fast: SceneRenderer,
    placement: Placement,
    fine_meshes: Vec<MeshId>,
    fast_meshes: Vec<MeshId>,
    /// The [`Scene::model`](super::session::Scene::model) whose meshes are uploaded.
    meshes_of: u64,
    stage: StageFrame,
    lines: Vec<LineSegment>,
    points: Vec<Point>,
    sized: Option<Attachments>,
    texture_id: Option<egui::TextureId>,
    shown: Option<Shown>,
    /// What the backdrop texture holds (`None`: nothing yet).
    backdrop_of: Option<Backdrop>,
}

impl ViewportRenderer {
    /// Pipelines on `gpu` for `placement` (a frame format without an sRGB twin falls back to
    /// egui) and the character's meshes uploaded.
    pub fn new(
        gpu: &Gpu,
        character: Option<&Character>,
        placement: Placement,
    ) -> Result<Self, RenderError> {
        let (placement, format) = match placement {
            Placement::Frame(f) => match srgb_of(f) {
                Some(s) => (placement, s),
                None => (Placement::Egui, wgpu::TextureFormat::Rgba8UnormSrgb),
            },
            Placement::Egui => (placement, wgpu::TextureFormat::Rgba8UnormSrgb),
        };
        let mut r = ViewportRenderer {
            fine: SceneRenderer::with_samples(gpu, format, SAMPLE_COUNT)?,
            fast: SceneRenderer::with_samples(gpu, format, 1)?,
            placement,
            fine_meshes: Vec::new(),
            fast_meshes: Vec::new(),
            meshes_of: 0,
            stage: StageFrame::default(),
            lines: Vec::new(),
            points: Vec::new(),
            sized: None,
            texture_id: None,
            shown: None,
            backdrop_of: None,
        };
        if let Some(c) = character {
            r.upload(c)?;
        }
        Ok(r)
    }

    /// Uploads the character's meshes in place of those before (a model opened).
    fn upload(&mut self, c: &Character) -> Result<(), RenderError> {
        let data = stage::mesh_data(&c.avatar);
        self.fine.clear_meshes();
        self.fast.clear_meshes();
        self.fine_meshes = data
            .iter()
            .map(|m| self.fine.upload_mesh(m))
            .collect::<Result<Vec<_>, _>>()?;
        // The single-sampled renderer draws moving views, and with them the reduced meshes.
        self.fast_meshes = data
            .iter()
            .map(|m| self.fast.upload_mesh_with_reduction(m))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(())
    }

    /// The view's rectangle in pixels of a `frame_size` frame, as last laid out (clamped).
    fn pixel_rect(
        link: &ViewportLink,
        frame_size: (u32, u32),
        max: u32,
    ) -> Option<(u32, u32, u32, u32)> {
        let rect = link.rect?;
        let ppp = link.pixels_per_point.max(0.1);
        let x = ((rect.left() * ppp).round().max(0.0) as u32).min(frame_size.0.saturating_sub(1));
        let y = ((rect.top() * ppp).round().max(0.0) as u32).min(frame_size.1.saturating_sub(1));
        let w = ((rect.width() * ppp).round() as u32)
            .min(frame_size.0 - x)
            .clamp(1, max);
        let h = ((rect.height() * ppp).round() as u32)
            .min(frame_size.1 - y)
            .clamp(1, max);
        Some((x, y, w, h))
    }

    /// Records the 3D view `v` (re-rendered only when it changed) and its copy: into
    /// `frame` at the view's place ([`Placement::Frame`]), or into the texture egui shows
    /// (`v.panel.link.texture`). `moving`: the view is changing from frame to frame (playing,
    /// a pointer held down), which [`Antialiasing::WhenStill`] draws single-sampled; the first
    /// frame that stands still is drawn again multisampled.
    pub fn render(
        &mut self,
        v: ViewState<'_>,
        encoder: &mut wgpu::CommandEncoder,
        painter: &mut GuiPainter,
        frame: Option<&wgpu::Texture>,
        moving: bool,
    ) -> Result<(), RenderError> {
        let frame_size = frame.map_or((u32::MAX, u32::MAX), |f| (f.width(), f.height()));
        let max = self.fine.gpu().device().limits().max_texture_dimension_2d;
        let Some((x, y, width, height)) = Self::pixel_rect(&v.panel.link, frame_size, max) else {
            return Ok(());
        };
        self.ensure_size(width, height, painter);
        if let Some(s) = v.scene
            && s.model != self.meshes_of
        {
            self.upload(&s.character)?;
            self.meshes_of = s.model;
        }
        v.panel.link.texture = match self.placement {
            Placement::Egui => self.texture_id,
            Placement::Frame(_) => None,
        };
        v.panel.link.drawn_behind = matches!(self.placement, Placement::Frame(_));
        let c = v.panel.orbit.camera();
        let view = &v.panel.view;
        let samples = view.antialiasing.samples(moving);
        let shown = Shown {
            size: (width, height),
            samples,
            doc: v.doc_key,
            frame: v.frame,
            lanes: v.lanes,
            overlays: view.overlays,
            fap_vectors: view.fap_vectors,
            camera: [
                c.eye.x, c.eye.y, c.eye.z, c.target.x, c.target.y, c.target.z,
            ],
            selection: v.selection.cloned(),
            character: v.scene.map(|s| Drawn(s.character.clone())),
        };
        if self.shown.as_ref() != Some(&shown) {
            self.encode_scene(&v, encoder, samples)?;
            self.shown = Some(shown);
        }
        let Some(a) = &self.sized else {
            return Ok(());
        };
        let extent = wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        };
        match (self.placement, frame, &a.sampled) {
            (Placement::Frame(_), Some(frame), _) => {
                let mut dst = frame.as_image_copy();
                dst.origin = wgpu::Origin3d { x, y, z: 0 };
                encoder.copy_texture_to_texture(a.resolve.as_image_copy(), dst, extent);
            }
            (Placement::Egui, _, Some(sampled)) => {
                encoder.copy_texture_to_texture(
                    a.resolve.as_image_copy(),
                    sampled.as_image_copy(),
                    extent,
                );
            }
            _ => {}
        }
        Ok(())
    }

    fn encode_scene(
        &mut self,
        v: &ViewState<'_>,
        encoder: &mut wgpu::CommandEncoder,
        samples: u32,
    ) -> Result<(), RenderError> {
        let Some(a) = &self.sized else {
            return Ok(());
        };
        self.lines.clear();
        self.points.clear();
        if let Some(s) = v.scene {
            self.stage
                .update(&s.character, &s.posed, v.panel.view.overlays);
            self.lines.extend_from_slice(&self.stage.lines);
            self.points.extend_from_slice(&self.stage.points);
        }
        viewport::overlay_extras(
            v.scene,
            v.panel.view.fap_vectors,
            v.selection,
            &mut self.lines,
            &mut self.points,
        );
        let posed = v.scene.is_some();
        let (scene, meshes, targets) = if samples > 1 {
            (&mut self.fine, &self.fine_meshes, &a.fine)
        } else {
            (&mut self.fast, &self.fast_meshes, &a.fast)
        };
        let mut instances = if posed {
            self.stage.instances(meshes)
        } else {
            Vec::new()
        };
        // One sample per pixel means the view is moving: draw the reduced meshes where their
        // deviation from the full surface stays under MAX_REDUCTION_PX.
        if let (1, false, Some(s)) = (samples, v.panel.view.overlays.wireframe, v.scene) {
            let camera = v.panel.orbit.camera();
            let flesh = stage::flesh(&s.character.avatar);
            let px_per_m = stage::nearest_pixels_per_metre(&camera, &s.posed, flesh, a.height);
            // The palette maps bind space (where the error is measured) to the world.
            let scale = self
                .stage
                .palette
                .first()
                .map_or(1.0, |m| m.x_axis.truncate().length());
            for i in &mut instances {
                let error_px = scene.reduction_error(i.mesh).map(|e| e * scale * px_per_m);
                i.reduced = error_px.is_some_and(|e| e <= MAX_REDUCTION_PX);
            }
        }
        let mut input = FrameInput {
            camera: v.panel.orbit.camera(),
            meshes: &instances,
            joint_matrices: if posed { &self.stage.palette } else { &[] },
            lines: &self.lines,
            points: &self.points,
            grid: v.panel.view.overlays.grid,
            wireframe: v.panel.view.overlays.wireframe,
            ..FrameInput::default()
        };
        // Single-sampled (moving) frames start from a copy of the backdrop, drawn again only
        // when the camera or the grid switch changed: playback with a still camera pays for
        // the grid once.
        if samples == 1 {
            let backdrop = Backdrop {
                camera: input.camera,
                grid: input.grid,
            };
            if self.backdrop_of != Some(backdrop) {
                scene.encode_backdrop(encoder, targets, &a.backdrop_view, &input)?;
                self.backdrop_of = Some(backdrop);
            }
            encoder.copy_texture_to_texture(
                a.backdrop.as_image_copy(),
                a.resolve.as_image_copy(),
                a.backdrop.size(),
            );
            input.over_backdrop = true;
        }
        scene.encode(encoder, targets, &a.resolve_view, &input)
    }

    fn ensure_size(&mut self, width: u32, height: u32, painter: &mut GuiPainter) {
        if self
            .sized
            .as_ref()
            .is_some_and(|s| (s.width, s.height) == (width, height))
        {
            return;
        }
        self.shown = None;
        let device = self.fine.gpu().device();
        let format = self.fine.color_format();
        let texture =
            |label, format, usage| texture_2d(device, label, (width, height), 1, format, usage);
        let resolve = texture(
            "3d view",
            format,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
        );
        let backdrop = texture(
            "3d view backdrop",
            format,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let sampled = (self.placement == Placement::Egui).then(|| {
            let t = texture(
                "3d view for egui",
                SAMPLED_FORMAT,
                wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            );
            let view = t.create_view(&wgpu::TextureViewDescriptor::default());
            self.texture_id = Some(painter.register_native_texture(
                device,
                &view,
                egui::TextureFilter::Nearest,
                self.texture_id,
                SAMPLED_FORMAT.is_srgb(),
            ));
            t
        });
        self.sized = Some(Attachments {
            width,
            height,
            fine: Targets::with_samples(device, format, width, height, SAMPLE_COUNT),
            fast: Targets::with_samples(device, format, width, height, 1),
            resolve_view: resolve.create_view(&wgpu::TextureViewDescriptor::default()),
            resolve,
            sampled,
            backdrop_view: backdrop.create_view(&wgpu::TextureViewDescriptor::default()),
            backdrop,
        });
        self.backdrop_of = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn antialiasing_drops_to_one_sample_only_while_moving_when_asked() {
        for moving in [false, true] {
            assert_eq!(Antialiasing::Always.samples(moving), SAMPLE_COUNT);
            assert_eq!(Antialiasing::Off.samples(moving), 1);
        }
        assert_eq!(Antialiasing::WhenStill.samples(false), SAMPLE_COUNT);
        assert_eq!(Antialiasing::WhenStill.samples(true), 1);
        assert_eq!(
            Antialiasing::for_adapter(wgpu::DeviceType::Cpu),
            Antialiasing::WhenStill
        );
        assert_eq!(
            Antialiasing::for_adapter(wgpu::DeviceType::DiscreteGpu),
            Antialiasing::Always
        );
    }
}
