//! The avatar: the embedded default model in the MPEG-4 neutral posture, binding by H-Anim name
//! and through rig name maps, the rest-pose correction of an A-pose model, and the CLI reports.

use crate::common;

use fbaview::avatar::{Avatar, BindKind, RigNaming};
use fbaview::body::PoseOptions;
use fbaview::character::Character;
use fbaview::export::glb::{AccessorOptions, GlbBuilder};
use fbaview::standard::NUM_BAPS;
use fbaview::standard::joints::joint;
use glam::{Mat4, Vec3};
use serde_json::json;

#[test]
fn default_avatar_joints_sit_on_the_annex5_centres() {
    let a = Avatar::default_avatar().unwrap();
    assert_eq!(a.naming, RigNaming::HAnim);
    assert_eq!(a.units_per_metre, 1.0);
    let mut checked = 0;
    for j in &a.joints {
        let Some(h) = j.hanim else { continue };
        assert_eq!(j.bind, BindKind::Direct, "{}", j.name);
        if let Some(c) = joint(h).and_then(|d| d.annex5_centre) {
            let d = j.rest_position.distance(Vec3::from_array(c));
            assert!(d < 0.001, "{h} is {d} m from its Annex 5 centre");
            checked += 1;
        }
    }
    assert_eq!(checked, 87, "every BAP joint is bound");
    let (lo, hi) = a.bounds();
    assert!(lo.y.abs() < 0.01, "feet on the ground: min y {}", lo.y);
    assert!((1.6..1.9).contains(&hi.y), "a person: {} m tall", hi.y);
}

#[test]
fn default_avatar_arms_hang_at_the_sides() {
    let a = Avatar::default_avatar().unwrap();
    let body = a
        .meshes
        .iter()
        .find(|m| m.name == "body")
        .expect("body mesh");
    for side in ["l", "r"] {
        let wrist = a.joints[a.joint_for(&format!("{side}_wrist")).unwrap()].rest_position;
        let hip_k = a.joint_for(&format!("{side}_hip")).unwrap() as u16;
        let hip = a.joints[hip_k as usize].rest_position;
        assert!(
            wrist.y < hip.y,
            "{side} wrist below the hip: {wrist} vs {hip}"
        );
        // The nearest vertex of the thigh (weighted mostly to the hip joint).
        let thigh = body
            .positions
            .iter()
            .zip(body.joints.iter().zip(&body.weights))
            .filter(|(_, (j, w))| j[0] == hip_k && w[0] > 0.5)
            .map(|(p, _)| p.distance(wrist))
            .fold(f32::INFINITY, f32::min);
        assert!(thigh < 0.10, "{side} wrist {thigh} m from the thigh");
        // Palms toward the thighs: the middle finger hangs below the wrist.
        let mid = a.joints[a.joint_for(&format!("{side}_middle1")).unwrap()].rest_position;
        assert!(mid.y < wrist.y);
    }
}

#[test]
fn neutral_pose_leaves_the_default_avatar_in_place() {
    let c = Character::default_avatar(PoseOptions::default()).unwrap();
    let posed = c.new_posed();
    for (k, m) in posed.pose.palette.iter().enumerate() {
        assert!(
            m.abs_diff_eq(Mat4::IDENTITY, 1e-5),
            "joint {k} ({}) moves in the neutral pose",
            c.avatar.joints.get(k).map_or("static", |j| j.name.as_str())
        );
    }
}

#[test]
fn a_bap_moves_the_skin_with_the_joint() {
    let c = Character::default_avatar(PoseOptions::default()).unwrap();
    let mut frame = fbaview::anim::Animation::default().frame(0);
    let mut baps = [0.0; NUM_BAPS];
    baps[fbaview::standard::bap::bap_by_name("r_shoulder_abduct")
        .unwrap()
        .number as usize
        - 1] = -157_080.0;
    frame.baps = baps;
    let mut posed = c.new_posed();
    c.pose_into(&frame, &mut posed);
    let k = |n: &str| c.avatar.joint_for(n).unwrap();
    let (sh, wr) = (
        posed.pose.positions[k("r_shoulder")],
        posed.pose.positions[k("r_wrist")],
    );
    assert!(
        (wr.y - sh.y).abs() < 0.01,
        "arm horizontal: shoulder {sh}, wrist {wr}"
    );
    assert!(wr.x < sh.x - 0.4, "along -X");
    // The skin of the hand follows: the body vertex nearest the rest wrist ends up near the
    // posed wrist.
    let body = 0;
    let m = &c.avatar.meshes[body];
    let rest_wrist = c.avatar.joints[k("r_wrist")].rest_position;
    let (v, _) = m
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| (i, p.distance(rest_wrist)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    let p = c.vertex_position(
        &posed,
        fbaview::avatar::FpVertex {
            mesh: body,
            vertex: v as u32,
        },
    );
    assert!(p.distance(wr) < 0.06, "wrist skin at {p}, joint at {wr}");
}

/// A three-joint Mixamo-style arm in an A-pose plus hips: `Hips` at 1 m, `LeftArm` at
/// (0.2, 1.4, 0), `LeftForeArm` 0.3 m down-and-out at 45°, `LeftHand` another 0.25 m; a
/// triangle strip along the bones skinned rigidly.
pub(crate) fn mixamo_a_pose_glb(scale: f32) -> Vec<u8> {
    let s = std::f32::consts::FRAC_1_SQRT_2;
    let hips = Vec3::new(0.0, 1.0, 0.0);
    let arm = Vec3::new(0.2, 1.4, 0.0);
    let fore = arm + Vec3::new(s, -s, 0.0) * 0.3;
    let hand = fore + Vec3::new(s, -s, 0.0) * 0.25;
    let world = [hips, arm, fore, hand].map(|p| p * scale);
    let names = [
        "mixamorig:Hips",
        "mixamorig:LeftArm",
        "mixamorig:LeftForeArm",
        "mixamorig:LeftHand",
    ];
    let mut nodes = Vec::new();
    for (i, n) in names.iter().enumerate() {
        let parent = if i == 0 { Vec3::ZERO } else { world[i - 1] };
        let mut node = json!({"name": n, "translation": (world[i] - parent).to_array()});
        if i + 1 < names.len() {
            node["children"] = json!([i + 1]);
        }
        nodes.push(node);
    }
    // Vertices: a thin quad along each bone, skinned to the bone's joint; plus the feet (y = 0)
    // so that the model's height reads as a person's.
    let mut pos = Vec::new();
    let mut joints = Vec::new();
    for b in 0..3 {
        let (a, c) = (world[b], world[b + 1]);
        for p in [a, c, a + Vec3::Z * 0.02 * scale, c + Vec3::Z * 0.02 * scale] {
            pos.push(p.to_array());
            joints.push([b as u16, 0, 0, 0]);
        }
    }
    pos.push([0.0, 0.0, 0.0]);
    pos.push([0.1 * scale, 0.0, 0.0]);
    pos.push([0.0, 1.75 * scale, 0.0]);
    joints.extend([[0u16, 0, 0, 0]; 3]);
    let weights: Vec<[f32; 4]> = vec![[1.0, 0.0, 0.0, 0.0]; pos.len()];
    let mut idx: Vec<u32> = Vec::new();
    for b in 0..3u32 {
        idx.extend([b * 4, b * 4 + 1, b * 4 + 2, b * 4 + 1, b * 4 + 3, b * 4 + 2]);
    }
    idx.extend([12, 13, 14]);
    let ibm: Vec<[f32; 16]> = world
        .iter()
        .map(|p| Mat4::from_translation(-*p).to_cols_array())
        .collect();
    let mut b = GlbBuilder::new();
    let a_pos = b
        .push_accessor(&pos, AccessorOptions::vertices(true))
        .unwrap();
    let a_j = b
        .push_accessor(&joints, AccessorOptions::vertices(false))
        .unwrap();
    let a_w = b
        .push_accessor(&weights, AccessorOptions::vertices(false))
        .unwrap();
    let a_i = b.push_accessor(&idx, AccessorOptions::indices()).unwrap();
    let a_ibm = b.push_accessor(&ibm, AccessorOptions::plain()).unwrap();
    nodes.push(json!({"name": "arm_mesh", "mesh": 0, "skin": 0}));
    b.finish(json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0, 4]}],
        "nodes": nodes,
        "meshes": [{"name": "arm", "primitives": [{
            "attributes": {"POSITION": a_pos, "JOINTS_0": a_j, "WEIGHTS_0": a_w},
            "indices": a_i,
        }]}],
        "skins": [{"joints": [0, 1, 2, 3], "inverseBindMatrices": a_ibm}],
    }))
    .unwrap()
}

#[test]
fn a_mixamo_a_pose_model_binds_and_hangs_its_arm_at_bap_zero() {
    for scale in [1.0f32, 100.0] {
        let a = Avatar::from_glb(&mixamo_a_pose_glb(scale), "arm.glb").unwrap();
        assert_eq!(a.naming, RigNaming::Mixamo);
        assert_eq!(a.units_per_metre, scale, "units from the height");
        let hanim: Vec<_> = a.joints.iter().map(|j| j.hanim).collect();
        assert_eq!(
            hanim,
            [
                Some("HumanoidRoot"),
                Some("l_shoulder"),
                Some("l_elbow"),
                Some("l_wrist")
            ]
        );
        assert!(matches!(
            a.joints[1].bind,
            BindKind::Mapped(RigNaming::Mixamo)
        ));
        let c = Character::new(a, PoseOptions::default());
        let posed = c.new_posed();
        let p = &posed.pose.positions;
        // BAP 0 is the MPEG-4 neutral posture: the upper arm and forearm hang straight down
        // (along the Annex 5 directions), bone lengths kept.
        let down = |a: Vec3, b: Vec3| (b - a).normalize();
        let sh_el = Vec3::from_array(joint("l_elbow").unwrap().annex5_centre.unwrap())
            - Vec3::from_array(joint("l_shoulder").unwrap().annex5_centre.unwrap());
        assert!(down(p[1], p[2]).dot(sh_el.normalize()) > 0.999);
        assert!(((p[2] - p[1]).length() - 0.3 * scale).abs() < 1e-3 * scale);
        assert!(p[3].y < p[2].y && p[2].y < p[1].y);
        // The skin follows: the forearm quad's far end (vertex 9, on the forearm joint) sits at
        // the posed hand, the upper arm's (vertex 5) at the posed elbow.
        let at = |v| c.vertex_position(&posed, fbaview::avatar::FpVertex { mesh: 0, vertex: v });
        assert!(at(5).distance(p[2]) < 1e-3 * scale);
        let skinned = at(9);
        assert!(
            skinned.distance(p[3]) < 1e-3 * scale,
            "{skinned} vs {}",
            p[3]
        );
        // A BAP bends the elbow about the model's own elbow.
        let mut frame = fbaview::anim::Animation::default().frame(0);
        frame.baps[fbaview::standard::bap::bap_by_name("l_elbow_flexion")
            .unwrap()
            .number as usize
            - 1] = 157_080.0;
        let mut posed2 = c.new_posed();
        c.pose_into(&frame, &mut posed2);
        let q = &posed2.pose.positions;
        assert!((q[2] - p[2]).length() < 1e-4 * scale, "the elbow stays");
        let fore = (q[3] - q[2]).normalize();
        assert!(
            fore.z > 0.99,
            "forearm forward (+Z, visage signs) after 90° flexion: {fore}"
        );
    }
}

#[test]
fn info_lists_bound_mapped_and_missing_joints() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("arm.glb");
    std::fs::write(&path, mixamo_a_pose_glb(1.0)).unwrap();
    let (code, out, err) = common::run(&["info", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("naming Mixamo"), "{out}");
    assert!(out.contains("mixamorig:LeftForeArm->l_elbow"), "{out}");
    assert!(out.contains("missing BAP joints, folded (83)"), "{out}");
    assert!(out.contains("face: cannot move"), "{out}");

    let (code, out, err) = common::run(&["info", "--json", "assets/avatar.glb"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["naming"], "H-Anim");
    assert_eq!(v["missing"].as_array().unwrap().len(), 0);
    assert!(
        v["missing_feature_points"].as_array().unwrap().is_empty(),
        "{}",
        v["missing_feature_points"]
    );
    assert!(v["fapu_m"][1].as_f64().unwrap() > 0.05, "ES0 of an adult");
}

#[test]
fn pose_reports_feature_points() {
    let (code, out, err) = common::run(&["pose", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let fp = v["feature_points"].as_object().unwrap();
    let wanted: std::collections::BTreeSet<&str> = fbaview::standard::fap::FAPS
        .iter()
        .filter_map(|f| f.feature_point)
        .collect();
    for l in &wanted {
        assert!(
            fp.contains_key(*l),
            "feature point {l} of a FAP is reported"
        );
    }
    let chin = fp["2.1"].as_array().unwrap();
    assert!(
        chin[1].as_f64().unwrap() > 1.4,
        "the chin is at head height"
    );
}

#[test]
fn broken_models_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.glb");
    std::fs::write(&bad, b"glTF\x02\x00\x00\x00garbage").unwrap();
    let (code, _, err) = common::run(&["info", bad.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.glb"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let mut glb = mixamo_a_pose_glb(1.0);
    let n = glb.len();
    glb.truncate(n - 40);
    assert!(Avatar::from_glb(&glb, "cut.glb").is_err());
}
