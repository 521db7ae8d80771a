//! Posing one frame: BAP values to the world matrices of every joint (`body::PoseRig::pose_into`).
//!
//! `cargo bench --bench pose`. Target: ≤ 5 µs per frame for all 87 joints. The frame sets every
//! standard BAP (1–186) to a non-zero value, the worst case: no rotation is skipped as zero.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fbaview::body::{PoseOptions, PoseRig, SignPreset, Skeleton};
use fbaview::standard::NUM_BAPS;

fn every_bap_set() -> [f32; NUM_BAPS] {
    let mut baps = [0.0; NUM_BAPS];
    for (i, b) in baps.iter_mut().enumerate().take(186) {
        // -0.5..0.5 rad, distinct per BAP; the root translations get -500..500 mm.
        *b = ((i as f32 * 0.618_034).fract() - 0.5)
            * if (180..183).contains(&i) {
                1000.0
            } else {
                100_000.0
            };
    }
    baps
}

fn pose(c: &mut Criterion) {
    let baps = every_bap_set();
    let mut g = c.benchmark_group("pose");
    for (name, skeleton, signs) in [
        ("full_87_visage", Skeleton::full(), SignPreset::Visage),
        ("full_87_greta", Skeleton::full(), SignPreset::Greta),
        (
            "loa2_71_folded",
            Skeleton::loa(2).expect("LOA 2"),
            SignPreset::Visage,
        ),
        (
            "loa1_18_folded",
            Skeleton::loa(1).expect("LOA 1"),
            SignPreset::Visage,
        ),
    ] {
        let rig = PoseRig::new(skeleton, PoseOptions::default().with_signs(signs));
        let mut out = rig.new_pose();
        g.bench_function(name, |b| {
            b.iter(|| {
                rig.pose_into(black_box(&baps), &mut out);
                black_box(&out.matrices);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, pose);
criterion_main!(benches);
