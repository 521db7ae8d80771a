//! Reduced skeletons: folding the rotations of absent joints into the joints that are kept
//! (`docs/BODY-AND-FACE.md` §2.5, after Greta's `ConcatenateJoints`).
//!
//! For a kept joint *k* whose nearest kept ancestor is *a*, the absent joints on the path from
//! *a* down to *k* are composed into *k*, top-down: `R'_k = R_m1 · R_m2 · … · R_k`. This folds
//! the missing vertebrae of a LOA 1/2 spine into the next kept vertebra (or the skullbase), the
//! clavicle and scapula into the shoulder, the subtalar joint into the midtarsal joint (LOA 1),
//! and a missing metacarpal `*0` into the finger's `*1`. Every kept joint then has exactly the
//! orientation it has on the full skeleton; only the pivots of the folded rotations move (to the
//! kept joint's centre), which puts the LOA 2 head off by about Σ θ × lever: 0.15 mm on
//! `greta_cpp_walk.0.bap`, 11.9 mm on `bye.bap`'s vc7 tilt of 0.21 rad (`docs/FORMATS.md`).
//!
//! An absent joint with no kept joint below it (a foot without subtalar and midtarsal joints, a
//! LOA 1 foot without the metatarsal) is folded *up* into its nearest kept ancestor,
//! `R'_a = R_a · R_m1 · …`, but only along a chain without branches: a wrist whose fingers are
//! all absent does not take their five different rotations.

use super::skeleton::Skeleton;

/// For each joint of `skeleton` (same order), the full-skeleton joints whose rotations make up
/// its rotation, in composition order (`R = R_first · … · R_last`). For the full skeleton each
/// list is just the joint itself.
pub fn rotation_sources(skeleton: &Skeleton) -> Vec<Vec<&'static str>> {
    let full = Skeleton::full();
    let n = full.len();
    let kept: Vec<bool> = full
        .joints()
        .iter()
        .map(|j| skeleton.contains(j.name))
        .collect();
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, j) in full.joints().iter().enumerate() {
        if let Some(p) = j.parent {
            children[p].push(i);
        }
    }
    // Whether a joint's subtree (itself excluded) holds a kept joint. Children come after their
    // parent, so a reverse pass sees every child first.
    let mut kept_below = vec![false; n];
    for i in (0..n).rev() {
        if let Some(p) = full.joints()[i].parent {
            kept_below[p] |= kept[i] || kept_below[i];
        }
    }
    skeleton
        .joints()
        .iter()
        .map(|j| {
            let Some(k) = full.index_of(j.name) else {
                return vec![j.name];
            };
            // Down: absent ancestors up to the nearest kept one, top-down, then k.
            let mut chain = vec![k];
            let mut up = full.joints()[k].parent;
            while let Some(p) = up {
                if kept[p] {
                    break;
                }
                chain.push(p);
                up = full.joints()[p].parent;
            }
            chain.reverse();
            // Up: an unbranched chain of absent joints below k with nothing kept under it.
            let mut at = k;
            while let [only] = children[at][..] {
                if kept[only] || kept_below[only] {
                    break;
                }
                chain.push(only);
                at = only;
            }
            chain.into_iter().map(|i| full.joints()[i].name).collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sources(s: &Skeleton, name: &str) -> Vec<&'static str> {
        rotation_sources(s)[s.index_of(name).unwrap()].clone()
    }

    #[test]
    fn full_skeleton_folds_nothing() {
        let s = Skeleton::full();
        for (j, src) in s.joints().iter().zip(rotation_sources(&s)) {
            assert_eq!(src, [j.name]);
        }
    }

    #[test]
    fn loa2_spine_and_loa1_girdle_and_foot() {
        let s2 = Skeleton::loa(2).unwrap();
        assert_eq!(sources(&s2, "vl3"), ["vl4", "vl3"]);
        assert_eq!(sources(&s2, "vc4"), ["vc7", "vc6", "vc5", "vc4"]);
        assert_eq!(sources(&s2, "skullbase"), ["vc1", "skullbase"]);
        assert_eq!(sources(&s2, "l_shoulder"), ["l_shoulder"]);
        let s1 = Skeleton::loa(1).unwrap();
        let spine = [
            "vl4", "vl3", "vl2", "vl1", "vt12", "vt11", "vt10", "vt9", "vt8", "vt7", "vt6", "vt5",
            "vt4", "vt3", "vt2", "vt1",
        ];
        let mut shoulder: Vec<&str> = spine.to_vec();
        shoulder.extend(["r_sternoclavicular", "r_acromioclavicular", "r_shoulder"]);
        assert_eq!(sources(&s1, "r_shoulder"), shoulder);
        let mut skull: Vec<&str> = spine.to_vec();
        skull.extend(["vc7", "vc6", "vc5", "vc4", "vc3", "vc2", "vc1", "skullbase"]);
        assert_eq!(sources(&s1, "skullbase"), skull);
        assert_eq!(
            sources(&s1, "l_midtarsal"),
            ["l_subtalar", "l_midtarsal", "l_metatarsal"]
        );
        assert_eq!(sources(&s1, "l_ankle"), ["l_ankle"]);
        // The LOA 1 wrist keeps its own rotation only: five fingers do not fold into it.
        assert_eq!(sources(&s1, "l_wrist"), ["l_wrist"]);
    }

    #[test]
    fn avatar_without_metacarpals_or_feet() {
        let mut names: Vec<&str> = Skeleton::full()
            .joints()
            .iter()
            .map(|j| j.name)
            .filter(|n| !n.ends_with('0') && !n.contains("subtalar") && !n.contains("midtarsal"))
            .filter(|n| !n.contains("metatarsal"))
            .collect();
        names.retain(|n| *n != "vc3");
        let s = Skeleton::from_names(&names).unwrap();
        assert_eq!(sources(&s, "l_index1"), ["l_index0", "l_index1"]);
        assert_eq!(
            sources(&s, "r_ankle"),
            ["r_ankle", "r_subtalar", "r_midtarsal", "r_metatarsal"]
        );
        assert_eq!(sources(&s, "vc2"), ["vc3", "vc2"]);
    }
}
