//! `.bap` files: ASCII BAP streams (overview Annex B; `docs/BITSTREAM.md` §8.2).
//!
//! The mask length is detected from the first mask line, not from the version (VREng's `hi.bap`
//! says 3.2 but carries 186-entry masks): 186 (3.1), 296 (3.2), 188 (VREng history), 295 (Greta
//! Java, BAPs 1–295) and the pre-standard 169-entry set of old Greta C++, remapped to the
//! standard numbering with [`OLD169_TO_BAP`].

use std::io::{BufRead, Write};
use std::path::Path;

use super::lex::Token;
use super::text_track::{self, MaskLayout, TrackFormat, read_number};
use super::write::{expect_kind, uses_beyond, write_text_track, write_text_track_file};
use super::{Error, Loaded, Pos, SyntaxError, Warnings};
use crate::anim::{Animation, Track, TrackKind};
use crate::standard::bap::{OLD169_TO_BAP, bap};
use crate::standard::{NUM_BAPS, NUM_STANDARD_BAPS};

pub(crate) struct BapFormat;

impl TrackFormat for BapFormat {
    const KIND: TrackKind = TrackKind::Body;
    const FORMAT: &'static str = "bap";

    fn layout(len: usize, warnings: &mut Warnings, pos: Pos) -> Result<MaskLayout, String> {
        let identity = |n: usize| MaskLayout {
            len: n,
            params: (0..n).map(Some).collect(),
        };
        match len {
            186 | 296 => Ok(identity(len)),
            188 => {
                warnings.push(
                    "mask-188",
                    pos,
                    "188-entry BAP masks (old VREng files): entries 187-188 read as extension BAPs",
                );
                Ok(identity(len))
            }
            295 => {
                warnings.push(
                    "mask-295",
                    pos,
                    "295-entry BAP masks (as Greta Java writes them): read as BAPs 1-295",
                );
                Ok(identity(len))
            }
            169 => {
                warnings.push(
                    "mask-169",
                    pos,
                    "pre-standard 169-entry BAP masks (old Greta C++): remapped to the standard \
                     BAP numbering",
                );
                Ok(MaskLayout {
                    len,
                    params: OLD169_TO_BAP
                        .iter()
                        .map(|&n| (n != 0).then(|| usize::from(n) - 1))
                        .collect(),
                })
            }
            _ => Err(
                "expected 186 (BAP file 3.1), 296 (3.2), or one of the known variants 169, 188 \
                 and 295"
                    .into(),
            ),
        }
    }

    fn tokens_for(_param: Option<usize>) -> (usize, usize) {
        (1, 1)
    }

    fn read_value(
        param: usize,
        toks: &mut dyn Iterator<Item = Token<'_>>,
        _single: bool,
        out: &mut Vec<f32>,
        warnings: &mut Warnings,
    ) -> Result<(), (Pos, SyntaxError)> {
        let def = bap(param as u16 + 1).expect("BAP index from the mask layout");
        let (v, _) = read_number(
            toks,
            &|| format!("BAP {} {}", def.number, def.name),
            def.value_range(),
            warnings,
        )?;
        out.push(v);
        Ok(())
    }
}

/// Reads a `.bap` stream. `file` names the source in errors and warnings.
pub fn read_bap<R: BufRead>(reader: R, file: &str) -> Result<Loaded<Animation>, Error> {
    Ok(body_animation(
        text_track::read::<BapFormat, R>(reader, file)?,
        file,
    ))
}

/// The animation of a body track read from `file` (named after the file when the header has no
/// name).
pub(crate) fn body_animation(loaded: Loaded<(String, Track)>, file: &str) -> Loaded<Animation> {
    let (name, track) = loaded.value;
    Loaded {
        value: Animation {
            name: if name.is_empty() {
                super::fap::stem(file)
            } else {
                name
            },
            face: None,
            body: Some(track),
        },
        source: loaded.source,
        warnings: loaded.warnings,
    }
}

/// Reads a `.bap` file.
pub fn read_bap_file(path: &Path) -> Result<Loaded<Animation>, Error> {
    let f = std::fs::File::open(path).map_err(|source| Error::Io {
        file: path.display().to_string(),
        source,
    })?;
    read_bap(
        std::io::BufReader::with_capacity(1 << 16, f),
        &path.display().to_string(),
    )
}

/// The version and mask length we write for a body track: 3.1 with 186 entries when no
/// extension BAP is used, else 3.2 with 296.
pub fn write_layout(track: &Track) -> (&'static str, usize) {
    if uses_beyond(track, NUM_STANDARD_BAPS) {
        ("3.2", NUM_BAPS)
    } else {
        ("3.1", NUM_STANDARD_BAPS)
    }
}

fn body_track<'a>(anim: &'a Animation, file: &str) -> Result<&'a Track, Error> {
    anim.body
        .as_ref()
        .filter(|t| expect_kind(t, TrackKind::Body))
        .ok_or_else(|| Error::Unwritable {
            file: file.to_string(),
            reason: "the animation has no body track (no BAPs)".into(),
        })
}

/// Writes the body track as `.bap` (see [`write_layout`]).
pub fn write_bap(anim: &Animation, w: &mut dyn Write) -> Result<(), Error> {
    let track = body_track(anim, "<bap>")?;
    let (version, len) = write_layout(track);
    write_text_track(w, "<bap>", version, &anim.name, track, len)
}

/// Writes a `.bap` file atomically (temporary file, then rename).
pub fn write_bap_file(anim: &Animation, path: &Path) -> Result<(), Error> {
    let track = body_track(anim, &path.display().to_string())?;
    let (version, len) = write_layout(track);
    write_text_track_file(path, version, &anim.name, track, len)
}
