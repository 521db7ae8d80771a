//! Posing an avatar: BAP frames and the face's joint rotations to the skinning palette
//! (`docs/BODY-AND-FACE.md` §2.2, §2.5, §3).
//!
//! Each model joint *k* gets a world rotation `D_k` and a posed centre `p_k`; its palette matrix
//! maps a rest-pose vertex `v` to `p_k + D_k (v − r_k)` (`r_k`: rest centre):
//!
//! ```text
//! D_k = Q_h · N_k        k bound to the BAP joint h (Q_h: h's world rotation from body::PoseRig)
//! D_k = D_parent · F_k   k bound to a face joint (jaw, eyeballs; F_k from the face)
//! D_k = D_parent · N_pk  k unbound (twist bones, helpers): follows its parent
//! p_k = p_parent + D_parent (r_k − r_parent)  (+ the BAP 181–183 translation at HumanoidRoot)
//! ```
//!
//! `N_k` is the rest-pose correction (§2.2, "re-pose the asset once"): for the limb joints
//! (shoulders, elbows, hips, knees) the rotation that turns the model's rest segment direction
//! into the Annex 5 one, so that BAP = 0 is the MPEG-4 neutral posture even for an A- or T-pose
//! model; joints below inherit it. For the default avatar every `N_k` is the identity and every
//! `r_k` the Annex 5 centre, so the palette equals `body::Pose::matrices`. The rotation is taken
//! about the model's own joint centres: BAPs are angles and transfer to any proportions.

use glam::{Mat4, Quat, Vec3};

use super::Avatar;
use crate::body::{Pose, PoseOptions, PoseRig, Skeleton};
use crate::standard::NUM_BAPS;
use crate::standard::joints::joint;

/// Rotations the face drives (FAPs 23–26, 48–50, and the jaw of FAPs 3, 14, 15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FaceJoints {
    /// Head rotation from FAPs 48–50, applied on top of the skullbase (§3).
    pub head: Quat,
    /// Left and right eyeballs: rigid motions in the head's rest frame (rotation about the
    /// eye centre, FAPs 23–26; thrust along +Z, FAPs 27–28), applied to what is skinned to the
    /// eyeball joints.
    pub eyes: [Mat4; 2],
    /// The jaw: a rigid motion in the head's rest frame (model units), applied to whatever is
    /// skinned to `temporomandibular`.
    pub jaw: Mat4,
}

impl Default for FaceJoints {
    fn default() -> Self {
        FaceJoints {
            head: Quat::IDENTITY,
            eyes: [Mat4::IDENTITY; 2],
            jaw: Mat4::IDENTITY,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Driver {
    /// Skeleton index of the BAP joint.
    Body(usize),
    /// Skeleton index of the skullbase: body rotation, then the FAP head rotation.
    Head(usize),
    Eye(usize),
    Jaw,
    Follow,
}

/// A posed avatar: palette and joint positions.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct AvatarPose {
    /// Posed MPEG-4 skeleton (Annex 5 frame).
    pub body: Pose,
    /// One matrix per model joint, plus the identity for [`Avatar::static_joint`].
    pub palette: Vec<Mat4>,
    /// Posed centre of each model joint (model units).
    pub positions: Vec<Vec3>,
    /// World rotation `D_k` of each model joint.
    pub rotations: Vec<Quat>,
}

/// An avatar's joints bound to the MPEG-4 skeleton, ready to pose frames.
#[derive(Debug, Clone, PartialEq)]
pub struct AvatarRig {
    rig: PoseRig,
    drivers: Vec<Driver>,
    parents: Vec<Option<usize>>,
    rest: Vec<Vec3>,
    corrections: Vec<Quat>,
    root: Option<usize>,
    units: f32,
}

impl AvatarRig {
    /// Binds `avatar`'s joints. The MPEG-4 skeleton is the set of BAP joints the model has
    /// (plus HumanoidRoot); the others are folded (§2.5).
    pub fn new(avatar: &Avatar, options: PoseOptions) -> Self {
        let mut names: Vec<&'static str> = vec!["HumanoidRoot"];
        for j in &avatar.joints {
            if let Some(h) = j.hanim
                && joint(h).is_some_and(|d| d.annex5_centre.is_some())
                && !names.contains(&h)
            {
                names.push(h);
            }
        }
        // Every name has an Annex 5 centre and HumanoidRoot is there, so this cannot fail.
        let skeleton = Skeleton::from_names(&names).unwrap_or_else(|_| Skeleton::full());
        let rig = PoseRig::new(skeleton, options);
        let sk = rig.skeleton();
        let drivers: Vec<Driver> = avatar
            .joints
            .iter()
            .map(|j| match j.hanim {
                Some("skullbase") => sk
                    .index_of("skullbase")
                    .map_or(Driver::Follow, Driver::Head),
                Some("l_eyeball_joint") => Driver::Eye(0),
                Some("r_eyeball_joint") => Driver::Eye(1),
                Some("temporomandibular") => Driver::Jaw,
                Some(h) => sk.index_of(h).map_or(Driver::Follow, Driver::Body),
                None => Driver::Follow,
            })
            .collect();
        let parents: Vec<Option<usize>> = avatar.joints.iter().map(|j| j.parent).collect();
        let rest: Vec<Vec3> = avatar.joints.iter().map(|j| j.rest_position).collect();
        let corrections = rest_corrections(avatar);
        let root = avatar
            .joints
            .iter()
            .position(|j| j.hanim == Some("HumanoidRoot"));
        AvatarRig {
            rig,
            drivers,
            parents,
            rest,
            corrections,
            root,
            units: avatar.units_per_metre,
        }
    }

    /// The MPEG-4 skeleton the model binds.
    pub fn skeleton(&self) -> &Skeleton {
        self.rig.skeleton()
    }

    /// The body rig.
    pub fn pose_rig(&self) -> &PoseRig {
        &self.rig
    }

    /// The rest-pose correction `N_k` of each model joint.
    pub fn corrections(&self) -> &[Quat] {
        &self.corrections
    }

    /// Poses one frame into `out` (buffers reused).
    pub fn pose_into(&self, baps: &[f32; NUM_BAPS], face: &FaceJoints, out: &mut AvatarPose) {
        self.rig.pose_into(baps, &mut out.body);
        let n = self.drivers.len();
        out.palette.resize(n + 1, Mat4::IDENTITY);
        out.positions.resize(n, Vec3::ZERO);
        out.rotations.resize(n, Quat::IDENTITY);
        let t = self.rig.root_translation(baps) * self.units;
        for k in 0..n {
            let (dp, pp, rp) = match self.parents[k] {
                Some(p) => (out.rotations[p], out.positions[p], self.rest[p]),
                None => (Quat::IDENTITY, self.rest[k], self.rest[k]),
            };
            let mut pos = pp + dp * (self.rest[k] - rp);
            if Some(k) == self.root {
                pos += t;
            }
            let (rot, extra) = match self.drivers[k] {
                Driver::Body(h) => (out.body.rotations[h] * self.corrections[k], None),
                Driver::Head(h) => (
                    out.body.rotations[h] * face.head * self.corrections[k],
                    None,
                ),
                Driver::Eye(side) => (dp, Some(face.eyes[side])),
                Driver::Jaw => (dp, Some(face.jaw)),
                Driver::Follow => (dp, None),
            };
            out.rotations[k] = rot;
            out.positions[k] = pos;
            let m = Mat4::from_translation(pos)
                * Mat4::from_quat(rot)
                * Mat4::from_translation(-self.rest[k]);
            out.palette[k] = match extra {
                // The jaw's and eyes' rigid motions are given in the rest frame: apply them first.
                Some(j) => m * j,
                None => m,
            };
        }
        out.palette[n] = Mat4::IDENTITY;
    }

    /// A fresh pose of this rig.
    pub fn pose(&self, baps: &[f32; NUM_BAPS], face: &FaceJoints) -> AvatarPose {
        let mut p = AvatarPose::default();
        self.pose_into(baps, face, &mut p);
        p
    }
}

/// Joints whose rest direction is corrected, and the child that gives the direction.
const LIMBS: &[(&str, &str)] = &[
    ("l_shoulder", "l_elbow"),
    ("r_shoulder", "r_elbow"),
    ("l_elbow", "l_wrist"),
    ("r_elbow", "r_wrist"),
    ("l_hip", "l_knee"),
    ("r_hip", "r_knee"),
    ("l_knee", "l_ankle"),
    ("r_knee", "r_ankle"),
];

/// `N_k` for every model joint: limb joints from their rest direction, the others inherit.
fn rest_corrections(avatar: &Avatar) -> Vec<Quat> {
    let js = &avatar.joints;
    let mut out: Vec<Quat> = Vec::with_capacity(js.len());
    for (k, j) in js.iter().enumerate() {
        let inherited = j.parent.map_or(Quat::IDENTITY, |p| out[p]);
        let own = j.hanim.and_then(|h| {
            let (_, child) = LIMBS.iter().find(|(a, _)| *a == h)?;
            let c = js
                .iter()
                .position(|o| o.hanim == Some(child) && descends(js, o, k))?;
            let (a, b) = (joint(h)?.annex5_centre?, joint(child)?.annex5_centre?);
            let want = (Vec3::from_array(b) - Vec3::from_array(a)).normalize_or_zero();
            let have = (js[c].rest_position - j.rest_position).normalize_or_zero();
            (want != Vec3::ZERO && have != Vec3::ZERO).then(|| Quat::from_rotation_arc(have, want))
        });
        out.push(own.unwrap_or(inherited));
    }
    out
}

/// Whether `o` lies below palette joint `k`.
fn descends(js: &[super::ModelJoint], o: &super::ModelJoint, k: usize) -> bool {
    let mut up = o.parent;
    while let Some(p) = up {
        if p == k {
            return true;
        }
        up = js[p].parent;
    }
    false
}
