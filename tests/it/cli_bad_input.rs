//! Malformed inputs through the real binary: exit code 2, one line on stderr naming
//! file:line:column and what was expected, never a panic.

use crate::common;

use common::run;
use std::path::Path;

const MASK68: &str = "0 0 1 1 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0";

fn mask186() -> String {
    let mut m = vec!["0"; 186];
    m[37] = "1";
    m.join(" ")
}

struct Case {
    name: &'static str,
    file: &'static str,
    content: Vec<u8>,
    /// Text the error line must contain, position included.
    expect: Vec<String>,
}

fn case(
    name: &'static str,
    file: &'static str,
    content: impl Into<Vec<u8>>,
    expect: &[&str],
) -> Case {
    Case {
        name,
        file,
        content: content.into(),
        expect: expect.iter().map(|s| s.to_string()).collect(),
    }
}

fn cases() -> Vec<Case> {
    let long_line = {
        let mut v = b"2.1 x 25 1\n".to_vec();
        v.extend(std::iter::repeat_n(b'1', 3 << 20));
        v
    };
    vec![
        case("empty file", "empty.fap", "", &["empty.fap:1:1:", "empty"]),
        case(
            "only comments",
            "comments.fap",
            "# nothing\n\n#\n",
            &["comments.fap:1:1:", "empty"],
        ),
        case(
            "truncated first mask",
            "short.fap",
            "2.1 x 25 1\n0 0 1 1\n0 1 2\n",
            &["short.fap:2:1:", "mask has 4 entries", "expected 68"],
        ),
        case(
            "truncated later mask",
            "later.fap",
            format!("2.1 x 25 2\n{MASK68}\n0 1 2 3\n0 0 1 1\n1 1 2 3\n"),
            &[
                "later.fap:4:8:",
                "mask has 4 entries",
                "expected 68 like the first mask line (line 2)",
            ],
        ),
        case(
            "mask digit not 0/1",
            "digit.fap",
            format!(
                "2.1 x 25 1\n{}\n0 1 2 3\n",
                MASK68.replacen("1 1 1", "1 2 1", 1)
            ),
            &["digit.fap:2:7:", "mask entry must be 0 or 1, found `2`"],
        ),
        case(
            "non-numeric value",
            "nan-token.fap",
            format!("2.1 x 25 1\n{MASK68}\n0 1 abc 3\n"),
            &[
                "nan-token.fap:3:5:",
                "expected a number for FAP 4 lower_t_midlip, found `abc`",
            ],
        ),
        case(
            "too few values",
            "few.fap",
            format!("2.1 x 25 1\n{MASK68}\n0 1 2\n"),
            &[
                "few.fap:3:6:",
                "expected 3 values",
                "found 2",
                "mask on line 2",
            ],
        ),
        case(
            "too many values",
            "many.fap",
            format!("2.1 x 25 1\n{MASK68}\n0 1 2 3 4\n"),
            &["many.fap:3:9:", "expected 3 values", "found 4"],
        ),
        case(
            "negative fps",
            "negfps.fap",
            format!("2.1 x -25 1\n{MASK68}\n0 1 2 3\n"),
            &[
                "negfps.fap:1:7:",
                "frame rate must be a positive number, found `-25`",
            ],
        ),
        case(
            "non-numeric fps",
            "wordfps.bap",
            format!("3.1 x fast 1\n{}\n0 1\n", mask186()),
            &["wordfps.bap:1:7:", "frame rate"],
        ),
        case(
            "header too short",
            "header.fap",
            "2.1 x\n",
            &[
                "header.fap:1:1:",
                "expected a header `<version> <name> <fps> <frames>`",
            ],
        ),
        case(
            "header frame count not a number",
            "count.bap",
            format!("3.1 x 25 many\n{}\n0 1\n", mask186()),
            &["count.bap:1:10:", "number of frames"],
        ),
        case(
            "binary garbage",
            "garbage.fap",
            b"\x7fELF\x02\x01\x01\x00\x00\x00".to_vec(),
            &["garbage.fap:1:1:", "binary data"],
        ),
        case(
            "line of several megabytes",
            "long.fap",
            long_line,
            &["long.fap:2:1:", "line longer than 1048576 bytes"],
        ),
        case(
            "mask without its frame line",
            "eof.fap",
            format!("2.1 x 25 1\n{MASK68}\n"),
            &["eof.fap:3:1:", "frame-number line for the mask on line 2"],
        ),
        case(
            "frame number not a number",
            "frameno.bap",
            format!("3.1 x 25 1\n{}\nfirst 1\n", mask186()),
            &["frameno.bap:3:1:", "expected a frame number"],
        ),
        case(
            "negative frame number",
            "negframe.bap",
            format!("3.1 x 25 1\n{}\n-4 1\n", mask186()),
            &["negframe.bap:3:1:", "frame number -4 is out of range"],
        ),
        case(
            "BAP mask of unknown length",
            "len.bap",
            format!("3.1 x 25 1\n{}\n0\n", vec!["0"; 100].join(" ")),
            &["len.bap:2:1:", "mask has 100 entries", "expected 186"],
        ),
        case(
            "EPF unknown tag",
            "tag.epf",
            "FBM 1\nFFR 0\nISI 1\nXYZ 3\n",
            &["tag.epf:4:1:", "unknown EPF tag `XYZ`"],
        ),
        case(
            "EPF value out of range",
            "range.epf",
            "FBM 1\nFFR 0\nISI 1\nFQU 40\n",
            &["range.epf:4:5:", "FQU fap_quant 40 is out of range 0..=31"],
        ),
        case(
            "EPF tag before FBM",
            "nofbm.epf",
            "ISI 1\n",
            &["nofbm.epf:1:1:", "expected FBM"],
        ),
        case(
            "EPF truncated FIX",
            "fix.epf",
            "FBM 1\nFFR 0\nISI 1\nFIX 1080 600\n",
            &["fix.epf:4:13:", "expected value 3 for FIX"],
        ),
        case(
            "EPF BAP mask type 2",
            "bmt.epf",
            format!("FBM 2\nBFR 0\nISI 1\nBMT 2{}\n", " 0".repeat(23)),
            &["bmt.epf:4:5:", "BAP mask type 0, 1 or 3"],
        ),
    ]
}

#[test]
fn malformed_inputs_exit_2_with_a_positioned_message() {
    let dir = tempfile::tempdir().unwrap();
    let cases = cases();
    assert!(cases.len() >= 15);
    let mut failures = Vec::new();
    for c in &cases {
        let path = dir.path().join(c.file);
        std::fs::write(&path, &c.content).unwrap();
        let p = path.to_str().unwrap();
        for cmd in ["info", "dump"] {
            if cmd == "dump" && c.file.ends_with(".epf") {
                continue;
            }
            let (code, _stdout, stderr) = run(&[cmd, p]);
            let ok = code == 2
                && !stderr.contains("panicked")
                && stderr.lines().count() == 1
                && c.expect.iter().all(|e| stderr.contains(e.as_str()));
            if !ok {
                failures.push(format!("{} ({cmd}): exit {code}, stderr: {stderr}", c.name));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn missing_file_and_unknown_type_exit_2() {
    let (code, _, err) = run(&["info", "/nonexistent/x.fap"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("/nonexistent/x.fap"));
    let (code, _, err) = run(&[
        "info",
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("Cargo.toml")
            .to_str()
            .unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unknown file type"));
}

#[test]
fn good_files_exit_0() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ok.fap");
    std::fs::write(&p, format!("2.1 x 25 1\n{MASK68}\n0 1 2 3\n")).unwrap();
    let (code, out, err) = run(&["dump", p.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["frames"][0]["fap"]["3"], 1);
    assert_eq!(v["frames"][0]["fap"]["5"], 3);
}
