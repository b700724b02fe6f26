//! The explorer's choices that the command line sets too (`nyquist view
//! --panel`, `--display`): kept out of the viewer so that a build without
//! the window still parses and tests them.

use nyquist::filter::Filter;

/// The right-hand panel of `nyquist view`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Panel {
    /// The kernel k(x) and its frequency response.
    #[default]
    Kernel,
    /// The spectra of the samples and of the view, with the comb's copies.
    Spectrum,
    /// The magnifier: how a display turns the view's pixels back into light.
    Display,
}

/// How a display reconstructs a continuous image from its pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum DisplayMode {
    /// Sample and hold: each pixel a flat square (an LCD, a DAC).
    Hold,
    /// A Gaussian spot per pixel (a CRT's phosphor glow).
    Gaussian,
    /// The reconstruction filter chosen in the explorer.
    #[default]
    Filter,
}

/// Smallest and largest magnifier factor.
pub const MAGNIFY: (u32, u32) = (8, 32);
/// Range of the phosphor σ, in pixels of the view.
pub const SIGMA: (f64, f64) = (0.2, 1.5);

impl DisplayMode {
    /// Every mode, in the magnifier's order (left to right).
    pub const ALL: [DisplayMode; 3] = [DisplayMode::Hold, DisplayMode::Gaussian, DisplayMode::Filter];

    /// The kernel that upscales the view's pixels as this display would:
    /// a box of one pixel holds each sample (nearest, at an integer factor).
    pub fn kernel(self, sigma: f64, chosen: Filter) -> Filter {
        match self {
            DisplayMode::Hold => Filter::Box,
            DisplayMode::Gaussian => Filter::Gaussian { sigma },
            DisplayMode::Filter => chosen,
        }
    }

    /// A short name for the panes and the readouts.
    pub fn name(self) -> &'static str {
        match self {
            DisplayMode::Hold => "hold (LCD)",
            DisplayMode::Gaussian => "Gaussian (CRT)",
            DisplayMode::Filter => "filter A",
        }
    }
}
