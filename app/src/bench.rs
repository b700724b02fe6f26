//! `nyquist bench`: the same resampling jobs, on the same data, in the same
//! run, for nyquist's GPU path (host to host and device-resident), its f64
//! CPU reference and fast_image_resize (the `peer` feature), with each
//! result's share of this machine's memory bandwidth.

use std::time::Instant;

pub mod polar;

use nyquist::filter::{Filter, Window};
use nyquist::gpu::image_pass::{ImageJob, Rgba8Conv};
use nyquist::gpu::{DeviceSource, GpuContext, GpuError, GpuResampler, PreparedJob, Tuning};
use nyquist::image::Image;
use nyquist::plan::{Plan, ResizeSpec, TapGuard};

/// One measured line.
#[derive(Debug, Clone)]
pub struct Row {
    /// The job, e.g. `4096²->2048² mitchell rgba32f`.
    pub job: String,
    /// Who ran it.
    pub competitor: String,
    /// Median milliseconds.
    pub ms: f64,
    /// Output megapixels per second.
    pub mpix_per_s: f64,
    /// nyquist / fast_image_resize in Mpix/s, where the peer ran.
    pub ratio: Option<f64>,
    /// Bytes the job must move at the least (read input, write output).
    pub bytes: u64,
    /// `bytes` per second over the measured copy bandwidth.
    pub bandwidth_fraction: f64,
}

/// Errors of the benchmark.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// A GPU failure.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// A job could not be planned or the peer failed.
    #[error("{0}")]
    Job(String),
}

/// The formats benchmarked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// RGBA8, sRGB-encoded values filtered as stored (`--light srgb`), as
    /// the peer does.
    Rgba8,
    /// RGBA f32, premultiplied working values.
    Rgba32f,
}

impl Format {
    fn name(self) -> &'static str {
        match self {
            Format::Rgba8 => "rgba8",
            Format::Rgba32f => "rgba32f",
        }
    }
    fn bytes(self) -> u64 {
        match self {
            Format::Rgba8 => 4,
            Format::Rgba32f => 16,
        }
    }
}

/// Copy bandwidth of this machine in bytes per second: the best of a few
/// multi-threaded copies of 256 MiB (counting read and write), a
/// STREAM-like "copy" figure.
pub fn copy_bandwidth() -> f64 {
    let n = 256usize << 20;
    let src = vec![1u8; n];
    let mut dst = vec![0u8; n];
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
    let mut best = f64::INFINITY;
    for _ in 0..4 {
        let t = Instant::now();
        std::thread::scope(|s| {
            for (d, c) in dst.chunks_mut(n.div_ceil(threads)).zip(src.chunks(n.div_ceil(threads))) {
                s.spawn(move || d.copy_from_slice(c));
            }
        });
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&dst);
    2.0 * n as f64 / best
}

/// The benchmark's input, `n` × `n`: a deterministic photo-like image
/// (gradients and noise) with varying alpha, so that every competitor
/// filters 4 channels. The examples that time routes use it too.
pub fn input(n: usize) -> Image<f32> {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    Image::from_fn(n, n, |x, y| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let noise = (state >> 40) as f32 / (1u64 << 24) as f32;
        let (u, v) = (x as f32 / n as f32, y as f32 / n as f32);
        let a = 0.5 + 0.5 * ((u * 7.0).sin() * (v * 5.0).cos()).abs();
        [(0.6 * u + 0.4 * noise) * a, (0.5 * v + 0.5 * noise) * a, (0.3 + 0.4 * u * v) * a, a]
    })
}

fn to_u8(img: &Image<f32>) -> image::RgbaImage {
    // Straight (not premultiplied) 8-bit values, as a file holds them.
    let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
    image::RgbaImage::from_fn(img.width as u32, img.height as u32, |x, y| {
        let p = img.pixels[y as usize * img.width + x as usize];
        let a = p[3].max(1e-6);
        image::Rgba([q(p[0] / a), q(p[1] / a), q(p[2] / a), q(p[3])])
    })
}

/// Times `f` over `runs` runs after a warm-up; the median in ms.
fn time<R>(runs: usize, f: impl FnMut() -> Result<R, BenchError>) -> Result<f64, BenchError> {
    Ok(crate::timing::wall_median(runs, f)?.1)
}

/// Runs each of `fs` twice to warm up (pipelines, tables and the kept
/// resources), then `runs` rounds of one run each in turn; the median of
/// each in ms.
fn interleaved<const N: usize>(
    runs: usize,
    mut fs: [&mut dyn FnMut() -> Result<(), BenchError>; N],
) -> Result<[f64; N], BenchError> {
    for f in fs.iter_mut() {
        f()?;
        f()?;
    }
    let mut times = [(); N].map(|()| Vec::with_capacity(runs.max(1)));
    for _ in 0..runs.max(1) {
        for (f, t) in fs.iter_mut().zip(times.iter_mut()) {
            let start = Instant::now();
            f()?;
            t.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    Ok(times.map(|t| crate::timing::median(&t)))
}

/// What a run covers.
#[derive(Debug, Clone, Copy)]
pub struct Config {
    /// Small sizes (1024² in) and one run each: a smoke run.
    pub quick: bool,
    /// Timed runs per figure.
    pub runs: usize,
    /// Include the f64 CPU reference (slow at full size).
    pub cpu: bool,
    /// Run the polar jobs ([`polar::run`]) instead.
    pub polar: bool,
}

/// Runs every job; `progress` gets one line per figure.
pub fn run(cfg: Config, mut progress: impl FnMut(&str)) -> Result<(Vec<Row>, Vec<String>), BenchError> {
    let bw = copy_bandwidth();
    let mut notes = vec![format!("copy bandwidth (STREAM-like, all cores): {:.1} GB/s", bw / 1e9)];
    let ctx = GpuContext::new()?;
    notes.push(format!("adapter: {}", ctx.describe()));
    let gpu = GpuResampler::new(&ctx);
    let n = if cfg.quick { 1024 } else { 4096 };
    let src = input(n);
    let src8 = to_u8(&src);
    let mut rows = Vec::new();
    let lanczos3 = Filter::WindowedSinc { window: Window::Lanczos, lobes: 3 };
    for dst in [n / 2, n * 2] {
        for (fname, filter) in [("mitchell", Filter::MITCHELL), ("lanczos3", lanczos3)] {
            for format in [Format::Rgba32f, Format::Rgba8] {
                let job = format!("{n}²->{dst}² {fname} {}", format.name());
                let plan = Plan::new(&ResizeSpec::new(filter, (n, n), (dst, dst)))
                    .map_err(|e| BenchError::Job(e.to_string()))?;
                let out_px = (dst * dst) as f64;
                let bytes = ((n * n + dst * dst) as u64) * format.bytes();
                let mut push = |competitor: &str, ms: f64| {
                    progress(&format!("{job}: {competitor} {ms:.1} ms"));
                    rows.push(Row {
                        job: job.clone(),
                        competitor: competitor.to_string(),
                        ms,
                        mpix_per_s: out_px / 1e6 / (ms / 1e3),
                        ratio: None,
                        bytes,
                        bandwidth_fraction: bytes as f64 / (ms / 1e3) / bw,
                    });
                };
                // Cold start: a fresh resampler, its pipelines and first dispatch.
                let t = Instant::now();
                let cold = GpuResampler::new(&ctx);
                match format {
                    Format::Rgba32f => drop(cold.run(&plan, &src)?),
                    Format::Rgba8 => host_u8(&cold, &plan, &src8, &mut Vec::new())?,
                }
                push("nyquist-gpu cold start", t.elapsed().as_secs_f64() * 1e3);
                // Host to host into a kept output, as fast_image_resize
                // writes into one; the two take turns run by run, so that
                // the machine's drift (large on a shared VM) hits both alike.
                let (mut out, mut out8) = (Image { width: 0, height: 0, pixels: Vec::new() }, Vec::new());
                let mut host = || match format {
                    Format::Rgba32f => Ok(gpu.run_into(&plan, &src, &mut out)?),
                    Format::Rgba8 => host_u8(&gpu, &plan, &src8, &mut out8),
                };
                #[cfg(feature = "peer")]
                let [host_ms, peer_ms] = {
                    let mut peer = peer::prepare(&src, &src8, format, fname, dst)?;
                    interleaved(cfg.runs, [&mut host, &mut peer])?
                };
                #[cfg(not(feature = "peer"))]
                let [host_ms] = interleaved(cfg.runs, [&mut host])?;
                push("nyquist-gpu host-to-host", host_ms);
                push("nyquist-gpu device-resident", device_resident(&ctx, &gpu, &plan, &src, &src8, format, cfg.runs)?);
                if cfg.cpu {
                    let src64 = src.convert::<f64>();
                    let ms = time(1, || Ok(nyquist::cpu::resample(&plan, &src64)))?;
                    push("nyquist-cpu-f64", ms);
                }
                #[cfg(feature = "peer")]
                push("fast_image_resize", peer_ms);
            }
        }
    }
    // Ratios against the peer, per job.
    let peers: Vec<(String, f64)> =
        rows.iter().filter(|r| r.competitor == "fast_image_resize").map(|r| (r.job.clone(), r.mpix_per_s)).collect();
    for r in &mut rows {
        if let Some((_, p)) = peers.iter().find(|(j, _)| *j == r.job) {
            if r.competitor.starts_with("nyquist") && !r.competitor.ends_with("cold start") {
                r.ratio = Some(r.mpix_per_s / p);
            }
        }
    }
    notes.extend(breakdown(&ctx, &gpu, &src, &src8)?);
    Ok((rows, notes))
}

/// The u8 job as an API user with an RGBA8 image in memory runs it: what
/// `resize_stored` does for RGBA8 in and out with `--light srgb` (no
/// decode; premultiplied on the device), into a kept output.
fn host_u8(gpu: &GpuResampler, plan: &Plan, img: &image::RgbaImage, out: &mut Vec<u8>) -> Result<(), BenchError> {
    let conv = Rgba8Conv { decode: false, premultiply: true };
    gpu.run_rgba8_into(plan, img.as_raw(), conv, out)
        .ok_or_else(|| BenchError::Job("the RGBA8 job does not take the image path".into()))??;
    Ok(())
}

/// The kernel alone on the image path, as an engine holding the source as
/// a storage texture sees it: the passes, the intermediate copy and the
/// output buffer, timed with timestamp queries (no upload, no readback).
#[allow(clippy::too_many_arguments)]
pub(crate) fn device_resident(
    ctx: &GpuContext,
    gpu: &GpuResampler,
    plan: &Plan,
    src: &Image<f32>,
    src8: &image::RgbaImage,
    format: Format,
    runs: usize,
) -> Result<f64, BenchError> {
    let job = resident_prepared(gpu, plan, src, src8, format)?;
    let submit = || -> Result<(), GpuError> {
        let mut e = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bench") });
        job.encode(&mut e);
        ctx.queue.submit([e.finish()]);
        ctx.wait()
    };
    Ok(crate::timing::gpu_median(ctx, runs, submit)?.1)
}

/// The bench job bound to a device-resident source texture, on the image
/// path.
fn resident_job(
    gpu: &GpuResampler,
    plan: &Plan,
    src: &Image<f32>,
    src8: &image::RgbaImage,
    format: Format,
) -> Result<ImageJob, BenchError> {
    match resident_prepared(gpu, plan, src, src8, format)? {
        PreparedJob::Image(job, _) => Ok(job),
        _ => Err(BenchError::Job("a texture source took another path than the image path".into())),
    }
}

/// The bench job bound to a device-resident source texture (a polar plan
/// converts it for its own passes).
fn resident_prepared(
    gpu: &GpuResampler,
    plan: &Plan,
    src: &Image<f32>,
    src8: &image::RgbaImage,
    format: Format,
) -> Result<PreparedJob, BenchError> {
    let size = (src.width, src.height);
    let (tex, rgba8, conv) = match format {
        Format::Rgba32f => (
            gpu.source_texture(size, wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(&src.pixels)),
            false,
            Rgba8Conv::default(),
        ),
        Format::Rgba8 => (
            gpu.source_texture(size, wgpu::TextureFormat::Rgba8Unorm, src8.as_raw()),
            true,
            Rgba8Conv { decode: false, premultiply: true },
        ),
    };
    // The bench made the data and knows it finite: the promise of
    // NONFINITE 2, as the host path gives after its scan.
    let source = DeviceSource::Texture { src: &tex, rgba8_out: rgba8, conv, guard: TapGuard::Unneeded };
    Ok(gpu.prepare(plan, source)?)
}

/// Where the time goes: each step of the device-resident 4096² → 2048²
/// mitchell jobs (both formats), each in a submission of its own between
/// timestamp markers; as the jobs run (fused) and as the two passes the
/// fused kernel replaces.
fn breakdown(
    ctx: &GpuContext,
    gpu: &GpuResampler,
    src: &Image<f32>,
    src8: &image::RgbaImage,
) -> Result<Vec<String>, BenchError> {
    if !ctx.device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
        return Ok(vec!["per-pass breakdown: no timestamp queries on this adapter".into()]);
    }
    let n = src.width;
    let dst = n / 2;
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (n, n), (dst, dst)))
        .map_err(|e| BenchError::Job(e.to_string()))?;
    let mut notes = Vec::new();
    // The fused kernel the jobs run, then the two passes it replaces.
    let two_pass = GpuResampler::with_tuning(ctx, Tuning { fuse: false, ..Tuning::for_adapter(&ctx.info) });
    for (format, fuse) in [Format::Rgba32f, Format::Rgba8].into_iter().flat_map(|f| [(f, true), (f, false)]) {
        let r = if fuse { gpu } else { &two_pass };
        let job = resident_job(r, &plan, src, src8, format)?;
        let names = job.step_names();
        // Each step in a submission of its own, bracketed by timestamp
        // markers (on lavapipe, timestamps inside one submission do not
        // split the time between its passes reliably; brackets across
        // submissions agree with the wall clock).
        let mut per: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for _ in 0..4 {
            for (i, p) in per.iter_mut().enumerate() {
                let ((), ms) = ctx.gpu_time(|| {
                    let mut e =
                        ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("breakdown") });
                    job.encode_step(i, &mut e);
                    ctx.queue.submit([e.finish()]);
                    ctx.wait()
                })?;
                p.push(ms.unwrap_or(f64::NAN));
            }
        }
        // Steps of one pass (its row bands) add up; the first pass writes
        // the intermediate (n rows of dst pixels), the last the output.
        let mut totals: Vec<(&str, f64, usize)> = Vec::new();
        for (t, name) in per.iter().zip(&names) {
            let ms = crate::timing::median(&t[1..]);
            match totals.iter_mut().find(|(n, ..)| n == name) {
                Some((_, total, bands)) => {
                    *total += ms;
                    *bands += 1;
                }
                None => totals.push((name, ms, 1)),
            }
        }
        let mut seen_pass = false;
        let parts: Vec<String> = totals
            .into_iter()
            .map(|(name, ms, bands)| {
                if name == "copy" {
                    return format!("copy of the intermediate {ms:.1} ms");
                }
                let outputs = if seen_pass || name.starts_with("pass_hv") { dst * dst } else { dst * n };
                seen_pass = true;
                format!("{name} {ms:.1} ms in {bands} band(s) ({:.1} ns per output pixel)", ms * 1e6 / outputs as f64)
            })
            .collect();
        notes.push(format!(
            "per-pass breakdown, {n}²->{dst}² mitchell {}, device-resident, {}: {}",
            format.name(),
            if fuse { "as run" } else { "as two passes" },
            parts.join(", ")
        ));
    }
    Ok(notes)
}

#[cfg(feature = "peer")]
mod peer {
    //! fast_image_resize on the same data: multi-threaded (rayon), with the
    //! CPU extensions it detects (AVX2 where present).

    use fast_image_resize as fr;

    use super::{BenchError, Format};
    use nyquist::image::Image;

    /// The peer's job, set up (images and resizer made once); each call
    /// of the closure is one resize.
    pub fn prepare(
        src: &Image<f32>,
        src8: &image::RgbaImage,
        format: Format,
        filter: &str,
        dst: usize,
    ) -> Result<impl FnMut() -> Result<(), BenchError>, BenchError> {
        let err = |e: String| BenchError::Job(format!("fast_image_resize: {e}"));
        let n = src.width as u32;
        let alg = fr::ResizeAlg::Convolution(if filter == "mitchell" {
            fr::FilterType::Mitchell
        } else {
            fr::FilterType::Lanczos3
        });
        let (src_img, pt, use_alpha) = match format {
            Format::Rgba32f => {
                let bytes: Vec<u8> = bytemuck::cast_slice(&src.pixels).to_vec();
                (
                    fr::images::Image::from_vec_u8(n, n, bytes, fr::PixelType::F32x4)
                        .map_err(|e| err(e.to_string()))?,
                    fr::PixelType::F32x4,
                    false,
                )
            }
            Format::Rgba8 => (
                fr::images::Image::from_vec_u8(n, n, src8.as_raw().clone(), fr::PixelType::U8x4)
                    .map_err(|e| err(e.to_string()))?,
                fr::PixelType::U8x4,
                true,
            ),
        };
        let mut out = fr::images::Image::new(dst as u32, dst as u32, pt);
        let mut resizer = fr::Resizer::new();
        let opts = fr::ResizeOptions::new().resize_alg(alg).use_alpha(use_alpha);
        Ok(move || resizer.resize(&src_img, &mut out, &opts).map_err(|e| err(e.to_string())))
    }
}

/// The CSV of a run.
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from("job,competitor,mpix_per_s,ms,ratio_vs_fast_image_resize,bytes,bandwidth_fraction\n");
    for r in rows {
        s.push_str(&format!(
            "{},{},{:.2},{:.2},{},{},{:.3}\n",
            r.job,
            r.competitor,
            r.mpix_per_s,
            r.ms,
            r.ratio.map_or(String::new(), |x| format!("{x:.3}")),
            r.bytes,
            r.bandwidth_fraction
        ));
    }
    s
}
