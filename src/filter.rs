//! Reconstruction and pixel filters as small value types.
//!
//! Every filter is a 1-D, even kernel `k(x)` with a finite support radius `R`
//! (`k(x) = 0` for `|x| ≥ R`). Separable 2-D filtering uses `k(x)·k(y)`.
//! Everything here is f64: the GPU never evaluates these functions, it reads
//! tables built from them (see [`crate::weights`]).

use std::f64::consts::PI;
use std::fmt;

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
pub const WINDOWS: &[&str] = &["lanczos", "hann", "hamming", "blackman", "kaiser", "welch"];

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
}

/// The largest lobe count accepted: 64 lobes already means 128 taps per
/// output pixel at scale 1, far past any useful sharpness.
pub const MAX_LOBES: i64 = 64;

/// One row of the filter table printed by `nyquist filters`.
#[derive(Debug, Clone)]
pub struct FilterInfo {
    /// Name accepted by `--filter`.
    pub name: &'static str,
    /// Parameters it accepts, each with its value in words and default.
    pub params: &'static [(FilterParam, &'static str)],
    /// What it is.
    pub about: &'static str,
}

impl FilterInfo {
    /// The parameters as `spelling` writes them: `--lobes N (default 3)`
    /// for the command line, `lobes=N (default 3)` for keywords.
    pub fn params_spelled(&self, spelling: Spelling) -> String {
        let one = |(p, v): &(FilterParam, &str)| match spelling {
            Spelling::Flags => format!("{} {v}", p.flag()),
            Spelling::Keywords => format!("{}={v}", p.keyword()),
        };
        self.params.iter().map(one).collect::<Vec<_>>().join(" ")
    }
}

/// Every name `--filter` accepts.
pub const FILTERS: &[FilterInfo] = &[
    FilterInfo {
        name: "cubic",
        params: &[(FilterParam::B, "B (default 1/3)"), (FilterParam::C, "C (default 1/3)")],
        about: "Mitchell–Netravali (B, C) cubic",
    },
    FilterInfo { name: "bspline", params: &[], about: "cubic B=1, C=0: positive, smooth, blurry" },
    FilterInfo { name: "hermite", params: &[], about: "cubic B=0, C=0" },
    FilterInfo {
        name: "catmull-rom",
        params: &[],
        about: "cubic B=0, C=1/2: interpolating (Pillow BICUBIC, Keys a=-0.5)",
    },
    FilterInfo { name: "mitchell", params: &[], about: "cubic B=1/3, C=1/3: the recommended compromise" },
    FilterInfo { name: "robidoux", params: &[], about: "cubic B=12/(19+9√2), C=113/(58+216√2)" },
    FilterInfo { name: "robidoux-sharp", params: &[], about: "cubic B=6/(13+7√2), C=7/(2+12√2)" },
    FilterInfo {
        name: "keys",
        params: &[(FilterParam::A, "A (default -0.5)")],
        about: "cubic B=0, C=-a (OpenCV: a=-0.75)",
    },
    FilterInfo {
        name: "sinc",
        params: &[(FilterParam::Lobes, "N (default 3)")],
        about: "truncated sinc: sharp, rings",
    },
    FilterInfo {
        name: "windowed",
        params: &[(FilterParam::Window, "W"), (FilterParam::Lobes, "N (default 3)"), (FilterParam::Beta, "β (kaiser)")],
        about: "windowed sinc; W is lanczos, hann, hamming, blackman, kaiser, welch",
    },
    FilterInfo { name: "lanczos", params: &[(FilterParam::Lobes, "N (default 3)")], about: "sinc(x)·sinc(x/N)" },
    FilterInfo { name: "lanczos2, lanczos3, lanczos4", params: &[], about: "lanczos with 2, 3 or 4 lobes" },
    FilterInfo {
        name: "hann, hamming, blackman, welch",
        params: &[(FilterParam::Lobes, "N (default 3)")],
        about: "sinc with that window",
    },
    FilterInfo {
        name: "kaiser",
        params: &[(FilterParam::Beta, "β (default 6.5)"), (FilterParam::Lobes, "N (default 3)")],
        about: "Kaiser-windowed sinc",
    },
    FilterInfo { name: "box", params: &[], about: "1 on [-1/2, 1/2): area average when shrinking" },
    FilterInfo { name: "nearest", params: &[], about: "point sampling: every output value is an input's" },
    FilterInfo { name: "triangle", params: &[], about: "1-|x|: bilinear" },
    FilterInfo {
        name: "gaussian",
        params: &[(FilterParam::Sigma, "σ (default 0.5)")],
        about: "exp(-x²/2σ²), cut at 4σ",
    },
];

/// Other names `--filter` accepts, as (alias, canonical name).
pub const ALIASES: &[(&str, &str)] = &[
    ("b-spline", "bspline"),
    ("catmullrom", "catmull-rom"),
    ("catrom", "catmull-rom"),
    ("robidouxsharp", "robidoux-sharp"),
    ("windowed-sinc", "windowed"),
    ("point", "nearest"),
    ("linear", "triangle"),
    ("bilinear", "triangle"),
    ("tent", "triangle"),
    ("hanning", "hann"),
];

/// Other names `--window` accepts, as (alias, canonical name).
pub const WINDOW_ALIASES: &[(&str, &str)] = &[("hanning", "hann"), ("sinc", "lanczos")];

/// The aliases of the canonical filter `name`.
pub fn aliases_of(name: &str) -> impl Iterator<Item = &'static str> + '_ {
    ALIASES.iter().filter(move |(_, n)| *n == name).map(|(a, _)| *a)
}

fn finite(param: FilterParam, v: f64) -> Result<f64, FilterError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(FilterError::NotFinite { param, value: v })
    }
}

/// Every name `--filter` accepts, canonical names and aliases alike.
pub fn filter_names() -> impl Iterator<Item = &'static str> {
    FILTERS.iter().flat_map(|f| f.name.split(", ")).chain(ALIASES.iter().map(|(a, _)| *a))
}

/// The accepted filter name nearest to a mistyped one.
fn nearest_filter(name: &str) -> Option<&'static str> {
    crate::names::nearest(name, filter_names())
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
        unused(FilterParam::Lobes, p.lobes.is_some(), matches!(f, Filter::Sinc { .. } | Filter::WindowedSinc { .. }))?;
        unused(FilterParam::Window, p.window.is_some(), matches!(lname.as_str(), "windowed" | "windowed-sinc"))?;
        unused(
            FilterParam::Beta,
            p.beta.is_some(),
            matches!(f, Filter::WindowedSinc { window: Window::Kaiser { .. }, .. }),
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
            "hann" | "hamming" | "blackman" | "welch" | "kaiser" => windowed(Window::parse(&lname, beta)?, 3)?,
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
            Filter::Gaussian { .. } => false,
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
            Filter::WindowedSinc { window, lobes } => format!("{}{lobes}", window.name()),
            Filter::Box => "box".into(),
            Filter::Nearest => "nearest".into(),
            Filter::Triangle => "triangle".into(),
            Filter::Gaussian { sigma } => format!("gaussian(σ={})", short(sigma)),
        }
    }
}

/// A parameter value in a few characters: 4 decimals, or an exponent when
/// it is huge or tiny.
fn short(v: f64) -> String {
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

/// Reduces `x` to `r ∈ [−1, 1]` with `x ≡ r (mod 2)`; exact in f64.
fn reduce_mod2(x: f64) -> f64 {
    x - 2.0 * (x * 0.5).round()
}

/// `sin(πx)`, exact zero at every integer: the argument is reduced mod 2
/// first and folded into `[−½, ½]`, so large x keeps its accuracy.
pub fn sin_pi(x: f64) -> f64 {
    let r = reduce_mod2(x);
    // sin(πr) = sin(π(1 − r)) folds [½, 1] onto [0, ½].
    let folded = if r > 0.5 {
        1.0 - r
    } else if r < -0.5 {
        -1.0 - r
    } else {
        r
    };
    (PI * folded).sin()
}

/// `cos(πx)`, with the same reduction as [`sin_pi`].
pub fn cos_pi(x: f64) -> f64 {
    let r = reduce_mod2(x).abs();
    // cos(πr) = −cos(π(1 − r)): keep the argument in [0, ½].
    if r > 0.5 {
        -(PI * (1.0 - r)).cos()
    } else {
        (PI * r).cos()
    }
}

/// `sin(πx)/(πx)`, 1 at 0. Near 0 the quotient is 0/0-like, so a Taylor
/// series is used there.
pub fn sinc(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 1e-4 {
        // 1 − (πx)²/6 + (πx)⁴/120: error below 1e-25 for |x| < 1e-4.
        let p2 = (PI * x) * (PI * x);
        1.0 - p2 / 6.0 + p2 * p2 / 120.0
    } else {
        sin_pi(x) / (PI * x)
    }
}

/// `I₀(x)·e^(−|x|)`, the exponentially scaled modified Bessel function of
/// order 0 (power series below 15, asymptotic expansion above).
pub fn bessel_i0_scaled(x: f64) -> f64 {
    let ax = x.abs();
    if ax < 15.0 {
        let q = ax * ax / 4.0;
        let mut term = 1.0;
        let mut sum = 1.0;
        let mut k = 1.0;
        while term > 1e-17 * sum {
            term *= q / (k * k);
            sum += term;
            k += 1.0;
        }
        sum * (-ax).exp()
    } else {
        // e^x/√(2πx) · Σ ((2k−1)!!)² / (k! (8x)^k)
        let mut term = 1.0;
        let mut sum = 1.0;
        for k in 1..30 {
            let kf = f64::from(k);
            let next = term * (2.0 * kf - 1.0) * (2.0 * kf - 1.0) / (kf * 8.0 * ax);
            if next.abs() > term.abs() {
                break;
            }
            term = next;
            sum += term;
            if term.abs() < 1e-17 * sum {
                break;
            }
        }
        sum / (2.0 * PI * ax).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bessel_i0_matches_known_values() {
        // I₀(1) = 1.2660658777520082, I₀(20) = 4.355828255955353e7
        assert!((bessel_i0_scaled(1.0) * 1f64.exp() - 1.266_065_877_752_008_2).abs() < 1e-14);
        let i20 = bessel_i0_scaled(20.0) * 20f64.exp();
        assert!((i20 / 4.355_828_255_955_353e7 - 1.0).abs() < 1e-12);
        let i14 = bessel_i0_scaled(14.9) * 14.9f64.exp();
        let i15 = bessel_i0_scaled(15.1) * 15.1f64.exp();
        assert!(i14 < i15 && i15 / i14 < 1.3);
    }

    #[test]
    fn sin_pi_is_exact_at_integers_and_accurate_far_out() {
        for n in -10..=10 {
            assert_eq!(sin_pi(f64::from(n)), 0.0);
        }
        assert!((sin_pi(1e6 + 0.5) - 1.0).abs() < 1e-15);
        assert!((cos_pi(1e6 + 1.0) + 1.0).abs() < 1e-15);
        assert!((sin_pi(0.25) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
    }
}
