//! One file to another: the only code that loads, shrinks on load, plans,
//! runs and saves. `nyquist resize` runs [`Resizer::run_file`]; `nyquist
//! batch` runs its three stages ([`Resizer::decode`],
//! [`Resizer::resample_loaded`], [`Resizer::encode`]) on its own threads;
//! Python calls both.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use image::DynamicImage;

use crate::image_io::{self, Encoding, ImageIoError, Layout, Loaded, OutFormat};
use crate::options::ResizeOptions;
use crate::plan::Plan;
use crate::resize::{relayout, resize_stored};
use crate::resizer::{Ran, ResizeError, Resizer};

/// Where a job reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Source {
    /// A file.
    Path(PathBuf),
    /// Standard input (`-` on the command line).
    Stdin,
}

/// Where a job writes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sink {
    /// A file, written atomically; its extension names the format.
    Path(PathBuf),
    /// Standard output, in the format given.
    Stdout(OutFormat),
}

impl Source {
    /// The name messages use.
    pub fn name(&self) -> String {
        match self {
            Source::Path(p) => p.display().to_string(),
            Source::Stdin => image_io::STDIN_NAME.into(),
        }
    }
}

impl Sink {
    /// The name messages use.
    pub fn name(&self) -> String {
        match self {
            Sink::Path(p) => p.display().to_string(),
            Sink::Stdout(_) => image_io::STDOUT_NAME.into(),
        }
    }

    /// The format written: the extension's, or the one given.
    pub fn format(&self) -> Result<OutFormat, ImageIoError> {
        match self {
            Sink::Path(p) => OutFormat::from_path(p),
            Sink::Stdout(f) => Ok(*f),
        }
    }
}

/// One file job: an input, an output, and whether the output may replace
/// the input (never, by default).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileJob {
    /// Where it reads.
    pub input: Source,
    /// Where it writes.
    pub output: Sink,
    /// Let the output replace the input (`--overwrite`).
    pub overwrite: bool,
}

impl FileJob {
    /// `input` to `output`, refusing to replace the input.
    pub fn new(input: impl AsRef<Path>, output: impl AsRef<Path>) -> FileJob {
        FileJob {
            input: Source::Path(input.as_ref().to_path_buf()),
            output: Sink::Path(output.as_ref().to_path_buf()),
            overwrite: false,
        }
    }

    /// The same job, allowed to replace its input or not.
    pub fn overwrite(self, overwrite: bool) -> FileJob {
        FileJob { overwrite, ..self }
    }

    /// Refuses, before any read, what needs no input to refuse: bad
    /// options, an unknown output format, a depth it cannot hold, an output
    /// that is the input. Returns the output's format.
    pub fn check(&self, options: &ResizeOptions) -> Result<OutFormat, ResizeError> {
        options.check()?;
        let format = self.output.format()?;
        if let Sink::Path(p) = &self.output {
            format
                .check_depth(options.depth)
                .map_err(|reason| ImageIoError::UnsupportedOutput { path: p.clone(), reason })?;
            if let Source::Path(i) = &self.input {
                let same = matches!((i.canonicalize(), p.canonicalize()), (Ok(a), Ok(b)) if a == b);
                if same && !self.overwrite {
                    return Err(ResizeError::ReplacesInput(p.clone()));
                }
            }
        } else {
            format
                .check_depth(options.depth)
                .map_err(|reason| ImageIoError::UnsupportedOutput { path: image_io::STDOUT_NAME.into(), reason })?;
        }
        Ok(format)
    }
}

/// A resampled image, ready to encode, with what the user is told of it.
#[derive(Debug)]
pub struct Resampled {
    /// The output, in the layout its format writes.
    pub image: DynamicImage,
    /// What was done: the passes run, or `left as it is`.
    pub summary: String,
    /// Where it ran and why; `None` where nothing was filtered.
    pub ran: Option<Ran>,
    /// One line each: the plan's warnings, an alpha channel dropped.
    pub warnings: Vec<String>,
    /// The size of the source window the size applied to (the crop's, or
    /// the image's).
    pub window: (f64, f64),
}

/// Plans already built, by full and decoded size, for jobs of one
/// [`ResizeOptions`]: a batch of same-sized photos builds its tables once.
#[derive(Debug, Default)]
pub struct PlanCache(HashMap<(Size, Size), Plan>);

/// Width and height.
type Size = (usize, usize);

/// What [`Resizer::run_file`] did, for a summary line.
#[derive(Debug)]
pub struct FileReport {
    /// The input's oriented size.
    pub src: (usize, usize),
    /// The size it was decoded at (smaller after shrink-on-load).
    pub decoded: (usize, usize),
    /// The IDCT scale it was decoded at: 1, 2, 4 or 8.
    pub shrink: u32,
    /// The output's size.
    pub dst: (usize, usize),
    /// The resample stage's account.
    pub resampled: Resampled,
    /// A note on the input where it held more than was read.
    pub note: Option<String>,
    /// Decode, resample (device and pipelines included) and encode times.
    pub times: [Duration; 3],
}

impl Resizer {
    /// Reads `input` as `options` allow: a JPEG may decode at 1/2, 1/4 or
    /// 1/8 scale where twice the output remains (shrink-on-load).
    pub fn decode(&self, input: &Source, options: &ResizeOptions) -> Result<Loaded, ResizeError> {
        let allow = |full| options.shrink_allowed(full);
        Ok(match input {
            Source::Path(p) => image_io::load_shrunk(p, &allow)?,
            Source::Stdin => image_io::load_stdin(&allow)?,
        })
    }

    /// Resamples a decoded input for an output in `format` (`output`
    /// names it in messages): planned on the full size, run from the size
    /// it was decoded at.
    pub fn resample_loaded(
        &self,
        loaded: &Loaded,
        options: &ResizeOptions,
        format: OutFormat,
        output: &str,
        plans: &mut PlanCache,
    ) -> Result<Resampled, ResizeError> {
        let img = &loaded.image;
        let in_layout = Layout::of(img);
        let out_layout = format
            .layout_for(in_layout, options.depth)
            .map_err(|reason| ImageIoError::UnsupportedOutput { path: output.into(), reason })?;
        let mut warnings = Vec::new();
        if in_layout.channels.has_alpha() && !out_layout.channels.has_alpha() {
            warnings.push(format!("{output} has no alpha channel; alpha is dropped"));
        }
        let full = loaded.full;
        let window = options.crop.map_or((full.0 as f64, full.1 as f64), |c| (c[2], c[3]));
        let Some(spec) = options.spec(full)? else {
            let image = relayout(img, options.light, out_layout);
            return Ok(Resampled { image, summary: "left as it is (only shrink)".into(), ran: None, warnings, window });
        };
        let decoded = (img.width() as usize, img.height() as usize);
        let plan = match plans.0.entry((full, decoded)) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(Plan::new(&spec.shrunk(loaded.shrink, decoded))?),
        };
        warnings.extend(plan.warnings());
        let (engine, ran) = self.choose(plan, options.backend)?;
        let image = resize_stored(img, plan, options.light, out_layout, engine)?;
        Ok(Resampled { image, summary: plan.skipped_summary(), ran: Some(ran), warnings, window })
    }

    /// Writes `image` to `output` with `options`' encoders (atomically,
    /// for a file).
    pub fn encode(
        &self,
        image: &DynamicImage,
        output: &Sink,
        format: OutFormat,
        options: &ResizeOptions,
    ) -> Result<(), ResizeError> {
        let encoding = Encoding { jpeg_quality: options.jpeg_quality, png: options.png_compression };
        match output {
            Sink::Path(p) => image_io::save(image, p, format, encoding)?,
            Sink::Stdout(_) => image_io::save_stdout(image, format, encoding)?,
        }
        Ok(())
    }

    /// Reads, resizes and writes one file, as `nyquist resize` does: checks
    /// everything it can before reading.
    pub fn run_file(&self, job: &FileJob, options: &ResizeOptions) -> Result<FileReport, ResizeError> {
        let format = job.check(options)?;
        let t = Instant::now();
        let loaded = self.decode(&job.input, options)?;
        let decode = t.elapsed();
        let t = Instant::now();
        let resampled =
            self.resample_loaded(&loaded, options, format, &job.output.name(), &mut PlanCache::default())?;
        let resample = t.elapsed();
        let t = Instant::now();
        self.encode(&resampled.image, &job.output, format, options)?;
        let encode = t.elapsed();
        let decoded = (loaded.image.width() as usize, loaded.image.height() as usize);
        Ok(FileReport {
            src: loaded.full,
            decoded,
            shrink: loaded.shrink,
            dst: (resampled.image.width() as usize, resampled.image.height() as usize),
            resampled,
            note: loaded.note,
            times: [decode, resample, encode],
        })
    }

    /// Reads `input`, resizes it and writes `output`, whose extension picks
    /// the format; never replaces `input` ([`run_file`](Self::run_file)
    /// with [`FileJob::overwrite`] can).
    pub fn resize_file(
        &self,
        input: impl AsRef<Path>,
        output: impl AsRef<Path>,
        options: &ResizeOptions,
    ) -> Result<FileReport, ResizeError> {
        self.run_file(&FileJob::new(input, output), options)
    }
}
