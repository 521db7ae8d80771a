//! The face: FAP values to feature-point motion and mesh deformation (overview section 2 and
//! Annexes 1–3; `docs/BODY-AND-FACE.md` §3, §4).
//!
//! [`FaceRig::new`] measures the FAPU on the avatar's own neutral feature points ([`Fapu0`],
//! overview Table 1) and builds, for every low-level FAP, what it moves: a zone of influence
//! around its feature point (raised cosine, restricted to the face regions the avatar declares,
//! §4.6 option 2), the jaw, an eyeball, a pupil, the head or the tongue. [`FaceRig::deform`]
//! turns one frame of FAP values into vertex offsets (rest frame, added before skinning) and the
//! rigid motions of [`crate::avatar::FaceJoints`]. Visemes and expressions (FAPs 1 and 2) are
//! expanded into low-level FAPs by the presets of [`highlevel`] first. [`BlendshapeFit`] plays
//! the same FAPs on a model's named face targets instead (ARKit, VRM, Oculus visemes).
//!
//! This is the CPU reference; the renderer applies the same offsets and joint matrices on the
//! GPU.

mod blendshape_fit;
mod fapu;
mod fold_guard;
pub mod highlevel;
mod regions;
mod rig;
mod seams;

pub use blendshape_fit::{BlendshapeFit, GroupResidual, RESIDUAL_PROBE_M};
pub use fapu::Fapu0;
pub use regions::{FpRegion, fp_region};
pub use rig::{FaceDeform, FaceRig};

/// Why a face cannot be animated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FaceError {
    #[error("the model carries no MPEG-4 face binding (extras.mpeg4, docs/AVATAR.md)")]
    NoBinding,
    #[error("feature point {0} is needed to measure the FAPU but the model does not bind it")]
    MissingFapuPoint(&'static str),
    #[error("FAPU {name} measures {value} on this model: its feature points are misplaced")]
    BadFapu { name: &'static str, value: f32 },
    #[error(
        "the model has no named face targets (ARKit, VRM or Oculus viseme names, docs/AVATAR.md)"
    )]
    NoFaceTargets,
}
