//! Rendering the default avatar offscreen (issue #6 budgets), on whatever adapter wgpu picks
//! (lavapipe here): one 640×480 frame including readback (target ≤ 30 ms), and the same frame
//! plus its PNG encoding (the per-frame cost of `fbaview render` sequences; target 250 frames in
//! ≤ 20 s end to end, measured with the CLI in docs/PERFORMANCE.md).
//!
//! `cargo bench --bench avatar_render`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fbaview::anim::Animation;
use fbaview::body::PoseOptions;
use fbaview::character::Character;
use fbaview::render_job::{Renderer, View};
use fbaview::stage::{CameraPreset, Overlays};

fn avatar_render(c: &mut Criterion) {
    let ch = Character::default_avatar(PoseOptions::default()).expect("default avatar");
    let mut r = match Renderer::new(&ch, 640, 480) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("no GPU adapter, skipping: {e}");
            return;
        }
    };
    eprintln!("adapter: {}", r.gpu.gpu().describe());
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/samples/hi.bap");
    let anim = fbaview::load::load_file(&path)
        .map(|l| l.animation)
        .unwrap_or_default();
    let frame = if anim.frame_count() > 20 {
        anim.frame(20)
    } else {
        Animation::default().frame(0)
    };
    let mut posed = ch.new_posed();
    ch.pose_into(&frame, &mut posed);
    let bounds = ch.avatar.bounds();
    let view = View {
        camera: CameraPreset::ThreeQuarter,
        overlays: Overlays {
            grid: true,
            ..Overlays::default()
        },
    };
    let mut g = c.benchmark_group("avatar_render");
    g.sample_size(30);
    g.bench_function("frame_640x480_with_readback", |b| {
        b.iter(|| black_box(r.render(&ch, &posed, view, bounds).expect("render")))
    });
    g.bench_function("pose_render_and_png_640x480", |b| {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = dir.path().join("f.png");
        b.iter(|| {
            ch.pose_into(black_box(&frame), &mut posed);
            let img = r.render(&ch, &posed, view, bounds).expect("render");
            fbaview::export::images::write_png(&out, &img).expect("png");
        })
    });
    g.finish();
}

criterion_group!(benches, avatar_render);
criterion_main!(benches);
