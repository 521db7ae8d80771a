//! A virtual X server for the tests that open real windows (`tests/ui_cli.rs`, and the package
//! test in `tests/cli/install.rs`).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A virtual X server on a free display (stopped when dropped), with its own runtime directory.
pub struct Xvfb {
    child: Child,
    /// `:N`.
    pub display: String,
    /// A private `XDG_RUNTIME_DIR` for programs run on it.
    pub runtime: tempfile::TempDir,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn installed(program: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {program}")])
        .stdout(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Xvfb as `scripts/window-smoke` starts it, on the first free display from :140 (one taken
/// meanwhile by another test is skipped); `None` when Xvfb or xdotool is not installed.
pub fn start() -> Option<Xvfb> {
    if !installed("Xvfb") || !installed("xdotool") {
        return None;
    }
    for n in 140..200 {
        let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
        if socket.exists() || Path::new(&format!("/tmp/.X{n}-lock")).exists() {
            continue;
        }
        let mut child = Command::new("Xvfb")
            .args([
                &format!(":{n}"),
                "-screen",
                "0",
                "1280x800x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            if socket.exists() {
                return Some(Xvfb {
                    child,
                    display: format!(":{n}"),
                    runtime: tempfile::tempdir().unwrap(),
                });
            }
            if child.try_wait().ok().flatten().is_some() {
                break; // Taken meanwhile: try the next number.
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let _ = child.kill();
        let _ = child.wait();
    }
    None
}
