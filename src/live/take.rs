//! One take of a live `.fap` / `.bap` text stream (issue #15).
//!
//! Lines arrive one by one (TCP) or a datagram at a time (UDP; a datagram may hold several
//! lines, and VREng joins a frame's mask line and value line into one). The header, when there
//! is one, is held until the first mask line says what the stream is: 68 entries a face
//! (`.fap`, overview Annex A), 169, 186 or 296 a body (`.bap`, Annex B). Every frame then goes
//! through [`TextStream`], the reader of files, so a take reads exactly as its recording does.
//! Frames are placed by their frame numbers: one that does not follow the last is late and
//! dropped (UDP reorders), a gap counts its missing frames as lost, and a line the reader refuses
//! is counted as bad by kind, shown once per kind, and skipped: the take goes on.

use std::collections::BTreeMap;

use crate::anim::{Animation, Records};
use crate::formats::lex::{self, Line};
use crate::formats::stream::{self, LineShape, TextStream, line_shape};
use crate::formats::{Loaded, TextFormat};
use crate::load::FileType;

use super::LiveError;

/// A take's counters, for the status line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TakeStatus {
    /// Frames taken.
    pub frames: u64,
    /// Frames that came after a later one and were dropped.
    pub late: u64,
    /// Frame numbers skipped between frames taken.
    pub lost: u64,
    /// Lines refused, by kind: how many, and the first one's message.
    pub bad: BTreeMap<&'static str, (u64, String)>,
    /// The stream's frame rate, once its header (or first frame) is known.
    pub fps: Option<f64>,
    /// `"fap"` or `"bap"`, once the first mask line is known.
    pub format: Option<&'static str>,
    /// Frames that came after the take held its cap of frames (counted, not kept); for a
    /// bitstream, reads that came after [`super::fba_take::MAX_FBA_BYTES`].
    pub over_cap: u64,
    /// The cap, in words (`200000 frames`, `64 MiB`).
    pub cap: String,
}

/// The most frames a take keeps (4 hours at 25 fps: about 100 MB of 66-FAP values and as much
/// text for the recording), so that a sender that floods or never stops cannot exhaust memory.
/// Frames beyond it are counted, not kept.
pub const MAX_FRAMES: u64 = 360_000;

impl TakeStatus {
    /// Bad lines of every kind.
    pub fn bad_total(&self) -> u64 {
        self.bad.values().map(|(n, _)| n).sum()
    }

    /// `107 frames (fap, 25 fps), 0 late, 0 lost, 0 bad`.
    pub fn line(&self) -> String {
        let what = match (self.format, self.fps) {
            (Some(f), Some(fps)) => format!(" ({f}, {fps} fps)"),
            _ => String::new(),
        };
        let cap = if self.over_cap > 0 {
            format!(
                ", {} beyond the cap of {} (not kept)",
                self.over_cap, self.cap
            )
        } else {
            String::new()
        };
        format!(
            "{} frames{what}, {} late, {} lost, {} bad{cap}",
            self.frames,
            self.late,
            self.lost,
            self.bad_total()
        )
    }
}

/// A take that ended: what it was (`.fap` / `.bap` text, or an `.fba` bitstream), the
/// animation, the take as a file of that format, and the counters.
#[derive(Debug)]
pub struct Take {
    /// `Text(Fap)`, `Text(Bap)` or `Fba`.
    pub format: FileType,
    /// What was taken, as the file readers read [`Take::bytes`].
    pub animation: Loaded<Animation>,
    /// The take as a file: for text the header, the comments and two lines per frame taken;
    /// for a bitstream the bytes as they came.
    pub bytes: Vec<u8>,
    /// The counters.
    pub status: TakeStatus,
    /// What began the next stream, when a sender started again without ending this one: the
    /// datagram from its header on ([`LineOutcome::Restart`]).
    pub next: Option<Vec<u8>>,
}

/// A take while it runs, whatever arrives: what the receivers report and the viewer shows.
pub trait TakeSoFar {
    /// The counters so far.
    fn status(&self) -> &TakeStatus;
    /// The animation of the frames taken so far (`None` before the first).
    fn snapshot(&self) -> Option<Loaded<Animation>>;
    /// Records taken so far per track: where the next [`TakeSoFar::tail`] starts.
    fn records(&self) -> Records;
    /// The frames taken since there were `from` records (`None` when none came): how the
    /// viewer is handed each new frame without copying the take.
    fn tail(&self, from: Records) -> Option<Animation>;
}

/// What one line did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LineOutcome {
    /// A frame was taken.
    Frame,
    /// Nothing yet (a header, a blank line, a mask line waiting for its values).
    Nothing,
    /// A frame came too late, after frame `after`, and was dropped.
    Late { after: u32 },
    /// The line was refused; the message is given the first time a kind is seen.
    Bad {
        kind: &'static str,
        first: Option<String>,
    },
    /// A header came after frames, in a datagram: the sender started again without ending
    /// (a restarted VREng or `fbaview send`). The take ends before it; the datagram from that
    /// line on begins the next ([`Take::next`]).
    Restart,
}

/// A text stream being taken.
pub struct TextTake {
    source: String,
    /// Lines received so far (the line numbers of messages).
    lines: u64,
    header: Option<(u64, Vec<u8>)>,
    stream: Option<TextStream>,
    /// `Fap` or `Bap`, from the first mask line's length.
    format: Option<TextFormat>,
    /// A TCP mask line waiting for its value line.
    mask_line: Option<(u64, Vec<u8>)>,
    last_number: Option<u32>,
    text: Vec<u8>,
    status: TakeStatus,
    /// Comment lines received.
    comment_lines: u64,
    /// The most frames kept ([`MAX_FRAMES`] unless a test says otherwise).
    cap: u64,
    /// Where the header stands in `text`.
    header_text: std::ops::Range<usize>,
    /// Scratch: a value line with its mask blanked out, so that columns stay the line's own.
    scratch: Vec<u8>,
    /// What begins the next stream ([`Take::next`]).
    next: Option<Vec<u8>>,
}

impl TextTake {
    /// A take from `source` (its URL, which names it in messages).
    pub fn new(source: &str) -> TextTake {
        TextTake {
            source: source.to_string(),
            lines: 0,
            header: None,
            stream: None,
            format: None,
            mask_line: None,
            last_number: None,
            text: Vec::new(),
            status: TakeStatus {
                cap: format!("{MAX_FRAMES} frames"),
                ..TakeStatus::default()
            },
            comment_lines: 0,
            cap: MAX_FRAMES,
            header_text: 0..0,
            scratch: Vec::new(),
            next: None,
        }
    }

    /// The counters so far.
    pub fn status(&self) -> &TakeStatus {
        &self.status
    }

    /// Keeps at most `cap` frames instead of [`MAX_FRAMES`].
    pub fn with_cap(mut self, cap: u64) -> TextTake {
        self.cap = cap;
        self.status.cap = format!("{cap} frames");
        self
    }

    /// The source's URL.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The animation of the frames taken so far (`None` before the first), the take going on.
    pub fn snapshot(&self) -> Option<Loaded<Animation>> {
        self.stream.as_ref().map(|s| {
            let mut a = s.snapshot();
            a.source.comment_lines = self.comment_lines;
            a
        })
    }

    /// One datagram: its lines in order (a datagram holds whole frames: a line that could be a
    /// mask alone or a mask joined with its values is read as joined). An empty datagram ends
    /// the take: true.
    pub fn datagram(&mut self, bytes: &[u8]) -> (bool, Vec<LineOutcome>) {
        if bytes.is_empty() {
            return (true, Vec::new());
        }
        let mut outcomes = Vec::new();
        let mut at = 0;
        for l in bytes.split(|&b| b == b'\n') {
            let start = at;
            at += l.len() + 1;
            if l.is_empty() {
                continue;
            }
            let outcome = self.take_line(l, true);
            if outcome == LineOutcome::Restart {
                self.next = Some(bytes[start..].to_vec());
                outcomes.push(outcome);
                return (true, outcomes);
            }
            outcomes.push(outcome);
        }
        (false, outcomes)
    }

    /// One line of a byte stream (without its newline).
    pub fn line(&mut self, bytes: &[u8]) -> LineOutcome {
        self.take_line(bytes, false)
    }

    fn take_line(&mut self, bytes: &[u8], in_datagram: bool) -> LineOutcome {
        self.lines += 1;
        let number = self.lines;
        // As a file's line reader does: a line ending in CR is read without it, and control
        // bytes are not text.
        let bytes = bytes.strip_suffix(b"\r").unwrap_or(bytes);
        if let Err(e) = lex::check_text(&self.source, number, bytes) {
            return self.bad("binary", e.to_string(), number);
        }
        let line = Line { number, bytes };
        if line.is_blank_or_comment() {
            // Comments are kept: they are part of the file's evidence (Greta C++ writes them
            // around the header; `convention::detect`).
            if !bytes.trim_ascii().is_empty() {
                self.comment_lines += 1;
                self.text.extend_from_slice(trim(bytes));
                self.text.push(b'\n');
            }
            return LineOutcome::Nothing;
        }
        if let Some((mask_no, mask)) = self.mask_line.take() {
            // The value line of a mask line that came alone.
            return self.frame(mask_no, &mask, 0, &line);
        }
        let tokens: Vec<&[u8]> = line.tokens().map(|t| t.bytes).collect();
        let known = self
            .stream
            .as_ref()
            .and_then(|s| s.mask_len())
            .zip(self.format);
        let known = known.map(|(len, f)| (f, len));
        match line_shape(known, &tokens, in_datagram) {
            Some((format, LineShape::Mask)) => {
                self.format.get_or_insert(format);
                self.mask_line = Some((number, bytes.to_vec()));
                LineOutcome::Nothing
            }
            Some((format, LineShape::Joined { mask_len })) => {
                self.format.get_or_insert(format);
                let split = line
                    .tokens()
                    .nth(mask_len)
                    .map_or(bytes.len(), |t| (t.pos.col - 1) as usize);
                let mask = bytes[..split].to_vec();
                self.frame(number, &mask, split, &line)
            }
            None => {
                let mask_run = tokens
                    .iter()
                    .take_while(|t| **t == b"0" || **t == b"1")
                    .count();
                if in_datagram && self.status.frames > 0 && mask_run == 0 && is_header(&tokens) {
                    return LineOutcome::Restart;
                }
                if mask_run >= 60 || self.stream.is_some() || self.header.is_some() {
                    let what = match known {
                        Some((_, len)) => {
                            format!("a mask of {len} entries like the stream's first")
                        }
                        None => format!("a mask of {}", stream::mask_lengths()),
                    };
                    return self.bad(
                        "mask-length",
                        format!("expected {what}, then the frame number and its values"),
                        number,
                    );
                }
                // Not a frame: the header, kept in the text where it came (the reader checks it
                // when the first mask line says which format it heads).
                self.header = Some((number, bytes.to_vec()));
                let at = self.text.len();
                self.text.extend_from_slice(trim(bytes));
                self.text.push(b'\n');
                self.header_text = at..self.text.len();
                LineOutcome::Nothing
            }
        }
    }

    /// A frame: the mask line `mask` (line `mask_no`) and the values of `line` from byte
    /// `values_at` on.
    fn frame(
        &mut self,
        mask_no: u64,
        mask: &[u8],
        values_at: usize,
        line: &Line<'_>,
    ) -> LineOutcome {
        let values = &line.bytes[values_at..];
        // Late frames are dropped before the reader sees them (it would renumber them).
        let frame_number = lex::Line {
            number: line.number,
            bytes: values,
        }
        .tokens()
        .next()
        .and_then(|t| lex::parse_int(t.bytes))
        .and_then(|n| u32::try_from(n).ok());
        if let (Some(n), Some(last)) = (frame_number, self.last_number)
            && n <= last
        {
            self.status.late += 1;
            return LineOutcome::Late { after: last };
        }
        if self.status.frames >= self.cap {
            self.status.over_cap += 1;
            return LineOutcome::Nothing;
        }
        if self.stream.is_none()
            && let Err(outcome) = self.start(mask_no, mask)
        {
            return outcome;
        }
        let stream = self.stream.as_mut().expect("started above");
        let mask_line = Line {
            number: mask_no,
            bytes: mask,
        };
        // The value line keeps its columns: the mask part (when joined) is blanked out.
        self.scratch.clear();
        self.scratch.resize(values_at, b' ');
        self.scratch.extend_from_slice(values);
        let value_line = Line {
            number: line.number,
            bytes: &self.scratch,
        };
        let taken = if stream.awaiting_frame() {
            // The first mask line went in when the stream started (a header-less stream).
            stream.line(&value_line)
        } else {
            stream
                .line(&mask_line)
                .and_then(|_| stream.line(&value_line))
        };
        match taken {
            Ok(true) => {}
            Ok(false) => unreachable!("a mask line and a frame line make a frame"),
            Err(e) => {
                let kind = match &e {
                    crate::formats::Error::Syntax { kind, .. } => kind.kind(),
                    _ => "other",
                };
                return self.bad(kind, e.to_string(), line.number);
            }
        }
        if let (Some(n), Some(last)) = (frame_number, self.last_number)
            && n > last + 1
        {
            self.status.lost += u64::from(n - last - 1);
        }
        self.last_number = frame_number.or(self.last_number);
        self.status.frames += 1;
        self.text.extend_from_slice(trim(mask));
        self.text.push(b'\n');
        self.text.extend_from_slice(trim(values));
        self.text.push(b'\n');
        LineOutcome::Frame
    }

    /// Starts the reader on the header (or, header-less, on the first mask line).
    fn start(&mut self, mask_no: u64, mask: &[u8]) -> Result<(), LineOutcome> {
        let format = self.format.unwrap_or(TextFormat::Fap);
        self.status.format = Some(match format {
            TextFormat::Bap => "bap",
            _ => "fap",
        });
        let (first_no, first) = match &self.header {
            Some((n, h)) => (*n, h.clone()),
            None => (mask_no, mask.to_vec()),
        };
        let line = Line {
            number: first_no,
            bytes: &first,
        };
        match TextStream::start(format, &line, &self.source) {
            Ok(s) => {
                self.status.fps = Some(s.fps());
                self.stream = Some(s);
                Ok(())
            }
            Err(e) => {
                // A bad header is dropped, from the text too: the next frame starts the stream
                // without it.
                let kind = match (&self.header, &e) {
                    (Some(_), _) => "header",
                    (None, crate::formats::Error::Syntax { kind, .. }) => kind.kind(),
                    (None, _) => "other",
                };
                let outcome = self.bad(kind, e.to_string(), first_no);
                if self.header.take().is_some() {
                    self.text.drain(self.header_text.clone());
                }
                Err(outcome)
            }
        }
    }

    /// A line longer than `limit` bytes, which the receiver drops unread: counted as bad.
    pub fn refuse_overlong(&mut self, limit: usize) -> LineOutcome {
        self.lines += 1;
        self.bad(
            "line-too-long",
            format!("a line longer than {limit} bytes; dropped"),
            self.lines,
        )
    }

    fn bad(&mut self, kind: &'static str, message: String, line: u64) -> LineOutcome {
        let entry = self.status.bad.entry(kind).or_insert((0, String::new()));
        entry.0 += 1;
        let first = (entry.0 == 1).then(|| {
            let m = if message.starts_with(&self.source) {
                message
            } else {
                format!("{}:{line}: {message}", self.source)
            };
            entry.1 = m.clone();
            m
        });
        LineOutcome::Bad { kind, first }
    }

    /// Ends the take. A mask line still waiting for its values is counted as bad.
    pub fn finish(mut self) -> Result<Take, LiveError> {
        if let Some((n, _)) = self.mask_line.take() {
            self.bad(
                "missing-values",
                "the take ended after a mask line, before its value line".into(),
                n,
            );
        }
        // (A stream can have started on a first mask line whose frame was then refused.)
        let Some(stream) = self.stream.filter(|_| self.status.frames > 0) else {
            return Err(LiveError::Empty {
                url: self.source,
                why: format!("{} lines, {}", self.lines, self.status.line()),
            });
        };
        let format = self.format.unwrap_or(TextFormat::Fap);
        let animation = stream.finish(self.comment_lines)?;
        Ok(Take {
            format: FileType::Text(format),
            animation,
            bytes: self.text,
            status: self.status,
            next: self.next,
        })
    }
}

impl TakeSoFar for TextTake {
    fn status(&self) -> &TakeStatus {
        &self.status
    }
    fn snapshot(&self) -> Option<Loaded<Animation>> {
        TextTake::snapshot(self)
    }
    fn records(&self) -> Records {
        self.stream
            .as_ref()
            .map_or_else(Records::default, |s| match self.format {
                Some(TextFormat::Bap) => Records {
                    face: 0,
                    body: s.frames(),
                },
                _ => Records {
                    face: s.frames(),
                    body: 0,
                },
            })
    }
    fn tail(&self, from: Records) -> Option<Animation> {
        let s = self.stream.as_ref()?;
        (self.records() != from).then(|| s.snapshot_since(from).value)
    }
}

/// A header line's shape: a version (`2.1`, `3.2`, `0.0`) first, and a few tokens (name, rate,
/// frames) after it.
fn is_header(tokens: &[&[u8]]) -> bool {
    let version = tokens.first().is_some_and(|t| {
        t.contains(&b'.')
            && std::str::from_utf8(t).is_ok_and(|s| s.parse::<f32>().is_ok_and(f32::is_finite))
    });
    version && tokens.len() <= 8
}

/// `bytes` without leading and trailing blanks.
fn trim(bytes: &[u8]) -> &[u8] {
    let start = bytes
        .iter()
        .position(|b| !lex::is_space(*b))
        .unwrap_or(bytes.len());
    let end = bytes
        .iter()
        .rposition(|b| !lex::is_space(*b))
        .map_or(start, |e| e + 1);
    &bytes[start..end.max(start)]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(name: &str) -> Vec<u8> {
        let p = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/samples/");
        std::fs::read(format!("{p}{name}")).unwrap()
    }

    /// The file's content lines (no CRs), as a TCP sender would send them.
    fn lines(text: &[u8]) -> Vec<Vec<u8>> {
        text.split(|&b| b == b'\n')
            .map(|l| l.strip_suffix(b"\r").unwrap_or(l).to_vec())
            .filter(|l| !l.trim_ascii().is_empty())
            .collect()
    }

    fn read_file(name: &str) -> Loaded<Animation> {
        let text = sample(name);
        if name.ends_with(".fap") {
            crate::formats::fap::read_fap(&text[..], name).unwrap()
        } else {
            crate::formats::bap::read_bap(&text[..], name).unwrap()
        }
    }

    /// VREng's datagrams: the header, then each frame's mask and value lines joined by a space.
    fn datagrams(text: &[u8]) -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        let mut mask: Option<Vec<u8>> = None;
        for l in lines(text) {
            let is_mask = l
                .split(|b| *b == b' ')
                .filter(|t| !t.is_empty())
                .take_while(|t| *t == b"0" || *t == b"1")
                .count()
                >= 60;
            match mask.take() {
                Some(mut m) => {
                    m.push(b' ');
                    m.extend_from_slice(&l);
                    out.push(m);
                }
                None if is_mask => mask = Some(l),
                None => out.push(l),
            }
        }
        out
    }

    #[test]
    fn lines_and_joined_datagrams_read_as_the_file_does() {
        for name in [
            "xface_anger.fap",
            "greta_java_UniqueId_214.fap",
            "semaine_example2_noheader.fap",
            "hi.bap",
            "greta_cpp_walk.0.bap",
            "greta_java_Salutation_1.bap",
        ] {
            let file = read_file(name);
            let mut by_line = TextTake::new("tcp://test");
            for l in lines(&sample(name)) {
                assert!(
                    !matches!(by_line.line(&l), LineOutcome::Bad { .. }),
                    "{name}: {:?}",
                    by_line.status()
                );
            }
            let mut by_datagram = TextTake::new("udp://test");
            for d in datagrams(&sample(name)) {
                let (ended, outcomes) = by_datagram.datagram(&d);
                assert!(!ended);
                assert!(
                    outcomes
                        .iter()
                        .all(|o| !matches!(o, LineOutcome::Bad { .. }))
                );
            }
            assert!(
                by_datagram.datagram(b"").0,
                "an empty datagram ends the take"
            );
            for take in [by_line.finish().unwrap(), by_datagram.finish().unwrap()] {
                // (Not `assert_eq!`: a failure would print both animations whole.)
                assert!(take.animation.value.face == file.value.face, "{name}");
                assert!(take.animation.value.body == file.value.body, "{name}");
                assert_eq!(
                    take.animation.source.mask_len, file.source.mask_len,
                    "{name}"
                );
                assert_eq!(take.animation.source.version, file.source.version, "{name}");
                let frames = file
                    .value
                    .face
                    .as_ref()
                    .or(file.value.body.as_ref())
                    .unwrap()
                    .len();
                assert_eq!(take.status.frames, frames as u64, "{name}");
                assert_eq!(
                    (take.status.late, take.status.bad_total()),
                    (0, 0),
                    "{name}"
                );
                // The recorded text reads back to the same animation.
                let again = if name.ends_with(".fap") {
                    crate::formats::fap::read_fap(&take.bytes[..], name).unwrap()
                } else {
                    crate::formats::bap::read_bap(&take.bytes[..], name).unwrap()
                };
                assert!(again.value.face == file.value.face, "{name}");
                assert!(again.value.body == file.value.body, "{name}");
            }
        }
    }

    /// A header after frames, in a datagram: the sender started again. The take ends before it
    /// and the datagram from the header on is kept for the next take, which reads it as the
    /// start of a stream. On a byte stream (TCP) the same line is a bad line: a TCP sender
    /// starts again by connecting again.
    #[test]
    fn a_header_after_frames_in_a_datagram_begins_the_next_take() {
        let d = datagrams(&sample("xface_test.fap"));
        let mut take = TextTake::new("udp://test");
        for g in &d[..4] {
            assert!(!take.datagram(g).0);
        }
        let again = [&d[0][..], b"\n", &d[1][..]].concat();
        let (ended, outcomes) = take.datagram(&again);
        assert!(ended);
        assert_eq!(outcomes, vec![LineOutcome::Restart]);
        let first = take.finish().unwrap();
        assert_eq!(first.status.frames, 3);
        assert_eq!(first.status.bad_total(), 0);
        let next = first.next.expect("the next stream's first datagram");
        assert_eq!(next, again);
        let mut second = TextTake::new("udp://test");
        second.datagram(&next);
        for g in &d[2..] {
            second.datagram(g);
        }
        let second = second.finish().unwrap();
        assert_eq!(second.status.frames, d.len() as u64 - 1);
        assert!(second.next.is_none());

        let mut tcp = TextTake::new("tcp://test");
        for l in d[..3].iter().flat_map(|g| g.split(|&b| b == b'\n')) {
            if !l.is_empty() {
                tcp.line(l);
            }
        }
        let header = d[0].trim_ascii_end();
        assert!(matches!(
            tcp.line(header),
            LineOutcome::Bad {
                kind: "mask-length",
                ..
            }
        ));
    }

    #[test]
    fn late_frames_are_dropped_gaps_are_lost_and_bad_lines_are_counted_once_per_kind() {
        let d = datagrams(&sample("xface_anger.fap"));
        let (header, frames) = (&d[0], &d[1..]);
        let mut take = TextTake::new("udp://test");
        take.datagram(header);
        take.datagram(&frames[0]);
        take.datagram(&frames[2]); // frame 1 is missing …
        assert_eq!(
            take.datagram(&frames[1]).1,
            vec![LineOutcome::Late { after: 2 }],
            "… and arrives after frame 2"
        );
        // A mask digit that is not 0 or 1, twice: counted twice, told once.
        let bad = String::from_utf8(frames[3].clone())
            .unwrap()
            .replacen("0 ", "2 ", 1);
        let first = take.datagram(bad.as_bytes()).1;
        let second = take.datagram(bad.as_bytes()).1;
        let LineOutcome::Bad { first: Some(m), .. } = &first[0] else {
            panic!("{first:?}")
        };
        assert!(m.starts_with("udp://test:"), "{m}");
        assert!(matches!(&second[0], LineOutcome::Bad { first: None, .. }));
        // Too few values: the reader's own message, with the datagram's line and column.
        let mut short = frames[4].trim_ascii_end().to_vec();
        let cut = short.iter().rposition(|b| *b == b' ').unwrap();
        short.truncate(cut);
        let third = take.datagram(&short).1;
        let LineOutcome::Bad {
            kind,
            first: Some(m),
        } = &third[0]
        else {
            panic!("{third:?}")
        };
        assert_eq!(*kind, "value-count");
        assert!(m.contains("udp://test:7:"), "{m}");
        take.datagram(&frames[5]);
        let take = take.finish().unwrap();
        assert_eq!(take.status.frames, 3);
        assert_eq!(take.status.late, 1);
        // Frames 0, 2 and 5 taken: 1, 3 and 4 lost.
        assert_eq!(take.status.lost, 3);
        assert_eq!(take.status.bad_total(), 3);
        assert_eq!(take.status.bad.len(), 2);
        assert_eq!(
            take.status.line(),
            "3 frames (fap, 25 fps), 1 late, 3 lost, 3 bad"
        );
    }

    #[test]
    fn a_take_without_frames_or_with_a_bad_header_says_so() {
        let mut take = TextTake::new("tcp://test");
        take.line(b"2.1 nothing 25 0");
        let e = take.finish().unwrap_err().to_string();
        assert!(
            e.contains("tcp://test: the take ended without a frame"),
            "{e}"
        );

        // A header the reader refuses is dropped; the frames after it are read header-less.
        let d = datagrams(&sample("xface_test.fap"));
        let mut take = TextTake::new("udp://test");
        take.datagram(b"2.1 name zero 12");
        let first = take.datagram(&d[1]).1;
        assert!(
            matches!(&first[0], LineOutcome::Bad { kind: "header", .. }),
            "{first:?}"
        );
        for f in &d[2..] {
            take.datagram(f);
        }
        let take = take.finish().unwrap();
        assert_eq!(take.status.frames as usize, d.len() - 2);
        assert!(!take.bytes.starts_with(b"2.1 name"));
    }

    #[test]
    fn a_flood_beyond_the_cap_is_counted_not_kept() {
        let d = datagrams(&sample("xface_anger.fap"));
        let mut take = TextTake::new("udp://test").with_cap(40);
        for f in &d {
            take.datagram(f);
        }
        let take = take.finish().unwrap();
        assert_eq!(take.status.frames, 40);
        assert_eq!(take.status.over_cap, d.len() as u64 - 1 - 40);
        assert!(
            take.status.line().contains("68 beyond the cap"),
            "{}",
            take.status.line()
        );
        assert_eq!(take.animation.value.face.unwrap().len(), 40);
    }

    #[test]
    fn comments_are_kept_for_the_detection() {
        let name = "greta_cpp_empty.fap";
        let mut take = TextTake::new("tcp://test");
        for l in lines(&sample(name)) {
            take.line(&l);
        }
        let take = take.finish().unwrap();
        assert_eq!(take.animation.source.comment_lines, 2);
        assert_eq!(
            take.animation.source.comment_lines,
            read_file(name).source.comment_lines
        );
        assert!(take.bytes.starts_with(b"# Empty FAP\n2.1 empty 25 1\n#\n"));
    }
}
