//! The library in five lines: a [`Resizer`] picks the GPU, or the f64 CPU
//! reference where there is no adapter, keeps its pipelines and weight
//! tables from job to job, and resizes a [`DynamicImage`] or a file with
//! [`ResizeOptions`] whose defaults are those of `nyquist resize`.
//!
//! ```no_run
//! use nyquist::{ResizeOptions, Resizer};
//! let resizer = Resizer::new(); // the GPU, or the f64 CPU reference when there is no adapter
//! let photo = image::open("photo.jpg")?;
//! let small = resizer.resize(&photo, &ResizeOptions::width(640))?;
//! small.save("photo-640.png")?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::path::Path;

use image::DynamicImage;

use crate::filter::Filter;
use crate::geometry::{Gravity, SizeRequest};
use crate::gpu::{GpuContext, GpuError, GpuResampler};
use crate::image_io::{self, Encoding, ImageIoError, Layout, Light, OutDepth, OutFormat, PngCompression};
use crate::plan::{NonFinite, Plan, PlanError, ResizeSpec};
use crate::resize::{resize_stored, Engine};
use crate::weights::EdgeMode;

/// What a resize does, with the defaults of `nyquist resize`: mitchell,
/// renormalised edges, linear light, NaN propagated, JPEG quality 90.
#[derive(Debug, Clone, PartialEq)]
pub struct ResizeOptions {
    /// The output size.
    pub size: SizeRequest,
    /// The reconstruction filter.
    pub filter: Filter,
    /// What pixels outside the input read.
    pub edge: EdgeMode,
    /// Which values are filtered: linear light (correct) or stored sRGB.
    pub light: Light,
    /// What a NaN or infinity in float input does.
    pub nonfinite: NonFinite,
    /// JPEG quality, 1 to 100, for [`Resizer::resize_file`].
    pub jpeg_quality: u8,
    /// PNG compression, for [`Resizer::resize_file`].
    pub png_compression: PngCompression,
    /// Decode JPEGs at full size in [`Resizer::resize_file`], never at
    /// 1/2, 1/4 or 1/8 scale (shrink-on-load, the default).
    pub exact_decode: bool,
    /// Sample depth of [`Resizer::resize_file`]'s output: by default the
    /// input's, where the format holds it.
    pub depth: OutDepth,
    /// Leave an image the size would not shrink as it is (ImageMagick's
    /// `>`, `nyquist resize --only-shrink`).
    pub only_shrink: bool,
}

impl ResizeOptions {
    /// Options for `size`, the rest at their defaults.
    pub fn new(size: SizeRequest) -> ResizeOptions {
        ResizeOptions {
            size,
            filter: Filter::MITCHELL,
            edge: EdgeMode::default(),
            light: Light::Linear,
            nonfinite: NonFinite::default(),
            jpeg_quality: image_io::DEFAULT_JPEG_QUALITY,
            png_compression: PngCompression::Fast,
            exact_decode: false,
            depth: OutDepth::Keep,
            only_shrink: false,
        }
    }

    /// `width` pixels wide; the height keeps the aspect ratio.
    pub fn width(width: usize) -> ResizeOptions {
        ResizeOptions::new(SizeRequest::Width(width))
    }

    /// `height` pixels high; the width keeps the aspect ratio.
    pub fn height(height: usize) -> ResizeOptions {
        ResizeOptions::new(SizeRequest::Height(height))
    }

    /// Exactly `width × height` (the aspect ratio may change).
    pub fn size(width: usize, height: usize) -> ResizeOptions {
        ResizeOptions::new(SizeRequest::Both(width, height))
    }

    /// Each side scaled by `factor`, as `max(1, round(side · factor))`.
    pub fn scale(factor: f64) -> ResizeOptions {
        ResizeOptions::new(SizeRequest::Scale(factor))
    }

    /// The largest size inside `width × height` that keeps the aspect ratio.
    pub fn fit(width: usize, height: usize) -> ResizeOptions {
        ResizeOptions::new(SizeRequest::Fit(width, height))
    }

    /// `width × height` exactly, covered with the aspect ratio kept and the
    /// overflow cropped at the centre.
    pub fn fill(width: usize, height: usize) -> ResizeOptions {
        ResizeOptions::new(SizeRequest::Fill(width, height, Gravity::Centre))
    }

    /// The same options, leaving images the size would not shrink alone.
    pub fn only_shrink(self) -> ResizeOptions {
        ResizeOptions { only_shrink: true, ..self }
    }

    /// The same options with `filter`.
    pub fn filter(self, filter: Filter) -> ResizeOptions {
        ResizeOptions { filter, ..self }
    }

    /// The same options with `edge`.
    pub fn edge(self, edge: EdgeMode) -> ResizeOptions {
        ResizeOptions { edge, ..self }
    }

    /// The same options with `light`.
    pub fn light(self, light: Light) -> ResizeOptions {
        ResizeOptions { light, ..self }
    }

    /// The plan for an input of `src` pixels, or `None` where
    /// [`only_shrink`](Self::only_shrink) leaves the image as it is.
    pub fn plan(&self, src: (usize, usize)) -> Result<Option<Plan>, ResizeError> {
        self.spec(src)?.map(|s| Plan::new(&s)).transpose().map_err(ResizeError::from)
    }

    /// [`plan`](Self::plan)'s job, before its weight tables are built.
    pub fn spec(&self, src: (usize, usize)) -> Result<Option<ResizeSpec>, ResizeError> {
        let r = self.size.resolve_with((src.0 as f64, src.1 as f64), self.only_shrink).map_err(ResizeError::Options)?;
        if self.size.leaves_alone(src, self.only_shrink) {
            return Ok(None);
        }
        Ok(Some(ResizeSpec {
            edge: self.edge,
            nonfinite: self.nonfinite,
            crop: r.crop,
            ..ResizeSpec::new(self.filter, src, r.dst)
        }))
    }
}

/// Errors of [`Resizer`], each one line naming what failed.
#[derive(Debug, thiserror::Error)]
pub enum ResizeError {
    /// The options do not describe an output.
    #[error("{0}")]
    Options(String),
    /// The job cannot be planned (too large, degenerate).
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The device failed.
    #[error(transparent)]
    Gpu(#[from] GpuError),
    /// A file could not be read or written.
    #[error(transparent)]
    Io(#[from] ImageIoError),
}

/// Resizes images on one device (or the CPU reference), keeping pipelines
/// and tables from job to job. Safe to share between threads.
#[derive(Debug)]
pub struct Resizer {
    gpu: Option<GpuResampler>,
}

impl Default for Resizer {
    fn default() -> Resizer {
        Resizer::new()
    }
}

impl Resizer {
    /// The GPU when an adapter is found (`WGPU_ADAPTER_NAME` picks one),
    /// else the f64 CPU reference: [`is_gpu`](Self::is_gpu) says which.
    pub fn new() -> Resizer {
        Resizer::gpu().unwrap_or_else(|_| Resizer::cpu())
    }

    /// The GPU only: an error where no adapter or device can be had.
    pub fn gpu() -> Result<Resizer, GpuError> {
        Ok(Resizer::with_context(&GpuContext::new()?))
    }

    /// The GPU at PCI bus id `bus` (as a cluster's scheduler names it):
    /// an error where no adapter sits there.
    pub fn on_pci_bus(bus: &str) -> Result<Resizer, GpuError> {
        Ok(Resizer::with_context(&GpuContext::on_pci_bus(bus)?))
    }

    /// The device this resizer runs on, if a GPU.
    pub fn context(&self) -> Option<&GpuContext> {
        self.gpu.as_ref().map(|g| g.context())
    }

    /// The f64 CPU reference: slow, and exact to f64.
    pub fn cpu() -> Resizer {
        Resizer { gpu: None }
    }

    /// On a device the caller already has (an engine's, a viewer's).
    pub fn with_context(ctx: &GpuContext) -> Resizer {
        Resizer { gpu: Some(GpuResampler::new(ctx)) }
    }

    /// Whether the work runs on a GPU adapter.
    pub fn is_gpu(&self) -> bool {
        self.gpu.is_some()
    }

    /// Where the work runs, in words: the adapter, or the CPU reference.
    pub fn describe(&self) -> String {
        match &self.gpu {
            Some(g) => format!("gpu: {}", g.context().describe()),
            None => "cpu f64 reference".into(),
        }
    }

    /// `img` resized as `options` say, in its own layout (channels and
    /// depth).
    pub fn resize(&self, img: &DynamicImage, options: &ResizeOptions) -> Result<DynamicImage, ResizeError> {
        self.resize_to(img, options, Layout::of(img))
    }

    /// [`resize`](Self::resize) of an image held as `bytes` (`size`
    /// pixels in `layout`, rows packed), read in place on the device path:
    /// for callers with their own buffers (numpy arrays).
    pub fn resize_bytes(
        &self,
        bytes: &[u8],
        layout: Layout,
        size: (usize, usize),
        options: &ResizeOptions,
    ) -> Result<DynamicImage, ResizeError> {
        let wrong = || {
            ResizeError::Options(format!("{} bytes do not hold a {}x{} {layout:?} image", bytes.len(), size.0, size.1))
        };
        if bytes.len() as u64 != size.0 as u64 * size.1 as u64 * layout.bytes_per_pixel() as u64 {
            return Err(wrong());
        }
        let Some(plan) = options.plan(size)? else {
            let img =
                image_io::from_stored_bytes(size.0 as u32, size.1 as u32, layout, bytes.to_vec()).ok_or_else(wrong)?;
            return Ok(crate::resize::relayout(&img, options.light, layout));
        };
        let engine = match &self.gpu {
            Some(g) => Engine::Gpu(g),
            None => Engine::Cpu,
        };
        Ok(crate::resize::resize_stored_bytes(bytes, layout, &plan, options.light, layout, engine)?)
    }

    /// [`resize`](Self::resize), returning `out_layout`.
    pub fn resize_to(
        &self,
        img: &DynamicImage,
        options: &ResizeOptions,
        out_layout: Layout,
    ) -> Result<DynamicImage, ResizeError> {
        let Some(plan) = options.plan((img.width() as usize, img.height() as usize))? else {
            // Left as it is: only converted to the layout asked for.
            return Ok(crate::resize::relayout(img, options.light, out_layout));
        };
        self.run(img, &plan, options.light, out_layout)
    }

    fn run(
        &self,
        img: &DynamicImage,
        plan: &Plan,
        light: Light,
        out_layout: Layout,
    ) -> Result<DynamicImage, ResizeError> {
        let engine = match &self.gpu {
            Some(g) => Engine::Gpu(g),
            None => Engine::Cpu,
        };
        Ok(resize_stored(img, plan, light, out_layout, engine)?)
    }

    /// Reads `input`, resizes it and writes `output`, whose extension
    /// picks the format (as `nyquist resize` does, with its codecs).
    pub fn resize_file(
        &self,
        input: impl AsRef<Path>,
        output: impl AsRef<Path>,
        options: &ResizeOptions,
    ) -> Result<(), ResizeError> {
        let (input, output) = (input.as_ref(), output.as_ref());
        let format = OutFormat::from_path(output)?;
        // Shrink-on-load, as `nyquist resize` does: the job is planned on
        // the full size, then run from the size the JPEG was decoded at.
        let allow = |full: (usize, usize)| match options.spec(full) {
            Ok(Some(spec)) if !options.exact_decode => spec.shrink_allowed(),
            _ => 1,
        };
        let loaded = image_io::load_shrunk(input, &allow)?;
        let img = &loaded.image;
        let layout = format
            .layout_for(Layout::of(img), options.depth)
            .map_err(|reason| ImageIoError::UnsupportedOutput { path: output.to_path_buf(), reason })?;
        let out = match options.spec(loaded.full)? {
            Some(spec) => {
                let decoded = (img.width() as usize, img.height() as usize);
                self.run(img, &Plan::new(&spec.shrunk(loaded.shrink, decoded))?, options.light, layout)?
            }
            None => crate::resize::relayout(img, options.light, layout),
        };
        let encoding = Encoding { jpeg_quality: options.jpeg_quality, png: options.png_compression };
        image_io::save(&out, output, format, encoding)?;
        Ok(())
    }
}
