//! Live FAP/BAP streams (issue #15): receive frames as a producer sends them, and send files as
//! a producer would.
//!
//! - [`endpoint`]: the URLs (`udp://HOST:PORT`, `tcp://HOST:PORT`);
//! - [`take`]: one take of a text stream, line by line or datagram by datagram, read by the same
//!   reader as files ([`crate::formats::stream`]): frames placed by their numbers, late ones
//!   dropped and counted, gaps counted as lost, bad lines counted per kind, the text kept for
//!   recording;
//! - [`fba_take`]: one take of an `.fba` bitstream over TCP, decoded as its bytes arrive;
//! - [`playout`]: when the viewer shows each frame: the jitter buffer and the drift between
//!   the sender's clock and ours;
//! - [`receive`]: the UDP and TCP receivers (`fbaview listen`);
//! - [`send`]: the sender (`fbaview send`), paced at the file's frame rate;
//! - [`serve`]: `fbaview serve --vreng`, which answers VREng clients as VREng's `vaps` does;
//! - [`thrift`]: Greta's Thrift messages (`greta://`), read from the binary protocol by hand.
//!
//! The wire format is the `.fap` / `.bap` text itself: a header line, then per frame a mask line
//! and a value line, or both joined on one line as VREng's `vaps` server sends them (one
//! datagram per frame, `src/servers/vaps/vaps.cpp` in philippedax/vreng). An empty datagram, or
//! the end of a TCP stream, ends the take. Nothing here knows about rendering.

pub mod endpoint;
pub mod fba_take;
pub mod playout;
pub mod receive;
pub mod send;
pub mod serve;
pub mod take;
pub mod thrift;

pub use endpoint::Endpoint;
pub use fba_take::FbaTake;
pub use receive::{ListenOptions, listen};
pub use send::{SendOptions, send};
pub use take::{Take, TakeSoFar, TakeStatus, TextTake};

/// What can go wrong with a live stream (the take's own bad lines are counted, not errors).
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The URL is not one fbaview can listen on or send to.
    #[error("{url}: {why}")]
    Url { url: String, why: String },
    /// A socket could not be opened, bound, connected, read or written.
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// The file to send could not be read as a text stream.
    #[error(transparent)]
    Format(#[from] crate::formats::Error),
    /// The take ended without one frame.
    #[error("{url}: the take ended without a frame ({why})")]
    Empty { url: String, why: String },
}

impl crate::blame::BadInput for LiveError {
    fn is_bad_input(&self) -> bool {
        match self {
            LiveError::Url { .. } | LiveError::Empty { .. } => true,
            LiveError::Format(e) => e.is_bad_input(),
            LiveError::Io { .. } => false,
        }
    }
}
