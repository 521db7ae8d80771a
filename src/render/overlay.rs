//! What the two overlay kinds (lines, points) share: a pair of pipelines, one drawn on top of
//! everything and one depth-tested, both with alpha-to-coverage so overlays need no sorting
//! (single-sampled targets blend the alpha instead).

use super::frame::OverlayDepth;
use super::pipeline::{self, Depth, PipelineSpec, TargetFormat};

/// The on-top and the depth-tested variant of one overlay pipeline.
pub(crate) struct OverlayPipelines {
    on_top: wgpu::RenderPipeline,
    tested: wgpu::RenderPipeline,
}

impl OverlayPipelines {
    /// Both variants of the overlay shader `source` with one instance buffer of `instance`
    /// layout.
    pub(crate) fn new(
        device: &wgpu::Device,
        globals: &wgpu::BindGroupLayout,
        target: TargetFormat,
        label: &'static str,
        source: &str,
        instance: wgpu::VertexBufferLayout<'_>,
    ) -> Self {
        let layout = pipeline::layout(device, label, &[globals]);
        let module = pipeline::shader_module(device, label, source);
        let buffers = [Some(instance)];
        let make = |depth| {
            pipeline::create(
                device,
                &PipelineSpec {
                    label,
                    layout: &layout,
                    module: &module,
                    buffers: &buffers,
                    target,
                    blend: (!target.alpha_to_coverage())
                        .then_some(wgpu::BlendState::ALPHA_BLENDING),
                    // Coverage, not alpha, carries the transparency: keep the opaque alpha.
                    write_mask: wgpu::ColorWrites::COLOR,
                    depth,
                    alpha_to_coverage: target.alpha_to_coverage(),
                    cull: None,
                    topology: wgpu::PrimitiveTopology::TriangleList,
                },
            )
        };
        Self {
            on_top: make(Depth::Ignore),
            tested: make(Depth::TestWrite),
        }
    }

    /// The variant for `depth`.
    pub(crate) fn get(&self, depth: OverlayDepth) -> &wgpu::RenderPipeline {
        match depth {
            OverlayDepth::OnTop => &self.on_top,
            OverlayDepth::Tested => &self.tested,
        }
    }
}
