//! `nyquist batch`'s manifest for `python -m nyquist.ray`: the same keys
//! and the same file, so that either tool reruns only what the options or
//! the inputs changed.

use std::path::{Path, PathBuf};

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use nyquist::image_io::OutFormat;
use nyquist::manifest::{self, Manifest};

use crate::options;

/// The key `nyquist batch` records an output under: the options (with the
/// one format asked of every output, or None), the input's size and time.
#[pyfunction]
#[pyo3(name = "_output_key", signature = (input, output, format = None, **kwargs))]
pub fn output_key(
    input: PathBuf,
    output: PathBuf,
    format: Option<&str>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let opts = options::resize_options(kwargs, true)?;
    let format = match format {
        None => None,
        Some(f) => Some(
            OutFormat::from_extension(f)
                .ok_or_else(|| PyValueError::new_err(format!("unknown output format '{f}'")))?,
        ),
    };
    Ok(manifest::output_key(&opts, format, &input, &output))
}

/// The completed outputs of an output folder, and the lines that record
/// more (appended whole, so several processes may share the file).
#[pyclass(frozen, name = "_Manifest", module = "nyquist")]
pub struct PyManifest {
    outdir: PathBuf,
    inner: Manifest,
}

#[pymethods]
impl PyManifest {
    /// Reads `outdir`'s manifest (none is empty); `append` opens it for
    /// recording, creating the folder and the file.
    #[new]
    #[pyo3(signature = (outdir, append = false))]
    fn new(outdir: PathBuf, append: bool) -> PyResult<PyManifest> {
        let mut inner = Manifest::load(&outdir);
        if append {
            let failed =
                |e: std::io::Error| PyOSError::new_err(format!("{}: {e}", outdir.join(manifest::MANIFEST).display()));
            std::fs::create_dir_all(&outdir).map_err(failed)?;
            inner.open_for_append(&outdir).map_err(failed)?;
        }
        Ok(PyManifest { outdir, inner })
    }

    /// Whether `rel` was completed under `key` and is still there.
    fn is_complete(&self, rel: PathBuf, key: &str) -> bool {
        self.inner.is_complete(&self.outdir, &rel, key)
    }

    /// Whether a run recorded `rel` at all.
    fn knows(&self, rel: PathBuf) -> bool {
        self.inner.knows(&rel)
    }

    /// Records `rel` as made under `key`: after the old output is gone and
    /// before the new one is renamed into place, as `nyquist.ray` does.
    fn record(&self, rel: PathBuf, key: &str) -> PyResult<()> {
        self.inner.record(&rel, key).map_err(|e| self.failed(&rel, e))
    }

    /// Marks `rel` as not complete, before it is rewritten.
    fn invalidate(&self, rel: PathBuf) -> PyResult<()> {
        self.inner.invalidate(&rel).map_err(|e| self.failed(&rel, e))
    }
}

impl PyManifest {
    fn failed(&self, rel: &Path, e: std::io::Error) -> PyErr {
        PyOSError::new_err(format!(
            "{}: cannot record {}: {e}",
            self.outdir.join(manifest::MANIFEST).display(),
            rel.display()
        ))
    }
}
