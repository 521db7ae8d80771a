//! Sound out in a browser through the Web Audio API (issue #18): the [`Pcm`] copied once into an
//! `AudioBuffer`, played by an `AudioBufferSourceNode` from the start frame, and the frame being
//! heard read from the context's clock (`currentTime`; web-sys gives `outputLatency` only behind
//! its unstable APIs, so the output's latency, tens of milliseconds, is not taken off). Browsers start an audio context only after a user gesture: until then the
//! context is `suspended`, the position is `Ok(None)` and the wall clock drives the playhead,
//! and the first click or key resumes it.

use std::sync::Arc;

use web_sys::{AudioBuffer, AudioBufferSourceNode, AudioContext, AudioContextState};

use super::audio_out::{AudioError, AudioSink};
use crate::formats::wav::Pcm;

/// The browser's audio output.
#[derive(Default)]
pub struct WebAudioSink {
    context: Option<AudioContext>,
    /// The sound last copied in (by its address) and its buffer.
    buffer: Option<(*const Pcm, AudioBuffer)>,
    source: Option<AudioBufferSourceNode>,
    /// The context time at which frame `from` of the last start is heard, and its rate.
    started: Option<(f64, i64, f64)>,
    broken: Option<AudioError>,
    /// What `data-audio` on the page's body last said.
    reported: String,
}

// The sink lives on the page's one thread (a web build has no other); `AudioSink: Send` is for
// the desktop's writer thread.
unsafe impl Send for WebAudioSink {}

fn browser(e: wasm_bindgen::JsValue) -> AudioError {
    AudioError::Browser(format!("{e:?}"))
}

impl WebAudioSink {
    fn context(&mut self) -> Result<AudioContext, AudioError> {
        if let Some(c) = &self.context {
            return Ok(c.clone());
        }
        let c = AudioContext::new().map_err(browser)?;
        self.context = Some(c.clone());
        Ok(c)
    }

    /// The sound's samples as an `AudioBuffer` (planar float), made once per sound.
    fn buffer(&mut self, ctx: &AudioContext, pcm: &Arc<Pcm>) -> Result<AudioBuffer, AudioError> {
        let key = Arc::as_ptr(pcm);
        if let Some((k, b)) = &self.buffer
            && *k == key
        {
            return Ok(b.clone());
        }
        let channels = u32::from(pcm.channels.max(1));
        let frames = u32::try_from(pcm.frames().max(1)).unwrap_or(u32::MAX);
        let b = ctx
            .create_buffer(channels, frames, pcm.rate as f32)
            .map_err(browser)?;
        let mut plane = vec![0f32; frames as usize];
        for c in 0..channels as usize {
            for (f, v) in plane.iter_mut().enumerate() {
                let i = f * channels as usize + c;
                *v = pcm.samples.get(i).map_or(0.0, |&s| f32::from(s) / 32768.0);
            }
            b.copy_to_channel(&plane, c as i32).map_err(browser)?;
        }
        self.buffer = Some((key, b.clone()));
        Ok(b)
    }

    /// Tells the page what is heard: `data-audio` on its body is the context's state and
    /// whether a sound plays (`running, playing`; `suspended, playing` before the first
    /// gesture), the browser tests' view of the sound.
    fn report(&mut self) {
        let state = match self.context.as_ref().map(AudioContext::state) {
            Some(AudioContextState::Running) => "running",
            Some(AudioContextState::Suspended) => "suspended",
            Some(AudioContextState::Closed) => "closed",
            Some(_) => "unknown",
            None => "none",
        };
        let playing = if self.source.is_some() {
            "playing"
        } else {
            "stopped"
        };
        let now = format!("{state}, {playing}");
        if now != self.reported {
            super::platform::web::set_body_data("audio", &now);
            self.reported = now;
        }
    }

    fn try_start(&mut self, pcm: &Arc<Pcm>, from: i64) -> Result<(), AudioError> {
        let ctx = self.context()?;
        if ctx.state() == AudioContextState::Suspended {
            // Allowed once the page had a user gesture; before that the promise waits.
            let _ = ctx.resume();
        }
        let buffer = self.buffer(&ctx, pcm)?;
        let source = ctx.create_buffer_source().map_err(browser)?;
        source.set_buffer(Some(&buffer));
        source
            .connect_with_audio_node(&ctx.destination())
            .map_err(browser)?;
        let rate = f64::from(pcm.rate.max(1));
        let now = ctx.current_time();
        // Negative `from`: that much silence first.
        let (when, offset) = if from < 0 {
            (now + -from as f64 / rate, 0.0)
        } else {
            (now, from as f64 / rate)
        };
        source
            .start_with_when_and_grain_offset(when, offset)
            .map_err(browser)?;
        self.source = Some(source);
        self.started = Some((now, from, rate));
        Ok(())
    }
}

impl AudioSink for WebAudioSink {
    fn start(&mut self, pcm: Arc<Pcm>, from: i64) {
        self.stop();
        if let Err(e) = self.try_start(&pcm, from) {
            self.broken = Some(e);
        }
        self.report();
    }

    fn stop(&mut self) {
        if let Some(s) = self.source.take() {
            #[allow(deprecated)]
            let _ = s.stop();
            let _ = s.disconnect();
        }
        self.started = None;
        self.report();
    }

    fn position(&mut self) -> Result<Option<f64>, AudioError> {
        self.report();
        if let Some(e) = &self.broken {
            return Err(e.clone());
        }
        let (Some(ctx), Some((at, from, rate))) = (&self.context, self.started) else {
            return Ok(None);
        };
        if ctx.state() != AudioContextState::Running {
            return Ok(None);
        }
        let heard = ctx.current_time();
        Ok(Some(from as f64 + (heard - at).max(0.0) * rate))
    }
}
