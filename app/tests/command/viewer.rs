//! `nyquist view` in a real window under Xvfb on lavapipe: the screenshot
//! is not blank, and changing B/C changes it. Usage errors come before any
//! window opens.
#![cfg(feature = "viewer")]

use std::path::Path;
use std::process::Command;

fn screenshot(dir: &Path, name: &str, args: &[&str]) -> image::RgbaImage {
    screenshot_with_report(dir, name, args).0
}

/// The screenshot, and the report line the viewer prints at its end.
fn screenshot_with_report(dir: &Path, name: &str, args: &[&str]) -> (image::RgbaImage, String) {
    let xvfb = Command::new("xvfb-run").arg("--help").output();
    assert!(xvfb.is_ok(), "xvfb-run is missing: make deps installs it (Debian: xvfb xauth)");
    let out = dir.join(name);
    let o = Command::new("xvfb-run")
        .args(["-a", "-s", "-screen 0 1600x1000x24"])
        .arg(env!("CARGO_BIN_EXE_nyquist"))
        .args(["view", "--frames", "6", "--screenshot"])
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "nyquist view failed: {}", String::from_utf8_lossy(&o.stderr));
    let report = String::from_utf8_lossy(&o.stderr).lines().filter(|l| l.starts_with("view ")).collect();
    (image::open(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display())).into_rgba8(), report)
}

/// The number after `key` in the report.
fn number_after(report: &str, key: &str) -> f64 {
    let rest = &report[report.find(key).unwrap_or_else(|| panic!("no '{key}' in: {report}")) + key.len()..];
    let end = rest.find(|c: char| !(c.is_ascii_digit() || ".-+e".contains(c))).unwrap_or(rest.len());
    rest[..end].parse().unwrap_or_else(|_| panic!("no number after '{key}' in: {report}"))
}

#[test]
fn the_heat_maps_best_lies_inside_the_plane_and_photos_open_fitted() {
    use nyquist_cli::viewer::bcplane::{HeatMap, RANGE_B, RANGE_C};
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (_, report) = screenshot_with_report(dir.path(), "heat.png", &["--heatmap"]);
    let (b, c) = (number_after(&report, "best B = "), number_after(&report, "C = "));
    // Not on the plane's edge: the range holds the minimum.
    let (step_b, step_c) = {
        let (b1, c1) = HeatMap::bc(17, 1, 1);
        (b1 - RANGE_B.0, c1 - RANGE_C.0)
    };
    assert!(b > RANGE_B.0 + step_b / 2.0 && b < RANGE_B.1 - step_b / 2.0, "best B {b} on the edge: {report}");
    assert!(c > RANGE_C.0 + step_c / 2.0 && c < RANGE_C.1 - step_c / 2.0, "best C {c} on the edge: {report}");
    // A photo with no --scale is resampled to fit its pane, shown at zoom 1
    // (not magnified with nearest sampling).
    let photo = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/chelsea.png");
    let (_, report) = screenshot_with_report(dir.path(), "photo.png", &[photo]);
    assert_eq!(number_after(&report, "zoom "), 1.0, "{report}");
    assert!(number_after(&report, "view ") > 451.0, "the 451-wide photo fills its pane: {report}");
}

#[test]
fn the_viewer_window_shows_the_scene_and_follows_b_and_c() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let bspline = screenshot(dir.path(), "bspline.png", &["--b", "1", "--c", "0"]);
    let catrom = screenshot(dir.path(), "catrom.png", &["--b", "0", "--c", "0.5"]);
    assert_eq!(bspline.dimensions(), catrom.dimensions());
    let (w, h) = bspline.dimensions();
    assert!(w >= 1200 && h >= 800, "window {w}x{h}");
    // Not blank: many distinct colours and real contrast.
    let mut colours: Vec<[u8; 4]> = bspline.pixels().map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 200, "only {} colours: blank?", colours.len());
    let luma: Vec<f64> =
        bspline.pixels().map(|p| f64::from(p[0]) * 0.3 + f64::from(p[1]) * 0.6 + f64::from(p[2]) * 0.1).collect();
    let mean = luma.iter().sum::<f64>() / luma.len() as f64;
    let sd = (luma.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / luma.len() as f64).sqrt();
    assert!(sd > 15.0, "luminance spread {sd}: blank?");
    // Changing B/C changes the view (the image area in the middle), and
    // the plots and readouts beside it.
    let differing = |x0: u32, x1: u32| {
        (0..h)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| bspline.get_pixel(x, y) != catrom.get_pixel(x, y))
            .count()
    };
    let middle = differing(w / 3, 2 * w / 3);
    assert!(middle > 5000, "only {middle} pixels of the view changed with B/C");
    assert!(differing(2 * w / 3, w) > 500, "the plots did not change with B/C");
    // An image from the command line, split against filter B.
    let photo = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/chelsea.png");
    let split = screenshot(dir.path(), "photo.png", &[photo, "--split", "--scale", "0.25"]);
    let changed = split.pixels().zip(bspline.pixels()).filter(|(p, q)| p != q).count();
    assert!(changed > 20_000, "the photo view looks like the zone plate ({changed} pixels differ)");
}

/// Pixels that differ between two screenshots in columns `x0..x1`.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage, x0: u32, x1: u32) -> usize {
    assert_eq!(a.dimensions(), b.dimensions());
    (0..a.height())
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| a.get_pixel(x, y) != b.get_pixel(x, y))
        .count()
}

/// Distinct colours in columns `x0..x1`: a blank panel has a handful.
fn colours(img: &image::RgbaImage, x0: u32, x1: u32) -> usize {
    let mut c: Vec<[u8; 4]> = (0..img.height()).flat_map(|y| (x0..x1).map(move |x| img.get_pixel(x, y).0)).collect();
    c.sort_unstable();
    c.dedup();
    c.len()
}

#[test]
fn the_spectrum_panel_renders_and_follows_b_and_c() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (sharp, report) =
        screenshot_with_report(dir.path(), "sharp.png", &["--panel", "spectrum", "--b", "0", "--c", "0.5"]);
    let (soft, _) = screenshot_with_report(dir.path(), "soft.png", &["--panel", "spectrum", "--b", "1", "--c", "0"]);
    let (kernel, _) = screenshot_with_report(dir.path(), "kernel.png", &["--b", "0", "--c", "0.5"]);
    let w = sharp.width();
    let right = 2 * w / 3;
    assert!(colours(&sharp, right, w) > 500, "the spectrum panel looks blank: {} colours", colours(&sharp, right, w));
    assert!(differing(&sharp, &soft, right, w) > 2000, "the spectra did not follow B/C");
    assert!(differing(&sharp, &kernel, right, w) > 20_000, "--panel spectrum shows the kernel panel");
    assert!(report.contains("panel spectrum"), "{report}");
    // The default plate reaches Nyquist at its edges: at half size a
    // cubic passes some of what lies above the view's Nyquist (it aliases),
    // and little of it.
    let above = number_after(&report, "above view ");
    assert!(above > 0.0 && above < 0.2, "{report}");
}

#[test]
fn the_display_panel_renders_and_follows_b_c_and_the_display_mode() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let run = |name: &str, extra: &[&str]| {
        let mut args = vec!["--panel", "display"];
        args.extend_from_slice(extra);
        screenshot_with_report(dir.path(), name, &args)
    };
    let (sharp, sharp_report) = run("sharp.png", &["--b", "0", "--c", "0.5"]);
    let (soft, soft_report) = run("soft.png", &["--b", "1", "--c", "0"]);
    let (hold, hold_report) = run("hold.png", &["--b", "0", "--c", "0.5", "--display", "hold"]);
    let (big, _) = run("big.png", &["--b", "0", "--c", "0.5", "--magnify", "16"]);
    let w = sharp.width();
    let right = 2 * w / 3;
    assert!(colours(&sharp, right, w) > 200, "the display panel looks blank");
    assert!(differing(&sharp, &soft, right, w) > 2000, "the magnifier did not follow B/C");
    assert!(differing(&sharp, &hold, right, w) > 200, "the display mode changed nothing");
    assert!(differing(&sharp, &big, right, w) > 2000, "--magnify changed nothing");
    assert!(hold_report.contains("display Hold"), "{hold_report}");
    // The readouts: a sharper filter follows the band-limited plate more
    // closely than the B-spline's blur, and both beat holding each pixel.
    let sharp_filter = number_after(&sharp_report, "filter ");
    let soft_filter = number_after(&soft_report, "filter ");
    let hold_error = number_after(&sharp_report, "hold ");
    assert!(sharp_filter > 0.0 && sharp_filter < soft_filter, "{sharp_report} / {soft_report}");
    assert!(sharp_filter < hold_error, "{sharp_report}");
    // A polar A reconstructs radially in the filter pane too (on host
    // images): its pane and readout differ from the separable one's.
    let (polar, polar_report) = run("polar.png", &["--b", "0", "--c", "0.5", "--polar"]);
    assert!(differing(&sharp, &polar, right, w) > 200, "the polar filter pane looks separable");
    let polar_filter = number_after(&polar_report, "filter ");
    assert!((polar_filter - sharp_filter).abs() > 0.05 * sharp_filter, "{polar_report} / {sharp_report}");
}

#[test]
fn the_view_fills_its_pane_by_default() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (img, report) = screenshot_with_report(dir.path(), "fit.png", &[]);
    // 256² in a pane about 700 points wide and 900 tall.
    let zoom = number_after(&report, "zoom ");
    assert!(zoom > 2.0, "{report}");
    assert!(report.contains("(fitted)"), "{report}");
    // The view spans most of the window's middle third (the zone plate's
    // grey, not the pane's near-black).
    let (w, h) = img.dimensions();
    let lit = (w / 3..2 * w / 3).filter(|&x| img.get_pixel(x, h / 2)[0] > 40).count() as u32;
    assert!(lit > w / 3 * 3 / 4, "only {lit} of {} columns show the view", w / 3);
}

#[test]
fn bad_view_options_are_one_line_usage_errors() {
    for args in [
        &["--b", "5"][..],
        &["--c", "-3"],
        &["--scale", "0"],
        &["--pattern", "spiral"],
        &["--magnify", "4"],
        &["--sigma", "3"],
        &["--panel", "fft"],
        &["--display", "plasma"],
        &["--antiring", "2"],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_nyquist")).arg("view").args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
}

#[test]
fn a_polar_filter_reads_isotropic_where_its_separable_form_does_not() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (sep_shot, sep) = screenshot_with_report(dir.path(), "separable.png", &["--split"]);
    let (polar_shot, polar) =
        screenshot_with_report(dir.path(), "polar.png", &["--split", "--polar", "--antiring", "0.5"]);
    let (a_sep, a_polar) = (number_after(&sep, "anisotropy A "), number_after(&polar, "anisotropy A "));
    // B is separable Catmull-Rom in both runs.
    let b = number_after(&polar, "anisotropy B ");
    assert!(a_polar < 1.1 && a_polar < b && a_polar < a_sep, "A polar {a_polar}, A separable {a_sep}, B {b}");
    assert!(a_sep > 1.3, "separable Mitchell should read anisotropic: {a_sep}");
    // The polar view (the host route, written into A's texture) differs from the separable one.
    assert!(differing(&sep_shot, &polar_shot, 0, sep_shot.width()) > 1000, "the polar view did not change the window");
}
