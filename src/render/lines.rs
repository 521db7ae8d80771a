//! Line segments (skeleton bones): screen-space quads of a given pixel width
//! (`shaders/lines.wgsl`).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::frame::OverlayDepth;
use super::instances::InstanceBuffer;
use super::overlay::OverlayPipelines;
use super::pipeline::TargetFormat;

/// Width of a [`LineSegment::new`] in pixels.
pub const DEFAULT_LINE_WIDTH: f32 = 2.0;

/// One straight segment from `a` to `b` (world, m), with butt ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineSegment {
    /// One end.
    pub a: Vec3,
    /// The other end.
    pub b: Vec3,
    /// Linear RGBA; alpha below one makes the line partly transparent (through coverage).
    pub color: [f32; 4],
    /// Width in pixels.
    pub width: f32,
}

impl LineSegment {
    /// A segment [`DEFAULT_LINE_WIDTH`] pixels wide.
    pub fn new(a: Vec3, b: Vec3, color: [f32; 4]) -> Self {
        Self {
            a,
            b,
            color,
            width: DEFAULT_LINE_WIDTH,
        }
    }
}

/// Instance layout of `SegmentIn` in `lines.wgsl` (tightly packed, as `vertex_attr_array!`
/// assigns the offsets).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct LineInstance {
    a: [f32; 3],
    width: f32,
    b: [f32; 3],
    color: [f32; 4],
}

/// The line pipelines and this frame's segments.
pub(crate) struct Lines {
    pipelines: OverlayPipelines,
    instances: InstanceBuffer,
    scratch: Vec<LineInstance>,
}

impl Lines {
    pub(crate) fn new(
        device: &wgpu::Device,
        globals: &wgpu::BindGroupLayout,
        target: TargetFormat,
    ) -> Self {
        let layout = wgpu::VertexBufferLayout {
            array_stride: size_of::<LineInstance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![
                0 => Float32x3, 1 => Float32, 2 => Float32x3, 3 => Float32x4
            ],
        };
        let source = include_str!("../../shaders/lines.wgsl");
        Self {
            pipelines: OverlayPipelines::new(device, globals, target, "lines", source, layout),
            instances: InstanceBuffer::new(
                device,
                "line instances",
                256 * size_of::<LineInstance>() as u64,
            ),
            scratch: Vec::new(),
        }
    }

    /// Uploads this frame's segments.
    pub(crate) fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        lines: &[LineSegment],
    ) {
        self.scratch.clear();
        self.scratch.extend(lines.iter().map(|l| LineInstance {
            a: l.a.to_array(),
            width: l.width,
            b: l.b.to_array(),
            color: l.color,
        }));
        self.instances.write(device, queue, &self.scratch);
    }

    /// Draws the segments written last (group 0 is already bound).
    pub(crate) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, depth: OverlayDepth) {
        if self.instances.len() == 0 {
            return;
        }
        pass.set_pipeline(self.pipelines.get(depth));
        pass.set_vertex_buffer(0, self.instances.buffer().slice(..));
        pass.draw(0..6, 0..self.instances.len());
    }
}
