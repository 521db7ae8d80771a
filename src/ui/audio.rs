//! Audio in step with the animation. While audio is on (a `.wav` is paired, its lane is heard
//! and not muted, and the transport plays forwards at 1× in real time) the playhead follows the
//! sound device's clock: the grid position is the start position plus the sample frames heard
//! since, over the sample rate, times fps. Sound and picture therefore cannot drift apart however
//! long the file, whatever the wall clock does. Otherwise the sound stops and the transport
//! moves on wall time. The device is an [`AudioSink`]: the ALSA output
//! (`audio_alsa::AlsaSink` on the desktop, `audio_web::WebAudioSink` in a browser), a
//! simulated one in tests.
//!
//! The audio lane's offset shifts the sound like the other lanes shift their tracks (positive:
//! later): sample time `s` is heard at grid frame `s × fps + offset`.

use std::sync::Arc;

use super::audio_out::AudioError;
pub use super::audio_out::AudioSink;
use super::lanes::{LaneKind, Lanes};
use super::transport::{Landing, PlayMode, Transport};
use crate::formats::wav::Pcm;

/// How far from 1× the speed may be and still count as 1× (the speed reads out in hundredths).
const SPEED_TOLERANCE: f64 = 0.005;

/// Seconds of wall time a started device may take to report a position before playback goes
/// on without sound.
const START_TIMEOUT: f64 = 2.0;

/// Why the sound is off.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Silence {
    /// No `.wav` is paired (or it could not be read).
    NoAudio,
    /// The transport is paused.
    Paused,
    /// The mute toggle is on.
    Muted,
    /// The audio lane is disabled, or another lane is soloed.
    LaneOff,
    /// Every-frame mode does not follow a clock.
    EveryFrame,
    /// Playing backwards.
    Reverse,
    /// Playing at another speed than 1×.
    Speed,
    /// The device gave no sound: why (retried at the next play).
    Device(String),
}

impl Silence {
    /// What the audio lane's tooltip says.
    pub fn describe(&self) -> String {
        match self {
            Silence::NoAudio => "No audio".into(),
            Silence::Paused => "Paused".into(),
            Silence::Muted => "Muted".into(),
            Silence::LaneOff => "Silent: the audio lane is off or another lane is soloed".into(),
            Silence::EveryFrame => "Muted: every-frame mode plays no sound".into(),
            Silence::Reverse => "Muted: audio plays only forwards".into(),
            Silence::Speed => "Muted: audio plays only at 1×".into(),
            Silence::Device(why) => format!("audio: {why}"),
        }
    }
}

/// A sound playing since a start.
struct Running {
    pcm: Arc<Pcm>,
    /// The audio lane's offset it was started with.
    offset: i64,
    /// The grid's fps it was started with.
    fps: f64,
    /// The sample frame it started from and the playhead then.
    from: i64,
    origin: f64,
    /// The playhead as this player last left it (another one means the user moved it).
    playhead: f64,
    /// Wall seconds waited for the device's first position.
    waited: f64,
}

/// The audio player: starts and stops the sink with the transport and drives the playhead
/// from it while audio is on.
pub struct AudioPlayer {
    sink: Box<dyn AudioSink>,
    /// Sound off (the audio lane's mute toggle); kept across files.
    pub muted: bool,
    /// Why the device gave no sound, until a sound plays.
    problem: Option<String>,
    /// No start until play is pressed again (the device failed on this play).
    given_up: bool,
    running: Option<Running>,
    was_playing: bool,
}

impl AudioPlayer {
    /// A player on `sink`.
    pub fn new(sink: Box<dyn AudioSink>) -> AudioPlayer {
        AudioPlayer {
            sink,
            muted: false,
            problem: None,
            given_up: false,
            running: None,
            was_playing: false,
        }
    }

    /// A player on the platform's output: ALSA on the desktop, the Web Audio API in a browser
    /// (nothing is opened before a sound plays).
    pub fn platform() -> AudioPlayer {
        #[cfg(not(target_arch = "wasm32"))]
        let sink = super::audio_alsa::AlsaSink::from_env();
        #[cfg(target_arch = "wasm32")]
        let sink = super::audio_web::WebAudioSink::default();
        AudioPlayer::new(Box::new(sink))
    }

    /// Why the device gave no sound the last time it was asked ("audio: <why>" in the UI).
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    /// Whether the audio clock drives the playhead now.
    #[cfg(feature = "testing")]
    pub fn driving(&self) -> bool {
        self.running.is_some()
    }

    /// Why there is no sound for `transport` now, or `None` when audio is on.
    pub fn silence(
        &self,
        transport: &Transport,
        pcm: Option<&Arc<Pcm>>,
        lanes: &Lanes,
    ) -> Option<Silence> {
        let reason = if pcm.is_none() {
            Silence::NoAudio
        } else if !transport.playing {
            Silence::Paused
        } else if self.muted {
            Silence::Muted
        } else if !lanes.audible(LaneKind::Audio) {
            Silence::LaneOff
        } else if transport.mode == PlayMode::EveryFrame {
            Silence::EveryFrame
        } else if transport.reverse {
            Silence::Reverse
        } else if (transport.speed() - 1.0).abs() > SPEED_TOLERANCE {
            Silence::Speed
        } else if self.given_up {
            Silence::Device(self.problem.clone().unwrap_or_default())
        } else {
            return None;
        };
        Some(reason)
    }

    /// Moves the transport on by one UI frame of `dt` wall seconds: along the audio clock while
    /// audio is on (starting the sound from the playhead when it was off, or when the playhead
    /// was moved, the loop wrapped, or the file or offset changed), on the wall clock
    /// otherwise (the sound stopped). Returns whether the shown frame changed.
    pub fn advance(
        &mut self,
        transport: &mut Transport,
        dt: f64,
        pcm: Option<&Arc<Pcm>>,
        lanes: &Lanes,
    ) -> bool {
        if transport.playing && !self.was_playing {
            self.given_up = false;
        }
        self.was_playing = transport.playing;
        let pcm = match (self.silence(transport, pcm, lanes), pcm) {
            (None, Some(pcm)) => pcm,
            _ => {
                self.stop();
                return transport.advance(dt);
            }
        };
        let before = transport.frame();
        let offset = lanes.audio.offset;
        let fps = transport.fps();
        if self.running.as_ref().is_some_and(|r| {
            !Arc::ptr_eq(&r.pcm, pcm)
                || r.offset != offset
                || r.fps != fps
                || r.playhead != transport.position()
        }) {
            self.stop();
        }
        if self.running.is_none() {
            if transport.enter_range() != Landing::Stopped {
                self.begin(transport, pcm, offset);
            }
            self.was_playing = transport.playing;
            return transport.frame() != before;
        }
        match self.sink.position() {
            Err(e) => {
                self.fail(e.to_string());
                transport.advance(dt)
            }
            Ok(None) => {
                let Some(r) = &mut self.running else {
                    return false;
                };
                r.waited += dt.max(0.0);
                if r.waited > START_TIMEOUT {
                    self.fail(AudioError::Stalled.to_string());
                    return transport.advance(dt);
                }
                false
            }
            Ok(Some(heard)) => {
                self.problem = None;
                let Some(r) = &mut self.running else {
                    return false;
                };
                let since = (heard - r.from as f64).max(0.0) / f64::from(r.pcm.rate.max(1));
                match transport.follow(r.origin + since * fps) {
                    Landing::Moved => r.playhead = transport.position(),
                    Landing::Wrapped => {
                        self.stop();
                        self.begin(transport, pcm, offset);
                    }
                    Landing::Stopped => {
                        self.stop();
                        self.was_playing = false;
                    }
                }
                transport.frame() != before
            }
        }
    }

    /// Starts the sound at the sample heard at the playhead.
    fn begin(&mut self, transport: &Transport, pcm: &Arc<Pcm>, offset: i64) {
        let fps = transport.fps();
        let origin = transport.position();
        let seconds = (origin - offset as f64) / fps;
        let from = (seconds * f64::from(pcm.rate)).round() as i64;
        self.sink.start(pcm.clone(), from);
        self.running = Some(Running {
            pcm: pcm.clone(),
            offset,
            fps,
            from,
            origin,
            playhead: origin,
            waited: 0.0,
        });
    }

    /// Stops the sound (when one plays).
    fn stop(&mut self) {
        if self.running.take().is_some() {
            self.sink.stop();
        }
    }

    /// Gives up on the device until the next play and says why.
    fn fail(&mut self, why: String) {
        self.stop();
        self.problem = Some(why);
        self.given_up = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    /// A simulated device: consumes samples at `rate` per simulated second (its own clock,
    /// which the test moves), after `latency` seconds of filling its queue.
    #[derive(Default)]
    struct Device {
        /// Simulated seconds.
        now: f64,
        rate: f64,
        latency: f64,
        /// The start frame and the simulated time of the last start.
        started: Option<(i64, f64)>,
        /// Every start frame asked for, in order.
        starts: Vec<i64>,
        stops: usize,
        /// Reported by `position` instead of a position.
        failure: Option<AudioError>,
        /// Never reports a position (a device stuck opening).
        mute: bool,
    }

    impl Device {
        fn heard(&self) -> Option<f64> {
            let (from, at) = self.started?;
            Some(from as f64 + (self.now - at - self.latency).max(0.0) * self.rate)
        }
    }

    /// The sink side of a shared simulated device.
    struct FakeSink(Arc<Mutex<Device>>);

    impl AudioSink for FakeSink {
        fn start(&mut self, _pcm: Arc<Pcm>, from: i64) {
            let mut d = self.0.lock().unwrap();
            let now = d.now;
            d.started = Some((from, now));
            d.starts.push(from);
        }

        fn stop(&mut self) {
            let mut d = self.0.lock().unwrap();
            d.started = None;
            d.stops += 1;
        }

        fn position(&mut self) -> Result<Option<f64>, AudioError> {
            let d = self.0.lock().unwrap();
            if let Some(e) = &d.failure {
                return Err(e.clone());
            }
            Ok(if d.mute { None } else { d.heard() })
        }
    }

    const RATE: u32 = 8000;
    const FPS: f64 = 25.0;

    /// `seconds` of silence at [`RATE`].
    fn pcm(seconds: f64) -> Arc<Pcm> {
        Arc::new(Pcm {
            rate: RATE,
            channels: 1,
            samples: vec![0; (seconds * f64::from(RATE)) as usize],
        })
    }

    fn player() -> (AudioPlayer, Arc<Mutex<Device>>) {
        let d = Arc::new(Mutex::new(Device {
            rate: f64::from(RATE),
            ..Device::default()
        }));
        (AudioPlayer::new(Box::new(FakeSink(d.clone()))), d)
    }

    /// One UI frame: the device's clock moves `device_dt`, the player is told `wall_dt`.
    fn frame(
        p: &mut AudioPlayer,
        d: &Mutex<Device>,
        t: &mut Transport,
        sound: &Arc<Pcm>,
        lanes: &Lanes,
        device_dt: f64,
        wall_dt: f64,
    ) {
        d.lock().unwrap().now += device_dt;
        p.advance(t, wall_dt, Some(sound), lanes);
    }

    #[test]
    fn no_drift_over_ten_minutes() {
        let minutes = 10.0;
        let sound = pcm(minutes * 60.0);
        let (mut p, d) = player();
        d.lock().unwrap().latency = 0.1;
        let lanes = Lanes::default();
        let mut t = Transport::new((minutes * 60.0 * FPS) as u64 + 100, FPS);
        let mut wall_only = t.clone();
        t.toggle_play();
        wall_only.toggle_play();
        // UI frames of 1/50 s and 1/70 s by the device's clock; the wall clock runs 0.1 % fast.
        let mut elapsed = 0.0;
        let mut started_at = None;
        let mut k = 0u64;
        while elapsed < minutes * 60.0 {
            let dt = if k.is_multiple_of(2) {
                1.0 / 50.0
            } else {
                1.0 / 70.0
            };
            frame(&mut p, &d, &mut t, &sound, &lanes, dt, dt * 1.001);
            wall_only.advance(dt * 1.001);
            elapsed += dt;
            started_at.get_or_insert(elapsed);
            k += 1;
        }
        assert!(p.driving() && t.playing);
        let heard = d.lock().unwrap().heard().unwrap();
        let audio_frame = heard / f64::from(RATE) * FPS;
        assert!(
            (t.position() - audio_frame).abs() < 1.0,
            "playhead {} audio {audio_frame}",
            t.position()
        );
        // Sound was heard for all the time since the start but the device's latency.
        let expected = (elapsed - started_at.unwrap() - 0.1) * FPS;
        assert!(
            (audio_frame - expected).abs() < 1e-6,
            "{audio_frame} {expected}"
        );
        assert!(elapsed >= minutes * 60.0);
        // The wall clock alone would be 0.6 s (15 frames) ahead by now.
        assert!(wall_only.position() - audio_frame > 10.0);
        // One start, no restarts.
        assert_eq!(d.lock().unwrap().starts, [0]);
    }

    #[test]
    fn the_playhead_waits_for_the_device_and_then_follows_it() {
        let sound = pcm(10.0);
        let (mut p, d) = player();
        d.lock().unwrap().latency = 0.2;
        let lanes = Lanes::default();
        let mut t = Transport::new(250, FPS);
        t.toggle_play();
        for _ in 0..5 {
            frame(&mut p, &d, &mut t, &sound, &lanes, 0.04, 0.04);
        }
        // Started on the first frame; 0.16 s later, inside the 0.2 s latency: nothing heard
        // yet, the playhead holds.
        assert_eq!(t.position(), 0.0);
        for _ in 0..5 {
            frame(&mut p, &d, &mut t, &sound, &lanes, 0.04, 0.04);
        }
        // 0.36 s after the start, 0.16 s heard: four frames.
        assert!((t.position() - 4.0).abs() < 1e-9, "{}", t.position());
    }

    #[test]
    fn seeking_restarts_the_sound_at_the_sample_under_the_playhead() {
        let sound = pcm(10.0);
        let (mut p, d) = player();
        let mut lanes = Lanes::default();
        let mut t = Transport::new(250, FPS);
        t.toggle_play();
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.02, 0.02);
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.02, 0.02);
        t.seek(100.0);
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.02, 0.02);
        // Frame 100 at 25 fps is 4 s: sample 32000.
        assert_eq!(d.lock().unwrap().starts, [0, 32000]);
        assert_eq!(t.position(), 100.0);
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.4, 0.4);
        assert!((t.position() - 110.0).abs() < 1e-9, "{}", t.position());
        // An offset of 5 frames (0.2 s later): the playhead's sample is 0.2 s earlier.
        lanes.audio.offset = 5;
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.0);
        assert_eq!(d.lock().unwrap().starts[2], 33600);
        // Before the sound starts: silence first (a negative start).
        t.seek(2.0);
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.0);
        assert_eq!(d.lock().unwrap().starts[3], -960);
    }

    #[test]
    fn pause_stops_the_sound_and_play_resumes_from_the_playhead() {
        let sound = pcm(10.0);
        let (mut p, d) = player();
        let lanes = Lanes::default();
        let mut t = Transport::new(250, FPS);
        t.toggle_play();
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.0);
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.5, 0.5);
        assert!((t.position() - 12.5).abs() < 1e-9);
        t.toggle_play();
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.5, 0.5);
        assert_eq!(d.lock().unwrap().stops, 1);
        assert!(!p.driving());
        assert!((t.position() - 12.5).abs() < 1e-9);
        t.toggle_play();
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.0);
        assert_eq!(d.lock().unwrap().starts, [0, 4000]);
    }

    #[test]
    fn the_loop_wraps_the_sound_to_the_range_start() {
        let sound = pcm(10.0);
        let (mut p, d) = player();
        let lanes = Lanes::default();
        let mut t = Transport::new(250, FPS);
        t.set_range_in(10);
        t.set_range_out(19);
        t.toggle_play();
        // Playback enters the range: the sound starts at frame 10 (0.4 s).
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.0);
        assert_eq!(d.lock().unwrap().starts, [3200]);
        assert_eq!(t.position(), 10.0);
        // 0.42 s later: 10.5 frames in, past the range end (20) by half a frame.
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.42, 0.42);
        assert!((t.position() - 10.5).abs() < 1e-9, "{}", t.position());
        assert_eq!(d.lock().unwrap().starts, [3200, 3360]);
        // Without loop the end stops the sound and the transport.
        t.looping = false;
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.5, 0.5);
        assert!(!t.playing && !p.driving());
        assert_eq!(t.frame(), 19);
    }

    #[test]
    fn speed_reverse_mute_and_a_silent_lane_play_on_the_wall_clock() {
        let sound = pcm(10.0);
        let (mut p, d) = player();
        let mut lanes = Lanes::default();
        let mut t = Transport::new(250, FPS);
        t.toggle_play();
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.0);
        assert!(p.driving());
        t.set_speed(2.0);
        assert_eq!(p.silence(&t, Some(&sound), &lanes), Some(Silence::Speed));
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.1);
        assert!(!p.driving());
        assert!((t.position() - 5.0).abs() < 1e-9, "{}", t.position());
        t.set_speed(1.0);
        t.reverse = true;
        assert_eq!(p.silence(&t, Some(&sound), &lanes), Some(Silence::Reverse));
        t.reverse = false;
        p.muted = true;
        assert_eq!(p.silence(&t, Some(&sound), &lanes), Some(Silence::Muted));
        p.muted = false;
        lanes.face.solo = true;
        assert_eq!(p.silence(&t, Some(&sound), &lanes), Some(Silence::LaneOff));
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.1);
        assert!((t.position() - 7.5).abs() < 1e-9, "{}", t.position());
        lanes.face.solo = false;
        t.mode = PlayMode::EveryFrame;
        assert_eq!(
            p.silence(&t, Some(&sound), &lanes),
            Some(Silence::EveryFrame)
        );
        t.mode = PlayMode::RealTime;
        // Back to audio: restarted at the playhead's sample (7.5 frames = 0.3 s).
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.1);
        assert_eq!(d.lock().unwrap().starts, [0, 2400]);
        assert_eq!(p.silence(&t, None, &lanes), Some(Silence::NoAudio));
    }

    #[test]
    fn a_failing_device_says_why_and_playback_goes_on_silently() {
        let sound = pcm(10.0);
        let (mut p, d) = player();
        d.lock().unwrap().failure = Some(AudioError::Open {
            device: "default".into(),
            reason: "No such file or directory".into(),
        });
        let lanes = Lanes::default();
        let mut t = Transport::new(250, FPS);
        t.toggle_play();
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.04);
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.04);
        assert_eq!(t.frame(), 1, "moved on the wall clock");
        let why = p.problem().unwrap().to_owned();
        assert!(why.contains("No such file or directory"), "{why}");
        assert_eq!(
            p.silence(&t, Some(&sound), &lanes).unwrap().describe(),
            format!("audio: {why}")
        );
        // No retry while it plays on; the next play tries again.
        for _ in 0..10 {
            frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.04);
        }
        assert_eq!(d.lock().unwrap().starts.len(), 1);
        assert_eq!(t.frame(), 11);
        t.toggle_play();
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.04);
        t.toggle_play();
        d.lock().unwrap().failure = None;
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.0, 0.04);
        frame(&mut p, &d, &mut t, &sound, &lanes, 0.1, 0.04);
        assert_eq!(d.lock().unwrap().starts.len(), 2);
        assert!(p.problem().is_none() && p.driving());
    }

    #[test]
    fn a_device_that_never_starts_is_given_up() {
        let sound = pcm(10.0);
        let (mut p, d) = player();
        d.lock().unwrap().mute = true;
        let lanes = Lanes::default();
        let mut t = Transport::new(250, FPS);
        t.toggle_play();
        for _ in 0..60 {
            frame(&mut p, &d, &mut t, &sound, &lanes, 0.04, 0.04);
        }
        assert_eq!(p.problem(), Some("the sound device did not start"));
        assert!(!p.driving() && t.position() > 0.0);
    }
}
