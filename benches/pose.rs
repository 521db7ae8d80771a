//! Posing one frame: BAP values to the world matrices of every joint (`body::PoseRig::pose_into`).
//!
//! `cargo bench --bench pose`. Target: ≤ 5 µs per frame for all 87 joints. The frame sets every
//! standard BAP (1–186) to a non-zero value, the worst case: no rotation is skipped as zero.
//! The `mpeg4` reading (`Rz·Rx·Ry`), Greta's (`Rz·Ry·Rx`, the composition the old closed-form
//! code computed), VREng's listed table, and the reduced skeletons.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use fbaview::body::{PoseOptions, PoseRig, SignPreset, Skeleton};
use fbaview::convention::ConventionId;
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
    let visage = PoseOptions::default().with_signs(SignPreset::Visage);
    for (name, skeleton, options) in [
        ("full_87_visage", Skeleton::full(), visage),
        (
            "full_87_greta",
            Skeleton::full(),
            ConventionId::Greta.convention().pose_options(None, None),
        ),
        (
            "full_87_vreng",
            Skeleton::full(),
            ConventionId::Vreng
                .convention()
                .pose_options(Some("3.2"), Some(186)),
        ),
        ("loa2_71_folded", Skeleton::loa(2).expect("LOA 2"), visage),
        ("loa1_18_folded", Skeleton::loa(1).expect("LOA 1"), visage),
    ] {
        let rig = PoseRig::new(skeleton, options);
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
