//! `convert IN -o out.glb`: the baked animation read back with the `gltf` crate gives our joint
//! rotations at every frame, and the face frames come back as morph weights.

use crate::common;

use fbaview::body::PoseOptions;
use fbaview::character::Character;
use fbaview::export::gltf::gltf_bytes;
use glam::{Mat4, Quat};

/// Reads the `rotation` channels: node → one quaternion per keyframe.
fn rotation_channels(bytes: &[u8]) -> (gltf::Document, Vec<(usize, Vec<Quat>)>, usize) {
    let g = gltf::Gltf::from_slice(bytes).expect("readable glb");
    let blob = g.blob.clone().expect("BIN chunk");
    let anim = g.animations().next().expect("one animation");
    let mut out = Vec::new();
    let mut keys = 0;
    for ch in anim.channels() {
        let reader = ch.reader(|_| Some(&blob[..]));
        let times: Vec<f32> = reader.read_inputs().unwrap().collect();
        keys = keys.max(times.len());
        if let Some(gltf::animation::util::ReadOutputs::Rotations(r)) = reader.read_outputs() {
            let qs = r.into_f32().map(Quat::from_array).collect();
            out.push((ch.target().node().index(), qs));
        }
    }
    (g.document, out, keys)
}

#[test]
fn clap_bap_plays_back_with_our_joint_rotations_at_every_frame() {
    let c = Character::default_avatar(PoseOptions::default()).unwrap();
    let anim = common::load("clap.bap").animation;
    let bytes = gltf_bytes(&c, &anim, "clap.glb").unwrap();
    let (doc, channels, keys) = rotation_channels(&bytes);
    assert_eq!(keys as u64, anim.frame_count(), "one keyframe per frame");
    assert!(
        channels.len() > 10,
        "the arms, hands and spine move: {} channels",
        channels.len()
    );
    let mut posed = c.new_posed();
    let rest: Vec<Mat4> = c
        .avatar
        .joints
        .iter()
        .map(|j| Mat4::from_rotation_translation(j.rest_rotation, j.rest_position))
        .collect();
    let mut worst = 0f32;
    for i in 0..anim.frame_count() {
        c.pose_into(&anim.frame(i), &mut posed);
        for (node, qs) in &channels {
            let k = *node;
            assert_eq!(
                doc.nodes().nth(k).unwrap().name(),
                Some(c.avatar.joints[k].name.as_str())
            );
            let world = |j: usize| posed.pose.palette[j] * rest[j];
            let local = match c.avatar.joints[k].parent {
                Some(p) => world(p).inverse() * world(k),
                None => world(k),
            };
            let (_, want, _) = local.to_scale_rotation_translation();
            let got = qs[i as usize];
            // 2·asin|v| of the difference rotation: precise near zero, unlike acos of a dot.
            let diff = want * got.conjugate();
            let angle = 2.0 * diff.xyz().length().min(1.0).asin();
            worst = worst.max(angle);
        }
    }
    assert!(worst < 1e-4, "largest rotation difference {worst} rad");
}

#[test]
fn face_frames_become_morph_weights() {
    let c = Character::default_avatar(PoseOptions::default()).unwrap();
    let anim = common::load("xface_anger.fap").animation;
    let bytes = gltf_bytes(&c, &anim, "anger.glb").unwrap();
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    let body = g.meshes().find(|m| m.name() == Some("body")).unwrap();
    let targets = body.primitives().next().unwrap().morph_targets().len();
    assert!(targets > 1, "distinct face frames as targets: {targets}");
    let blob = g.blob.clone().unwrap();
    let anim_g = g.animations().next().unwrap();
    let weights = anim_g
        .channels()
        .find(|ch| ch.target().property() == gltf::animation::Property::MorphTargetWeights)
        .expect("a weights channel");
    let r = weights.reader(|_| Some(&blob[..]));
    let w: Vec<f32> = match r.read_outputs().unwrap() {
        gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => w.into_f32().collect(),
        _ => unreachable!(),
    };
    assert_eq!(w.len() as u64, anim.frame_count() * targets as u64);
    for f in w.chunks(targets) {
        let on: f32 = f.iter().sum();
        assert!(on == 0.0 || on == 1.0, "one target per frame");
    }
}

#[test]
fn convert_writes_a_glb_through_the_cli() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("hi.glb");
    let (code, _, err) = common::run(&[
        "convert",
        common::sample("hi.bap").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&out).unwrap();
    let summary = fbaview::export::glb::verify(&bytes).unwrap();
    assert!(summary.skins == 1 && summary.meshes >= 1, "{summary:?}");
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    assert_eq!(g.animations().count(), 1);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "no temporary file left behind");
}
