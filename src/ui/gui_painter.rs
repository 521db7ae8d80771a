//! Draws egui's tessellated output with wgpu: the window's painter, in place of
//! `egui_wgpu::Renderer`.
//!
//! Why our own: on lavapipe (llvmpipe) a shader's branches are executed under a mask, both
//! sides, on every pixel. egui-wgpu's fragment shader carries a software bilinear filter (four
//! texel loads and integer wrap arithmetic, for reproducible test snapshots) and a dithering
//! path behind uniform flags; llvmpipe pays for them even when they are off. With the UI of the
//! viewer that was about 15 ms of a 1280×720 frame, most of its egui time
//! (docs/PERFORMANCE.md). `shaders/gui.wgsl` is one texture sample times the vertex colour.
//!
//! What it supports is what the viewer's UI produces: meshes of egui's vertices with any of the
//! managed textures (fonts, images) or of a native texture registered here (the 3D view when it
//! is shown as an egui image), clipped by scissor rectangles. Paint callbacks are not drawn.
//! egui_kittest's snapshot tests keep `egui_wgpu` (`RendererOptions::PREDICTABLE`).

use std::collections::HashMap;

use bytemuck::{Pod, Zeroable};
use egui::epaint::{ImageDelta, Primitive};
use egui::{ClippedPrimitive, TextureId};
use egui::{TextureFilter, TextureOptions, TextureWrapMode};

/// The size of the target: pixels, and pixels per point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Screen {
    /// Target width and height in pixels.
    pub size_in_pixels: [u32; 2],
    /// egui's scale.
    pub pixels_per_point: f32,
}

/// One egui vertex as the GPU reads it (`VertexIn` of `gui.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GuiVertex {
    pos: [f32; 2],
    uv: [f32; 2],
    color: [u8; 4],
}

/// A texture and the bind group that samples it.
struct GuiTexture {
    /// `None` for a native texture (the caller owns it).
    texture: Option<wgpu::Texture>,
    bind_group: wgpu::BindGroup,
    /// Sampling decodes sRGB (an `*Srgb` native texture): drawn through `fs_srgb`.
    srgb: bool,
}

/// One recorded draw: a scissor rectangle, a texture and a range of the index buffer.
struct Draw {
    scissor: [u32; 4],
    texture: TextureId,
    indices: std::ops::Range<u32>,
}

/// A growable GPU buffer.
struct Growing {
    buffer: wgpu::Buffer,
    usage: wgpu::BufferUsages,
    label: &'static str,
}

impl Growing {
    fn new(device: &wgpu::Device, label: &'static str, usage: wgpu::BufferUsages) -> Self {
        let usage = usage | wgpu::BufferUsages::COPY_DST;
        Growing {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 1 << 16,
                usage,
                mapped_at_creation: false,
            }),
            usage,
            label,
        }
    }

    /// Writes `bytes` at the start, growing (to the next power of two) when they do not fit.
    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        if bytes.is_empty() {
            return;
        }
        if bytes.len() as u64 > self.buffer.size() {
            self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(self.label),
                size: (bytes.len() as u64).next_power_of_two(),
                usage: self.usage,
                mapped_at_creation: false,
            });
        }
        // Buffer writes must be a multiple of 4 bytes.
        let whole = bytes.len() / 4 * 4;
        queue.write_buffer(&self.buffer, 0, &bytes[..whole]);
        if whole < bytes.len() {
            let mut tail = [0u8; 4];
            tail[..bytes.len() - whole].copy_from_slice(&bytes[whole..]);
            queue.write_buffer(&self.buffer, whole as u64, &tail);
        }
    }
}

/// The layout of group 0: the screen size, a uniform of the vertex stage.
fn screen_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("gui screen"),
        entries: &[wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(16),
            },
            count: None,
        }],
    })
}

/// The layout of group 1: a texture and its sampler, for the fragment stage.
fn texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("gui texture"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: true },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            },
            wgpu::BindGroupLayoutEntry {
                binding: 1,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
        ],
    })
}

/// The pipeline for targets of `format`: egui's vertices (position, uv, colour), triangles
/// unculled, premultiplied-alpha blending.
fn gui_pipeline(
    device: &wgpu::Device,
    format: wgpu::TextureFormat,
    screen_layout: &wgpu::BindGroupLayout,
    texture_layout: &wgpu::BindGroupLayout,
    fragment: &str,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("gui.wgsl"),
        source: wgpu::ShaderSource::Wgsl(include_str!("../../shaders/gui.wgsl").into()),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("gui"),
        bind_group_layouts: &[Some(screen_layout), Some(texture_layout)],
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("gui"),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: size_of::<GuiVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![
                    0 => Float32x2, 1 => Float32x2, 2 => Unorm8x4
                ],
            })],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: None,
        multisample: wgpu::MultisampleState::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: Some(wgpu::BlendState {
                    color: wgpu::BlendComponent {
                        src_factor: wgpu::BlendFactor::One,
                        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                        operation: wgpu::BlendOperation::Add,
                    },
                    alpha: wgpu::BlendComponent {
                        src_factor: wgpu::BlendFactor::OneMinusDstAlpha,
                        dst_factor: wgpu::BlendFactor::One,
                        operation: wgpu::BlendOperation::Add,
                    },
                }),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// egui's painter on wgpu (see the module comment).
pub struct GuiPainter {
    pipeline: wgpu::RenderPipeline,
    /// The pipeline of sRGB-decoding native textures ([`GuiPainter::register_native_texture`]).
    srgb_pipeline: wgpu::RenderPipeline,
    texture_layout: wgpu::BindGroupLayout,
    screen_buffer: wgpu::Buffer,
    screen_group: wgpu::BindGroup,
    textures: HashMap<TextureId, GuiTexture>,
    samplers: HashMap<TextureOptions, wgpu::Sampler>,
    next_native: u64,
    vertices: Growing,
    indices: Growing,
    draws: Vec<Draw>,
    staged: (Vec<GuiVertex>, Vec<u32>),
}

impl GuiPainter {
    /// The pipeline for targets of `format` (a gamma-space format: `Bgra8Unorm`,
    /// `Rgba8Unorm`; egui blends in gamma space).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let screen_layout = screen_layout(device);
        let texture_layout = texture_layout(device);
        let screen_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("gui screen"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let screen_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gui screen"),
            layout: &screen_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: screen_buffer.as_entire_binding(),
            }],
        });
        let pipeline = gui_pipeline(device, format, &screen_layout, &texture_layout, "fs_main");
        let srgb_pipeline =
            gui_pipeline(device, format, &screen_layout, &texture_layout, "fs_srgb");
        GuiPainter {
            pipeline,
            srgb_pipeline,
            texture_layout,
            screen_buffer,
            screen_group,
            textures: HashMap::new(),
            samplers: HashMap::new(),
            next_native: 0,
            vertices: Growing::new(device, "gui vertices", wgpu::BufferUsages::VERTEX),
            indices: Growing::new(device, "gui indices", wgpu::BufferUsages::INDEX),
            draws: Vec::new(),
            staged: (Vec::new(), Vec::new()),
        }
    }

    fn sampler(&mut self, device: &wgpu::Device, options: TextureOptions) -> wgpu::Sampler {
        self.samplers
            .entry(options)
            .or_insert_with(|| {
                let filter = |f: TextureFilter| match f {
                    TextureFilter::Nearest => wgpu::FilterMode::Nearest,
                    TextureFilter::Linear => wgpu::FilterMode::Linear,
                };
                let address = match options.wrap_mode {
                    TextureWrapMode::ClampToEdge => wgpu::AddressMode::ClampToEdge,
                    TextureWrapMode::Repeat => wgpu::AddressMode::Repeat,
                    TextureWrapMode::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
                };
                device.create_sampler(&wgpu::SamplerDescriptor {
                    label: Some("gui sampler"),
                    address_mode_u: address,
                    address_mode_v: address,
                    mag_filter: filter(options.magnification),
                    min_filter: filter(options.minification),
                    mipmap_filter: match options.mipmap_mode {
                        Some(TextureFilter::Linear) => wgpu::MipmapFilterMode::Linear,
                        _ => wgpu::MipmapFilterMode::Nearest,
                    },
                    ..Default::default()
                })
            })
            .clone()
    }

    fn bind(
        &self,
        device: &wgpu::Device,
        view: &wgpu::TextureView,
        sampler: &wgpu::Sampler,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gui texture"),
            layout: &self.texture_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(sampler),
                },
            ],
        })
    }

    /// Applies one of egui's texture updates: a whole new image, or a patch of an existing one.
    /// A patch of a texture that does not exist is ignored (egui sends the whole image first).
    pub fn update_texture(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        id: TextureId,
        delta: &ImageDelta,
    ) {
        let egui::ImageData::Color(image) = &delta.image;
        let [w, h] = image.size;
        if w == 0 || h == 0 {
            return;
        }
        let bytes: Vec<u8> = image.pixels.iter().flat_map(|c| c.to_array()).collect();
        let extent = wgpu::Extent3d {
            width: w as u32,
            height: h as u32,
            depth_or_array_layers: 1,
        };
        let (texture, origin) = match delta.pos {
            Some([x, y]) => {
                let Some(t) = self.textures.get(&id).and_then(|t| t.texture.clone()) else {
                    return;
                };
                (
                    t,
                    wgpu::Origin3d {
                        x: x as u32,
                        y: y as u32,
                        z: 0,
                    },
                )
            }
            None => {
                let texture = device.create_texture(&wgpu::TextureDescriptor {
                    label: Some("gui texture"),
                    size: extent,
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8Unorm,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                    view_formats: &[],
                });
                let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
                let sampler = self.sampler(device, delta.options);
                let bind_group = self.bind(device, &view, &sampler);
                self.textures.insert(
                    id,
                    GuiTexture {
                        texture: Some(texture.clone()),
                        bind_group,
                        srgb: false,
                    },
                );
                (texture, wgpu::Origin3d::ZERO)
            }
        };
        queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin,
                aspect: wgpu::TextureAspect::All,
            },
            &bytes,
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * w as u32),
                rows_per_image: Some(h as u32),
            },
            extent,
        );
    }

    /// Forgets a texture egui freed.
    pub fn free_texture(&mut self, id: TextureId) {
        self.textures.remove(&id);
    }

    /// Makes a texture of the caller's (an `Rgba8Unorm` view, gamma-encoded as egui's images
    /// are) available to egui as an image; `id` re-points an earlier registration.
    pub fn register_native_texture(
        &mut self,
        device: &wgpu::Device,
        view: &wgpu::TextureView,
        filter: TextureFilter,
        id: Option<TextureId>,
        srgb: bool,
    ) -> TextureId {
        let id = id.unwrap_or_else(|| {
            self.next_native += 1;
            TextureId::User(self.next_native)
        });
        let sampler = self.sampler(
            device,
            TextureOptions {
                magnification: filter,
                minification: filter,
                ..TextureOptions::default()
            },
        );
        let bind_group = self.bind(device, view, &sampler);
        self.textures.insert(
            id,
            GuiTexture {
                texture: None,
                bind_group,
                srgb,
            },
        );
        id
    }

    /// Uploads the frame's vertices and indices and records its draws.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        primitives: &[ClippedPrimitive],
        screen: Screen,
    ) {
        let ppp = screen.pixels_per_point.max(1e-3);
        let [pw, ph] = screen.size_in_pixels;
        let points = [pw as f32 / ppp, ph as f32 / ppp, 0.0, 0.0];
        queue.write_buffer(&self.screen_buffer, 0, bytemuck::cast_slice(&points));
        let (vertices, indices) = &mut self.staged;
        vertices.clear();
        indices.clear();
        self.draws.clear();
        for p in primitives {
            let Primitive::Mesh(mesh) = &p.primitive else {
                // Paint callbacks: nothing in the viewer's UI uses them.
                continue;
            };
            if mesh.indices.is_empty() || !self.textures.contains_key(&mesh.texture_id) {
                continue;
            }
            // The clip rectangle in pixels, inside the target.
            let c = p.clip_rect;
            let x0 = ((c.min.x * ppp).round().max(0.0) as u32).min(pw);
            let y0 = ((c.min.y * ppp).round().max(0.0) as u32).min(ph);
            let x1 = ((c.max.x * ppp).round().max(0.0) as u32).min(pw);
            let y1 = ((c.max.y * ppp).round().max(0.0) as u32).min(ph);
            if x1 <= x0 || y1 <= y0 {
                continue;
            }
            let start = indices.len() as u32;
            // The indices point into the one vertex buffer directly: WebGL2 draws with no base
            // vertex (wgpu's `DownlevelFlags::BASE_VERTEX`), so none is used anywhere.
            let base_vertex = vertices.len() as u32;
            vertices.extend(mesh.vertices.iter().map(|v| GuiVertex {
                pos: [v.pos.x, v.pos.y],
                uv: [v.uv.x, v.uv.y],
                color: v.color.to_array(),
            }));
            indices.extend(mesh.indices.iter().map(|&i| i + base_vertex));
            self.draws.push(Draw {
                scissor: [x0, y0, x1 - x0, y1 - y0],
                texture: mesh.texture_id,
                indices: start..indices.len() as u32,
            });
        }
        self.vertices
            .write(device, queue, bytemuck::cast_slice(vertices.as_slice()));
        self.indices
            .write(device, queue, bytemuck::cast_slice(indices.as_slice()));
    }

    /// Draws what [`Self::prepare`] recorded into `pass` (a pass on a target of the size given
    /// there).
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        if self.draws.is_empty() {
            return;
        }
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.screen_group, &[]);
        pass.set_vertex_buffer(0, self.vertices.buffer.slice(..));
        pass.set_index_buffer(self.indices.buffer.slice(..), wgpu::IndexFormat::Uint32);
        let mut srgb = false;
        for d in &self.draws {
            let Some(t) = self.textures.get(&d.texture) else {
                continue;
            };
            if t.srgb != srgb {
                srgb = t.srgb;
                pass.set_pipeline(if srgb {
                    &self.srgb_pipeline
                } else {
                    &self.pipeline
                });
            }
            let [x, y, w, h] = d.scissor;
            pass.set_scissor_rect(x, y, w, h);
            pass.set_bind_group(1, &t.bind_group, &[]);
            pass.draw_indexed(d.indices.clone(), 0, 0..1);
        }
    }
}
