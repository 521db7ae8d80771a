//! The timeline's lanes: one per track (face, body, and the audio of a paired `.wav`), each with
//! enable, solo and a time offset, and the frame they compose at the playhead. Mixing stays out
//! of the animation model: the viewer reads each track at its own shifted frame and keeps the
//! other track's values; the audio lane's settings go to [`super::audio`].

use crate::anim::{Animation, Expression, Frame, ParamMask, Viseme};

/// Which track a lane plays.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LaneKind {
    /// FAPs.
    Face,
    /// BAPs.
    Body,
    /// The paired `.wav`.
    Audio,
}

impl LaneKind {
    /// All three, in timeline order.
    pub const ALL: [LaneKind; 3] = [LaneKind::Face, LaneKind::Body, LaneKind::Audio];

    /// The lane's title.
    pub fn title(self) -> &'static str {
        match self {
            LaneKind::Face => "Face (FAP)",
            LaneKind::Body => "Body (BAP)",
            LaneKind::Audio => "Audio",
        }
    }
}

/// What the user set for one lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Lane {
    /// Plays at all.
    pub enabled: bool,
    /// Only soloed lanes play while any lane is soloed.
    pub solo: bool,
    /// Frames the track is shifted by (positive: later).
    pub offset: i64,
}

impl Default for Lane {
    fn default() -> Self {
        Lane {
            enabled: true,
            solo: false,
            offset: 0,
        }
    }
}

/// The face, body and audio lanes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Lanes {
    /// The face track's lane.
    pub face: Lane,
    /// The body track's lane.
    pub body: Lane,
    /// The audio's lane (its offset shifts the sound against the animation).
    pub audio: Lane,
}

impl Lanes {
    /// The lane of `kind`.
    pub fn get(&self, kind: LaneKind) -> &Lane {
        match kind {
            LaneKind::Face => &self.face,
            LaneKind::Body => &self.body,
            LaneKind::Audio => &self.audio,
        }
    }

    /// The lane of `kind`, to change.
    pub fn get_mut(&mut self, kind: LaneKind) -> &mut Lane {
        match kind {
            LaneKind::Face => &mut self.face,
            LaneKind::Body => &mut self.body,
            LaneKind::Audio => &mut self.audio,
        }
    }

    /// Whether the lane is heard: enabled, and soloed when any lane is.
    pub fn audible(&self, kind: LaneKind) -> bool {
        let any_solo = self.face.solo || self.body.solo || self.audio.solo;
        let l = self.get(kind);
        l.enabled && (!any_solo || l.solo)
    }

    /// The frame in effect at grid frame `i`: each audible track read at `i - offset` (neutral
    /// before its start), a silent track neutral.
    pub fn compose(&self, anim: &Animation, i: u64) -> Frame {
        let at = |kind: LaneKind| -> Option<Frame> {
            if !self.audible(kind) {
                return None;
            }
            let j = i as i64 - self.get(kind).offset;
            u64::try_from(j).ok().map(|j| anim.frame(j))
        };
        let face = at(LaneKind::Face);
        let same = self.face.offset == self.body.offset;
        let body = if same && face.is_some() && self.audible(LaneKind::Body) {
            face.clone()
        } else {
            at(LaneKind::Body)
        };
        let time = i as f64 / anim.fps();
        let mut out = Frame::neutral(time);
        if let Some(f) = face {
            out.faps = f.faps;
            out.viseme = f.viseme;
            out.expression = f.expression;
            out.fap_active = f.fap_active;
            out.fap_set = f.fap_set;
            out.face_frame = f.face_frame;
        }
        if let Some(b) = body {
            out.baps = b.baps;
            out.bap_active = b.bap_active;
            out.bap_set = b.bap_set;
            out.body_frame = b.body_frame;
        }
        out
    }
}

/// The neutral face of `frame` (its body kept): what feature point displacements are measured
/// against.
pub fn without_face(frame: &Frame) -> Frame {
    Frame {
        faps: [0.0; crate::standard::NUM_FAPS],
        viseme: Viseme::default(),
        expression: Expression::default(),
        fap_active: ParamMask::EMPTY,
        fap_set: ParamMask::EMPTY,
        face_frame: None,
        ..frame.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::anim::{TrackBuilder, TrackKind};

    fn anim() -> Animation {
        let mut face = TrackBuilder::new(TrackKind::Face, 10.0);
        let mut body = TrackBuilder::new(TrackKind::Body, 10.0);
        for n in 0..10u32 {
            face.push(n, ParamMask::from_indices(&[2]), &[n as f32])
                .unwrap();
            body.push(n, ParamMask::from_indices(&[0]), &[100.0 * n as f32])
                .unwrap();
        }
        Animation {
            name: "t".into(),
            face: Some(face.finish()),
            body: Some(body.finish()),
        }
    }

    #[test]
    fn offsets_shift_each_track() {
        let a = anim();
        let mut lanes = Lanes::default();
        assert_eq!(lanes.compose(&a, 4).fap(3), 4.0);
        lanes.body.offset = 2;
        let f = lanes.compose(&a, 4);
        assert_eq!((f.fap(3), f.bap(1)), (4.0, 200.0));
        // Before a shifted track starts, it is neutral.
        let f = lanes.compose(&a, 1);
        assert_eq!((f.bap(1), f.body_frame), (0.0, None));
    }

    #[test]
    fn disable_and_solo_silence_tracks() {
        let a = anim();
        let mut lanes = Lanes::default();
        lanes.face.enabled = false;
        let f = lanes.compose(&a, 5);
        assert_eq!((f.fap(3), f.bap(1)), (0.0, 500.0));
        lanes.face.enabled = true;
        lanes.face.solo = true;
        let f = lanes.compose(&a, 5);
        assert_eq!((f.fap(3), f.bap(1)), (5.0, 0.0));
        assert!(!lanes.audible(LaneKind::Body));
        assert!(!lanes.audible(LaneKind::Audio));
        // Soloing the audio silences both tracks.
        lanes.face.solo = false;
        lanes.audio.solo = true;
        let f = lanes.compose(&a, 5);
        assert_eq!((f.fap(3), f.bap(1)), (0.0, 0.0));
        assert!(lanes.audible(LaneKind::Audio));
    }

    #[test]
    fn without_face_keeps_the_body() {
        let a = anim();
        let f = without_face(&a.frame(3));
        assert_eq!((f.fap(3), f.bap(1)), (0.0, 300.0));
    }
}
