//! Morph-target names to face units (`docs/AVATAR.md`, "Face binding kinds"): Apple ARKit's 52
//! blendshapes, the VRM 0.x and 1.0 expression presets (VRoid's `Fcl_*` names included) and the
//! 15 Oculus/Meta visemes, which follow the MPEG-4 viseme order 0–14 (overview Annex 2).
//!
//! Matching is case and prefix tolerant, as the rig maps of [`super::names`] are: a name is
//! compared after its side suffix is spelled out (`mouthSmile_L` → `mouthSmileLeft`), after what
//! precedes its last `.`, `:` or `|` (`blendShape1.jawOpen`, `Face.M_F00_000_00_Fcl_MTH_A`) and
//! before VRoid's `Fcl_` is dropped, and with case and the separators `_ - .` and space ignored.

/// A family of target names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FaceNaming {
    /// Apple ARKit's 52 blendshapes (`jawOpen`, `mouthSmileLeft`).
    Arkit,
    /// VRM 0.x / 1.0 expression presets (`aa`, `blink`, `happy`; `A`, `Joy`; VRoid's `Fcl_MTH_A`).
    Vrm,
    /// The 15 Oculus/Meta visemes (`viseme_sil` … `viseme_U`).
    OculusVisemes,
}

impl FaceNaming {
    /// Every naming, in the order ties are broken.
    pub const ALL: [FaceNaming; 3] = [
        FaceNaming::Arkit,
        FaceNaming::Vrm,
        FaceNaming::OculusVisemes,
    ];

    /// A short human-readable name.
    pub fn label(self) -> &'static str {
        match self {
            FaceNaming::Arkit => "ARKit",
            FaceNaming::Vrm => "VRM",
            FaceNaming::OculusVisemes => "Oculus visemes",
        }
    }
}

/// What a named target stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FaceUnit {
    /// One of ARKit's 52, by its index in [`ARKIT_NAMES`].
    Arkit(u8),
    /// An MPEG-4 viseme, 0–14 (overview Annex 2): an Oculus viseme, a VRM vowel.
    Viseme(u8),
    /// An MPEG-4 expression, 1–6 (overview Annex 3: joy, sadness, anger, fear, disgust,
    /// surprise): VRM `happy`/`Joy`, `sad`/`Sorrow`, `angry`, `surprised`.
    Expression(u8),
    /// A VRM preset with no MPEG-4 counterpart.
    Vrm(VrmPreset),
}

/// VRM presets that are neither a viseme nor an MPEG-4 expression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum VrmPreset {
    Blink,
    BlinkLeft,
    BlinkRight,
    /// VRM 1.0 `relaxed`, VRM 0.x `Fun`.
    Relaxed,
    Neutral,
    LookUp,
    LookDown,
    LookLeft,
    LookRight,
}

impl FaceUnit {
    /// The name this unit has in `naming` (ARKit's own, `viseme_PP`, VRM 1.0's), if it has one.
    pub fn name_in(self, naming: FaceNaming) -> Option<&'static str> {
        match (naming, self) {
            (FaceNaming::Arkit, FaceUnit::Arkit(i)) => ARKIT_NAMES.get(usize::from(i)).copied(),
            (FaceNaming::OculusVisemes, FaceUnit::Viseme(v)) => {
                OCULUS_VISEMES.get(usize::from(v)).copied()
            }
            (FaceNaming::Vrm, u) => VRM.iter().find(|(_, x)| *x == u).map(|(n, _)| *n),
            _ => None,
        }
    }
}

/// ARKit's 52 blendshape names (Apple's `ARFaceAnchor.BlendShapeLocation`), alphabetical, as
/// the default avatar's targets are ordered (`docs/AVATAR.md`).
pub const ARKIT_NAMES: [&str; 52] = [
    "browDownLeft",
    "browDownRight",
    "browInnerUp",
    "browOuterUpLeft",
    "browOuterUpRight",
    "cheekPuff",
    "cheekSquintLeft",
    "cheekSquintRight",
    "eyeBlinkLeft",
    "eyeBlinkRight",
    "eyeLookDownLeft",
    "eyeLookDownRight",
    "eyeLookInLeft",
    "eyeLookInRight",
    "eyeLookOutLeft",
    "eyeLookOutRight",
    "eyeLookUpLeft",
    "eyeLookUpRight",
    "eyeSquintLeft",
    "eyeSquintRight",
    "eyeWideLeft",
    "eyeWideRight",
    "jawForward",
    "jawLeft",
    "jawOpen",
    "jawRight",
    "mouthClose",
    "mouthDimpleLeft",
    "mouthDimpleRight",
    "mouthFrownLeft",
    "mouthFrownRight",
    "mouthFunnel",
    "mouthLeft",
    "mouthLowerDownLeft",
    "mouthLowerDownRight",
    "mouthPressLeft",
    "mouthPressRight",
    "mouthPucker",
    "mouthRight",
    "mouthRollLower",
    "mouthRollUpper",
    "mouthShrugLower",
    "mouthShrugUpper",
    "mouthSmileLeft",
    "mouthSmileRight",
    "mouthStretchLeft",
    "mouthStretchRight",
    "mouthUpperUpLeft",
    "mouthUpperUpRight",
    "noseSneerLeft",
    "noseSneerRight",
    "tongueOut",
];

/// The Oculus/Meta visemes, index = the MPEG-4 viseme they stand for (Annex 2's order).
pub const OCULUS_VISEMES: [&str; 15] = [
    "viseme_sil",
    "viseme_PP",
    "viseme_FF",
    "viseme_TH",
    "viseme_DD",
    "viseme_kk",
    "viseme_CH",
    "viseme_SS",
    "viseme_nn",
    "viseme_RR",
    "viseme_aa",
    "viseme_E",
    "viseme_I",
    "viseme_O",
    "viseme_U",
];

/// VRM preset names (1.0 first, then 0.x, then VRoid's `Fcl_` names without `Fcl_`) and what
/// they stand for. The vowels are Annex 2's visemes 10 (aa), 11 (E), 12 (ih), 13 (oh), 14 (ou).
const VRM: &[(&str, FaceUnit)] = &[
    ("aa", FaceUnit::Viseme(10)),
    ("ih", FaceUnit::Viseme(12)),
    ("ou", FaceUnit::Viseme(14)),
    ("ee", FaceUnit::Viseme(11)),
    ("oh", FaceUnit::Viseme(13)),
    ("happy", FaceUnit::Expression(1)),
    ("sad", FaceUnit::Expression(2)),
    ("angry", FaceUnit::Expression(3)),
    ("surprised", FaceUnit::Expression(6)),
    ("blink", FaceUnit::Vrm(VrmPreset::Blink)),
    ("blinkLeft", FaceUnit::Vrm(VrmPreset::BlinkLeft)),
    ("blinkRight", FaceUnit::Vrm(VrmPreset::BlinkRight)),
    ("relaxed", FaceUnit::Vrm(VrmPreset::Relaxed)),
    ("neutral", FaceUnit::Vrm(VrmPreset::Neutral)),
    ("lookUp", FaceUnit::Vrm(VrmPreset::LookUp)),
    ("lookDown", FaceUnit::Vrm(VrmPreset::LookDown)),
    ("lookLeft", FaceUnit::Vrm(VrmPreset::LookLeft)),
    ("lookRight", FaceUnit::Vrm(VrmPreset::LookRight)),
    // VRM 0.x (case is ignored: `Blink`, `Blink_L`, `LookUp` are the 1.0 names above).
    ("A", FaceUnit::Viseme(10)),
    ("I", FaceUnit::Viseme(12)),
    ("U", FaceUnit::Viseme(14)),
    ("E", FaceUnit::Viseme(11)),
    ("O", FaceUnit::Viseme(13)),
    ("Joy", FaceUnit::Expression(1)),
    ("Sorrow", FaceUnit::Expression(2)),
    ("Fun", FaceUnit::Vrm(VrmPreset::Relaxed)),
    // VRoid Studio's mesh targets (`Fcl_` dropped).
    ("MTH_A", FaceUnit::Viseme(10)),
    ("MTH_I", FaceUnit::Viseme(12)),
    ("MTH_U", FaceUnit::Viseme(14)),
    ("MTH_E", FaceUnit::Viseme(11)),
    ("MTH_O", FaceUnit::Viseme(13)),
    ("EYE_Close", FaceUnit::Vrm(VrmPreset::Blink)),
    ("EYE_Close_L", FaceUnit::Vrm(VrmPreset::BlinkLeft)),
    ("EYE_Close_R", FaceUnit::Vrm(VrmPreset::BlinkRight)),
    ("ALL_Joy", FaceUnit::Expression(1)),
    ("ALL_Sorrow", FaceUnit::Expression(2)),
    ("ALL_Angry", FaceUnit::Expression(3)),
    ("ALL_Surprised", FaceUnit::Expression(6)),
    ("ALL_Fun", FaceUnit::Vrm(VrmPreset::Relaxed)),
    ("ALL_Neutral", FaceUnit::Vrm(VrmPreset::Neutral)),
];

/// The name as it is compared: side suffix spelled out, prefixes dropped, lower case, no
/// separators.
fn key(name: &str) -> String {
    let n = name.trim();
    // `_L`, `.L`, `-l`, ` R` at the end: the side.
    let (stem, side) = match n
        .len()
        .checked_sub(2)
        .and_then(|i| n.get(i..).map(|t| (i, t)))
    {
        Some((i, t)) if t.starts_with(['_', '.', '-', ' ']) && t[1..].eq_ignore_ascii_case("l") => {
            (&n[..i], "left")
        }
        Some((i, t)) if t.starts_with(['_', '.', '-', ' ']) && t[1..].eq_ignore_ascii_case("r") => {
            (&n[..i], "right")
        }
        _ => (n, ""),
    };
    let stem = stem.rsplit(['.', ':', '|']).next().unwrap_or(stem);
    let lower = stem.to_ascii_lowercase();
    let stem = match lower.find("fcl_") {
        Some(i) => &stem[i + 4..],
        None => stem,
    };
    let mut k: String = stem
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect();
    k.push_str(side);
    k
}

/// The unit a target name stands for in `naming`.
pub fn map_in(naming: FaceNaming, name: &str) -> Option<FaceUnit> {
    let k = key(name);
    match naming {
        FaceNaming::Arkit => ARKIT_NAMES
            .iter()
            .position(|n| key(n) == k)
            .map(|i| FaceUnit::Arkit(i as u8)),
        FaceNaming::OculusVisemes => OCULUS_VISEMES
            .iter()
            .position(|n| key(n) == k)
            .map(|i| FaceUnit::Viseme(i as u8)),
        FaceNaming::Vrm => VRM.iter().find(|(n, _)| key(n) == k).map(|(_, u)| *u),
    }
}

/// The naming and unit of a target name: the first naming of [`FaceNaming::ALL`] that knows it.
pub fn map(name: &str) -> Option<(FaceNaming, FaceUnit)> {
    FaceNaming::ALL
        .iter()
        .find_map(|&n| map_in(n, name).map(|u| (n, u)))
}

/// The namings a model's target names follow, each with how many distinct units of it the
/// names give, most first (ties in the order of [`FaceNaming::ALL`]); empty when none matches.
/// A model may follow several (Ready Player Me's heads carry ARKit's 52 and the 15 visemes).
pub fn detect<'a>(names: impl IntoIterator<Item = &'a str>) -> Vec<(FaceNaming, usize)> {
    let mut seen: Vec<(FaceNaming, FaceUnit)> = names.into_iter().filter_map(map).collect();
    seen.sort_unstable();
    seen.dedup();
    let mut out: Vec<(FaceNaming, usize)> = FaceNaming::ALL
        .iter()
        .map(|&n| (n, seen.iter().filter(|(m, _)| *m == n).count()))
        .filter(|&(_, c)| c > 0)
        .collect();
    out.sort_by_key(|&(n, c)| (std::cmp::Reverse(c), n));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arkit_names_any_case_prefix_and_side_spelling() {
        let jaw = Some((FaceNaming::Arkit, FaceUnit::Arkit(24)));
        assert_eq!(ARKIT_NAMES[24], "jawOpen");
        assert_eq!(map("jawOpen"), jaw);
        assert_eq!(map("JawOpen"), jaw);
        assert_eq!(map("blendShape1.jawOpen"), jaw);
        assert_eq!(map("head:jaw_open"), jaw);
        let smile = map("mouthSmileLeft");
        assert_eq!(smile, Some((FaceNaming::Arkit, FaceUnit::Arkit(43))));
        assert_eq!(map("mouthSmile_L"), smile);
        assert_eq!(map("Face.mouthSmile.L"), smile);
        assert_eq!(map("mouthSmile_R").map(|m| m.1), Some(FaceUnit::Arkit(44)));
        assert_eq!(map("mouthSmile"), None);
    }

    #[test]
    fn visemes_follow_annex2_order() {
        for (i, n) in OCULUS_VISEMES.iter().enumerate() {
            let v = crate::standard::viseme::viseme(i as u8).unwrap();
            let suffix = n.trim_start_matches("viseme_").to_ascii_lowercase();
            assert!(
                v.name.to_ascii_lowercase().contains(&suffix),
                "{n} is viseme {i} ({})",
                v.name
            );
            assert_eq!(
                map(n),
                Some((FaceNaming::OculusVisemes, FaceUnit::Viseme(i as u8)))
            );
        }
        assert_eq!(map("VISEME_pp").map(|m| m.1), Some(FaceUnit::Viseme(1)));
    }

    #[test]
    fn vrm_presets_0x_10_and_vroid() {
        let aa = Some((FaceNaming::Vrm, FaceUnit::Viseme(10)));
        assert_eq!(map("aa"), aa);
        assert_eq!(map("A"), aa);
        assert_eq!(map("Face.M_F00_000_00_Fcl_MTH_A"), aa);
        assert_eq!(map("ou").map(|m| m.1), Some(FaceUnit::Viseme(14)));
        assert_eq!(map("Joy").map(|m| m.1), Some(FaceUnit::Expression(1)));
        assert_eq!(map("happy").map(|m| m.1), Some(FaceUnit::Expression(1)));
        assert_eq!(map("Sorrow").map(|m| m.1), Some(FaceUnit::Expression(2)));
        assert_eq!(
            map("Blink_L").map(|m| m.1),
            Some(FaceUnit::Vrm(VrmPreset::BlinkLeft))
        );
        assert_eq!(
            map("blinkLeft").map(|m| m.1),
            Some(FaceUnit::Vrm(VrmPreset::BlinkLeft))
        );
        assert_eq!(
            map("Fcl_EYE_Close_R").map(|m| m.1),
            Some(FaceUnit::Vrm(VrmPreset::BlinkRight))
        );
        assert_eq!(FaceUnit::Viseme(12).name_in(FaceNaming::Vrm), Some("ih"));
        assert_eq!(
            FaceUnit::Viseme(12).name_in(FaceNaming::OculusVisemes),
            Some("viseme_I")
        );
    }

    #[test]
    fn detection_counts_distinct_units() {
        let mut names: Vec<&str> = ARKIT_NAMES.to_vec();
        names.extend(OCULUS_VISEMES);
        names.push("jaw_open");
        names.push("corrective_01");
        assert_eq!(
            detect(names.iter().copied()),
            vec![(FaceNaming::Arkit, 52), (FaceNaming::OculusVisemes, 15)]
        );
        assert_eq!(
            detect(["Fcl_MTH_A", "Fcl_MTH_I", "Fcl_ALL_Joy"]),
            vec![(FaceNaming::Vrm, 3)]
        );
        assert!(detect(["target_0", "target_1"]).is_empty());
    }
}
