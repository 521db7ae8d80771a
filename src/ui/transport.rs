//! The transport: where the playhead is, whether and how it moves (speed, direction, loop, play
//! range, real-time or every-frame stepping). Pure state, no drawing: the timeline and the
//! transport bar read and change it, the keys map onto its methods (Blender's animation-player
//! keymap, which users know; the keys are listed in `README.md`, "The viewer").

/// Speed presets offered next to the speed slider (BVHView's 0.1×–4×).
pub const SPEED_PRESETS: [f64; 8] = [0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0];

/// Slowest and fastest speed the slider allows.
pub const SPEED_RANGE: (f64, f64) = (0.1, 4.0);

/// How playback advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlayMode {
    /// Follows the clock: `fps × speed` frames per second, skipping frames when drawing is slow.
    #[default]
    RealTime,
    /// Shows every frame once, one per drawn UI frame, whatever the clock says.
    EveryFrame,
}

/// What happened to the playhead at the end of the play range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Landing {
    /// It moved within the range.
    Moved,
    /// It went past an end and wrapped around (loop on).
    Wrapped,
    /// It went past an end and stopped there (loop off): playback paused.
    Stopped,
}

/// Playhead and playback state on the animation's frame grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Transport {
    /// Playhead in frames, sub-frame exact (scrubbing lands where the pointer is).
    position: f64,
    /// Frames on the grid (at least 1).
    frame_count: u64,
    /// Frames per second of the grid.
    fps: f64,
    /// Playing or paused.
    pub playing: bool,
    /// Playing backwards.
    pub reverse: bool,
    /// Wrap around at the end of the play range instead of stopping.
    pub looping: bool,
    /// Speed factor (1 = real time), within [`SPEED_RANGE`].
    speed: f64,
    /// Clock-driven or every frame.
    pub mode: PlayMode,
    /// Play range, first and last frame (both included).
    range: (u64, u64),
}

impl Default for Transport {
    fn default() -> Self {
        Transport::new(1, crate::anim::DEFAULT_FPS)
    }
}

impl Transport {
    /// A paused transport at frame 0 of a grid of `frame_count` frames at `fps`, looping over
    /// every frame at 1×.
    pub fn new(frame_count: u64, fps: f64) -> Self {
        let frame_count = frame_count.max(1);
        Transport {
            position: 0.0,
            frame_count,
            fps: sane_fps(fps),
            playing: false,
            reverse: false,
            looping: true,
            speed: 1.0,
            mode: PlayMode::RealTime,
            range: (0, frame_count - 1),
        }
    }

    /// Takes a new animation's grid: the playhead to its start and the play range to all of it;
    /// speed, direction, loop and mode stay as the user set them.
    pub fn reset_grid(&mut self, frame_count: u64, fps: f64) {
        let keep = Transport {
            playing: self.playing,
            reverse: self.reverse,
            looping: self.looping,
            speed: self.speed,
            mode: self.mode,
            ..Transport::new(frame_count, fps)
        };
        *self = keep;
    }

    /// The same animation grown (a live take, issue #15): the grid now has `frame_count`
    /// frames; the playhead stays, and a play range that ended at the old last frame grows with
    /// it.
    pub fn grow_grid(&mut self, frame_count: u64) {
        let frame_count = frame_count.max(1);
        let to_end = self.range.1 + 1 >= self.frame_count;
        self.frame_count = frame_count;
        if to_end || self.range.1 >= frame_count {
            self.range.1 = frame_count - 1;
        }
        self.range.0 = self.range.0.min(self.range.1);
        self.position = self.position.min((frame_count - 1) as f64);
    }

    /// Frames on the grid.
    pub fn frame_count(&self) -> u64 {
        self.frame_count
    }

    /// Frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// The playhead in frames (fractional while scrubbing or playing in real time).
    pub fn position(&self) -> f64 {
        self.position
    }

    /// The frame shown: the grid frame the playhead is in.
    pub fn frame(&self) -> u64 {
        (self.position.max(0.0).floor() as u64).min(self.frame_count - 1)
    }

    /// The playhead in seconds.
    pub fn time(&self) -> f64 {
        self.position / self.fps
    }

    /// The speed factor.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Sets the speed, clamped to [`SPEED_RANGE`] (a non-finite value is ignored).
    pub fn set_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.speed = speed.clamp(SPEED_RANGE.0, SPEED_RANGE.1);
        }
    }

    /// The play range, first and last frame.
    pub fn range(&self) -> (u64, u64) {
        self.range
    }

    /// Sets the first frame of the play range (the last moves along when it would be before it).
    pub fn set_range_in(&mut self, frame: u64) {
        let f = frame.min(self.frame_count - 1);
        self.range = (f, self.range.1.max(f));
    }

    /// Sets the last frame of the play range (the first moves along when it would be after it).
    pub fn set_range_out(&mut self, frame: u64) {
        let f = frame.min(self.frame_count - 1);
        self.range = (self.range.0.min(f), f);
    }

    /// The whole grid as the play range.
    pub fn clear_range(&mut self) {
        self.range = (0, self.frame_count - 1);
    }

    /// Moves the playhead to `position` frames (clamped to the grid; NaN is ignored).
    pub fn seek(&mut self, position: f64) {
        if position.is_nan() {
            return;
        }
        self.position = position.clamp(0.0, (self.frame_count - 1) as f64);
    }

    /// Play or pause. Play at the end of the range (forwards; the start backwards) without
    /// loop starts over, as players do; otherwise playback resumes from the playhead.
    pub fn toggle_play(&mut self) {
        if self.playing {
            self.playing = false;
            return;
        }
        let (lo, hi) = self.range;
        if !self.looping {
            if !self.reverse && self.frame() >= hi {
                self.position = lo as f64;
            } else if self.reverse && self.frame() <= lo {
                self.position = hi as f64;
            }
        }
        self.playing = true;
    }

    /// Steps `delta` frames (±1, ±10), landing on a whole frame; playback goes on if it was on.
    pub fn step(&mut self, delta: i64) {
        let target = self.frame() as i64 + delta;
        self.seek(target.max(0) as f64);
    }

    /// To the first frame of the play range.
    pub fn go_start(&mut self) {
        self.position = self.range.0 as f64;
    }

    /// To the last frame of the play range.
    pub fn go_end(&mut self) {
        self.position = self.range.1 as f64;
    }

    /// Advances a playing transport by `dt` seconds of wall time (real-time mode) or by one
    /// frame (every-frame mode). Returns whether the shown frame changed.
    pub fn advance(&mut self, dt: f64) -> bool {
        if !self.playing {
            return false;
        }
        let before = self.frame();
        let frames = match self.mode {
            PlayMode::RealTime => {
                if !dt.is_finite() || dt <= 0.0 {
                    return false;
                }
                // A stall (a window drag, a breakpoint) does not jump the animation ahead.
                dt.min(0.25) * self.fps * self.speed
            }
            PlayMode::EveryFrame => 1.0,
        };
        let dir = if self.reverse { -1.0 } else { 1.0 };
        let (lo, hi) = self.bounds();
        // Outside the range (seeked there), playback enters it first.
        let p = self.position.clamp(lo, hi);
        self.land(p + dir * frames);
        self.frame() != before
    }

    /// Moves a playing transport to `target` frames, where an outside clock (the audio device)
    /// says playback is; past the end of the play range it wraps or stops as in
    /// [`Transport::advance`].
    pub fn follow(&mut self, target: f64) -> Landing {
        if !self.playing || target.is_nan() {
            return Landing::Moved;
        }
        self.land(target)
    }

    /// Brings the playhead into the play range the way playback enters it (before the range:
    /// to its start; at or after its end: wrapped or stopped), before an outside clock takes
    /// over.
    pub fn enter_range(&mut self) -> Landing {
        let (lo, hi) = self.bounds();
        self.land(self.position.clamp(lo, hi))
    }

    /// The play range as playback positions: its first frame's start and its last frame's end.
    fn bounds(&self) -> (f64, f64) {
        (self.range.0 as f64, self.range.1 as f64 + 1.0)
    }

    /// Puts the playhead at `p`, wrapping or stopping when it is outside the play range.
    fn land(&mut self, mut p: f64) -> Landing {
        let (lo, hi) = self.bounds();
        let mut landing = Landing::Moved;
        if p >= hi || p < lo {
            if self.looping {
                p = lo + (p - lo).rem_euclid(hi - lo);
                landing = Landing::Wrapped;
            } else {
                p = if p >= hi { hi - 1.0 } else { lo };
                self.playing = false;
                landing = Landing::Stopped;
            }
        }
        self.position = p.clamp(0.0, (self.frame_count - 1) as f64 + 0.999_999);
        landing
    }
}

fn sane_fps(fps: f64) -> f64 {
    if fps.is_finite() && fps > 0.0 {
        fps
    } else {
        crate::anim::DEFAULT_FPS
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn real_time_playback_follows_fps_and_speed() {
        let mut t = Transport::new(100, 25.0);
        t.toggle_play();
        assert!(t.advance(0.2));
        assert_eq!(t.frame(), 5);
        t.set_speed(2.0);
        t.advance(0.2);
        assert_eq!(t.frame(), 15);
        t.set_speed(100.0);
        assert_eq!(t.speed(), 4.0);
    }

    #[test]
    fn every_frame_mode_steps_one_frame_per_call() {
        let mut t = Transport::new(10, 25.0);
        t.mode = PlayMode::EveryFrame;
        t.toggle_play();
        t.advance(5.0);
        t.advance(0.0);
        assert_eq!(t.frame(), 2);
    }

    #[test]
    fn loops_inside_the_range_and_stops_without_loop() {
        let mut t = Transport::new(100, 10.0);
        t.set_range_in(10);
        t.set_range_out(19);
        t.go_start();
        t.toggle_play();
        for _ in 0..19 {
            t.advance(0.05); // 9.5 frames in all: 19.5
        }
        assert_eq!(t.frame(), 19);
        t.advance(0.1); // 20.5 wraps to 10.5
        assert_eq!(t.frame(), 10);
        t.looping = false;
        t.advance(0.25);
        t.advance(0.25);
        t.advance(0.25);
        t.advance(0.25);
        assert_eq!(t.frame(), 19);
        assert!(!t.playing);
        // Play at the end starts over.
        t.toggle_play();
        assert_eq!(t.frame(), 10);
    }

    #[test]
    fn reverse_plays_backwards_and_wraps() {
        let mut t = Transport::new(10, 10.0);
        t.reverse = true;
        t.toggle_play();
        t.advance(0.15);
        assert_eq!(t.frame(), 8);
    }

    #[test]
    fn steps_and_seeks_stay_on_the_grid() {
        let mut t = Transport::new(30, 25.0);
        t.step(-1);
        assert_eq!(t.frame(), 0);
        t.step(10);
        t.step(1);
        assert_eq!(t.frame(), 11);
        t.step(100);
        assert_eq!(t.frame(), 29);
        t.seek(f64::NAN);
        assert_eq!(t.frame(), 29);
        t.seek(3.75);
        assert_eq!(t.position(), 3.75);
        assert_eq!(t.frame(), 3);
        assert!((t.time() - 0.15).abs() < 1e-12);
        t.go_end();
        assert_eq!(t.frame(), 29);
        t.go_start();
        assert_eq!(t.frame(), 0);
    }

    #[test]
    fn a_new_grid_keeps_the_user_settings() {
        let mut t = Transport::new(30, 25.0);
        t.set_speed(0.5);
        t.looping = false;
        t.seek(20.0);
        t.set_range_in(5);
        t.reset_grid(10, 0.0);
        assert_eq!((t.frame(), t.range(), t.fps()), (0, (0, 9), 25.0));
        assert_eq!(t.speed(), 0.5);
        assert!(!t.looping);
    }

    #[test]
    fn a_stall_does_not_jump_ahead() {
        let mut t = Transport::new(1000, 10.0);
        t.toggle_play();
        t.advance(30.0);
        assert_eq!(t.frame(), 2);
    }

    #[test]
    fn an_outside_clock_moves_the_playhead_and_the_range_end_wraps_or_stops() {
        let mut t = Transport::new(100, 10.0);
        t.set_range_in(10);
        t.set_range_out(19);
        // Paused, the clock is not followed.
        assert_eq!(t.follow(15.0), Landing::Moved);
        assert_eq!(t.position(), 0.0);
        t.toggle_play();
        assert_eq!(t.enter_range(), Landing::Moved);
        assert_eq!(t.position(), 10.0);
        assert_eq!(t.follow(19.5), Landing::Moved);
        assert_eq!(t.position(), 19.5);
        assert_eq!(t.follow(20.25), Landing::Wrapped);
        assert_eq!(t.position(), 10.25);
        t.looping = false;
        assert_eq!(t.follow(21.0), Landing::Stopped);
        assert_eq!((t.frame(), t.playing), (19, false));
        // After the range, playback enters it from the start (loop on) or stops (loop off).
        t.seek(50.0);
        t.playing = true;
        assert_eq!(t.enter_range(), Landing::Stopped);
        t.looping = true;
        t.seek(50.0);
        t.playing = true;
        assert_eq!(t.enter_range(), Landing::Wrapped);
        assert_eq!(t.position(), 10.0);
    }

    #[test]
    fn bad_dt_does_not_move() {
        let mut t = Transport::new(30, 25.0);
        t.toggle_play();
        assert!(!t.advance(f64::NAN));
        assert!(!t.advance(-1.0));
        assert_eq!(t.position(), 0.0);
    }
}
