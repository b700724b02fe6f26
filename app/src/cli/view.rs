//! `nyquist view`: the interactive filter explorer.

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use crate::explorer::{DisplayMode, Panel};

/// Arguments of `nyquist view`.
#[derive(Debug, Args)]
#[command(
    after_help = "Drag the point in the B/C plane (or the sliders) and the view updates in the same frame. The view opens fitted to its pane; scroll over it for integer zoom steps (nearest, pixel-exact), double-click to fit again, drag to pan, click to place the magnifier (--panel display).\n\nExamples:\n  nyquist view\n  nyquist view photo.png --scale 0.25 --split\n  nyquist view --screenshot shot.png --frames 20 --b 0 --c 0.5 --heatmap\n  nyquist view --panel spectrum --k 0.01\n  nyquist view --panel display --display gaussian --sigma 0.6 --magnify 16\n  xvfb-run -s '-screen 0 1600x1000x24' nyquist view --sweep --frames 60 --size 1024"
)]
pub struct ViewArgs {
    /// An image to open (any format `resize` reads); default: the zone plate.
    pub input: Option<PathBuf>,
    /// Render --frames frames, save the window to this PNG, and exit.
    #[arg(long, value_name = "OUT.png")]
    pub screenshot: Option<PathBuf>,
    /// Frames to render before the screenshot (or the sweep's end).
    #[arg(long, default_value_t = 10, value_name = "N")]
    pub frames: u32,
    /// Cubic B of filter A.
    #[arg(long, default_value_t = 1.0 / 3.0, allow_negative_numbers = true)]
    pub b: f64,
    /// Cubic C of filter A.
    #[arg(long, default_value_t = 1.0 / 3.0, allow_negative_numbers = true)]
    pub c: f64,
    /// Zone plate side in pixels.
    #[arg(long, default_value_t = 512)]
    pub size: usize,
    /// Zone plate chirp rate in rad/px² [default: π/size].
    #[arg(long)]
    pub k: Option<f64>,
    /// Zone plate pixel filter: box, gaussian, mitchell, lanczos3, mks2013 or
    /// jinc-jinc.
    #[arg(long, default_value = "gaussian")]
    pub zp_filter: String,
    /// Zone plate samples per pixel.
    #[arg(long, default_value_t = 16)]
    pub spp: u32,
    /// Zone plate pattern: grid, jitter or sobol.
    #[arg(long, default_value = "sobol")]
    pub pattern: String,
    /// View scale, output over input (0.1 to 4) [default: 0.5 for the zone
    /// plate; an image is resampled to fit the window].
    #[arg(long)]
    pub scale: Option<f64>,
    /// Start with filter B beside A.
    #[arg(long)]
    pub split: bool,
    /// Compute the RMSE heat map over the B/C plane at start.
    #[arg(long)]
    pub heatmap: bool,
    /// Change B every frame, as a drag does, and print frame times at the end.
    #[arg(long)]
    pub sweep: bool,
    /// The right-hand panel: the kernel, the spectra, or the display magnifier.
    #[arg(long, value_enum, default_value_t = Panel::Kernel)]
    pub panel: Panel,
    /// The display the magnifier measures (all three are shown side by side).
    #[arg(long, value_enum, default_value_t = DisplayMode::Filter)]
    pub display: DisplayMode,
    /// The magnifier's factor, 8 to 32 (each view pixel becomes N×N).
    #[arg(long, default_value_t = 8, value_name = "N")]
    pub magnify: u32,
    /// The Gaussian display's σ in view pixels (0.2 to 1.5).
    #[arg(long, default_value_t = 0.5)]
    pub sigma: f64,
    /// Filter A runs radially (polar, EWA), on host images.
    #[arg(long)]
    pub polar: bool,
    /// Filter A's anti-ringing strength, 0 to 1.
    #[arg(long, default_value_t = 0.0, value_name = "S")]
    pub antiring: f64,
    /// Filter A upscales through libplacebo's sigmoid.
    #[arg(long)]
    pub sigmoid: bool,
}

#[cfg(feature = "viewer")]
pub(super) fn run(args: &ViewArgs) -> Result<(), CliError> {
    use crate::explorer::{MAGNIFY, SIGMA};
    use nyquist::zoneplate::pattern::Pattern;
    let usage = CliError::Usage;
    use crate::viewer::bcplane::{RANGE_B, RANGE_C};
    if !((RANGE_B.0..=RANGE_B.1).contains(&args.b) && (RANGE_C.0..=RANGE_C.1).contains(&args.c)) {
        return Err(usage(format!(
            "--b must be in [{}, {}] and --c in [{}, {}] (the picker's plane), got {} and {}",
            RANGE_B.0, RANGE_B.1, RANGE_C.0, RANGE_C.1, args.b, args.c
        )));
    }
    if !(64..=4096).contains(&args.size) {
        return Err(usage(format!("--size must be 64 to 4096, got {}", args.size)));
    }
    if !(MAGNIFY.0..=MAGNIFY.1).contains(&args.magnify) {
        return Err(usage(format!("--magnify must be {} to {}, got {}", MAGNIFY.0, MAGNIFY.1, args.magnify)));
    }
    if !(args.sigma.is_finite() && (SIGMA.0..=SIGMA.1).contains(&args.sigma)) {
        return Err(usage(format!("--sigma must be {} to {} (view pixels), got {}", SIGMA.0, SIGMA.1, args.sigma)));
    }
    if !(0.0..=1.0).contains(&args.antiring) {
        return Err(usage(format!("--antiring must be 0 to 1, got {}", args.antiring)));
    }
    let scale = args.scale.unwrap_or(0.5);
    if !(scale.is_finite() && (0.1..=4.0).contains(&scale)) {
        return Err(usage(format!("--scale must be 0.1 to 4, got {scale}")));
    }
    if let Some(k) = args.k {
        if !(k.is_finite() && k > 0.0 && k <= 1e3) {
            return Err(usage(format!("--k must be in (0, 1000], got {k}")));
        }
    }
    // The image is read before any window opens, so that a missing or bad
    // file fails (exit 1) as it does for `resize`.
    let decoded = match &args.input {
        Some(p) => Some(nyquist::image_io::load(p).map_err(|e| CliError::Runtime(e.to_string()))?),
        None => None,
    };
    if let Some(p) = &args.screenshot {
        super::check_output_dir(p)?;
    }
    let zp_filter = match crate::viewer::ZP_FILTERS.iter().find(|(n, _)| *n == args.zp_filter) {
        Some(&(_, f)) => f,
        None => {
            let names: Vec<&str> = crate::viewer::ZP_FILTERS.iter().map(|(n, _)| *n).collect();
            return Err(usage(format!("--zp-filter must be one of {}, got '{}'", names.join(", "), args.zp_filter)));
        }
    };
    let pattern = Pattern::parse(&args.pattern).map_err(|e| usage(e.to_string()))?;
    pattern.check_spp(u64::from(args.spp)).map_err(|e| usage(e.to_string()))?;
    let opts = crate::viewer::Options {
        input: args.input.clone(),
        decoded,
        screenshot: args.screenshot.clone(),
        frames: args.frames.max(1),
        bc: (args.b, args.c),
        size: args.size,
        k: args.k,
        zp_filter,
        spp: args.spp,
        pattern,
        scale,
        fit_image: args.scale.is_none(),
        split: args.split,
        heatmap: args.heatmap,
        sweep: args.sweep,
        panel: args.panel,
        display: args.display,
        magnify: args.magnify,
        sigma: args.sigma,
        polar: args.polar,
        antiring: args.antiring,
        sigmoid: args.sigmoid,
    };
    crate::viewer::run(opts).map_err(|e| CliError::Runtime(e.to_string()))
}

#[cfg(not(feature = "viewer"))]
pub(super) fn run(_args: &ViewArgs) -> Result<(), CliError> {
    Err(CliError::Usage("this nyquist was built without the viewer (cargo feature \"viewer\")".into()))
}
