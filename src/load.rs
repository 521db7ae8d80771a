//! Loading animation files by type, and pairing a face file with a body file.

use std::path::{Path, PathBuf};

use crate::anim::Animation;
use crate::codec::{self, BapSteps, DecodeOptions};
use crate::formats::{self, Loaded, Pos, SourceInfo, TextFormat, Warning};

/// Why files could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    #[error(transparent)]
    Format(#[from] formats::Error),
    #[error("{file}: {error}")]
    Bitstream {
        file: String,
        error: codec::Error,
        /// Everything decoded before the error.
        partial: Box<LoadedFile>,
    },
    #[error("{file}: unknown file type (expected .fap, .bap, .fba or .epf)")]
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

impl crate::blame::BadInput for LoadError {
    /// True when the input is at fault (the CLI exits 2), false for machine failures.
    fn is_bad_input(&self) -> bool {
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
    /// For `.fba`: the decoded planes.
    pub stream: Option<StreamInfo>,
}

/// What `info` tells about a decoded `.fba` stream.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamInfo {
    pub planes: Vec<codec::PlaneInfo>,
    pub bytes: usize,
    pub frame_rate: Option<f64>,
    pub bap_steps: BapSteps,
}

/// How files are read.
#[derive(Debug, Clone, Copy, Default)]
pub struct LoadOptions {
    /// The BAP step table for `.fba` streams.
    pub bap_steps: BapSteps,
}

/// The file type of a path, by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FileType {
    Text(TextFormat),
    Fba,
}

impl FileType {
    pub fn from_path(path: &Path) -> Option<Self> {
        if let Some(t) = TextFormat::from_path(path) {
            return Some(FileType::Text(t));
        }
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        (ext == "fba").then_some(FileType::Fba)
    }
}

/// Reads one animation file (`.fap`, `.bap` or `.fba`), chosen by extension.
pub fn load_file(path: &Path) -> Result<LoadedFile, LoadError> {
    load_file_with(path, &LoadOptions::default())
}

/// [`load_file`] with options.
pub fn load_file_with(path: &Path, opts: &LoadOptions) -> Result<LoadedFile, LoadError> {
    let file = path.display().to_string();
    let loaded: Loaded<Animation> = match FileType::from_path(path) {
        Some(FileType::Text(TextFormat::Fap)) => formats::fap::read_fap_file(path)?,
        Some(FileType::Text(TextFormat::Bap)) => formats::bap::read_bap_file(path)?,
        Some(FileType::Text(TextFormat::Epf)) => return Err(LoadError::NotAnimation { file }),
        Some(FileType::Fba) => {
            let bytes = std::fs::read(path).map_err(|source| formats::Error::Io {
                file: file.clone(),
                source,
            })?;
            return load_fba(&bytes, path, opts);
        }
        None => return Err(LoadError::UnknownType { file }),
    };
    Ok(text_file(path, loaded))
}

/// The loaded file of a text animation read from `path`.
fn text_file(path: &Path, loaded: Loaded<Animation>) -> LoadedFile {
    LoadedFile {
        path: path.to_path_buf(),
        animation: loaded.value,
        source: loaded.source,
        warnings: loaded.warnings,
        stream: None,
    }
}

/// Reads an animation file held in memory (a browser's file input has no path): `path` names
/// it and its extension picks the reader, as [`load_file_with`] does for a file on disk.
pub fn load_bytes(path: &Path, bytes: &[u8], opts: &LoadOptions) -> Result<LoadedFile, LoadError> {
    let file = path.display().to_string();
    let loaded: Loaded<Animation> = match FileType::from_path(path) {
        Some(FileType::Text(TextFormat::Fap)) => formats::fap::read_fap(bytes, &file)?,
        Some(FileType::Text(TextFormat::Bap)) => formats::bap::read_bap(bytes, &file)?,
        Some(FileType::Text(TextFormat::Epf)) => return Err(LoadError::NotAnimation { file }),
        Some(FileType::Fba) => return load_fba(bytes, path, opts),
        None => return Err(LoadError::UnknownType { file }),
    };
    Ok(text_file(path, loaded))
}

/// Decodes an `.fba` stream held in memory; `path` names it.
pub fn load_fba(bytes: &[u8], path: &Path, opts: &LoadOptions) -> Result<LoadedFile, LoadError> {
    let file = path.display().to_string();
    let d = codec::decode(
        bytes,
        DecodeOptions {
            bap_steps: opts.bap_steps,
        },
    );
    let mut animation = d.animation;
    animation.name = formats::fap::stem(&file);
    let loaded = LoadedFile {
        path: path.to_path_buf(),
        animation,
        source: SourceInfo {
            format: "fba".into(),
            ..SourceInfo::default()
        },
        warnings: d
            .warnings
            .into_iter()
            .map(|message| Warning {
                file: file.clone(),
                pos: Pos::default(),
                message,
            })
            .collect(),
        stream: Some(StreamInfo {
            planes: d.planes,
            bytes: d.bytes,
            frame_rate: d.frame_rate,
            bap_steps: opts.bap_steps,
        }),
    };
    match d.error {
        None => Ok(loaded),
        Some(error) => Err(LoadError::Bitstream {
            file,
            error,
            partial: Box::new(loaded),
        }),
    }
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

/// The bundled demo animation: `assets/demo.fba`, decoded.
pub fn demo() -> Result<Vec<LoadedFile>, LoadError> {
    Ok(vec![load_fba(
        crate::demo::FBA,
        Path::new("assets/demo.fba"),
        &LoadOptions::default(),
    )?])
}
