//! write -> read gives back the same animation: for every sample, and for random animations.

use crate::common;

use fbaview::anim::{Animation, ParamMask, TrackBuilder, TrackKind};
use fbaview::formats::{bap, fap};
use proptest::prelude::*;

fn rewrite(a: &Animation) -> Animation {
    let mut out = Animation {
        name: a.name.clone(),
        face: None,
        body: None,
    };
    if a.face.is_some() {
        let mut buf = Vec::new();
        fap::write_fap(a, &mut buf).unwrap();
        let back = fap::read_fap(&buf[..], "rewritten.fap").unwrap();
        out.face = back.value.face;
        out.name = back.value.name;
    }
    if a.body.is_some() {
        let mut buf = Vec::new();
        bap::write_bap(a, &mut buf).unwrap();
        let back = bap::read_bap(&buf[..], "rewritten.bap").unwrap();
        out.body = back.value.body;
        out.name = back.value.name;
    }
    out
}

#[test]
fn every_sample_round_trips_exactly() {
    for p in common::all_samples() {
        let f = fbaview::load::load_file(&p).unwrap();
        let back = rewrite(&f.animation);
        assert_eq!(back, f.animation, "{}", p.display());
        // And the normalised file is a fixed point: writing it again gives the same bytes.
        let mut a = Vec::new();
        let mut b = Vec::new();
        if f.animation.face.is_some() {
            fap::write_fap(&f.animation, &mut a).unwrap();
            fap::write_fap(&back, &mut b).unwrap();
        } else {
            bap::write_bap(&f.animation, &mut a).unwrap();
            bap::write_bap(&back, &mut b).unwrap();
        }
        assert_eq!(a, b, "{}", p.display());
    }
}

/// A one-frame body animation setting one BAP (index `i`) to `v`, and its `.bap` text.
fn one_bap(i: usize, v: f32) -> (Animation, String) {
    let mut b = TrackBuilder::new(TrackKind::Body, 25.0);
    b.push(0, ParamMask::from_indices(&[i]), &[v]).unwrap();
    let a = Animation {
        name: "x".into(),
        face: None,
        body: Some(b.finish()),
    };
    let mut out = Vec::new();
    bap::write_bap(&a, &mut out).unwrap();
    (a, String::from_utf8(out).unwrap())
}

#[test]
fn bap_writer_picks_version_by_extension_use() {
    let (_, text) = one_bap(38, 1000.0);
    assert!(text.starts_with("3.1 x 25 1\n"));
    assert_eq!(text.lines().nth(1).unwrap().split(' ').count(), 186);

    let (a, text) = one_bap(200, 5.0);
    assert!(text.starts_with("3.2 x 25 1\n"));
    assert_eq!(text.lines().nth(1).unwrap().split(' ').count(), 296);
    assert_eq!(rewrite(&a), a);
}

/// A random finite value: mostly integers as files carry them, sometimes any finite float.
fn value() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => (-200_000i32..200_000).prop_map(|v| v as f32),
        1 => any::<f32>().prop_filter("finite", |v| v.is_finite()),
    ]
}

fn frames(kind: TrackKind) -> impl Strategy<Value = Vec<(u32, Vec<bool>, Vec<f32>)>> {
    let n = kind.params();
    prop::collection::vec(
        (
            1u32..4,
            prop::collection::vec(prop::bool::weighted(0.3), n),
            prop::collection::vec(value(), n),
            (0u8..15, 0u8..15, 0u8..64, any::<bool>()),
            (
                0u8..7,
                0u8..64,
                0u8..7,
                0u8..64,
                any::<bool>(),
                any::<bool>(),
            ),
        )
            .prop_map(move |(gap, mask, vals, vis, exp)| {
                let mut out = Vec::new();
                for (i, on) in mask.iter().enumerate() {
                    if !on {
                        continue;
                    }
                    match (kind, i) {
                        (TrackKind::Face, 0) => out.extend([
                            f32::from(vis.0),
                            f32::from(vis.1),
                            f32::from(vis.2),
                            f32::from(u8::from(vis.3)),
                        ]),
                        (TrackKind::Face, 1) => out.extend([
                            f32::from(exp.0),
                            f32::from(exp.1),
                            f32::from(exp.2),
                            f32::from(exp.3),
                            f32::from(u8::from(exp.4)),
                            f32::from(u8::from(exp.5)),
                        ]),
                        _ => out.push(vals[i]),
                    }
                }
                (gap, mask, out)
            }),
        0..12,
    )
}

fn build(kind: TrackKind, fps: f64, frames: &[(u32, Vec<bool>, Vec<f32>)]) -> fbaview::anim::Track {
    let mut b = TrackBuilder::new(kind, fps);
    let mut number = 0u32;
    for (i, (gap, mask, vals)) in frames.iter().enumerate() {
        if i > 0 {
            number += gap;
        }
        let mut m = ParamMask::EMPTY;
        for (j, on) in mask.iter().enumerate() {
            m.set(j, *on);
        }
        b.push(number, m, vals).unwrap();
    }
    b.finish()
}

fn fps() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(25.0),
        Just(30.0),
        Just(29.97),
        (1u32..240).prop_map(f64::from),
        (0.5f64..240.0)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn random_face_animations_round_trip(fps in fps(), f in frames(TrackKind::Face), name in "[A-Za-z0-9_.\\\\:]{1,12}") {
        let a = Animation { name, face: Some(build(TrackKind::Face, fps, &f)), body: None };
        prop_assert_eq!(rewrite(&a), a);
    }

    #[test]
    fn random_body_animations_round_trip(fps in fps(), f in frames(TrackKind::Body)) {
        let a = Animation { name: "body".into(), face: None, body: Some(build(TrackKind::Body, fps, &f)) };
        prop_assert_eq!(rewrite(&a), a);
    }
}
