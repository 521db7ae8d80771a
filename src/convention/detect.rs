//! Which convention a file's own bytes point to: its version token, mask length and header
//! quirks, and only last its values; never its file name.

use super::ConventionId;
use crate::load::LoadedFile;

/// What the detection found for one file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Detection {
    /// The convention the file is read with.
    pub convention: ConventionId,
    /// Why, in a few words (`version 3.2 with 186-entry masks: VREng's player`).
    pub evidence: String,
    /// Every convention the evidence allows (more than one: the file cannot be attributed).
    pub fits: Vec<ConventionId>,
    /// What was ambiguous or contradictory, and how to choose.
    pub note: Option<String>,
}

impl Detection {
    fn found(convention: ConventionId, evidence: impl Into<String>) -> Self {
        Detection {
            convention,
            evidence: evidence.into(),
            fits: vec![convention],
            note: None,
        }
    }

    fn ambiguous(evidence: impl Into<String>, fits: &[ConventionId], why: &str) -> Self {
        let others: Vec<String> = fits
            .iter()
            .filter(|c| **c != ConventionId::Mpeg4)
            .map(|c| format!("--convention {c}"))
            .collect();
        Detection {
            convention: ConventionId::Mpeg4,
            evidence: evidence.into(),
            fits: fits.to_vec(),
            note: Some(format!(
                "{why}; read with the overview's reading (mpeg4); if it was written for another player, choose it with {}",
                others.join(" or ")
            )),
        }
    }

    /// The one-line form `info` prints: `vreng (version 3.2 with 186-entry masks: VREng's player)`.
    pub fn line(&self) -> String {
        format!("{} ({})", self.convention, self.evidence)
    }
}

/// The convention of one loaded file.
pub fn detect(f: &LoadedFile) -> Detection {
    use ConventionId::{Greta, Mpeg4, Vreng, Xface};
    let s = &f.source;
    let version = s.version.as_deref().map(str::trim);
    // The header's name field (for a header-less file the name is the file stem: not evidence).
    let name = if version.is_some() {
        f.animation.name.as_str()
    } else {
        ""
    };
    let lower = name.to_ascii_lowercase();
    match s.format.as_str() {
        "bap" => match (version, s.mask_len) {
            (_, Some(169)) => Detection::found(
                Greta,
                "169-entry masks, the pre-standard BAP set: Greta C++'s writer",
            ),
            (_, Some(295)) => {
                Detection::found(Greta, "295-entry masks (BAPs 1-295): Greta Java's writer")
            }
            (Some("0.0"), _) => Detection::found(Greta, "version 0.0: Greta C++'s BAP writer"),
            (Some(v), _) if v.starts_with("2.") => Detection::found(
                Greta,
                format!("the FAP-style version {v} in a BAP file: Greta Java's writer"),
            ),
            (Some("3.2"), Some(186)) => {
                Detection::found(Vreng, "version 3.2 with 186-entry masks: VREng's player")
            }
            (Some("3.2"), Some(296)) => {
                let ext_set = f
                    .animation
                    .body
                    .as_ref()
                    .is_some_and(|t| (187..=296).any(|n| t.ever_set().get(n - 1)));
                if ext_set {
                    Detection::found(
                        Mpeg4,
                        "version 3.2 with 296-entry masks and extension BAPs: the standard layout",
                    )
                } else {
                    Detection::ambiguous(
                        "version 3.2 with 296-entry masks: the standard layout",
                        &[Mpeg4, Vreng],
                        "no extension BAP (187-296) is set, so the file also fits VREng's old player, which read 3.2 with 296 entries in its own numbering (root translation at 170-172)",
                    )
                }
            }
            (Some(v), Some(n)) => Detection::ambiguous(
                format!("version {v} with {n}-entry masks"),
                &[Mpeg4, Vreng],
                &format!(
                    "version {v} with {n}-entry masks looks the same from every writer (the standard's layout, VREng's files)"
                ),
            ),
            _ => Detection::ambiguous(
                "no header",
                &[Mpeg4, Vreng],
                "a BAP file without a header names no writer",
            ),
        },
        "fap" => {
            if s.mask_len == Some(69) {
                Detection::found(Greta, "69-entry masks (FAPs 1-69): Greta Java's writer")
            } else if lower.contains("exml2fap") || name == "Xface::FapFile" {
                Detection::found(
                    Xface,
                    format!("header name `{name}`: Xface's exml2fap tool or FAPFile::save"),
                )
            } else if lower.contains("greta") {
                Detection::found(Greta, format!("header name `{name}` names Greta"))
            } else if version.is_none() {
                Detection::found(
                    Greta,
                    "no header line: the SEMAINE frame stream Greta plays",
                )
            } else if s.comment_lines > 0 {
                Detection::found(
                    Greta,
                    "comment lines around the header: Greta C++'s FAP writer",
                )
            } else if version == Some("2.0") {
                Detection::ambiguous(
                    "version 2.0",
                    &[Mpeg4, Vreng, Xface],
                    "version 2.0 names no writer (VREng divides 2.0 values by 20)",
                )
            } else {
                let v = version.unwrap_or("?");
                Detection::ambiguous(
                    format!("version {v}"),
                    &[Mpeg4, Greta, Xface, Vreng],
                    &format!(
                        "version {v} with {}-entry masks names no writer",
                        s.mask_len.unwrap_or(68)
                    ),
                )
            }
        }
        "fba" => Detection::found(Mpeg4, "an FBA bitstream: the standard's own format"),
        other => Detection::found(Mpeg4, format!("a .{other} file")),
    }
}

/// The conventions that play a set of files together: the face from the file that brings the
/// face track, the body from the one that brings the body track (the last of each, as
/// `load::combine` takes them), each with its header version. `over` replaces both.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Reading {
    /// The face's convention and the version of the file it comes from.
    pub face: (ConventionId, Option<String>),
    /// The body's convention, and the version and mask length of the file it comes from (a
    /// player's numbering can depend on both: [`super::Convention::bap_tables`]).
    pub body: (ConventionId, Option<String>, Option<usize>),
}

impl Reading {
    /// The body reading for the rig.
    pub fn pose_options(&self) -> crate::body::PoseOptions {
        let (c, version, mask_len) = &self.body;
        c.convention().pose_options(version.as_deref(), *mask_len)
    }

    /// The face reading, resolved for the face file's version.
    pub fn fap_reading(&self) -> super::FapReading {
        self.face.0.convention().fap_reading(self.face.1.as_deref())
    }
}

/// One file's detection and the tracks it brings (what the viewer's inspector lists).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileDetection {
    /// The file's name as shown (its file name, or `demo`).
    pub name: String,
    /// It brings the face track.
    pub face: bool,
    /// It brings the body track.
    pub body: bool,
    /// Its header version.
    pub version: Option<String>,
    /// Entries per mask line (`None` for a file without mask lines).
    pub mask_len: Option<usize>,
    /// What its bytes point to.
    pub detection: Detection,
}

/// The detection of each of `files`, in order.
pub fn detect_each(files: &[LoadedFile]) -> Vec<FileDetection> {
    files
        .iter()
        .map(|f| FileDetection {
            name: f.path.file_name().map_or_else(
                || f.animation.name.clone(),
                |n| n.to_string_lossy().into_owned(),
            ),
            face: f.animation.face.is_some(),
            body: f.animation.body.is_some(),
            version: f.source.version.clone(),
            mask_len: f.source.mask_len,
            detection: detect(f),
        })
        .collect()
}

/// Conventions chosen by the user per track, over what the files point to (`None`: detected).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Choice {
    /// The face track's convention.
    pub face: Option<ConventionId>,
    /// The body track's convention.
    pub body: Option<ConventionId>,
}

impl Choice {
    /// The same convention for both tracks (`--convention`).
    pub fn both(c: Option<ConventionId>) -> Self {
        Choice { face: c, body: c }
    }
}

impl Reading {
    /// The reading of files detected as `files`, each track's convention replaced where
    /// `choice` names one: the face from the last file that brings a face track, the body from
    /// the last that brings a body track (as `load::combine` takes them).
    pub fn of(files: &[FileDetection], choice: Choice) -> Reading {
        let mut r = Reading::default();
        for f in files {
            let c = f.detection.convention;
            if f.face {
                r.face = (c, f.version.clone());
            }
            if f.body {
                r.body = (c, f.version.clone(), f.mask_len);
            }
        }
        if let Some(c) = choice.face {
            r.face.0 = c;
        }
        if let Some(c) = choice.body {
            r.body.0 = c;
        }
        r
    }
}

/// The [`Reading`] of `files`, detected or forced by `over`.
pub fn detect_files(files: &[LoadedFile], over: Option<ConventionId>) -> Reading {
    Reading::of(&detect_each(files), Choice::both(over))
}
