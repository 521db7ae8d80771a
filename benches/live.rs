//! Live streams (issue #15): how many frames of 66-FAP text a take reads per second, in process
//! and end to end over TCP loopback (`fbaview send` → `fbaview listen`, both in this process).
//! Target: ≥ 10 000 frames/s on TCP without loss.
//!
//! And the latency from a frame's arrival to its presentation: a sample sent over UDP loopback
//! at its real rate, received by the viewer's live feed (`ui::live::LiveFeed`, the jitter buffer
//! at its default of two frames), each frame the schedule reaches posed and rendered offscreen
//! at 640×480 on whatever adapter wgpu picks (lavapipe here), read back, and only then counted
//! as presented. Target: p99 ≤ one frame interval plus the buffer delay. The session's numbers
//! are printed before criterion's (they are a distribution over one session, not a time per
//! iteration); criterion then times one step of the schedule. With `FBAVIEW_BENCH_FLOOD_S=60`
//! a sender also floods the feed at ten times its rate for that long, and the cost of each poll
//! and the process's growth are printed.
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

/// The viewer's live feed on a UDP port of its choosing (one take), once bound: the feed and
/// the address.
fn udp_feed() -> (fbaview::ui::live::LiveFeed, std::net::SocketAddr) {
    use fbaview::ui::live::{LiveFeed, LiveSpec};
    let mut feed = LiveFeed::start(LiveSpec {
        again: false,
        ..LiveSpec::new(Endpoint::Udp("127.0.0.1:0".into()))
    });
    loop {
        feed.poll();
        if let Some(a) = feed.bound() {
            return (feed, a);
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// `xface_anger.fap` of the shared samples (108 frames at 25 fps).
fn anger_sample() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/samples/xface_anger.fap")
}

/// What the feed brought, into the document as the viewer takes it: a take's first frames and
/// its end replace it, new frames grow it.
fn take_polled(feed: &mut fbaview::ui::live::LiveFeed, doc: &mut Option<fbaview::ui::Document>) {
    use fbaview::ui::live::Polled;
    for p in feed.poll() {
        match p {
            Polled::Started(d) | Polled::Ended(d) => *doc = Some(d),
            Polled::Tail(t) => doc.as_mut().expect("a take").grow(&t).expect("grows"),
        }
    }
}

/// One session: `passes` times through `xface_anger.fap` (108 frames at 25 fps) over UDP
/// loopback, presented as the viewer presents a live take.
fn latency_session(passes: u32) {
    use fbaview::body::PoseOptions;
    use fbaview::character::Character;
    use fbaview::render_job::{Renderer, View};
    use fbaview::stage::{CameraPreset, Overlays};
    use std::time::Instant;

    let ch = Character::default_avatar(PoseOptions::default()).expect("default avatar");
    let mut r = match Renderer::new(&ch, 640, 480) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("live latency: no GPU adapter, skipping: {e}");
            return;
        }
    };
    let adapter = r.gpu.gpu().describe();
    let bounds = ch.avatar.bounds();
    let view = View {
        camera: CameraPreset::Face,
        overlays: Overlays::default(),
    };
    let mut posed = ch.new_posed();
    let (mut feed, addr) = udp_feed();
    let sample = anger_sample();
    let sender = std::thread::spawn(move || {
        let options = SendOptions {
            passes,
            ..SendOptions::default()
        };
        fbaview::live::send(&sample, &Endpoint::Udp(addr.to_string()), &options, |_| {})
            .expect("send")
    });
    let mut doc: Option<fbaview::ui::Document> = None;
    let mut shown: Option<u64> = None;
    let mut renders = 0u32;
    let mut render_time = Duration::ZERO;
    let start = Instant::now();
    while feed.running() {
        take_polled(&mut feed, &mut doc);
        let now = Instant::now();
        // The schedule is read for when the picture will be ready: the mean render time so far.
        let ahead = render_time / renders.max(1);
        if let (Some(d), true) = (&doc, feed.receiving())
            && let Some(x) = feed.playhead(now, ahead)
        {
            let last = d.animation.frame_count().saturating_sub(1);
            let frame = (x.max(0.0).floor() as u64).min(last);
            if shown != Some(frame) {
                let began = Instant::now();
                ch.pose_into(&d.animation.frame(frame), &mut posed);
                black_box(r.render(&ch, &posed, view, bounds).expect("render"));
                render_time += began.elapsed();
                renders += 1;
                feed.presented(frame, Instant::now());
                shown = Some(frame);
            }
        }
        let wait = feed
            .until_next_frame(Instant::now())
            .unwrap_or(Duration::from_millis(1));
        std::thread::sleep(wait.clamp(Duration::from_micros(200), Duration::from_millis(5)));
    }
    let sent = sender.join().expect("sender");
    let l = feed.latency();
    let interval = 1e3 / 25.0;
    let budget = interval + 2.0 * interval;
    let p99 = feed.latency_p99();
    eprintln!(
        "live latency ({adapter}): {} frames sent at 25 fps over UDP in {:.1} s, {} presented \
         ({renders} renders of 640x480 with readback, {:.1} ms each on average), {} after their \
         time; arrival to \
         presented: mean {:.1} ms, p95 {:.1} ms, p99 {p99:.1} ms, max {:.1} ms; budget (one \
         frame interval + the 2-frame buffer) {budget:.0} ms: {}",
        sent.frames,
        start.elapsed().as_secs_f64(),
        l.count,
        render_time.as_secs_f64() * 1e3 / f64::from(renders.max(1)),
        feed.late_for_buffer(),
        l.mean,
        l.p95,
        l.max,
        if p99 <= budget { "met" } else { "NOT met" }
    );
}

/// A sender that floods for `seconds` (ten times `xface_anger.fap`'s rate, over UDP loopback)
/// into the viewer's live feed, polled as the viewer polls it (every 16 ms: take the frames,
/// append them to the document, move the playhead): how long each poll takes and how much the
/// process grows.
fn flood_session(seconds: f64) {
    use std::time::Instant;

    fn rss_mib() -> f64 {
        let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
        let pages: f64 = statm
            .split_whitespace()
            .nth(1)
            .and_then(|p| p.parse().ok())
            .unwrap_or(0.0);
        pages * 4096.0 / (1 << 20) as f64
    }
    let (mut feed, addr) = udp_feed();
    let sample = anger_sample();
    // 108 frames at 25 fps: 0.432 s a pass at ten times the rate.
    let passes = (seconds / 0.432).ceil() as u32;
    let rss_before = rss_mib();
    let sender = std::thread::spawn(move || {
        let options = SendOptions {
            rate: 10.0,
            passes,
            ..SendOptions::default()
        };
        fbaview::live::send(&sample, &Endpoint::Udp(addr.to_string()), &options, |_| {})
            .expect("send")
    });
    let mut doc: Option<fbaview::ui::Document> = None;
    let mut polls: std::collections::VecDeque<Duration> = Default::default();
    let start = Instant::now();
    while feed.running() {
        let began = Instant::now();
        take_polled(&mut feed, &mut doc);
        black_box(feed.playhead(Instant::now(), Duration::ZERO));
        polls.push_back(began.elapsed());
        std::thread::sleep(Duration::from_millis(16));
    }
    let sent = sender.join().expect("sender");
    let mut ms: Vec<f64> = polls.iter().map(|d| d.as_secs_f64() * 1e3).collect();
    ms.sort_by(f64::total_cmp);
    let kept = doc
        .as_ref()
        .and_then(|d| d.animation.face.as_ref())
        .map_or(0, |f| f.len());
    eprintln!(
        "live flood: {} frames at 10x over UDP in {:.1} s; {} kept ({} beyond the cap), {} after \
         their time; {} polls of the feed (every 16 ms): p50 {:.3} ms, p99 {:.3} ms, max {:.3} ms; \
         process {:.0} MiB before, {:.0} MiB after",
        sent.frames,
        start.elapsed().as_secs_f64(),
        kept,
        feed.status.over_cap,
        feed.late_for_buffer(),
        ms.len(),
        ms[ms.len() / 2],
        ms[(ms.len() * 99 / 100).min(ms.len() - 1)],
        ms[ms.len() - 1],
        rss_before,
        rss_mib()
    );
}

fn playout(c: &mut Criterion) {
    latency_session(3);
    if let Some(s) = std::env::var("FBAVIEW_BENCH_FLOOD_S")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        flood_session(s);
    }
    use fbaview::live::playout::{Delay, Playout};
    let mut g = c.benchmark_group("live_playout");
    g.bench_function("arrive_and_playhead", |b| {
        let mut p = Playout::new(25.0, Delay::default());
        let mut n = 0u64;
        b.iter(|| {
            let t = n as f64 / 25.0 + 0.003;
            black_box(p.arrive(n, t));
            black_box(p.playhead(t + 0.01));
            n += 1;
        })
    });
    g.finish();
}

criterion_group!(benches, live, playout);
criterion_main!(benches);
