//! Points (joint centres, feature points): screen-space discs of a given pixel diameter
//! (`shaders/points.wgsl`).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::frame::OverlayDepth;
use super::instances::InstanceBuffer;
use super::overlay::OverlayPipelines;
use super::pipeline::TargetFormat;

/// Diameter of a [`Point::new`] in pixels.
pub const DEFAULT_POINT_SIZE: f32 = 6.0;

/// A disc facing the camera, centred on `position`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Centre (world, m).
    pub position: Vec3,
    /// Linear RGBA; alpha below one makes the disc partly transparent (through coverage).
    pub color: [f32; 4],
    /// Diameter in pixels.
    pub size: f32,
}

impl Point {
    /// A point [`DEFAULT_POINT_SIZE`] pixels across.
    pub fn new(position: Vec3, color: [f32; 4]) -> Self {
        Self {
            position,
            color,
            size: DEFAULT_POINT_SIZE,
        }
    }
}

/// Instance layout of `PointIn` in `points.wgsl` (tightly packed, as `vertex_attr_array!`
/// assigns the offsets).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct PointInstance {
    position: [f32; 3],
    size: f32,
    color: [f32; 4],
}

/// The point pipelines and this frame's points.
pub(crate) struct Points {
    pipelines: OverlayPipelines,
    instances: InstanceBuffer,
    scratch: Vec<PointInstance>,
}

impl Points {
    pub(crate) fn new(
        device: &wgpu::Device,
        globals: &wgpu::BindGroupLayout,
        target: TargetFormat,
    ) -> Self {
        let layout = wgpu::VertexBufferLayout {
            array_stride: size_of::<PointInstance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32, 2 => Float32x4],
        };
        let source = include_str!("../../shaders/points.wgsl");
        Self {
            pipelines: OverlayPipelines::new(device, globals, target, "points", source, layout),
            instances: InstanceBuffer::new(
                device,
                "point instances",
                256 * size_of::<PointInstance>() as u64,
            ),
            scratch: Vec::new(),
        }
    }

    /// Uploads this frame's points.
    pub(crate) fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, points: &[Point]) {
        self.scratch.clear();
        self.scratch.extend(points.iter().map(|p| PointInstance {
            position: p.position.to_array(),
            size: p.size,
            color: p.color,
        }));
        self.instances.write(device, queue, &self.scratch);
    }

    /// Draws the points written last (group 0 is already bound).
    pub(crate) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, depth: OverlayDepth) {
        if self.instances.len() == 0 {
            return;
        }
        pass.set_pipeline(self.pipelines.get(depth));
        pass.set_vertex_buffer(0, self.instances.buffer().slice(..));
        pass.draw(0..6, 0..self.instances.len());
    }
}
