//! The reader shared by `.fap` and `.bap`: a header line, then per frame a mask line and a line
//! with the frame number and the values of the masked parameters (overview Annexes A and B;
//! `docs/BITSTREAM.md` §8.1, §8.2).
//!
//! The mask length is taken from the first mask line, never from the version number. Frames are
//! line pairs (as every writer seen in the wild produces them and as Greta reads them); comment
//! and blank lines may stand anywhere.

use std::io::BufRead;

use super::lex::{self, Line, LineReader, Number};
use super::{Error, Loaded, Pos, SourceInfo, SyntaxError, Warnings};
use crate::anim::{DEFAULT_FPS, ParamMask, Track, TrackBuilder, TrackKind};

/// How a file's mask entries map onto the track's parameters.
pub(crate) struct MaskLayout {
    /// Entries per mask line.
    pub len: usize,
    /// Parameter index (FAP/BAP number − 1) of each entry, `None` for an entry that maps to no
    /// parameter (its value is read and dropped).
    pub params: Vec<Option<usize>>,
}

/// What distinguishes the two formats.
pub(crate) trait TrackFormat {
    /// `TrackKind::Face` or `TrackKind::Body`.
    const KIND: TrackKind;
    /// `"fap"` or `"bap"`.
    const FORMAT: &'static str;
    /// The layout for a first mask line of `len` entries, or a description of the accepted
    /// lengths.
    fn layout(len: usize, warnings: &mut Warnings, pos: Pos) -> Result<MaskLayout, String>;
    /// Reads the value(s) of parameter `param` from `toks` into `out`. `single` is true when the
    /// line uses one token per parameter even for FAPs 1 and 2.
    fn read_value(
        param: usize,
        toks: &mut dyn Iterator<Item = lex::Token<'_>>,
        single: bool,
        out: &mut Vec<f32>,
        warnings: &mut Warnings,
    ) -> Result<(), (Pos, SyntaxError)>;
    /// Tokens parameter `param` takes on a value line: `(standard layout, one-token layout)`.
    ///
    /// A parameter `Some(p)` with `(1, 1)` must be one whose [`read_value`](Self::read_value)
    /// is [`read_number`] of one token followed by pushing the value: the reader's fast path
    /// relies on it for lines where every value is finite.
    fn tokens_for(param: Option<usize>) -> (usize, usize);
}

/// Whether [`read`] may take its fast paths (the general path alone gives the same results; the
/// tests compare the two).
#[cfg(not(test))]
#[inline(always)]
fn fast_paths() -> bool {
    true
}

#[cfg(test)]
thread_local! {
    static GENERAL_PATH_ONLY: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

#[cfg(test)]
fn fast_paths() -> bool {
    !GENERAL_PATH_ONLY.with(|c| c.get())
}

/// The header line: `<version> <name> <fps> <frames>`. A name with blanks (tokens between the
/// version and the fps) is joined with single spaces.
struct Header {
    version: String,
    name: String,
    fps: f64,
    frames: u64,
}

fn is_mask_token(t: &[u8]) -> bool {
    t == b"0" || t == b"1"
}

fn looks_like_mask(line: &Line<'_>) -> bool {
    let mut n = 0;
    for t in line.tokens() {
        if !is_mask_token(t.bytes) {
            return false;
        }
        n += 1;
    }
    n >= 60
}

fn parse_header(line: &Line<'_>, file: &str) -> Result<Header, Error> {
    let toks: Vec<lex::Token<'_>> = line.tokens().collect();
    let expected = "a header `<version> <name> <fps> <frames>`";
    if toks.len() < 4 {
        return Err(Error::syntax(
            file,
            toks.first().map_or(line.pos(1), |t| t.pos),
            SyntaxError::Expected {
                expected: expected.into(),
                found: String::from_utf8_lossy(line.bytes).trim().to_string(),
            },
        ));
    }
    let version = &toks[0];
    if !matches!(lex::parse_number(version.bytes), Some(Number::Finite(_))) {
        return Err(Error::syntax(
            file,
            version.pos,
            SyntaxError::Expected {
                expected: "a version number (e.g. 2.1) at the start of the header".into(),
                found: version.display(),
            },
        ));
    }
    let fps_tok = &toks[toks.len() - 2];
    let fps = match lex::parse_number(fps_tok.bytes) {
        Some(Number::Finite(v)) if v > 0.0 => v,
        Some(_) => {
            return Err(Error::syntax(
                file,
                fps_tok.pos,
                SyntaxError::BadFrameRate {
                    found: fps_tok.display(),
                },
            ));
        }
        None => {
            return Err(Error::syntax(
                file,
                fps_tok.pos,
                SyntaxError::Expected {
                    expected: "the frame rate (a number) as the third header field".into(),
                    found: fps_tok.display(),
                },
            ));
        }
    };
    let n_tok = &toks[toks.len() - 1];
    let frames = match lex::parse_int(n_tok.bytes) {
        Some(n) if n >= 0 => n as u64,
        _ => {
            return Err(Error::syntax(
                file,
                n_tok.pos,
                SyntaxError::Expected {
                    expected: "the number of frames (a whole number) as the last header field"
                        .into(),
                    found: n_tok.display(),
                },
            ));
        }
    };
    let name = toks[1..toks.len() - 2]
        .iter()
        .map(|t| String::from_utf8_lossy(t.bytes).into_owned())
        .collect::<Vec<_>>()
        .join(" ");
    Ok(Header {
        version: String::from_utf8_lossy(version.bytes).into_owned(),
        name,
        fps,
        frames,
    })
}

/// The most values reserved ahead on the strength of the header's frame count (64 MiB, an hour
/// of all 186 standard BAPs at 25 fps).
const MAX_RESERVED_VALUES: usize = 1 << 24;

/// What a mask line gave: the parameters it sets, the tokens the frame line needs for them
/// (standard layout, one-token FAP 1/2 layout), and whether every value is one token read with
/// [`read_number`] (see [`TrackFormat::tokens_for`]).
#[derive(Debug, Clone, Copy)]
struct MaskInfo {
    mask: ParamMask,
    costs: (usize, usize),
    simple: bool,
}

/// A `.fap` / `.bap` reader fed one content line at a time: a header (or the first mask line of
/// a header-less stream), then per frame a mask line and a frame line. [`read`] drives it from a
/// file; the live receivers (`crate::live`) from lines and datagrams as they arrive, so a stream
/// is read exactly as the same text in a file would be.
pub(crate) struct TrackReader<F: TrackFormat> {
    file: String,
    warnings: Warnings,
    source: SourceInfo,
    header: Option<Header>,
    builder: TrackBuilder,
    /// The layout taken from the first mask line, and that line's number.
    layout: Option<(MaskLayout, u64)>,
    values: Vec<f32>,
    warned_single: bool,
    /// The mask entries set by [`TrackReader::last_mask_line`].
    set_entries: Vec<usize>,
    /// Whether mask entries map to ascending parameters (all layouts but the old 169-BAP one).
    entries_in_param_order: bool,
    reorder: Vec<(usize, f32)>,
    warned_dropped: bool,
    fast: bool,
    /// The last mask line parsed and what it gave: a mask line with the same bytes gives the same
    /// result (most files repeat one mask line throughout), so it is not parsed again.
    last_mask_line: Vec<u8>,
    last_mask: Option<MaskInfo>,
    /// A mask line read and waiting for its frame line: its number and what it gave.
    awaiting_frame: Option<(u64, MaskInfo)>,
    _format: std::marker::PhantomData<F>,
}

impl<F: TrackFormat> TrackReader<F> {
    /// Starts on the first content line: the header, or the first mask line of a header-less
    /// stream (read as such, with a warning and the default frame rate).
    pub(crate) fn start(first: &Line<'_>, file: &str) -> Result<Self, Error> {
        let mut warnings = Warnings::new(file);
        let headerless = looks_like_mask(first);
        let header = if headerless {
            warnings.push(
                "no-header",
                first.pos(1),
                format!("no header line; assuming {DEFAULT_FPS} fps"),
            );
            None
        } else {
            Some(parse_header(first, file)?)
        };
        let fps = header.as_ref().map_or(DEFAULT_FPS, |h| h.fps);
        if fps < 5.0 {
            warnings.push(
                "fps",
                Pos { line: 1, col: 1 },
                format!("frame rate {fps} fps is implausibly low; kept as written"),
            );
        }
        let mut source = SourceInfo {
            format: F::FORMAT.to_string(),
            ..SourceInfo::default()
        };
        let mut builder = TrackBuilder::new(F::KIND, fps);
        if let Some(h) = &header {
            source.version = Some(h.version.clone());
            source.header_frames = Some(h.frames);
            // Trust the header only as a hint, and only up to a sane size.
            builder.reserve(h.frames.min(1 << 20) as usize, 0);
        }
        let mut reader = TrackReader {
            file: file.to_string(),
            warnings,
            source,
            header,
            builder,
            layout: None,
            values: Vec::with_capacity(400),
            warned_single: false,
            set_entries: Vec::with_capacity(296),
            entries_in_param_order: true,
            reorder: Vec::new(),
            warned_dropped: false,
            fast: fast_paths(),
            last_mask_line: Vec::with_capacity(1024),
            last_mask: None,
            awaiting_frame: None,
            _format: std::marker::PhantomData,
        };
        if headerless {
            reader.line(first)?;
        }
        Ok(reader)
    }

    /// Reads the next content line: a mask line, or the frame line of the mask line before it.
    /// Returns true when a frame was added.
    pub(crate) fn line(&mut self, line: &Line<'_>) -> Result<bool, Error> {
        match self.awaiting_frame.take() {
            None => {
                let info = self.mask_line(line)?;
                self.awaiting_frame = Some((line.number, info));
                Ok(false)
            }
            Some((mask_line_no, info)) => {
                self.frame_line(mask_line_no, info, line)?;
                Ok(true)
            }
        }
    }

    /// The frame rate (the header's, or the default for a header-less stream).
    pub(crate) fn fps(&self) -> f64 {
        self.header.as_ref().map_or(DEFAULT_FPS, |h| h.fps)
    }

    /// Frames read so far.
    pub(crate) fn frames(&self) -> usize {
        self.builder.len()
    }

    /// The track of the frames read so far, and the header's name (the reader goes on).
    pub(crate) fn snapshot(&self) -> Loaded<(String, Track)> {
        Loaded {
            value: (
                self.header
                    .as_ref()
                    .map(|h| h.name.clone())
                    .unwrap_or_default(),
                self.builder.snapshot(),
            ),
            source: self.source.clone(),
            warnings: Vec::new(),
        }
    }

    /// The frames read from record `from` on ([`crate::anim::TrackBuilder::snapshot_since`]),
    /// and the header's name.
    pub(crate) fn snapshot_since(&self, from: usize) -> Loaded<(String, Track)> {
        let mut l = self.snapshot_header();
        l.value.1 = self.builder.snapshot_since(from);
        l
    }

    fn snapshot_header(&self) -> Loaded<(String, Track)> {
        Loaded {
            value: (
                self.header
                    .as_ref()
                    .map(|h| h.name.clone())
                    .unwrap_or_default(),
                Track::new(self.builder.kind(), self.fps()),
            ),
            source: self.source.clone(),
            warnings: Vec::new(),
        }
    }

    /// Mask entries per mask line, once the first mask line has been read.
    pub(crate) fn mask_len(&self) -> Option<usize> {
        self.layout.as_ref().map(|(l, _)| l.len)
    }

    /// Whether the next line is to be a frame line.
    pub(crate) fn awaiting_frame(&self) -> bool {
        self.awaiting_frame.is_some()
    }

    /// The mask line: its layout (the first one sets it), the parameters it sets.
    fn mask_line(&mut self, line: &Line<'_>) -> Result<MaskInfo, Error> {
        if let Some(info) = self.last_mask
            && self.fast
            && line.bytes == &self.last_mask_line[..]
        {
            return Ok(info);
        }
        // `set_entries` is about to change: until this line is read whole, no cached mask.
        self.last_mask = None;
        let file = self.file.as_str();
        let n_tokens = line.tokens().count();
        if self.layout.is_none() {
            let l = F::layout(n_tokens, &mut self.warnings, line.pos(1)).map_err(|expected| {
                Error::syntax(
                    file,
                    line.pos(1),
                    SyntaxError::MaskLength {
                        found: n_tokens,
                        expected,
                    },
                )
            })?;
            self.source.mask_len = Some(l.len);
            self.entries_in_param_order = l.params.iter().flatten().is_sorted();
            self.layout = Some((l, line.number));
        }
        let (lay, first_line) = self.layout.as_ref().expect("layout set above");
        if n_tokens != lay.len {
            let pos = if n_tokens < lay.len {
                line.end_pos()
            } else {
                line.tokens().nth(lay.len).map_or(line.end_pos(), |t| t.pos)
            };
            return Err(Error::syntax(
                file,
                pos,
                SyntaxError::MaskLength {
                    found: n_tokens,
                    expected: format!(
                        "expected {} like the first mask line (line {first_line})",
                        lay.len
                    ),
                },
            ));
        }
        let mut info = MaskInfo {
            mask: ParamMask::EMPTY,
            costs: (0, 0),
            simple: true,
        };
        self.set_entries.clear();
        for (entry, t) in line.tokens().enumerate() {
            match t.bytes {
                b"0" => {}
                b"1" => {
                    let p = lay.params[entry];
                    if let Some(p) = p {
                        info.mask.set(p, true);
                    }
                    self.set_entries.push(entry);
                    let (a, b) = F::tokens_for(p);
                    info.simple &= p.is_some() && (a, b) == (1, 1);
                    info.costs.0 += a;
                    info.costs.1 += b;
                }
                _ => {
                    return Err(Error::syntax(
                        file,
                        t.pos,
                        SyntaxError::MaskDigit { found: t.display() },
                    ));
                }
            }
        }
        if self.builder.is_empty()
            && let Some(h) = &self.header
        {
            // The first mask: room for the values of the frames the header announces if they
            // all carry as many, so that the value store need not grow (by doubling, up to twice
            // the values, and a copy). Again only up to a sane size, since the header may lie.
            let per_frame = F::KIND.values_for(&info.mask).max(1);
            let frames = h.frames.min(1 << 20) as usize;
            self.builder
                .reserve(frames.min(MAX_RESERVED_VALUES / per_frame), per_frame);
        }
        self.last_mask_line.clear();
        self.last_mask_line.extend_from_slice(line.bytes);
        self.last_mask = Some(info);
        Ok(info)
    }

    /// The frame line: frame number and values, in parameter order, added to the track.
    fn frame_line(
        &mut self,
        mask_line_no: u64,
        info: MaskInfo,
        line: &Line<'_>,
    ) -> Result<(), Error> {
        let file = self.file.as_str();
        let mut toks = line.tokens();
        let Some(num_tok) = toks.next() else {
            return Err(Error::syntax(
                file,
                line.pos(1),
                SyntaxError::MissingToken {
                    expected: "a frame number".into(),
                },
            ));
        };
        let number =
            parse_frame_number(&num_tok).map_err(|k| Error::syntax(file, num_tok.pos, k))?;
        self.values.clear();
        // Fast path: the right number of tokens, all finite numbers, one per parameter. Anything
        // else goes the general way, which then finds and reports the problem.
        if !(self.fast
            && info.simple
            && lex::parse_finite_values(toks.rest(), info.costs.0, &mut self.values))
        {
            self.read_values_generally(mask_line_no, info.costs, line, &mut toks)?;
        }
        self.put_in_param_order();
        let number = self.renumber(number, &num_tok)?;
        self.builder
            .push(number, info.mask, &self.values)
            .map_err(|e| Error::syntax(&self.file, num_tok.pos, SyntaxError::Track(e.to_string())))
    }

    /// The values of a frame line the fast path did not take: counted against the mask (either
    /// layout of FAPs 1 and 2), then read entry by entry with their checks and warnings.
    fn read_values_generally<'a>(
        &mut self,
        mask_line_no: u64,
        costs: (usize, usize),
        line: &Line<'a>,
        toks: &mut lex::Tokens<'a>,
    ) -> Result<(), Error> {
        let file = self.file.as_str();
        let found = line.tokens().count() - 1;
        let single = if found == costs.0 {
            false
        } else if found == costs.1 {
            if !self.warned_single {
                self.warned_single = true;
                self.warnings.push(
                    "one-token-high-level",
                    line.pos(1),
                    "FAP 1/2 written as one value each (Greta Java layout); read as \
                     viseme_select1 / expression_select1 at full blend/intensity",
                );
            }
            true
        } else {
            let expected = if costs.0 == costs.1 {
                costs.0.to_string()
            } else {
                format!(
                    "{} (or {} with FAP 1/2 as one value each)",
                    costs.0, costs.1
                )
            };
            let pos = if found > costs.0.max(costs.1) {
                line.tokens()
                    .nth(costs.0.max(costs.1) + 1)
                    .map_or(line.end_pos(), |t| t.pos)
            } else {
                line.end_pos()
            };
            return Err(Error::syntax(
                file,
                pos,
                SyntaxError::ValueCount {
                    expected,
                    found,
                    mask_line: mask_line_no,
                },
            ));
        };
        let (lay, _) = self.layout.as_ref().expect("a mask line came first");
        self.values.clear();
        for &entry in &self.set_entries {
            match lay.params[entry] {
                Some(p) => F::read_value(p, toks, single, &mut self.values, &mut self.warnings)
                    .map_err(|(pos, kind)| Error::syntax(file, pos, kind))?,
                None => {
                    let t = toks.next().expect("value count checked above");
                    if !self.warned_dropped {
                        self.warned_dropped = true;
                        self.warnings.push(
                            "dropped-entry",
                            t.pos,
                            format!(
                                "mask entry {} names no {} parameter; its value is ignored",
                                entry + 1,
                                F::FORMAT.to_uppercase()
                            ),
                        );
                    }
                }
            }
        }
        Ok(())
    }

    /// Values stand in the file in mask-entry order; the track wants them in parameter order.
    /// Only the old 169-BAP layout maps entries out of order (old 48-97 are fingers, new 125-180;
    /// old 98-169 the spine, new 51-122), and its values are one token each.
    fn put_in_param_order(&mut self) {
        if self.entries_in_param_order {
            return;
        }
        let (lay, _) = self.layout.as_ref().expect("a mask line came first");
        self.reorder.clear();
        self.reorder.extend(
            self.set_entries
                .iter()
                .filter_map(|&e| lay.params[e])
                .zip(self.values.iter().copied()),
        );
        debug_assert_eq!(
            self.reorder.len(),
            self.values.len(),
            "one value per reordered entry"
        );
        self.reorder.sort_unstable_by_key(|&(p, _)| p);
        self.values.clear();
        self.values.extend(self.reorder.iter().map(|&(_, v)| v));
    }

    /// The frame number as the track takes it: one that does not follow the last is renumbered
    /// after it, a gap is kept; both with a warning.
    fn renumber(&mut self, number: u32, num_tok: &lex::Token<'_>) -> Result<u32, Error> {
        Ok(match self.builder.last_number() {
            Some(prev) if number <= prev => {
                let renumbered = prev.checked_add(1).ok_or_else(|| {
                    Error::syntax(
                        &self.file,
                        num_tok.pos,
                        SyntaxError::TooManyFrames {
                            limit: u32::MAX as usize,
                        },
                    )
                })?;
                self.warnings.push(
                    "frame-order",
                    num_tok.pos,
                    format!("frame number {number} does not follow {prev}; read as {renumbered}"),
                );
                renumbered
            }
            Some(prev) if number > prev + 1 => {
                self.warnings.push(
                    "frame-gap",
                    num_tok.pos,
                    format!(
                        "frame numbers skip from {prev} to {number}; frame {prev} stays in effect"
                    ),
                );
                number
            }
            _ => number,
        })
    }

    /// The end of the text: the track, its name and what was learnt on the way. A mask line
    /// without its frame line is an error; a header whose frame count differs is a warning.
    pub(crate) fn finish(mut self, comment_lines: u64) -> Result<Loaded<(String, Track)>, Error> {
        if let Some((mask_line_no, _)) = self.awaiting_frame {
            return Err(Error::syntax(
                &self.file,
                Pos {
                    line: mask_line_no + 1,
                    col: 1,
                },
                SyntaxError::MissingFrameLine {
                    mask_line: mask_line_no,
                },
            ));
        }
        if let Some(h) = &self.header
            && h.frames != self.builder.len() as u64
        {
            self.warnings.push(
                "frame-count",
                Pos { line: 1, col: 1 },
                format!(
                    "header says {} frames but the file has {}; the data wins",
                    h.frames,
                    self.builder.len()
                ),
            );
        }
        let name = self.header.map(|h| h.name).unwrap_or_default();
        self.source.comment_lines = comment_lines;
        Ok(Loaded {
            value: (name, self.builder.finish()),
            source: self.source,
            warnings: self.warnings.finish(),
        })
    }
}

/// Whether a line of `tokens` is a mask of `len` entries of format `F` joined with its frame
/// line (a frame number, then as many values as the mask asks for, in either layout of FAPs 1
/// and 2), as VREng sends a frame in one datagram.
pub(crate) fn joins_mask_of<F: TrackFormat>(tokens: &[&[u8]], len: usize) -> bool {
    if tokens.len() <= len || !tokens[..len].iter().all(|t| is_mask_token(t)) {
        return false;
    }
    let mut scratch = Warnings::new("");
    let Ok(layout) = F::layout(len, &mut scratch, Pos::default()) else {
        return false;
    };
    let mut costs = (0, 0);
    for (t, p) in tokens[..len].iter().zip(&layout.params) {
        if *t == b"1" {
            let (a, b) = F::tokens_for(*p);
            costs.0 += a;
            costs.1 += b;
        }
    }
    let values = tokens.len() - len - 1;
    values == costs.0 || values == costs.1
}

/// Whether `len` is a mask length of format `F`.
pub(crate) fn is_mask_len<F: TrackFormat>(len: usize) -> bool {
    F::layout(len, &mut Warnings::new(""), Pos::default()).is_ok()
}

/// Reads a whole `.fap` or `.bap` text into a track.
pub(crate) fn read<F: TrackFormat, R: BufRead>(
    reader: R,
    file: &str,
) -> Result<Loaded<(String, Track)>, Error> {
    let mut lines = LineReader::new(reader, file);
    let Some(first) = lines.next_content_line()? else {
        return Err(Error::syntax(
            file,
            Pos { line: 1, col: 1 },
            SyntaxError::Empty,
        ));
    };
    let mut track = TrackReader::<F>::start(&first, file)?;
    while let Some(line) = lines.next_content_line()? {
        track.line(&line)?;
    }
    track.finish(lines.comments())
}

fn parse_frame_number(t: &lex::Token<'_>) -> Result<u32, SyntaxError> {
    match lex::parse_int(t.bytes) {
        Some(n) if (0..=i64::from(u32::MAX)).contains(&n) => Ok(n as u32),
        Some(n) => Err(SyntaxError::OutOfRange {
            what: "frame number".into(),
            value: n,
            min: 0,
            max: i64::from(u32::MAX),
        }),
        None => Err(SyntaxError::Expected {
            expected: "a frame number (a whole number)".into(),
            found: t.display(),
        }),
    }
}

/// Reads one numeric value token for parameter `what`, clamping non-finite values into
/// `range` with a warning (`inf` to the bound, `nan` to 0).
pub(crate) fn read_number(
    toks: &mut dyn Iterator<Item = lex::Token<'_>>,
    what: &dyn Fn() -> String,
    range: (f32, f32),
    warnings: &mut Warnings,
) -> Result<(f32, Pos), (Pos, SyntaxError)> {
    let t = toks.next().expect("value count checked by the caller");
    match lex::parse_value(t.bytes) {
        Some(Number::Finite(v)) => Ok((v, t.pos)),
        Some(Number::NonFinite(v)) => {
            let clamped = if v.is_nan() {
                0.0
            } else if v > 0.0 {
                range.1
            } else {
                range.0
            };
            warnings.push(
                "non-finite",
                t.pos,
                format!("{} is `{}`; clamped to {clamped}", what(), t.display()),
            );
            Ok((clamped, t.pos))
        }
        None => Err((
            t.pos,
            SyntaxError::Expected {
                expected: format!("a number for {}", what()),
                found: t.display(),
            },
        )),
    }
}

#[cfg(test)]
mod tests {
    //! The fast paths of [`read`] against the general path alone, on generated and mutated
    //! inputs: results, warnings and errors must be identical.

    use super::GENERAL_PATH_ONLY;
    use crate::formats::{bap, fap};

    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u32 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 33) as u32
        }
        fn below(&mut self, n: usize) -> usize {
            self.next() as usize % n
        }
        fn pick<'a>(&mut self, from: &[&'a str]) -> &'a str {
            from[self.below(from.len())]
        }
    }

    /// An unusual value token; `bad` allows tokens that are no number.
    fn odd_value(rng: &mut Rng, bad: bool) -> String {
        match rng.below(if bad { 3 } else { 2 }) {
            0 => rng
                .pick(&["inf", "-inf", "nan", "1.#INF00", "-1.#IND00"])
                .into(),
            1 => rng
                .pick(&[
                    "1.5",
                    "-0.25",
                    "1e3",
                    "-0",
                    "+7",
                    ".5",
                    "1e39",
                    "12345678901234567890",
                ])
                .into(),
            _ => rng.pick(&["x", "1-2", "--3", "+", "0x10"]).into(),
        }
    }

    /// A `.fap` or `.bap`-like text with the variants the readers accept, and some they refuse.
    fn generate(rng: &mut Rng, face: bool) -> Vec<u8> {
        let eol = if rng.below(4) == 0 { "\r\n" } else { "\n" };
        let sep = || " ";
        let mut s = String::new();
        let mask_len = if face {
            [68, 68, 69][rng.below(3)]
        } else {
            [186, 186, 296, 169, 188, 295][rng.below(6)]
        };
        let frames = 1 + rng.below(6);
        match rng.below(4) {
            0 => {}
            1 => s += &format!("# comment{eol}"),
            _ => {}
        }
        if rng.below(5) != 0 {
            let v = if face { "2.1" } else { "3.1" };
            s += &format!("{v} some name 25 {}{eol}", frames + rng.below(2));
        }
        let mut mask: Vec<bool> = vec![true; mask_len];
        let single = face && rng.below(4) == 0;
        let bad = rng.below(4) == 0;
        let mut number = rng.below(3);
        for _ in 0..frames {
            if rng.below(6) == 0 {
                s += rng.pick(&["\n", "# c\n", "  \t\n", "\r\n"]);
            }
            match rng.below(4) {
                0 => mask.iter_mut().for_each(|m| *m = rng.below(2) == 0),
                1 => mask.iter_mut().enumerate().for_each(|(i, m)| *m = i >= 2),
                _ => {}
            }
            let line: Vec<&str> = mask.iter().map(|&m| if m { "1" } else { "0" }).collect();
            s += &line.join(sep());
            s += eol;
            s += &number.to_string();
            for (i, &m) in mask.iter().enumerate() {
                if !m {
                    continue;
                }
                let n = match (face, i, single) {
                    (true, 0, false) => 4,
                    (true, 1, false) => 6,
                    _ => 1,
                };
                for _ in 0..n {
                    s += if rng.below(20) == 0 { "\t" } else { " " };
                    if rng.below(100) == 0 {
                        s += &odd_value(rng, bad);
                    } else {
                        s += &(rng.below(2001) as i64 - 1000).to_string();
                    }
                }
            }
            s += eol;
            number = match rng.below(10) {
                0 => number,
                1 => number + 3,
                _ => number + 1,
            };
        }
        s.into_bytes()
    }

    fn mutate(rng: &mut Rng, bytes: &mut Vec<u8>) {
        const ALPHABET: &[u8] = b" \t\r\n01-+.#9ex\x00\x7f";
        for _ in 0..1 + rng.below(3) {
            if bytes.is_empty() {
                return;
            }
            let at = rng.below(bytes.len());
            let b = ALPHABET[rng.below(ALPHABET.len())];
            match rng.below(3) {
                0 => bytes[at] = b,
                1 => bytes.insert(at, b),
                _ => {
                    bytes.remove(at);
                }
            }
        }
    }

    fn outcome(input: &[u8], face: bool, general_only: bool, capacity: usize) -> String {
        GENERAL_PATH_ONLY.with(|c| c.set(general_only));
        let reader = std::io::BufReader::with_capacity(capacity, input);
        let result = if face {
            fap::read_fap(reader, "t.fap")
        } else {
            bap::read_bap(reader, "t.bap")
        };
        GENERAL_PATH_ONLY.with(|c| c.set(false));
        match result {
            Ok(l) => format!("{:?}\n{:?}\n{:?}", l.value, l.source, l.warnings),
            Err(e) => format!("error: {e}"),
        }
    }

    fn check(input: &[u8], face: bool) {
        let general = outcome(input, face, true, 1 << 16);
        for capacity in [1 << 16, 7] {
            let fast = outcome(input, face, false, capacity);
            assert_eq!(
                fast,
                general,
                "input (capacity {capacity}):\n{}",
                String::from_utf8_lossy(input)
            );
        }
    }

    #[test]
    fn fast_paths_match_the_general_path() {
        let mut rng = Rng(0x5eed);
        let (mut ok, mut err) = (0, 0);
        for case in 0..1500 {
            let face = case % 2 == 0;
            let mut input = generate(&mut rng, face);
            if case % 3 != 0 {
                mutate(&mut rng, &mut input);
            }
            check(&input, face);
            if outcome(&input, face, false, 1 << 16).starts_with("error") {
                err += 1;
            } else {
                ok += 1;
            }
        }
        // Both outcomes are well represented.
        assert!(ok > 250 && err > 250, "{ok} read, {err} refused");
    }

    #[test]
    fn fast_paths_match_the_general_path_on_the_demo_and_samples() {
        check(crate::demo::FAP, true);
        check(crate::demo::BAP, false);
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/samples");
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            let face = match p.extension().and_then(|x| x.to_str()) {
                Some("fap") => true,
                Some("bap") => false,
                _ => continue,
            };
            check(&std::fs::read(&p).unwrap(), face);
        }
    }
}
