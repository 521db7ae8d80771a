//! The binary FBA bitstream: ISO/IEC 14496-2 FBA object, predictive (frame-based,
//! arithmetic-coded) mode, decoded to and encoded from an [`Animation`], exactly as
//! `docs/BITSTREAM.md` describes it.
//!
//! [`bits`] reads and writes bits and start codes; [`arith`] is the adaptive arithmetic coder;
//! [`quant`] the step tables and ranges; [`part`] what the FAP and BAP parts share; [`decode`]
//! and [`encode`] the two directions; [`interp`] the mask-type-2 estimation. The DCT
//! ("segment") mode has no public description and is refused with a clear error.

pub mod arith;
pub mod bits;
pub mod decode;
pub mod encode;
pub mod interp;
pub mod part;
pub mod quant;

use std::fmt;

pub use decode::{DecodeOptions, decode};
pub use encode::{EncodeError, EncodeOptions, EncodeReport, encode, encode_with_epf};
pub use quant::BapSteps;

use crate::anim::Animation;
use crate::anim::{FrameRate, TimeCode};

/// What went wrong in a stream.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ErrorKind {
    /// No fba_object start code (`00 00 01 BA`, or the legacy `00 00 01 01`) anywhere.
    NoStartCode,
    /// The stream ends inside a plane.
    Truncated,
    /// A marker bit is 0.
    Marker,
    /// The arithmetic decoder's code value left its interval (a corrupt run).
    Arith,
    /// `fba_object_coding_type == 1`.
    DctNotSupported,
    /// `bap_mask_type == 2`, which only FAPs have.
    BapMaskType2,
    /// A P-plane carries a part no I-plane has initialised.
    PBeforeI { part: &'static str },
    /// Frame numbers beyond 2^32 (absurd skip counts).
    TooManyFrames,
    /// A viseme or expression field decoded outside its range (0-14 / 0-6 selects, blend and
    /// intensities 0..=B·fap_quant).
    HighLevelRange { field: &'static str, value: i64 },
}

impl fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ErrorKind::NoStartCode => {
                write!(
                    f,
                    "no FBA object start code (00 00 01 BA); not an FBA stream"
                )
            }
            ErrorKind::Truncated => write!(f, "the stream ends inside the plane (truncated)"),
            ErrorKind::Marker => write!(f, "marker bit is 0 (corrupt stream)"),
            ErrorKind::Arith => write!(
                f,
                "arithmetic-coded value out of the model's range (corrupt stream)"
            ),
            ErrorKind::DctNotSupported => {
                write!(f, "DCT-coded FBA (segment mode) is not supported")
            }
            ErrorKind::BapMaskType2 => {
                write!(
                    f,
                    "bap_mask_type 2 is not defined for BAPs (corrupt stream)"
                )
            }
            ErrorKind::PBeforeI { part } => {
                write!(f, "a P-plane carries {part}s before any I-plane did")
            }
            ErrorKind::TooManyFrames => write!(f, "frame numbers beyond 2^32 (absurd skip counts)"),
            ErrorKind::HighLevelRange { field, value } => {
                write!(
                    f,
                    "{field} decoded as {value}, outside its range (corrupt stream)"
                )
            }
        }
    }
}

/// A bitstream error: where (plane index, bit offset from the start of the data) and what.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("plane {plane}, bit offset {bit_offset}: {kind}")]
pub struct Error {
    pub plane: usize,
    pub bit_offset: u64,
    pub kind: ErrorKind,
}

/// One decoded plane.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneInfo {
    pub index: usize,
    /// Bit offset of the plane's first bit (after any plane start code).
    pub bit_offset: u64,
    /// Size in bits.
    pub bits: u64,
    pub is_intra: bool,
    /// 1 FAPs, 2 BAPs, 3 both.
    pub fba_object_mask: u8,
    /// Frame number on the track grid.
    pub frame_number: u32,
    /// Presentation time in seconds (time code when present, else counted, §2.2).
    pub time_s: f64,
    pub frame_rate: Option<FrameRate>,
    pub time_code: Option<TimeCode>,
    pub skip_frames: u64,
    pub fap_quant: Option<u8>,
    pub bap_quant: Option<u8>,
    /// 0 predictive (the only mode decoded).
    pub coding_type: u8,
}

/// The result of decoding: every plane decoded, and the error that stopped decoding, if any.
#[derive(Debug, Clone)]
pub struct Decoded {
    pub animation: Animation,
    pub planes: Vec<PlaneInfo>,
    /// The first frame rate the stream sent.
    pub frame_rate: Option<f64>,
    /// Size of the stream in bytes.
    pub bytes: usize,
    pub error: Option<Error>,
    pub warnings: Vec<String>,
}
