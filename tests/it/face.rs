//! The face on the default avatar: every low-level FAP moves its feature point by value × FAPU in
//! its direction (Annex 1), unrelated regions stay put, the mouth opens and the eyes close, and
//! every sample plays with finite vertices.

use crate::common;

use std::collections::BTreeMap;

use fbaview::anim::{Expression, Frame, Viseme};
use fbaview::body::PoseOptions;
use fbaview::character::{Character, Posed};
use fbaview::face::{FaceRig, FpRegion, fp_region};
use fbaview::standard::NUM_FAPS;
use fbaview::standard::fap::{FAPS, FapMotion, fap};
use glam::Vec3;

fn character() -> Character {
    Character::default_avatar(PoseOptions::default()).expect("default avatar")
}

fn face(c: &Character) -> &FaceRig {
    c.face.as_ref().expect("the default avatar binds the face")
}

/// Posed feature points for low-level FAP values.
fn points(c: &Character, faps: &[f32; NUM_FAPS]) -> (BTreeMap<String, Vec3>, Posed) {
    let mut posed = c.new_posed();
    let mut frame = c.neutral_frame();
    frame.faps = *faps;
    c.pose_into(&frame, &mut posed);
    (
        c.feature_point_positions(&posed).into_iter().collect(),
        posed,
    )
}

trait Neutral {
    fn neutral_frame(&self) -> Frame;
}
impl Neutral for Character {
    fn neutral_frame(&self) -> Frame {
        fbaview::anim::Animation::default().frame(0)
    }
}

/// Coarse groups: a FAP on one may not move the points of another. The tongue lies in the
/// mouth, on the jaw.
fn group(label: &str) -> &'static str {
    match fp_region(label) {
        FpRegion::UpperLip
        | FpRegion::LowerLip
        | FpRegion::LipCorner
        | FpRegion::Chin
        | FpRegion::Tongue => "mouth",
        FpRegion::UpperEyelid(s) | FpRegion::LowerEyelid(s) | FpRegion::Eye(s) => {
            if format!("{s:?}") == "Left" {
                "l_eye"
            } else {
                "r_eye"
            }
        }
        FpRegion::Eyebrow(s) => {
            if format!("{s:?}") == "Left" {
                "l_brow"
            } else {
                "r_brow"
            }
        }
        FpRegion::Cheek(s) => {
            if format!("{s:?}") == "Left" {
                "l_cheek"
            } else {
                "r_cheek"
            }
        }
        FpRegion::Ear(s) => {
            if format!("{s:?}") == "Left" {
                "l_ear"
            } else {
                "r_ear"
            }
        }
        FpRegion::Nose => "nose",
        FpRegion::Other => "other",
    }
}

/// Records a failed condition with its message (all FAPs are checked before failing).
macro_rules! check {
    ($failures:expr, $ok:expr, $($msg:tt)+) => {
        let ok: bool = $ok;
        if !ok {
            $failures.push(format!($($msg)+));
        }
    };
}

const TEST_DISPLACEMENT: f32 = 0.004; // 4 mm

#[test]
fn every_translation_fap_moves_its_point_by_value_times_fapu() {
    let c = character();
    let f = face(&c);
    let (rest, _) = points(&c, &[0.0; NUM_FAPS]);
    let mut checked = 0;
    let mut failures: Vec<String> = Vec::new();
    for def in FAPS.iter() {
        let FapMotion::Translate(a) = def.motion else {
            continue;
        };
        let Some(label) = def.feature_point.or(match def.number {
            27 => Some("3.5"),
            28 => Some("3.6"),
            _ => None,
        }) else {
            continue;
        };
        assert!(
            f.drives(def.number),
            "FAP {} {} drives nothing",
            def.number,
            def.name
        );
        let unit = f.fapu().unit(def.units);
        let value = TEST_DISPLACEMENT / unit;
        let mut faps = [0.0; NUM_FAPS];
        faps[usize::from(def.number) - 1] = value;
        let (moved, _) = points(&c, &faps);
        let d = moved[label] - rest[label];
        let want = a.vector() * value * unit;
        let along = d.dot(a.vector());
        check!(
            failures,
            (along - want.length()).abs() <= 0.03 * want.length(),
            "FAP {} {}: {label} moved {along:.5} m along {:?}, want {:.5} (d = {d:?})",
            def.number,
            def.name,
            a,
            want.length()
        );
        let across = (d - a.vector() * along).length();
        check!(
            failures,
            across <= 0.5 * along.abs(),
            "FAP {} {}: {label} moved {across:.5} m across its axis",
            def.number,
            def.name
        );
        for (other, p) in &rest {
            // The jaw (FAPs 3, 14, 15) carries the lower cheeks with it, as a real jaw does: the
            // cheek points 5.1/5.2 sit beside the mouth corners, over the jaw.
            let jaw_cheek =
                matches!(def.number, 3 | 14 | 15) && matches!(other.as_str(), "5.1" | "5.2");
            if group(other) == group(label) {
                continue;
            }
            // 0.6 mm: a zone's weights are smoothed over ten rings of edges where they end
            // (`docs/AVATAR.md`, "Deformation"), so a 4 mm upper-lip move reaches the
            // subnasale 9.15 by 0.57 mm.
            let limit = if jaw_cheek {
                0.5 * TEST_DISPLACEMENT
            } else {
                0.0006
            };
            let m = (moved[other] - *p).length();
            check!(
                failures,
                m < limit,
                "FAP {} {} ({label}, {}) moved {other} ({}) by {:.2} mm",
                def.number,
                def.name,
                group(label),
                group(other),
                m * 1e3
            );
        }
        checked += 1;
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert_eq!(checked, 56, "translation FAPs checked");
}

/// Angle between two vectors about an axis, radians.
fn angle_about(a: Vec3, b: Vec3, axis: Vec3) -> f32 {
    let pa = a - axis * a.dot(axis);
    let pb = b - axis * b.dot(axis);
    pa.cross(pb).dot(axis).atan2(pa.dot(pb))
}

#[test]
fn eyeball_and_head_rotations_turn_by_value_times_au() {
    let c = character();
    let f = face(&c);
    let (rest, posed0) = points(&c, &[0.0; NUM_FAPS]);
    let eye_centre = |side: &str| {
        let j = c.avatar.joint_for(side).expect("eyeball joint");
        posed0.pose.positions[j]
    };
    let skull = posed0.pose.positions[c.avatar.joint_for("skullbase").unwrap()];
    let value = 20_000.0; // 0.2 rad
    for n in [23u8, 24, 25, 26, 48, 49, 50] {
        let def = fap(n).unwrap();
        let FapMotion::Rotate(a) = def.motion else {
            panic!("FAP {n} rotates")
        };
        assert!(f.drives(n), "FAP {n} drives nothing");
        let (label, pivot) = match n {
            23 | 25 => ("3.5", eye_centre("l_eyeball_joint")),
            24 | 26 => ("3.6", eye_centre("r_eyeball_joint")),
            _ => ("9.3", skull),
        };
        let mut faps = [0.0; NUM_FAPS];
        faps[usize::from(n) - 1] = value;
        let (moved, _) = points(&c, &faps);
        let got = angle_about(rest[label] - pivot, moved[label] - pivot, a.vector());
        let want = value * 1e-5;
        assert!(
            (got - want).abs() <= 0.03 * want,
            "FAP {n} {}: {label} turned {got:.4} rad about {a:?}, want {want:.4}",
            def.name
        );
    }
    // Yaw + looks to the face's left for both eyes; pitch + looks down.
    let mut faps = [0.0; NUM_FAPS];
    faps[22] = value;
    faps[23] = value;
    let (m, _) = points(&c, &faps);
    assert!(m["3.5"].x > rest["3.5"].x && m["3.6"].x > rest["3.6"].x);
    let mut faps = [0.0; NUM_FAPS];
    faps[24] = value;
    let (m, _) = points(&c, &faps);
    assert!(m["3.5"].y < rest["3.5"].y);
}

#[test]
fn pupils_dilate_by_value_times_irisd() {
    let c = character();
    let f = face(&c);
    let b = c.avatar.face.as_ref().unwrap();
    let em = b.eyes_mesh.expect("eyes mesh");
    for (side, n) in [(0usize, 29u8), (1, 30)] {
        assert!(f.drives(n));
        let rim = &b.pupils[side];
        let radius = |posed: &Posed| {
            let ps: Vec<Vec3> = rim
                .iter()
                .map(|&v| {
                    c.vertex_position(
                        posed,
                        fbaview::avatar::FpVertex {
                            mesh: em,
                            vertex: v,
                        },
                    )
                })
                .collect();
            let centre = ps.iter().copied().sum::<Vec3>() / ps.len() as f32;
            ps.iter()
                .map(|p| (*p - centre).truncate().length())
                .sum::<f32>()
                / ps.len() as f32
        };
        let (_, p0) = points(&c, &[0.0; NUM_FAPS]);
        let value = 200.0;
        let mut faps = [0.0; NUM_FAPS];
        faps[usize::from(n) - 1] = value;
        let (_, p1) = points(&c, &faps);
        let grew = 2.0 * (radius(&p1) - radius(&p0));
        let want = value * f.fapu().unit(fbaview::standard::fap::Fapu::Irisd);
        assert!(
            (grew - want).abs() <= 0.03 * want,
            "FAP {n}: pupil diameter grew {grew:.5}, want {want:.5}"
        );
    }
}

#[test]
fn tongue_roll_turns_the_tongue_sides_up() {
    let c = character();
    let f = face(&c);
    assert!(f.drives(47));
    let (rest, _) = points(&c, &[0.0; NUM_FAPS]);
    let mut faps = [0.0; NUM_FAPS];
    faps[46] = 20_000.0;
    let (m, _) = points(&c, &faps);
    for l in ["6.3", "6.4"] {
        assert!(m[l].y > rest[l].y, "{l} rises: {:?} -> {:?}", rest[l], m[l]);
    }
    // The rise of each side is its distance from the midline times sin(0.2).
    let mid = rest["6.1"].x;
    for l in ["6.3", "6.4"] {
        let lever = (rest[l].x - mid).abs();
        let want = lever * 0.2f32.sin();
        let got = m[l].y - rest[l].y;
        assert!(
            (got - want).abs() <= 0.03 * want,
            "{l}: rose {got}, want {want}"
        );
    }
}

#[test]
fn open_jaw_and_inner_lips_open_the_mouth() {
    let c = character();
    let f = face(&c);
    let mns = f.fapu().unit(fbaview::standard::fap::Fapu::Mns);
    let (rest, _) = points(&c, &[0.0; NUM_FAPS]);
    let gap0 = rest["2.2"].y - rest["2.3"].y;
    let mut faps = [0.0; NUM_FAPS];
    faps[2] = 400.0; // open_jaw
    faps[3] = -100.0; // lower_t_midlip: upper lip up
    faps[4] = -100.0; // raise_b_midlip: lower lip down
    let (m, _) = points(&c, &faps);
    let gap = m["2.2"].y - m["2.3"].y;
    assert!(
        gap - gap0 > 400.0 * mns,
        "the inner lips part by more than the jaw opening: {gap0} -> {gap}"
    );
    assert!((rest["2.1"].y - m["2.1"].y - 400.0 * mns).abs() < 0.03 * 400.0 * mns);
}

#[test]
fn eyelids_close_at_1024_irisd() {
    let c = character();
    let (rest, _) = points(&c, &[0.0; NUM_FAPS]);
    for (top, bottom, t, b) in [("3.1", "3.3", 18usize, 20usize), ("3.2", "3.4", 19, 21)] {
        assert!(
            rest[top].y - rest[bottom].y > 0.005,
            "the eyes are open at rest"
        );
        let mut faps = [0.0; NUM_FAPS];
        faps[t] = 512.0;
        faps[b] = 512.0;
        let (m, _) = points(&c, &faps);
        let gap = m[top].y - m[bottom].y;
        assert!(gap.abs() < 0.0005, "{top}/{bottom} gap {gap} m when closed");
    }
}

#[test]
fn visemes_and_expressions_move_the_face() {
    let c = character();
    let f = face(&c);
    let mut posed = c.new_posed();
    let rest = {
        let frame = c.neutral_frame();
        c.pose_into(&frame, &mut posed);
        c.feature_point_positions(&posed)
    };
    let mut frame = c.neutral_frame();
    frame.viseme = Viseme {
        select1: 10,
        select2: 0,
        blend: 63,
        def: false,
    };
    c.pose_into(&frame, &mut posed);
    let open: BTreeMap<_, _> = c.feature_point_positions(&posed).into_iter().collect();
    let r: BTreeMap<_, _> = rest.into_iter().collect();
    assert!(
        r["2.1"].y - open["2.1"].y > 0.005,
        "viseme aa opens the jaw"
    );
    frame.viseme = Viseme::default();
    frame.expression = Expression {
        select1: 6,
        intensity1: 63,
        ..Expression::default()
    };
    c.pose_into(&frame, &mut posed);
    let s: BTreeMap<_, _> = c.feature_point_positions(&posed).into_iter().collect();
    let ens = f.fapu().unit(fbaview::standard::fap::Fapu::Ens);
    // Within 4 %: the wide-open lids and the brows' other points add a little to 4.1 (310.6
    // ENS for the preset's 300).
    let rose = (s["4.1"].y - r["4.1"].y) / ens;
    assert!(
        (rose - 300.0).abs() < 0.04 * 300.0,
        "surprise raises the brows by 300 ENS: {rose}"
    );
}

#[test]
fn every_fap_sample_plays_with_finite_vertices() {
    let c = character();
    let mut posed = c.new_posed();
    let mut buf = Vec::new();
    for path in common::all_samples() {
        if path.extension().is_none_or(|e| e != "fap") {
            continue;
        }
        let anim = fbaview::load::load_file(&path).unwrap().animation;
        for i in 0..anim.frame_count() {
            let frame = anim.frame(i);
            c.pose_into(&frame, &mut posed);
            for m in 0..c.avatar.meshes.len() {
                c.skin_mesh(&posed, m, &mut buf);
                assert!(
                    buf.iter().all(|p| p.is_finite()),
                    "{} frame {i}: a non-finite vertex in mesh {m}",
                    path.display()
                );
            }
        }
    }
}

/// The six expression presets against the words of Annex 3 (overview, "Annex 3: expressions"),
/// each clause measured on the posed feature points in millimetres: an independent statement
/// of what each expression is, not our own numbers. Prints the measures (`--nocapture`).
#[test]
fn expressions_do_what_annex_3_says() {
    let c = character();
    let mut posed = c.new_posed();
    let rest: BTreeMap<String, Vec3> = {
        c.pose_into(&c.neutral_frame(), &mut posed);
        c.feature_point_positions(&posed).into_iter().collect()
    };
    let mm = 1e3 / c.avatar.units_per_metre;
    let pose = |e: u8| -> BTreeMap<String, Vec3> {
        let mut f = c.neutral_frame();
        f.expression = Expression {
            select1: e,
            intensity1: 63,
            ..Expression::default()
        };
        let mut p = c.new_posed();
        c.pose_into(&f, &mut p);
        c.feature_point_positions(&p).into_iter().collect()
    };
    let rise = |m: &BTreeMap<String, Vec3>, l: &str| (m[l].y - rest[l].y) * mm;
    let gap = |m: &BTreeMap<String, Vec3>, a: &str, b: &str| (m[a].y - m[b].y) * mm;
    let apart = |m: &BTreeMap<String, Vec3>, a: &str, b: &str| (m[a].x - m[b].x).abs() * mm;
    let brows = ["4.1", "4.2", "4.3", "4.4", "4.5", "4.6"];
    let mut failures = Vec::new();
    let mut clause = |name: &str, words: &str, ok: bool, measure: String| {
        eprintln!(
            "{name}: {words}: {measure} -> {}",
            if ok { "yes" } else { "NO" }
        );
        if !ok {
            failures.push(format!("{name}: {words} ({measure})"));
        }
    };
    let lid_gap0 = gap(&rest, "3.1", "3.3");
    let mouth_gap0 = gap(&rest, "2.2", "2.3");
    let brow_gap0 = apart(&rest, "4.1", "4.2");

    let joy = pose(1);
    let brow_move = brows
        .iter()
        .map(|b| rise(&joy, b).abs())
        .fold(0.0, f32::max);
    clause(
        "joy",
        "the eyebrows are relaxed",
        brow_move < 1.0,
        format!("brows move at most {brow_move:.2} mm"),
    );
    let open = gap(&joy, "2.2", "2.3") - mouth_gap0;
    clause(
        "joy",
        "the mouth is open",
        open > 2.0,
        format!("inner lips part by {open:.2} mm"),
    );
    let back = ((joy["8.3"].x - rest["8.3"].x) - (joy["8.4"].x - rest["8.4"].x)) * mm;
    clause(
        "joy",
        "the mouth corners pulled back toward the ears",
        back > 2.0,
        format!("corners {back:.2} mm further apart"),
    );

    let sad = pose(2);
    let (inner, outer) = (rise(&sad, "4.1"), rise(&sad, "4.5"));
    clause(
        "sadness",
        "the inner eyebrows are bent upward",
        inner > 1.0 && inner > outer + 1.0,
        format!("inner brow +{inner:.2} mm, outer {outer:+.2} mm"),
    );
    let lids = gap(&sad, "3.1", "3.3") / lid_gap0;
    clause(
        "sadness",
        "the eyes are slightly closed",
        (0.5..0.95).contains(&lids),
        format!("lids open {:.0} % of neutral", lids * 100.0),
    );
    let lips = (gap(&sad, "2.2", "2.3") - mouth_gap0).abs();
    clause(
        "sadness",
        "the mouth is relaxed",
        lips < 1.0,
        format!("inner lips move {lips:.2} mm apart"),
    );

    let anger = pose(3);
    let down = rise(&anger, "4.1");
    let together = brow_gap0 - apart(&anger, "4.1", "4.2");
    clause(
        "anger",
        "the inner eyebrows are pulled downward and together",
        down < -1.0 && together > 0.5,
        format!("inner brow {down:+.2} mm, {together:.2} mm closer"),
    );
    let lids = gap(&anger, "3.1", "3.3") / lid_gap0;
    clause(
        "anger",
        "the eyes are wide open",
        lids > 1.05,
        format!("lids open {:.0} % of neutral", lids * 100.0),
    );
    let pressed = gap(&anger, "2.2", "2.3") - mouth_gap0;
    clause(
        "anger",
        "the lips are pressed against each other",
        pressed <= 0.0,
        format!("inner lips {pressed:+.2} mm"),
    );

    let fear = pose(4);
    let raised = ["4.1", "4.3", "4.5"]
        .iter()
        .map(|b| rise(&fear, b))
        .fold(f32::MAX, f32::min);
    let together = brow_gap0 - apart(&fear, "4.1", "4.2");
    clause(
        "fear",
        "the eyebrows are raised and pulled together",
        raised > 1.0 && together > 0.5,
        format!("brows up at least {raised:.2} mm, {together:.2} mm closer"),
    );
    let (inner, outer) = (rise(&fear, "4.1"), rise(&fear, "4.5"));
    clause(
        "fear",
        "the inner eyebrows are bent upward",
        inner > outer,
        format!("inner +{inner:.2} mm, outer +{outer:.2} mm"),
    );
    let lids = gap(&fear, "3.1", "3.3") / lid_gap0;
    clause(
        "fear",
        "the eyes are tense and alert",
        lids > 1.05,
        format!("lids open {:.0} % of neutral", lids * 100.0),
    );

    let disgust = pose(5);
    let up = rise(&disgust, "8.1");
    clause(
        "disgust",
        "the upper lip is raised",
        up > 1.0,
        format!("8.1 up {up:.2} mm"),
    );
    let (l, r) = (rise(&disgust, "8.5"), rise(&disgust, "8.6"));
    clause(
        "disgust",
        "curled, often asymmetrically",
        (l - r).abs() > 0.5,
        format!("left {l:.2} mm, right {r:.2} mm"),
    );
    let lids = gap(&disgust, "3.1", "3.3") / lid_gap0;
    clause(
        "disgust",
        "the eyelids are relaxed",
        (0.6..1.0).contains(&lids),
        format!("lids open {:.0} % of neutral", lids * 100.0),
    );

    let surprise = pose(6);
    let raised = ["4.1", "4.3", "4.5"]
        .iter()
        .map(|b| rise(&surprise, b))
        .fold(f32::MAX, f32::min);
    clause(
        "surprise",
        "the eyebrows are raised",
        raised > 2.0,
        format!("brows up at least {raised:.2} mm"),
    );
    let (top, bottom) = (rise(&surprise, "3.1"), rise(&surprise, "3.3"));
    clause(
        "surprise",
        "the upper eyelids are wide open, the lower relaxed",
        top > 1.0 && bottom.abs() < 0.5,
        format!("upper lid +{top:.2} mm, lower {bottom:+.2} mm"),
    );
    let jaw = -rise(&surprise, "2.1");
    clause(
        "surprise",
        "the jaw is opened",
        jaw > 3.0,
        format!("chin down {jaw:.2} mm"),
    );

    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
