//! Each route of the image path against the simpler code it replaces, on
//! the bench's job (4096² → 2048² mitchell, or `lanczos` and another output
//! size), RGBA32F and RGBA8, host to host (and f32 device-resident), the
//! variants taking turns run by run so that a drifting machine hits them
//! alike. A route stays only where it shows its worth here: the figures
//! are in docs/performance.md.
//!
//! `cargo bench --profile dev --bench routes [mitchell|lanczos] [dst]`
//! (`RUNS=N` timed runs after two warm-ups, default 8).

use std::time::Instant;

use nyquist::filter::Filter;
use nyquist::gpu::image_pass::Rgba8Conv;
use nyquist::gpu::{DeviceSource, GpuContext, GpuResampler, RowSync, Tuning};
use nyquist::image::Image;
use nyquist::plan::{Plan, ResizeSpec, TapGuard};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn main() -> Result<()> {
    let ctx = GpuContext::new()?;
    let n = 4096;
    let src = nyquist_cli::bench::input(n);
    let src8: Vec<u8> = src.pixels.iter().flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)).collect();
    let mut args = std::env::args().skip(1).filter(|a| !a.starts_with("--"));
    let filter = if args.next().as_deref() == Some("lanczos") { Filter::LANCZOS3 } else { Filter::MITCHELL };
    let dst = args.next().map_or(Ok(n / 2), |s| s.parse())?;
    let runs: usize = std::env::var("RUNS").map_or(Ok(8), |s| s.parse())?;
    let plan = Plan::new(&ResizeSpec::new(filter, (n, n), (dst, dst)))?;
    let d = Tuning::for_adapter(&ctx.info);
    // One resampler per route: each keeps its own resources between jobs.
    let routes: Vec<(&str, GpuResampler, GpuResampler)> = [
        ("defaults", d),
        ("fuse off (two passes)", Tuning { fuse: false, ..d }),
        ("reach off", Tuning { reach: false, ..d }),
        ("row sync never", Tuning { row_sync: RowSync::Never, ..d }),
        ("row sync always", Tuning { row_sync: RowSync::Always, ..d }),
        ("host write off", Tuning { host_write: false, ..d }),
        ("reference off (plain f32 sums)", Tuning { reference: false, ..d }),
    ]
    .into_iter()
    // A resampler per format: each keeps the last job's resources, which a
    // job of the other format would replace.
    .map(|(name, t)| (name, GpuResampler::with_tuning(&ctx, t), GpuResampler::with_tuning(&ctx, t)))
    .collect();
    println!("{} {n}² -> {dst}² on {}", plan.spec.filter, ctx.describe());
    let tex = routes[0].1.source_texture((n, n), wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(&src.pixels));
    let conv = Rgba8Conv { decode: false, premultiply: true };
    let mut outs: Vec<(Image<f32>, Vec<u8>)> = routes.iter().map(|_| (Image::new(0, 0), Vec::new())).collect();
    let mut ms = vec![[Vec::new(), Vec::new(), Vec::new()]; routes.len()];
    let time = |f: &mut dyn FnMut() -> Result<()>| -> Result<f64> {
        let t = Instant::now();
        f().map(|()| t.elapsed().as_secs_f64() * 1e3)
    };
    // Prepared once, as an engine would: each holds its output buffer, so
    // that the host-to-host runs keep theirs from run to run.
    let jobs = routes
        .iter()
        .map(|(_, r, _)| {
            let guard = TapGuard::Unneeded;
            r.prepare(&plan, DeviceSource::Texture { src: &tex, rgba8_out: false, conv: Rgba8Conv::default(), guard })
        })
        .collect::<std::result::Result<Vec<_>, _>>()?;
    for i in 0..runs + 2 {
        for (k, ((_, r, r8), job)) in routes.iter().zip(&jobs).enumerate() {
            let (out, out8) = &mut outs[k];
            let t = [
                time(&mut || {
                    let mut e = ctx.device.create_command_encoder(&Default::default());
                    job.encode(&mut e);
                    ctx.queue.submit([e.finish()]);
                    Ok(ctx.wait()?)
                })?,
                time(&mut || Ok(r.run_into(&plan, &src, out)?))?,
                time(&mut || Ok(r8.run_rgba8_into(&plan, &src8, conv, out8).ok_or("not on the image path")??))?,
            ];
            if i >= 2 {
                ms[k].iter_mut().zip(t).for_each(|(v, t)| v.push(t));
            }
        }
    }
    // Every route gives the same bits.
    for (k, (name, ..)) in routes.iter().enumerate().skip(1) {
        let same =
            outs[k].0.pixels.iter().zip(&outs[0].0.pixels).all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
        assert!(same && outs[k].1 == outs[0].1, "{name}: the outputs differ from the defaults'");
    }
    println!(
        "{:24} {:>22} {:>22} {:>22}",
        "route (ms, min / median)", "f32 device-resident", "f32 host to host", "rgba8 host to host"
    );
    for ((name, r, _), v) in routes.iter().zip(&mut ms) {
        let cells: Vec<String> = v
            .iter_mut()
            .map(|v| {
                v.sort_by(f64::total_cmp);
                format!("{:7.1} / {:7.1}", v[0], v[v.len() / 2])
            })
            .collect();
        println!("{name:24} {:>22} {:>22} {:>22}   {:?}", cells[0], cells[1], cells[2], r.image_passes().last_steps());
    }
    Ok(())
}
