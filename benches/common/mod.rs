//! Deterministic in-memory `.fap` / `.bap` inputs shared by the benchmarks.
//!
//! A small LCG drives everything, so every run parses the same bytes.

#![allow(dead_code)] // each bench target uses a subset

/// Megabytes of input per format: 50 under `cargo bench`, 1 when the target runs as a test
/// (`cargo test --benches`, or `-- --test`). `FBAVIEW_BENCH_MB` overrides both.
pub fn input_megabytes() -> usize {
    if let Some(mb) = std::env::var("FBAVIEW_BENCH_MB")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        return mb;
    }
    let args: Vec<String> = std::env::args().collect();
    let bench = args.iter().any(|a| a == "--bench");
    let test = args.iter().any(|a| a == "--test");
    if bench && !test { 50 } else { 1 }
}

/// Knuth's MMIX LCG; the high 32 bits are the output.
pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Self {
        Lcg(seed)
    }

    pub fn next_u32(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 32) as u32
    }

    /// Uniform in `lo..=hi` (modulo bias is irrelevant here).
    pub fn range(&mut self, lo: i32, hi: i32) -> i32 {
        lo + (self.next_u32() % (hi - lo + 1) as u32) as i32
    }

    /// True with probability `1/n`.
    pub fn one_in(&mut self, n: u32) -> bool {
        self.next_u32().is_multiple_of(n)
    }
}

fn push_int(out: &mut Vec<u8>, v: i64) {
    let mut digits = [0u8; 20];
    let mut n = v.unsigned_abs();
    let mut i = digits.len();
    loop {
        i -= 1;
        digits[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 {
            break;
        }
    }
    if v < 0 {
        out.push(b'-');
    }
    out.extend_from_slice(&digits[i..]);
}

/// A generated file and how many frames it has.
pub struct Input {
    pub bytes: Vec<u8>,
    pub frames: usize,
}

/// Frames of `mask_len` entries until the body reaches `target` bytes; then the header
/// `<version> bench 25 <frames>` is put in front. `mask_for_frame` sets each frame's
/// mask, `value(entry, rng)` gives the value of an entry that is on.
fn generate(
    target: usize,
    version: &str,
    mask_len: usize,
    seed: u64,
    mut mask_for_frame: impl FnMut(&mut Lcg, &mut Vec<bool>),
    mut value: impl FnMut(usize, &mut Lcg) -> i64,
) -> Input {
    let mut rng = Lcg::new(seed);
    let mut body = Vec::with_capacity(target + 8192);
    let mut mask = vec![false; mask_len];
    let mut frames = 0usize;
    while body.len() < target {
        mask_for_frame(&mut rng, &mut mask);
        for (i, &on) in mask.iter().enumerate() {
            if i > 0 {
                body.push(b' ');
            }
            body.push(if on { b'1' } else { b'0' });
        }
        body.push(b'\n');
        push_int(&mut body, frames as i64);
        for (i, &on) in mask.iter().enumerate() {
            if on {
                body.push(b' ');
                push_int(&mut body, value(i, &mut rng));
            }
        }
        body.push(b'\n');
        frames += 1;
    }
    let mut bytes = format!("{version} bench 25 {frames}\n").into_bytes();
    bytes.extend_from_slice(&body);
    Input { bytes, frames }
}

/// A `.fap` of about `target` bytes: 68-entry masks with FAPs 1 and 2 off and the 66
/// low-level FAPs on, values in -1000..=1000; about one frame in 50 leaves out a random
/// quarter of the FAPs.
pub fn fap(target: usize) -> Input {
    generate(
        target,
        "2.1",
        68,
        0x00fa_9fa9,
        |rng, mask| {
            let partial = rng.one_in(50);
            for (i, m) in mask.iter_mut().enumerate() {
                *m = i >= 2 && !(partial && rng.one_in(4));
            }
        },
        |_, rng| i64::from(rng.range(-1000, 1000)),
    )
}

/// A `.bap` of about `target` bytes: 186-entry masks, all on, values in -200000..=200000.
pub fn bap(target: usize) -> Input {
    generate(
        target,
        "3.1",
        186,
        0x0ba9_ba9b,
        |_, mask| mask.iter_mut().for_each(|m| *m = true),
        |_, rng| i64::from(rng.range(-200_000, 200_000)),
    )
}
