//! `nyquist resize`.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, ValueEnum};

use super::{parse_pair, CliError};
use crate::filter::{Filter, FilterParams};
pub use crate::geometry::SizeRequest;
use crate::geometry::{aspect, Gravity};
use crate::gpu::{GpuContext, GpuResampler};
use crate::image_io::{self, Layout, Light, OutDepth, OutFormat};
use crate::plan::{Plan, ResizeSpec};
use crate::resize::{resize_stored, Engine};
use crate::weights::EdgeMode;

/// Where the filtering runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// The GPU (wgpu; lavapipe counts), in f32.
    Gpu,
    /// The f64 CPU reference.
    Cpu,
}

/// Which values are filtered.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LightArg {
    /// Decode sRGB to linear light first (correct).
    Linear,
    /// Filter the stored sRGB-encoded values (what most tools do).
    Srgb,
}

/// Options shared by every command that resamples.
#[derive(Debug, Args, Clone)]
pub struct FilterArgs {
    /// Filter name; `nyquist filters` lists them. Default mitchell (box for
    /// zoneplate), or cubic when --b/--c are given, keys when --a is given.
    #[arg(long, short = 'f', value_name = "NAME")]
    pub filter: Option<String>,
    /// Cubic B (with --filter cubic).
    #[arg(long = "b", value_name = "B", allow_negative_numbers = true)]
    pub b: Option<f64>,
    /// Cubic C (with --filter cubic).
    #[arg(long = "c", value_name = "C", allow_negative_numbers = true)]
    pub c: Option<f64>,
    /// Keys' a (with --filter keys): B = 0, C = -a. OpenCV uses -0.75.
    #[arg(long = "a", value_name = "A", allow_negative_numbers = true)]
    pub a: Option<f64>,
    /// Lobes of a sinc filter, 1 to 64 (default 3).
    #[arg(long, value_name = "N", allow_negative_numbers = true)]
    pub lobes: Option<i64>,
    /// Window of `--filter windowed`: lanczos, hann, hamming, blackman, kaiser, welch.
    #[arg(long, value_name = "NAME")]
    pub window: Option<String>,
    /// Kaiser β, 0 to 700 (default 6.5).
    #[arg(long, value_name = "BETA", allow_negative_numbers = true)]
    pub beta: Option<f64>,
    /// Gaussian σ in pixels, 0.05 to 1000 (default 0.5).
    #[arg(long, value_name = "SIGMA", allow_negative_numbers = true)]
    pub sigma: Option<f64>,
}

impl FilterArgs {
    /// The filter these options describe (mitchell when none is named).
    pub fn filter(&self) -> Result<Filter, CliError> {
        self.filter_or("mitchell")
    }

    /// The filter these options describe, with `default` when none is named
    /// and no parameter implies one.
    pub fn filter_or(&self, default: &str) -> Result<Filter, CliError> {
        let params = FilterParams {
            b: self.b,
            c: self.c,
            a: self.a,
            lobes: self.lobes,
            window: self.window.clone(),
            beta: self.beta,
            sigma: self.sigma,
        };
        Filter::resolve(self.filter.as_deref(), &params, default).map_err(|e| CliError::Usage(e.to_string()))
    }
}

/// A side given on the command line: a positive integer, said plainly.
fn side(flag: &'static str) -> impl Fn(&str) -> Result<usize, String> + Clone {
    move |s: &str| match s.trim().parse::<i64>() {
        Ok(v) if v >= 1 => usize::try_from(v).map_err(|_| format!("{flag} is too large, got {v}")),
        Ok(0) => Err(format!("{flag} must be at least 1, got 0")),
        _ => Err(format!("{flag} must be a positive integer, got {s}")),
    }
}

/// Geometry options: output size, shift, crop, edges.
#[derive(Debug, Args, Clone)]
pub struct GeometryArgs {
    /// Output width; alone, the height follows the aspect ratio.
    #[arg(long, short = 'W', value_name = "W", conflicts_with_all = ["size", "scale", "fit", "fill"],
          allow_negative_numbers = true, value_parser = side("--width"))]
    pub width: Option<usize>,
    /// Output height; alone, the width follows the aspect ratio.
    #[arg(long, short = 'H', value_name = "H", conflicts_with_all = ["size", "scale", "fit", "fill"],
          allow_negative_numbers = true, value_parser = side("--height"))]
    pub height: Option<usize>,
    /// Exact output size WxH (the aspect may change); W or Wx: the width,
    /// xH: the height; a trailing > shrinks only.
    #[arg(long, short = 's', value_name = "WxH", conflicts_with_all = ["scale", "fit", "fill"], allow_hyphen_values = true)]
    pub size: Option<String>,
    /// Fit inside the box WxH (or NxN), keeping the aspect ratio.
    #[arg(long, value_name = "WxH", conflicts_with_all = ["scale", "fill"], allow_hyphen_values = true)]
    pub fit: Option<String>,
    /// Cover the box WxH (or NxN), keeping the aspect ratio, and crop the
    /// overflow at --gravity.
    #[arg(long, value_name = "WxH", conflicts_with = "scale", allow_hyphen_values = true)]
    pub fill: Option<String>,
    /// Where --fill keeps the image: centre, north, south, east, west,
    /// north-west, north-east, south-west, south-east.
    #[arg(long, value_name = "G", default_value = "centre", requires = "fill")]
    pub gravity: String,
    /// Leave images alone that the size asked for would not shrink
    /// (ImageMagick's >).
    #[arg(long)]
    pub only_shrink: bool,
    /// Scale factor or percentage (0.5 or 50%): each side becomes
    /// max(1, round(side·S)).
    #[arg(long, short = 'S', value_name = "S", allow_negative_numbers = true)]
    pub scale: Option<String>,
    /// Sub-pixel shift DX,DY of the output grid, in input pixels.
    #[arg(long, value_name = "DX,DY", allow_hyphen_values = true)]
    pub shift: Option<String>,
    /// Source window X,Y,W,H in input pixels (fractions allowed); sizes
    /// default to its size.
    #[arg(long, value_name = "X,Y,W,H", allow_hyphen_values = true)]
    pub crop: Option<String>,
    /// What pixels outside the input read.
    #[arg(long, value_name = "MODE", default_value = "renormalise",
          value_parser = ["renormalise", "renormalize", "clamp", "reflect", "mirror", "wrap", "periodic", "zero"])]
    pub edge: String,
    /// Run both passes even when one is an exact copy (for testing).
    #[arg(long)]
    pub no_skip: bool,
}

/// Largest |shift| and crop coordinate accepted, in pixels: f64 keeps
/// sub-pixel accuracy far beyond it.
pub const MAX_COORDINATE: f64 = 1e9;

impl GeometryArgs {
    /// Builds the job for an input of `src` size.
    /// Checks every geometry option without the input: called before any
    /// decoding, so that usage errors never wait for a read.
    pub fn parse(&self) -> Result<Geometry, CliError> {
        let usage = CliError::Usage;
        let coord_ok = |v: f64| v.is_finite() && v.abs() <= MAX_COORDINATE;
        let shift = match &self.shift {
            Some(s) => {
                let (dx, dy): (f64, f64) = parse_pair(s, "--shift DX,DY", &[',']).map_err(usage)?;
                if !coord_ok(dx) || !coord_ok(dy) {
                    return Err(CliError::Usage(format!(
                        "--shift {s}: values must be finite and within ±{MAX_COORDINATE}"
                    )));
                }
                (dx, dy)
            }
            None => (0.0, 0.0),
        };
        let crop = match &self.crop {
            Some(s) => {
                let v: Vec<f64> = s
                    .split(',')
                    .map(|t| t.trim().parse::<f64>())
                    .collect::<Result<_, _>>()
                    .map_err(|_| CliError::Usage(format!("--crop: expected X,Y,W,H, got '{s}'")))?;
                if v.len() != 4 || !v.iter().all(|&x| coord_ok(x)) || v[2] <= 0.0 || v[3] <= 0.0 {
                    return Err(CliError::Usage(format!(
                        "--crop {s}: expected four finite numbers X,Y,W,H with W, H > 0"
                    )));
                }
                Some([v[0], v[1], v[2], v[3]])
            }
            None => None,
        };
        let mut only_shrink = self.only_shrink;
        let size = if let Some(s) = &self.size {
            let (request, shrink) = SizeRequest::parse_size(s).map_err(usage)?;
            only_shrink |= shrink;
            request
        } else if let Some(s) = &self.fit {
            let (w, h) = SizeRequest::parse_box(s, "--fit").map_err(usage)?;
            SizeRequest::Fit(w, h)
        } else if let Some(s) = &self.fill {
            let (w, h) = SizeRequest::parse_box(s, "--fill").map_err(usage)?;
            let names: Vec<&str> = Gravity::ALL.iter().map(|(_, n)| *n).collect();
            let gravity = Gravity::parse(&self.gravity).ok_or_else(|| {
                CliError::Usage(format!("unknown --gravity {} (expected one of {})", self.gravity, names.join(", ")))
            })?;
            SizeRequest::Fill(w, h, gravity)
        } else if let Some(s) = &self.scale {
            SizeRequest::Scale(SizeRequest::parse_scale(s).map_err(usage)?)
        } else {
            match (self.width, self.height) {
                (Some(w), Some(h)) => SizeRequest::Both(w, h),
                (Some(w), None) => SizeRequest::Width(w),
                (None, Some(h)) => SizeRequest::Height(h),
                (None, None) if crop.is_some() || self.shift.is_some() => SizeRequest::Scale(1.0),
                (None, None) => {
                    return Err(CliError::Usage(
                        "give the output size: --width, --height, --size WxH, --fit WxH, --fill WxH or --scale S"
                            .into(),
                    ))
                }
            }
        };
        size.check().map_err(|e| match size {
            SizeRequest::Scale(_) => CliError::Usage(format!("--scale: {e}")),
            _ => CliError::Usage(e),
        })?;
        let edge =
            EdgeMode::parse(&self.edge).ok_or_else(|| CliError::Usage(format!("unknown --edge {}", self.edge)))?;
        Ok(Geometry { size, only_shrink, shift, crop, edge, force_both_passes: self.no_skip })
    }
}

/// Checked geometry options, waiting only for the input's size.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Output size.
    pub size: SizeRequest,
    /// Leave images the size would not shrink at their own size.
    pub only_shrink: bool,
    /// Sub-pixel shift.
    pub shift: (f64, f64),
    /// Source window.
    pub crop: Option<[f64; 4]>,
    /// Edge mode.
    pub edge: EdgeMode,
    /// Run both passes even when one is a copy.
    pub force_both_passes: bool,
}

impl Geometry {
    /// Whether `--only-shrink` leaves an image of `src` pixels as it is:
    /// the size would not shrink it, and no crop or shift asks for work.
    pub fn untouched(&self, src: (usize, usize)) -> bool {
        self.crop.is_none() && self.shift == (0.0, 0.0) && self.size.leaves_alone(src, self.only_shrink)
    }

    /// How far a JPEG of `full` pixels may shrink in its IDCT for this job
    /// (1: not at all, as for an image `--only-shrink` leaves alone).
    pub fn shrink_allowed(&self, filter: Filter, full: (usize, usize)) -> u32 {
        if self.untouched(full) {
            return 1;
        }
        self.spec(filter, full).shrink_allowed()
    }

    /// The job for a loaded image: planned on its full size, then moved to
    /// the size it was decoded at.
    pub fn spec_for(&self, filter: Filter, loaded: &image_io::Loaded) -> ResizeSpec {
        let decoded = (loaded.image.width() as usize, loaded.image.height() as usize);
        self.spec(filter, loaded.full).shrunk(loaded.shrink, decoded)
    }

    /// The job for an input of `src` size, sized (and, for a fill, cropped)
    /// as [`SizeRequest::resolve_with`] says.
    pub fn spec(&self, filter: Filter, src: (usize, usize)) -> ResizeSpec {
        let window = self.crop.unwrap_or([0.0, 0.0, src.0 as f64, src.1 as f64]);
        // parse() checked the request, the only way resolve_with fails.
        let resolved = self
            .size
            .resolve_with((window[2], window[3]), self.only_shrink)
            .unwrap_or(crate::geometry::Resolved { dst: (1, 1), crop: None });
        let crop = match resolved.crop {
            Some(c) => Some([window[0] + c[0], window[1] + c[1], c[2], c[3]]),
            None => self.crop,
        };
        ResizeSpec {
            filter,
            src,
            dst: resolved.dst,
            crop,
            shift: self.shift,
            edge: self.edge,
            force_both_passes: self.force_both_passes,
            nonfinite: crate::plan::NonFinite::default(),
        }
    }
}

/// Where and how the values are filtered and written: shared by `resize`
/// and `batch`.
#[derive(Debug, Args, Clone)]
pub struct EngineArgs {
    /// linear: filter in linear light (correct); srgb: filter stored values.
    #[arg(long, value_enum, default_value = "linear")]
    pub light: LightArg,
    /// gpu (f32, the default) or cpu (the f64 reference).
    #[arg(long, value_enum, default_value = "gpu")]
    pub backend: BackendArg,
    /// JPEG quality, 1 to 100.
    #[arg(long, value_name = "Q", default_value_t = image_io::DEFAULT_JPEG_QUALITY,
          value_parser = clap::value_parser!(u8).range(1..=100))]
    pub quality: u8,
    /// Output sample depth: keep (the input's, or the nearest the format
    /// holds), 8, 16 (PNG, TIFF, Netpbm) or f32 (TIFF, EXR: linear light).
    #[arg(long, value_enum, default_value = "keep")]
    pub depth: DepthArg,
    /// NaN or infinity in float input: propagate (only outputs whose
    /// support holds one become NaN), zero (read as 0), or error.
    #[arg(long, value_enum, default_value = "propagate")]
    pub nonfinite: NonFiniteArg,
    /// PNG compression: fast (the default: quick to write, a few per cent
    /// larger), default (zlib level 6, as libvips and Pillow) or best.
    #[arg(long, value_enum, default_value = "fast", value_name = "LEVEL")]
    pub png_compression: PngCompressionArg,
    /// Decode JPEGs at full size, even where a scaled IDCT (1/2, 1/4, 1/8)
    /// would leave twice the output on each axis (shrink-on-load, the
    /// default: README, "Shrink-on-load").
    #[arg(long)]
    pub exact_decode: bool,
}

/// The `--png-compression` choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PngCompressionArg {
    /// The fastest deflate.
    Fast,
    /// zlib's level 6.
    Default,
    /// The smallest files.
    Best,
}

impl EngineArgs {
    /// What the encoders are asked for.
    pub fn encoding(&self) -> image_io::Encoding {
        let png = match self.png_compression {
            PngCompressionArg::Fast => image_io::PngCompression::Fast,
            PngCompressionArg::Default => image_io::PngCompression::Default,
            PngCompressionArg::Best => image_io::PngCompression::Best,
        };
        image_io::Encoding { jpeg_quality: self.quality, png }
    }
}

/// The `--depth` choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum DepthArg {
    /// The input's depth where the format holds it.
    Keep,
    /// 8 bits, sRGB-encoded.
    #[value(name = "8")]
    U8,
    /// 16 bits, sRGB-encoded.
    #[value(name = "16")]
    U16,
    /// 32-bit float, linear light.
    F32,
}

impl From<DepthArg> for OutDepth {
    fn from(d: DepthArg) -> OutDepth {
        match d {
            DepthArg::Keep => OutDepth::Keep,
            DepthArg::U8 => OutDepth::U8,
            DepthArg::U16 => OutDepth::U16,
            DepthArg::F32 => OutDepth::F32,
        }
    }
}

/// The `--nonfinite` policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum NonFiniteArg {
    /// Only outputs whose support holds one become NaN.
    Propagate,
    /// Read them as 0.
    Zero,
    /// Fail with the first one's position.
    Error,
}

impl From<NonFiniteArg> for crate::plan::NonFinite {
    fn from(a: NonFiniteArg) -> crate::plan::NonFinite {
        match a {
            NonFiniteArg::Propagate => crate::plan::NonFinite::Propagate,
            NonFiniteArg::Zero => crate::plan::NonFinite::Zero,
            NonFiniteArg::Error => crate::plan::NonFinite::Error,
        }
    }
}

/// `nyquist resize IN -o OUT ...`
#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  nyquist resize in.png -o out.png --width 800\n  nyquist resize in.png -o out.png --scale 0.5 --filter lanczos3\n  nyquist resize in.png -o out.exr --size 640x480 --filter cubic --b 0 --c 0.5"
)]
pub struct ResizeArgs {
    /// Input image: PNG, JPEG, TIFF, EXR, WebP, GIF (first frame), BMP,
    /// PNM/PAM, TGA or QOI; `-` reads standard input.
    #[arg(value_name = "IN")]
    pub input: PathBuf,
    /// Output image; the format follows the extension: .png .jpg .jpeg
    /// .tif .tiff .exr .webp (lossless) .bmp .pgm .ppm .pnm .pam .qoi.
    /// `-` writes to standard output (in --format).
    #[arg(long, short = 'o', value_name = "OUT")]
    pub output: PathBuf,
    /// With `-o -`: the format for standard output, as an extension (png,
    /// jpg, tif, ...) [default: png].
    #[arg(long, value_name = "EXT")]
    pub format: Option<String>,
    #[command(flatten)]
    pub geometry: GeometryArgs,
    #[command(flatten)]
    pub filter: FilterArgs,
    #[command(flatten)]
    pub engine: EngineArgs,
    /// Print nothing on success.
    #[arg(long, short = 'q')]
    pub quiet: bool,
    /// Allow the output to replace the input.
    #[arg(long)]
    pub overwrite: bool,
}

impl From<LightArg> for Light {
    fn from(l: LightArg) -> Light {
        match l {
            LightArg::Linear => Light::Linear,
            LightArg::Srgb => Light::Srgb,
        }
    }
}

pub(super) fn run(args: &ResizeArgs) -> Result<(), CliError> {
    let start = Instant::now();
    // Everything that can be checked without reading the input is checked
    // first, so a usage error never waits for a decode.
    let to_stdout = args.output.as_os_str() == "-";
    let format = match (&args.format, to_stdout) {
        (Some(f), true) => OutFormat::from_extension(f).ok_or_else(|| {
            CliError::Usage(format!("unknown --format {f} (expected {})", image_io::output_extension_list()))
        })?,
        (None, true) => OutFormat::Png,
        (Some(_), false) => {
            return Err(CliError::Usage(format!(
                "--format applies to -o - (standard output); the extension of {} names its format",
                args.output.display()
            )))
        }
        (None, false) => {
            super::check_output_dir(&args.output)?;
            OutFormat::from_path(&args.output).map_err(|e| CliError::Usage(e.to_string()))?
        }
    };
    let filter = args.filter.filter()?;
    let geometry = args.geometry.parse()?;
    let same = |a: &std::path::Path, b: &std::path::Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if !args.overwrite && same(&args.input, &args.output) {
        return Err(CliError::Usage(format!(
            "{}: is the input; give --overwrite to replace it",
            args.output.display()
        )));
    }
    // A depth the format cannot hold is a usage error, found before the read.
    let depth = OutDepth::from(args.engine.depth);
    format.check_depth(depth).map_err(|e| CliError::Usage(format!("{}: {e}", args.output.display())))?;
    let from_stdin = args.input.as_os_str() == "-";
    let allow = |full| if args.engine.exact_decode { 1 } else { geometry.shrink_allowed(filter, full) };
    let loaded = if from_stdin { image_io::load_stdin(&allow) } else { image_io::load_shrunk(&args.input, &allow) };
    let loaded = loaded.map_err(|e| CliError::Runtime(e.to_string()))?;
    if let Some(note) = &loaded.note {
        eprintln!("note: {note}");
    }
    let src = loaded.full;
    let mut spec = geometry.spec_for(filter, &loaded);
    let (img, shrink) = (loaded.image, loaded.shrink);
    spec.nonfinite = args.engine.nonfinite.into();
    let plan = Plan::new(&spec).map_err(|e| CliError::Usage(e.to_string()))?;
    for w in plan.warnings() {
        eprintln!("warning: {w}");
    }
    let in_layout = Layout::of(&img);
    let out_layout =
        format.layout_for(in_layout, depth).map_err(|e| CliError::Usage(format!("{}: {e}", args.output.display())))?;
    if in_layout.channels.has_alpha() && !out_layout.channels.has_alpha() {
        eprintln!("warning: {} has no alpha channel; alpha is dropped", args.output.display());
    }
    let light = Light::from(args.engine.light);
    let decoded = start.elapsed();
    let init_start = Instant::now();
    let gpu;
    let (engine, backend_name) = match args.engine.backend {
        BackendArg::Gpu => {
            let ctx = GpuContext::new().map_err(|e| CliError::Runtime(e.to_string()))?;
            gpu = GpuResampler::new(&ctx);
            (Engine::Gpu(&gpu), format!("gpu: {}", ctx.info.name))
        }
        BackendArg::Cpu => (Engine::Cpu, "cpu f64 reference".to_string()),
    };
    let init = init_start.elapsed();
    let work_start = Instant::now();
    let untouched = geometry.untouched(src);
    let out = if untouched {
        // --only-shrink on an image the size would not shrink: written as it
        // is (in the output's layout), not filtered at its own size.
        crate::resize::relayout(&img, light, out_layout)
    } else {
        resize_stored(&img, &plan, light, out_layout, engine).map_err(|e| CliError::Runtime(e.to_string()))?
    };
    let work = work_start.elapsed();
    let write_start = Instant::now();
    let saved = if to_stdout {
        image_io::save_stdout(&out, format, args.engine.encoding())
    } else {
        image_io::save(&out, &args.output, format, args.engine.encoding())
    };
    saved.map_err(|e| CliError::Runtime(e.to_string()))?;
    let write = write_start.elapsed();
    if !args.quiet {
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
        // An exact size that does not keep the aspect ratio says so.
        let window = geometry.spec(filter, src).crop.map_or((src.0 as f64, src.1 as f64), |c| (c[2], c[3]));
        let dst = plan.spec.dst;
        let kept = |r: SizeRequest| r.resolve(window).ok() == Some(dst);
        let aspect_note = match geometry.size {
            SizeRequest::Both(w, h) if !untouched && !kept(SizeRequest::Width(w)) && !kept(SizeRequest::Height(h)) => {
                let (cw, ch) = (window.0.round() as usize, window.1.round() as usize);
                format!("; aspect changed from {} to {}", aspect(cw, ch), aspect(w, h))
            }
            _ => String::new(),
        };
        eprintln!(
            "{} {}x{} -> {} {}x{}: {filter}, {} light, {backend_name}; {}{aspect_note}",
            if from_stdin { image_io::STDIN_NAME.into() } else { args.input.display().to_string() },
            src.0,
            src.1,
            if to_stdout { image_io::STDOUT_NAME.into() } else { args.output.display().to_string() },
            plan.dst_width(),
            plan.dst_height(),
            match light {
                Light::Linear => "linear",
                Light::Srgb => "srgb",
            },
            if untouched { "left as it is (--only-shrink)".to_string() } else { plan.skipped_summary() },
        );
        if shrink > 1 {
            eprintln!(
                "  decoded at 1/{shrink} scale ({}x{}) in the JPEG's IDCT; --exact-decode decodes at full size",
                img.width(),
                img.height()
            );
        }
        eprintln!(
            "  {:.1} ms total: decode {:.1}, device {:.1}, resample {:.1} (incl. pipeline build and transfers), encode {:.1}",
            ms(start.elapsed()),
            ms(decoded),
            ms(init),
            ms(work),
            ms(write)
        );
    }
    Ok(())
}
