//! The animation model: the hub every input produces and every output consumes.
//!
//! An [`Animation`] holds an optional face track (FAPs) and an optional body track (BAPs), each
//! with its own frame rate, frame numbers and per-frame masks ([`Track`]). [`Animation::frame`]
//! and [`Animation::sample`] return the full 68 + 296 values in effect ([`Frame`]).

mod mask;
mod stream;
mod track;

pub use mask::ParamMask;
pub use stream::{FrameRate, GroupMask, TimeCode};
pub use track::{
    CHECKPOINT_EVERY, EXPRESSION_SLOTS, FACE_SLOTS, FrameRef, MAX_SLOTS, Track, TrackBuilder,
    TrackError, TrackKind, TrackState, VISEME_SLOTS,
};

use crate::standard::{NUM_BAPS, NUM_FAPS};

/// The frame rate assumed when a file gives none (SEMAINE's header-less FAP streams).
pub const DEFAULT_FPS: f64 = 25.0;

/// FAP 1, the viseme (overview Annex A; `docs/BITSTREAM.md` §6.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Viseme {
    /// `viseme_select1`, 0–14.
    pub select1: u8,
    /// `viseme_select2`, 0–14.
    pub select2: u8,
    /// `viseme_blend`, 0–63: weight of `select1` is `blend/63`, of `select2` `1 - blend/63`.
    pub blend: u8,
    /// `viseme_def`: store the current low-level FAPs as the definition of `select1`.
    pub def: bool,
}

impl Viseme {
    pub(crate) fn from_slots(s: &[f32]) -> Self {
        Viseme {
            select1: clamp_u8(s[0], 14),
            select2: clamp_u8(s[1], 14),
            blend: clamp_u8(s[2], 63),
            def: s[3] != 0.0,
        }
    }

    /// The four values in file order.
    pub fn to_slots(self) -> [f32; VISEME_SLOTS] {
        [
            f32::from(self.select1),
            f32::from(self.select2),
            f32::from(self.blend),
            f32::from(u8::from(self.def)),
        ]
    }
}

/// FAP 2, the expression (overview Annex A; `docs/BITSTREAM.md` §6.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Expression {
    /// `expression_select1`, 0–6.
    pub select1: u8,
    /// `expression_intensity1`, 0–63.
    pub intensity1: u8,
    /// `expression_select2`, 0–6.
    pub select2: u8,
    /// `expression_intensity2`, 0–63.
    pub intensity2: u8,
    /// `init_face`: the neutral face may be modified before FAPs 3–68 are applied.
    pub init_face: bool,
    /// `expression_def`: store the current low-level FAPs as the definition of `select1`.
    pub def: bool,
}

impl Expression {
    pub(crate) fn from_slots(s: &[f32]) -> Self {
        Expression {
            select1: clamp_u8(s[0], 6),
            intensity1: clamp_u8(s[1], 63),
            select2: clamp_u8(s[2], 6),
            intensity2: clamp_u8(s[3], 63),
            init_face: s[4] != 0.0,
            def: s[5] != 0.0,
        }
    }

    /// The six values in file order.
    pub fn to_slots(self) -> [f32; EXPRESSION_SLOTS] {
        [
            f32::from(self.select1),
            f32::from(self.intensity1),
            f32::from(self.select2),
            f32::from(self.intensity2),
            f32::from(u8::from(self.init_face)),
            f32::from(u8::from(self.def)),
        ]
    }
}

fn clamp_u8(v: f32, max: u8) -> u8 {
    if v.is_nan() {
        0
    } else {
        v.round().clamp(0.0, f32::from(max)) as u8
    }
}

/// Every parameter value in effect at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The time sampled, in seconds.
    pub time: f64,
    /// FAP values by index (FAP n at `faps[n-1]`), in FAP units. Entries 0 and 1 (the
    /// high-level FAPs) are 0: see `viseme` and `expression`.
    pub faps: [f32; NUM_FAPS],
    /// FAP 1 in effect.
    pub viseme: Viseme,
    /// FAP 2 in effect.
    pub expression: Expression,
    /// BAP values by index (BAP n at `baps[n-1]`): 1e-5 rad, or mm for 181–183.
    pub baps: [f32; NUM_BAPS],
    /// FAPs set by the face record in effect.
    pub fap_active: ParamMask,
    /// FAPs set at any time up to now.
    pub fap_set: ParamMask,
    /// BAPs set by the body record in effect.
    pub bap_active: ParamMask,
    /// BAPs set at any time up to now.
    pub bap_set: ParamMask,
    /// Frame number of the face record in effect.
    pub face_frame: Option<u32>,
    /// Frame number of the body record in effect.
    pub body_frame: Option<u32>,
}

impl Frame {
    /// The neutral frame: all parameters 0, nothing set.
    pub fn neutral(time: f64) -> Self {
        Frame {
            time,
            faps: [0.0; NUM_FAPS],
            viseme: Viseme::default(),
            expression: Expression::default(),
            baps: [0.0; NUM_BAPS],
            fap_active: ParamMask::EMPTY,
            fap_set: ParamMask::EMPTY,
            bap_active: ParamMask::EMPTY,
            bap_set: ParamMask::EMPTY,
            face_frame: None,
            body_frame: None,
        }
    }

    /// FAP `n` (1–68) in FAP units; 0 for the high-level FAPs and out-of-range numbers.
    pub fn fap(&self, n: usize) -> f32 {
        n.checked_sub(1)
            .and_then(|i| self.faps.get(i))
            .copied()
            .unwrap_or(0.0)
    }

    /// BAP `n` (1–296) in file units.
    pub fn bap(&self, n: usize) -> f32 {
        n.checked_sub(1)
            .and_then(|i| self.baps.get(i))
            .copied()
            .unwrap_or(0.0)
    }
}

/// The frame of a grid at `grid_fps` that frame `number` of a stream at `fps` starts in (the
/// number itself when the rates agree).
pub fn grid_frame(number: u32, fps: f64, grid_fps: f64) -> u64 {
    if fps == grid_fps {
        u64::from(number)
    } else {
        (f64::from(number) / fps * grid_fps).floor() as u64
    }
}

/// Records per track of an [`Animation`]: where a tail of it starts.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Records {
    /// Records of the face track.
    pub face: usize,
    /// Records of the body track.
    pub body: usize,
}

/// A face and body animation.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Animation {
    /// Sequence name from the file header.
    pub name: String,
    /// FAPs, if any.
    pub face: Option<Track>,
    /// BAPs, if any.
    pub body: Option<Track>,
}

impl Animation {
    /// The frame rate of the animation's frame grid: the face track's if it has frames, else the
    /// body track's, else [`DEFAULT_FPS`].
    pub fn fps(&self) -> f64 {
        self.master().map_or(DEFAULT_FPS, Track::fps)
    }

    fn master(&self) -> Option<&Track> {
        self.face
            .as_ref()
            .filter(|t| !t.is_empty())
            .or(self.body.as_ref().filter(|t| !t.is_empty()))
            .or(self.face.as_ref())
            .or(self.body.as_ref())
    }

    /// Duration in seconds: the end of the last frame of either track.
    pub fn duration(&self) -> f64 {
        let f = self.face.as_ref().map_or(0.0, Track::duration);
        let b = self.body.as_ref().map_or(0.0, Track::duration);
        f.max(b)
    }

    /// Number of frames on the animation's frame grid (`0..frame_count()` are valid for
    /// [`Animation::frame`]).
    pub fn frame_count(&self) -> u64 {
        (self.duration() * self.fps() - 1e-6).ceil().max(0.0) as u64
    }

    /// The values in effect at frame `i` of the animation's frame grid. A track with the grid's
    /// frame rate is read at frame number `i` exactly; another track at time `i / fps`.
    pub fn frame(&self, i: u64) -> Frame {
        let fps = self.fps();
        let time = i as f64 / fps;
        let at = |t: &Track| {
            if t.fps() == fps {
                t.record_at_number(i)
            } else {
                t.record_at_time(time)
            }
        };
        self.compose(time, at)
    }

    /// The values in effect at `time` seconds: each track's last frame starting at or before it
    /// (frame number n starts at n / fps). Before a track's first frame its values are neutral.
    pub fn sample(&self, time: f64) -> Frame {
        self.compose(time, |t: &Track| t.record_at_time(time))
    }

    /// How many records each track holds: where the next tail of a growing animation starts
    /// (a live take, issue #15).
    pub fn records(&self) -> Records {
        Records {
            face: self.face.as_ref().map_or(0, Track::len),
            body: self.body.as_ref().map_or(0, Track::len),
        }
    }

    /// Appends the frames of `tail` (the records of a growing animation since
    /// [`Animation::records`]) to each track; a track this animation lacks is taken whole.
    pub fn append(&mut self, tail: &Animation) -> Result<(), TrackError> {
        for (mine, theirs) in [(&mut self.face, &tail.face), (&mut self.body, &tail.body)] {
            match (mine.as_mut(), theirs) {
                (Some(m), Some(t)) => m.append(t)?,
                (None, Some(t)) => *mine = Some(t.clone()),
                (_, None) => {}
            }
        }
        Ok(())
    }

    fn compose(&self, time: f64, at: impl Fn(&Track) -> Option<usize>) -> Frame {
        let mut frame = Frame::neutral(time);
        if let Some(face) = &self.face
            && let Some(r) = at(face)
        {
            let s = face.state_at(r);
            frame.viseme = Viseme::from_slots(&s.slots[0..VISEME_SLOTS]);
            frame.expression =
                Expression::from_slots(&s.slots[VISEME_SLOTS..VISEME_SLOTS + EXPRESSION_SLOTS]);
            for i in 2..NUM_FAPS {
                frame.faps[i] = s.slots[TrackKind::Face.slot_start(i)];
            }
            frame.fap_active = s.active;
            frame.fap_set = s.ever_set;
            frame.face_frame = Some(face.frame(r).number);
        }
        if let Some(body) = &self.body
            && let Some(r) = at(body)
        {
            let s = body.state_at(r);
            frame.baps.copy_from_slice(&s.slots[..NUM_BAPS]);
            frame.bap_active = s.active;
            frame.bap_set = s.ever_set;
            frame.body_frame = Some(body.frame(r).number);
        }
        frame
    }
}

/// The angle unit of rotational BAP values (`--bap-angle-unit`). The standard's unit is 1e-5 rad
/// (overview section 3); VREng's player divides version-3.1 values by 1745 and version-3.2 values
/// by 555 to get degrees (`src/model/bap.hpp`, `BAPV31_DIV`, `BAPV32_DIV`; see
/// `crate::convention`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BapAngleUnit {
    /// 1e-5 rad, the standard's BAPU.
    #[default]
    Rad1e5,
    /// π·1e-5 rad (= 1/555.6 degree).
    PiRad1e5,
    /// 1/1745 degree (≈ 1.0002e-5 rad): VREng's reading of version-3.1 files.
    Deg1745,
    /// 1/555 degree (≈ 1.0006·π·1e-5 rad): VREng's reading of version-3.2 files.
    Deg555,
}

impl BapAngleUnit {
    /// Radians per file unit.
    pub fn radians_per_unit(self) -> f64 {
        use std::f64::consts::PI;
        match self {
            BapAngleUnit::Rad1e5 => 1e-5,
            BapAngleUnit::PiRad1e5 => PI * 1e-5,
            BapAngleUnit::Deg1745 => PI / 180.0 / 1745.0,
            BapAngleUnit::Deg555 => PI / 180.0 / 555.0,
        }
    }

    /// The name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            BapAngleUnit::Rad1e5 => "1e-5rad",
            BapAngleUnit::PiRad1e5 => "pi-1e-5rad",
            BapAngleUnit::Deg1745 => "deg/1745",
            BapAngleUnit::Deg555 => "deg/555",
        }
    }
}

impl std::str::FromStr for BapAngleUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "1e-5rad" | "bapu" => Ok(BapAngleUnit::Rad1e5),
            "pi-1e-5rad" => Ok(BapAngleUnit::PiRad1e5),
            "deg/1745" | "vreng31" => Ok(BapAngleUnit::Deg1745),
            "deg/555" | "vreng32" => Ok(BapAngleUnit::Deg555),
            _ => Err(format!(
                "unknown BAP angle unit `{s}` (expected 1e-5rad, pi-1e-5rad, deg/1745 or deg/555)"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(ids: &[usize]) -> ParamMask {
        ParamMask::from_indices(ids)
    }

    fn demo() -> Animation {
        let mut face = TrackBuilder::new(TrackKind::Face, 25.0);
        face.push(0, mask(&[0, 2]), &[3.0, 7.0, 40.0, 0.0, 100.0])
            .unwrap();
        face.push(1, mask(&[2]), &[200.0]).unwrap();
        face.push(2, mask(&[1]), &[1.0, 63.0, 3.0, 10.0, 0.0, 1.0])
            .unwrap();
        let mut body = TrackBuilder::new(TrackKind::Body, 10.0);
        body.push(0, mask(&[37]), &[1000.0]).unwrap();
        body.push(1, mask(&[37]), &[2000.0]).unwrap();
        Animation {
            name: "demo".into(),
            face: Some(face.finish()),
            body: Some(body.finish()),
        }
    }

    #[test]
    fn frame_and_sample_apply_mask_semantics_per_track() {
        let a = demo();
        assert_eq!(a.fps(), 25.0);
        assert_eq!(a.duration(), 0.2); // body: 2 frames at 10 fps
        assert_eq!(a.frame_count(), 5);
        let f = a.frame(2);
        assert_eq!(f.fap(3), 200.0); // kept from frame 1
        assert_eq!(
            f.viseme,
            Viseme {
                select1: 3,
                select2: 7,
                blend: 40,
                def: false
            }
        );
        assert_eq!(f.expression.select1, 1);
        assert_eq!(f.expression.intensity1, 63);
        assert!(f.expression.def);
        assert_eq!(f.fap_active, mask(&[1]));
        assert_eq!(f.fap_set, mask(&[0, 1, 2]));
        // Body at 10 fps: face frame 2 is t = 0.08 s, body frame 0.
        assert_eq!(f.bap(38), 1000.0);
        assert_eq!(a.frame(3).bap(38), 2000.0); // t = 0.12 s
        assert_eq!(a.sample(0.1).bap(38), 2000.0);
        assert_eq!(a.sample(0.0999).bap(38), 1000.0);
        // Before the start nothing is set.
        assert_eq!(a.sample(-1.0), Frame::neutral(-1.0));
    }
}
