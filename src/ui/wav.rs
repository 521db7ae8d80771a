//! A `.wav` beside the animation, read for its waveform (the timeline's audio lane): RIFF/WAVE
//! with PCM 8/16/24/32-bit integer or 32-bit float samples, any channel count, reduced to a
//! min/max envelope. Playback is not implemented.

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

/// Reads the waveform of a WAV file's bytes.
pub fn read(bytes: &[u8]) -> Result<Waveform, String> {
    let bad = |m: &str| Err(format!("not a WAV file I can read: {m}"));
    if bytes.len() < 12 || &bytes[0..4] != b"RIFF" || &bytes[8..12] != b"WAVE" {
        return bad("no RIFF/WAVE header");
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
                return bad("data before fmt");
            };
            return envelope(body, format, channels, rate, bits);
        }
        at += 8 + len + (len & 1);
    }
    bad("no data chunk")
}

fn envelope(
    data: &[u8],
    format: u16,
    channels: u16,
    rate: u32,
    bits: u16,
) -> Result<Waveform, String> {
    // 1 PCM, 3 IEEE float, 0xFFFE extensible (read as integer PCM of its bit depth).
    let float = match (format, bits) {
        (1 | 0xFFFE, 8 | 16 | 24 | 32) => false,
        (3, 32) => true,
        _ => {
            return Err(format!(
                "unsupported WAV sample format {format} with {bits} bits"
            ));
        }
    };
    if channels == 0 || rate == 0 {
        return Err("a WAV file without channels or sample rate".into());
    }
    let width = usize::from(bits / 8);
    let frame = width * usize::from(channels);
    let frames = data.len() / frame;
    let sample = |i: usize| -> f32 {
        let b = &data[i..i + width];
        match (width, float) {
            (1, _) => (f32::from(b[0]) - 128.0) / 128.0,
            (2, _) => f32::from(i16::from_le_bytes([b[0], b[1]])) / 32768.0,
            (3, _) => (i32::from_le_bytes([0, b[0], b[1], b[2]]) >> 8) as f32 / 8_388_608.0,
            (4, false) => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32 / 2_147_483_648.0,
            (_, _) => {
                let v = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                if v.is_finite() {
                    v.clamp(-1.0, 1.0)
                } else {
                    0.0
                }
            }
        }
    };
    let buckets = BUCKETS.min(frames.max(1));
    let mut peaks = vec![(0.0f32, 0.0f32); if frames == 0 { 0 } else { buckets }];
    for f in 0..frames {
        let k = f * buckets / frames;
        let p = &mut peaks[k];
        for c in 0..usize::from(channels) {
            let v = sample(f * frame + c * width);
            p.0 = p.0.min(v);
            p.1 = p.1.max(v);
        }
    }
    Ok(Waveform {
        duration: frames as f64 / f64::from(rate),
        peaks,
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

    #[test]
    fn rejects_what_it_cannot_read_without_panicking() {
        assert!(read(b"").is_err());
        assert!(read(b"RIFF\0\0\0\0WAVE").is_err());
        let mut w = sine_wav(0.1, 0.5);
        w[20] = 2; // ADPCM
        assert!(read(&w).is_err());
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
