//! `nyquist view` in a real window under Xvfb on lavapipe: the screenshot
//! is not blank, and changing B/C changes it. Usage errors come before any
//! window opens.
#![cfg(feature = "viewer")]

use std::path::Path;
use std::process::Command;

fn screenshot(dir: &Path, name: &str, args: &[&str]) -> image::RgbaImage {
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
    image::open(&out).unwrap_or_else(|e| panic!("{}: {e}", out.display())).into_rgba8()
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
    let photo = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/chelsea.png");
    let split = screenshot(dir.path(), "photo.png", &[photo, "--split", "--scale", "0.25"]);
    let changed = split.pixels().zip(bspline.pixels()).filter(|(p, q)| p != q).count();
    assert!(changed > 20_000, "the photo view looks like the zone plate ({changed} pixels differ)");
}

#[test]
fn bad_view_options_are_one_line_usage_errors() {
    for args in [&["--b", "5"][..], &["--scale", "0"], &["--pattern", "spiral"], &["/nonexistent.png"]] {
        let o = Command::new(env!("CARGO_BIN_EXE_nyquist")).arg("view").args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    }
}
