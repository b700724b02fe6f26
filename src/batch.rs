//! Batch planning: which inputs map to which outputs, what a previous run
//! already finished (the manifest), leftovers of a killed run, and the
//! JSON-lines log. The pipeline that does the work is `cli::batch`.

use std::collections::HashMap;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;

/// The manifest of completed outputs, in OUTDIR.
pub const MANIFEST: &str = ".nyquist-manifest.tsv";
/// What temporary files written by [`crate::image_io::save`] contain in their name.
pub const TEMP_MARK: &str = ".nyquist-tmp-";

/// Errors found before any work starts.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// An input that is neither a file, a directory nor a matching glob.
    #[error("{0}: no such file or directory (and no glob characters)")]
    Missing(String),
    /// A glob that matches nothing.
    #[error("{0}: the pattern matches no file")]
    NoMatch(String),
    /// A malformed glob.
    #[error("{pattern}: bad glob: {reason}")]
    BadGlob {
        /// The pattern.
        pattern: String,
        /// Why.
        reason: String,
    },
    /// Two inputs would write the same output.
    #[error("{a} and {b} would both write {out}; rename one or use separate runs")]
    Collision {
        /// First input.
        a: PathBuf,
        /// Second input.
        b: PathBuf,
        /// The shared output.
        out: PathBuf,
    },
    /// An output would replace an input.
    #[error("{0} would be overwritten by its own output; choose another -o")]
    OverwritesInput(PathBuf),
    /// A directory could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// Output format choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormatChoice {
    /// Keep each input's extension.
    Same,
    /// `.png`.
    Png,
    /// `.jpg`.
    Jpeg,
    /// `.tif`.
    Tiff,
    /// `.exr`.
    Exr,
}

impl FormatChoice {
    /// Parses a CLI name.
    pub fn parse(s: &str) -> Option<FormatChoice> {
        Some(match s.to_ascii_lowercase().as_str() {
            "same" => FormatChoice::Same,
            "png" => FormatChoice::Png,
            "jpeg" | "jpg" => FormatChoice::Jpeg,
            "tiff" | "tif" => FormatChoice::Tiff,
            "exr" => FormatChoice::Exr,
            _ => return None,
        })
    }

    fn apply(self, rel: &Path) -> PathBuf {
        let ext = match self {
            FormatChoice::Same => return rel.to_path_buf(),
            FormatChoice::Png => "png",
            FormatChoice::Jpeg => "jpg",
            FormatChoice::Tiff => "tif",
            FormatChoice::Exr => "exr",
        };
        rel.with_extension(ext)
    }
}

/// One file to process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Job {
    /// The input file.
    pub input: PathBuf,
    /// The output file, under OUTDIR.
    pub output: PathBuf,
    /// The output relative to OUTDIR (the manifest key).
    pub rel: PathBuf,
}

fn has_glob(s: &str) -> bool {
    s.contains(['*', '?', '['])
}

/// Walks a directory recursively, sorted, leaving out `skip` (OUTDIR when it
/// lies inside the tree) and nyquist's own temporary and manifest files.
fn walk(dir: &Path, skip: &Path, out: &mut Vec<PathBuf>) -> Result<(), BatchError> {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .map_err(|source| BatchError::Read { path: dir.to_path_buf(), source })?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .collect();
    entries.sort();
    for p in entries {
        if p.canonicalize().map(|c| c == skip).unwrap_or(false) {
            continue;
        }
        let name = p.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if name.contains(TEMP_MARK) || name == MANIFEST {
            continue;
        }
        if p.is_dir() {
            walk(&p, skip, out)?;
        } else if p.is_file() {
            out.push(p);
        }
    }
    Ok(())
}

/// The leading components of a pattern that hold no glob character.
fn fixed_prefix(pattern: &str) -> PathBuf {
    let mut prefix = PathBuf::new();
    for c in Path::new(pattern).components() {
        if has_glob(&c.as_os_str().to_string_lossy()) {
            break;
        }
        prefix.push(c);
    }
    prefix
}

/// Maps every input to its output under `outdir`: a file keeps its name, a
/// directory's contents keep their paths relative to it, a glob's matches
/// keep their paths relative to its fixed prefix. Refuses collisions and
/// outputs that would replace an input, before any work.
pub fn collect(inputs: &[String], outdir: &Path, format: FormatChoice) -> Result<Vec<Job>, BatchError> {
    let out_canon = outdir.canonicalize().unwrap_or_else(|_| outdir.to_path_buf());
    let mut found: Vec<(PathBuf, PathBuf)> = Vec::new(); // (input, rel)
    for arg in inputs {
        let p = Path::new(arg);
        if p.is_file() {
            let name = p.file_name().map(PathBuf::from).unwrap_or_else(|| PathBuf::from(arg));
            found.push((p.to_path_buf(), name));
        } else if p.is_dir() {
            let mut files = Vec::new();
            walk(p, &out_canon, &mut files)?;
            for f in files {
                let rel = f.strip_prefix(p).unwrap_or(&f).to_path_buf();
                found.push((f, rel));
            }
        } else if has_glob(arg) {
            let prefix = fixed_prefix(arg);
            let paths =
                glob::glob(arg).map_err(|e| BatchError::BadGlob { pattern: arg.clone(), reason: e.to_string() })?;
            let mut n = 0;
            for entry in paths.filter_map(|e| e.ok()) {
                if entry.is_file() && !entry.to_string_lossy().contains(TEMP_MARK) {
                    let rel = entry.strip_prefix(&prefix).unwrap_or(&entry).to_path_buf();
                    found.push((entry, rel));
                    n += 1;
                }
            }
            if n == 0 {
                return Err(BatchError::NoMatch(arg.clone()));
            }
        } else {
            return Err(BatchError::Missing(arg.clone()));
        }
    }
    let mut jobs = Vec::with_capacity(found.len());
    let mut seen: HashMap<PathBuf, PathBuf> = HashMap::new();
    let inputs_canon: Vec<PathBuf> = found.iter().filter_map(|(i, _)| i.canonicalize().ok()).collect();
    for (input, rel) in found {
        // A relative path can only go down: `..` would escape OUTDIR.
        let rel: PathBuf = rel.components().filter(|c| matches!(c, Component::Normal(_))).collect();
        let rel = format.apply(&rel);
        let output = outdir.join(&rel);
        if let Some(prev) = seen.get(&rel) {
            if *prev != input {
                return Err(BatchError::Collision { a: prev.clone(), b: input, out: output });
            }
            continue; // the same file named twice
        }
        let out_abs = out_canon.join(&rel);
        if inputs_canon.contains(&out_abs) {
            return Err(BatchError::OverwritesInput(input));
        }
        seen.insert(rel.clone(), input.clone());
        jobs.push(Job { input, output, rel });
    }
    Ok(jobs)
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

/// Completed outputs: `rel → key`, appended to as outputs complete. A line
/// is written only after the output's atomic rename, so an output listed
/// with the current key is complete.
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

    /// Records a completed output (after its rename).
    pub fn record(&self, rel: &Path, key: &str) -> std::io::Result<()> {
        if let Some(f) = &self.file {
            let mut f = f.lock().unwrap_or_else(|p| p.into_inner());
            writeln!(f, "{key}\t{}", escape(rel))?;
            f.flush()?;
        }
        Ok(())
    }
}

/// Removes temporary files a killed run left under `outdir`; returns how
/// many.
pub fn remove_stale_temps(outdir: &Path) -> usize {
    let mut n = 0;
    let mut stack = vec![outdir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for e in rd.filter_map(|e| e.ok()) {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.file_name().is_some_and(|n| n.to_string_lossy().contains(TEMP_MARK))
                && std::fs::remove_file(&p).is_ok()
            {
                n += 1;
            }
        }
    }
    n
}

/// A JSON string literal.
pub fn json_str(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn manifest_escaping_round_trips() {
        let p = Path::new("a\tb\\c\nd.png");
        assert_eq!(unescape(&escape(p)), p.to_string_lossy());
        assert_eq!(json_str("a\"b\\\n"), "\"a\\\"b\\\\\\n\"");
    }

    #[test]
    fn glob_prefix_stops_at_the_first_pattern() {
        assert_eq!(fixed_prefix("photos/2024/*.png"), PathBuf::from("photos/2024"));
        assert_eq!(fixed_prefix("photos/**/x?.jpg"), PathBuf::from("photos"));
    }
}
