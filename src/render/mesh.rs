//! Skinned triangle meshes: the data a caller uploads once, its GPU buffers and the pipelines
//! that draw it: lit triangles (`shaders/mesh.wgsl`) and, as an overlay, the triangles' edges
//! skinned the same way (`shaders/wireframe.wgsl`).

use std::ops::Range;

use bytemuck::{Pod, Zeroable};
use wgpu::util::DeviceExt as _;

use super::RenderError;
use super::globals::MAX_JOINTS;
use super::lod::Reduction;
use super::pipeline::{self, Depth, PipelineSpec, TargetFormat};

/// A mesh to upload: one vertex set shared by several primitives (materials).
///
/// Positions and normals are in bind space (metres). `joints`/`weights` give up to four
/// influences per vertex, indexing the frame's skinning palette; both empty means a rigid mesh
/// drawn as given. Weights need not sum to one exactly (they are renormalised); a vertex whose
/// weights are all zero is rigid.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Bind-space positions.
    pub positions: Vec<[f32; 3]>,
    /// Bind-space normals, one per position (need not be unit length).
    pub normals: Vec<[f32; 3]>,
    /// Joint indices per vertex (empty for a rigid mesh).
    pub joints: Vec<[u16; 4]>,
    /// Joint weights per vertex (empty for a rigid mesh).
    pub weights: Vec<[f32; 4]>,
    /// Linear RGBA colour per vertex (glTF `COLOR_0`), multiplied with the primitive's base
    /// colour; empty: white.
    pub colors: Vec<[f32; 4]>,
    /// The triangle lists drawn from the vertex set.
    pub primitives: Vec<Primitive>,
}

/// One material's triangles of a [`MeshData`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Primitive {
    /// Triangle list: three vertex indices per triangle, counter-clockwise seen from outside.
    /// Triangles are single-sided (glTF's default): their back faces are not drawn.
    pub indices: Vec<u32>,
    /// Linear RGBA base colour (glTF `baseColorFactor`); alpha is ignored, meshes are opaque.
    pub base_color: [f32; 4],
    /// glTF `roughnessFactor`, 0 (glossy) to 1 (matte): the key light's highlight is smaller
    /// and brighter the smoother the surface (`shaders/mesh.wgsl`).
    pub roughness: f32,
}

/// Names an uploaded mesh in [`FrameInput`](super::FrameInput).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId(pub(crate) u32);

/// The vertex layout of buffer 0 (`VertexIn` locations 0–3 in `mesh.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    joints: [u16; 4],
    weights: [f32; 4],
    color: [f32; 4],
}

impl MeshData {
    /// Checks that the mesh can be drawn: attribute lengths agree, indices are in range,
    /// joint indices fit the palette. Returns the highest joint index with a non-zero weight.
    pub fn validate(&self) -> Result<Option<u32>, RenderError> {
        let n = self.positions.len();
        let bad = |msg: String| Err(RenderError::InvalidMesh(msg));
        if n == 0 {
            return bad("no vertices".into());
        }
        if u32::try_from(n).is_err() {
            return bad(format!("{n} vertices do not fit 32-bit indices"));
        }
        if self.normals.len() != n {
            return bad(format!("{} normals for {n} positions", self.normals.len()));
        }
        if !self.colors.is_empty() && self.colors.len() != n {
            return bad(format!("{} colours for {n} positions", self.colors.len()));
        }
        if self.joints.len() != self.weights.len()
            || !(self.joints.is_empty() || self.joints.len() == n)
        {
            return bad(format!(
                "{} joint sets and {} weight sets for {n} positions (both must be 0 or {n})",
                self.joints.len(),
                self.weights.len()
            ));
        }
        let total: usize = self.primitives.iter().map(|p| p.indices.len()).sum();
        if u32::try_from(total).is_err() {
            return bad(format!(
                "{total} indices in all do not fit one index buffer"
            ));
        }
        for (p, prim) in self.primitives.iter().enumerate() {
            if prim.indices.len() % 3 != 0 {
                return bad(format!(
                    "primitive {p}: {} indices is not a whole number of triangles",
                    prim.indices.len()
                ));
            }
            if let Some(i) = prim.indices.iter().find(|&&i| i as usize >= n) {
                return bad(format!("primitive {p}: index {i} but only {n} vertices"));
            }
        }
        let mut max_joint = None;
        for (v, (j, w)) in self.joints.iter().zip(&self.weights).enumerate() {
            if w.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return bad(format!("vertex {v}: weights {w:?} must be finite and >= 0"));
            }
            for (&joint, &weight) in j.iter().zip(w) {
                if weight > 0.0 {
                    if usize::from(joint) >= MAX_JOINTS {
                        return bad(format!(
                            "vertex {v}: joint {joint} (at most {} joints)",
                            MAX_JOINTS
                        ));
                    }
                    max_joint = max_joint.max(Some(u32::from(joint)));
                }
            }
        }
        Ok(max_joint)
    }

    fn vertices(&self) -> Vec<Vertex> {
        let rigid = ([0u16; 4], [0.0f32; 4]);
        (0..self.positions.len())
            .map(|i| {
                let (joints, weights) = match (self.joints.get(i), self.weights.get(i)) {
                    (Some(&j), Some(&w)) => (j, w),
                    _ => rigid,
                };
                Vertex {
                    position: self.positions[i],
                    normal: self.normals[i],
                    joints,
                    weights,
                    color: self.colors.get(i).copied().unwrap_or([1.0; 4]),
                }
            })
            .collect()
    }
}

/// One primitive on the GPU: its range in the mesh's index buffer and its material.
struct GpuPrimitive {
    indices: Range<u32>,
    material: wgpu::BindGroup,
}

/// The reduced level of detail of an uploaded mesh ([`super::lod`]).
struct GpuReduction {
    /// Per primitive (same order as `GpuMesh::primitives`), its range in the index buffer.
    indices: Vec<Range<u32>>,
    /// The simplifier's bound on the deviation from the full surface (m).
    error: f32,
}

/// An uploaded mesh.
pub(crate) struct GpuMesh {
    vertices: wgpu::Buffer,
    /// Per-vertex offsets (buffer 1), rewritten on frames that have them.
    offsets: wgpu::Buffer,
    /// Whether `offsets` may hold non-zero values (then a frame without offsets clears it).
    offsets_dirty: bool,
    /// With a reduction the vertices are renumbered ([`super::lod::reduced_first`]): for each
    /// uploaded vertex its index in the caller's mesh, by which offsets are gathered.
    order: Option<Vec<u32>>,
    /// The gathered offsets of a frame.
    scratch: Vec<[f32; 3]>,
    indices: Option<wgpu::Buffer>,
    primitives: Vec<GpuPrimitive>,
    /// Fewer triangles over the same vertices, when asked for at upload and worth having.
    reduced: Option<GpuReduction>,
    /// Each edge of the triangles once, as a line list (for the wireframe).
    edges: Option<(wgpu::Buffer, u32)>,
    vertex_count: usize,
    max_joint: Option<u32>,
}

impl GpuMesh {
    /// Number of vertices (and of offsets a frame must give).
    pub(crate) fn vertex_count(&self) -> usize {
        self.vertex_count
    }

    /// The highest joint index the mesh uses, `None` for a rigid mesh.
    pub(crate) fn max_joint(&self) -> Option<u32> {
        self.max_joint
    }

    /// How far the reduced level of detail may deviate from the full surface (m); `None`
    /// when the mesh has none.
    pub(crate) fn reduction_error(&self) -> Option<f32> {
        self.reduced.as_ref().map(|r| r.error)
    }

    /// Writes this frame's offsets, or clears them if the last frame left some.
    pub(crate) fn write_offsets(
        &mut self,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        offsets: Option<&[[f32; 3]]>,
    ) {
        match (offsets, &self.order) {
            (Some(o), Some(order)) => {
                self.scratch.clear();
                self.scratch.extend(
                    order
                        .iter()
                        .map(|&i| o.get(i as usize).copied().unwrap_or_default()),
                );
                queue.write_buffer(&self.offsets, 0, bytemuck::cast_slice(&self.scratch));
                self.offsets_dirty = true;
            }
            (Some(o), None) => {
                queue.write_buffer(&self.offsets, 0, bytemuck::cast_slice(o));
                self.offsets_dirty = true;
            }
            (None, _) if self.offsets_dirty => {
                encoder.clear_buffer(&self.offsets, 0, None);
                self.offsets_dirty = false;
            }
            (None, _) => {}
        }
    }
}

/// The index buffer of a mesh: its primitives' triangles, then `reduction`'s (none when the
/// mesh has no triangles).
fn index_buffer(
    device: &wgpu::Device,
    data: &MeshData,
    reduction: Option<&Reduction>,
) -> Option<wgpu::Buffer> {
    let all_indices: Vec<u32> = data
        .primitives
        .iter()
        .map(|p| &p.indices)
        .chain(reduction.iter().flat_map(|r| &r.primitives))
        .flat_map(|i| i.iter().copied())
        .collect();
    (!all_indices.is_empty()).then(|| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh indices"),
            contents: bytemuck::cast_slice(&all_indices),
            usage: wgpu::BufferUsages::INDEX,
        })
    })
}

/// The wireframe's index buffer (each edge once) and its length; none without edges.
fn edge_buffer(device: &wgpu::Device, data: &MeshData) -> Option<(wgpu::Buffer, u32)> {
    let edge_list = unique_edges(data);
    (!edge_list.is_empty()).then(|| {
        let buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh edges"),
            contents: bytemuck::cast_slice(&edge_list),
            usage: wgpu::BufferUsages::INDEX,
        });
        (buffer, edge_list.len() as u32)
    })
}

/// Where a reduction's primitives lie in the index buffer: after the `full_count` indices of
/// the full mesh.
fn gpu_reduction(r: &Reduction, full_count: usize) -> GpuReduction {
    let mut start = full_count as u32;
    GpuReduction {
        indices: r
            .primitives
            .iter()
            .map(|p| {
                let range = start..start + p.len() as u32;
                start = range.end;
                range
            })
            .collect(),
        error: r.error,
    }
}

/// Every edge of `data`'s triangles once (either direction), as pairs of vertex indices in
/// ascending order of (smaller, larger) index.
pub(crate) fn unique_edges(data: &MeshData) -> Vec<u32> {
    let mut edges: Vec<(u32, u32)> = data
        .primitives
        .iter()
        .flat_map(|p| p.indices.chunks_exact(3))
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .filter(|(a, b)| a != b)
        .map(|(a, b)| (a.min(b), a.max(b)))
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges.into_iter().flat_map(|(a, b)| [a, b]).collect()
}

/// The mesh pipelines and the material layout.
pub(crate) struct MeshPipeline {
    pipeline: wgpu::RenderPipeline,
    wireframe: wgpu::RenderPipeline,
    material_layout: wgpu::BindGroupLayout,
}

impl MeshPipeline {
    pub(crate) fn new(
        device: &wgpu::Device,
        globals: &wgpu::BindGroupLayout,
        target: TargetFormat,
    ) -> Self {
        let material_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("material"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(32),
                },
                count: None,
            }],
        });
        let layout = pipeline::layout(device, "mesh", &[globals, &material_layout]);
        let module =
            pipeline::shader_module(device, "mesh.wgsl", include_str!("../../shaders/mesh.wgsl"));
        let vertex = wgpu::VertexBufferLayout {
            array_stride: size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![
                0 => Float32x3, 1 => Float32x3, 2 => Uint16x4, 3 => Float32x4, 5 => Float32x4
            ],
        };
        let offset = wgpu::VertexBufferLayout {
            array_stride: size_of::<[f32; 3]>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &wgpu::vertex_attr_array![4 => Float32x3],
        };
        let buffers = [Some(vertex), Some(offset)];
        let pipeline = pipeline::create(
            device,
            &PipelineSpec {
                label: "mesh",
                layout: &layout,
                module: &module,
                buffers: &buffers,
                target,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
                depth: Depth::TestWrite,
                alpha_to_coverage: false,
                cull: Some(wgpu::Face::Back),
                topology: wgpu::PrimitiveTopology::TriangleList,
            },
        );
        let wire_layout = pipeline::layout(device, "wireframe", &[globals]);
        let wire_module = pipeline::shader_module(
            device,
            "wireframe.wgsl",
            include_str!("../../shaders/wireframe.wgsl"),
        );
        let wireframe = pipeline::create(
            device,
            &PipelineSpec {
                label: "wireframe",
                layout: &wire_layout,
                module: &wire_module,
                buffers: &buffers,
                target,
                blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                write_mask: wgpu::ColorWrites::COLOR,
                // Tested against the meshes (edges behind the surface stay hidden), not written.
                depth: Depth::TestOnly,
                alpha_to_coverage: false,
                cull: None,
                topology: wgpu::PrimitiveTopology::LineList,
            },
        );
        Self {
            pipeline,
            wireframe,
            material_layout,
        }
    }

    /// Uploads a mesh (the caller has validated it; `max_joint` is what validation returned),
    /// with `reduction`'s triangles after the full ones in its index buffer.
    pub(crate) fn upload(
        &self,
        device: &wgpu::Device,
        data: &MeshData,
        max_joint: Option<u32>,
        reduction: Option<&Reduction>,
    ) -> GpuMesh {
        let renumbered = reduction.map(|r| super::lod::reduced_first(data, r));
        let (data, reduction, order) = match &renumbered {
            Some((d, r, o)) => (d, Some(r), Some(o.clone())),
            None => (data, None, None),
        };
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("mesh vertices"),
            contents: bytemuck::cast_slice(&data.vertices()),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let offsets = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mesh offsets"),
            size: (data.positions.len() * size_of::<[f32; 3]>()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let full_count: usize = data.primitives.iter().map(|p| p.indices.len()).sum();
        let indices = index_buffer(device, data, reduction);
        let edges = edge_buffer(device, data);
        let primitives = self.primitives(device, data);
        let reduced = reduction.map(|r| gpu_reduction(r, full_count));
        GpuMesh {
            vertices,
            offsets,
            offsets_dirty: false,
            order,
            scratch: Vec::new(),
            indices,
            primitives,
            reduced,
            edges,
            vertex_count: data.positions.len(),
            max_joint,
        }
    }

    /// The primitives of a mesh: each one's range of the index buffer and its material.
    fn primitives(&self, device: &wgpu::Device, data: &MeshData) -> Vec<GpuPrimitive> {
        let mut start = 0u32;
        data.primitives
            .iter()
            .map(|p| {
                let end = start + p.indices.len() as u32;
                let material = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("material"),
                    contents: bytemuck::cast_slice(&[p.base_color, [p.roughness, 0.0, 0.0, 0.0]]),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let material = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("material"),
                    layout: &self.material_layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: material.as_entire_binding(),
                    }],
                });
                let prim = GpuPrimitive {
                    indices: start..end,
                    material,
                };
                start = end;
                prim
            })
            .collect()
    }

    /// Draws `mesh` (group 0 is already bound): its reduced level of detail when `reduced`
    /// and it has one.
    pub(crate) fn draw(&self, pass: &mut wgpu::RenderPass<'_>, mesh: &GpuMesh, reduced: bool) {
        let Some(indices) = &mesh.indices else {
            return;
        };
        pass.set_pipeline(&self.pipeline);
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_vertex_buffer(1, mesh.offsets.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        let lod = mesh.reduced.as_ref().filter(|_| reduced);
        for (k, p) in mesh.primitives.iter().enumerate() {
            let range = match lod {
                Some(r) => r
                    .indices
                    .get(k)
                    .cloned()
                    .unwrap_or_else(|| p.indices.clone()),
                None => p.indices.clone(),
            };
            if range.is_empty() {
                continue;
            }
            pass.set_bind_group(1, &p.material, &[]);
            pass.draw_indexed(range, 0, 0..1);
        }
    }

    /// Draws the edges of `mesh`'s triangles, skinned and deformed like its surface (after
    /// the meshes, so that the depth they wrote hides the edges behind them).
    pub(crate) fn draw_wireframe(&self, pass: &mut wgpu::RenderPass<'_>, mesh: &GpuMesh) {
        let Some((edges, count)) = &mesh.edges else {
            return;
        };
        pass.set_pipeline(&self.wireframe);
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_vertex_buffer(1, mesh.offsets.slice(..));
        pass.set_index_buffer(edges.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..*count, 0, 0..1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unique_edges_of_a_quad_are_its_four_sides_and_one_diagonal() {
        let data = MeshData {
            positions: vec![[0.0; 3]; 4],
            normals: vec![[0.0, 0.0, 1.0]; 4],
            primitives: vec![
                Primitive {
                    indices: vec![0, 1, 2],
                    base_color: [1.0; 4],
                    roughness: 0.6,
                },
                // The second triangle in another primitive, sharing the diagonal 0-2 the
                // other way round, plus a degenerate triangle that adds nothing new.
                Primitive {
                    indices: vec![2, 3, 0, 1, 1, 2],
                    base_color: [1.0; 4],
                    roughness: 0.6,
                },
            ],
            ..MeshData::default()
        };
        assert_eq!(unique_edges(&data), [0, 1, 0, 2, 0, 3, 1, 2, 2, 3]);
    }
}
