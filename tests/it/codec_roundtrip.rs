//! Encode → decode round trips: every sample at several quantisers, every value within half a
//! quantiser step (exact at quant 0), and random animations.

use crate::common;

use fbaview::anim::{Animation, ParamMask, TrackBuilder, TrackKind};
use fbaview::codec::{self, BapSteps, DecodeOptions, EncodeOptions};
use fbaview::standard::bap::bap;
use fbaview::standard::fap::fap;
use proptest::prelude::*;

fn half_step_fap(n: usize, q: u8) -> f32 {
    f32::from(fap(n as u8).unwrap().quant_step) * f32::from(q) / 2.0
}

fn half_step_bap(n: usize, q: u8, steps: BapSteps) -> f32 {
    let d = bap(n as u16).unwrap();
    let s = match steps {
        BapSteps::Standard => d.quant_step,
        BapSteps::Experiment => d.quant_step_experiment,
    };
    f32::from(s) * f32::from(codec::quant::BAP_PRED_SCALE[usize::from(q)]) / 2.0
}

/// Asserts that `b` reproduces `a` within half a step on every grid frame.
fn assert_close(a: &Animation, b: &Animation, fq: u8, bq: u8, steps: BapSteps, what: &str) {
    assert_eq!(a.frame_count(), b.frame_count(), "{what}: frame count");
    assert!(
        (a.fps() - b.fps()).abs() < 1e-3,
        "{what}: fps {} vs {}",
        a.fps(),
        b.fps()
    );
    for i in 0..a.frame_count() {
        let (x, y) = (a.frame(i), b.frame(i));
        for p in x.fap_set.iter().filter(|&p| p >= 2) {
            let tol = if fq == 0 {
                0.5
            } else {
                half_step_fap(p + 1, fq)
            };
            let (u, v) = (x.faps[p], y.faps[p]);
            assert!(
                (u - v).abs() <= tol,
                "{what}: frame {i} FAP {}: {u} vs {v} (tol {tol})",
                p + 1
            );
        }
        for p in x.bap_set.iter() {
            let tol = if bq == 0 {
                0.5
            } else {
                half_step_bap(p + 1, bq, steps)
            };
            let (u, v) = (x.baps[p], y.baps[p]);
            assert!(
                (u - v).abs() <= tol,
                "{what}: frame {i} BAP {}: {u} vs {v} (tol {tol})",
                p + 1
            );
        }
        if x.fap_set.get(0) {
            assert_eq!(
                (x.viseme.select1, x.viseme.select2),
                (y.viseme.select1, y.viseme.select2),
                "{what}: frame {i}"
            );
            let tol = f32::from(fq.max(1)) / 2.0;
            assert!((f32::from(x.viseme.blend) - f32::from(y.viseme.blend)).abs() <= tol);
            assert_eq!(x.viseme.def, y.viseme.def);
        }
        if x.fap_set.get(1) {
            let (e, f) = (x.expression, y.expression);
            assert_eq!(
                (e.select1, e.select2, e.init_face, e.def),
                (f.select1, f.select2, f.init_face, f.def),
                "{what}: frame {i}"
            );
        }
        assert_eq!(x.fap_set, y.fap_set, "{what}: frame {i} FAPs set");
        assert_eq!(x.bap_set, y.bap_set, "{what}: frame {i} BAPs set");
    }
}

fn round_trip(
    a: &Animation,
    opts: EncodeOptions,
) -> Result<(Animation, usize), codec::encode::EncodeError> {
    let r = codec::encode(a, &opts)?;
    let d = codec::decode(
        &r.bytes,
        DecodeOptions {
            bap_steps: opts.bap_steps,
        },
    );
    assert!(d.error.is_none(), "{:?}", d.error);
    Ok((d.animation, r.bytes.len()))
}

#[test]
fn every_sample_round_trips_at_quant_1_2_5_and_0_where_representable() {
    let mut unrepresentable = Vec::new();
    for p in common::all_samples() {
        let a = fbaview::load::load_file(&p).unwrap().animation;
        for q in [1u8, 2, 5, 0] {
            let opts = EncodeOptions {
                fap_quant: q,
                bap_quant: q,
                ..EncodeOptions::default()
            };
            match round_trip(&a, opts) {
                Ok((b, _)) => assert_close(
                    &a,
                    &b,
                    q,
                    q,
                    opts.bap_steps,
                    &format!("{} q={q}", p.display()),
                ),
                Err(e) => {
                    assert!(q == 0, "{} q={q}: {e}", p.display());
                    unrepresentable
                        .push(format!("{}: {e}", p.file_name().unwrap().to_string_lossy()));
                }
            }
        }
    }
    // Quant 0 holds values only up to ±1860: the BAP files (1e-5 rad) and Greta's eyeballs fail.
    assert!(
        unrepresentable
            .iter()
            .any(|e| e.starts_with("greta_cpp_bari21_1.fap") && e.contains("FAP 23 yaw_l_eyeball")),
        "{unrepresentable:?}"
    );
    for name in [
        "xface_anger.fap",
        "xface_test.fap",
        "semaine_example2_noheader.fap",
    ] {
        assert!(
            !unrepresentable.iter().any(|e| e.starts_with(name)),
            "{name}: {unrepresentable:?}"
        );
    }
}

#[test]
fn greta_bari21_at_quant_0_fails_naming_the_fap_and_frame() {
    let a = fbaview::load::load_file(&common::sample("greta_cpp_bari21_1.fap"))
        .unwrap()
        .animation;
    let e = codec::encode(
        &a,
        &EncodeOptions {
            fap_quant: 0,
            ..EncodeOptions::default()
        },
    )
    .unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with("FAP 2"), "{msg}");
    assert!(msg.contains("at frame"), "{msg}");
    assert!(msg.contains("fap_quant 0"), "{msg}");
}

fn mask(ids: &[usize]) -> ParamMask {
    let mut m = ParamMask::EMPTY;
    for &i in ids {
        m.set(i, true);
    }
    m
}

#[test]
fn quant_0_is_exact() {
    let mut f = TrackBuilder::new(TrackKind::Face, 25.0);
    for n in 0..30u32 {
        let v = (n as f32 * 37.0).sin() * 1500.0;
        f.push(
            n,
            mask(&[2, 3, 47]),
            &[v.round(), -v.round(), (v / 3.0).round()],
        )
        .unwrap();
    }
    let a = Animation {
        name: "x".into(),
        face: Some(f.finish()),
        body: None,
    };
    let (b, _) = round_trip(
        &a,
        EncodeOptions {
            fap_quant: 0,
            ..EncodeOptions::default()
        },
    )
    .unwrap();
    for i in 0..30 {
        assert_eq!(a.frame(i).faps, b.frame(i).faps);
    }
}

fn random_animation() -> impl Strategy<Value = Animation> {
    let face = prop::collection::vec(
        (
            1u32..3,
            prop::collection::vec(prop::bool::weighted(0.4), 68),
            prop::collection::vec(-1500i32..1500, 68),
            (0u8..15, 0u8..15, 0u8..64, any::<bool>()),
            (
                0u8..7,
                0u8..64,
                0u8..7,
                0u8..64,
                any::<bool>(),
                any::<bool>(),
            ),
            prop::bool::weighted(0.2),
        ),
        1..30,
    );
    let body = prop::collection::vec(
        (
            1u32..3,
            prop::collection::vec(prop::bool::weighted(0.2), 296),
            prop::collection::vec(-100_000i32..100_000, 296),
            prop::bool::weighted(0.2),
        ),
        0..20,
    );
    (face, body).prop_map(|(face, body)| {
        let mut fb = TrackBuilder::new(TrackKind::Face, 25.0);
        let mut n = 0;
        let mut last_mask: Option<Vec<bool>> = None;
        for (k, (gap, m, vals, vis, exp, keep_mask)) in face.into_iter().enumerate() {
            if k > 0 {
                n += gap;
            }
            let m = if keep_mask {
                last_mask.clone().unwrap_or(m)
            } else {
                m
            };
            last_mask = Some(m.clone());
            let mut pm = ParamMask::EMPTY;
            let mut out = Vec::new();
            for (i, &on) in m.iter().enumerate() {
                if !on {
                    continue;
                }
                pm.set(i, true);
                match i {
                    0 => out.extend([
                        f32::from(vis.0),
                        f32::from(vis.1),
                        f32::from(vis.2),
                        f32::from(u8::from(vis.3)),
                    ]),
                    1 => out.extend([
                        f32::from(exp.0),
                        f32::from(exp.1),
                        f32::from(exp.2),
                        f32::from(exp.3),
                        f32::from(u8::from(exp.4)),
                        f32::from(u8::from(exp.5)),
                    ]),
                    _ => out.push(vals[i] as f32),
                }
            }
            fb.push(n, pm, &out).unwrap();
        }
        let mut bb = TrackBuilder::new(TrackKind::Body, 25.0);
        let mut n = 0;
        let mut last_mask: Option<Vec<bool>> = None;
        for (k, (gap, m, vals, keep)) in body.into_iter().enumerate() {
            if k > 0 {
                n += gap;
            }
            let m = if keep {
                last_mask.clone().unwrap_or(m)
            } else {
                m
            };
            last_mask = Some(m.clone());
            let mut pm = ParamMask::EMPTY;
            let mut out = Vec::new();
            for (i, &on) in m.iter().enumerate() {
                if on {
                    pm.set(i, true);
                    // What the experiment step table can hold at bap_quant 1: translations
                    // (181-183, step 2) to ±3720 mm, extension BAPs (step 1) to ±1860.
                    let v = match i {
                        180..=182 => vals[i] / 30,
                        186.. => vals[i] / 60,
                        _ => vals[i],
                    };
                    out.push(v as f32);
                }
            }
            bb.push(n + 1, pm, &out).unwrap();
        }
        let body = bb.finish();
        Animation {
            name: "random".into(),
            face: Some(fb.finish()),
            body: (!body.is_empty()).then_some(body),
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_animations_round_trip(a in random_animation(), q in prop::sample::select(vec![1u8, 2, 5, 9]), period in 0u32..5) {
        let opts = EncodeOptions { fap_quant: q, bap_quant: q, intra_period: period, ..EncodeOptions::default() };
        let (b, _) = round_trip(&a, opts).unwrap();
        assert_close(&a, &b, q, q, opts.bap_steps, "random");
    }
}

/// Valid files whose planes, bit-packed one after another, would put `00 00 01` at a byte
/// boundary between planes (found by the `fba` fuzz target): the encoder must separate those
/// planes with a plane start code, and the stream must decode whole.
#[test]
fn start_code_emulation_between_planes_is_avoided() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds");
    let mut checked = 0;
    for sub in ["fap", "bap"] {
        for e in std::fs::read_dir(dir.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if !p
                .file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("encodes-")
            {
                continue;
            }
            let a = fbaview::load::load_file(&p).unwrap().animation;
            let r = codec::encode(&a, &EncodeOptions::default())
                .unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            let d = codec::decode(&r.bytes, DecodeOptions::default());
            assert!(d.error.is_none(), "{}: {:?}", p.display(), d.error);
            assert!(d.warnings.is_empty(), "{}: {:?}", p.display(), d.warnings);
            assert_eq!(d.planes.len(), r.planes, "{}", p.display());
            // At least one plane start code was needed.
            assert!(
                r.bytes[4..].windows(4).any(|w| w == [0, 0, 1, 0xBB]),
                "{}",
                p.display()
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 3);
}
