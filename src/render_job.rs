//! `fbaview render`: frames of an animation on a character, rendered offscreen and written as a
//! PNG, a PNG sequence or a video, every selected frame exactly once and in order.

use glam::Vec3;
use image::RgbaImage;

use crate::anim::Animation;
use crate::character::Character;
use crate::export::images::{ImageExportError, OutputKind, VideoWriter, frame_path, write_png};
use crate::render::readback::PendingRead;
use crate::render::{FrameInput, Gpu, MeshId, OffscreenRenderer, RenderError};
use crate::stage::{self, CameraPreset, Overlays, StageFrame};

/// Why a render failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderJobError {
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Output(#[from] ImageExportError),
    #[error("{0}")]
    Request(String),
}

impl crate::blame::BadInput for RenderJobError {
    /// True when the request is at fault (exit 2).
    fn is_bad_input(&self) -> bool {
        match self {
            RenderJobError::Render(_) => false,
            RenderJobError::Output(e) => e.is_bad_input(),
            RenderJobError::Request(_) => true,
        }
    }
}

/// A character on the offscreen renderer.
pub struct Renderer {
    /// The GPU side.
    pub gpu: OffscreenRenderer,
    meshes: Vec<MeshId>,
    frame: StageFrame,
}

/// How frames look.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Camera preset.
    pub camera: CameraPreset,
    /// Overlays.
    pub overlays: Overlays,
}

impl Renderer {
    /// Creates the device and uploads the character's meshes.
    pub fn new(c: &Character, width: u32, height: u32) -> Result<Renderer, RenderError> {
        Self::with_gpu(&Gpu::headless()?, c, width, height)
    }

    /// [`Self::new`] on an already open device (a page's, issue #18).
    pub fn with_gpu(
        gpu: &Gpu,
        c: &Character,
        width: u32,
        height: u32,
    ) -> Result<Renderer, RenderError> {
        let mut gpu = OffscreenRenderer::with_gpu(gpu, width, height)?;
        let meshes = stage::mesh_data(&c.avatar)
            .iter()
            .map(|m| gpu.upload_mesh(m))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Renderer {
            gpu,
            meshes,
            frame: StageFrame::default(),
        })
    }

    /// Renders one posed frame. `bounds` is what the whole-figure cameras frame.
    pub fn render(
        &mut self,
        c: &Character,
        posed: &crate::character::Posed,
        view: View,
        bounds: (Vec3, Vec3),
    ) -> Result<RgbaImage, RenderError> {
        self.draw(c, posed, view, bounds, |gpu, input| gpu.render(input))
    }

    /// [`Self::render`] without waiting for the image: see [`Still`].
    fn submit(
        &mut self,
        c: &Character,
        posed: &crate::character::Posed,
        view: View,
        bounds: (Vec3, Vec3),
    ) -> Result<PendingRead, RenderError> {
        self.draw(c, posed, view, bounds, |gpu, input| gpu.submit(input))
    }

    /// The frame's input for the renderer, handed to `draw`.
    fn draw<T>(
        &mut self,
        c: &Character,
        posed: &crate::character::Posed,
        view: View,
        bounds: (Vec3, Vec3),
        draw: impl FnOnce(&mut OffscreenRenderer, &FrameInput<'_>) -> T,
    ) -> T {
        self.frame.update(c, posed, view.overlays);
        let camera = stage::camera(view.camera, c, posed, bounds, self.gpu.aspect());
        let instances = self.frame.instances(&self.meshes);
        draw(
            &mut self.gpu,
            &FrameInput {
                camera,
                meshes: &instances,
                joint_matrices: &self.frame.palette,
                lines: &self.frame.lines,
                points: &self.frame.points,
                grid: view.overlays.grid,
                wireframe: view.overlays.wireframe,
                ..FrameInput::default()
            },
        )
    }
}

/// One frame rendered as `fbaview render FILES --frame N` renders it, read back without
/// blocking: a page cannot wait for its GPU (issue #18), so it submits the frame and asks again
/// on later turns of its event loop.
pub struct Still {
    renderer: Renderer,
    pending: PendingRead,
}

impl Still {
    /// Poses `frame` of `anim` (the neutral pose without one) on `c` and submits its render at
    /// `size` on `gpu`, framed as `render` frames a single frame.
    pub fn submit(
        gpu: &Gpu,
        c: &Character,
        anim: Option<&Animation>,
        frame: u64,
        size: (u32, u32),
        view: View,
    ) -> Result<Still, RenderJobError> {
        let count = anim.map_or(1, Animation::frame_count);
        if frame >= count {
            return Err(RenderJobError::Request(format!(
                "frame {frame} is past the end (the animation has {count} frames)"
            )));
        }
        let mut renderer = Renderer::with_gpu(gpu, c, size.0, size.1)?;
        let bounds = framing_bounds(c, anim, &[frame]);
        let pose = match anim {
            Some(a) => a.frame(frame),
            None => Animation::default().frame(0),
        };
        let mut posed = c.new_posed();
        c.pose_into(&pose, &mut posed);
        let pending = renderer.submit(c, &posed, view, bounds)?;
        Ok(Still { renderer, pending })
    }

    /// The image, once the GPU has copied it; `None`: not yet.
    pub fn try_image(&self) -> Option<Result<RgbaImage, RenderError>> {
        let mut image = RgbaImage::new(0, 0);
        self.renderer
            .gpu
            .try_read_into(&self.pending, &mut image)
            .map(|r| r.map(|()| image))
    }
}

/// What the whole-figure cameras frame for `frames` of `anim` (the neutral pose without one):
/// the rest mesh and every posed joint grown by the flesh margin, so the camera does not move
/// during a sequence.
pub fn framing_bounds(c: &Character, anim: Option<&Animation>, frames: &[u64]) -> (Vec3, Vec3) {
    let (mut lo, mut hi) = c.avatar.bounds();
    let neutral = Animation::default();
    let (a, frames) = match anim {
        Some(a) => (a, frames),
        None => (&neutral, &[0][..]),
    };
    let mut posed = c.new_posed();
    let pad = stage::flesh(&c.avatar);
    for &i in frames {
        c.pose_into(&a.frame(i), &mut posed);
        let (l, h) = stage::joint_bounds(&posed, pad);
        lo = lo.min(l);
        hi = hi.max(h);
    }
    (lo, hi)
}

/// Renders `frames` of `anim` (or the neutral pose when `anim` is `None`) to `output`, calling
/// `progress` after each frame. Returns the last image (for `--reference`).
pub fn render_to(
    c: &Character,
    anim: Option<&Animation>,
    frames: &[u64],
    size: (u32, u32),
    view: View,
    output: &OutputKind,
    mut progress: impl FnMut(u64),
) -> Result<RgbaImage, RenderJobError> {
    if frames.is_empty() {
        return Err(RenderJobError::Request("no frames selected".into()));
    }
    if frames.len() > 1 && matches!(output, OutputKind::Png(_)) {
        return Err(RenderJobError::Request(format!(
            "{} frames need a pattern like 'frames/f_{{frame:04}}.png' or a video output, not one .png",
            frames.len()
        )));
    }
    let mut r = Renderer::new(c, size.0, size.1)?;
    let bounds = framing_bounds(c, anim, frames);
    let fps = anim.map_or(25.0, |a| a.fps());
    let mut video = match output {
        OutputKind::Video(p) => Some(VideoWriter::start(p, size.0, size.1, fps)?),
        _ => None,
    };
    let mut posed = c.new_posed();
    let mut last = None;
    for &i in frames {
        let frame = match anim {
            Some(a) => a.frame(i),
            None => Animation::default().frame(0),
        };
        c.pose_into(&frame, &mut posed);
        let img = r.render(c, &posed, view, bounds)?;
        match output {
            OutputKind::Png(p) => write_png(p, &img)?,
            OutputKind::Sequence(pat) => write_png(&frame_path(pat, i)?, &img)?,
            OutputKind::Video(_) => {
                if let Some(v) = video.as_mut() {
                    v.push(&img)?;
                }
            }
        }
        progress(i);
        last = Some(img);
    }
    if let Some(v) = video {
        v.finish()?;
    }
    last.ok_or_else(|| RenderJobError::Request("no frames selected".into()))
}

/// The high-level face presets on `c`, seen by the face camera at `tile`×`tile` pixels and laid
/// out as a labelled contact sheet: the neutral face, the six Annex 3 expressions at full
/// intensity (FAP 2, 63/63) and the fourteen Annex 2 visemes (FAP 1, blend 63), seven a row.
pub fn presets_sheet(c: &Character, tile: u32) -> Result<RgbaImage, RenderError> {
    use crate::anim::{Expression, Frame, Viseme};
    use crate::export::sheet::{Tile, compose};
    use crate::standard::{expression::EXPRESSIONS, viseme::VISEMES};
    let mut r = Renderer::new(c, tile, tile)?;
    let mut posed = c.new_posed();
    let bounds = c.avatar.bounds();
    let mut shot = |frame: &Frame, lines: Vec<String>| -> Result<Tile, RenderError> {
        c.pose_into(frame, &mut posed);
        let view = View {
            camera: stage::CameraPreset::Face,
            overlays: stage::Overlays::default(),
        };
        Ok(Tile {
            image: r.render(c, &posed, view, bounds)?,
            lines,
        })
    };
    let mut tiles = vec![shot(
        &Frame::neutral(0.0),
        vec!["neutral".into(), "no FAP set".into()],
    )?];
    for e in EXPRESSIONS.iter().skip(1) {
        let mut f = Frame::neutral(0.0);
        f.expression = Expression {
            select1: e.number,
            intensity1: 63,
            ..Expression::default()
        };
        tiles.push(shot(
            &f,
            vec![e.name.into(), format!("expression {} at 63/63", e.number)],
        )?);
    }
    for v in VISEMES.iter().skip(1) {
        let mut f = Frame::neutral(0.0);
        f.viseme = Viseme {
            select1: v.number,
            select2: 0,
            blend: 63,
            def: false,
        };
        tiles.push(shot(
            &f,
            vec![
                format!("viseme {}: {}", v.number, v.name),
                format!("as in {}", v.phonemes),
            ],
        )?);
    }
    Ok(compose(&tiles, 7, (tile as f32 / 14.0).clamp(11.0, 22.0)))
}
