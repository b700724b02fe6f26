//! One file to another: the only code that loads, shrinks on load, plans,
//! runs and saves. `nyquist resize` runs [`Resizer::run_file`]; `nyquist
//! batch` runs its three stages ([`Resizer::decode`],
//! [`Resizer::resample_loaded`], [`Resizer::encode`]) on its own threads;
//! Python calls both.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use image::DynamicImage;

use crate::image_io::{
    self, working_is_linear, Colour, Depth, Encoding, ImageIoError, Layout, Light, Loaded, OutFormat,
};
use crate::options::ResizeOptions;
use crate::plan::Plan;
use crate::profile::ProfileMode;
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
    /// The colour profile the output carries (`None`: untagged sRGB).
    pub icc: Option<Arc<[u8]>>,
}

/// How a job's colours go: what the resampler is given (the decoded image,
/// or it linearised by its profile, or converted to sRGB), in which light
/// and layout, and what is done to its output (encoded by the profile's
/// curves, or nothing). docs/theory.md, "Colour profiles".
struct ColourRoute<'a> {
    /// The resampler's input.
    image: Cow<'a, DynamicImage>,
    /// The light it filters in.
    light: Light,
    /// The layout it writes.
    layout: Layout,
    /// The space whose curves encode its output, where they do.
    encode: Option<&'a Colour>,
    /// The profile the output carries.
    icc: Option<Arc<[u8]>>,
    /// What the summary says of the colours (empty where nothing is done).
    note: String,
}

impl<'a> ColourRoute<'a> {
    fn new(
        loaded: &'a Loaded,
        options: &ResizeOptions,
        format: OutFormat,
        out_layout: Layout,
    ) -> Result<ColourRoute<'a>, String> {
        let (img, colour) = (&loaded.image, &loaded.colour);
        let depth = Layout::of(img).depth;
        let keep = options.profile == ProfileMode::Keep && format.holds_profile();
        let as_is = |icc| ColourRoute {
            image: Cow::Borrowed(img),
            light: options.light,
            layout: out_layout,
            encode: None,
            icc,
            note: String::new(),
        };
        if colour.is_srgb() {
            // sRGB, or untagged: the fast path; an f32 output is linear (the
            // TIFF writer tags it so), not the profile's sRGB curve.
            let icc = colour.icc.clone().filter(|_| keep && out_layout.depth != Depth::F32);
            return Ok(as_is(icc));
        }
        // An f32 input's values are linear: written as integers they are
        // encoded in sRGB, not by a curve of the profile's (often linear).
        let f32_to_integers = depth == Depth::F32 && out_layout.depth != Depth::F32;
        if keep && colour.keeps_linear() && !f32_to_integers {
            if depth != Depth::F32 && options.light == Light::Stored && out_layout.depth != Depth::F32 {
                // The stored values, filtered as they are, keep their space.
                return Ok(as_is(colour.icc.clone()));
            }
            let f32_layout = Layout { channels: out_layout.channels.colour(), depth: Depth::F32 };
            let image = if depth == Depth::F32 { Cow::Borrowed(img) } else { Cow::Owned(colour.linearise(img)?) };
            let encode = (out_layout.depth != Depth::F32).then_some(colour);
            // Linear values written as f32 carry the space's linear profile
            // (an f32 input's own, as it came).
            let icc = match (depth, out_layout.depth) {
                (Depth::F32, _) => colour.icc.clone(),
                (_, Depth::F32) => colour.linear_icc().map(Arc::from),
                _ => colour.icc.clone(),
            };
            return Ok(ColourRoute {
                image,
                light: Light::Linear,
                layout: f32_layout,
                encode,
                icc,
                note: String::new(),
            });
        }
        let linear = working_is_linear(depth, options.light);
        let why = if options.profile == ProfileMode::Srgb {
            "--profile srgb".to_string()
        } else if !format.holds_profile() {
            format!("{} holds no profile", format.name())
        } else if f32_to_integers {
            "an f32 input written as integers".to_string()
        } else {
            "its profile is table-based".to_string()
        };
        Ok(ColourRoute {
            image: Cow::Owned(colour.to_srgb(img, linear)?),
            light: options.light,
            layout: out_layout,
            encode: None,
            icc: None,
            note: format!("; converted from {} to sRGB ({why})", colour.name()),
        })
    }

    /// The resampler's output in the output's layout (`output` names it in
    /// messages).
    fn finish(&self, out: DynamicImage, layout: Layout, output: &str) -> Result<DynamicImage, ImageIoError> {
        match self.encode {
            Some(colour) => colour.encode(&out, layout).map_err(|reason| ImageIoError::Write {
                path: output.into(),
                reason: format!("its colours cannot be encoded: {reason}"),
            }),
            None => Ok(out),
        }
    }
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
        let in_layout = Layout::of(&loaded.image);
        let out_layout = format
            .layout_for(in_layout, options.depth)
            .map_err(|reason| ImageIoError::UnsupportedOutput { path: output.into(), reason })?;
        let mut warnings: Vec<String> = loaded.colour_warning.iter().cloned().collect();
        if in_layout.channels.has_alpha() && !out_layout.channels.has_alpha() {
            warnings.push(format!("{output} has no alpha channel; alpha is dropped"));
        }
        let route = ColourRoute::new(loaded, options, format, out_layout).map_err(|reason| ImageIoError::Decode {
            path: output.into(),
            reason: format!("its colours cannot be converted: {reason}"),
        })?;
        let (img, light, work_layout) = (&*route.image, route.light, route.layout);
        let full = loaded.full;
        let window = options.crop.map_or((full.0 as f64, full.1 as f64), |c| (c[2], c[3]));
        let Some(spec) = options.spec(full)? else {
            let image = route.finish(relayout(img, light, work_layout), out_layout, output)?;
            let summary = format!("left as it is (only shrink){}", route.note);
            return Ok(Resampled { image, summary, ran: None, warnings, window, icc: route.icc });
        };
        let decoded = (img.width() as usize, img.height() as usize);
        let plan = match plans.0.entry((full, decoded)) {
            std::collections::hash_map::Entry::Occupied(e) => e.into_mut(),
            std::collections::hash_map::Entry::Vacant(e) => e.insert(Plan::new(&spec.shrunk(loaded.shrink, decoded))?),
        };
        warnings.extend(plan.warnings());
        let (engine, ran) = self.choose(plan, options.backend)?;
        let image = route.finish(resize_stored(img, plan, light, work_layout, engine)?, out_layout, output)?;
        let summary = format!("{}{}", plan.skipped_summary(), route.note);
        Ok(Resampled { image, summary, ran: Some(ran), warnings, window, icc: route.icc })
    }

    /// Writes `image` to `output` with `options`' encoders (atomically,
    /// for a file), with the colour profile `icc` where the format holds
    /// one ([`Resampled::icc`]).
    pub fn encode(
        &self,
        image: &DynamicImage,
        icc: Option<&[u8]>,
        output: &Sink,
        format: OutFormat,
        options: &ResizeOptions,
    ) -> Result<(), ResizeError> {
        let encoding = Encoding { quality: options.quality, png: options.png_compression, lossless: options.lossless };
        let icc = icc.filter(|_| format.holds_profile());
        match output {
            Sink::Path(p) => image_io::save(image, p, format, encoding, icc)?,
            Sink::Stdout(_) => image_io::save_stdout(image, format, encoding, icc)?,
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
        self.encode(&resampled.image, resampled.icc.as_deref(), &job.output, format, options)?;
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
