//! When the viewer presents each frame of a live take (issue #15): a jitter buffer that places
//! frames by their numbers and the stream's rate, and absorbs the drift between the sender's
//! clock and ours.
//!
//! Frame `n` is presented at `anchor + n / fps + delay` on the receiver's clock. The anchor
//! follows the smallest `arrival − n / fps` seen over the last [`WINDOW`]: the frames that came
//! fastest, so that network delay, not the sender's pace, sets how early a frame can be shown.
//! It moves toward that target by at most [`SLEW`] seconds per second (the playhead then runs at
//! most 0.5 % fast or slow, which no one sees), so a sender whose clock runs fast or slow is
//! followed without a jump, and jitter within `delay` never makes a frame late. A frame that
//! arrives after its presentation time is *late*: the playhead does not wait for it (it has
//! moved on; the frame shows for what is left of its interval, if anything). Only a jump of the
//! target by more than [`RESTART`] (the sender restarted, or paused for long) moves the anchor
//! at once.
//!
//! Times are seconds since an origin the caller picks (the take's start); nothing here reads a
//! clock, so the behaviour is tested with made-up arrivals.

use std::collections::VecDeque;

/// How long an arrival counts toward the anchor's target.
pub const WINDOW: f64 = 2.0;

/// How fast the anchor moves toward its target: seconds per second.
pub const SLEW: f64 = 0.005;

/// A target this far from the anchor (seconds) moves the anchor at once.
pub const RESTART: f64 = 1.0;

/// The default buffer: two frame intervals (the default).
pub const DEFAULT_DELAY_FRAMES: f64 = 2.0;

/// How long frames wait before they are shown: frame intervals or a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Delay {
    /// This many frame intervals of the stream (its rate known only once it is received).
    Frames(f64),
    /// This many seconds.
    Seconds(f64),
}

impl Default for Delay {
    fn default() -> Self {
        Delay::Frames(DEFAULT_DELAY_FRAMES)
    }
}

impl Delay {
    /// The delay in seconds at `fps` frames per second.
    pub fn seconds(self, fps: f64) -> f64 {
        match self {
            Delay::Frames(n) => n / fps,
            Delay::Seconds(s) => s,
        }
    }
}

impl std::fmt::Display for Delay {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Delay::Frames(n) => write!(f, "{n} frames"),
            Delay::Seconds(s) => write!(f, "{} ms", s * 1e3),
        }
    }
}

impl std::str::FromStr for Delay {
    type Err = String;
    /// `2` (frames), `2.5`, `80ms`, `0.2s`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let (number, scale, frames) = if let Some(n) = t.strip_suffix("ms") {
            (n, 1e-3, false)
        } else if let Some(n) = t.strip_suffix('s') {
            (n, 1.0, false)
        } else {
            (t, 1.0, true)
        };
        let v: f64 = number.trim().parse().map_err(|_| {
            format!("{s:?} is not a delay: give frames (`2`) or a time (`80ms`, `0.2s`)")
        })?;
        let (delay, within) = if frames {
            (Delay::Frames(v), v <= 250.0)
        } else {
            (Delay::Seconds(v * scale), v * scale <= 10.0)
        };
        if !v.is_finite() || v < 0.0 || !within {
            return Err(format!("{s:?}: a delay is from 0 to 10 s, or 250 frames"));
        }
        Ok(delay)
    }
}

/// What an arrival was.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Arrival {
    /// In time: this many seconds before its presentation.
    InTime { ahead: f64 },
    /// After its presentation time, by this many seconds.
    Late { by: f64 },
    /// The first frame, or one after a restart: the schedule starts from it.
    Anchored,
}

/// The schedule of a live take's frames.
#[derive(Debug, Clone)]
pub struct Playout {
    fps: f64,
    delay: Delay,
    /// Frame `n` is presented at `anchor + n / fps + delay`.
    anchor: Option<f64>,
    /// `(arrival, arrival − n / fps)` of the last [`WINDOW`] seconds.
    recent: VecDeque<(f64, f64)>,
    /// The time the anchor was last moved toward its target.
    slewed_at: f64,
    late: u64,
    restarts: u64,
}

impl Playout {
    /// A schedule for a stream of `fps` frames per second, shown `delay` after their time.
    pub fn new(fps: f64, delay: Delay) -> Self {
        Playout {
            fps: if fps.is_finite() && fps > 0.0 {
                fps
            } else {
                crate::anim::DEFAULT_FPS
            },
            delay,
            anchor: None,
            recent: VecDeque::new(),
            slewed_at: 0.0,
            late: 0,
            restarts: 0,
        }
    }

    /// The stream's rate.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// The buffer delay in seconds.
    pub fn delay(&self) -> f64 {
        self.delay.seconds(self.fps)
    }

    /// Frames that came after their presentation time.
    pub fn late(&self) -> u64 {
        self.late
    }

    /// Times the schedule started again (a sender restart or a long pause).
    pub fn restarts(&self) -> u64 {
        self.restarts
    }

    /// When frame `number` is to be presented (`None` before the first arrival).
    pub fn due(&self, number: u64) -> Option<f64> {
        Some(self.anchor? + number as f64 / self.fps + self.delay())
    }

    /// Frame `number` arrived at time `at`.
    pub fn arrive(&mut self, number: u64, at: f64) -> Arrival {
        let offset = at - number as f64 / self.fps;
        while self.recent.front().is_some_and(|(t, _)| at - t > WINDOW) {
            self.recent.pop_front();
        }
        self.recent.push_back((at, offset));
        let Some(anchor) = self.anchor else {
            self.anchor = Some(offset);
            self.slewed_at = at;
            return Arrival::Anchored;
        };
        if (offset - anchor).abs() > RESTART {
            // Only this arrival counts from now on.
            self.recent.clear();
            self.recent.push_back((at, offset));
            self.anchor = Some(offset);
            self.slewed_at = at;
            self.restarts += 1;
            return Arrival::Anchored;
        }
        let due = anchor + number as f64 / self.fps + self.delay();
        if at > due {
            self.late += 1;
            Arrival::Late { by: at - due }
        } else {
            Arrival::InTime { ahead: due - at }
        }
    }

    /// The playhead at time `now`, in frames of the stream (fractional; `None` before the first
    /// arrival). Moves the anchor toward its target first, at most [`SLEW`] per second since the
    /// last call: call it once per presented frame.
    pub fn playhead(&mut self, now: f64) -> Option<f64> {
        let anchor = self.anchor?;
        let target = self
            .recent
            .iter()
            .map(|(_, o)| *o)
            .fold(f64::INFINITY, f64::min);
        let step = SLEW * (now - self.slewed_at).max(0.0);
        self.slewed_at = self.slewed_at.max(now);
        let anchor = if target.is_finite() {
            anchor + (target - anchor).clamp(-step, step)
        } else {
            anchor
        };
        self.anchor = Some(anchor);
        Some((now - anchor - self.delay()) * self.fps)
    }

    /// Seconds from `now` until the playhead reaches the next whole frame (when to draw again).
    pub fn until_next_frame(&self, now: f64) -> Option<f64> {
        let anchor = self.anchor?;
        let position = (now - anchor - self.delay()) * self.fps;
        let next = if position < 0.0 {
            0.0
        } else {
            position.floor() + 1.0
        };
        Some(((next - position) / self.fps).max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator for the jitter (no dependency on `rand`'s streams).
    struct Lcg(u64);
    impl Lcg {
        fn unit(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn delays_parse_in_frames_or_time() {
        assert_eq!("2".parse(), Ok(Delay::Frames(2.0)));
        assert_eq!("80ms".parse(), Ok(Delay::Seconds(0.08)));
        assert_eq!(" 0.2s".parse(), Ok(Delay::Seconds(0.2)));
        assert!("fast".parse::<Delay>().unwrap_err().contains("80ms"));
        assert!("-1".parse::<Delay>().is_err());
        assert!("20s".parse::<Delay>().is_err());
        assert_eq!(Delay::Frames(2.0).seconds(25.0), 0.08);
    }

    /// A steady stream with network jitter below the buffer: no frame is late, each is shown
    /// between its arrival and one frame interval plus the delay after it, and the playhead
    /// moves on at the stream's rate.
    #[test]
    fn jitter_within_the_buffer_makes_no_frame_late() {
        let fps = 25.0;
        let mut p = Playout::new(fps, Delay::Frames(2.0));
        let mut rng = Lcg(7);
        let mut arrivals = Vec::new();
        for n in 0..500u64 {
            // Network delay 5 ms plus 0…60 ms of jitter (the buffer holds 80 ms).
            let at = 10.0 + n as f64 / fps + 0.005 + 0.06 * rng.unit();
            arrivals.push(at);
        }
        // Reordering by jitter is the take's business; here arrivals come sorted by time.
        let mut order: Vec<u64> = (0..500).collect();
        order.sort_by(|a, b| arrivals[*a as usize].total_cmp(&arrivals[*b as usize]));
        for n in order {
            let a = p.arrive(n, arrivals[n as usize]);
            assert!(!matches!(a, Arrival::Late { .. }), "frame {n}: {a:?}");
        }
        assert_eq!(p.late(), 0);
        for n in [1u64, 100, 499] {
            let due = p.due(n).unwrap();
            let waited = due - arrivals[n as usize];
            assert!(waited >= 0.0 && waited <= 0.08 + 1.0 / fps, "{n}: {waited}");
        }
    }

    /// Jitter beyond the buffer: the frames that come after their time are late and counted.
    #[test]
    fn frames_after_their_time_are_late() {
        let mut p = Playout::new(25.0, Delay::Frames(2.0));
        assert_eq!(p.arrive(0, 1.0), Arrival::Anchored);
        assert!(matches!(p.arrive(1, 1.04), Arrival::InTime { .. }));
        // Due at 1.0 + 2/25 + 0.08 = 1.16.
        match p.arrive(2, 1.2) {
            Arrival::Late { by } => assert!((by - 0.04).abs() < 1e-9, "{by}"),
            a => panic!("{a:?}"),
        }
        assert_eq!(p.late(), 1);
    }

    /// A sender whose clock runs 0.3 % fast (a frame every 39.88 ms where 40 ms are meant), over
    /// ten minutes, with jitter: the schedule follows it, no frame is late, and the playhead
    /// never jumps (from one 60 Hz draw to the next it moves within 0.5 % of the stream's rate).
    #[test]
    fn drift_is_absorbed_without_a_jump() {
        for skew in [1.003, 1.0 / 1.003] {
            let fps = 25.0;
            let mut p = Playout::new(fps, Delay::Frames(2.0));
            let mut rng = Lcg(11);
            let mut next = 0u64;
            let mut last: Option<(f64, f64)> = None;
            let draw = 1.0 / 60.0;
            let mut t = 0.0;
            while t < 600.0 {
                while (next as f64 / fps) / skew + 0.002 + 0.03 * rng.unit() <= t {
                    let at = t;
                    p.arrive(next, at);
                    next += 1;
                }
                if let Some(x) = p.playhead(t) {
                    if let Some((t0, x0)) = last {
                        let rate = (x - x0) / (t - t0) / fps;
                        assert!((rate - 1.0).abs() <= SLEW + 1e-9, "t {t}: rate {rate}");
                    }
                    last = Some((t, x));
                }
                t += draw;
            }
            assert_eq!(p.late(), 0, "skew {skew}");
            assert_eq!(p.restarts(), 0);
            // The playhead keeps the buffer: it stays behind the newest frame by about the delay.
            let x = last.unwrap().1;
            let behind = (next - 1) as f64 - x;
            assert!(
                (0.0..4.0).contains(&behind),
                "skew {skew}: {behind} frames behind"
            );
        }
    }

    /// A sender that restarts its numbering moves the schedule at once.
    #[test]
    fn a_restart_anchors_again() {
        let mut p = Playout::new(25.0, Delay::Frames(2.0));
        for n in 0..100u64 {
            p.arrive(n, n as f64 / 25.0);
        }
        assert_eq!(p.arrive(0, 4.5), Arrival::Anchored);
        assert_eq!(p.restarts(), 1);
        let x = p.playhead(4.5 + 0.08).unwrap();
        assert!(x.abs() < 1e-6, "{x}");
        assert!((p.until_next_frame(4.58).unwrap() - 0.04).abs() < 1e-9);
    }
}
