//! The Rust API's host-to-host time on the job the Python benchmark runs
//! (`python/bench.py`): a 4096² RGBA8 image in memory, `Resizer::resize` to
//! 2048 wide with the defaults (Mitchell, linear light). It prints one line
//! per run so that the Python side can take the same median.
//!
//! `cargo bench --profile dev --bench api` (`RUNS=N`, default 7).

use std::time::Instant;

use nyquist::{ResizeOptions, Resizer};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::var("RUNS").map_or(Ok(7), |s| s.parse())?;
    let n = 4096u32;
    // The pattern python/bench.py makes with numpy.
    let img = image::RgbaImage::from_fn(n, n, |x, y| {
        image::Rgba([((x * 7 + y * 13) % 256) as u8, ((x ^ y) % 256) as u8, ((x * y) % 256) as u8, 255])
    });
    let img = image::DynamicImage::ImageRgba8(img);
    let resizer = Resizer::new();
    let options = ResizeOptions::width(2048);
    resizer.resize(&img, &options)?; // pipelines and tables built
    let mut ms = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        std::hint::black_box(resizer.resize(&img, &options)?);
        ms.push(t.elapsed().as_secs_f64() * 1e3);
    }
    for m in &ms {
        println!("run_ms {m:.2}");
    }
    ms.sort_by(f64::total_cmp);
    println!("rust api 4096x4096 rgba8 -> 2048 wide on {}: median {:.1} ms", resizer.describe(), ms[ms.len() / 2]);
    Ok(())
}
