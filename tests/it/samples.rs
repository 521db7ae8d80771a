//! Every real file in `../shared/samples/` loads, with frame counts, rates and values read by
//! hand from the files.

use crate::common;

use common::{all_samples, load};
use fbaview::anim::Track;

fn face(name: &str) -> (Track, fbaview::load::LoadedFile) {
    let f = load(name);
    (f.animation.face.clone().expect("face track"), f)
}

fn body(name: &str) -> (Track, fbaview::load::LoadedFile) {
    let f = load(name);
    (f.animation.body.clone().expect("body track"), f)
}

fn has_warning(f: &fbaview::load::LoadedFile, needle: &str) -> bool {
    f.warnings.iter().any(|w| w.message.contains(needle))
}

#[test]
fn every_sample_loads() {
    let samples = all_samples();
    assert_eq!(samples.len(), 14, "{samples:?}");
    for p in samples {
        let f = fbaview::load::load_file(&p).unwrap_or_else(|e| panic!("{e}"));
        let a = &f.animation;
        assert!(a.face.is_some() != a.body.is_some(), "{}", p.display());
        // Every frame of the grid samples without trouble.
        for i in 0..a.frame_count() {
            let fr = a.frame(i);
            assert!(fr.faps.iter().chain(fr.baps.iter()).all(|v| v.is_finite()));
        }
    }
}

#[test]
fn xface_anger() {
    let (t, f) = face("xface_anger.fap");
    assert_eq!((t.len(), t.fps()), (108, 25.0));
    assert_eq!(f.source.version.as_deref(), Some("2.1"));
    assert_eq!(
        f.animation.name,
        r"C:\Users\balci\Work\FACE\exml2fap\files\TempFile"
    );
    assert!(f.warnings.is_empty(), "{:?}", f.warnings);
    // Line 103: "50 82 -83 -215 56 56 ..." with FAPs 3-20, 23-26, 31-42, 48-60, 63 set.
    let fr = f.animation.frame(50);
    assert_eq!(fr.fap(3), 82.0);
    assert_eq!(fr.fap(5), -215.0);
    assert_eq!(fr.fap(19), -100.0);
    assert_eq!(fr.fap(25), -1013.0);
    assert_eq!(fr.fap(48), 1237.0);
    assert_eq!(fr.fap(49), -3484.0);
    assert_eq!(fr.fap(50), -1493.0);
    assert_eq!(fr.fap(63), 0.0);
    assert!(!fr.fap_set.get(20), "FAP 21 is never set");
    // Frame 0 (line 3): FAP 5 = 10.
    assert_eq!(f.animation.frame(0).fap(5), 10.0);
}

#[test]
fn xface_test() {
    let (t, f) = face("xface_test.fap");
    assert_eq!((t.len(), t.fps()), (43, 25.0));
    // The mask line sets FAPs 3-20, 23-26, 31-42, 48-60 and 63: 48 FAPs (docs/SAMPLES.md; an
    // earlier description counted 52).
    assert_eq!(t.ever_set().count(), 48);
    assert!(f.warnings.is_empty());
}

#[test]
fn greta_cpp_bari21_1_crlf() {
    let (t, f) = face("greta_cpp_bari21_1.fap");
    assert_eq!((t.len(), t.fps()), (408, 25.0));
    // Line 101, frame 49.
    let fr = f.animation.frame(49);
    assert_eq!(fr.fap(3), 69.0);
    assert_eq!(fr.fap(12), -78.0);
    assert_eq!(fr.fap(16), 27.0);
    assert_eq!(fr.fap(23), 9744.0);
    assert_eq!(fr.fap(44), 310.0);
    assert_eq!(fr.fap(48), -5258.0);
    // The largest eyeball yaw of the file (docs/SAMPLES.md: 3827 and beyond +-1860).
    let max_yaw = (0..408)
        .map(|i| f.animation.frame(i).fap(23).abs())
        .fold(0.0f32, f32::max);
    assert!(max_yaw > 1860.0, "{max_yaw}");
}

#[test]
fn greta_cpp_empty_fap() {
    let (t, f) = face("greta_cpp_empty.fap");
    assert_eq!((t.len(), t.fps()), (1, 25.0));
    assert_eq!(f.animation.name, "empty");
    assert!(t.frame(0).mask.is_empty());
    assert!(t.frame(0).values.is_empty());
}

#[test]
fn semaine_noheader() {
    let (t, f) = face("semaine_example2_noheader.fap");
    assert_eq!((t.len(), t.fps()), (50, 25.0));
    assert!(has_warning(&f, "no header"));
    assert_eq!(f.source.version, None);
    assert_eq!(f.animation.name, "semaine_example2_noheader");
    assert_eq!(t.distinct_masks(), 2);
    // Line 4, frame 1: "1 125 -20 -168 ...".
    let fr = f.animation.frame(1);
    assert_eq!((fr.fap(3), fr.fap(4), fr.fap(5)), (125.0, -20.0, -168.0));
    // Line 52, frame 25 (new mask): FAP 3 = 127, FAP 18 = 128, FAP 43 = 445.
    let fr = f.animation.frame(25);
    assert_eq!((fr.fap(3), fr.fap(18), fr.fap(43)), (127.0, 128.0, 445.0));
    // FAP 19 is not in frame 25's mask: it keeps its frame-24 value.
    assert!(!fr.fap_active.get(18));
    assert_eq!(fr.fap(19), f.animation.frame(24).fap(19));
}

#[test]
fn greta_java_69_entry_mask_and_one_token_viseme() {
    let (t, f) = face("greta_java_UniqueId_214.fap");
    assert_eq!((t.len(), t.fps()), (1, 25.0));
    assert_eq!(f.source.mask_len, Some(69));
    assert!(has_warning(&f, "69-entry"));
    assert!(has_warning(&f, "one value each"));
    let fr = f.animation.frame(0);
    assert!(fr.fap_active.get(0));
    assert_eq!(fr.viseme.select1, 0);
    assert_eq!(fr.viseme.blend, 63);
}

#[test]
fn greta_cpp_walk_169_entry_masks_remapped() {
    let (t, f) = body("greta_cpp_walk.0.bap");
    assert_eq!((t.len(), t.fps()), (120, 3.0));
    assert_eq!(f.source.mask_len, Some(169));
    assert!(has_warning(&f, "169-entry"));
    assert!(has_warning(&f, "implausibly low"));
    assert_eq!(t.ever_set().count(), 169);
    // Line 3, frame 0: "0 -284 11196 -1429 24928 ..." = old (and new) BAPs 1, 2, 3, 4.
    let fr = f.animation.frame(0);
    assert_eq!(
        (fr.bap(1), fr.bap(2), fr.bap(3), fr.bap(4)),
        (-284.0, 11196.0, -1429.0, 24928.0)
    );
    // Old BAPs 48.. are fingers (new 125..), old 98.. the spine (new 51..): skullbase never set.
    assert!(!fr.bap_set.get(47) && fr.bap_set.get(124) && fr.bap_set.get(50));
    // Values follow the entries, not the new numbers: line 3's old 100, 119 and 156 (the 101st,
    // 120th and 157th values) are vc1_tilt, vt1_roll and vl1_torsion (old n -> new n - 47).
    assert_eq!(
        (fr.bap(53), fr.bap(72), fr.bap(109)),
        (3300.0, 6705.0, -6600.0)
    );
}

#[test]
fn greta_cpp_empty_bap() {
    let (t, f) = body("greta_cpp_empty.bap");
    assert_eq!((t.len(), t.fps()), (15, 25.0));
    let fr = f.animation.frame(0);
    // Mask line 2 sets old BAPs 32..=97; line 3 starts "0 -335 -357 12257".
    assert_eq!(
        (fr.bap(32), fr.bap(33), fr.bap(34)),
        (-335.0, -357.0, 12257.0)
    );
    // Old 48 maps to new 125 (l_pinky1_flexion): the 17th value, -155690.
    assert_eq!(fr.bap(125), -155690.0);
}

#[test]
fn greta_java_salutation_295_entries_wrong_count_late_start() {
    let (t, f) = body("greta_java_Salutation_1.bap");
    assert_eq!(t.len(), 163);
    assert_eq!(t.fps(), 25.0);
    assert_eq!(t.number_range(), Some((4, 166)));
    assert_eq!(f.source.mask_len, Some(295));
    assert_eq!(f.source.header_frames, Some(1));
    assert!(has_warning(&f, "header says 1 frames but the file has 163"));
    // Before frame 4 nothing is set.
    assert!(f.animation.frame(3).bap_set.is_empty());
    // Line 101 is frame 53: "53 -18136 -49897 355 -6214".
    let fr = f.animation.frame(53);
    assert_eq!(
        (fr.bap(32), fr.bap(33), fr.bap(34), fr.bap(35)),
        (-18136.0, -49897.0, 355.0, -6214.0)
    );
}

#[test]
fn vreng_hi_32_with_186_entries() {
    let (t, f) = body("hi.bap");
    assert_eq!((t.len(), t.fps()), (49, 15.0));
    assert_eq!(f.source.version.as_deref(), Some("3.2"));
    assert_eq!(f.source.mask_len, Some(186));
    assert_eq!(f.animation.name, "hello.bap");
    assert_eq!(t.distinct_masks(), 4);
    // Line 3, frame 0: BAPs 32..=39 then 42..=47, 69..=71, 184..=186.
    let fr = f.animation.frame(0);
    assert_eq!(
        (fr.bap(32), fr.bap(36), fr.bap(39)),
        (4167.0, 67744.0, 3678.0)
    );
    assert_eq!(fr.bap(186), 17.0);
}

#[test]
fn vreng_bye_clap_bof_show() {
    let (t, _) = body("bye.bap");
    assert_eq!((t.len(), t.fps(), t.distinct_masks()), (171, 15.0, 22));
    let (t, f) = body("clap.bap");
    assert_eq!((t.len(), t.fps(), t.distinct_masks()), (59, 30.0, 8));
    // Line 63, frame 30.
    let fr = f.animation.frame(30);
    assert_eq!(
        (fr.bap(32), fr.bap(39), fr.bap(43)),
        (13159.0, 62266.0, 21443.0)
    );
    // All finger flexions negative on both hands (docs/SAMPLES.md).
    assert_eq!((fr.bap(131), fr.bap(132)), (-34906.0, -34906.0));
    let (t, _) = body("bof.bap");
    assert_eq!((t.len(), t.fps(), t.distinct_masks()), (59, 30.0, 24));
    let (t, f) = body("show.bap");
    assert_eq!((t.len(), t.fps(), t.distinct_masks()), (10, 10.0, 2));
    // r_shoulder_flexion ramps by 17453 per frame up to 157079.
    assert_eq!(f.animation.frame(1).bap(33), 17453.0);
    assert_eq!(f.animation.frame(9).bap(33), 157079.0);
}
