//! The MPEG-4 body: the skeleton built from the joint centres of the overview's Annex 5, the BAP
//! to joint-rotation mapping, forward kinematics, and reduced skeletons.
//!
//! * [`Skeleton`] (`skeleton.rs`): the 87 BAP joints of Annex 5 with their centres (metres, +Y up,
//!   +Z forward, +X the figure's left; `docs/BODY-AND-FACE.md` §0, §1.3), the H-Anim parent tree
//!   (§1.1) and the LOA 1/2/3 subsets (§6), or any subset named joint by joint.
//! * [`PoseRig`] (`pose.rs`): BAP values to per-joint rotations and world transforms
//!   (`docs/BODY-AND-FACE.md` §2.2), with the sign presets of [`SignPreset`] (`signs.rs`, §2.4).
//! * `fold.rs`: which BAP joints drive each joint of a reduced skeleton (§2.5).
//!
//! Extension BAPs 187–296 are carried by the animation model but move nothing here.

mod fold;
mod pose;
mod signs;
mod skeleton;

pub use fold::rotation_sources;
pub use pose::{
    BapMeaning, BapTerm, JointRule, JointTable, ORDER_ZXY, ORDER_ZYX, Pose, PoseOptions, PoseRig,
    RootTranslation, RotationOrder,
};
pub use signs::SignPreset;
pub use skeleton::{Skeleton, SkeletonJoint};

/// Why a skeleton could not be built.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BodyError {
    /// A level of articulation other than 1, 2 or 3 (`docs/BODY-AND-FACE.md` §6).
    #[error("unknown level of articulation {0} (expected 1, 2 or 3)")]
    InvalidLoa(u8),
    /// A name that is not an H-Anim joint of `standard::joints::JOINTS`.
    #[error("unknown joint `{0}`")]
    UnknownJoint(String),
    /// A face joint (eyeball, eyelid, eyebrow, jaw): no BAP drives it and Annex 5 gives it no
    /// centre.
    #[error("joint `{0}` has no Annex 5 centre (face joints are driven by FAPs, not BAPs)")]
    NoCentre(String),
    /// The same joint named twice.
    #[error("joint `{0}` named twice")]
    DuplicateJoint(String),
    /// Every skeleton needs `HumanoidRoot`, the joint the root BAPs 181–186 move.
    #[error("a skeleton needs HumanoidRoot")]
    MissingRoot,
}
