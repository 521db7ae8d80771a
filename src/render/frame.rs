//! What one frame is made of: camera, meshes with their deformation, the skinning palette and
//! overlays. Nothing here knows about FAPs or BAPs.

use glam::Mat4;

use super::camera::Camera;
use super::lines::LineSegment;
use super::mesh::MeshId;
use super::points::Point;

/// Everything [`OffscreenRenderer::render`](super::OffscreenRenderer::render) draws.
#[derive(Clone, Copy, Debug)]
pub struct FrameInput<'a> {
    /// The camera.
    pub camera: Camera,
    /// The meshes to draw (each at most once), with their optional face deformation.
    pub meshes: &'a [MeshInstance<'a>],
    /// Skinning matrices (joint world × inverse bind), one palette shared by all meshes;
    /// at most [`MAX_JOINTS`](super::MAX_JOINTS).
    pub joint_matrices: &'a [Mat4],
    /// Line segments (e.g. skeleton bones), drawn after the meshes.
    pub lines: &'a [LineSegment],
    /// Points (e.g. joint centres, feature points), drawn after the lines.
    pub points: &'a [Point],
    /// Whether the overlays are hidden by the meshes.
    pub overlay_depth: OverlayDepth,
    /// Draw the ground grid at y = 0.
    pub grid: bool,
    /// Draw the edges of the meshes' triangles over them.
    pub wireframe: bool,
    /// Lighting of the meshes.
    pub shading: Shading,
    /// Background colour, linear RGB (opaque).
    pub background: [f32; 3],
    /// The target already holds this frame's backdrop (background and grid, drawn by
    /// [`SceneRenderer::encode_backdrop`](super::SceneRenderer::encode_backdrop) and copied
    /// in): draw over it instead of clearing, and skip the grid. Single-sampled targets only.
    /// The grid then lies under every mesh, where it is otherwise drawn over the parts of a
    /// mesh below the ground (the soles of the feet).
    pub over_backdrop: bool,
}

impl Default for FrameInput<'_> {
    /// The default camera, nothing to draw but the grid, lit, neutral grey background.
    fn default() -> Self {
        Self {
            camera: Camera::default(),
            meshes: &[],
            joint_matrices: &[],
            lines: &[],
            points: &[],
            overlay_depth: OverlayDepth::OnTop,
            grid: true,
            wireframe: false,
            shading: Shading::Lit,
            background: DEFAULT_BACKGROUND,
            over_backdrop: false,
        }
    }
}

/// The default background: a neutral dark grey (sRGB 64, 66, 70).
pub const DEFAULT_BACKGROUND: [f32; 3] = [0.051_269_5, 0.054_480_2, 0.061_246_1];

/// One mesh in a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshInstance<'a> {
    /// The uploaded mesh.
    pub mesh: MeshId,
    /// Per-vertex offsets added to the bind-space positions before skinning (one per vertex),
    /// or `None` for the undeformed mesh.
    pub offsets: Option<&'a [[f32; 3]]>,
    /// Draw the mesh's reduced level of detail, when it was uploaded with one
    /// ([`SceneRenderer::upload_mesh_with_reduction`](super::SceneRenderer::upload_mesh_with_reduction)).
    pub reduced: bool,
}

impl<'a> MeshInstance<'a> {
    /// The undeformed mesh.
    pub fn new(mesh: MeshId) -> Self {
        Self {
            mesh,
            offsets: None,
            reduced: false,
        }
    }

    /// The mesh with per-vertex offsets.
    pub fn with_offsets(mesh: MeshId, offsets: &'a [[f32; 3]]) -> Self {
        Self {
            mesh,
            offsets: Some(offsets),
            reduced: false,
        }
    }

    /// The same instance drawn with its reduced level of detail (when `reduced` and it has one).
    pub fn reduced(self, reduced: bool) -> Self {
        Self { reduced, ..self }
    }
}

/// How meshes are lit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Shading {
    /// Key, fill and rim lights that follow the camera, hemisphere ambient, a soft highlight.
    #[default]
    Lit,
    /// The base colour as is (for masks and colour checks).
    Unlit,
}

/// Whether overlays (lines, points) are depth-tested against the meshes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OverlayDepth {
    /// Drawn over everything (a skeleton seen through the skin).
    #[default]
    OnTop,
    /// Hidden where a mesh is in front.
    Tested,
}

/// One sRGB-encoded channel (0..=255) to linear (the IEC 61966-2-1 curve).
pub fn srgb_to_linear(c: u8) -> f32 {
    let c = f32::from(c) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// A linear channel to sRGB-encoded 0..=255, rounded (the inverse of [`srgb_to_linear`]).
pub fn linear_to_srgb(c: f32) -> u8 {
    let c = c.clamp(0.0, 1.0);
    let s = if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

/// An opaque linear RGBA colour from sRGB-encoded 0..=255 channels (as a colour picker shows).
pub fn srgb(r: u8, g: u8, b: u8) -> [f32; 4] {
    [srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), 1.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips_every_value() {
        for c in 0..=255u8 {
            assert_eq!(linear_to_srgb(srgb_to_linear(c)), c);
        }
    }

    #[test]
    fn known_points_of_the_curve() {
        assert!((srgb_to_linear(128) - 0.215_861).abs() < 1e-5);
        assert_eq!(linear_to_srgb(0.5), 188);
        assert_eq!(DEFAULT_BACKGROUND.map(linear_to_srgb), [64, 66, 70]);
    }
}
