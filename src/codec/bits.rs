//! MSB-first bit reader and writer over byte slices, with MPEG-4 start-code handling
//! (`docs/BITSTREAM.md` §1, §2.1). Arithmetic-coded runs add the FBA stuffing rule on top of
//! these (see [`super::arith`]); plain fixed-length fields between runs are never stuffed.

/// `0x000001BA`, fba_object_start_code (v1: face_object_start_code).
pub const FBA_OBJECT_START_CODE: u32 = 0x0000_01BA;
/// `0x000001BB`, fba_object_plane_start_code.
pub const FBA_OBJECT_PLANE_START_CODE: u32 = 0x0000_01BB;
/// Legacy object start code accepted by the reference-derived decoder.
pub const FBA_OBJECT_START_CODE_OLD: u32 = 0x0000_0101;
/// Legacy plane start code accepted by the reference-derived decoder.
pub const FBA_OBJECT_PLANE_START_CODE_OLD: u32 = 0x0000_0103;
/// `0x000001B1`, visual_object_sequence_end_code: the reference encoder ends FBA streams with it.
pub const VISUAL_OBJECT_SEQUENCE_END_CODE: u32 = 0x0000_01B1;

/// Reads bits MSB first. Reading past the end yields zero bits and is remembered, so that callers
/// can tell a truncated stream from look-ahead (`docs/BITSTREAM.md` §3.6: "feed zeros").
#[derive(Debug, Clone)]
pub struct BitReader<'a> {
    data: &'a [u8],
    pos: u64,
    /// Set when any bit was read past the end (sticky until cleared).
    past_end: bool,
}

impl<'a> BitReader<'a> {
    pub fn new(data: &'a [u8]) -> Self {
        BitReader {
            data,
            pos: 0,
            past_end: false,
        }
    }

    /// The data read.
    #[inline]
    pub fn data(&self) -> &'a [u8] {
        self.data
    }

    /// Records that bits past the end were read elsewhere (by an arithmetic run's own window).
    pub fn mark_read_past_end(&mut self) {
        self.past_end = true;
    }

    /// True when a bit past the end has been read since the last [`Self::clear_past_end`],
    /// even if the position has since moved back (an arithmetic run's look-ahead).
    pub fn read_past_end(&self) -> bool {
        self.past_end
    }

    pub fn clear_past_end(&mut self) {
        self.past_end = false;
    }

    /// Current position in bits from the start of the data.
    #[inline]
    pub fn pos(&self) -> u64 {
        self.pos
    }

    /// Total length in bits.
    #[inline]
    pub fn len_bits(&self) -> u64 {
        self.data.len() as u64 * 8
    }

    /// True when the position has gone beyond the data (zeros were fed).
    #[inline]
    pub fn overrun(&self) -> bool {
        self.pos > self.len_bits()
    }

    /// Moves to an absolute bit position (may be beyond the end).
    #[inline]
    pub fn seek(&mut self, pos: u64) {
        self.pos = pos;
    }

    /// One bit; 0 past the end.
    #[inline]
    pub fn read_bit(&mut self) -> u32 {
        let p = self.pos;
        self.pos += 1;
        match self.data.get((p >> 3) as usize) {
            Some(&b) => u32::from(b >> (7 - (p & 7) as u32)) & 1,
            None => {
                self.past_end = true;
                0
            }
        }
    }

    /// `n` bits (0..=32) as an unsigned number; zeros past the end.
    #[inline]
    pub fn read_bits(&mut self, n: u32) -> u32 {
        debug_assert!(n <= 32);
        let mut v: u64 = 0;
        let mut left = n;
        while left > 0 {
            let p = self.pos;
            let byte = match self.data.get((p >> 3) as usize) {
                Some(&b) => b,
                None => {
                    self.past_end = true;
                    0
                }
            };
            let avail = 8 - (p & 7) as u32;
            let take = avail.min(left);
            let bits = (u32::from(byte) >> (avail - take)) & ((1u32 << take) - 1);
            v = (v << take) | u64::from(bits);
            self.pos += u64::from(take);
            left -= take;
        }
        v as u32
    }

    /// The next `n` bits (1..=25) without consuming them; zeros past the end.
    #[inline]
    pub fn peek_bits(&self, n: u32) -> u32 {
        debug_assert!((1..=25).contains(&n));
        let byte = (self.pos >> 3) as usize;
        let w = match self.data.get(byte..byte + 4) {
            // One unaligned load: the common case, away from the end of the data.
            Some(four) => u32::from_be_bytes([four[0], four[1], four[2], four[3]]),
            None => {
                let mut word = [0u8; 4];
                if let Some(rest) = self.data.get(byte..) {
                    for (w, b) in word.iter_mut().zip(rest) {
                        *w = *b;
                    }
                }
                u32::from_be_bytes(word)
            }
        };
        (w << (self.pos & 7)) >> (32 - n)
    }

    /// True at a byte boundary.
    #[inline]
    pub fn is_byte_aligned(&self) -> bool {
        self.pos & 7 == 0
    }

    /// The position `nextbits_bytealigned()` looks at: the next byte boundary; when already
    /// aligned, the current position, or the one after a `0x7F` stuffing byte.
    pub fn next_aligned_pos(&self) -> u64 {
        if self.is_byte_aligned() {
            let at = (self.pos >> 3) as usize;
            if self.data.get(at) == Some(&0x7F) {
                self.pos + 8
            } else {
                self.pos
            }
        } else {
            (self.pos | 7) + 1
        }
    }

    /// MPEG-4 `nextbits_bytealigned()`: the 32 bits at [`Self::next_aligned_pos`], or `None` when
    /// fewer than 32 bits remain there.
    pub fn nextbits_bytealigned_32(&self) -> Option<u32> {
        let at = self.next_aligned_pos();
        if at + 32 > self.len_bits() {
            return None;
        }
        let mut r = self.clone();
        r.seek(at);
        Some(r.read_bits(32))
    }

    /// True when only `next_start_code()` stuffing (a `0` then `1`s to the boundary, or one
    /// `0x7F` byte) or nothing remains.
    pub fn at_end(&self) -> bool {
        self.next_aligned_pos() >= self.len_bits()
    }

    /// `next_start_code()`: skips the stuffing up to the next byte boundary (a `0` bit then `1`s,
    /// or a whole `0x7F` byte when aligned). Returns false when the stuffing bits were not of
    /// that form (the position still moves to the boundary).
    pub fn next_start_code(&mut self) -> bool {
        let target = self.next_aligned_pos();
        let mut ok = true;
        if self.is_byte_aligned() && target == self.pos {
            return true;
        }
        let first = self.read_bit();
        ok &= first == 0;
        while self.pos < target {
            ok &= self.read_bit() == 1;
        }
        ok
    }

    /// Searches byte-aligned from the current position for the start-code prefix `00 00 01`
    /// and returns the full 32-bit code there, leaving the position on it.
    pub fn find_start_code(&mut self) -> Option<u32> {
        let from = (self.pos.div_ceil(8)) as usize;
        let rest = self.data.get(from..)?;
        let i = rest
            .windows(4)
            .position(|w| w[0] == 0 && w[1] == 0 && w[2] == 1)?;
        self.pos = ((from + i) as u64) * 8;
        Some(u32::from_be_bytes([
            rest[i],
            rest[i + 1],
            rest[i + 2],
            rest[i + 3],
        ]))
    }
}

/// Writes bits MSB first into a growing byte vector.
#[derive(Debug, Clone, Default)]
pub struct BitWriter {
    bytes: Vec<u8>,
    /// Pending bits, right-aligned (`nbits` of them, fewer than 8 between calls).
    acc: u64,
    nbits: u32,
}

impl BitWriter {
    pub fn new() -> Self {
        Self::default()
    }

    /// Bits written so far.
    #[inline]
    pub fn len_bits(&self) -> u64 {
        self.bytes.len() as u64 * 8 + u64::from(self.nbits)
    }

    #[inline]
    pub fn put_bit(&mut self, bit: u32) {
        self.put_bits(bit & 1, 1);
    }

    /// Writes the low `n` bits of `value` (n ≤ 32), most significant first.
    #[inline]
    pub fn put_bits(&mut self, value: u32, n: u32) {
        debug_assert!(n <= 32);
        debug_assert!(n == 32 || value >> n == 0, "{value} does not fit {n} bits");
        if n == 0 {
            return;
        }
        self.acc = (self.acc << n) | u64::from(value);
        self.nbits += n;
        while self.nbits >= 8 {
            self.nbits -= 8;
            self.bytes.push((self.acc >> self.nbits) as u8);
        }
        self.acc &= (1u64 << self.nbits) - 1;
    }

    #[inline]
    pub fn is_byte_aligned(&self) -> bool {
        self.nbits == 0
    }

    /// `next_start_code()`: a `0` then `1`s to the byte boundary, or `0x7F` when aligned.
    pub fn next_start_code(&mut self) {
        if self.is_byte_aligned() {
            self.put_bits(0x7F, 8);
        } else {
            self.put_bit(0);
            while !self.is_byte_aligned() {
                self.put_bit(1);
            }
        }
    }

    /// Appends the bits another writer holds.
    pub fn append(&mut self, other: &BitWriter) {
        for &b in &other.bytes {
            self.put_bits(u32::from(b), 8);
        }
        if other.nbits > 0 {
            self.put_bits(other.acc as u32, other.nbits);
        }
    }

    /// Whether a decoder that has just read everything written so far and then looks for a
    /// start code (MPEG-4 `nextbits_bytealigned()`, as [`BitReader::nextbits_bytealigned_32`])
    /// would find the prefix `00 00 01`, when `next` follows and then, if `next` runs short,
    /// the stream's trailer (`next_start_code()` stuffing and `trailer_code`).
    pub fn start_code_follows<'a>(
        &self,
        next: impl IntoIterator<Item = &'a BitWriter>,
        trailer_code: u32,
    ) -> bool {
        // Only the partial last byte and the next 48 bits matter.
        let mut probe = BitWriter {
            bytes: Vec::with_capacity(8),
            acc: self.acc,
            nbits: self.nbits,
        };
        let start = u64::from(self.nbits);
        for w in next {
            if probe.len_bits() >= start + 48 {
                break;
            }
            probe.append(w);
        }
        if probe.len_bits() < start + 48 {
            probe.next_start_code();
            probe.put_bits(trailer_code, 32);
        }
        let bytes = probe.into_bytes();
        let mut r = BitReader::new(&bytes);
        r.seek(start);
        r.nextbits_bytealigned_32().is_some_and(|c| c >> 8 == 1)
    }

    /// The written bytes; a partial last byte is padded with zeros.
    pub fn into_bytes(mut self) -> Vec<u8> {
        if self.nbits > 0 {
            self.bytes.push((self.acc << (8 - self.nbits)) as u8);
        }
        self.bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn msb_first_round_trip() {
        let mut w = BitWriter::new();
        w.put_bits(0b101, 3);
        w.put_bits(0xABCD, 16);
        w.put_bit(1);
        w.put_bits(0xFFFF_FFFF, 32);
        assert_eq!(w.len_bits(), 52);
        let bytes = w.into_bytes();
        assert_eq!(bytes[0], 0b1011_0101);
        let mut r = BitReader::new(&bytes);
        assert_eq!(r.read_bits(3), 0b101);
        assert_eq!(r.read_bits(16), 0xABCD);
        assert_eq!(r.read_bit(), 1);
        assert_eq!(r.read_bits(32), 0xFFFF_FFFF);
        assert_eq!(r.pos(), 52);
        assert!(!r.overrun());
        assert_eq!(r.read_bits(8), 0, "padding");
        assert_eq!(r.read_bits(8), 0, "past the end");
        assert!(r.overrun());
    }

    #[test]
    fn next_start_code_stuffing() {
        // Unaligned: 0 then 1s; aligned: a whole 0x7F byte.
        let mut w = BitWriter::new();
        w.put_bits(0b110, 3);
        w.next_start_code();
        assert!(w.is_byte_aligned());
        w.next_start_code();
        w.put_bits(FBA_OBJECT_PLANE_START_CODE, 32);
        let bytes = w.into_bytes();
        assert_eq!(&bytes[..2], &[0b1100_1111, 0x7F]);
        let mut r = BitReader::new(&bytes);
        r.read_bits(3);
        assert_eq!(r.nextbits_bytealigned_32(), Some(0x7F00_0001));
        assert!(r.next_start_code());
        assert_eq!(r.pos(), 8);
        // Aligned on 0x7F: nextbits_bytealigned skips the stuffing byte.
        assert_eq!(
            r.nextbits_bytealigned_32(),
            Some(FBA_OBJECT_PLANE_START_CODE)
        );
        assert!(r.next_start_code());
        assert_eq!(r.read_bits(32), FBA_OBJECT_PLANE_START_CODE);
        assert!(r.at_end());
    }

    #[test]
    fn bad_stuffing_is_reported() {
        let bytes = [0b1111_0000u8, 0];
        let mut r = BitReader::new(&bytes);
        r.read_bits(3);
        assert!(!r.next_start_code(), "1 then 0s is not stuffing");
        assert_eq!(r.pos(), 8);
    }

    #[test]
    fn start_code_emulation_is_seen_as_the_decoder_sees_it() {
        let mut w = BitWriter::new();
        w.put_bits(0b101, 3);
        // The next plane begins with 28 zeros then a 1: at the next byte boundary (after 5 of
        // those zeros) the decoder would read 00 00 01.
        let mut next = BitWriter::new();
        next.put_bits(0, 28);
        next.put_bits(1, 1);
        next.put_bits(0xAB, 8);
        assert!(w.start_code_follows([&next], VISUAL_OBJECT_SEQUENCE_END_CODE));
        let mut harmless = BitWriter::new();
        harmless.put_bits(0, 20);
        harmless.put_bits(0xFFFF, 16);
        assert!(!w.start_code_follows([&harmless], VISUAL_OBJECT_SEQUENCE_END_CODE));
        // Short planes: the window runs into the following ones, then into the trailer.
        let mut a = BitWriter::new();
        a.put_bits(0, 14);
        let mut b = BitWriter::new();
        b.put_bits(0, 14);
        b.put_bits(1, 1);
        assert!(w.start_code_follows([&a, &b], VISUAL_OBJECT_SEQUENCE_END_CODE));
        assert!(!w.start_code_follows([&b], VISUAL_OBJECT_SEQUENCE_END_CODE));
        let mut appended = w.clone();
        appended.append(&next);
        assert_eq!(appended.len_bits(), 3 + 37);
    }

    #[test]
    fn finds_start_codes_byte_aligned() {
        let bytes = [
            0x12, 0x00, 0x00, 0x01, 0xB0, 0x61, 0x00, 0x00, 0x01, 0xBA, 0xFF,
        ];
        let mut r = BitReader::new(&bytes);
        assert_eq!(r.find_start_code(), Some(0x0000_01B0));
        assert_eq!(r.pos(), 8);
        r.seek(r.pos() + 32);
        assert_eq!(r.find_start_code(), Some(FBA_OBJECT_START_CODE));
        assert_eq!(r.pos(), 48);
        r.seek(r.pos() + 32);
        assert_eq!(r.find_start_code(), None);
    }

    #[test]
    fn end_detection() {
        // "0111" stuffing after 4 data bits, then nothing.
        let bytes = [0b1010_0111];
        let mut r = BitReader::new(&bytes);
        r.read_bits(4);
        assert!(r.at_end());
        let mut r = BitReader::new(&bytes);
        r.read_bits(3);
        assert!(r.at_end(), "the next boundary is the end");
        let two = [0b1010_0111, 0x7F];
        let mut r = BitReader::new(&two);
        r.read_bits(8);
        assert!(r.at_end(), "an aligned 0x7F stuffing byte at the end");
        let three = [0b1010_0111, 0x55];
        let mut r = BitReader::new(&three);
        r.read_bits(8);
        assert!(!r.at_end());
    }
}
