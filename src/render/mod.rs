//! The renderer: skinned meshes, line and point overlays and a ground grid, drawn with wgpu,
//! headless (lavapipe on a machine without a GPU, GL as the fallback) or into a window surface.
//!
//! It knows nothing of FAPs, BAPs or glTF (`docs/ARCHITECTURE.md`): it takes meshes once
//! ([`MeshData`]) and per frame a [`FrameInput`]: the skinning palette (joint world × inverse
//! bind), per-vertex offsets added before skinning (the face deformation), overlays, a grid
//! switch and a [`Camera`].
//!
//! ```no_run
//! use fbaview::render::{Camera, FrameInput, MeshData, MeshInstance, OffscreenRenderer, Primitive};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! let mut renderer = OffscreenRenderer::new(640, 480)?;
//! let mesh = renderer.upload_mesh(&MeshData {
//!     positions: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
//!     normals: vec![[0.0, 0.0, 1.0]; 3],
//!     primitives: vec![Primitive { indices: vec![0, 1, 2], base_color: [0.8, 0.5, 0.3, 1.0], roughness: 0.6 }],
//!     ..Default::default()
//! })?;
//! let meshes = [MeshInstance::new(mesh)];
//! let image = renderer.render(&FrameInput {
//!     camera: Camera::look_at([0.3, 0.3, 3.0].into(), [0.3, 0.3, 0.0].into(), glam::Vec3::Y),
//!     meshes: &meshes,
//!     ..Default::default()
//! })?;
//! image.save("triangle.png")?;
//! # Ok(()) }
//! ```
//!
//! Pieces: [`gpu`] (device), [`camera`], [`mesh`], [`lod`] (a reduced level of detail over a
//! mesh's own vertices), [`lines`], [`points`], grid, [`targets`]
//! (4× MSAA colour + depth; 1× on request), [`scene`] (all pipelines, target independent), [`readback`],
//! [`offscreen`] (the facade) and [`mod@compare`] (golden images).

pub mod camera;
pub mod compare;
mod error;
pub mod frame;
mod globals;
pub mod gpu;
mod grid;
mod instances;
pub mod lines;
pub mod lod;
pub mod mesh;
pub mod offscreen;
mod overlay;
mod pipeline;
pub mod points;
pub mod readback;
pub mod scene;
pub mod targets;

pub use camera::{Camera, ViewDirection};
pub use compare::{Comparison, Tolerance, compare, write_diff};
pub use error::RenderError;
pub use frame::{
    FrameInput, MeshInstance, OverlayDepth, Shading, linear_to_srgb, srgb, srgb_to_linear,
};
pub use globals::MAX_JOINTS;
pub use gpu::Gpu;
pub use lines::LineSegment;
pub use mesh::{MeshData, MeshId, Primitive};
pub use offscreen::{OFFSCREEN_FORMAT, OffscreenRenderer};
pub use pipeline::{DEPTH_FORMAT, SAMPLE_COUNT, SUPPORTED_SAMPLE_COUNTS};
pub use points::Point;
pub use scene::SceneRenderer;
