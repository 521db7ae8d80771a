//! One 640×480 frame of a ~27k-triangle skinned mesh, including read-back
//! (`OffscreenRenderer::render`), against the issue #6 target of 30 ms on lavapipe with 2 cores,
//! with the default 4× MSAA and, for comparison, single-sampled;
//! PNG encoding of such a frame; and, measured once before the criterion groups, the time to
//! the first PNG on a fresh device and 250 frames rendered and written as PNG files (targets
//! 1.5 s and 20 s).
//!
//! `cargo bench --bench render`. The mesh is a cube-sphere (48×48 quads per face, 27 648
//! triangles, 14 406 vertices) skinned to four joints stacked along +Y with blended weights;
//! every frame bends the joints, writes per-vertex offsets for every vertex, draws the grid,
//! 20 bone lines and 21 joint points, lit.

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use fbaview::render::{
    Camera, FrameInput, Gpu, LineSegment, MeshData, MeshId, MeshInstance, OffscreenRenderer, Point,
    Primitive, SAMPLE_COUNT, ViewDirection, srgb,
};
use glam::{Mat4, Quat, Vec3};
use image::RgbaImage;

const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;
const QUADS_PER_EDGE: u32 = 48;
const JOINTS: usize = 4;

/// A sphere of radius 0.5 centred at (0, 0.5, 0), from a subdivided cube.
fn sphere() -> MeshData {
    let n = QUADS_PER_EDGE;
    let mut m = MeshData::default();
    let mut indices = Vec::new();
    // Each face: normal axis and two tangent axes (right-handed, so triangles face outwards).
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ];
    for (normal, u, v) in faces {
        let base = m.positions.len() as u32;
        for j in 0..=n {
            for i in 0..=n {
                let (s, t) = (
                    i as f32 / n as f32 * 2.0 - 1.0,
                    j as f32 / n as f32 * 2.0 - 1.0,
                );
                let dir = (normal + u * s + v * t).normalize();
                let p = dir * 0.5 + Vec3::Y * 0.5;
                m.positions.push(p.to_array());
                m.normals.push(dir.to_array());
                // Weights: a tent over the joint heights 0, 1/3, 2/3, 1.
                let h = p.y * (JOINTS - 1) as f32;
                let lower = (h.floor() as usize).min(JOINTS - 2);
                let w = (h - lower as f32).clamp(0.0, 1.0);
                m.joints.push([lower as u16, lower as u16 + 1, 0, 0]);
                m.weights.push([1.0 - w, w, 0.0, 0.0]);
            }
        }
        for j in 0..n {
            for i in 0..n {
                let a = base + j * (n + 1) + i;
                let (b, c, d) = (a + 1, a + n + 1, a + n + 2);
                indices.extend([a, b, d, a, d, c]);
            }
        }
    }
    m.primitives = vec![Primitive {
        indices,
        base_color: [0.8, 0.55, 0.45, 1.0],
        roughness: 0.6,
    }];
    m
}

/// Skinning matrices for frame `f`: each joint bends a little about X and Z.
fn palette(f: usize) -> Vec<Mat4> {
    let mut world = Mat4::IDENTITY;
    let mut out = Vec::with_capacity(JOINTS);
    for j in 0..JOINTS {
        let centre = Vec3::Y * (j as f32 / (JOINTS - 1) as f32);
        let angle = 0.15 * ((f as f32) * 0.1 + j as f32).sin();
        let local = Mat4::from_translation(centre)
            * Mat4::from_quat(Quat::from_rotation_z(angle) * Quat::from_rotation_x(angle * 0.5))
            * Mat4::from_translation(-centre);
        world *= local;
        out.push(world);
    }
    out
}

/// A small skeleton overlay: a chain of 21 points and 20 lines around the sphere.
fn overlays() -> (Vec<LineSegment>, Vec<Point>) {
    let at = |i: usize| {
        let a = i as f32 * 0.3;
        Vec3::new(0.7 * a.cos(), i as f32 * 0.05, 0.7 * a.sin())
    };
    let lines = (0..20)
        .map(|i| LineSegment::new(at(i), at(i + 1), srgb(255, 255, 255)))
        .collect();
    let points = (0..21)
        .map(|i| Point::new(at(i), srgb(255, 200, 40)))
        .collect();
    (lines, points)
}

struct Scene {
    renderer: OffscreenRenderer,
    mesh: MeshId,
    vertices: usize,
    positions: Vec<[f32; 3]>,
    lines: Vec<LineSegment>,
    points: Vec<Point>,
    camera: Camera,
}

impl Scene {
    /// The scene on a renderer with `samples` per pixel.
    fn new(gpu: &Gpu, samples: u32) -> Self {
        let mut renderer =
            OffscreenRenderer::with_samples(gpu, WIDTH, HEIGHT, samples).expect("renderer");
        let data = sphere();
        let mesh = renderer.upload_mesh(&data).expect("upload");
        let (lines, points) = overlays();
        let camera = Camera::frame_box(
            Vec3::new(-0.8, 0.0, -0.8),
            Vec3::new(0.8, 1.1, 0.8),
            ViewDirection::ThreeQuarter,
            renderer.aspect(),
        );
        Self {
            renderer,
            mesh,
            vertices: data.positions.len(),
            positions: data.positions.clone(),
            lines,
            points,
            camera,
        }
    }

    /// Renders frame `f` into `image`.
    fn render_into(&mut self, f: usize, offsets: &mut [[f32; 3]], image: &mut RgbaImage) {
        // A smooth bulge (a function of the position, so the duplicated seam vertices agree).
        let s = 0.05 * (f as f32 * 0.2).sin();
        for (o, p) in offsets.iter_mut().zip(&self.positions) {
            *o = [p[0] * s, 0.0, p[2] * s];
        }
        let palette = palette(f);
        let meshes = [MeshInstance::with_offsets(self.mesh, offsets)];
        let frame = FrameInput {
            camera: self.camera,
            meshes: &meshes,
            joint_matrices: &palette,
            lines: &self.lines,
            points: &self.points,
            ..Default::default()
        };
        self.renderer.render_into(&frame, image).expect("render");
    }
}

/// The once-only measurements: time to the first PNG and 250 frames to PNG files.
fn sequence_to_png(gpu_start: Instant, gpu: &Gpu) {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut scene = Scene::new(gpu, SAMPLE_COUNT);
    let mut offsets = vec![[0.0f32; 3]; scene.vertices];
    let mut image = RgbaImage::new(WIDTH, HEIGHT);
    scene.render_into(0, &mut offsets, &mut image);
    image.save(dir.path().join("first.png")).expect("png");
    eprintln!(
        "render: first PNG {:.0} ms after opening the device (device, pipelines, upload, frame, PNG)",
        gpu_start.elapsed().as_secs_f64() * 1e3
    );
    let start = Instant::now();
    for f in 0..250 {
        scene.render_into(f, &mut offsets, &mut image);
        image
            .save(dir.path().join(format!("{f:04}.png")))
            .expect("png");
    }
    eprintln!(
        "render: 250 frames {WIDTH}x{HEIGHT} to PNG files in {:.2} s",
        start.elapsed().as_secs_f64()
    );
}

fn render(c: &mut Criterion) {
    let start = Instant::now();
    let gpu = Gpu::headless().expect("GPU adapter");
    eprintln!("render: adapter {}", gpu.describe());
    sequence_to_png(start, &gpu);

    let mut g = c.benchmark_group("render");
    g.sample_size(50);
    for (name, samples) in [
        ("frame_640x480_27k_tris_with_readback", SAMPLE_COUNT),
        ("frame_640x480_27k_tris_with_readback_1x", 1),
    ] {
        let mut scene = Scene::new(&gpu, samples);
        let mut offsets = vec![[0.0f32; 3]; scene.vertices];
        let mut f = 0;
        g.bench_function(name, |b| {
            let mut image = RgbaImage::new(WIDTH, HEIGHT);
            b.iter(|| {
                f += 1;
                scene.render_into(f, &mut offsets, &mut image);
                black_box(&image);
            })
        });
    }
    let mut scene = Scene::new(&gpu, SAMPLE_COUNT);
    let mut offsets = vec![[0.0f32; 3]; scene.vertices];
    let mut image = RgbaImage::new(WIDTH, HEIGHT);
    scene.render_into(1, &mut offsets, &mut image);
    g.bench_function("png_encode_640x480", |b| {
        b.iter(|| {
            let mut bytes = Vec::with_capacity(1 << 20);
            image
                .write_to(
                    &mut std::io::Cursor::new(&mut bytes),
                    image::ImageFormat::Png,
                )
                .expect("png");
            black_box(bytes.len())
        })
    });
    g.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
