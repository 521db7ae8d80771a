//! The reduced level of detail of the default avatar (`render::lod`), as the viewer draws it
//! while a whole-figure view moves: a quarter of the triangles, and the picture the same but
//! for a few pixels along the silhouette.

use crate::common;

use fbaview::body::PoseOptions;
use fbaview::character::Character;
use fbaview::render::{Camera, FrameInput, Gpu, OffscreenRenderer};
use fbaview::stage::{self, CameraPreset, Overlays, StageFrame};
use fbaview::ui::MAX_REDUCTION_PX;

/// The viewer's 3D view at 1280×720 with the inspector open.
const W: u32 = 880;
const H: u32 = 567;

struct Shots {
    /// The meshes uploaded without a reduction.
    plain: image::RgbaImage,
    /// Uploaded with one (vertices renumbered), drawn full.
    full: image::RgbaImage,
    reduced: image::RgbaImage,
    /// The reduced body's deviation at the nearest part of the figure (pixels).
    error_px: f32,
    /// Triangles drawn, full and reduced.
    triangles: (usize, usize),
}

fn shots(r: &mut OffscreenRenderer, file: &str, preset: CameraPreset) -> Shots {
    let c = Character::default_avatar(PoseOptions::default()).unwrap();
    let anim = common::load(file).animation;
    let mut posed = c.new_posed();
    c.pose_into(&anim.frame(anim.frame_count() / 2), &mut posed);
    let data = stage::mesh_data(&c.avatar);
    let ids: Vec<_> = data
        .iter()
        .map(|m| r.upload_mesh_with_reduction(m).unwrap())
        .collect();
    let plain_ids: Vec<_> = data.iter().map(|m| r.upload_mesh(m).unwrap()).collect();
    let mut frame = StageFrame::default();
    frame.update(&c, &posed, Overlays::default());
    let (lo, hi) = c.avatar.bounds();
    let (pl, ph) = stage::joint_bounds(&posed, stage::flesh(&c.avatar));
    let camera: Camera = stage::camera(preset, &c, &posed, (lo.min(pl), hi.max(ph)), r.aspect());
    let px_per_m = stage::nearest_pixels_per_metre(&camera, &posed, stage::flesh(&c.avatar), H);
    let body = ids[0];
    let error_px = r.reduction_error(body).expect("the body has a reduction") * px_per_m;
    let mut render = |ids: &[fbaview::render::MeshId], reduced: bool| {
        let instances: Vec<_> = frame
            .instances(ids)
            .into_iter()
            .map(|i| i.reduced(reduced))
            .collect();
        r.render(&FrameInput {
            camera,
            meshes: &instances,
            joint_matrices: &frame.palette,
            grid: false,
            ..FrameInput::default()
        })
        .unwrap()
    };
    let full_tris: usize = data[0].primitives.iter().map(|p| p.indices.len() / 3).sum();
    let reduced_tris = fbaview::render::lod::reduce(&data[0])
        .unwrap()
        .triangle_count();
    Shots {
        plain: render(&plain_ids, false),
        full: render(&ids, false),
        reduced: render(&ids, true),
        error_px,
        triangles: (full_tris, reduced_tris),
    }
}

/// Pixels whose colour differs by more than `tol` in a channel, and pixels of the figure.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage, tol: u8) -> (usize, usize) {
    let background = a.get_pixel(0, 0).0;
    let mut diff = 0;
    let mut figure = 0;
    for (p, q) in a.pixels().zip(b.pixels()) {
        if p.0 != background || q.0 != background {
            figure += 1;
        }
        if p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > tol) {
            diff += 1;
        }
    }
    (diff, figure)
}

fn save(name: &str, img: &image::RgbaImage) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("lod");
    std::fs::create_dir_all(&dir).unwrap();
    img.save(dir.join(name)).unwrap();
}

#[test]
fn the_reduced_avatar_looks_the_same_from_the_whole_figure_view() {
    let gpu = Gpu::headless().expect("a GPU adapter (scripts/test installs lavapipe)");
    let mut r = OffscreenRenderer::with_samples(&gpu, W, H, 1).unwrap();
    let s = shots(&mut r, "hi.bap", CameraPreset::Front);
    save("front_full.png", &s.full);
    save("front_reduced.png", &s.reduced);
    let (full, reduced) = s.triangles;
    assert!(
        reduced * 10 <= full * 3,
        "{reduced} of {full} triangles kept"
    );
    // The viewer would draw it: its deviation is under half a pixel here.
    assert!(
        s.error_px <= MAX_REDUCTION_PX,
        "{:.2} px at the nearest joint",
        s.error_px
    );
    // Shading differs a little on the flat parts (normals are interpolated over bigger
    // triangles); what is visibly different is rare.
    let (diff, figure) = differing(&s.full, &s.reduced, 24);
    assert!(figure > 20_000, "the figure covers {figure} pixels");
    assert!(
        diff * 100 <= figure * 2,
        "{diff} of {figure} figure pixels differ by more than 24/255"
    );
}

#[test]
fn the_face_close_up_is_too_near_for_the_reduced_avatar() {
    let gpu = Gpu::headless().expect("a GPU adapter (scripts/test installs lavapipe)");
    let mut r = OffscreenRenderer::with_samples(&gpu, W, H, 1).unwrap();
    let s = shots(&mut r, "xface_anger.fap", CameraPreset::Face);
    // Uploading with a reduction renumbers the vertices and gathers the face's offsets by the
    // new numbers: drawn full, the picture is the one of the plain upload.
    assert!(
        s.plain.pixels().any(|p| p.0 != s.plain.get_pixel(0, 0).0),
        "the face is drawn"
    );
    assert!(
        s.full == s.plain,
        "renumbered mesh differs from the plain one"
    );
    assert!(
        s.error_px > MAX_REDUCTION_PX,
        "{:.2} px: the viewer would draw the reduced face close up",
        s.error_px
    );
    // And rightly so: up close the difference shows.
    let (diff, figure) = differing(&s.full, &s.reduced, 24);
    save("face_full.png", &s.full);
    save("face_reduced.png", &s.reduced);
    assert!(
        diff * 100 > figure * 2,
        "only {diff} of {figure} pixels differ"
    );
}

#[test]
fn the_scale_is_taken_at_the_nearest_joint_or_at_the_near_plane_without_joints() {
    let c = Character::default_avatar(PoseOptions::default()).unwrap();
    let mut posed = c.new_posed();
    c.pose_into(&fbaview::anim::Animation::default().frame(0), &mut posed);
    let camera = Camera::default();
    let tan = (camera.fov_y * 0.5).tan();
    let flesh = 0.1;
    let nearest = posed
        .pose
        .positions
        .iter()
        .map(|p| p.distance(camera.eye))
        .fold(f32::INFINITY, f32::min)
        - flesh;
    let with = stage::nearest_pixels_per_metre(&camera, &posed, flesh, H);
    let expected = H as f32 / (2.0 * nearest * tan);
    assert!(
        (with - expected).abs() <= 1e-4 * expected,
        "{with} vs {expected}"
    );
    // No joints: no idea where the surface is, so the finest scale (a reduced mesh is then
    // never fine enough).
    posed.pose.positions.clear();
    let without = stage::nearest_pixels_per_metre(&camera, &posed, flesh, H);
    assert_eq!(without, H as f32 / (2.0 * camera.near * tan));
    assert!(without > 10.0 * with);
}
