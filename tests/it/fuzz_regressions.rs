//! Replays the inputs in `tests/data/fuzz/` (crashes found by the fuzz targets in `fuzz/`, and
//! hand-made hostile inputs) through the same checks the fuzz targets run, without libFuzzer:
//! the reader must return a positioned syntax error or an animation that survives the write /
//! re-read round trip exactly, and must never panic.
//!
//! A file's target is its name up to the first `-`: `fap-…`, `bap-…`, `epf-…`, `fba-…`,
//! `glb-…` or `wav-…`.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use fbaview::formats::{Error, Pos};

#[path = "../../fuzz/src/lib.rs"]
#[allow(dead_code)]
mod checks;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz")
}

/// What a replayed input gave.
#[derive(Debug)]
enum Outcome {
    /// Read, model exercised, round trip exact.
    Ok,
    /// A syntax error at this position.
    Err(Pos, String),
}

/// Runs one input through the checks of its target; `Err` describes a broken rule (a panic, an
/// unpositioned error, an unknown target).
fn replay(target: &str, data: &[u8]) -> Result<Outcome, String> {
    let (file, result): (&str, Result<(), Error>) =
        match catch_unwind(AssertUnwindSafe(|| match target {
            "fap" => Some((checks::FAP_NAME, checks::check_fap(data).map(drop))),
            "bap" => Some((checks::BAP_NAME, checks::check_bap(data).map(drop))),
            "epf" => Some((checks::EPF_NAME, checks::check_epf(data).map(drop))),
            // A bitstream error is an outcome like any other: it has no line and column.
            "fba" => Some((checks::FBA_NAME, {
                let _ = checks::check_fba(data);
                Ok(())
            })),
            // A model error is an outcome too: glTF has no lines and columns.
            "glb" => Some((checks::GLB_NAME, {
                let _ = checks::check_glb(data);
                Ok(())
            })),
            // A take without frames is an outcome too.
            "live" => Some(("live", {
                let _ = checks::check_live(data);
                Ok(())
            })),
            "live_fba" => Some(("live_fba", {
                checks::check_live_fba(data);
                Ok(())
            })),
            "thrift" => Some(("thrift", {
                checks::check_thrift(data);
                Ok(())
            })),
            // So is a WAV error.
            "wav" => Some((checks::WAV_NAME, {
                let _ = checks::check_wav(data);
                Ok(())
            })),
            _ => None,
        })) {
            Ok(Some(r)) => r,
            Ok(None) => return Err(format!("unknown target `{target}`")),
            Err(panic) => {
                let msg = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "(non-string panic)".into());
                return Err(format!("panicked: {msg}"));
            }
        };
    match result {
        Ok(()) => Ok(Outcome::Ok),
        Err(e @ Error::Syntax { pos, .. }) => {
            let msg = e.to_string();
            if pos.line == 0 || pos.col == 0 {
                return Err(format!("error without a position: {msg}"));
            }
            if !msg.starts_with(&format!("{file}:{pos}: ")) {
                return Err(format!(
                    "error message does not start with file:line:col: {msg}"
                ));
            }
            Ok(Outcome::Err(pos, msg))
        }
        Err(e) => Err(format!("not a syntax error: {e:?}")),
    }
}

fn target_of(path: &Path) -> String {
    let name = path.file_name().unwrap().to_string_lossy();
    name.split('-').next().unwrap().to_string()
}

fn inputs() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(data_dir())
        .expect("tests/data/fuzz exists")
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    files
}

#[test]
fn every_saved_input_reads_or_fails_with_a_position_and_never_panics() {
    let files = inputs();
    assert!(
        files.len() >= 3,
        "expected saved inputs in {:?}",
        data_dir()
    );
    let mut failures = Vec::new();
    for path in &files {
        let data = std::fs::read(path).unwrap();
        match replay(&target_of(path), &data) {
            Ok(_) => {}
            Err(why) => failures.push(format!("{}: {why}", path.display())),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// The hand-made inputs and what each must give: `None` for a valid animation, else the
/// `line:col` of the error and a word of its message.
/// `(line, column, a word of the message)` of an expected error.
type ErrorAt = (u64, u64, &'static str);

const EXPECTED: &[(&str, Option<ErrorAt>)] = &[
    ("fap-binary-nul", Some((2, 3, "binary data"))),
    ("fap-huge-value", None),
    ("fap-huge-frame-number", Some((3, 1, "frame number"))),
    ("fap-truncated-after-mask", Some((3, 1, "end of the file"))),
    ("fap-truncated-value-line", Some((3, 9, "expected 5"))),
    ("fap-inf-nan-values", None),
    ("fap-header-only", None),
    ("fap-mask-69-one-token", None),
    ("bap-mask-digit-2", Some((2, 5, "must be 0 or 1"))),
    (
        "bap-mask-length-mismatch",
        Some((4, 373, "like the first mask line")),
    ),
    ("bap-169-entries", None),
    ("bap-frame-number-overflow", Some((5, 1, "too many frames"))),
    ("epf-huge-int", Some((1, 5, "whole number"))),
    ("epf-truncated", Some((2, 9, "frequency_offset"))),
    (
        "epf-mask-type-2-for-baps",
        Some((2, 7, "type 2 exists only for FAPs")),
    ),
    ("epf-frr-typo-at-end", None),
    ("bap-169-value-order", None),
    ("fap-negative-zero", None),
    ("fap-nbsp-in-name", None),
    ("bap-unicode-blanks-in-name", None),
];

#[test]
fn hand_made_inputs_give_the_expected_outcome() {
    let mut failures = Vec::new();
    for &(name, expected) in EXPECTED {
        let path = data_dir().join(name);
        let data = std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let got = replay(&target_of(&path), &data);
        let ok = match (&got, expected) {
            (Ok(Outcome::Ok), None) => true,
            (Ok(Outcome::Err(pos, msg)), Some((line, col, word))) => {
                pos.line == line && pos.col == col && msg.contains(word)
            }
            _ => false,
        };
        if !ok {
            failures.push(format!("{name}: expected {expected:?}, got {got:?}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The real-world samples (`../shared/samples/`, not part of the repository) go through the same
/// checks when they are there.
#[test]
fn shared_samples_survive_the_fuzz_checks() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/samples");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("{} not found; skipped", dir.display());
        return;
    };
    let mut failures = Vec::new();
    let mut n = 0;
    for path in entries.map(|e| e.unwrap().path()) {
        let Some(target) = path.extension().and_then(|e| e.to_str()) else {
            continue;
        };
        if !matches!(target, "fap" | "bap" | "epf") {
            continue;
        }
        n += 1;
        let data = std::fs::read(&path).unwrap();
        match replay(target, &data) {
            Ok(Outcome::Ok) => {}
            other => failures.push(format!("{}: {other:?}", path.display())),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    eprintln!("{n} samples checked");
}

/// In a 169-entry (old Greta C++) `.bap`, each value belongs to the BAP its mask entry maps to,
/// although the mapping is not in ascending order (old 48 is BAP 125, old 98 is BAP 51).
#[test]
fn old169_values_follow_their_mask_entries() {
    let data = std::fs::read(data_dir().join("bap-169-value-order")).unwrap();
    let loaded = fbaview::formats::bap::read_bap(&data[..], "old.bap").unwrap();
    let frame = loaded.value.frame(0);
    // The file sets old BAP 48 to 111 and old BAP 98 to 222.
    assert_eq!((frame.bap(125), frame.bap(51)), (111.0, 222.0));
}

/// Header lines just under the reader's line limit whose written form is longer: the writer
/// turns each invalid UTF-8 byte of the name (read as U+FFFD) into three bytes, and writes the
/// frame rate `1e-300` as 302 digits. What is written must read back (or the writer must
/// refuse it as unwritable). Found by the `fap` target with `-max_len=2000000`.
#[test]
fn written_header_lines_stay_within_the_line_limit() {
    use fbaview::formats::lex::MAX_LINE_LEN;
    let mask: Vec<u8> = (0..68)
        .map(|i| if i == 2 { "1" } else { "0" })
        .collect::<Vec<_>>()
        .join(" ")
        .into_bytes();
    let with_header = |header: Vec<u8>| {
        assert!(
            header.len() <= MAX_LINE_LEN,
            "the input itself must be readable"
        );
        let mut v = header;
        v.push(b'\n');
        v.extend_from_slice(&mask);
        v.extend_from_slice(b"\n0 5\n");
        v
    };
    let invalid_utf8 = with_header(
        [
            &b"2.1 "[..],
            &vec![b'n'; MAX_LINE_LEN - 24],
            &[0xff; 10],
            b" 25 1",
        ]
        .concat(),
    );
    let tiny_fps =
        with_header([&b"2.1 "[..], &vec![b'n'; MAX_LINE_LEN - 20], b" 1e-300 1"].concat());
    let mut failures = Vec::new();
    for (what, input) in [("invalid UTF-8", invalid_utf8), ("fps 1e-300", tiny_fps)] {
        if let Err(why) = replay("fap", &input) {
            failures.push(format!("{what}: {}", &why[..why.len().min(300)]));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
