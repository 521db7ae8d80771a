//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod cdp;
pub mod golden;
pub mod xvfb;

use std::path::PathBuf;

use fbaview::load::{LoadedFile, load_file};

/// `../shared/samples/<name>`, beside the checkout (as CI lays it out).
pub fn sample(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/samples")
        .join(name)
}

/// Every sample animation file (`.fap`, `.bap`).
pub fn all_samples() -> Vec<PathBuf> {
    let dir = sample("");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e} (shared/ must sit beside the checkout)",
                dir.display()
            )
        })
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fap" || e == "bap"))
        .collect();
    v.sort();
    v
}

pub fn load(name: &str) -> LoadedFile {
    let p = sample(name);
    load_file(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Runs the real binary; (exit code, stdout, stderr).
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_fbaview"))
        .args(args)
        .output()
        .expect("run fbaview");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A JSON array of three numbers (`pose --json`'s `"p"`) as a vector.
pub fn json_vec3(v: &serde_json::Value) -> glam::Vec3 {
    let a: Vec<f32> = v
        .as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().expect("a number") as f32)
        .collect();
    glam::Vec3::from_slice(&a)
}
