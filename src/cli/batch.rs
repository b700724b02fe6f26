//! `nyquist batch`: many files, one device, nothing lost.
//!
//! Pipeline: `jobs` decoder threads → a bounded queue → the resampling
//! stage (this thread; it owns the device) → a bounded queue → `jobs`
//! encoder threads, which write atomically and record each finished output
//! in the manifest. At most `4·jobs + 1` images are in memory at once
//! (being decoded, queued for the GPU, on the GPU, queued for encoding,
//! being encoded), each at most `MAX_INPUT_PIXELS` × 16 bytes as RGBA f32
//! plus its output: the memory bound is that many images, whatever the
//! number of files.

use std::collections::HashMap;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use clap::Args;

use super::resize::{BackendArg, FilterArgs, GeometryArgs, LightArg};
use super::CliError;
use crate::batch::{collect, job_key, json_str, remove_stale_temps, FormatChoice, Job, Manifest};
use crate::gpu::{GpuContext, GpuResampler};
use crate::image::Image;
use crate::image_io::{self, from_working, to_working, working_is_linear, Layout, Light, OutFormat};
use crate::plan::Plan;
use crate::resize::{resample_cpu, resample_gpu};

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
    /// linear: filter in linear light (correct); srgb: filter stored values.
    #[arg(long, value_enum, default_value = "linear")]
    pub light: LightArg,
    /// gpu (f32, the default) or cpu (the f64 reference).
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: BackendArg,
    /// Output format: same (keep each extension), png, jpeg, tiff or exr.
    #[arg(long, value_name = "FORMAT", default_value = "same")]
    pub format: String,
    /// JPEG quality, 1 to 100.
    #[arg(long, value_name = "Q", default_value_t = image_io::DEFAULT_JPEG_QUALITY,
          value_parser = clap::value_parser!(u8).range(1..=100))]
    pub quality: u8,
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

/// A decoded image on its way to the resampler.
struct Decoded {
    job: Job,
    key: String,
    layout: Layout,
    work: Working,
    started: Instant,
}

enum Working {
    F32(Image<f32>),
    F64(Image<f64>),
}

impl Working {
    fn size(&self) -> (usize, usize) {
        match self {
            Working::F32(i) => (i.width, i.height),
            Working::F64(i) => (i.width, i.height),
        }
    }
}

/// A resampled image on its way to the encoder.
struct Resampled {
    job: Job,
    key: String,
    image: image::DynamicImage,
    started: Instant,
    pixels: u64,
}

/// What became of one file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    Done,
    Skipped,
    Failed,
}

/// Shared counters, the log and the progress display.
struct Report {
    done: AtomicUsize,
    skipped: AtomicUsize,
    failed: AtomicUsize,
    pixels: AtomicU64,
    log: Option<Mutex<std::fs::File>>,
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    start: Instant,
}

impl Report {
    fn file(&self, job: &Job, status: Status, reason: &str, ms: f64, pixels: u64) {
        let n = match status {
            Status::Done => &self.done,
            Status::Skipped => &self.skipped,
            Status::Failed => &self.failed,
        };
        n.fetch_add(1, Ordering::Relaxed);
        self.pixels.fetch_add(pixels, Ordering::Relaxed);
        let word = match status {
            Status::Done => "done",
            Status::Skipped => "skipped",
            Status::Failed => "failed",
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
        let finished = self.done.load(Ordering::Relaxed)
            + self.skipped.load(Ordering::Relaxed)
            + self.failed.load(Ordering::Relaxed);
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let mpix = self.pixels.load(Ordering::Relaxed) as f64 / 1e6;
        match &self.bar {
            Some(bar) => {
                bar.set_position(finished as u64);
                bar.set_message(format!("{:.1} files/s, {:.1} Mpix/s", finished as f64 / secs, mpix / secs));
                if status == Status::Failed {
                    bar.println(format!("failed: {}: {reason}", job.input.display()));
                }
            }
            None => {
                let what = if reason.is_empty() { String::new() } else { format!(": {reason}") };
                eprintln!(
                    "[{finished}/{}] {word} {} -> {}{what}",
                    self.total,
                    job.input.display(),
                    job.output.display()
                );
            }
        }
    }
}

fn options_fingerprint(args: &BatchArgs) -> String {
    format!(
        "nyquist {}|{:?}|{:?}|{:?}|{:?}|{}|{}",
        env!("CARGO_PKG_VERSION"),
        args.geometry,
        args.filter,
        args.light,
        args.backend,
        args.format,
        args.quality
    )
}

pub(super) fn run(args: &BatchArgs) -> Result<(), CliError> {
    // Usage errors first, before touching any file.
    let filter = args.filter.filter()?;
    let geometry = args.geometry.parse()?;
    let format = FormatChoice::parse(&args.format).ok_or_else(|| {
        CliError::Usage(format!("unknown --format {} (expected same, png, jpeg, tiff, exr)", args.format))
    })?;
    let jobs_n =
        args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(2, |n| n.get() as u32)) as usize;
    let jobs = collect(&args.inputs, &args.output, format).map_err(|e| CliError::Usage(e.to_string()))?;
    let options = options_fingerprint(args);
    let mut manifest = Manifest::load(&args.output);
    let mut todo = Vec::new();
    let mut skip = Vec::new();
    for job in jobs {
        let key = job_key(&options, &job.input);
        if !args.overwrite && manifest.is_complete(&args.output, &job.rel, &key) {
            skip.push(job);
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
        eprintln!("dry run: {} to do, {} complete; nothing written", todo.len(), skip.len());
        return Ok(());
    }
    std::fs::create_dir_all(&args.output)
        .map_err(|e| CliError::Runtime(format!("{}: cannot create: {e}", args.output.display())))?;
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
    let total = todo.len() + skip.len();
    let bar = std::io::stderr().is_terminal().then(|| {
        let b = indicatif::ProgressBar::new(total as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} files, {msg}, ETA {eta}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let report = Arc::new(Report {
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
    // Ctrl-C or SIGTERM: stop starting files; a second one exits at once
    // (outputs are atomic, so nothing partial is left but temporaries,
    // which the next run removes).
    let _ = ctrlc::set_handler(|| {
        if STOP.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    let light = Light::from(args.light);
    let gpu = match args.backend {
        BackendArg::Gpu => {
            let ctx = GpuContext::new().map_err(|e| CliError::Runtime(e.to_string()))?;
            Some(GpuResampler::new(&ctx))
        }
        BackendArg::Cpu => None,
    };
    let manifest = Arc::new(manifest);
    let queue = Arc::new(Mutex::new(todo.into_iter()));
    let (dec_tx, dec_rx) = sync_channel::<Decoded>(jobs_n);
    let (enc_tx, enc_rx) = sync_channel::<Resampled>(jobs_n);
    let enc_rx = Arc::new(Mutex::new(enc_rx));
    let quality = args.quality;
    std::thread::scope(|s| {
        for _ in 0..jobs_n {
            let (queue, tx, report) = (queue.clone(), dec_tx.clone(), report.clone());
            let gpu_backend = gpu.is_some();
            s.spawn(move || decode_worker(&queue, &tx, &report, light, gpu_backend));
        }
        drop(dec_tx);
        for _ in 0..jobs_n {
            let (rx, report, manifest) = (enc_rx.clone(), report.clone(), manifest.clone());
            s.spawn(move || encode_worker(&rx, &report, &manifest, quality));
        }
        resample_stage(dec_rx, enc_tx, &report, gpu.as_ref(), filter, &geometry, light);
    });
    if let Some(b) = &report.bar {
        b.finish_and_clear();
    }
    let (done, skipped, failed) = (
        report.done.load(Ordering::Relaxed),
        report.skipped.load(Ordering::Relaxed),
        report.failed.load(Ordering::Relaxed),
    );
    let not_started = total - done - skipped - failed;
    let secs = report.start.elapsed().as_secs_f64();
    let mpix = report.pixels.load(Ordering::Relaxed) as f64 / 1e6;
    eprintln!(
        "{done} done, {skipped} skipped, {failed} failed{} in {secs:.2} s: {:.1} files/s, {:.1} Mpix/s (input pixels)",
        if not_started > 0 { format!(", {not_started} not started (interrupted)") } else { String::new() },
        done as f64 / secs.max(1e-9),
        mpix / secs.max(1e-9)
    );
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
    light: Light,
    gpu: bool,
) {
    loop {
        if STOP.load(Ordering::SeqCst) {
            return;
        }
        let next = queue.lock().unwrap_or_else(|p| p.into_inner()).next();
        let Some((job, key)) = next else { return };
        let started = Instant::now();
        let img = match image_io::load(&job.input) {
            Ok(i) => i,
            Err(e) => {
                report.file(&job, Status::Failed, &e.to_string(), started.elapsed().as_secs_f64() * 1e3, 0);
                continue;
            }
        };
        let layout = Layout::of(&img);
        let work = if gpu { Working::F32(to_working(&img, light)) } else { Working::F64(to_working(&img, light)) };
        drop(img);
        if tx.send(Decoded { job, key, layout, work, started }).is_err() {
            return;
        }
    }
}

fn resample_stage(
    rx: Receiver<Decoded>,
    tx: SyncSender<Resampled>,
    report: &Report,
    gpu: Option<&GpuResampler>,
    filter: crate::filter::Filter,
    geometry: &super::resize::Geometry,
    light: Light,
) {
    // Plans (weight tables) per input size; the pipelines are cached in
    // the resampler.
    let mut plans: HashMap<(usize, usize), Plan> = HashMap::new();
    for d in rx {
        let size = d.work.size();
        let fail = |reason: String| {
            report.file(&d.job, Status::Failed, &reason, d.started.elapsed().as_secs_f64() * 1e3, 0);
        };
        if let std::collections::hash_map::Entry::Vacant(slot) = plans.entry(size) {
            match Plan::new(&geometry.spec(filter, size)) {
                Ok(p) => {
                    slot.insert(p);
                }
                Err(e) => {
                    fail(e.to_string());
                    continue;
                }
            }
        }
        let plan = &plans[&size];
        let format = match OutFormat::from_path(&d.job.output) {
            Ok(f) => f,
            Err(e) => {
                fail(e.to_string());
                continue;
            }
        };
        let out_layout = format.layout_for(d.layout);
        let linear = working_is_linear(d.layout.depth, light);
        let image = match d.work {
            Working::F32(img) => match gpu {
                Some(g) => match resample_gpu(g, plan, img) {
                    Ok(out) => from_working(&out, out_layout, linear),
                    Err(e) => {
                        fail(e.to_string());
                        continue;
                    }
                },
                None => from_working(&resample_cpu(plan, img.convert()), out_layout, linear),
            },
            Working::F64(img) => from_working(&resample_cpu(plan, img), out_layout, linear),
        };
        let pixels = (size.0 * size.1) as u64;
        if tx.send(Resampled { job: d.job, key: d.key, image, started: d.started, pixels }).is_err() {
            return;
        }
    }
}

fn encode_worker(rx: &Mutex<Receiver<Resampled>>, report: &Report, manifest: &Manifest, quality: u8) {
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
        match image_io::save(&r.image, &r.job.output, format, quality) {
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
