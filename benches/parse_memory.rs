//! Peak heap while parsing ~50 MB `.fap` / `.bap` streams, measured with a counting global
//! allocator. `cargo bench --bench parse_memory` (see `docs/PERFORMANCE.md`).
//!
//! The input is generated first; the counters are reset; then the bytes are parsed through a
//! `BufReader` as a stream, so the input itself is not counted (the reader's 64 KiB buffer is).
//! Two peaks are reported:
//! - *live*: the most bytes allocated at any moment, counting a `realloc` as freeing the old
//!   block and allocating the new one at once (true when the allocator grows in place or with
//!   `mremap`, as glibc does for large blocks);
//! - *transient*: as live, but a `realloc` counts old and new block together, as when the
//!   allocator has to copy (the worst case).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::BufReader;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

struct Counting;

static CURRENT: AtomicUsize = AtomicUsize::new(0);
static PEAK_LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK_TRANSIENT: AtomicUsize = AtomicUsize::new(0);

fn grew(now: usize, transient: usize) {
    PEAK_LIVE.fetch_max(now, Relaxed);
    PEAK_TRANSIENT.fetch_max(transient.max(now), Relaxed);
}

// SAFETY: every call is forwarded to `System` unchanged; only counters are updated.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(layout.size(), Relaxed) + layout.size();
            grew(now, now);
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            let now = CURRENT.fetch_add(layout.size(), Relaxed) + layout.size();
            grew(now, now);
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) };
        CURRENT.fetch_sub(layout.size(), Relaxed);
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            let old = layout.size();
            let before = CURRENT.load(Relaxed);
            if new_size >= old {
                let now = CURRENT.fetch_add(new_size - old, Relaxed) + (new_size - old);
                grew(now, before + new_size);
            } else {
                CURRENT.fetch_sub(old - new_size, Relaxed);
                grew(before, before + new_size);
            }
        }
        p
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn reset() -> usize {
    let now = CURRENT.load(Relaxed);
    PEAK_LIVE.store(now, Relaxed);
    PEAK_TRANSIENT.store(now, Relaxed);
    now
}

fn mb(b: usize) -> f64 {
    b as f64 / 1e6
}

fn measure(label: &str, input: &common::Input, parse: impl FnOnce(&[u8]) -> fbaview::anim::Track) {
    let base = reset();
    let track = parse(&input.bytes);
    let live = PEAK_LIVE.load(Relaxed) - base;
    let transient = PEAK_TRANSIENT.load(Relaxed) - base;
    let retained = CURRENT.load(Relaxed) - base;
    let values = track.value_bytes();
    println!(
        "{label}: input {:.1} MB, {} frames, {} distinct masks",
        mb(input.bytes.len()),
        track.len(),
        track.distinct_masks()
    );
    println!(
        "  stored value bytes (value_bytes)  {:>10.2} MB",
        mb(values)
    );
    println!(
        "  track heap (heap_bytes)           {:>10.2} MB  ({:.3}x values)",
        mb(track.heap_bytes()),
        track.heap_bytes() as f64 / values as f64
    );
    println!(
        "  retained after parse (all heap)   {:>10.2} MB  ({:.3}x values)",
        mb(retained),
        retained as f64 / values as f64
    );
    println!(
        "  peak during parse, live           {:>10.2} MB  ({:.3}x values)",
        mb(live),
        live as f64 / values as f64
    );
    println!(
        "  peak during parse, transient      {:>10.2} MB  ({:.3}x values)",
        mb(transient),
        transient as f64 / values as f64
    );
}

/// The input with the header's frame count replaced by 0.
fn unannounced(bytes: &[u8]) -> Vec<u8> {
    let eol = bytes.iter().position(|&b| b == b'\n').expect("header line");
    let header = std::str::from_utf8(&bytes[..eol]).expect("ASCII header");
    let (fields, _) = header.rsplit_once(' ').expect("header fields");
    let mut out = format!("{fields} 0").into_bytes();
    out.extend_from_slice(&bytes[eol..]);
    out
}

fn main() {
    let size = common::input_megabytes() << 20;
    let fap_in = common::fap(size);
    measure("fap", &fap_in, |bytes| {
        fbaview::formats::fap::read_fap(BufReader::with_capacity(1 << 16, bytes), "bench.fap")
            .expect("generated .fap parses")
            .value
            .face
            .expect("face track")
    });
    // The same frames under a header that announces none: the reader gets no size hint, and
    // the value store grows by doubling.
    let unhinted = common::Input {
        bytes: unannounced(&fap_in.bytes),
        frames: fap_in.frames,
    };
    drop(fap_in);
    measure("fap, header claims 0 frames", &unhinted, |bytes| {
        fbaview::formats::fap::read_fap(BufReader::with_capacity(1 << 16, bytes), "bench.fap")
            .expect("generated .fap parses")
            .value
            .face
            .expect("face track")
    });
    drop(unhinted);
    let bap_in = common::bap(size);
    measure("bap", &bap_in, |bytes| {
        fbaview::formats::bap::read_bap(BufReader::with_capacity(1 << 16, bytes), "bench.bap")
            .expect("generated .bap parses")
            .value
            .body
            .expect("body track")
    });
}
