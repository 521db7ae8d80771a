//! The default avatar's face played both ways (`--face fp` and `--face blendshapes`,
//! `docs/AVATAR.md`, "The blendshape fit"): over the sample `.fap` files the feature points under
//! the blendshape fit track those under the feature-point rig within the tolerance below, and a
//! jaw-open frame and a smile move the chin and the mouth corners the same way under both.

use std::collections::BTreeMap;

use glam::Vec3;

use crate::common;
use fbaview::anim::{Expression, Frame};
use fbaview::body::PoseOptions;
use fbaview::character::{Character, FaceMode};

/// The two characters, read with the sample's detected conventions.
fn both(file: &fbaview::load::LoadedFile) -> (Character, Character) {
    let reading = fbaview::convention::detect_files(std::slice::from_ref(file), None);
    let fp = Character::default_avatar(PoseOptions::default())
        .unwrap()
        .reread(reading, None);
    let bs = fp.clone().with_face_mode(FaceMode::Blendshapes).unwrap();
    (fp, bs)
}

/// Posed feature points by label (metres: the default avatar is in metres).
fn points(c: &Character, frame: &Frame) -> BTreeMap<String, Vec3> {
    let mut posed = c.new_posed();
    c.pose_into(frame, &mut posed);
    c.feature_point_positions(&posed).into_iter().collect()
}

/// The feature points the fit reproduces, less the tongue (6.x: of the tongue's FAPs 43–47 the
/// ARKit set carries only `tongueOut`) and the ears (10.x: no ARKit unit moves them).
fn compared(c: &Character) -> Vec<String> {
    let blend = c.face_blend().expect("blendshape face");
    blend
        .fit
        .feature_points()
        .filter(|l| !l.starts_with("6.") && !l.starts_with("10."))
        .map(String::from)
        .collect()
}

/// The head's rotation (FAPs 48–50) is the same joint motion under both: left out, so that
/// the displacements measured are the face's own.
fn without_head(mut f: Frame) -> Frame {
    f.faps[47..50].iter_mut().for_each(|v| *v = 0.0);
    f
}

/// Tolerance, over every frame of each sample and every compared point: the RMS of the distance
/// between a point under `blendshapes` and under `fp` is at most this share of the RMS of the
/// point's displacement from rest under `fp`. Why not closer: the 52 Face Units move several
/// points together (one `browInnerUp` for both inner brows, `jawOpen` swings the chin back as
/// it drops while open_jaw moves 2.1 straight down, no unit lowers a lower lid), so single
/// FAPs can only be approximated; the fit is the least-squares best within 0 ≤ w ≤ 1 (measured
/// 0.33–0.48 over the samples when this was written, see `docs/AVATAR.md`).
const RELATIVE_RMS_MISS: f32 = 0.6;

/// And that RMS distance is at most this, in metres (measured 1.1–1.7 mm).
const RMS_MISS_M: f32 = 0.003;

#[test]
fn blendshape_points_track_fp_points_over_the_samples() {
    let mut report = Vec::new();
    for name in [
        "xface_anger.fap",
        "xface_test.fap",
        "greta_cpp_bari21_1.fap",
        "semaine_example2_noheader.fap",
    ] {
        let file = common::load(name);
        let anim = &file.animation;
        let (fp, bs) = both(&file);
        let labels = compared(&bs);
        let rest = points(&fp, &Frame::neutral(0.0));
        let (mut miss2, mut disp2, mut n) = (0f64, 0f64, 0usize);
        for i in 0..anim.frame_count() {
            let frame = without_head(anim.frame(i));
            let (a, b) = (points(&fp, &frame), points(&bs, &frame));
            for l in &labels {
                miss2 += f64::from(a[l].distance_squared(b[l]));
                disp2 += f64::from(a[l].distance_squared(rest[l]));
                n += 1;
            }
        }
        let rms_miss = (miss2 / n as f64).sqrt() as f32;
        let rms_disp = (disp2 / n as f64).sqrt() as f32;
        report.push(format!(
            "{name}: {} frames, {} points: RMS displacement {:.2} mm, RMS miss {:.2} mm ({:.0} %)",
            anim.frame_count(),
            labels.len(),
            rms_disp * 1e3,
            rms_miss * 1e3,
            100.0 * rms_miss / rms_disp
        ));
        assert!(rms_disp > 1e-3, "{name}: the face moves under fp");
        assert!(
            rms_miss <= RELATIVE_RMS_MISS * rms_disp && rms_miss <= RMS_MISS_M,
            "{}",
            report.join("\n")
        );
    }
    eprintln!("{}", report.join("\n"));
}

/// The frame of a sample where FAP `n` is largest.
fn frame_with_most(anim: &fbaview::anim::Animation, n: usize) -> Frame {
    (0..anim.frame_count())
        .map(|i| without_head(anim.frame(i)))
        .max_by(|a, b| a.faps[n - 1].total_cmp(&b.faps[n - 1]))
        .expect("frames")
}

#[test]
fn a_jaw_open_frame_drops_the_chin_under_both() {
    let file = common::load("xface_anger.fap");
    let (fp, bs) = both(&file);
    let frame = frame_with_most(&file.animation, 3);
    let open_jaw = frame.faps[2];
    assert!(open_jaw > 100.0, "xface_anger opens the jaw: {open_jaw}");
    let mns0 = fp.face.as_ref().unwrap().fapu().mns;
    let rest = points(&fp, &Frame::neutral(0.0));
    let (a, b) = (points(&fp, &frame), points(&bs, &frame));
    let drop_fp = rest["2.1"].y - a["2.1"].y;
    let drop_bs = rest["2.1"].y - b["2.1"].y;
    // Under fp the chin moves by the FAP's own amount (Annex 1: open_jaw in MNS, down), plus
    // what the frame's other FAPs on 2.1 add (thrust and shift move it along z and x).
    let want = open_jaw * mns0 / 1024.0;
    eprintln!(
        "open_jaw {open_jaw} ({:.2} mm): chin down {:.2} mm under fp, {:.2} mm under blendshapes",
        want * 1e3,
        drop_fp * 1e3,
        drop_bs * 1e3
    );
    assert!(
        (drop_fp - want).abs() < 0.05 * want,
        "fp: {drop_fp} for {want}"
    );
    assert!(
        drop_bs > 0.5 * want,
        "blendshapes: the chin drops {drop_bs} m for {want}"
    );
    // The mouth opens under both: the inner lower lip (2.3) leaves the inner upper lip (2.2).
    let gap = |p: &BTreeMap<String, Vec3>| p["2.2"].y - p["2.3"].y;
    assert!(gap(&a) > gap(&rest) + 0.5 * want);
    assert!(gap(&b) > gap(&rest) + 0.5 * want);
}

#[test]
fn a_smile_pulls_the_mouth_corners_up_and_out_under_both() {
    let file = common::load("xface_anger.fap");
    let (fp, bs) = both(&file);
    let mut joy = Frame::neutral(0.0);
    joy.expression = Expression {
        select1: 1,
        intensity1: 63,
        ..Expression::default()
    };
    let rest = points(&fp, &Frame::neutral(0.0));
    let mw0 = fp.face.as_ref().unwrap().fapu().mw;
    for (mode, c) in [("fp", &fp), ("blendshapes", &bs)] {
        let p = points(c, &joy);
        // +X is the figure's left: 8.3 and 2.4 are the left corners, 8.4 and 2.5 the right.
        for (l, out) in [("8.3", 1.0), ("2.4", 1.0), ("8.4", -1.0), ("2.5", -1.0)] {
            let d = p[l] - rest[l];
            eprintln!("{mode}: {l} moves {:.2?} mm", d * 1e3);
            assert!(d.y > 0.02 * mw0, "{mode}: {l} rises: {d}");
            assert!(d.x * out > 0.02 * mw0, "{mode}: {l} moves outward: {d}");
        }
    }
}

#[test]
fn weights_stay_in_the_unit_interval_and_rest_is_still() {
    let file = common::load("greta_cpp_bari21_1.fap");
    let (_, bs) = both(&file);
    let mut posed = bs.new_posed();
    bs.pose_into(&Frame::neutral(0.0), &mut posed);
    assert!(
        posed.face_weights.iter().all(|&w| w == 0.0),
        "neutral: all 0"
    );
    for i in 0..file.animation.frame_count() {
        bs.pose_into(&file.animation.frame(i), &mut posed);
        assert!(posed.face_weights.iter().all(|w| (0.0..=1.0).contains(w)));
    }
    // The jaw moves by its targets under blendshapes: the jaw joint stays put.
    assert_eq!(posed.deform.joints.jaw, glam::Mat4::IDENTITY);
}

#[test]
fn info_reports_the_arkit_binding_and_the_fit_residual_per_group() {
    let glb = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/avatar.glb");
    let (code, out, err) = common::run(&["info", glb.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let v = if v.is_array() { v[0].clone() } else { v };
    let b = &v["face_binding"];
    assert_eq!(b["kind"], "ARKit", "{b}");
    assert_eq!(b["named_targets"], 52);
    assert!(b["error"].is_null(), "{b}");
    let used = b["targets_used"].as_array().unwrap();
    assert!(used.iter().any(|t| t == "jawOpen") && used.iter().any(|t| t == "eyeBlinkLeft"));
    let residuals = b["residuals"].as_array().unwrap();
    let group = |g: u64| {
        residuals
            .iter()
            .find(|r| r["group"] == g)
            .unwrap_or_else(|| panic!("group {g} in {b}"))
    };
    // The lips, the lids and the brows are reproduced in part (a relative residual of 1 is
    // nothing at all); the ears not at all (no ARKit unit moves them).
    for g in [1, 2, 3, 4, 8] {
        let r = group(g)["relative"].as_f64().unwrap();
        assert!(r > 0.0 && r < 0.9, "group {g}: {r}");
    }
    assert!(group(10)["relative"].as_f64().unwrap() > 0.99);
    let (code, text, _) = common::run(&["info", glb.to_str().unwrap()]);
    assert_eq!(code, 0);
    assert!(text.contains("face targets: ARKit, 52 named"), "{text}");
}

#[test]
fn prefixed_names_and_a_viseme_target_bind_and_the_viseme_goes_straight_onto_it() {
    use fbaview::avatar::{Avatar, FaceNaming, FaceUnit, MorphTarget};
    // The default avatar as another tool might name it: `blendShape1.` prefixes and `_L`/`_R`
    // sides, plus an Oculus `viseme_aa` on the body (half of jawOpen's deltas).
    let mut avatar = Avatar::default_avatar().unwrap();
    for m in &mut avatar.meshes {
        for t in &mut m.morph_targets {
            let side = if let Some(s) = t.name.strip_suffix("Left") {
                format!("{s}_L")
            } else if let Some(s) = t.name.strip_suffix("Right") {
                format!("{s}_R")
            } else {
                t.name.clone()
            };
            t.name = format!("blendShape1.{side}");
        }
    }
    let body = &mut avatar.meshes[0];
    let jaw = body
        .morph_targets
        .iter()
        .find(|t| t.name == "blendShape1.jawOpen")
        .unwrap();
    let aa = MorphTarget {
        name: "viseme_aa".into(),
        deltas: jaw.deltas.iter().map(|&(i, d)| (i, d * 0.5)).collect(),
    };
    body.morph_targets.push(aa);
    let c = Character::new(avatar, PoseOptions::default())
        .with_face_mode(FaceMode::Blendshapes)
        .unwrap();
    let blend = c.face_blend().unwrap();
    assert_eq!(
        blend.targets.namings,
        vec![(FaceNaming::Arkit, 52), (FaceNaming::OculusVisemes, 1)]
    );
    let smile = blend
        .targets
        .find(FaceUnit::Arkit(43))
        .map(|t| blend.targets.targets[t].name.as_str());
    assert_eq!(smile, Some("blendShape1.mouthSmile_L"));
    let aa = blend.targets.find(FaceUnit::Viseme(10)).unwrap();
    assert!(
        blend
            .fit
            .direct_targets()
            .contains(&(FaceUnit::Viseme(10), aa))
    );
    // Viseme 10 (aa) at full blend: its target at weight 1, and no low-level FAP from its
    // preset reaches the rig or the fit.
    let mut f = Frame::neutral(0.0);
    f.viseme.select1 = 10;
    f.viseme.blend = 63;
    let mut weights = Vec::new();
    let values = blend
        .fit
        .frame(&f.faps, &f.viseme, &f.expression, &mut weights);
    assert_eq!(weights[aa], 1.0);
    assert!(values.iter().all(|&v| v == 0.0), "{values:?}");
    // Viseme 1 (PP) has no target here: its preset is expanded and fitted; `viseme_aa` gets
    // no direct weight, only what the fit takes of it (every named target is a column of the
    // fit) for the pressed lips.
    f.viseme.select1 = 1;
    let values = blend
        .fit
        .frame(&f.faps, &f.viseme, &f.expression, &mut weights);
    assert!(values.iter().any(|&v| v != 0.0));
    assert!(weights[aa] < 0.1, "{}", weights[aa]);
}
