//! Quantisation, ranges and model sizes (`docs/BITSTREAM.md` §5).

use crate::standard::bap::BapDef;
use crate::standard::fap::FapDef;

/// `RANGE_DELTA`: a 5-bit range code `m` stands for `m * 60` (§5.3).
pub const RANGE_DELTA: i64 = 60;
/// Largest range code.
pub const MAX_RANGE_CODE: u8 = 31;

/// `bap_pred_scale[bap_quant]` (§5.5).
pub const BAP_PRED_SCALE: [u16; 32] = [
    0, 1, 2, 3, 5, 7, 9, 11, 14, 17, 20, 23, 27, 31, 35, 39, 43, 47, 52, 57, 62, 67, 72, 77, 82,
    88, 94, 100, 106, 113, 120, 127,
];

/// Which BAP step table dequantises (§5.5). The reference-derived codec, the only public FBA
/// encoder, compiles in the "experiment" table; the "standard" one equals the Visage overview's
/// Annex 4. fbaview defaults to `Experiment`: it is what every stream of that lineage needs, and
/// with the standard table no BAP of step 64 could exceed 1860 × 64 × 1e-5 = 1.19 rad (an arm
/// raised to the horizontal would not be codable); see `docs/FORMATS.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BapSteps {
    Standard,
    #[default]
    Experiment,
}

impl BapSteps {
    /// The step `BQP[b]` of a BAP under this table.
    pub fn step(self, def: &BapDef) -> i64 {
        i64::from(match self {
            BapSteps::Standard => def.quant_step,
            BapSteps::Experiment => def.quant_step_experiment,
        })
    }

    pub fn name(self) -> &'static str {
        match self {
            BapSteps::Standard => "standard",
            BapSteps::Experiment => "experiment",
        }
    }
}

impl std::str::FromStr for BapSteps {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "standard" => Ok(BapSteps::Standard),
            "experiment" => Ok(BapSteps::Experiment),
            _ => Err(format!(
                "unknown BAP step table `{s}` (expected standard or experiment)"
            )),
        }
    }
}

/// `dq(x, s)`: `x * s`, or `x` itself when `s == 0` (no quantisation).
#[inline]
pub fn dequant(level: i64, step: i64) -> i64 {
    if step == 0 { level } else { level * step }
}

/// The encoder quantiser of §5.2 (non-normative, as the reference-derived encoder does it):
/// `level = 0` within half a step, else `trunc((|x| + q/2) / q)` with `q/2` an integer division;
/// `q == 0` rounds to the nearest integer (no quantisation).
#[inline]
pub fn quant(x: f64, q: i64) -> i64 {
    if q == 0 {
        return x.round() as i64;
    }
    // Whole numbers (what files hold) in integer arithmetic: `trunc` of a positive exact
    // quotient is integer division.
    if x.fract() == 0.0 && x.abs() < 1e15 {
        let a = (x as i64).abs();
        let level = if a <= q / 2 { 0 } else { (a + q / 2) / q };
        return if x < 0.0 { -level } else { level };
    }
    let half = (q / 2) as f64;
    let a = x.abs();
    let level = if a <= half {
        0
    } else {
        ((a + half) / q as f64).trunc() as i64
    };
    if x < 0.0 { -level } else { level }
}

/// A symbol range `min..=max` (§5.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SymRange {
    pub min: i64,
    pub max: i64,
}

impl SymRange {
    /// From range codes and the divisor `s` (`fap_quant`, or `bap_pred_scale`, or 1 for 0):
    /// `min = trunc(-m_min*60 / s)`, `max = trunc(m_max*60 / s)`.
    pub fn from_codes(m_min: u8, m_max: u8, divisor: i64) -> Self {
        let s = divisor.max(1);
        SymRange {
            min: -(i64::from(m_min) * RANGE_DELTA / s),
            max: i64::from(m_max) * RANGE_DELTA / s,
        }
    }

    /// The model size `max - min + 1`.
    pub fn size(&self) -> usize {
        (self.max - self.min + 1) as usize
    }

    pub fn contains(&self, level: i64) -> bool {
        (self.min..=self.max).contains(&level)
    }
}

/// The smallest code `m` whose limit `trunc(m*60/s)` reaches `|level|`, or `None` beyond 31.
pub fn code_for(level: i64, divisor: i64) -> Option<u8> {
    let s = divisor.max(1);
    let m = (level.abs() * s + RANGE_DELTA - 1) / RANGE_DELTA;
    u8::try_from(m).ok().filter(|&m| m <= MAX_RANGE_CODE)
}

/// The encoder's rounding of an EPF range (QP units) outward to a code (§5.3:
/// `m_max = ceil(max/60)`, `m_min = ceil(-min/60)`), clamped to 0..=31.
pub fn code_from_epf(limit: i32) -> u8 {
    let m = (i64::from(limit).abs() + RANGE_DELTA - 1) / RANGE_DELTA;
    m.clamp(0, i64::from(MAX_RANGE_CODE)) as u8
}

/// The largest level any code can reach with divisor `s`.
pub fn max_level(divisor: i64) -> i64 {
    i64::from(MAX_RANGE_CODE) * RANGE_DELTA / divisor.max(1)
}

/// Default FAP range codes (I max, I min, P max, P min) of §6.1: the reference decoder's
/// defaults, rounded outward to multiples of 60, symmetric.
pub fn default_fap_codes(def: &FapDef) -> [u8; 4] {
    let i = code_from_epf(i32::from(def.i_max));
    let p = code_from_epf(i32::from(def.p_max));
    [i, i, p, p]
}

/// Default BAP range codes (I max, I min, P max, P min). The reference decoder has none; these
/// come from the Visage overview's Annex 4 ranges, rounded outward (extension BAPs: 31).
pub fn default_bap_codes(def: &BapDef) -> [u8; 4] {
    [
        code_from_epf(def.i_max),
        code_from_epf(def.i_min),
        code_from_epf(def.p_max),
        code_from_epf(def.p_min),
    ]
}

/// The blend / intensity bound `B` of §5.4.
pub fn high_level_bound(fap_quant: u8) -> i64 {
    let q = i64::from(fap_quant);
    if q > 0 { (63 + q / 2) / q } else { 63 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::standard::fap::fap;

    #[test]
    fn quantiser_matches_section_5_2() {
        assert_eq!(quant(2.0, 4), 0);
        assert_eq!(quant(3.0, 4), 1);
        assert_eq!(quant(6.0, 4), 2);
        assert_eq!(quant(-6.0, 4), -2);
        assert_eq!(quant(85.0, 170), 0);
        assert_eq!(quant(86.0, 170), 1);
        assert_eq!(quant(3827.0, 0), 3827);
        assert_eq!(quant(2.5, 0), 3);
        // Fractions take the floating-point way of §5.2: (2.5 + 2) / 4 truncates to 1.
        assert_eq!(quant(2.5, 4), 1);
        assert_eq!(quant(-2.0, 4), 0);
        assert_eq!(quant(-2.1, 4), -1);
        assert_eq!(dequant(3, 0), 3);
        assert_eq!(dequant(3, 128), 384);
    }

    #[test]
    fn ranges_and_codes() {
        // FAP 3 at fap_quant 1: code 18 -> +-1080; at fap_quant 7: trunc(1080/7) = 154.
        assert_eq!(
            SymRange::from_codes(18, 18, 1),
            SymRange {
                min: -1080,
                max: 1080
            }
        );
        assert_eq!(SymRange::from_codes(18, 18, 7).max, 154);
        assert_eq!(SymRange::from_codes(18, 18, 0).max, 1080);
        assert_eq!(SymRange::from_codes(31, 31, 1).size(), 3721);
        assert_eq!(code_for(0, 1), Some(0));
        assert_eq!(code_for(60, 1), Some(1));
        assert_eq!(code_for(61, 1), Some(2));
        assert_eq!(code_for(1860, 1), Some(31));
        assert_eq!(code_for(1861, 1), None);
        assert_eq!(code_for(10, 7), Some(2)); // limit trunc(120/7) = 17
        assert_eq!(max_level(5), 372);
        assert_eq!(code_from_epf(680), 12);
        assert_eq!(code_from_epf(-1080), 18);
        // FAP 63: I range 680 rounds up to code 12 (720); FAP 47 reference defaults.
        assert_eq!(default_fap_codes(fap(63).unwrap()), [12, 12, 3, 3]);
        assert_eq!(default_fap_codes(fap(47).unwrap()), [18, 18, 7, 7]);
        assert_eq!(high_level_bound(0), 63);
        assert_eq!(high_level_bound(1), 63);
        assert_eq!(high_level_bound(5), 13);
        assert_eq!(high_level_bound(31), 2);
    }
}
