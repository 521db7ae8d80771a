//! A `.wav` beside the animation, read for playback and for its waveform (the timeline's audio
//! lane): RIFF/WAVE with PCM 8/16/24/32-bit integer or 32-bit float samples, any channel count,
//! decoded to 16-bit [`Pcm`] (what the viewer's `ui::audio_out` plays) and reduced to a min/max envelope.

use std::sync::Arc;

/// Envelope buckets kept (about one per timeline pixel on a wide screen).
const BUCKETS: usize = 2048;

/// The sound's shape over time.
#[derive(Debug, Clone, PartialEq)]
pub struct Waveform {
    /// Length in seconds.
    pub duration: f64,
    /// Per bucket, the smallest and largest sample (−1..1), buckets evenly over the duration.
    pub peaks: Vec<(f32, f32)>,
}

/// Decoded samples, ready to play.
#[derive(Clone, PartialEq, Eq)]
pub struct Pcm {
    /// Sample frames per second.
    pub rate: u32,
    /// Channels (at least 1), interleaved in `samples`.
    pub channels: u16,
    /// Signed 16-bit samples, frame after frame, each frame one sample per channel.
    pub samples: Vec<i16>,
}

impl Pcm {
    /// Sample frames (one sample per channel each).
    pub fn frames(&self) -> u64 {
        (self.samples.len() / usize::from(self.channels.max(1))) as u64
    }

    /// Length in seconds.
    pub fn duration(&self) -> f64 {
        self.frames() as f64 / f64::from(self.rate.max(1))
    }
}

impl std::fmt::Debug for Pcm {
    // Millions of samples say nothing in a debug print: the shape does.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Pcm")
            .field("rate", &self.rate)
            .field("channels", &self.channels)
            .field("frames", &self.frames())
            .finish()
    }
}

/// A decoded `.wav`: the samples to play and the envelope to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Sound {
    /// The samples (shared: the audio output's writer thread reads them while they play).
    pub pcm: Arc<Pcm>,
    /// The envelope.
    pub waveform: Waveform,
}

/// Why a `.wav` could not be read.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WavError {
    /// The first 12 bytes are not `RIFF`, a length, `WAVE`.
    #[error("not a WAV file I can read: no RIFF/WAVE header")]
    NoHeader,
    /// The `data` chunk comes before any `fmt ` chunk.
    #[error("not a WAV file I can read: data before fmt")]
    DataBeforeFmt,
    /// No `data` chunk.
    #[error("not a WAV file I can read: no data chunk")]
    NoData,
    /// A sample format other than integer PCM of 8, 16, 24 or 32 bits or 32-bit float.
    #[error("unsupported WAV sample format {format} with {bits} bits")]
    SampleFormat {
        /// The `fmt ` chunk's format tag.
        format: u16,
        /// Bits per sample.
        bits: u16,
    },
    /// No channels or a sample rate of 0.
    #[error("a WAV file without channels or sample rate")]
    NoChannelsOrRate,
}

/// Reads the waveform of a WAV file's bytes.
pub fn read(bytes: &[u8]) -> Result<Waveform, WavError> {
    decode(bytes).map(|s| s.waveform)
}

/// Decodes a WAV file's bytes into samples and their waveform.
pub fn decode(bytes: &[u8]) -> Result<Sound, WavError> {
    if bytes.len() < 12 || &bytes[0..4] != b"RIFF" || &bytes[8..12] != b"WAVE" {
        return Err(WavError::NoHeader);
    }
    let u16_at = |b: &[u8], i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
    let u32_at = |b: &[u8], i: usize| u32::from_le_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    let mut fmt: Option<(u16, u16, u32, u16)> = None;
    let mut at = 12;
    while at + 8 <= bytes.len() {
        let id = &bytes[at..at + 4];
        let len = u32_at(bytes, at + 4) as usize;
        let body = &bytes[at + 8..(at + 8).saturating_add(len).min(bytes.len())];
        if id == b"fmt " && body.len() >= 16 {
            fmt = Some((
                u16_at(body, 0),
                u16_at(body, 2),
                u32_at(body, 4),
                u16_at(body, 14),
            ));
        } else if id == b"data" {
            let Some((format, channels, rate, bits)) = fmt else {
                return Err(WavError::DataBeforeFmt);
            };
            return convert(body, format, channels, rate, bits);
        }
        at += 8 + len + (len & 1);
    }
    Err(WavError::NoData)
}

fn convert(
    data: &[u8],
    format: u16,
    channels: u16,
    rate: u32,
    bits: u16,
) -> Result<Sound, WavError> {
    // 1 PCM, 3 IEEE float, 0xFFFE extensible (read as integer PCM of its bit depth).
    let float = match (format, bits) {
        (1 | 0xFFFE, 8 | 16 | 24 | 32) => false,
        (3, 32) => true,
        _ => return Err(WavError::SampleFormat { format, bits }),
    };
    if channels == 0 || rate == 0 {
        return Err(WavError::NoChannelsOrRate);
    }
    let width = usize::from(bits / 8);
    let frame = width * usize::from(channels);
    let frames = data.len() / frame;
    // The sample at byte `i` as −1..1 (the envelope) and as 16 bits (playback: the top 16 bits
    // of wider integers, floats scaled by 32767 and rounded).
    let sample = |i: usize| -> (f32, i16) {
        let b = &data[i..i + width];
        match (width, float) {
            (1, _) => {
                let v = i16::from(b[0]) - 128;
                (f32::from(v) / 128.0, v << 8)
            }
            (2, _) => {
                let v = i16::from_le_bytes([b[0], b[1]]);
                (f32::from(v) / 32768.0, v)
            }
            (3, _) => {
                let v = i32::from_le_bytes([0, b[0], b[1], b[2]]) >> 8;
                (v as f32 / 8_388_608.0, (v >> 8) as i16)
            }
            (4, false) => {
                let v = i32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                (v as f32 / 2_147_483_648.0, (v >> 16) as i16)
            }
            (_, _) => {
                let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                let v = if v.is_finite() {
                    v.clamp(-1.0, 1.0)
                } else {
                    0.0
                };
                (v, (v * 32767.0).round() as i16)
            }
        }
    };
    let buckets = BUCKETS.min(frames.max(1));
    let mut peaks = vec![(0.0f32, 0.0f32); if frames == 0 { 0 } else { buckets }];
    let mut samples = Vec::with_capacity(frames * usize::from(channels));
    for f in 0..frames {
        let k = f * buckets / frames;
        let p = &mut peaks[k];
        for c in 0..usize::from(channels) {
            let (v, s) = sample(f * frame + c * width);
            p.0 = p.0.min(v);
            p.1 = p.1.max(v);
            samples.push(s);
        }
    }
    Ok(Sound {
        pcm: Arc::new(Pcm {
            rate,
            channels,
            samples,
        }),
        waveform: Waveform {
            duration: frames as f64 / f64::from(rate),
            peaks,
        },
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A mono 16-bit WAV of `seconds` of a 440 Hz sine at `amplitude`.
    pub(crate) fn sine_wav(seconds: f64, amplitude: f32) -> Vec<u8> {
        let rate = 8000u32;
        let n = (seconds * f64::from(rate)) as usize;
        let mut data = Vec::with_capacity(n * 2);
        for i in 0..n {
            let v = (i as f32 / rate as f32 * 440.0 * std::f32::consts::TAU).sin() * amplitude;
            data.extend_from_slice(&((v * 32767.0) as i16).to_le_bytes());
        }
        let mut out = Vec::new();
        out.extend_from_slice(b"RIFF");
        out.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
        out.extend_from_slice(b"WAVEfmt ");
        out.extend_from_slice(&16u32.to_le_bytes());
        out.extend_from_slice(&1u16.to_le_bytes());
        out.extend_from_slice(&1u16.to_le_bytes());
        out.extend_from_slice(&rate.to_le_bytes());
        out.extend_from_slice(&(rate * 2).to_le_bytes());
        out.extend_from_slice(&2u16.to_le_bytes());
        out.extend_from_slice(&16u16.to_le_bytes());
        out.extend_from_slice(b"data");
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(&data);
        out
    }

    #[test]
    fn reads_a_sine() {
        let w = read(&sine_wav(2.0, 0.5)).unwrap();
        assert!((w.duration - 2.0).abs() < 1e-9);
        assert_eq!(w.peaks.len(), BUCKETS);
        let lo = w.peaks.iter().map(|p| p.0).fold(0.0, f32::min);
        let hi = w.peaks.iter().map(|p| p.1).fold(0.0, f32::max);
        assert!(
            (hi - 0.5).abs() < 0.01 && (lo + 0.5).abs() < 0.01,
            "{lo} {hi}"
        );
    }

    /// A WAV of `channels` channels at 1000 Hz holding `data` (the samples' bytes) in `format`
    /// (1 integer, 3 float) at `bits`.
    fn wav_of(format: u16, channels: u16, bits: u16, data: &[u8]) -> Vec<u8> {
        let rate = 1000u32;
        let block = channels * bits / 8;
        let mut out = b"RIFF".to_vec();
        out.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
        out.extend_from_slice(b"WAVEfmt ");
        out.extend_from_slice(&16u32.to_le_bytes());
        out.extend_from_slice(&format.to_le_bytes());
        out.extend_from_slice(&channels.to_le_bytes());
        out.extend_from_slice(&rate.to_le_bytes());
        out.extend_from_slice(&(rate * u32::from(block)).to_le_bytes());
        out.extend_from_slice(&block.to_le_bytes());
        out.extend_from_slice(&bits.to_le_bytes());
        out.extend_from_slice(b"data");
        out.extend_from_slice(&(data.len() as u32).to_le_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn decodes_interleaved_16_bit_stereo_as_it_is() {
        let values: [i16; 6] = [0, -1, 32767, -32768, 1234, -4321];
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let s = decode(&wav_of(1, 2, 16, &data)).unwrap();
        assert_eq!((s.pcm.rate, s.pcm.channels, s.pcm.frames()), (1000, 2, 3));
        assert_eq!(s.pcm.samples, values);
        assert!((s.pcm.duration() - 0.003).abs() < 1e-12);
        assert!((s.waveform.duration - 0.003).abs() < 1e-12);
        // Three frames, three buckets: each the min and max over both channels.
        assert_eq!(
            s.waveform.peaks,
            [
                (-1.0 / 32768.0, 0.0),
                (-1.0, 32767.0 / 32768.0),
                (-4321.0 / 32768.0, 1234.0 / 32768.0)
            ]
        );
    }

    #[test]
    fn other_depths_become_16_bits() {
        // 8-bit is unsigned around 128.
        let s = decode(&wav_of(1, 1, 8, &[128, 0, 255, 129])).unwrap();
        assert_eq!(s.pcm.samples, [0, -32768, 32512, 256]);
        // 24-bit: the top 16 bits.
        let s = decode(&wav_of(1, 1, 24, &[0x56, 0x34, 0x12, 0xFF, 0xFF, 0xFF])).unwrap();
        assert_eq!(s.pcm.samples, [0x1234, -1]);
        // 32-bit integer: the top 16 bits.
        let data: Vec<u8> = [0x7FFF_FFFFi32, -0x8000_0000, 0x0001_8000]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let s = decode(&wav_of(1, 1, 32, &data)).unwrap();
        assert_eq!(s.pcm.samples, [32767, -32768, 1]);
        // Float: clamped to ±1, scaled by 32767 and rounded; NaN is silence.
        let data: Vec<u8> = [0.5f32, -1.0, 2.0, f32::NAN]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let s = decode(&wav_of(3, 1, 32, &data)).unwrap();
        assert_eq!(s.pcm.samples, [16384, -32767, 32767, 0]);
        assert_eq!(s.waveform.peaks[2], (0.0, 1.0));
    }

    #[test]
    fn an_odd_tail_is_left_out() {
        // Two stereo 16-bit frames and half of a third.
        let data = [1, 0, 2, 0, 3, 0, 4, 0, 5, 0];
        let s = decode(&wav_of(1, 2, 16, &data)).unwrap();
        assert_eq!(s.pcm.samples, [1, 2, 3, 4]);
        assert_eq!(s.pcm.frames(), 2);
    }

    #[test]
    fn rejects_what_it_cannot_read_without_panicking() {
        assert_eq!(read(b""), Err(WavError::NoHeader));
        assert_eq!(read(b"RIFF\0\0\0\0WAVE"), Err(WavError::NoData));
        let mut w = sine_wav(0.1, 0.5);
        w[20] = 2; // ADPCM
        assert_eq!(
            read(&w),
            Err(WavError::SampleFormat {
                format: 2,
                bits: 16
            })
        );
        let mut w = sine_wav(0.1, 0.5);
        w.truncate(50);
        assert!(read(&w).is_ok_and(|w| w.peaks.len() <= 3));
        // A chunk length past the end.
        let mut w = sine_wav(0.1, 0.5);
        w[16] = 0xFF;
        w[17] = 0xFF;
        assert!(read(&w).is_err());
    }
}
