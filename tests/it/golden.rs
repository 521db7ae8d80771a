//! Golden images of the default avatar on lavapipe (320×240): neutral front and side, the six
//! expressions (FAP 2), four visemes (FAP 1), single-BAP poses, and one frame of each real
//! sample with motion, with and without overlays. `UPDATE_GOLDEN=1 cargo test --test it golden::`
//! rewrites them; look at every one you commit (`target/golden-out/` holds the latest renders).

use crate::common;

use common::golden;
use fbaview::anim::{Animation, Expression, Frame, Viseme};
use fbaview::body::PoseOptions;
use fbaview::character::Character;
use fbaview::render_job::{Renderer, View};
use fbaview::stage::{self, CameraPreset, Overlays};
use fbaview::standard::bap::bap_by_name;

const W: u32 = 320;
const H: u32 = 240;

struct Rig {
    c: Character,
    r: Renderer,
}

fn rig() -> Rig {
    let c = Character::default_avatar(PoseOptions::default()).expect("default avatar");
    let r = Renderer::new(&c, W, H).expect("a GPU adapter (scripts/test installs lavapipe)");
    Rig { c, r }
}

fn neutral() -> Frame {
    Animation::default().frame(0)
}

/// Renders a frame; the whole-figure cameras frame the rest mesh and the posed joints.
fn shot(
    rig: &mut Rig,
    frame: &Frame,
    camera: CameraPreset,
    overlays: Overlays,
) -> image::RgbaImage {
    let mut posed = rig.c.new_posed();
    rig.c.pose_into(frame, &mut posed);
    let (lo, hi) = rig.c.avatar.bounds();
    let (pl, ph) = stage::joint_bounds(&posed, stage::flesh(&rig.c.avatar));
    rig.r
        .render(
            &rig.c,
            &posed,
            View { camera, overlays },
            (lo.min(pl), hi.max(ph)),
        )
        .expect("render")
}

fn all_overlays() -> Overlays {
    Overlays {
        skeleton: true,
        joints: true,
        feature_points: true,
        grid: true,
        wireframe: false,
    }
}

fn grid() -> Overlays {
    Overlays {
        grid: true,
        ..Overlays::default()
    }
}

fn finish(failures: Vec<String>) {
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A golden's scene. The browser test (`tests/it/web.rs`) renders the same scenes in a page
/// and compares them with the same goldens.
pub(crate) struct Scene {
    /// The golden's name (`tests/golden/<name>.png`).
    pub name: String,
    /// The frame shown.
    pub frame: Frame,
    /// The real sample the frame comes from (read under its detected convention), and the
    /// frame's index in it.
    pub sample: Option<(&'static str, u64)>,
    pub camera: CameraPreset,
    pub overlays: Overlays,
}

fn scene(name: &str, frame: Frame, camera: CameraPreset, overlays: Overlays) -> Scene {
    Scene {
        name: name.to_string(),
        frame,
        sample: None,
        camera,
        overlays,
    }
}

/// The neutral figure from each camera (with the grid), once with every overlay, and the face
/// as a wireframe.
pub(crate) fn neutral_scenes() -> Vec<Scene> {
    let mut out: Vec<Scene> = [
        ("neutral_front", CameraPreset::Front),
        ("neutral_side", CameraPreset::Side),
        ("neutral_three_quarter", CameraPreset::ThreeQuarter),
        ("neutral_face", CameraPreset::Face),
    ]
    .into_iter()
    .map(|(name, cam)| scene(name, neutral(), cam, grid()))
    .collect();
    out.push(scene(
        "neutral_front_overlays",
        neutral(),
        CameraPreset::Front,
        all_overlays(),
    ));
    out.push(wireframe_scene());
    out
}

fn wireframe_scene() -> Scene {
    let wire = Overlays {
        wireframe: true,
        ..Overlays::default()
    };
    scene(
        "neutral_face_wireframe",
        neutral(),
        CameraPreset::Face,
        wire,
    )
}

fn check_all(r: &mut Rig, scenes: &[Scene]) {
    let mut fail = Vec::new();
    for s in scenes {
        if let Some((file, _)) = s.sample {
            // Each file read with its maker's convention (`crate::convention`), as `render` does.
            let loaded = common::load(file);
            r.c = r.c.reread(
                fbaview::convention::detect_files(std::slice::from_ref(&loaded), None),
                None,
            );
        }
        let img = shot(r, &s.frame, s.camera, s.overlays);
        fail.extend(golden::check(&s.name, &img).err());
    }
    finish(fail);
}

#[test]
fn neutral_front_and_side() {
    let scenes: Vec<Scene> = neutral_scenes()
        .into_iter()
        .filter(|s| !s.overlays.wireframe)
        .collect();
    check_all(&mut rig(), &scenes);
}

#[test]
fn wireframe_draws_edges_over_the_avatar_only() {
    let mut r = rig();
    let f = neutral();
    let wire = wireframe_scene();
    let plain = shot(&mut r, &f, wire.camera, Overlays::default());
    let lined = shot(&mut r, &f, wire.camera, wire.overlays);
    // The background is a flat colour (the top-left pixel is background in the face
    // close-up). Away from the avatar the wireframe adds nothing; a line on the silhouette may
    // cover the pixel beside it. On the skin the edges darken.
    let bg = *plain.get_pixel(0, 0);
    let (w, h) = plain.dimensions();
    let near_avatar = |x: u32, y: u32| {
        (x.saturating_sub(1)..(x + 2).min(w))
            .any(|i| (y.saturating_sub(1)..(y + 2).min(h)).any(|j| *plain.get_pixel(i, j) != bg))
    };
    let luma = |c: &image::Rgba<u8>| u32::from(c[0]) + u32::from(c[1]) + u32::from(c[2]);
    let (mut skin, mut darker, mut bg_changed) = (0u32, 0u32, 0u32);
    for (x, y, p) in plain.enumerate_pixels() {
        let q = lined.get_pixel(x, y);
        if *p == bg {
            bg_changed += u32::from(p != q && !near_avatar(x, y));
        } else {
            skin += 1;
            darker += u32::from(luma(q) + 6 < luma(p));
        }
    }
    assert!(skin > 10_000, "the face fills the close-up ({skin} px)");
    assert_eq!(bg_changed, 0, "edges drawn outside the avatar");
    assert!(
        darker * 4 > skin,
        "{darker} of {skin} avatar pixels darkened by the edges"
    );
    finish(
        golden::check(&wire.name, &lined)
            .err()
            .into_iter()
            .collect(),
    );
}

/// The six expressions (FAP 2 at 63/63) and four visemes (FAP 1, blend 63), face close-ups.
pub(crate) fn preset_scenes() -> Vec<Scene> {
    let mut out = Vec::new();
    for (n, name) in ["joy", "sadness", "anger", "fear", "disgust", "surprise"]
        .iter()
        .enumerate()
    {
        let mut f = neutral();
        f.expression = Expression {
            select1: n as u8 + 1,
            intensity1: 63,
            ..Expression::default()
        };
        let name = format!("expression_{name}");
        out.push(scene(&name, f, CameraPreset::Face, Overlays::default()));
    }
    for (n, name) in [(1u8, "pp"), (2, "ff"), (10, "aa"), (14, "ou")] {
        let mut f = neutral();
        f.viseme = Viseme {
            select1: n,
            select2: 0,
            blend: 63,
            def: false,
        };
        let name = format!("viseme_{name}");
        out.push(scene(&name, f, CameraPreset::Face, Overlays::default()));
    }
    out
}

#[test]
fn expressions_and_visemes() {
    check_all(&mut rig(), &preset_scenes());
}

fn with_baps(values: &[(&str, f32)]) -> Frame {
    let mut f = neutral();
    for (name, v) in values {
        let b = bap_by_name(name).unwrap_or_else(|| panic!("BAP {name}"));
        f.baps[usize::from(b.number) - 1] = *v;
    }
    f
}

/// Single-BAP poses (and the right hand's fingers curled), with the grid.
pub(crate) fn bap_scenes() -> Vec<Scene> {
    let curl: Vec<(String, f32)> = ["index", "middle", "ring", "pinky"]
        .iter()
        .flat_map(|fng| (1..=3).map(move |k| (format!("r_{fng}{k}_flexion"), 120_000.0)))
        .collect();
    let curl: Vec<(&str, f32)> = curl.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let poses: Vec<(&str, Frame, CameraPreset)> = vec![
        (
            "bap_r_shoulder_abduct_90",
            with_baps(&[("r_shoulder_abduct", -157_080.0)]),
            CameraPreset::Front,
        ),
        (
            "bap_l_elbow_flexion_90",
            with_baps(&[("l_elbow_flexion", 157_080.0)]),
            CameraPreset::Side,
        ),
        (
            "bap_r_knee_flexion_60",
            with_baps(&[("r_knee_flexion", -104_720.0)]),
            CameraPreset::Side,
        ),
        (
            "bap_skullbase_tilt_20",
            with_baps(&[("skullbase_tilt", 34_907.0)]),
            CameraPreset::Side,
        ),
        (
            "bap_vl1_torsion_30",
            with_baps(&[("vl1_torsion", 52_360.0)]),
            CameraPreset::Front,
        ),
        (
            "bap_r_fingers_curled",
            with_baps(&curl),
            CameraPreset::ThreeQuarter,
        ),
    ];
    poses
        .into_iter()
        .map(|(name, f, cam)| scene(name, f, cam, grid()))
        .collect()
}

#[test]
fn single_bap_poses() {
    check_all(&mut rig(), &bap_scenes());
}

/// The frame of a sample with the most motion (largest sum of absolute values), a fixed choice.
fn busiest(anim: &Animation) -> u64 {
    (0..anim.frame_count())
        .max_by(|&a, &b| {
            let m = |i| {
                let f = anim.frame(i);
                f.faps
                    .iter()
                    .chain(f.baps.iter())
                    .map(|v| v.abs() as f64)
                    .sum::<f64>()
            };
            m(a).total_cmp(&m(b))
        })
        .unwrap_or(0)
}

/// The busiest frame of each real sample with motion, with and without overlays.
pub(crate) fn sample_scenes() -> Vec<Scene> {
    let mut out = Vec::new();
    for (file, camera) in [
        ("xface_anger.fap", CameraPreset::Face),
        ("greta_cpp_bari21_1.fap", CameraPreset::Face),
        ("clap.bap", CameraPreset::Front),
        ("hi.bap", CameraPreset::ThreeQuarter),
    ] {
        let anim = common::load(file).animation;
        let i = busiest(&anim);
        let stem = file.trim_end_matches(".fap").trim_end_matches(".bap");
        for (suffix, overlays) in [("", Overlays::default()), ("_overlays", all_overlays())] {
            out.push(Scene {
                name: format!("sample_{stem}{suffix}"),
                frame: anim.frame(i),
                sample: Some((file, i)),
                camera,
                overlays,
            });
        }
    }
    out
}

#[test]
fn one_frame_of_each_real_sample() {
    check_all(&mut rig(), &sample_scenes());
}

/// The painted brows follow FAPs 31 and 32 (raise_l_i_eyebrow, raise_r_i_eyebrow): around each
/// inner brow point (FP 4.1, 4.2) the brow's dark pixels rise in the render, and as many stay
/// dark (the paint moves with the skin, it is not left behind on the forehead).
#[test]
fn painted_brows_rise_with_the_inner_brow_faps() {
    let mut r = Rig {
        c: Character::default_avatar(PoseOptions::default()).expect("default avatar"),
        r: Renderer::new(
            &Character::default_avatar(PoseOptions::default()).expect("default avatar"),
            480,
            480,
        )
        .expect("a GPU adapter (scripts/test installs lavapipe)"),
    };
    let neutral_frame = neutral();
    let mut raised = neutral();
    raised.faps[30] = 200.0;
    raised.faps[31] = 200.0;
    let posed = {
        let mut p = r.c.new_posed();
        r.c.pose_into(&neutral_frame, &mut p);
        p
    };
    let camera = stage::camera(CameraPreset::Face, &r.c, &posed, r.c.avatar.bounds(), 1.0);
    let fps = r.c.feature_point_positions(&posed);
    let at = |label: &str| {
        let p = fps.iter().find(|(l, _)| l == label).expect(label).1;
        camera.project(p, 480, 480).expect("in front of the camera")
    };
    let a = shot(
        &mut r,
        &neutral_frame,
        CameraPreset::Face,
        Overlays::default(),
    );
    let b = shot(&mut r, &raised, CameraPreset::Face, Overlays::default());
    for label in ["4.1", "4.2"] {
        let centre = at(label);
        // Dark (brow-coloured) pixels in a window around the point, above the eye: darker
        // than half the window's bright skin; their count and mean row.
        let dark = |img: &image::RgbaImage| {
            let luma = |x: i32, y: i32| {
                let p = img.get_pixel(x as u32, y as u32).0;
                0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32
            };
            let window: Vec<(i32, i32)> = ((centre.y as i32 - 30)..(centre.y as i32 + 12))
                .flat_map(|y| ((centre.x as i32 - 14)..(centre.x as i32 + 14)).map(move |x| (x, y)))
                .collect();
            let mut all: Vec<f32> = window.iter().map(|&(x, y)| luma(x, y)).collect();
            all.sort_by(f32::total_cmp);
            let skin = all[all.len() * 9 / 10];
            let (mut n, mut rows) = (0u32, 0.0f32);
            for &(x, y) in &window {
                if luma(x, y) < 0.5 * skin {
                    n += 1;
                    rows += y as f32;
                }
            }
            (n, rows / n.max(1) as f32)
        };
        let (n0, y0) = dark(&a);
        let (n1, y1) = dark(&b);
        eprintln!("FP {label}: {n0} dark pixels at row {y0:.1}, raised {n1} at row {y1:.1}");
        assert!(
            n0 > 40,
            "FP {label}: no brow around the point ({n0} dark pixels)"
        );
        assert!(
            n1 as f32 > 0.6 * n0 as f32,
            "FP {label}: the brow fades when raised ({n0} -> {n1})"
        );
        assert!(
            y0 - y1 > 2.0,
            "FP {label}: the brow's pixels do not rise ({y0:.1} -> {y1:.1})"
        );
    }
}
