//! The body: skeleton, BAP → joint rotation, forward kinematics, reduced skeletons
//! (`docs/BODY-AND-FACE.md` §1, §2.2–2.5, §6).
//!
//! Expected positions are computed here by hand from the Annex 5 centres
//! (`standard::joints`), with the rotation written out for the one joint that moves, never by
//! calling the forward kinematics under test.

use crate::common;

use std::process::Command;

use fbaview::anim::Animation;
use fbaview::body::{PoseOptions, PoseRig, SignPreset, Skeleton};
use fbaview::standard::NUM_BAPS;
use fbaview::standard::bap::bap_by_name;
use fbaview::standard::joints::joint;
use glam::{Quat, Vec3};
use proptest::prelude::*;

const PRESETS: [SignPreset; 2] = [SignPreset::Visage, SignPreset::Greta];
/// 157080 × 1e-5 rad, as a file would say "a quarter turn".
const QUARTER: f32 = 157_080.0;
/// The angle that value means (1.5708 rad, 3.7e-6 rad over π/2).
const HALF_PI: f32 = QUARTER * 1e-5;

fn centre(name: &str) -> Vec3 {
    Vec3::from_array(joint(name).unwrap().annex5_centre.unwrap())
}

fn rig(signs: SignPreset) -> PoseRig {
    PoseRig::full(PoseOptions::default().with_signs(signs))
}

fn frame(values: &[(&str, f32)]) -> [f32; NUM_BAPS] {
    let mut baps = [0.0; NUM_BAPS];
    for &(name, v) in values {
        baps[usize::from(bap_by_name(name).unwrap().number) - 1] = v;
    }
    baps
}

/// Positions by name.
fn posed(rig: &PoseRig, baps: &[f32; NUM_BAPS]) -> impl Fn(&str) -> Vec3 + use<> {
    let p = rig.pose(baps);
    let names: Vec<&str> = rig.skeleton().joints().iter().map(|j| j.name).collect();
    move |n: &str| p.positions[names.iter().position(|m| *m == n).unwrap()]
}

fn close(a: Vec3, b: Vec3, tol: f32, what: &str) {
    assert!(
        a.distance(b) <= tol,
        "{what}: {a} vs {b} (off by {} m)",
        a.distance(b)
    );
}

// Rotations about one body axis by θ, written out: each returns v rotated about the axis
// through the origin (right-hand rule, column vectors).
fn rot_x(v: Vec3, t: f32) -> Vec3 {
    let (s, c) = t.sin_cos();
    Vec3::new(v.x, v.y * c - v.z * s, v.y * s + v.z * c)
}
fn rot_y(v: Vec3, t: f32) -> Vec3 {
    let (s, c) = t.sin_cos();
    Vec3::new(v.x * c + v.z * s, v.y, -v.x * s + v.z * c)
}
fn rot_z(v: Vec3, t: f32) -> Vec3 {
    let (s, c) = t.sin_cos();
    Vec3::new(v.x * c - v.y * s, v.x * s + v.y * c, v.z)
}

/// `joint`'s expected position when `pivot` alone turns by `rot`.
fn about(pivot: &str, name: &str, rot: impl Fn(Vec3) -> Vec3) -> Vec3 {
    centre(pivot) + rot(centre(name) - centre(pivot))
}

#[test]
fn neutral_pose_is_annex5_exactly() {
    for signs in PRESETS {
        for s in [
            Skeleton::full(),
            Skeleton::loa(1).unwrap(),
            Skeleton::loa(2).unwrap(),
        ] {
            let rig = PoseRig::new(s, PoseOptions::default().with_signs(signs));
            let p = rig.new_pose();
            for (i, j) in rig.skeleton().joints().iter().enumerate() {
                assert_eq!(
                    p.positions[i].to_array(),
                    joint(j.name).unwrap().annex5_centre.unwrap()
                );
                assert_eq!(p.rotations[i], Quat::IDENTITY);
            }
        }
    }
    assert_eq!(Skeleton::full().len(), 87);
}

/// The LOA 1/2 parents (derived from the full tree and the `loa` column) equal the
/// "parent at LOA 2" / "parent at LOA 1" columns of the joint table of `docs/BODY-AND-FACE.md`
/// §1.2 (H-Anim's levels as HMI's `HanimBody` builds them), read from that file.
#[test]
fn loa_parents_match_the_spec_table() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/BODY-AND-FACE.md");
    let text = std::fs::read_to_string(&path).unwrap();
    let start = text.find("### 1.2 Joint table").unwrap();
    let end = text[start..].find("### 1.3").unwrap() + start;
    let (full, loa2, loa1) = (
        Skeleton::full(),
        Skeleton::loa(2).unwrap(),
        Skeleton::loa(1).unwrap(),
    );
    let parent =
        |s: &Skeleton, name: &str| s.index_of(name).map(|i| s.parent_name(i).unwrap_or("—"));
    let mut rows = 0;
    for line in text[start..end].lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | joint | parent (full) | at LOA 2 | at LOA 1 | segment | LOA | centre | BAPs |
        if cells.len() < 8 || cells[1] == "joint" || cells[1].starts_with("---") {
            continue;
        }
        let name = cells[1];
        if full.index_of(name).is_none() {
            // Face joints: no BAPs, no Annex 5 centre.
            assert!(joint(name).unwrap().annex5_centre.is_none(), "{name}");
            continue;
        }
        let want = |c: &str| {
            if c.is_empty() {
                None
            } else {
                Some(c.to_string())
            }
        };
        assert_eq!(
            parent(&full, name).map(String::from),
            want(cells[2]),
            "{name} full"
        );
        assert_eq!(
            parent(&loa2, name).map(String::from),
            want(cells[3]),
            "{name} LOA2"
        );
        assert_eq!(
            parent(&loa1, name).map(String::from),
            want(cells[4]),
            "{name} LOA1"
        );
        let level: u8 = cells[6].parse().unwrap();
        assert_eq!(joint(name).unwrap().loa, level, "{name}");
        rows += 1;
    }
    assert_eq!(rows, 87);
}

#[test]
fn r_shoulder_abduct_lifts_the_right_arm_horizontal_along_minus_x() {
    for signs in PRESETS {
        let at = posed(&rig(signs), &frame(&[("r_shoulder_abduct", -QUARTER)]));
        // +1 about +Z in both presets: θ = −π/2.
        let turn = |v| rot_z(v, -HALF_PI);
        for j in ["r_elbow", "r_wrist", "r_index3", "r_thumb3"] {
            close(at(j), about("r_shoulder", j, turn), 1e-5, j);
        }
        let (s, w) = (at("r_shoulder"), at("r_wrist"));
        close(s, centre("r_shoulder"), 0.0, "shoulder stays");
        assert!(
            (w.y - s.y).abs() < 1e-3,
            "{signs}: wrist at shoulder height: {w} vs {s}"
        );
        assert!(w.x < s.x - 0.55, "{signs}: wrist out along -X: {w}");
        close(at("l_wrist"), centre("l_wrist"), 0.0, "the left arm stays");
    }
}

#[test]
fn l_elbow_flexion_forward_under_visage_backward_under_greta() {
    let baps = frame(&[("l_elbow_flexion", QUARTER)]);
    for (signs, theta) in [(SignPreset::Visage, -HALF_PI), (SignPreset::Greta, HALF_PI)] {
        let at = posed(&rig(signs), &baps);
        let want = about("l_elbow", "l_wrist", |v| rot_x(v, theta));
        close(at("l_wrist"), want, 1e-5, "l_wrist");
        close(at("l_elbow"), centre("l_elbow"), 0.0, "elbow stays");
        let forearm = at("l_wrist") - at("l_elbow");
        let length = (centre("l_wrist") - centre("l_elbow")).length();
        if signs == SignPreset::Visage {
            assert!(forearm.z > 0.99 * length, "visage: forward, {forearm}");
        } else {
            assert!(forearm.z < -0.99 * length, "greta: backward, {forearm}");
        }
        assert!(forearm.y.abs() < 0.02, "horizontal: {forearm}");
    }
}

#[test]
fn r_knee_flexion_bends_the_knee() {
    // Annex 4: knee flexion −1500/+180, a natural bend is negative. Under visage (−X) a
    // negative value turns the shank backward: Rx(+θ).
    let baps = frame(&[("r_knee_flexion", -QUARTER)]);
    for (signs, theta) in [(SignPreset::Visage, HALF_PI), (SignPreset::Greta, -HALF_PI)] {
        let at = posed(&rig(signs), &baps);
        for j in ["r_ankle", "r_subtalar", "r_midtarsal", "r_metatarsal"] {
            close(at(j), about("r_knee", j, |v| rot_x(v, theta)), 1e-5, j);
        }
        let shank = at("r_ankle") - at("r_knee");
        if signs == SignPreset::Visage {
            assert!(shank.z < -0.43, "visage: the shank goes back, {shank}");
        } else {
            assert!(shank.z > 0.43, "greta: forward, {shank}");
        }
        close(at("l_ankle"), centre("l_ankle"), 0.0, "the left leg stays");
        close(at("r_knee"), centre("r_knee"), 0.0, "the knee stays");
    }
}

#[test]
fn skullbase_tilt_pitches_the_head() {
    // +20000 (0.2 rad): up under visage (−X), down under greta (+X) (§2.4).
    let baps = frame(&[("skullbase_tilt", 20_000.0)]);
    for (signs, up) in [(SignPreset::Visage, true), (SignPreset::Greta, false)] {
        let rig = rig(signs);
        let p = rig.pose(&baps);
        let i = rig.skeleton().index_of("skullbase").unwrap();
        assert_eq!(p.positions[i], centre("skullbase"));
        let gaze = p.rotations[i] * Vec3::Z;
        let t: f32 = 0.2;
        let want = Vec3::new(0.0, if up { t.sin() } else { -t.sin() }, t.cos());
        close(gaze, want, 1e-6, "gaze");
        // A point 10 cm in front of the skullbase moves with the head.
        let nose = centre("skullbase") + Vec3::new(0.0, 0.0, 0.1);
        let moved = p.matrices[i].transform_point3(nose);
        close(moved, centre("skullbase") + want * 0.1, 1e-6, "nose");
        // Everything else stays.
        for (k, j) in rig.skeleton().joints().iter().enumerate() {
            if k != i {
                assert_eq!(p.rotations[k], Quat::IDENTITY, "{}", j.name);
            }
        }
    }
}

#[test]
fn vl1_torsion_turns_the_upper_body_to_its_left() {
    // +1 about +Y in both presets; +π/2 turns +Z (forward) into +X (the figure's left).
    let baps = frame(&[("vl1_torsion", QUARTER)]);
    for signs in PRESETS {
        let at = posed(&rig(signs), &baps);
        for j in [
            "vt12",
            "vt1",
            "skullbase",
            "l_shoulder",
            "r_wrist",
            "l_thumb3",
        ] {
            close(at(j), about("vl1", j, |v| rot_y(v, HALF_PI)), 1e-5, j);
        }
        for j in ["vl1", "vl2", "HumanoidRoot", "l_hip", "r_metatarsal"] {
            close(at(j), centre(j), 0.0, j);
        }
        // The left shoulder, beside the spine, ends up behind it.
        assert!(at("l_shoulder").z < centre("vl1").z - 0.19);
    }
}

#[test]
fn finger_flexion_negative_curls_toward_the_palm() {
    // Annex 4 and clap.bap: negative = curl on both hands (visage hand signs: +1 left, −1 right
    // about +Z). The left palm faces −X, the right palm +X.
    let baps = frame(&[
        ("l_index1_flexion", -QUARTER),
        ("r_index1_flexion", -QUARTER),
    ]);
    let at = posed(&rig(SignPreset::Visage), &baps);
    for j in ["l_index2", "l_index3"] {
        close(at(j), about("l_index1", j, |v| rot_z(v, -HALF_PI)), 1e-5, j);
    }
    for j in ["r_index2", "r_index3"] {
        close(at(j), about("r_index1", j, |v| rot_z(v, HALF_PI)), 1e-5, j);
    }
    let l = at("l_index2") - at("l_index1");
    let r = at("r_index2") - at("r_index1");
    assert!(l.x < -0.045 && r.x > 0.045, "both toward the palm: {l} {r}");
    close(
        at("l_middle2"),
        centre("l_middle2"),
        0.0,
        "other fingers stay",
    );
    // Greta (+1 both): the same value curls the left finger in and the right one out.
    let at = posed(&rig(SignPreset::Greta), &baps);
    let r = at("r_index2") - at("r_index1");
    close(
        at("r_index2"),
        about("r_index1", "r_index2", |v| rot_z(v, -HALF_PI)),
        1e-5,
        "greta",
    );
    assert!(r.x < -0.045, "greta: right finger bends backward: {r}");
}

#[test]
fn root_translation_moves_every_joint() {
    for signs in PRESETS {
        for s in [Skeleton::full(), Skeleton::loa(1).unwrap()] {
            let rig = PoseRig::new(s, PoseOptions::default().with_signs(signs));
            for (bap, dir) in [
                ("HumanoidRoot_tr_vertical", Vec3::Y),
                ("HumanoidRoot_tr_lateral", Vec3::X),
                ("HumanoidRoot_tr_frontal", Vec3::Z),
            ] {
                let p = rig.pose(&frame(&[(bap, 1000.0)]));
                for (i, j) in rig.skeleton().joints().iter().enumerate() {
                    close(p.positions[i], centre(j.name) + dir, 1e-6, j.name);
                    assert_eq!(p.rotations[i], Quat::IDENTITY);
                }
            }
        }
    }
}

#[test]
fn root_rotation_turns_the_whole_body_about_the_root() {
    let at = posed(
        &rig(SignPreset::Visage),
        &frame(&[("HumanoidRoot_rt_body_turn", QUARTER)]),
    );
    for j in ["skullbase", "l_metatarsal", "r_pinky3", "sacroiliac"] {
        close(
            at(j),
            about("HumanoidRoot", j, |v| rot_y(v, HALF_PI)),
            1e-5,
            j,
        );
    }
}

fn bone_lengths_kept(rig: &PoseRig, baps: &[f32; NUM_BAPS]) -> Result<(), TestCaseError> {
    let p = rig.pose(baps);
    for (i, j) in rig.skeleton().joints().iter().enumerate() {
        prop_assert!((p.rotations[i].length() - 1.0).abs() < 1e-4);
        if let Some(k) = j.parent {
            let rest = j.centre.distance(rig.skeleton().joints()[k].centre);
            let now = p.positions[i].distance(p.positions[k]);
            prop_assert!((rest - now).abs() < 2e-5, "{}: {rest} -> {now}", j.name);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn bone_lengths_are_preserved(
        rot in prop::collection::vec(-314_159i32..=314_159, 186),
        tr in prop::collection::vec(-2000i32..=2000, 3),
        greta in any::<bool>(),
    ) {
        let mut baps = [0.0; NUM_BAPS];
        for (i, v) in rot.iter().enumerate() {
            baps[i] = *v as f32;
        }
        for (i, v) in tr.iter().enumerate() {
            baps[180 + i] = *v as f32;
        }
        let signs = if greta { SignPreset::Greta } else { SignPreset::Visage };
        for s in [Skeleton::full(), Skeleton::loa(2).unwrap(), Skeleton::loa(1).unwrap()] {
            bone_lengths_kept(&PoseRig::new(s, PoseOptions::default().with_signs(signs)), &baps)?;
        }
    }
}

fn body_frames(anim: &Animation) -> impl Iterator<Item = [f32; NUM_BAPS]> + '_ {
    (0..anim.frame_count()).map(|i| anim.frame(i).baps)
}

/// Head (skullbase) of the LOA 2 and LOA 1 skeletons against the full one over `frames`:
/// (frames, largest head displacement on the full skeleton, largest LOA 2 error, largest LOA 1
/// error, largest LOA 2 orientation error in radians).
fn head_errors(
    frames: impl Iterator<Item = [f32; NUM_BAPS]>,
    signs: SignPreset,
) -> (usize, f32, f32, f32, f32) {
    let opts = PoseOptions::default().with_signs(signs);
    let full = PoseRig::full(opts);
    let loa2 = PoseRig::new(Skeleton::loa(2).unwrap(), opts);
    let loa1 = PoseRig::new(Skeleton::loa(1).unwrap(), opts);
    let head = |r: &PoseRig| r.skeleton().index_of("skullbase").unwrap();
    let (hf, h2, h1) = (head(&full), head(&loa2), head(&loa1));
    let (mut pf, mut p2, mut p1) = (full.new_pose(), loa2.new_pose(), loa1.new_pose());
    let mut out = (0, 0f32, 0f32, 0f32, 0f32);
    for baps in frames {
        out.0 += 1;
        full.pose_into(&baps, &mut pf);
        loa2.pose_into(&baps, &mut p2);
        loa1.pose_into(&baps, &mut p1);
        out.1 = out.1.max(pf.positions[hf].distance(centre("skullbase")));
        out.2 = out.2.max(pf.positions[hf].distance(p2.positions[h2]));
        out.3 = out.3.max(pf.positions[hf].distance(p1.positions[h1]));
        // Folding is exact for orientations: the head turns exactly as on the full skeleton.
        let diff = pf.rotations[hf].inverse() * p2.rotations[h2];
        out.4 = out.4.max(2.0 * diff.xyz().length().min(1.0).asin());
    }
    out
}

fn report_head(what: &str, signs: SignPreset, e: (usize, f32, f32, f32, f32)) {
    eprintln!(
        "{what}, {signs}: {} frames; head moved up to {:.1} mm; LOA2 head error max {:.2} mm, \
         LOA1 {:.2} mm; LOA2 orientation error {:.1e} rad",
        e.0,
        e.1 * 1e3,
        e.2 * 1e3,
        e.3 * 1e3,
        e.4
    );
}

/// §2.5: a LOA 2 figure posed from a full-spine sample puts the head where the full skeleton
/// does, within 1 cm. `greta_cpp_walk.0.bap` (old 169-BAP set, remapped) masks all 72 vertebra
/// BAPs in every frame; its non-zero ones are vl1 and vt1 (both LOA 2 joints) and vc1 (tilt
/// 0.033 rad, folded into the skullbase), so the fold it exercises is small: 0.15 mm.
#[test]
fn loa2_head_follows_the_full_skeleton_on_a_full_spine_sample() {
    let walk = common::load("greta_cpp_walk.0.bap").animation;
    let set = walk.frame(0).bap_active;
    assert!((50..122).all(|i| set.get(i)), "all 72 vertebra BAPs masked");
    for signs in PRESETS {
        let e = head_errors(body_frames(&walk), signs);
        report_head("greta_cpp_walk.0.bap", signs, e);
        assert_eq!(e.0, 120);
        assert!(e.1 > 0.02, "the spine must move the head: {}", e.1);
        assert!(e.2 < 0.01, "{signs}: LOA2 head off by {} m", e.2);
        assert!(e.4 < 1e-4, "{signs}: orientation off by {} rad", e.4);
    }
}

/// How far §2.5's fold can be off where absent vertebrae bend a lot: folding moves each absent
/// vertebra's pivot to the next kept joint above it, so the head is off by about Σ θ × lever.
/// Pinned (both presets): `greta_java_Salutation_1.bap` (every cervical vertebra, Greta's own
/// neck) 1.6 mm; `bye.bap` (vc7 tilt up to 0.21 rad, folded into vc4 5.3 cm higher) 11.9 mm;
/// synthetic frames bending all 24 vertebrae by up to 0.03 rad each (a 96 mm head motion)
/// 11.5 mm. The last two exceed the 1 cm (on `bye.bap` no rigid LOA 2 skeleton can follow
/// a bend between vt1 and vc4 without moving the clavicles, which hang from vt1). Orientations
/// stay exact.
#[test]
fn loa2_head_error_where_absent_vertebrae_bend() {
    let synthetic: Vec<[f32; NUM_BAPS]> = (0..50)
        .map(|k| {
            let mut baps = [0.0; NUM_BAPS];
            let t = k as f32 / 49.0 * std::f32::consts::TAU;
            // BAPs 51-122: (roll, torsion, tilt) per vertebra, top-down.
            for (n, b) in baps.iter_mut().enumerate().take(122).skip(50) {
                let phase = n as f32 * 0.37;
                *b = match (n - 50) % 3 {
                    0 => 2000.0 * (t + phase).sin(),
                    1 => 2000.0 * (t * 2.0 + phase).cos(),
                    _ => 3000.0 * (0.5 + 0.5 * (t + phase).sin()),
                };
            }
            baps
        })
        .collect();
    for (what, want) in [
        ("greta_java_Salutation_1.bap", 0.0016),
        ("bye.bap", 0.0119),
        ("synthetic full spine", 0.0115),
    ] {
        for signs in PRESETS {
            let e = if what.ends_with(".bap") {
                head_errors(body_frames(&common::load(what).animation), signs)
            } else {
                head_errors(synthetic.iter().copied(), signs)
            };
            report_head(what, signs, e);
            assert!((e.2 - want).abs() < 5e-4, "{what} {signs}: {} m", e.2);
            assert!(e.4 < 1e-4, "{what} {signs}: orientation off by {} rad", e.4);
        }
    }
}

#[test]
fn every_bap_sample_poses_without_nan() {
    let mut files = 0;
    for path in common::all_samples() {
        if path.extension().is_none_or(|e| e != "bap") {
            continue;
        }
        files += 1;
        let anim = fbaview::load::load_file(&path).unwrap().animation;
        for signs in PRESETS {
            for s in [
                Skeleton::full(),
                Skeleton::loa(2).unwrap(),
                Skeleton::loa(1).unwrap(),
            ] {
                let rig = PoseRig::new(s, PoseOptions::default().with_signs(signs));
                let mut p = rig.new_pose();
                for (i, baps) in body_frames(&anim).enumerate() {
                    rig.pose_into(&baps, &mut p);
                    for (k, v) in p.positions.iter().enumerate() {
                        assert!(
                            v.is_finite()
                                && p.rotations[k].is_finite()
                                && p.matrices[k].is_finite(),
                            "{} frame {i}",
                            path.display()
                        );
                    }
                }
            }
        }
    }
    assert_eq!(files, 8);
}

/// Smallest wrist-to-wrist distance over `clap.bap` (with `edit` applied to each frame), the
/// frame where it happens, and the wrist positions there.
/// The smallest wrist distance of `clap.bap` (frame, wrists) under the standard table with
/// `signs`, composed as `R = Rz · Ry · Rx` (the order these numbers were first measured in and
/// that `docs/FORMATS.md`, "Composition order", argues against).
fn clap_wrists(signs: SignPreset, edit: impl Fn(&mut [f32; NUM_BAPS])) -> (f32, u64, Vec3, Vec3) {
    clap_wrists_in(PoseOptions::standard(signs, fbaview::body::ORDER_ZYX), edit)
}

fn clap_wrists_in(
    opts: PoseOptions,
    edit: impl Fn(&mut [f32; NUM_BAPS]),
) -> (f32, u64, Vec3, Vec3) {
    let anim = common::load("clap.bap").animation;
    let rig = PoseRig::full(opts);
    let (l, r) = (
        rig.skeleton().index_of("l_wrist").unwrap(),
        rig.skeleton().index_of("r_wrist").unwrap(),
    );
    let mut best = (f32::INFINITY, 0, Vec3::ZERO, Vec3::ZERO);
    let mut p = rig.new_pose();
    for (i, mut baps) in body_frames(&anim).enumerate() {
        edit(&mut baps);
        rig.pose_into(&baps, &mut p);
        let d = p.positions[l].distance(p.positions[r]);
        if d < best.0 {
            best = (d, i as u64, p.positions[l], p.positions[r]);
        }
    }
    best
}

fn neutral_wrists() -> f32 {
    centre("l_wrist").distance(centre("r_wrist"))
}

/// `clap.bap` under the standard table composed `Rz·Ry·Rx` (the order before the conventions;
/// the clap test under `vreng` is `conventions`), pinned so that a change shows.
#[test]
fn clap_numbers_under_both_presets() {
    let n = neutral_wrists();
    assert!((n - 0.3944).abs() < 1e-4);
    for (signs, want, frame) in [
        (SignPreset::Visage, 0.2793, 35),
        (SignPreset::Greta, 0.2573, 35),
    ] {
        let (d, at, l, r) = clap_wrists(signs, |_| {});
        eprintln!(
            "clap.bap, {signs}: min wrist distance {:.1} mm at frame {at} (l {l}, r {r}), neutral {:.1} mm, ratio {:.3}",
            d * 1e3,
            n * 1e3,
            d / n
        );
        assert!((d - want).abs() < 5e-4, "{signs}: {d}");
        assert_eq!(at, frame);
        // Both forearms swing toward the figure's left (visage) or right (greta).
        assert!(l.x > 0.25 && r.x > 0.05, "{signs}: {l} {r}");
    }
    // A left/right-mirrored elbow-twist sign (left negated) passes the threshold once, on the
    // way, and then crosses the forearms: during the clap (frame 49) the left wrist is right of
    // the midline and the right wrist left of it, 240 mm apart.
    let mirrored = |b: &mut [f32; NUM_BAPS]| b[39] = -b[39];
    let (d, at, _, _) = clap_wrists(SignPreset::Visage, mirrored);
    assert!((d - 0.0641).abs() < 5e-4 && at == 33, "{d} at {at}");
    let anim = common::load("clap.bap").animation;
    let mut b = anim.frame(49).baps;
    mirrored(&mut b);
    let zyx = PoseRig::full(PoseOptions::standard(
        SignPreset::Visage,
        fbaview::body::ORDER_ZYX,
    ));
    let at = posed(&zyx, &b);
    let (l, r) = (at("l_wrist"), at("r_wrist"));
    assert!(
        l.x < -0.1 && r.x > 0.1 && (l.distance(r) - 0.240).abs() < 2e-3,
        "{l} {r}"
    );
}

/// The composition order the `mpeg4` convention uses, `R = Rz · Rx · Ry` (twists about the
/// segment's own axis first): the elbow twist no longer swings the forearms sideways, and the
/// smallest wrist distance drops from 0.708 to 0.510 of the neutral one (frame 49).
#[test]
fn clap_under_twist_first_order() {
    let n = neutral_wrists();
    let (d, at, l, r) = clap_wrists_in(PoseOptions::default(), |_| {});
    eprintln!(
        "clap.bap, mpeg4 (Rz·Rx·Ry): {:.1} mm at frame {at} ({l}, {r}), ratio {:.3}",
        d * 1e3,
        d / n
    );
    assert!((d / n - 0.510).abs() < 2e-3, "{}", d / n);
    assert_eq!(at, 49);
    // In front of the chest, the left wrist on the left.
    assert!(l.z > 0.2 && r.z > 0.2 && l.x > r.x, "{l} {r}");
}

/// The sign evidence of `clap.bap` without its elbow twisting (BAPs 40/41, which only turn the
/// forearm about its own axis in VREng's player): shoulder flexion forward, elbow flexion forward
/// and the shoulder's internal rotation of the `visage` preset bring the wrists within 9 cm of
/// each other in front of the chest; under `greta` the same values put them together behind the
/// back, with the elbows bent backward.
#[test]
fn clap_signs_bring_the_hands_together_in_front() {
    let n = neutral_wrists();
    let no_elbow_twist = |b: &mut [f32; NUM_BAPS]| {
        b[39] = 0.0;
        b[40] = 0.0;
    };
    let (d, at, l, r) = clap_wrists(SignPreset::Visage, no_elbow_twist);
    eprintln!(
        "visage, no elbow twist: {:.1} mm at frame {at} ({l}, {r})",
        d * 1e3
    );
    assert!(d < n / 2.0 && d < 0.09, "{d}");
    assert!(
        l.z > 0.25 && r.z > 0.25 && l.y > 1.2 && r.y > 1.2,
        "in front, chest high: {l} {r}"
    );
    let (d, _, l, r) = clap_wrists(SignPreset::Greta, no_elbow_twist);
    eprintln!("greta, no elbow twist: {:.1} mm ({l}, {r})", d * 1e3);
    assert!(l.z < -0.3 && r.z < -0.3, "behind the back: {l} {r}");
}

#[test]
fn cli_pose_json_and_text() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_fbaview"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8(out.stdout).unwrap(),
            String::from_utf8(out.stderr).unwrap(),
        )
    };
    // No file: the neutral pose.
    let (code, out, _) = run(&["pose", "--json"]);
    assert_eq!(code, Some(0));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["frame"], 0);
    let joints = v["joints"].as_object().unwrap();
    assert_eq!(joints.len(), 87);
    assert_eq!(
        joints["l_elbow"]["p"],
        serde_json::json!([0.1982, 1.1622, -0.0557])
    );
    assert_eq!(
        joints["l_elbow"]["q"],
        serde_json::json!([0.0, 0.0, 0.0, 1.0])
    );
    // A file and a frame, LOA 1, greta.
    let hi = common::sample("hi.bap");
    let hi = hi.to_str().unwrap();
    let (code, out, _) = run(&[
        "pose",
        hi,
        "--frame",
        "20",
        "--loa",
        "1",
        "--convention",
        "mpeg4",
        "--bap-signs",
        "greta",
        "--json",
    ]);
    assert_eq!(code, Some(0));
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["frame"], 20);
    assert_eq!(v["joints"].as_object().unwrap().len(), 18);
    let anim = common::load("hi.bap").animation;
    let rig = PoseRig::new(
        Skeleton::loa(1).unwrap(),
        PoseOptions::default().with_signs(SignPreset::Greta),
    );
    let p = rig.pose(&anim.frame(20).baps);
    let i = rig.skeleton().index_of("r_wrist").unwrap();
    let got = common::json_vec3(&v["joints"]["r_wrist"]["p"]);
    close(got, p.positions[i], 1e-6, "r_wrist over the CLI");
    // Text table.
    let (code, out, _) = run(&["pose", hi, "--frame", "3", "--convention", "mpeg4"]);
    assert_eq!(code, Some(0));
    assert!(
        out.starts_with("frame 3: 87 joints (LOA 3), convention mpeg4, BAP signs visage"),
        "{out}"
    );
    let (_, out, _) = run(&["pose", hi, "--frame", "3"]);
    assert!(
        out.starts_with(
            "frame 3: 87 joints (LOA 3), convention vreng, its own BAP table, angle unit deg/555"
        ),
        "{out}"
    );
    // 87 joints under two header lines, then the avatar's feature points under their own header.
    let lines: Vec<&str> = out.lines().collect();
    let fp_header = lines
        .iter()
        .position(|l| l.starts_with("feature points of default avatar"))
        .expect("a feature point section");
    assert_eq!(fp_header, 89);
    assert!(lines[fp_header + 1..].iter().any(|l| l.starts_with("2.1 ")));
    // Bad input: exit 2.
    let (code, _, err) = run(&["pose", hi, "--frame", "49"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("past the end"), "{err}");
    let (code, _, _) = run(&["pose", "--loa", "4"]);
    assert_eq!(code, Some(2));
    let (code, _, _) = run(&["pose", "--bap-signs", "mpeg"]);
    assert_eq!(code, Some(2));
}
