//! Remembered settings (issue #17, point 4): the window's size and position, the panel layout,
//! the camera preset, the overlays, the anti-aliasing choice and the last
//! [`RECENT_MAX`] opened files, kept from one run of the viewer to the next.
//!
//! [`Settings`] is plain data, read and written as JSON. Every field has a default, so an older
//! or partial file still loads, and unknown fields are ignored (a newer viewer's file loads in an
//! older one). Where the settings are kept is behind [`SettingsStore`]: [`FileStore`] keeps them
//! in `settings.json` under the XDG config directory ([`config_dir`]), written atomically; a web
//! build would keep them in the browser. [`super::App`] knows only the trait.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::session::{Antialiasing, Param, ViewOptions};
use crate::stage::{CameraPreset, Overlays};

/// How many opened files the recent list keeps.
pub const RECENT_MAX: usize = 10;

/// The settings file's name in its directory.
pub const FILE_NAME: &str = "settings.json";

/// The environment variable naming the directory that holds `settings.json` (before
/// `$XDG_CONFIG_HOME/fbaview` and `$HOME/.config/fbaview`).
pub const CONFIG_DIR_VAR: &str = "FBAVIEW_CONFIG_DIR";

/// Everything the viewer remembers between runs (issue #17).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The window's size, position and state.
    pub window: WindowSettings,
    /// The inspector panel.
    pub inspector: InspectorSettings,
    /// The camera preset last chosen.
    pub camera: CameraPreset,
    /// Skeleton, joints, feature points, grid, wireframe.
    pub overlays: Overlays,
    /// Joint names and feature point labels.
    pub labels: bool,
    /// FAP displacement vectors.
    pub fap_vectors: bool,
    /// The camera follows the figure.
    pub follow: bool,
    /// The anti-aliasing the user chose (`None`: the adapter's default, decided anew each run).
    pub antialiasing: Option<Antialiasing>,
    /// The files opened last, most recent first.
    pub recent: RecentFiles,
}

impl Default for Settings {
    /// What a viewer starts with when nothing is remembered.
    fn default() -> Self {
        let view = ViewOptions::default();
        Settings {
            window: WindowSettings::default(),
            inspector: InspectorSettings::default(),
            camera: CameraPreset::Upper,
            overlays: view.overlays,
            labels: view.labels,
            fap_vectors: view.fap_vectors,
            follow: view.follow,
            antialiasing: None,
            recent: RecentFiles::default(),
        }
    }
}

/// The window as it was when the viewer closed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct WindowSettings {
    /// The inner size (what egui lays out in) in logical pixels.
    pub size: Option<WindowSize>,
    /// The outer position (the top-left corner of the decorations) in physical screen pixels,
    /// where the platform tells it (X11, Windows, macOS; not Wayland).
    pub position: Option<WindowPosition>,
    /// Maximised: `size` and `position` are then those from before (or of an earlier run).
    pub maximized: bool,
}

/// A window's inner size, logical pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WindowSize {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

impl WindowSize {
    /// The sizes a window may be restored to (those `--size` accepts).
    pub const RANGE: std::ops::RangeInclusive<u32> = 16..=8192;

    /// Both sides within [`WindowSize::RANGE`].
    pub fn is_sensible(self) -> bool {
        Self::RANGE.contains(&self.width) && Self::RANGE.contains(&self.height)
    }
}

/// A window's outer position, physical screen pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WindowPosition {
    /// Left edge.
    pub x: i32,
    /// Top edge.
    pub y: i32,
}

/// The inspector panel's layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct InspectorSettings {
    /// The panel is shown.
    pub open: bool,
    /// Its width in points, margins included (`None`: egui's default).
    pub width: Option<f32>,
    /// It lists every parameter set so far.
    pub show_all_set: bool,
    /// The parameters in the curve plot.
    pub plotted: Vec<Param>,
}

impl Default for InspectorSettings {
    fn default() -> Self {
        InspectorSettings {
            open: true,
            width: None,
            show_all_set: false,
            plotted: Vec::new(),
        }
    }
}

impl Settings {
    /// Reads settings from JSON text; a syntax error or a value of the wrong shape is
    /// `LINE:COLUMN: message` (serde's message without its own "at line … column …").
    pub fn from_json(text: &[u8]) -> Result<Settings, JsonError> {
        serde_json::from_slice::<Settings>(text)
            .map(Settings::sanitized)
            .map_err(|e| {
                let full = e.to_string();
                let suffix = format!(" at line {} column {}", e.line(), e.column());
                let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
                JsonError {
                    line: e.line(),
                    column: e.column(),
                    message,
                }
            })
    }

    /// The settings as pretty-printed JSON, ending in a newline.
    pub fn to_json(&self) -> String {
        // Plain data with string keys and UTF-8 paths only (`RecentFiles::add` keeps no other):
        // serialising cannot fail.
        let mut s = serde_json::to_string_pretty(self).unwrap_or_else(|_| "{}".into());
        s.push('\n');
        s
    }

    /// Values a viewer can use: a window size out of range, a width that is not a positive
    /// number, parameters that do not exist, or a recent list with duplicates or over
    /// [`RECENT_MAX`] (a hand-edited file) are dropped or trimmed.
    pub fn sanitized(mut self) -> Settings {
        if self.window.size.is_some_and(|s| !s.is_sensible()) {
            self.window.size = None;
        }
        self.inspector.width = self
            .inspector
            .width
            .filter(|w| w.is_finite() && (1.0..=16384.0).contains(w));
        self.inspector.plotted.retain(|p| match *p {
            Param::Fap(n) => (3..=68).contains(&n) && crate::standard::fap::fap(n).is_some(),
            Param::Bap(n) => crate::standard::bap::bap(n).is_some(),
        });
        let mut seen = Vec::new();
        self.inspector.plotted.retain(|p| {
            let new = !seen.contains(p);
            seen.push(*p);
            new
        });
        let mut recent = RecentFiles::default();
        for r in self.recent.0.iter().rev() {
            recent.add(r.files.clone());
        }
        self.recent = recent;
        self
    }
}

/// One entry of the recent list: the files opened together (usually one; `fbaview a.fap b.bap`
/// gives two), absolute. In JSON a single file is a string, several are an array of strings.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "RecentRepr", into = "RecentRepr")]
pub struct Recent {
    /// The files, as they were named (their same-named companions are paired again on opening).
    pub files: Vec<PathBuf>,
}

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum RecentRepr {
    One(PathBuf),
    Several(Vec<PathBuf>),
}

impl From<RecentRepr> for Recent {
    fn from(r: RecentRepr) -> Self {
        Recent {
            files: match r {
                RecentRepr::One(p) => vec![p],
                RecentRepr::Several(v) => v,
            },
        }
    }
}

impl From<Recent> for RecentRepr {
    fn from(r: Recent) -> Self {
        match <[PathBuf; 1]>::try_from(r.files) {
            Ok([one]) => RecentRepr::One(one),
            Err(several) => RecentRepr::Several(several),
        }
    }
}

impl Recent {
    /// The file names joined by ` + ` (`talk.fap`, `a.fap + b.bap`).
    pub fn label(&self) -> String {
        self.files
            .iter()
            .map(|p| {
                p.file_name()
                    .unwrap_or(p.as_os_str())
                    .to_string_lossy()
                    .into_owned()
            })
            .collect::<Vec<_>>()
            .join(" + ")
    }

    /// The full paths, one a line.
    pub fn paths(&self) -> String {
        self.files
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// Every file is still there.
    pub fn exists(&self) -> bool {
        self.files.iter().all(|p| p.is_file())
    }
}

/// The files opened last, most recent first, at most [`RECENT_MAX`], no entry twice.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct RecentFiles(Vec<Recent>);

impl RecentFiles {
    /// Puts `files` first (moving it there when already listed) and drops the oldest beyond
    /// [`RECENT_MAX`]; relative paths are made absolute. Nothing changes for an empty list or a
    /// path that is not UTF-8 (JSON could not hold it). Returns whether the list changed.
    pub fn add(&mut self, files: Vec<PathBuf>) -> bool {
        let files: Vec<PathBuf> = files
            .into_iter()
            .map(|p| std::path::absolute(&p).unwrap_or(p))
            .collect();
        if files.is_empty() || files.iter().any(|p| p.to_str().is_none()) {
            return false;
        }
        let entry = Recent { files };
        if self.0.first() == Some(&entry) {
            return false;
        }
        self.0.retain(|r| *r != entry);
        self.0.insert(0, entry);
        self.0.truncate(RECENT_MAX);
        true
    }

    /// The entries, most recent first.
    pub fn entries(&self) -> &[Recent] {
        &self.0
    }

    /// No entries.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Forgets every entry.
    pub fn clear(&mut self) {
        self.0.clear();
    }
}

/// Where and why a settings file is not settings: `LINE:COLUMN: message`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{line}:{column}: {message}")]
pub struct JsonError {
    /// The line, from 1.
    pub line: usize,
    /// The column, from 1.
    pub column: usize,
    /// What the JSON reader said.
    pub message: String,
}

/// Why settings could not be read or kept: one line naming where.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SettingsError {
    /// The file could not be read or written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        reason: String,
    },
    /// What the file holds is not settings.
    #[error("{}:{at}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// `LINE:COLUMN: message` ([`Settings::from_json`]).
        at: JsonError,
    },
    /// The unreadable file could not be kept aside before the save.
    #[error("{}: cannot keep the unreadable file as {}: {reason}", path.display(), kept.display())]
    KeepCorrupt {
        /// The file.
        path: PathBuf,
        /// Where it was to be kept.
        kept: PathBuf,
        /// What the system said.
        reason: String,
    },
}

/// Where settings are kept: a file ([`FileStore`]), or in a web build the browser's storage.
pub trait SettingsStore {
    /// The kept settings: `Ok(None)` when none are kept yet; `Err` (one line naming where and,
    /// for a syntax error, the line and column) when what is kept cannot be read.
    fn load(&mut self) -> Result<Option<Settings>, SettingsError>;

    /// Keeps `settings` in place of what was kept (`Err`: one line saying why not).
    fn save(&mut self, settings: &Settings) -> Result<(), SettingsError>;
}

/// What the viewer remembers that no panel owns (the recent files, the window's geometry), and
/// where it remembers it.
#[derive(Default)]
pub struct Remembered {
    /// The files opened last, most recent first (the toolbar's Recent menu; issue #17).
    pub recent: RecentFiles,
    /// The window's size and position as the window last reported them, or as remembered (the
    /// window opens with them; issue #17).
    pub window: WindowSettings,
    /// Where the settings are kept (`None`: they are not; `--no-settings`, tests).
    store: Option<Box<dyn SettingsStore>>,
    /// A failed save was reported (once a session is enough).
    warned: bool,
}

impl Remembered {
    /// Keeps settings in `store` from now on; returns what it holds.
    pub fn use_store(
        &mut self,
        mut store: Box<dyn SettingsStore>,
    ) -> Result<Option<Settings>, SettingsError> {
        let held = store.load();
        self.store = Some(store);
        held
    }

    /// Keeps `settings` in the store (none: nothing to do). A failure is returned and printed
    /// as one line on stderr (the first one of a session only).
    pub fn save(&mut self, settings: &Settings) -> Result<(), SettingsError> {
        let Some(store) = &mut self.store else {
            return Ok(());
        };
        store.save(settings).inspect_err(|e| {
            if !std::mem::replace(&mut self.warned, true) {
                eprintln!("fbaview: cannot save settings: {e}");
            }
        })
    }
}

/// The directory of `settings.json`: `$FBAVIEW_CONFIG_DIR`, else `$XDG_CONFIG_HOME/fbaview`
/// (an absolute path, as the XDG base directory specification requires), else
/// `$HOME/.config/fbaview`; `None` with none of them set.
pub fn config_dir() -> Option<PathBuf> {
    config_dir_from(|name| std::env::var_os(name))
}

/// [`config_dir`] with the environment read through `var`.
fn config_dir_from(var: impl Fn(&str) -> Option<std::ffi::OsString>) -> Option<PathBuf> {
    let var = |name: &str| var(name).filter(|v| !v.is_empty()).map(PathBuf::from);
    if let Some(d) = var(CONFIG_DIR_VAR) {
        return Some(d);
    }
    if let Some(d) = var("XDG_CONFIG_HOME")
        && d.is_absolute()
    {
        return Some(d.join("fbaview"));
    }
    var("HOME").map(|h| h.join(".config").join("fbaview"))
}

/// Settings in a JSON file, replaced atomically: written to a temporary file in the same
/// directory, flushed to disk, then renamed over the old one, so a crash or a full disk never
/// leaves half a file. A file that could not be parsed is kept beside it as
/// `settings.json.corrupt` before the first save overwrites it.
#[derive(Debug)]
pub struct FileStore {
    path: PathBuf,
    /// The file held something unparsable: move it aside before writing.
    corrupt: bool,
    /// The text last read or written (a save of the same text does not touch the file).
    kept: Option<String>,
}

impl FileStore {
    /// The settings at `path`.
    pub fn new(path: impl Into<PathBuf>) -> FileStore {
        FileStore {
            path: path.into(),
            corrupt: false,
            kept: None,
        }
    }

    /// `settings.json` in [`config_dir`].
    pub fn from_env() -> Option<FileStore> {
        config_dir().map(|d| FileStore::new(d.join(FILE_NAME)))
    }

    /// The file.
    #[cfg(feature = "testing")]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where a corrupt file is kept: `settings.json.corrupt`.
    pub fn corrupt_path(&self) -> PathBuf {
        let mut name = self.path.as_os_str().to_owned();
        name.push(".corrupt");
        PathBuf::from(name)
    }
}

impl SettingsStore for FileStore {
    fn load(&mut self) -> Result<Option<Settings>, SettingsError> {
        let bytes = match std::fs::read(&self.path) {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => {
                return Err(SettingsError::Io {
                    path: self.path.clone(),
                    reason: e.to_string(),
                });
            }
        };
        match Settings::from_json(&bytes) {
            Ok(s) => {
                self.kept = String::from_utf8(bytes).ok();
                Ok(Some(s))
            }
            Err(e) => {
                self.corrupt = true;
                Err(SettingsError::Parse {
                    path: self.path.clone(),
                    at: e,
                })
            }
        }
    }

    fn save(&mut self, settings: &Settings) -> Result<(), SettingsError> {
        let text = settings.to_json();
        if self.kept.as_deref() == Some(text.as_str()) && self.path.is_file() {
            return Ok(());
        }
        let here = |e: std::io::Error| SettingsError::Io {
            path: self.path.clone(),
            reason: e.to_string(),
        };
        let dir = match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir).map_err(here)?;
        if self.corrupt {
            match std::fs::rename(&self.path, self.corrupt_path()) {
                Ok(()) => {}
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(SettingsError::KeepCorrupt {
                        path: self.path.clone(),
                        kept: self.corrupt_path(),
                        reason: e.to_string(),
                    });
                }
            }
            self.corrupt = false;
        }
        write_atomically(&self.path, &dir, text.as_bytes()).map_err(here)?;
        self.kept = Some(text);
        Ok(())
    }
}

/// Writes `bytes` to `path` through a temporary file in `dir` (the same file system, so the
/// rename is atomic).
fn write_atomically(path: &Path, dir: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| FILE_NAME.into());
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let written = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&tmp);
    } else if let Ok(d) = std::fs::File::open(dir) {
        // The rename itself reaches the disk with the directory.
        let _ = d.sync_all();
    }
    written
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> PathBuf {
        PathBuf::from(format!("/music/{s}"))
    }

    #[test]
    fn the_recent_list_puts_the_newest_first_once_and_keeps_ten() {
        let mut r = RecentFiles::default();
        assert!(r.add(vec![p("a.fap")]));
        assert!(r.add(vec![p("b.bap")]));
        assert!(!r.add(vec![p("b.bap")]), "already first: no change");
        assert!(r.add(vec![p("a.fap")]), "moved to the front");
        let labels: Vec<String> = r.entries().iter().map(Recent::label).collect();
        assert_eq!(labels, ["a.fap", "b.bap"]);
        assert!(!r.add(vec![]), "nothing opened");
        for i in 0..12 {
            r.add(vec![p(&format!("{i}.fap"))]);
        }
        assert_eq!(r.entries().len(), RECENT_MAX);
        assert_eq!(r.entries()[0].label(), "11.fap");
        assert_eq!(r.entries()[9].label(), "2.fap");
        // Files opened together are one entry, distinct from each alone.
        r.add(vec![p("x.fap"), p("y.bap")]);
        r.add(vec![p("x.fap")]);
        assert_eq!(r.entries()[1].label(), "x.fap + y.bap");
        assert_eq!(r.entries()[0].label(), "x.fap");
        assert_eq!(r.entries().len(), RECENT_MAX);
    }

    #[test]
    fn recent_paths_are_absolute() {
        let mut r = RecentFiles::default();
        r.add(vec![PathBuf::from("talk.fap")]);
        let f = &r.entries()[0].files[0];
        assert!(f.is_absolute(), "{f:?}");
        assert_eq!(f, &std::env::current_dir().unwrap().join("talk.fap"));
        // `./talk.fap` is the same file: no second entry.
        r.add(vec![PathBuf::from("./talk.fap")]);
        assert_eq!(r.entries().len(), 1);
    }

    #[test]
    fn json_round_trip_with_one_and_several_files_per_entry() {
        let mut s = Settings::default();
        s.recent.add(vec![p("a.fap"), p("b.bap")]);
        s.recent.add(vec![p("talk.fap")]);
        s.inspector.plotted = vec![Param::Fap(3), Param::Bap(39)];
        s.camera = CameraPreset::ThreeQuarter;
        s.antialiasing = Some(Antialiasing::WhenStill);
        let json = s.to_json();
        assert!(json.contains("\"/music/talk.fap\""), "{json}");
        assert!(json.contains("\"three-quarter\""), "{json}");
        assert!(json.contains("\"still\""), "{json}");
        assert!(json.contains("{\n        \"fap\": 3\n      }"), "{json}");
        assert_eq!(Settings::from_json(json.as_bytes()).unwrap(), s);
    }

    #[test]
    fn partial_and_newer_files_load_with_defaults_for_the_rest() {
        let s = Settings::from_json(
            br#"{"camera": "face", "overlays": {"skeleton": true}, "from_a_newer_viewer": 1}"#,
        )
        .unwrap();
        assert_eq!(s.camera, CameraPreset::Face);
        assert!(s.overlays.skeleton && !s.overlays.grid);
        assert_eq!(s.inspector, InspectorSettings::default());
        assert_eq!(s.labels, Settings::default().labels);
        assert_eq!(Settings::from_json(b"{}").unwrap(), Settings::default());
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = Settings::from_json(b"{\n  \"camera\": ").unwrap_err();
        assert_eq!(e.to_string(), "2:12: EOF while parsing a value");
        assert_eq!((e.line, e.column), (2, 12));
        let e = Settings::from_json(b"{\"camera\": \"fisheye\"}")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("1:20: unknown variant `fisheye`"), "{e}");
        let e = Settings::from_json(b"\n  true").unwrap_err();
        assert_eq!(
            e.to_string(),
            "2:6: invalid type: boolean `true`, expected struct Settings"
        );
    }

    #[test]
    fn out_of_range_values_are_dropped() {
        let s = Settings::from_json(
            br#"{"window": {"size": {"width": 0, "height": 600}},
                 "inspector": {"width": -3, "plotted": [{"fap": 1}, {"fap": 3}, {"fap": 3}, {"bap": 999}]},
                 "recent": ["/a.fap", "/a.fap", ["/b.fap", "/b.bap"]]}"#,
        )
        .unwrap();
        assert_eq!(s.window.size, None);
        assert_eq!(s.inspector.width, None);
        assert_eq!(s.inspector.plotted, [Param::Fap(3)]);
        let labels: Vec<String> = s.recent.entries().iter().map(Recent::label).collect();
        assert_eq!(labels, ["a.fap", "b.fap + b.bap"]);
    }

    #[test]
    fn the_file_is_replaced_atomically_and_a_corrupt_one_kept_aside() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("deeper").join(FILE_NAME);
        let mut store = FileStore::new(&path);
        assert_eq!(store.load(), Ok(None), "no file yet: defaults, silently");
        let mut s = Settings {
            camera: CameraPreset::Side,
            ..Settings::default()
        };
        store.save(&s).unwrap();
        assert_eq!(FileStore::new(&path).load(), Ok(Some(s.clone())));
        // Only the file itself is left: the temporary one was renamed over it.
        let names = |d: &Path| {
            let mut v: Vec<String> = std::fs::read_dir(d)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            v.sort();
            v
        };
        assert_eq!(names(path.parent().unwrap()), [FILE_NAME]);
        // A reader holding the old file keeps reading the old text: the new one is a new inode.
        let held = std::fs::File::open(&path).unwrap();
        s.camera = CameraPreset::Face;
        store.save(&s).unwrap();
        let old = std::io::read_to_string(held).unwrap();
        assert!(old.contains("\"side\""), "{old}");
        assert!(std::fs::read_to_string(&path).unwrap().contains("\"face\""));

        // Corrupt: the error names file:line:column, and the next save keeps the old text aside.
        std::fs::write(&path, "{\"camera\": ").unwrap();
        let mut store = FileStore::new(&path);
        let e = store.load().unwrap_err().to_string();
        assert_eq!(
            e,
            format!("{}:1:11: EOF while parsing a value", path.display())
        );
        store.save(&Settings::default()).unwrap();
        assert_eq!(
            std::fs::read_to_string(store.corrupt_path()).unwrap(),
            "{\"camera\": "
        );
        assert_eq!(FileStore::new(&path).load(), Ok(Some(Settings::default())));
        assert_eq!(
            names(path.parent().unwrap()),
            [FILE_NAME, "settings.json.corrupt"]
        );
    }

    #[test]
    fn a_failed_write_is_an_error_and_leaves_the_old_file() {
        let dir = tempfile::tempdir().unwrap();
        // The "directory" is a file: nothing can be created in it.
        let blocker = dir.path().join("not-a-dir");
        std::fs::write(&blocker, "x").unwrap();
        let mut store = FileStore::new(blocker.join(FILE_NAME));
        let e = store.save(&Settings::default()).unwrap_err().to_string();
        assert!(
            e.starts_with(&blocker.join(FILE_NAME).display().to_string()),
            "{e}"
        );
        assert!(!e.contains('\n'), "one line: {e}");
        // A directory where the file should be: unreadable, and not written over.
        let path = dir.path().join("dir.json");
        std::fs::create_dir(&path).unwrap();
        let mut store = FileStore::new(&path);
        assert!(store.load().is_err());
        assert!(store.save(&Settings::default()).is_err());
        assert!(path.is_dir());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            2,
            "no temporary file left behind"
        );
    }

    #[test]
    fn the_config_dir_follows_the_environment() {
        fn env(vars: &[(&str, &str)]) -> Option<PathBuf> {
            config_dir_from(|name| {
                vars.iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| std::ffi::OsString::from(v))
            })
        }
        let all: [(&str, &str); 3] = [
            (CONFIG_DIR_VAR, "/tmp/cfg"),
            ("XDG_CONFIG_HOME", "/home/u/.cfg"),
            ("HOME", "/home/u"),
        ];
        assert_eq!(env(&all), Some(PathBuf::from("/tmp/cfg")));
        assert_eq!(env(&all[1..]), Some(PathBuf::from("/home/u/.cfg/fbaview")));
        assert_eq!(
            env(&all[2..]),
            Some(PathBuf::from("/home/u/.config/fbaview"))
        );
        // Empty or relative values do not count (the XDG specification ignores relative ones).
        assert_eq!(
            env(&[
                (CONFIG_DIR_VAR, ""),
                ("XDG_CONFIG_HOME", "rel"),
                ("HOME", "/h")
            ]),
            Some(PathBuf::from("/h/.config/fbaview"))
        );
        assert_eq!(env(&[]), None);
    }
}
