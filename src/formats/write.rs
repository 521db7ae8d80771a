//! Writing the text formats: the shared frame writer and atomic file replacement.

use std::fs;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use super::Error;
use crate::anim::{Track, TrackKind};

/// Writes `path` through a temporary file in the same folder that is renamed over the target
/// only once everything was written and flushed, so a failed export never leaves a half file.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), Error> {
    let io_err = |source| Error::Io {
        file: path.display().to_string(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let base = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{base}.{}.tmp", std::process::id()));
    let result = (|| {
        let f = fs::File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 16, f);
        write(&mut w)?;
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io_err(e));
    }
    Ok(())
}

/// The header name as written: never empty, and without the bytes the reader splits tokens on
/// (ASCII blanks, which become single spaces) or refuses (other control characters, which
/// become `_`). Other characters, non-ASCII blanks included, are kept as they are.
pub(crate) fn header_name(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| match c {
            ' ' | '\t' | '\r' | '\n' | '\x0b' | '\x0c' => ' ',
            c if c.is_ascii_control() => '_',
            c => c,
        })
        .collect();
    let cleaned = cleaned
        .split(' ')
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join(" ");
    if cleaned.is_empty() {
        "unnamed".into()
    } else {
        cleaned
    }
}

/// The header line `version name fps frames`, or why it cannot be written: the reader refuses
/// lines over [`MAX_LINE_LEN`](super::lex::MAX_LINE_LEN) bytes, and a name can grow when written
/// (an invalid UTF-8 byte read as U+FFFD takes three). The rate is written in the shorter of its
/// plain and exponent forms, both of which read back exactly.
pub(crate) fn header_line(
    file: &str,
    version: &str,
    name: &str,
    track: &Track,
) -> Result<String, Error> {
    if !track.fps().is_finite() || track.fps() <= 0.0 {
        return Err(Error::Unwritable {
            file: file.to_string(),
            reason: format!("frame rate {} fps (a file's must be positive)", track.fps()),
        });
    }
    let plain = track.fps().to_string();
    let exp = format!("{:e}", track.fps());
    let fps = if exp.len() < plain.len() { exp } else { plain };
    let line = format!("{version} {} {fps} {}", header_name(name), track.len());
    if line.len() > super::lex::MAX_LINE_LEN {
        return Err(Error::Unwritable {
            file: file.to_string(),
            reason: format!(
                "the header line would be {} bytes, over the {}-byte line limit of the format's \
                 readers",
                line.len(),
                super::lex::MAX_LINE_LEN
            ),
        });
    }
    Ok(line)
}

/// Writes the header line (from [`header_line`]), then per frame a mask line of `mask_len`
/// entries (entry i is parameter index i) and a line with the frame number and the values.
pub(crate) fn write_track(
    w: &mut dyn Write,
    header: &str,
    track: &Track,
    mask_len: usize,
) -> io::Result<()> {
    debug_assert!(mask_len >= track.kind().params().min(mask_len));
    writeln!(w, "{header}")?;
    let mut mask_line = Vec::with_capacity(mask_len * 2);
    let mut last_mask = None;
    let mut value_line = String::with_capacity(4096);
    for f in track.frames() {
        if last_mask != Some(f.mask) {
            mask_line.clear();
            for i in 0..mask_len {
                if i > 0 {
                    mask_line.push(b' ');
                }
                mask_line.push(if f.mask.get(i) { b'1' } else { b'0' });
            }
            mask_line.push(b'\n');
            last_mask = Some(f.mask);
        }
        w.write_all(&mask_line)?;
        value_line.clear();
        use std::fmt::Write as _;
        let _ = write!(value_line, "{}", f.number);
        for v in f.values {
            // + 0.0 turns -0.0 into 0.0: `-0` would read back as +0 anyway, and this keeps the
            // output a fixed point of read-then-write.
            let _ = write!(value_line, " {}", v + 0.0);
        }
        value_line.push('\n');
        w.write_all(value_line.as_bytes())?;
    }
    Ok(())
}

/// Writes a track as a text file body to `w` (`file` names the target in errors): the header is
/// checked first, so an unwritable animation writes nothing.
pub(crate) fn write_text_track(
    w: &mut dyn Write,
    file: &str,
    version: &str,
    name: &str,
    track: &Track,
    mask_len: usize,
) -> Result<(), Error> {
    let header = header_line(file, version, name, track)?;
    write_track(w, &header, track, mask_len).map_err(|source| Error::Io {
        file: file.to_string(),
        source,
    })
}

/// [`write_text_track`] to a file, atomically (temporary file, then rename).
pub(crate) fn write_text_track_file(
    path: &Path,
    version: &str,
    name: &str,
    track: &Track,
    mask_len: usize,
) -> Result<(), Error> {
    let header = header_line(&path.display().to_string(), version, name, track)?;
    write_atomically(path, |w| write_track(w, &header, track, mask_len))
}

/// True when the track sets a parameter at or beyond index `n`.
pub(crate) fn uses_beyond(track: &Track, n: usize) -> bool {
    track.ever_set().iter().any(|i| i >= n)
}

/// The kind check shared by the writers.
pub(crate) fn expect_kind(track: &Track, kind: TrackKind) -> bool {
    track.kind() == kind
}
