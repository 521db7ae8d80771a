//! Loading off the UI thread: the files a user names or drops (paired by base name:
//! `x.fap` + `x.bap`, and `x.wav`, `x.epf` beside them), read and combined on a worker thread
//! into a [`Document`]. A failed load reports its error and leaves the current document alone.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};

use crate::anim::{Animation, Track};
use crate::convention::{self, FileDetection};
use crate::load::{self, LoadedFile};

/// Extensions looked for beside a named file with the same base name.
const COMPANIONS: [&str; 5] = ["fap", "bap", "fba", "wav", "epf"];

/// Why files could not be shown (one line, naming the file where there is one).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LoadError {
    /// A file could not be read or decoded: the reader's message.
    #[error("{0}")]
    Read(String),
    /// The files hold no animation.
    #[error("no animation in the files (expected a .fap, .bap or .fba)")]
    NoAnimation,
    /// A live take's new frames do not fit its animation: why.
    #[error("{0}")]
    Append(String),
    /// The sound could not be decoded.
    #[error("{}: {reason}", path.display())]
    Sound {
        /// The `.wav`.
        path: PathBuf,
        /// The decoder's message.
        reason: String,
    },
    /// The loading thread failed.
    #[error("internal error while loading")]
    Internal,
    /// No loading thread could be started: why.
    #[error("could not start loading: {0}")]
    Start(String),
}

/// A loaded animation and what the timeline shows about it.
#[derive(Debug, Clone, Default)]
pub struct Document {
    /// What the title bar shows: the base name(s) of the files.
    pub title: String,
    /// The animation files it came from.
    pub files: Vec<PathBuf>,
    /// The paths it was opened from, as named or dropped (before pairing; empty for the demo):
    /// what the recent list remembers (issue #17).
    pub opened: Vec<PathBuf>,
    /// The combined animation.
    pub animation: Animation,
    /// Reader warnings (`file:line:col: warning: ...`).
    pub warnings: Vec<String>,
    /// Grid frames where the face track's mask changes (and its first frame).
    pub face_markers: Vec<u64>,
    /// Grid frames where the body track's mask changes (and its first frame).
    pub body_markers: Vec<u64>,
    /// Grid frames of the I-planes of an `.fba` stream.
    pub i_planes: Vec<u64>,
    /// A `.wav` beside the animation (played in sync, its waveform shown).
    pub audio: Option<PathBuf>,
    /// The `.wav`'s waveform, or why it could not be read.
    pub waveform: Option<Result<crate::formats::wav::Waveform, LoadError>>,
    /// The `.wav`'s samples, when it could be read.
    pub pcm: Option<Arc<crate::formats::wav::Pcm>>,
    /// An `.epf` beside the animation (checked; shown).
    pub epf: Option<PathBuf>,
    /// The producer convention each animation file points to (`crate::convention`), in the
    /// order `load::combine` took them.
    pub conventions: Vec<FileDetection>,
    /// Times the document grew in place ([`Document::grow`]): with its address, what the
    /// caches of posed frames, curves and pictures are keyed by.
    pub revision: u64,
}

impl Document {
    /// Builds the document of loaded files; `None` paths (the demo) still get markers.
    pub fn from_loaded(files: &[LoadedFile], title: String) -> Result<Document, LoadError> {
        let animation = load::combine(files).map_err(|e| LoadError::Read(e.to_string()))?;
        if animation.face.is_none() && animation.body.is_none() {
            return Err(LoadError::NoAnimation);
        }
        let fps = animation.fps();
        let grid = |number: u32, track_fps: f64| crate::anim::grid_frame(number, track_fps, fps);
        let markers = |t: Option<&Track>| -> Vec<u64> {
            let Some(t) = t else { return Vec::new() };
            let mut out = Vec::new();
            let mut previous = None;
            for r in t.frames() {
                if previous != Some(*r.mask) {
                    out.push(grid(r.number, t.fps()));
                    previous = Some(*r.mask);
                }
            }
            out.dedup();
            out
        };
        let mut i_planes = Vec::new();
        for f in files {
            if let Some(s) = &f.stream {
                let rate = s.frame_rate.unwrap_or(fps);
                i_planes.extend(
                    s.planes
                        .iter()
                        .filter(|p| p.is_intra)
                        .map(|p| grid(p.frame_number, rate)),
                );
            }
        }
        i_planes.sort_unstable();
        i_planes.dedup();
        Ok(Document {
            title,
            files: files.iter().map(|f| f.path.clone()).collect(),
            opened: Vec::new(),
            face_markers: markers(animation.face.as_ref()),
            body_markers: markers(animation.body.as_ref()),
            warnings: files
                .iter()
                .flat_map(|f| f.warnings.iter().map(ToString::to_string))
                .collect(),
            conventions: convention::detect_each(files),
            animation,
            i_planes,
            audio: None,
            waveform: None,
            pcm: None,
            epf: None,
            revision: 0,
        })
    }

    /// Appends the frames of `tail` (a live take's new frames, issue #15) and the mask-change
    /// markers they bring. O(frames of `tail`).
    pub fn grow(&mut self, tail: &Animation) -> Result<(), LoadError> {
        let fps = self.animation.fps();
        let before = self.animation.records();
        let last_masks = [&self.animation.face, &self.animation.body].map(|t| {
            t.as_ref()
                .and_then(|t| t.len().checked_sub(1).map(|i| *t.frame(i).mask))
        });
        self.animation
            .append(tail)
            .map_err(|e| LoadError::Append(e.to_string()))?;
        let grown = [
            (&self.animation.face, before.face, &mut self.face_markers),
            (&self.animation.body, before.body, &mut self.body_markers),
        ];
        for ((track, from, markers), mut previous) in grown.into_iter().zip(last_masks) {
            let Some(t) = track else { continue };
            for i in from..t.len() {
                let r = t.frame(i);
                if previous != Some(*r.mask) {
                    let at = crate::anim::grid_frame(r.number, t.fps(), fps);
                    if markers.last() != Some(&at) {
                        markers.push(at);
                    }
                    previous = Some(*r.mask);
                }
            }
        }
        self.revision += 1;
        Ok(())
    }

    /// The bundled demo (`assets/demo.fba` with its voice, `assets/demo.wav`).
    pub fn demo() -> Result<Document, LoadError> {
        let files = load::demo().map_err(|e| LoadError::Read(e.to_string()))?;
        let mut doc = Document::from_loaded(&files, "demo".into())?;
        let sound =
            crate::formats::wav::decode(crate::demo::WAV).map_err(|e| LoadError::Sound {
                path: PathBuf::from("assets/demo.wav"),
                reason: e.to_string(),
            })?;
        doc.pcm = Some(sound.pcm);
        doc.waveform = Some(Ok(sound.waveform));
        doc.audio = Some(PathBuf::from("assets/demo.wav"));
        Ok(doc)
    }

    /// Reads `paths` (with their same-named companions) into a document.
    pub fn load(paths: &[PathBuf]) -> Result<Document, LoadError> {
        let set = pair_files(paths);
        let read = |p: &Path| std::fs::read(p).map_err(|e| e.to_string());
        let mut doc = Document::assemble(&set, &read, &|p| {
            load::load_file(p).map_err(|e| LoadError::Read(e.to_string()))
        })?;
        doc.opened = paths.to_vec();
        Ok(doc)
    }

    /// A document of files handed over as names and bytes (a browser's file input or drop):
    /// the files pair among themselves (`x.fap` + `x.bap` + `x.wav`), as on the desktop.
    pub fn from_bytes(files: &[(String, Vec<u8>)]) -> Result<Document, LoadError> {
        let set: Vec<PathBuf> = files.iter().map(|(n, _)| PathBuf::from(n)).collect();
        let bytes = |p: &Path| {
            files
                .iter()
                .find(|(n, _)| Path::new(n) == p)
                .map(|(_, b)| b.as_slice())
        };
        let read = |p: &Path| {
            bytes(p)
                .map(<[u8]>::to_vec)
                .ok_or_else(|| "not handed over".to_string())
        };
        Document::assemble(&set, &read, &|p| {
            let b = bytes(p).unwrap_or_default();
            load::load_bytes(p, b, &load::LoadOptions::default())
                .map_err(|e| LoadError::Read(e.to_string()))
        })
    }

    /// The document of the paired files `set`: `read` gives a file's bytes (the `.wav` and the
    /// `.epf`; its error does not name the file), `animation` reads an animation file.
    fn assemble(
        set: &[PathBuf],
        read: &dyn Fn(&Path) -> Result<Vec<u8>, String>,
        animation: &dyn Fn(&Path) -> Result<LoadedFile, LoadError>,
    ) -> Result<Document, LoadError> {
        let mut loaded = Vec::new();
        let mut audio = None;
        let mut epf = None;
        for p in set {
            match extension(p).as_deref() {
                Some("wav") => audio = Some(p.clone()),
                Some("epf") => {
                    let bytes =
                        read(p).map_err(|e| LoadError::Read(format!("{}: {e}", p.display())))?;
                    crate::formats::epf::read_epf(bytes.as_slice(), &p.display().to_string())
                        .map_err(|e| LoadError::Read(e.to_string()))?;
                    epf = Some(p.clone());
                }
                _ => loaded.push(animation(p)?),
            }
        }
        let mut title: Vec<String> = set
            .iter()
            .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .collect();
        title.dedup();
        let mut doc = Document::from_loaded(&loaded, title.join(" + "))?;
        let sound = audio.as_ref().map(|p| {
            let sound_error = |reason: String| LoadError::Sound {
                path: p.clone(),
                reason,
            };
            read(p).map_err(&sound_error).and_then(|b| {
                crate::formats::wav::decode(&b).map_err(|e| sound_error(e.to_string()))
            })
        });
        doc.pcm = sound
            .as_ref()
            .and_then(|s| s.as_ref().ok())
            .map(|s| s.pcm.clone());
        doc.waveform = sound.map(|s| s.map(|s| s.waveform));
        if let Some(Err(e)) = &doc.waveform {
            doc.warnings.push(e.to_string());
        }
        doc.audio = audio;
        doc.epf = epf;
        Ok(doc)
    }
}

fn extension(p: &Path) -> Option<String> {
    p.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// The files to read for `paths`: each named file, then the existing `.fap`, `.bap`, `.wav` and
/// `.epf` with the same base name beside it (an `.fba` already holds face and body: no `.fap`
/// or `.bap` is added to it). Order kept, no duplicates.
pub fn pair_files(paths: &[PathBuf]) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    let push = |out: &mut Vec<PathBuf>, p: PathBuf| {
        if !out.contains(&p) {
            out.push(p);
        }
    };
    for p in paths {
        push(&mut out, p.clone());
    }
    let has = |out: &[PathBuf], ext: &str| out.iter().any(|p| extension(p).as_deref() == Some(ext));
    for p in paths {
        for ext in COMPANIONS {
            let c = p.with_extension(ext);
            let animation = matches!(ext, "fap" | "bap" | "fba");
            // One face and one body source only: do not pair a second one.
            let taken = has(&out, ext)
                || (animation && has(&out, "fba"))
                || (ext == "fba" && (has(&out, "fap") || has(&out, "bap")));
            if !taken && c != *p && c.is_file() {
                push(&mut out, c);
            }
        }
    }
    out
}

/// A finished load: its request number and the document or the error to show.
type Outcome = (u64, Result<Document, LoadError>);

/// Runs loads on worker threads and hands back the newest one that finished.
pub struct Loader {
    tx: Sender<Outcome>,
    rx: Receiver<Outcome>,
    requested: u64,
    pending: u64,
}

impl Default for Loader {
    fn default() -> Self {
        let (tx, rx) = channel();
        Loader {
            tx,
            rx,
            requested: 0,
            pending: 0,
        }
    }
}

impl Loader {
    /// Starts loading `paths` on a worker thread.
    pub fn request(&mut self, paths: Vec<PathBuf>) {
        self.requested += 1;
        self.pending += 1;
        let id = self.requested;
        let tx = self.tx.clone();
        let spawned = std::thread::Builder::new()
            .name("fbaview-load".into())
            .spawn(move || {
                let result = std::panic::catch_unwind(|| Document::load(&paths))
                    .unwrap_or(Err(LoadError::Internal));
                // The receiver lives as long as the app; a failed send means it is gone.
                let _ = tx.send((id, result));
            });
        if let Err(e) = spawned {
            let _ = self.tx.send((id, Err(LoadError::Start(e.to_string()))));
        }
    }

    /// Loads still running.
    pub fn pending(&self) -> u64 {
        self.pending
    }

    /// Finished loads since the last call, oldest first; results of loads that a newer request
    /// superseded while running are dropped.
    pub fn poll(&mut self) -> Vec<Result<Arc<Document>, LoadError>> {
        let mut out = Vec::new();
        while let Ok((id, r)) = self.rx.try_recv() {
            self.pending = self.pending.saturating_sub(1);
            if id == self.requested || r.is_err() {
                out.push(r.map(Arc::new));
            }
        }
        out
    }

    /// Waits (at most `timeout`) until no load is running; for tests and the smoke script.
    pub fn wait(&mut self, timeout: std::time::Duration) -> Vec<Result<Arc<Document>, LoadError>> {
        let deadline = web_time::Instant::now() + timeout;
        let mut out = self.poll();
        while self.pending > 0 {
            let left = deadline.saturating_duration_since(web_time::Instant::now());
            match self.rx.recv_timeout(left) {
                Ok((id, r)) => {
                    self.pending -= 1;
                    if id == self.requested || r.is_err() {
                        out.push(r.map(Arc::new));
                    }
                }
                Err(_) => break,
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn demo_is_the_encoded_stream_with_its_voice() {
        let d = Document::demo().unwrap();
        // 10 s at 25 fps, one I-plane (the masks never change), the wav as long as the motion.
        assert_eq!(d.animation.frame_count(), 250);
        assert_eq!(d.i_planes, [0]);
        assert_eq!(d.face_markers.first(), Some(&0));
        assert!(!d.body_markers.is_empty());
        let pcm = d.pcm.as_ref().expect("the demo's sound");
        assert_eq!((pcm.rate, pcm.channels), (16_000, 1));
        assert_eq!(pcm.frames(), 160_000);
        assert!(matches!(&d.waveform, Some(Ok(w)) if (w.duration - 10.0).abs() < 1e-9));
    }

    #[test]
    fn pairs_by_base_name() {
        let dir = tempfile::tempdir().unwrap();
        for n in ["x.fap", "x.bap", "x.wav", "y.bap"] {
            std::fs::write(dir.path().join(n), "").unwrap();
        }
        let got = pair_files(&[dir.path().join("x.fap")]);
        let names: Vec<_> = got
            .iter()
            .map(|p| p.file_name().unwrap().to_str().unwrap().to_owned())
            .collect();
        assert_eq!(names, ["x.fap", "x.bap", "x.wav"]);
        // A body file already named is not replaced by the same-named one.
        let got = pair_files(&[dir.path().join("x.fap"), dir.path().join("y.bap")]);
        assert_eq!(got.len(), 3, "{got:?}");
    }

    #[test]
    fn a_bad_file_is_an_error_with_its_position() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.fap");
        std::fs::write(&p, "2.1 bad 25 3\n1 1 x\n").unwrap();
        let e = Document::load(&[p]).unwrap_err().to_string();
        assert!(e.contains("bad.fap"), "{e}");
        let mut l = Loader::default();
        l.request(vec![dir.path().join("missing.bap")]);
        let r = l.wait(std::time::Duration::from_secs(10));
        assert_eq!(r.len(), 1);
        assert!(r[0].is_err());
        assert_eq!(l.pending(), 0);
    }
}
