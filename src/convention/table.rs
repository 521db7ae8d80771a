//! The conventions as data, one entry each, with the source of every number.
//!
//! Body frame throughout: metres, +Y up, +Z forward (the figure faces +Z), +X the figure's left
//! (`docs/BODY-AND-FACE.md` §0). A producer's own frame is converted into it; the conversion is
//! written beside the table that needs it.

use super::{ByVersion, Convention, ConventionId};
use crate::anim::BapAngleUnit;
use crate::body::{
    BapTerm, JointRule, JointTable, ORDER_ZXY, ORDER_ZYX, RootTranslation, SignPreset,
};
use crate::standard::{Axis, SignedAxis};

/// The entry of `id`.
pub fn get(id: ConventionId) -> &'static Convention {
    match id {
        ConventionId::Mpeg4 => &MPEG4,
        ConventionId::Greta => &GRETA,
        ConventionId::Vreng => &VRENG,
        ConventionId::Xface => &XFACE,
    }
}

/// FAP values as written: the overview's FAPU multiples (its section 2 and Table 1;
/// `docs/BODY-AND-FACE.md` §4.1, §4.3).
const FAP_AS_WRITTEN: ByVersion<f32> = ByVersion {
    versions: &[],
    otherwise: 1.0,
};

/// 1e-5 rad for every version: the overview's BAPU (§3).
const BAPU: ByVersion<BapAngleUnit> = ByVersion {
    versions: &[],
    otherwise: BapAngleUnit::Rad1e5,
};

/// The overview's reading. Units: BAPU = 1e-5 rad, translations in mm (its section 3). Axes: the
/// table of `docs/BODY-AND-FACE.md` §2.3; signs: the visage SDK column with the hand signs argued
/// in `docs/FORMATS.md` ("BAP signs and axes"; the evidence in `docs/BODY-AND-FACE.md` §2.4).
/// Order: [`ORDER_ZXY`], twisting and torsion about the segment's own axis first (the overview's
/// words: "knee_twisting: rotation along the shank axis", "elbow_twisting: along the arm axis";
/// `docs/FORMATS.md`, "Composition order").
pub const MPEG4: Convention = Convention {
    id: ConventionId::Mpeg4,
    name: "mpeg4",
    player: "the overview's own reading",
    source: "the Visage overview §3 (BAPU 1e-5 rad, mm) and Annex 4; docs/BODY-AND-FACE.md §2.3-2.4",
    bap_angle_unit: BAPU,
    bap_joints: JointTable::Standard {
        signs: SignPreset::Visage,
        order: ORDER_ZXY,
    },
    bap_translation: RootTranslation::MILLIMETRES,
    fap_scale: FAP_AS_WRITTEN,
    fap_copies: &[],
    reads_bap: true,
};

/// Greta (C++ and Java). Units: `BAP.radianFactor = 100000` (1e-5 rad), translations `/1000f`
/// (mm). Every BAP turns counter-clockwise about its positive body axis, the same axis on both
/// sides (`JointType.rotationX/Y/Z`), composed by `BodySkeleton.eulerXYZToQuaternion` as
/// `Rz · Ry · Rx` (isir/greta `core/MPEG4/src/greta/core/animation/mpeg4/bap/JointType.java`;
/// `docs/BODY-AND-FACE.md` §2.2, §2.4). FAPs: FAPU multiples as written (Greta's `FAPFrame`).
pub const GRETA: Convention = Convention {
    id: ConventionId::Greta,
    name: "greta",
    player: "Greta's players",
    source: "isir/greta JointType.java, BodySkeleton.eulerXYZToQuaternion, BAP.radianFactor",
    bap_angle_unit: BAPU,
    bap_joints: JointTable::Standard {
        signs: SignPreset::Greta,
        order: ORDER_ZYX,
    },
    bap_translation: RootTranslation::MILLIMETRES,
    fap_scale: FAP_AS_WRITTEN,
    fap_copies: &[],
    reads_bap: true,
};

/// Xface (faces only): `FAPFile::open` multiplies each value by its FAPU (`scaleFAPVect`, the
/// overview's units) and then `FAPFile::adjustFAPs` fills unset inner-lip FAPs from the outer-lip
/// ones and back ([`XFACE_LIP_COPIES`]); copperdong/Xface `XFace/src/XFace/FapFile.cpp`.
pub const XFACE: Convention = Convention {
    id: ConventionId::Xface,
    name: "xface",
    player: "Xface's player",
    source: "copperdong/Xface XFace/src/XFace/FapFile.cpp FAPFile::scaleFAPVect, adjustFAPs",
    fap_copies: XFACE_LIP_COPIES,
    reads_bap: false,
    // Xface plays no body: a .bap read under it gets the overview's reading.
    ..MPEG4
};

/// VREng's player (philippedax/vreng): `src/model/bap.cpp` `Bap::set` (angles: version 3.1
/// `/ BAPV31_DIV` = 1745 and version 3.2 `/ BAPV32_DIV` = 555 give degrees; translations
/// `/ TR_DIV` = 300 give metres; FAP 2.0 `/ FAPV20_DIV` = 20, FAP 2.1 `/ 1`), `src/model/bap.hpp`
/// (the standard BAP numbering 1-186, `NUM_BAPS` 186 for both versions) and
/// `src/model/body.cpp` `Body::render` (which BAPs turn which part, about which axis, in which
/// order). See [`VRENG_JOINTS`] for the frame conversion.
pub const VRENG: Convention = Convention {
    id: ConventionId::Vreng,
    name: "vreng",
    player: "VREng's player",
    source: "philippedax/vreng src/model/bap.cpp Bap::set, bap.hpp, body.cpp Body::render",
    bap_angle_unit: ByVersion {
        versions: &[
            ("3.1", BapAngleUnit::Deg1745),
            ("3.2", BapAngleUnit::Deg555),
        ],
        otherwise: BapAngleUnit::Deg1745,
    },
    bap_joints: JointTable::Listed(VRENG_JOINTS),
    bap_translation: RootTranslation {
        metres_per_unit: 1.0 / 300.0,
        // Body::render translates by (frontal, lateral, vertical) along the world's X, Y, Z and
        // then turns the model by 180° about Z: in the model frame frontal runs along −X_v,
        // lateral along −Y_v (= forward), vertical along Z_v (= up).
        axes: [SignedAxis::POS_Y, SignedAxis::POS_Z, SignedAxis::NEG_X],
    },
    fap_scale: ByVersion {
        versions: &[("2.0", 1.0 / 20.0), ("2.1", 1.0)],
        otherwise: 1.0,
    },
    fap_copies: &[],
    reads_bap: true,
};

/// `FAPFile::adjustFAPs`, in its order: `(from, to)` FAP numbers (its 0-based indices + 1).
/// Vertical lip FAPs 4, 5, 8–11 and the outer-lip 51, 52, 55–58 fill each other; the corner
/// stretches 6, 7 and 53, 54 too; the corner raises 12 and 13 fill 59 and 60 one way only (the
/// reverse lines are commented out there).
pub const XFACE_LIP_COPIES: &[(u8, u8)] = &[
    (52, 5),
    (5, 52),
    (58, 11),
    (11, 58),
    (57, 10),
    (10, 57),
    (51, 4),
    (4, 51),
    (56, 9),
    (9, 56),
    (55, 8),
    (8, 55),
    (6, 53),
    (53, 6),
    (7, 54),
    (54, 7),
    (12, 59),
    (13, 60),
];

const fn t(bap: u16, axis: Axis, sign: i8) -> BapTerm {
    BapTerm { bap, axis, sign }
}

const fn rule(joint: &'static str, terms: &'static [BapTerm]) -> JointRule {
    JointRule { joint, terms }
}

use Axis::{X, Y, Z};

/// The joints VREng's `Body::render` turns, in our body frame.
///
/// VREng's frame (its OFF body `data/body/man.body`: left shoulder at x = +0.160, heights in z) is
/// X_v = the figure's left = +X, Z_v = up = +Y, and so (right-handed) Y_v = backward = −Z. A
/// `glRotatef(a, 1,0,0)` is therefore a rotation by a about +X, `(a, 0,1,0)` one about −Z and
/// `(a, 0,0,1)` one about +Y. `jpRX(±N)`, `jpRY(±N)`, `jpRZ(±N)` rotate by the sign of their
/// argument times BAP N's angle; the calls of one joint compose in the order written (the first
/// is outermost). The arms first turn by `glRotatef(−90, 0,0,1)` (left) and `(+90, 0,0,1)`
/// (right) about the vertical ("OK but FIXME"), which carries X_v onto ±Z and Y_v onto ±X for the
/// whole arm, hand and fingers; the turn itself belongs to VREng's arm meshes and is left out.
///
/// VREng turns these joints only; every other BAP (the other vertebrae, the shoulder girdle, the
/// feet, finger joints past the first) moves nothing in its player, and so here. Its fingers turn
/// about the wrist; here each first-phalanx flexion turns its own finger joint. Its head part
/// hangs on C1 (the upper neck), its neck on C4, its chest on T5, as H-Anim's vc1, vc4 and vt5.
pub const VRENG_JOINTS: &[JointRule] = &[
    // glRotatef(RT_BODY_ROLL, 1,0,0); (RT_BODY_TILT, 0,1,0); (RT_BODY_TURN, 0,0,1), before the
    // 180° turn about Z_v, which flips the first two.
    rule("HumanoidRoot", &[t(185, X, -1), t(186, Z, 1), t(184, Y, 1)]),
    // jpRX(PELVIC_TILT); jpRY(PELVIC_ROLL); jpRZ(PELVIC_TORS)
    rule("sacroiliac", &[t(1, X, 1), t(3, Z, -1), t(2, Y, 1)]),
    // jpRX(T5_TILT); jpRY(T5_ROLL); jpRZ(T5_TORS)
    rule("vt5", &[t(86, X, 1), t(84, Z, -1), t(85, Y, 1)]),
    // jpRX(C4_TILT); jpRY(C4_ROLL); jpRZ(C4_TORS)
    rule("vc4", &[t(62, X, 1), t(60, Z, -1), t(61, Y, 1)]),
    // jpRX(C1_TILT); jpRY(C1_ROLL); jpRZ(C1_TORS)
    rule("vc1", &[t(53, X, 1), t(51, Z, -1), t(52, Y, 1)]),
    // Rz(−90); jpRX(SHOULDER_L_ABDU); jpRY(−SHOULDER_L_FLEX); jpRZ(−SHOULDER_L_TORS)
    rule("l_shoulder", &[t(34, Z, 1), t(32, X, -1), t(36, Y, -1)]),
    // Rz(+90); jpRX(−SHOULDER_R_ABDU); jpRY(SHOULDER_R_FLEX); jpRZ(−SHOULDER_R_TORS)
    rule("r_shoulder", &[t(35, Z, 1), t(33, X, -1), t(37, Y, -1)]),
    // jpRY(−ELBOW_L_FLEX); jpRZ(ELBOW_L_TORS)
    rule("l_elbow", &[t(38, X, -1), t(40, Y, 1)]),
    // jpRY(ELBOW_R_FLEX); jpRZ(−ELBOW_R_TORS)
    rule("r_elbow", &[t(39, X, -1), t(41, Y, -1)]),
    // jpRX(−WRIST_L_FLEX); jpRY(WRIST_L_PIVOT); jpRZ(WRIST_L_TORS)
    rule("l_wrist", &[t(42, Z, -1), t(44, X, 1), t(46, Y, 1)]),
    // jpRX(−WRIST_R_FLEX); jpRY(WRIST_R_PIVOT); jpRZ(WRIST_R_TORS)
    rule("r_wrist", &[t(43, Z, 1), t(45, X, -1), t(47, Y, 1)]),
    // jpRX(THUMB1_L_FLEX) … jpRX(PINKY1_L_FLEX), inside the left arm's Rz(−90)
    rule("l_thumb1", &[t(171, Z, 1)]),
    rule("l_index1", &[t(161, Z, 1)]),
    rule("l_middle1", &[t(149, Z, 1)]),
    rule("l_ring1", &[t(137, Z, 1)]),
    rule("l_pinky1", &[t(125, Z, 1)]),
    // jpRX(THUMB1_R_FLEX) … jpRX(PINKY1_R_FLEX), inside the right arm's Rz(+90)
    rule("r_thumb1", &[t(172, Z, -1)]),
    rule("r_index1", &[t(162, Z, -1)]),
    rule("r_middle1", &[t(150, Z, -1)]),
    rule("r_ring1", &[t(138, Z, -1)]),
    rule("r_pinky1", &[t(126, Z, -1)]),
    // jpRX(HIP_L_FLEX); jpRY(HIP_L_ABDU); jpRZ(HIP_L_TORS), and the same for the right
    rule("l_hip", &[t(4, X, 1), t(6, Z, -1), t(8, Y, 1)]),
    rule("r_hip", &[t(5, X, 1), t(7, Z, -1), t(9, Y, 1)]),
    // jpRX(KNEE_L_FLEX); jpRZ(KNEE_L_TORS)
    rule("l_knee", &[t(10, X, 1), t(12, Y, 1)]),
    rule("r_knee", &[t(11, X, 1), t(13, Y, 1)]),
    // jpRX(ANKLE_L_FLEX); jpRZ(ANKLE_L_TORS)
    rule("l_ankle", &[t(14, X, 1), t(16, Y, 1)]),
    rule("r_ankle", &[t(15, X, 1), t(17, Y, 1)]),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::standard::bap::bap;
    use crate::standard::joints::JOINTS;

    /// Every rule names a real joint and BAPs of that joint (VREng uses the standard numbering).
    #[test]
    fn vreng_rules_name_each_joints_own_baps() {
        let mut seen = std::collections::HashSet::new();
        for r in VRENG_JOINTS {
            assert!(JOINTS.iter().any(|j| j.name == r.joint), "{}", r.joint);
            for term in r.terms {
                let def = bap(term.bap).unwrap();
                assert_eq!(def.joint, Some(r.joint), "BAP {}", term.bap);
                assert!(term.sign == 1 || term.sign == -1);
                assert!(seen.insert(term.bap), "BAP {} twice", term.bap);
            }
            let mut axes: Vec<Axis> = r.terms.iter().map(|t| t.axis).collect();
            axes.dedup();
            assert_eq!(axes.len(), r.terms.len(), "{}: one BAP per axis", r.joint);
        }
    }

    /// VREng mirrors the arm chains: a motion with equal values on both sides is symmetric
    /// where its code negates one side (elbow torsion, wrist pivot, finger flexion) and the
    /// same rotation where it does not.
    #[test]
    fn vreng_arm_signs_as_written_in_body_render() {
        let sign = |n: u16| {
            VRENG_JOINTS
                .iter()
                .flat_map(|r| r.terms)
                .find(|t| t.bap == n)
                .map(|t| (t.axis, t.sign))
                .unwrap()
        };
        assert_eq!(sign(38), (X, -1)); // l_elbow_flexion forward
        assert_eq!(sign(39), (X, -1)); // r_elbow_flexion forward
        assert_eq!(sign(40), (Y, 1));
        assert_eq!(sign(41), (Y, -1)); // mirrored twist
        assert_eq!(sign(32), sign(33)); // shoulder flexion forward on both sides
    }
}
