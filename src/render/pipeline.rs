//! What every pipeline shares: sample count, depth format, shader assembly and one constructor
//! for the render pipeline descriptor (wgpu 30 field names, `docs/GRAPHICS.md` §2.2).

use super::RenderError;

/// Samples per pixel of the colour and depth attachments by default (resolved before
/// read-back). 1 is the other supported count: on lavapipe a 4× frame costs about 2.5 times the
/// CPU of a 1× one, which a viewer may prefer while playing.
pub const SAMPLE_COUNT: u32 = 4;

/// The sample counts every WebGPU device supports for the renderer's formats.
pub const SUPPORTED_SAMPLE_COUNTS: [u32; 2] = [1, 4];

/// What the pipelines render into: colour format and samples per pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct TargetFormat {
    pub color: wgpu::TextureFormat,
    pub samples: u32,
}

impl TargetFormat {
    /// Checks the sample count.
    pub(crate) fn new(color: wgpu::TextureFormat, samples: u32) -> Result<Self, RenderError> {
        if SUPPORTED_SAMPLE_COUNTS.contains(&samples) {
            Ok(Self { color, samples })
        } else {
            Err(RenderError::InvalidSampleCount(samples))
        }
    }

    /// Whether overlays can carry their alpha as coverage (needs more than one sample);
    /// single-sampled, they blend instead.
    pub(crate) fn alpha_to_coverage(&self) -> bool {
        self.samples > 1
    }
}

/// Format of the depth attachment.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// `shaders/common.wgsl` (bind group 0) followed by one pipeline's shader.
pub(crate) fn shader_module(
    device: &wgpu::Device,
    label: &str,
    source: &str,
) -> wgpu::ShaderModule {
    let mut wgsl = String::from(include_str!("../../shaders/common.wgsl"));
    wgsl.push('\n');
    wgsl.push_str(source);
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    })
}

/// How a pipeline treats depth.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Depth {
    /// Tested (less-or-equal) and written: opaque geometry.
    TestWrite,
    /// Tested, not written: blended geometry (the grid).
    TestOnly,
    /// Neither tested nor written: overlays drawn on top of everything.
    Ignore,
}

/// The parts that differ between the renderer's pipelines.
pub(crate) struct PipelineSpec<'a> {
    pub label: &'a str,
    pub layout: &'a wgpu::PipelineLayout,
    pub module: &'a wgpu::ShaderModule,
    pub buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub target: TargetFormat,
    pub blend: Option<wgpu::BlendState>,
    /// `COLOR` for anything that must leave the (opaque) alpha of the background alone.
    pub write_mask: wgpu::ColorWrites,
    pub depth: Depth,
    pub alpha_to_coverage: bool,
    /// `Some(Back)` for meshes (single-sided, as glTF's default; halves the triangles lavapipe
    /// rasterises), `None` for the camera-facing overlay quads and the grid.
    pub cull: Option<wgpu::Face>,
    /// `TriangleList` for everything but the wireframe's `LineList`.
    pub topology: wgpu::PrimitiveTopology,
}

/// Builds a pipeline with entry points `vs_main`/`fs_main` and counter-clockwise front faces.
pub(crate) fn create(device: &wgpu::Device, spec: &PipelineSpec<'_>) -> wgpu::RenderPipeline {
    let (write, compare) = match spec.depth {
        Depth::TestWrite => (true, wgpu::CompareFunction::LessEqual),
        Depth::TestOnly => (false, wgpu::CompareFunction::LessEqual),
        Depth::Ignore => (false, wgpu::CompareFunction::Always),
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(spec.label),
        layout: Some(spec.layout),
        vertex: wgpu::VertexState {
            module: spec.module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: spec.buffers,
        },
        primitive: wgpu::PrimitiveState {
            topology: spec.topology,
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: spec.cull,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write),
            depth_compare: Some(compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: spec.target.samples,
            mask: !0,
            alpha_to_coverage_enabled: spec.alpha_to_coverage,
        },
        fragment: Some(wgpu::FragmentState {
            module: spec.module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: spec.target.color,
                blend: spec.blend,
                write_mask: spec.write_mask,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A pipeline layout over the given bind group layouts, without immediates.
pub(crate) fn layout(
    device: &wgpu::Device,
    label: &str,
    groups: &[&wgpu::BindGroupLayout],
) -> wgpu::PipelineLayout {
    let groups: Vec<Option<&wgpu::BindGroupLayout>> = groups.iter().copied().map(Some).collect();
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: &groups,
        immediate_size: 0,
    })
}
