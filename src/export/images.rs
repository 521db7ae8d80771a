//! Rendered frames to files: single PNGs, numbered PNG sequences (`frames/f_{frame:04}.png`) and
//! video through an `ffmpeg` process (raw RGBA frames piped to its standard input). Every file is
//! written to a temporary name beside its destination and renamed when complete.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use image::RgbaImage;

/// Why frames could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ImageExportError {
    #[error("{file}: cannot write: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Pattern(String),
    #[error(
        "video output needs ffmpeg, which was not found ({0}); install it (Debian: apt-get install ffmpeg) or write PNG frames with --output 'frames/f_{{frame:04}}.png'"
    )]
    NoFfmpeg(String),
    #[error("ffmpeg failed writing {file}: {detail}")]
    Ffmpeg { file: String, detail: String },
}

impl crate::blame::BadInput for ImageExportError {
    /// True when the user's request is at fault (exit 2) rather than the machine.
    fn is_bad_input(&self) -> bool {
        matches!(
            self,
            ImageExportError::Pattern(_) | ImageExportError::NoFfmpeg(_)
        )
    }
}

/// What `--output` names.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum OutputKind {
    /// One PNG.
    Png(PathBuf),
    /// A numbered sequence: the pattern holds `{frame}` or `{frame:0N}`.
    Sequence(String),
    /// A video file (`.mp4`, `.mkv`, `.webm`, `.mov`, `.gif`).
    Video(PathBuf),
}

impl OutputKind {
    /// Classifies an output path.
    pub fn of(path: &str) -> Result<OutputKind, ImageExportError> {
        let ext = Path::new(path)
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        match ext.as_str() {
            "png" if path.contains("{frame") => {
                frame_path(path, 0)?;
                Ok(OutputKind::Sequence(path.to_string()))
            }
            "png" => Ok(OutputKind::Png(PathBuf::from(path))),
            "mp4" | "mkv" | "webm" | "mov" | "gif" => Ok(OutputKind::Video(PathBuf::from(path))),
            _ => Err(ImageExportError::Pattern(format!(
                "{path}: the output must be a .png, a pattern like 'f_{{frame:04}}.png', or a video (.mp4 .mkv .webm .mov .gif)"
            ))),
        }
    }
}

/// The path of frame `n` in a pattern: `{frame}` → `n`, `{frame:04}` → zero-padded to 4.
pub fn frame_path(pattern: &str, n: u64) -> Result<PathBuf, ImageExportError> {
    let start = pattern.find("{frame").ok_or_else(|| {
        ImageExportError::Pattern(format!("{pattern}: no {{frame}} in the pattern"))
    })?;
    let rest = &pattern[start + 6..];
    let end = rest
        .find('}')
        .ok_or_else(|| ImageExportError::Pattern(format!("{pattern}: unclosed {{frame")))?;
    let spec = &rest[..end];
    let width = match spec {
        "" => 0,
        s => s
            .strip_prefix(":0")
            .or_else(|| s.strip_prefix(':'))
            .and_then(|w| w.parse::<usize>().ok())
            .filter(|w| *w <= 12)
            .ok_or_else(|| {
                ImageExportError::Pattern(format!(
                    "{pattern}: the frame number is written {{frame}} or {{frame:0N}}"
                ))
            })?,
    };
    let tail = &rest[end + 1..];
    if tail.contains("{frame") {
        return Err(ImageExportError::Pattern(format!(
            "{pattern}: {{frame}} may appear only once"
        )));
    }
    Ok(PathBuf::from(format!(
        "{}{n:0width$}{tail}",
        &pattern[..start]
    )))
}

/// Writes one PNG atomically (fast compression: sequences are long).
pub fn write_png(path: &Path, img: &RgbaImage) -> Result<(), ImageExportError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| ImageExportError::Io {
            file: dir.display().to_string(),
            source,
        })?;
    }
    crate::formats::write_atomically(path, |w| {
        use image::ImageEncoder;
        let enc = image::codecs::png::PngEncoder::new_with_quality(
            w,
            image::codecs::png::CompressionType::Fast,
            image::codecs::png::FilterType::Adaptive,
        );
        enc.write_image(
            img.as_raw(),
            img.width(),
            img.height(),
            image::ExtendedColorType::Rgba8,
        )
        .map_err(std::io::Error::other)
    })
    .map_err(|e| ImageExportError::Io {
        file: path.display().to_string(),
        source: std::io::Error::other(e.to_string()),
    })
}

/// A video being written by `ffmpeg` into a temporary file.
pub struct VideoWriter {
    /// `None` once finished.
    child: Option<Child>,
    temp: PathBuf,
    path: PathBuf,
    size: (u32, u32),
}

impl VideoWriter {
    /// Starts `ffmpeg` for `width`×`height` frames at `fps`.
    pub fn start(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
    ) -> Result<VideoWriter, ImageExportError> {
        let probe = Command::new("ffmpeg")
            .arg("-version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
        match probe {
            Ok(s) if s.success() => {}
            Ok(s) => {
                return Err(ImageExportError::NoFfmpeg(format!(
                    "ffmpeg -version exited with {s}"
                )));
            }
            Err(e) => return Err(ImageExportError::NoFfmpeg(e.to_string())),
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("mp4")
            .to_ascii_lowercase();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("video");
        let temp = path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()));
        let mut cmd = Command::new("ffmpeg");
        cmd.args([
            "-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba", "-s",
        ])
        .arg(format!("{width}x{height}"))
        .arg("-r")
        .arg(format!("{fps}"))
        .args(["-i", "-"]);
        match ext.as_str() {
            "gif" => {}
            "webm" => {
                cmd.args(["-c:v", "libvpx-vp9", "-pix_fmt", "yuv420p"]);
            }
            _ => {
                // Even dimensions for yuv420p.
                cmd.args([
                    "-c:v",
                    "libx264",
                    "-pix_fmt",
                    "yuv420p",
                    "-vf",
                    "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                ]);
            }
        }
        cmd.arg(&temp)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        let child = cmd
            .spawn()
            .map_err(|e| ImageExportError::NoFfmpeg(e.to_string()))?;
        Ok(VideoWriter {
            child: Some(child),
            temp,
            path: path.to_path_buf(),
            size: (width, height),
        })
    }

    /// Sends one frame.
    pub fn push(&mut self, img: &RgbaImage) -> Result<(), ImageExportError> {
        if img.dimensions() != self.size {
            return Err(ImageExportError::Pattern("a frame of another size".into()));
        }
        let file = self.path.display().to_string();
        let stdin = self
            .child
            .as_mut()
            .and_then(|c| c.stdin.as_mut())
            .ok_or_else(|| ImageExportError::Ffmpeg {
                file: file.clone(),
                detail: "its input is closed".into(),
            })?;
        stdin
            .write_all(img.as_raw())
            .map_err(|e| ImageExportError::Ffmpeg {
                file,
                detail: e.to_string(),
            })
    }

    /// Waits for ffmpeg and renames the finished file into place.
    pub fn finish(mut self) -> Result<(), ImageExportError> {
        let file = self.path.display().to_string();
        let Some(mut child) = self.child.take() else {
            return Err(ImageExportError::Ffmpeg {
                file,
                detail: "already finished".into(),
            });
        };
        // Closing ffmpeg's input ends the video.
        child.stdin = None;
        let out = child
            .wait_with_output()
            .map_err(|e| ImageExportError::Ffmpeg {
                file: file.clone(),
                detail: e.to_string(),
            })?;
        if !out.status.success() {
            let _ = std::fs::remove_file(&self.temp);
            return Err(ImageExportError::Ffmpeg {
                file,
                detail: String::from_utf8_lossy(&out.stderr).trim().to_string(),
            });
        }
        std::fs::rename(&self.temp, &self.path)
            .map_err(|source| ImageExportError::Io { file, source })
    }
}

impl Drop for VideoWriter {
    /// An unfinished video (an error part-way) leaves nothing behind.
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blame::BadInput;

    #[test]
    fn frame_patterns() {
        assert_eq!(
            frame_path("f_{frame:04}.png", 7).unwrap(),
            PathBuf::from("f_0007.png")
        );
        assert_eq!(
            frame_path("d/{frame}.png", 12).unwrap(),
            PathBuf::from("d/12.png")
        );
        assert_eq!(
            frame_path("x{frame:3}.png", 5).unwrap(),
            PathBuf::from("x005.png")
        );
        assert!(frame_path("f_{frame:abc}.png", 1).is_err());
        assert!(frame_path("f_{frame.png", 1).is_err());
        assert!(frame_path("{frame}_{frame}.png", 1).is_err());
    }

    #[test]
    fn output_kinds() {
        assert_eq!(
            OutputKind::of("a.png").unwrap(),
            OutputKind::Png("a.png".into())
        );
        assert_eq!(
            OutputKind::of("f/{frame:04}.png").unwrap(),
            OutputKind::Sequence("f/{frame:04}.png".into())
        );
        assert_eq!(
            OutputKind::of("v.MP4").unwrap(),
            OutputKind::Video("v.MP4".into())
        );
        assert!(OutputKind::of("v.jpg").unwrap_err().is_bad_input());
    }
}
