//! The checks the fuzz targets run, shared with `tests/it/fuzz_regressions.rs` (which includes this
//! file with `#[path]`), so that a saved crash input is replayed through exactly the same logic
//! without libFuzzer.
//!
//! Each `check_*` function reads the input (twice: whole, and through a small buffer, which must
//! agree); on `Ok` it exercises the model and the reports and checks the round trip (write,
//! re-read, compare; from the second write on the bytes must be a fixpoint). It panics only when
//! an invariant is broken; a reader error is returned, never a panic.

use fbaview::anim::{Animation, BapAngleUnit};
use fbaview::codec;
use fbaview::formats::{self, Loaded, bap, epf, fap};
use fbaview::load::{self, LoadError, LoadOptions, LoadedFile};
use fbaview::report::{self, FrameRange};

/// At most this many frames are sampled with `Animation::frame` per input.
const FRAMES_TO_SAMPLE: u64 = 8;

/// The file names the readers are given (they only appear in messages and in the sequence name
/// of a header-less file).
pub const FAP_NAME: &str = "fuzz.fap";
pub const BAP_NAME: &str = "fuzz.bap";
pub const EPF_NAME: &str = "fuzz.epf";
pub const FBA_NAME: &str = "fuzz.fba";

/// Reads `data` as `.fap`; on success exercises the model and checks the `.fap` round trip.
pub fn check_fap(data: &[u8]) -> Result<Loaded<Animation>, formats::Error> {
    let small = fap::read_fap(small_buffer(data), FAP_NAME);
    let loaded = same_result("fap", fap::read_fap(data, FAP_NAME), small)?;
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
    let small = bap::read_bap(small_buffer(data), BAP_NAME);
    let loaded = same_result("bap", bap::read_bap(data, BAP_NAME), small)?;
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
    let small = epf::read_epf(small_buffer(data), EPF_NAME);
    let loaded = same_result("epf", epf::read_epf(data, EPF_NAME), small)?;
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

/// Decodes `data` as an `.fba` stream (through `load::load_fba`, as the CLI does); whatever was
/// decoded (all of it, or the planes before an error) is exercised, must export to `.fap` /
/// `.bap` and read back equal (as `convert` would write it), and must re-encode without the
/// encoder's self-check failing. Returns the bitstream error, if any.
pub fn check_fba(data: &[u8]) -> Option<String> {
    let opts = LoadOptions::default();
    let (lf, error) = match load::load_fba(data, std::path::Path::new(FBA_NAME), &opts) {
        Ok(lf) => (lf, None),
        Err(LoadError::Bitstream { partial, error, .. }) => (*partial, Some(error.to_string())),
        Err(e) => panic!("load_fba gave an error other than a bitstream error: {e}"),
    };
    exercise_file(&lf);
    let anim = &lf.animation;
    if anim.face.is_some() {
        round_trip(
            &anim_part(anim, true),
            "fap",
            |a, w| fap::write_fap(a, w),
            |d| fap::read_fap(d, "decoded.fap"),
        );
    }
    if anim.body.is_some() {
        round_trip(
            &anim_part(anim, false),
            "bap",
            |a, w| bap::write_bap(a, w),
            |d| bap::read_bap(d, "decoded.bap"),
        );
    }
    match codec::encode(anim, &codec::EncodeOptions::default()) {
        Ok(report) => {
            let again = codec::decode(&report.bytes, codec::DecodeOptions::default());
            if let Some(e) = again.error {
                panic!("the re-encoded stream does not decode: {e}");
            }
        }
        // `FBAVIEW_FUZZ_IGNORE_VERIFY=1` looks past encoder self-check failures (a known open
        // bug) to find other ones; the regression test never sets it.
        Err(e @ codec::encode::EncodeError::Verify(_))
            if std::env::var_os("FBAVIEW_FUZZ_IGNORE_VERIFY").is_none() =>
        {
            panic!("re-encoding: {e}")
        }
        Err(_) => {}
    }
    error
}

/// The face or the body track of `anim` alone: what `.fap` / `.bap` export writes, to compare
/// with what reads back.
fn anim_part(anim: &Animation, face: bool) -> Animation {
    Animation {
        name: anim.name.clone(),
        face: if face { anim.face.clone() } else { None },
        body: if face { None } else { anim.body.clone() },
    }
}

/// The input behind a reader with a small buffer (1 to 13 bytes, chosen by the input), so that
/// lines span several reads: the line reader's copying path, which a `&[u8]` (one buffer holding
/// everything) only takes for a last line without a newline.
fn small_buffer(data: &[u8]) -> std::io::BufReader<&[u8]> {
    std::io::BufReader::with_capacity(1 + data.len() % 13, data)
}

/// The reader must give the same result however its input is buffered: the same value, source
/// facts and warnings, or the same error.
fn same_result<T: PartialEq + std::fmt::Debug>(
    ext: &str,
    whole: Result<Loaded<T>, formats::Error>,
    small: Result<Loaded<T>, formats::Error>,
) -> Result<Loaded<T>, formats::Error> {
    match (&whole, &small) {
        (Ok(a), Ok(b)) => {
            assert!(
                a.value == b.value,
                ".{ext}: the value depends on the buffering"
            );
            assert_eq!(
                a.source, b.source,
                ".{ext}: the source info depends on the buffering"
            );
            assert_eq!(
                a.warnings, b.warnings,
                ".{ext}: the warnings depend on the buffering"
            );
        }
        (Err(a), Err(b)) => assert_eq!(
            a.to_string(),
            b.to_string(),
            ".{ext}: the error depends on the buffering"
        ),
        (Ok(_), Err(e)) => panic!(".{ext}: read whole it is valid, with a small buffer: {e}"),
        (Err(e), Ok(_)) => panic!(".{ext}: with a small buffer it is valid, read whole: {e}"),
    }
    whole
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
    match write(anim, &mut out) {
        Ok(()) => {}
        // A writer may refuse what it cannot write so that it reads back (say, a name that
        // would make the header line longer than the reader accepts).
        Err(formats::Error::Unwritable { .. }) => return,
        Err(e) => panic!("writing .{ext} to a Vec failed: {e}"),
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
    // The written form is a fixpoint from the second write on. (Not from the first: a value read
    // as -0.0, e.g. from `-0.0`, is written `-0` and read back as +0.0 by the integer path, so
    // the second write says `0`. The values compare equal, so the animations are equal.)
    let mut out2 = Vec::new();
    if let Err(e) = write(&again, &mut out2) {
        panic!("writing the re-read .{ext} failed: {e}");
    }
    let again2 = match read(&out2) {
        Ok(l) => l.value,
        Err(e) => panic!("the second written .{ext} does not read back: {e}"),
    };
    assert!(
        again == again2,
        "the second .{ext} round trip changed the animation"
    );
    let mut out3 = Vec::new();
    if let Err(e) = write(&again2, &mut out3) {
        panic!("writing the .{ext} a third time failed: {e}");
    }
    if out2 != out3 {
        let (a, b) = first_difference(&out2, &out3);
        panic!("the second and third .{ext} writes differ:\n  second: {a}\n  third:  {b}");
    }
}

/// The first line that differs between two outputs, from each (lossy, shortened).
fn first_difference(a: &[u8], b: &[u8]) -> (String, String) {
    let show = |l: Option<&[u8]>| {
        l.map_or("(end)".to_string(), |l| {
            String::from_utf8_lossy(&l[..l.len().min(300)]).into_owned()
        })
    };
    let (mut la, mut lb) = (a.split(|&c| c == b'\n'), b.split(|&c| c == b'\n'));
    loop {
        match (la.next(), lb.next()) {
            (None, None) => return ("(same)".into(), "(same)".into()),
            (x, y) if x != y => return (show(x), show(y)),
            _ => {}
        }
    }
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
    let fps = loaded.value.fps();
    assert!(fps > 0.0 && fps.is_finite(), "a text reader gave fps {fps}");
    exercise_file(&LoadedFile {
        path: file.into(),
        animation: loaded.value.clone(),
        source: loaded.source.clone(),
        warnings: loaded.warnings.clone(),
        stream: None,
    });
}

/// [`exercise`] for any loaded file.
fn exercise_file(lf: &LoadedFile) {
    let anim = &lf.animation;
    let fps = anim.fps();
    let n = anim.frame_count();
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
    for unit in [None, Some(BapAngleUnit::PiRad1e5)] {
        for convention in [None, Some(fbaview::convention::ConventionId::Vreng)] {
            let info = report::file_info(lf, convention, unit);
            let _ = info.to_text();
            serde_json::to_string(&info).expect("FileInfo serialises");
        }
    }
    // Detection and the conventions' readings never panic on any input.
    let reading = fbaview::convention::detect_files(std::slice::from_ref(lf), None);
    let mut faps = anim.sample(0.0).faps;
    reading.fap_reading().apply(&mut faps);
    let _ = fbaview::body::PoseRig::full(reading.pose_options()).pose(&anim.sample(0.0).baps);
    let range = FrameRange {
        first: 0,
        last: Some(3),
    };
    let json = report::dump_json(anim, range);
    serde_json::to_string(&json).expect("dump serialises");
    let mut text = Vec::new();
    report::dump_text(anim, range, &mut text).expect("dump_text to a Vec");
    for w in &lf.warnings {
        let _ = w.to_string();
    }
}

/// The name the glTF reader is given.
pub const GLB_NAME: &str = "fuzz.glb";

/// Reads `data` as a glTF model; on success binds it, poses a neutral and a busy frame (body and
/// face), skins every mesh and describes it as `info` does. Nothing may panic and every skinned
/// position must be finite.
pub fn check_glb(data: &[u8]) -> Result<(), fbaview::avatar::AvatarError> {
    use fbaview::character::Character;
    let avatar = fbaview::avatar::Avatar::from_glb(data, GLB_NAME)?;
    let _ = report::avatar_info(&avatar);
    let c = Character::new(avatar, Default::default());
    let mut posed = c.new_posed();
    let mut frame = Animation::default().frame(0);
    let mut buf = Vec::new();
    for pass in 0..2 {
        if pass == 1 {
            for (i, v) in frame.faps.iter_mut().enumerate().skip(2) {
                *v = ((i as f32 * 37.0) % 400.0) - 200.0;
            }
            for (i, v) in frame.baps.iter_mut().enumerate().take(186) {
                *v = ((i as f32 * 7919.0) % 60_000.0) - 30_000.0;
            }
        }
        c.pose_into(&frame, &mut posed);
        for m in 0..c.avatar.meshes.len() {
            c.skin_mesh(&posed, m, &mut buf);
            let finite_input = c.avatar.meshes[m].positions.iter().all(|p| p.is_finite());
            assert!(
                !finite_input || buf.iter().all(|p| p.is_finite()),
                "a finite model skinned to a non-finite vertex"
            );
        }
        let _ = c.feature_point_positions(&posed);
    }
    Ok(())
}

/// The name WAV errors are reported under.
pub const WAV_NAME: &str = "fuzz.wav";

/// Decodes `data` as a WAV file (the viewer's audio lane and playback). Nothing may panic; on
/// success the samples are whole frames, the envelope lies in −1..1 with min ≤ max, and the
/// length agrees with the samples.
pub fn check_wav(data: &[u8]) -> Result<(), fbaview::formats::wav::WavError> {
    let sound = fbaview::formats::wav::decode(data)?;
    let (pcm, w) = (&sound.pcm, &sound.waveform);
    assert!(pcm.channels >= 1 && pcm.rate >= 1, "channels and rate set");
    assert_eq!(
        pcm.samples.len() % usize::from(pcm.channels),
        0,
        "whole sample frames"
    );
    assert!(
        w.peaks
            .iter()
            .all(|&(lo, hi)| (-1.0..=1.0).contains(&lo) && (-1.0..=1.0).contains(&hi) && lo <= hi),
        "envelope within -1..1"
    );
    let seconds = pcm.frames() as f64 / f64::from(pcm.rate);
    assert!(
        w.duration.is_finite() && (w.duration - seconds).abs() < 1e-6,
        "duration {} for {} frames at {} Hz",
        w.duration,
        pcm.frames(),
        pcm.rate
    );
    Ok(())
}

/// The live text take (`live::TextTake`, issue #15): `data` is cut into datagrams at every NUL
/// byte and fed as datagrams to one take and, line by line, to another. Neither may panic,
/// every refused line must be counted, and a take that ends with frames must record a text that
/// the file readers read back to the same tracks.
pub fn check_live(data: &[u8]) -> Result<(), String> {
    use fbaview::live::take::LineOutcome;
    use fbaview::live::{TakeSoFar, TextTake};
    let datagrams: Vec<&[u8]> = data.split(|&b| b == 0).filter(|d| !d.is_empty()).collect();
    let mut next = 0;
    // Takes one after another, as the viewer's listener takes them: a take ends at a header
    // after frames (`LineOutcome::Restart`), and what began the next stream begins the next.
    let mut begin: Option<Vec<u8>> = None;
    let mut takes = Vec::new();
    for _ in 0..4 {
        let mut take = TextTake::new("udp://fuzz");
        let mut refused = 0u64;
        // What the viewer holds: the tails handed over, appended.
        let mut grown: Option<Animation> = None;
        let mut handed = fbaview::anim::Records::default();
        let mut restarted = false;
        let mut first = begin.take();
        loop {
            let owned;
            let d: &[u8] = match first.take() {
                Some(f) => {
                    owned = f;
                    &owned
                }
                None => match datagrams.get(next) {
                    Some(d) => {
                        next += 1;
                        d
                    }
                    None => break,
                },
            };
            let (ended, outcomes) = take.datagram(d);
            refused += outcomes
                .iter()
                .filter(|o| matches!(o, LineOutcome::Bad { .. }))
                .count() as u64;
            if let Some(tail) = take.tail(handed) {
                handed = take.records();
                match &mut grown {
                    Some(g) => g.append(&tail).expect("a tail follows what was handed"),
                    None => grown = Some(tail),
                }
            }
            if ended {
                restarted = outcomes.last() == Some(&LineOutcome::Restart);
                break;
            }
        }
        assert_eq!(
            take.status().bad_total(),
            refused,
            "every refused line counted"
        );
        if let (Some(g), Some(s)) = (&grown, take.snapshot()) {
            assert!(
                g.face == s.value.face && g.body == s.value.body,
                "the tails appended are the take"
            );
        }
        let t = take.finish();
        begin = t.as_ref().ok().and_then(|t| t.next.clone());
        if t.is_ok() {
            assert_eq!(
                restarted,
                begin.is_some(),
                "a restart hands on its datagram"
            );
        }
        takes.push(t);
        if begin.is_none() && next >= datagrams.len() {
            break;
        }
    }
    let mut by_line = TextTake::new("tcp://fuzz");
    for l in data.split(|&b| b == b'\n' || b == 0) {
        by_line.line(l);
    }
    takes.push(by_line.finish());
    for take in takes {
        let take = take.map_err(|e| e.to_string())?;
        let again = match take.format {
            load::FileType::Text(formats::TextFormat::Bap) => {
                bap::read_bap(&take.bytes[..], BAP_NAME)
            }
            _ => fap::read_fap(&take.bytes[..], FAP_NAME),
        }
        .unwrap_or_else(|e| panic!("the recorded text does not read back: {e}"));
        assert!(
            again.value.face == take.animation.value.face
                && again.value.body == take.animation.value.body,
            "the recorded text reads back to other tracks"
        );
    }
    Ok(())
}

/// The live bitstream take (`live::FbaTake`, issue #15): `data` fed in pieces of 1 to 64 bytes
/// (the first byte picks the size) must decode exactly as the whole of it does.
pub fn check_live_fba(data: &[u8]) {
    use fbaview::live::{FbaTake, TakeSoFar};
    let Some((&first, rest)) = data.split_first() else {
        return;
    };
    let step = usize::from(first % 64) + 1;
    let mut take = FbaTake::new("tcp://fuzz", Default::default());
    // What the viewer holds: the tails handed over, appended.
    let mut grown: Option<Animation> = None;
    let mut handed = fbaview::anim::Records::default();
    for piece in rest.chunks(step) {
        take.bytes(piece);
        if let Some(tail) = take.tail(handed) {
            handed = take.records();
            match &mut grown {
                Some(g) => g.append(&tail).expect("a tail follows what was handed"),
                None => grown = Some(tail),
            }
        }
    }
    if let (Some(g), Some(s)) = (&grown, take.snapshot()) {
        assert!(
            g.face == s.value.face && g.body == s.value.body,
            "the tails appended are the take"
        );
    }
    let whole = codec::decode(rest, Default::default());
    match take.finish() {
        Ok(t) => {
            assert!(
                t.animation.value.face == whole.animation.face,
                "face differs"
            );
            assert!(
                t.animation.value.body == whole.animation.body,
                "body differs"
            );
        }
        Err(_) => assert!(
            whole.planes.is_empty(),
            "a take without frames, a stream with some"
        ),
    }
}

/// Greta's Thrift call reader (`live::thrift`, issue #15): never panics; a call read reports no
/// more bytes than it was given, and can be answered.
pub fn check_thrift(data: &[u8]) {
    use fbaview::live::thrift;
    if let Ok(call) = thrift::read_call(data) {
        assert!(call.len <= data.len(), "a call longer than its bytes");
        let _ = thrift::reply(&call);
        if let Some(m) = &call.message {
            for f in &m.frames {
                let (mask, _) = thrift::frame_lines(f, 68);
                assert_eq!(mask.split(' ').count(), 68);
            }
        }
    }
}
