//! The headless renderer on lavapipe (or whatever adapter `Gpu::headless` picks): geometry lands
//! where the camera maths says, skinning and offsets move it as linear-blend skinning says,
//! overlays, grid, MSAA and sRGB behave, errors are typed, and one golden image.
//!
//! The test mesh is a two-joint box "arm" built here: 2 m along +X, 0.4 m thick, joint 0 at the
//! origin, joint 1 (the elbow) at x = 1, weights blending from x = 0.75 to 1.25. Expected
//! coverage comes from skinning the mesh on the CPU with the same matrices, projecting it with
//! `Camera::project` and rasterising the triangles at pixel centres.
//!
//! Golden images live in `tests/golden/`; on a mismatch the rendered image and
//! `<name>.diff.png` are written to `target/golden-out/`. `UPDATE_GOLDEN=1` rewrites them.
//! Every image the tests render is also kept in `target/render-tests/` to look at.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fbaview::render::targets::Targets;
use fbaview::render::{
    Camera, FrameInput, Gpu, LineSegment, MeshData, MeshId, MeshInstance, OFFSCREEN_FORMAT,
    OffscreenRenderer, OverlayDepth, Point, Primitive, RenderError, SceneRenderer, Shading,
    Tolerance, ViewDirection, compare, linear_to_srgb, srgb, srgb_to_linear, write_diff,
};
use glam::{Mat4, Quat, Vec2, Vec3};
use image::RgbaImage;

// ---------------------------------------------------------------------------------------------
// Shared device and the test mesh

/// One device per test process (opening one costs 30–300 ms on lavapipe).
fn gpu() -> &'static Gpu {
    static GPU: OnceLock<Gpu> = OnceLock::new();
    GPU.get_or_init(|| {
        let gpu = Gpu::headless().unwrap_or_else(|e| panic!("no GPU adapter: {e}"));
        eprintln!("render tests on: {}", gpu.describe());
        gpu
    })
}

fn renderer(width: u32, height: u32) -> OffscreenRenderer {
    OffscreenRenderer::with_gpu(gpu(), width, height).expect("renderer")
}

const UPPER: [f32; 4] = [0.9, 0.35, 0.05, 1.0];
const FORE: [f32; 4] = [0.05, 0.55, 0.6, 1.0];
const HALF: f32 = 0.2;
const LENGTH: f32 = 2.0;
const SEGMENTS: usize = 8;

/// The arm: four sides with their own (flat) normals, two end caps, two primitives (upper arm
/// and forearm triangles, by centroid) over one vertex set.
fn arm(skinned: bool) -> MeshData {
    let mut m = MeshData::default();
    let mut upper = Vec::new();
    let mut fore = Vec::new();
    let sides = [Vec3::Y, Vec3::Z, Vec3::NEG_Y, Vec3::NEG_Z];
    for n in sides {
        // Two edges of this side in the y-z square, counter-clockwise seen from outside.
        let t = Vec3::X.cross(n); // along the side, perpendicular to X
        let (e0, e1) = (n * HALF - t * HALF, n * HALF + t * HALF);
        let base = m.positions.len() as u32;
        for i in 0..=SEGMENTS {
            let x = LENGTH * i as f32 / SEGMENTS as f32;
            for e in [e0, e1] {
                m.positions.push((e + Vec3::X * x).to_array());
                m.normals.push(n.to_array());
            }
        }
        for i in 0..SEGMENTS as u32 {
            let (a, b, c, d) = (
                base + 2 * i,
                base + 2 * i + 1,
                base + 2 * i + 2,
                base + 2 * i + 3,
            );
            let target = if (i as usize) < SEGMENTS / 2 {
                &mut upper
            } else {
                &mut fore
            };
            target.extend([a, b, c, b, d, c]);
        }
    }
    for (x, n) in [(0.0, Vec3::NEG_X), (LENGTH, Vec3::X)] {
        let base = m.positions.len() as u32;
        for (y, z) in [(-HALF, -HALF), (HALF, -HALF), (HALF, HALF), (-HALF, HALF)] {
            m.positions.push([x, y, z]);
            m.normals.push(n.to_array());
        }
        let quad = if x == 0.0 {
            [0, 2, 1, 0, 3, 2]
        } else {
            [0, 1, 2, 0, 2, 3]
        };
        let target = if x == 0.0 { &mut upper } else { &mut fore };
        target.extend(quad.map(|i| base + i));
    }
    if skinned {
        for p in &m.positions {
            let w1 = ((p[0] - 0.75) / 0.5).clamp(0.0, 1.0);
            m.joints.push([0, 1, 0, 0]);
            m.weights.push([1.0 - w1, w1, 0.0, 0.0]);
        }
    }
    m.primitives = vec![
        Primitive {
            indices: upper,
            base_color: UPPER,
            roughness: 0.6,
        },
        Primitive {
            indices: fore,
            base_color: FORE,
            roughness: 0.6,
        },
    ];
    m
}

/// Skinning matrices for the arm: joint 0 world `root`, joint 1 (bind at x = 1) rotated by
/// `elbow` about its centre.
fn palette(root: Mat4, elbow: Quat) -> [Mat4; 2] {
    let elbow_bind = Mat4::from_translation(Vec3::X);
    let elbow_world = root * elbow_bind * Mat4::from_quat(elbow);
    [root, elbow_world * elbow_bind.inverse()]
}

/// Linear-blend skinning on the CPU, exactly as `mesh.wgsl` does it.
fn skin_cpu(m: &MeshData, palette: &[Mat4], offsets: Option<&[[f32; 3]]>) -> Vec<Vec3> {
    (0..m.positions.len())
        .map(|i| {
            let p = Vec3::from(m.positions[i]) + offsets.map_or(Vec3::ZERO, |o| Vec3::from(o[i]));
            let Some((j, w)) = m.joints.get(i).zip(m.weights.get(i)) else {
                return p;
            };
            let total: f32 = w.iter().sum();
            let mut q = Vec3::ZERO;
            for k in 0..4 {
                if w[k] > 0.0 {
                    q += palette[usize::from(j[k])].transform_point3(p) * (w[k] / total);
                }
            }
            q
        })
        .collect()
}

/// A camera that sees the arm in every pose used here from the front-left and a little above.
fn arm_camera(aspect: f32) -> Camera {
    Camera::frame_box(
        Vec3::new(-0.4, -0.4, -0.4),
        Vec3::new(2.4, 1.5, 0.8),
        ViewDirection::ThreeQuarter,
        aspect,
    )
}

fn unlit_frame<'a>(
    camera: Camera,
    meshes: &'a [MeshInstance<'a>],
    palette: &'a [Mat4],
) -> FrameInput<'a> {
    FrameInput {
        camera,
        meshes,
        joint_matrices: palette,
        grid: false,
        shading: Shading::Unlit,
        ..Default::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Expected coverage

/// Which pixel centres the triangles `(a, b, c)` (world positions) cover, seen by `camera`.
fn raster_cpu(camera: &Camera, w: u32, h: u32, positions: &[Vec3], m: &MeshData) -> Vec<bool> {
    let px: Vec<Vec2> = positions
        .iter()
        .map(|&p| camera.project(p, w, h).expect("in front of the camera"))
        .collect();
    let mut mask = vec![false; (w * h) as usize];
    let edge = |a: Vec2, b: Vec2, p: Vec2| (b - a).perp_dot(p - a);
    for tri in m.primitives.iter().flat_map(|p| p.indices.chunks_exact(3)) {
        let [a, b, c] = [
            px[tri[0] as usize],
            px[tri[1] as usize],
            px[tri[2] as usize],
        ];
        let lo = a.min(b).min(c).floor().max(Vec2::ZERO);
        let hi = a.max(b).max(c).ceil().min(Vec2::new(w as f32, h as f32));
        for y in lo.y as u32..hi.y as u32 {
            for x in lo.x as u32..hi.x as u32 {
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let e = [edge(a, b, p), edge(b, c, p), edge(c, a, p)];
                if e.iter().all(|&v| v >= 0.0) || e.iter().all(|&v| v <= 0.0) {
                    mask[(y * w + x) as usize] = true;
                }
            }
        }
    }
    mask
}

/// Pixels that differ from `background` by more than a quarter of full scale in some channel.
fn covered(image: &RgbaImage, background: [u8; 3]) -> Vec<bool> {
    image
        .pixels()
        .map(|p| (0..3).any(|c| p[c].abs_diff(background[c]) > 64))
        .collect()
}

fn bbox(mask: &[bool], w: u32) -> Option<(u32, u32, u32, u32)> {
    let mut b: Option<(u32, u32, u32, u32)> = None;
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (x, y) = (i as u32 % w, i as u32 / w);
        b = Some(match b {
            None => (x, y, x, y),
            Some((x0, y0, x1, y1)) => (x0.min(x), y0.min(y), x1.max(x), y1.max(y)),
        });
    }
    b
}

/// Whether all of `p`'s 3×3 neighbourhood has the same expected coverage (away from edges).
fn settled(mask: &[bool], w: u32, h: u32, x: u32, y: u32) -> Option<bool> {
    let v = mask[(y * w + x) as usize];
    for dy in -1i32..=1 {
        for dx in -1i32..=1 {
            let (nx, ny) = (x as i32 + dx, y as i32 + dy);
            if nx < 0 || ny < 0 || nx >= w as i32 || ny >= h as i32 {
                continue;
            }
            if mask[(ny as u32 * w + nx as u32) as usize] != v {
                return None;
            }
        }
    }
    Some(v)
}

/// Pixels away from the expected edges whose rendered coverage disagrees with the expected one.
fn coverage_errors(expected: &[bool], actual: &[bool], w: u32, h: u32) -> usize {
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            settled(expected, w, h, x, y).is_some_and(|e| e != actual[(y * w + x) as usize])
        })
        .count()
}

/// Renders the arm unlit and checks its silhouette against the CPU projection.
fn assert_silhouette(
    r: &mut OffscreenRenderer,
    mesh: MeshId,
    m: &MeshData,
    pal: &[Mat4],
    offsets: Option<&[[f32; 3]]>,
    what: &str,
) -> RgbaImage {
    let (w, h) = r.size();
    let camera = arm_camera(r.aspect());
    let instance = [MeshInstance {
        mesh,
        offsets,
        reduced: false,
    }];
    let image = r
        .render(&unlit_frame(camera, &instance, pal))
        .expect("render");
    let bg = background_srgb();
    let actual = covered(&image, bg);
    let expected = raster_cpu(&camera, w, h, &skin_cpu(m, pal, offsets), m);
    let errors = coverage_errors(&expected, &actual, w, h);
    save_for_inspection(what, &image);
    assert_eq!(
        errors, 0,
        "{what}: {errors} pixels away from edges disagree with the projection"
    );
    let (eb, ab) = (
        bbox(&expected, w).expect("visible"),
        bbox(&actual, w).expect("visible"),
    );
    let close = |e: u32, a: u32| e.abs_diff(a) <= 1;
    assert!(
        close(eb.0, ab.0) && close(eb.1, ab.1) && close(eb.2, ab.2) && close(eb.3, ab.3),
        "{what}: bbox {ab:?}, projection {eb:?}"
    );
    image
}

fn background_srgb() -> [u8; 3] {
    FrameInput::default().background.map(linear_to_srgb)
}

fn px(image: &RgbaImage, p: Vec2) -> [u8; 3] {
    let q = image.get_pixel(p.x as u32, p.y as u32);
    [q[0], q[1], q[2]]
}

fn near(a: [u8; 3], b: [u8; 3], tol: u8) -> bool {
    (0..3).all(|c| a[c].abs_diff(b[c]) <= tol)
}

/// Every image a test renders is kept in `target/render-tests/` to look at.
fn save_for_inspection(name: &str, image: &RgbaImage) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/render-tests");
    let _ = std::fs::create_dir_all(&dir);
    let _ = image.save(dir.join(format!("{name}.png")));
}

/// Where a failing golden test leaves the rendered image and its diff.
fn out_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden-out")
}

// ---------------------------------------------------------------------------------------------
// Geometry

#[test]
fn adapter_is_reported() {
    let gpu = gpu();
    assert!(!gpu.adapter_name().is_empty());
    assert!(gpu.describe().contains(gpu.adapter_name()));
}

#[test]
fn bind_pose_silhouette_matches_the_projection() {
    let mut r = renderer(160, 120);
    let m = arm(true);
    let mesh = r.upload_mesh(&m).expect("upload");
    let pal = palette(Mat4::IDENTITY, Quat::IDENTITY);
    let image = assert_silhouette(&mut r, mesh, &m, &pal, None, "bind_pose");
    // The two primitives keep their colours: the projected middle of each half.
    let camera = arm_camera(r.aspect());
    let upper = camera
        .project(Vec3::new(0.4, 0.0, HALF), 160, 120)
        .expect("visible");
    let fore = camera
        .project(Vec3::new(1.6, 0.0, HALF), 160, 120)
        .expect("visible");
    assert!(near(
        px(&image, upper),
        UPPER.map(linear_to_srgb)[..3].try_into().expect("3"),
        1
    ));
    assert!(near(
        px(&image, fore),
        FORE.map(linear_to_srgb)[..3].try_into().expect("3"),
        1
    ));
}

#[test]
fn rotating_the_elbow_moves_the_forearm_where_the_maths_says() {
    let mut r = renderer(160, 120);
    let m = arm(true);
    let mesh = r.upload_mesh(&m).expect("upload");
    let pal = palette(Mat4::IDENTITY, Quat::from_rotation_z(90f32.to_radians()));
    let image = assert_silhouette(&mut r, mesh, &m, &pal, None, "elbow_90");
    let camera = arm_camera(r.aspect());
    // The forearm now points up from the elbow: its middle is at (1, 0.5, 0), and where it
    // was in the bind pose is background.
    let now = camera
        .project(Vec3::new(1.0, 0.6, HALF), 160, 120)
        .expect("visible");
    let before = camera
        .project(Vec3::new(1.7, 0.0, 0.0), 160, 120)
        .expect("visible");
    assert!(near(
        px(&image, now),
        FORE.map(linear_to_srgb)[..3].try_into().expect("3"),
        1
    ));
    assert!(near(px(&image, before), background_srgb(), 1));
}

#[test]
fn offsets_are_added_in_bind_space_before_skinning() {
    let mut r = renderer(160, 120);
    let m = arm(true);
    let mesh = r.upload_mesh(&m).expect("upload");
    // Forearm vertices pushed 0.3 m along bind-space +X; with the elbow bent 90° that is world +Y.
    let offsets: Vec<[f32; 3]> = m
        .positions
        .iter()
        .map(|p| {
            if p[0] > 1.0 {
                [0.3, 0.0, 0.0]
            } else {
                [0.0; 3]
            }
        })
        .collect();
    let pal = palette(Mat4::IDENTITY, Quat::from_rotation_z(90f32.to_radians()));
    assert_silhouette(&mut r, mesh, &m, &pal, Some(&offsets), "offsets");

    // Offsets applied after skinning would be a different picture.
    let (w, h) = r.size();
    let camera = arm_camera(r.aspect());
    let after: Vec<Vec3> = skin_cpu(&m, &pal, None)
        .iter()
        .zip(&offsets)
        .map(|(p, o)| *p + Vec3::from(*o))
        .collect();
    let wrong = raster_cpu(&camera, w, h, &after, &m);
    let instance = [MeshInstance::with_offsets(mesh, &offsets)];
    let image = r
        .render(&unlit_frame(camera, &instance, &pal))
        .expect("render");
    assert!(coverage_errors(&wrong, &covered(&image, background_srgb()), w, h) > 50);

    // A later frame without offsets is the undeformed mesh again.
    assert_silhouette(&mut r, mesh, &m, &pal, None, "offsets_cleared");
}

#[test]
fn rigid_mesh_needs_no_palette_at_an_odd_width() {
    // 150 px: rows of 600 bytes, padded to 768 in the read-back buffer.
    let mut r = renderer(150, 100);
    let m = arm(false);
    let mesh = r.upload_mesh(&m).expect("upload");
    assert_silhouette(&mut r, mesh, &m, &[], None, "rigid");
}

#[test]
fn whole_palette_moves_the_mesh() {
    let mut r = renderer(160, 120);
    let m = arm(true);
    let mesh = r.upload_mesh(&m).expect("upload");
    let root =
        Mat4::from_rotation_translation(Quat::from_rotation_y(0.4), Vec3::new(0.1, 0.5, -0.2));
    let pal = palette(root, Quat::from_rotation_y(-0.7));
    assert_silhouette(&mut r, mesh, &m, &pal, None, "root_moved");
}

// ---------------------------------------------------------------------------------------------
// Overlays, grid, MSAA, colour

#[test]
fn lines_and_points_land_on_their_projections_in_their_colours() {
    let (w, h) = (200u32, 150u32);
    let mut r = renderer(w, h);
    let camera = Camera::look_at(Vec3::new(0.5, 1.0, 4.0), Vec3::new(0.5, 0.5, 0.0), Vec3::Y);
    let (a, b) = (Vec3::new(-0.5, 0.2, 0.3), Vec3::new(1.4, 0.9, -0.4));
    let dot = Vec3::new(0.8, 0.0, 0.5);
    let red = srgb(230, 20, 20);
    let green = srgb(20, 220, 40);
    let lines = [LineSegment {
        a,
        b,
        color: red,
        width: 4.0,
    }];
    let points = [Point {
        position: dot,
        color: green,
        size: 12.0,
    }];
    let image = r
        .render(&FrameInput {
            camera,
            lines: &lines,
            points: &points,
            grid: false,
            ..Default::default()
        })
        .expect("render");
    save_for_inspection("overlays", &image);
    let (pa, pb) = (
        camera.project(a, w, h).expect("a"),
        camera.project(b, w, h).expect("b"),
    );
    let side = (pb - pa).perp().normalize();
    for t in [0.2, 0.5, 0.8] {
        let on = pa.lerp(pb, t);
        assert!(
            near(px(&image, on), [230, 20, 20], 2),
            "line at t={t}: {:?}",
            px(&image, on)
        );
        assert!(
            near(px(&image, on + side * 5.0), background_srgb(), 1),
            "beside the line at t={t}"
        );
    }
    // Butt ends: nothing beyond the end points.
    let along = (pb - pa).normalize();
    assert!(near(px(&image, pb + along * 4.0), background_srgb(), 1));
    let pd = camera.project(dot, w, h).expect("dot");
    for offset in [Vec2::ZERO, Vec2::new(3.5, 0.0), Vec2::new(0.0, -3.5)] {
        assert!(
            near(px(&image, pd + offset), [20, 220, 40], 2),
            "disc at {offset}"
        );
    }
    for offset in [Vec2::new(8.5, 0.0), Vec2::new(-6.0, -6.0)] {
        assert!(
            near(px(&image, pd + offset), background_srgb(), 1),
            "outside the disc at {offset}"
        );
    }
}

#[test]
fn overlays_on_top_or_hidden_by_the_mesh() {
    let mut r = renderer(160, 120);
    let m = arm(true);
    let mesh = r.upload_mesh(&m).expect("upload");
    let pal = palette(Mat4::IDENTITY, Quat::IDENTITY);
    let camera = arm_camera(r.aspect());
    // A point inside the arm, and a line along its axis (bones inside the skin).
    let inside = Vec3::new(0.5, 0.0, 0.0);
    let points = [Point {
        position: inside,
        color: srgb(255, 255, 0),
        size: 8.0,
    }];
    let lines = [LineSegment {
        a: Vec3::ZERO,
        b: Vec3::new(2.0, 0.0, 0.0),
        color: srgb(255, 255, 255),
        width: 3.0,
    }];
    let instance = [MeshInstance::new(mesh)];
    let mut frame = unlit_frame(camera, &instance, &pal);
    frame.points = &points;
    frame.lines = &lines;
    let on_top = r.render(&frame).expect("render");
    frame.overlay_depth = OverlayDepth::Tested;
    let hidden = r.render(&frame).expect("render");
    save_for_inspection("overlay_on_top", &on_top);
    save_for_inspection("overlay_tested", &hidden);
    let p = camera.project(inside, 160, 120).expect("visible");
    let q = camera
        .project(Vec3::new(1.5, 0.0, 0.0), 160, 120)
        .expect("visible");
    assert!(near(px(&on_top, p), [255, 255, 0], 2));
    assert!(near(px(&on_top, q), [255, 255, 255], 2));
    assert!(near(
        px(&hidden, p),
        UPPER.map(linear_to_srgb)[..3].try_into().expect("3"),
        1
    ));
    assert!(near(
        px(&hidden, q),
        FORE.map(linear_to_srgb)[..3].try_into().expect("3"),
        1
    ));
}

#[test]
fn grid_shows_under_the_mesh_is_hidden_by_it_and_fades() {
    let (w, h) = (240u32, 160u32);
    let mut r = renderer(w, h);
    let m = arm(true);
    let mesh = r.upload_mesh(&m).expect("upload");
    // The arm hovers 0.6 m above the ground.
    let pal = palette(Mat4::from_translation(Vec3::Y * 0.6), Quat::IDENTITY);
    let camera = Camera {
        fov_y: 50f32.to_radians(),
        ..Camera::look_at(Vec3::new(0.3, 1.6, 3.5), Vec3::new(0.8, 0.4, 0.0), Vec3::Y)
    };
    let instance = [MeshInstance::new(mesh)];
    let mut frame = FrameInput {
        camera,
        meshes: &instance,
        joint_matrices: &pal,
        ..Default::default()
    };
    let with_grid = r.render(&frame).expect("render");
    frame.grid = false;
    let without = r.render(&frame).expect("render");
    save_for_inspection("grid", &with_grid);
    let bg = background_srgb();

    // Under the arm (on the X axis line, z = 0, and on the major line x = 1): grid, not background.
    for p in [
        Vec3::new(0.5, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.6),
        Vec3::new(-1.0, 0.0, 0.6),
    ] {
        let q = camera.project(p, w, h).expect("visible");
        assert!(
            !near(px(&with_grid, q), bg, 8),
            "grid line at {p}: {:?}",
            px(&with_grid, q)
        );
        assert!(near(px(&without, q), bg, 0), "no grid at {p}");
    }
    // Where the arm is, the grid (behind it) does not show through.
    let mesh_pixels = covered(&without, bg);
    let (mut same, mut total) = (0, 0);
    for (i, &m) in mesh_pixels.iter().enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        if m && settled(&mesh_pixels, w, h, x, y) == Some(true) {
            total += 1;
            same += usize::from(with_grid.get_pixel(x, y) == without.get_pixel(x, y));
        }
    }
    assert!(
        total > 500 && same == total,
        "{same} of {total} mesh pixels unchanged"
    );
    // Far away (beyond the fade-out distance) the axis line is gone.
    let far = Vec3::new(0.0, 0.0, -30.0);
    let q = camera.project(far, w, h).expect("in front");
    assert!(q.y >= 0.0 && q.y < h as f32, "far point in view: {q}");
    assert!(
        near(px(&with_grid, q), bg, 1),
        "faded: {:?}",
        px(&with_grid, q)
    );
    // Nearer, the same axis line is visible.
    let q = camera
        .project(Vec3::new(0.0, 0.0, -2.0), w, h)
        .expect("in front");
    assert!(
        !near(px(&with_grid, q), bg, 8),
        "axis at z = -2: {:?}",
        px(&with_grid, q)
    );
}

#[test]
fn msaa_gives_intermediate_values_only_on_edges() {
    let (w, h) = (160u32, 120u32);
    let mut r = renderer(w, h);
    let mut m = arm(true);
    for p in &mut m.primitives {
        p.base_color = [1.0; 4];
    }
    let mesh = r.upload_mesh(&m).expect("upload");
    let pal = palette(Mat4::IDENTITY, Quat::from_rotation_z(0.5));
    let camera = arm_camera(r.aspect());
    let instance = [MeshInstance::new(mesh)];
    let frame = FrameInput {
        background: [0.0; 3],
        ..unlit_frame(camera, &instance, &pal)
    };
    let image = r.render(&frame).expect("render");
    save_for_inspection("msaa", &image);
    let expected = raster_cpu(&camera, w, h, &skin_cpu(&m, &pal, None), &m);
    let mut levels = std::collections::BTreeSet::new();
    for (i, p) in image.pixels().enumerate() {
        let v = p[0];
        if v != 0 && v != 255 {
            let (x, y) = (i as u32 % w, i as u32 / w);
            assert_eq!(
                settled(&expected, w, h, x, y),
                None,
                "intermediate value {v} away from an edge at ({x}, {y})"
            );
            levels.insert(v);
        }
    }
    // 4 samples resolved in linear light: 1/4, 2/4, 3/4 coverage are sRGB 137, 188, 225.
    let quarters: Vec<u8> = [0.25f32, 0.5, 0.75]
        .iter()
        .map(|&c| linear_to_srgb(c))
        .collect();
    // (Hardware sRGB encoding may round 187.5 either way, hence ±1.)
    assert_eq!(quarters, [137, 188, 225]);
    let found = |q: u8| levels.iter().any(|&l| l.abs_diff(q) <= 1);
    assert!(quarters.iter().all(|&q| found(q)), "levels {levels:?}");
}

#[test]
fn single_sampled_renders_the_same_silhouette_without_edge_blending() {
    let (w, h) = (160u32, 120u32);
    let mut r = OffscreenRenderer::with_samples(gpu(), w, h, 1).expect("1x renderer");
    let mut m = arm(true);
    for p in &mut m.primitives {
        p.base_color = [1.0; 4];
    }
    let mesh = r.upload_mesh(&m).expect("upload");
    let pal = palette(Mat4::IDENTITY, Quat::from_rotation_z(0.5));
    let camera = arm_camera(r.aspect());
    let instance = [MeshInstance::new(mesh)];
    let dot = Vec3::new(0.5, 0.0, HALF);
    let points = [Point {
        position: dot,
        color: srgb(0, 255, 0),
        size: 10.0,
    }];
    let frame = FrameInput {
        background: [0.0; 3],
        points: &points,
        ..unlit_frame(camera, &instance, &pal)
    };
    let image = r.render(&frame).expect("render");
    save_for_inspection("single_sampled", &image);
    // Without points: only the two colours, and the silhouette of the projection.
    let plain = r
        .render(&FrameInput {
            points: &[],
            ..frame
        })
        .expect("render");
    assert!(plain.pixels().all(|p| p[0] == 0 || p[0] == 255));
    let expected = raster_cpu(&camera, w, h, &skin_cpu(&m, &pal, None), &m);
    assert_eq!(
        coverage_errors(&expected, &covered(&plain, [0; 3]), w, h),
        0
    );
    // The point is drawn (blended rather than through coverage).
    let p = camera.project(dot, w, h).expect("visible");
    assert!(near(px(&image, p), [0, 255, 0], 2), "{:?}", px(&image, p));
}

#[test]
fn sample_counts_are_checked() {
    assert!(matches!(
        OffscreenRenderer::with_samples(gpu(), 32, 32, 2),
        Err(RenderError::InvalidSampleCount(2))
    ));
    let mut scene = SceneRenderer::new(gpu(), OFFSCREEN_FORMAT).expect("scene");
    assert_eq!(scene.samples(), fbaview::render::SAMPLE_COUNT);
    let device = gpu().device();
    let targets = Targets::with_samples(device, OFFSCREEN_FORMAT, 16, 16, 1);
    let resolve = device
        .create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: 16,
                height: 16,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    let err = scene
        .encode(&mut encoder, &targets, &resolve, &FrameInput::default())
        .expect_err("1x targets for a 4x renderer");
    assert!(matches!(
        err,
        RenderError::SampleCountMismatch {
            renderer: 4,
            targets: 1
        }
    ));
}

#[test]
fn srgb_mid_grey_reads_back_as_expected() {
    let (w, h) = (160u32, 120u32);
    let mut r = renderer(w, h);
    // A quad filling the view, flat (unlit) mid-grey.
    let quad = |c: [f32; 4]| MeshData {
        positions: vec![
            [-5.0, -5.0, 0.0],
            [5.0, -5.0, 0.0],
            [5.0, 5.0, 0.0],
            [-5.0, 5.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        primitives: vec![Primitive {
            indices: vec![0, 1, 2, 0, 2, 3],
            base_color: c,
            roughness: 0.6,
        }],
        ..Default::default()
    };
    let camera = Camera::look_at(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, Vec3::Y);
    for (linear, srgb8) in [
        (srgb_to_linear(128), 128u8),
        (0.5, 188),
        (0.0, 0),
        (1.0, 255),
    ] {
        let mesh = r
            .upload_mesh(&quad([linear, linear, linear, 1.0]))
            .expect("upload");
        let instance = [MeshInstance::new(mesh)];
        let image = r
            .render(&unlit_frame(camera, &instance, &[]))
            .expect("render");
        // The encoder may round to either neighbour (sRGB 0.5 is 187.5 exactly): ±1.
        let ok = |p: &image::Rgba<u8>| p[3] == 255 && (0..3).all(|c| p[c].abs_diff(srgb8) <= 1);
        assert!(
            image.pixels().all(ok),
            "linear {linear}: {:?}",
            image.get_pixel(80, 60)
        );
    }
    // The clear colour goes through the same encoding.
    let empty = r
        .render(&FrameInput {
            grid: false,
            ..Default::default()
        })
        .expect("render");
    let bg = background_srgb();
    assert!(empty.pixels().all(|p| p.0 == [bg[0], bg[1], bg[2], 255]));
}

#[test]
fn triangles_are_single_sided() {
    let mut r = renderer(64, 48);
    let quad = MeshData {
        positions: vec![
            [-5.0, -5.0, 0.0],
            [5.0, -5.0, 0.0],
            [5.0, 5.0, 0.0],
            [-5.0, 5.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        primitives: vec![Primitive {
            indices: vec![0, 1, 2, 0, 2, 3],
            base_color: [1.0; 4],
            roughness: 0.6,
        }],
        ..Default::default()
    };
    let mesh = r.upload_mesh(&quad).expect("upload");
    let instance = [MeshInstance::new(mesh)];
    let front = Camera::look_at(Vec3::new(0.0, 0.0, 2.0), Vec3::ZERO, Vec3::Y);
    let back = Camera::look_at(Vec3::new(0.0, 0.0, -2.0), Vec3::ZERO, Vec3::Y);
    let seen = r
        .render(&unlit_frame(front, &instance, &[]))
        .expect("render");
    let behind = r
        .render(&unlit_frame(back, &instance, &[]))
        .expect("render");
    assert!(seen.pixels().all(|p| p.0 == [255; 4]));
    let bg = background_srgb();
    assert!(behind.pixels().all(|p| p.0 == [bg[0], bg[1], bg[2], 255]));
}

// ---------------------------------------------------------------------------------------------
// Errors

#[test]
fn bad_frames_are_typed_errors() {
    let mut r = renderer(64, 48);
    let m = arm(true);
    let mesh = r.upload_mesh(&m).expect("upload");
    let pal = palette(Mat4::IDENTITY, Quat::IDENTITY);
    let camera = arm_camera(r.aspect());

    let only_root = [pal[0]];
    let instance = [MeshInstance::new(mesh)];
    let err = r
        .render(&unlit_frame(camera, &instance, &only_root))
        .expect_err("joint 1 missing");
    assert!(
        matches!(
            err,
            RenderError::MissingJoint {
                joint: 1,
                palette: 1,
                ..
            }
        ),
        "{err}"
    );

    let short = vec![[0.0f32; 3]; 3];
    let instance = [MeshInstance::with_offsets(mesh, &short)];
    let err = r
        .render(&unlit_frame(camera, &instance, &pal))
        .expect_err("offsets");
    assert!(
        matches!(err, RenderError::OffsetsLength { got: 3, .. }),
        "{err}"
    );

    // A second renderer's second mesh is unknown to `r`, which has one.
    let mut other = renderer(64, 48);
    other.upload_mesh(&arm(false)).expect("upload");
    let second = other.upload_mesh(&arm(false)).expect("upload");
    let instance = [MeshInstance::new(second)];
    let err = r
        .render(&unlit_frame(camera, &instance, &pal))
        .expect_err("unknown");
    assert!(matches!(err, RenderError::UnknownMesh(_)), "{err}");

    let instance = [MeshInstance::new(mesh), MeshInstance::new(mesh)];
    let err = r
        .render(&unlit_frame(camera, &instance, &pal))
        .expect_err("duplicate");
    assert!(matches!(err, RenderError::DuplicateMesh(_)), "{err}");

    let too_many = vec![Mat4::IDENTITY; fbaview::render::MAX_JOINTS + 1];
    let err = r
        .render(&unlit_frame(camera, &[], &too_many))
        .expect_err("palette");
    assert!(matches!(err, RenderError::TooManyJoints { .. }), "{err}");

    // After all that the renderer still works.
    let instance = [MeshInstance::new(mesh)];
    r.render(&unlit_frame(camera, &instance, &pal))
        .expect("still renders");
}

#[test]
fn bad_meshes_and_sizes_are_typed_errors() {
    let mut r = renderer(32, 32);
    let mut m = arm(true);
    m.primitives[0].indices.push(10_000);
    m.primitives[0].indices.extend([0, 1]);
    assert!(matches!(
        r.upload_mesh(&m),
        Err(RenderError::InvalidMesh(_))
    ));
    let mut m = arm(true);
    m.normals.pop();
    assert!(matches!(
        r.upload_mesh(&m),
        Err(RenderError::InvalidMesh(_))
    ));
    let mut m = arm(true);
    m.primitives[1].indices.pop();
    assert!(matches!(
        r.upload_mesh(&m),
        Err(RenderError::InvalidMesh(_))
    ));
    assert!(matches!(
        r.upload_mesh(&MeshData::default()),
        Err(RenderError::InvalidMesh(_))
    ));
    let mut m = arm(true);
    m.joints[0] = [300, 0, 0, 0];
    m.weights[0] = [1.0, 0.0, 0.0, 0.0];
    assert!(matches!(
        r.upload_mesh(&m),
        Err(RenderError::InvalidMesh(_))
    ));

    assert!(matches!(
        OffscreenRenderer::with_gpu(gpu(), 0, 10),
        Err(RenderError::InvalidSize { .. })
    ));
    assert!(matches!(
        r.resize(10, 1 << 20),
        Err(RenderError::InvalidSize { .. })
    ));
    r.resize(40, 30).expect("resize");
    let image = r
        .render(&FrameInput::default())
        .expect("render after resize");
    assert_eq!(image.dimensions(), (40, 30));
}

// ---------------------------------------------------------------------------------------------
// Golden image

/// Compares `image` with `tests/golden/<name>.png` (or rewrites it with `UPDATE_GOLDEN=1`); on
/// a mismatch writes the image and `<name>.diff.png` to `target/golden-out/` and panics.
fn check_golden(name: &str, image: &RgbaImage) {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.png"));
    if std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
        image.save(&golden).expect("write golden");
        eprintln!("wrote {}", golden.display());
        return;
    }
    let expected = image::open(&golden)
        .unwrap_or_else(|e| panic!("{}: {e} (UPDATE_GOLDEN=1 creates it)", golden.display()))
        .to_rgba8();
    let out = out_dir();
    let actual_path = out.join(format!("{name}.png"));
    let failed = |why: String| -> ! {
        let _ = std::fs::create_dir_all(&out);
        let _ = image.save(&actual_path);
        panic!("{name}: {why}; rendered image: {}", actual_path.display());
    };
    match compare(image, &expected, Tolerance::default()) {
        Err(e) => failed(e.to_string()),
        Ok(c) if !c.passed() => {
            let diff = out.join(format!("{name}.diff.png"));
            let _ = write_diff(&c, &diff);
            failed(format!("{}; diff: {}", c.summary(), diff.display()))
        }
        Ok(_) => {}
    }
}

/// The arm lit, on the grid, elbow bent, with its bones and joints drawn on top.
fn golden_scene(r: &mut OffscreenRenderer, mesh: MeshId, elbow_degrees: f32) -> RgbaImage {
    let root = Mat4::from_translation(Vec3::new(-0.2, 0.5, 0.0));
    let pal = palette(
        root,
        Quat::from_rotation_z(elbow_degrees.to_radians()) * Quat::from_rotation_y(-0.4),
    );
    let joints = [
        pal[0].transform_point3(Vec3::ZERO),
        pal[1].transform_point3(Vec3::X),
        pal[1].transform_point3(Vec3::X * 2.0),
    ];
    let bone = srgb(255, 255, 255);
    let lines = [
        LineSegment::new(joints[0], joints[1], bone),
        LineSegment::new(joints[1], joints[2], bone),
    ];
    let points: Vec<Point> = joints
        .iter()
        .map(|&p| Point::new(p, srgb(255, 200, 40)))
        .collect();
    let instance = [MeshInstance::new(mesh)];
    let camera = Camera::frame_box(
        Vec3::new(-0.6, 0.0, -0.8),
        Vec3::new(2.2, 1.6, 0.8),
        ViewDirection::ThreeQuarter,
        r.aspect(),
    );
    r.render(&FrameInput {
        camera,
        meshes: &instance,
        joint_matrices: &pal,
        lines: &lines,
        points: &points,
        ..Default::default()
    })
    .expect("render")
}

#[test]
fn golden_lit_arm() {
    let mut r = renderer(320, 240);
    let mesh = r.upload_mesh(&arm(true)).expect("upload");
    let image = golden_scene(&mut r, mesh, 50.0);
    save_for_inspection("arm_lit", &image);
    check_golden("arm_lit", &image);

    // The tolerance is tight enough to see a quarter of a degree at the elbow.
    let golden = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/arm_lit.png");
    let expected = image::open(golden).expect("golden").to_rgba8();
    let moved = golden_scene(&mut r, mesh, 50.25);
    let c = compare(&moved, &expected, Tolerance::default()).expect("same size");
    assert!(!c.passed(), "a 0.25° change passed: {}", c.summary());
}

#[test]
fn a_frame_over_a_copied_backdrop_matches_one_drawn_whole() {
    // The viewer's moving frames: background and grid drawn once, copied in, the scene drawn
    // over them. With the mesh above the ground the picture is the same as drawing it all.
    let (w, h) = (200u32, 150u32);
    let device = gpu().device();
    let mut scene = SceneRenderer::with_samples(gpu(), OFFSCREEN_FORMAT, 1).expect("scene");
    let mesh = scene.upload_mesh(&arm(true)).expect("upload");
    let targets = Targets::with_samples(device, OFFSCREEN_FORMAT, w, h, 1);
    let texture = |label| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    };
    let (whole, over, backdrop) = (texture("whole"), texture("over"), texture("backdrop"));
    let view = |t: &wgpu::Texture| t.create_view(&Default::default());
    let pal = palette(
        Mat4::from_translation(Vec3::new(0.0, 0.6, 0.0)),
        Quat::from_rotation_z(0.6),
    );
    let meshes = [MeshInstance::new(mesh)];
    let frame = FrameInput {
        camera: Camera::look_at(Vec3::new(0.5, 1.8, 3.0), Vec3::new(0.5, 0.4, 0.0), Vec3::Y),
        meshes: &meshes,
        joint_matrices: &pal,
        grid: true,
        ..Default::default()
    };
    let mut encoder = device.create_command_encoder(&Default::default());
    scene
        .encode(&mut encoder, &targets, &view(&whole), &frame)
        .expect("whole frame");
    scene
        .encode_backdrop(&mut encoder, &targets, &view(&backdrop), &frame)
        .expect("backdrop");
    encoder.copy_texture_to_texture(
        backdrop.as_image_copy(),
        over.as_image_copy(),
        backdrop.size(),
    );
    let on_backdrop = FrameInput {
        over_backdrop: true,
        ..frame
    };
    scene
        .encode(&mut encoder, &targets, &view(&over), &on_backdrop)
        .expect("frame over the backdrop");
    gpu().queue().submit([encoder.finish()]);
    let read = |t: &wgpu::Texture| {
        fbaview::ui::read_texture(gpu(), t, OFFSCREEN_FORMAT).expect("read back")
    };
    let (a, b, g) = (read(&whole), read(&over), read(&backdrop));
    save_for_inspection("backdrop_whole", &a);
    save_for_inspection("backdrop_over", &b);
    let worst = a
        .pixels()
        .zip(b.pixels())
        .flat_map(|(p, q)| p.0.iter().zip(q.0).map(|(x, y)| x.abs_diff(y)))
        .max();
    assert!(worst <= Some(1), "pixels differ by up to {worst:?}");
    // The backdrop alone has the grid (pixels brighter than the background) and no mesh.
    let bg = background_srgb();
    let lit = g
        .pixels()
        .filter(|p| !near([p[0], p[1], p[2]], bg, 4))
        .count();
    assert!(lit > 500, "{lit} grid pixels in the backdrop");
    assert!(
        lit < a
            .pixels()
            .filter(|p| !near([p[0], p[1], p[2]], bg, 4))
            .count()
    );

    // Multisampled targets keep no picture between frames: refused.
    let mut fine = SceneRenderer::new(gpu(), OFFSCREEN_FORMAT).expect("scene");
    let msaa = Targets::with_samples(device, OFFSCREEN_FORMAT, w, h, 4);
    let mut encoder = device.create_command_encoder(&Default::default());
    let empty = FrameInput {
        meshes: &[],
        joint_matrices: &[],
        ..on_backdrop
    };
    assert!(matches!(
        fine.encode(&mut encoder, &msaa, &view(&over), &empty),
        Err(RenderError::BackdropMultisampled(4))
    ));
    assert!(matches!(
        fine.encode_backdrop(&mut encoder, &msaa, &view(&backdrop), &frame),
        Err(RenderError::BackdropMultisampled(4))
    ));
}
