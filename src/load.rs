//! Loading animation files by type, and pairing a face file with a body file.

use std::path::{Path, PathBuf};

use crate::anim::Animation;
use crate::formats::{self, Loaded, SourceInfo, TextFormat, Warning};

/// Why files could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    Format(#[from] formats::Error),
    #[error("{file}: unknown file type (expected .fap, .bap or .epf)")]
    UnknownType { file: String },
    #[error("{file}: an .epf file holds encoder parameters, not an animation")]
    NotAnimation { file: String },
    #[error("{file}: a second {what} track (already have one from {first})")]
    Duplicate {
        file: String,
        what: &'static str,
        first: String,
    },
}

impl LoadError {
    /// True when the input is at fault (the CLI exits 2), false for machine failures.
    pub fn is_bad_input(&self) -> bool {
        match self {
            LoadError::Format(e) => e.is_bad_input(),
            _ => true,
        }
    }
}

/// One loaded file: its path, what the file said about itself, and the animation.
#[derive(Debug, Clone)]
pub struct LoadedFile {
    pub path: PathBuf,
    pub animation: Animation,
    pub source: SourceInfo,
    pub warnings: Vec<Warning>,
}

/// Reads one animation file (`.fap` or `.bap`), chosen by extension.
pub fn load_file(path: &Path) -> Result<LoadedFile, LoadError> {
    let file = path.display().to_string();
    let loaded: Loaded<Animation> = match TextFormat::from_path(path) {
        Some(TextFormat::Fap) => formats::fap::read_fap_file(path)?,
        Some(TextFormat::Bap) => formats::bap::read_bap_file(path)?,
        Some(TextFormat::Epf) => return Err(LoadError::NotAnimation { file }),
        None => return Err(LoadError::UnknownType { file }),
    };
    Ok(LoadedFile {
        path: path.to_path_buf(),
        animation: loaded.value,
        source: loaded.source,
        warnings: loaded.warnings,
    })
}

/// Combines files into one animation: at most one face track and one body track. The name is
/// the first file's.
pub fn combine(files: &[LoadedFile]) -> Result<Animation, LoadError> {
    let mut out = Animation::default();
    let mut face_from: Option<&Path> = None;
    let mut body_from: Option<&Path> = None;
    for f in files {
        if out.name.is_empty() {
            out.name = f.animation.name.clone();
        }
        if let Some(face) = &f.animation.face {
            if let Some(first) = face_from {
                return Err(LoadError::Duplicate {
                    file: f.path.display().to_string(),
                    what: "face",
                    first: first.display().to_string(),
                });
            }
            face_from = Some(&f.path);
            out.face = Some(face.clone());
        }
        if let Some(body) = &f.animation.body {
            if let Some(first) = body_from {
                return Err(LoadError::Duplicate {
                    file: f.path.display().to_string(),
                    what: "body",
                    first: first.display().to_string(),
                });
            }
            body_from = Some(&f.path);
            out.body = Some(body.clone());
        }
    }
    Ok(out)
}

/// The bundled demo animation (`assets/demo.fap` and `assets/demo.bap`).
pub fn demo() -> Result<Vec<LoadedFile>, LoadError> {
    let fap = formats::fap::read_fap(crate::demo::FAP, "assets/demo.fap")?;
    let bap = formats::bap::read_bap(crate::demo::BAP, "assets/demo.bap")?;
    Ok(vec![
        LoadedFile {
            path: "assets/demo.fap".into(),
            animation: fap.value,
            source: fap.source,
            warnings: fap.warnings,
        },
        LoadedFile {
            path: "assets/demo.bap".into(),
            animation: bap.value,
            source: bap.source,
            warnings: bap.warnings,
        },
    ])
}
