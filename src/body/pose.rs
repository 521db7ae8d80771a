//! BAP values to joint rotations and world transforms (`body-and-face.md` §2.2).
//!
//! For each joint *j* with BAPs on the X, Y and Z body axes (table §2.3, `BapDef::axis_greta`),
//! θ = value × angle unit × sign (sign from the [`SignPreset`], §2.4), and
//!
//! ```text
//! R_j    = Rz(θZ) · Ry(θY) · Rx(θX)                     (column vectors: X is applied first)
//! M_j    = M_parent(j) · T(c_j) · R_j · T(−c_j)          (c_j: Annex 5 centre, body frame)
//! M_root = T(t) · T(c_root) · R_root · T(−c_root)        (t: BAPs 182, 181, 183 in mm → m)
//! ```
//!
//! The root rotation is BAPs 186 (`rt_body_tilt`, X), 184 (`rt_body_turn`, Y) and 185
//! (`rt_body_roll`, Z); the root translation axes come from the table too (181 vertical = +Y,
//! 182 lateral = +X, 183 frontal = +Z). Extension BAPs 187–296 move nothing.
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
use crate::standard::bap::{BAPS, BapKind};
use crate::standard::{Axis, NUM_BAPS};

/// How BAP values are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PoseOptions {
    /// Sign convention (`--bap-signs`).
    pub signs: SignPreset,
    /// Unit of rotational BAP values (`--bap-angle-unit`).
    pub angle_unit: BapAngleUnit,
}

/// One BAP feeding one axis: angle = `baps[slot] * scale` radians.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Term {
    slot: u16,
    scale: f32,
}

impl Term {
    /// The angle in radians; a non-finite value counts as 0.
    #[inline]
    fn angle(self, baps: &[f32; NUM_BAPS]) -> f32 {
        let a = baps[usize::from(self.slot)] * self.scale;
        if a.is_finite() { a } else { 0.0 }
    }
}

/// The rotation of one H-Anim joint, `Rz · Ry · Rx`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Factor {
    z: Option<Term>,
    y: Option<Term>,
    x: Option<Term>,
}

impl Factor {
    /// `(θZ, θY, θX)` in radians.
    #[inline]
    fn angles(&self, baps: &[f32; NUM_BAPS]) -> Vec3 {
        let a = |t: Option<Term>| t.map_or(0.0, |t| t.angle(baps));
        Vec3::new(a(self.z), a(self.y), a(self.x))
    }

    /// `Rz(θZ) · Ry(θY) · Rx(θX)` as a quaternion, from the half-angle sines and cosines
    /// (one `sin_cos` per non-zero angle).
    #[inline]
    fn quat(&self, baps: &[f32; NUM_BAPS]) -> Quat {
        let half = |t: Option<Term>| match t.map_or(0.0, |t| t.angle(baps)) {
            0.0 => (0.0, 1.0),
            a => (a * 0.5).sin_cos(),
        };
        let ((sz, cz), (sy, cy), (sx, cx)) = (half(self.z), half(self.y), half(self.x));
        Quat::from_xyzw(
            sx * cy * cz - cx * sy * sz,
            cx * sy * cz + sx * cy * sz,
            cx * cy * sz - sx * sy * cz,
            cx * cy * cz + sx * sy * sz,
        )
    }
}

/// Precomputed per joint.
#[derive(Debug, Clone, PartialEq)]
struct RigJoint {
    parent: Option<usize>,
    /// Annex 5 centre.
    centre: Vec3,
    /// Range of `PoseRig::factors`.
    factors: (u32, u32),
}

/// A skeleton made ready to pose from BAP frames.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRig {
    skeleton: Skeleton,
    options: PoseOptions,
    joints: Vec<RigJoint>,
    factors: Vec<Factor>,
    /// BAPs 181–183: slot and metres per file unit along the translation axis.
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

/// The rotation of H-Anim joint `joint` under `options`, from the BAP table.
fn joint_factors(joint: &str, options: PoseOptions, out: &mut Vec<Factor>) {
    let unit = options.angle_unit.radians_per_unit() as f32;
    let mut f = Factor::default();
    for b in BAPS.iter().filter(|b| b.joint == Some(joint)) {
        let Some((axis, sign)) = options.signs.axis_sign(b) else {
            continue;
        };
        let term = Some(Term {
            slot: b.number - 1,
            scale: sign * unit,
        });
        let slot = match axis {
            Axis::X => &mut f.x,
            Axis::Y => &mut f.y,
            Axis::Z => &mut f.z,
        };
        if slot.is_some() {
            // Two BAPs on one axis (no standard joint has that): compose them one after the other.
            out.push(f);
            f = Factor::default();
        }
        *match axis {
            Axis::X => &mut f.x,
            Axis::Y => &mut f.y,
            Axis::Z => &mut f.z,
        } = term;
    }
    if f != Factor::default() {
        out.push(f);
    }
}

impl PoseRig {
    /// Prepares `skeleton` for posing with `options`.
    pub fn new(skeleton: Skeleton, options: PoseOptions) -> Self {
        let sources = rotation_sources(&skeleton);
        let mut factors = Vec::new();
        let joints = skeleton
            .joints()
            .iter()
            .zip(&sources)
            .map(|(j, src)| {
                let start = factors.len() as u32;
                for name in src {
                    joint_factors(name, options, &mut factors);
                }
                RigJoint {
                    parent: j.parent,
                    centre: j.centre,
                    factors: (start, factors.len() as u32),
                }
            })
            .collect();
        let translation = BAPS
            .iter()
            .filter(|b| b.kind == BapKind::Translation)
            .filter_map(|b| {
                let a = b.axis_greta?;
                Some((b.number - 1, a.vector() * 1e-3))
            })
            .collect();
        PoseRig {
            skeleton,
            options,
            joints,
            factors,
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

    /// The HumanoidRoot translation of BAPs 181–183, metres.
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
        // p_j = M_p(c_j) = Q_p c_j + τ_p and τ_j = p_j − Q_j c_j. Written this way (rather than
        // p_p + Q_p (c_j − c_p)) the neutral pose gives every centre back bit for bit.
        for (j, rj) in self.joints.iter().enumerate() {
            let local = self.local_rotation_of(rj, baps);
            let (q, p) = match rj.parent {
                None => (local, rj.centre + t),
                Some(pi) => {
                    let qp = out.rotations[pi];
                    let tp = out.matrices[pi].w_axis.truncate();
                    (qp * local, qp * rj.centre + tp)
                }
            };
            out.rotations[j] = q;
            out.positions[j] = p;
            out.matrices[j] = Mat4::from_rotation_translation(q, p - q * rj.centre);
        }
    }

    #[inline]
    fn local_rotation_of(&self, rj: &RigJoint, baps: &[f32; NUM_BAPS]) -> Quat {
        let (a, b) = rj.factors;
        match &self.factors[a as usize..b as usize] {
            [] => Quat::IDENTITY,
            [f] => f.quat(baps),
            fs => fs.iter().fold(Quat::IDENTITY, |q, f| q * f.quat(baps)),
        }
    }

    /// The rotation of joint `j` (skeleton index) relative to its parent, `R_j` of §2.2.
    pub fn local_rotation(&self, baps: &[f32; NUM_BAPS], j: usize) -> Quat {
        self.joints
            .get(j)
            .map_or(Quat::IDENTITY, |rj| self.local_rotation_of(rj, baps))
    }

    /// `R_j` as the angles `(θZ, θY, θX)` (radians) with `R_j = Rz(θZ) · Ry(θY) · Rx(θX)`: the
    /// BAP angles themselves where one H-Anim joint drives `j`, else a decomposition of the
    /// folded rotation.
    pub fn local_euler_zyx(&self, baps: &[f32; NUM_BAPS], j: usize) -> Vec3 {
        let Some(rj) = self.joints.get(j) else {
            return Vec3::ZERO;
        };
        match &self.factors[rj.factors.0 as usize..rj.factors.1 as usize] {
            [] => Vec3::ZERO,
            [f] => f.angles(baps),
            _ => {
                let (z, y, x) = self.local_rotation_of(rj, baps).to_euler(EulerRot::ZYX);
                Vec3::new(z, y, x)
            }
        }
    }

    /// Indices of the BAPs (0-based slots) that move joint `j`, including folded ones.
    pub fn bap_slots(&self, j: usize) -> Vec<usize> {
        let Some(rj) = self.joints.get(j) else {
            return Vec::new();
        };
        self.factors[rj.factors.0 as usize..rj.factors.1 as usize]
            .iter()
            .flat_map(|f| [f.z, f.y, f.x])
            .flatten()
            .map(|t| usize::from(t.slot))
            .collect()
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
            let (a, b) = rig.joints[j].factors;
            assert!(b - a <= 1, "{}", rig.skeleton().joints()[j].name);
        }
        // 1-180 and 184-186 rotate, 181-183 translate, 187-296 do nothing.
        for (i, s) in seen.iter().enumerate() {
            assert_eq!(*s, i < 180 || (183..186).contains(&i), "BAP {}", i + 1);
        }
        assert_eq!(rig.translation.len(), 3);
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
