//! The FBA encoder (predictive mode): [`Animation`] → `.fba` (`docs/BITSTREAM.md` §2, §3.5,
//! §4, §5.2).
//!
//! Three passes. (1) Plan the planes: one per frame number that either track stores, skip
//! counts for the gaps. (2) Simulate the closed loop (quantisation only; the arithmetic coder
//! does not change values): a plane is intra when it is the first for a part, when the part's
//! mask changes, every `intra_period` planes, and whenever a P residual would fall outside the
//! largest P range; an I value that no range can hold is an error naming the parameter and the
//! frame. (3) Choose, per I-plane, the tightest range codes for its I values and for the P
//! residuals up to the part's next I-plane (min/max are always sent on I-planes), and write the
//! bits. The result is decoded again and compared before it is returned.

use super::arith::{ArithEncoder, Model};
use super::bits::{self, BitWriter};
use super::decode::{DecodeOptions, decode};
use super::part::{
    HighLevelState, I_MAX, I_MIN, P_MAX, P_MIN, PartKind, PartState, expression_ranges,
    expression_slots, viseme_ranges, viseme_slots,
};
use super::quant::{self, BapSteps, SymRange, code_for, dequant, max_level};
use crate::anim::{
    Animation, EXPRESSION_SLOTS, ParamMask, Track, TrackBuilder, TrackKind, VISEME_SLOTS,
};
use crate::anim::{FrameRate, GroupMask, TimeCode};
use crate::formats::epf::{EncoderParams, PlaneParams};

/// Encoder settings.
#[derive(Debug, Clone, Copy)]
pub struct EncodeOptions {
    /// `fap_quant` 0..=31 (0: no quantisation).
    pub fap_quant: u8,
    /// `bap_quant` 0..=31, an index into `bap_pred_scale` (0: no quantisation).
    pub bap_quant: u8,
    /// An I-plane at least every this many planes (0: only where needed).
    pub intra_period: u32,
    pub bap_steps: BapSteps,
    /// Decode the result and compare it with what the encoder reconstructed.
    pub verify: bool,
}

impl Default for EncodeOptions {
    fn default() -> Self {
        EncodeOptions {
            fap_quant: 1,
            bap_quant: 1,
            intra_period: 0,
            bap_steps: BapSteps::default(),
            verify: true,
        }
    }
}

/// Why an animation could not be encoded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EncodeError {
    #[error("the animation has no frames")]
    Empty,
    #[error(
        "{param}: value {value} at frame {frame} does not fit the largest I-frame range (±{limit}) at {quant_name} {quant}; use a larger {quant_name}"
    )]
    NotRepresentable {
        param: String,
        frame: u32,
        value: f64,
        limit: f64,
        quant_name: &'static str,
        quant: u8,
    },
    #[error(
        "face ({face} fps) and body ({body} fps) frame rates differ; an FBA stream has one rate"
    )]
    RatesDiffer { face: f64, body: f64 },
    #[error("frame rate {0} fps cannot be coded (frame_rate is 8 bits: at most 255 + 15/16)")]
    FrameRate(f64),
    #[error("{name} {value} is out of range 0..=31")]
    Quant { name: &'static str, value: u8 },
    #[error(
        "internal error: the encoded stream does not decode to the encoder's reconstruction: {0}"
    )]
    Verify(String),
    /// A plane of the encoder parameter file cannot be coded as it says.
    #[error("EPF plane {plane}: {message}")]
    Epf { plane: usize, message: String },
}

/// The encoded stream and facts about it.
#[derive(Debug, Clone)]
pub struct EncodeReport {
    pub bytes: Vec<u8>,
    pub planes: usize,
    pub i_planes: usize,
    pub frame_rate: FrameRate,
    pub warnings: Vec<String>,
}

/// The `frame_rate seconds frequency_offset` fields for a rate (§2.2): exact in sixteenths, or
/// an NTSC rate (×1000/1001); otherwise the nearest sixteenth, with a warning.
pub fn frame_rate_fields(fps: f64) -> Result<(FrameRate, Option<String>), EncodeError> {
    if fps.is_nan() || fps <= 0.0 || fps >= 256.0 {
        return Err(EncodeError::FrameRate(fps));
    }
    let fields = |base: f64, off: bool| {
        let sixteenths = (base * 16.0).round() as u32;
        FrameRate {
            rate: (sixteenths / 16).min(255) as u8,
            seconds: (sixteenths % 16) as u8,
            frequency_offset: off,
        }
    };
    let exact = fields(fps, false);
    if (exact.fps() - fps).abs() < 1e-9 * fps.max(1.0) {
        return Ok((exact, None));
    }
    let ntsc = fields(fps * 1001.0 / 1000.0, true);
    if ntsc.seconds == 0 && (ntsc.fps() - fps).abs() < 1e-3 {
        return Ok((ntsc, None));
    }
    Ok((
        exact,
        Some(format!(
            "frame rate {fps} fps is coded as {} fps (the nearest sixteenth)",
            exact.fps()
        )),
    ))
}

/// One part of one plane as the encoder sees it: mask and target values by parameter index
/// (FAP 1/2 in `high`).
#[derive(Clone)]
struct PartInput {
    mask: Vec<bool>,
    values: Vec<f64>,
    viseme: [f64; 3],
    viseme_def: bool,
    expression: [f64; 4],
    init_face: bool,
    expression_def: bool,
}

impl PartInput {
    fn empty(kind: PartKind) -> Self {
        PartInput {
            mask: vec![false; kind.params()],
            values: vec![0.0; kind.params()],
            viseme: [0.0; 3],
            viseme_def: false,
            expression: [0.0; 4],
            init_face: false,
            expression_def: false,
        }
    }

    fn from_record(kind: PartKind, f: crate::anim::FrameRef<'_>) -> Self {
        let tk = match kind {
            PartKind::Fap => TrackKind::Face,
            PartKind::Bap => TrackKind::Body,
        };
        let mut p = PartInput::empty(kind);
        let mut at = 0;
        for i in f.mask.iter() {
            let w = tk.slot_width(i);
            let v = &f.values[at..at + w];
            at += w;
            p.mask[i] = true;
            match (kind, i) {
                (PartKind::Fap, 0) => p.set_viseme(v),
                (PartKind::Fap, 1) => p.set_expression(v),
                _ => p.values[i] = f64::from(v[0]),
            }
        }
        p
    }

    /// FAP 1 from its [`VISEME_SLOTS`] slots in file order (`anim::Viseme::to_slots`), as
    /// given (not clamped: the planner clamps what it codes).
    fn set_viseme(&mut self, v: &[f32]) {
        debug_assert_eq!(v.len(), VISEME_SLOTS);
        self.viseme = [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])];
        self.viseme_def = v[3] != 0.0;
    }

    /// FAP 2 from its [`EXPRESSION_SLOTS`] slots in file order (`anim::Expression::to_slots`).
    fn set_expression(&mut self, v: &[f32]) {
        debug_assert_eq!(v.len(), EXPRESSION_SLOTS);
        self.expression = [
            f64::from(v[0]),
            f64::from(v[1]),
            f64::from(v[2]),
            f64::from(v[3]),
        ];
        self.init_face = v[4] != 0.0;
        self.expression_def = v[5] != 0.0;
    }
}

/// The planned coding of one part of one plane.
#[derive(Clone)]
struct PartPlan {
    input: PartInput,
    is_intra: bool,
    /// Levels (I) or residual levels (P) by parameter index.
    levels: Vec<i64>,
    viseme: [i64; 3],
    expression: [i64; 4],
    /// Reconstructed values after this plane (for verification).
    recon: Vec<i64>,
    viseme_recon: [i64; 3],
    expression_recon: [i64; 4],
    /// Range codes to send (I-planes).
    codes: Vec<[u8; 4]>,
    /// Which of the four tables the EPF fixed (the others are chosen by the encoder).
    codes_given: [bool; 4],
    quant: u8,
    gender: bool,
}

struct Plane {
    number: u32,
    skip: u32,
    is_intra: bool,
    /// Sent on I-planes.
    frame_rate: Option<FrameRate>,
    time_code: Option<TimeCode>,
    face: Option<PartPlan>,
    body: Option<PartPlan>,
}

impl PartPlan {
    /// The record a decoder reconstructs from this part: its mask and values in track order
    /// (high-level fields clamped as the decoder stores them).
    fn recon_record(&self, kind: PartKind, values: &mut Vec<f32>) -> ParamMask {
        let mut mask = ParamMask::EMPTY;
        values.clear();
        if kind == PartKind::Fap {
            let inp = &self.input;
            if inp.mask[0] {
                mask.set(0, true);
                values.extend(viseme_slots(&self.viseme_recon, inp.viseme_def));
            }
            if inp.mask[1] {
                mask.set(1, true);
                values.extend(expression_slots(
                    &self.expression_recon,
                    inp.init_face,
                    inp.expression_def,
                ));
            }
        }
        let first = kind.first_low_level();
        for i in first..kind.params() {
            if self.input.mask[i] {
                mask.set(i, true);
                values.push(self.recon[i] as f32);
            }
        }
        mask
    }
}

/// The closed-loop simulation of one part.
struct Sim {
    kind: PartKind,
    quant: u8,
    steps: BapSteps,
    /// Whether plans carry the reconstructed values (for the encoder's final check).
    keep_recon: bool,
    /// Dequantisation step per parameter for `quant` (and the quantiser they were made for).
    step_of: Vec<i64>,
    step_quant: Option<u8>,
    mask: Option<Vec<bool>>,
    prev: Vec<i64>,
    viseme: [i64; 3],
    expression: [i64; 4],
}

impl Sim {
    fn new(kind: PartKind, quant: u8, steps: BapSteps, keep_recon: bool) -> Self {
        Sim {
            kind,
            quant,
            steps,
            keep_recon,
            step_of: vec![0; kind.params()],
            step_quant: None,
            mask: None,
            prev: vec![0; kind.params()],
            viseme: [0; 3],
            expression: [0; 4],
        }
    }

    /// The steps of the current quantiser (recomputed only when it changes).
    fn refresh_steps(&mut self) {
        if self.step_quant != Some(self.quant) {
            for i in 0..self.kind.params() {
                self.step_of[i] = self.kind.step(i, self.quant, self.steps);
            }
            self.step_quant = Some(self.quant);
        }
    }

    fn needs_intra(&self, input: &PartInput) -> bool {
        self.mask.as_ref() != Some(&input.mask)
    }

    /// P residual levels, or `None` when one does not fit the largest P range.
    fn try_p(&mut self, input: &PartInput) -> Option<Vec<i64>> {
        self.refresh_steps();
        let limit = max_level(self.kind.divisor(self.quant));
        let mut levels = vec![0; self.kind.params()];
        for i in self.coded(input) {
            let step = self.step_of[i];
            let r = quant::quant(input.values[i] - self.prev[i] as f64, step);
            if r.abs() > limit {
                return None;
            }
            levels[i] = r;
        }
        Some(levels)
    }

    fn coded<'a>(&self, input: &'a PartInput) -> impl Iterator<Item = usize> + 'a {
        let first = self.kind.first_low_level();
        (first..self.kind.params()).filter(move |&i| input.mask[i])
    }

    fn i_levels(&mut self, input: &PartInput, frame: u32) -> Result<Vec<i64>, EncodeError> {
        self.refresh_steps();
        let limit = max_level(self.kind.divisor(self.quant));
        let mut levels = vec![0; self.kind.params()];
        for i in self.coded(input) {
            let step = self.step_of[i];
            let l = quant::quant(input.values[i], step);
            if l.abs() > limit {
                return Err(EncodeError::NotRepresentable {
                    param: self.kind.param_name(i),
                    frame,
                    value: input.values[i],
                    limit: dequant(limit, step) as f64,
                    quant_name: match self.kind {
                        PartKind::Fap => "fap_quant",
                        PartKind::Bap => "bap_quant",
                    },
                    quant: self.quant,
                });
            }
            levels[i] = l;
        }
        Ok(levels)
    }

    /// Plans the part of one plane; `force_intra` when the plane is intra for another reason.
    /// `p_levels` are this part's P residual levels when the caller already computed them
    /// for this plane (and the plane is not intra).
    fn plan(
        &mut self,
        input: PartInput,
        force_intra: bool,
        frame: u32,
        p_levels: Option<Vec<i64>>,
    ) -> Result<PartPlan, EncodeError> {
        let mut is_intra = force_intra || self.needs_intra(&input);
        let mut levels = None;
        if !is_intra {
            levels = p_levels.or_else(|| self.try_p(&input));
            is_intra = levels.is_none();
        }
        let levels = match levels {
            Some(l) => l,
            None => self.i_levels(&input, frame)?,
        };
        self.refresh_steps();
        for i in self.coded(&input) {
            let step = self.step_of[i];
            let d = dequant(levels[i], step);
            self.prev[i] = if is_intra { d } else { self.prev[i] + d };
        }
        // FAPs 1 and 2: selects unquantised, blend/intensities with step fap_quant.
        let q = i64::from(self.quant);
        let mut viseme = [0; 3];
        let mut expression = [0; 4];
        if self.kind == PartKind::Fap {
            let b = quant::high_level_bound(self.quant);
            let code = |target: f64, prev: &mut i64, step: i64, bound: i64| {
                let l = if is_intra {
                    quant::quant(target, step).clamp(0, bound)
                } else {
                    quant::quant(target - *prev as f64, step).clamp(-bound, bound)
                };
                let d = dequant(l, step);
                *prev = if is_intra { d } else { *prev + d };
                l
            };
            if input.mask[0] {
                for (k, (level, prev)) in viseme.iter_mut().zip(&mut self.viseme).enumerate() {
                    let (step, bound) = if k == 2 { (q, b) } else { (0, 14) };
                    *level = code(input.viseme[k], prev, step, bound);
                }
            }
            if input.mask[1] {
                for (k, (level, prev)) in
                    expression.iter_mut().zip(&mut self.expression).enumerate()
                {
                    let (step, bound) = if k % 2 == 1 { (q, b) } else { (0, 6) };
                    *level = code(input.expression[k], prev, step, bound);
                }
            }
        }
        if is_intra {
            self.mask = Some(input.mask.clone());
        }
        Ok(PartPlan {
            input,
            is_intra,
            levels,
            viseme,
            expression,
            recon: if self.keep_recon {
                self.prev.clone()
            } else {
                Vec::new()
            },
            viseme_recon: self.viseme,
            expression_recon: self.expression,
            codes: Vec::new(),
            codes_given: [false; 4],
            quant: self.quant,
            gender: false,
        })
    }
}

/// Chooses the range codes of each I-plane of a part, streaming: the tightest for its I
/// levels and for the P residuals up to the part's next I-plane. Codes an EPF gave are kept.
struct CodeChooser {
    kind: PartKind,
    open: Option<Segment>,
    p_hi: Vec<i64>,
    p_lo: Vec<i64>,
    /// Finished codes by plane index.
    done: std::collections::HashMap<usize, Vec<[u8; 4]>>,
}

/// The segment from a part's I-plane to its next one.
struct Segment {
    /// Index of the I-plane.
    plane: usize,
    divisor: i64,
    /// Tables the EPF gave (kept as given).
    given: [bool; 4],
    codes: Vec<[u8; 4]>,
}

impl CodeChooser {
    fn new(kind: PartKind) -> Self {
        CodeChooser {
            kind,
            open: None,
            p_hi: vec![0; kind.params()],
            p_lo: vec![0; kind.params()],
            done: Default::default(),
        }
    }

    fn close(&mut self) {
        if let Some(mut seg) = self.open.take() {
            for (i, c) in seg.codes.iter_mut().enumerate() {
                if !seg.given[P_MAX] {
                    c[P_MAX] =
                        code_for(self.p_hi[i], seg.divisor).expect("checked by the simulation");
                }
                if !seg.given[P_MIN] {
                    c[P_MIN] =
                        code_for(self.p_lo[i], seg.divisor).expect("checked by the simulation");
                }
            }
            self.done.insert(seg.plane, seg.codes);
        }
        self.p_hi.iter_mut().for_each(|v| *v = 0);
        self.p_lo.iter_mut().for_each(|v| *v = 0);
    }

    fn add(&mut self, k: usize, part: &PartPlan) {
        if part.is_intra {
            self.close();
            let d = self.kind.divisor(part.quant);
            let mut codes = if part.codes.is_empty() {
                vec![[0; 4]; self.kind.params()]
            } else {
                part.codes.clone()
            };
            for (i, c) in codes.iter_mut().enumerate() {
                let l = part.levels[i];
                if !part.codes_given[I_MAX] {
                    c[I_MAX] = code_for(l.max(0), d).expect("checked by the simulation");
                }
                if !part.codes_given[I_MIN] {
                    c[I_MIN] = code_for((-l).max(0), d).expect("checked by the simulation");
                }
            }
            self.open = Some(Segment {
                plane: k,
                divisor: d,
                given: part.codes_given,
                codes,
            });
        } else {
            for (i, &l) in part.levels.iter().enumerate() {
                self.p_hi[i] = self.p_hi[i].max(l);
                self.p_lo[i] = self.p_lo[i].max(-l);
            }
        }
    }
}

struct Writer {
    /// The bits of each plane written so far.
    planes: Vec<BitWriter>,
    /// The plane being written.
    w: BitWriter,
    aa: ArithEncoder,
    fap_groups: Vec<Vec<usize>>,
    bap_groups: Vec<Vec<usize>>,
    face: PartState,
    high: HighLevelState,
    body: PartState,
}

impl Writer {
    fn new() -> Self {
        Writer {
            planes: Vec::new(),
            w: BitWriter::new(),
            aa: ArithEncoder::new(),
            fap_groups: PartKind::Fap.groups(),
            bap_groups: PartKind::Bap.groups(),
            face: PartState::new(PartKind::Fap),
            high: HighLevelState::default(),
            body: PartState::new(PartKind::Bap),
        }
    }

    /// Writes one plane, header, temporal header, then the parts, as a bit string of its own.
    fn plane(&mut self, p: &Plane) {
        self.write_plane(p);
        self.planes.push(std::mem::take(&mut self.w));
    }

    fn write_plane(&mut self, p: &Plane) {
        let w = &mut self.w;
        w.put_bit(u32::from(p.is_intra));
        let mask = u32::from(p.face.is_some()) | (u32::from(p.body.is_some()) << 1);
        w.put_bits(mask, 2);
        if p.is_intra {
            match p.frame_rate {
                Some(rate) => {
                    w.put_bit(1);
                    w.put_bits(u32::from(rate.rate), 8);
                    w.put_bits(u32::from(rate.seconds), 4);
                    w.put_bit(u32::from(rate.frequency_offset));
                }
                None => w.put_bit(0),
            }
            match p.time_code {
                Some(t) => {
                    w.put_bit(1);
                    w.put_bits(u32::from(t.hours), 5);
                    w.put_bits(u32::from(t.minutes), 6);
                    w.put_bit(1);
                    w.put_bits(u32::from(t.seconds), 6);
                }
                None => w.put_bit(0),
            }
        }
        if p.skip > 0 {
            w.put_bit(1);
            let mut n = p.skip;
            while n >= 15 {
                w.put_bits(15, 4);
                n -= 15;
            }
            w.put_bits(n, 4);
        } else {
            w.put_bit(0);
        }
        if let Some(f) = &p.face {
            self.face_part(f);
        }
        if let Some(b) = &p.body {
            self.body_part(b);
        }
    }

    /// The stream: the object start code, the planes, stuffing and the end code. The planes
    /// are bit-packed one after another; where the bits at the byte boundary after a plane
    /// would read as a start-code prefix (fixed-length fields after a run that ends in zeros
    /// can form `00 00 01`), the next plane is preceded by stuffing and a plane start code
    /// (`0x1BB`, §2.2), so that a decoder never stops or resynchronises there.
    fn finish(self) -> Vec<u8> {
        let mut out = BitWriter::new();
        out.put_bits(bits::FBA_OBJECT_START_CODE, 32);
        for (k, plane) in self.planes.iter().enumerate() {
            if k > 0
                && out.start_code_follows(&self.planes[k..], bits::VISUAL_OBJECT_SEQUENCE_END_CODE)
            {
                out.next_start_code();
                out.put_bits(bits::FBA_OBJECT_PLANE_START_CODE, 32);
            }
            out.append(plane);
        }
        out.next_start_code();
        out.put_bits(bits::VISUAL_OBJECT_SEQUENCE_END_CODE, 32);
        out.into_bytes()
    }

    fn part_header(&mut self, kind: PartKind, plan: &PartPlan) {
        let quant = plan.quant;
        let groups = match kind {
            PartKind::Fap => &self.fap_groups,
            PartKind::Bap => &self.bap_groups,
        };
        let w = &mut self.w;
        w.put_bits(u32::from(quant), 5);
        let mut types = Vec::with_capacity(groups.len());
        for g in groups {
            let on = g.iter().filter(|&&i| plan.input.mask[i]).count();
            let t: u8 = if on == 0 {
                0
            } else if on == g.len() {
                3
            } else {
                1
            };
            w.put_bit(1); // marker
            w.put_bits(u32::from(t), 2);
            if t == 1 {
                for &i in g {
                    w.put_bit(u32::from(plan.input.mask[i]));
                }
            }
            types.push(t);
        }
        w.put_bit(u32::from(plan.gender)); // fba_suggested_gender
        w.put_bit(0); // fba_object_coding_type: predictive
        w.put_bits(0b1111, 4); // new I max, I min, P max, P min: always sent
        for table in [I_MAX, I_MIN, P_MAX, P_MIN] {
            for g in &groups[kind.first_coded_group()..] {
                for (j, &i) in g.iter().enumerate() {
                    if j & 3 == 0 {
                        w.put_bit(1);
                    }
                    if plan.input.mask[i] {
                        w.put_bits(u32::from(plan.codes[i][table]), 5);
                    }
                }
            }
        }
        let state = match kind {
            PartKind::Fap => &mut self.face,
            PartKind::Bap => &mut self.body,
        };
        state.quant = quant;
        state.mask = plan.input.mask.clone();
        state.mask_types = types;
        for (i, c) in plan.codes.iter().enumerate() {
            if plan.input.mask[i] {
                state.codes[i] = *c;
            }
        }
        let groups = match kind {
            PartKind::Fap => &self.fap_groups,
            PartKind::Bap => &self.bap_groups,
        };
        state.reset_models(groups, BapSteps::default());
        state.initialised = true;
    }

    fn part_values(&mut self, kind: PartKind, plan: &PartPlan) {
        let state = match kind {
            PartKind::Fap => &mut self.face,
            PartKind::Bap => &mut self.body,
        };
        for c in &mut state.coded {
            let l = plan.levels[c.index];
            if plan.is_intra {
                let r = c.i_range;
                self.aa
                    .encode_uniform(&mut self.w, r.size(), (l - r.min) as usize);
            } else {
                let r = c.p_range;
                self.aa
                    .encode(&mut self.w, &mut c.model, (l - r.min) as usize, true);
            }
        }
        self.aa.flush(&mut self.w);
    }

    fn run(
        &mut self,
        ranges: &[(SymRange, SymRange)],
        levels: &[i64],
        models: Option<&mut [Model]>,
        intra: bool,
    ) {
        match models {
            Some(ms) if !intra => {
                for ((l, (_, p)), m) in levels.iter().zip(ranges).zip(ms.iter_mut()) {
                    self.aa.encode(&mut self.w, m, (l - p.min) as usize, true);
                }
            }
            _ => {
                for (l, (i, _)) in levels.iter().zip(ranges) {
                    let mut m = Model::new(i.size());
                    self.aa
                        .encode(&mut self.w, &mut m, (l - i.min) as usize, false);
                }
            }
        }
        self.aa.flush(&mut self.w);
    }

    fn face_part(&mut self, plan: &PartPlan) {
        let quant = plan.quant;
        if plan.is_intra {
            self.part_header(PartKind::Fap, plan);
            self.high
                .reset_models(quant, plan.input.mask[0], plan.input.mask[1]);
        }
        if plan.input.mask[0] {
            let ranges = viseme_ranges(quant);
            let mut models = self.high.viseme_p.take();
            self.run(
                &ranges,
                &plan.viseme,
                models.as_mut().map(|m| &mut m[..]),
                plan.is_intra,
            );
            self.high.viseme_p = models;
            self.w.put_bit(u32::from(plan.input.viseme_def));
        }
        if plan.input.mask[1] {
            let ranges = expression_ranges(quant);
            let mut models = self.high.expression_p.take();
            self.run(
                &ranges,
                &plan.expression,
                models.as_mut().map(|m| &mut m[..]),
                plan.is_intra,
            );
            self.high.expression_p = models;
            self.w.put_bit(u32::from(plan.input.init_face));
            self.w.put_bit(u32::from(plan.input.expression_def));
        }
        self.part_values(PartKind::Fap, plan);
    }

    fn body_part(&mut self, plan: &PartPlan) {
        if plan.is_intra {
            self.part_header(PartKind::Bap, plan);
        }
        self.part_values(PartKind::Bap, plan);
    }
}

/// The stream's frame rate: the tracks', which must agree.
fn stream_fps(anim: &Animation) -> Result<f64, EncodeError> {
    let face_t = anim.face.as_ref().filter(|t| !t.is_empty());
    let body_t = anim.body.as_ref().filter(|t| !t.is_empty());
    match (face_t, body_t) {
        (None, None) => Err(EncodeError::Empty),
        (Some(f), Some(b)) if f.fps() != b.fps() => Err(EncodeError::RatesDiffer {
            face: f.fps(),
            body: b.fps(),
        }),
        (Some(f), _) => Ok(f.fps()),
        (None, Some(b)) => Ok(b.fps()),
    }
}

/// Plans the planes of an animation one at a time and hands each to `f`. With `forced`, the
/// plane types are taken from an earlier run instead of decided again (the second pass).
fn for_each_plane_auto(
    anim: &Animation,
    opts: &EncodeOptions,
    rate: FrameRate,
    forced: Option<&[bool]>,
    keep_recon: bool,
    f: &mut dyn FnMut(Plane) -> Result<(), EncodeError>,
) -> Result<(), EncodeError> {
    let face_t = anim.face.as_ref().filter(|t| !t.is_empty());
    let body_t = anim.body.as_ref().filter(|t| !t.is_empty());
    // Planes at every frame number either track stores (and at 0, so that a late first frame
    // keeps its time): a merge of the two tracks' frame numbers.
    let next_number = |fi: usize, bi: usize| {
        let a = face_t.and_then(|t| (fi < t.len()).then(|| t.frame(fi).number));
        let b = body_t.and_then(|t| (bi < t.len()).then(|| t.frame(bi).number));
        match (a, b) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    };
    let (mut fi, mut bi) = (0usize, 0usize);
    let mut face_sim = Sim::new(PartKind::Fap, opts.fap_quant, opts.bap_steps, keep_recon);
    let mut body_sim = Sim::new(PartKind::Bap, opts.bap_quant, opts.bap_steps, keep_recon);
    let mut since_intra = 0u32;
    let mut k = 0usize;
    let mut n = 0u32;
    loop {
        let take = |t: Option<&Track>, idx: &mut usize, kind: PartKind| {
            let t = t?;
            if *idx < t.len() && t.frame(*idx).number == n {
                *idx += 1;
                Some(PartInput::from_record(kind, t.frame(*idx - 1)))
            } else if n == 0 {
                Some(PartInput::empty(kind))
            } else {
                None
            }
        };
        let face_in = take(face_t, &mut fi, PartKind::Fap);
        let body_in = take(body_t, &mut bi, PartKind::Bap);
        let (intra, face_p, body_p) = match forced {
            Some(types) => (types[k], None, None),
            None => {
                let periodic = opts.intra_period > 0 && since_intra + 1 >= opts.intra_period;
                plane_type(
                    k == 0 || periodic,
                    [&mut face_sim, &mut body_sim],
                    [&face_in, &body_in],
                )
            }
        };
        let face = face_in
            .map(|i| face_sim.plan(i, intra, n, face_p))
            .transpose()?;
        let body = body_in
            .map(|i| body_sim.plan(i, intra, n, body_p))
            .transpose()?;
        since_intra = if intra { 0 } else { since_intra + 1 };
        let next = next_number(fi, bi);
        let skip = next.map_or(0, |m| m - n - 1);
        f(Plane {
            number: n,
            skip,
            is_intra: intra,
            frame_rate: Some(rate),
            time_code: None,
            face,
            body,
        })?;
        k += 1;
        match next {
            Some(m) => n = m,
            None => return Ok(()),
        }
    }
}

/// The plane is intra if either part needs it (or the period says so: `intra`); a P-plane comes
/// with the P levels of its face and body parts.
fn plane_type(
    mut intra: bool,
    [face_sim, body_sim]: [&mut Sim; 2],
    [face_in, body_in]: [&Option<PartInput>; 2],
) -> (bool, Option<Vec<i64>>, Option<Vec<i64>>) {
    let mut p_levels = |sim: &mut Sim, input: &Option<PartInput>| {
        let inp = input.as_ref()?;
        if intra || sim.needs_intra(inp) {
            intra = true;
            return None;
        }
        let levels = sim.try_p(inp);
        intra |= levels.is_none();
        levels
    };
    let face_p = p_levels(face_sim, face_in);
    let body_p = p_levels(body_sim, body_in);
    if intra {
        (true, None, None)
    } else {
        (false, face_p, body_p)
    }
}

/// Range tables of an EPF plane for one part (`FIX FIN FPX FPN` / `BIX BIN BPX BPN`), as codes
/// per parameter index.
fn epf_codes(kind: PartKind, lists: [&Option<Vec<i32>>; 4]) -> ([bool; 4], Vec<[u8; 4]>) {
    let n = kind.params();
    let first = kind.first_low_level();
    let mut given = [false; 4];
    let mut codes = vec![[0u8; 4]; n];
    for (t, list) in lists.iter().enumerate() {
        if let Some(v) = list {
            given[t] = true;
            for (j, &limit) in v.iter().enumerate() {
                if let Some(c) = codes.get_mut(first + j) {
                    c[t] = quant::code_from_epf(limit);
                }
            }
        }
    }
    (given, codes)
}

/// The mask an EPF `FMT`/`BMT` line sets.
fn epf_mask(kind: PartKind, groups: &[GroupMask]) -> Vec<bool> {
    let mut mask = vec![false; kind.params()];
    for (members, g) in kind.groups().iter().zip(groups) {
        for (j, &i) in members.iter().enumerate() {
            mask[i] = match g.mask_type {
                0 => false,
                3 => true,
                _ => g.mask.get(j).copied().unwrap_or(false),
            };
        }
    }
    mask
}

/// Per-part EPF state across planes.
struct EpfPart {
    kind: PartKind,
    sim: Sim,
    mask: Option<Vec<bool>>,
    /// Codes in effect (given ones persist across planes until the next I-plane gives others).
    codes: Vec<[u8; 4]>,
    /// Which tables the last I-plane gave.
    given: [bool; 4],
}

impl EpfPart {
    /// A part before the first plane: the default range codes, no mask yet.
    fn new(kind: PartKind, quant: u8, bap_steps: BapSteps, keep_recon: bool) -> EpfPart {
        EpfPart {
            kind,
            sim: Sim::new(kind, quant, bap_steps, keep_recon),
            mask: None,
            codes: (0..kind.params()).map(|i| kind.default_codes(i)).collect(),
            given: [false; 4],
        }
    }

    /// `FAP` or `BAP`, and the extension of the file that carries them.
    fn names(&self) -> (&'static str, &'static str) {
        match self.kind {
            PartKind::Fap => ("FAP", ".fap"),
            PartKind::Bap => ("BAP", ".bap"),
        }
    }

    /// Takes an I-plane's quantiser, mask (its `FMT`/`BMT`, else `record_mask`, the file's) and
    /// range tables; returns which tables it gave.
    fn take_intra(&mut self, p: &PlaneParams, record_mask: Vec<bool>) -> [bool; 4] {
        let (quant_tag, mask_types, lists) = match self.kind {
            PartKind::Fap => (
                p.fap_quant,
                &p.fap_mask_types,
                [&p.fap_i_max, &p.fap_i_min, &p.fap_p_max, &p.fap_p_min],
            ),
            PartKind::Bap => (
                p.bap_quant,
                &p.bap_mask_types,
                [&p.bap_i_max, &p.bap_i_min, &p.bap_p_max, &p.bap_p_min],
            ),
        };
        if let Some(q) = quant_tag {
            self.sim.quant = q;
        }
        self.mask = Some(match mask_types {
            Some(g) => epf_mask(self.kind, g),
            None => record_mask,
        });
        let (g, codes) = epf_codes(self.kind, lists);
        for (t, &on) in g.iter().enumerate() {
            if on {
                for (c, new) in self.codes.iter_mut().zip(&codes) {
                    c[t] = new[t];
                }
            }
        }
        self.given = g;
        g
    }

    /// Plans this part of EPF plane `k`, at frame number `number`: the `FFR`/`BFR` frame of its
    /// track, with the plane's settings, checked against the ranges the EPF fixed.
    fn plan(
        &mut self,
        anim: &Animation,
        p: &PlaneParams,
        k: usize,
        number: u64,
    ) -> Result<PartPlan, EncodeError> {
        let err = |message: String| EncodeError::Epf { plane: k, message };
        let (what, file) = self.names();
        let (track, frame, tag) = match self.kind {
            PartKind::Fap => (anim.face.as_ref(), p.face_frame, "FFR"),
            PartKind::Bap => (anim.body.as_ref(), p.body_frame, "BFR"),
        };
        let Some(track) = track else {
            return Err(err(format!(
                "FBM {} asks for {what}s but no {file} file was given",
                p.fba_mask
            )));
        };
        let Some(frame) = frame else {
            return Err(err(format!(
                "FBM {} needs {tag} (the frame to take)",
                p.fba_mask
            )));
        };
        let (mut input, record_mask) = frame_input(track, self.kind, frame);
        let given = if p.is_intra {
            self.take_intra(p, record_mask)
        } else {
            [false; 4]
        };
        let Some(mask) = self.mask.clone() else {
            return Err(err(format!(
                "a P-plane (ISI 0) carries {what}s before any I-plane did"
            )));
        };
        input.mask = mask;
        let frame_no =
            u32::try_from(number).map_err(|_| err("frame numbers beyond 2^32".into()))?;
        if !p.is_intra && self.sim.needs_intra(&input) {
            return Err(err("the mask changed in a P-plane".into()));
        }
        if !p.is_intra && self.sim.try_p(&input).is_none() {
            return Err(err("AR coding out of range: a P residual exceeds every P range; make the plane an I-plane (ISI 1)".into()));
        }
        let mut plan = self.sim.plan(input, p.is_intra, frame_no, None)?;
        plan.gender = p.gender.unwrap_or(false);
        if plan.is_intra {
            plan.codes = self.codes.clone();
            plan.codes_given = given;
        }
        // Levels must fit the ranges the EPF fixed (the current I-plane's, or for P-planes
        // the last I-plane's).
        let check = if p.is_intra {
            given
        } else {
            [false, false, self.given[P_MAX], self.given[P_MIN]]
        };
        check_epf_ranges(&plan, &self.codes, check, self.kind, k)?;
        Ok(plan)
    }
}

/// Plans the planes an encoder parameter file describes (overview Annex C;
/// `docs/BITSTREAM.md` §8.3): its `FFR`/`BFR` frames, `ISI`, masks (which override the files'),
/// quantisers, ranges, rates, time codes and skips. Ranges it does not give are chosen as in the
/// automatic mode; a value that does not fit a range it gives is an error naming the plane.
fn for_each_plane_epf(
    anim: &Animation,
    epf: &EncoderParams,
    opts: &EncodeOptions,
    keep_recon: bool,
    f: &mut dyn FnMut(Plane) -> Result<(), EncodeError>,
) -> Result<(), EncodeError> {
    let mut parts = [
        EpfPart::new(PartKind::Fap, opts.fap_quant, opts.bap_steps, keep_recon),
        EpfPart::new(PartKind::Bap, opts.bap_quant, opts.bap_steps, keep_recon),
    ];
    let mut number: u64 = 0;
    for (k, p) in epf.planes.iter().enumerate() {
        let plane = epf_plane(anim, p, k, number, &mut parts)?;
        let skip = plane.skip;
        f(plane)?;
        number += u64::from(skip) + 1;
    }
    if epf.planes.is_empty() {
        return Err(EncodeError::Empty);
    }
    Ok(())
}

/// Plans plane `k` of an EPF, at frame number `number`: the parts its `FBM` names, and its
/// skip, rate and time code (the face's when it carries FAPs, else the body's).
fn epf_plane(
    anim: &Animation,
    p: &PlaneParams,
    k: usize,
    number: u64,
    parts: &mut [EpfPart; 2],
) -> Result<Plane, EncodeError> {
    let err = |message: String| EncodeError::Epf { plane: k, message };
    if p.coding_type == Some(1) {
        return Err(err(
            "CDM 1: DCT-coded FBA (segment mode) is not supported".into()
        ));
    }
    if p.fba_mask == 0 {
        return Err(err("FBM 0 carries neither FAPs nor BAPs".into()));
    }
    let mut plane_parts: [Option<PartPlan>; 2] = [None, None];
    for (slot, part) in parts.iter_mut().enumerate() {
        let bit = 1u8 << slot;
        if p.fba_mask & bit == 0 {
            continue;
        }
        plane_parts[slot] = Some(part.plan(anim, p, k, number)?);
    }
    let [face, body] = plane_parts;
    let skip = if p.fba_mask & 1 != 0 {
        p.face_skip_frames
    } else {
        p.body_skip_frames
    }
    .unwrap_or(0);
    let (rate, tc) = if p.fba_mask & 1 != 0 {
        (p.face_frame_rate, p.face_time_code)
    } else {
        (p.body_frame_rate, p.body_time_code)
    };
    Ok(Plane {
        number: number as u32,
        skip,
        is_intra: p.is_intra,
        frame_rate: if p.is_intra { rate } else { None },
        time_code: if p.is_intra { tc } else { None },
        face,
        body,
    })
}

/// Checks the levels of a planned part against the range tables an EPF gave (`check`): on an
/// I-plane its own I tables, on a P-plane the P tables of the last I-plane.
fn check_epf_ranges(
    plan: &PartPlan,
    codes: &[[u8; 4]],
    check: [bool; 4],
    kind: PartKind,
    plane: usize,
) -> Result<(), EncodeError> {
    let d = kind.divisor(plan.quant);
    let first = kind.first_low_level();
    for i in (first..kind.params()).filter(|&i| plan.input.mask[i]) {
        let l = plan.levels[i];
        let c = codes[i];
        let (lo, hi, tags) = if plan.is_intra {
            (I_MIN, I_MAX, ["FIN/BIN", "FIX/BIX"])
        } else {
            (P_MIN, P_MAX, ["FPN/BPN", "FPX/BPX"])
        };
        if !check[lo] && !check[hi] {
            continue;
        }
        let r = SymRange::from_codes(c[lo], c[hi], d);
        if (check[lo] && l < r.min) || (check[hi] && l > r.max) {
            return Err(EncodeError::Epf {
                plane,
                message: format!(
                    "AR coding out of range: {} needs level {l}, outside {}..={} that {} give; \
                     widen them",
                    kind.param_name(i),
                    r.min,
                    r.max,
                    if l < r.min { tags[0] } else { tags[1] }
                ),
            });
        }
    }
    Ok(())
}

/// The values in effect at frame number `frame` of a track, and the mask of the record there
/// (empty when the file has no record at that frame).
fn frame_input(track: &Track, kind: PartKind, frame: u32) -> (PartInput, Vec<bool>) {
    let state = track.state_at_number(u64::from(frame));
    let tk = track.kind();
    let mut input = PartInput::empty(kind);
    let first = kind.first_low_level();
    for i in first..kind.params() {
        input.values[i] = f64::from(state.slots[tk.slot_start(i)]);
    }
    if kind == PartKind::Fap {
        // FAPs 1 and 2 take the face track's first slots (`TrackKind::slot_start`).
        input.set_viseme(&state.slots[tk.slot_start(0)..tk.slot_start(1)]);
        input.set_expression(&state.slots[tk.slot_start(1)..tk.slot_start(2)]);
    }
    let record_mask = match track.record_at_number(u64::from(frame)) {
        Some(r) if track.frame(r).number == frame => {
            let m = track.frame(r).mask;
            (0..kind.params()).map(|i| m.get(i)).collect()
        }
        _ => vec![false; kind.params()],
    };
    (input, record_mask)
}

/// Encodes an animation as an FBA elementary stream, planning the planes itself.
pub fn encode(anim: &Animation, opts: &EncodeOptions) -> Result<EncodeReport, EncodeError> {
    encode_planned(anim, None, opts)
}

/// Encodes an animation as the planes of an encoder parameter file describe.
pub fn encode_with_epf(
    anim: &Animation,
    epf: &EncoderParams,
    opts: &EncodeOptions,
) -> Result<EncodeReport, EncodeError> {
    encode_planned(anim, Some(epf), opts)
}

/// Encodes an animation, its planes planned from `epf` when given, else automatically.
fn encode_planned(
    anim: &Animation,
    epf: Option<&EncoderParams>,
    opts: &EncodeOptions,
) -> Result<EncodeReport, EncodeError> {
    for (name, value) in [("fap_quant", opts.fap_quant), ("bap_quant", opts.bap_quant)] {
        if value > 31 {
            return Err(EncodeError::Quant { name, value });
        }
    }
    let mut warnings = Vec::new();
    let auto_rate = match epf {
        None => {
            let (rate, w) = frame_rate_fields(stream_fps(anim)?)?;
            warnings.extend(w);
            Some(rate)
        }
        Some(_) => None,
    };
    let planner = Planner {
        anim,
        epf,
        opts,
        auto_rate,
    };
    let mut first = decide_planes(&planner)?;
    let (bytes, recon) = write_planes(&planner, &mut first)?;
    let report = EncodeReport {
        bytes,
        planes: first.types.len(),
        i_planes: first.types.iter().filter(|&&t| t).count(),
        frame_rate: first.rate.unwrap_or(FrameRate {
            rate: 30,
            seconds: 0,
            frequency_offset: false,
        }),
        warnings,
    };
    if let Some((face, body)) = recon {
        verify(&report.bytes, face.finish(), body.finish(), opts)?;
    }
    Ok(report)
}

/// Where the planes come from: an EPF, or the automatic planning at the stream's frame rate.
struct Planner<'a> {
    anim: &'a Animation,
    epf: Option<&'a EncoderParams>,
    opts: &'a EncodeOptions,
    /// The frame rate of the automatic planning (`None` with an EPF).
    auto_rate: Option<FrameRate>,
}

impl Planner<'_> {
    /// Plans the planes and hands each to `f`; `forced`, in the writing pass, gives the plane
    /// types of the first.
    fn run(
        &self,
        forced: Option<&[bool]>,
        f: &mut dyn FnMut(Plane) -> Result<(), EncodeError>,
    ) -> Result<(), EncodeError> {
        // The reconstruction is kept only in the writing pass (`forced` is given there), and
        // only for the check.
        let keep_recon = forced.is_some() && self.opts.verify;
        match (self.epf, self.auto_rate) {
            (Some(e), _) => for_each_plane_epf(self.anim, e, self.opts, keep_recon, f),
            (None, Some(rate)) => {
                for_each_plane_auto(self.anim, self.opts, rate, forced, keep_recon, f)
            }
            (None, None) => unreachable!("a rate without an EPF"),
        }
    }
}

/// What the first pass decides: each plane's type, the stream's frame rate and the range codes
/// of every I-plane.
struct FirstPass {
    types: Vec<bool>,
    rate: Option<FrameRate>,
    face_codes: CodeChooser,
    body_codes: CodeChooser,
}

/// Pass 1: decide the plane types and choose the range codes.
fn decide_planes(planner: &Planner<'_>) -> Result<FirstPass, EncodeError> {
    let mut types = Vec::new();
    let mut rate = planner.auto_rate;
    let mut face_codes = CodeChooser::new(PartKind::Fap);
    let mut body_codes = CodeChooser::new(PartKind::Bap);
    planner.run(None, &mut |p: Plane| {
        let k = types.len();
        types.push(p.is_intra);
        rate = rate.or(p.frame_rate);
        if let Some(part) = &p.face {
            face_codes.add(k, part);
        }
        if let Some(part) = &p.body {
            body_codes.add(k, part);
        }
        Ok(())
    })?;
    face_codes.close();
    body_codes.close();
    Ok(FirstPass {
        types,
        rate,
        face_codes,
        body_codes,
    })
}

/// What a decoder must reconstruct of the face and the body, for the check.
type Recon = (TrackBuilder, TrackBuilder);

/// Pass 2: the same planes again (the simulation is deterministic), written as they come,
/// with what a decoder must reconstruct kept for the check (when `verify` asks for it).
fn write_planes(
    planner: &Planner<'_>,
    first: &mut FirstPass,
) -> Result<(Vec<u8>, Option<Recon>), EncodeError> {
    let mut wr = Writer::new();
    let mut recon = planner.opts.verify.then(|| {
        (
            TrackBuilder::new(TrackKind::Face, 0.0),
            TrackBuilder::new(TrackKind::Body, 0.0),
        )
    });
    let mut k = 0;
    let mut values = Vec::with_capacity(300);
    let FirstPass {
        types,
        face_codes,
        body_codes,
        ..
    } = first;
    planner.run(Some(types), &mut |mut p: Plane| {
        if p.is_intra != types[k] {
            return Err(EncodeError::Verify(format!(
                "plane {k} changed type between passes"
            )));
        }
        if p.is_intra {
            for (part, codes) in [
                (&mut p.face, &mut *face_codes),
                (&mut p.body, &mut *body_codes),
            ] {
                if let Some(part) = part {
                    part.codes = codes.done.remove(&k).expect("codes of every I-plane");
                }
            }
        }
        wr.plane(&p);
        if let Some(recon) = &mut recon {
            push_recon(recon, &p, &mut values)?;
        }
        k += 1;
        Ok(())
    })?;
    Ok((wr.finish(), recon))
}

/// Adds what a decoder reconstructs of plane `p` to `recon` (`values` is scratch space).
fn push_recon(
    (face, body): &mut Recon,
    p: &Plane,
    values: &mut Vec<f32>,
) -> Result<(), EncodeError> {
    if let Some(part) = &p.face {
        let mask = part.recon_record(PartKind::Fap, values);
        face.push(p.number, mask, values)
            .map_err(|e| EncodeError::Verify(e.to_string()))?;
    }
    if let Some(part) = &p.body {
        let mask = part.recon_record(PartKind::Bap, values);
        body.push(p.number, mask, values)
            .map_err(|e| EncodeError::Verify(e.to_string()))?;
    }
    Ok(())
}

/// Decodes the stream and checks it against the encoder's reconstruction, frame by frame.
fn verify(bytes: &[u8], face: Track, body: Track, opts: &EncodeOptions) -> Result<(), EncodeError> {
    let d = decode(
        bytes,
        DecodeOptions {
            bap_steps: opts.bap_steps,
        },
    );
    if let Some(e) = d.error {
        return Err(EncodeError::Verify(e.to_string()));
    }
    for (expected, got, what) in [
        (face, d.animation.face, "face"),
        (body, d.animation.body, "body"),
    ] {
        let got_len = got.as_ref().map_or(0, Track::len);
        if got_len != expected.len() {
            return Err(EncodeError::Verify(format!(
                "{what}: {got_len} frames decoded, {} written",
                expected.len()
            )));
        }
        let Some(got) = got else { continue };
        for i in 0..expected.len() {
            let (a, b) = (expected.frame(i), got.frame(i));
            if a.number != b.number || a.mask != b.mask || a.values != b.values {
                return Err(EncodeError::Verify(format!(
                    "{what} frame {} does not decode to what was encoded",
                    a.number
                )));
            }
        }
    }
    Ok(())
}
