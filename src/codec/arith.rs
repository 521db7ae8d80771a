//! The adaptive arithmetic coder of FBA predictive mode (`fba-bitstream.md` §3): the H.263
//! Annex E style 16-bit coder with adaptive frequency models, the FBA stuffing rule (a `1` after
//! 22 zeros) and the 14-bit rewind at the end of each run.
//!
//! Models keep the standard's frequencies exactly but store them in a Fenwick tree, so that the
//! descending cumulative counts `cum[k]` the standard uses cost O(log n) instead of O(n) per
//! symbol; the halving at 16383 rebuilds the tree. The coded bits are identical.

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

/// An adaptive frequency model over `n` symbols (symbol `s` stands for value `s + min`).
#[derive(Debug, Clone)]
pub struct Model {
    freq: Vec<u32>,
    /// 1-based Fenwick tree over `freq`.
    tree: Vec<u32>,
    total: u32,
    /// Highest power of two ≤ n, for the tree descent.
    top_bit: usize,
}

impl Model {
    /// A uniform model of `n` symbols (§3.2: every frequency 1). `n` must be 1..=MAX_FREQ.
    pub fn new(n: usize) -> Self {
        assert!((1..=MAX_FREQ as usize).contains(&n), "model size {n}");
        let mut m = Model {
            freq: vec![1; n],
            tree: vec![0; n + 1],
            total: n as u32,
            top_bit: 1usize << (usize::BITS - 1 - n.leading_zeros()),
        };
        m.rebuild();
        m
    }

    /// Number of symbols.
    pub fn len(&self) -> usize {
        self.freq.len()
    }

    pub fn is_empty(&self) -> bool {
        self.freq.is_empty()
    }

    /// `cum[0]`, the total count.
    pub fn total(&self) -> u32 {
        self.total
    }

    fn rebuild(&mut self) {
        let n = self.freq.len();
        for i in 1..=n {
            self.tree[i] = self.freq[i - 1];
        }
        for i in 1..=n {
            let parent = i + (i & i.wrapping_neg());
            if parent <= n {
                self.tree[parent] += self.tree[i];
            }
        }
    }

    /// Sum of the frequencies of symbols `0..s`.
    #[inline]
    fn prefix(&self, s: usize) -> u32 {
        let mut i = s;
        let mut sum = 0;
        while i > 0 {
            sum += self.tree[i];
            i &= i - 1;
        }
        sum
    }

    /// The standard's descending cumulative count: `cum[s] = sum of freq[s..n]`.
    #[inline]
    pub fn cum(&self, s: usize) -> u32 {
        self.total - self.prefix(s)
    }

    /// The symbol `s` with `prefix(s) < t <= prefix(s + 1)`, for `1 <= t <= total`.
    #[inline]
    fn find(&self, mut t: u32) -> usize {
        let n = self.freq.len();
        let mut pos = 0;
        let mut step = self.top_bit;
        while step > 0 {
            let next = pos + step;
            if next <= n && self.tree[next] < t {
                pos = next;
                t -= self.tree[next];
            }
            step >>= 1;
        }
        pos
    }

    /// The adaptation after coding `s` (§3.3): halve at `MAX_FREQ`, then count `s`.
    #[inline]
    pub fn update(&mut self, s: usize) {
        if self.total == MAX_FREQ {
            let mut total = 0;
            for f in &mut self.freq {
                *f = (*f).div_ceil(2);
                total += *f;
            }
            self.total = total;
            self.rebuild();
        }
        self.freq[s] += 1;
        self.total += 1;
        let n = self.freq.len();
        let mut i = s + 1;
        while i <= n {
            self.tree[i] += 1;
            i += i & i.wrapping_neg();
        }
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
        if self.code < self.low || self.code > self.high {
            return Err(ArithError::OutOfInterval);
        }
        let length = u64::from(self.high - self.low) + 1;
        let total = u64::from(model.total());
        let c = ((u64::from(self.code - self.low) + 1) * total - 1) / length;
        if c >= total {
            return Err(ArithError::OutOfInterval);
        }
        let s = model.find((total - c) as u32);
        let cum_s = u64::from(model.cum(s));
        let cum_s1 = cum_s - u64::from(model.freq[s]);
        let high = u64::from(self.low) + (length * cum_s) / total - 1;
        let low = u64::from(self.low) + (length * cum_s1) / total;
        self.high = high as u32;
        self.low = low as u32;
        loop {
            if self.high < Q2 {
            } else if self.low >= Q2 {
                self.code = self.code.wrapping_sub(Q2);
                self.low -= Q2;
                self.high -= Q2;
            } else if self.low >= Q1 && self.high < Q3 {
                self.code = self.code.wrapping_sub(Q1);
                self.low -= Q1;
                self.high -= Q1;
            } else {
                break;
            }
            self.low <<= 1;
            self.high = (self.high << 1) | 1;
            self.code = (self.code.wrapping_shl(1) | self.next_bit(r)) & 0x1_FFFF;
        }
        if adapt {
            model.update(s);
        }
        Ok(s)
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
        let length = u64::from(self.high - self.low) + 1;
        let total = u64::from(model.total());
        let cum_s = u64::from(model.cum(s));
        let cum_s1 = cum_s - u64::from(model.freq[s]);
        self.high = (u64::from(self.low) + (length * cum_s) / total - 1) as u32;
        self.low = (u64::from(self.low) + (length * cum_s1) / total) as u32;
        loop {
            if self.high < Q2 {
                self.emit(w, 0);
            } else if self.low >= Q2 {
                self.emit(w, 1);
                self.low -= Q2;
                self.high -= Q2;
            } else if self.low >= Q1 && self.high < Q3 {
                self.pending += 1;
                self.low -= Q1;
                self.high -= Q1;
            } else {
                break;
            }
            self.low <<= 1;
            self.high = (self.high << 1) | 1;
        }
        if adapt {
            model.update(s);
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
    fn fenwick_model_matches_the_standards_table_through_halvings() {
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
                    }
                }
                // The search agrees with the standard's `while cum[k] > c` scan.
                let c = (lcg(&mut seed) as u32) % b.cum[0];
                let mut k = 1;
                while b.cum[k] > c {
                    k += 1;
                }
                assert_eq!(a.find(a.total() - c), k - 1);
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
