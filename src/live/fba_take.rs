//! One take of a live `.fba` bitstream (issue #15): the bytes as they arrive over TCP, fed to
//! [`StreamDecoder`], the file decoder fed from a buffer that grows, so each frame comes out as
//! soon as its bits have arrived and the take decodes exactly as its recording. An error stops
//! the decoding (a bitstream cannot be picked up again in the middle of a plane) but not the take:
//! the frames before it are kept, the error is counted as bad and told once.

use crate::anim::{Animation, Records};
use crate::codec::DecodeOptions;
use crate::codec::decode::StreamDecoder;
use crate::formats::{Loaded, SourceInfo, Warning};
use crate::load::FileType;

use super::LiveError;
use super::take::{Take, TakeSoFar, TakeStatus};

/// The most bytes of a bitstream a take keeps (`over_cap` counts the reads dropped beyond it).
pub const MAX_FBA_BYTES: usize = 64 << 20;

/// An `.fba` stream being taken.
pub struct FbaTake {
    source: String,
    bytes: Vec<u8>,
    decoder: StreamDecoder,
    status: TakeStatus,
    /// The decoder's error was told.
    told: bool,
}

impl FbaTake {
    /// A take from `source` (its URL, which names it in messages).
    pub fn new(source: &str, options: DecodeOptions) -> FbaTake {
        FbaTake {
            source: source.to_string(),
            bytes: Vec::new(),
            decoder: StreamDecoder::new(options),
            status: TakeStatus {
                format: Some("fba"),
                cap: format!("{} MiB", MAX_FBA_BYTES >> 20),
                ..TakeStatus::default()
            },
            told: false,
        }
    }

    /// Bytes as they came; the first message of a bitstream error, once.
    pub fn bytes(&mut self, chunk: &[u8]) -> Option<String> {
        // The cap on kept frames, counted in bytes for a bitstream: a plane is a few hundred
        // bits at most in practice, so 64 MiB hold more than the text takes' cap of frames.
        if self.bytes.len() + chunk.len() > MAX_FBA_BYTES {
            self.status.over_cap += 1;
            return None;
        }
        self.bytes.extend_from_slice(chunk);
        self.decoder.feed(&self.bytes, false);
        self.update()
    }

    fn update(&mut self) -> Option<String> {
        self.status.frames = self.decoder.planes().len() as u64;
        if self.status.fps.is_none() {
            self.status.fps = self
                .decoder
                .planes()
                .iter()
                .find_map(|p| p.frame_rate.map(|r| r.fps()));
        }
        if let Some(e) = self.decoder.error()
            && !self.told
        {
            self.told = true;
            let message = format!("{}: {e}", self.source);
            self.status.bad.insert("bitstream", (1, message.clone()));
            return Some(message);
        }
        None
    }

    /// No more bytes will come: the rest is decoded as a whole file's would be (a plane cut
    /// short is now an error). The first message of a bitstream error, once.
    pub fn end(&mut self) -> Option<String> {
        self.decoder.feed(&self.bytes, true);
        self.update()
    }

    /// Ends the take.
    pub fn finish(mut self) -> Result<Take, LiveError> {
        self.end();
        if self.decoder.planes().is_empty() {
            return Err(LiveError::Empty {
                url: self.source,
                why: format!("{} bytes, {}", self.bytes.len(), self.status.line()),
            });
        }
        let decoded = self.decoder.finish(self.bytes.len());
        let mut animation = decoded.animation;
        animation.name = self.source.clone();
        let warnings = decoded
            .warnings
            .into_iter()
            .map(|message| Warning {
                file: self.source.clone(),
                pos: Default::default(),
                message,
            })
            .collect();
        Ok(Take {
            format: FileType::Fba,
            animation: Loaded {
                value: animation,
                source: SourceInfo {
                    format: "fba".into(),
                    ..SourceInfo::default()
                },
                warnings,
            },
            bytes: self.bytes,
            status: self.status,
            next: None,
        })
    }
}

impl TakeSoFar for FbaTake {
    fn records(&self) -> Records {
        self.decoder.records()
    }
    fn tail(&self, from: Records) -> Option<Animation> {
        (self.records() != from).then(|| self.decoder.snapshot_since(from))
    }
    fn status(&self) -> &TakeStatus {
        &self.status
    }
    fn snapshot(&self) -> Option<Loaded<Animation>> {
        if self.decoder.planes().is_empty() {
            return None;
        }
        let mut animation = self.decoder.snapshot();
        animation.name = self.source.clone();
        Some(Loaded {
            value: animation,
            source: SourceInfo {
                format: "fba".into(),
                ..SourceInfo::default()
            },
            warnings: Vec::new(),
        })
    }
}
