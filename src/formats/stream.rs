//! `.fap` and `.bap` text read as it arrives, a content line at a time (issue #15): the same
//! reader as for files ([`super::text_track`]), so a live stream is read exactly as the same
//! text in a file, with the same errors (`SOURCE:LINE:COLUMN`) and warnings.

use super::lex::Line;
use super::text_track::{self, TrackReader};
use super::{Error, Loaded, TextFormat, bap::BapFormat, fap::FapFormat};
use crate::anim::{Animation, Records};

/// A `.fap` or `.bap` text being read line by line.
pub struct TextStream {
    source: String,
    reader: Reader,
}

enum Reader {
    Face(TrackReader<FapFormat>),
    Body(TrackReader<BapFormat>),
}

impl TextStream {
    /// Starts a stream of `format` (`Fap` or `Bap`) on its first content line: the header, or
    /// the first mask line of a header-less stream. `source` names the stream in errors.
    pub fn start(format: TextFormat, first: &Line<'_>, source: &str) -> Result<Self, Error> {
        let reader = match format {
            TextFormat::Fap => Reader::Face(TrackReader::start(first, source)?),
            TextFormat::Bap => Reader::Body(TrackReader::start(first, source)?),
            TextFormat::Epf => {
                return Err(Error::syntax(
                    source,
                    first.pos(1),
                    super::SyntaxError::Expected {
                        expected: "a .fap or .bap stream".into(),
                        found: "an .epf".into(),
                    },
                ));
            }
        };
        Ok(TextStream {
            source: source.to_string(),
            reader,
        })
    }

    /// Reads the next content line (a mask line, or the frame line after one); true when it
    /// completed a frame. After an error the stream goes on: a bad mask line is dropped, a bad
    /// frame line drops its frame, and the next line is read as a mask line.
    pub fn line(&mut self, line: &Line<'_>) -> Result<bool, Error> {
        match &mut self.reader {
            Reader::Face(r) => r.line(line),
            Reader::Body(r) => r.line(line),
        }
    }

    /// Frames read so far.
    pub fn frames(&self) -> usize {
        match &self.reader {
            Reader::Face(r) => r.frames(),
            Reader::Body(r) => r.frames(),
        }
    }

    /// The frame rate (the header's; the default for a header-less stream).
    pub fn fps(&self) -> f64 {
        match &self.reader {
            Reader::Face(r) => r.fps(),
            Reader::Body(r) => r.fps(),
        }
    }

    /// Entries per mask line, once the first mask line has been read.
    pub fn mask_len(&self) -> Option<usize> {
        match &self.reader {
            Reader::Face(r) => r.mask_len(),
            Reader::Body(r) => r.mask_len(),
        }
    }

    /// Whether the next line is to be a frame line (a mask line was read last).
    pub fn awaiting_frame(&self) -> bool {
        match &self.reader {
            Reader::Face(r) => r.awaiting_frame(),
            Reader::Body(r) => r.awaiting_frame(),
        }
    }

    /// The animation of the frames read so far (no warnings: [`TextStream::finish`] gives
    /// them); the stream goes on.
    pub fn snapshot(&self) -> Loaded<Animation> {
        match &self.reader {
            Reader::Face(r) => super::fap::face_animation(r.snapshot(), &self.source),
            Reader::Body(r) => super::bap::body_animation(r.snapshot(), &self.source),
        }
    }

    /// The frames read since the reader held `from` records ([`Animation::records`]): the
    /// tail of [`TextStream::snapshot`], O(frames since).
    pub fn snapshot_since(&self, from: Records) -> Loaded<Animation> {
        match &self.reader {
            Reader::Face(r) => {
                super::fap::face_animation(r.snapshot_since(from.face), &self.source)
            }
            Reader::Body(r) => {
                super::bap::body_animation(r.snapshot_since(from.body), &self.source)
            }
        }
    }

    /// The animation read, as [`super::fap::read_fap`] / [`super::bap::read_bap`] would give
    /// it for the same text with `comment_lines` comment lines in it.
    pub fn finish(self, comment_lines: u64) -> Result<Loaded<Animation>, Error> {
        Ok(match self.reader {
            Reader::Face(r) => super::fap::face_animation(r.finish(comment_lines)?, &self.source),
            Reader::Body(r) => super::bap::body_animation(r.finish(comment_lines)?, &self.source),
        })
    }
}

/// How a line of a stream splits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineShape {
    /// A mask line alone (its frame line follows).
    Mask,
    /// A mask of `mask_len` entries, then on the same line the frame number and the values.
    Joined { mask_len: usize },
}

/// Mask lengths each format takes, the standard ones first (overview Annexes A and B; 69 as
/// Greta Java writes FAP masks, 169 the old Greta C++ BAP table, 188 and 295 variants seen in
/// real files).
const FAP_LENGTHS: [usize; 2] = [68, 69];
const BAP_LENGTHS: [usize; 5] = [186, 296, 169, 188, 295];

/// What a line of `tokens` is, for a stream whose mask length is `known` (its first mask line's)
/// or not known yet: a mask line alone or a mask joined with its frame line, and the format the
/// mask length says. A line that fits both (an all-zero mask and a frame number could be read
/// as a longer mask) is read as `prefer_joined` says: datagrams carry whole frames, TCP lines
/// one line each. `None`: the line starts no mask of either format.
pub fn line_shape(
    known: Option<(TextFormat, usize)>,
    tokens: &[&[u8]],
    prefer_joined: bool,
) -> Option<(TextFormat, LineShape)> {
    let is_mask = |t: &[u8]| t == b"0" || t == b"1";
    if let Some((format, len)) = known {
        if tokens.len() == len && tokens.iter().all(|t| is_mask(t)) {
            return Some((format, LineShape::Mask));
        }
        return (tokens.len() > len && tokens[..len].iter().all(|t| is_mask(t)))
            .then_some((format, LineShape::Joined { mask_len: len }));
    }
    let joined = BAP_LENGTHS
        .iter()
        .find(|&&len| text_track::joins_mask_of::<BapFormat>(tokens, len))
        .map(|&len| (TextFormat::Bap, LineShape::Joined { mask_len: len }))
        .or_else(|| {
            FAP_LENGTHS
                .iter()
                .find(|&&len| text_track::joins_mask_of::<FapFormat>(tokens, len))
                .map(|&len| (TextFormat::Fap, LineShape::Joined { mask_len: len }))
        });
    let alone = tokens
        .iter()
        .all(|t| is_mask(t))
        .then(|| {
            if text_track::is_mask_len::<FapFormat>(tokens.len()) {
                Some((TextFormat::Fap, LineShape::Mask))
            } else if text_track::is_mask_len::<BapFormat>(tokens.len()) {
                Some((TextFormat::Bap, LineShape::Mask))
            } else {
                None
            }
        })
        .flatten();
    if prefer_joined {
        joined.or(alone)
    } else {
        alone.or(joined)
    }
}

/// The mask lengths of both formats, for messages.
pub fn mask_lengths() -> String {
    format!(
        "{} (.fap) or {} (.bap)",
        FAP_LENGTHS.map(|l| l.to_string()).join(" or "),
        BAP_LENGTHS.map(|l| l.to_string()).join(", ")
    )
}
