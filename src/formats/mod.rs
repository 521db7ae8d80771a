//! The ASCII formats: `.fap` (overview Annex A), `.bap` (Annex B) and `.epf` (Annex C), as
//! `docs/BITSTREAM.md` §8 describes them, with every variant seen in real files; and [`wav`],
//! the sound a `.fap`/`.bap` pair is often delivered with.
//!
//! Readers produce an [`anim::Animation`](crate::anim::Animation) (or, for `.epf`, the per-plane
//! [`EncoderParams`](epf::EncoderParams)) plus positioned warnings; writers consume one. Nothing
//! here knows about bitstreams, skeletons or rendering.

pub mod bap;
pub mod epf;
pub mod fap;
pub mod lex;
pub mod stream;
mod text_track;
pub mod wav;
mod write;

use std::fmt;

pub use write::write_atomically;

/// A 1-based line and column in a text file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Pos {
    pub line: u64,
    pub col: u64,
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.col)
    }
}

/// Something in a file that was accepted but deserves the user's attention.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    pub file: String,
    pub pos: Pos,
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.pos.line == 0 {
            // Not tied to a line (a file-wide note, or a bitstream warning naming its plane).
            write!(f, "{}: warning: {}", self.file, self.message)
        } else {
            write!(f, "{}:{}: warning: {}", self.file, self.pos, self.message)
        }
    }
}

/// What was wrong at a position.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SyntaxError {
    #[error(
        "the file is empty (expected a header line `<version> <name> <fps> <frames>` or a mask line)"
    )]
    Empty,
    #[error("line longer than {limit} bytes; not an FBA text file")]
    LineTooLong { limit: usize },
    #[error("binary data (byte 0x{byte:02x}); expected a text file")]
    Binary { byte: u8 },
    #[error("expected {expected}, found `{found}`")]
    Expected { expected: String, found: String },
    #[error("expected {expected}, found the end of the line")]
    MissingToken { expected: String },
    #[error("mask entry must be 0 or 1, found `{found}`")]
    MaskDigit { found: String },
    #[error("mask has {found} entries; {expected}")]
    MaskLength { found: usize, expected: String },
    #[error(
        "expected {expected} values after the frame number for the mask on line {mask_line}, found {found}"
    )]
    ValueCount {
        expected: String,
        found: usize,
        mask_line: u64,
    },
    #[error(
        "expected the frame-number line for the mask on line {mask_line}, found the end of the file"
    )]
    MissingFrameLine { mask_line: u64 },
    #[error("frame rate must be a positive number, found `{found}`")]
    BadFrameRate { found: String },
    #[error("{what} {value} is out of range {min}..={max}")]
    OutOfRange {
        what: String,
        value: i64,
        min: i64,
        max: i64,
    },
    #[error("too many frames (more than {limit})")]
    TooManyFrames { limit: usize },
    #[error("{0}")]
    Track(String),
    #[error("unknown EPF tag `{found}`")]
    UnknownTag { found: String },
}

/// An error reading or writing one of the text formats.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Malformed input at a known position.
    #[error("{file}:{pos}: {kind}")]
    Syntax {
        file: String,
        pos: Pos,
        kind: SyntaxError,
    },
    /// The operating system refused a read or write.
    #[error("{file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    /// The animation cannot be written in the requested format.
    #[error("{file}: cannot write: {reason}")]
    Unwritable { file: String, reason: String },
}

impl SyntaxError {
    /// A short name of the kind of mistake (live streams count and show each kind once).
    pub fn kind(&self) -> &'static str {
        match self {
            SyntaxError::Empty => "empty",
            SyntaxError::LineTooLong { .. } => "line-too-long",
            SyntaxError::Binary { .. } => "binary",
            SyntaxError::Expected { .. } => "unexpected-token",
            SyntaxError::MissingToken { .. } => "missing-token",
            SyntaxError::MaskDigit { .. } => "mask-digit",
            SyntaxError::MaskLength { .. } => "mask-length",
            SyntaxError::ValueCount { .. } => "value-count",
            SyntaxError::MissingFrameLine { .. } => "missing-values",
            SyntaxError::BadFrameRate { .. } => "frame-rate",
            SyntaxError::OutOfRange { .. } => "out-of-range",
            SyntaxError::TooManyFrames { .. } => "too-many-frames",
            SyntaxError::Track(_) => "track",
            SyntaxError::UnknownTag { .. } => "unknown-tag",
        }
    }
}

impl Error {
    pub(crate) fn syntax(file: &str, pos: Pos, kind: SyntaxError) -> Self {
        Error::Syntax {
            file: file.to_string(),
            pos,
            kind,
        }
    }
}

impl crate::blame::BadInput for Error {
    /// True when the input (not the machine) is at fault: the CLI exits 2 for these.
    fn is_bad_input(&self) -> bool {
        matches!(self, Error::Syntax { .. } | Error::Unwritable { .. })
            || matches!(self, Error::Io { source, .. } if source.kind() == std::io::ErrorKind::NotFound || source.kind() == std::io::ErrorKind::InvalidData)
    }
}

/// Facts about the file an animation was read from, for `info`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SourceInfo {
    /// `"fap"`, `"bap"`, `"epf"`, `"fba"`.
    pub format: String,
    /// Version field of the header (`"2.1"`), if there was a header.
    pub version: Option<String>,
    /// The number of frames the header claimed.
    pub header_frames: Option<u64>,
    /// Entries per mask line as found in the file (68, 69, 169, 186, 188, 295, 296).
    pub mask_len: Option<usize>,
    /// Comment lines (`#`) in the file.
    pub comment_lines: u64,
}

/// What a reader returns: the animation, facts about the source, and warnings.
#[derive(Debug, Clone)]
pub struct Loaded<T> {
    pub value: T,
    pub source: SourceInfo,
    pub warnings: Vec<Warning>,
}

/// Collects warnings, keeping at most [`Warnings::LIMIT`] of each kind so that a file with a
/// million bad values cannot flood memory; the count of dropped ones is reported at the end.
#[derive(Debug)]
pub(crate) struct Warnings {
    file: String,
    list: Vec<Warning>,
    dropped: std::collections::HashMap<&'static str, u64>,
    kept: std::collections::HashMap<&'static str, u64>,
}

impl Warnings {
    pub const LIMIT: u64 = 20;

    pub fn new(file: &str) -> Self {
        Warnings {
            file: file.to_string(),
            list: Vec::new(),
            dropped: Default::default(),
            kept: Default::default(),
        }
    }

    /// Adds a warning of kind `kind` (a short static key used for rate limiting).
    pub fn push(&mut self, kind: &'static str, pos: Pos, message: impl Into<String>) {
        let kept = self.kept.entry(kind).or_insert(0);
        if *kept < Self::LIMIT {
            *kept += 1;
            self.list.push(Warning {
                file: self.file.clone(),
                pos,
                message: message.into(),
            });
        } else {
            *self.dropped.entry(kind).or_insert(0) += 1;
        }
    }

    pub fn finish(mut self) -> Vec<Warning> {
        let mut dropped: Vec<_> = self.dropped.into_iter().collect();
        dropped.sort();
        for (kind, n) in dropped {
            self.list.push(Warning {
                file: self.file.clone(),
                pos: Pos::default(),
                message: format!("{n} more warnings of the kind `{kind}` not shown"),
            });
        }
        self.list
    }
}

/// The text format of a file, from its extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextFormat {
    Fap,
    Bap,
    Epf,
}

impl TextFormat {
    /// The format for a path's extension (case-insensitive), if it is one of ours.
    pub fn from_path(path: &std::path::Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "fap" => Some(TextFormat::Fap),
            "bap" => Some(TextFormat::Bap),
            "epf" => Some(TextFormat::Epf),
            _ => None,
        }
    }
}
