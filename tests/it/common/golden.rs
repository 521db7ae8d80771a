//! Golden images: compare a render with `tests/golden/<name>.png` within the tolerance of
//! `docs/GRAPHICS.md` §2.1 (`render::Tolerance::default()`), keep every render in
//! `target/golden-out/` to look at, write `<name>.diff.png` there on a mismatch, and rewrite the
//! golden only with `UPDATE_GOLDEN=1`.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use fbaview::render::{Tolerance, compare, write_diff};
use image::RgbaImage;

fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("target/golden-out");
    std::fs::create_dir_all(&d).expect("target/golden-out");
    d
}

/// Checks `image` against the golden `name`; returns a failure message instead of panicking so
/// a test can check all its images before failing.
pub fn check(name: &str, image: &RgbaImage) -> Result<(), String> {
    let golden = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(format!("{name}.png"));
    image
        .save(out_dir().join(format!("{name}.png")))
        .map_err(|e| format!("{name}: {e}"))?;
    if std::env::var("UPDATE_GOLDEN").is_ok_and(|v| v == "1") {
        image
            .save(&golden)
            .map_err(|e| format!("{}: {e}", golden.display()))?;
        eprintln!("wrote {}", golden.display());
        return Ok(());
    }
    let expected = image::open(&golden)
        .map_err(|e| format!("{}: {e} (UPDATE_GOLDEN=1 creates it)", golden.display()))?
        .to_rgba8();
    let cmp =
        compare(image, &expected, Tolerance::default()).map_err(|e| format!("{name}: {e}"))?;
    if cmp.passed() {
        return Ok(());
    }
    let diff = out_dir().join(format!("{name}.diff.png"));
    write_diff(&cmp, &diff).map_err(|e| format!("{}: {e}", diff.display()))?;
    Err(format!(
        "{name}: {} (diff: {})",
        cmp.summary(),
        diff.display()
    ))
}
