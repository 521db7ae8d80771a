//! The adaptive arithmetic coder of FBA predictive mode (`fba-bitstream.md` §3): the H.263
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
#[derive(Debug, Clone)]
pub struct Model {
    cum: Vec<u16>,
}

impl Model {
    /// A uniform model of `n` symbols (§3.2: every frequency 1). `n` must be 1..=MAX_FREQ.
    pub fn new(n: usize) -> Self {
        assert!((1..=MAX_FREQ as usize).contains(&n), "model size {n}");
        Model {
            cum: (0..=n).map(|j| (n - j) as u16).collect(),
        }
    }

    /// Number of symbols.
    pub fn len(&self) -> usize {
        self.cum.len() - 1
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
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

    /// The symbol `s` with `cum[s+1] <= c < cum[s]` where `c = floor(x / length)` (what the
    /// standard's `k = 1; while cum[k] > c: k += 1` finds, as `k - 1`), without dividing:
    /// `cum[k] > c` is `cum[k]·length > x`. A binary search with conditional moves: the symbols
    /// are as unpredictable as the data, so a search without data-dependent branches is faster
    /// than walking, even from the most frequent symbol.
    #[inline]
    fn find_scaled(&self, x: u32, length: u32) -> usize {
        // Binary search for the last k with cum[k]·length > x, branch-free: P(0) holds
        // (x < total·length) and P(n) does not (cum[n] = 0).
        let mut lo = 0usize;
        let mut size = self.cum.len();
        while size > 1 {
            let half = size / 2;
            let mid = lo + half;
            lo = if u32::from(self.cum[mid]) * length > x {
                mid
            } else {
                lo
            };
            size -= half;
        }
        lo
    }

    /// The adaptation after coding `s` (§3.3): halve at `MAX_FREQ`, then count `s`.
    #[inline]
    pub fn update(&mut self, s: usize) {
        if self.cum[0] == MAX_FREQ as u16 {
            // freq[i] = (freq[i] + 1) / 2 from the top down, cum rebuilt as it goes.
            let mut above_old = 0u16;
            let mut c = 0u16;
            for i in (0..self.len()).rev() {
                let old = self.cum[i];
                c += (old - above_old).div_ceil(2);
                above_old = old;
                self.cum[i] = c;
            }
        }
        // cum[0..=s] += 1: a contiguous run the compiler vectorises.
        for c in &mut self.cum[..=s] {
            *c += 1;
        }
    }
}

/// `RECIPROCALS[d] = floor((2^64 - 1) / d) + 1` for every possible total `d` (2..=MAX_FREQ;
/// entries 0 and 1 unused), so that dividing by a model's total is a multiplication.
static RECIPROCALS: [u64; MAX_FREQ as usize + 1] = {
    let mut t = [0u64; MAX_FREQ as usize + 1];
    let mut d = 2;
    while d <= MAX_FREQ as usize {
        t[d] = u64::MAX / d as u64 + 1;
        d += 1;
    }
    t
};

/// `floor(a / d)` for a total `1 <= d <= MAX_FREQ`, exact for `a < 2^32`: `a · RECIPROCALS[d] /
/// 2^64` is at most `a / 2^64 < 2^-32` above `a / d`, while a quotient that is not whole lies at
/// least `1/d > 2^-32` below the next integer.
#[inline(always)]
fn div_total(a: u32, d: u32) -> u32 {
    if d == 1 {
        a
    } else {
        ((u128::from(a) * u128::from(RECIPROCALS[d as usize])) >> 64) as u32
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

/// The decoder state of one run (§3.4), keeping the raw bit positions needed for an exact
/// rewind past stuffing bits (§3.6).
#[derive(Debug, Clone, Default)]
pub struct ArithDecoder {
    low: u32,
    high: u32,
    code: u32,
    zerorun: u32,
    run_start: u64,
    logical: u64,
    /// Logical indices of the bits that followed a removed stuffing bit.
    stuffed: Vec<u64>,
    /// Logical index of the first bit read past the end of the data.
    overrun_at: Option<u64>,
}

impl ArithDecoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// One logical bit: removes a stuffed `1` after 22 zeros. A `0` where a stuffed `1` belongs
    /// is taken as data: it can only occur in the look-ahead past the run's end (§3.6), which
    /// the rewind discards.
    #[inline]
    fn next_bit(&mut self, r: &mut BitReader<'_>) -> u32 {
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

    /// `aa_reset()`: starts a run, reading 16 bits.
    pub fn reset(&mut self, r: &mut BitReader<'_>) {
        self.zerorun = 0;
        self.low = 0;
        self.high = TOP;
        self.code = 0;
        self.run_start = r.pos();
        self.logical = 0;
        self.stuffed.clear();
        self.overrun_at = None;
        for _ in 0..16 {
            self.code = (self.code << 1) | self.next_bit(r);
        }
    }

    /// `aa(model)`: decodes one symbol; adapts the model when `adapt` is set (P-models).
    #[inline]
    pub fn decode(
        &mut self,
        model: &mut Model,
        adapt: bool,
        r: &mut BitReader<'_>,
    ) -> Result<usize, ArithError> {
        let total = model.total();
        if self.code < self.low || self.code > self.high {
            return Err(ArithError::OutOfInterval);
        }
        let length = self.high - self.low + 1;
        // c = floor(x / length) is the standard's scaled code value; the search compares with
        // x directly, which takes the division off the critical path.
        let x = (self.code - self.low + 1) * total - 1;
        if x >= total * length {
            return Err(ArithError::OutOfInterval);
        }
        let s = model.find_scaled(x, length);
        let cum_s = model.cum(s);
        let cum_s1 = model.cum(s + 1);
        self.narrow(length, total, cum_s, cum_s1, r);
        if adapt {
            model.update(s);
        }
        Ok(s)
    }

    /// `aa()` with a fresh uniform model of `n` symbols (an I-frame model, used once): the same
    /// bits as [`Self::decode`] on `Model::new(n)`, without building the model.
    #[inline]
    pub fn decode_uniform(&mut self, n: usize, r: &mut BitReader<'_>) -> Result<usize, ArithError> {
        let total = n as u32;
        let (length, c) = self.target(total)?;
        // cum[k] = n - k: the symbol s with cum[s+1] <= c < cum[s] is n - 1 - c.
        let s = (total - 1 - c) as usize;
        let cum_s = total - s as u32;
        self.narrow(length, total, cum_s, cum_s - 1, r);
        Ok(s)
    }

    /// The interval length and the scaled code value `c` of §3.4 for a model of `total`
    /// counts: the symbol to decode is the one with `cum[s+1] <= c < cum[s]`.
    #[inline(always)]
    fn target(&self, total: u32) -> Result<(u32, u32), ArithError> {
        if self.code < self.low || self.code > self.high {
            return Err(ArithError::OutOfInterval);
        }
        let length = self.high - self.low + 1;
        let c = ((self.code - self.low + 1) * total - 1) / length;
        if c >= total {
            return Err(ArithError::OutOfInterval);
        }
        Ok((length, c))
    }

    /// Narrows the interval to `[cum_s1, cum_s) / total` and renormalises (§3.4). The shifts
    /// of the standard's loop for which low and high share their top bit (its first two cases)
    /// are done together: all the leading bits they share go out at once, and as many code bits
    /// come in. The third case (underflow) goes one bit at a time, as written.
    #[inline(always)]
    fn narrow(&mut self, length: u32, total: u32, cum_s: u32, cum_s1: u32, r: &mut BitReader<'_>) {
        self.high = self.low + div_total(length * cum_s, total) - 1;
        self.low += div_total(length * cum_s1, total);
        // low, high < 2^16: the number of leading bits they share, 0..=16 (the first two
        // cases of the loop, any number of times in a row).
        let k = (self.low ^ self.high)
            .leading_zeros()
            .saturating_sub(16)
            .min(16);
        let low = (self.low << k) & 0xFFFF;
        let high = ((self.high << k) | ((1 << k) - 1)) & 0xFFFF;
        // Then low < Q2 <= high. The third case (low >= Q1 and high < Q3) removes bit 14 and
        // keeps bit 15: it repeats while low has a 1 and high a 0 there, and cannot bring the
        // first two back. Neither count depends on the code bits, so all k + m come in at once.
        let m = (((low & !high) & 0x7FFF) << 17).leading_ones().min(15);
        let keep = |x: u32| (x & 0x8000) | ((x << m) & 0x7FFF);
        self.low = keep(low);
        self.high = keep(high) | ((1 << m) - 1);
        let n = k + m;
        if n == 0 {
            return;
        }
        let bits = if n <= 16 {
            self.next_bits(n, r)
        } else {
            let a = self.next_bits(k, r);
            (a << m) | self.next_bits(m, r)
        };
        let code = ((self.code << k) | (bits >> m)) & 0xFFFF;
        self.code = keep(code) | (bits & ((1 << m) - 1));
    }

    /// `k` (1..=16) logical bits, MSB first: at once when no stuffing bit can fall among them
    /// and they lie inside the data, else one at a time.
    #[inline(always)]
    fn next_bits(&mut self, k: u32, r: &mut BitReader<'_>) -> u32 {
        if self.zerorun < ZEROMAX && r.pos() + u64::from(k) <= r.len_bits() {
            let chunk = r.peek_bits(k);
            // Zeros at the front of the chunk extend the current run; a stuffing bit could
            // only be due before one of them (a one restarts the run, and k < 22).
            let lead = (chunk << (32 - k)).leading_zeros().min(k - 1);
            if self.zerorun + lead < ZEROMAX {
                r.seek(r.pos() + u64::from(k));
                self.zerorun = if chunk == 0 {
                    self.zerorun + k
                } else {
                    chunk.trailing_zeros()
                };
                self.logical += u64::from(k);
                return chunk;
            }
        }
        let mut v = 0;
        for _ in 0..k {
            v = (v << 1) | self.next_bit(r);
        }
        v
    }

    /// `aa_end()`: rewinds the reader to just after the run: 14 logical bits before the
    /// decoder's position, counted in raw bits (stuffing included). Fails when a bit of the run
    /// itself (not of the look-ahead) lay past the end of the data.
    pub fn end(&mut self, r: &mut BitReader<'_>) -> Result<(), ArithError> {
        let keep = self.logical - REWIND;
        if self.overrun_at.is_some_and(|i| i < keep) {
            return Err(ArithError::Truncated);
        }
        let stuffed_before = self.stuffed.iter().filter(|&&i| i < keep).count() as u64;
        r.seek(self.run_start + keep + stuffed_before);
        Ok(())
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
        self.high = self.low + (length * cum_s) / total - 1;
        self.low += (length * cum_s1) / total;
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
                // The division-free search agrees for every interval length and code value
                // that give this c.
                let length = 1 + (lcg(&mut seed) as u32) % 65536;
                let x = c * length + (lcg(&mut seed) as u32) % length;
                assert_eq!(a.find_scaled(x, length), k - 1);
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
    fn reciprocal_division_is_exact() {
        let mut seed = 9;
        for d in (1..=MAX_FREQ).step_by(7).chain([1, 2, 3, 16383]) {
            for a in [0, 1, d - 1, d, d + 1, (1 << 30) - 1, u32::MAX] {
                assert_eq!(div_total(a, d), a / d, "{a} / {d}");
            }
            for _ in 0..50 {
                let a = (lcg(&mut seed) as u32) >> 2;
                assert_eq!(div_total(a, d), a / d, "{a} / {d}");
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
            let mut r = BitReader::new(&bytes);
            let mut dec = ArithDecoder::new();
            let logical: Vec<u32> = (0..=zeros).map(|_| dec.next_bit(&mut r)).collect();
            assert!(logical.iter().all(|&b| b == 0));
            assert_eq!(r.pos(), bits);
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
