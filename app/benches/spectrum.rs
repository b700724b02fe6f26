//! What the explorer's spectrum panel costs per update on the host: the
//! 2-D DFT (rustfft) at the viewer's sizes, a zone plate's continuous
//! slice, and the filter responses the overlays need. The figures, and why
//! no WGSL FFT, are in docs/performance.md.
//!
//! `cargo bench --profile dev --bench spectrum` (`RUNS=N`, default 5).

use std::time::Instant;

use nyquist::filter::Filter;
use nyquist::zoneplate::ZonePlate;
use nyquist_cli::analysis::frequency_responses;
use nyquist_cli::spectrum::{spectrum_2d, zone_plate_slice, Window};

fn best_ms(runs: usize, mut f: impl FnMut()) -> f64 {
    (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = std::env::var("RUNS").map_or(Ok(5), |s| s.parse())?;
    for n in [256, 512, 1024, 2048] {
        let zp = ZonePlate::new(n, n)?;
        let values: Vec<f32> = (0..n * n).map(|i| zp.z((i % n) as f64 + 0.5, (i / n) as f64 + 0.5) as f32).collect();
        let ms = best_ms(runs, || {
            std::hint::black_box(spectrum_2d(&values, n, n, Window::Tukey));
        });
        println!("spectrum_2d {n}x{n}: {ms:.1} ms");
    }
    let zp = ZonePlate::new(512, 512)?;
    let ms = best_ms(runs, || {
        std::hint::black_box(zone_plate_slice(&zp, &Filter::Gaussian { sigma: 0.5 }, 3.5));
    });
    println!("zone_plate_slice 512, gaussian pixels, reach 3.5: {ms:.1} ms");
    let freqs: Vec<f64> = (0..616).map(|i| i as f64 * 0.005).collect();
    let ms = best_ms(runs, || {
        std::hint::black_box(frequency_responses(&Filter::MITCHELL, &freqs));
    });
    println!("frequency_responses, mitchell, 616 frequencies: {ms:.1} ms");
    Ok(())
}
