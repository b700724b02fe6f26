//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::OnceLock;

use nyquist::gpu::{GpuContext, GpuResampler, Tuning};
use nyquist::image::Image;

/// Whether the long runs are asked for (`NYQUIST_LONG_TESTS=1`): the full
/// sizes of the memory and stress tests. Without it, CI runs a slice of
/// each that still checks every property, in a fraction of the time.
pub fn long_tests() -> bool {
    std::env::var("NYQUIST_LONG_TESTS").is_ok_and(|v| v == "1")
}

/// `long` under [`long_tests`], else `short`.
pub fn long_or<T>(long: T, short: T) -> T {
    if long_tests() {
        long
    } else {
        short
    }
}

/// The GPU every test in this binary shares. No adapter is a failure, not a
/// skip: CI must have lavapipe.
pub fn gpu() -> &'static GpuResampler {
    static GPU: OnceLock<GpuResampler> = OnceLock::new();
    GPU.get_or_init(|| {
        let ctx = GpuContext::new()
            .unwrap_or_else(|e| panic!("GPU tests need an adapter (install mesa-vulkan-drivers for lavapipe): {e}"));
        GpuResampler::new(&ctx)
    })
}

/// A resampler on the same device that never takes the image path: every
/// job runs on storage buffers (direct or tiled), so both paths stay tested.
pub fn buffer_gpu() -> &'static GpuResampler {
    static GPU: OnceLock<GpuResampler> = OnceLock::new();
    GPU.get_or_init(|| {
        let ctx = gpu().context();
        GpuResampler::with_tuning(ctx, Tuning { image_path: false, ..Tuning::for_adapter(&ctx.info) })
    })
}

/// Both GPU paths, named.
pub fn gpu_paths() -> [(&'static str, &'static GpuResampler); 2] {
    [("image path", gpu()), ("buffer path", buffer_gpu())]
}

/// A small deterministic generator (xorshift64*), so tests need no crate.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    pub fn f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random RGBA values in [0, 1], exactly representable in f32.
pub fn random_image(w: usize, h: usize, seed: u64) -> Image<f64> {
    let mut rng = Rng::new(seed);
    Image::from_fn(w, h, |_, _| [0; 4].map(|_| f64::from(rng.f64() as f32)))
}

/// The f32 bound of a plan: n·2⁻²⁴·Σ|wᵢxᵢ| per pass with |x| ≤ 1, i.e. the
/// product of the two axes' largest row L1 norms times their tap counts,
/// with a factor 4 for the weights' own rounding and the intermediate.
pub fn f32_bound(plan: &nyquist::plan::Plan) -> f64 {
    let n = (plan.h.max_taps() + plan.v.max_taps()) as f64;
    4.0 * n * 2f64.powi(-24) * plan.h.largest_l1() * plan.v.largest_l1()
}

/// Largest absolute difference over all channels; infinite if either side
/// holds a NaN (f64::max alone would skip it and let the test pass).
pub fn max_abs_diff(a: &Image<f64>, b: &Image<f64>) -> f64 {
    assert_eq!((a.width, a.height), (b.width, b.height), "sizes differ");
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| {
            (0..4).map(move |c| if p[c].is_nan() || q[c].is_nan() { f64::INFINITY } else { (p[c] - q[c]).abs() })
        })
        .fold(0.0, f64::max)
}

/// A directory under target/ for images a failing test leaves behind.
pub fn failure_dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("failures");
    std::fs::create_dir_all(&d).expect("create failure dir");
    d
}

/// Writes the CPU, GPU and difference images of a failed comparison as
/// 16-bit PNGs (difference scaled ×1000) and returns where.
pub fn dump_failure(name: &str, cpu: &Image<f64>, gpu: &Image<f64>) -> PathBuf {
    let dir = failure_dir();
    let save = |img: &Image<f64>, suffix: &str, scale: f64| {
        let raw: Vec<u16> =
            img.pixels.iter().flat_map(|p| p.map(|v| (v * scale * 65535.0).clamp(0.0, 65535.0) as u16)).collect();
        let buf: image::ImageBuffer<image::Rgba<u16>, _> =
            image::ImageBuffer::from_raw(img.width as u32, img.height as u32, raw).expect("sized");
        let _ = buf.save(dir.join(format!("{name}-{suffix}.png")));
    };
    save(cpu, "cpu", 1.0);
    save(gpu, "gpu", 1.0);
    let diff = Image::from_fn(cpu.width, cpu.height, |x, y| {
        let (p, q) = (cpu.get(x, y), gpu.get(x, y));
        [(p[0] - q[0]).abs(), (p[1] - q[1]).abs(), (p[2] - q[2]).abs(), 1.0 / 1000.0]
    });
    save(&diff, "diff", 1000.0);
    dir
}

/// The repository's root: this package's directory, or its parent for the
/// command's package (app/), whose tests share these helpers.
pub fn repo_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if here.join("assets").is_dir() {
        here
    } else {
        here.parent().expect("app/ has a parent").to_path_buf()
    }
}

/// Path of a bundled asset.
pub fn asset(name: &str) -> PathBuf {
    repo_root().join("assets").join(name)
}

/// A memory figure of this process from /proc/self/status (`VmHWM`, the
/// peak, or `VmRSS`, now), in MiB (Linux).
#[allow(dead_code)]
pub fn status_mib(key: &str) -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix(key)?.strip_prefix(':'))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or_else(|| panic!("{key} in /proc/self/status"));
    kb / 1024.0
}
