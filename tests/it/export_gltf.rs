//! `convert IN -o out.glb`: the baked animation read back with the `gltf` crate gives our joint
//! rotations at every frame; the face comes back as the avatar's 52 ARKit-named targets with
//! LINEAR weights from the blendshape fit, or (`--face-export frames`) as one target per face
//! frame.

use crate::common;

use fbaview::body::PoseOptions;
use fbaview::character::Character;
use fbaview::character::FaceMode;
use fbaview::export::gltf::{FaceExport, GltfOptions, gltf_bytes};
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
    let bytes = gltf_bytes(&c, &anim, "clap.glb", &GltfOptions::default()).unwrap();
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
    let frames = GltfOptions {
        face: FaceExport::Frames,
        ..GltfOptions::default()
    };
    let bytes = gltf_bytes(&c, &anim, "anger.glb", &frames).unwrap();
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

/// The weights channel of mesh `name`: (interpolation, one weight list per keyframe).
fn weights_of(g: &gltf::Gltf, name: &str) -> (gltf::animation::Interpolation, Vec<Vec<f32>>) {
    let blob = g.blob.clone().unwrap();
    let anim = g.animations().next().unwrap();
    let ch = anim
        .channels()
        .find(|ch| {
            ch.target().property() == gltf::animation::Property::MorphTargetWeights
                && ch
                    .target()
                    .node()
                    .mesh()
                    .and_then(|m| m.name().map(String::from))
                    == Some(name.to_string())
        })
        .expect("a weights channel");
    let n = ch.target().node().mesh().unwrap().weights().unwrap().len();
    let r = ch.reader(|_| Some(&blob[..]));
    let w: Vec<f32> = match r.read_outputs().unwrap() {
        gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => w.into_f32().collect(),
        _ => unreachable!(),
    };
    (
        ch.sampler().interpolation(),
        w.chunks(n).map(<[f32]>::to_vec).collect(),
    )
}

/// `mesh.extras.targetNames` of mesh `name`.
fn target_names(g: &gltf::Gltf, name: &str) -> Vec<String> {
    let m = g.meshes().find(|m| m.name() == Some(name)).unwrap();
    let extras: serde_json::Value =
        serde_json::from_str(m.extras().as_ref().expect("extras").get()).unwrap();
    extras["targetNames"]
        .as_array()
        .expect("targetNames")
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn the_face_is_written_as_the_arkit_targets_with_linear_weights_from_the_fit() {
    let c = Character::default_avatar(PoseOptions::default()).unwrap();
    let anim = common::load("xface_anger.fap").animation;
    let options = GltfOptions {
        name: "xface_anger".into(),
        ..GltfOptions::default()
    };
    let bytes = gltf_bytes(&c, &anim, "anger.glb", &options).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    assert_eq!(g.animations().next().unwrap().name(), Some("xface_anger"));
    let avatar_names: Vec<String> = c.avatar.meshes[0]
        .morph_targets
        .iter()
        .map(|t| t.name.clone())
        .collect();
    let names = target_names(&g, "body");
    assert_eq!(names, avatar_names, "the avatar's own 52 targets, in order");
    assert_eq!(names.len(), 52);
    assert_eq!(target_names(&g, "teeth").len(), 52);
    let body = g.meshes().find(|m| m.name() == Some("body")).unwrap();
    assert_eq!(body.primitives().next().unwrap().morph_targets().len(), 52);

    let (interpolation, frames) = weights_of(&g, "body");
    assert_eq!(interpolation, gltf::animation::Interpolation::Linear);
    assert_eq!(frames.len() as u64, anim.frame_count());
    // Each keyframe's weights are the fit's for that frame.
    let bs = c.clone().with_face_mode(FaceMode::Blendshapes).unwrap();
    let blend = bs.face_blend().unwrap();
    let mut posed = bs.new_posed();
    let mut worst = 0f32;
    for (i, written) in frames.iter().enumerate() {
        bs.pose_into(&anim.frame(i as u64), &mut posed);
        for (k, name) in names.iter().enumerate() {
            let t = blend.targets.targets.iter().position(|t| &t.name == name);
            let want = t.map_or(0.0, |t| posed.face_weights[t]);
            worst = worst.max((written[k] - want).abs());
        }
    }
    assert_eq!(worst, 0.0, "weights as the fit gives them");
    let jaw = names.iter().position(|n| n == "jawOpen").unwrap();
    assert!(
        frames.iter().any(|f| f[jaw] > 0.05),
        "xface_anger opens the jaw through jawOpen"
    );
    let (_, teeth) = weights_of(&g, "teeth");
    assert_eq!(teeth, frames, "the teeth follow the same weights");
}

#[test]
fn convert_names_the_animation_after_the_input_and_writes_frames_on_request() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.glb");
    // xface_anger.fap's header names a Windows temporary file.
    let (code, _, err) = common::run(&[
        "convert",
        common::sample("xface_anger.fap").to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&out).unwrap();
    fbaview::export::glb::verify(&bytes).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    assert_eq!(
        g.animations().next().map(|a| a.name().map(String::from)),
        Some(Some("xface_anger".to_string()))
    );
    assert_eq!(target_names(&g, "body").len(), 52);

    let frames = dir.path().join("f.glb");
    let (code, _, err) = common::run(&[
        "convert",
        common::sample("xface_test.fap").to_str().unwrap(),
        "--face-export",
        "frames",
        "-o",
        frames.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let g = gltf::Gltf::from_slice(&std::fs::read(&frames).unwrap()).unwrap();
    let (interpolation, _) = weights_of(&g, "body");
    assert_eq!(interpolation, gltf::animation::Interpolation::Step);
    assert!(target_names(&g, "body")[0].starts_with("frame_"));

    let (code, _, err) = common::run(&[
        "convert",
        common::sample("xface_test.fap").to_str().unwrap(),
        "--face",
        "fp",
        "-o",
        frames.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "--face fp with named targets is refused: {err}");
}
