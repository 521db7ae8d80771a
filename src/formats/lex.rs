//! Shared line reader and tokenizer for the ASCII formats, with 1-based line:column positions.
//!
//! Reads a byte stream line by line (LF or CRLF), never holding more than one line, and refuses
//! lines longer than [`MAX_LINE_LEN`] so that hostile input cannot make it allocate without bound.

use std::io::BufRead;

use super::{Error, Pos, SyntaxError};

/// The longest line accepted. The longest legitimate line is a 296-entry BAP value line (well
/// under 8 KiB even with floats); 1 MiB leaves room for any sane writer.
pub const MAX_LINE_LEN: usize = 1 << 20;

/// A line of input with its 1-based line number.
pub struct Line<'a> {
    pub number: u64,
    pub bytes: &'a [u8],
}

impl<'a> Line<'a> {
    /// Whether the line is blank, a comment (first non-blank byte `#`) or content.
    fn kind(&self) -> LineKind {
        match self.bytes.iter().find(|b| !is_space(**b)) {
            None => LineKind::Blank,
            Some(b'#') => LineKind::Comment,
            Some(_) => LineKind::Content,
        }
    }

    /// True for a blank line or a comment line.
    pub fn is_blank_or_comment(&self) -> bool {
        self.kind() != LineKind::Content
    }

    /// The whitespace-separated tokens of the line with their 1-based columns.
    pub fn tokens(&self) -> Tokens<'a> {
        Tokens {
            bytes: self.bytes,
            at: 0,
            line: self.number,
        }
    }

    /// The position of a column on this line.
    pub fn pos(&self, col: usize) -> Pos {
        Pos {
            line: self.number,
            col: col as u64,
        }
    }

    /// The position just past the last byte of the line (where a missing token would stand).
    pub fn end_pos(&self) -> Pos {
        self.pos(self.bytes.len() + 1)
    }
}

/// What a line holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LineKind {
    Blank,
    Comment,
    Content,
}

/// Whitespace as the formats use it: space, tab, CR, vertical tab, form feed.
#[inline]
pub fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

/// A token and where it starts.
#[derive(Debug, Clone, Copy)]
pub struct Token<'a> {
    pub bytes: &'a [u8],
    pub pos: Pos,
}

impl Token<'_> {
    /// The token as text for messages (lossy, shortened to 40 characters).
    pub fn display(&self) -> String {
        let s = String::from_utf8_lossy(self.bytes);
        if s.chars().count() > 40 {
            let short: String = s.chars().take(40).collect();
            format!("{short}…")
        } else {
            s.into_owned()
        }
    }
}

/// Iterator over the tokens of one line.
pub struct Tokens<'a> {
    bytes: &'a [u8],
    at: usize,
    line: u64,
}

impl<'a> Tokens<'a> {
    /// The bytes not yet tokenised.
    pub fn rest(&self) -> &'a [u8] {
        &self.bytes[self.at..]
    }
}

impl<'a> Iterator for Tokens<'a> {
    type Item = Token<'a>;

    #[inline]
    fn next(&mut self) -> Option<Token<'a>> {
        let b = self.bytes;
        let mut i = self.at;
        while i < b.len() && is_space(b[i]) {
            i += 1;
        }
        if i >= b.len() {
            self.at = i;
            return None;
        }
        let start = i;
        while i < b.len() && !is_space(b[i]) {
            i += 1;
        }
        self.at = i;
        Some(Token {
            bytes: &b[start..i],
            pos: Pos {
                line: self.line,
                col: start as u64 + 1,
            },
        })
    }
}

/// Reads lines from a buffered byte stream. A line that lies whole in the reader's buffer is
/// returned in place (and consumed on the next call); only a line that straddles a buffer refill
/// is copied into an own buffer.
pub struct LineReader<R> {
    reader: R,
    buf: Vec<u8>,
    number: u64,
    file: String,
    /// Bytes of the line returned last that are still to be consumed from `reader`.
    pending: usize,
    /// Comment lines skipped so far.
    comments: u64,
}

impl<R: BufRead> LineReader<R> {
    pub fn new(reader: R, file: &str) -> Self {
        LineReader {
            reader,
            buf: Vec::with_capacity(4096),
            number: 0,
            file: file.to_string(),
            pending: 0,
            comments: 0,
        }
    }

    /// Comment lines [`next_content_line`](Self::next_content_line) skipped so far.
    pub fn comments(&self) -> u64 {
        self.comments
    }

    /// The file name used in errors.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The next line, without its line terminator, or `None` at end of input.
    pub fn next_line(&mut self) -> Result<Option<Line<'_>>, Error> {
        if self.pending > 0 {
            self.reader.consume(std::mem::take(&mut self.pending));
        }
        self.number += 1;
        // Fast path: the whole line, newline included, is already in the reader's buffer.
        let newline = loop {
            match self.reader.fill_buf() {
                Ok([]) => return Ok(None),
                Ok(c) => break memchr::memchr(b'\n', c),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(io_error(&self.file, e)),
            }
        };
        if let Some(i) = newline
            && i < MAX_LINE_LEN + 1
        {
            // Same buffer again: nothing was consumed since the `fill_buf` above.
            let chunk = match self.reader.fill_buf() {
                Ok(c) => c,
                Err(e) => return Err(io_error(&self.file, e)),
            };
            self.pending = i + 1;
            let mut bytes = &chunk[..i];
            if let [rest @ .., b'\r'] = bytes {
                bytes = rest;
            }
            return check_text(&self.file, self.number, bytes);
        }
        self.next_line_copied()
    }

    /// The general case of [`next_line`](Self::next_line): a line that spans several reads of
    /// the underlying reader (or is too long), gathered into `self.buf`.
    #[cold]
    #[inline(never)]
    fn next_line_copied(&mut self) -> Result<Option<Line<'_>>, Error> {
        self.buf.clear();
        loop {
            let chunk = match self.reader.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(io_error(&self.file, e)),
            };
            if chunk.is_empty() {
                if self.buf.is_empty() {
                    return Ok(None);
                }
                break;
            }
            let (take, done) = match memchr::memchr(b'\n', chunk) {
                Some(i) => (i + 1, true),
                None => (chunk.len(), false),
            };
            if self.buf.len() + take > MAX_LINE_LEN + 1 {
                let n = self.number;
                return Err(Error::syntax(
                    &self.file,
                    Pos { line: n, col: 1 },
                    SyntaxError::LineTooLong {
                        limit: MAX_LINE_LEN,
                    },
                ));
            }
            self.buf.extend_from_slice(&chunk[..take]);
            self.reader.consume(take);
            if done {
                break;
            }
        }
        if self.buf.last() == Some(&b'\n') {
            self.buf.pop();
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        check_text(&self.file, self.number, &self.buf)
    }

    /// The next line that is neither blank nor a comment.
    pub fn next_content_line(&mut self) -> Result<Option<Line<'_>>, Error> {
        loop {
            // Re-borrow per iteration: a skipped line's borrow ends before the next read.
            let kind = match self.next_line()? {
                None => return Ok(None),
                Some(l) => l.kind(),
            };
            let skip = kind != LineKind::Content;
            self.comments += u64::from(kind == LineKind::Comment);
            if !skip {
                return self.current_line().map(Some);
            }
        }
    }

    /// The line [`next_line`](Self::next_line) returned last, again.
    fn current_line(&mut self) -> Result<Line<'_>, Error> {
        if self.pending == 0 {
            return Ok(Line {
                number: self.number,
                bytes: &self.buf,
            });
        }
        // In place: still the reader's current buffer, nothing consumed since.
        let chunk = match self.reader.fill_buf() {
            Ok(c) => c,
            Err(e) => return Err(io_error(&self.file, e)),
        };
        let mut bytes = &chunk[..self.pending - 1];
        if let [rest @ .., b'\r'] = bytes {
            bytes = rest;
        }
        Ok(Line {
            number: self.number,
            bytes,
        })
    }
}

/// An I/O error reading `file`. A free function, so that it borrows only the file name while the
/// reader's buffer is borrowed.
fn io_error(file: &str, source: std::io::Error) -> Error {
    Error::Io {
        file: file.to_string(),
        source,
    }
}

/// Control bytes that never occur in a text file (NUL and the C0 controls other than
/// whitespace, and DEL).
#[inline]
fn is_binary(b: u8) -> bool {
    (b < 0x20 && !matches!(b, b'\t' | b'\r' | 0x0b | 0x0c)) || b == 0x7f
}

/// [`is_binary`] without branches, so that [`find_binary`] vectorises.
#[inline(always)]
fn is_binary_branchless(b: u8) -> bool {
    let allowed_ctl = (b == b'\t') | (b == b'\r') | (b == 0x0b) | (b == 0x0c);
    ((b < 0x20) & !allowed_ctl) | (b == 0x7f)
}

/// The index of the first [`is_binary`] byte, scanning 32 bytes at a time.
#[inline]
fn find_binary(bytes: &[u8]) -> Option<usize> {
    const BLOCK: usize = 32;
    let mut blocks = bytes.chunks_exact(BLOCK);
    let mut at = 0;
    for block in &mut blocks {
        if block
            .iter()
            .fold(false, |any, &b| any | is_binary_branchless(b))
        {
            break;
        }
        at += BLOCK;
    }
    bytes[at..]
        .iter()
        .position(|&b| is_binary(b))
        .map(|i| at + i)
}

/// A line as [`LineReader::next_line`] returns it, or the error for its first binary byte (also
/// for lines that arrive one by one: `crate::live`).
#[inline]
pub(crate) fn check_text<'a>(
    file: &str,
    number: u64,
    bytes: &'a [u8],
) -> Result<Option<Line<'a>>, Error> {
    if let Some(i) = find_binary(bytes) {
        return Err(Error::syntax(
            file,
            Pos {
                line: number,
                col: i as u64 + 1,
            },
            SyntaxError::Binary { byte: bytes[i] },
        ));
    }
    Ok(Some(Line { number, bytes }))
}

/// The result of reading one number token.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Number<T> {
    /// A finite value.
    Finite(T),
    /// `inf`, `-inf`, `nan`, the MSVC spellings (`1.#INF`, `-1.#IND`, `1.#QNAN`), or a decimal
    /// number too large for the type.
    NonFinite(T),
}

/// Parses a decimal number token as `f64`: an integer, a float, or a non-finite spelling.
/// Returns `None` when the token is not a number.
#[inline]
pub fn parse_number(tok: &[u8]) -> Option<Number<f64>> {
    if let Some(v) = parse_int(tok) {
        return Some(Number::Finite(v as f64));
    }
    parse_float_slow::<f64>(tok)
}

/// Parses a decimal number token as `f32`, rounding once (so that the shortest decimal form of
/// any `f32` reads back as exactly that `f32`).
///
/// [`parse_finite_values`] repeats the integer case inline: change both together (the tests
/// `finite_values_fast_path` and `text_track::tests` compare them).
#[inline]
pub fn parse_value(tok: &[u8]) -> Option<Number<f32>> {
    if let Some(v) = parse_int(tok) {
        let f = v as f32;
        return Some(if f.is_finite() {
            Number::Finite(f)
        } else {
            Number::NonFinite(f)
        });
    }
    parse_float_slow::<f32>(tok)
}

/// Parses an optionally signed decimal integer of at most 18 digits.
#[inline]
pub fn parse_int(tok: &[u8]) -> Option<i64> {
    let (neg, digits) = match tok.first()? {
        b'-' => (true, &tok[1..]),
        b'+' => (false, &tok[1..]),
        _ => (false, tok),
    };
    if digits.is_empty() || digits.len() > 18 {
        return None;
    }
    let mut v: i64 = 0;
    for &d in digits {
        let x = d.wrapping_sub(b'0');
        if x > 9 {
            return None;
        }
        v = v * 10 + i64::from(x);
    }
    Some(if neg { -v } else { v })
}

/// Parses the whitespace-separated tokens of `bytes` as values, appending them to `out`, if
/// there are exactly `expected` tokens and every one is a finite number by [`parse_value`].
/// Returns `false` otherwise, leaving `out` with an unspecified tail: the caller then takes the
/// general path, which reports the problem. Integer tokens are tokenised and converted in one
/// pass; any other token goes through [`parse_value`].
#[inline]
pub fn parse_finite_values(bytes: &[u8], expected: usize, out: &mut Vec<f32>) -> bool {
    out.reserve(expected);
    let n = bytes.len();
    let mut i = 0;
    let mut count = 0;
    loop {
        while i < n && is_space(bytes[i]) {
            i += 1;
        }
        if i == n {
            return count == expected;
        }
        if count == expected {
            return false;
        }
        let start = i;
        let neg = bytes[i] == b'-';
        if neg || bytes[i] == b'+' {
            i += 1;
        }
        let digits = i;
        let mut v: i64 = 0;
        while i < n {
            let d = bytes[i].wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            // Wrapping: a token of more than 18 digits is re-read by `parse_value` below.
            v = v.wrapping_mul(10).wrapping_add(i64::from(d));
            i += 1;
        }
        let len = i - digits;
        let value = if (i == n || is_space(bytes[i])) && (1..=18).contains(&len) {
            // What `parse_value` gives for an integer token (always finite).
            (if neg { -v } else { v }) as f32
        } else {
            while i < n && !is_space(bytes[i]) {
                i += 1;
            }
            match parse_value(&bytes[start..i]) {
                Some(Number::Finite(f)) => f,
                _ => return false,
            }
        };
        out.push(value);
        count += 1;
    }
}

/// A float type the slow path can produce.
pub trait Float: std::str::FromStr + Copy + std::ops::Neg<Output = Self> {
    const INFINITY: Self;
    const NAN: Self;
    fn is_finite(self) -> bool;
}

impl Float for f32 {
    const INFINITY: Self = f32::INFINITY;
    const NAN: Self = f32::NAN;
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
}

impl Float for f64 {
    const INFINITY: Self = f64::INFINITY;
    const NAN: Self = f64::NAN;
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
}

#[cold]
fn parse_float_slow<T: Float>(tok: &[u8]) -> Option<Number<T>> {
    let s = std::str::from_utf8(tok).ok()?;
    let lower = s.to_ascii_lowercase();
    let (neg, body) = match lower.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, lower.strip_prefix('+').unwrap_or(&lower)),
    };
    let signed = |v: T| if neg { -v } else { v };
    match body {
        "inf" | "infinity" => return Some(Number::NonFinite(signed(T::INFINITY))),
        "nan" => return Some(Number::NonFinite(T::NAN)),
        _ => {}
    }
    // MSVC printf: 1.#INF00, -1.#IND00, 1.#QNAN0, 1.#SNAN0.
    if let Some(rest) = body.strip_prefix("1.#") {
        if rest.starts_with("inf") {
            return Some(Number::NonFinite(signed(T::INFINITY)));
        }
        if rest.starts_with("ind") || rest.starts_with("qnan") || rest.starts_with("snan") {
            return Some(Number::NonFinite(T::NAN));
        }
        return None;
    }
    // Only plain decimal notation: digits, one dot, optional exponent.
    let plain = body
        .bytes()
        .all(|b| b.is_ascii_digit() || matches!(b, b'.' | b'e' | b'-' | b'+'))
        && body
            .bytes()
            .next()
            .is_some_and(|b| b.is_ascii_digit() || b == b'.');
    if !plain {
        return None;
    }
    let v: T = body.parse().ok()?;
    let v = signed(v);
    if v.is_finite() {
        Some(Number::Finite(v))
    } else {
        Some(Number::NonFinite(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(input: &[u8]) -> Vec<(u64, Vec<u8>)> {
        let mut r = LineReader::new(input, "t");
        let mut out = Vec::new();
        while let Some(l) = r.next_line().unwrap() {
            out.push((l.number, l.bytes.to_vec()));
        }
        out
    }

    #[test]
    fn splits_lf_and_crlf_and_keeps_numbers() {
        let l = lines(b"a b\r\nc\n\nd");
        assert_eq!(
            l,
            vec![
                (1, b"a b".to_vec()),
                (2, b"c".to_vec()),
                (3, b"".to_vec()),
                (4, b"d".to_vec())
            ]
        );
    }

    #[test]
    fn tokens_have_columns() {
        let line = Line {
            number: 7,
            bytes: b"  12\t-3  x",
        };
        let t: Vec<(u64, u64, Vec<u8>)> = line
            .tokens()
            .map(|t| (t.pos.line, t.pos.col, t.bytes.to_vec()))
            .collect();
        assert_eq!(
            t,
            vec![
                (7, 3, b"12".to_vec()),
                (7, 6, b"-3".to_vec()),
                (7, 10, b"x".to_vec())
            ]
        );
    }

    #[test]
    fn refuses_overlong_line_without_reading_it_all() {
        let big = vec![b'1'; MAX_LINE_LEN + 10];
        let mut r = LineReader::new(&big[..], "big.fap");
        let e = r.next_line().err().unwrap();
        assert!(e.to_string().contains("big.fap:1:1"), "{e}");
    }

    /// Lines and errors as the reader gives them (up to the first error), for `next_line` or
    /// `next_content_line`.
    fn read_all(
        input: &[u8],
        capacity: usize,
        content: bool,
    ) -> Vec<Result<(u64, Vec<u8>), String>> {
        let mut r = LineReader::new(std::io::BufReader::with_capacity(capacity, input), "t");
        let mut out = Vec::new();
        loop {
            let next = if content {
                r.next_content_line()
            } else {
                r.next_line()
            };
            match next {
                Ok(Some(l)) => out.push(Ok((l.number, l.bytes.to_vec()))),
                Ok(None) => return out,
                Err(e) => {
                    out.push(Err(e.to_string()));
                    return out;
                }
            }
        }
    }

    /// The lines of `input` by definition: split at LF, one CR dropped before it, an empty
    /// last piece is no line; the first binary byte ends the read.
    fn reference(input: &[u8]) -> Vec<Result<(u64, Vec<u8>), String>> {
        let mut pieces: Vec<&[u8]> = input.split(|&b| b == b'\n').collect();
        if pieces.last().is_some_and(|p| p.is_empty()) {
            pieces.pop();
        }
        let mut out = Vec::new();
        for (i, p) in pieces.into_iter().enumerate() {
            let p = p.strip_suffix(b"\r").unwrap_or(p);
            if let Some(c) = p.iter().position(|&b| is_binary(b)) {
                out.push(Err(format!(
                    "t:{}:{}: binary data (byte 0x{:02x}); expected a text file",
                    i + 1,
                    c + 1,
                    p[c]
                )));
                return out;
            }
            out.push(Ok((i as u64 + 1, p.to_vec())));
        }
        out
    }

    #[test]
    fn lines_do_not_depend_on_how_the_reader_buffers() {
        let mut x: u64 = 1;
        for case in 0..400 {
            let len = case % 97 * 3;
            let input: Vec<u8> = (0..len)
                .map(|_| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    // Mostly text, sometimes a control byte.
                    b"ab 1\t\r\n\n#  9\x00\x7f\x0b"
                        [(x >> 33) as usize % if case % 4 == 0 { 15 } else { 12 }]
                })
                .collect();
            let want = reference(&input);
            for capacity in [1, 2, 3, 5, 16, 4096] {
                assert_eq!(
                    read_all(&input, capacity, false),
                    want,
                    "{input:?} capacity {capacity}"
                );
            }
            let content_lines: Vec<_> = want
                .iter()
                .filter(|l| match l {
                    Ok((_, b)) => !(Line {
                        number: 0,
                        bytes: b,
                    })
                    .is_blank_or_comment(),
                    Err(_) => true,
                })
                .cloned()
                .collect();
            for capacity in [1, 3, 4096] {
                assert_eq!(read_all(&input, capacity, true), content_lines, "{input:?}");
            }
        }
    }

    #[test]
    fn line_length_limit_is_exact_in_every_buffering() {
        for capacity in [1 << 10, 2 << 20] {
            let mut ok = vec![b'1'; MAX_LINE_LEN];
            ok.extend_from_slice(b"\n2\n");
            let l = read_all(&ok, capacity, false);
            assert_eq!(l.len(), 2, "capacity {capacity}");
            assert_eq!(l[0].as_ref().map(|(_, b)| b.len()), Ok(MAX_LINE_LEN));
            let mut long = vec![b'1'; MAX_LINE_LEN + 1];
            long.extend_from_slice(b"\n2\n");
            let l = read_all(&long, capacity, false);
            assert!(
                matches!(&l[..], [Err(e)] if e.starts_with("t:1:1: line longer")),
                "capacity {capacity}: {:?}",
                l.iter()
                    .map(|r| r.as_ref().map(|(n, b)| (*n, b.len())))
                    .collect::<Vec<_>>()
            );
        }
    }

    #[test]
    fn finite_values_fast_path() {
        let mut out = Vec::new();
        assert!(parse_finite_values(b" 1 -2\t+3  0.5 -0 ", 5, &mut out));
        assert_eq!(out, [1.0, -2.0, 3.0, 0.5, 0.0]);
        assert!(
            out[4].is_sign_positive(),
            "-0 reads as an integer, like parse_value"
        );
        for (line, n) in [
            (&b"1 2"[..], 3),
            (b"1 2 3", 2),
            (b"1 x", 2),
            (b"1 inf", 2),
            (b"1 1e39", 2),
            (b"1 -", 2),
        ] {
            out.clear();
            assert!(!parse_finite_values(line, n, &mut out), "{line:?}");
        }
        out.clear();
        assert!(parse_finite_values(
            b"1234567890123456789 -123456789012345678",
            2,
            &mut out
        ));
        assert_eq!(out, [1234567890123456789.0, -123456789012345678.0]);
        out.clear();
        assert!(parse_finite_values(b"", 0, &mut out) && out.is_empty());
    }

    #[test]
    fn refuses_binary() {
        let mut r = LineReader::new(&b"1 2\n3 \x00 4\n"[..], "g");
        assert!(r.next_line().unwrap().is_some());
        let e = r.next_line().err().unwrap();
        assert!(e.to_string().starts_with("g:2:3:"), "{e}");
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_number(b"-12"), Some(Number::Finite(-12.0)));
        assert_eq!(parse_number(b"+7"), Some(Number::Finite(7.0)));
        assert_eq!(parse_number(b"2.5"), Some(Number::Finite(2.5)));
        assert_eq!(parse_number(b"-.5e1"), Some(Number::Finite(-5.0)));
        assert_eq!(
            parse_number(b"-inf"),
            Some(Number::NonFinite(f64::NEG_INFINITY))
        );
        assert_eq!(
            parse_number(b"1.#INF00"),
            Some(Number::NonFinite(f64::INFINITY))
        );
        assert!(matches!(parse_number(b"NaN"), Some(Number::NonFinite(v)) if v.is_nan()));
        assert_eq!(parse_value(b"0.1"), Some(Number::Finite(0.1f32)));
        assert_eq!(parse_value(b"1e39"), Some(Number::NonFinite(f32::INFINITY)));
        assert!(matches!(parse_number(b"-1.#IND00"), Some(Number::NonFinite(v)) if v.is_nan()));
        assert_eq!(
            parse_number(b"1e999"),
            Some(Number::NonFinite(f64::INFINITY))
        );
        assert_eq!(parse_number(b"abc"), None);
        assert_eq!(parse_number(b"1-2"), None);
        assert_eq!(parse_number(b"-"), None);
        assert_eq!(parse_number(b""), None);
        assert_eq!(parse_number(b"0x10"), None);
    }
}
