//! The conventions as data, one entry each, with the source of every number.
//!
//! Body frame throughout: metres, +Y up, +Z forward (the figure faces +Z), +X the figure's left
//! (`docs/BODY-AND-FACE.md` §0). A producer's own frame is converted into it; the conversion is
//! written beside the table that needs it.

use super::{BodyTable, ByLayout, ByVersion, Convention, ConventionId};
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
    bap_tables: ByLayout::always(BodyTable {
        joints: JointTable::Standard {
            signs: SignPreset::Visage,
            order: ORDER_ZXY,
        },
        translation: RootTranslation::MILLIMETRES,
    }),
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
    bap_tables: ByLayout::always(BodyTable {
        joints: JointTable::Standard {
            signs: SignPreset::Greta,
            order: ORDER_ZYX,
        },
        translation: RootTranslation::MILLIMETRES,
    }),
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
/// (the BAP numbering) and `src/model/body.cpp` `Body::render` (which BAPs turn which part, about
/// which axis, in which order). See [`VRENG_JOINTS`] for the frame conversion.
///
/// VREng's numbering changed at commit 05901928: up to b0d24d56 its `bap.hpp` has 175 BAPs
/// (C1 = 48-50, C4 = 57-59, T5 = 81-83, root translations 170-172 and rotations 173-175) and
/// its `Bap::parse` reads 186 mask entries for `3.1` and 296 for `3.2`; from 05901928 on it has
/// the standard 186 and reads 186 entries for both. The body.cpp calls name macros, so the same
/// chain read other numbers before and after. Which numbering a file was written for is
/// therefore told by its version and mask length, as those readers told it: `3.2` with 296
/// entries only the old readers read ([`VRENG_OLD_TABLE`]), `3.2` with any other length only the
/// new ones ([`VRENG_TABLE`]); `3.1` files (186 entries) both read, and the two numberings'
/// head and spine BAPs do not collide, so they get both ([`VRENG_EITHER_TABLE`]).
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
    bap_tables: ByLayout {
        layouts: &[
            (Some("3.2"), Some(296), VRENG_OLD_TABLE),
            (Some("3.2"), None, VRENG_TABLE),
        ],
        otherwise: VRENG_EITHER_TABLE,
    },
    fap_scale: ByVersion {
        versions: &[("2.0", 1.0 / 20.0), ("2.1", 1.0)],
        otherwise: 1.0,
    },
    fap_copies: &[],
    reads_bap: true,
};

/// VREng's root translation (`Body::render`, in the standard-numbering `body.cpp` and at
/// b0d24d56 alike):
/// `glTranslatef(frontal, lateral, vertical)` along the world's X, Y, Z, then the model turned by
/// 180° about Z: in the model frame frontal runs along −X_v, lateral along −Y_v (= forward),
/// vertical along Z_v (= up). `TR_DIV` = 300 file units per metre.
const fn vreng_translation(vertical: u16) -> RootTranslation {
    RootTranslation {
        baps: [vertical, vertical + 1, vertical + 2],
        metres_per_unit: 1.0 / 300.0,
        axes: [SignedAxis::POS_Y, SignedAxis::POS_Z, SignedAxis::NEG_X],
    }
}

/// VREng's player from 05901928 on (the standard numbering): [`VRENG_JOINTS`], translations at
/// `TR_VERTICAL` 181, `TR_LATERAL` 182, `TR_FRONTAL` 183.
pub const VRENG_TABLE: BodyTable = BodyTable {
    joints: JointTable::Listed(&[VRENG_JOINTS]),
    translation: vreng_translation(181),
};

/// VREng's player up to b0d24d56 (its old numbering): [`VRENG_OLD_JOINTS`] and
/// [`VRENG_OLD_SPINE`], translations at `TR_VERTICAL` 170, `TR_LATERAL` 171, `TR_FRONTAL` 172.
pub const VRENG_OLD_TABLE: BodyTable = BodyTable {
    joints: JointTable::Listed(&[VRENG_OLD_JOINTS, VRENG_OLD_SPINE]),
    translation: vreng_translation(170),
};

/// A file both of VREng's readers read (`3.1`, 186 entries): the new player's [`VRENG_JOINTS`]
/// and the old player's head and spine rows [`VRENG_OLD_SPINE`]. Neither numbering's head and
/// spine BAPs mean anything to the other player (old C1, C4, T5 = new skullbase, vc3, vt4, which
/// the new player ignores; new C1, C4, T5 = old C2, C5, T6, which the old player ignores), so
/// a file of either numbering moves what its player moved. Everything else follows the new
/// player: its arm signs, its fingers, its root at 181-186 (no known `3.1` file of the old
/// numbering sets 120-175, where the two numberings do collide).
pub const VRENG_EITHER_TABLE: BodyTable = BodyTable {
    joints: JointTable::Listed(&[VRENG_JOINTS, VRENG_OLD_SPINE]),
    translation: vreng_translation(181),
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

/// The joints VREng's `Body::render` turns (the standard-numbering `body.cpp`: `jpRX`, `jpRY`,
/// `jpRZ` on `bap->get`; the same chain as fca357ff's `rotatX/Y/Z`, the commit whose
/// `gestures.hpp` compiles in `yes_bap` and `no_bap`, and b0d24d56's `rotX/Y/Z`), in our body
/// frame.
///
/// VREng's frame (its default body, `Humanoid`'s `DEF_BODY_URL` = `data/body/man.body`, OFF
/// parts: left shoulder at x = +0.160, heights in z) is X_v = the figure's left = +X, Z_v = up =
/// +Y, and so (right-handed) Y_v = backward = −Z: the figure faces −Y_v. A
/// `glRotatef(a, 1,0,0)` is therefore a rotation by a about +X, `(a, 0,1,0)` one about −Z and
/// `(a, 0,0,1)` one about +Y. `jpRX(±N)`, `jpRY(±N)`, `jpRZ(±N)` rotate by the sign of their
/// argument times BAP N's angle; the calls of one joint compose in the order written (the first
/// is outermost).
///
/// The body as a whole turns only about the vertical (`glRotatef(az + turn + 180, 0,0,1)` in
/// `Body::render`, after the root's roll and tilt); nothing else turns before the pelvis, chest,
/// neck and head blocks, so their rotations are about X_v, Y_v, Z_v as they stand: `jpRX(*_TILT)`
/// pitches about +X (C1_TILT: a nod), `jpRY(*_ROLL)` rolls about −Z (C1_ROLL: ear toward the
/// shoulder), `jpRZ(*_TORS)` turns about +Y (C1_TORS: a shake). The face (`face->render()` in the
/// C1 block) is placed after those rotations by `glTranslatef(0, 0.9, −0.9); glRotatef(90,
/// 1,0,0)`, which puts its own +Y (up) on Z_v and its +Z (forward) on −Y_v: it faces the way the
/// body does and does not change the axes. Only the arms turn first, by `glRotatef(−90, 0,0,1)`
/// (left) and `(+90, 0,0,1)` (right) about the vertical (OFF bodies only, "OK but FIXME"), which
/// carries X_v onto ±Z and Y_v onto ±X for the whole arm, hand and fingers; the turn itself
/// belongs to VREng's arm meshes and is left out. (For OBJ bodies, `data/body/woman.body`,
/// `jpRX` turns about (0,1,0) of a frame whose +Y is the figure's right, i.e. about −X: flexions
/// and tilts have the other sign there. The table follows the default OFF body.)
///
/// VREng turns these joints only; every other BAP (the other vertebrae, the shoulder girdle, the
/// feet, finger joints past the first) moves nothing in its player, and so here. Its fingers turn
/// about the wrist; here each first-phalanx flexion turns its own finger joint. Its chest hangs on
/// T5 and its neck on C4, as H-Anim's vt5 and vc4. Its head mesh is drawn in the C4 block, before
/// the C1 push, and only when the avatar has no face; C1 turns the face, which then stands in for
/// the head (`if (! face) render(BD_HEAD)`, in every version read). Here C1 turns vc1 and so the
/// skullbase and the head: what VREng shows with a face (its `Humanoid` loads one,
/// `DEF_FACES_URL`). Its pelvic block holds the legs and the whole upper body; here the
/// sacroiliac turns the pelvis and the legs only (H-Anim's spine is the pelvis's sibling).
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

/// The head and spine rows of VREng's old numbering (`bap.hpp` up to b0d24d56: `C1_ROLL` 48,
/// `C1_TORSION` 49, `C1_TILT` 50, `C4_*` 57-59, `T5_*` 81-83), on the joints, axes and signs of
/// the new rows of [`VRENG_JOINTS`]: b0d24d56's `Body::display` makes the same calls
/// (`rotX(T5_TILT)`, `rotY(T5_ROLL)`, `rotZ(T5_TORSION)` at the spinal point, the same at the
/// lower neck with C4 and at the upper neck with C1), and the renumbering (05901928) changed only
/// the numbers behind the macros (old + 3 = new). Its T1 (69-71) and L1 (105-107) move nothing
/// there: no call of its chain reads them.
pub const VRENG_OLD_SPINE: &[JointRule] = &[
    // rotX(T5_TILT); rotY(T5_ROLL); rotZ(T5_TORSION)
    rule("vt5", &[t(83, X, 1), t(81, Z, -1), t(82, Y, 1)]),
    // rotX(C4_TILT); rotY(C4_ROLL); rotZ(C4_TORSION)
    rule("vc4", &[t(59, X, 1), t(57, Z, -1), t(58, Y, 1)]),
    // rotX(C1_TILT); rotY(C1_ROLL); rotZ(C1_TORSION) (the block repeats them after the face,
    // with nothing drawn after the repeat)
    rule("vc1", &[t(50, X, 1), t(48, Z, -1), t(49, Y, 1)]),
];

/// VREng's old player, the rest of its chain (b0d24d56's `Body::render` and `Body::display`, the
/// last `body.cpp` of the old numbering; 6349e3c3's is the same): the frame and the arms' ∓90°
/// turn as in [`VRENG_JOINTS`]; the root rotations at 173-175; the right shoulder's abduction
/// and torsion, the right elbow's torsion and both wrist flexions with the other sign than the
/// new player's; no fingers (its finger block is `#if 0`). Its legs hang outside the pelvic
/// block; here, as for the new player, the sacroiliac turns the legs.
pub const VRENG_OLD_JOINTS: &[JointRule] = &[
    // Body::render: glRotatef(RT_BODY_ROLL 174, 1,0,0); (RT_BODY_TILT 175, 0,1,0);
    // (az + RT_BODY_TURN 173 + 180, 0,0,1)
    rule("HumanoidRoot", &[t(174, X, -1), t(175, Z, 1), t(173, Y, 1)]),
    // rotX(PELVIC_TILT); rotY(PELVIC_ROLL); rotZ(PELVIC_TORSION)
    rule("sacroiliac", &[t(1, X, 1), t(3, Z, -1), t(2, Y, 1)]),
    // Rz(−90); rotX(L_SHOULDER_ABDUCT); rotY(−L_SHOULDER_FLEXION); rotZ(−L_SHOULDER_TORSION)
    rule("l_shoulder", &[t(34, Z, 1), t(32, X, -1), t(36, Y, -1)]),
    // Rz(+90); rotX(+R_SHOULDER_ABDUCT); rotY(R_SHOULDER_FLEXION); rotZ(+R_SHOULDER_TORSION)
    rule("r_shoulder", &[t(35, Z, -1), t(33, X, -1), t(37, Y, 1)]),
    // rotY(−L_ELBOW_FLEXION); rotZ(+L_ELBOW_TORSION)
    rule("l_elbow", &[t(38, X, -1), t(40, Y, 1)]),
    // rotY(R_ELBOW_FLEXION); rotZ(+R_ELBOW_TORSION)
    rule("r_elbow", &[t(39, X, -1), t(41, Y, 1)]),
    // rotX(L_WRIST_FLEXION); rotY(L_WRIST_PIVOT); rotZ(L_WRIST_TORSION)
    rule("l_wrist", &[t(42, Z, 1), t(44, X, 1), t(46, Y, 1)]),
    // rotX(R_WRIST_FLEXION); rotY(R_WRIST_PIVOT); rotZ(R_WRIST_TORSION)
    rule("r_wrist", &[t(43, Z, -1), t(45, X, -1), t(47, Y, 1)]),
    // rotX(L_HIP_FLEXION); rotY(L_HIP_ABDUCT); rotZ(L_HIP_TORSION), and the same for the right
    rule("l_hip", &[t(4, X, 1), t(6, Z, -1), t(8, Y, 1)]),
    rule("r_hip", &[t(5, X, 1), t(7, Z, -1), t(9, Y, 1)]),
    // rotX(L_KNEE_FLEXION); rotZ(L_KNEE_TORSION)
    rule("l_knee", &[t(10, X, 1), t(12, Y, 1)]),
    rule("r_knee", &[t(11, X, 1), t(13, Y, 1)]),
    // rotX(L_ANKLE_FLEXION); rotZ(L_ANKLE_TORSION)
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

    fn terms(rules: &[JointRule]) -> Vec<(&'static str, BapTerm)> {
        rules
            .iter()
            .flat_map(|r| r.terms.iter().map(move |t| (r.joint, *t)))
            .collect()
    }

    /// The old head and spine rows are the new ones with the old numbers (new = old + 3, the
    /// renumbering of 05901928), the old root the new one 11 lower; and the two numberings'
    /// head and spine BAPs do not collide: the table both readers' files get names no BAP twice.
    #[test]
    fn vreng_old_rows_are_the_new_ones_renumbered() {
        let new = terms(VRENG_JOINTS);
        let find = |n: u16| new.iter().find(|(_, t)| t.bap == n).copied();
        for (joint, old) in terms(VRENG_OLD_SPINE) {
            let (j, t) = find(old.bap + 3).expect("new row");
            assert_eq!(
                (j, t.axis, t.sign),
                (joint, old.axis, old.sign),
                "BAP {}",
                old.bap
            );
            // What the old player read as C1/C4/T5 the new one ignores, and back.
            assert!(find(old.bap).is_none(), "BAP {} in both", old.bap);
        }
        let old_all = terms(VRENG_OLD_JOINTS);
        for (joint, old) in old_all.iter().filter(|(j, _)| *j == "HumanoidRoot") {
            let (j, t) = find(old.bap + 11).expect("new root");
            assert_eq!((j, t.axis, t.sign), (*joint, old.axis, old.sign));
        }
        for n in [51, 52, 53, 60, 61, 62, 84, 85, 86] {
            assert!(
                !old_all
                    .iter()
                    .chain(&terms(VRENG_OLD_SPINE))
                    .any(|(_, t)| t.bap == n)
            );
        }
        for table in [VRENG_TABLE, VRENG_OLD_TABLE, VRENG_EITHER_TABLE] {
            let JointTable::Listed(lists) = table.joints else {
                panic!("listed")
            };
            let mut seen = std::collections::HashSet::new();
            for (_, t) in lists.iter().flat_map(|l| terms(l)) {
                assert!(seen.insert(t.bap), "BAP {} twice", t.bap);
                assert!(t.sign == 1 || t.sign == -1);
                // No rotation on a translation BAP.
                assert!(!table.translation.baps.contains(&t.bap), "BAP {}", t.bap);
            }
        }
        assert_eq!(VRENG_OLD_TABLE.translation.baps, [170, 171, 172]);
        assert_eq!(VRENG_TABLE.translation.baps, [181, 182, 183]);
    }

    /// b0d24d56's chain differs from the new one only where its code has another sign (right
    /// shoulder abduction and torsion, right elbow torsion, both wrist flexions), the root's
    /// numbers and the fingers it does not turn.
    #[test]
    fn vreng_old_chain_differs_where_its_code_does() {
        let new = terms(VRENG_JOINTS);
        let mut flipped = Vec::new();
        for (joint, old) in terms(VRENG_OLD_JOINTS)
            .into_iter()
            .filter(|(j, _)| *j != "HumanoidRoot")
        {
            let (j, t) = new.iter().find(|(_, t)| t.bap == old.bap).copied().unwrap();
            assert_eq!((j, t.axis), (joint, old.axis), "BAP {}", old.bap);
            if t.sign != old.sign {
                flipped.push(old.bap);
            }
        }
        assert_eq!(flipped, [35, 37, 41, 42, 43]);
        let finger = |j: &str| {
            ["thumb", "index", "middle", "ring", "pinky"]
                .iter()
                .any(|f| j.contains(f))
        };
        let mut old: Vec<&str> = VRENG_OLD_JOINTS
            .iter()
            .chain(VRENG_OLD_SPINE)
            .map(|r| r.joint)
            .collect();
        let mut new: Vec<&str> = VRENG_JOINTS
            .iter()
            .map(|r| r.joint)
            .filter(|j| !finger(j))
            .collect();
        old.sort_unstable();
        new.sort_unstable();
        assert_eq!(old, new);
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
