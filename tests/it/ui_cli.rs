//! The viewer's command line: `fbaview view FILES...` and bare `fbaview FILES...` check their
//! files before opening a window, and the other commands still parse. The window itself is
//! exercised by `scripts/window-smoke` under Xvfb, and here, where Xvfb and xdotool are
//! installed, for the remembered window size and position (issue #17).

use crate::common;

use std::io::BufRead;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn run(args: &[&str]) -> (i32, String, String) {
    // No display: nothing here may open a window. No settings of the machine's user are read.
    let config = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .args(args)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .env("FBAVIEW_CONFIG_DIR", config.path())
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

#[test]
fn view_help_names_no_settings_and_where_settings_live() {
    let (code, out, err) = run(&["view", "--help"]);
    assert_eq!(code, 0, "{err}");
    for s in [
        "--no-settings",
        "$FBAVIEW_CONFIG_DIR/settings.json",
        "$XDG_CONFIG_HOME/fbaview/settings.json",
        "~/.config/fbaview/settings.json",
    ] {
        assert!(out.contains(s), "{s}: {out}");
    }
}

impl common::xvfb::Xvfb {
    /// `fbaview ARGS` on this display with its settings in `config`.
    fn viewer(&self, config: &Path, args: &[&str]) -> Command {
        let mut c = Command::new(env!("CARGO_BIN_EXE_fbaview"));
        c.args(args)
            .env("DISPLAY", &self.display)
            .env_remove("WAYLAND_DISPLAY")
            .env("XDG_RUNTIME_DIR", self.runtime.path())
            .env("FBAVIEW_CONFIG_DIR", config)
            .env("FBAVIEW_AUDIO_DEVICE", "null");
        c
    }

    /// `xdotool ARGS` on this display; its standard output.
    fn xdotool(&self, args: &[&str]) -> String {
        let out = Command::new("xdotool")
            .args(args)
            .env("DISPLAY", &self.display)
            .output()
            .expect("xdotool");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }
}

/// A viewer left running: its stderr lines arrive on `lines`.
struct Running {
    child: Child,
    lines: std::sync::mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Running {
    fn start(mut command: Command) -> Running {
        let mut child = command
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start fbaview");
        let stderr = child.stderr.take().unwrap();
        let (tx, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for l in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                let _ = tx.send(l);
            }
        });
        Running {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// Waits (at most a minute) for a stderr line containing `part`.
    fn line_with(&mut self, part: &str) -> String {
        let deadline = Instant::now() + Duration::from_secs(60);
        while let Ok(l) = self
            .lines
            .recv_timeout(deadline.saturating_duration_since(Instant::now()))
        {
            self.seen.push(l.clone());
            if l.contains(part) {
                return l;
            }
        }
        panic!("no line with {part:?}; stderr:\n{}", self.seen.join("\n"));
    }

    /// Waits (at most a minute) for the viewer to exit, and checks that it exited with 0.
    fn exits_cleanly(mut self) {
        let deadline = Instant::now() + Duration::from_secs(60);
        while Instant::now() < deadline {
            if let Some(status) = self.child.try_wait().unwrap() {
                self.seen.extend(self.lines.try_iter());
                assert!(
                    status.success(),
                    "{status}; stderr:\n{}",
                    self.seen.join("\n")
                );
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = self.child.kill();
        panic!("the viewer did not exit; stderr:\n{}", self.seen.join("\n"));
    }

    /// Its window, found by its process id.
    /// Closes it with Ctrl+Q (the window manager's close button goes the same way) and checks
    /// that it exited with 0.
    fn close(self, x: &common::xvfb::Xvfb) {
        let w = self.window(x);
        // No window manager: give the window the focus, then type through XTEST.
        x.xdotool(&["windowfocus", "--sync", &w]);
        x.xdotool(&["key", "ctrl+q"]);
        self.exits_cleanly();
    }

    fn window(&self, x: &common::xvfb::Xvfb) -> String {
        let pid = self.child.id().to_string();
        for _ in 0..100 {
            if let Some(w) = x.xdotool(&["search", "--pid", &pid]).lines().next() {
                return w.to_owned();
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("no window of the viewer");
    }
}

/// `settings.json`'s window size and position.
fn remembered_window(config: &Path) -> (serde_json::Value, serde_json::Value) {
    let text = std::fs::read_to_string(config.join("settings.json")).expect("settings saved");
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    (v["window"]["size"].clone(), v["window"]["position"].clone())
}

/// Issue #17 on a real window under Xvfb: the size given with `--size` is remembered on exit
/// (over a corrupt settings file, which gives one warning and is kept aside), a window moved and
/// resized is remembered when it is closed (Ctrl+Q), and the next start without `--size` opens at that
/// size and position; `--no-settings` neither reads nor writes the file.
#[test]
fn the_window_comes_back_where_and_as_large_as_it_was() {
    let Some(x) = common::xvfb::start() else {
        eprintln!("skipped: Xvfb or xdotool not installed (scripts/test installs them)");
        return;
    };
    let config = tempfile::tempdir().unwrap();
    let settings = config.path().join("settings.json");
    std::fs::write(&settings, "{\"camera\": ").unwrap();

    // 1. A corrupt file: one warning line, defaults, and the size given is saved on exit.
    let out = x
        .viewer(
            config.path(),
            &["view", "--exit-after-frames", "5", "--size", "900x600"],
        )
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    let warnings: Vec<&str> = err.lines().filter(|l| l.contains("settings")).collect();
    assert_eq!(
        warnings,
        [format!(
            "fbaview: ignoring settings {}:1:11: EOF while parsing a value; starting with defaults",
            settings.display()
        )],
        "{err}"
    );
    assert!(err.contains("first frame presented (900x600)"), "{err}");
    assert_eq!(
        std::fs::read_to_string(config.path().join("settings.json.corrupt")).unwrap(),
        "{\"camera\": "
    );
    let (size, _) = remembered_window(config.path());
    assert_eq!(size, serde_json::json!({"width": 900, "height": 600}));

    // 2. Without --size the window comes back at 900x600; moved and resized, then closed.
    let mut viewer = Running::start(x.viewer(config.path(), &["view", "--play"]));
    let first = viewer.line_with("first frame presented");
    assert!(first.ends_with("(900x600)"), "{first}");
    let w = viewer.window(&x);
    x.xdotool(&["windowmove", &w, "200", "100"]);
    x.xdotool(&["windowsize", &w, "1000", "640"]);
    std::thread::sleep(Duration::from_millis(500));
    viewer.close(&x);
    let (size, position) = remembered_window(config.path());
    assert_eq!(size, serde_json::json!({"width": 1000, "height": 640}));
    assert_eq!(position, serde_json::json!({"x": 200, "y": 100}));

    // 3. --no-settings: the defaults, and the file stays as it was.
    let before = std::fs::read(&settings).unwrap();
    let out = x
        .viewer(
            config.path(),
            &["view", "--no-settings", "--exit-after-frames", "3"],
        )
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("first frame presented (1280x720)"), "{err}");
    assert_eq!(std::fs::read(&settings).unwrap(), before);

    // 4. The next start opens where the window was closed, as large.
    let mut viewer = Running::start(x.viewer(config.path(), &["view"]));
    let first = viewer.line_with("first frame presented");
    assert!(first.ends_with("(1000x640)"), "{first}");
    let w = viewer.window(&x);
    let geometry = x.xdotool(&["getwindowgeometry", &w]);
    assert!(geometry.contains("Position: 200,100"), "{geometry}");
    assert!(geometry.contains("Geometry: 1000x640"), "{geometry}");
    viewer.close(&x);
}
