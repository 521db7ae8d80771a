//! The target-independent renderer: pipelines, uploaded meshes and per-frame buffers, recording
//! one frame into multisampled [`Targets`] resolved into any view of the same format. The
//! offscreen renderer reads that view back; a window resolves into its surface texture.

use std::collections::HashSet;

use super::frame::FrameInput;
use super::globals::{Globals, MAX_JOINTS};
use super::grid::Grid;
use super::lines::Lines;
use super::lod;
use super::mesh::{GpuMesh, MeshData, MeshId, MeshPipeline};
use super::pipeline::{SAMPLE_COUNT, TargetFormat};
use super::points::Points;
use super::targets::Targets;
use super::{Gpu, RenderError};

/// Pipelines, meshes and frame buffers for one colour format and sample count.
pub struct SceneRenderer {
    gpu: Gpu,
    target: TargetFormat,
    globals: Globals,
    mesh_pipeline: MeshPipeline,
    grid: Grid,
    lines: Lines,
    points: Points,
    meshes: Vec<GpuMesh>,
}

impl SceneRenderer {
    /// Creates every pipeline for colour targets of `color_format` (use an `*Srgb` format:
    /// shading is computed in linear light).
    ///
    /// In a window whose surface is configured with a non-sRGB format (egui wants one), list
    /// `format.add_srgb_suffix()` in the surface's `view_formats`, create the frame's view with
    /// that format and pass it here and as `resolve` to [`Self::encode`].
    pub fn new(gpu: &Gpu, color_format: wgpu::TextureFormat) -> Result<Self, RenderError> {
        Self::with_samples(gpu, color_format, SAMPLE_COUNT)
    }

    /// [`Self::new`] for targets with `samples` per pixel (one of
    /// [`SUPPORTED_SAMPLE_COUNTS`](super::SUPPORTED_SAMPLE_COUNTS)).
    pub fn with_samples(
        gpu: &Gpu,
        color_format: wgpu::TextureFormat,
        samples: u32,
    ) -> Result<Self, RenderError> {
        let target = TargetFormat::new(color_format, samples)?;
        let device = gpu.device();
        gpu.scoped("creating the pipelines", || {
            let globals = Globals::new(device);
            let layout = globals.layout();
            Self {
                gpu: gpu.clone(),
                target,
                mesh_pipeline: MeshPipeline::new(device, layout, target),
                grid: Grid::new(device, layout, target),
                lines: Lines::new(device, layout, target),
                points: Points::new(device, layout, target),
                globals,
                meshes: Vec::new(),
            }
        })
    }

    /// The device this renderer draws with.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// The colour format the pipelines were built for.
    pub fn color_format(&self) -> wgpu::TextureFormat {
        self.target.color
    }

    /// Samples per pixel the pipelines were built for.
    pub fn samples(&self) -> u32 {
        self.target.samples
    }

    /// Validates and uploads a mesh; it stays on the GPU as long as the renderer.
    pub fn upload_mesh(&mut self, data: &MeshData) -> Result<MeshId, RenderError> {
        let max_joint = data.validate()?;
        self.upload(data, max_joint, None)
    }

    /// Drops every uploaded mesh (their ids are no longer valid): another model is shown.
    pub fn clear_meshes(&mut self) {
        self.meshes.clear();
    }

    /// Uploads a mesh with a reduced level of detail ([`lod::reduce`]) for views in which it
    /// is small: [`MeshInstance::reduced`](super::MeshInstance::reduced) draws it, and
    /// [`Self::reduction_error`] says how far it may stray. Reducing takes a few milliseconds
    /// per 10 000 triangles.
    pub fn upload_mesh_with_reduction(&mut self, data: &MeshData) -> Result<MeshId, RenderError> {
        let max_joint = data.validate()?;
        self.upload(data, max_joint, lod::reduce(data).as_ref())
    }

    /// How far the reduced level of detail of `mesh` may deviate from its full surface (m);
    /// `None` when it has none.
    pub fn reduction_error(&self, mesh: MeshId) -> Option<f32> {
        self.meshes
            .get(mesh.0 as usize)
            .and_then(GpuMesh::reduction_error)
    }

    fn upload(
        &mut self,
        data: &MeshData,
        max_joint: Option<u32>,
        reduction: Option<&lod::Reduction>,
    ) -> Result<MeshId, RenderError> {
        let id = u32::try_from(self.meshes.len())
            .map(MeshId)
            .map_err(|_| RenderError::InvalidMesh("too many meshes".into()))?;
        let mesh = self.gpu.scoped("uploading a mesh", || {
            self.mesh_pipeline
                .upload(self.gpu.device(), data, max_joint, reduction)
        })?;
        self.meshes.push(mesh);
        Ok(id)
    }

    /// Number of vertices of an uploaded mesh.
    pub fn vertex_count(&self, mesh: MeshId) -> Option<usize> {
        self.meshes.get(mesh.0 as usize).map(GpuMesh::vertex_count)
    }

    /// Checks a frame against the uploaded meshes before any GPU work.
    pub fn check(&self, frame: &FrameInput<'_>) -> Result<(), RenderError> {
        let palette = frame.joint_matrices.len();
        if palette > MAX_JOINTS {
            return Err(RenderError::TooManyJoints {
                count: palette,
                max: MAX_JOINTS,
            });
        }
        let mut seen = HashSet::with_capacity(frame.meshes.len());
        for instance in frame.meshes {
            let id = instance.mesh;
            let mesh = self
                .meshes
                .get(id.0 as usize)
                .ok_or(RenderError::UnknownMesh(id))?;
            if !seen.insert(id) {
                return Err(RenderError::DuplicateMesh(id));
            }
            if let Some(offsets) = instance.offsets
                && offsets.len() != mesh.vertex_count()
            {
                return Err(RenderError::OffsetsLength {
                    mesh: id,
                    expected: mesh.vertex_count(),
                    got: offsets.len(),
                });
            }
            if let Some(joint) = mesh.max_joint()
                && joint as usize >= palette
            {
                return Err(RenderError::MissingJoint {
                    mesh: id,
                    joint,
                    palette,
                });
            }
        }
        Ok(())
    }

    /// Checks `frame`, writes its buffers and records its render pass into `encoder`: clear to
    /// the background, meshes, their wireframe, grid, lines, points, resolved into `resolve` (a view of
    /// [`Self::color_format`] and the size of `targets`; with one sample per pixel the frame
    /// is drawn into it directly).
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &Targets,
        resolve: &wgpu::TextureView,
        frame: &FrameInput<'_>,
    ) -> Result<(), RenderError> {
        self.check(frame)?;
        if targets.samples() != self.target.samples {
            return Err(RenderError::SampleCountMismatch {
                renderer: self.target.samples,
                targets: targets.samples(),
            });
        }
        let (device, queue) = (self.gpu.device(), self.gpu.queue());
        self.globals.write(queue, frame, targets.size());
        self.lines.write(device, queue, frame.lines);
        self.points.write(device, queue, frame.points);
        for instance in frame.meshes {
            // `check` has looked every id up.
            if let Some(mesh) = self.meshes.get_mut(instance.mesh.0 as usize) {
                mesh.write_offsets(queue, encoder, instance.offsets);
            }
        }

        if frame.over_backdrop && targets.samples() > 1 {
            return Err(RenderError::BackdropMultisampled(targets.samples()));
        }
        let [r, g, b] = frame.background.map(f64::from);
        // Multisampled: draw into the attachment, keep only its resolve.
        let (view, resolve_target, store) = match targets.color() {
            Some(msaa) => (msaa, Some(resolve), wgpu::StoreOp::Discard),
            None => (resolve, None, wgpu::StoreOp::Store),
        };
        let load = if frame.over_backdrop {
            wgpu::LoadOp::Load
        } else {
            wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 })
        };
        let colour = wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target,
            ops: wgpu::Operations { load, store },
        };
        let mut pass = begin_pass(encoder, "frame", colour, targets);
        pass.set_bind_group(0, self.globals.bind_group(), &[]);
        for instance in frame.meshes {
            if let Some(mesh) = self.meshes.get(instance.mesh.0 as usize) {
                self.mesh_pipeline.draw(&mut pass, mesh, instance.reduced);
            }
        }
        if frame.wireframe {
            for instance in frame.meshes {
                if let Some(mesh) = self.meshes.get(instance.mesh.0 as usize) {
                    self.mesh_pipeline.draw_wireframe(&mut pass, mesh);
                }
            }
        }
        if frame.grid && !frame.over_backdrop {
            self.grid.draw(&mut pass);
        }
        self.lines.draw(&mut pass, frame.overlay_depth);
        self.points.draw(&mut pass, frame.overlay_depth);
        Ok(())
    }

    /// Records `frame`'s backdrop alone into `view` (single-sampled, the size of `targets`):
    /// the background colour and, when `frame.grid`, the ground grid. Both depend only on the
    /// camera, so a view that plays with a still camera draws them once and starts each frame
    /// from a copy ([`FrameInput::over_backdrop`]): on a software rasteriser the grid's
    /// fragments are a quarter of the 3D view's cost (docs/PERFORMANCE.md).
    pub fn encode_backdrop(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &Targets,
        view: &wgpu::TextureView,
        frame: &FrameInput<'_>,
    ) -> Result<(), RenderError> {
        if targets.samples() != 1 || self.target.samples != 1 {
            return Err(RenderError::BackdropMultisampled(
                targets.samples().max(self.target.samples),
            ));
        }
        self.globals.write(self.gpu.queue(), frame, targets.size());
        let [r, g, b] = frame.background.map(f64::from);
        let colour = wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                store: wgpu::StoreOp::Store,
            },
        };
        let mut pass = begin_pass(encoder, "backdrop", colour, targets);
        if frame.grid {
            pass.set_bind_group(0, self.globals.bind_group(), &[]);
            self.grid.draw(&mut pass);
        }
        Ok(())
    }
}

/// A render pass on `colour` with the depth of `targets`, cleared to the far plane and not kept.
fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    colour: wgpu::RenderPassColorAttachment<'_>,
    targets: &Targets,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[Some(colour)],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: targets.depth(),
            depth_ops: Some(wgpu::Operations {
                load: wgpu::LoadOp::Clear(1.0),
                store: wgpu::StoreOp::Discard,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
