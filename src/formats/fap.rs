//! `.fap` files: ASCII FAP streams (overview Annex A; `docs/BITSTREAM.md` §8.1).
//!
//! Accepted variants (all seen in `../shared/samples/`): 68- and 69-entry masks (Greta Java
//! writes FAPs 1–69); no header line (SEMAINE: 25 fps assumed); FAP 1/2 written as 4/6 values
//! or as one value each; CRLF; comment lines anywhere; float or integer values; `inf`/`nan`
//! (clamped, with a warning); frame numbers that skip or a header count that disagrees.

use std::io::{BufRead, Write};
use std::path::Path;

use super::lex::Token;
use super::text_track::{self, MaskLayout, TrackFormat, read_number};
use super::write::{expect_kind, write_text_track, write_text_track_file};
use super::{Error, Loaded, Pos, SyntaxError, Warnings};
use crate::anim::{Animation, Track, TrackKind};
use crate::standard::NUM_FAPS;
use crate::standard::fap::fap;

/// The FAP file version we write.
pub const WRITE_VERSION: &str = "2.1";

pub(crate) struct FapFormat;

impl TrackFormat for FapFormat {
    const KIND: TrackKind = TrackKind::Face;
    const FORMAT: &'static str = "fap";

    fn layout(len: usize, warnings: &mut Warnings, pos: Pos) -> Result<MaskLayout, String> {
        match len {
            68 => Ok(MaskLayout {
                len,
                params: (0..68).map(Some).collect(),
            }),
            69 => {
                warnings.push(
                    "mask-69",
                    pos,
                    "69-entry FAP masks (as Greta Java writes them); entry 69 names no FAP and is ignored",
                );
                Ok(MaskLayout {
                    len,
                    params: (0..68).map(Some).chain([None]).collect(),
                })
            }
            _ => Err(format!("expected {NUM_FAPS} (or 69, as Greta Java writes)")),
        }
    }

    fn tokens_for(param: Option<usize>) -> (usize, usize) {
        match param {
            Some(0) => (4, 1),
            Some(1) => (6, 1),
            _ => (1, 1),
        }
    }

    fn read_value(
        param: usize,
        toks: &mut dyn Iterator<Item = Token<'_>>,
        single: bool,
        out: &mut Vec<f32>,
        warnings: &mut Warnings,
    ) -> Result<(), (Pos, SyntaxError)> {
        // (field name, maximum) of the high-level fields, in file order.
        const VISEME: [(&str, f32); 4] = [
            ("viseme_select1", 14.0),
            ("viseme_select2", 14.0),
            ("viseme_blend", 63.0),
            ("viseme_def", 1.0),
        ];
        const EXPRESSION: [(&str, f32); 6] = [
            ("expression_select1", 6.0),
            ("expression_intensity1", 63.0),
            ("expression_select2", 6.0),
            ("expression_intensity2", 63.0),
            ("init_face", 1.0),
            ("expression_def", 1.0),
        ];
        let fields: &[(&str, f32)] = match param {
            0 => &VISEME,
            1 => &EXPRESSION,
            _ => {
                let def = fap(param as u8 + 1).expect("FAP index from the mask layout");
                let (v, _) = read_number(
                    toks,
                    &|| format!("FAP {} {}", def.number, def.name),
                    def.value_range(),
                    warnings,
                )?;
                out.push(v);
                return Ok(());
            }
        };
        let n = if single { 1 } else { fields.len() };
        let start = out.len();
        for &(name, max) in &fields[..n] {
            let (v, pos) = read_number(toks, &|| name.to_string(), (0.0, max), warnings)?;
            let fixed = v.round().clamp(0.0, max);
            if fixed != v {
                warnings.push(
                    "high-level-range",
                    pos,
                    format!("{name} must be a whole number 0..={max}, found {v}; read as {fixed}"),
                );
            }
            out.push(fixed);
        }
        if single {
            // One value: the first selection at full weight (blend / intensity 63), nothing else.
            match param {
                0 => out.extend_from_slice(&[0.0, 63.0, 0.0]),
                _ => out.extend_from_slice(&[63.0, 0.0, 0.0, 0.0, 0.0]),
            }
        }
        debug_assert_eq!(out.len() - start, fields.len());
        Ok(())
    }
}

/// Reads a `.fap` stream. `file` names the source in errors and warnings.
pub fn read_fap<R: BufRead>(reader: R, file: &str) -> Result<Loaded<Animation>, Error> {
    Ok(face_animation(
        text_track::read::<FapFormat, R>(reader, file)?,
        file,
    ))
}

/// The animation of a face track read from `file` (named after the file when the header has no
/// name).
pub(crate) fn face_animation(loaded: Loaded<(String, Track)>, file: &str) -> Loaded<Animation> {
    let (name, track) = loaded.value;
    Loaded {
        value: Animation {
            name: if name.is_empty() { stem(file) } else { name },
            face: Some(track),
            body: None,
        },
        source: loaded.source,
        warnings: loaded.warnings,
    }
}

/// Reads a `.fap` file.
pub fn read_fap_file(path: &Path) -> Result<Loaded<Animation>, Error> {
    let f = std::fs::File::open(path).map_err(|source| Error::Io {
        file: path.display().to_string(),
        source,
    })?;
    read_fap(
        std::io::BufReader::with_capacity(1 << 16, f),
        &path.display().to_string(),
    )
}

fn face_track<'a>(anim: &'a Animation, file: &str) -> Result<&'a crate::anim::Track, Error> {
    anim.face
        .as_ref()
        .filter(|t| expect_kind(t, TrackKind::Face))
        .ok_or_else(|| Error::Unwritable {
            file: file.to_string(),
            reason: "the animation has no face track (no FAPs)".into(),
        })
}

/// Writes the face track as a version 2.1 `.fap` with 68-entry masks.
pub fn write_fap(anim: &Animation, w: &mut dyn Write) -> Result<(), Error> {
    let track = face_track(anim, "<fap>")?;
    write_text_track(w, "<fap>", WRITE_VERSION, &anim.name, track, NUM_FAPS)
}

/// Writes a `.fap` file atomically (temporary file, then rename).
pub fn write_fap_file(anim: &Animation, path: &Path) -> Result<(), Error> {
    let track = face_track(anim, &path.display().to_string())?;
    write_text_track_file(path, WRITE_VERSION, &anim.name, track, NUM_FAPS)
}

/// The file stem of a path-like name, used as the sequence name of a header-less file.
pub(crate) fn stem(file: &str) -> String {
    Path::new(file)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default()
}
