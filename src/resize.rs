//! A whole resampling job on a stored image: stored values → working image
//! (linear light, premultiplied) → a backend → stored values again.

use image::DynamicImage;

use crate::gpu::image_pass::Rgba8Conv;
use crate::gpu::{GpuError, GpuResampler};
use crate::image::{Image, Sample};
use crate::image_io::{from_working, to_working, working_is_linear, Channels, Depth, Layout, Light};
use crate::plan::Plan;

/// Where the filtering runs.
#[derive(Debug, Clone, Copy)]
pub enum Engine<'a> {
    /// The GPU, in f32.
    Gpu(&'a GpuResampler),
    /// The f64 CPU reference.
    Cpu,
}

/// Premultiplies (skipped for an opaque image: the multiply by 1 changes
/// nothing), runs `f`, and un-premultiplies wherever the result is not
/// opaque (zero edges make an opaque input partly transparent).
pub fn with_premultiplied<T: Sample, E>(
    mut img: Image<T>,
    f: impl FnOnce(&Image<T>) -> Result<Image<T>, E>,
) -> Result<Image<T>, E> {
    let opaque = img.is_opaque();
    if !opaque {
        img.premultiply();
    }
    let mut out = f(&img)?;
    if !out.is_opaque() {
        out.unpremultiply();
    }
    Ok(out)
}

/// Resamples a working image (straight alpha) on the GPU.
pub fn resample_gpu(gpu: &GpuResampler, plan: &Plan, img: Image<f32>) -> Result<Image<f32>, GpuError> {
    with_premultiplied(img, |i| gpu.run(plan, i))
}

/// Resamples a working image (straight alpha) with the f64 reference.
pub fn resample_cpu(plan: &Plan, img: Image<f64>) -> Image<f64> {
    with_premultiplied(img, |i| Ok::<_, std::convert::Infallible>(crate::cpu::resample(plan, i)))
        .unwrap_or_else(|e| match e {})
}

/// A stored image as it is, in `out_layout` (what a resize that leaves it
/// alone writes): through the working values, as a resampled one goes.
pub fn relayout(img: &DynamicImage, light: Light, out_layout: Layout) -> DynamicImage {
    let linear = working_is_linear(Layout::of(img).depth, light);
    from_working(&to_working::<f64>(img, light), out_layout, linear)
}

/// Resamples a stored image and returns it in `out_layout`.
pub fn resize_stored(
    img: &DynamicImage,
    plan: &Plan,
    light: Light,
    out_layout: Layout,
    engine: Engine<'_>,
) -> Result<DynamicImage, GpuError> {
    let linear = working_is_linear(Layout::of(img).depth, light);
    // RGBA8 to RGBA8 converts on the device when the image path takes the
    // job: 8-bit pixels go up and come back, not f32 ones.
    if let (Engine::Gpu(gpu), DynamicImage::ImageRgba8(raw)) = (engine, img) {
        if out_layout == (Layout { channels: Channels::Rgba, depth: Depth::U8 }) {
            // Premultiplying always matches with_premultiplied: it skips the
            // step only where alpha is exactly 1, where the step is exact.
            let conv = Rgba8Conv { decode: linear, premultiply: true };
            if let Some(r) = gpu.run_rgba8(plan, raw.as_raw(), conv) {
                let (w, h) = plan.spec.dst;
                let buf = image::RgbaImage::from_raw(w as u32, h as u32, r?)
                    .ok_or_else(|| GpuError::Unsupported("the device returned a short RGBA8 image".into()))?;
                return Ok(DynamicImage::ImageRgba8(buf));
            }
        }
    }
    Ok(match engine {
        Engine::Gpu(gpu) => from_working(&resample_gpu(gpu, plan, to_working::<f32>(img, light))?, out_layout, linear),
        Engine::Cpu => {
            // The GPU path refuses non-finite input itself (it scans anyway).
            let work = to_working::<f64>(img, light);
            if let (crate::plan::NonFinite::Error, Some((x, y))) = (plan.spec.nonfinite, work.first_nonfinite()) {
                return Err(GpuError::NonFinite(x, y));
            }
            from_working(&resample_cpu(plan, work), out_layout, linear)
        }
    })
}
