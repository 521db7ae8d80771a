//! BAP sign presets: which way a positive BAP value turns its joint (`docs/BODY-AND-FACE.md`
//! §2.4).
//!
//! Both presets use the Greta axis of every BAP (`BapDef::axis_greta`, `docs/BODY-AND-FACE.md`
//! §2.3: the body axis the BAP rotates about, the same axis for the left and the right side).
//! They differ only in the sign that multiplies the angle:
//!
//! * [`SignPreset::Greta`]: every sign +1 (Greta's `BodySkeleton`: a positive value turns
//!   counter-clockwise about the positive body axis).
//! * [`SignPreset::Visage`] (the default; the overview is Visage's document): outside the hands
//!   the sign of the visage SDK table (`BapDef::axis_visage`, whose axis equals the Greta axis for
//!   every BAP 1–122 and 181–186): −1 on the flexions and tilts (X), on limb twisting (Y) and on
//!   wrist flexion (Z). In the hands (BAPs 123–180) visage's axes assume another hand posture, so
//!   the Greta axes are kept with the signs of [`VISAGE_HAND_SIGNS`], chosen from the Annex 4
//!   ranges and `clap.bap` (see that table and `docs/FORMATS.md`, "BAP signs and axes").

use crate::standard::Axis;
use crate::standard::bap::{BapDef, BapKind};

/// A BAP sign convention (`--bap-signs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SignPreset {
    /// visage SDK signs outside the hands, evidence-based hand signs (`docs/BODY-AND-FACE.md`
    /// §2.4).
    #[default]
    Visage,
    /// Greta's convention: every sign +1.
    Greta,
}

/// Hand signs of the `visage` preset for BAPs 123–180 (index = number − 123), about the Greta
/// axes (`docs/BODY-AND-FACE.md` §2.3: finger flexion about Z, pivot about X, twisting about Y;
/// thumb flexions about X, thumb1 pivot about Y, thumb1 twisting about Z). In the neutral pose
/// the palms face the thighs (left palm normal −X) and the fingers point down.
///
/// * Finger flexion (`*0`–`*3`): +1 left, −1 right, so that a **negative** value curls the finger
///   toward the palm on both hands: Annex 4 gives every finger flexion a large negative and a
///   small positive range on both hands (e.g. `*1_flexion` −1140/+360), and `clap.bap` sets
///   every finger flexion negative on both hands (§2.4's recommendation).
/// * Finger pivot (`*1_pivot`, about X): −1 left, +1 right, so that the side Annex 4 favours
///   spreads the fingers on both hands (pinky and ring backward, index forward). Annex 4's pivot
///   ranges are mirrored (pinky l −420/+120, r −120/+420; ring l −240/+120; index l −120/+240),
///   and `clap.bap`'s pivots are mirrored too (l_pinky1 −26179 / r +26179, l_index1 +8726 /
///   r −8726). An X rotation with the same sign on both sides would move the two hands' fingers
///   in opposite directions, so a mirrored range needs a mirrored sign. (This departs from §2.4,
///   which keeps +1.)
/// * Finger twisting: +1 (Greta; no evidence either way: Annex 4's ranges are mirrored, which a Y
///   rotation with one sign already explains).
/// * Thumb flexions (`thumb1`–`thumb3`, about X): −1 on both hands. A positive X rotation swings
///   the thumb (pointing down and forward) down and back toward the fingers, i.e. flexes it;
///   Annex 4's thumb2/thumb3 ranges (−780/+60, −960/+60 on both hands) and `clap.bap`'s thumb1
///   and thumb3 flexions (negative on both hands) say negative = flexion. (Annex 4's thumb1
///   flexion range is mirrored, l −480/+960, r −960/+480; the file data wins.) Same as visage's −X.
/// * Thumb1 pivot (Y) and twisting (Z): +1. Annex 4's pivot ranges (l −120/+1080,
///   r −1080/+120) and `clap.bap`'s pivots and twists (mirrored) then swing both thumbs outward.
#[rustfmt::skip]
pub const VISAGE_HAND_SIGNS: [i8; 58] = [
    // pinky 123-134: *0 flexion l r, *1 flexion l r, *1 pivot l r, *1 twisting l r,
    //                *2 flexion l r, *3 flexion l r
    1, -1, 1, -1, -1, 1, 1, 1, 1, -1, 1, -1,
    // ring 135-146
    1, -1, 1, -1, -1, 1, 1, 1, 1, -1, 1, -1,
    // middle 147-158
    1, -1, 1, -1, -1, 1, 1, 1, 1, -1, 1, -1,
    // index 159-170
    1, -1, 1, -1, -1, 1, 1, 1, 1, -1, 1, -1,
    // thumb 171-180: thumb1 flexion l r, thumb1 pivot l r, thumb1 twisting l r,
    //                thumb2 flexion l r, thumb3 flexion l r
    -1, -1, 1, 1, 1, 1, -1, -1, -1, -1,
];

impl SignPreset {
    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SignPreset::Visage => "visage",
            SignPreset::Greta => "greta",
        }
    }

    /// The rotation axis and sign of a rotational BAP (1–180, 184–186) under this preset; `None`
    /// for the root translations 181–183 and the extension BAPs, which rotate nothing.
    pub fn axis_sign(self, bap: &BapDef) -> Option<(Axis, f32)> {
        if bap.kind != BapKind::Rotation {
            return None;
        }
        let greta = bap.axis_greta?;
        let sign = match self {
            SignPreset::Greta => greta.sign,
            SignPreset::Visage => match bap.number {
                123..=180 => VISAGE_HAND_SIGNS[usize::from(bap.number - 123)],
                _ => bap.axis_visage.filter(|v| v.axis == greta.axis)?.sign,
            },
        };
        Some((greta.axis, f32::from(sign)))
    }
}

impl std::fmt::Display for SignPreset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for SignPreset {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "visage" => Ok(SignPreset::Visage),
            "greta" => Ok(SignPreset::Greta),
            _ => Err(format!(
                "unknown BAP sign preset `{s}` (expected visage or greta)"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::standard::bap::{BAPS, bap, bap_by_name};

    #[test]
    fn every_rotation_bap_has_an_axis_in_both_presets() {
        for b in &BAPS {
            for p in [SignPreset::Visage, SignPreset::Greta] {
                let got = p.axis_sign(b);
                assert_eq!(got.is_some(), b.kind == BapKind::Rotation, "{}", b.name);
                if let Some((axis, sign)) = got {
                    assert_eq!(Some(axis), b.axis_greta.map(|a| a.axis), "{}", b.name);
                    assert!(sign == 1.0 || sign == -1.0);
                }
            }
            if b.kind == BapKind::Rotation {
                assert_eq!(SignPreset::Greta.axis_sign(b).map(|s| s.1), Some(1.0));
            }
        }
    }

    #[test]
    fn visage_outside_the_hands_is_the_visage_column() {
        for b in BAPS.iter().filter(|b| b.kind == BapKind::Rotation) {
            if (123..=180).contains(&b.number) {
                continue;
            }
            let v = b.axis_visage.unwrap();
            assert_eq!(Some(v.axis), b.axis_greta.map(|a| a.axis), "{}", b.name);
            assert_eq!(
                SignPreset::Visage.axis_sign(b),
                Some((v.axis, f32::from(v.sign)))
            );
        }
        let s = |n: &str| {
            SignPreset::Visage
                .axis_sign(bap_by_name(n).unwrap())
                .unwrap()
        };
        assert_eq!(s("l_elbow_flexion"), (Axis::X, -1.0));
        assert_eq!(s("r_shoulder_abduct"), (Axis::Z, 1.0));
        assert_eq!(s("l_wrist_flexion"), (Axis::Z, -1.0));
        assert_eq!(s("vl1_torsion"), (Axis::Y, 1.0));
        assert_eq!(s("HumanoidRoot_rt_body_tilt"), (Axis::X, 1.0));
    }

    /// The hand table follows the rules its documentation states, row by row.
    #[test]
    fn visage_hand_signs_follow_the_stated_rules() {
        for n in 123..=180u16 {
            let b = bap(n).unwrap();
            let left = b.name.starts_with("l_");
            let thumb = b.name.contains("thumb");
            let want = if thumb {
                if b.name.ends_with("_flexion") { -1 } else { 1 }
            } else if b.name.ends_with("_flexion") {
                if left { 1 } else { -1 }
            } else if b.name.ends_with("_pivot") {
                if left { -1 } else { 1 }
            } else {
                assert!(b.name.ends_with("_twisting"), "{}", b.name);
                1
            };
            assert_eq!(VISAGE_HAND_SIGNS[usize::from(n - 123)], want, "{}", b.name);
        }
    }

    #[test]
    fn names_parse() {
        assert_eq!("visage".parse(), Ok(SignPreset::Visage));
        assert_eq!("greta".parse(), Ok(SignPreset::Greta));
        assert!("mpeg".parse::<SignPreset>().is_err());
        assert_eq!(SignPreset::default().to_string(), "visage");
    }
}
