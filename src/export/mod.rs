//! Exports of a posed animation to formats other tools read: [`bvh`] (BioVision hierarchy and
//! motion).

pub mod bvh;
pub mod glb;
pub mod gltf;
pub mod images;
pub mod sheet;

/// Why an export failed.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The animation has no body track: there is nothing to pose.
    #[error("{file}: the animation has no body track (a .bvh holds body motion, from BAPs)")]
    NoBody { file: String },
    /// Writing the file failed.
    #[error(transparent)]
    Write(#[from] crate::formats::Error),
}

impl crate::blame::BadInput for ExportError {
    /// True when the input is at fault (the CLI exits 2), false for machine failures.
    fn is_bad_input(&self) -> bool {
        match self {
            ExportError::NoBody { .. } => true,
            ExportError::Write(e) => e.is_bad_input(),
        }
    }
}
