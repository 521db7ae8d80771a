//! The viewer's command line: `fbaview view FILES...` and bare `fbaview FILES...` check their
//! files before opening a window, and the other commands still parse. (The window itself is
//! exercised by `scripts/window-smoke` under Xvfb.)

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    // No display: nothing here may open a window.
    let out = Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .args(args)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .expect("run fbaview");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn bare_missing_files_are_bad_input() {
    let (code, _, err) = run(&["no-such-file.fap"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no-such-file.fap: no such file"), "{err}");
    assert!(err.contains("commands: view"), "{err}");
}

#[test]
fn view_checks_its_files_and_overlays() {
    let (code, _, err) = run(&["view", "missing.bap"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("missing.bap"), "{err}");
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/demo.fap");
    let (code, _, err) = run(&["view", demo, "--overlays", "wireframe-ish"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("unknown overlay"), "{err}");
    let (code, _, err) = run(&["view", demo, "--convention", "blender"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("mpeg4, greta, vreng"), "{err}");
    // A known convention parses and gets as far as the display check.
    let (code, _, err) = run(&["view", demo, "--convention", "vreng"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.starts_with("fbaview: error:"), "{err}");
}

#[test]
fn view_without_a_display_fails_cleanly() {
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/demo.fap");
    let (code, _, err) = run(&["view", demo]);
    assert_eq!(code, 1, "{err}");
    assert!(err.starts_with("fbaview: error:"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn help_lists_view_and_the_other_commands_still_parse() {
    let (code, out, _) = run(&["--help"]);
    assert_eq!(code, 0);
    for c in ["view", "info", "dump", "convert", "render", "pose"] {
        assert!(out.contains(c), "{out}");
    }
    let (code, out, err) = run(&["view", "--help"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("--exit-after-frames"), "{out}");
    assert!(out.contains("Space play/pause"), "{out}");
    let demo = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/demo.bap");
    let (code, out, err) = run(&["info", demo]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("demo.bap"), "{out}");
}
