//! Reading files out of the `anny` wheel (a zip archive) without unpacking it
//! (`docs/BODY-AND-FACE.md` §5.2).

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// Where the MakeHuman/MPFB2 data lies inside the wheel.
pub const MPFB2: &str = "anny/data/mpfb2/";
/// Where the Face Units pack's targets lie inside the wheel.
pub const FACE_UNITS: &str = "anny/data/faceunits01/targets/faceunits/";

/// No file the generator reads is near this size; a larger entry is refused rather than
/// unpacked.
const MAX_ENTRY_BYTES: u64 = 64 << 20;

/// An opened wheel.
pub struct Wheel {
    path: PathBuf,
    archive: zip::ZipArchive<File>,
}

impl Wheel {
    /// Opens `path` as a zip archive.
    pub fn open(path: &Path) -> Result<Wheel> {
        let file = File::open(path).with_context(|| format!("opening {}", path.display()))?;
        let archive = zip::ZipArchive::new(file)
            .with_context(|| format!("{}: not a zip archive (a .whl)", path.display()))?;
        Ok(Wheel {
            path: path.to_path_buf(),
            archive,
        })
    }

    /// The bytes of one entry.
    pub fn read(&mut self, name: &str) -> Result<Vec<u8>> {
        let mut entry = self
            .archive
            .by_name(name)
            .with_context(|| format!("{}: no entry {name}", self.path.display()))?;
        if entry.size() > MAX_ENTRY_BYTES {
            bail!(
                "{}: {name} is {} bytes, more than the generator reads",
                self.path.display(),
                entry.size()
            );
        }
        let mut out = Vec::with_capacity(entry.size() as usize);
        (&mut entry)
            .take(MAX_ENTRY_BYTES)
            .read_to_end(&mut out)
            .with_context(|| format!("{}: reading {name}", self.path.display()))?;
        Ok(out)
    }

    /// One entry as UTF-8 text.
    pub fn read_text(&mut self, name: &str) -> Result<String> {
        let bytes = self.read(name)?;
        String::from_utf8(bytes)
            .with_context(|| format!("{}: {name} is not UTF-8 text", self.path.display()))
    }

    /// One entry parsed as JSON.
    pub fn read_json(&mut self, name: &str) -> Result<serde_json::Value> {
        let bytes = self.read(name)?;
        serde_json::from_slice(&bytes)
            .with_context(|| format!("{}: {name} is not valid JSON", self.path.display()))
    }

    /// The names of the entries directly under `prefix` ending in `suffix`, sorted.
    pub fn names(&self, prefix: &str, suffix: &str) -> Vec<String> {
        let mut v: Vec<String> = self
            .archive
            .file_names()
            .filter(|n| {
                n.strip_prefix(prefix)
                    .is_some_and(|rest| !rest.contains('/') && rest.ends_with(suffix))
            })
            .map(str::to_string)
            .collect();
        v.sort();
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn reads_entries_and_lists_a_folder() {
        let path =
            std::env::temp_dir().join(format!("xtask-wheel-test-{}.zip", std::process::id()));
        {
            let f = File::create(&path).unwrap();
            let mut z = zip::ZipWriter::new(f);
            let opts = zip::write::SimpleFileOptions::default()
                .compression_method(zip::CompressionMethod::Deflated);
            for (name, body) in [
                ("a/x.target", "1 0 0 0\n"),
                ("a/b/y.target", "2 0 0 0\n"),
                ("a/z.json", "{\"k\": 1}"),
            ] {
                z.start_file(name, opts).unwrap();
                z.write_all(body.as_bytes()).unwrap();
            }
            z.finish().unwrap();
        }
        let mut w = Wheel::open(&path).unwrap();
        assert_eq!(w.names("a/", ".target"), vec!["a/x.target".to_string()]);
        assert_eq!(w.read_text("a/x.target").unwrap(), "1 0 0 0\n");
        assert_eq!(w.read_json("a/z.json").unwrap()["k"], 1);
        assert!(w.read("a/missing").is_err());
        std::fs::remove_file(&path).unwrap();
        assert!(Wheel::open(Path::new("/nonexistent/anny.whl")).is_err());
    }
}
