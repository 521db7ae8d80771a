//! Face regions: which vertices a feature point's zone of influence may move, so that the upper
//! and lower lip move independently and the eyelids do not drag the brows (`docs/BODY-AND-FACE.md`
//! §4.6, the role of Xface's explicit zones).

/// The part of the face a feature point belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FpRegion {
    UpperLip,
    LowerLip,
    LipCorner,
    Chin,
    UpperEyelid(Side),
    LowerEyelid(Side),
    Eye(Side),
    Eyebrow(Side),
    Cheek(Side),
    Nose,
    Ear(Side),
    Tongue,
    Other,
}

/// The face's left (+X) or right.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
}

/// The region of a feature point label (overview Figure 2 / `docs/BODY-AND-FACE.md` §4.4).
pub fn fp_region(label: &str) -> FpRegion {
    use FpRegion::*;
    let (g, i) = label
        .split_once('.')
        .and_then(|(g, i)| Some((g.parse::<u8>().ok()?, i.parse::<u8>().ok()?)))
        .unwrap_or((0, 0));
    // Odd indices are on the left in groups 3, 4, 5 and 10 (3.1 left upper lid, 4.1 left inner
    // brow, 10.1 top of the left ear).
    let side = if i % 2 == 1 { Side::Left } else { Side::Right };
    match (g, i) {
        (2, 1) => Chin,
        (2, 10) => Chin,
        (2, 2 | 6 | 7) | (8, 1 | 5 | 6) => UpperLip,
        (2, 3 | 8 | 9) | (8, 2 | 7 | 8) => LowerLip,
        (2, 4 | 5) | (8, 3 | 4) => LipCorner,
        (3, 1 | 2) => UpperEyelid(side),
        (3, 3 | 4) => LowerEyelid(side),
        (3, _) => Eye(side),
        (4, _) => Eyebrow(side),
        (5, _) => Cheek(side),
        (6, _) => Tongue,
        (9, _) => Nose,
        (10, _) => Ear(side),
        _ => Other,
    }
}

/// Region names of `docs/AVATAR.md` (`extras.mpeg4.face_regions`) that a zone around a point of
/// `region` must leave alone.
pub(super) fn excluded(region: FpRegion) -> &'static [&'static str] {
    use FpRegion::*;
    const LIDS: [&str; 4] = [
        "l_upper_eyelid",
        "l_lower_eyelid",
        "r_upper_eyelid",
        "r_lower_eyelid",
    ];
    match region {
        UpperLip => &["lower_lip", "jaw", LIDS[0], LIDS[1], LIDS[2], LIDS[3]],
        LowerLip | Chin => &["upper_lip", LIDS[0], LIDS[1], LIDS[2], LIDS[3]],
        LipCorner | Eyebrow(_) | Cheek(_) | Nose | Ear(_) | Eye(_) | Other => &LIDS,
        UpperEyelid(_) | LowerEyelid(_) | Tongue => &[],
    }
}

/// The one region a zone around a point of `region` is confined to, if any.
pub(super) fn confined(region: FpRegion) -> Option<&'static str> {
    match region {
        FpRegion::UpperEyelid(Side::Left) => Some("l_upper_eyelid"),
        FpRegion::UpperEyelid(Side::Right) => Some("r_upper_eyelid"),
        FpRegion::LowerEyelid(Side::Left) => Some("l_lower_eyelid"),
        FpRegion::LowerEyelid(Side::Right) => Some("r_lower_eyelid"),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_of_points() {
        assert_eq!(fp_region("2.2"), FpRegion::UpperLip);
        assert_eq!(fp_region("8.7"), FpRegion::LowerLip);
        assert_eq!(fp_region("8.3"), FpRegion::LipCorner);
        assert_eq!(fp_region("3.1"), FpRegion::UpperEyelid(Side::Left));
        assert_eq!(fp_region("3.4"), FpRegion::LowerEyelid(Side::Right));
        assert_eq!(fp_region("4.5"), FpRegion::Eyebrow(Side::Left));
        assert_eq!(fp_region("10.2"), FpRegion::Ear(Side::Right));
        assert_eq!(fp_region("9.15"), FpRegion::Nose);
        assert_eq!(fp_region("x"), FpRegion::Other);
    }

    #[test]
    fn lips_exclude_each_other_and_lids_are_confined() {
        assert!(excluded(FpRegion::UpperLip).contains(&"lower_lip"));
        assert!(excluded(FpRegion::LowerLip).contains(&"upper_lip"));
        assert!(excluded(FpRegion::Eyebrow(Side::Left)).contains(&"l_upper_eyelid"));
        assert_eq!(
            confined(FpRegion::UpperEyelid(Side::Left)),
            Some("l_upper_eyelid")
        );
    }
}
