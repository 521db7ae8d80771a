//! FBA codec throughput: decoding and encoding a generated 1-hour, 25 fps stream with all 186
//! standard BAPs and all 66 low-level FAPs in every frame (22.7 million coded values).
//!
//! `cargo bench --bench codec`. `FBAVIEW_BENCH_SECONDS` sets the length (default 3600 s; the
//! test run of `cargo test --benches` uses 20 s). Values are smooth random walks from a fixed
//! LCG, so every run codes the same stream.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fbaview::anim::{Animation, ParamMask, TrackBuilder, TrackKind};
use fbaview::codec::{self, DecodeOptions, EncodeOptions};

fn seconds() -> u32 {
    std::env::var("FBAVIEW_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(if std::env::args().any(|a| a == "--bench") {
            3600
        } else {
            20
        })
}

fn lcg(s: &mut u64) -> i64 {
    *s = s
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*s >> 33) as i64
}

/// A smooth animation: each parameter drifts by a few quantiser steps per frame within a
/// plausible range (FAPs ±600 units, BAPs ±1 rad, translations ±1000 mm).
fn animation(seconds: u32) -> Animation {
    let frames = seconds * 25;
    let mut seed = 42;
    let mut face = TrackBuilder::new(TrackKind::Face, 25.0);
    let mut body = TrackBuilder::new(TrackKind::Body, 25.0);
    let mut fm = ParamMask::EMPTY;
    (2..68).for_each(|i| fm.set(i, true));
    let bm = ParamMask::first_n(186);
    face.reserve(frames as usize, 66);
    body.reserve(frames as usize, 186);
    let mut fv = vec![0i64; 66];
    let mut bv = vec![0i64; 186];
    let mut fvals = vec![0f32; 66];
    let mut bvals = vec![0f32; 186];
    for n in 0..frames {
        for (i, v) in fv.iter_mut().enumerate() {
            let step = fbaview::standard::fap::fap(i as u8 + 3).unwrap().quant_step as i64;
            *v = (*v + (lcg(&mut seed) % 7 - 3) * step).clamp(-600 * step, 600 * step);
            fvals[i] = *v as f32;
        }
        for (i, v) in bv.iter_mut().enumerate() {
            let limit = if (180..183).contains(&i) {
                1000
            } else {
                100_000
            };
            *v = (*v + lcg(&mut seed) % 1501 - 750).clamp(-limit, limit);
            bvals[i] = *v as f32;
        }
        face.push(n, fm, &fvals).unwrap();
        body.push(n, bm, &bvals).unwrap();
    }
    Animation {
        name: "bench".into(),
        face: Some(face.finish()),
        body: Some(body.finish()),
    }
}

fn bench(c: &mut Criterion) {
    let secs = seconds();
    let anim = animation(secs);
    let values = u64::from(secs) * 25 * (66 + 186);
    let opts = EncodeOptions {
        verify: false,
        ..EncodeOptions::default()
    };
    let stream = codec::encode(&anim, &opts).expect("encodes").bytes;
    eprintln!(
        "{secs} s stream: {} bytes, {:.1} bytes/frame, {values} values",
        stream.len(),
        stream.len() as f64 / f64::from(secs * 25)
    );
    let mut g = c.benchmark_group("fba");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(30))
        .warm_up_time(Duration::from_secs(3))
        .throughput(Throughput::Elements(values));
    g.bench_function("decode", |b| {
        b.iter(|| {
            let d = codec::decode(black_box(&stream), DecodeOptions::default());
            assert!(d.error.is_none());
            d
        })
    });
    g.bench_function("encode", |b| {
        b.iter(|| codec::encode(black_box(&anim), &opts).expect("encodes"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
