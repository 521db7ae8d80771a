//! The variants of `docs/BITSTREAM.md` §8 and `docs/SAMPLES.md`, each in a small hand-written file.

use fbaview::formats::{bap, fap};

fn mask68(set: &[usize]) -> String {
    (1..=68)
        .map(|n| if set.contains(&n) { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ")
}

fn maskn(n: usize, set: &[usize]) -> String {
    (1..=n)
        .map(|i| if set.contains(&i) { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ")
}

fn read_fap(s: &str) -> fbaview::formats::Loaded<fbaview::anim::Animation> {
    fap::read_fap(s.as_bytes(), "v.fap").unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn crlf_comments_anywhere_and_float_values() {
    let m = mask68(&[3, 4]);
    let s = format!(
        "# leading comment\r\n2.1 name 25.0 2\r\n# between\r\n{m}\r\n\r\n# inside a frame\r\n0 10.5 -3\r\n{m}\r\n1 +7 2e2\r\n# trailing\r\n"
    );
    let l = read_fap(&s);
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let a = l.value;
    assert_eq!(a.fps(), 25.0);
    assert_eq!((a.frame(0).fap(3), a.frame(0).fap(4)), (10.5, -3.0));
    assert_eq!((a.frame(1).fap(3), a.frame(1).fap(4)), (7.0, 200.0));
}

#[test]
fn non_finite_values_are_clamped_with_a_positioned_warning() {
    let m = mask68(&[3, 4, 5]);
    let l = read_fap(&format!("2.1 x 25 1\n{m}\n0 inf -1.#INF00 nan\n"));
    let f = l.value.frame(0);
    // FAP 3 open_jaw: I range 1080 x step 4; FAP 4: 600 x 2.
    assert_eq!((f.fap(3), f.fap(4), f.fap(5)), (4320.0, -1200.0, 0.0));
    assert_eq!(l.warnings.len(), 3);
    assert_eq!(l.warnings[0].pos.to_string(), "3:3");
    assert!(
        l.warnings[0]
            .message
            .contains("FAP 3 open_jaw is `inf`; clamped to 4320")
    );
    assert_eq!(l.warnings[2].pos.to_string(), "3:17");
}

#[test]
fn skipped_frames_and_wrong_header_count_warn_and_the_data_wins() {
    let m = mask68(&[3]);
    let l = read_fap(&format!("2.1 x 10 7\n{m}\n0 1\n{m}\n4 2\n{m}\n4 3\n"));
    let msgs: Vec<String> = l
        .warnings
        .iter()
        .map(|w| format!("{}: {}", w.pos, w.message))
        .collect();
    assert!(
        msgs.iter()
            .any(|m| m.starts_with("5:1: frame numbers skip from 0 to 4")),
        "{msgs:?}"
    );
    assert!(
        msgs.iter()
            .any(|m| m.starts_with("7:1: frame number 4 does not follow 4; read as 5")),
        "{msgs:?}"
    );
    assert!(
        msgs.iter()
            .any(|m| m.contains("header says 7 frames but the file has 3")),
        "{msgs:?}"
    );
    let a = l.value;
    assert_eq!(a.face.as_ref().unwrap().len(), 3);
    // Frames 1..3 hold frame 0's value.
    assert_eq!(a.frame(3).fap(3), 1.0);
    assert_eq!(a.frame(4).fap(3), 2.0);
    assert_eq!(a.frame(5).fap(3), 3.0);
    assert_eq!(a.frame_count(), 6);
}

#[test]
fn viseme_and_expression_as_4_and_6_values() {
    let m = mask68(&[1, 2, 3]);
    let l = read_fap(&format!(
        "2.1 x 25 1\n{m}\n0 1 10 20 0 3 40 6 63 0 1 -100\n"
    ));
    let f = l.value.frame(0);
    assert_eq!(
        (
            f.viseme.select1,
            f.viseme.select2,
            f.viseme.blend,
            f.viseme.def
        ),
        (1, 10, 20, false)
    );
    let e = f.expression;
    assert_eq!(
        (
            e.select1,
            e.intensity1,
            e.select2,
            e.intensity2,
            e.init_face,
            e.def
        ),
        (3, 40, 6, 63, false, true)
    );
    assert_eq!(f.fap(3), -100.0);
}

#[test]
fn viseme_and_expression_as_one_value_each() {
    let m = mask68(&[1, 2, 3]);
    let l = read_fap(&format!("2.1 x 25 1\n{m}\n0 7 2 -100\n"));
    let f = l.value.frame(0);
    assert_eq!((f.viseme.select1, f.viseme.blend), (7, 63));
    assert_eq!((f.expression.select1, f.expression.intensity1), (2, 63));
    assert_eq!(f.fap(3), -100.0);
    assert_eq!(l.warnings.len(), 1);
}

#[test]
fn high_level_fields_out_of_range_are_clamped() {
    let m = mask68(&[1]);
    let l = read_fap(&format!("2.1 x 25 1\n{m}\n0 20 2.6 99 1\n"));
    let v = l.value.frame(0).viseme;
    assert_eq!((v.select1, v.select2, v.blend, v.def), (14, 3, 63, true));
    assert_eq!(l.warnings.len(), 3, "{:?}", l.warnings);
}

#[test]
fn header_name_with_blanks_and_float_fps() {
    let m = mask68(&[3]);
    let l = read_fap(&format!("2.2 my face take 2 29.97 1\n{m}\n0 5\n"));
    assert_eq!(l.value.name, "my face take 2");
    assert_eq!(l.value.fps(), 29.97);
    assert_eq!(l.source.version.as_deref(), Some("2.2"));
}

#[test]
fn bap_masks_of_186_188_296_295_and_169_entries() {
    for (n, version) in [
        (186, "3.1"),
        (188, "3.1"),
        (296, "3.2"),
        (295, "2.1"),
        (169, "0.0"),
    ] {
        let s = format!("{version} x 25 1\n{}\n0 111 222\n", maskn(n, &[1, n]));
        let l = bap::read_bap(s.as_bytes(), "v.bap").unwrap();
        assert_eq!(l.source.mask_len, Some(n));
        let f = l.value.frame(0);
        assert_eq!(f.bap(1), 111.0, "{n}");
        // The last entry: BAP n, except for the old 169 set, whose entry 169 is vl5_tilt (122).
        let last = if n == 169 { 122 } else { n };
        assert_eq!(f.bap(last), 222.0, "{n}");
        assert_eq!(l.value.body.as_ref().unwrap().ever_set().count(), 2);
    }
}

#[test]
fn version_does_not_decide_the_mask_length() {
    // A 3.2 header with 186-entry masks, as VREng writes.
    let s = format!("3.2 x 15 1\n{}\n0 5\n", maskn(186, &[39]));
    let l = bap::read_bap(s.as_bytes(), "v.bap").unwrap();
    assert_eq!(l.source.mask_len, Some(186));
    assert_eq!(l.value.frame(0).bap(39), 5.0);
}

#[test]
fn empty_frames_with_only_a_frame_number() {
    let s = format!(
        "3.1 x 25 3\n{}\n0 5\n{}\n1\n{}\n2 7\n",
        maskn(186, &[39]),
        maskn(186, &[]),
        maskn(186, &[39])
    );
    let l = bap::read_bap(s.as_bytes(), "v.bap").unwrap();
    let a = l.value;
    assert_eq!(a.frame(1).bap(39), 5.0);
    assert!(a.frame(1).bap_active.is_empty());
    assert_eq!(a.frame(2).bap(39), 7.0);
}
