//! Deforming the face for one frame (`face::FaceRig::deform`): FAP values to vertex offsets and
//! the jaw/eye/head motions, on the default avatar.
//!
//! `cargo bench --bench face`. Target (issue #5): ≤ 0.3 ms for one frame of Xface's
//! `xface_anger.fap` (the sample with the most FAPs moving at once). The frame measured is the
//! one with the most non-zero FAPs. Also measured: the full pose of that frame (face + body
//! palette) and the CPU skinning of the body mesh, for reference; and the blendshape path
//! (issue #14: the fit, the rig's rigid part and the targets' offsets; ≤ 0.3 ms).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use fbaview::body::PoseOptions;
use fbaview::character::Character;

fn face(c: &mut Criterion) {
    let ch = Character::default_avatar(PoseOptions::default()).expect("default avatar");
    let rig = ch.face.as_ref().expect("face binding");
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/samples/xface_anger.fap");
    let anim = fbaview::load::load_file(&path)
        .expect("xface_anger.fap")
        .animation;
    let busiest = (0..anim.frame_count())
        .map(|i| anim.frame(i))
        .max_by_key(|f| f.faps.iter().filter(|v| **v != 0.0).count())
        .expect("frames");
    let mut deform = rig.new_deform();
    let mut g = c.benchmark_group("face");
    let mut bench_deform = |name: &str, f: &fbaview::anim::Frame| {
        g.bench_function(name, |b| {
            b.iter(|| rig.deform(black_box(&f.faps), &f.viseme, &f.expression, &mut deform))
        });
    };
    bench_deform("deform_xface_anger_busiest_frame", &busiest);
    // The fold guard's work (`face::fold_guard`): Greta's blink with the mouth open (the lids
    // closed by 1024 IRISD, the inner lower lip 344 MNS down), and the jaw at the far end of
    // its Annex 1 range.
    let greta =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/samples/greta_cpp_bari21_1.fap");
    let blink = fbaview::load::load_file(&greta)
        .expect("greta_cpp_bari21_1.fap")
        .animation
        .frame(203);
    bench_deform("deform_greta_blink_frame_203", &blink);
    let mut wide = fbaview::anim::Frame::neutral(0.0);
    wide.faps[2] = fbaview::standard::fap::fap(3)
        .expect("open_jaw")
        .value_range()
        .1;
    bench_deform("deform_open_jaw_at_range_end", &wide);
    let mut posed = ch.new_posed();
    g.bench_function("pose_face_and_body", |b| {
        b.iter(|| ch.pose_into(black_box(&busiest), &mut posed))
    });
    // The blendshape path (issue #14, `--face blendshapes`): the fit's weights, the rig's rigid
    // part and the 52 ARKit targets' offsets, then the whole pose.
    let bs = ch
        .clone()
        .with_face_mode(fbaview::character::FaceMode::Blendshapes)
        .expect("named face targets");
    let blend = bs.face_blend().expect("fit");
    let mut weights = Vec::new();
    let mut bs_deform = rig.new_deform();
    g.bench_function("blendshapes_fit_xface_anger_busiest_frame", |b| {
        b.iter(|| {
            blend.fit.frame(
                black_box(&busiest.faps),
                &busiest.viseme,
                &busiest.expression,
                &mut weights,
            )
        })
    });
    g.bench_function("blendshapes_face_xface_anger_busiest_frame", |b| {
        b.iter(|| {
            let values = blend.fit.frame(
                black_box(&busiest.faps),
                &busiest.viseme,
                &busiest.expression,
                &mut weights,
            );
            rig.deform_rigid(&values, &mut bs_deform);
            blend
                .targets
                .apply(&bs.avatar, &weights, &mut bs_deform.offsets);
        })
    });
    let mut bs_posed = bs.new_posed();
    g.bench_function("pose_face_and_body_blendshapes", |b| {
        b.iter(|| bs.pose_into(black_box(&busiest), &mut bs_posed))
    });
    let mut buf = Vec::new();
    ch.pose_into(&busiest, &mut posed);
    g.bench_function("cpu_skin_body_mesh", |b| {
        b.iter(|| ch.skin_mesh(black_box(&posed), 0, &mut buf))
    });
    g.finish();
}

criterion_group!(benches, face);
criterion_main!(benches);
