//! Sound out: the [`AudioSink`] the viewer plays through and why there may be no sound
//! ([`AudioError`]). The platform's sink is `audio_alsa` on the desktop (ALSA, loaded at run
//! time) and `audio_web` in a browser (the Web Audio API); tests use a simulated one.

use std::sync::Arc;

use crate::formats::wav::Pcm;

/// The ALSA library looked for.
pub const LIBRARY: &str = "libasound.so.2";

/// A sound device that plays [`Pcm`] and says how far it got.
pub trait AudioSink: Send {
    /// Plays `pcm` from sample frame `from` on (negative: that many frames of silence first;
    /// silence after its end), dropping whatever was playing.
    fn start(&mut self, pcm: Arc<Pcm>, from: i64);
    /// Stops at once, dropping what is queued.
    fn stop(&mut self);
    /// The sample frame being heard now, counted like `from` of the last start (fractional),
    /// `Ok(None)` while the device is starting or stopped, or why there is no sound.
    fn position(&mut self) -> Result<Option<f64>, AudioError>;
}

/// Why there is no sound (a web build makes only `Browser`; the rest are ALSA's).
#[cfg_attr(target_arch = "wasm32", allow(dead_code))]
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AudioError {
    /// The ALSA library is not installed (or not loadable).
    #[error("cannot load {LIBRARY} ({reason}); install libasound2 for sound")]
    Library {
        /// What the dynamic loader said.
        reason: String,
    },
    /// The library lacks a function this output needs.
    #[error("{LIBRARY} has no {symbol} ({reason})")]
    Symbol {
        /// The missing function.
        symbol: &'static str,
        /// What the dynamic loader said.
        reason: String,
    },
    /// The device could not be opened (none, busy, or a bad name).
    #[error("cannot open the sound device \"{device}\": {reason}")]
    Open {
        /// The ALSA device name.
        device: String,
        /// `snd_strerror`'s words.
        reason: String,
    },
    /// The device refused the sound's format.
    #[error("the sound device cannot play {channels} channel(s) at {rate} Hz: {reason}")]
    Format {
        /// Sample frames per second.
        rate: u32,
        /// Channels.
        channels: u16,
        /// `snd_strerror`'s words.
        reason: String,
    },
    /// Writing to the device failed and could not be recovered.
    #[error("the sound device failed while playing: {0}")]
    Write(String),
    /// The device was opened but no sound came out of it in time.
    #[error("the sound device did not start")]
    Stalled,
    /// The writer thread could not be started.
    #[error("cannot start the audio thread: {0}")]
    Thread(String),
    /// The browser gave no audio context (or refused to start it): its words.
    #[cfg(target_arch = "wasm32")]
    #[error("no sound in this browser: {0}")]
    Browser(String),
}
