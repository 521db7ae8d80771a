//! The adaptive arithmetic coder of FBA predictive mode (`docs/BITSTREAM.md` §3): the H.263
//! Annex E style 16-bit coder with adaptive frequency models, the FBA stuffing rule (a `1` after
//! 22 zeros) and the 14-bit rewind at the end of each run.
//!
//! Models are the standard's descending cumulative table exactly; the symbol search is a binary
//! search instead of the standard's linear scan from the top, which finds the same symbol.
//!
//! All interval arithmetic fits `u32`: an interval length is at most `TOP + 1 = 2^16` and a
//! total count at most `MAX_FREQ = 16383 < 2^14` (models have at most 3721 symbols, and the
//! halving keeps totals ≤ 16383), so products stay below 2^30.

use super::bits::{BitReader, BitWriter};

/// `Q1`, `Q2`, `Q3`, `TOP` (§3.1).
pub const Q1: u32 = 16384;
pub const Q2: u32 = 32768;
pub const Q3: u32 = 49152;
pub const TOP: u32 = 65535;
/// Cumulative-count limit that triggers the halving (§3.3).
pub const MAX_FREQ: u32 = 16383;
/// Zeros after which a `1` is stuffed (§3.4, §3.5).
pub const ZEROMAX: u32 = 22;
/// Bits the decoder rewinds at the end of a run (§3.4).
pub const REWIND: u64 = 14;

/// An adaptive frequency model over `n` symbols (symbol `s` stands for value `s + min`), kept as
/// the standard's descending cumulative table `cum` (§3.2: `cum[0]` is the total, `cum[n] = 0`,
/// symbol `s` owns `[cum[s+1], cum[s])`, so its frequency is `cum[s] − cum[s+1]`). Counts never
/// exceed `MAX_FREQ = 16383`, so they are stored as `u16`: a model of the typical size stays
/// within a few cache lines, which matters because every parameter has its own.
///
/// The table is followed by zeros up to a power of two of at least [`WINDOW`] entries, so that
/// the symbol search always ends in a whole window and the update works in whole chunks. The
/// padding is never counted (`cum[k] = 0` for `k >= n` stays 0).
#[derive(Debug, Clone)]
pub struct Model {
    cum: Vec<u16>,
    n: usize,
}

/// Entries the symbol search counts through at the end, after halving steps down to it.
const WINDOW: usize = 64;

impl Model {
    /// A uniform model of `n` symbols (§3.2: every frequency 1). `n` must be 1..=MAX_FREQ.
    pub fn new(n: usize) -> Self {
        let mut m = Model {
            cum: Vec::new(),
            n: 0,
        };
        m.reset(n);
        m
    }

    /// Makes this a uniform model of `n` symbols again, reusing its memory.
    pub fn reset(&mut self, n: usize) {
        assert!((1..=MAX_FREQ as usize).contains(&n), "model size {n}");
        let len = (n + 1).next_power_of_two().max(WINDOW);
        self.cum.clear();
        self.cum.resize(len, 0);
        for (j, c) in self.cum[..=n].iter_mut().enumerate() {
            *c = (n - j) as u16;
        }
        self.n = n;
    }

    /// Number of symbols.
    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// `cum[0]`, the total count.
    #[inline]
    pub fn total(&self) -> u32 {
        u32::from(self.cum[0])
    }

    /// `cum[s]`.
    #[inline]
    pub fn cum(&self, s: usize) -> u32 {
        u32::from(self.cum[s])
    }

    /// `freq[s] = cum[s] − cum[s+1]`.
    #[inline]
    pub fn freq(&self, s: usize) -> u32 {
        self.cum(s) - self.cum(s + 1)
    }

    /// The symbol `s` with `cum[s+1] <= c < cum[s]` (what the standard's `k = 1; while cum[k] > c:
    /// k += 1` finds, as `k - 1`): the number of `k` with `cum[k] > c`, less one, since `cum`
    /// descends. Halving steps (conditional moves) narrow it down to a window of [`WINDOW`]
    /// entries, which are then counted all at once: the search's latency is what limits the
    /// decoder (every symbol depends on the one before), and the count has the shortest.
    /// `c < total`, so `cum[0] > c`.
    #[inline(always)]
    #[cfg(test)]
    fn find(&self, c: u32) -> usize {
        self.find_scaled(c, c, 1)
    }

    /// [`Self::find`] for `c = floor(x / length)`: the first halving step compares
    /// `cum[k]·length > x` (the same as `cum[k] > c`), so that it need not wait for the division.
    #[inline(always)]
    fn find_scaled(&self, c: u32, x: u32, length: u32) -> usize {
        let lo = self.window_start(c, x, length);
        let window = self.cum[lo..]
            .first_chunk::<WINDOW>()
            .expect("the table is a whole number of windows");
        let c = c as i16;
        let above = window
            .iter()
            .fold(0u16, |n, &v| n + u16::from(v as i16 > c));
        lo + usize::from(above) - 1
    }

    /// The halving steps of [`Self::find_scaled`]: the start `lo` of the window with
    /// `cum[lo] > c` and `cum[lo + WINDOW] <= c` (or `lo + WINDOW` the end).
    #[inline(always)]
    fn window_start(&self, c: u32, x: u32, length: u32) -> usize {
        let cum = &self.cum[..];
        let mut half = cum.len() / 2;
        if half < WINDOW {
            return 0;
        }
        // The first step without c: cum[k] > c is cum[k]·length > x (cum[k] and c are whole,
        // c = floor(x / length)), products below 2^30.
        let mut lo = if u32::from(cum[half]) * length > x {
            half
        } else {
            0
        };
        half /= 2;
        // Counts are at most MAX_FREQ < 2^15 and c < total: comparing as i16 is exact, and is
        // what SSE2 compares.
        let c = c as i16;
        while half >= WINDOW {
            // lo + half < len (a power of two): the mask is a no-op the compiler can see.
            let mid = (lo + half) & (cum.len() - 1);
            lo = std::hint::select_unpredictable(cum[mid] as i16 > c, mid, lo);
            half /= 2;
        }
        lo
    }

    /// [`Self::find`] then [`Self::update`] of the symbol `s` found, in one pass over the
    /// window while no halving is due: the entries of the window above c are those of
    /// `k <= s` (cum descends), which the update counts, as all entries before the window.
    /// Returns `s`, `cum[s]` and `cum[s + 1]` as they were before the update.
    #[inline(always)]
    fn find_update(&mut self, c: u32, x: u32, length: u32) -> (usize, u32, u32) {
        if self.cum[0] == MAX_FREQ as u16 {
            let s = self.find_scaled(c, x, length);
            let (cum_s, cum_s1) = (self.cum(s), self.cum(s + 1));
            self.update(s);
            return (s, cum_s, cum_s1);
        }
        let lo = self.window_start(c, x, length);
        let (head, tail) = self.cum.split_at_mut(lo);
        let window = tail
            .first_chunk::<WINDOW>()
            .expect("the table is a whole number of windows");
        let c = c as i16;
        let above = window
            .iter()
            .fold(0u16, |n, &v| n + u16::from(v as i16 > c));
        // s - lo; s + 1 <= n < the table's length.
        let s = usize::from(above) - 1;
        let (cum_s, cum_s1) = (u32::from(window[s]), u32::from(tail[s + 1]));
        // The same comparisons again: the entries above c get their count.
        let window = tail
            .first_chunk_mut::<WINDOW>()
            .expect("the table is a whole number of windows");
        for v in window.iter_mut() {
            *v += u16::from(*v as i16 > c);
        }
        for window in head.chunks_exact_mut(WINDOW) {
            for v in window {
                *v += 1;
            }
        }
        (lo + s, cum_s, cum_s1)
    }

    /// The adaptation after coding `s` (§3.3): halve at `MAX_FREQ`, then count `s`.
    #[inline(always)]
    pub fn update(&mut self, s: usize) {
        if self.cum[0] == MAX_FREQ as u16 {
            self.halve();
        }
        // cum[0..=s] += 1, in whole windows: those below s + 1 entirely, then the one holding
        // s + 1 with a mask (it exists: s + 1 <= n < the padded length, a multiple of WINDOW).
        let full = (s + 1) / WINDOW;
        let rem = ((s + 1) % WINDOW) as i16;
        let (head, tail) = self.cum.split_at_mut(full * WINDOW);
        for window in head.chunks_exact_mut(WINDOW) {
            for c in window {
                *c += 1;
            }
        }
        if let Some(last) = tail.first_chunk_mut::<WINDOW>() {
            for (l, c) in last.iter_mut().enumerate() {
                *c += u16::from((l as i16) < rem);
            }
        }
    }

    /// freq[i] = (freq[i] + 1) / 2 from the top down, cum rebuilt as it goes.
    #[cold]
    fn halve(&mut self) {
        let mut above_old = 0u16;
        let mut c = 0u16;
        for i in (0..self.n).rev() {
            let old = self.cum[i];
            c += (old - above_old).div_ceil(2);
            above_old = old;
            self.cum[i] = c;
        }
    }
}

/// `RECIPROCALS[d] = ceil(2^63 / d)` for every possible total `d` (1..=MAX_FREQ; entry 0
/// unused), so that dividing by a model's total is a multiplication.
static RECIPROCALS: [u64; MAX_FREQ as usize + 1] = {
    let mut t = [0u64; MAX_FREQ as usize + 1];
    let mut d = 1;
    while d <= MAX_FREQ as usize {
        t[d] = (1u64 << 63).div_ceil(d as u64);
        d += 1;
    }
    t
};

/// `floor(length · cum / total)` for the `cum <= total` of one model, by a multiplication once
/// [`Self::new`] has scaled `length / total`: on the path from a symbol to the next that is one
/// multiplication after the symbol's `cum` is known, instead of two.
#[derive(Clone, Copy)]
struct Scale(u64);

impl Scale {
    /// `length / total · 2^32`, rounded up by less than 2 (`1 <= total <= MAX_FREQ`,
    /// `length <= 2^16`): with `RECIPROCALS[total] = (2^63 + e) / total`, `0 <= e < total`,
    /// `(length · 2^32) · RECIPROCALS[total] / 2^63` is at most `length · 2^32 / 2^63 < 2^-14`
    /// above `length · 2^32 / total`, so its floor is at most 1 below it, and adding 1 gives
    /// `length · 2^32 / total + δ`, `0 <= δ < 2`.
    #[inline(always)]
    fn new(length: u32, total: u32) -> Self {
        let a = u64::from(length) << 32;
        Scale(((u128::from(a) * u128::from(RECIPROCALS[total as usize])) >> 63) as u64 + 1)
    }

    /// `floor(length · cum / total)`: `cum · scale / 2^32` is the quotient plus
    /// `cum · δ / 2^32 < 2^15 / 2^32`, less than the `1 / total > 2^-14` by which a quotient
    /// that is not whole lies below the next integer (`cum · scale < 2^16 · 2^32 + 2^15` fits).
    #[inline(always)]
    fn of(self, cum: u32) -> u32 {
        ((u64::from(cum) * self.0) >> 32) as u32
    }
}

/// Why a symbol could not be decoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArithError {
    /// The code value left the coding interval: the stream is corrupt.
    OutOfInterval,
    /// The run's own bits go past the end of the data.
    Truncated,
}

/// The 64 bits of `data` from byte `at` on, big-endian; zeros past the end.
#[inline]
fn load_be(data: &[u8], at: usize) -> u64 {
    match data.get(at..).and_then(|rest| rest.first_chunk::<8>()) {
        Some(eight) => u64::from_be_bytes(*eight),
        None => {
            let mut word = [0u8; 8];
            if let Some(rest) = data.get(at..) {
                word[..rest.len()].copy_from_slice(rest);
            }
            u64::from_be_bytes(word)
        }
    }
}

/// The decoder state of one run (§3.4), keeping the raw bit positions needed for an exact
/// rewind past stuffing bits (§3.6).
///
/// A run reads its bits through a 64-bit view of the data of its own, and leaves the
/// [`BitReader`] alone until [`Self::end`] moves it to just after the run. Bits are taken from
/// the view in one go as long as no stuffing bit can lie among them: `clear` counts the raw
/// bits ahead for which that is known (no 22 zeros before any of them, and all in the view and
/// in the data). Beyond it the view is set up again at the current position, and where that
/// does not help, bits are taken one at a time with the stuffing rule, as the standard writes
/// it.
///
/// What every symbol touches ([`Hot`]) is five words and `Copy`, so that the loops over a run's
/// symbols ([`Self::decode_each`], [`Self::decode_uniform_each`]) keep it in registers: each
/// symbol depends on the one before, and a round trip through memory would lengthen that chain.
#[derive(Debug, Clone, Default)]
pub struct ArithDecoder {
    hot: Hot,
    cold: Cold,
}

/// The interval, the code value and what is left of the view.
///
/// The code value is kept as its offset from `low`: the standard's `code_value - low`, which is
/// all its symbol search and the interval test need. The renormalisation shifts low and the code
/// value alike (both lose the top bit low and high share, and in the underflow case both lose
/// Q1), so the offset just doubles and takes the incoming bit, while low and high keep their
/// bit 15 there: the offset saves that step on the path from one symbol to the next.
#[derive(Debug, Clone, Copy, Default)]
struct Hot {
    low: u32,
    high: u32,
    offset: u32,
    /// The raw bits of the view not taken yet, most significant first (zeros after the view).
    bits: u64,
    /// How many of them can be taken without the stuffing rule.
    clear: u32,
}

/// What only setting up the view, the stuffing rule, the end of the data and the rewind need.
#[derive(Debug, Clone, Default)]
struct Cold {
    run_start: u64,
    /// Logical indices of the bits that followed a removed stuffing bit.
    stuffed: Vec<u64>,
    /// Logical index of the first bit read past the end of the data.
    overrun_at: Option<u64>,
    /// The view as it was set up: its raw position, its bits, its `clear`, and the zero run
    /// that ended there (raw zeros since the last one or the start of the run).
    view_pos: u64,
    view_bits: u64,
    view_clear: u32,
    view_run: u32,
}

impl Hot {
    /// `n` (0..=31) raw bits at once; the caller has checked `n <= clear`.
    #[inline(always)]
    fn take_clear(&mut self, n: u32) -> u32 {
        // Two shifts, so that n = 0 gives 0.
        let bits = ((self.bits >> 1) >> (63 - n)) as u32;
        self.bits <<= n;
        self.clear -= n;
        bits
    }

    /// `n` (0..=31) logical bits, MSB first.
    #[inline(always)]
    fn take(&mut self, n: u32, r: &BitReader<'_>, cold: &mut Cold) -> u32 {
        if n <= self.clear {
            self.take_clear(n)
        } else {
            // By value, so that the state of a loop never has its address taken.
            let (hot, bits) = take_slow(*self, n, r, cold);
            *self = hot;
            bits
        }
    }

    /// `aa(model)` (see [`ArithDecoder::decode`]).
    #[inline(always)]
    fn decode(
        &mut self,
        model: &mut Model,
        adapt: bool,
        r: &BitReader<'_>,
        cold: &mut Cold,
    ) -> Result<usize, ArithError> {
        let total = model.total();
        // code in [low, high] (else the stream is corrupt), in one comparison: the offset is
        // code - low modulo 2^32.
        let offset = self.offset;
        let length = self.high - self.low + 1;
        if offset >= length {
            return Err(ArithError::OutOfInterval);
        }
        // The standard's scaled code value, (offset + 1)·total − 1 over length, below total
        // since offset < length.
        let x = offset * total + (total - 1);
        let c = x / length;
        let (s, cum_s, cum_s1) = if adapt {
            model.find_update(c, x, length)
        } else {
            let s = model.find_scaled(c, x, length);
            (s, model.cum(s), model.cum(s + 1))
        };
        self.narrow(length, total, cum_s, cum_s1, r, cold);
        Ok(s)
    }

    /// `aa()` with a fresh uniform model of `n` symbols (see
    /// [`ArithDecoder::decode_uniform`]).
    #[inline(always)]
    fn decode_uniform(
        &mut self,
        n: usize,
        r: &BitReader<'_>,
        cold: &mut Cold,
    ) -> Result<usize, ArithError> {
        let total = n as u32;
        let offset = self.offset;
        let length = self.high - self.low + 1;
        if offset >= length {
            return Err(ArithError::OutOfInterval);
        }
        // c < total, as in `decode`. cum[k] = n - k: the symbol s with cum[s+1] <= c < cum[s]
        // is n - 1 - c.
        let c = (offset * total + (total - 1)) / length;
        let s = (total - 1 - c) as usize;
        let cum_s = total - s as u32;
        self.narrow(length, total, cum_s, cum_s - 1, r, cold);
        Ok(s)
    }

    /// Narrows the interval to `[cum_s1, cum_s) / total` and renormalises (§3.4). The shifts
    /// of the standard's loop for which low and high share their top bit (its first two cases)
    /// are done together: all the leading bits they share go out at once, and as many code bits
    /// come in. The third case (underflow) is batched the same way.
    #[inline(always)]
    fn narrow(
        &mut self,
        length: u32,
        total: u32,
        cum_s: u32,
        cum_s1: u32,
        r: &BitReader<'_>,
        cold: &mut Cold,
    ) {
        let scale = Scale::new(length, total);
        let below = scale.of(cum_s1);
        let high = self.low + scale.of(cum_s) - 1;
        let low = self.low + below;
        let n = shift_count(low, high);
        // All n code bits come in at once. Low and high lose their top n bits but for bit 15,
        // which the underflow case keeps: that is where the loop ends, with low < Q2 <= high, so
        // it is 0 in low and 1 in high. Low takes in zeros, high ones; the offset from low just
        // shifts and takes the code bits (see `Hot`).
        let bits = self.take(n, r, cold);
        self.low = (low << n) & 0x7FFF;
        self.high = (((((u64::from(high) + 1) << n) - 1) & 0x7FFF) | 0x8000) as u32;
        self.offset = (self.offset.wrapping_sub(below) << n) | bits;
    }
}

/// How many times the standard's renormalisation loop (§3.4) shifts `low <= high < 2^16`:
/// first while they share their top bit (its first two cases), k times, k being their number
/// of equal leading bits; then while low is 01… and high 10… there (the underflow case), m
/// times, the number of positions right below the first differing one with low 1 and high 0.
/// Both counts depend on low and high only, so the code bits of all k + m shifts can come in at
/// once.
///
/// n = k + m in one leading-zero count: below the first differing bit p, `!low | high` is 0
/// exactly where low is 1 and high 0, so with everything from p up cleared its leading zeros
/// are k + 1 + m (the 16 − p positions from p up, then the run). Shifted one up with a 1 below,
/// so that a run to bit 0 stops there and low == high (no p: everything cleared) gives 16.
#[inline(always)]
fn shift_count(low: u32, high: u32) -> u32 {
    // p + 1, or 0 for low == high.
    let p1 = 31 - (((low ^ high) << 1) | 1).leading_zeros();
    let below_p = (1u32 << p1) - 1;
    let z = (((!low | high) << 1) | 1) & below_p;
    // A 17-bit count: z's 17 bits at the top of 32, and a 1 after them for z = 0 (17).
    ((z << 15) | 0x4000).leading_zeros() - 1
}

/// [`Hot::take`] past `clear`: the view set up again at the current position, and bit by bit
/// where that does not help.
#[inline(never)]
fn take_slow(mut hot: Hot, n: u32, r: &BitReader<'_>, cold: &mut Cold) -> (Hot, u32) {
    let (pos, run) = cold.position(&hot);
    cold.view(r, pos, run, &mut hot);
    if n <= hot.clear {
        let bits = hot.take_clear(n);
        return (hot, bits);
    }
    take_bitwise(hot, n, r, cold, pos, run)
}

/// [`take_slow`] where the view does not help (a stuffing bit may be due, or the data ends):
/// bit by bit from `pos`, where a zero run of `run` ends.
#[cold]
#[inline(never)]
fn take_bitwise(
    mut hot: Hot,
    n: u32,
    r: &BitReader<'_>,
    cold: &mut Cold,
    mut pos: u64,
    mut run: u32,
) -> (Hot, u32) {
    let mut v = 0;
    for _ in 0..n {
        v = (v << 1) | cold.next_bit(r, &mut pos, &mut run);
    }
    cold.view(r, pos, run, &mut hot);
    (hot, v)
}

impl Cold {
    /// The raw position of the next bit and the zero run that ends there.
    fn position(&self, hot: &Hot) -> (u64, u32) {
        let taken = self.view_clear - hot.clear;
        let pos = self.view_pos + u64::from(taken);
        let run = if taken == 0 {
            self.view_run
        } else {
            match self.view_bits >> (64 - taken) {
                0 => self.view_run + taken,
                last => last.trailing_zeros(),
            }
        };
        (pos, run)
    }

    /// Logical bits (stuffing removed) taken before raw position `pos` since the start of the
    /// run.
    fn logical(&self, pos: u64) -> u64 {
        pos - self.run_start - self.stuffed.len() as u64
    }

    /// Sets the view up at raw position `pos`, where a zero run of `run` ends.
    fn view(&mut self, r: &BitReader<'_>, pos: u64, run: u32, hot: &mut Hot) {
        let bits = load_be(r.data(), (pos >> 3) as usize) << (pos & 7);
        let avail = 64 - (pos & 7) as u32;
        // The first position ahead with 22 or more zeros before it: inside the view (22 zeros
        // at i..i+22 make i + 22 one; the zeros after the view can only make it later than
        // `avail`) ...
        let z = !bits;
        let r2 = z & (z << 1);
        let r4 = r2 & (r2 << 2);
        let r8 = r4 & (r4 << 4);
        let r16 = r8 & (r8 << 8);
        let r22 = r16 & (r4 << 16) & (r2 << 20);
        let in_view = if r22 == 0 {
            u32::MAX
        } else {
            r22.leading_zeros() + ZEROMAX
        };
        // ... or where the zero run, continued by the view's leading zeros, reaches 22.
        let from_run = if run >= ZEROMAX {
            0
        } else if bits.leading_zeros() >= ZEROMAX - run {
            ZEROMAX - run
        } else {
            u32::MAX
        };
        let to_end = r.len_bits().saturating_sub(pos).min(64) as u32;
        let clear = in_view.min(from_run).min(avail).min(to_end);
        self.view_pos = pos;
        self.view_bits = bits;
        self.view_clear = clear;
        self.view_run = run;
        hot.bits = bits;
        hot.clear = clear;
    }

    /// One logical bit at raw position `pos` after a zero run of `run`, both moved on: removes
    /// a stuffed `1` after 22 zeros. A `0` where a stuffed `1` belongs is taken as data: it can
    /// only occur in the look-ahead past the run's end (§3.6), which the rewind discards.
    fn next_bit(&mut self, r: &BitReader<'_>, pos: &mut u64, run: &mut u32) -> u32 {
        let raw_bit = |pos: &mut u64| {
            let p = *pos;
            *pos += 1;
            r.data()
                .get((p >> 3) as usize)
                .map_or(0, |&b| u32::from(b >> (7 - (p & 7) as u32)) & 1)
        };
        let logical = self.logical(*pos);
        let mut b = raw_bit(pos);
        if *run == ZEROMAX && b == 1 {
            self.stuffed.push(logical);
            b = raw_bit(pos);
            *run = u32::from(b == 0);
        } else if b == 0 {
            *run += 1;
        } else {
            *run = 0;
        }
        if self.overrun_at.is_none() && *pos > r.len_bits() {
            self.overrun_at = Some(logical);
        }
        b
    }
}

impl ArithDecoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// The raw bit position (in the data) of the next bit of the run; where a symbol that
    /// fails to decode starts (it takes no bits).
    pub fn pos(&self) -> u64 {
        self.cold.position(&self.hot).0
    }

    /// `aa_reset()`: starts a run, reading 16 bits.
    pub fn reset(&mut self, r: &mut BitReader<'_>) {
        let cold = &mut self.cold;
        cold.run_start = r.pos();
        cold.stuffed.clear();
        cold.overrun_at = None;
        let mut hot = Hot {
            low: 0,
            high: TOP,
            ..Hot::default()
        };
        cold.view(r, r.pos(), 0, &mut hot);
        // The code value's offset from low = 0.
        hot.offset = hot.take(16, r, cold);
        self.hot = hot;
    }

    /// `aa(model)`: decodes one symbol; adapts the model when `adapt` is set (P-models).
    #[inline]
    pub fn decode(
        &mut self,
        model: &mut Model,
        adapt: bool,
        r: &mut BitReader<'_>,
    ) -> Result<usize, ArithError> {
        self.hot.decode(model, adapt, r, &mut self.cold)
    }

    /// `aa()` with a fresh uniform model of `n` symbols (an I-frame model, used once): the same
    /// bits as [`Self::decode`] on `Model::new(n)`, without building the model.
    #[inline]
    pub fn decode_uniform(&mut self, n: usize, r: &mut BitReader<'_>) -> Result<usize, ArithError> {
        self.hot.decode_uniform(n, r, &mut self.cold)
    }

    /// [`Self::decode`] with adaptation for each item in turn, on the model `model` finds in
    /// it, handing the symbol to `got`. Stops at the first error, [`Self::pos`] then being
    /// where the failing symbol starts.
    #[inline(always)]
    pub fn decode_each<T>(
        &mut self,
        r: &BitReader<'_>,
        items: &mut [T],
        model: impl Fn(&mut T) -> &mut Model,
        mut got: impl FnMut(&mut T, usize),
    ) -> Result<(), ArithError> {
        let mut hot = self.hot;
        let mut result = Ok(());
        for item in items {
            match hot.decode(model(item), true, r, &mut self.cold) {
                Ok(s) => got(item, s),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.hot = hot;
        result
    }

    /// [`Self::decode_uniform`] for each item in turn, of the size `size` finds in it (see
    /// [`Self::decode_each`]).
    #[inline(always)]
    pub fn decode_uniform_each<T>(
        &mut self,
        r: &BitReader<'_>,
        items: &mut [T],
        size: impl Fn(&T) -> usize,
        mut got: impl FnMut(&mut T, usize),
    ) -> Result<(), ArithError> {
        let mut hot = self.hot;
        let mut result = Ok(());
        for item in items {
            match hot.decode_uniform(size(item), r, &mut self.cold) {
                Ok(s) => got(item, s),
                Err(e) => {
                    result = Err(e);
                    break;
                }
            }
        }
        self.hot = hot;
        result
    }

    /// `aa_end()`: rewinds the reader to just after the run: 14 logical bits before the
    /// decoder's position, counted in raw bits (stuffing included). Fails when a bit of the run
    /// itself (not of the look-ahead) lay past the end of the data.
    pub fn end(&mut self, r: &mut BitReader<'_>) -> Result<(), ArithError> {
        // The reader catches up with the run (its look-ahead included) first.
        let pos = self.pos();
        r.seek(pos);
        if pos > r.len_bits() {
            r.mark_read_past_end();
        }
        let cold = &self.cold;
        let keep = cold.logical(pos) - REWIND;
        if cold.overrun_at.is_some_and(|i| i < keep) {
            return Err(ArithError::Truncated);
        }
        let stuffed_before = cold.stuffed.iter().filter(|&&i| i < keep).count() as u64;
        r.seek(cold.run_start + keep + stuffed_before);
        Ok(())
    }

    /// One logical bit, as the slow path takes them (for the tests).
    #[cfg(test)]
    fn next_bit(&mut self, r: &BitReader<'_>) -> u32 {
        let (mut pos, mut run) = self.cold.position(&self.hot);
        let b = self.cold.next_bit(r, &mut pos, &mut run);
        self.cold.view(r, pos, run, &mut self.hot);
        b
    }
}

/// The encoder state (§3.5). It persists across runs; `flush` returns it to the start state.
#[derive(Debug, Clone)]
pub struct ArithEncoder {
    low: u32,
    high: u32,
    pending: u32,
    zerorun: u32,
}

impl Default for ArithEncoder {
    fn default() -> Self {
        ArithEncoder {
            low: 0,
            high: TOP,
            pending: 0,
            zerorun: 0,
        }
    }
}

impl ArithEncoder {
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn put_bit(&mut self, w: &mut BitWriter, b: u32) {
        if self.zerorun == ZEROMAX {
            w.put_bit(1);
            self.zerorun = 0;
        }
        w.put_bit(b);
        self.zerorun = if b == 1 { 0 } else { self.zerorun + 1 };
    }

    #[inline]
    fn emit(&mut self, w: &mut BitWriter, b: u32) {
        self.put_bit(w, b);
        while self.pending > 0 {
            self.put_bit(w, b ^ 1);
            self.pending -= 1;
        }
    }

    /// `AR_Encode`: codes symbol `s`; adapts the model when `adapt` is set.
    #[inline]
    pub fn encode(&mut self, w: &mut BitWriter, model: &mut Model, s: usize, adapt: bool) {
        let total = model.total();
        let cum_s = model.cum(s);
        let cum_s1 = model.cum(s + 1);
        self.narrow(w, total, cum_s, cum_s1);
        if adapt {
            model.update(s);
        }
    }

    /// `AR_Encode` with a fresh uniform model of `n` symbols (an I-frame model, used once).
    #[inline]
    pub fn encode_uniform(&mut self, w: &mut BitWriter, n: usize, s: usize) {
        let total = n as u32;
        let cum_s = total - s as u32;
        self.narrow(w, total, cum_s, cum_s - 1);
    }

    /// Narrows the interval and renormalises (§3.5). As in the decoder, the shifts for which
    /// low and high share their top bit go out together: the first through `emit` (it settles
    /// the pending underflow bits), the rest as plain bits.
    #[inline(always)]
    fn narrow(&mut self, w: &mut BitWriter, total: u32, cum_s: u32, cum_s1: u32) {
        let length = self.high - self.low + 1;
        let scale = Scale::new(length, total);
        self.high = self.low + scale.of(cum_s) - 1;
        self.low += scale.of(cum_s1);
        let k = (self.low ^ self.high)
            .leading_zeros()
            .saturating_sub(16)
            .min(16);
        if k > 0 {
            let bits = self.low >> (16 - k);
            self.emit(w, bits >> (k - 1));
            if k > 1 {
                self.put_bits(w, bits & ((1 << (k - 1)) - 1), k - 1);
            }
            self.low = (self.low << k) & 0xFFFF;
            self.high = ((self.high << k) | ((1 << k) - 1)) & 0xFFFF;
        }
        // The underflow case, as in the decoder: bit 14 goes, bit 15 stays, one pending bit each.
        let m = (((self.low & !self.high) & 0x7FFF) << 17)
            .leading_ones()
            .min(15);
        if m > 0 {
            self.pending += m;
            let keep = |x: u32| (x & 0x8000) | ((x << m) & 0x7FFF);
            self.low = keep(self.low);
            self.high = keep(self.high) | ((1 << m) - 1);
        }
    }

    /// `n` (1..=15) bits through the stuffing rule: at once when no stuffing can fall among them.
    #[inline(always)]
    fn put_bits(&mut self, w: &mut BitWriter, bits: u32, n: u32) {
        let lead = (bits << (32 - n)).leading_zeros().min(n);
        // A stuffing bit is due before a bit when 22 zeros precede it; only the zeros at the
        // front of `bits` can extend the current run that far (a one restarts it, n < 22).
        if self.zerorun + lead < ZEROMAX {
            w.put_bits(bits, n);
            self.zerorun = if bits == 0 {
                self.zerorun + n
            } else {
                bits.trailing_zeros()
            };
        } else {
            for i in (0..n).rev() {
                self.put_bit(w, (bits >> i) & 1);
            }
        }
    }

    /// `encoder_flush`: ends a run (2 bits plus pending ones).
    pub fn flush(&mut self, w: &mut BitWriter) {
        self.pending += 1;
        let b = u32::from(self.low >= Q1);
        self.emit(w, b);
        self.low = 0;
        self.high = TOP;
        self.zerorun = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A reference model exactly as §3.2-3.3 write it (descending `cum`, linear updates).
    struct NaiveModel {
        freq: Vec<u32>,
        cum: Vec<u32>,
    }

    impl NaiveModel {
        fn new(n: usize) -> Self {
            NaiveModel {
                freq: vec![1; n],
                cum: (0..=n).map(|j| (n - j) as u32).collect(),
            }
        }
        fn update(&mut self, s: usize) {
            let n = self.freq.len();
            if self.cum[0] == MAX_FREQ {
                let mut c = 0;
                for i in (0..n).rev() {
                    self.freq[i] = self.freq[i].div_ceil(2);
                    c += self.freq[i];
                    self.cum[i] = c;
                }
                self.cum[n] = 0;
            }
            self.freq[s] += 1;
            for i in 0..=s {
                self.cum[i] += 1;
            }
        }
    }

    fn lcg(seed: &mut u64) -> u64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        *seed >> 33
    }

    #[test]
    fn model_matches_the_standards_table_through_halvings() {
        let mut seed = 7;
        for n in [1usize, 2, 3, 7, 64, 121, 1201, 3721] {
            let mut a = Model::new(n);
            let mut b = NaiveModel::new(n);
            for step in 0..40_000 {
                // Skewed towards the middle, as P residuals are.
                let s = ((lcg(&mut seed) as usize % n) + n / 2) / 2 % n;
                a.update(s);
                b.update(s);
                if step % 997 == 0 {
                    for k in 0..=n {
                        assert_eq!(a.cum(k), b.cum[k], "n={n} k={k} step={step}");
                        if k < n {
                            assert_eq!(a.freq(k), b.freq[k]);
                        }
                    }
                }
                // The search agrees with the standard's `while cum[k] > c` scan.
                let c = (lcg(&mut seed) as u32) % b.cum[0];
                let mut k = 1;
                while b.cum[k] > c {
                    k += 1;
                }
                assert_eq!(a.find(c), k - 1);
                // Every c, for the small models (their edges included).
                if n <= 121 && step % 101 == 0 {
                    for c in 0..b.cum[0] {
                        let k = (1..=n).find(|&k| b.cum[k] <= c).unwrap();
                        assert_eq!(a.find(c), k - 1, "n={n} c={c}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_shift_count_is_the_standards_loop() {
        // The loop of §3.4, one shift at a time.
        let standard = |mut low: u32, mut high: u32| {
            let mut n = 0;
            loop {
                if high < Q2 {
                } else if low >= Q2 {
                    low -= Q2;
                    high -= Q2;
                } else if low >= Q1 && high < Q3 {
                    low -= Q1;
                    high -= Q1;
                } else {
                    return n;
                }
                low *= 2;
                high = 2 * high + 1;
                n += 1;
            }
        };
        // Every pair for some lows (checked for all 2^31 pairs once), random pairs for the rest.
        let mut seed = 29;
        for low in (0..65536u32)
            .step_by(257)
            .chain([0, 1, 16383, 16384, 32767, 32768, 65535])
        {
            for high in low..65536 {
                assert_eq!(shift_count(low, high), standard(low, high), "{low} {high}");
            }
        }
        for _ in 0..1_000_000 {
            let a = (lcg(&mut seed) as u32) & 0xFFFF;
            let b = (lcg(&mut seed) as u32) & 0xFFFF;
            let (low, high) = (a.min(b), a.max(b));
            assert_eq!(shift_count(low, high), standard(low, high), "{low} {high}");
        }
    }

    #[test]
    fn the_fused_search_and_update_equals_the_two() {
        let mut seed = 23;
        for n in [1usize, 2, 63, 64, 65, 121, 127, 128, 129, 700, 3721] {
            let mut a = Model::new(n);
            let mut b = Model::new(n);
            for step in 0..30_000 {
                let c = (lcg(&mut seed) as u32) % a.total();
                // Skewed towards the middle, as P residuals are (so that halvings come).
                let c = if step % 3 == 0 {
                    c
                } else {
                    (c + a.total() / 2) / 2
                };
                let s = a.find(c);
                // Every interval length and offset that give this c.
                let length = 1 + (lcg(&mut seed) as u32) % 65536;
                let x = c * length + (lcg(&mut seed) as u32) % length;
                assert_eq!(a.find_scaled(c, x, length), s, "n={n} step={step}");
                let want = (s, a.cum(s), a.cum(s + 1));
                a.update(s);
                assert_eq!(b.find_update(c, x, length), want, "n={n} step={step}");
                assert_eq!(a.cum, b.cum, "n={n} step={step}");
            }
        }
    }

    fn round_trip(symbols: &[(usize, usize)], adapt: bool) -> (Vec<u8>, u64) {
        // (model size, symbol) pairs coded in one run, followed by a fixed-length 7-bit field.
        let mut w = BitWriter::new();
        let mut enc = ArithEncoder::new();
        let mut models: Vec<Model> = symbols.iter().map(|&(n, _)| Model::new(n)).collect();
        for (m, &(_, s)) in models.iter_mut().zip(symbols) {
            enc.encode(&mut w, m, s, adapt);
        }
        enc.flush(&mut w);
        let run_bits = w.len_bits();
        w.put_bits(0b101_0101, 7);
        let bytes = w.into_bytes();

        let mut r = BitReader::new(&bytes);
        let mut dec = ArithDecoder::new();
        dec.reset(&mut r);
        let mut models: Vec<Model> = symbols.iter().map(|&(n, _)| Model::new(n)).collect();
        for (m, &(_, s)) in models.iter_mut().zip(symbols) {
            assert_eq!(dec.decode(m, adapt, &mut r), Ok(s));
        }
        dec.end(&mut r).unwrap();
        assert_eq!(r.pos(), run_bits, "rewind lands just after the run");
        assert_eq!(r.read_bits(7), 0b101_0101);
        (bytes, run_bits)
    }

    #[test]
    fn the_scaled_division_is_exact() {
        let mut seed = 9;
        let lengths = [1, 2, 3, 16384, 16385, 32768, 65535, 65536];
        for total in (1..=MAX_FREQ)
            .step_by(7)
            .chain([1, 2, 3, 4095, 4096, 16382, 16383])
        {
            let check = |length: u32, cum: u32| {
                let want = (u64::from(length) * u64::from(cum) / u64::from(total)) as u32;
                assert_eq!(
                    Scale::new(length, total).of(cum),
                    want,
                    "{length}·{cum}/{total}"
                );
            };
            for &length in &lengths {
                for cum in [0, 1, total / 2, total - 1, total] {
                    check(length, cum);
                }
            }
            for _ in 0..200 {
                let length = 1 + (lcg(&mut seed) as u32) % 65536;
                check(length, (lcg(&mut seed) as u32) % (total + 1));
            }
        }
    }

    #[test]
    fn uniform_coding_equals_a_fresh_model() {
        let mut seed = 5;
        let syms: Vec<(usize, usize)> = (0..500)
            .map(|_| {
                let n = 1 + (lcg(&mut seed) % 3721) as usize;
                (n, (lcg(&mut seed) as usize) % n)
            })
            .collect();
        let (with_models, _) = round_trip(&syms, false);
        let mut w = BitWriter::new();
        let mut enc = ArithEncoder::new();
        for &(n, s) in &syms {
            enc.encode_uniform(&mut w, n, s);
        }
        enc.flush(&mut w);
        w.put_bits(0b101_0101, 7);
        assert_eq!(w.into_bytes(), with_models);
        let mut r = BitReader::new(&with_models);
        let mut dec = ArithDecoder::new();
        dec.reset(&mut r);
        for &(n, s) in &syms {
            assert_eq!(dec.decode_uniform(n, &mut r), Ok(s));
        }
    }

    #[test]
    fn an_empty_run_is_exactly_two_bits() {
        let (bytes, bits) = round_trip(&[], false);
        assert_eq!(bits, 2);
        assert_eq!(bytes[0] >> 6, 0b01);
    }

    #[test]
    fn random_runs_round_trip() {
        let mut seed = 11;
        for trial in 0..300 {
            let len = (lcg(&mut seed) % 200) as usize;
            let syms: Vec<(usize, usize)> = (0..len)
                .map(|_| {
                    let n = 1 + (lcg(&mut seed) % 3721) as usize;
                    // Biased: mostly the top symbol (long runs of zeros in the output).
                    let s = if lcg(&mut seed).is_multiple_of(4) {
                        (lcg(&mut seed) as usize) % n
                    } else {
                        0
                    };
                    (n, s)
                })
                .collect();
            round_trip(&syms, trial % 2 == 0);
        }
    }

    /// The run's bits as the standard reads them: one at a time through the reader, a zero
    /// count, a stuffed `1` removed after exactly 22 zeros.
    struct NaiveBits {
        zerorun: u32,
        logical: u64,
        stuffed: Vec<u64>,
        overrun_at: Option<u64>,
    }

    impl NaiveBits {
        fn bit(&mut self, r: &mut BitReader<'_>) -> u32 {
            let mut b = r.read_bit();
            if self.zerorun == ZEROMAX && b == 1 {
                self.stuffed.push(self.logical);
                b = r.read_bit();
                self.zerorun = u32::from(b == 0);
            } else if b == 0 {
                self.zerorun += 1;
            } else {
                self.zerorun = 0;
            }
            if self.overrun_at.is_none() && r.pos() > r.len_bits() {
                self.overrun_at = Some(self.logical);
            }
            self.logical += 1;
            b
        }
    }

    #[test]
    fn the_window_takes_the_bits_the_standard_reads() {
        // Data with long zero runs (stuffing sites and 0s where a stuffed 1 belongs), runs
        // starting at any bit, takes of 0..=31 bits, into the zeros past the end.
        let mut seed = 17;
        for trial in 0..3000 {
            let len = 1 + (lcg(&mut seed) % 40) as usize;
            let data: Vec<u8> = (0..len)
                .map(|_| match lcg(&mut seed) % 4 {
                    0 => lcg(&mut seed) as u8,
                    1 => 1 << (lcg(&mut seed) % 8),
                    _ => 0,
                })
                .collect();
            let start = lcg(&mut seed) % (len as u64 * 8);
            let mut naive_r = BitReader::new(&data);
            naive_r.seek(start);
            let mut naive = NaiveBits {
                zerorun: 0,
                logical: 0,
                stuffed: Vec::new(),
                overrun_at: None,
            };
            let r = BitReader::new(&data);
            let mut cold = Cold {
                run_start: start,
                ..Cold::default()
            };
            let mut hot = Hot::default();
            cold.view(&r, start, 0, &mut hot);
            for _ in 0..(lcg(&mut seed) % 40) {
                let n = (lcg(&mut seed) % 32) as u32;
                let want = (0..n).fold(0, |v, _| (v << 1) | naive.bit(&mut naive_r));
                assert_eq!(hot.take(n, &r, &mut cold), want, "trial {trial}");
                let (pos, _) = cold.position(&hot);
                assert_eq!(pos, naive_r.pos(), "trial {trial}");
                assert_eq!(cold.logical(pos), naive.logical, "trial {trial}");
                assert_eq!(cold.stuffed, naive.stuffed, "trial {trial}");
                assert_eq!(cold.overrun_at, naive.overrun_at, "trial {trial}");
            }
        }
    }

    /// The stuffing rule at the bit level: after exactly 22 zeros the encoder inserts a `1`
    /// before the next bit, never after 21.
    #[test]
    fn stuffing_after_exactly_22_zeros_and_not_21() {
        for zeros in [21u32, 22] {
            let mut w = BitWriter::new();
            let mut enc = ArithEncoder::new();
            for _ in 0..zeros {
                enc.put_bit(&mut w, 0);
            }
            enc.put_bit(&mut w, 0);
            let bits = w.len_bits();
            let bytes = w.into_bytes();
            let mut r = BitReader::new(&bytes);
            let raw: Vec<u32> = (0..bits).map(|_| r.read_bit()).collect();
            if zeros == 21 {
                assert_eq!(bits, 22);
                assert!(raw.iter().all(|&b| b == 0));
            } else {
                assert_eq!(bits, 24);
                assert_eq!(raw[22], 1, "stuffed one after 22 zeros");
                assert_eq!(raw[23], 0);
            }
            // The decoder removes it again.
            let r = BitReader::new(&bytes);
            let mut dec = ArithDecoder::new();
            let logical: Vec<u32> = (0..=zeros).map(|_| dec.next_bit(&r)).collect();
            assert!(logical.iter().all(|&b| b == 0));
            assert_eq!(dec.pos(), bits);
        }
    }

    #[test]
    fn runs_full_of_zeros_stuff_and_rewind_exactly() {
        // Many top symbols of a big skewed model produce long zero runs; check stuffing sites
        // occur and the rewind stays exact.
        let mut seed = 3;
        let mut sites = 0;
        for _ in 0..200 {
            let n = 2 + (lcg(&mut seed) % 50) as usize;
            let syms: Vec<(usize, usize)> = (0..(lcg(&mut seed) % 300) as usize)
                .map(|_| (n, n - 1))
                .collect();
            let (bytes, bits) = round_trip(&syms, true);
            let mut r = BitReader::new(&bytes);
            let mut zeros = 0;
            for _ in 0..bits {
                if r.read_bit() == 0 {
                    zeros += 1;
                    assert!(zeros <= 22);
                } else {
                    if zeros == 22 {
                        sites += 1;
                    }
                    zeros = 0;
                }
            }
        }
        assert!(sites > 0, "the test must exercise stuffing");
    }
}
