//! The command's spellings of a size: `--size`, `--fit`/`--fill` boxes and
//! `--scale`, parsed into the library's [`SizeRequest`] values (Python
//! passes tuples and numbers, so these words are the command's alone).

use nyquist::SizeRequest;

/// Parses the CLI's `--size`: `WxH` (exact), `W` or `Wx` (the width),
/// `xH` (the height), each optionally followed by `>` (shrink only) or
/// `!` (exact, as ImageMagick writes it). Returns the request and
/// whether `>` was given.
pub fn parse_size(s: &str) -> Result<(SizeRequest, bool), String> {
    let t = s.trim();
    let (t, only_shrink) = match t.strip_suffix('>') {
        Some(rest) => (rest, true),
        None => (t.strip_suffix('!').unwrap_or(t), false),
    };
    let side = |v: &str, what: &str| -> Result<usize, String> {
        v.trim().parse::<usize>().map_err(|_| format!("{what} must be a positive integer, got '{}'", v.trim()))
    };
    let request = match t.split_once(['x', 'X']) {
        None => SizeRequest::Width(side(t, "--size W")?),
        Some((w, h)) if h.trim().is_empty() => SizeRequest::Width(side(w, "--size Wx: W")?),
        Some((w, h)) if w.trim().is_empty() => SizeRequest::Height(side(h, "--size xH: H")?),
        Some((w, h)) => SizeRequest::Both(side(w, "--size WxH: W")?, side(h, "--size WxH: H")?),
    };
    Ok((request, only_shrink))
}

/// Parses a box, `WxH` or `N` (a square), for `--fit` and `--fill`.
pub fn parse_box(s: &str, flag: &str) -> Result<(usize, usize), String> {
    let side = |v: &str| -> Result<usize, String> {
        v.trim()
            .parse::<usize>()
            .map_err(|_| format!("{flag} expects WxH or N with positive integers, got '{}'", s.trim()))
    };
    match s.trim().split_once(['x', 'X']) {
        None => side(s).map(|n| (n, n)),
        Some((w, h)) => Ok((side(w)?, side(h)?)),
    }
}

/// Parses `--scale`: a factor (`0.5`) or a percentage (`50%`).
pub fn parse_scale(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map(|p| p / 100.0),
        None => t.parse::<f64>(),
    };
    match v {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("--scale must be a positive number or percentage (0.5 or 50%), got '{t}'")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_forms_parse_as_imagemagick_writes_them_and_errors_name_the_flag() {
        let p = |s| parse_size(s);
        assert_eq!(p("256x128"), Ok((SizeRequest::Both(256, 128), false)));
        assert_eq!(p("256"), Ok((SizeRequest::Width(256), false)));
        assert_eq!(p("256x"), Ok((SizeRequest::Width(256), false)));
        assert_eq!(p("x90"), Ok((SizeRequest::Height(90), false)));
        assert_eq!(p("256x256>"), Ok((SizeRequest::Both(256, 256), true)));
        assert_eq!(p("64X64!"), Ok((SizeRequest::Both(64, 64), false)));
        assert!(p("-5x3").unwrap_err().contains("--size WxH: W must be a positive integer, got '-5'"));
        assert!(p("abc").is_err() && p("").is_err() && p("x").is_err());
        assert_eq!(parse_box("300", "--fit"), Ok((300, 300)));
        assert_eq!(parse_box("300x200", "--fill"), Ok((300, 200)));
        assert!(parse_box("3x", "--fit").unwrap_err().starts_with("--fit expects WxH or N"));
        assert_eq!(parse_scale("50%"), Ok(0.5));
        assert_eq!(parse_scale(" 2.5 "), Ok(2.5));
        for bad in ["0", "-1", "nan", "inf", "%", "x%"] {
            assert!(parse_scale(bad).is_err(), "{bad}");
        }
    }
}
