//! `nyquist report`: error against run time, scene by scene.
//!
//! Each [scene](scene::Scene) is a sweep of methods (engine × filter ×
//! pattern) over settings (spp, targets, filters). Every setting is timed
//! (median of N runs after a warm-up; set-up reported on its own) and
//! measured against an exact reference, and the results go to `report.md`,
//! `report.csv`, `convergence.csv`, one plot per scene and the rendered
//! images.

pub mod plot;
pub mod scene;
pub mod signal;

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::time::Instant;

use wgpu::util::DeviceExt;

pub use scene::{EngineName, ReportError, Scene};

use crate::cpu::zoneplate::{render, RenderSpec, RenderStats, Spp};
use crate::gpu::resample::{channels_needed, pack, unpack};
use crate::gpu::{GpuContext, GpuResampler, GpuZonePlate};
use crate::image::Image;
use crate::plan::{Plan, ResizeSpec};
use crate::timing::{gpu_median, wall_median, TIMESTAMPS, WALL_CPU, WALL_QUEUE};
use crate::weights::EdgeMode;
use crate::zoneplate::adaptive::spp_map;
use crate::zoneplate::exact::{exact_plane, Method};
use crate::zoneplate::pattern::Pattern;
use crate::zoneplate::{Plane, ZonePlate};

/// The default scene set, bundled so that an installed binary has it.
pub const DEFAULT_SCENES: &[(&str, &str)] = &[
    ("assets/scenes/zoneplate.toml", include_str!("../../assets/scenes/zoneplate.toml")),
    ("assets/scenes/zoneplate-fast.toml", include_str!("../../assets/scenes/zoneplate-fast.toml")),
    ("assets/scenes/reconstruction.toml", include_str!("../../assets/scenes/reconstruction.toml")),
    ("assets/scenes/reconstruction-blob.toml", include_str!("../../assets/scenes/reconstruction-blob.toml")),
    ("assets/scenes/downsample.toml", include_str!("../../assets/scenes/downsample.toml")),
];

/// The reduced set of `--quick` (under a minute on lavapipe).
pub const QUICK_SCENES: &[(&str, &str)] = &[
    ("assets/scenes/quick/zoneplate.toml", include_str!("../../assets/scenes/quick/zoneplate.toml")),
    ("assets/scenes/quick/reconstruction.toml", include_str!("../../assets/scenes/quick/reconstruction.toml")),
    ("assets/scenes/quick/downsample.toml", include_str!("../../assets/scenes/quick/downsample.toml")),
];

/// Parses a bundled set.
pub fn bundled(set: &[(&str, &str)]) -> Result<Vec<Scene>, ReportError> {
    set.iter().map(|(path, text)| Scene::parse(text, Path::new(path))).collect()
}

/// CPU rows are timed over at most this many runs: the f64 reference is
/// orders of magnitude slower, and its spread is small.
const CPU_MAX_RUNS: usize = 3;

/// One measured setting of one method.
#[derive(Debug, Clone)]
pub struct Row {
    /// Scene title.
    pub scene: String,
    /// Scene kind.
    pub kind: &'static str,
    /// The line this row belongs to in the plot.
    pub method: String,
    /// Where it ran.
    pub engine: EngineName,
    /// The filter's label.
    pub filter: String,
    /// Sample pattern (zone plates) or empty.
    pub pattern: String,
    /// The swept setting, readable.
    pub setting: String,
    /// Mean samples per pixel (zone plates).
    pub spp: Option<f64>,
    /// Samples (kernel weights) or taps evaluated.
    pub work: u64,
    /// RMSE against the reference.
    pub rmse: f64,
    /// PSNR in dB for a peak of 1.
    pub psnr_db: f64,
    /// Largest absolute error.
    pub max_abs: f64,
    /// Pipeline creation, upload and first dispatch, in ms.
    pub setup_ms: f64,
    /// Median steady-state run time, in ms.
    pub run_ms: f64,
    /// How `run_ms` was measured.
    pub timing: &'static str,
}

/// The measured convergence order of one cubic.
#[derive(Debug, Clone)]
pub struct ConvergenceRow {
    /// Scene title.
    pub scene: String,
    /// Cubic B.
    pub b: f64,
    /// Cubic C.
    pub c: f64,
    /// Mitchell and Netravali's order: 1 off B + 2C = 1, 2 on it, 3 for
    /// Catmull-Rom.
    pub predicted: u32,
    /// Grid sides.
    pub sizes: Vec<usize>,
    /// RMSE at each side.
    pub errors: Vec<f64>,
    /// The slope of log error against log spacing over the last halving.
    pub measured: f64,
}

/// Everything one scene produced.
#[derive(Debug, Clone)]
pub struct SceneResult {
    /// The scene.
    pub scene: Scene,
    /// Its rows.
    pub rows: Vec<Row>,
    /// What it left out and what that saved, one line each.
    pub left_out: Vec<String>,
    /// Other facts (reference times, fine renderings), one line each.
    pub notes: Vec<String>,
    /// Convergence orders, if asked for.
    pub convergence: Vec<ConvergenceRow>,
}

/// A finished report.
#[derive(Debug, Clone)]
pub struct Report {
    /// The adapter, or "none" when no scene used the GPU.
    pub adapter: String,
    /// Its driver.
    pub driver: String,
    /// UTC date and time of the run.
    pub date: String,
    /// The commit of the working tree, or "unknown".
    pub commit: String,
    /// How GPU rows were timed.
    pub gpu_timing: &'static str,
    /// One result per scene, in order.
    pub scenes: Vec<SceneResult>,
}

/// The GPU objects a report shares across scenes.
struct Gpu {
    resampler: GpuResampler,
    zoneplate: GpuZonePlate,
}

impl Gpu {
    fn ctx(&self) -> &GpuContext {
        self.resampler.context()
    }
}

const TILED: &str = "gpu timestamps, host-to-host (tiled: the job exceeds one binding or submission)";

/// Times CPU work: one warm-up, then the median of up to [`CPU_MAX_RUNS`].
fn time_cpu<R>(runs: usize, mut f: impl FnMut() -> R) -> (R, f64) {
    wall_median(runs.min(CPU_MAX_RUNS), || Ok::<_, std::convert::Infallible>(f())).unwrap_or_else(|e| match e {})
}

fn psnr(rmse: f64) -> f64 {
    -20.0 * rmse.log10()
}

/// A file-name form of a label.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for ch in s.chars() {
        if ch.is_ascii_alphanumeric() || ch == '.' {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('-') {
            out.push('-');
        }
    }
    out.trim_matches('-').to_string()
}

/// Progress across all scenes.
struct Progress(indicatif::ProgressBar);

impl Progress {
    fn new(total: u64, show: bool) -> Progress {
        let bar = if show { indicatif::ProgressBar::new(total) } else { indicatif::ProgressBar::hidden() };
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} settings, {elapsed} {msg}")
                .expect("a valid template"),
        );
        Progress(bar)
    }
    fn step(&self, what: &str) {
        self.0.set_message(what.to_string());
        self.0.inc(1);
    }
}

/// Settings a scene will measure, for the progress bar.
fn steps(s: &Scene) -> u64 {
    let n = match s {
        Scene::Zoneplate(z) => z.filters.len() * z.engines.len() * (z.patterns.len() * z.spp.len() + z.adaptive.len()),
        Scene::Reconstruction(r) => {
            (r.filters.len() + r.cubics.len()) * r.engines.len()
                + r.convergence.as_ref().map_or(0, |c| c.sizes.len() * c.cubics.len())
        }
        Scene::Downsample(d) => d.filters.len() * d.engines.len() + 1,
    };
    n as u64
}

/// Runs every scene. Images go under `out/images/`.
pub fn run(scenes: &[Scene], out: &Path, show_progress: bool) -> Result<Report, ReportError> {
    let wants_gpu = scenes.iter().any(|s| match s {
        Scene::Zoneplate(z) => z.engines.contains(&EngineName::Gpu),
        Scene::Reconstruction(r) => r.engines.contains(&EngineName::Gpu),
        Scene::Downsample(d) => d.engines.contains(&EngineName::Gpu),
    });
    let gpu = if wants_gpu {
        let ctx = GpuContext::new()?;
        Some(Gpu { resampler: GpuResampler::new(&ctx), zoneplate: GpuZonePlate::new(&ctx) })
    } else {
        None
    };
    let progress = Progress::new(scenes.iter().map(steps).sum(), show_progress);
    let mut results = Vec::new();
    for s in scenes {
        let dir = out.join("images").join(slug(s.name()));
        std::fs::create_dir_all(&dir).map_err(|e| ReportError::Write { path: dir.clone(), message: e.to_string() })?;
        let r = match s {
            Scene::Zoneplate(z) => zoneplate_scene(s, z, gpu.as_ref(), &dir, &progress)?,
            Scene::Reconstruction(r) => reconstruction_scene(s, r, gpu.as_ref(), &dir, &progress)?,
            Scene::Downsample(d) => downsample_scene(s, d, gpu.as_ref(), &dir, &progress)?,
        };
        results.push(r);
    }
    progress.0.finish_and_clear();
    let (adapter, driver, gpu_timing) = match &gpu {
        Some(g) => {
            let info = &g.ctx().info;
            let ts = g.ctx().device.features().contains(wgpu::Features::TIMESTAMP_QUERY);
            (
                g.ctx().describe(),
                format!("{} {}", info.driver, info.driver_info).trim().to_string(),
                if ts { TIMESTAMPS } else { WALL_QUEUE },
            )
        }
        None => ("none".into(), "none".into(), WALL_QUEUE),
    };
    Ok(Report { adapter, driver, date: utc_now(), commit: commit(), gpu_timing, scenes: results })
}

fn need_gpu(gpu: Option<&Gpu>) -> &Gpu {
    gpu.expect("a GPU context exists whenever a scene lists the gpu engine")
}

fn save_plane(dir: &Path, name: &str, p: &Plane) -> Result<(), ReportError> {
    let path = dir.join(format!("{}.png", slug(name)));
    let img = crate::cli::zoneplate::plane_to_image(p, crate::image_io::OutFormat::Png, 8);
    img.save(&path).map_err(|e| ReportError::Write { path, message: e.to_string() })
}

fn image_plane(img: &Image<f64>) -> Plane {
    Plane { width: img.width, height: img.height, data: img.pixels.iter().map(|p| p[0]).collect() }
}

fn zoneplate_scene(
    s: &Scene,
    z: &scene::ZonePlateScene,
    gpu: Option<&Gpu>,
    dir: &Path,
    progress: &Progress,
) -> Result<SceneResult, ReportError> {
    let scene_err = |m: String| ReportError::Scene { scene: z.name.clone(), message: m };
    let zp = ZonePlate::with(z.size, z.size, z.k.unwrap_or(PI / z.size as f64), None)
        .map_err(|e| scene_err(e.to_string()))?;
    let px = (z.size * z.size) as f64;
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    let mut left_out = Vec::new();
    for fname in &z.filters {
        let filter = scene::filter(fname).map_err(scene_err)?;
        let t = Instant::now();
        let exact = exact_plane(&zp, &filter, Method::Best);
        notes.push(format!(
            "exact reference with {fname} = {filter}: {:.1} ms (f64, CPU); each filter's rows are measured against its own",
            t.elapsed().as_secs_f64() * 1e3
        ));
        save_plane(dir, &format!("exact {fname}"), &exact)?;
        for &engine in &z.engines {
            let mut methods: Vec<(Pattern, Vec<(u32, Spp<'_>)>)> = Vec::new();
            for pname in &z.patterns {
                let pattern = Pattern::parse(pname).map_err(|e| scene_err(e.to_string()))?;
                let spps = z
                    .spp
                    .iter()
                    .map(|&n| pattern.check_spp(u64::from(n)).map(|n| (n, Spp::Uniform(n))))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|e| scene_err(e.to_string()))?;
                methods.push((pattern, spps));
            }
            let maps: Vec<_> = z.adaptive.iter().map(|&t| (t, spp_map(&zp, &filter, t))).collect();
            let adaptive: Vec<(u32, Spp<'_>)> = maps.iter().map(|(_, m)| (0, Spp::Map(m))).collect();
            if !adaptive.is_empty() {
                methods.push((Pattern::Jitter, adaptive));
            }
            for (k, (pattern, settings)) in methods.iter().enumerate() {
                let is_adaptive = k == z.patterns.len();
                let method = if is_adaptive {
                    format!("{} {fname} adaptive", engine.name())
                } else {
                    format!("{} {fname} {}", engine.name(), pattern.name())
                };
                let mut setup_ms = 0.0;
                if engine == EngineName::Gpu {
                    let g = need_gpu(gpu);
                    let t = Instant::now();
                    g.zoneplate.prepare(&filter, *pattern);
                    // llvmpipe compiles at the first dispatch.
                    let tiny = ZonePlate::with(1, 1, zp.k, None).map_err(|e| scene_err(e.to_string()))?;
                    g.zoneplate.render(&RenderSpec {
                        plate: tiny,
                        filter,
                        pattern: *pattern,
                        seed: 0,
                        spp: Spp::Uniform(1),
                    })?;
                    setup_ms = t.elapsed().as_secs_f64() * 1e3;
                }
                let mut last_plane = None;
                for (j, &(n, spp)) in settings.iter().enumerate() {
                    progress.step(&format!("{}: {method}", z.name));
                    let placed = match spp {
                        Spp::Uniform(n) => f64::from(n),
                        Spp::Map(m) => m.total_in_image(z.size, z.size) as f64 / px,
                    };
                    if engine == EngineName::Cpu && z.cpu_max_spp.is_some_and(|m| placed > f64::from(m)) {
                        continue;
                    }
                    let spec = RenderSpec { plate: zp, filter, pattern: *pattern, seed: z.seed, spp };
                    let ((plane, stats), ms, timing): ((Plane, RenderStats), f64, &str) = match engine {
                        EngineName::Gpu => {
                            let g = need_gpu(gpu);
                            gpu_median(g.ctx(), z.runs, || g.zoneplate.render(&spec))?
                        }
                        EngineName::Cpu => {
                            let (r, ms) = time_cpu(z.runs, || render(&spec));
                            (r, ms, WALL_CPU)
                        }
                    };
                    let rmse = plane.rmse(&exact);
                    rows.push(Row {
                        scene: z.name.clone(),
                        kind: s.kind(),
                        method: method.clone(),
                        engine,
                        filter: filter.to_string(),
                        pattern: pattern.name().to_string(),
                        setting: if is_adaptive { format!("target {}", maps[j].0) } else { format!("{n} spp") },
                        spp: Some(placed),
                        work: stats.samples,
                        rmse,
                        psnr_db: psnr(rmse),
                        max_abs: plane.max_abs_diff(&exact),
                        setup_ms,
                        run_ms: ms,
                        timing,
                    });
                    last_plane = Some(plane);
                }
                if let (Some(p), EngineName::Gpu) = (last_plane, engine) {
                    save_plane(dir, &method, &p)?;
                }
            }
        }
    }
    // Adaptive sampling leaves samples out where the plate is smooth: how
    // many, against uniform jitter of equal error (interpolated log–log).
    for r in rows.iter().filter(|r| r.method.ends_with(" adaptive")) {
        let uniform: Vec<(f64, f64)> = rows
            .iter()
            .filter(|u| {
                u.engine == r.engine
                    && u.filter == r.filter
                    && u.pattern == "jitter"
                    && !u.method.ends_with(" adaptive")
            })
            .filter_map(|u| u.spp.map(|s| (s, u.rmse)))
            .collect();
        let placed = r.spp.unwrap_or(0.0);
        left_out.push(match equal_error_spp(&uniform, r.rmse) {
            Some(n) => format!(
                "{} {}: {placed:.1} samples/px on average, where uniform jitter needs about {n:.1} for the same RMSE {:.2e}: {:.0} % of the samples left out",
                r.method,
                r.setting,
                r.rmse,
                100.0 * (1.0 - placed / n).max(0.0)
            ),
            None => format!(
                "{} {}: {placed:.1} samples/px on average; its RMSE {:.2e} lies outside the uniform jitter rows, so no saving is claimed",
                r.method, r.setting, r.rmse
            ),
        });
    }
    if z.cpu_max_spp.is_some() && z.engines.contains(&EngineName::Cpu) {
        left_out.push(format!(
            "the CPU reference ran only up to {} spp, uniform or adaptive on average (the f64 twin is slow); GPU rows cover the rest",
            z.cpu_max_spp.unwrap_or(0)
        ));
    }
    left_out.push(
        "each sample is weighted only by the pixels whose filter support holds it (the gather reads the cells within reach, nothing else)"
            .into(),
    );
    Ok(SceneResult { scene: s.clone(), rows, left_out, notes, convergence: Vec::new() })
}

/// The uniform spp whose RMSE equals `target`, interpolated log–log
/// between the two uniform rows that bracket it.
fn equal_error_spp(uniform: &[(f64, f64)], target: f64) -> Option<f64> {
    let mut u = uniform.to_vec();
    u.sort_by(|a, b| a.0.total_cmp(&b.0));
    u.windows(2).find_map(|w| {
        let ((s0, e0), (s1, e1)) = (w[0], w[1]);
        if e0 >= target && target >= e1 && e0 > e1 {
            let t = (e0.ln() - target.ln()) / (e0.ln() - e1.ln());
            Some((s0.ln() + t * (s1.ln() - s0.ln())).exp())
        } else {
            None
        }
    })
}

/// Runs a resampling plan on one engine, timed; returns the output, the
/// set-up and run times, the timing method and the channels filtered.
fn resample_timed(
    engine: EngineName,
    gpu: Option<&Gpu>,
    plan: &Plan,
    input: &Image<f64>,
    runs: usize,
) -> Result<(Image<f64>, f64, f64, &'static str, u32), ReportError> {
    match engine {
        EngineName::Cpu => {
            let (out, ms) = time_cpu(runs, || crate::cpu::resample(plan, input));
            Ok((out, 0.0, ms, WALL_CPU, 4))
        }
        EngineName::Gpu => {
            let g = need_gpu(gpu);
            let ctx = g.ctx();
            let input32 = input.convert::<f32>();
            let t = Instant::now();
            let c = channels_needed(&input32, plan.spec.edge);
            if !g.resampler.fits_direct(plan) {
                // Too large for one binding or submission: the tiled host
                // path, upload and readback included, and said so.
                let first = g.resampler.run(plan, &input32)?;
                let setup_ms = t.elapsed().as_secs_f64() * 1e3;
                let (out, ms, _) = gpu_median(ctx, runs, || g.resampler.run(plan, &input32))?;
                drop(first);
                return Ok((out.convert(), setup_ms, ms, TILED, c));
            }
            // Device-resident: upload once, then time the passes alone.
            let src = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("report src"),
                contents: bytemuck::cast_slice(&pack(&input32.pixels, c)),
                usage: wgpu::BufferUsages::STORAGE,
            });
            let n_out = plan.dst_width() * plan.dst_height();
            let dst = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("report dst"),
                size: crate::gpu::context::buffer_size((n_out * c as usize * 4) as u64),
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let job = g.resampler.prepare(plan, c, &src, &dst)?;
            let submit = || {
                let mut e =
                    ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("report") });
                job.encode(&mut e);
                ctx.queue.submit([e.finish()]);
                ctx.wait()
            };
            submit()?;
            let setup_ms = t.elapsed().as_secs_f64() * 1e3;
            let ((), ms, timing) = gpu_median(ctx, runs, submit)?;
            let e = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("report read") });
            let raw: Vec<f32> = ctx.read_buffer(e, &dst, n_out * c as usize)?;
            let out = Image { width: plan.dst_width(), height: plan.dst_height(), pixels: unpack(&raw, c) };
            Ok((out.convert(), setup_ms, ms, timing, c))
        }
    }
}

/// What the plan's pass choice saved: skipped identity passes and the
/// cheaper order, against the other order's taps.
fn order_note(plan: &Plan) -> String {
    let (sw, sh) = plan.spec.src;
    let (dw, dh) = plan.spec.dst;
    let hv = plan.h.total_taps() * sh + plan.v.total_taps() * dw;
    let vh = plan.v.total_taps() * sw + plan.h.total_taps() * dh;
    let (chosen, other) = match plan.order {
        crate::plan::PassOrder::HorizontalFirst => (hv, vh),
        crate::plan::PassOrder::VerticalFirst => (vh, hv),
    };
    format!(
        "passes: {}; the other order would evaluate {other} taps per channel against {chosen} ({:+.0} %)",
        plan.skipped_summary(),
        100.0 * (other as f64 / chosen.max(1) as f64 - 1.0)
    )
}

/// The channel saving line of a grey, opaque scene.
fn channel_note(c: u32) -> String {
    format!(
        "grey, opaque input: the GPU filters {c} channel{} of 4 (alpha and the copies of grey left out): {:.0} % of the channel-taps saved",
        if c == 1 { "" } else { "s" },
        100.0 * (1.0 - f64::from(c) / 4.0)
    )
}

fn cubic_label(b: f64, c: f64) -> String {
    format!("cubic(B={b},C={c})")
}

fn reconstruction_scene(
    s: &Scene,
    r: &scene::ReconstructionScene,
    gpu: Option<&Gpu>,
    dir: &Path,
    progress: &Progress,
) -> Result<SceneResult, ReportError> {
    let scene_err = |m: String| ReportError::Scene { scene: r.name.clone(), message: m };
    let mut methods: Vec<(String, crate::filter::Filter)> = Vec::new();
    for f in &r.filters {
        methods.push((f.clone(), scene::filter(f).map_err(scene_err)?));
    }
    for &[b, c] in &r.cubics {
        methods.push((cubic_label(b, c), crate::filter::Filter::Cubic { b, c }));
    }
    let input = signal::sampled(r.signal, r.size);
    let n_out = r.size * r.scale;
    let mut rows = Vec::new();
    let mut channels = 4;
    let mut orders = Vec::new();
    for (label, filter) in &methods {
        let mut spec = ResizeSpec::new(*filter, (r.size, r.size), (n_out, n_out));
        spec.edge = EdgeMode::Wrap;
        let plan = Plan::new(&spec).map_err(|e| scene_err(e.to_string()))?;
        orders.push(format!("{label}: {}", order_note(&plan)));
        for &engine in &r.engines {
            progress.step(&format!("{}: {} {label}", r.name, engine.name()));
            let (out, setup_ms, run_ms, timing, c) = resample_timed(engine, gpu, &plan, &input, r.runs)?;
            if engine == EngineName::Gpu {
                channels = c;
                save_plane(dir, &format!("gpu {label}"), &image_plane(&out))?;
            }
            let (rmse, max_abs) = signal::error(r.signal, &out);
            rows.push(Row {
                scene: r.name.clone(),
                kind: s.kind(),
                method: format!("{} {label}", engine.name()),
                engine,
                filter: label.clone(),
                pattern: String::new(),
                setting: format!("{}x upscale of {}²", r.scale, r.size),
                spp: None,
                work: plan.taps_evaluated() as u64 * u64::from(c),
                rmse,
                psnr_db: psnr(rmse),
                max_abs,
                setup_ms,
                run_ms,
                timing,
            });
        }
    }
    let mut convergence = Vec::new();
    if let Some(conv) = &r.convergence {
        let engine = if r.engines.contains(&EngineName::Gpu) { EngineName::Gpu } else { EngineName::Cpu };
        for &[b, c] in &conv.cubics {
            let mut errors = Vec::new();
            for &n in &conv.sizes {
                progress.step(&format!("{}: convergence of {}", r.name, cubic_label(b, c)));
                let mut spec =
                    ResizeSpec::new(crate::filter::Filter::Cubic { b, c }, (n, n), (n * r.scale, n * r.scale));
                spec.edge = EdgeMode::Wrap;
                let plan = Plan::new(&spec).map_err(|e| scene_err(e.to_string()))?;
                let (out, ..) = resample_timed(engine, gpu, &plan, &signal::sampled(r.signal, n), 1)?;
                errors.push(signal::error(r.signal, &out).0);
            }
            let k = errors.len();
            let measured = (errors[k - 2] / errors[k - 1]).log2();
            let predicted = if b == 0.0 && c == 0.5 {
                3
            } else if (b + 2.0 * c - 1.0).abs() < 1e-9 {
                2
            } else {
                1
            };
            convergence.push(ConvergenceRow {
                scene: r.name.clone(),
                b,
                c,
                predicted,
                sizes: conv.sizes.clone(),
                errors,
                measured,
            });
        }
    }
    let mut left_out =
        vec![channel_note(channels), "the CPU reference filters all 4 channels, so its rows show the full work".into()];
    left_out.extend(orders);
    let notes = vec![format!(
        "{:?} signal point-sampled on a {}² grid (f32 values), upscaled {}x with wrap edges, compared with the signal at the output pixel centres",
        r.signal, r.size, r.scale
    )];
    Ok(SceneResult { scene: s.clone(), rows, left_out, notes, convergence })
}

fn downsample_scene(
    s: &Scene,
    d: &scene::DownsampleScene,
    gpu: Option<&Gpu>,
    dir: &Path,
    progress: &Progress,
) -> Result<SceneResult, ReportError> {
    let scene_err = |m: String| ReportError::Scene { scene: d.name.clone(), message: m };
    let k = d.k.unwrap_or(PI / d.size as f64);
    let f = d.factor as f64;
    let big = d.size * d.factor;
    let low = ZonePlate::with(d.size, d.size, k, None).map_err(|e| scene_err(e.to_string()))?;
    // The exact reference sees the plate beyond the image edge, so the fine
    // rendering carries a margin wide enough for every filter's support
    // and the downscale crops it: no row differs for want of edge pixels.
    let mut margin_low = 1usize;
    for fname in &d.filters {
        margin_low = margin_low.max(scene::filter(fname).map_err(scene_err)?.support().ceil() as usize + 1);
    }
    let margin = margin_low * d.factor;
    let side = big + 2 * margin;
    let centre = (side as f64 / 2.0, side as f64 / 2.0);
    let fine = ZonePlate::with(side, side, k / (f * f), Some(centre)).map_err(|e| scene_err(e.to_string()))?;
    let fine_filter = scene::filter(&d.fine_filter).map_err(scene_err)?;
    progress.step(&format!("{}: fine rendering", d.name));
    let spec = RenderSpec {
        plate: fine,
        filter: fine_filter,
        pattern: Pattern::Sobol,
        seed: 1,
        spp: Spp::Uniform(d.fine_spp),
    };
    let t = Instant::now();
    let (plane, _) = match gpu {
        Some(g) if d.engines.contains(&EngineName::Gpu) => g.zoneplate.render(&spec)?,
        _ => render(&spec),
    };
    let mut notes = vec![format!(
        "fine plate {big}² plus a {margin} px margin (k = {:.3e} rad/px²) with {fine_filter}, {} Sobol spp, rendered in {:.1} ms; it is the input of every row",
        k / (f * f),
        d.fine_spp,
        t.elapsed().as_secs_f64() * 1e3
    )];
    let input = Image::from_fn(side, side, |x, y| {
        let v = f64::from(plane.data[y * side + x] as f32);
        [v, v, v, 1.0]
    });
    let mut rows = Vec::new();
    let mut channels = 4;
    let mut orders = Vec::new();
    for fname in &d.filters {
        let filter = scene::filter(fname).map_err(scene_err)?;
        let t = Instant::now();
        let exact = exact_plane(&low, &filter, Method::Best);
        notes.push(format!(
            "exact {}² reference with {fname} = {filter}: {:.1} ms",
            d.size,
            t.elapsed().as_secs_f64() * 1e3
        ));
        let mut spec = ResizeSpec::new(filter, (side, side), (d.size, d.size));
        spec.crop = Some([margin as f64, margin as f64, big as f64, big as f64]);
        let plan = Plan::new(&spec).map_err(|e| scene_err(e.to_string()))?;
        orders.push(format!("{fname}: {}", order_note(&plan)));
        for &engine in &d.engines {
            progress.step(&format!("{}: {} {filter}", d.name, engine.name()));
            let (out, setup_ms, run_ms, timing, c) = resample_timed(engine, gpu, &plan, &input, d.runs)?;
            let got = image_plane(&out);
            if engine == EngineName::Gpu {
                channels = c;
                save_plane(dir, &format!("gpu {fname}"), &got)?;
            }
            let rmse = got.rmse(&exact);
            rows.push(Row {
                scene: d.name.clone(),
                kind: s.kind(),
                method: format!("{} {fname}", engine.name()),
                engine,
                filter: filter.to_string(),
                pattern: String::new(),
                setting: format!("{big}² -> {}²", d.size),
                spp: None,
                work: plan.taps_evaluated() as u64 * u64::from(c),
                rmse,
                psnr_db: psnr(rmse),
                max_abs: got.max_abs_diff(&exact),
                setup_ms,
                run_ms,
                timing,
            });
        }
    }
    let mut left_out = vec![channel_note(channels)];
    left_out.extend(orders);
    Ok(SceneResult { scene: s.clone(), rows, left_out, notes, convergence: Vec::new() })
}

/// The commit of the current directory's checkout, or "unknown".
fn commit() -> String {
    let out = std::process::Command::new("git").args(["rev-parse", "--short", "HEAD"]).output();
    match out {
        Ok(o) if o.status.success() => {
            let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
            let dirty = std::process::Command::new("git")
                .args(["status", "--porcelain", "--untracked-files=no"])
                .output()
                .is_ok_and(|o| !o.stdout.is_empty());
            if dirty {
                format!("{id} (with uncommitted changes)")
            } else {
                id
            }
        }
        _ => "unknown".into(),
    }
}

/// The current UTC time as `YYYY-MM-DD HH:MM UTC`.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Days since 1970-01-01 to a civil date (Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {:02}:{:02} UTC", rem / 3600, rem % 3600 / 60)
}

/// A CSV field, quoted when it holds a comma or a quote.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV header of `report.csv`.
pub const CSV_HEADER: &str =
    "scene,kind,method,engine,filter,pattern,setting,spp,work,rmse,psnr_db,max_abs,setup_ms,run_ms,timing";

/// Writes `report.md`, `report.csv`, `convergence.csv` and the plots.
pub fn write(report: &Report, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let write_file = |path: PathBuf, text: String| -> Result<PathBuf, ReportError> {
        std::fs::write(&path, text).map_err(|e| ReportError::Write { path: path.clone(), message: e.to_string() })?;
        Ok(path)
    };
    let mut written = Vec::new();
    let mut csv = format!("{CSV_HEADER}\n");
    for r in report.scenes.iter().flat_map(|s| &s.rows) {
        let fields = [
            r.scene.clone(),
            r.kind.to_string(),
            r.method.clone(),
            r.engine.name().to_string(),
            r.filter.clone(),
            r.pattern.clone(),
            r.setting.clone(),
            r.spp.map_or(String::new(), |s| format!("{s:.4}")),
            r.work.to_string(),
            format!("{:.6e}", r.rmse),
            format!("{:.3}", r.psnr_db),
            format!("{:.6e}", r.max_abs),
            format!("{:.3}", r.setup_ms),
            format!("{:.4}", r.run_ms),
            r.timing.to_string(),
        ];
        csv.push_str(&fields.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
        csv.push('\n');
    }
    written.push(write_file(out.join("report.csv"), csv)?);
    let mut conv = String::from("scene,b,c,predicted_order,measured_order,sizes,rmse\n");
    for c in report.scenes.iter().flat_map(|s| &s.convergence) {
        let sizes: Vec<String> = c.sizes.iter().map(|n| n.to_string()).collect();
        let errs: Vec<String> = c.errors.iter().map(|e| format!("{e:.6e}")).collect();
        conv.push_str(&format!(
            "{},{},{},{},{:.3},{},{}\n",
            csv_field(&c.scene),
            c.b,
            c.c,
            c.predicted,
            c.measured,
            sizes.join(";"),
            errs.join(";")
        ));
    }
    written.push(write_file(out.join("convergence.csv"), conv)?);
    let mut md = String::from("# nyquist report: error against run time\n\n");
    md.push_str(&format!(
        "- adapter: {}\n- driver: {}\n- date: {}\n- commit: {}\n- timing: GPU rows by {} (device-resident for resampling: the input is uploaded once; zone plate rows include their readback), CPU rows by wall clock; the median of N runs after one warm-up (N per scene, at most {CPU_MAX_RUNS} for the CPU). `setup ms` is pipeline creation, upload and the first dispatch, apart from the run time.\n\n",
        report.adapter, report.driver, report.date, report.commit, report.gpu_timing
    ));
    for sr in &report.scenes {
        let name = sr.scene.name();
        md.push_str(&format!("## {name} ({})\n\n", sr.scene.kind()));
        let plot_name = format!("plot-{}.png", slug(name));
        let points: Vec<plot::Point> =
            sr.rows.iter().map(|r| plot::Point { method: r.method.clone(), ms: r.run_ms, error: r.rmse }).collect();
        let front = plot::pareto_front(&points);
        if points.iter().any(|p| p.ms > 0.0 && p.error > 0.0 && p.error.is_finite()) {
            let path = out.join(&plot_name);
            plot::error_vs_time(&path, name, &points)?;
            written.push(path);
            md.push_str(&format!("![{name}]({plot_name})\n\n"));
        } else {
            md.push_str("(no row with a positive time and a finite error to plot)\n\n");
        }
        md.push_str("| method | setting | work | RMSE | PSNR dB | max abs | setup ms | run ms | front |\n");
        md.push_str("|---|---|---|---|---|---|---|---|---|\n");
        for (i, r) in sr.rows.iter().enumerate() {
            md.push_str(&format!(
                "| {} | {} | {} | {:.3e} | {:.1} | {:.3e} | {:.1} | {:.3} | {} |\n",
                r.method,
                r.setting,
                r.work,
                r.rmse,
                r.psnr_db,
                r.max_abs,
                r.setup_ms,
                r.run_ms,
                if front.contains(&i) { "●" } else { "" }
            ));
        }
        md.push('\n');
        if !sr.convergence.is_empty() {
            md.push_str("Convergence orders (slope of log RMSE against log spacing over the last halving):\n\n");
            md.push_str("| cubic | B + 2C | predicted | measured | RMSE by grid side |\n|---|---|---|---|---|\n");
            for c in &sr.convergence {
                let by: Vec<String> = c.sizes.iter().zip(&c.errors).map(|(n, e)| format!("{n}: {e:.2e}")).collect();
                md.push_str(&format!(
                    "| {} | {:.3} | {} | {:.2} | {} |\n",
                    cubic_label(c.b, c.c),
                    c.b + 2.0 * c.c,
                    c.predicted,
                    c.measured,
                    by.join(", ")
                ));
            }
            md.push('\n');
        }
        md.push_str("Left out, and what it saved:\n\n");
        for l in &sr.left_out {
            md.push_str(&format!("- {l}\n"));
        }
        md.push_str("\nNotes:\n\n");
        for l in &sr.notes {
            md.push_str(&format!("- {l}\n"));
        }
        md.push_str(&format!("\nImages: `images/{}/`\n\n", slug(name)));
    }
    written.insert(0, write_file(out.join("report.md"), md)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bundled_scenes_parse() {
        assert_eq!(bundled(DEFAULT_SCENES).unwrap().len(), DEFAULT_SCENES.len());
        assert_eq!(bundled(QUICK_SCENES).unwrap().len(), QUICK_SCENES.len());
    }

    #[test]
    fn unknown_keys_and_bad_values_are_errors_naming_the_file() {
        let p = Path::new("x.toml");
        let e = Scene::parse(
            "kind = \"zoneplate\"\nname = \"a\"\nsize = 8\nfilters = []\npatterns = []\nspp = []\nsppp = 1",
            p,
        );
        assert!(e.unwrap_err().to_string().contains("x.toml"));
        let e = Scene::parse("kind = \"downsample\"\nname = \"d\"\nsize = 8\nfactor = 1\nfine_filter = \"box\"\nfine_spp = 4\nfilters = []", p);
        assert!(e.unwrap_err().to_string().contains("factor"));
    }

    #[test]
    fn equal_error_spp_interpolates_log_log() {
        // RMSE ∝ 1/√spp: error 0.05 lies at spp 4 between (1, 0.1) and (16, 0.025).
        let n = equal_error_spp(&[(1.0, 0.1), (16.0, 0.025)], 0.05).unwrap();
        assert!((n - 4.0).abs() < 1e-9, "{n}");
        assert!(equal_error_spp(&[(1.0, 0.1), (16.0, 0.025)], 0.5).is_none());
    }

    #[test]
    fn utc_dates_are_civil() {
        assert!(utc_now().starts_with("20"));
    }
}
