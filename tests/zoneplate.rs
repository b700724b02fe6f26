//! The zone plate: the exact reference against closed form and brute
//! force, the GPU against its CPU twin on the same samples, convergence with
//! spp, adaptive sampling, and bad input.

mod common;

use nyquist::cpu::zoneplate::{render, RenderSpec, Spp};
use nyquist::filter::{Filter, FilterParams};
use nyquist::gpu::GpuZonePlate;
use nyquist::zoneplate::exact::{exact_plane, integrals_1d, kernel_integral, Method};
use nyquist::zoneplate::pattern::Pattern;
use nyquist::zoneplate::{Plane, ZonePlate};

fn gpu_zp() -> &'static GpuZonePlate {
    static G: std::sync::OnceLock<GpuZonePlate> = std::sync::OnceLock::new();
    G.get_or_init(|| GpuZonePlate::new(common::gpu().context()))
}

fn filters() -> Vec<Filter> {
    let n = |s: &str| Filter::from_name(s, &FilterParams::default()).unwrap();
    vec![Filter::Box, Filter::Gaussian { sigma: 0.5 }, Filter::MITCHELL, Filter::LANCZOS3, Filter::Triangle, n("kaiser"), n("hann"), n("blackman"), n("welch"), n("hamming"), Filter::Sinc { lobes: 2 }, Filter::CATMULL_ROM]
}

#[test]
fn gpu_matches_cpu_twin_on_the_centred_plate() {
    let zp = ZonePlate::new(48, 40).unwrap();
    for filter in filters() {
        for pattern in [Pattern::Grid, Pattern::Jitter, Pattern::Sobol] {
            let spec = RenderSpec { plate: zp, filter, pattern, seed: 5, spp: Spp::Uniform(4) };
            let (c, cs) = render(&spec);
            let (g, gs) = gpu_zp().render(&spec).unwrap();
            let err = c.max_abs_diff(&g);
            assert!(err <= 1e-5, "{filter} {pattern:?}: max abs error {err:e}");
            assert_eq!(cs, gs, "{filter} {pattern:?}: stats");
        }
    }
}

#[test]
fn gpu_matches_cpu_twin_far_off_centre() {
    let zp = ZonePlate::with(256, 256, 0.001, Some((20000.0, 20000.0))).unwrap();
    let spec = RenderSpec { plate: zp, filter: Filter::Box, pattern: Pattern::Jitter, seed: 1, spp: Spp::Uniform(16) };
    let (c, _) = render(&spec);
    let (g, _) = gpu_zp().render(&spec).unwrap();
    let err = c.max_abs_diff(&g);
    assert!(err <= 1e-4, "max abs error {err:e}");
}
