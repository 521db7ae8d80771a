//! The reader shared by `.fap` and `.bap`: a header line, then per frame a mask line and a line
//! with the frame number and the values of the masked parameters (overview Annexes A and B;
//! `fba-bitstream.md` §8.1, §8.2).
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
    fn tokens_for(param: Option<usize>) -> (usize, usize);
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

/// Reads a whole `.fap` or `.bap` text into a track.
pub(crate) fn read<F: TrackFormat, R: BufRead>(
    reader: R,
    file: &str,
) -> Result<Loaded<(String, Track)>, Error> {
    let mut lines = LineReader::new(reader, file);
    let mut warnings = Warnings::new(file);
    let mut source = SourceInfo {
        format: F::FORMAT.to_string(),
        ..SourceInfo::default()
    };

    // The header, or the first mask line of a header-less stream.
    let (header, mut pending_mask) = {
        let Some(first) = lines.next_content_line()? else {
            return Err(Error::syntax(
                file,
                Pos { line: 1, col: 1 },
                SyntaxError::Empty,
            ));
        };
        if looks_like_mask(&first) {
            warnings.push(
                "no-header",
                first.pos(1),
                format!("no header line; assuming {DEFAULT_FPS} fps"),
            );
            (None, Some((first.number, first.bytes.to_vec())))
        } else {
            (Some(parse_header(&first, file)?), None)
        }
    };
    let fps = header.as_ref().map_or(DEFAULT_FPS, |h| h.fps);
    if fps < 5.0 {
        warnings.push(
            "fps",
            Pos { line: 1, col: 1 },
            format!("frame rate {fps} fps is implausibly low; kept as written"),
        );
    }
    if let Some(h) = &header {
        source.version = Some(h.version.clone());
        source.header_frames = Some(h.frames);
    }

    let mut builder = TrackBuilder::new(F::KIND, fps);
    if let Some(h) = &header {
        // Trust the header only as a hint, and only up to a sane size.
        builder.reserve(h.frames.min(1 << 20) as usize, 0);
    }
    let mut layout: Option<(MaskLayout, u64)> = None;
    let mut values: Vec<f32> = Vec::with_capacity(400);
    let mut warned_single = false;
    let mut set_entries: Vec<usize> = Vec::with_capacity(296);
    let mut warned_dropped = false;
    loop {
        // 1. The mask line.
        let (mask_line_no, mask, costs) = {
            let owned;
            let line = match pending_mask.take() {
                Some((n, bytes)) => {
                    owned = bytes;
                    Line {
                        number: n,
                        bytes: &owned,
                    }
                }
                None => match lines.next_content_line()? {
                    Some(l) => l,
                    None => break,
                },
            };
            let n_tokens = line.tokens().count();
            if layout.is_none() {
                let l = F::layout(n_tokens, &mut warnings, line.pos(1)).map_err(|expected| {
                    Error::syntax(
                        file,
                        line.pos(1),
                        SyntaxError::MaskLength {
                            found: n_tokens,
                            expected,
                        },
                    )
                })?;
                source.mask_len = Some(l.len);
                layout = Some((l, line.number));
            }
            let (lay, first_line) = layout.as_ref().expect("layout set above");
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
            let mut mask = ParamMask::EMPTY;
            // Tokens the value line needs: (standard layout, one-token FAP 1/2 layout).
            let mut costs = (0usize, 0usize);
            set_entries.clear();
            for (entry, t) in line.tokens().enumerate() {
                match t.bytes {
                    b"0" => {}
                    b"1" => {
                        let p = lay.params[entry];
                        if let Some(p) = p {
                            mask.set(p, true);
                        }
                        set_entries.push(entry);
                        let (a, b) = F::tokens_for(p);
                        costs.0 += a;
                        costs.1 += b;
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
            (line.number, mask, costs)
        };
        let (lay, _) = layout.as_ref().expect("layout set");

        // 2. The frame line: frame number and values.
        let Some(line) = lines.next_content_line()? else {
            return Err(Error::syntax(
                file,
                Pos {
                    line: mask_line_no + 1,
                    col: 1,
                },
                SyntaxError::MissingFrameLine {
                    mask_line: mask_line_no,
                },
            ));
        };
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
        let found = line.tokens().count() - 1;
        let single = if found == costs.0 {
            false
        } else if found == costs.1 {
            if !warned_single {
                warned_single = true;
                warnings.push(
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

        values.clear();
        for &entry in &set_entries {
            match lay.params[entry] {
                Some(p) => F::read_value(p, &mut toks, single, &mut values, &mut warnings)
                    .map_err(|(pos, kind)| Error::syntax(file, pos, kind))?,
                None => {
                    let t = toks.next().expect("value count checked above");
                    if !warned_dropped {
                        warned_dropped = true;
                        warnings.push(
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

        let number = match builder.last_number() {
            Some(prev) if number <= prev => {
                let renumbered = prev.checked_add(1).ok_or_else(|| {
                    Error::syntax(
                        file,
                        num_tok.pos,
                        SyntaxError::TooManyFrames {
                            limit: u32::MAX as usize,
                        },
                    )
                })?;
                warnings.push(
                    "frame-order",
                    num_tok.pos,
                    format!("frame number {number} does not follow {prev}; read as {renumbered}"),
                );
                renumbered
            }
            Some(prev) if number > prev + 1 => {
                warnings.push(
                    "frame-gap",
                    num_tok.pos,
                    format!(
                        "frame numbers skip from {prev} to {number}; frame {prev} stays in effect"
                    ),
                );
                number
            }
            _ => number,
        };
        builder
            .push(number, mask, &values)
            .map_err(|e| Error::syntax(file, num_tok.pos, SyntaxError::Track(e.to_string())))?;
    }

    if let Some(h) = &header
        && h.frames != builder.len() as u64
    {
        warnings.push(
            "frame-count",
            Pos { line: 1, col: 1 },
            format!(
                "header says {} frames but the file has {}; the data wins",
                h.frames,
                builder.len()
            ),
        );
    }
    let name = header.map(|h| h.name).unwrap_or_default();
    Ok(Loaded {
        value: (name, builder.finish()),
        source,
        warnings: warnings.finish(),
    })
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
