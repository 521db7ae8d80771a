//! What the FAP part and the BAP part of a plane share (`docs/BITSTREAM.md` §2.3, §2.4, §4):
//! groups with mask types and group masks, the quantiser, gender and coding type, the four
//! range-code tables with their marker bits, and the per-parameter models. One [`PartState`]
//! persists per part from the last I-plane that carried that part.

use super::arith::Model;
use super::quant::{self, BapSteps, SymRange};
use crate::standard::bap::{BAP_GROUPS, bap};
use crate::standard::fap::{FAP_GROUPS, fap};
use crate::standard::{NUM_BAPS, NUM_FAPS};

/// Which part.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PartKind {
    Fap,
    Bap,
}

impl PartKind {
    /// Index of the first parameter coded as a low-level value: FAPs 1–2 (viseme and
    /// expression) have their own syntax (`docs/BITSTREAM.md` §2.3, §6.3), BAPs have none.
    pub fn first_low_level(self) -> usize {
        match self {
            PartKind::Fap => 2,
            PartKind::Bap => 0,
        }
    }

    pub fn params(self) -> usize {
        match self {
            PartKind::Fap => NUM_FAPS,
            PartKind::Bap => NUM_BAPS,
        }
    }

    /// Parameter indices (number − 1) of each group, in group-mask bit order: FAPs by number
    /// (first bit = lowest FAP), BAPs in the bitstream order of §6.2.
    pub fn groups(self) -> Vec<Vec<usize>> {
        match self {
            PartKind::Fap => FAP_GROUPS
                .iter()
                .map(|g| g.members.iter().map(|&n| usize::from(n) - 1).collect())
                .collect(),
            PartKind::Bap => BAP_GROUPS
                .iter()
                .map(|g| g.members.iter().map(|&n| usize::from(n) - 1).collect())
                .collect(),
        }
    }

    /// First group (0-based) whose parameters carry range codes and arithmetic-coded values in
    /// the main run: FAP group 1 (visemes and expressions) has its own runs.
    pub fn first_coded_group(self) -> usize {
        match self {
            PartKind::Fap => 1,
            PartKind::Bap => 0,
        }
    }

    /// Whether mask type 2 (masked, interpolate) exists: only for FAPs (§7.1).
    pub fn allows_mask_type_2(self) -> bool {
        self == PartKind::Fap
    }

    /// The default range codes of parameter index `i`.
    pub fn default_codes(self, i: usize) -> [u8; 4] {
        match self {
            PartKind::Fap => fap(i as u8 + 1).map_or([0; 4], quant::default_fap_codes),
            PartKind::Bap => bap(i as u16 + 1).map_or([31; 4], quant::default_bap_codes),
        }
    }

    /// The range divisor: `fap_quant`, or `bap_pred_scale[bap_quant]`, 1 when that is 0.
    pub fn divisor(self, quant: u8) -> i64 {
        let d = match self {
            PartKind::Fap => i64::from(quant),
            PartKind::Bap => i64::from(quant::BAP_PRED_SCALE[usize::from(quant & 31)]),
        };
        d.max(1)
    }

    /// The dequantisation step of parameter index `i`: `QP[i] * fap_quant`, or
    /// `BQP[b] * bap_pred_scale[bap_quant]`; 0 means no scaling.
    pub fn step(self, i: usize, quant: u8, steps: BapSteps) -> i64 {
        match self {
            PartKind::Fap => {
                fap(i as u8 + 1).map_or(0, |d| i64::from(d.quant_step)) * i64::from(quant)
            }
            PartKind::Bap => {
                bap(i as u16 + 1).map_or(0, |d| steps.step(d))
                    * i64::from(quant::BAP_PRED_SCALE[usize::from(quant & 31)])
            }
        }
    }

    /// Human name of parameter index `i` for messages: `FAP 23 yaw_l_eyeball`.
    pub fn param_name(self, i: usize) -> String {
        match self {
            PartKind::Fap => fap(i as u8 + 1).map_or(format!("FAP {}", i + 1), |d| {
                format!("FAP {} {}", d.number, d.name)
            }),
            PartKind::Bap => bap(i as u16 + 1).map_or(format!("BAP {}", i + 1), |d| {
                format!("BAP {} {}", d.number, d.name)
            }),
        }
    }
}

/// Range-code tables in EPF/bitstream order: I max, I min, P max, P min.
pub const I_MAX: usize = 0;
pub const I_MIN: usize = 1;
pub const P_MAX: usize = 2;
pub const P_MIN: usize = 3;

/// The state of one part that persists from the last I-plane carrying it.
#[derive(Debug, Clone)]
pub struct PartState {
    pub kind: PartKind,
    /// Set once an I-plane has carried this part.
    pub initialised: bool,
    pub quant: u8,
    pub mask_types: Vec<u8>,
    /// Which parameters are coded (by index).
    pub mask: Vec<bool>,
    pub gender: bool,
    pub coding_type: u8,
    /// Range codes per parameter.
    pub codes: Vec<[u8; 4]>,
    pub i_ranges: Vec<SymRange>,
    pub p_ranges: Vec<SymRange>,
    /// The masked parameters of the main run, in coding order, with what coding them needs and
    /// their reconstructed values (set at each I-plane; the high-level FAPs are kept in
    /// [`HighLevelState`]).
    pub coded: Vec<Coded>,
    /// Dequantisation step per parameter index for the current quantiser.
    pub steps: Vec<i64>,
}

/// One masked parameter of the main run: what coding its value needs, gathered at each
/// I-plane so that the run reads one record per value.
#[derive(Debug, Clone)]
pub struct Coded {
    /// Parameter index.
    pub index: usize,
    pub i_range: SymRange,
    pub p_range: SymRange,
    /// The dequantisation factor: the step, or 1 where the step is 0 (no scaling), so that
    /// `dequant(level, step) == level * mul`.
    pub mul: i64,
    /// The P-model, uniform again at every I-plane.
    pub model: Model,
    /// The reconstructed value (decoder).
    pub value: i64,
}

impl Coded {
    /// The value of an I-frame symbol (`dequant(sym + i_min, step)`).
    #[inline(always)]
    pub fn i_value(&self, sym: usize) -> i64 {
        (sym as i64 + self.i_range.min) * self.mul
    }

    /// The difference a P-frame symbol makes (`dequant(sym + p_min, step)`).
    #[inline(always)]
    pub fn p_delta(&self, sym: usize) -> i64 {
        (sym as i64 + self.p_range.min) * self.mul
    }
}

impl PartState {
    pub fn new(kind: PartKind) -> Self {
        let n = kind.params();
        PartState {
            kind,
            initialised: false,
            quant: 0,
            mask_types: vec![0; kind.groups().len()],
            mask: vec![false; n],
            gender: false,
            coding_type: 0,
            codes: (0..n).map(|i| kind.default_codes(i)).collect(),
            i_ranges: vec![SymRange { min: 0, max: 0 }; n],
            p_ranges: vec![SymRange { min: 0, max: 0 }; n],
            coded: Vec::new(),
            steps: vec![0; n],
        }
    }

    /// Recomputes the symbol ranges and steps from the codes and the current quantiser, the
    /// coding order of the masked parameters, and makes their P-models uniform (§3.3: at every
    /// I-plane).
    pub fn reset_models(&mut self, groups: &[Vec<usize>], bap_steps: BapSteps) {
        let d = self.kind.divisor(self.quant);
        // The models of the previous I-plane are reused (made uniform again) in order.
        let mut old = std::mem::take(&mut self.coded).into_iter();
        for g in &groups[self.kind.first_coded_group()..] {
            for &i in g {
                let c = self.codes[i];
                let i_range = SymRange::from_codes(c[I_MIN], c[I_MAX], d);
                let p_range = SymRange::from_codes(c[P_MIN], c[P_MAX], d);
                let step = self.kind.step(i, self.quant, bap_steps);
                self.i_ranges[i] = i_range;
                self.p_ranges[i] = p_range;
                self.steps[i] = step;
                if self.mask[i] {
                    let model = match old.next() {
                        Some(Coded { mut model, .. }) => {
                            model.reset(p_range.size());
                            model
                        }
                        None => Model::new(p_range.size()),
                    };
                    self.coded.push(Coded {
                        index: i,
                        i_range,
                        p_range,
                        mul: if step == 0 { 1 } else { step },
                        model,
                        value: 0,
                    });
                }
            }
        }
    }

    /// Sets the mask from mask types and group masks (`group_masks[g]` only read for types 1, 2).
    pub fn set_mask(&mut self, groups: &[Vec<usize>], types: &[u8], group_masks: &[Vec<bool>]) {
        for (g, members) in groups.iter().enumerate() {
            for (j, &i) in members.iter().enumerate() {
                self.mask[i] = match types[g] {
                    0 => false,
                    3 => true,
                    _ => group_masks[g].get(j).copied().unwrap_or(false),
                };
            }
        }
        self.mask_types = types.to_vec();
    }
}

/// The P-models and values of FAPs 1 and 2 (§2.3, §5.4).
#[derive(Debug, Clone, Default)]
pub struct HighLevelState {
    /// viseme_select1, viseme_select2, viseme_blend.
    pub viseme: [i64; 3],
    pub viseme_def: bool,
    /// expression_select1, expression_intensity1, expression_select2, expression_intensity2.
    pub expression: [i64; 4],
    pub init_face: bool,
    pub expression_def: bool,
    pub viseme_p: Option<[Model; 3]>,
    pub expression_p: Option<[Model; 4]>,
}

/// Symbol ranges of the high-level fields (§5.4): I-frame `(min, max)` and P-frame `(min, max)`.
pub fn viseme_ranges(fap_quant: u8) -> [(SymRange, SymRange); 3] {
    let b = quant::high_level_bound(fap_quant);
    let sel = (SymRange { min: 0, max: 14 }, SymRange { min: -14, max: 14 });
    [
        sel,
        sel,
        (SymRange { min: 0, max: b }, SymRange { min: -b, max: b }),
    ]
}

/// The same for expression_select1, intensity1, select2, intensity2.
pub fn expression_ranges(fap_quant: u8) -> [(SymRange, SymRange); 4] {
    let b = quant::high_level_bound(fap_quant);
    let sel = (SymRange { min: 0, max: 6 }, SymRange { min: -6, max: 6 });
    let int = (SymRange { min: 0, max: b }, SymRange { min: -b, max: b });
    [sel, int, sel, int]
}

impl HighLevelState {
    /// Uniform P-models for the high-level FAPs that are masked (at every I-plane).
    pub fn reset_models(&mut self, fap_quant: u8, viseme: bool, expression: bool) {
        let v = viseme_ranges(fap_quant);
        let e = expression_ranges(fap_quant);
        self.viseme_p = viseme.then(|| v.map(|(_, p)| Model::new(p.size())));
        self.expression_p = expression.then(|| e.map(|(_, p)| Model::new(p.size())));
    }
}

/// The four track values of FAP 1 as a decoder stores them: selects and blend clamped to their
/// ranges (a blend quantised with a coarse `fap_quant` may reconstruct a little above 63).
pub fn viseme_slots(v: &[i64; 3], def: bool) -> [f32; 4] {
    [
        v[0].clamp(0, 14) as f32,
        v[1].clamp(0, 14) as f32,
        v[2].clamp(0, 63) as f32,
        f32::from(u8::from(def)),
    ]
}

/// The six track values of FAP 2 as a decoder stores them (see [`viseme_slots`]).
pub fn expression_slots(e: &[i64; 4], init_face: bool, def: bool) -> [f32; 6] {
    [
        e[0].clamp(0, 6) as f32,
        e[1].clamp(0, 63) as f32,
        e[2].clamp(0, 6) as f32,
        e[3].clamp(0, 63) as f32,
        f32::from(u8::from(init_face)),
        f32::from(u8::from(def)),
    ]
}
