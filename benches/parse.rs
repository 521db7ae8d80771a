//! Throughput of the `.fap` / `.bap` readers and writers on ~50 MB generated inputs.
//!
//! `cargo bench --bench parse` (see `docs/PERFORMANCE.md`). Target: ≥ 200 MB/s reading on one
//! core.

mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use fbaview::formats::{bap, fap};

fn text_formats(c: &mut Criterion) {
    let mb = common::input_megabytes();
    let fap_in = common::fap(mb << 20);
    let bap_in = common::bap(mb << 20);
    let fap_anim = fap::read_fap(&fap_in.bytes[..], "bench.fap")
        .expect("generated .fap parses")
        .value;
    let bap_anim = bap::read_bap(&bap_in.bytes[..], "bench.bap")
        .expect("generated .bap parses")
        .value;
    assert_eq!(fap_anim.face.as_ref().map(|t| t.len()), Some(fap_in.frames));
    assert_eq!(bap_anim.body.as_ref().map(|t| t.len()), Some(bap_in.frames));

    let mut g = c.benchmark_group("text");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(2))
        .measurement_time(Duration::from_secs(8));

    g.throughput(Throughput::Bytes(fap_in.bytes.len() as u64));
    g.bench_function("read_fap", |b| {
        b.iter(|| fap::read_fap(black_box(&fap_in.bytes[..]), "bench.fap").unwrap())
    });
    g.throughput(Throughput::Bytes(bap_in.bytes.len() as u64));
    g.bench_function("read_bap", |b| {
        b.iter(|| bap::read_bap(black_box(&bap_in.bytes[..]), "bench.bap").unwrap())
    });

    // Writers: throughput in bytes written, into a reused Vec.
    let mut out = Vec::with_capacity(fap_in.bytes.len() * 2);
    fap::write_fap(&fap_anim, &mut out).unwrap();
    g.throughput(Throughput::Bytes(out.len() as u64));
    g.bench_function("write_fap", |b| {
        b.iter(|| {
            out.clear();
            fap::write_fap(black_box(&fap_anim), &mut out).unwrap();
        })
    });
    out.clear();
    bap::write_bap(&bap_anim, &mut out).unwrap();
    g.throughput(Throughput::Bytes(out.len() as u64));
    g.bench_function("write_bap", |b| {
        b.iter(|| {
            out.clear();
            bap::write_bap(black_box(&bap_anim), &mut out).unwrap();
        })
    });
    g.finish();
}

criterion_group!(benches, text_formats);
criterion_main!(benches);
