//! What a batch finished: the manifest of completed outputs in OUTDIR
//! (`.nyquist-manifest.tsv`), each under the key of the options and the
//! input it was made from. `nyquist batch` and `python -m nyquist.ray`
//! read and write the same manifest, so either reruns what the other did
//! only where the options or the input changed.

use std::collections::HashMap;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::image_io::OutFormat;
use crate::options::ResizeOptions;

/// The manifest of completed outputs, in OUTDIR.
pub const MANIFEST: &str = ".nyquist-manifest.tsv";

/// The key an output is recorded under: `options` (with the format every
/// output was asked in, `None` where each keeps its input's) and the
/// input's size and modification time, so that changing any of them
/// redoes the output.
pub fn output_key(options: &ResizeOptions, format: Option<OutFormat>, input: &Path, output: &Path) -> String {
    let jpeg = OutFormat::from_path(output).is_ok_and(|f| f == OutFormat::Jpeg || f == OutFormat::Webp);
    let format = match format {
        None => "Same".to_string(),
        Some(f) => format!("To({f:?})"),
    };
    job_key(&format!("{}|{format}", options.fingerprint(jpeg)), input)
}

/// FNV-1a, for option and input fingerprints.
pub fn fingerprint(s: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The key a finished output is recorded under: the run's options and the
/// input's size and modification time, so that changing either redoes it.
pub fn job_key(options: &str, input: &Path) -> String {
    let meta = std::fs::metadata(input).ok();
    let size = meta.as_ref().map_or(0, |m| m.len());
    let mtime = meta
        .and_then(|m| m.modified().ok())
        .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    fingerprint(&format!("{options}|{size}|{mtime}"))
}

fn escape(p: &Path) -> String {
    p.to_string_lossy().replace('\\', "\\\\").replace('\t', "\\t").replace('\n', "\\n")
}

fn unescape(s: &str) -> String {
    let mut out = String::new();
    let mut it = s.chars();
    while let Some(c) = it.next() {
        if c == '\\' {
            match it.next() {
                Some('t') => out.push('\t'),
                Some('n') => out.push('\n'),
                Some(o) => out.push(o),
                None => {}
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Completed outputs: `rel → key`, appended to as outputs complete. A key
/// vouches for an output only while its file exists, and no file is ever
/// left that a key vouches for wrongly: `nyquist batch` invalidates the
/// line, writes, renames, then records; Ray removes the old output,
/// records, then renames.
#[derive(Debug)]
pub struct Manifest {
    done: HashMap<PathBuf, String>,
    file: Option<Mutex<std::fs::File>>,
}

impl Manifest {
    /// Reads `OUTDIR/.nyquist-manifest.tsv` (missing is empty).
    pub fn load(outdir: &Path) -> Manifest {
        let mut done = HashMap::new();
        if let Ok(text) = std::fs::read_to_string(outdir.join(MANIFEST)) {
            for line in text.lines() {
                if let Some((key, rel)) = line.split_once('\t') {
                    done.insert(PathBuf::from(unescape(rel)), key.to_string());
                }
            }
        }
        Manifest { done, file: None }
    }

    /// Whether `rel` was completed under `key` and still exists.
    pub fn is_complete(&self, outdir: &Path, rel: &Path, key: &str) -> bool {
        self.done.get(rel).is_some_and(|k| k == key) && outdir.join(rel).is_file()
    }

    /// Opens the manifest for appending.
    pub fn open_for_append(&mut self, outdir: &Path) -> std::io::Result<()> {
        let f = OpenOptions::new().create(true).append(true).open(outdir.join(MANIFEST))?;
        self.file = Some(Mutex::new(f));
        Ok(())
    }

    /// Records `rel` as made under `key` (see the type's note on order).
    pub fn record(&self, rel: &Path, key: &str) -> std::io::Result<()> {
        self.append(rel, key)
    }

    /// Marks `rel` as not complete, before it is rewritten: if the rewrite
    /// is interrupted after its rename, no stale line vouches for it.
    pub fn invalidate(&self, rel: &Path) -> std::io::Result<()> {
        self.append(rel, "-")
    }

    /// Appends one line in one write (O_APPEND keeps concurrent lines whole).
    fn append(&self, rel: &Path, key: &str) -> std::io::Result<()> {
        if let Some(f) = &self.file {
            let line = format!("{key}\t{}\n", escape(rel));
            let mut f = f.lock().unwrap_or_else(|p| p.into_inner());
            f.write_all(line.as_bytes())?;
            f.sync_data()?;
        }
        Ok(())
    }

    /// Whether a previous run recorded `rel` at all (complete or not).
    pub fn knows(&self, rel: &Path) -> bool {
        self.done.contains_key(rel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_escaping_round_trips() {
        let p = Path::new("a\tb\\c\nd.png");
        assert_eq!(unescape(&escape(p)), p.to_string_lossy());
    }

    #[test]
    fn a_recorded_output_is_complete_under_its_key_alone() {
        let dir = std::env::temp_dir().join(format!("nyquist-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.png"), b"x").unwrap();
        let mut m = Manifest::load(&dir);
        m.open_for_append(&dir).unwrap();
        m.record(Path::new("a.png"), "k1").unwrap();
        let m = Manifest::load(&dir);
        assert!(m.is_complete(&dir, Path::new("a.png"), "k1"));
        assert!(!m.is_complete(&dir, Path::new("a.png"), "k2"), "another key");
        assert!(!m.is_complete(&dir, Path::new("b.png"), "k1") && !m.knows(Path::new("b.png")));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
