//! The face regions of `docs/AVATAR.md` (`extras.mpeg4.face_regions`): body vertex lists that
//! keep the face's deformation zones apart (`docs/BODY-AND-FACE.md` §4.6: region masks, upper
//! against lower lip, upper against lower eyelid, left against right, or the lips and lids drag
//! each other).
//!
//! * `upper_lip` / `lower_lip`: the lip bones (`oris*`) above / below the rig's `jaw` carry at
//!   least a quarter of the vertex's weight;
//! * `jaw`: the bones mapped to `temporomandibular` carry at least a quarter;
//! * `l_upper_eyelid`, `l_lower_eyelid`, `r_…`: the lid bones `orbicularis03.L/R` (upper) and
//!   `orbicularis04.L/R` (lower) carry at least a quarter;
//! * `face`: every vertex a face bone (any bone below `head`) weights or a face unit moves, i.e.
//!   everything the face may move.
//!
//! Each region also holds the feature points that belong to it.

use std::collections::BTreeSet;

use anyhow::Result;

use crate::face::Face;

/// A part's bones must carry this share of a vertex's weight for the vertex to be in that
/// part's region.
pub const REGION_SHARE: f32 = 0.25;

/// The regions; `point(label)` gives the body vertex of a feature point bound on the body.
pub fn regions(
    face: &Face,
    point: &dyn Fn(&str) -> Option<u32>,
    all_points: &[u32],
) -> Result<Vec<(&'static str, Vec<u32>)>> {
    let rig = &face.mh.rig;
    let jaw = rig.bone("jaw")?;
    let head = rig.bone("head")?;
    let lip_bones = |lower: bool| -> Vec<&str> {
        rig.bones
            .iter()
            .enumerate()
            .filter(|(k, b)| b.name.starts_with("oris") && rig.descends_from(*k, jaw) == lower)
            .map(|(_, b)| b.name.as_str())
            .collect()
    };
    let share = |names: &[&str]| -> BTreeSet<u32> {
        face.vertices()
            .filter(|&i| face.bone_share(i, names) >= REGION_SHARE)
            .collect()
    };
    let jaw_region: BTreeSet<u32> = face
        .vertices()
        .filter(|&i| face.jaw[i as usize] >= REGION_SHARE)
        .collect();
    let face_bone: Vec<bool> = (0..rig.bones.len())
        .map(|b| b != head && rig.descends_from(b, head))
        .collect();
    let mut whole: BTreeSet<u32> = face
        .vertices()
        .filter(|&i| {
            rig.weights[face.base[i as usize] as usize]
                .iter()
                .any(|p| face_bone[p.0])
        })
        .collect();
    for t in &face.mh.targets {
        whole.extend(
            t.deltas
                .iter()
                .filter_map(|(v, _)| face.body_of.get(v).copied()),
        );
    }
    whole.extend(all_points);

    let parts: [(&'static str, BTreeSet<u32>, &[&str]); 8] = [
        (
            "upper_lip",
            share(&lip_bones(false)),
            &["2.2", "2.6", "2.7", "8.1", "8.5", "8.6"],
        ),
        (
            "lower_lip",
            share(&lip_bones(true)),
            &["2.3", "2.8", "2.9", "8.2", "8.7", "8.8"],
        ),
        ("jaw", jaw_region, &["2.1", "2.10"]),
        ("l_upper_eyelid", share(&["orbicularis03.L"]), &["3.1"]),
        ("l_lower_eyelid", share(&["orbicularis04.L"]), &["3.3"]),
        ("r_upper_eyelid", share(&["orbicularis03.R"]), &["3.2"]),
        ("r_lower_eyelid", share(&["orbicularis04.R"]), &["3.4"]),
        ("face", whole, &[]),
    ];
    Ok(parts
        .into_iter()
        .map(|(name, mut set, labels)| {
            set.extend(labels.iter().filter_map(|l| point(l)));
            (name, set.into_iter().collect())
        })
        .collect())
}
