//! The ground grid at y = 0 (`shaders/grid.wgsl`): a quad generated in the vertex shader, sized
//! and faded from the camera (see `globals.rs`), blended over what is behind it.

use super::pipeline::{self, Depth, PipelineSpec, TargetFormat};

/// The grid pipeline (it has no buffers of its own).
pub(crate) struct Grid {
    pipeline: wgpu::RenderPipeline,
}

impl Grid {
    pub(crate) fn new(
        device: &wgpu::Device,
        globals: &wgpu::BindGroupLayout,
        target: TargetFormat,
    ) -> Self {
        let layout = pipeline::layout(device, "grid", &[globals]);
        let module =
            pipeline::shader_module(device, "grid.wgsl", include_str!("../../shaders/grid.wgsl"));
        let pipeline = pipeline::create(
            device,
            &PipelineSpec {
                label: "grid",
                layout: &layout,
                module: &module,
                buffers: &[],
                target,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::COLOR,
                depth: Depth::TestOnly,
                alpha_to_coverage: false,
                cull: None,
                topology: wgpu::PrimitiveTopology::TriangleList,
            },
        );
        Self { pipeline }
    }

    /// Draws the grid (group 0 is already bound). Draw it after opaque geometry, which hides it.
    pub(crate) fn draw(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_pipeline(&self.pipeline);
        pass.draw(0..6, 0..1);
    }
}
