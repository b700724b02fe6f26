//! Batch planning: which inputs map to which outputs, leftovers of a
//! killed run, and the JSON-lines log (what a previous run finished is
//! [`nyquist::manifest`], which `python -m nyquist.ray` shares). The pipeline that does the work is `cli::batch`.

use std::collections::HashMap;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

/// What temporary files written by [`nyquist::image_io::save`] contain in their name.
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
    #[error("{0} is an input: writing it would overwrite that input; choose another -o")]
    OverwritesInput(PathBuf),
    /// Another batch is writing to the same OUTDIR.
    #[error("{0}: another nyquist batch (pid {1}) is writing here; wait for it or remove the stale lock")]
    Locked(PathBuf, u32),
}

/// Output format choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FormatChoice {
    /// Keep each input's extension.
    Same,
    /// One format for every output, named by its usual extension.
    To(nyquist::image_io::OutFormat),
}

impl FormatChoice {
    /// Parses a CLI name: `same` or any output extension (`jpeg`, `tif`...).
    pub fn parse(s: &str) -> Option<FormatChoice> {
        if s.eq_ignore_ascii_case("same") {
            return Some(FormatChoice::Same);
        }
        nyquist::image_io::OutFormat::from_extension(s).map(FormatChoice::To)
    }

    fn apply(self, rel: &Path) -> PathBuf {
        match self {
            FormatChoice::Same => rel.to_path_buf(),
            FormatChoice::To(f) => rel.with_extension(f.extension()),
        }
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
/// lies inside the tree), hidden entries (names starting with `.`: nyquist's
/// own temporaries and manifest, `.DS_Store`, version control) and
/// symbolic links to directories (which could loop). Unreadable directories
/// and entries that are neither files nor directories go to `problems`.
fn walk(dir: &Path, skip: &Path, out: &mut Vec<PathBuf>, problems: &mut Vec<(PathBuf, String)>) {
    let rd = match std::fs::read_dir(dir) {
        Ok(rd) => rd,
        Err(e) => {
            problems.push((dir.to_path_buf(), format!("cannot read directory: {e}")));
            return;
        }
    };
    let mut entries: Vec<PathBuf> = Vec::new();
    for e in rd {
        match e {
            Ok(e) => entries.push(e.path()),
            Err(e) => problems.push((dir.to_path_buf(), format!("cannot read an entry: {e}"))),
        }
    }
    entries.sort();
    for p in entries {
        let name = p.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        if name.starts_with('.') || p.canonicalize().map(|c| c == skip).unwrap_or(false) {
            continue;
        }
        let Ok(meta) = std::fs::symlink_metadata(&p) else {
            problems.push((p, "cannot stat".into()));
            continue;
        };
        if meta.file_type().is_symlink() {
            match std::fs::metadata(&p) {
                Ok(m) if m.is_file() => out.push(p),
                Ok(m) if m.is_dir() => {} // not followed: links can loop
                _ => problems.push((p, "broken symbolic link".into())),
            }
        } else if meta.is_dir() {
            walk(&p, skip, out, problems);
        } else if meta.is_file() {
            out.push(p);
        } else {
            problems.push((p, "not a regular file".into()));
        }
    }
}

/// Drops `.` components, so that `./in/a.png` and `in/a.png` compare equal.
fn tidy(p: &Path) -> PathBuf {
    p.components().filter(|c| !matches!(c, Component::CurDir)).collect()
}

/// The canonical form of a path that may not exist yet: its deepest
/// existing ancestor resolved (symbolic links included), the rest appended.
fn resolve(p: &Path) -> PathBuf {
    let mut tail = Vec::new();
    let mut cur = p.to_path_buf();
    loop {
        if let Ok(c) = cur.canonicalize() {
            let mut out = c;
            for t in tail.iter().rev() {
                out.push(t);
            }
            return out;
        }
        match (cur.file_name().map(|n| n.to_os_string()), cur.parent()) {
            (Some(n), Some(parent)) => {
                tail.push(n);
                cur = if parent.as_os_str().is_empty() { PathBuf::from(".") } else { parent.to_path_buf() };
            }
            _ => return p.to_path_buf(),
        }
    }
}

/// The leading components of a pattern that hold no glob character.
fn fixed_prefix(pattern: &str) -> PathBuf {
    let mut prefix = PathBuf::new();
    for c in tidy(Path::new(pattern)).components() {
        if has_glob(&c.as_os_str().to_string_lossy()) {
            break;
        }
        prefix.push(c);
    }
    prefix
}

/// What [`collect`] found.
#[derive(Debug, Default)]
pub struct Collected {
    /// The files to process.
    pub jobs: Vec<Job>,
    /// Entries that could not be read, with the reason; reported as failed.
    pub problems: Vec<(PathBuf, String)>,
    /// Files found in a directory or by a glob whose names are not those of
    /// images (`notes.txt`): skipped, or failed with `--strict`.
    pub non_images: Vec<PathBuf>,
}

/// Maps every input to its output under `outdir`: a file keeps its name, a
/// directory's contents keep their paths relative to it, a glob's matches
/// keep their paths relative to its fixed prefix. The same file reached
/// twice (however spelled) is taken once; `exclude` (the log file) and
/// anything inside OUTDIR are left out, and so are files in a directory or
/// a glob's matches that are not named as images (listed apart). A file
/// named on its own is always tried. Refuses collisions and outputs that
/// would replace an input (symbolic links resolved), before any work.
pub fn collect(
    inputs: &[String],
    outdir: &Path,
    format: FormatChoice,
    exclude: &[PathBuf],
) -> Result<Collected, BatchError> {
    let out_canon = resolve(outdir);
    let excluded: std::collections::HashSet<PathBuf> = exclude.iter().map(|p| resolve(p)).collect();
    let mut found: Vec<(PathBuf, PathBuf)> = Vec::new(); // (input, rel)
    let mut problems = Vec::new();
    let mut non_images = Vec::new();
    let mut image_or_aside = |f: PathBuf, rel: PathBuf, found: &mut Vec<(PathBuf, PathBuf)>| {
        if nyquist::image_io::is_image_name(&f) {
            found.push((f, rel));
        } else {
            non_images.push(f);
        }
    };
    for arg in inputs {
        let p = Path::new(arg);
        if p.is_file() {
            let name = p.file_name().map(PathBuf::from).unwrap_or_else(|| PathBuf::from(arg));
            found.push((p.to_path_buf(), name));
        } else if p.is_dir() {
            let mut files = Vec::new();
            walk(p, &out_canon, &mut files, &mut problems);
            for f in files {
                let rel = f.strip_prefix(p).unwrap_or(&f).to_path_buf();
                image_or_aside(f, rel, &mut found);
            }
        } else if has_glob(arg) {
            let prefix = fixed_prefix(arg);
            let paths =
                glob::glob(arg).map_err(|e| BatchError::BadGlob { pattern: arg.clone(), reason: e.to_string() })?;
            let mut n = 0;
            for entry in paths {
                let entry = match entry {
                    Ok(e) => tidy(&e),
                    Err(e) => {
                        problems.push((e.path().to_path_buf(), format!("cannot read: {}", e.error())));
                        continue;
                    }
                };
                let hidden = entry.file_name().is_some_and(|n| n.to_string_lossy().starts_with('.'));
                if entry.is_file() && !hidden && !resolve(&entry).starts_with(&out_canon) {
                    let rel = entry.strip_prefix(&prefix).unwrap_or(&entry).to_path_buf();
                    image_or_aside(entry, rel, &mut found);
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
    let mut seen: HashMap<PathBuf, (PathBuf, PathBuf)> = HashMap::new(); // rel -> (input, canonical)
    let mut taken = std::collections::HashSet::new();
    let canon: Vec<PathBuf> = found.iter().map(|(i, _)| resolve(i)).collect();
    let inputs_canon: std::collections::HashSet<&PathBuf> = canon.iter().collect();
    for ((input, rel), c) in found.into_iter().zip(&canon) {
        if excluded.contains(c) || !taken.insert(c.clone()) {
            continue; // the log itself, or the same file named twice
        }
        // A relative path can only go down: `..` would escape OUTDIR.
        let rel: PathBuf = rel.components().filter(|c| matches!(c, Component::Normal(_))).collect();
        let rel = format.apply(&rel);
        let output = outdir.join(&rel);
        if let Some((prev, _)) = seen.get(&rel) {
            return Err(BatchError::Collision { a: prev.clone(), b: input, out: output });
        }
        if inputs_canon.contains(&resolve(&output)) {
            return Err(BatchError::OverwritesInput(output));
        }
        seen.insert(rel.clone(), (input.clone(), c.clone()));
        jobs.push(Job { input, output, rel });
    }
    Ok(Collected { jobs, problems, non_images })
}

/// Removes temporary files a killed run left under `outdir` (not following
/// symbolic links); returns how many. Call it while holding the [`Lock`].
pub fn remove_stale_temps(outdir: &Path) -> usize {
    let mut n = 0;
    let mut stack = vec![outdir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for e in rd.filter_map(|e| e.ok()) {
            let p = e.path();
            let Ok(meta) = std::fs::symlink_metadata(&p) else { continue };
            if meta.is_dir() {
                stack.push(p);
            } else if meta.is_file()
                && p.file_name().is_some_and(|n| n.to_string_lossy().contains(TEMP_MARK))
                && std::fs::remove_file(&p).is_ok()
            {
                n += 1;
            }
        }
    }
    n
}

/// The lock file that keeps two batches out of one OUTDIR.
pub const LOCK: &str = ".nyquist-lock";

/// Held while a batch writes to OUTDIR; removed on drop. A lock whose
/// process no longer runs is stale and is taken over.
#[derive(Debug)]
pub struct Lock(PathBuf);

impl Lock {
    /// Takes the lock, or says which process holds it.
    pub fn take(outdir: &Path) -> Result<Lock, BatchError> {
        let path = outdir.join(LOCK);
        for _ in 0..2 {
            match OpenOptions::new().write(true).create_new(true).open(&path) {
                Ok(mut f) => {
                    let _ = write!(f, "{}", std::process::id());
                    return Ok(Lock(path));
                }
                Err(_) => {
                    let pid: u32 = std::fs::read_to_string(&path).ok().and_then(|s| s.trim().parse().ok()).unwrap_or(0);
                    if pid != 0 && Path::new(&format!("/proc/{pid}")).exists() {
                        return Err(BatchError::Locked(outdir.to_path_buf(), pid));
                    }
                    let _ = std::fs::remove_file(&path); // stale
                }
            }
        }
        Err(BatchError::Locked(outdir.to_path_buf(), 0))
    }
}

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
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
    fn json_strings_escape_quotes_backslashes_and_newlines() {
        assert_eq!(json_str("a\"b\\\n"), "\"a\\\"b\\\\\\n\"");
    }

    #[test]
    fn glob_prefix_stops_at_the_first_pattern() {
        assert_eq!(fixed_prefix("photos/2024/*.png"), PathBuf::from("photos/2024"));
        assert_eq!(fixed_prefix("photos/**/x?.jpg"), PathBuf::from("photos"));
    }
}
