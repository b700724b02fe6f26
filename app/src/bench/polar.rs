//! `nyquist bench --polar`: polar Lanczos (ewa-lanczos, radius 3.24)
//! against separable Lanczos 3 on the same job, and against ImageMagick's
//! `-distort Resize` (its EWA), in the same run.

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use super::{input, interleaved, to_u8, BenchError, Config, Format, Row};
use nyquist::filter::{Filter, FilterParams};
use nyquist::gpu::{DeviceSource, GpuContext, GpuResampler};
use nyquist::image::Image;
use nyquist::image_io::{Channels, Depth, Layout, Light};
use nyquist::kernel::Kernel;
use nyquist::plan::{Plan, ResizeSpec};
use nyquist::resize::{resize_stored, Engine};

/// The polar jobs: 4096² → 2048² and 1024² → 4096² (a quarter of each side
/// with `--quick`), RGBA32F and RGBA8 (stored sRGB values).
pub fn run(cfg: Config, mut progress: impl FnMut(&str)) -> Result<(Vec<Row>, Vec<String>), BenchError> {
    let ctx = GpuContext::new()?;
    let mut notes = vec![
        format!("adapter: {}", ctx.describe()),
        "device-resident: polar from an RGBA f32 buffer in bands of rows (RGBA8: from the stored bytes' \
         texture, converted to working values and back by identity image-path jobs), separable from its \
         source texture"
            .into(),
    ];
    let gpu = GpuResampler::new(&ctx);
    let n = if cfg.quick { 1024 } else { 4096 };
    let ewa = Kernel::resolve(Some("ewa-lanczos"), &FilterParams::default(), "mitchell")
        .map_err(|e| BenchError::Job(e.to_string()))?;
    let lanczos3 = Kernel::from(Filter::LANCZOS3);
    let mut rows = Vec::new();
    let tmp = std::env::temp_dir().join(format!("nyquist-bench-polar-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| BenchError::Job(format!("{}: {e}", tmp.display())))?;
    for (side, dst) in [(n, n / 2), (n / 4, n)] {
        let src = input(side);
        let src8 = to_u8(&src);
        for format in [Format::Rgba32f, Format::Rgba8] {
            let job = format!("{side}²->{dst}² {}", format.name());
            let plan = |k: Kernel| {
                Plan::new(&ResizeSpec::new(k, (side, side), (dst, dst))).map_err(|e| BenchError::Job(e.to_string()))
            };
            let (polar, separable) = (plan(ewa)?, plan(lanczos3)?);
            let host = |p: &Plan| -> Result<(), BenchError> {
                match format {
                    Format::Rgba32f => drop(gpu.run(p, &src)?),
                    Format::Rgba8 => drop(host_u8(&gpu, p, &src8)?),
                }
                Ok(())
            };
            // The two take turns run by run, so that drift hits both alike.
            let (mut a, mut b) = (|| host(&polar), || host(&separable));
            let [polar_ms, sep_ms] = interleaved(cfg.runs, [&mut a, &mut b])?;
            let mut rows_here =
                vec![("nyquist-gpu ewa-lanczos host-to-host", polar_ms), ("nyquist-gpu lanczos3 host-to-host", sep_ms)];
            notes.push(format!("{job}: polar / separable time {:.2}", polar_ms / sep_ms));
            {
                // Device-resident: polar from an RGBA f32 buffer (RGBA8: from
                // the stored bytes' texture, converted on the device both
                // ways), separable from its source texture (the image
                // path), timestamps.
                let resident = match format {
                    Format::Rgba32f => polar_resident(&ctx, &gpu, &polar, &src, cfg.runs),
                    Format::Rgba8 => super::device_resident(&ctx, &gpu, &polar, &src, &src8, format, cfg.runs),
                };
                match resident {
                    Ok(p) => {
                        let s = super::device_resident(&ctx, &gpu, &separable, &src, &src8, format, cfg.runs)?;
                        rows_here.push(("nyquist-gpu ewa-lanczos device-resident", p));
                        rows_here.push(("nyquist-gpu lanczos3 device-resident", s));
                        notes.push(format!("{job}: polar / separable time, device-resident {:.2}", p / s));
                    }
                    Err(BenchError::Gpu(nyquist::gpu::GpuError::TooLarge(why))) => {
                        notes.push(format!("{job}: no device-resident polar row: {why}"));
                    }
                    Err(e) => return Err(e),
                }
            }
            if format == Format::Rgba8 {
                let im = magick_distort(&tmp, &src8, dst, cfg.runs)?;
                rows_here.push(("imagemagick -distort Resize Lanczos", im));
                notes.push(format!("{job}: ImageMagick / nyquist polar time {:.2}", im / polar_ms));
            }
            for (competitor, ms) in rows_here {
                progress(&format!("{job}: {competitor} {ms:.1} ms"));
                let out_px = (dst * dst) as f64;
                let bytes = ((side * side + dst * dst) as u64) * format.bytes();
                rows.push(Row {
                    job: job.clone(),
                    competitor: competitor.into(),
                    ms,
                    mpix_per_s: out_px / 1e6 / (ms / 1e3),
                    ratio: None,
                    bytes,
                    bandwidth_fraction: 0.0,
                });
            }
        }
    }
    let _ = std::fs::remove_dir_all(&tmp);
    notes.push(
        "ImageMagick reads and writes raw RGBA8 (convert rgba:…), 16-bit quantum, all cores; nyquist's RGBA8 jobs \
         filter stored values, through working f32, as `nyquist resize --light srgb` does"
            .into(),
    );
    Ok((rows, notes))
}

/// The polar job bound to an RGBA f32 source buffer on the device: the
/// median of `runs` submissions by timestamps, in ms.
fn polar_resident(
    ctx: &GpuContext,
    gpu: &GpuResampler,
    plan: &Plan,
    src: &Image<f32>,
    runs: usize,
) -> Result<f64, BenchError> {
    use wgpu::util::DeviceExt;
    let (bytes, most) = ((src.pixels.len() * 16) as u64, ctx.device.limits().max_buffer_size);
    if bytes > most {
        let why = format!("the source needs a buffer of {bytes} bytes, past the device's {most}");
        return Err(BenchError::Gpu(nyquist::gpu::GpuError::TooLarge(why)));
    }
    let sb = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("bench polar src"),
        contents: bytemuck::cast_slice(&src.pixels),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let (w, h) = plan.spec.dst;
    let db = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bench polar dst"),
        size: (w * h * 16) as u64,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let job = gpu.prepare(plan, DeviceSource::Buffer { channels: 4, src: &sb, dst: &db })?;
    let submit = || -> Result<(), nyquist::gpu::GpuError> {
        let mut e = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("bench polar") });
        job.encode(&mut e);
        ctx.queue.submit([e.finish()]);
        ctx.wait()
    };
    Ok(crate::timing::gpu_median(ctx, runs, submit)?.1)
}

/// The RGBA8 job as a user with stored sRGB bytes runs it.
fn host_u8(gpu: &GpuResampler, plan: &Plan, img: &image::RgbaImage) -> Result<image::DynamicImage, BenchError> {
    let img = image::DynamicImage::ImageRgba8(img.clone());
    let layout = Layout { channels: Channels::Rgba, depth: Depth::U8 };
    resize_stored(&img, plan, Light::Stored, layout, Engine::Gpu(gpu)).map_err(|e| BenchError::Job(e.to_string()))
}

/// ImageMagick's EWA Lanczos on raw RGBA8: the median of `runs` runs in ms,
/// after one warm-up.
fn magick_distort(dir: &Path, src8: &image::RgbaImage, dst: usize, runs: usize) -> Result<f64, BenchError> {
    let input = dir.join("in.rgba");
    std::fs::write(&input, src8.as_raw()).map_err(|e| BenchError::Job(format!("{}: {e}", input.display())))?;
    let size = format!("{}x{}", src8.width(), src8.height());
    let out = format!("rgba:{}", dir.join("out.rgba").display());
    let args = [
        "-size",
        size.as_str(),
        "-depth",
        "8",
        &format!("rgba:{}", input.display()),
        "-filter",
        "Lanczos",
        "-distort",
        "Resize",
        &format!("{dst}x{dst}!"),
        out.as_str(),
    ];
    let once = || -> Result<f64, BenchError> {
        let t = Instant::now();
        let o = Command::new("convert")
            .args(args)
            .output()
            .map_err(|e| BenchError::Job(format!("ImageMagick's convert (make deps installs it): {e}")))?;
        if !o.status.success() {
            return Err(BenchError::Job(format!("convert failed: {}", String::from_utf8_lossy(&o.stderr))));
        }
        Ok(t.elapsed().as_secs_f64() * 1e3)
    };
    once()?;
    let mut t: Vec<f64> = (0..runs.max(1)).map(|_| once()).collect::<Result<_, _>>()?;
    t.sort_by(f64::total_cmp);
    Ok(t[t.len() / 2])
}
