//! The FBA decoder (predictive mode): `fba_object` → planes → [`Animation`]
//! (`fba-bitstream.md` §1, §2, §3.4, §4, §5, §7).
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
    let mut d = Decoder {
        r: BitReader::new(data),
        aa: ArithDecoder::new(),
        opts,
        fap_groups: PartKind::Fap.groups(),
        bap_groups: PartKind::Bap.groups(),
        face: PartState::new(PartKind::Fap),
        high: HighLevelState::default(),
        body: PartState::new(PartKind::Bap),
        face_layout: Layout::default(),
        body_layout: Layout::default(),
        plane: 0,
        plane_start: 0,
    };
    let mut planes: Vec<PlaneInfo> = Vec::new();
    let mut face: Option<TrackBuilder> = None;
    let mut body: Option<TrackBuilder> = None;
    let mut fps: Option<f64> = None;
    let mut warnings = Vec::new();
    let mut values = Vec::with_capacity(300);
    let error = (|| -> Res<()> {
        // Find the fba_object start code (VOS / VO headers before it are skipped).
        loop {
            match d.r.find_start_code() {
                Some(bits::FBA_OBJECT_START_CODE | bits::FBA_OBJECT_START_CODE_OLD) => {
                    d.r.read_bits(32);
                    break;
                }
                Some(_) => {
                    d.r.read_bits(32);
                }
                None => return Err(d.err_at(0, ErrorKind::NoStartCode)),
            }
        }
        let mut next_frame: u64 = 0;
        let mut next_time = 0.0f64;
        loop {
            // End of the object: end of data, or a start code other than a plane start code
            // (a new fba_object start code continues the stream).
            if d.r.at_end() {
                warnings.push(format!(
                    "the stream ends after plane {} without an end code (00 00 01 B1); it may be \
                     truncated",
                    planes.len().saturating_sub(1)
                ));
                return Ok(());
            }
            if let Some(code) = d.r.nextbits_bytealigned_32()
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
                        continue;
                    }
                    bits::VISUAL_OBJECT_SEQUENCE_END_CODE => return Ok(()),
                    other => {
                        warnings.push(format!(
                            "the object ends after plane {} at start code {other:#010x}, not at \
                             the end code 0x000001b1; what follows is not read",
                            planes.len().saturating_sub(1)
                        ));
                        return Ok(());
                    }
                }
            }
            d.plane = planes.len();
            d.plane_start = d.r.pos();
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
            // A plane whose decoding read past the end of the data (even in an arithmetic
            // run's look-ahead) may have decoded the missing bits as zeros: it is not kept.
            // Complete streams end with stuffing and an end code, so this only hits truncation.
            if d.r.read_past_end() {
                return Err(d.err_at(d.r.len_bits(), ErrorKind::Truncated));
            }
            // The plane is complete: record it.
            if let Some(r) = rate.filter(|r| {
                let usable = r.fps() > 0.0;
                if !usable {
                    warnings.push(format!(
                        "plane {}: frame rate 0 sent (frame_rate and seconds both 0); ignored",
                        d.plane
                    ));
                }
                usable
            }) {
                let f = r.fps();
                match fps {
                    None => fps = Some(f),
                    Some(prev) if (prev - f).abs() > 1e-9 => warnings.push(format!(
                        "plane {}: frame rate changes from {prev} to {f}; the track keeps {prev}",
                        d.plane
                    )),
                    _ => {}
                }
            }
            let rate_now = fps.unwrap_or(DEFAULT_FRAME_RATE);
            let time = match tc {
                Some(t) => {
                    f64::from(t.hours) * 3600.0 + f64::from(t.minutes) * 60.0 + f64::from(t.seconds)
                }
                None => next_time,
            };
            let number = u32::try_from(next_frame).map_err(|_| d.err(ErrorKind::TooManyFrames))?;
            let track_fps = rate_now;
            if mask & 1 != 0 {
                let m = d.face_record(&mut values);
                face.get_or_insert_with(|| TrackBuilder::new(TrackKind::Face, track_fps))
                    .push(number, m, &values)
                    .map_err(|_| d.err(ErrorKind::TooManyFrames))?;
            }
            if mask & 2 != 0 {
                let m = d.body_record(&mut values);
                body.get_or_insert_with(|| TrackBuilder::new(TrackKind::Body, track_fps))
                    .push(number, m, &values)
                    .map_err(|_| d.err(ErrorKind::TooManyFrames))?;
            }
            planes.push(PlaneInfo {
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
            if planes.len() == RESERVE_AFTER {
                let (face_values, body_values) = (
                    TrackKind::Face.values_for(&d.face_layout.mask),
                    TrackKind::Body.values_for(&d.body_layout.mask),
                );
                let left = d.r.len_bits().saturating_sub(d.r.pos());
                for (track, values) in [(&mut face, face_values), (&mut body, body_values)] {
                    if let Some(b) = track {
                        reserve(b, &planes, left, values);
                    }
                }
            }
            // The current plane's skip count pushes back the next plane (§2.2, as the
            // reference-derived decoder does).
            next_frame = next_frame + skip + 1;
            next_time = time + (skip as f64 + 1.0) / rate_now;
        }
    })()
    .err();
    // A track's rate is the stream's (the first one sent), also for records made before it.
    let rate = fps.unwrap_or(DEFAULT_FRAME_RATE);
    let finish = |b: Option<TrackBuilder>| {
        b.map(|mut b| {
            b.set_fps(rate);
            b.finish()
        })
    };
    Decoded {
        animation: Animation {
            name: String::new(),
            face: finish(face),
            body: finish(body),
        },
        planes,
        frame_rate: fps,
        bytes: data.len(),
        error,
        warnings,
    }
}
