//! The skeleton: H-Anim joints with their Annex 5 centres and the parent tree.
//!
//! Centres are the overview's Annex 5 "Suggested body joint center positions"
//! (`docs/BODY-AND-FACE.md` §1.3; `standard::joints::JOINTS`, field `annex5_centre`), in metres
//! in the body frame of `docs/BODY-AND-FACE.md` §0: right-handed, +Y up, +Z forward (the figure
//! faces +Z), +X toward the figure's left. All joint frames are aligned with the body frame in
//! the neutral pose (no rest rotations), so the neutral pose puts every joint exactly at its
//! centre.
//!
//! The tree is the H-Anim hierarchy of §1.1 (`JointDef::parent`). A reduced skeleton (a level of
//! articulation, §6, or an avatar that lacks joints) keeps the full tree's order and gives each
//! kept joint the nearest kept ancestor as its parent; the LOA 1 and LOA 2 parents of §1.2 follow
//! from that rule.

use glam::Vec3;

use super::BodyError;
use crate::standard::joints::{JOINTS, JointDef};

/// One joint of a [`Skeleton`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkeletonJoint {
    /// H-Anim name, e.g. `"l_elbow"`.
    pub name: &'static str,
    /// The joint's row of `standard::joints::JOINTS`.
    pub def: &'static JointDef,
    /// Index of the parent in this skeleton: the nearest ancestor (full H-Anim tree) that the
    /// skeleton has; `None` for `HumanoidRoot`.
    pub parent: Option<usize>,
    /// Centre in the neutral pose: Annex 5, metres, body frame.
    pub centre: Vec3,
}

/// A set of H-Anim BAP joints with their Annex 5 centres, parents before children.
#[derive(Debug, Clone, PartialEq)]
pub struct Skeleton {
    joints: Vec<SkeletonJoint>,
}

impl Skeleton {
    /// All 87 BAP joints of Annex 5 (the full, LOA 3 body without the face joints, which carry no
    /// BAPs and have no Annex 5 centre).
    pub fn full() -> Self {
        Self::build(|_| true)
    }

    /// The joints of H-Anim level of articulation `level` (1, 2 or 3; `docs/BODY-AND-FACE.md` §6):
    /// 18, 71 and 87 joints.
    pub fn loa(level: u8) -> Result<Self, BodyError> {
        if !(1..=3).contains(&level) {
            return Err(BodyError::InvalidLoa(level));
        }
        Ok(Self::build(|d| d.loa <= level))
    }

    /// The named joints, for an avatar that lacks some. Order does not matter; `HumanoidRoot`
    /// must be there. Each joint's parent is its nearest named ancestor.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, BodyError> {
        let mut wanted = vec![false; JOINTS.len()];
        for n in names {
            let n = n.as_ref();
            let i = JOINTS
                .iter()
                .position(|d| d.name == n)
                .ok_or_else(|| BodyError::UnknownJoint(n.to_string()))?;
            if JOINTS[i].annex5_centre.is_none() {
                return Err(BodyError::NoCentre(n.to_string()));
            }
            if std::mem::replace(&mut wanted[i], true) {
                return Err(BodyError::DuplicateJoint(n.to_string()));
            }
        }
        if !wanted[0] {
            return Err(BodyError::MissingRoot);
        }
        let mut i = 0;
        Ok(Self::build(|_| {
            let keep = wanted[i];
            i += 1;
            keep
        }))
    }

    /// Builds from the rows of `JOINTS` (parents before children) that have an Annex 5 centre
    /// and that `keep` accepts; `keep` sees every row in order. `HumanoidRoot` is always kept.
    fn build(mut keep: impl FnMut(&JointDef) -> bool) -> Self {
        let mut joints: Vec<SkeletonJoint> = Vec::new();
        for def in JOINTS {
            let wanted = keep(def);
            let Some(c) = def.annex5_centre else { continue };
            if !wanted && def.parent.is_some() {
                continue;
            }
            // Nearest kept ancestor: walk up the full tree.
            let mut up = def.parent;
            let parent = loop {
                let Some(name) = up else { break None };
                if let Some(i) = joints.iter().position(|j| j.name == name) {
                    break Some(i);
                }
                up = JOINTS
                    .iter()
                    .find(|d| d.name == name)
                    .and_then(|d| d.parent);
            };
            joints.push(SkeletonJoint {
                name: def.name,
                def,
                parent,
                centre: Vec3::from_array(c),
            });
        }
        Skeleton { joints }
    }

    /// The joints, parents before children (the order of `standard::joints::JOINTS`, which is a
    /// depth-first order of the H-Anim tree).
    pub fn joints(&self) -> &[SkeletonJoint] {
        &self.joints
    }

    /// Number of joints.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// Never true: every skeleton has `HumanoidRoot`.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Index of the joint called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// The joint called `name`.
    pub fn joint(&self, name: &str) -> Option<&SkeletonJoint> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// Whether the skeleton has the joint called `name`.
    pub fn contains(&self, name: &str) -> bool {
        self.index_of(name).is_some()
    }

    /// Indices of the children of joint `i`, in order.
    pub fn children(&self, i: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == Some(i))
            .map(|(k, _)| k)
    }

    /// The name of the parent of joint `i`.
    pub fn parent_name(&self, i: usize) -> Option<&'static str> {
        self.joints
            .get(i)
            .and_then(|j| j.parent)
            .map(|p| self.joints[p].name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes() {
        assert_eq!(Skeleton::full().len(), 87);
        let n = |l| Skeleton::loa(l).unwrap().len();
        assert_eq!((n(1), n(2), n(3)), (18, 71, 87));
        assert_eq!(Skeleton::loa(3).unwrap(), Skeleton::full());
        assert_eq!(Skeleton::loa(0), Err(BodyError::InvalidLoa(0)));
        assert_eq!(Skeleton::loa(4), Err(BodyError::InvalidLoa(4)));
    }

    #[test]
    fn parents_come_first_and_root_is_first() {
        for s in [Skeleton::full(), Skeleton::loa(1).unwrap()] {
            assert_eq!(s.joints()[0].name, "HumanoidRoot");
            assert_eq!(s.joints()[0].parent, None);
            for (i, j) in s.joints().iter().enumerate().skip(1) {
                assert!(j.parent.is_some_and(|p| p < i), "{}", j.name);
            }
        }
    }

    #[test]
    fn from_names() {
        let s = Skeleton::from_names(&["l_elbow", "HumanoidRoot", "l_wrist", "skullbase"]).unwrap();
        let names: Vec<_> = s.joints().iter().map(|j| j.name).collect();
        assert_eq!(names, ["HumanoidRoot", "skullbase", "l_elbow", "l_wrist"]);
        assert_eq!(s.parent_name(1), Some("HumanoidRoot"));
        assert_eq!(s.parent_name(3), Some("l_elbow"));
        assert_eq!(
            Skeleton::from_names(&["l_elbow"]),
            Err(BodyError::MissingRoot)
        );
        assert_eq!(
            Skeleton::from_names(&["HumanoidRoot", "elbow"]),
            Err(BodyError::UnknownJoint("elbow".into()))
        );
        assert_eq!(
            Skeleton::from_names(&["HumanoidRoot", "temporomandibular"]),
            Err(BodyError::NoCentre("temporomandibular".into()))
        );
        assert_eq!(
            Skeleton::from_names(&["HumanoidRoot", "vl5", "vl5"]),
            Err(BodyError::DuplicateJoint("vl5".into()))
        );
    }
}
