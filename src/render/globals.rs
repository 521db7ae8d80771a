//! Bind group 0, shared by every pipeline: the per-frame uniforms (camera, light rig, viewport,
//! grid) and the skinning palette. `shaders/common.wgsl` declares the same layout.

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3};

use super::camera::Camera;
use super::frame::{FrameInput, Shading};

/// Most skinning matrices one frame may carry. The palette is a uniform array of this many
/// `mat4x4<f32>` (16 KiB, the smallest uniform binding size wgpu guarantees, also on GL).
pub const MAX_JOINTS: usize = 256;

/// The grid fades out between these multiples of the eye–target distance (from the eye).
const GRID_FADE: (f32, f32) = (1.0, 4.0);

/// Per-frame uniforms, laid out as `struct Globals` in `shaders/common.wgsl` (only vec4s and a
/// mat4, so the std140 and Rust layouts agree without padding).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GlobalsUniform {
    view_proj: [[f32; 4]; 4],
    /// xyz: eye position.
    eye: [f32; 4],
    /// xyz: unit direction towards the light; w unused. Colours are linear RGB × intensity.
    key_dir: [f32; 4],
    key_color: [f32; 4],
    fill_dir: [f32; 4],
    fill_color: [f32; 4],
    rim_dir: [f32; 4],
    rim_color: [f32; 4],
    /// Hemisphere ambient: light from above and from below.
    sky: [f32; 4],
    ground: [f32; 4],
    /// width, height, 1/width, 1/height in pixels.
    viewport: [f32; 4],
    /// x: 1 for unlit shading; y: half size of the grid quad; z, w: grid fade start and end
    /// distance from the eye.
    options: [f32; 4],
    /// xz: centre of the grid quad (under the camera target).
    grid_centre: [f32; 4],
}

/// The uniform buffers of group 0 and their bind group.
pub(crate) struct Globals {
    layout: wgpu::BindGroupLayout,
    uniforms: wgpu::Buffer,
    palette: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    /// The palette as plain floats (glam's `Mat4` is not `Pod` without its bytemuck feature).
    scratch: Vec<[f32; 16]>,
}

impl Globals {
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let entry = |binding, size: usize| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: wgpu::BufferSize::new(size as u64),
            },
            count: None,
        };
        let palette_size = MAX_JOINTS * size_of::<Mat4>();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[
                entry(0, size_of::<GlobalsUniform>()),
                entry(1, palette_size),
            ],
        });
        let buffer = |label, size: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let uniforms = buffer("globals", size_of::<GlobalsUniform>());
        let palette = buffer("skinning palette", palette_size);
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: palette.as_entire_binding(),
                },
            ],
        });
        Self {
            layout,
            uniforms,
            palette,
            bind_group,
            scratch: Vec::with_capacity(MAX_JOINTS),
        }
    }

    pub(crate) fn layout(&self) -> &wgpu::BindGroupLayout {
        &self.layout
    }

    pub(crate) fn bind_group(&self) -> &wgpu::BindGroup {
        &self.bind_group
    }

    /// Writes this frame's uniforms and palette (only the matrices given; the caller has checked
    /// that there are at most [`MAX_JOINTS`]).
    pub(crate) fn write(&mut self, queue: &wgpu::Queue, frame: &FrameInput<'_>, size: (u32, u32)) {
        let u = uniforms(&frame.camera, frame.shading, size);
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
        if !frame.joint_matrices.is_empty() {
            self.scratch.clear();
            self.scratch
                .extend(frame.joint_matrices.iter().map(Mat4::to_cols_array));
            queue.write_buffer(&self.palette, 0, bytemuck::cast_slice(&self.scratch));
        }
    }
}

/// The uniform values for one frame. The light rig follows the camera (key from upper left
/// front, fill from the right, rim from behind above), so every view reads the shape.
fn uniforms(camera: &Camera, shading: Shading, (width, height): (u32, u32)) -> GlobalsUniform {
    let (w, h) = (width as f32, height as f32);
    let (right, up, back) = camera.basis();
    let in_view = |x: f32, y: f32, z: f32| {
        let v = (right * x + up * y + back * z).normalize_or_zero();
        [v.x, v.y, v.z, 0.0]
    };
    let color = |c: Vec3, intensity: f32| {
        let c = c * intensity;
        [c.x, c.y, c.z, 0.0]
    };
    let distance = camera.eye.distance(camera.target).max(0.5);
    let (fade_start, fade_end) = (distance * GRID_FADE.0, distance * GRID_FADE.1);
    GlobalsUniform {
        view_proj: camera.view_proj(w / h).to_cols_array_2d(),
        eye: camera.eye.extend(1.0).to_array(),
        key_dir: in_view(-0.55, 0.65, 0.55),
        key_color: color(Vec3::new(1.0, 0.96, 0.9), 0.85),
        fill_dir: in_view(0.75, 0.05, 0.6),
        fill_color: color(Vec3::new(0.8, 0.87, 1.0), 0.3),
        rim_dir: in_view(0.2, 0.5, -0.85),
        rim_color: color(Vec3::new(0.9, 0.95, 1.0), 0.35),
        sky: color(Vec3::new(0.85, 0.9, 1.0), 0.2),
        ground: color(Vec3::new(1.0, 0.95, 0.85), 0.07),
        viewport: [w, h, 1.0 / w, 1.0 / h],
        options: [
            if shading == Shading::Unlit { 1.0 } else { 0.0 },
            fade_end,
            fade_start,
            fade_end,
        ],
        grid_centre: [camera.target.x, 0.0, camera.target.z, 0.0],
    }
}
