//! Host to host with the source written straight into a texture the host
//! maps (`ImagePasses::set_host_write`, the default on CPU adapters under
//! Vulkan) against the staging buffer and the driver's copy into the
//! texture, on the job (4096² → 2048² mitchell), RGBA32F and
//! RGBA8: the four take turns run by run, so that a drifting machine hits
//! them alike, and the outputs of each pair must agree to the bit. Not
//! part of the library: a record of how the README's figures for host
//! writes were measured.
//!
//! `cargo run --release --example host_write` (`RUNS=N` timed runs after
//! one warm-up, default 8).

use std::time::Instant;

use nyquist::filter::Filter;
use nyquist::gpu::image_pass::Rgba8Conv;
use nyquist::gpu::{GpuContext, GpuResampler};
use nyquist::image::Image;
use nyquist::plan::{Plan, ResizeSpec};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::new()?;
    let n = 4096;
    let src = nyquist::bench::input(n);
    let raw: Vec<u8> = (0..n * n * 4).map(|i| (i * 31 % 251) as u8).collect();
    let runs: usize = std::env::var("RUNS").map_or(Ok(8), |s| s.parse())?;
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (n, n), (n / 2, n / 2)))?;
    let conv = Rgba8Conv { decode: false, premultiply: true };
    // One resampler per route and format: each keeps the last job's
    // resources, which a job of the other format would replace.
    let routes: Vec<GpuResampler> = (0..4).map(|_| GpuResampler::new(&ctx)).collect();
    for (i, r) in routes.iter().enumerate() {
        r.image_passes().set_host_write(i % 2 == 0);
    }
    let mut f32_out = [Image::new(0, 0), Image::new(0, 0)];
    let mut u8_out = [Vec::new(), Vec::new()];
    let mut ms = vec![Vec::new(); 4];
    let mut steps = vec![Vec::new(); 4];
    for i in 0..=runs {
        for (k, r) in routes.iter().enumerate() {
            let t = Instant::now();
            if k < 2 {
                r.run_into(&plan, &src, &mut f32_out[k])?;
            } else {
                r.run_rgba8_into(&plan, &raw, conv, &mut u8_out[k - 2])
                    .ok_or("an RGBA8 job the image path takes")??;
            }
            if i > 0 {
                ms[k].push(t.elapsed().as_secs_f64() * 1e3);
            }
            steps[k] = r.image_passes().last_steps();
        }
    }
    let same_f32 = f32_out[0]
        .pixels
        .iter()
        .flatten()
        .zip(f32_out[1].pixels.iter().flatten())
        .all(|(a, b)| a.to_bits() == b.to_bits());
    println!("{} on {}; same bits: f32 {same_f32}, rgba8 {}", plan.spec.filter, ctx.describe(), u8_out[0] == u8_out[1]);
    let names = ["rgba32f host-written", "rgba32f staged", "rgba8 host-written", "rgba8 staged"];
    for ((name, v), s) in names.iter().zip(&mut ms).zip(&steps) {
        v.sort_by(f64::total_cmp);
        println!("{name:22} min {:7.1} ms  median {:7.1} ms  steps {s:?}", v[0], v[v.len() / 2]);
    }
    Ok(())
}
