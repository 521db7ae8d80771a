//! BVH export, read back by an independent parser (`bvh_anim`) whose forward kinematics,
//! computed here from the parsed file alone, must match our joint positions.

use crate::common;

use std::path::Path;
use std::process::Command;

use bvh_anim::{Bvh, ChannelType};
use fbaview::anim::Animation;
use fbaview::body::{PoseOptions, PoseRig, SignPreset, Skeleton};
use fbaview::export::bvh::write_bvh_file;
use glam::{DMat4, DVec3};

fn name_of(j: &bvh_anim::JointData) -> String {
    String::from_utf8_lossy(j.name().as_ref()).into_owned()
}

/// World joint positions per frame from the parsed BVH: `M_j = M_parent · T(offset) · C_1 · … · C_n`
/// with the channels `C_i` in the order the file lists them (BVH's convention), angles in degrees.
fn bvh_positions(bvh: &Bvh) -> (Vec<String>, Vec<Vec<DVec3>>) {
    let joints: Vec<_> = bvh.joints().collect();
    let names = joints.iter().map(|j| name_of(j.data())).collect();
    let mut out = Vec::new();
    for frame in bvh.frames() {
        let mut world: Vec<DMat4> = Vec::with_capacity(joints.len());
        for j in &joints {
            let d = j.data();
            let o = d.offset();
            let mut m = DMat4::from_translation(DVec3::new(o.x.into(), o.y.into(), o.z.into()));
            for c in d.channels() {
                let v = f64::from(frame[c]);
                m *= match c.channel_type() {
                    ChannelType::PositionX => DMat4::from_translation(DVec3::X * v),
                    ChannelType::PositionY => DMat4::from_translation(DVec3::Y * v),
                    ChannelType::PositionZ => DMat4::from_translation(DVec3::Z * v),
                    ChannelType::RotationX => DMat4::from_rotation_x(v.to_radians()),
                    ChannelType::RotationY => DMat4::from_rotation_y(v.to_radians()),
                    ChannelType::RotationZ => DMat4::from_rotation_z(v.to_radians()),
                };
            }
            let m = match d.parent_index() {
                Some(p) => world[p] * m,
                None => m,
            };
            world.push(m);
        }
        out.push(world.iter().map(|m| m.w_axis.truncate()).collect());
    }
    (names, out)
}

/// Writes `anim` as BVH, parses it back, and checks every joint of every frame against our pose.
fn check_round_trip(anim: &Animation, rig: &PoseRig, path: &Path) -> f64 {
    write_bvh_file(anim, rig, path).unwrap();
    let bytes = std::fs::read(path).unwrap();
    let bvh = Bvh::from_bytes(&bytes[..]).unwrap();
    assert_eq!(bvh.frames().len() as u64, anim.frame_count());
    let ft = bvh.frame_time().as_secs_f64();
    assert!((ft - 1.0 / anim.fps()).abs() < 1e-8, "frame time {ft}");
    let (names, frames) = bvh_positions(&bvh);
    let s = rig.skeleton();
    assert_eq!(names.len(), s.len());
    let index: Vec<usize> = names.iter().map(|n| s.index_of(n).unwrap()).collect();
    // Offsets are the Annex 5 bones; the root's is 0 (its channels hold its position).
    for j in bvh.joints() {
        let d = j.data();
        let k = s.index_of(&name_of(d)).unwrap();
        let want = match s.joints()[k].parent {
            Some(p) => s.joints()[k].centre - s.joints()[p].centre,
            None => glam::Vec3::ZERO,
        };
        let o = d.offset();
        assert!(glam::Vec3::new(o.x, o.y, o.z).distance(want) < 1e-6);
        assert_eq!(d.parent_index().map(|p| index[p]), s.joints()[k].parent);
    }
    let mut worst = 0f64;
    let mut pose = rig.new_pose();
    for (i, f) in frames.iter().enumerate() {
        rig.pose_into(&anim.frame(i as u64).baps, &mut pose);
        for (b, &k) in index.iter().enumerate() {
            let ours = pose.positions[k].as_dvec3();
            let d = f[b].distance(ours);
            worst = worst.max(d);
            assert!(
                d < 1e-4,
                "frame {i} {}: bvh {} ours {ours} ({d} m)",
                names[b],
                f[b]
            );
        }
    }
    worst
}

#[test]
fn hi_bap_round_trips_through_bvh_anim_within_0_1_mm() {
    let dir = tempfile::tempdir().unwrap();
    let anim = common::load("hi.bap").animation;
    assert_eq!(anim.frame_count(), 49);
    for signs in [SignPreset::Visage, SignPreset::Greta] {
        let rig = PoseRig::full(PoseOptions::default().with_signs(signs));
        let worst = check_round_trip(&anim, &rig, &dir.path().join("hi.bvh"));
        eprintln!("hi.bap, {signs}: largest BVH FK difference {:.3e} m", worst);
    }
}

#[test]
fn other_samples_and_reduced_skeletons_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    // clap.bap: fingers; greta_cpp_walk.0.bap: root translation, the whole spine; show.bap: a
    // shoulder twist of a quarter turn (gimbal lock of an Euler decomposition).
    for name in ["clap.bap", "greta_cpp_walk.0.bap", "show.bap", "bye.bap"] {
        let anim = common::load(name).animation;
        let rig = PoseRig::full(PoseOptions::default());
        check_round_trip(&anim, &rig, &dir.path().join("x.bvh"));
    }
    // Folded LOA 1/2 rotations are written as decomposed Euler angles.
    let anim = common::load("greta_cpp_walk.0.bap").animation;
    for loa in [1, 2] {
        let rig = PoseRig::new(Skeleton::loa(loa).unwrap(), PoseOptions::default());
        check_round_trip(&anim, &rig, &dir.path().join("x.bvh"));
    }
}

#[test]
fn cli_convert_writes_bvh_from_bap_and_fba() {
    let dir = tempfile::tempdir().unwrap();
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_fbaview"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    let hi = common::sample("hi.bap");
    let hi = hi.to_str().unwrap();
    let out = dir.path().join("hi.bvh");
    let out_s = out.to_str().unwrap();
    assert_eq!(run(&["convert", hi, "-o", out_s]).0, Some(0));
    let visage = std::fs::read(&out).unwrap();
    let bvh = Bvh::from_bytes(&visage[..]).unwrap();
    assert_eq!(bvh.frames().len(), 49);
    assert_eq!(bvh.joints().count(), 87);
    assert_eq!(
        run(&[
            "convert",
            hi,
            "-o",
            out_s,
            "--convention",
            "mpeg4",
            "--bap-signs",
            "greta"
        ])
        .0,
        Some(0)
    );
    let greta = std::fs::read(&out).unwrap();
    assert_ne!(visage, greta);
    // The library writes the same bytes.
    let anim = common::load("hi.bap").animation;
    let lib = dir.path().join("lib.bvh");
    let rig = PoseRig::full(PoseOptions::default().with_signs(SignPreset::Greta));
    write_bvh_file(&anim, &rig, &lib).unwrap();
    assert_eq!(std::fs::read(&lib).unwrap(), greta);
    // Through an .fba stream.
    let fba = dir.path().join("hi.fba");
    let fba_s = fba.to_str().unwrap();
    assert_eq!(run(&["convert", hi, "-o", fba_s]).0, Some(0));
    assert_eq!(run(&["convert", fba_s, "-o", out_s]).0, Some(0));
    let decoded = fbaview::load::load_file(&fba).unwrap().animation;
    check_round_trip(
        &decoded,
        &PoseRig::full(PoseOptions::default()),
        &dir.path().join("fba.bvh"),
    );
    // Bad input: exit 2, and nothing written.
    let face = common::sample("xface_test.fap");
    let none = dir.path().join("none.bvh");
    let (code, err) = run(&[
        "convert",
        face.to_str().unwrap(),
        "-o",
        none.to_str().unwrap(),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("no body track"), "{err}");
    assert!(!none.exists());
    let bap = dir.path().join("x.bap");
    let (code, err) = run(&[
        "convert",
        hi,
        "-o",
        bap.to_str().unwrap(),
        "--bap-signs",
        "greta",
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(
        run(&["convert", hi, "-o", out_s, "--bap-signs", "mpeg"]).0,
        Some(2)
    );
}
