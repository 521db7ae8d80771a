//! `cargo xtask demo`: the bundled demo animation, authored here as keyframed curves, encoded
//! with fbaview's own FBA encoder into `assets/demo.fba` (what the viewer opens on), with a
//! synthesized voice-like sound in sync with its visemes, `assets/demo.wav`. The decoded stream
//! is also written as `assets/demo.fap` and `assets/demo.bap` (fbaview's text writers), so the
//! three forms hold the same values.
//!
//! 10 s at 25 fps. Face: three spoken phrases as viseme sequences (FAP 1, with coarticulation
//! blends), joy fading in, surprise during a shrug, back to joy; blinks, a glance aside, brows on
//! the greeting. Body: the right arm lifts and waves, both shoulders shrug with the forearms
//! turned out, the head nods and tilts, the left hand opens towards the viewer, the torso sways.

use std::path::Path;

use anyhow::{Context, Result, bail};
use fbaview::anim::{Animation, DEFAULT_FPS, ParamMask, Track, TrackBuilder, TrackKind};
use fbaview::codec::{EncodeOptions, encode};
use fbaview::standard::bap::bap_by_name;
use fbaview::standard::fap::fap_by_name;

/// A parameter's value over time (seconds to file units).
type CurveFn = Box<dyn Fn(f64) -> f64>;

/// Frames per second and length.
const FPS: f64 = DEFAULT_FPS;
const SECONDS: f64 = 10.0;

/// Sample rate of the sound.
const RATE: u32 = 16_000;

/// A curve through keys `(seconds, value)`, eased between them (smoothstep), constant outside.
struct Curve(&'static [(f64, f64)]);

impl Curve {
    fn at(&self, t: f64) -> f64 {
        let k = self.0;
        match k.iter().position(|&(kt, _)| kt > t) {
            None => k.last().map_or(0.0, |&(_, v)| v),
            Some(0) => k[0].1,
            Some(i) => {
                let ((t0, v0), (t1, v1)) = (k[i - 1], k[i]);
                let u = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
                v0 + (v1 - v0) * u * u * (3.0 - 2.0 * u)
            }
        }
    }
}

/// A spoken phrase: when it starts and its phonemes as (MPEG-4 viseme, duration in seconds);
/// viseme 0 is a pause.
struct Phrase {
    start: f64,
    phonemes: &'static [(u8, f64)],
}

/// Visemes (overview Table 2): 1 p b m, 2 f v, 3 T D, 4 t d, 5 k g, 6 tS dZ S, 7 s z, 8 n l,
/// 9 r, 10 A:, 11 e, 12 I, 13 Q, 14 U.
const PHRASES: [Phrase; 3] = [
    // "hello there"
    Phrase {
        start: 1.0,
        phonemes: &[
            (5, 0.08),
            (11, 0.12),
            (8, 0.10),
            (13, 0.22),
            (0, 0.10),
            (3, 0.10),
            (11, 0.18),
            (9, 0.14),
        ],
    },
    // "how are you"
    Phrase {
        start: 5.6,
        phonemes: &[
            (5, 0.06),
            (10, 0.14),
            (14, 0.14),
            (10, 0.18),
            (9, 0.10),
            (12, 0.08),
            (14, 0.26),
        ],
    },
    // "nice to see you"
    Phrase {
        start: 7.5,
        phonemes: &[
            (8, 0.08),
            (10, 0.12),
            (12, 0.08),
            (7, 0.12),
            (4, 0.08),
            (14, 0.12),
            (7, 0.12),
            (12, 0.16),
            (12, 0.06),
            (14, 0.26),
        ],
    },
];

/// The phoneme sounding at `t`: (viseme, the next viseme, fraction of this one elapsed).
fn phoneme_at(t: f64) -> Option<(u8, u8, f64)> {
    for p in &PHRASES {
        let mut at = p.start;
        for (i, &(v, d)) in p.phonemes.iter().enumerate() {
            if t >= at && t < at + d {
                let next = p.phonemes.get(i + 1).map_or(0, |n| n.0);
                return Some((v, next, (t - at) / d));
            }
            at += d;
        }
    }
    None
}

/// Expression numbers (FAP 2): 1 joy, 4 fear, 6 surprise.
const JOY: f64 = 1.0;
const SURPRISE: f64 = 6.0;

const JOY_INTENSITY: Curve = Curve(&[
    (0.6, 0.0),
    (1.6, 50.0),
    (3.8, 50.0),
    (4.2, 0.0),
    (5.4, 0.0),
    (6.0, 55.0),
    (9.0, 55.0),
    (9.8, 0.0),
]);
const SURPRISE_INTENSITY: Curve = Curve(&[(3.9, 0.0), (4.3, 60.0), (5.0, 60.0), (5.5, 0.0)]);
/// Inner and middle brows on the greeting (ENS units).
const BROWS: Curve = Curve(&[(0.8, 0.0), (1.1, 160.0), (1.8, 160.0), (2.4, 0.0)]);
/// Eyeballs: a glance to the figure's left and back (1e-5 rad).
const GAZE_YAW: Curve = Curve(&[
    (0.1, 0.0),
    (0.3, 12_000.0),
    (0.8, 12_000.0),
    (1.0, 0.0),
    (4.3, 0.0),
    (4.5, -6_000.0),
    (5.0, -6_000.0),
    (5.2, 0.0),
]);
/// Blink centres (s); each closes and opens the upper lids over 0.2 s.
const BLINKS: [f64; 4] = [0.45, 3.3, 5.45, 8.2];

/// Body curves, in 1e-5 rad under the visage sign convention (fbaview's default).
const R_SHOULDER_ABDUCT: Curve =
    Curve(&[(0.7, 0.0), (1.4, -140_000.0), (3.3, -140_000.0), (3.9, 0.0)]);
const R_SHOULDER_TWIST: Curve =
    Curve(&[(0.7, 0.0), (1.4, 150_000.0), (3.3, 150_000.0), (3.9, 0.0)]);
const R_ELBOW_BASE: Curve = Curve(&[(0.7, 0.0), (1.4, 110_000.0), (3.3, 110_000.0), (3.9, 0.0)]);
/// The wave: elbow swing amplitude while the arm is up.
const WAVE: Curve = Curve(&[(1.3, 0.0), (1.6, 25_000.0), (3.0, 25_000.0), (3.3, 0.0)]);
/// The shrug: shoulders up, elbows bent, forearms turned palms up.
const SHRUG: Curve = Curve(&[(3.9, 0.0), (4.3, 1.0), (5.0, 1.0), (5.5, 0.0)]);
/// The left hand opening towards the viewer on the last phrase.
const OFFER: Curve = Curve(&[(7.2, 0.0), (7.8, 1.0), (8.9, 1.0), (9.6, 0.0)]);
/// Head: a nod on "how are you", a tilt with the shrug.
const HEAD_TILT: Curve = Curve(&[
    (5.6, 0.0),
    (5.8, 9_000.0),
    (6.0, -2_000.0),
    (6.2, 7_000.0),
    (6.5, 0.0),
]);
const HEAD_ROLL: Curve = Curve(&[(3.9, 0.0), (4.3, 10_000.0), (5.0, 10_000.0), (5.5, 0.0)]);

fn fap(name: &str) -> Result<usize> {
    Ok(usize::from(
        fap_by_name(name)
            .with_context(|| format!("FAP {name}"))?
            .number,
    ))
}

fn bap(name: &str) -> Result<usize> {
    Ok(usize::from(
        bap_by_name(name)
            .with_context(|| format!("BAP {name}"))?
            .number,
    ))
}

/// Upper lid closure (IRISD units, 1024 = closed) at `t`.
fn blink(t: f64) -> f64 {
    BLINKS
        .iter()
        .map(|&c| {
            let u = 1.0 - ((t - c).abs() / 0.1);
            1024.0 * u.clamp(0.0, 1.0)
        })
        .fold(0.0, f64::max)
}

/// The face track.
fn face(frames: u32) -> Result<Track> {
    let low: Vec<(usize, CurveFn)> = vec![
        (fap("close_t_l_eyelid")?, Box::new(blink)),
        (fap("close_t_r_eyelid")?, Box::new(blink)),
        (fap("yaw_l_eyeball")?, Box::new(|t| GAZE_YAW.at(t))),
        (fap("yaw_r_eyeball")?, Box::new(|t| GAZE_YAW.at(t))),
        (fap("raise_l_i_eyebrow")?, Box::new(|t| BROWS.at(t))),
        (fap("raise_r_i_eyebrow")?, Box::new(|t| BROWS.at(t))),
        (fap("raise_l_m_eyebrow")?, Box::new(|t| 0.7 * BROWS.at(t))),
        (fap("raise_r_m_eyebrow")?, Box::new(|t| 0.7 * BROWS.at(t))),
    ];
    let mut low: Vec<&(usize, CurveFn)> = low.iter().collect();
    low.sort_by_key(|(n, _)| *n);
    let mut mask = ParamMask::from_indices(&[0, 1]);
    for (n, _) in &low {
        mask.set(n - 1, true);
    }
    let mut b = TrackBuilder::new(TrackKind::Face, FPS);
    for f in 0..frames {
        let t = f64::from(f) / FPS;
        // FAP 1: the current viseme blended towards the next as the phoneme ends.
        let (v1, v2, blend) = match phoneme_at(t) {
            Some((v, next, u)) => (v, next, 63.0 * (1.0 - (u - 0.5).max(0.0))),
            None => (0, 0, 63.0),
        };
        let joy = JOY_INTENSITY.at(t).round();
        let surprise = SURPRISE_INTENSITY.at(t).round();
        let (e1, i1, e2, i2) = if surprise > 0.0 {
            (SURPRISE, surprise, JOY, joy)
        } else {
            (JOY, joy, 0.0, 0.0)
        };
        let mut values = vec![
            f64::from(v1),
            f64::from(v2),
            blend.round(),
            0.0,
            e1,
            i1,
            e2,
            i2,
            0.0,
            0.0,
        ];
        values.extend(low.iter().map(|(_, c)| c(t).round()));
        let values: Vec<f32> = values.into_iter().map(|v| v as f32).collect();
        b.push(f, mask, &values)?;
    }
    Ok(b.finish())
}

/// The body track.
fn body(frames: u32) -> Result<Track> {
    let wave = |t: f64| WAVE.at(t) * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
    // Signs as fbaview poses them (visage): right shoulder abduction negative raises the arm
    // sideways, left positive; shoulder twisting positive turns the right arm outwards and the
    // left inwards; elbow flexion positive brings the forearm forwards; sternoclavicular
    // abduction positive lifts the right shoulder, negative the left.
    let curves: Vec<(usize, CurveFn)> = vec![
        (
            bap("r_shoulder_abduct")?,
            Box::new(|t| R_SHOULDER_ABDUCT.at(t)),
        ),
        (
            bap("r_shoulder_twisting")?,
            Box::new(|t| R_SHOULDER_TWIST.at(t) + 50_000.0 * SHRUG.at(t)),
        ),
        (
            bap("r_elbow_flexion")?,
            Box::new(move |t| R_ELBOW_BASE.at(t) + wave(t) + 150_000.0 * SHRUG.at(t)),
        ),
        (bap("r_wrist_pivot")?, Box::new(move |t| 0.6 * wave(t))),
        (
            bap("l_shoulder_twisting")?,
            Box::new(|t| -50_000.0 * SHRUG.at(t) - 35_000.0 * OFFER.at(t)),
        ),
        (
            bap("l_elbow_flexion")?,
            Box::new(|t| 150_000.0 * SHRUG.at(t) + 95_000.0 * OFFER.at(t)),
        ),
        (
            bap("l_shoulder_flexion")?,
            Box::new(|t| 45_000.0 * OFFER.at(t)),
        ),
        (
            bap("l_shoulder_abduct")?,
            Box::new(|t| 12_000.0 * OFFER.at(t)),
        ),
        (
            bap("l_sternoclavicular_abduct")?,
            Box::new(|t| -25_000.0 * SHRUG.at(t)),
        ),
        (
            bap("r_sternoclavicular_abduct")?,
            Box::new(|t| 25_000.0 * SHRUG.at(t)),
        ),
        (bap("skullbase_tilt")?, Box::new(|t| HEAD_TILT.at(t))),
        (bap("skullbase_roll")?, Box::new(|t| HEAD_ROLL.at(t))),
        (
            bap("vl5_roll")?,
            Box::new(|t| 2_500.0 * (2.0 * std::f64::consts::PI * t / 5.0).sin()),
        ),
        (
            bap("vt6_torsion")?,
            Box::new(|t| 4_000.0 * (2.0 * std::f64::consts::PI * t / 7.0).sin()),
        ),
    ];
    let mut sorted: Vec<&(usize, CurveFn)> = curves.iter().collect();
    sorted.sort_by_key(|(n, _)| *n);
    let mask = ParamMask::from_indices(&sorted.iter().map(|(n, _)| n - 1).collect::<Vec<_>>());
    let mut b = TrackBuilder::new(TrackKind::Body, FPS);
    for f in 0..frames {
        let t = f64::from(f) / FPS;
        let values: Vec<f32> = sorted.iter().map(|(_, c)| c(t).round() as f32).collect();
        b.push(f, mask, &values)?;
    }
    Ok(b.finish())
}

/// Vowel formants F1, F2 (Hz) of a viseme, or `None` for a consonant.
fn formants(viseme: u8) -> Option<(f64, f64)> {
    match viseme {
        10 => Some((730.0, 1090.0)),
        11 => Some((530.0, 1840.0)),
        12 => Some((390.0, 1990.0)),
        13 => Some((570.0, 840.0)),
        14 => Some((300.0, 870.0)),
        _ => None,
    }
}

/// A two-pole resonator (centre `f` Hz, bandwidth `bw` Hz).
struct Resonator {
    a1: f64,
    a2: f64,
    gain: f64,
    y1: f64,
    y2: f64,
}

impl Resonator {
    fn new() -> Self {
        Resonator {
            a1: 0.0,
            a2: 0.0,
            gain: 0.0,
            y1: 0.0,
            y2: 0.0,
        }
    }

    fn tune(&mut self, f: f64, bw: f64) {
        let r = (-std::f64::consts::PI * bw / f64::from(RATE)).exp();
        self.a1 = 2.0 * r * (2.0 * std::f64::consts::PI * f / f64::from(RATE)).cos();
        self.a2 = -r * r;
        self.gain = 1.0 - r;
    }

    fn run(&mut self, x: f64) -> f64 {
        let y = self.gain * x + self.a1 * self.y1 + self.a2 * self.y2;
        self.y2 = self.y1;
        self.y1 = y;
        y
    }
}

/// The voice: a pulse train through two formant resonators for vowels and voiced consonants,
/// filtered noise for fricatives and stops, silence between phrases; mono 16-bit PCM.
fn voice(seconds: f64) -> Vec<i16> {
    let n = (seconds * f64::from(RATE)) as usize;
    let (mut f1, mut f2) = (Resonator::new(), Resonator::new());
    let (mut formant, mut level, mut phase) = ((500.0, 1500.0), 0.0f64, 0.0f64);
    let mut noise_state = 0x1234_5678u32;
    let mut hp = 0.0f64;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / f64::from(RATE);
        let ph = phoneme_at(t);
        let (target, voiced, fricative): ((f64, f64), f64, f64) = match ph {
            Some((v, _, _)) => match formants(v) {
                Some(f) => (f, 1.0, 0.0),
                None => match v {
                    // m, n l, r: voiced, nasal-ish
                    1 | 8 | 9 => ((300.0, 1300.0), 0.6, 0.0),
                    2 | 3 | 6 | 7 => ((400.0, 1600.0), 0.15, 0.6),
                    _ => ((400.0, 1600.0), 0.05, 0.35),
                },
            },
            None => (formant, 0.0, 0.0),
        };
        // Glide the formants and the level (about 10 ms).
        let k = 1.0 - (-1.0 / (0.010 * f64::from(RATE))).exp();
        formant.0 += (target.0 - formant.0) * k;
        formant.1 += (target.1 - formant.1) * k;
        let want = voiced.max(fricative);
        level += (want - level) * k;
        f1.tune(formant.0, 90.0);
        f2.tune(formant.1, 120.0);
        // Pitch: 120 Hz falling gently over each phrase, with a little vibrato.
        let pitch = 125.0 - 4.0 * (t % 2.5) + 2.0 * (2.0 * std::f64::consts::PI * 5.0 * t).sin();
        phase += pitch / f64::from(RATE);
        let pulse = if phase >= 1.0 {
            phase -= 1.0;
            1.0
        } else {
            0.0
        };
        noise_state ^= noise_state << 13;
        noise_state ^= noise_state >> 17;
        noise_state ^= noise_state << 5;
        let noise = f64::from(noise_state) / f64::from(u32::MAX) - 0.5;
        let high = noise - hp;
        hp += 0.3 * high;
        let v = f2.run(f1.run(pulse * 40.0 * voiced)) * 0.9;
        let s = (v + high * 0.5 * fricative) * level;
        out.push((s.clamp(-1.0, 1.0) * 20_000.0) as i16);
    }
    out
}

/// A RIFF/WAVE file of mono 16-bit PCM.
fn wav_bytes(samples: &[i16]) -> Vec<u8> {
    let data = (samples.len() * 2) as u32;
    let mut b = Vec::with_capacity(44 + data as usize);
    b.extend_from_slice(b"RIFF");
    b.extend_from_slice(&(36 + data).to_le_bytes());
    b.extend_from_slice(b"WAVEfmt ");
    b.extend_from_slice(&16u32.to_le_bytes());
    b.extend_from_slice(&1u16.to_le_bytes()); // PCM
    b.extend_from_slice(&1u16.to_le_bytes()); // mono
    b.extend_from_slice(&RATE.to_le_bytes());
    b.extend_from_slice(&(RATE * 2).to_le_bytes());
    b.extend_from_slice(&2u16.to_le_bytes());
    b.extend_from_slice(&16u16.to_le_bytes());
    b.extend_from_slice(b"data");
    b.extend_from_slice(&data.to_le_bytes());
    for s in samples {
        b.extend_from_slice(&s.to_le_bytes());
    }
    b
}

/// Writes `assets/demo.{fba,fap,bap,wav}` under `root`.
pub fn write(root: &Path) -> Result<()> {
    let frames = (SECONDS * FPS).round() as u32;
    let anim = Animation {
        name: "fbaview_demo".into(),
        face: Some(face(frames)?),
        body: Some(body(frames)?),
    };
    // The finest quantisation each track can be carried with (values must fit the I-frame
    // ranges of the stream).
    let finest = |face: bool| -> Result<u8> {
        let part = Animation {
            name: anim.name.clone(),
            face: anim.face.clone().filter(|_| face),
            body: anim.body.clone().filter(|_| !face),
        };
        let mut why = String::new();
        for q in 1..=31u8 {
            let opts = EncodeOptions {
                fap_quant: q,
                bap_quant: q,
                ..EncodeOptions::default()
            };
            match encode(&part, &opts) {
                Ok(_) => return Ok(q),
                Err(e) => why = e.to_string(),
            }
        }
        bail!(
            "the demo's {} track cannot be encoded: {why}",
            if face { "face" } else { "body" }
        )
    };
    let opts = EncodeOptions {
        fap_quant: finest(true)?,
        bap_quant: finest(false)?,
        ..EncodeOptions::default()
    };
    println!(
        "demo: fap_quant {}, bap_quant {}",
        opts.fap_quant, opts.bap_quant
    );
    let report = encode(&anim, &opts)?;
    for w in &report.warnings {
        println!("demo: {w}");
    }
    let fba = root.join("assets/demo.fba");
    std::fs::write(&fba, &report.bytes).with_context(|| format!("writing {}", fba.display()))?;
    println!(
        "demo: {} ({} bytes, {} frames, {} planes, {} I-planes)",
        fba.display(),
        report.bytes.len(),
        frames,
        report.planes,
        report.i_planes
    );
    let decoded =
        fbaview::load::load_fba(&report.bytes, &fba, &fbaview::load::LoadOptions::default())?
            .animation;
    if decoded.frame_count() != u64::from(frames) {
        bail!(
            "the demo decodes to {} frames, not {frames}",
            decoded.frame_count()
        );
    }
    let fap = root.join("assets/demo.fap");
    fbaview::formats::fap::write_fap_file(&decoded, &fap)?;
    let bap = root.join("assets/demo.bap");
    fbaview::formats::bap::write_bap_file(&decoded, &bap)?;
    println!(
        "demo: {} and {} (the decoded stream as text)",
        fap.display(),
        bap.display()
    );
    let wav = root.join("assets/demo.wav");
    let bytes = wav_bytes(&voice(SECONDS));
    std::fs::write(&wav, &bytes).with_context(|| format!("writing {}", wav.display()))?;
    println!("demo: {} ({} bytes)", wav.display(), bytes.len());
    Ok(())
}
