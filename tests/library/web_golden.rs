//! The web package's planner (`web/src/planner.js`) is held to the Rust
//! weight tables by a golden file, `web/test/golden/tables.json`: the
//! tables of every separable filter name and preset over axes that shrink,
//! grow, crop, shift and cut, under every edge mode, the filter table with
//! its aliases and separable presets, and the words of the errors bad
//! options give. This test fails when the file is stale;
//! `make web-golden` (`NYQUIST_WRITE_WEB_GOLDEN=1`) rewrites it. The web
//! tests (`web/test/planner.test.mjs`) read it.

use std::fmt::Write;
use std::path::PathBuf;

use nyquist::filter::{FilterParams, Spelling, ALIASES, FILTERS};
use nyquist::kernel::{Kernel, PRESETS};
use nyquist::weights::{AxisSpec, EdgeMode, WeightTable};

/// (name, keyword parameters as JSON, parameters): every separable
/// spelling, and shaping.
fn filters() -> Vec<(String, String, FilterParams)> {
    let plain = |n: &str| (n.to_string(), "{}".to_string(), FilterParams::default());
    let mut v: Vec<_> = [
        "cubic",
        "bspline",
        "hermite",
        "catmull-rom",
        "mitchell",
        "robidoux",
        "robidoux-sharp",
        "keys",
        "sinc",
        "lanczos",
        "lanczos2",
        "lanczos3",
        "lanczos4",
        "hann",
        "hamming",
        "blackman",
        "welch",
        "kaiser",
        "box",
        "nearest",
        "triangle",
        "gaussian",
        "jinc",
        "ginseng",
        "mks2013",
        "mks2021",
        "lanczossharp",
        "lanczos2sharp",
        "mitchell-clamp",
        "catrom",
        "bilinear",
        "hanning",
    ]
    .iter()
    .map(|n| plain(n))
    .collect();
    let with = |n: &str, json: &str, p: FilterParams| (n.to_string(), json.to_string(), p);
    let d = FilterParams::default;
    v.push(with("cubic", r#"{"b":0.2,"c":0.4}"#, FilterParams { b: Some(0.2), c: Some(0.4), ..d() }));
    v.push(with("keys", r#"{"a":-0.75}"#, FilterParams { a: Some(-0.75), ..d() }));
    v.push(with("lanczos", r#"{"lobes":5}"#, FilterParams { lobes: Some(5), ..d() }));
    let win = |w: &str| Some(w.to_string());
    v.push(with(
        "windowed",
        r#"{"window":"hamming","lobes":4}"#,
        FilterParams { window: win("hamming"), lobes: Some(4), ..d() },
    ));
    v.push(with(
        "windowed",
        r#"{"window":"kaiser","beta":4.0}"#,
        FilterParams { window: win("kaiser"), beta: Some(4.0), ..d() },
    ));
    v.push(with("jinc", r#"{"window":"jinc","lobes":2}"#, FilterParams { window: win("jinc"), lobes: Some(2), ..d() }));
    v.push(with("gaussian", r#"{"sigma":0.8}"#, FilterParams { sigma: Some(0.8), ..d() }));
    v.push(with("lanczos3", r#"{"blur":1.2,"taper":0.2}"#, FilterParams { blur: Some(1.2), taper: Some(0.2), ..d() }));
    v.push(with("catmull-rom", r#"{"clamp":0.5}"#, FilterParams { clamp: Some(0.5), ..d() }));
    v
}

/// Input length, output length, crop start and length, shift, edge.
type Axis = (usize, usize, Option<(f64, f64)>, f64, EdgeMode);

fn axes() -> Vec<Axis> {
    vec![
        (40, 13, None, 0.0, EdgeMode::Renormalise),
        (9, 23, None, 0.0, EdgeMode::Clamp),
        (16, 16, None, 0.3, EdgeMode::Reflect),
        (25, 6, Some((2.5, 20.0)), 0.0, EdgeMode::Zero),
        (10, 3, Some((-1.5, 11.0)), -0.25, EdgeMode::Wrap),
        (1, 4, None, 0.0, EdgeMode::Renormalise),
    ]
}

/// Bad options and the words they give, as `{"name", "params", "error"}`.
fn errors() -> Vec<(String, String, String)> {
    let d = FilterParams::default;
    let win = |w: &str| Some(w.to_string());
    let cases: Vec<(&str, &str, FilterParams)> = vec![
        ("lanczoz", "{}", d()),
        ("mitchel", "{}", d()),
        ("windowed", r#"{"window":"hanning2"}"#, FilterParams { window: win("hanning2"), ..d() }),
        ("lanczos", r#"{"b":0.3}"#, FilterParams { b: Some(0.3), ..d() }),
        ("lanczos", r#"{"lobes":0}"#, FilterParams { lobes: Some(0), ..d() }),
        ("lanczos", r#"{"lobes":65}"#, FilterParams { lobes: Some(65), ..d() }),
        ("gaussian", r#"{"sigma":-1}"#, FilterParams { sigma: Some(-1.0), ..d() }),
        ("mitchell", r#"{"blur":0}"#, FilterParams { blur: Some(0.0), ..d() }),
        ("mitchell", r#"{"taper":2.5}"#, FilterParams { taper: Some(2.5), ..d() }),
        ("mitchell", r#"{"clamp":2}"#, FilterParams { clamp: Some(2.0), ..d() }),
        ("box", r#"{"lobes":3}"#, FilterParams { lobes: Some(3), ..d() }),
    ];
    cases
        .into_iter()
        .map(|(n, json, p)| {
            let e = Kernel::resolve(Some(n), &p, "mitchell").expect_err(&format!("{n} {json}: a bad option"));
            (n.to_string(), json.to_string(), e.to_string())
        })
        .collect()
}

/// A JSON string literal.
fn quote(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => write!(out, "\\u{:04x}", c as u32).unwrap(),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// An f64 as JSON: Rust's shortest round-trip digits, which JavaScript
/// parses back to the same double.
fn num(v: f64) -> String {
    assert!(v.is_finite());
    format!("{v:?}")
}

fn golden() -> String {
    let mut s = String::from("{\n\"tables\": [\n");
    let mut first = true;
    for (name, json, params) in filters() {
        let kernel = Kernel::resolve(Some(&name), &params, "mitchell").expect("a valid filter");
        for (n_in, n_out, crop, shift, edge) in axes() {
            let (crop_start, crop_len) = crop.unwrap_or((0.0, n_in as f64));
            let axis = AxisSpec { n_in, n_out, crop_start, crop_len, shift };
            let t = WeightTable::new(&kernel, &axis, edge).expect("a table");
            let rows: Vec<String> = t.rows.iter().map(|r| format!("[{},{},{}]", r.first, r.count, r.offset)).collect();
            let weights: Vec<String> = t.weights.iter().map(|&w| num(w)).collect();
            if !first {
                s.push_str(",\n");
            }
            first = false;
            write!(
                s,
                "{{\"name\":{},\"params\":{json},\"n_in\":{n_in},\"n_out\":{n_out},\"crop_start\":{},\"crop_len\":{},\
                 \"shift\":{},\"edge\":{},\"support\":{},\"rows\":[{}],\"weights\":[{}]}}",
                quote(&name),
                num(crop_start),
                num(crop_len),
                num(shift),
                quote(edge.name()),
                num(kernel.support()),
                rows.join(","),
                weights.join(",")
            )
            .unwrap();
        }
    }
    s.push_str("\n],\n\"filters\": [\n");
    let rows: Vec<String> = FILTERS
        .iter()
        .map(|f| {
            let params = quote(&f.params_spelled(Spelling::Keywords));
            format!("{{\"name\":{},\"params\":{params},\"about\":{}}}", quote(f.name), quote(f.about))
        })
        .collect();
    s.push_str(&rows.join(",\n"));
    s.push_str("\n],\n\"aliases\": [");
    let aliases: Vec<String> = ALIASES.iter().map(|(a, n)| format!("[{},{}]", quote(a), quote(n))).collect();
    s.push_str(&aliases.join(","));
    s.push_str("],\n\"presets\": [\n");
    let presets: Vec<String> = PRESETS
        .iter()
        .filter(|p| !p.name.starts_with("ewa-"))
        .map(|p| format!("{{\"name\":{},\"about\":{}}}", quote(p.name), quote(p.about)))
        .collect();
    s.push_str(&presets.join(",\n"));
    s.push_str("\n],\n\"errors\": [\n");
    let errs: Vec<String> = errors()
        .into_iter()
        .map(|(n, json, e)| format!("{{\"name\":{},\"params\":{json},\"error\":{}}}", quote(&n), quote(&e)))
        .collect();
    s.push_str(&errs.join(",\n"));
    s.push_str("\n]\n}\n");
    s
}

#[test]
fn the_web_planners_golden_tables_are_current() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("web/test/golden/tables.json");
    let want = golden();
    if std::env::var_os("NYQUIST_WRITE_WEB_GOLDEN").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &want).unwrap();
        return;
    }
    let have = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (make web-golden writes it)", path.display()));
    assert!(have == want, "{} is stale: run make web-golden", path.display());
}
