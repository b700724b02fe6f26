//! The fused kernel (`pass_hv`) against the two passes it replaces, and
//! against itself walking each block's whole span (reach off), without
//! its barrier per step (row sync off: host to host on a CPU adapter, that
//! also reads the upload buffer in place instead of a texture copy) and
//! with its interior blocks' weights from the table instead of constants
//! (interior off), on the job (4096² → 2048² mitchell RGBA32F, or
//! `lanczos` and another output size): device-resident (source texture to
//! output buffer) and host to host, the ten taking turns run by run so
//! that a drifting machine hits them alike. Not part of the library: a record of how the
//! README's fused-against-two-pass figures were measured.
//!
//! `cargo run --release --example fused_vs_two_pass [mitchell|lanczos] [dst]`
//! (`RUNS=N` timed runs after one warm-up, default 8).

use std::time::Instant;

use nyquist::filter::Filter;
use nyquist::gpu::image_pass::{ImageJob, Rgba8Conv};
use nyquist::gpu::{GpuContext, GpuResampler};
use nyquist::image::Image;
use nyquist::plan::{Plan, ResizeSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let n = 4096;
    let src = nyquist::bench::input(n);
    let mut args = std::env::args().skip(1);
    let filter = if args.next().as_deref() == Some("lanczos") { Filter::LANCZOS3 } else { Filter::MITCHELL };
    let dst = args.next().map_or(Ok(n / 2), |s| s.parse())?;
    let runs: usize = std::env::var("RUNS").map_or(Ok(8), |s| s.parse())?;
    let plan = Plan::new(&ResizeSpec::new(filter, (n, n), (dst, dst)))?;
    // One resampler per route: each keeps its own resources between jobs.
    let fused = GpuResampler::new(&ctx);
    let two = GpuResampler::new(&ctx);
    two.image_passes().set_fuse(false);
    let full = GpuResampler::new(&ctx);
    full.image_passes().set_reach(false);
    let nosync = GpuResampler::new(&ctx);
    nosync.image_passes().set_row_sync(false);
    let table = GpuResampler::new(&ctx);
    table.image_passes().set_interior(false);
    let tex = fused.image_passes().source_texture(
        (n, n),
        wgpu::TextureFormat::Rgba32Float,
        bytemuck::cast_slice(&src.pixels),
    );
    let job = |r: &GpuResampler| r.image_passes().prepare(&plan, &tex, false, Rgba8Conv::default(), 2, &r.limits);
    let (jf, jt, jw, jn, ji) = (job(&fused)?, job(&two)?, job(&full)?, job(&nosync)?, job(&table)?);
    println!(
        "{} on {}: fused {:?}, two passes {:?}",
        plan.spec.filter,
        ctx.describe(),
        jf.step_names(),
        jt.step_names()
    );
    let time = |f: &mut dyn FnMut() -> Result<(), Box<dyn std::error::Error>>| {
        let t = Instant::now();
        f().map(|()| t.elapsed().as_secs_f64() * 1e3)
    };
    let resident = |j: &ImageJob| {
        let mut e = ctx.device.create_command_encoder(&Default::default());
        j.encode(&mut e);
        ctx.queue.submit([e.finish()]);
        ctx.wait().map_err(Into::into)
    };
    let (mut out_f, mut out_t, mut out_w, mut out_n, mut out_i) =
        (Image::new(0, 0), Image::new(0, 0), Image::new(0, 0), Image::new(0, 0), Image::new(0, 0));
    let mut ms = vec![Vec::new(); 10];
    for i in 0..=runs {
        let t = [
            time(&mut || resident(&jf))?,
            time(&mut || resident(&jt))?,
            time(&mut || fused.run_into(&plan, &src, &mut out_f).map_err(Into::into))?,
            time(&mut || two.run_into(&plan, &src, &mut out_t).map_err(Into::into))?,
            time(&mut || resident(&jw))?,
            time(&mut || full.run_into(&plan, &src, &mut out_w).map_err(Into::into))?,
            time(&mut || resident(&jn))?,
            time(&mut || nosync.run_into(&plan, &src, &mut out_n).map_err(Into::into))?,
            time(&mut || resident(&ji))?,
            time(&mut || table.run_into(&plan, &src, &mut out_i).map_err(Into::into))?,
        ];
        if i > 0 {
            ms.iter_mut().zip(t).for_each(|(v, t)| v.push(t));
        }
    }
    println!(
        "{} host-to-host steps: {:?}; row sync off: {:?}",
        dst,
        fused.image_passes().last_steps(),
        nosync.image_passes().last_steps()
    );
    let names = [
        "device-resident fused",
        "device-resident two passes",
        "host-to-host fused",
        "host-to-host two passes",
        "device-resident fused, reach off",
        "host-to-host fused, reach off",
        "device-resident fused, row sync off",
        "host-to-host fused, row sync off",
        "device-resident fused, interior off",
        "host-to-host fused, interior off",
    ];
    for (name, v) in names.iter().zip(&mut ms) {
        v.sort_by(f64::total_cmp);
        println!("{name:36} min {:7.1} ms  median {:7.1} ms", v[0], v[v.len() / 2]);
    }
    Ok(())
}
