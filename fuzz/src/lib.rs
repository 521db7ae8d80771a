//! The checks the fuzz targets run, shared with `tests/fuzz_regressions.rs` (which includes this
//! file with `#[path]`), so that a saved crash input is replayed through exactly the same logic
//! without libFuzzer.
//!
//! Each `check_*` function reads the input; on `Ok` it exercises the model and checks the
//! round trip (write, re-read, compare; and that writing the re-read value gives the same
//! bytes). It panics only when an invariant is broken; a reader error is returned, never a
//! panic.

use fbaview::anim::{Animation, BapAngleUnit};
use fbaview::formats::{self, Loaded, bap, epf, fap};
use fbaview::load::LoadedFile;
use fbaview::report::{self, FrameRange};

/// At most this many frames are sampled with `Animation::frame` per input.
const FRAMES_TO_SAMPLE: u64 = 8;

/// The file names the readers are given (they only appear in messages and in the sequence name
/// of a header-less file).
pub const FAP_NAME: &str = "fuzz.fap";
pub const BAP_NAME: &str = "fuzz.bap";
pub const EPF_NAME: &str = "fuzz.epf";

/// Reads `data` as `.fap`; on success exercises the model and checks the `.fap` round trip.
pub fn check_fap(data: &[u8]) -> Result<Loaded<Animation>, formats::Error> {
    let loaded = fap::read_fap(data, FAP_NAME)?;
    exercise(&loaded, FAP_NAME);
    if loaded.value.face.is_some() {
        round_trip(
            &loaded.value,
            "fap",
            |a, w| fap::write_fap(a, w),
            |d| fap::read_fap(d, FAP_NAME),
        );
    }
    Ok(loaded)
}

/// Reads `data` as `.bap`; on success exercises the model and checks the `.bap` round trip.
pub fn check_bap(data: &[u8]) -> Result<Loaded<Animation>, formats::Error> {
    let loaded = bap::read_bap(data, BAP_NAME)?;
    exercise(&loaded, BAP_NAME);
    if loaded.value.body.is_some() {
        round_trip(
            &loaded.value,
            "bap",
            |a, w| bap::write_bap(a, w),
            |d| bap::read_bap(d, BAP_NAME),
        );
    }
    Ok(loaded)
}

/// Reads `data` as `.epf`; on success checks the `.epf` round trip.
pub fn check_epf(data: &[u8]) -> Result<Loaded<epf::EncoderParams>, formats::Error> {
    let loaded = epf::read_epf(data, EPF_NAME)?;
    let params = &loaded.value;
    let mut out = Vec::new();
    epf::write_epf(params, &mut out).expect("writing .epf to a Vec cannot fail");
    let again = match epf::read_epf(&out[..], "roundtrip.epf") {
        Ok(l) => l.value,
        Err(e) => panic!(
            "the written .epf does not read back: {e}\n--- written ---\n{}",
            String::from_utf8_lossy(&out)
        ),
    };
    assert_eq!(
        *params,
        again,
        "the .epf round trip changed the parameters\n--- written ---\n{}",
        String::from_utf8_lossy(&out)
    );
    let mut out2 = Vec::new();
    epf::write_epf(&again, &mut out2).expect("writing .epf to a Vec cannot fail");
    assert!(out == out2, "writing the re-read .epf gave different bytes");
    Ok(loaded)
}

/// Write `anim`, read it back, and compare: the animations must be equal and writing the re-read
/// animation must give the same bytes.
fn round_trip(
    anim: &Animation,
    ext: &str,
    write: impl Fn(&Animation, &mut Vec<u8>) -> Result<(), formats::Error>,
    read: impl Fn(&[u8]) -> Result<Loaded<Animation>, formats::Error>,
) {
    let mut out = Vec::new();
    if let Err(e) = write(anim, &mut out) {
        panic!("writing .{ext} to a Vec failed: {e}");
    }
    let again = match read(&out) {
        Ok(l) => l.value,
        Err(e) => panic!(
            "the written .{ext} does not read back: {e}\n--- written (first 4000 bytes) ---\n{}",
            String::from_utf8_lossy(&out[..out.len().min(4000)])
        ),
    };
    if *anim != again {
        panic!(
            "the .{ext} round trip changed the animation\n--- before ---\n{}\n--- after ---\n{}\n\
             --- written (first 4000 bytes) ---\n{}",
            describe(anim),
            describe(&again),
            String::from_utf8_lossy(&out[..out.len().min(4000)])
        );
    }
    let mut out2 = Vec::new();
    if let Err(e) = write(&again, &mut out2) {
        panic!("writing the re-read .{ext} failed: {e}");
    }
    assert!(
        out == out2,
        "writing the re-read .{ext} gave different bytes"
    );
}

/// A short description of an animation for failure messages (the full `Debug` of a large
/// track would be unreadable).
fn describe(a: &Animation) -> String {
    let mut s = format!("name {:?}", a.name);
    for (what, t) in [("face", &a.face), ("body", &a.body)] {
        if let Some(t) = t {
            s += &format!(
                "\n{what}: {:?} fps {} frames {}",
                t.kind(),
                t.fps(),
                t.len()
            );
            for f in t.frames().take(4) {
                s += &format!(
                    "\n  frame {} mask {:?} values {:?}",
                    f.number,
                    f.mask,
                    &f.values[..f.values.len().min(16)]
                );
            }
        }
    }
    s
}

/// Calls the model and the reports on a loaded animation (nothing is checked but that they do
/// not panic, and a few cheap consistency rules).
fn exercise(loaded: &Loaded<Animation>, file: &str) {
    let anim = &loaded.value;
    let n = anim.frame_count();
    let fps = anim.fps();
    assert!(fps > 0.0 && fps.is_finite(), "fps {fps}");
    let duration = anim.duration();
    assert!(duration >= 0.0, "duration {duration}");
    let mut frames: Vec<u64> = (0..n.min(FRAMES_TO_SAMPLE / 2)).collect();
    frames.extend([n / 2, n.saturating_sub(1), n, n.saturating_add(1), u64::MAX]);
    for i in frames {
        let f = anim.frame(i);
        // What is active in a frame has been set by then.
        assert!(
            f.fap_active.union(&f.fap_set) == f.fap_set,
            "frame {i}: active FAPs not in the set FAPs"
        );
        assert!(
            f.bap_active.union(&f.bap_set) == f.bap_set,
            "frame {i}: active BAPs not in the set BAPs"
        );
    }
    for t in [
        -1.0,
        0.0,
        1.0 / fps,
        duration / 2.0,
        duration,
        duration + 1.0,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        1e300,
    ] {
        let _ = anim.sample(t);
    }
    let lf = LoadedFile {
        path: file.into(),
        animation: anim.clone(),
        source: loaded.source.clone(),
        warnings: loaded.warnings.clone(),
    };
    for unit in [BapAngleUnit::Rad1e5, BapAngleUnit::PiRad1e5] {
        let info = report::file_info(&lf, unit);
        let _ = info.to_text();
        serde_json::to_string(&info).expect("FileInfo serialises");
    }
    let range = FrameRange {
        first: 0,
        last: Some(3),
    };
    let json = report::dump_json(anim, range);
    serde_json::to_string(&json).expect("dump serialises");
    let mut text = Vec::new();
    report::dump_text(anim, range, &mut text).expect("dump_text to a Vec");
    for w in &loaded.warnings {
        let _ = w.to_string();
    }
}
