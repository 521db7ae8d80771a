//! BAP values to joint rotations and world transforms (`docs/BODY-AND-FACE.md` §2.2).
//!
//! How a file's numbers become rotations is the [`PoseOptions`] (built from a producer
//! convention, `crate::convention`): for each joint *j*, the BAPs that turn it, each about one body
//! axis with a sign, composed in a given order, θ = value × angle unit × sign, and
//!
//! ```text
//! R_j    = R(a₁, θ₁) · R(a₂, θ₂) · R(a₃, θ₃)            (column vectors: the last is applied first)
//! M_j    = M_parent(j) · T(c_j) · R_j · T(−c_j)          (c_j: Annex 5 centre, body frame)
//! M_root = T(t) · T(c_root) · R_root · T(−c_root)        (t: BAPs 181–183, or the reading's, → m)
//! ```
//!
//! Under a [`JointTable::Standard`] reading every rotational BAP turns about its table axis
//! (`BapDef::axis_greta`, §2.3) with the sign of a [`SignPreset`] (§2.4), composed in one
//! [`RotationOrder`] for every joint; a [`JointTable::Listed`] reading names the joints a
//! producer's player moves, each with its own BAPs, axes, signs and order (the others move
//! nothing, as in that player). Extension BAPs 187–296 move nothing.
//!
//! On a reduced skeleton each joint's rotation is the product of the rotations listed by
//! [`rotation_sources`](super::rotation_sources) (§2.5).
//!
//! A [`PoseRig`] precomputes, per joint, which BAP slots feed which axis with which factor, so
//! posing a frame ([`PoseRig::pose_into`]) is a single pass over the joints that allocates
//! nothing.

use glam::{EulerRot, Mat4, Quat, Vec3};

use super::fold::rotation_sources;
use super::signs::SignPreset;
use super::skeleton::Skeleton;
use crate::anim::BapAngleUnit;
use crate::standard::bap::{BAPS, BapKind, bap};
use crate::standard::{Axis, NUM_BAPS, SignedAxis};

/// The order in which one joint's three axis rotations compose, outermost first:
/// `[Z, Y, X]` is `R = Rz · Ry · Rx` (X applied first).
pub type RotationOrder = [Axis; 3];

/// `R = Rz · Ry · Rx`: Greta's `eulerXYZToQuaternion` (`docs/BODY-AND-FACE.md` §2.2).
pub const ORDER_ZYX: RotationOrder = [Axis::Z, Axis::Y, Axis::X];

/// `R = Rz · Rx · Ry`: the rotation about the vertical axis (the twisting or torsion of a limb
/// segment or vertebra, which hangs or stands along Y in the neutral posture) is applied first,
/// about the segment's own axis (see `docs/FORMATS.md`, "Composition order").
pub const ORDER_ZXY: RotationOrder = [Axis::Z, Axis::X, Axis::Y];

/// One BAP of a [`JointRule`]: it turns the joint about `axis` by `sign` × its angle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BapTerm {
    /// BAP number (1–186).
    pub bap: u16,
    /// The body axis it turns about.
    pub axis: Axis,
    /// +1 or −1.
    pub sign: i8,
}

/// The rotation of one H-Anim joint in a [`JointTable::Listed`] reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointRule {
    /// H-Anim joint name.
    pub joint: &'static str,
    /// Its BAPs, outermost first: `R = R(terms[0]) · R(terms[1]) · …`.
    pub terms: &'static [BapTerm],
}

/// Which BAPs turn which joint, about which axis, with which sign and in which order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointTable {
    /// Every rotational BAP on its table joint and axis, signs from a preset, one order for all.
    Standard {
        /// The sign column.
        signs: SignPreset,
        /// The composition order of every joint.
        order: RotationOrder,
    },
    /// Only the joints of these rule lists move, each by its rules (a joint named in several
    /// lists composes their terms in list order: one list per BAP numbering a player read).
    Listed(&'static [&'static [JointRule]]),
}

/// The root translation: by default BAPs 181 (vertical), 182 (lateral), 183 (frontal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootTranslation {
    /// The BAPs of the vertical, lateral and frontal translation (181, 182, 183 in the standard
    /// numbering).
    pub baps: [u16; 3],
    /// Metres per file unit.
    pub metres_per_unit: f32,
    /// The body direction each of the vertical, lateral and frontal BAP moves the figure along.
    pub axes: [SignedAxis; 3],
}

impl RootTranslation {
    /// The overview's reading: BAPs 181-183 in millimetres along the BAP table's axes
    /// (181 vertical = +Y, 182 lateral = +X, 183 frontal = +Z; `BapDef::axis_greta`, checked by
    /// a test).
    pub const MILLIMETRES: RootTranslation = RootTranslation {
        baps: [181, 182, 183],
        metres_per_unit: 1e-3,
        axes: [SignedAxis::POS_Y, SignedAxis::POS_X, SignedAxis::POS_Z],
    };
}

/// How BAP values are read: everything a producer convention decides for the body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseOptions {
    /// Joints, axes, signs and composition order.
    pub joints: JointTable,
    /// Unit of rotational BAP values.
    pub angle_unit: BapAngleUnit,
    /// Unit and axes of the root translation.
    pub translation: RootTranslation,
}

impl Default for PoseOptions {
    /// The overview's reading (`mpeg4`): visage signs, [`ORDER_ZXY`], 1e-5 rad, millimetres.
    fn default() -> Self {
        PoseOptions::standard(SignPreset::Visage, ORDER_ZXY)
    }
}

impl PoseOptions {
    /// A standard-table reading with 1e-5 rad and millimetres.
    pub fn standard(signs: SignPreset, order: RotationOrder) -> Self {
        PoseOptions {
            joints: JointTable::Standard { signs, order },
            angle_unit: BapAngleUnit::default(),
            translation: RootTranslation::MILLIMETRES,
        }
    }

    /// The same reading with another sign preset (a standard table keeps its order; a listed
    /// one becomes the standard table in [`ORDER_ZXY`]).
    pub fn with_signs(mut self, signs: SignPreset) -> Self {
        let order = match self.joints {
            JointTable::Standard { order, .. } => order,
            JointTable::Listed(_) => ORDER_ZXY,
        };
        self.joints = JointTable::Standard { signs, order };
        self
    }
}

/// What one BAP number does under a reading (the inspector names it by this: under VREng's old
/// numbering BAP 170 is the root's vertical translation, not `r_thumb_flexion`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BapMeaning {
    /// It turns this H-Anim joint (the standard table's joint, or the player's).
    Rotation {
        /// The joint it turns.
        joint: &'static str,
    },
    /// It moves the root: 0 vertical, 1 lateral, 2 frontal.
    Translation {
        /// Which of the three translations.
        along: usize,
    },
    /// It moves nothing under this reading (an extension BAP, or one the player ignores).
    Nothing,
}

impl PoseOptions {
    /// What BAP `number` (1–296) does under this reading.
    pub fn meaning(&self, number: u16) -> BapMeaning {
        if let Some(along) = self.translation.baps.iter().position(|&b| b == number) {
            return BapMeaning::Translation { along };
        }
        match self.joints {
            JointTable::Standard { .. } => match bap(number) {
                Some(d) if d.kind == BapKind::Rotation => d
                    .joint
                    .map_or(BapMeaning::Nothing, |joint| BapMeaning::Rotation { joint }),
                _ => BapMeaning::Nothing,
            },
            JointTable::Listed(lists) => lists
                .iter()
                .flat_map(|rules| rules.iter())
                .find(|r| r.terms.iter().any(|t| t.bap == number))
                .map_or(BapMeaning::Nothing, |r| BapMeaning::Rotation {
                    joint: r.joint,
                }),
        }
    }
}

/// One BAP feeding one axis: angle = `baps[slot] * scale` radians.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Term {
    slot: u16,
    scale: f32,
    axis: Axis,
}

impl Term {
    /// The angle in radians; a non-finite value counts as 0.
    #[inline]
    fn angle(self, baps: &[f32; NUM_BAPS]) -> f32 {
        let a = baps[usize::from(self.slot)] * self.scale;
        if a.is_finite() { a } else { 0.0 }
    }
}

/// `q · (c + s·e)` for the unit quaternion of a rotation about one body axis (`e` = i, j or k),
/// written out: 8 multiplications instead of a general quaternion product's 16.
#[inline]
fn mul_axis(q: Quat, axis: Axis, s: f32, c: f32) -> Quat {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    match axis {
        Axis::X => Quat::from_xyzw(x * c + w * s, y * c + z * s, z * c - y * s, w * c - x * s),
        Axis::Y => Quat::from_xyzw(x * c - z * s, y * c + w * s, z * c + x * s, w * c - y * s),
        Axis::Z => Quat::from_xyzw(x * c + y * s, y * c - x * s, z * c + w * s, w * c - z * s),
    }
}

/// The rotation of a joint's terms, outermost first: `R(terms[0]) · R(terms[1]) · …`, each axis
/// rotation multiplied in with [`mul_axis`] and zero angles skipped.
#[inline]
fn rotation(terms: &[Term], baps: &[f32; NUM_BAPS]) -> Quat {
    let mut q = Quat::IDENTITY;
    for t in terms {
        let a = t.angle(baps);
        if a != 0.0 {
            let (s, c) = (a * 0.5).sin_cos();
            q = mul_axis(q, t.axis, s, c);
        }
    }
    q
}

/// `(θZ, θY, θX)` in radians when `terms` compose as `Rz · Ry · Rx` (or a part of it: each axis
/// at most once, in that order).
fn zyx_angles(terms: &[Term], baps: &[f32; NUM_BAPS]) -> Option<Vec3> {
    let rank = |a: Axis| match a {
        Axis::Z => 0,
        Axis::Y => 1,
        Axis::X => 2,
    };
    let mut v = Vec3::ZERO;
    let mut last = None;
    for t in terms {
        let r = rank(t.axis);
        if last.is_some_and(|l| l >= r) {
            return None;
        }
        last = Some(r);
        v[r] = t.angle(baps);
    }
    Some(v)
}

/// Precomputed per joint.
#[derive(Debug, Clone, PartialEq)]
struct RigJoint {
    parent: Option<usize>,
    /// Annex 5 centre.
    centre: Vec3,
    /// Range of `PoseRig::terms`: the axis rotations of every H-Anim joint that drives this
    /// one (one on the full skeleton, several folded ones on a reduced skeleton), in order.
    terms: (u32, u32),
}

/// A skeleton made ready to pose from BAP frames.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRig {
    skeleton: Skeleton,
    options: PoseOptions,
    joints: Vec<RigJoint>,
    terms: Vec<Term>,
    /// The translation BAPs (181–183 unless the reading says otherwise): slot and metres per
    /// file unit along the translation axis.
    translation: Vec<(u16, Vec3)>,
}

/// World transforms of every joint of a [`PoseRig`]'s skeleton, by skeleton index.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Pose {
    /// World position of each joint centre, metres.
    pub positions: Vec<Vec3>,
    /// World rotation of each joint (the product of the rotations from the root down).
    pub rotations: Vec<Quat>,
    /// World matrix `M_j` of each joint: maps a point of the joint's segment in the neutral pose
    /// (body frame) to its posed position.
    pub matrices: Vec<Mat4>,
}

impl Pose {
    fn resize(&mut self, n: usize) {
        self.positions.resize(n, Vec3::ZERO);
        self.rotations.resize(n, Quat::IDENTITY);
        self.matrices.resize(n, Mat4::IDENTITY);
    }
}

/// The axis rotations of H-Anim joint `joint` under `options`, outermost first, appended to
/// `out`.
fn joint_terms(joint: &str, options: PoseOptions, out: &mut Vec<Term>) {
    let unit = options.angle_unit.radians_per_unit() as f32;
    let term = |number: u16, axis: Axis, sign: f32| Term {
        slot: number - 1,
        scale: sign * unit,
        axis,
    };
    match options.joints {
        JointTable::Standard { signs, order } => {
            let mut by_axis: [Option<Term>; 3] = [None; 3];
            let index = |a: Axis| order.iter().position(|o| *o == a).unwrap_or(0);
            for b in BAPS.iter().filter(|b| b.joint == Some(joint)) {
                let Some((axis, sign)) = signs.axis_sign(b) else {
                    continue;
                };
                let slot = &mut by_axis[index(axis)];
                if slot.is_some() {
                    // Two BAPs on one axis (no standard joint has that): one after the other.
                    out.extend(by_axis.iter().flatten());
                    by_axis = [None; 3];
                }
                by_axis[index(axis)] = Some(term(b.number, axis, sign));
            }
            out.extend(by_axis.iter().flatten());
        }
        JointTable::Listed(lists) => {
            for rule in lists
                .iter()
                .flat_map(|l| l.iter())
                .filter(|r| r.joint == joint)
            {
                for t in rule.terms {
                    if bap(t.bap).is_some_and(|b| b.kind == BapKind::Rotation) {
                        out.push(term(t.bap, t.axis, f32::from(t.sign)));
                    }
                }
            }
        }
    }
}

impl PoseRig {
    /// Prepares `skeleton` for posing with `options`.
    pub fn new(skeleton: Skeleton, options: PoseOptions) -> Self {
        let sources = rotation_sources(&skeleton);
        let mut terms = Vec::new();
        let joints = skeleton
            .joints()
            .iter()
            .zip(&sources)
            .map(|(j, src)| {
                let start = terms.len() as u32;
                for name in src {
                    joint_terms(name, options, &mut terms);
                }
                RigJoint {
                    parent: j.parent,
                    centre: j.centre,
                    terms: (start, terms.len() as u32),
                }
            })
            .collect();
        let t = options.translation;
        let translation = t
            .baps
            .into_iter()
            .zip(t.axes)
            .map(|(n, a)| (n - 1, a.vector() * t.metres_per_unit))
            .collect();
        PoseRig {
            skeleton,
            options,
            joints,
            terms,
            translation,
        }
    }

    /// The full skeleton with the given options.
    pub fn full(options: PoseOptions) -> Self {
        Self::new(Skeleton::full(), options)
    }

    /// The skeleton.
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The options.
    pub fn options(&self) -> PoseOptions {
        self.options
    }

    /// A pose with buffers sized for this rig (the neutral pose).
    pub fn new_pose(&self) -> Pose {
        self.pose(&[0.0; NUM_BAPS])
    }

    /// Poses one frame of BAP values (BAP n at `baps[n-1]`, as in `anim::Frame::baps`).
    pub fn pose(&self, baps: &[f32; NUM_BAPS]) -> Pose {
        let mut p = Pose::default();
        self.pose_into(baps, &mut p);
        p
    }

    /// The HumanoidRoot translation of the reading's translation BAPs (181–183), metres.
    pub fn root_translation(&self, baps: &[f32; NUM_BAPS]) -> Vec3 {
        self.translation.iter().fold(Vec3::ZERO, |t, &(slot, k)| {
            let v = baps[usize::from(slot)];
            if v.is_finite() { t + k * v } else { t }
        })
    }

    /// Poses one frame into `out`, reusing its buffers (no allocation once they have this rig's
    /// size). Non-finite BAP values count as 0.
    pub fn pose_into(&self, baps: &[f32; NUM_BAPS], out: &mut Pose) {
        out.resize(self.joints.len());
        let t = self.root_translation(baps);
        // M_j = [Q_j | τ_j]; with M_j = M_p · T(c_j) · R_j · T(−c_j): Q_j = Q_p · R_j,
        // p_j = M_p(c_j) and τ_j = p_j − Q_j c_j. Written this way (rather than
        // p_p + Q_p (c_j − c_p)) the neutral pose gives every centre back bit for bit. The
        // rotation is turned into a matrix once and serves both products.
        for (j, rj) in self.joints.iter().enumerate() {
            let local = self.local_rotation_of(rj, baps);
            let (q, p) = match rj.parent {
                None => (local, rj.centre + t),
                Some(pi) => (
                    out.rotations[pi] * local,
                    out.matrices[pi].transform_point3(rj.centre),
                ),
            };
            let m = Mat4::from_quat(q);
            let tau = p - m.transform_vector3(rj.centre);
            out.rotations[j] = q;
            out.positions[j] = p;
            out.matrices[j] = Mat4::from_cols(m.x_axis, m.y_axis, m.z_axis, tau.extend(1.0));
        }
    }

    #[inline]
    fn terms_of(&self, rj: &RigJoint) -> &[Term] {
        &self.terms[rj.terms.0 as usize..rj.terms.1 as usize]
    }

    #[inline]
    fn local_rotation_of(&self, rj: &RigJoint, baps: &[f32; NUM_BAPS]) -> Quat {
        rotation(self.terms_of(rj), baps)
    }

    /// The rotation of joint `j` (skeleton index) relative to its parent, `R_j` of §2.2.
    pub fn local_rotation(&self, baps: &[f32; NUM_BAPS], j: usize) -> Quat {
        self.joints
            .get(j)
            .map_or(Quat::IDENTITY, |rj| self.local_rotation_of(rj, baps))
    }

    /// `R_j` as the angles `(θZ, θY, θX)` (radians) with `R_j = Rz(θZ) · Ry(θY) · Rx(θX)`: the
    /// BAP angles themselves where the joint's terms compose in that order, else a
    /// decomposition of the rotation.
    pub fn local_euler_zyx(&self, baps: &[f32; NUM_BAPS], j: usize) -> Vec3 {
        let Some(rj) = self.joints.get(j) else {
            return Vec3::ZERO;
        };
        if let Some(angles) = zyx_angles(self.terms_of(rj), baps) {
            return angles;
        }
        let (z, y, x) = self.local_rotation_of(rj, baps).to_euler(EulerRot::ZYX);
        Vec3::new(z, y, x)
    }

    /// Indices of the BAPs (0-based slots) that move joint `j`, including folded ones.
    pub fn bap_slots(&self, j: usize) -> Vec<usize> {
        self.joints.get(j).map_or_else(Vec::new, |rj| {
            self.terms_of(rj)
                .iter()
                .map(|t| usize::from(t.slot))
                .collect()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glam_zyx_is_rz_ry_rx() {
        let (z, y, x) = (0.3f32, -0.7f32, 1.1f32);
        let q = Quat::from_rotation_z(z) * Quat::from_rotation_y(y) * Quat::from_rotation_x(x);
        let (a, b, c) = q.to_euler(EulerRot::ZYX);
        assert!((a - z).abs() < 1e-5 && (b - y).abs() < 1e-5 && (c - x).abs() < 1e-5);
        let r = Quat::from_euler(EulerRot::ZYX, z, y, x);
        assert!(r.abs_diff_eq(q, 1e-6));
    }

    #[test]
    fn every_bap_joint_has_its_baps() {
        let rig = PoseRig::full(PoseOptions::default());
        let mut seen = [false; NUM_BAPS];
        for j in 0..rig.skeleton().len() {
            for s in rig.bap_slots(j) {
                assert!(!seen[s]);
                seen[s] = true;
            }
            let (a, b) = rig.joints[j].terms;
            assert!(b - a <= 3, "{}", rig.skeleton().joints()[j].name);
        }
        // 1-180 and 184-186 rotate, 181-183 translate, 187-296 do nothing.
        for (i, s) in seen.iter().enumerate() {
            assert_eq!(*s, i < 180 || (183..186).contains(&i), "BAP {}", i + 1);
        }
        assert_eq!(rig.translation.len(), 3);
    }

    #[test]
    fn mul_axis_is_the_quaternion_product() {
        let q = Quat::from_euler(EulerRot::ZXY, 0.4, -1.2, 2.3);
        for (axis, a) in [(Axis::X, 0.7f32), (Axis::Y, -1.9), (Axis::Z, 2.8)] {
            let (s, c) = (a * 0.5).sin_cos();
            let want = q * Quat::from_axis_angle(axis.unit(), a);
            assert!(mul_axis(q, axis, s, c).abs_diff_eq(want, 1e-6), "{axis:?}");
        }
    }

    #[test]
    fn millimetres_run_along_the_table_axes() {
        let t = RootTranslation::MILLIMETRES;
        assert_eq!(t.baps, [181, 182, 183]);
        for (n, a) in t.baps.into_iter().zip(t.axes) {
            let def = bap(n).unwrap();
            assert_eq!(def.kind, BapKind::Translation);
            assert_eq!(def.axis_greta, Some(a), "BAP {n}");
        }
    }

    #[test]
    fn neutral_pose_is_the_centres() {
        let rig = PoseRig::full(PoseOptions::default());
        let p = rig.new_pose();
        for (i, j) in rig.skeleton().joints().iter().enumerate() {
            assert_eq!(p.positions[i], j.centre, "{}", j.name);
            assert_eq!(p.rotations[i], Quat::IDENTITY);
        }
    }

    #[test]
    fn non_finite_values_count_as_zero() {
        let rig = PoseRig::full(PoseOptions::default());
        let mut baps = [0.0; NUM_BAPS];
        baps[37] = f32::NAN;
        baps[180] = f32::INFINITY;
        assert_eq!(rig.pose(&baps), rig.new_pose());
    }
}
