//! The keywords every resize takes, parsed once into the CLI's options,
//! with its defaults and its rules (one filter resolution for both).

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use nyquist::filter::{Filter, FilterParams};
use nyquist::image_io::{Light, PngCompression};
use nyquist::{EdgeMode, ResizeOptions, SizeRequest};

/// Keywords of every resize.
const RESIZE_KEYS: &[&str] = &[
    "width",
    "height",
    "scale",
    "fit",
    "filter",
    "b",
    "c",
    "a",
    "lobes",
    "window",
    "beta",
    "sigma",
    "edge",
    "light",
    "only_shrink",
];
/// Keywords of the file functions only.
const FILE_KEYS: &[&str] = &["quality", "png_compression", "exact_decode"];

/// A CLI message in Python's words: `--b` is the keyword `b`, `--filter
/// X` is `filter=X`.
pub fn pythonic(message: &str) -> String {
    message.replace("--filter ", "filter=").replace("--", "")
}

fn value_error(message: String) -> PyErr {
    PyValueError::new_err(message)
}

fn get<'py, T: FromPyObjectOwned<'py>>(
    kwargs: Option<&Bound<'py, PyDict>>,
    key: &str,
    what: &str,
) -> PyResult<Option<T>> {
    let Some(v) = kwargs.map(|k| k.get_item(key)).transpose()?.flatten() else { return Ok(None) };
    if v.is_none() {
        return Ok(None);
    }
    v.extract::<T>().map(Some).map_err(|_| {
        let shown = v.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
        value_error(format!("{key} must be {what}, got {shown}"))
    })
}

/// A side: an integer of at least 1 (a bool is not a side).
fn side<'py>(kwargs: Option<&Bound<'py, PyDict>>, key: &str) -> PyResult<Option<usize>> {
    if let Some(v) = kwargs.map(|k| k.get_item(key)).transpose()?.flatten() {
        if v.is_instance_of::<pyo3::types::PyBool>() {
            return Err(value_error(format!("{key} must be a positive integer, got {v}")));
        }
    }
    match get::<i64>(kwargs, key, "a positive integer")? {
        Some(n) if n >= 1 => usize::try_from(n).map(Some).map_err(|_| value_error(format!("{key} is too large"))),
        Some(n) => Err(value_error(format!("{key} must be a positive integer, got {n}"))),
        None => Ok(None),
    }
}

/// The filter named `name` with its defaults (the zone plate's pixel
/// filter).
pub fn filter_named(name: &str) -> PyResult<Filter> {
    Filter::from_name(name, &FilterParams::default()).map_err(|e| value_error(pythonic(&e.to_string())))
}

/// Reads `kwargs` into the options `nyquist resize` would build; `file`
/// allows the encoders' keywords.
pub fn resize_options(kwargs: Option<&Bound<'_, PyDict>>, file: bool) -> PyResult<ResizeOptions> {
    if let Some(k) = kwargs {
        for key in k.keys() {
            let key: String = key.extract()?;
            if !(RESIZE_KEYS.contains(&key.as_str()) || file && FILE_KEYS.contains(&key.as_str())) {
                return Err(PyTypeError::new_err(format!("unexpected keyword argument '{key}'")));
            }
        }
    }
    let (width, height) = (side(kwargs, "width")?, side(kwargs, "height")?);
    let scale = get::<f64>(kwargs, "scale", "a positive number")?;
    let fit = get::<(i64, i64)>(kwargs, "fit", "a (width, height) pair of positive integers")?;
    let size = match (width, height, scale, fit) {
        (Some(w), Some(h), None, None) => SizeRequest::Both(w, h),
        (Some(w), None, None, None) => SizeRequest::Width(w),
        (None, Some(h), None, None) => SizeRequest::Height(h),
        (None, None, Some(s), None) if s.is_finite() && s > 0.0 => SizeRequest::Scale(s),
        (None, None, Some(s), None) => return Err(value_error(format!("scale must be a positive number, got {s}"))),
        (None, None, None, Some((w, h))) if w >= 1 && h >= 1 => SizeRequest::Fit(w as usize, h as usize),
        (None, None, None, Some((w, h))) => {
            return Err(value_error(format!("fit must be a (width, height) pair of positive integers, got ({w}, {h})")))
        }
        (None, None, None, None) => {
            return Err(value_error("give the output size: width=, height=, both, scale= or fit=(w, h)".into()))
        }
        _ => {
            return Err(value_error(
                "give width= and/or height=, or scale=, or fit=: not more than one of these".into(),
            ))
        }
    };
    let params = FilterParams {
        b: get(kwargs, "b", "a number")?,
        c: get(kwargs, "c", "a number")?,
        a: get(kwargs, "a", "a number")?,
        lobes: get(kwargs, "lobes", "an integer")?,
        window: get(kwargs, "window", "a window name")?,
        beta: get(kwargs, "beta", "a number")?,
        sigma: get(kwargs, "sigma", "a number")?,
    };
    let name: Option<String> = get(kwargs, "filter", "a filter name (nyquist.filters() lists them)")?;
    let filter =
        Filter::resolve(name.as_deref(), &params, "mitchell").map_err(|e| value_error(pythonic(&e.to_string())))?;
    let edge = match get::<String>(kwargs, "edge", "an edge mode name")? {
        None => EdgeMode::default(),
        Some(e) => EdgeMode::parse(&e)
            .ok_or_else(|| value_error(format!("edge must be renormalise, clamp, reflect, wrap or zero, got '{e}'")))?,
    };
    let light = match get::<String>(kwargs, "light", "linear or srgb")?.as_deref() {
        None | Some("linear") => Light::Linear,
        Some("srgb") => Light::Srgb,
        Some(other) => return Err(value_error(format!("light must be linear or srgb, got '{other}'"))),
    };
    let mut resize = ResizeOptions::new(size).filter(filter).edge(edge).light(light);
    resize.only_shrink = get::<bool>(kwargs, "only_shrink", "True or False")?.unwrap_or(false);
    if let Some(q) = get::<i64>(kwargs, "quality", "an integer from 1 to 100")? {
        resize.jpeg_quality = u8::try_from(q)
            .ok()
            .filter(|q| (1..=100).contains(q))
            .ok_or_else(|| value_error(format!("quality must be 1 to 100, got {q}")))?;
    }
    if let Some(p) = get::<String>(kwargs, "png_compression", "fast, default or best")? {
        resize.png_compression = match p.as_str() {
            "fast" => PngCompression::Fast,
            "default" => PngCompression::Default,
            "best" => PngCompression::Best,
            other => return Err(value_error(format!("png_compression must be fast, default or best, got '{other}'"))),
        };
    }
    resize.exact_decode = get::<bool>(kwargs, "exact_decode", "True or False")?.unwrap_or(false);
    Ok(resize)
}
