//! `nyquist batch`: many files, one device, nothing lost.
//!
//! Pipeline: `jobs` decoder threads → a bounded queue (`jobs` slots) → the
//! resampling stage (this thread; it owns the device) → a bounded queue
//! (`jobs` slots) → `jobs` encoder threads, which write atomically and record
//! each finished output in the manifest. In memory at once, whatever the
//! number of files: at most `2·jobs + 1` decoded images in their stored
//! layout (being decoded or queued, and on the device, which converts
//! them; the CPU reference and jobs too large for the image path also
//! hold a working copy of 16 or 32 bytes per pixel), each decoder briefly
//! also holding its file's bytes, plus at most `2·jobs + 2` outputs
//! (queued, being encoded, and one waiting to be queued). Inputs are limited to `MAX_INPUT_PIXELS`
//! and outputs to `MAX_OUTPUT_PIXELS`; lower `--jobs` to lower the bound.

use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use clap::Args;

use super::resize::{resize_options, BackendArg, EngineArgs, FilterArgs, GeometryArgs};
use super::CliError;
use crate::batch::{collect, json_str, remove_stale_temps, FormatChoice, Job, Lock};
use nyquist::file_job::PlanCache;
use nyquist::image_io::{self, OutFormat};
use nyquist::manifest::{output_key, Manifest};
use nyquist::{ResizeOptions, Resizer, Sink, Source};

/// `nyquist batch INPUT... -o OUTDIR ...`
#[derive(Debug, Args)]
#[command(after_help = "INPUTs are files, directories (walked recursively) or quoted globs ('photos/**/*.jpg').\n\
Outputs keep their path relative to each input's root (a directory's contents, a glob's fixed prefix).\n\
A rerun skips outputs completed with the same options (see OUTDIR/.nyquist-manifest.tsv) unless --overwrite.\n\
Exit code: 0 all done or skipped, 1 some file failed, 2 usage error, 130 interrupted.\n\n\
Examples:\n  nyquist batch photos/ -o thumbs/ --width 320\n  nyquist batch 'shots/*.png' -o out/ --scale 0.5 --format jpeg --quality 85 --log out/log.jsonl")]
pub struct BatchArgs {
    /// Input files, directories or globs.
    #[arg(value_name = "INPUT", required = true)]
    pub inputs: Vec<String>,
    /// Output directory (created if missing).
    #[arg(long, short = 'o', value_name = "OUTDIR")]
    pub output: PathBuf,
    #[command(flatten)]
    pub geometry: GeometryArgs,
    #[command(flatten)]
    pub filter: FilterArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Output format: same (keep each extension) or an output extension:
    /// png, jpg, tif, exr, webp, bmp, pgm, ppm, pnm, pam, qoi.
    #[arg(long, value_name = "FORMAT", default_value = "same")]
    pub format: String,
    /// Count files that are not named as images (notes.txt) as failures
    /// instead of skipping them.
    #[arg(long)]
    pub strict: bool,
    /// Decoder and encoder threads each (default: the number of cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=256))]
    pub jobs: Option<u32>,
    /// Redo outputs that a previous run completed.
    #[arg(long)]
    pub overwrite: bool,
    /// Say what would be done; write nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Write one JSON object per file to this file.
    #[arg(long, value_name = "FILE.jsonl")]
    pub log: Option<PathBuf>,
}

/// Set by SIGINT/SIGTERM: no new file starts; files in flight finish.
static STOP: AtomicBool = AtomicBool::new(false);

/// A decoded image, in its stored layout, on its way to the resampler.
struct Decoded {
    job: Job,
    key: String,
    loaded: image_io::Loaded,
    started: Instant,
}

/// A resampled image on its way to the encoder.
struct Resampled {
    job: Job,
    key: String,
    image: image::DynamicImage,
    /// The colour profile the output carries.
    icc: Option<std::sync::Arc<[u8]>>,
    started: Instant,
    pixels: u64,
}

/// What became of one file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Done,
    Skipped,
    Failed,
    /// Not started: the run was interrupted first.
    NotStarted,
    /// Not named as an image: left aside (logged, counted apart).
    NotImage,
}

/// Shared counters, the log and the progress display.
struct Report {
    stages: Mutex<Stages>,
    done: AtomicUsize,
    skipped: AtomicUsize,
    failed: AtomicUsize,
    pixels: AtomicU64,
    log: Option<Mutex<std::fs::File>>,
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    start: Instant,
}

/// Where a batch's time went, in ms summed over the threads of each stage.
#[derive(Debug, Default)]
struct Stages {
    decode: f64,
    upload: f64,
    setup: f64,
    gpu: f64,
    readback: f64,
    /// Resampling outside the GPU's stages: the CPU engine, or the host's
    /// share of a GPU job (relayouts, output images).
    host: f64,
    encode: f64,
}

impl Stages {
    /// One line for the summary: each stage's seconds and how many times
    /// the wall time the stages kept busy (their overlap).
    fn line(&self, wall_s: f64) -> String {
        let parts = [
            ("decode", self.decode),
            ("upload", self.upload),
            ("setup", self.setup),
            ("GPU", self.gpu),
            ("readback", self.readback),
            ("resample (host)", self.host),
            ("encode", self.encode),
        ];
        let total: f64 = parts.iter().map(|p| p.1).sum();
        let list: Vec<String> =
            parts.iter().filter(|p| p.1 > 0.0).map(|(n, ms)| format!("{n} {:.3}", ms / 1e3)).collect();
        format!(
            "time by stage (s, summed over threads): {}; {:.1}x the wall time",
            list.join(", "),
            total / 1e3 / wall_s.max(1e-9)
        )
    }
}

impl Report {
    fn stage(&self, f: impl FnOnce(&mut Stages)) {
        f(&mut self.stages.lock().unwrap_or_else(|p| p.into_inner()));
    }

    /// A line for the user that is not a file's outcome.
    fn note(&self, what: &str) {
        match &self.bar {
            Some(bar) => bar.println(format!("note: {what}")),
            None => eprintln!("note: {what}"),
        }
    }

    fn file(&self, job: &Job, status: Status, reason: &str, ms: f64, pixels: u64) {
        match status {
            Status::Done => self.done.fetch_add(1, Ordering::Relaxed),
            Status::Skipped => self.skipped.fetch_add(1, Ordering::Relaxed),
            Status::Failed => self.failed.fetch_add(1, Ordering::Relaxed),
            Status::NotStarted | Status::NotImage => 0,
        };
        self.pixels.fetch_add(pixels, Ordering::Relaxed);
        let word = match status {
            Status::Done => "done",
            Status::Skipped | Status::NotImage => "skipped",
            Status::Failed => "failed",
            Status::NotStarted => "not started",
        };
        if let Some(log) = &self.log {
            let line = format!(
                "{{\"input\":{},\"output\":{},\"status\":\"{word}\",\"reason\":{},\"ms\":{ms:.1},\"pixels\":{pixels}}}",
                json_str(&job.input.to_string_lossy()),
                json_str(&job.output.to_string_lossy()),
                json_str(reason)
            );
            let mut f = log.lock().unwrap_or_else(|p| p.into_inner());
            let _ = writeln!(f, "{line}");
        }
        if matches!(status, Status::Skipped | Status::NotStarted | Status::NotImage) {
            return; // summarised, not shown one by one
        }
        let processed = self.done.load(Ordering::Relaxed) + self.failed.load(Ordering::Relaxed);
        let finished = processed + self.skipped.load(Ordering::Relaxed);
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let mpix = self.pixels.load(Ordering::Relaxed) as f64 / 1e6;
        // The reason usually names the file already.
        let what = if reason.is_empty() {
            format!("{} -> {}", job.input.display(), job.output.display())
        } else if reason.starts_with(&*job.input.to_string_lossy()) {
            reason.to_string()
        } else {
            format!("{}: {reason}", job.input.display())
        };
        match &self.bar {
            Some(bar) => {
                bar.set_position(finished as u64);
                bar.set_message(format!("{:.1} files/s, {:.1} Mpix/s", processed as f64 / secs, mpix / secs));
                if status == Status::Failed {
                    bar.println(format!("failed: {what}"));
                }
            }
            None => eprintln!("[{finished}/{}] {word} {what}", self.total),
        }
    }
}

/// The summary's words for the files left aside as not images.
fn skipped_note(n: usize) -> String {
    match n {
        0 => String::new(),
        1 => ", 1 non-image file skipped".into(),
        n => format!(", {n} non-image files skipped"),
    }
}

pub(super) fn run(args: &BatchArgs) -> Result<(), CliError> {
    // Usage errors first, before touching any file.
    let options = resize_options(&args.geometry, &args.filter, &args.engine)?;
    let format = FormatChoice::parse(&args.format).ok_or_else(|| {
        let names: Vec<&str> = image_io::OUTPUT_EXTENSIONS.iter().map(|(e, _)| *e).collect();
        CliError::Usage(format!("unknown --format {} (expected same, {})", args.format, names.join(", ")))
    })?;
    let jobs_n =
        args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get() as u32)) as usize;
    let exclude: Vec<PathBuf> = args.log.iter().cloned().collect();
    let mut collected =
        collect(&args.inputs, &args.output, format, &exclude).map_err(|e| CliError::Usage(e.to_string()))?;
    let mut non_images = std::mem::take(&mut collected.non_images);
    if args.strict {
        let why = "not an image (its name has no image extension; --strict counts it)";
        collected.problems.extend(non_images.drain(..).map(|p| (p, why.to_string())));
    }
    let non_images_skipped = non_images.len();
    // An encoder option that no output's format uses is said once per format.
    let mut formats: Vec<OutFormat> =
        collected.jobs.iter().filter_map(|j| OutFormat::from_path(&j.output).ok()).collect();
    formats.sort_by_key(|f| f.name());
    formats.dedup();
    for f in formats {
        for w in args.engine.ignored_warnings(f) {
            eprintln!("warning: {w}");
        }
    }
    // A depth the format cannot hold is a usage error, before any work.
    if let FormatChoice::To(f) = format {
        f.check_depth(options.depth).map_err(|e| CliError::Usage(format!("--format {}: {e}", args.format)))?;
    }
    // What decides each output: the options, and the format chosen.
    let one_format = match format {
        FormatChoice::Same => None,
        FormatChoice::To(f) => Some(f),
    };
    let mut manifest = Manifest::load(&args.output);
    let mut todo = Vec::new();
    let mut skip = Vec::new();
    let mut foreign = Vec::new();
    for job in collected.jobs {
        let key = output_key(&options, one_format, &job.input, &job.output);
        if !args.overwrite && manifest.is_complete(&args.output, &job.rel, &key) {
            skip.push(job);
        } else if !args.overwrite && job.output.exists() && !manifest.knows(&job.rel) {
            // Not ours: never replace a file a batch did not write.
            foreign.push(job);
        } else {
            todo.push((job, key));
        }
    }
    if args.dry_run {
        for (job, _) in &todo {
            println!("would write {} -> {}", job.input.display(), job.output.display());
        }
        for job in &skip {
            println!("would skip  {} (complete: {})", job.input.display(), job.output.display());
        }
        for job in &foreign {
            println!(
                "would refuse {} ({} exists and was not written by a batch)",
                job.input.display(),
                job.output.display()
            );
        }
        for (p, why) in &collected.problems {
            println!("would fail  {}: {why}", p.display());
        }
        eprintln!(
            "dry run: {} to do, {} complete, {} refused{}; nothing written",
            todo.len(),
            skip.len(),
            foreign.len(),
            skipped_note(non_images_skipped)
        );
        return Ok(());
    }
    std::fs::create_dir_all(&args.output)
        .map_err(|e| CliError::Runtime(format!("{}: cannot create: {e}", args.output.display())))?;
    let _lock = Lock::take(&args.output).map_err(|e| CliError::Usage(e.to_string()))?;
    let stale = remove_stale_temps(&args.output);
    if stale > 0 {
        eprintln!("removed {stale} temporary files left by an interrupted run");
    }
    manifest
        .open_for_append(&args.output)
        .map_err(|e| CliError::Runtime(format!("{}: cannot write the manifest: {e}", args.output.display())))?;
    let log = match &args.log {
        Some(p) => Some(Mutex::new(
            std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(p)
                .map_err(|e| CliError::Runtime(format!("{}: cannot open the log: {e}", p.display())))?,
        )),
        None => None,
    };
    let total = todo.len() + skip.len() + foreign.len() + collected.problems.len();
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} files, {msg}, ETA {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.set_message("starting");
        b
    });
    let report = Arc::new(Report {
        stages: Mutex::new(Stages::default()),
        done: AtomicUsize::new(0),
        skipped: AtomicUsize::new(0),
        failed: AtomicUsize::new(0),
        pixels: AtomicU64::new(0),
        log,
        bar,
        total,
        start: Instant::now(),
    });
    for job in &skip {
        report.file(job, Status::Skipped, "complete from an earlier run", 0.0, 0);
    }
    if !skip.is_empty() {
        eprintln!("skipping {} outputs completed by an earlier run with the same options", skip.len());
    }
    for job in &foreign {
        let why =
            format!("{} exists and was not written by nyquist batch; --overwrite replaces it", job.output.display());
        report.file(job, Status::Failed, &why, 0.0, 0);
    }
    for p in &non_images {
        let job = Job { input: p.clone(), output: PathBuf::new(), rel: PathBuf::new() };
        report.file(&job, Status::NotImage, "not an image (its name has no image extension)", 0.0, 0);
    }
    for (p, why) in &collected.problems {
        let job = Job { input: p.clone(), output: PathBuf::new(), rel: PathBuf::new() };
        report.file(&job, Status::Failed, why, 0.0, 0);
    }
    // Ctrl-C or SIGTERM: stop starting files; a second one exits at once
    // (outputs are atomic, so nothing partial is left but temporaries,
    // which the next run removes).
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    // A batch opens the device at once: its start-up is paid once for
    // every file (under auto, no adapter leaves the CPU reference).
    let resizer = match args.engine.backend {
        BackendArg::Gpu => Resizer::gpu().map_err(|e| CliError::Runtime(e.to_string()))?,
        BackendArg::Auto => Resizer::gpu().unwrap_or_else(|e| {
            eprintln!("note: no GPU ({e}); running on the CPU reference");
            Resizer::cpu()
        }),
        BackendArg::Cpu => Resizer::cpu(),
    };
    // Under auto every file of a batch runs on the device it opened.
    let options = match (args.engine.backend, resizer.resampler()) {
        (BackendArg::Auto, Some(_)) => ResizeOptions { backend: nyquist::Backend::Gpu, ..options },
        _ => options,
    };
    let manifest = Arc::new(manifest);
    let queue = Arc::new(Mutex::new(todo.into_iter()));
    let (dec_tx, dec_rx) = sync_channel::<Decoded>(jobs_n);
    let (enc_tx, enc_rx) = sync_channel::<Resampled>(jobs_n);
    let enc_rx = Arc::new(Mutex::new(enc_rx));
    std::thread::scope(|s| {
        let (resizer, options) = (&resizer, &options);
        for _ in 0..jobs_n {
            let (queue, tx, report) = (queue.clone(), dec_tx.clone(), report.clone());
            s.spawn(move || decode_worker(&queue, &tx, &report, resizer, options));
        }
        drop(dec_tx);
        for _ in 0..jobs_n {
            let (rx, report, manifest) = (enc_rx.clone(), report.clone(), manifest.clone());
            s.spawn(move || encode_worker(&rx, &report, &manifest, resizer, options));
        }
        // Only the encoders hold the receiver: if they all stop, sends fail
        // instead of blocking.
        drop(enc_rx);
        resample_stage(dec_rx, enc_tx, &report, resizer, options);
    });
    // Files never started (interrupted) are logged too.
    let rest: Vec<(Job, String)> = queue.lock().unwrap_or_else(|p| p.into_inner()).by_ref().collect();
    for (job, _) in &rest {
        report.file(job, Status::NotStarted, "interrupted before it started", 0.0, 0);
    }
    if let Some(b) = &report.bar {
        b.finish_and_clear();
    }
    let (done, skipped, failed) = (
        report.done.load(Ordering::Relaxed),
        report.skipped.load(Ordering::Relaxed),
        report.failed.load(Ordering::Relaxed),
    );
    let not_started = rest.len();
    let secs = report.start.elapsed().as_secs_f64();
    let mpix = report.pixels.load(Ordering::Relaxed) as f64 / 1e6;
    eprintln!(
        "{done} done, {skipped} skipped, {failed} failed{}{} in {secs:.2} s: {:.1} files/s, {:.1} Mpix/s (input pixels)",
        if not_started > 0 { format!(", {not_started} not started (interrupted)") } else { String::new() },
        skipped_note(non_images_skipped),
        done as f64 / secs.max(1e-9),
        mpix / secs.max(1e-9)
    );
    if done > 0 {
        eprintln!("{}", report.stages.lock().unwrap_or_else(|p| p.into_inner()).line(secs));
    }
    if STOP.load(Ordering::SeqCst) {
        std::process::exit(130);
    }
    if failed > 0 {
        return Err(CliError::Runtime(format!(
            "{failed} of {total} files failed{}",
            args.log.as_ref().map(|l| format!(" (see {})", l.display())).unwrap_or_default()
        )));
    }
    Ok(())
}

fn decode_worker(
    queue: &Mutex<std::vec::IntoIter<(Job, String)>>,
    tx: &SyncSender<Decoded>,
    report: &Report,
    resizer: &Resizer,
    options: &ResizeOptions,
) {
    loop {
        if STOP.load(Ordering::SeqCst) {
            return;
        }
        let next = queue.lock().unwrap_or_else(|p| p.into_inner()).next();
        let Some((job, key)) = next else { return };
        let started = Instant::now();
        // A panic (a decoder bug) costs this file, not the batch.
        let source = Source::Path(job.input.clone());
        let decoded = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| resizer.decode(&source, options)))
            .unwrap_or_else(|_| {
                Err(image_io::ImageIoError::Decode {
                    path: job.input.clone(),
                    reason: "internal error while decoding".into(),
                }
                .into())
            });
        report.stage(|t| t.decode += started.elapsed().as_secs_f64() * 1e3);
        match decoded {
            Ok(loaded) => {
                if let Some(note) = &loaded.note {
                    report.note(note);
                }
                if tx.send(Decoded { job, key, loaded, started }).is_err() {
                    return;
                }
            }
            Err(e) => report.file(&job, Status::Failed, &e.to_string(), started.elapsed().as_secs_f64() * 1e3, 0),
        }
    }
}

fn resample_stage(
    rx: Receiver<Decoded>,
    tx: SyncSender<Resampled>,
    report: &Report,
    resizer: &Resizer,
    options: &ResizeOptions,
) {
    // Plans (weight tables) per full and decoded size; the pipelines are
    // cached in the resampler.
    let mut plans = PlanCache::default();
    let gpu = resizer.resampler();
    for d in rx {
        let fail = |reason: String| {
            report.file(&d.job, Status::Failed, &reason, d.started.elapsed().as_secs_f64() * 1e3, 0);
        };
        let format = match OutFormat::from_path(&d.job.output) {
            Ok(f) => f,
            Err(e) => {
                fail(e.to_string());
                continue;
            }
        };
        let resampling = Instant::now();
        let name = d.job.output.display().to_string();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            resizer.resample_loaded(&d.loaded, options, format, &name, &mut plans).map_err(|e| e.to_string())
        }))
        .unwrap_or_else(|_| Err("internal error while resampling".into()));
        let total = resampling.elapsed().as_secs_f64() * 1e3;
        let on_gpu = result.as_ref().is_ok_and(|r| r.ran.as_ref().is_some_and(|r| r.backend.starts_with("gpu")));
        report.stage(|t| match gpu.filter(|_| on_gpu) {
            Some(g) => {
                let s = g.take_stage_times();
                t.upload += s.upload;
                t.setup += s.setup;
                t.gpu += s.gpu;
                t.readback += s.readback;
                t.host += (total - s.upload - s.setup - s.gpu - s.readback).max(0.0);
            }
            None => t.host += total,
        });
        let (image, icc) = match result {
            Ok(r) => {
                for w in &r.warnings {
                    report.note(w);
                }
                (r.image, r.icc)
            }
            Err(e) => {
                fail(e);
                continue;
            }
        };
        let pixels = (d.loaded.full.0 * d.loaded.full.1) as u64;
        if tx.send(Resampled { job: d.job, key: d.key, image, icc, started: d.started, pixels }).is_err() {
            return;
        }
    }
}

fn encode_worker(
    rx: &Mutex<Receiver<Resampled>>,
    report: &Report,
    manifest: &Manifest,
    resizer: &Resizer,
    options: &ResizeOptions,
) {
    loop {
        let next = rx.lock().unwrap_or_else(|p| p.into_inner()).recv();
        let Ok(r) = next else { return };
        let ms = || r.started.elapsed().as_secs_f64() * 1e3;
        let format = match OutFormat::from_path(&r.job.output) {
            Ok(f) => f,
            Err(e) => {
                report.file(&r.job, Status::Failed, &e.to_string(), ms(), 0);
                continue;
            }
        };
        if let Some(dir) = r.job.output.parent() {
            if let Err(e) = std::fs::create_dir_all(dir) {
                report.file(&r.job, Status::Failed, &format!("cannot create {}: {e}", dir.display()), ms(), 0);
                continue;
            }
        }
        // No line may vouch for this output while it is being replaced.
        if let Err(e) = manifest.invalidate(&r.job.rel) {
            report.file(&r.job, Status::Failed, &format!("cannot update the manifest: {e}"), ms(), 0);
            continue;
        }
        let encoding_started = Instant::now();
        let sink = Sink::Path(r.job.output.clone());
        let saved = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            resizer.encode(&r.image, r.icc.as_deref(), &sink, format, options)
        }))
        .unwrap_or_else(|_| {
            Err(image_io::ImageIoError::Write {
                path: r.job.output.clone(),
                reason: "internal error while encoding".into(),
            }
            .into())
        });
        report.stage(|t| t.encode += encoding_started.elapsed().as_secs_f64() * 1e3);
        match saved {
            Ok(()) => {
                if let Err(e) = manifest.record(&r.job.rel, &r.key) {
                    report.file(&r.job, Status::Failed, &format!("written, but the manifest failed: {e}"), ms(), 0);
                } else {
                    report.file(&r.job, Status::Done, "", ms(), r.pixels);
                }
            }
            Err(e) => report.file(&r.job, Status::Failed, &e.to_string(), ms(), 0),
        }
    }
}
