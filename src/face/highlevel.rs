//! Visemes (FAP 1) and expressions (FAP 2) as low-level FAP presets (overview Annexes 2 and 3;
//! `docs/BITSTREAM.md` §6.3; `docs/BODY-AND-FACE.md` §4.2). The standard leaves their shapes to
//! the decoder's face model; these presets are fbaview's, written from the Annex 2 phoneme
//! classes and the Annex 3 descriptions, in FAPU (so they scale with the face).
//! `docs/FORMATS.md` lists them.
//!
//! Blending (§6.3): `viseme = v1 · blend/63 + v2 · (1 − blend/63)`;
//! `expression = e1 · intensity1/63 + e2 · intensity2/63`. The two results add, and the frame's
//! low-level FAPs add on top ([`super::FaceRig::effective_faps`]).

use crate::anim::{Expression, Viseme};
use crate::standard::NUM_FAPS;

/// FAP number and value at full weight.
pub type Preset = &'static [(u8, f32)];

// Helpers for symmetric lip shapes, as FAP lists.
// stretch: 6, 7, 53, 54 (MW); corners up: 12, 13, 59, 60 (MNS); push: 16, 17 (MNS).

/// The viseme presets, by viseme number 0–14 (Annex 2 names in the comments).
pub const VISEME_PRESETS: [Preset; 15] = [
    // 0 sil: neutral.
    &[],
    // 1 PP (p, b, m): lips pressed together.
    &[
        (4, 60.0),
        (5, 60.0),
        (51, 40.0),
        (52, 40.0),
        (16, -40.0),
        (17, -40.0),
    ],
    // 2 FF (f, v): lower lip tucked up under the upper teeth.
    &[
        (3, 80.0),
        (5, 160.0),
        (52, 120.0),
        (16, -120.0),
        (51, -40.0),
    ],
    // 3 TH: tongue between the teeth, mouth slightly open.
    &[
        (3, 160.0),
        (6, 40.0),
        (7, 40.0),
        (53, 40.0),
        (54, 40.0),
        (45, 300.0),
    ],
    // 4 DD (t, d): slightly open, relaxed.
    &[
        (3, 150.0),
        (6, 50.0),
        (7, 50.0),
        (53, 50.0),
        (54, 50.0),
        (44, 150.0),
    ],
    // 5 kk (k, g): open, tongue back.
    &[
        (3, 220.0),
        (6, 40.0),
        (7, 40.0),
        (53, 40.0),
        (54, 40.0),
        (46, 100.0),
    ],
    // 6 CH (tS, dZ, S): lips rounded and pushed forward.
    &[
        (3, 130.0),
        (6, -70.0),
        (7, -70.0),
        (53, -70.0),
        (54, -70.0),
        (16, 200.0),
        (17, 200.0),
    ],
    // 7 SS (s, z): teeth nearly closed, lips spread.
    &[(3, 60.0), (6, 110.0), (7, 110.0), (53, 110.0), (54, 110.0)],
    // 8 nn (n, l): slightly open, tongue up.
    &[
        (3, 150.0),
        (6, 40.0),
        (7, 40.0),
        (53, 40.0),
        (54, 40.0),
        (44, 250.0),
    ],
    // 9 RR (r): lips slightly rounded.
    &[
        (3, 120.0),
        (6, -70.0),
        (7, -70.0),
        (53, -70.0),
        (54, -70.0),
        (16, 130.0),
        (17, 130.0),
    ],
    // 10 aa (A:): wide open.
    &[
        (3, 480.0),
        (6, 60.0),
        (7, 60.0),
        (53, 60.0),
        (54, 60.0),
        (4, -80.0),
        (51, -60.0),
    ],
    // 11 E (e): open and spread.
    &[(3, 260.0), (6, 150.0), (7, 150.0), (53, 150.0), (54, 150.0)],
    // 12 ih (I): narrow opening, spread, corners up a little.
    &[
        (3, 150.0),
        (6, 200.0),
        (7, 200.0),
        (53, 200.0),
        (54, 200.0),
        (12, 50.0),
        (13, 50.0),
    ],
    // 13 oh (Q): open and rounded.
    &[
        (3, 360.0),
        (6, -110.0),
        (7, -110.0),
        (53, -110.0),
        (54, -110.0),
        (16, 200.0),
        (17, 200.0),
    ],
    // 14 ou (U): small rounded opening, lips forward.
    &[
        (3, 150.0),
        (6, -90.0),
        (7, -90.0),
        (53, -90.0),
        (54, -90.0),
        (16, 350.0),
        (17, 350.0),
    ],
];

/// The expression presets at full intensity (63), by expression number 0–6.
pub const EXPRESSION_PRESETS: [Preset; 7] = [
    // 0 neutral.
    &[],
    // 1 joy: eyebrows relaxed, mouth open, corners pulled back toward the ears; cheeks lifted,
    // lower lids raised. The lips part over the teeth (upper lip up, lower lip down) so that the
    // open mouth Annex 3 names shows at a glance.
    &[
        (3, 220.0),
        (4, -80.0),
        (51, -80.0),
        (5, -100.0),
        (52, -80.0),
        (6, 160.0),
        (7, 160.0),
        (53, 170.0),
        (54, 170.0),
        (12, 300.0),
        (13, 300.0),
        (59, 320.0),
        (60, 320.0),
        (41, 150.0),
        (42, 150.0),
        (21, 150.0),
        (22, 150.0),
    ],
    // 2 sadness: inner eyebrows bent upward, eyes slightly closed, mouth relaxed (the corners
    // only a little down).
    &[
        (31, 200.0),
        (32, 200.0),
        (37, 60.0),
        (38, 60.0),
        (35, -60.0),
        (36, -60.0),
        (19, 250.0),
        (20, 250.0),
        (12, -80.0),
        (13, -80.0),
        (59, -100.0),
        (60, -100.0),
    ],
    // 3 anger: inner eyebrows pulled down and together, eyes wide open, lips pressed.
    &[
        (31, -200.0),
        (32, -200.0),
        (33, -100.0),
        (34, -100.0),
        (37, 150.0),
        (38, 150.0),
        (19, -200.0),
        (20, -200.0),
        (4, 50.0),
        (5, 50.0),
        (51, 40.0),
        (52, 40.0),
        (6, -60.0),
        (7, -60.0),
        (61, 100.0),
        (62, 100.0),
    ],
    // 4 fear: eyebrows raised and pulled together, inner eyebrows bent upward, eyes tense.
    &[
        (31, 300.0),
        (32, 300.0),
        (33, 200.0),
        (34, 200.0),
        (35, 120.0),
        (36, 120.0),
        (37, 100.0),
        (38, 100.0),
        (19, -250.0),
        (20, -250.0),
        (3, 160.0),
        (6, 120.0),
        (7, 120.0),
        (53, 120.0),
        (54, 120.0),
    ],
    // 5 disgust: eyebrows and eyelids relaxed, upper lip raised and curled, asymmetric.
    &[
        (31, -80.0),
        (32, -80.0),
        (19, 150.0),
        (20, 150.0),
        (4, -120.0),
        (51, -160.0),
        (55, -220.0),
        (56, -120.0),
        (8, -180.0),
        (9, -90.0),
        (59, -80.0),
        (63, 120.0),
        (61, 60.0),
    ],
    // 6 surprise: eyebrows raised, upper eyelids wide open, lower relaxed, jaw opened.
    &[
        (31, 300.0),
        (32, 300.0),
        (33, 320.0),
        (34, 320.0),
        (35, 260.0),
        (36, 260.0),
        (19, -300.0),
        (20, -300.0),
        (3, 520.0),
    ],
];

/// The low-level FAP values that a frame's FAP 1 and FAP 2 stand for (FAP n at `[n-1]`).
pub fn expand(viseme: &Viseme, expression: &Expression) -> [f32; NUM_FAPS] {
    let mut out = [0f32; NUM_FAPS];
    let mut add = |preset: Option<&Preset>, w: f32| {
        if w == 0.0 {
            return;
        }
        for &(n, v) in preset.into_iter().flat_map(|p| p.iter()) {
            out[usize::from(n) - 1] += v * w;
        }
    };
    let b = f32::from(viseme.blend.min(63)) / 63.0;
    add(VISEME_PRESETS.get(usize::from(viseme.select1)), b);
    add(VISEME_PRESETS.get(usize::from(viseme.select2)), 1.0 - b);
    let i1 = f32::from(expression.intensity1.min(63)) / 63.0;
    let i2 = f32::from(expression.intensity2.min(63)) / 63.0;
    add(EXPRESSION_PRESETS.get(usize::from(expression.select1)), i1);
    add(EXPRESSION_PRESETS.get(usize::from(expression.select2)), i2);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::standard::fap::fap;

    #[test]
    fn presets_use_low_level_faps_within_their_ranges() {
        for p in VISEME_PRESETS.iter().chain(EXPRESSION_PRESETS.iter()) {
            for &(n, v) in p.iter() {
                let d = fap(n).unwrap();
                assert!((3..=68).contains(&n));
                let (lo, hi) = d.value_range();
                assert!(v >= lo && v <= hi, "FAP {n} {v} outside {lo}..{hi}");
            }
        }
    }

    #[test]
    fn viseme_blend_and_expression_intensity() {
        let v = Viseme {
            select1: 10,
            select2: 0,
            blend: 63,
            def: false,
        };
        let none = Expression::default();
        assert_eq!(
            expand(&v, &none)[2],
            480.0,
            "aa at full blend opens the jaw"
        );
        let half = Viseme { blend: 21, ..v };
        assert!((expand(&half, &none)[2] - 480.0 / 3.0).abs() < 1e-3);
        let e = Expression {
            select1: 6,
            intensity1: 63,
            select2: 1,
            intensity2: 0,
            ..Expression::default()
        };
        let s = expand(&Viseme::default(), &e);
        assert_eq!(s[18], -300.0, "surprise opens the upper lids");
        let mixed = Expression {
            intensity2: 63,
            ..e
        };
        assert_eq!(
            expand(&Viseme::default(), &mixed)[2],
            520.0 + 220.0,
            "joy adds"
        );
    }
}
