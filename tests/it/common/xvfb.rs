//! A virtual X server for the tests that open real windows (`ui_cli`, and the package test in
//! `cli::install`).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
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
        // SIGTERM first: the server then removes its lock file and socket, where SIGKILL would
        // leave the display looking taken to the next run.
        let _ = Command::new("kill")
            .arg(self.child.id().to_string())
            .stderr(Stdio::null())
            .status();
        let deadline = Instant::now() + Duration::from_secs(5);
        while Instant::now() < deadline {
            if self.child.try_wait().ok().flatten().is_some() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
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

fn socket(n: u32) -> PathBuf {
    PathBuf::from(format!("/tmp/.X11-unix/X{n}"))
}

/// The process id in display `n`'s lock file, which the server writes before it listens.
fn lock_holder(n: u32) -> Option<Result<u32, ()>> {
    let text = std::fs::read_to_string(format!("/tmp/.X{n}-lock")).ok()?;
    Some(text.trim().parse().map_err(drop))
}

/// Whether display `n` can be taken: no lock file and no socket, or a lock file left by a server
/// that was killed (its process is gone; a new server replaces the lock and the socket).
fn free(n: u32) -> bool {
    match lock_holder(n) {
        None => !socket(n).exists(),
        Some(Ok(pid)) => !Path::new(&format!("/proc/{pid}")).exists(),
        Some(Err(())) => false,
    }
}

/// Held while a server starts: the tests share one process (the one test binary), and two of
/// them starting servers at once could both pick the same display.
static STARTING: Mutex<()> = Mutex::new(());

/// Xvfb as `scripts/window-smoke` starts it (and `-noreset`), on the first free display from :140 (one taken
/// meanwhile, by another test or another process, is skipped: the display is ours once its lock
/// file names our server); `None` when Xvfb or xdotool is not installed.
pub fn start() -> Option<Xvfb> {
    if !installed("Xvfb") || !installed("xdotool") {
        return None;
    }
    let _starting = STARTING.lock().unwrap_or_else(|e| e.into_inner());
    for n in 140..200 {
        if !free(n) {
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
                // No reset when the last client leaves: a reset closes the connections being
                // opened meanwhile, and the package test's xdotool polls come and go while the
                // viewer connects (about 1 client in 14 failed to connect so, on this machine).
                "-noreset",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(10) {
            // Ours (its lock file names it) and listening (a socket a killed server left cannot
            // be connected to).
            if lock_holder(n) == Some(Ok(child.id()))
                && std::os::unix::net::UnixStream::connect(socket(n)).is_ok()
            {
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
