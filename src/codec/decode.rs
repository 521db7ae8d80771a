//! The FBA decoder (predictive mode): `fba_object` → planes → [`Animation`]
//! (`docs/BITSTREAM.md` §1, §2, §3.4, §4, §5, §7).
//!
//! Every loop is bounded by the input, nothing is allocated in proportion to a value read from
//! the stream, and an error stops decoding with the plane index and bit offset while every plane
//! decoded before it is kept.

use super::arith::{ArithDecoder, ArithError, Model};
use super::bits::{self, BitReader};
use super::interp;
use super::part::{
    HighLevelState, I_MAX, I_MIN, P_MAX, P_MIN, PartKind, PartState, expression_ranges,
    expression_slots, viseme_ranges, viseme_slots,
};
use super::quant::{BapSteps, dequant};
use super::{Decoded, Error, ErrorKind, PlaneInfo};
use crate::anim::{Animation, ParamMask, TrackBuilder, TrackKind};
use crate::anim::{FrameRate, TimeCode};

/// Frame rate assumed before any I-plane sends one (the reference decoder's default).
pub const DEFAULT_FRAME_RATE: f64 = 30.0;

/// Decoder options.
#[derive(Debug, Clone, Copy, Default)]
pub struct DecodeOptions {
    pub bap_steps: BapSteps,
}

struct Decoder<'a> {
    r: BitReader<'a>,
    aa: ArithDecoder,
    opts: DecodeOptions,
    fap_groups: Vec<Vec<usize>>,
    bap_groups: Vec<Vec<usize>>,
    face: PartState,
    high: HighLevelState,
    body: PartState,
    /// What the track records of each part hold, fixed at each I-plane.
    face_layout: Layout,
    body_layout: Layout,
    plane: usize,
    plane_start: u64,
}

/// The track record of a part as the last I-plane carrying it laid it out: the mask (for FAPs,
/// with the mask-type-2 estimates) and, for each low-level parameter it sets in index order,
/// where in the coding order the parameter whose value it takes is (itself, or what an
/// estimate copies).
#[derive(Debug, Clone, Default)]
struct Layout {
    mask: ParamMask,
    sources: Vec<usize>,
}

type Res<T> = Result<T, Error>;

impl Decoder<'_> {
    fn err(&self, kind: ErrorKind) -> Error {
        // A truncated stream is reported where the data ends, not where the zeros fed past it
        // took the reader.
        let pos = if kind == ErrorKind::Truncated {
            self.r.pos().min(self.r.len_bits())
        } else {
            self.r.pos()
        };
        Error {
            plane: self.plane,
            bit_offset: pos,
            kind,
        }
    }

    fn err_at(&self, pos: u64, kind: ErrorKind) -> Error {
        Error {
            plane: self.plane,
            bit_offset: pos,
            kind,
        }
    }

    fn bits(&mut self, n: u32) -> Res<u32> {
        let v = self.r.read_bits(n);
        if self.r.overrun() {
            return Err(self.err(ErrorKind::Truncated));
        }
        Ok(v)
    }

    fn flag(&mut self) -> Res<bool> {
        Ok(self.bits(1)? == 1)
    }

    fn marker(&mut self) -> Res<()> {
        let pos = self.r.pos();
        if self.bits(1)? != 1 {
            return Err(self.err_at(pos, ErrorKind::Marker));
        }
        Ok(())
    }

    fn aa_reset(&mut self) {
        self.aa.reset(&mut self.r);
    }

    fn aa(&mut self, model: &mut Model, adapt: bool) -> Res<i64> {
        match self.aa.decode(model, adapt, &mut self.r) {
            Ok(s) => Ok(s as i64),
            // A failing symbol has taken no bits: the run's position is where it starts.
            Err(ArithError::OutOfInterval) => Err(self.err_at(self.aa.pos(), ErrorKind::Arith)),
            Err(ArithError::Truncated) => Err(self.err(ErrorKind::Truncated)),
        }
    }

    fn aa_uniform(&mut self, n: usize) -> Res<i64> {
        match self.aa.decode_uniform(n, &mut self.r) {
            Ok(s) => Ok(s as i64),
            Err(ArithError::OutOfInterval) => Err(self.err_at(self.aa.pos(), ErrorKind::Arith)),
            Err(ArithError::Truncated) => Err(self.err(ErrorKind::Truncated)),
        }
    }

    fn aa_end(&mut self) -> Res<()> {
        if self.aa.end(&mut self.r).is_err() || self.r.overrun() {
            return Err(self.err(ErrorKind::Truncated));
        }
        Ok(())
    }

    /// `temporal_header()` (§2.2).
    fn temporal_header(
        &mut self,
        is_intra: bool,
    ) -> Res<(Option<FrameRate>, Option<TimeCode>, u64)> {
        let mut rate = None;
        let mut tc = None;
        if is_intra {
            if self.flag()? {
                rate = Some(FrameRate {
                    rate: self.bits(8)? as u8,
                    seconds: self.bits(4)? as u8,
                    frequency_offset: self.flag()?,
                });
            }
            if self.flag()? {
                let hours = self.bits(5)? as u8;
                let minutes = self.bits(6)? as u8;
                self.marker()?;
                let seconds = self.bits(6)? as u8;
                tc = Some(TimeCode {
                    hours,
                    minutes,
                    marker: true,
                    seconds,
                });
            }
        }
        let mut skip = 0u64;
        if self.flag()? {
            loop {
                let n = self.bits(4)?;
                skip += u64::from(n);
                if n != 15 {
                    break;
                }
            }
        }
        Ok((rate, tc, skip))
    }

    /// Mask types and group masks, gender, coding type, range flags and codes (§2.3, §2.4).
    fn part_header(&mut self, kind: PartKind) -> Res<()> {
        let groups = match kind {
            PartKind::Fap => std::mem::take(&mut self.fap_groups),
            PartKind::Bap => std::mem::take(&mut self.bap_groups),
        };
        let result = self.part_header_inner(kind, &groups);
        match kind {
            PartKind::Fap => self.fap_groups = groups,
            PartKind::Bap => self.bap_groups = groups,
        }
        result?;
        match kind {
            PartKind::Fap => self.face_layout = self.face_layout(),
            PartKind::Bap => self.body_layout = self.body_layout(),
        }
        Ok(())
    }

    fn part_header_inner(&mut self, kind: PartKind, groups: &[Vec<usize>]) -> Res<()> {
        let quant = self.bits(5)? as u8;
        let mut types = Vec::with_capacity(groups.len());
        let mut masks = Vec::with_capacity(groups.len());
        for g in groups {
            self.marker()?;
            let pos = self.r.pos();
            let t = self.bits(2)? as u8;
            if t == 2 && !kind.allows_mask_type_2() {
                return Err(self.err_at(pos, ErrorKind::BapMaskType2));
            }
            let mut m = Vec::new();
            if t == 1 || t == 2 {
                for _ in 0..g.len() {
                    m.push(self.flag()?);
                }
            }
            types.push(t);
            masks.push(m);
        }
        let gender = self.flag()?;
        let coding_pos = self.r.pos();
        let coding_type = self.bits(1)? as u8;
        if coding_type == 1 {
            // DCT ("segment") mode, §2.5: decode_i_segment() would start here once its syntax
            // and tables are available.
            return Err(self.err_at(coding_pos, ErrorKind::DctNotSupported));
        }
        let flags = [self.flag()?, self.flag()?, self.flag()?, self.flag()?];
        let state = match kind {
            PartKind::Fap => &mut self.face,
            PartKind::Bap => &mut self.body,
        };
        state.quant = quant;
        state.gender = gender;
        state.coding_type = coding_type;
        state.set_mask(groups, &types, &masks);
        let mask = state.mask.clone();
        // decode_new_minmax: per flag, per coded group, a marker before members 0, 4, 8, 12.
        for (table, &on) in [I_MAX, I_MIN, P_MAX, P_MIN].iter().zip(&flags) {
            if !on {
                continue;
            }
            for g in &groups[kind.first_coded_group()..] {
                for (j, &i) in g.iter().enumerate() {
                    if j & 3 == 0 {
                        self.marker()?;
                    }
                    if mask[i] {
                        let code = self.bits(5)? as u8;
                        let state = match kind {
                            PartKind::Fap => &mut self.face,
                            PartKind::Bap => &mut self.body,
                        };
                        state.codes[i][*table] = code;
                    }
                }
            }
        }
        let state = match kind {
            PartKind::Fap => &mut self.face,
            PartKind::Bap => &mut self.body,
        };
        state.reset_models(groups, self.opts.bap_steps);
        state.initialised = true;
        Ok(())
    }

    /// The arithmetic-coded values of one part (the main run); updates `prev`.
    fn part_values(&mut self, kind: PartKind, is_intra: bool) -> Res<()> {
        let Decoder {
            r,
            aa,
            face,
            body,
            plane,
            ..
        } = self;
        let PartState { coded, .. } = match kind {
            PartKind::Fap => face,
            PartKind::Bap => body,
        };
        aa.reset(r);
        let result = if is_intra {
            aa.decode_uniform_each(
                r,
                coded,
                |c| c.i_range.size(),
                |c, sym| c.value = c.i_value(sym),
            )
        } else {
            aa.decode_each(
                r,
                coded,
                |c| &mut c.model,
                |c, sym| c.value = c.value.saturating_add(c.p_delta(sym)),
            )
        };
        if let Err(e) = result {
            // A failing symbol has taken no bits: the run's position is where it starts.
            return Err(Error {
                plane: *plane,
                bit_offset: aa.pos(),
                kind: match e {
                    ArithError::OutOfInterval => ErrorKind::Arith,
                    ArithError::Truncated => ErrorKind::Truncated,
                },
            });
        }
        self.aa_end()
    }

    /// The viseme and expression runs with their fixed-length bits (§2.3).
    fn high_level(&mut self, is_intra: bool) -> Res<()> {
        let q = self.face.quant;
        let qstep = i64::from(q);
        let mut high = std::mem::take(&mut self.high);
        let result = (|| {
            if self.face.mask[0] {
                let ranges = viseme_ranges(q);
                self.aa_reset();
                for (k, (ir, pr)) in ranges.iter().enumerate() {
                    let step = if k == 2 { qstep } else { 0 };
                    if is_intra {
                        let sym = self.aa_uniform(ir.size())?;
                        high.viseme[k] = dequant(sym + ir.min, step);
                    } else {
                        let m = &mut high.viseme_p.as_mut().expect("viseme P-models")[k];
                        let sym = self.aa(m, true)?;
                        high.viseme[k] = high.viseme[k].saturating_add(dequant(sym + pr.min, step));
                    }
                }
                self.aa_end()?;
                check_high_level(
                    &["viseme_select1", "viseme_select2", "viseme_blend"],
                    &high.viseme,
                    &[14, 14, 63],
                    q,
                )
                .map_err(|k| self.err(k))?;
                high.viseme_def = self.flag()?;
            }
            if self.face.mask[1] {
                let ranges = expression_ranges(q);
                self.aa_reset();
                for (k, (ir, pr)) in ranges.iter().enumerate() {
                    let step = if k % 2 == 1 { qstep } else { 0 };
                    if is_intra {
                        let sym = self.aa_uniform(ir.size())?;
                        high.expression[k] = dequant(sym + ir.min, step);
                    } else {
                        let m = &mut high.expression_p.as_mut().expect("expression P-models")[k];
                        let sym = self.aa(m, true)?;
                        high.expression[k] =
                            high.expression[k].saturating_add(dequant(sym + pr.min, step));
                    }
                }
                self.aa_end()?;
                check_high_level(
                    &[
                        "expression_select1",
                        "expression_intensity1",
                        "expression_select2",
                        "expression_intensity2",
                    ],
                    &high.expression,
                    &[6, 63, 6, 63],
                    q,
                )
                .map_err(|k| self.err(k))?;
                high.init_face = self.flag()?;
                high.expression_def = self.flag()?;
            }
            Ok(())
        })();
        self.high = high;
        result
    }

    fn face_part(&mut self, is_intra: bool) -> Res<()> {
        if is_intra {
            self.part_header(PartKind::Fap)?;
            let (v, e) = (self.face.mask[0], self.face.mask[1]);
            self.high.reset_models(self.face.quant, v, e);
        } else if !self.face.initialised {
            return Err(self.err(ErrorKind::PBeforeI { part: "FAP" }));
        }
        self.high_level(is_intra)?;
        self.part_values(PartKind::Fap, is_intra)
    }

    fn body_part(&mut self, is_intra: bool) -> Res<()> {
        if is_intra {
            self.part_header(PartKind::Bap)?;
        } else if !self.body.initialised {
            return Err(self.err(ErrorKind::PBeforeI { part: "BAP" }));
        }
        self.part_values(PartKind::Bap, is_intra)
    }

    /// The face record layout of the current I-plane: the mask with the mask-type-2 estimates
    /// ([`interp::estimate`] run on the parameter indices, so that each value it copies names
    /// its source).
    fn face_layout(&self) -> Layout {
        let mut layout = Layout::default();
        let mut source = [0f32; 68];
        let mut set = [false; 68];
        for i in 2..68 {
            if self.face.mask[i] {
                set[i] = true;
                source[i] = i as f32;
            }
        }
        interp::estimate(
            &self.fap_groups,
            &self.face.mask_types,
            &mut set,
            &mut source,
        );
        for (k, &on) in self.face.mask[..2].iter().enumerate() {
            layout.mask.set(k, on);
        }
        let at = coding_positions(&self.face.coded);
        for i in 2..68 {
            if set[i] {
                layout.mask.set(i, true);
                layout.sources.push(at[source[i] as usize]);
            }
        }
        layout
    }

    /// The body record layout of the current I-plane.
    fn body_layout(&self) -> Layout {
        let mut layout = Layout::default();
        let at = coding_positions(&self.body.coded);
        for (i, &on) in self.body.mask.iter().enumerate() {
            if on {
                layout.mask.set(i, true);
                layout.sources.push(at[i]);
            }
        }
        layout
    }

    /// The face record of the plane just decoded: mask (with mask type 2 estimates) and values.
    fn face_record(&self, values: &mut Vec<f32>) -> ParamMask {
        let layout = &self.face_layout;
        values.clear();
        if layout.mask.get(0) {
            values.extend(viseme_slots(&self.high.viseme, self.high.viseme_def));
        }
        if layout.mask.get(1) {
            let h = &self.high;
            values.extend(expression_slots(
                &h.expression,
                h.init_face,
                h.expression_def,
            ));
        }
        let coded = &self.face.coded;
        values.extend(layout.sources.iter().map(|&j| coded[j].value as f32));
        layout.mask
    }

    fn body_record(&self, values: &mut Vec<f32>) -> ParamMask {
        let coded = &self.body.coded;
        values.clear();
        values.extend(
            self.body_layout
                .sources
                .iter()
                .map(|&j| coded[j].value as f32),
        );
        self.body_layout.mask
    }
}

/// Planes after which [`reserve`] makes room in the tracks.
const RESERVE_AFTER: usize = 8;

/// Reserves room in a track for the planes that the rest of the stream holds if they are
/// like the first P-planes (9/8 of it, so that a stream that stays alike needs no growth: a track
/// growing in steps of an eighth, as [`TrackBuilder`] does, would copy its values about nine
/// times over while below the allocator's mmap threshold). At most 2^24 values (64 MiB, as the
/// text readers) and 16 per byte of the stream left, so that odd first planes cannot make it
/// take much more than the stream could fill; [`TrackBuilder::finish`] gives back what is not
/// used.
fn reserve(
    track: &mut TrackBuilder,
    planes: &[PlaneInfo],
    bits_left: u64,
    values_per_frame: usize,
) {
    let p_planes = planes.iter().filter(|p| !p.is_intra);
    let (count, bits) = p_planes.fold((0u64, 0u64), |(n, b), p| (n + 1, b + p.bits));
    let (count, bits) = if count == 0 {
        (planes.len() as u64, planes.iter().map(|p| p.bits).sum())
    } else {
        (count, bits)
    };
    let frames = bits_left.saturating_mul(count) / bits.max(1);
    let frames = usize::try_from(frames.saturating_add(frames / 8)).unwrap_or(usize::MAX);
    let limit = (1usize << 24).min(usize::try_from(bits_left / 8 * 16).unwrap_or(usize::MAX));
    let values = frames.saturating_mul(values_per_frame).min(limit);
    track.reserve(values / values_per_frame.max(1), values_per_frame);
}

/// Where each parameter index is in the coding order (`usize::MAX` for those not coded).
fn coding_positions(coded: &[super::part::Coded]) -> Vec<usize> {
    let mut at = vec![usize::MAX; coded.iter().map(|c| c.index + 1).max().unwrap_or(0)];
    for (j, c) in coded.iter().enumerate() {
        at[c.index] = j;
    }
    at
}

/// Selects must lie in their ranges; blend and intensities in `0..=B * fap_quant` (the
/// quantised maximum, which may exceed 63 by less than a step).
fn check_high_level(
    names: &[&'static str],
    values: &[i64],
    max: &[i64],
    q: u8,
) -> Result<(), ErrorKind> {
    for ((&field, &value), &m) in names.iter().zip(values).zip(max) {
        let limit = if m == 63 {
            super::quant::high_level_bound(q) * i64::from(q.max(1))
        } else {
            m
        };
        if !(0..=limit).contains(&value) {
            return Err(ErrorKind::HighLevelRange { field, value });
        }
    }
    Ok(())
}

/// Decodes an FBA elementary stream. Never fails as a whole: the result holds every plane
/// decoded before an error, and the error itself.
pub fn decode(data: &[u8], opts: DecodeOptions) -> Decoded {
    let mut s = StreamDecoder::new(opts);
    s.feed(data, true);
    s.finish(data.len())
}

/// What a [`Decoder`] keeps between planes, without its reader: a [`StreamDecoder`] holds it
/// while it waits for more bytes.
struct PlaneState {
    aa: ArithDecoder,
    opts: DecodeOptions,
    fap_groups: Vec<Vec<usize>>,
    bap_groups: Vec<Vec<usize>>,
    face: PartState,
    high: HighLevelState,
    body: PartState,
    face_layout: Layout,
    body_layout: Layout,
}

/// What a plane changes in the decoder's state (restored when a plane is cut short by the end
/// of the bytes received so far, to be decoded again when more have come).
type Saved = (PartState, HighLevelState, PartState, Layout, Layout);

/// An FBA stream decoded as its bytes arrive (issue #15): [`StreamDecoder::feed`] is given
/// everything received so far and decodes the planes that lie whole in it; a plane cut short by
/// the end of the bytes is taken again from its start on the next call. [`decode`] is the same
/// code fed a whole file once, so a stream and its recording decode alike.
pub struct StreamDecoder {
    state: Option<PlaneState>,
    /// The fba_object start code has been read.
    started: bool,
    /// Bit offset of the next plane (or of the start-code search).
    pos: u64,
    /// The object ended (an end code or another start code), or an error stopped it.
    done: bool,
    planes: Vec<PlaneInfo>,
    face: Option<TrackBuilder>,
    body: Option<TrackBuilder>,
    fps: Option<f64>,
    warnings: Vec<String>,
    values: Vec<f32>,
    next_frame: u64,
    next_time: f64,
    error: Option<Error>,
}

/// Why [`StreamDecoder::run`] stopped.
enum Flow {
    /// The object ended.
    Ended,
    /// The bytes so far end inside a plane (or before the start code): more are needed.
    NeedMore,
}

impl StreamDecoder {
    /// A decoder waiting for the stream's first bytes.
    pub fn new(opts: DecodeOptions) -> StreamDecoder {
        StreamDecoder {
            state: Some(PlaneState {
                aa: ArithDecoder::new(),
                opts,
                fap_groups: PartKind::Fap.groups(),
                bap_groups: PartKind::Bap.groups(),
                face: PartState::new(PartKind::Fap),
                high: HighLevelState::default(),
                body: PartState::new(PartKind::Bap),
                face_layout: Layout::default(),
                body_layout: Layout::default(),
            }),
            started: false,
            pos: 0,
            done: false,
            planes: Vec::new(),
            face: None,
            body: None,
            fps: None,
            warnings: Vec::new(),
            values: Vec::with_capacity(300),
            next_frame: 0,
            next_time: 0.0,
            error: None,
        }
    }

    /// Decodes what `data` (the stream from its first byte, as received so far) holds beyond
    /// the planes decoded already; `complete` when no more bytes will come (a plane cut short
    /// is then an error, as in a file). Returns the planes added.
    pub fn feed(&mut self, data: &[u8], complete: bool) -> usize {
        if self.done {
            return 0;
        }
        let before = self.planes.len();
        let state = self
            .state
            .take()
            .expect("the state is put back after every feed");
        let mut d = Decoder {
            r: BitReader::new(data),
            aa: state.aa,
            opts: state.opts,
            fap_groups: state.fap_groups,
            bap_groups: state.bap_groups,
            face: state.face,
            high: state.high,
            body: state.body,
            face_layout: state.face_layout,
            body_layout: state.body_layout,
            plane: self.planes.len(),
            plane_start: self.pos,
        };
        d.r.seek(self.pos);
        match self.run(&mut d, complete) {
            Ok(Flow::Ended) => self.done = true,
            Ok(Flow::NeedMore) => {}
            Err(e) => {
                self.error = Some(e);
                self.done = true;
            }
        }
        self.state = Some(PlaneState {
            aa: d.aa,
            opts: d.opts,
            fap_groups: d.fap_groups,
            bap_groups: d.bap_groups,
            face: d.face,
            high: d.high,
            body: d.body,
            face_layout: d.face_layout,
            body_layout: d.body_layout,
        });
        self.planes.len() - before
    }

    /// The object ended, or an error stopped it: nothing more will be decoded.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The error that stopped decoding, if one did.
    pub fn error(&self) -> Option<&Error> {
        self.error.as_ref()
    }

    /// Planes decoded so far.
    pub fn planes(&self) -> &[PlaneInfo] {
        &self.planes
    }

    /// The animation of the planes decoded so far (the decoder goes on).
    pub fn snapshot(&self) -> Animation {
        let rate = self.fps.unwrap_or(DEFAULT_FRAME_RATE);
        let track = |b: &Option<TrackBuilder>| {
            b.as_ref().map(|b| {
                let mut t = b.snapshot();
                t.set_fps(rate);
                t
            })
        };
        Animation {
            name: String::new(),
            face: track(&self.face),
            body: track(&self.body),
        }
    }

    /// Records of each track so far.
    pub fn records(&self) -> crate::anim::Records {
        crate::anim::Records {
            face: self.face.as_ref().map_or(0, TrackBuilder::len),
            body: self.body.as_ref().map_or(0, TrackBuilder::len),
        }
    }

    /// The planes decoded since the tracks held `from` records ([`Animation::records`]): the
    /// tail of [`StreamDecoder::snapshot`], O(planes since).
    pub fn snapshot_since(&self, from: crate::anim::Records) -> Animation {
        let rate = self.fps.unwrap_or(DEFAULT_FRAME_RATE);
        let track = |b: &Option<TrackBuilder>, from: usize| {
            b.as_ref().map(|b| {
                let mut t = b.snapshot_since(from);
                t.set_fps(rate);
                t
            })
        };
        Animation {
            name: String::new(),
            face: track(&self.face, from.face),
            body: track(&self.body, from.body),
        }
    }

    /// Everything decoded, as [`decode`] gives it; `bytes` is the stream's length.
    pub fn finish(self, bytes: usize) -> Decoded {
        // A track's rate is the stream's (the first one sent), also for records made before it.
        let rate = self.fps.unwrap_or(DEFAULT_FRAME_RATE);
        let finish = |b: Option<TrackBuilder>| {
            b.map(|mut b| {
                b.set_fps(rate);
                b.finish()
            })
        };
        Decoded {
            animation: Animation {
                name: String::new(),
                face: finish(self.face),
                body: finish(self.body),
            },
            planes: self.planes,
            frame_rate: self.fps,
            bytes,
            error: self.error,
            warnings: self.warnings,
        }
    }

    /// Finds the fba_object start code (VOS / VO headers before it are skipped).
    fn start(&mut self, d: &mut Decoder<'_>, complete: bool) -> Res<Option<Flow>> {
        loop {
            let at = d.r.pos();
            match d.r.find_start_code() {
                Some(bits::FBA_OBJECT_START_CODE | bits::FBA_OBJECT_START_CODE_OLD) => {
                    d.r.read_bits(32);
                    self.started = true;
                    self.pos = d.r.pos();
                    return Ok(None);
                }
                Some(_) => {
                    d.r.read_bits(32);
                }
                None if complete => return Err(d.err_at(0, ErrorKind::NoStartCode)),
                None => {
                    // Look again from here when more bytes have come (a start code may be cut).
                    self.pos = at.max(d.r.len_bits().saturating_sub(24) / 8 * 8);
                    return Ok(Some(Flow::NeedMore));
                }
            }
        }
    }

    fn run(&mut self, d: &mut Decoder<'_>, complete: bool) -> Res<Flow> {
        if !self.started
            && let Some(flow) = self.start(d, complete)?
        {
            return Ok(flow);
        }
        loop {
            // End of the object: end of data, or a start code other than a plane start code
            // (a new fba_object start code continues the stream).
            if d.r.at_end() {
                if !complete {
                    return Ok(Flow::NeedMore);
                }
                self.warnings.push(format!(
                    "the stream ends after plane {} without an end code (00 00 01 B1); it may be \
                     truncated",
                    self.planes.len().saturating_sub(1)
                ));
                return Ok(Flow::Ended);
            }
            let code = d.r.nextbits_bytealigned_32();
            if code.is_none() && !complete {
                // Fewer than 32 bits after the boundary: a start code may be arriving.
                return Ok(Flow::NeedMore);
            }
            if let Some(code) = code
                && code >> 8 == 1
            {
                match code {
                    bits::FBA_OBJECT_PLANE_START_CODE | bits::FBA_OBJECT_PLANE_START_CODE_OLD => {
                        d.r.next_start_code();
                        d.r.read_bits(32);
                    }
                    bits::FBA_OBJECT_START_CODE | bits::FBA_OBJECT_START_CODE_OLD => {
                        d.r.next_start_code();
                        d.r.read_bits(32);
                        self.pos = d.r.pos();
                        continue;
                    }
                    bits::VISUAL_OBJECT_SEQUENCE_END_CODE => return Ok(Flow::Ended),
                    other => {
                        self.warnings.push(format!(
                            "the object ends after plane {} at start code {other:#010x}, not at \
                             the end code 0x000001b1; what follows is not read",
                            self.planes.len().saturating_sub(1)
                        ));
                        return Ok(Flow::Ended);
                    }
                }
            }
            // What the plane may change, kept while more bytes may come (a whole file needs no
            // copy: its planes are never taken again, and the copy of the parts' models would
            // cost the file decoder more than half its speed).
            let saved: Option<Saved> = (!complete).then(|| {
                (
                    d.face.clone(),
                    d.high.clone(),
                    d.body.clone(),
                    d.face_layout.clone(),
                    d.body_layout.clone(),
                )
            });
            match self.plane(d) {
                // (Zeros read past the end can also look like a bad value: any error of a plane
                // that read past the bytes so far waits for more.)
                Err(e) if !complete && (e.kind == ErrorKind::Truncated || d.r.read_past_end()) => {
                    // Cut short by the bytes so far: from the plane's start next time.
                    if let Some(saved) = saved {
                        (d.face, d.high, d.body, d.face_layout, d.body_layout) = saved;
                    }
                    return Ok(Flow::NeedMore);
                }
                Err(e) => return Err(e),
                Ok(()) => self.pos = d.r.pos(),
            }
        }
    }

    /// One plane: header, parts, record.
    fn plane(&mut self, d: &mut Decoder<'_>) -> Res<()> {
        d.plane = self.planes.len();
        d.plane_start = self.pos;
        d.r.clear_past_end();
        let is_intra = d.flag()?;
        let mask = d.bits(2)? as u8;
        let (rate, tc, skip) = d.temporal_header(is_intra)?;
        if mask & 1 != 0 {
            d.face_part(is_intra)?;
        }
        if mask & 2 != 0 {
            d.body_part(is_intra)?;
        }
        // A plane whose decoding read past the end of the data (even in an arithmetic run's
        // look-ahead) may have decoded the missing bits as zeros: it is not kept. Complete
        // streams end with stuffing and an end code, so this only hits truncation.
        if d.r.read_past_end() {
            return Err(d.err_at(d.r.len_bits(), ErrorKind::Truncated));
        }
        self.record(d, is_intra, mask, rate, tc, skip)
    }

    /// Records a complete plane: its frame in the tracks, its facts in the plane list.
    fn record(
        &mut self,
        d: &mut Decoder<'_>,
        is_intra: bool,
        mask: u8,
        rate: Option<FrameRate>,
        tc: Option<TimeCode>,
        skip: u64,
    ) -> Res<()> {
        if let Some(r) = rate.filter(|r| {
            let usable = r.fps() > 0.0;
            if !usable {
                self.warnings.push(format!(
                    "plane {}: frame rate 0 sent (frame_rate and seconds both 0); ignored",
                    d.plane
                ));
            }
            usable
        }) {
            let f = r.fps();
            match self.fps {
                None => self.fps = Some(f),
                Some(prev) if (prev - f).abs() > 1e-9 => self.warnings.push(format!(
                    "plane {}: frame rate changes from {prev} to {f}; the track keeps {prev}",
                    d.plane
                )),
                _ => {}
            }
        }
        let rate_now = self.fps.unwrap_or(DEFAULT_FRAME_RATE);
        let time = match tc {
            Some(t) => {
                f64::from(t.hours) * 3600.0 + f64::from(t.minutes) * 60.0 + f64::from(t.seconds)
            }
            None => self.next_time,
        };
        let number = u32::try_from(self.next_frame).map_err(|_| d.err(ErrorKind::TooManyFrames))?;
        if mask & 1 != 0 {
            let m = d.face_record(&mut self.values);
            self.face
                .get_or_insert_with(|| TrackBuilder::new(TrackKind::Face, rate_now))
                .push(number, m, &self.values)
                .map_err(|_| d.err(ErrorKind::TooManyFrames))?;
        }
        if mask & 2 != 0 {
            let m = d.body_record(&mut self.values);
            self.body
                .get_or_insert_with(|| TrackBuilder::new(TrackKind::Body, rate_now))
                .push(number, m, &self.values)
                .map_err(|_| d.err(ErrorKind::TooManyFrames))?;
        }
        self.planes.push(PlaneInfo {
            index: d.plane,
            bit_offset: d.plane_start,
            bits: d.r.pos() - d.plane_start,
            is_intra,
            fba_object_mask: mask,
            frame_number: number,
            time_s: time,
            frame_rate: rate,
            time_code: tc,
            skip_frames: skip,
            fap_quant: (mask & 1 != 0).then_some(d.face.quant),
            bap_quant: (mask & 2 != 0).then_some(d.body.quant),
            coding_type: 0,
        });
        if self.planes.len() == RESERVE_AFTER {
            let (face_values, body_values) = (
                TrackKind::Face.values_for(&d.face_layout.mask),
                TrackKind::Body.values_for(&d.body_layout.mask),
            );
            let left = d.r.len_bits().saturating_sub(d.r.pos());
            for (track, values) in [(&mut self.face, face_values), (&mut self.body, body_values)] {
                if let Some(b) = track {
                    reserve(b, &self.planes, left, values);
                }
            }
        }
        // The current plane's skip count pushes back the next plane (§2.2, as the
        // reference-derived decoder does).
        self.next_frame = self.next_frame + skip + 1;
        self.next_time = time + (skip as f64 + 1.0) / rate_now;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Streams to feed: the demo (face and body), and the text samples encoded by our encoder.
    fn streams() -> Vec<(String, Vec<u8>)> {
        let mut out = vec![("demo.fba".to_string(), crate::demo::FBA.to_vec())];
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/samples");
        for name in ["xface_anger.fap", "hi.bap", "greta_cpp_bari21_1.fap"] {
            let text = std::fs::read(format!("{dir}/{name}")).unwrap();
            let anim = if name.ends_with(".fap") {
                crate::formats::fap::read_fap(&text[..], name)
            } else {
                crate::formats::bap::read_bap(&text[..], name)
            }
            .unwrap()
            .value;
            let report = super::super::encode(&anim, &Default::default()).unwrap();
            out.push((name.to_string(), report.bytes));
        }
        out
    }

    fn same(a: &Decoded, b: &Decoded, what: &str) {
        assert_eq!(a.planes, b.planes, "{what}: planes");
        assert!(a.animation == b.animation, "{what}: animation");
        assert_eq!(a.error, b.error, "{what}: error");
        assert_eq!(a.warnings, b.warnings, "{what}: warnings");
        assert_eq!(a.frame_rate, b.frame_rate, "{what}: frame rate");
    }

    #[test]
    fn a_stream_fed_as_it_arrives_decodes_as_the_whole_file() {
        for (name, bytes) in streams() {
            let whole = decode(&bytes, DecodeOptions::default());
            assert!(whole.error.is_none(), "{name}: {:?}", whole.error);
            for step in [1usize, 7, 64, 1000] {
                let mut s = StreamDecoder::new(DecodeOptions::default());
                let mut n = 0;
                while n < bytes.len() {
                    n = (n + step).min(bytes.len());
                    s.feed(&bytes[..n], false);
                    // Each plane comes out as soon as its bits (and the arithmetic decoder's
                    // look-ahead past them) have arrived.
                    let arrived = whole
                        .planes
                        .iter()
                        .filter(|p| p.bit_offset + p.bits + 64 <= 8 * n as u64)
                        .count();
                    assert!(
                        s.planes().len() >= arrived,
                        "{name}, step {step}, {n} bytes: {} planes out, {arrived} arrived",
                        s.planes().len()
                    );
                    assert!(s.planes().len() <= whole.planes.len());
                    // The frames so far are the file's first frames.
                    let k = s.planes().len();
                    assert_eq!(s.planes(), &whole.planes[..k], "{name}, step {step}");
                }
                s.feed(&bytes, true);
                assert!(s.is_done());
                same(
                    &s.finish(bytes.len()),
                    &whole,
                    &format!("{name}, step {step}"),
                );
            }
        }
    }

    #[test]
    fn a_broken_or_cut_stream_fed_as_it_arrives_stops_where_the_file_decoder_stops() {
        let (_, bytes) = streams().remove(1);
        let mut broken = bytes.clone();
        let at = broken.len() / 2;
        broken[at] ^= 0xA5;
        let cut = bytes[..bytes.len() * 2 / 3].to_vec();
        for (what, b) in [("broken", broken), ("cut", cut)] {
            let whole = decode(&b, DecodeOptions::default());
            let mut s = StreamDecoder::new(DecodeOptions::default());
            for n in (0..=b.len()).step_by(13) {
                s.feed(&b[..n], false);
            }
            s.feed(&b, true);
            same(&s.finish(b.len()), &whole, what);
        }
        // The snapshot of a stream being fed is the decoded frames so far.
        let mut s = StreamDecoder::new(DecodeOptions::default());
        s.feed(&bytes[..bytes.len() / 2], false);
        let snap = s.snapshot();
        let face = snap.face.expect("face frames so far");
        assert_eq!(face.len(), s.planes().len());
        let whole = decode(&bytes, DecodeOptions::default())
            .animation
            .face
            .unwrap();
        for i in [0, face.len() / 2, face.len() - 1] {
            assert_eq!(face.state_at(i).slots, whole.state_at(i).slots, "frame {i}");
        }
    }
}
