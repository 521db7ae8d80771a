//! One animation track (face or body): frame numbers, per-frame masks and the values they set,
//! stored compactly.
//!
//! Each frame (a *record*) stores its frame number, the index of its mask in a table of distinct
//! masks, and the offset of its values in one flat `Vec<f32>` that holds only the values the mask
//! sets. Value semantics follow the standard (overview sections 2.1, 3.2; `docs/BITSTREAM.md` §4):
//! a parameter not in a frame's mask keeps its previous value. Full states are checkpointed every
//! [`CHECKPOINT_EVERY`] records so that random access costs at most that many record applications.

use std::collections::HashMap;

use super::mask::ParamMask;
use crate::standard::{NUM_BAPS, NUM_FAPS};

/// Records between stored full states.
pub const CHECKPOINT_EVERY: usize = 64;

/// The most masks [`Track::append`] looks through for one it has already.
const MASK_SCAN_LIMIT: usize = 256;

/// Values stored for FAP 1 (viseme): `viseme_select1, viseme_select2, viseme_blend, viseme_def`.
pub const VISEME_SLOTS: usize = 4;
/// Values stored for FAP 2 (expression): `expression_select1, expression_intensity1,
/// expression_select2, expression_intensity2, init_face, expression_def`.
pub const EXPRESSION_SLOTS: usize = 6;
/// Value slots of a face state: 4 + 6 + 66 low-level FAPs.
pub const FACE_SLOTS: usize = VISEME_SLOTS + EXPRESSION_SLOTS + (NUM_FAPS - 2);
/// Largest slot count of any track kind.
pub const MAX_SLOTS: usize = NUM_BAPS;

/// Which parameters a track carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TrackKind {
    /// FAPs 1–68.
    Face,
    /// BAPs 1–296.
    Body,
}

impl TrackKind {
    /// Number of parameters (68 or 296).
    pub const fn params(self) -> usize {
        match self {
            TrackKind::Face => NUM_FAPS,
            TrackKind::Body => NUM_BAPS,
        }
    }

    /// Number of value slots of a full state.
    pub const fn slots(self) -> usize {
        match self {
            TrackKind::Face => FACE_SLOTS,
            TrackKind::Body => NUM_BAPS,
        }
    }

    /// First slot of parameter index `i` (FAP/BAP number − 1).
    #[inline]
    pub const fn slot_start(self, i: usize) -> usize {
        match self {
            TrackKind::Face => match i {
                0 => 0,
                1 => VISEME_SLOTS,
                _ => VISEME_SLOTS + EXPRESSION_SLOTS + (i - 2),
            },
            TrackKind::Body => i,
        }
    }

    /// Number of slots of parameter index `i`.
    #[inline]
    pub const fn slot_width(self, i: usize) -> usize {
        match (self, i) {
            (TrackKind::Face, 0) => VISEME_SLOTS,
            (TrackKind::Face, 1) => EXPRESSION_SLOTS,
            _ => 1,
        }
    }

    /// Number of values a frame with `mask` carries: one per parameter, FAPs 1 and 2 more
    /// (the sum of [`Self::slot_width`] over the mask).
    pub fn values_for(self, mask: &ParamMask) -> usize {
        match self {
            TrackKind::Face => {
                mask.count()
                    + (VISEME_SLOTS - 1) * usize::from(mask.get(0))
                    + (EXPRESSION_SLOTS - 1) * usize::from(mask.get(1))
            }
            TrackKind::Body => mask.count(),
        }
    }
}

/// Why a frame could not be added to a track.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TrackError {
    #[error("frame {number} does not come after frame {previous}")]
    NotIncreasing { number: u32, previous: u32 },
    #[error("frame {number} carries {found} values but its mask needs {expected}")]
    ValueCount {
        number: u32,
        expected: usize,
        found: usize,
    },
    #[error("mask sets parameter index {index}, beyond the {params} parameters of the track")]
    MaskRange { index: usize, params: usize },
    #[error("track too large (more than {limit} values)")]
    TooLarge { limit: u64 },
    #[error("frames of a {tail:?} track cannot be appended to a {track:?} track")]
    KindMismatch { track: TrackKind, tail: TrackKind },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Record {
    number: u32,
    mask: u32,
    start: u32,
}

/// The values in effect after a record: all slots, the mask of that record, and every
/// parameter set so far.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackState {
    /// Value slots ([`TrackKind::slot_start`]); only the first `kind.slots()` are used.
    pub slots: [f32; MAX_SLOTS],
    /// Parameters set by the record in effect.
    pub active: ParamMask,
    /// Parameters set by any record up to and including the one in effect.
    pub ever_set: ParamMask,
}

impl TrackState {
    /// The neutral state: every value 0, nothing set.
    pub fn neutral() -> Self {
        TrackState {
            slots: [0.0; MAX_SLOTS],
            active: ParamMask::EMPTY,
            ever_set: ParamMask::EMPTY,
        }
    }
}

/// A face or body track.
#[derive(Debug, Clone)]
pub struct Track {
    kind: TrackKind,
    fps: f64,
    records: Vec<Record>,
    masks: Vec<ParamMask>,
    values: Vec<f32>,
    checkpoints: Vec<TrackState>,
}

impl PartialEq for Track {
    /// Tracks are equal when they have the same kind, rate, and the same frames (number, mask
    /// and values); how masks are deduplicated internally does not matter.
    fn eq(&self, other: &Self) -> bool {
        self.kind == other.kind
            && self.fps == other.fps
            && self.len() == other.len()
            && (0..self.len()).all(|i| self.frame(i) == other.frame(i))
    }
}

/// A view of one stored frame: its number, mask and the values its mask sets, in parameter order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameRef<'a> {
    pub number: u32,
    pub mask: &'a ParamMask,
    pub values: &'a [f32],
}

impl Track {
    /// An empty track.
    pub fn new(kind: TrackKind, fps: f64) -> Self {
        TrackBuilder::new(kind, fps).finish()
    }

    pub fn kind(&self) -> TrackKind {
        self.kind
    }

    /// Frame rate in frames per second.
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// Number of stored frames (records).
    pub fn len(&self) -> usize {
        self.records.len()
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// The stored frame at record index `i`.
    pub fn frame(&self, i: usize) -> FrameRef<'_> {
        let r = self.records[i];
        let end = self
            .records
            .get(i + 1)
            .map_or(self.values.len(), |n| n.start as usize);
        FrameRef {
            number: r.number,
            mask: &self.masks[r.mask as usize],
            values: &self.values[r.start as usize..end],
        }
    }

    /// All stored frames in order.
    pub fn frames(&self) -> impl Iterator<Item = FrameRef<'_>> + '_ {
        (0..self.len()).map(|i| self.frame(i))
    }

    /// Frame number of the first and last record.
    pub fn number_range(&self) -> Option<(u32, u32)> {
        Some((self.records.first()?.number, self.records.last()?.number))
    }

    /// Duration in seconds: from time 0 to the end of the last frame.
    pub fn duration(&self) -> f64 {
        self.records
            .last()
            .map_or(0.0, |r| (f64::from(r.number) + 1.0) / self.fps)
    }

    /// The index of the record in effect at frame number `n`: the last record whose number is
    /// not after `n`.
    pub fn record_at_number(&self, n: u64) -> Option<usize> {
        let idx = self.records.partition_point(|r| u64::from(r.number) <= n);
        idx.checked_sub(1)
    }

    /// The index of the record in effect at time `t` seconds (frame number `n` starts at `n/fps`).
    pub fn record_at_time(&self, t: f64) -> Option<usize> {
        if t.is_nan() || t < 0.0 {
            return None;
        }
        // A small tolerance so that `n / fps * fps` lands on `n`, not just below it.
        let n = (t * self.fps + 1e-6).floor();
        self.record_at_number(n.min(u64::MAX as f64) as u64)
    }

    /// The full state after record `i` (all parameters in effect, mask semantics applied).
    pub fn state_at(&self, i: usize) -> TrackState {
        let cp = i / CHECKPOINT_EVERY;
        let mut state = self.checkpoints[cp].clone();
        for j in cp * CHECKPOINT_EVERY + 1..=i {
            self.apply(j, &mut state);
        }
        state
    }

    /// The state in effect at frame number `n` (neutral before the first record).
    pub fn state_at_number(&self, n: u64) -> TrackState {
        self.record_at_number(n)
            .map_or_else(TrackState::neutral, |i| self.state_at(i))
    }

    /// The state in effect at time `t`.
    pub fn state_at_time(&self, t: f64) -> TrackState {
        self.record_at_time(t)
            .map_or_else(TrackState::neutral, |i| self.state_at(i))
    }

    /// The union of all masks: every parameter the track ever sets.
    pub fn ever_set(&self) -> ParamMask {
        self.masks
            .iter()
            .fold(ParamMask::EMPTY, |acc, m| acc.union(m))
    }

    /// Number of distinct masks.
    pub fn distinct_masks(&self) -> usize {
        // Appended frames may repeat a mask in the table (see `Track::mask_id`).
        self.masks
            .iter()
            .collect::<std::collections::HashSet<_>>()
            .len()
    }

    /// Bytes of heap memory the track holds.
    pub fn heap_bytes(&self) -> usize {
        self.records.capacity() * std::mem::size_of::<Record>()
            + self.masks.capacity() * std::mem::size_of::<ParamMask>()
            + self.values.capacity() * std::mem::size_of::<f32>()
            + self.checkpoints.capacity() * std::mem::size_of::<TrackState>()
    }

    /// Bytes used by the stored values alone.
    pub fn value_bytes(&self) -> usize {
        self.values.len() * std::mem::size_of::<f32>()
    }

    /// Total stored values.
    pub fn value_count(&self) -> usize {
        self.values.len()
    }

    fn apply(&self, i: usize, state: &mut TrackState) {
        let f = self.frame(i);
        let mut at = 0;
        for p in f.mask.iter() {
            let s = self.kind.slot_start(p);
            let w = self.kind.slot_width(p);
            if w == 1 {
                state.slots[s] = f.values[at];
            } else {
                state.slots[s..s + w].copy_from_slice(&f.values[at..at + w]);
            }
            at += w;
        }
        state.active = *f.mask;
        state.ever_set = state.ever_set.union(f.mask);
    }
}

/// Builds a [`Track`] frame by frame.
#[derive(Debug)]
pub struct TrackBuilder {
    kind: TrackKind,
    fps: f64,
    records: Vec<Record>,
    masks: Vec<ParamMask>,
    mask_ids: HashMap<ParamMask, u32>,
    values: Vec<f32>,
    /// The parameters of the kind: a mask may set no others.
    params: ParamMask,
}

impl TrackBuilder {
    pub fn new(kind: TrackKind, fps: f64) -> Self {
        TrackBuilder {
            kind,
            fps,
            records: Vec::new(),
            masks: Vec::new(),
            mask_ids: HashMap::new(),
            values: Vec::new(),
            params: ParamMask::first_n(kind.params()),
        }
    }

    /// Reserves room for about `frames` frames of `values_per_frame` values.
    pub fn reserve(&mut self, frames: usize, values_per_frame: usize) {
        self.records.reserve(frames);
        self.values.reserve(frames.saturating_mul(values_per_frame));
    }

    /// Changes the frame rate of the track being built.
    pub fn set_fps(&mut self, fps: f64) {
        self.fps = fps;
    }

    /// The number of the last frame pushed.
    pub fn last_number(&self) -> Option<u32> {
        self.records.last().map(|r| r.number)
    }

    pub fn len(&self) -> usize {
        self.records.len()
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    pub fn kind(&self) -> TrackKind {
        self.kind
    }

    /// Appends a frame: its number (strictly increasing), its mask and the values the mask sets,
    /// in parameter order (FAP 1 takes 4 values, FAP 2 takes 6).
    pub fn push(&mut self, number: u32, mask: ParamMask, values: &[f32]) -> Result<(), TrackError> {
        if let Some(previous) = self.last_number()
            && number <= previous
        {
            return Err(TrackError::NotIncreasing { number, previous });
        }
        // Word by word first; the index is looked for only when there is one.
        if mask.union(&self.params) != self.params
            && let Some(index) = mask.iter().find(|&i| i >= self.kind.params())
        {
            return Err(TrackError::MaskRange {
                index,
                params: self.kind.params(),
            });
        }
        let expected = self.kind.values_for(&mask);
        if values.len() != expected {
            return Err(TrackError::ValueCount {
                number,
                expected,
                found: values.len(),
            });
        }
        let start = u32::try_from(self.values.len())
            .ok()
            .filter(|s| s.checked_add(values.len() as u32).is_some())
            .ok_or(TrackError::TooLarge {
                limit: u64::from(u32::MAX),
            })?;
        // Most frames repeat the previous frame's mask: check it before hashing.
        let id = match self.records.last() {
            Some(r) if self.masks[r.mask as usize] == mask => r.mask,
            _ => {
                let next_id = self.masks.len() as u32;
                *self.mask_ids.entry(mask).or_insert_with(|| {
                    self.masks.push(mask);
                    next_id
                })
            }
        };
        self.records.push(Record {
            number,
            mask: id,
            start,
        });
        if self.values.capacity() - self.values.len() < values.len() {
            // Grow by an eighth rather than doubling, so that spare capacity (and the peak
            // memory of a reader) stays within 1/8 of the stored values.
            let extra = (self.values.len() / 8).max(values.len()).max(4096);
            self.values.reserve_exact(extra);
        }
        self.values.extend_from_slice(values);
        Ok(())
    }

    /// Finishes the track: trims spare capacity and computes the checkpoints.
    pub fn finish(mut self) -> Track {
        self.records.shrink_to_fit();
        self.values.shrink_to_fit();
        self.masks.shrink_to_fit();
        Track::with_checkpoints(self.kind, self.fps, self.records, self.masks, self.values)
    }

    /// The track of the frames pushed so far, the builder going on (a live take shown while it
    /// grows, issue #15). Copies the frames: O(frames).
    pub fn snapshot(&self) -> Track {
        Track::with_checkpoints(
            self.kind,
            self.fps,
            self.records.clone(),
            self.masks.clone(),
            self.values.clone(),
        )
    }

    /// The frames pushed from record `from` on, as a track of their own (a live take hands
    /// each new frame to the viewer this way, issue #15; [`Track::append`] puts them back
    /// together). Its masks are the records' own: a parameter that a tail's first record does
    /// not set is in effect from an earlier record, so a tail is only meaningful appended.
    /// O(frames since `from`).
    pub fn snapshot_since(&self, from: usize) -> Track {
        let records = self.records.get(from..).unwrap_or_default();
        // An empty tail holds no values (a stream's other track grew, not this one).
        let base = records
            .first()
            .map_or(self.values.len(), |r| r.start as usize);
        let mut masks: Vec<ParamMask> = Vec::new();
        let mut ids: HashMap<u32, u32> = HashMap::new();
        let records = records
            .iter()
            .map(|r| Record {
                number: r.number,
                mask: *ids.entry(r.mask).or_insert_with(|| {
                    masks.push(self.masks[r.mask as usize]);
                    masks.len() as u32 - 1
                }),
                start: r.start - base as u32,
            })
            .collect();
        Track::with_checkpoints(
            self.kind,
            self.fps,
            records,
            masks,
            self.values[base.min(self.values.len())..].to_vec(),
        )
    }
}

impl Track {
    /// Changes the frame rate (a stream decoder learns it after its first records).
    pub(crate) fn set_fps(&mut self, fps: f64) {
        self.fps = fps;
    }

    /// Appends the frames of `tail` (from [`TrackBuilder::snapshot_since`]): the frames of a live
    /// take as they arrive (issue #15). The checkpoints grow with the records, so random access
    /// stays as cheap as in a track built whole. O(frames of `tail`), plus O(distinct masks) for
    /// each mask not seen in the last few records.
    pub fn append(&mut self, tail: &Track) -> Result<(), TrackError> {
        if tail.kind != self.kind {
            return Err(TrackError::KindMismatch {
                track: self.kind,
                tail: tail.kind,
            });
        }
        if let (Some(previous), Some(first)) = (self.records.last(), tail.records.first())
            && first.number <= previous.number
        {
            return Err(TrackError::NotIncreasing {
                number: first.number,
                previous: previous.number,
            });
        }
        let base = u32::try_from(self.values.len())
            .ok()
            .filter(|b| b.checked_add(tail.values.len() as u32).is_some())
            .ok_or(TrackError::TooLarge {
                limit: u64::from(u32::MAX),
            })?;
        self.fps = tail.fps;
        self.values.extend_from_slice(&tail.values);
        for r in &tail.records {
            let mask = tail.masks[r.mask as usize];
            let id = self.mask_id(mask);
            self.records.push(Record {
                number: r.number,
                mask: id,
                start: base + r.start,
            });
            let i = self.records.len() - 1;
            if i.is_multiple_of(CHECKPOINT_EVERY) {
                let mut state = if i == 0 {
                    TrackState::neutral()
                } else {
                    self.state_at(i - 1)
                };
                self.apply(i, &mut state);
                if i == 0 {
                    self.checkpoints.clear();
                }
                self.checkpoints.push(state);
            }
        }
        Ok(())
    }

    /// The index of `mask` in the mask table, added when it is not there. A live take's frames
    /// mostly repeat one of the last masks; only a new one scans the table.
    fn mask_id(&mut self, mask: ParamMask) -> u32 {
        let recent = self.records.iter().rev().take(8).map(|r| r.mask);
        for id in recent {
            if self.masks[id as usize] == mask {
                return id;
            }
        }
        // A table grown large (a stream whose every frame has its own mask) is not scanned: the
        // mask is added again, which costs a mask's bytes, never a quadratic time.
        let known = (self.masks.len() <= MASK_SCAN_LIMIT)
            .then(|| self.masks.iter().position(|m| *m == mask))
            .flatten();
        match known {
            Some(id) => id as u32,
            None => {
                self.masks.push(mask);
                self.masks.len() as u32 - 1
            }
        }
    }

    /// A track of `records` over `masks` and `values`, with its checkpoints computed.
    fn with_checkpoints(
        kind: TrackKind,
        fps: f64,
        records: Vec<Record>,
        masks: Vec<ParamMask>,
        values: Vec<f32>,
    ) -> Track {
        let mut track = Track {
            kind,
            fps,
            records,
            masks,
            values,
            checkpoints: Vec::new(),
        };
        let n = track.len();
        let mut checkpoints = Vec::with_capacity(n.div_ceil(CHECKPOINT_EVERY).max(1));
        let mut state = TrackState::neutral();
        if n == 0 {
            checkpoints.push(state);
        } else {
            for i in 0..n {
                track.apply(i, &mut state);
                if i % CHECKPOINT_EVERY == 0 {
                    checkpoints.push(state.clone());
                }
            }
        }
        track.checkpoints = checkpoints;
        track
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask(ids: &[usize]) -> ParamMask {
        ParamMask::from_indices(ids)
    }

    #[test]
    fn masked_out_parameters_keep_their_previous_value() {
        let mut b = TrackBuilder::new(TrackKind::Body, 25.0);
        b.push(0, mask(&[0, 1]), &[10.0, 20.0]).unwrap();
        b.push(1, mask(&[1]), &[21.0]).unwrap();
        b.push(3, mask(&[]), &[]).unwrap();
        b.push(4, mask(&[0, 5]), &[11.0, 50.0]).unwrap();
        let t = b.finish();
        let s = t.state_at(1);
        assert_eq!(&s.slots[..3], &[10.0, 21.0, 0.0]);
        assert_eq!(s.active, mask(&[1]));
        assert_eq!(s.ever_set, mask(&[0, 1]));
        // Frame 2 is not stored: frame 1 stays in effect.
        assert_eq!(t.record_at_number(2), Some(1));
        let s = t.state_at_number(4);
        assert_eq!((s.slots[0], s.slots[1], s.slots[5]), (11.0, 21.0, 50.0));
        assert_eq!(t.distinct_masks(), 4);
        assert_eq!(t.duration(), 5.0 / 25.0);
    }

    #[test]
    fn random_access_matches_sequential_application_across_checkpoints() {
        let mut b = TrackBuilder::new(TrackKind::Face, 25.0);
        for n in 0..300u32 {
            let ids: Vec<usize> = (2..68)
                .filter(|i| (n as usize + i).is_multiple_of(3))
                .collect();
            let vals: Vec<f32> = ids.iter().map(|&i| (n * 100 + i as u32) as f32).collect();
            b.push(n, mask(&ids), &vals).unwrap();
        }
        let t = b.finish();
        let mut expect = [0.0f32; MAX_SLOTS];
        for n in 0..300usize {
            for i in (2..68).filter(|i| (n + i) % 3 == 0) {
                expect[TrackKind::Face.slot_start(i)] = (n * 100 + i) as f32;
            }
            assert_eq!(t.state_at(n).slots, expect, "record {n}");
        }
    }

    /// The tail of a builder after its last frame: no frames, no values.
    fn b_again_empty() -> Track {
        let mut b = TrackBuilder::new(TrackKind::Face, 25.0);
        b.push(0, mask(&[2, 3]), &[1.0, 2.0]).unwrap();
        let t = b.snapshot_since(1);
        assert!(t.is_empty());
        assert_eq!(t.value_count(), 0);
        t
    }

    /// A track grown from tails (cut at record counts on and off the checkpoint grid) equals
    /// the track built whole, state by state.
    #[test]
    fn tails_appended_give_the_track_built_whole() {
        let mut b = TrackBuilder::new(TrackKind::Face, 25.0);
        let mut grown = b.snapshot();
        let mut cut = 0;
        for n in 0..300u32 {
            let ids: Vec<usize> = (2..68)
                .filter(|i| (n as usize * 7 + i).is_multiple_of(5 + (n as usize % 3)))
                .collect();
            let vals: Vec<f32> = ids.iter().map(|&i| (n * 100 + i as u32) as f32).collect();
            b.push(n * 2, mask(&ids), &vals).unwrap();
            // Cuts of 1, 2, 3, … records.
            if b.len() - cut > (n as usize % 5) || n == 299 {
                grown.append(&b.snapshot_since(cut)).unwrap();
                cut = b.len();
            }
        }
        let whole = b.finish();
        assert_eq!(grown, whole);
        assert_eq!(grown.distinct_masks(), whole.distinct_masks());
        for i in 0..whole.len() {
            assert_eq!(grown.state_at(i), whole.state_at(i), "record {i}");
        }
        // A tail of no new frame changes nothing (found by the live_fba fuzz target: it once
        // carried every value, which the last frame then took as its own).
        let before = grown.clone();
        grown.append(&b_again_empty()).unwrap();
        assert_eq!(grown, before);
        assert_eq!(grown.value_count(), before.value_count());
        // A tail that does not follow is refused; so is one of the other kind.
        let again = {
            let mut b = TrackBuilder::new(TrackKind::Face, 25.0);
            b.push(10, mask(&[2]), &[1.0]).unwrap();
            b.finish()
        };
        assert!(matches!(
            grown.append(&again),
            Err(TrackError::NotIncreasing { number: 10, .. })
        ));
        assert!(matches!(
            grown.append(&Track::new(TrackKind::Body, 25.0)),
            Err(TrackError::KindMismatch { .. })
        ));
    }

    #[test]
    fn face_slots_for_high_level_faps() {
        let k = TrackKind::Face;
        assert_eq!(k.slots(), 76);
        assert_eq!((k.slot_start(0), k.slot_width(0)), (0, 4));
        assert_eq!((k.slot_start(1), k.slot_width(1)), (4, 6));
        assert_eq!(k.slot_start(2), 10);
        assert_eq!(k.slot_start(67), 75);
        assert_eq!(k.values_for(&mask(&[0, 1, 2])), 11);
    }

    #[test]
    fn rejects_bad_frames() {
        let mut b = TrackBuilder::new(TrackKind::Face, 25.0);
        b.push(5, mask(&[2]), &[1.0]).unwrap();
        assert!(matches!(
            b.push(5, mask(&[2]), &[1.0]),
            Err(TrackError::NotIncreasing { .. })
        ));
        assert!(matches!(
            b.push(6, mask(&[0]), &[1.0]),
            Err(TrackError::ValueCount { expected: 4, .. })
        ));
        assert!(matches!(
            b.push(7, mask(&[68]), &[1.0]),
            Err(TrackError::MaskRange { index: 68, .. })
        ));
    }

    #[test]
    fn one_hour_of_all_186_baps_fits_in_100_mb() {
        let frames = 25 * 3600;
        let all = ParamMask::first_n(186);
        let mut b = TrackBuilder::new(TrackKind::Body, 25.0);
        b.reserve(frames, 186);
        let mut vals = [0.0f32; 186];
        for n in 0..frames as u32 {
            vals[0] = n as f32;
            b.push(n, all, &vals).unwrap();
        }
        let t = b.finish();
        assert_eq!(t.len(), frames);
        assert!(t.heap_bytes() < 100_000_000, "{} bytes", t.heap_bytes());
        assert_eq!(t.state_at(frames - 1).slots[0], (frames - 1) as f32);
    }
}
