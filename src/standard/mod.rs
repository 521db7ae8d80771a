//! The MPEG-4 Face and Body Animation tables as plain `const` data.
//!
//! One definition each: FAPs (ISO/IEC 14496-2 Table C-1, as given in Annex 1 of the Visage
//! overview, whose sections `docs/BITSTREAM.md`, "Sources", lists), BAPs (Annex 4), FAP and BAP
//! groups (sections 2.1 and 3.2), visemes (Annex 2), expressions (Annex 3), facial feature points
//! (Figure 2; `docs/BODY-AND-FACE.md` §4.4) and the joint centres of Annex 5. Nothing here is
//! computed at run time and nothing here knows about files, bitstreams or rendering.

pub mod bap;
pub mod expression;
pub mod fap;
pub mod feature_points;
pub mod joints;
pub mod viseme;

/// Number of FAPs: two high-level (viseme, expression) and 66 low-level ones.
pub const NUM_FAPS: usize = 68;
/// Number of BAPs including the 110 extension BAPs 187–296 (BAP file format 3.2).
pub const NUM_BAPS: usize = 296;
/// Number of standard BAPs (1–186); 187–296 are user-defined extension BAPs.
pub const NUM_STANDARD_BAPS: usize = 186;
/// Number of FAP groups (overview section 2.1).
pub const NUM_FAP_GROUPS: usize = 10;
/// Number of BAP groups (overview section 3.2).
pub const NUM_BAP_GROUPS: usize = 24;

/// A body or face axis, in the H-Anim / MPEG-4 frame: +X the figure's left, +Y up, +Z forward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Axis {
    /// Lateral: toward the figure's (face's) left.
    X,
    /// Vertical: up.
    Y,
    /// Frontal: forward, out of the face.
    Z,
}

impl Axis {
    /// The unit vector of the axis.
    pub fn unit(self) -> glam::Vec3 {
        match self {
            Axis::X => glam::Vec3::X,
            Axis::Y => glam::Vec3::Y,
            Axis::Z => glam::Vec3::Z,
        }
    }
}

/// An axis with a sign: `sign` is +1 or -1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SignedAxis {
    /// The axis.
    pub axis: Axis,
    /// +1 or -1.
    pub sign: i8,
}

impl SignedAxis {
    /// The signed unit vector (`sign` × the axis).
    pub fn vector(self) -> glam::Vec3 {
        self.axis.unit() * f32::from(self.sign)
    }

    /// +X, toward the figure's (face's) left.
    pub const POS_X: SignedAxis = SignedAxis {
        axis: Axis::X,
        sign: 1,
    };
    /// −X, toward the figure's (face's) right.
    pub const NEG_X: SignedAxis = SignedAxis {
        axis: Axis::X,
        sign: -1,
    };
    /// +Y, up.
    pub const POS_Y: SignedAxis = SignedAxis {
        axis: Axis::Y,
        sign: 1,
    };
    /// −Y, down.
    pub const NEG_Y: SignedAxis = SignedAxis {
        axis: Axis::Y,
        sign: -1,
    };
    /// +Z, forward (out of the face, the gaze direction).
    pub const POS_Z: SignedAxis = SignedAxis {
        axis: Axis::Z,
        sign: 1,
    };
    /// −Z, backward.
    pub const NEG_Z: SignedAxis = SignedAxis {
        axis: Axis::Z,
        sign: -1,
    };
}
