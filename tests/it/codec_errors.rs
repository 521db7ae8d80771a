//! Broken streams: truncation, flipped bits, garbage, wrong start codes. The decoder never
//! panics or hangs, names the plane and bit offset, and keeps every plane decoded before.

use crate::common;

use std::process::Command;

use fbaview::codec::{self, DecodeOptions, EncodeOptions, ErrorKind};
use proptest::prelude::*;

fn encoded(name: &str) -> Vec<u8> {
    let a = fbaview::load::load_file(&common::sample(name))
        .unwrap()
        .animation;
    codec::encode(&a, &EncodeOptions::default()).unwrap().bytes
}

fn decode(b: &[u8]) -> codec::Decoded {
    codec::decode(b, DecodeOptions::default())
}

#[test]
fn truncation_keeps_the_planes_before_and_names_the_plane() {
    for name in ["xface_test.fap", "clap.bap"] {
        let full = encoded(name);
        let reference = decode(&full);
        assert!(reference.error.is_none());
        let n = reference.planes.len();
        for cut in 4..full.len() - 4 {
            let d = decode(&full[..cut]);
            let kept = d.planes.len();
            assert!(kept <= n, "{name} cut {cut}");
            // Every kept plane is exactly the one of the full stream.
            assert_eq!(&d.planes[..], &reference.planes[..kept], "{name} cut {cut}");
            match &d.error {
                Some(e) => {
                    assert_eq!(e.plane, kept, "{name} cut {cut}: {e}");
                    assert!(e.bit_offset <= cut as u64 * 8, "{name} cut {cut}: {e}");
                    assert!(
                        matches!(
                            e.kind,
                            ErrorKind::Truncated
                                | ErrorKind::Arith
                                | ErrorKind::Marker
                                | ErrorKind::HighLevelRange { .. }
                        ),
                        "{name} cut {cut}: {e}"
                    );
                }
                // Cut between planes or in the end code: all complete planes, and a warning.
                None => {
                    assert!(!d.warnings.is_empty() || kept == n, "{name} cut {cut}");
                }
            }
            // The values of the kept frames equal the full decode's.
            let (a, b) = (&reference.animation, &d.animation);
            for p in &d.planes {
                let i = u64::from(p.frame_number);
                assert_eq!(
                    a.frame(i).faps,
                    b.frame(i).faps,
                    "{name} cut {cut} frame {i}"
                );
                assert_eq!(
                    a.frame(i).baps,
                    b.frame(i).baps,
                    "{name} cut {cut} frame {i}"
                );
            }
        }
    }
}

#[test]
fn wrong_start_codes_and_garbage() {
    let e = decode(b"").error.unwrap();
    assert_eq!(
        (e.plane, e.bit_offset, e.kind),
        (0, 0, ErrorKind::NoStartCode)
    );
    let e = decode(&[0, 0, 1, 0xB5, 1, 2, 3, 4, 5]).error.unwrap();
    assert_eq!(e.kind, ErrorKind::NoStartCode);
    assert!(e.to_string().contains("not an FBA stream"));
    // An .fap text file is not a stream.
    let text = std::fs::read(common::sample("xface_test.fap")).unwrap();
    assert_eq!(decode(&text).error.unwrap().kind, ErrorKind::NoStartCode);
}

#[test]
fn absurd_skip_counts_are_bounded_by_the_input() {
    // An I-plane whose skip field is followed by 100 kB of 1111 chunks: the loop ends with the
    // data, as a truncated plane, without allocating for the count.
    let mut b = encoded("xface_test.fap")[..4].to_vec();
    b.push(0b1010_0000); // is_intra 1, mask 01, is_frame_rate 0, is_time_code 0, skip 0
    b.truncate(4);
    let mut bits = vec![0b1010_0111u8]; // 1 01 0 0 1 then 1111 chunks
    bits.extend(std::iter::repeat_n(0xFF, 100_000));
    b.extend(bits);
    let d = decode(&b);
    let e = d.error.unwrap();
    assert_eq!((e.plane, e.kind), (0, ErrorKind::Truncated));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn flipped_bits_never_panic(flips in prop::collection::vec(any::<usize>(), 1..4)) {
        let mut b = encoded("xface_anger.fap");
        let reference = decode(&b);
        for f in &flips {
            let bit = f % (b.len() * 8);
            b[bit / 8] ^= 0x80 >> (bit % 8); // MSB first, as bit offsets count
        }
        let d = decode(&b);
        if let Some(e) = &d.error {
            prop_assert_eq!(e.plane, d.planes.len());
        }
        // Planes before the first flipped bit decode as before.
        let first = flips.iter().map(|f| (f % (b.len() * 8)) as u64).min().unwrap();
        for (p, q) in d.planes.iter().zip(&reference.planes) {
            // (Judged by the unflipped plane: a flip inside it may make the flipped decode end
            // early, before the flip.)
            if q.bit_offset + q.bits < first {
                prop_assert_eq!(p, q);
            }
        }
    }

    #[test]
    fn garbage_never_panics(mut data in prop::collection::vec(any::<u8>(), 0..2000), at in any::<usize>()) {
        // With and without a start code somewhere inside.
        let _ = decode(&data);
        if !data.is_empty() {
            let i = at % data.len();
            data.splice(i..i, [0u8, 0, 1, 0xBA]);
        }
        let d = decode(&data);
        if let Some(e) = &d.error {
            prop_assert_eq!(e.plane, d.planes.len());
        }
    }
}

#[test]
fn the_cli_dumps_what_was_decoded_and_reports_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let full = encoded("xface_anger.fap");
    let path = dir.path().join("cut.fba");
    std::fs::write(&path, &full[..full.len() / 2]).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .args(["dump", path.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("cut.fba: plane "), "{stderr}");
    assert!(stderr.contains(", bit offset "), "{stderr}");
    assert!(stderr.contains("truncated"), "{stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let frames = v["frames"].as_array().unwrap();
    assert!(frames.len() > 10 && frames.len() < 108, "{}", frames.len());
    // info also describes the planes before the error, then fails.
    let out = Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .args(["info", path.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stdout).contains("stream "));
}
