//! Streams written bit by bit from the syntax tables of `docs/BITSTREAM.md` §2, decoded, and
//! checked: this pins the decoder to the description rather than to our own encoder.

use fbaview::codec::{self, DecodeOptions, EncodeOptions, ErrorKind};

/// Packs a string of `0`/`1` (other characters are ignored, for readability) into bytes,
/// padding the last byte with zeros.
fn pack(bits: &str) -> Vec<u8> {
    let bits: Vec<u8> = bits.bytes().filter(|b| *b == b'0' || *b == b'1').collect();
    bits.chunks(8)
        .map(|c| {
            let mut byte = 0u8;
            for (i, &b) in c.iter().enumerate() {
                byte |= (b - b'0') << (7 - i);
            }
            byte
        })
        .collect()
}

fn hex32(v: u32) -> String {
    format!("{v:032b}")
}

/// 18 marker bits: the markers of one range table over FAP groups 2-10 when no FAP other than
/// group 2's first member is masked (before members 0, 4, 8, 12 of each group).
fn group2_first_only_minmax(code: &str) -> String {
    // group 2 (16 FAPs): marker, FAP 3's code, then markers before members 4, 8, 12.
    // groups 3-10 (12, 8, 4, 5, 3, 10, 4, 4 FAPs): 3, 2, 1, 2, 1, 3, 1, 1 markers.
    format!("1 {code} 111  111 11 1 11 1 111 1 1")
}

fn decode(bytes: &[u8]) -> codec::Decoded {
    codec::decode(bytes, DecodeOptions::default())
}

#[test]
fn a_hand_built_two_plane_stream() {
    let mut s = String::new();
    s += &hex32(0x0000_01BA); // fba_object_start_code
    // Plane 0: I-plane, FAPs only, 25 fps.
    s += "1 01"; // is_intra, fba_object_mask = 1
    s += "1 00011001 0000 0"; // is_frame_rate, frame_rate 25, seconds 0, frequency_offset 0
    s += "0"; // is_time_code
    s += "0"; // skip_frames
    s += "11111"; // fap_quant 31
    s += "1 00"; // group 1: marker, mask type 0
    s += "1 01 1000000000000000"; // group 2: mask type 1, only FAP 3 (first bit = lowest FAP)
    for _ in 3..=10 {
        s += " 1 00"; // groups 3-10: none
    }
    s += "0 0"; // fba_suggested_gender, fba_object_coding_type (predictive)
    s += "1111"; // is_i_new_max, is_i_new_min, is_p_new_max, is_p_new_min
    s += &group2_first_only_minmax("00001"); // I max code 1: trunc(60/31) = 1
    s += &group2_first_only_minmax("00000"); // I min code 0
    s += &group2_first_only_minmax("00001"); // P max code 1
    s += &group2_first_only_minmax("00001"); // P min code 1
    // The run: a uniform 2-symbol I-model (levels 0..=1); symbol 1 (level 1) narrows to the
    // lower half, renormalising once with a 0; the flush adds 0 and a pending 1.
    s += "0 01";
    // Plane 1: P-plane, FAPs only.
    s += "0 01"; // is_intra, mask
    s += "0"; // skip_frames
    // The run: a uniform 3-symbol P-model (residual levels -1..=1); residual +1 is symbol 2,
    // the bottom third: one renormalisation (0), then the flush (0, 1).
    s += "0 01";
    let mut bytes = pack(&s);
    // next_start_code() stuffing is in the padding: rewrite as 0 then 1s, then the end code.
    let used = s.bytes().filter(|b| *b == b'0' || *b == b'1').count();
    let pad = 8 - used % 8;
    let last = bytes.len() - 1;
    bytes[last] |= ((1u16 << (pad - 1)) - 1) as u8; // 0 then 1s to the boundary
    bytes.extend(0x0000_01B1u32.to_be_bytes());

    let d = decode(&bytes);
    assert!(d.error.is_none(), "{:?}", d.error);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
    assert_eq!(d.planes.len(), 2);
    assert!(d.planes[0].is_intra && !d.planes[1].is_intra);
    assert_eq!(d.frame_rate, Some(25.0));
    assert_eq!(d.planes[0].fap_quant, Some(31));
    let a = d.animation;
    assert_eq!(a.fps(), 25.0);
    // Level 1 at QP 4 x fap_quant 31 = 124; then +1 level = 248.
    assert_eq!(a.frame(0).fap(3), 124.0);
    assert_eq!(a.frame(1).fap(3), 248.0);
    assert_eq!(a.frame(1).fap_set.count(), 1);
}

/// A minimal I-plane: FAPs with every group off, an empty main run (`01`). `temporal` is the
/// temporal header after the 3 plane-header bits.
fn empty_i_plane(temporal: &str) -> String {
    let mut s = format!("1 01 {temporal} 00001");
    for _ in 0..10 {
        s += " 1 00";
    }
    s + " 0 0 0000 01"
}

/// A minimal P-plane with the given skip field.
fn empty_p_plane(skip: &str) -> String {
    format!("0 01 {skip} 01")
}

fn finish(mut s: String) -> Vec<u8> {
    let used = s.bytes().filter(|b| *b == b'0' || *b == b'1').count();
    s += "0";
    for _ in 0..(7 - used % 8) {
        s += "1";
    }
    if used % 8 == 0 {
        s += "1111111"; // aligned: a whole 0x7F byte
    }
    s += &hex32(0x0000_01B1);
    pack(&s)
}

#[test]
fn skip_counts_in_4_bit_chunks_summed_while_15() {
    // I-plane skipping 14, P skipping 15 (1111 0000), P skipping 16 (1111 0001), P skipping 30
    // (1111 1111 0000), last P.
    let s = hex32(0x0000_01BA)
        + &empty_i_plane("1 00011001 0000 0 0 1 1110")
        + &empty_p_plane("1 1111 0000")
        + &empty_p_plane("1 1111 0001")
        + &empty_p_plane("1 1111 1111 0000")
        + &empty_p_plane("0");
    let d = decode(&finish(s));
    assert!(d.error.is_none(), "{:?}", d.error);
    let numbers: Vec<u32> = d.planes.iter().map(|p| p.frame_number).collect();
    let skips: Vec<u64> = d.planes.iter().map(|p| p.skip_frames).collect();
    assert_eq!(skips, vec![14, 15, 16, 30, 0]);
    // The skip count of a plane pushes back the next one.
    assert_eq!(numbers, vec![0, 15, 31, 48, 79]);
}

#[test]
fn time_codes_and_frequency_offset() {
    // 30 fps with frequency_offset: 29.97; time code 01:02:03.
    let s = hex32(0x0000_01BA)
        + &empty_i_plane("1 00011110 0000 1 1 00001 000010 1 000011 0")
        + &empty_p_plane("0");
    let d = decode(&finish(s));
    assert!(d.error.is_none(), "{:?}", d.error);
    let fps = d.frame_rate.unwrap();
    assert!((fps - 30.0 * 1000.0 / 1001.0).abs() < 1e-9, "{fps}");
    let tc = d.planes[0].time_code.unwrap();
    assert_eq!((tc.hours, tc.minutes, tc.seconds), (1, 2, 3));
    assert_eq!(d.planes[0].time_s, 3723.0);
    assert!((d.planes[1].time_s - (3723.0 + 1001.0 / 30000.0)).abs() < 1e-9);
    // Fractional seconds: 12 + 8/16 = 12.5 fps.
    let s = hex32(0x0000_01BA) + &empty_i_plane("1 00001100 1000 0 0 0");
    assert_eq!(decode(&finish(s)).frame_rate, Some(12.5));
    // A time-code marker bit of 0 is an error naming the plane and the bit.
    let s = hex32(0x0000_01BA) + &empty_i_plane("1 00011110 0000 1 1 00001 000010 0 000011 0");
    let e = decode(&finish(s)).error.unwrap();
    assert_eq!(e.kind, ErrorKind::Marker);
    assert_eq!((e.plane, e.bit_offset), (0, 32 + 3 + 14 + 1 + 11));
}

#[test]
fn plane_start_codes_with_stuffing_and_legacy_codes() {
    // The legacy object start code 0x101; before the second plane next_start_code() stuffing
    // (0 then 1s) and the plane start code 0x1BB; before the fourth, aligned stuffing (one 0x7F
    // byte) and the legacy plane start code 0x103.
    let mut s = hex32(0x0000_0101) + &empty_i_plane("1 00011001 0000 0 0 0");
    let used = s.len() - s.matches(' ').count();
    s += "0";
    for _ in 0..(7 - used % 8) {
        s += "1";
    }
    s += &hex32(0x0000_01BB);
    // Two P-planes of 6 and 10 bits end on a byte boundary: the stuffing is a whole 0x7F byte.
    s += &empty_p_plane("0");
    s += &empty_p_plane("1 0000");
    s += "01111111";
    s += &hex32(0x0000_0103);
    s += &empty_p_plane("0");
    let d = decode(&finish(s));
    assert!(d.error.is_none(), "{:?}", d.error);
    assert_eq!(d.planes.len(), 4);
    assert!(d.warnings.is_empty(), "{:?}", d.warnings);
}

#[test]
fn leading_headers_are_skipped_and_other_start_codes_end_the_object() {
    // visual_object_sequence_start_code + profile, visual_object_start_code, then the object,
    // then a 0x1B6 (some other start code) and junk that must not be read.
    let mut bytes = vec![0, 0, 1, 0xB0, 0x63, 0, 0, 1, 0xB5, 0x09];
    let s = hex32(0x0000_01BA) + &empty_i_plane("1 00011001 0000 0 0 0");
    let mut body = pack(&s);
    let used = s.len() - s.matches(' ').count();
    let last = body.len() - 1;
    if !used.is_multiple_of(8) {
        body[last] |= ((1u16 << (7 - used % 8)) - 1) as u8;
    } else {
        body.push(0x7F);
    }
    bytes.extend(body);
    bytes.extend([0, 0, 1, 0xB6, 0xFF, 0xFF]);
    let d = decode(&bytes);
    assert!(d.error.is_none(), "{:?}", d.error);
    assert_eq!(d.planes.len(), 1);
}

#[test]
fn dct_mode_is_refused_with_plane_and_offset() {
    let mut s = hex32(0x0000_01BA) + "1 01 1 00011001 0000 0 0 0 00001";
    for _ in 0..10 {
        s += " 1 00";
    }
    s += " 0 1 0000 01"; // coding type 1
    let d = decode(&finish(s));
    let e = d.error.unwrap();
    assert_eq!(e.kind, ErrorKind::DctNotSupported);
    assert_eq!(e.plane, 0);
    // start code, plane header (3), temporal header (15 + skip bit), fap_quant, 10 groups, gender.
    assert_eq!(e.bit_offset, 32 + 3 + 16 + 5 + 30 + 1);
    assert!(
        e.to_string()
            .contains("DCT-coded FBA (segment mode) is not supported")
    );
    assert!(e.to_string().contains("plane 0, bit offset 87"));
}

#[test]
fn our_encoder_writes_skip_chunks_and_frame_rates_as_specified() {
    use fbaview::anim::{Animation, ParamMask, TrackBuilder, TrackKind};
    let mut b = TrackBuilder::new(TrackKind::Body, 29.97);
    let mut m = ParamMask::EMPTY;
    m.set(37, true);
    for n in [0u32, 15, 31, 48, 79] {
        b.push(n, m, &[n as f32 * 100.0]).unwrap();
    }
    let a = Animation {
        name: "s".into(),
        face: None,
        body: Some(b.finish()),
    };
    let r = codec::encode(&a, &EncodeOptions::default()).unwrap();
    let rate = r.frame_rate;
    assert_eq!(
        (rate.rate, rate.seconds, rate.frequency_offset),
        (30, 0, true)
    );
    let d = decode(&r.bytes);
    let skips: Vec<u64> = d.planes.iter().map(|p| p.skip_frames).collect();
    assert_eq!(skips, vec![14, 15, 16, 30, 0]);
    assert_eq!(r.bytes[..4], [0, 0, 1, 0xBA]);
    assert_eq!(r.bytes[r.bytes.len() - 4..], [0, 0, 1, 0xB1]);
}

mod epf {
    use fbaview::codec::{self, DecodeOptions, EncodeOptions};
    use fbaview::formats::epf::read_epf;
    use std::path::PathBuf;

    fn sample(name: &str) -> fbaview::anim::Animation {
        let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../shared/samples")
            .join(name);
        fbaview::load::load_file(&p).unwrap().animation
    }

    fn list(v: i32) -> String {
        vec![v.to_string(); 66].join(" ")
    }

    /// The overview's default EPF shape: one I-plane with all four range tables, then P-planes.
    fn epf(frames: u32, fqu: u8, fmt: &str, pmax: i32) -> String {
        let mut s = format!(
            "FBM 1\nFFR 0\nISI 1\nFRR 25 0 0\nFQU {fqu}\nFMT {fmt}\nFIX {}\nFIN {}\nFPX {}\nFPN {}\n",
            list(1860),
            list(-1860),
            list(pmax),
            list(-pmax)
        );
        for f in 1..frames {
            s += &format!("FBM 1\nFFR {f}\nISI 0\n");
        }
        s
    }

    #[test]
    fn an_epf_drives_planes_masks_quantiser_and_ranges() {
        let a = sample("xface_anger.fap");
        let text = epf(108, 2, "0 3 3 3 3 3 3 3 3 3", 600);
        let e = read_epf(text.as_bytes(), "t.epf").unwrap().value;
        let r = codec::encode_with_epf(&a, &e, &EncodeOptions::default()).unwrap();
        assert_eq!((r.planes, r.i_planes), (108, 1));
        let d = codec::decode(&r.bytes, DecodeOptions::default());
        assert!(d.error.is_none(), "{:?}", d.error);
        assert_eq!(d.planes[0].fap_quant, Some(2));
        let b = d.animation;
        // The EPF mask overrides the file's: all low-level FAPs, also those the file never set.
        assert_eq!(b.face.as_ref().unwrap().ever_set().count(), 66);
        for i in 0..108 {
            let (x, y) = (a.frame(i), b.frame(i));
            for n in 3..=68 {
                let tol = f32::from(fbaview::standard::fap::fap(n as u8).unwrap().quant_step);
                assert!((x.fap(n) - y.fap(n)).abs() <= tol, "frame {i} FAP {n}");
            }
        }
        // A mask of group 2 only (type 1 with a group mask: FAPs 3 and 4).
        let fmt = format!("0 1 1 1{} 0 0 0 0 0 0 0 0", " 0".repeat(14));
        let text = epf(5, 1, &fmt, 600);
        let e = read_epf(text.as_bytes(), "t.epf").unwrap().value;
        let r = codec::encode_with_epf(&a, &e, &EncodeOptions::default()).unwrap();
        let d = codec::decode(&r.bytes, DecodeOptions::default());
        let set = d.animation.face.unwrap().ever_set();
        assert_eq!(set.iter().collect::<Vec<_>>(), vec![2, 3]);
    }

    #[test]
    fn a_p_range_too_small_fails_naming_the_plane() {
        let a = sample("greta_cpp_bari21_1.fap");
        let text = epf(408, 1, "0 3 3 3 3 3 3 3 3 3", 60);
        let e = read_epf(text.as_bytes(), "t.epf").unwrap().value;
        let err = codec::encode_with_epf(&a, &e, &EncodeOptions::default()).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("EPF plane "), "{msg}");
        assert!(msg.contains("AR coding out of range"), "{msg}");
        assert!(msg.contains("FPX/BPX") || msg.contains("FPN/BPN"), "{msg}");
    }

    #[test]
    fn epf_errors() {
        let a = sample("xface_test.fap");
        for (text, needle) in [
            ("FBM 1\nFFR 0\nISI 0\n", "before any I-plane"),
            ("FBM 1\nISI 1\n", "needs FFR"),
            ("FBM 2\nBFR 0\nISI 1\n", "no .bap file"),
            (
                "FBM 1\nFFR 0\nISI 1\nCDM 1\n",
                "DCT-coded FBA (segment mode) is not supported",
            ),
        ] {
            let e = read_epf(text.as_bytes(), "t.epf").unwrap().value;
            let err = codec::encode_with_epf(&a, &e, &EncodeOptions::default()).unwrap_err();
            assert!(err.to_string().contains(needle), "{text}: {err}");
        }
    }
}

#[test]
fn a_frame_rate_of_zero_is_ignored_with_a_warning() {
    // frame_rate 0, seconds 0: the track keeps the default 30 fps (found by fuzzing: a track
    // with 0 fps could not be written as text).
    let s = hex32(0x0000_01BA) + &empty_i_plane("1 00000000 0000 0 0 0");
    let d = decode(&finish(s));
    assert!(d.error.is_none(), "{:?}", d.error);
    assert_eq!(d.frame_rate, None);
    assert_eq!(d.animation.fps(), 30.0);
    assert!(
        d.warnings[0].contains("frame rate 0 sent"),
        "{:?}",
        d.warnings
    );
}
