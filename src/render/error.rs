//! The renderer's one error type.

use super::mesh::MeshId;

/// Everything that can go wrong while setting up the GPU, uploading a mesh or rendering a frame.
///
/// Input errors (a wrong offsets length, an unknown mesh, a joint index past the palette) are
/// reported before any GPU work, so a frame either renders completely or not at all.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No adapter on any enabled backend (on Debian: install `mesa-vulkan-drivers libvulkan1`
    /// for lavapipe, or Mesa's EGL/GL packages for the GL fallback).
    #[error(
        "no graphics adapter found (backends tried: {backends}); for software rendering install \
         lavapipe (Debian: mesa-vulkan-drivers libvulkan1) or Mesa's EGL/GL"
    )]
    NoAdapter {
        /// The backends that were enabled, e.g. `vulkan, gl`.
        backends: String,
    },
    /// Adapters exist, but none could open a device.
    #[error("no adapter could open a device: {}", tried.join("; "))]
    NoDevice {
        /// One `adapter name (backend): error` entry per adapter tried, in the order tried.
        tried: Vec<String>,
    },
    /// The requested image size is zero or exceeds the device's texture limit.
    #[error("image size {width}x{height} is not supported (each side must be 1..={max})")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// The device's `max_texture_dimension_2d`.
        max: u32,
    },
    /// Mesh data that cannot be drawn (mismatched attribute lengths, out-of-range indices, ...).
    #[error("invalid mesh: {0}")]
    InvalidMesh(String),
    /// A frame names a mesh this renderer never uploaded.
    #[error("unknown mesh {0:?}")]
    UnknownMesh(MeshId),
    /// A frame lists the same mesh twice (each uploaded mesh is drawn at most once per frame).
    #[error("mesh {0:?} is listed twice in one frame")]
    DuplicateMesh(MeshId),
    /// The per-vertex offsets of a mesh do not have one entry per vertex.
    #[error("mesh {mesh:?}: {got} vertex offsets given, the mesh has {expected} vertices")]
    OffsetsLength {
        /// The mesh.
        mesh: MeshId,
        /// Its vertex count.
        expected: usize,
        /// The number of offsets given.
        got: usize,
    },
    /// A skinned mesh refers to a joint the frame's matrix palette does not have.
    #[error("mesh {mesh:?} uses joint {joint}, but the frame has only {palette} skinning matrices")]
    MissingJoint {
        /// The mesh.
        mesh: MeshId,
        /// The highest joint index the mesh uses.
        joint: u32,
        /// The length of the frame's palette.
        palette: usize,
    },
    /// The frame's matrix palette is longer than the renderer supports.
    #[error("{count} skinning matrices given, at most {max} are supported")]
    TooManyJoints {
        /// Matrices given.
        count: usize,
        /// [`MAX_JOINTS`](super::MAX_JOINTS).
        max: usize,
    },
    /// A sample count other than 1 or 4.
    #[error("{0} samples per pixel are not supported (1 or 4)")]
    InvalidSampleCount(u32),
    /// Attachments with another sample count than the renderer's pipelines.
    #[error("the renderer draws with {renderer} samples per pixel, the targets have {targets}")]
    SampleCountMismatch {
        /// The renderer's sample count.
        renderer: u32,
        /// The attachments' sample count.
        targets: u32,
    },
    /// [`FrameInput::over_backdrop`](super::FrameInput::over_backdrop) with multisampled targets
    /// (the multisampled attachment is not kept between frames).
    #[error("drawing over a backdrop needs single-sampled targets, these have {0} samples")]
    BackdropMultisampled(u32),
    /// wgpu reported an error (validation, out of memory or internal) during an operation.
    #[error("GPU error while {during}: {source}")]
    Gpu {
        /// What the renderer was doing.
        during: &'static str,
        /// wgpu's error.
        #[source]
        source: wgpu::Error,
    },
    /// Waiting for the GPU failed (device lost or timeout).
    #[error("waiting for the GPU failed: {0}")]
    Poll(#[from] wgpu::PollError),
    /// Mapping the read-back buffer failed.
    #[error("reading the image back from the GPU failed: {0}")]
    Readback(String),
}
