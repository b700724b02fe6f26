//! Reconstruction and pixel filters as small value types.
//!
//! Every filter is a 1-D, even kernel `k(x)` with a finite support radius `R`
//! (`k(x) = 0` for `|x| ≥ R`). Separable 2-D filtering uses `k(x)·k(y)`.
//! Everything here is f64: the GPU never evaluates these functions, it reads
//! tables built from them (see [`crate::weights`]).

use std::fmt;

pub use crate::special::{bessel_i0_scaled, cos_pi, jinc, jinc_zero, sin_pi, sinc};

mod table;
use table::nearest_filter;
pub use table::{aliases_of, filter_names, FilterInfo, ALIASES, FILTERS, WINDOW_ALIASES};

/// A filter's parameter: errors name it by this, and each front end spells
/// it its own way (the CLI's `--lobes`, Python's `lobes=`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FilterParam {
    /// The cubic's B.
    B,
    /// The cubic's C.
    C,
    /// Keys' a.
    A,
    /// A sinc's lobe count.
    Lobes,
    /// A windowed sinc's window.
    Window,
    /// Kaiser's β.
    Beta,
    /// The Gaussian's σ.
    Sigma,
    /// The kernel's blur (its argument's divisor, and its radius's factor).
    Blur,
    /// The kernel's taper (a flat top of that half-width).
    Taper,
    /// The share of the negative lobes taken off.
    Clamp,
    /// Whether the kernel runs radially.
    Polar,
}

impl FilterParam {
    /// Its name as a keyword (Python, scene files): `b`, `lobes`.
    pub fn keyword(self) -> &'static str {
        match self {
            FilterParam::B => "b",
            FilterParam::C => "c",
            FilterParam::A => "a",
            FilterParam::Lobes => "lobes",
            FilterParam::Window => "window",
            FilterParam::Beta => "beta",
            FilterParam::Sigma => "sigma",
            FilterParam::Blur => "blur",
            FilterParam::Taper => "taper",
            FilterParam::Clamp => "clamp",
            FilterParam::Polar => "polar",
        }
    }

    /// Its command-line flag: `--b`, `--lobes`.
    pub fn flag(self) -> String {
        format!("--{}", self.keyword())
    }
}

/// How a front end spells names in a [`FilterError`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spelling {
    /// The command line: `--lobes`, `--filter box`, `nyquist filters`.
    Flags,
    /// Keywords (Python): `lobes`, `filter='box'`, `nyquist.filters()`.
    Keywords,
}

impl Spelling {
    fn param(self, p: FilterParam) -> String {
        match self {
            Spelling::Flags => p.flag(),
            Spelling::Keywords => p.keyword().into(),
        }
    }

    fn filter(self, name: &str) -> String {
        match self {
            Spelling::Flags => format!("--filter {name}"),
            Spelling::Keywords => format!("filter='{name}'"),
        }
    }

    fn list(self) -> &'static str {
        match self {
            Spelling::Flags => "run `nyquist filters` for the list",
            Spelling::Keywords => "nyquist.filters() lists them",
        }
    }
}

/// Errors in a filter's name or parameters. Its `Display` spells names as
/// keywords; [`FilterError::spelled`] words it for the command line.
#[derive(Debug, Clone, PartialEq)]
pub enum FilterError {
    /// The name matches no filter or preset.
    UnknownFilter {
        /// The name given.
        name: String,
        /// The known name nearest to it, if one is close.
        nearest: Option<&'static str>,
    },
    /// The name matches no window.
    UnknownWindow {
        /// The name given.
        name: String,
        /// The known window nearest to it, if one is close.
        nearest: Option<&'static str>,
    },
    /// A parameter is NaN or infinite.
    NotFinite {
        /// The parameter.
        param: FilterParam,
        /// The offending value.
        value: f64,
    },
    /// A parameter was given that the named filter does not take.
    Unused {
        /// The parameter.
        param: FilterParam,
        /// The filter named.
        filter: String,
    },
    /// A parameter lies outside its documented range.
    OutOfRange {
        /// The parameter.
        param: FilterParam,
        /// The offending value.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
}

/// The windows `--window` (and the window-named filters) accept.
pub const WINDOWS: &[&str] = &["lanczos", "hann", "hamming", "blackman", "kaiser", "welch", "jinc"];

impl FilterError {
    /// The message, with parameter and filter names spelled as `spelling`
    /// spells them.
    pub fn spelled(&self, spelling: Spelling) -> String {
        let suggest = |n: &Option<&str>| n.map_or(String::new(), |n| format!("; did you mean '{n}'?"));
        match self {
            FilterError::UnknownFilter { name, nearest } => {
                format!("unknown filter '{name}'{} ({})", suggest(nearest), spelling.list())
            }
            FilterError::UnknownWindow { name, nearest } => {
                format!("unknown window '{name}'{} (expected one of {})", suggest(nearest), WINDOWS.join(", "))
            }
            FilterError::NotFinite { param, value } => {
                format!("filter parameter {} must be finite, got {value}", spelling.param(*param))
            }
            FilterError::Unused { param, filter } => {
                format!("{} does not apply to {}", spelling.param(*param), spelling.filter(filter))
            }
            FilterError::OutOfRange { param, value, expected } => {
                format!("filter parameter {} = {value} is out of range: expected {expected}", spelling.param(*param))
            }
        }
    }
}

impl fmt::Display for FilterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.spelled(Spelling::Keywords))
    }
}

impl std::error::Error for FilterError {}

/// The window applied to a sinc, defined on `t = x / lobes ∈ [−1, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Window {
    /// `sinc(t)`: Lanczos.
    Lanczos,
    /// `0.5 + 0.5·cos(πt)`.
    Hann,
    /// `0.54 + 0.46·cos(πt)`.
    Hamming,
    /// `0.42 + 0.5·cos(πt) + 0.08·cos(2πt)`.
    Blackman,
    /// `I₀(β·√(1 − t²)) / I₀(β)`.
    Kaiser {
        /// Shape parameter β ≥ 0; 0 is a rectangular window.
        beta: f64,
    },
    /// `1 − t²`.
    Welch,
    /// `jinc(z₁·t)`, z₁ the first zero of jinc: the window of EWA Lanczos,
    /// whose main lobe spans the kernel (libplacebo, ImageMagick).
    Jinc,
}

impl Window {
    /// Default Kaiser β (ImageMagick's choice; a good ringing/blur balance).
    pub const DEFAULT_KAISER_BETA: f64 = 6.5;

    /// Parses a window name; `beta` is used by kaiser only.
    pub fn parse(name: &str, beta: Option<f64>) -> Result<Window, FilterError> {
        Ok(match name.to_ascii_lowercase().as_str() {
            "lanczos" | "sinc" => Window::Lanczos,
            "hann" | "hanning" => Window::Hann,
            "hamming" => Window::Hamming,
            "blackman" => Window::Blackman,
            "kaiser" => Window::Kaiser { beta: beta.unwrap_or(Self::DEFAULT_KAISER_BETA) },
            "welch" => Window::Welch,
            "jinc" => Window::Jinc,
            _ => {
                return Err(FilterError::UnknownWindow {
                    name: name.to_string(),
                    nearest: crate::names::nearest(
                        name,
                        WINDOWS.iter().chain(WINDOW_ALIASES.iter().map(|(a, _)| a)).copied(),
                    ),
                })
            }
        })
    }

    /// The window's name as the CLI spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Window::Lanczos => "lanczos",
            Window::Hann => "hann",
            Window::Hamming => "hamming",
            Window::Blackman => "blackman",
            Window::Kaiser { .. } => "kaiser",
            Window::Welch => "welch",
            Window::Jinc => "jinc",
        }
    }

    /// Evaluates the window at `t ∈ [−1, 1]` (callers guarantee the range).
    pub fn eval(&self, t: f64) -> f64 {
        match *self {
            Window::Lanczos => sinc(t),
            Window::Hann => 0.5 + 0.5 * cos_pi(t),
            Window::Hamming => 0.54 + 0.46 * cos_pi(t),
            Window::Blackman => 0.42 + 0.5 * cos_pi(t) + 0.08 * cos_pi(2.0 * t),
            Window::Kaiser { beta } => {
                let s = (1.0 - t * t).max(0.0).sqrt();
                // Ratio of exponentially scaled Bessel functions: stays finite
                // for any β where I₀(β) alone would overflow.
                bessel_i0_scaled(beta * s) / bessel_i0_scaled(beta) * (beta * (s - 1.0)).exp()
            }
            Window::Welch => 1.0 - t * t,
            Window::Jinc => jinc(t * jinc_zero(1)),
        }
    }
}

/// A 1-D filter kernel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Filter {
    /// Mitchell–Netravali cubic with parameters (B, C); support 2.
    Cubic {
        /// Blur parameter B.
        b: f64,
        /// Ringing parameter C.
        c: f64,
    },
    /// `sinc(x)` cut off at `|x| = lobes`.
    Sinc {
        /// Number of lobes on each side (support radius).
        lobes: u32,
    },
    /// `sinc(x)·w(x/lobes)` for `|x| < lobes`.
    WindowedSinc {
        /// The window.
        window: Window,
        /// Number of lobes on each side (support radius).
        lobes: u32,
    },
    /// 1 on `[−½, ½)`: area average when downscaling, nearest when upscaling.
    Box,
    /// Point sampling: the input pixel under each output centre, at every
    /// scale (the box, never widened), so that every output value is one
    /// of the input's: labels and masks keep their values (Pillow's
    /// NEAREST, ImageMagick's Point).
    Nearest,
    /// `1 − |x|` (tent, bilinear); support 1.
    Triangle,
    /// `exp(−x²/2σ²)` cut off at 4σ.
    Gaussian {
        /// Standard deviation in pixels.
        sigma: f64,
    },
    /// `jinc(x)`, windowed by `w(x/R)` when a window is given, cut off at
    /// its `lobes`-th zero `R` (3.2383 for three): the polar filters' kernel.
    Jinc {
        /// The window, if any (jinc for EWA Lanczos, lanczos (sinc) for
        /// EWA ginseng).
        window: Option<Window>,
        /// Number of lobes on each side: the radius is that zero of jinc.
        lobes: u32,
    },
    /// John Costella's Magic Kernel Sharp: a piecewise quadratic, the magic
    /// kernel with its sharpening step folded in (pica's default).
    MagicKernelSharp(MagicKernel),
}

/// The versions of [`Filter::MagicKernelSharp`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MagicKernel {
    /// The 2013 kernel, support 2.5 (pica's `mks2013`).
    Y2013,
    /// The 2021 kernel, support 4.5: flatter in the passband.
    Y2021,
}

/// Magic Kernel Sharp 2013 at |x| (John Costella's "Magic Kernel"; pica's `mks2013`).
fn mks2013(x: f64) -> f64 {
    let x = x.abs();
    if x <= 0.5 {
        17.0 / 16.0 - 7.0 / 4.0 * x * x
    } else if x <= 1.5 {
        (1.0 - x) * (7.0 / 4.0 - x)
    } else if x < 2.5 {
        -(x - 2.5) * (x - 2.5) / 8.0
    } else {
        0.0
    }
}

/// Magic Kernel Sharp 2021 at |x| (John Costella's "Magic Kernel", 2021).
fn mks2021(x: f64) -> f64 {
    let x = x.abs();
    if x <= 0.5 {
        577.0 / 576.0 - 239.0 / 144.0 * x * x
    } else if x <= 1.5 {
        (140.0 * x * x - 379.0 * x + 239.0) / 144.0
    } else if x <= 2.5 {
        -(24.0 * x * x - 113.0 * x + 130.0) / 144.0
    } else if x <= 3.5 {
        (4.0 * x * x - 27.0 * x + 45.0) / 144.0
    } else if x < 4.5 {
        -(2.0 * x - 9.0) * (2.0 * x - 9.0) / 1152.0
    } else {
        0.0
    }
}

/// Robidoux's cubic: the B, C on B + 2C = 1 that makes the filter exact on
/// a linear gradient under EWA (Nicolas Robidoux, via ImageMagick).
pub fn robidoux_bc() -> (f64, f64) {
    let s2 = 2f64.sqrt();
    (12.0 / (19.0 + 9.0 * s2), 113.0 / (58.0 + 216.0 * s2))
}

/// Robidoux's sharpened cubic.
pub fn robidoux_sharp_bc() -> (f64, f64) {
    let s2 = 2f64.sqrt();
    (6.0 / (13.0 + 7.0 * s2), 7.0 / (2.0 + 12.0 * s2))
}

/// Optional parameters that refine a named filter (the CLI's `--b --c --a
/// --lobes --window --beta --sigma`). `None` means "the filter's default".
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FilterParams {
    /// Cubic B.
    pub b: Option<f64>,
    /// Cubic C.
    pub c: Option<f64>,
    /// Keys' a (B = 0, C = −a).
    pub a: Option<f64>,
    /// Sinc lobes.
    pub lobes: Option<i64>,
    /// Window name for `windowed`.
    pub window: Option<String>,
    /// Kaiser β.
    pub beta: Option<f64>,
    /// Gaussian σ.
    pub sigma: Option<f64>,
    /// Kernel blur ([`crate::kernel::Shape::blur`]).
    pub blur: Option<f64>,
    /// Kernel taper ([`crate::kernel::Shape::taper`]).
    pub taper: Option<f64>,
    /// Kernel clamp ([`crate::kernel::Shape::clamp`]).
    pub clamp: Option<f64>,
    /// Run the kernel radially ([`crate::kernel::Geometry::Polar`]).
    pub polar: bool,
}

/// The largest lobe count accepted: 64 lobes already means 128 taps per
/// output pixel at scale 1, far past any useful sharpness.
pub const MAX_LOBES: i64 = 64;

fn finite(param: FilterParam, v: f64) -> Result<f64, FilterError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(FilterError::NotFinite { param, value: v })
    }
}

impl Filter {
    /// Mitchell–Netravali (1/3, 1/3).
    pub const MITCHELL: Filter = Filter::Cubic { b: 1.0 / 3.0, c: 1.0 / 3.0 };
    /// Catmull-Rom (0, 1/2).
    pub const CATMULL_ROM: Filter = Filter::Cubic { b: 0.0, c: 0.5 };
    /// Cubic B-spline (1, 0).
    pub const BSPLINE: Filter = Filter::Cubic { b: 1.0, c: 0.0 };
    /// Hermite (0, 0).
    pub const HERMITE: Filter = Filter::Cubic { b: 0.0, c: 0.0 };
    /// Lanczos with 3 lobes.
    pub const LANCZOS3: Filter = Filter::WindowedSinc { window: Window::Lanczos, lobes: 3 };

    /// Keys' cubic convolution with parameter `a` (B = 0, C = −a).
    pub fn keys(a: f64) -> Filter {
        Filter::Cubic { b: 0.0, c: -a }
    }

    /// The filter that `name` (or, when none is named, what the parameters
    /// imply: cubic for B or C, keys for a, windowed for a window; else
    /// `default`) and `p` describe, refusing a parameter the filter does
    /// not take: one rule for the CLI and the Python API.
    pub fn resolve(name: Option<&str>, p: &FilterParams, default: &str) -> Result<Filter, FilterError> {
        let name = match name {
            Some(n) => n.to_string(),
            None if p.b.is_some() || p.c.is_some() => "cubic".into(),
            None if p.a.is_some() => "keys".into(),
            None if p.window.is_some() => "windowed".into(),
            None => default.into(),
        };
        let f = Filter::from_name(&name, p)?;
        let unused = |param: FilterParam, given: bool, used: bool| -> Result<(), FilterError> {
            if given && !used {
                Err(FilterError::Unused { param, filter: name.clone() })
            } else {
                Ok(())
            }
        };
        let lname = name.to_ascii_lowercase();
        let is_cubic_bc = matches!(lname.as_str(), "cubic" | "bicubic");
        unused(FilterParam::B, p.b.is_some(), is_cubic_bc)?;
        unused(FilterParam::C, p.c.is_some(), is_cubic_bc)?;
        unused(FilterParam::A, p.a.is_some(), lname == "keys")?;
        unused(
            FilterParam::Lobes,
            p.lobes.is_some(),
            matches!(f, Filter::Sinc { .. } | Filter::WindowedSinc { .. } | Filter::Jinc { .. }),
        )?;
        unused(
            FilterParam::Window,
            p.window.is_some(),
            matches!(lname.as_str(), "windowed" | "windowed-sinc" | "jinc"),
        )?;
        unused(
            FilterParam::Beta,
            p.beta.is_some(),
            matches!(
                f,
                Filter::WindowedSinc { window: Window::Kaiser { .. }, .. }
                    | Filter::Jinc { window: Some(Window::Kaiser { .. }), .. }
            ),
        )?;
        unused(FilterParam::Sigma, p.sigma.is_some(), matches!(f, Filter::Gaussian { .. }))?;
        Ok(f)
    }

    /// Builds a filter from its CLI name and optional parameters, checking
    /// every value. Parameters a filter does not use are ignored here
    /// ([`Filter::resolve`] rejects them).
    ///
    /// ```
    /// use nyquist::filter::{Filter, FilterParams};
    /// let k = Filter::from_name("keys", &FilterParams { a: Some(-0.75), ..Default::default() }).unwrap();
    /// assert_eq!(k, Filter::Cubic { b: 0.0, c: 0.75 });
    /// assert!(Filter::from_name("lanczos", &FilterParams { lobes: Some(0), ..Default::default() }).is_err());
    /// ```
    pub fn from_name(name: &str, p: &FilterParams) -> Result<Filter, FilterError> {
        let lname = name.to_ascii_lowercase();
        let lobes = |default: i64| -> Result<u32, FilterError> {
            let n = p.lobes.unwrap_or(default);
            if !(1..=MAX_LOBES).contains(&n) {
                return Err(FilterError::OutOfRange {
                    param: FilterParam::Lobes,
                    value: n as f64,
                    expected: "an integer from 1 to 64",
                });
            }
            Ok(n as u32)
        };
        let beta = p.beta.map(|b| finite(FilterParam::Beta, b)).transpose()?;
        if let Some(b) = beta {
            if !(0.0..=700.0).contains(&b) {
                return Err(FilterError::OutOfRange {
                    param: FilterParam::Beta, value: b, expected: "0 ≤ β ≤ 700"
                });
            }
        }
        let windowed = |w: Window, default_lobes: i64| -> Result<Filter, FilterError> {
            Ok(Filter::WindowedSinc { window: w, lobes: lobes(default_lobes)? })
        };
        let f = match lname.as_str() {
            "cubic" => {
                let b = finite(FilterParam::B, p.b.unwrap_or(1.0 / 3.0))?;
                let c = finite(FilterParam::C, p.c.unwrap_or(1.0 / 3.0))?;
                Filter::Cubic { b, c }
            }
            "bspline" | "b-spline" => Filter::BSPLINE,
            "hermite" => Filter::HERMITE,
            "catmull-rom" | "catmullrom" | "catrom" => Filter::CATMULL_ROM,
            "mitchell" => Filter::MITCHELL,
            "robidoux" => {
                let (b, c) = robidoux_bc();
                Filter::Cubic { b, c }
            }
            "robidoux-sharp" | "robidouxsharp" => {
                let (b, c) = robidoux_sharp_bc();
                Filter::Cubic { b, c }
            }
            "keys" => Filter::keys(finite(FilterParam::A, p.a.unwrap_or(-0.5))?),
            "sinc" => Filter::Sinc { lobes: lobes(3)? },
            "windowed" | "windowed-sinc" => {
                let w = Window::parse(p.window.as_deref().unwrap_or("lanczos"), beta)?;
                windowed(w, 3)?
            }
            "lanczos" => windowed(Window::Lanczos, 3)?,
            "lanczos2" | "lanczos3" | "lanczos4" => {
                let n = i64::from(lname.as_bytes()[7] - b'0');
                if p.lobes.is_some_and(|l| l != n) {
                    return Err(FilterError::OutOfRange {
                        param: FilterParam::Lobes,
                        value: p.lobes.unwrap_or(n) as f64,
                        expected: "nothing, or the lobe count in the name (lanczos takes any lobe count)",
                    });
                }
                Filter::WindowedSinc { window: Window::Lanczos, lobes: n as u32 }
            }
            "hann" | "hanning" | "hamming" | "blackman" | "welch" | "kaiser" => {
                windowed(Window::parse(&lname, beta)?, 3)?
            }
            "box" => Filter::Box,
            "nearest" | "point" => Filter::Nearest,
            "triangle" | "linear" | "bilinear" | "tent" => Filter::Triangle,
            "gaussian" => {
                let sigma = finite(FilterParam::Sigma, p.sigma.unwrap_or(0.5))?;
                if !(0.05..=1000.0).contains(&sigma) {
                    return Err(FilterError::OutOfRange {
                        param: FilterParam::Sigma,
                        value: sigma,
                        expected: "0.05 ≤ σ ≤ 1000",
                    });
                }
                Filter::Gaussian { sigma }
            }
            "jinc" => {
                let window = p.window.as_deref().map(|w| Window::parse(w, beta)).transpose()?;
                Filter::Jinc { window, lobes: lobes(3)? }
            }
            "ginseng" => windowed(Window::Jinc, 3)?,
            "mks2013" | "magic-kernel-sharp-2013" => Filter::MagicKernelSharp(MagicKernel::Y2013),
            "mks2021" | "magic-kernel-sharp-2021" => Filter::MagicKernelSharp(MagicKernel::Y2021),
            _ => return Err(FilterError::UnknownFilter { name: name.to_string(), nearest: nearest_filter(name) }),
        };
        Ok(f)
    }

    /// Whether the kernel is widened by the downscale ratio (every filter
    /// but [`Filter::Nearest`], which samples one pixel at any scale).
    pub fn widens(&self) -> bool {
        *self != Filter::Nearest
    }

    /// Support radius `R`: `k(x) = 0` for `|x| ≥ R`.
    pub fn support(&self) -> f64 {
        match *self {
            Filter::Cubic { .. } => 2.0,
            Filter::Sinc { lobes } | Filter::WindowedSinc { lobes, .. } => f64::from(lobes),
            Filter::Box | Filter::Nearest => 0.5,
            Filter::Triangle => 1.0,
            Filter::Gaussian { sigma } => 4.0 * sigma,
            Filter::Jinc { lobes, .. } => jinc_zero(lobes),
            Filter::MagicKernelSharp(MagicKernel::Y2013) => 2.5,
            Filter::MagicKernelSharp(MagicKernel::Y2021) => 4.5,
        }
    }

    /// Evaluates the kernel at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        match *self {
            Filter::Cubic { b, c } => cubic(b, c, x),
            Filter::Sinc { lobes } => {
                if x.abs() < f64::from(lobes) {
                    sinc(x)
                } else {
                    0.0
                }
            }
            Filter::WindowedSinc { window, lobes } => {
                let n = f64::from(lobes);
                if x.abs() < n {
                    sinc(x) * window.eval(x / n)
                } else {
                    0.0
                }
            }
            // Half-open so that abutting boxes never count a sample twice.
            Filter::Box | Filter::Nearest => {
                if (-0.5..0.5).contains(&x) {
                    1.0
                } else {
                    0.0
                }
            }
            Filter::Triangle => (1.0 - x.abs()).max(0.0),
            Filter::Gaussian { sigma } => {
                if x.abs() < 4.0 * sigma {
                    (-x * x / (2.0 * sigma * sigma)).exp()
                } else {
                    0.0
                }
            }
            Filter::Jinc { window, lobes } => {
                let r = jinc_zero(lobes);
                if x.abs() < r {
                    jinc(x) * window.map_or(1.0, |w| w.eval(x / r))
                } else {
                    0.0
                }
            }
            Filter::MagicKernelSharp(MagicKernel::Y2013) => mks2013(x),
            Filter::MagicKernelSharp(MagicKernel::Y2021) => mks2021(x),
        }
    }

    /// The window of a windowed kernel: the factor that libplacebo's taper
    /// leaves unstretched ([`crate::kernel::Kernel::eval`]).
    pub fn window(&self) -> Option<Window> {
        match *self {
            Filter::WindowedSinc { window, .. } => Some(window),
            Filter::Jinc { window, .. } => window,
            _ => None,
        }
    }

    /// The kernel without its [window](Self::window) at `x`, 0 outside the
    /// support: `eval(x) = unwindowed(x) · window(x / support)`.
    pub fn unwindowed(&self, x: f64) -> f64 {
        let inside = x.abs() < self.support();
        match *self {
            Filter::WindowedSinc { .. } if inside => sinc(x),
            Filter::Jinc { .. } if inside => jinc(x),
            Filter::WindowedSinc { .. } | Filter::Jinc { .. } => 0.0,
            _ => self.eval(x),
        }
    }

    /// `k(0) = 1` and `k(n) = 0` for every other integer n: the filter
    /// reproduces its samples at scale 1 (up to the row normalisation).
    pub fn is_interpolating(&self) -> bool {
        match *self {
            Filter::Cubic { b, .. } => b == 0.0,
            Filter::Sinc { .. } | Filter::WindowedSinc { .. } | Filter::Box | Filter::Nearest | Filter::Triangle => {
                true
            }
            Filter::Gaussian { .. } | Filter::Jinc { .. } | Filter::MagicKernelSharp(_) => false,
        }
    }

    /// A short canonical name, for messages and file names.
    pub fn label(&self) -> String {
        match *self {
            Filter::Cubic { b, c } => format!("cubic(B={},C={})", short(b), short(c)),
            Filter::Sinc { lobes } => format!("sinc{lobes}"),
            Filter::WindowedSinc { window: Window::Lanczos, lobes } => format!("lanczos{lobes}"),
            Filter::WindowedSinc { window: Window::Kaiser { beta }, lobes } => {
                format!("kaiser{lobes}(β={})", short(beta))
            }
            Filter::WindowedSinc { window: Window::Jinc, lobes } => format!("ginseng{lobes}"),
            Filter::WindowedSinc { window, lobes } => format!("{}{lobes}", window.name()),
            Filter::Box => "box".into(),
            Filter::Nearest => "nearest".into(),
            Filter::Triangle => "triangle".into(),
            Filter::Gaussian { sigma } => format!("gaussian(σ={})", short(sigma)),
            Filter::Jinc { window: None, lobes } => format!("jinc{lobes}"),
            Filter::Jinc { window: Some(Window::Lanczos), lobes } => format!("jinc-sinc{lobes}"),
            Filter::Jinc { window: Some(Window::Jinc), lobes } => format!("jinc-jinc{lobes}"),
            Filter::Jinc { window: Some(w), lobes } => format!("jinc-{}{lobes}", w.name()),
            Filter::MagicKernelSharp(MagicKernel::Y2013) => "mks2013".into(),
            Filter::MagicKernelSharp(MagicKernel::Y2021) => "mks2021".into(),
        }
    }
}

/// A parameter value in a few characters: 4 decimals, or an exponent when
/// it is huge or tiny.
pub(crate) fn short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e6).contains(&v.abs()) {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.3e}")
    }
}

impl fmt::Display for Filter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.label())
    }
}

/// The Mitchell–Netravali cubic, in Horner form (docs/theory.md, "The cubic family").
pub fn cubic(b: f64, c: f64, x: f64) -> f64 {
    let x = x.abs();
    if x < 1.0 {
        (((12.0 - 9.0 * b - 6.0 * c) * x + (-18.0 + 12.0 * b + 6.0 * c)) * x * x + (6.0 - 2.0 * b)) / 6.0
    } else if x < 2.0 {
        ((((-b - 6.0 * c) * x + (6.0 * b + 30.0 * c)) * x + (-12.0 * b - 48.0 * c)) * x + (8.0 * b + 24.0 * c)) / 6.0
    } else {
        0.0
    }
}
