//! Live streams (issue #15): how many frames of 66-FAP text a take reads per second, in process
//! and end to end over TCP loopback (`fbaview send` → `fbaview listen`, both in this process).
//! Target: ≥ 10 000 frames/s on TCP without loss.
//!
//! `cargo bench --bench live` (see `docs/PERFORMANCE.md`).

mod common;

use std::hint::black_box;
use std::sync::mpsc;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use fbaview::live::receive::Report;
use fbaview::live::{Endpoint, ListenOptions, SendOptions, TextTake};

/// Frames per take: 1 MiB of the generated `.fap` (66 low-level FAPs per frame).
fn input() -> common::Input {
    common::fap(1 << 20)
}

fn live(c: &mut Criterion) {
    let fap = input();
    let lines: Vec<&[u8]> = fap
        .bytes
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .collect();
    let frames = fap.frames as u64;
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bench.fap");
    std::fs::write(&file, &fap.bytes).unwrap();

    let mut g = c.benchmark_group("live");
    g.sample_size(10)
        .sampling_mode(SamplingMode::Flat)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(6))
        .throughput(Throughput::Elements(frames));

    g.bench_function("take_66_fap_lines", |b| {
        b.iter(|| {
            let mut take = TextTake::new("tcp://bench");
            for l in &lines {
                black_box(take.line(l));
            }
            let take = take.finish().unwrap();
            assert_eq!(take.status.frames, frames);
            take
        })
    });

    g.bench_function("tcp_loopback_66_faps", |b| {
        b.iter(|| {
            let (port_tx, port_rx) = mpsc::channel();
            let receiver = std::thread::spawn(move || {
                fbaview::live::listen(
                    &Endpoint::Tcp("127.0.0.1:0".into()),
                    &ListenOptions::default(),
                    |r| {
                        if let Report::Bound(a) = r {
                            port_tx.send(a.port()).unwrap();
                        }
                    },
                )
                .unwrap()
            });
            let port = port_rx.recv().unwrap();
            let to = Endpoint::Tcp(format!("127.0.0.1:{port}"));
            let options = SendOptions {
                rate: 0.0,
                ..SendOptions::default()
            };
            fbaview::live::send(&file, &to, &options, |_| {}).unwrap();
            let take = receiver.join().unwrap();
            assert_eq!(take.status.frames, frames);
            assert_eq!(
                take.status.lost + take.status.late + take.status.bad_total(),
                0
            );
        })
    });
    g.finish();
}

criterion_group!(benches, live);
criterion_main!(benches);
