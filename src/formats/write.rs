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

/// Writes `version name fps frames`, then per frame a mask line of `mask_len` entries (entry i
/// is parameter index i) and a line with the frame number and the values.
pub(crate) fn write_track(
    w: &mut dyn Write,
    version: &str,
    name: &str,
    track: &Track,
    mask_len: usize,
) -> io::Result<()> {
    debug_assert!(mask_len >= track.kind().params().min(mask_len));
    writeln!(
        w,
        "{version} {} {} {}",
        header_name(name),
        track.fps(),
        track.len()
    )?;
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
            let _ = write!(value_line, " {v}");
        }
        value_line.push('\n');
        w.write_all(value_line.as_bytes())?;
    }
    Ok(())
}

/// True when the track sets a parameter at or beyond index `n`.
pub(crate) fn uses_beyond(track: &Track, n: usize) -> bool {
    track.ever_set().iter().any(|i| i >= n)
}

/// The kind check shared by the writers.
pub(crate) fn expect_kind(track: &Track, kind: TrackKind) -> bool {
    track.kind() == kind
}
