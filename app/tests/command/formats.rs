//! Every format nyquist writes, read back by the tools users open it with
//! (Pillow and ImageMagick, which `make test` installs), and every format
//! it reads, made by those tools. A missing peer fails the test.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::asset;

fn nyquist(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nyquist")).args(args).output().expect("run nyquist")
}

fn nyquist_ok(args: &[&str]) {
    let out = nyquist(args);
    assert!(out.status.success(), "nyquist {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
}

/// RGBA8 samples as Pillow reads the file.
fn pillow_rgba(path: &Path) -> Vec<u8> {
    let script = format!(
        "import sys; from PIL import Image; sys.stdout.buffer.write(Image.open(r'{}').convert('RGBA').tobytes())",
        path.display()
    );
    let out = Command::new("python3").args(["-c", &script]).output().expect("python3 must be installed (make deps)");
    assert!(out.status.success(), "Pillow cannot read {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    out.stdout
}

/// RGBA8 samples as ImageMagick reads the file; it must say nothing on
/// stderr (libtiff's unknown-tag warnings land there).
fn magick_rgba(path: &Path, extra: &[&str]) -> Vec<u8> {
    let mut args = vec![path.display().to_string()];
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(["-depth".into(), "8".into(), "rgba:-".into()]);
    let out = Command::new("convert").args(&args).output().expect("ImageMagick must be installed (make deps)");
    assert!(out.status.success(), "convert cannot read {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    assert!(out.stderr.is_empty(), "convert warned on {}: {}", path.display(), String::from_utf8_lossy(&out.stderr));
    out.stdout
}

/// The largest sample difference, and the mean, between two RGBA8 buffers.
fn diff(a: &[u8], b: &[u8]) -> (u8, f64) {
    assert_eq!(a.len(), b.len(), "same pixel count");
    let max = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap_or(0);
    let sum: u64 = a.iter().zip(b).map(|(x, y)| u64::from(x.abs_diff(*y))).sum();
    (max, sum as f64 / a.len() as f64)
}

fn reference(png: &Path) -> Vec<u8> {
    image::open(png).unwrap().to_rgba8().into_raw()
}

struct Case {
    name: &'static str,
    input: PathBuf,
}

fn cases(dir: &Path) -> Vec<Case> {
    // A 16-bit input, made by ImageMagick from a bundled photo.
    let deep = dir.join("deep.png");
    let out = Command::new("convert")
        .args([asset("chelsea.png").to_str().unwrap(), "-depth", "16", deep.to_str().unwrap()])
        .output()
        .expect("ImageMagick must be installed (make deps)");
    assert!(out.status.success());
    vec![
        Case { name: "rgb", input: asset("astronaut.png") },
        Case { name: "grey", input: asset("camera.png") },
        Case { name: "rgba", input: asset("horse.png") },
        Case { name: "rgb16", input: deep },
    ]
}

#[test]
fn every_lossless_output_reads_back_the_same_in_pillow_and_imagemagick() {
    let dir = tempfile::tempdir().unwrap();
    for case in cases(dir.path()) {
        let reference_png = dir.path().join(format!("{}-ref.png", case.name));
        let input = case.input.to_str().unwrap();
        nyquist_ok(&["resize", input, "-o", reference_png.to_str().unwrap(), "--scale", "0.5", "-q"]);
        let want = reference(&reference_png);
        let alpha = case.name == "rgba";
        let grey = case.name == "grey";
        // (extension, read by Pillow, read by ImageMagick); formats without
        // alpha are compared against the reference with alpha dropped.
        let mut formats = vec![("tif", true, true), ("webp", true, true), ("bmp", true, true), ("pam", false, true)];
        formats.push(("qoi", true, false)); // ImageMagick 6 has no QOI coder
        formats.push(if grey { ("pgm", true, true) } else { ("ppm", true, true) });
        formats.push(("pnm", true, true));
        for (ext, by_pillow, by_magick) in formats {
            let out = dir.path().join(format!("{}.{ext}", case.name));
            // WebP is lossy unless asked.
            let lossless: &[&str] = if ext == "webp" { &["--lossless"] } else { &[] };
            nyquist_ok(
                &[&["resize", input, "-o", out.to_str().unwrap(), "--scale", "0.5", "-q"][..], lossless].concat(),
            );
            let keeps_alpha = !matches!(ext, "ppm" | "pgm" | "pnm");
            let want: Vec<u8> = if alpha && !keeps_alpha {
                // Alpha dropped: the colour as stored, opaque.
                let img = image::open(&out).unwrap().to_rgba8().into_raw();
                assert_eq!(img.len(), want.len());
                img
            } else {
                want.clone()
            };
            // 16-bit files come back as 8 bits: one LSB for the rounding.
            let tolerance = if case.name == "rgb16" { 1 } else { 0 };
            if by_pillow {
                let (max, _) = diff(&pillow_rgba(&out), &want);
                assert!(max <= tolerance, "{} .{ext}: Pillow reads values {max} LSB off", case.name);
            }
            if by_magick {
                let (max, _) = diff(&magick_rgba(&out, &[]), &want);
                assert!(max <= tolerance, "{} .{ext}: ImageMagick reads values {max} LSB off", case.name);
            }
        }
    }
}

#[test]
fn tiff_keeps_the_inputs_depth_and_channels() {
    let dir = tempfile::tempdir().unwrap();
    for case in cases(dir.path()) {
        let out = dir.path().join(format!("{}.tif", case.name));
        nyquist_ok(&["resize", case.input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--scale", "0.5", "-q"]);
        let got = image::open(&out).unwrap().color();
        let want = image::open(&case.input).unwrap().color();
        assert_eq!(got, want, "{}: the TIFF keeps the input's layout", case.name);
    }
}

#[test]
fn jpeg_output_reads_back_close_in_pillow_and_imagemagick() {
    let dir = tempfile::tempdir().unwrap();
    let (png, jpg) = (dir.path().join("a.png"), dir.path().join("a.jpg"));
    for out in [&png, &jpg] {
        nyquist_ok(&[
            "resize",
            asset("astronaut.png").to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--scale",
            "0.5",
        ]);
    }
    let want = reference(&png);
    for (who, got) in [("Pillow", pillow_rgba(&jpg)), ("ImageMagick", magick_rgba(&jpg, &[]))] {
        let (_, mean) = diff(&got, &want);
        assert!(mean < 3.0, "{who} reads the quality-90 JPEG {mean:.2} LSB from the PNG on average");
    }
}

/// ImageMagick's reading of a linear f32 file converted to sRGB: through
/// the embedded ICC profile for TIFF (`-profile` with an sRGB profile that
/// ImageMagick writes itself), through its EXR coder's linear tag for EXR.
#[test]
fn f32_outputs_are_read_as_linear_light() {
    let dir = tempfile::tempdir().unwrap();
    let input = asset("astronaut.png");
    let png = dir.path().join("a.png");
    nyquist_ok(&["resize", input.to_str().unwrap(), "-o", png.to_str().unwrap(), "--scale", "0.5", "-q"]);
    let want = reference(&png);
    let tif = dir.path().join("a.tif");
    nyquist_ok(&["resize", input.to_str().unwrap(), "-o", tif.to_str().unwrap(), "--scale", "0.5", "--depth", "f32"]);
    // The profile nyquist embedded, extracted by ImageMagick, and Pillow's
    // littleCMS applying it: a linear value must come out sRGB-encoded.
    let icc = dir.path().join("linear.icc");
    let out = Command::new("convert").args([tif.to_str().unwrap(), icc.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "ImageMagick finds an ICC profile in the f32 TIFF");
    assert!(out.stderr.is_empty(), "no warning reading the f32 TIFF: {}", String::from_utf8_lossy(&out.stderr));
    let script = format!(
        "from PIL import Image, ImageCms\n\
         src = ImageCms.ImageCmsProfile(r'{}')\n\
         t = ImageCms.buildTransform(src, ImageCms.createProfile('sRGB'), 'RGB', 'RGB')\n\
         for v in (0, 11, 55, 128, 200, 255):\n\
         \x20   print(v, ImageCms.applyTransform(Image.new('RGB', (1, 1), (v, v, v)), t).getpixel((0, 0))[1])",
        icc.display()
    );
    let out = Command::new("python3").args(["-c", &script]).output().unwrap();
    assert!(out.status.success(), "Pillow applies the profile: {}", String::from_utf8_lossy(&out.stderr));
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: Vec<f64> = line.split_whitespace().map(|t| t.parse().unwrap()).collect();
        let encoded = 255.0 * nyquist::color::linear_to_srgb(v[0] / 255.0);
        assert!((v[1] - encoded).abs() <= 2.0, "linear {} maps to sRGB {} (expected {encoded:.1})", v[0], v[1]);
    }
    // The values themselves: linear f32, so that ImageMagick's own
    // linear-to-sRGB conversion gives the 8-bit output back.
    let (max, mean) = diff(&magick_rgba(&tif, &["-set", "colorspace", "RGB", "-colorspace", "sRGB"]), &want);
    assert!(max <= 2 && mean < 0.5, "f32 TIFF: {max} LSB max, {mean:.3} mean from the 8-bit output");
    let exr = dir.path().join("a.exr");
    nyquist_ok(&["resize", input.to_str().unwrap(), "-o", exr.to_str().unwrap(), "--scale", "0.5", "-q"]);
    let (max, mean) = diff(&magick_rgba(&exr, &["-colorspace", "sRGB"]), &want);
    assert!(max <= 2 && mean < 0.5, "EXR: {max} LSB max, {mean:.3} mean from the 8-bit output");
}

#[test]
fn formats_other_tools_write_are_read() {
    let dir = tempfile::tempdir().unwrap();
    let src = asset("horse.png");
    let want = image::open(&src).unwrap().to_rgba8();
    // (file, exact) — Pillow for QOI, TGA and lossless WebP, ImageMagick
    // for the rest.
    let pillow = |name: &str, options: &str| {
        let p = dir.path().join(name);
        let script =
            format!("from PIL import Image; Image.open(r'{}').save(r'{}'{options})", src.display(), p.display());
        let out = Command::new("python3").args(["-c", &script]).output().unwrap();
        assert!(out.status.success(), "Pillow writes {name}: {}", String::from_utf8_lossy(&out.stderr));
        p
    };
    let magick = |name: &str| {
        let p = dir.path().join(name);
        let out = Command::new("convert").args([src.to_str().unwrap(), p.to_str().unwrap()]).output().unwrap();
        assert!(out.status.success(), "ImageMagick writes {name}");
        p
    };
    let files = [
        (pillow("in.qoi", ""), true),
        (pillow("in.tga", ""), true),
        (pillow("in.webp", ", lossless=True"), true),
        (magick("lossy.webp"), false), // lossy by default
        (magick("in.bmp"), true),
        (magick("in.pam"), true),
        (magick("in.ppm"), false),
        (magick("in.gif"), false), // a palette: colours are quantised
    ];
    for (file, exact) in files {
        let out = dir.path().join(format!("{}.png", file.file_name().unwrap().to_string_lossy()));
        // --scale 1 with a box is a copy: the decoded values come through.
        nyquist_ok(&["resize", file.to_str().unwrap(), "-o", out.to_str().unwrap(), "--scale", "1", "--filter", "box"]);
        let got = image::open(&out).unwrap().to_rgba8();
        assert_eq!(got.dimensions(), want.dimensions(), "{}", file.display());
        if exact {
            let (max, _) = diff(got.as_raw(), want.as_raw());
            assert!(max <= 1, "{}: decoded {max} LSB from the source", file.display());
        }
    }
}

#[test]
fn an_animated_gif_reads_its_first_frame_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("anim.gif");
    let frames = [asset("chelsea.png"), asset("coffee.png")];
    let out = Command::new("convert")
        .args(["-delay", "10", frames[0].to_str().unwrap(), frames[1].to_str().unwrap(), gif.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    let png = dir.path().join("first.png");
    let out = nyquist(&["resize", gif.to_str().unwrap(), "-o", png.to_str().unwrap(), "--width", "64"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("animated GIF; only the first frame is read"), "{err}");
    assert_eq!(image::open(&png).unwrap().width(), 64);
}

#[test]
fn avif_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let out = nyquist(&["resize", asset("horse.png").to_str().unwrap(), "-o", "x.avif", "--width", "8"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("AVIF is not supported"), "{err}");
    // An AVIF input (only its signature: the decoder is never reached).
    let avif = dir.path().join("in.avif");
    std::fs::write(&avif, b"\0\0\0\x1cftypavif\0\0\0\0avifmif1miaf\0\0\0\0").unwrap();
    let out = nyquist(&["resize", avif.to_str().unwrap(), "-o", dir.path().join("o.png").to_str().unwrap(), "-W", "8"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("AVIF is not supported"));
}

#[test]
fn a_depth_the_format_cannot_hold_is_a_usage_error() {
    for (out, depth, says) in [
        ("x.jpg", "16", "JPEG holds depth 8, not 16"),
        ("x.png", "f32", "PNG holds depth 8 or 16, not f32"),
        ("x.exr", "8", "EXR holds depth f32, not 8"),
    ] {
        let o = nyquist(&["resize", asset("horse.png").to_str().unwrap(), "-o", out, "-W", "8", "--depth", depth]);
        assert_eq!(o.status.code(), Some(2), "{out} --depth {depth}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{err}");
        assert!(!Path::new(out).exists());
    }
}

#[test]
fn lossy_webp_reads_back_in_pillow_at_a_fraction_of_the_lossless_size() {
    let dir = tempfile::tempdir().unwrap();
    for case in ["astronaut.png", "horse.png"] {
        let input = asset(case);
        let (lossy, lossless) = (dir.path().join("lossy.webp"), dir.path().join("lossless.webp"));
        for (out, flags) in [(&lossy, &["--quality", "80"][..]), (&lossless, &["--lossless"][..])] {
            let args = ["resize", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "256", "-q"];
            nyquist_ok(&[&args[..], flags].concat());
        }
        let (a, b) = (std::fs::metadata(&lossy).unwrap().len(), std::fs::metadata(&lossless).unwrap().len());
        // A photo shrinks to under a third; a flat graphic with alpha less.
        let fraction = if case == "astronaut.png" { 3 } else { 1 };
        assert!(a * fraction < b, "{case}: lossy q80 is {a} bytes against {b} lossless");
        let (max, mean) = diff(&pillow_rgba(&lossy), &pillow_rgba(&lossless));
        assert!(
            mean < 4.0,
            "{case}: Pillow reads the lossy file {mean:.2} LSB from the lossless one on average (max {max})"
        );
    }
}

#[test]
fn an_encoder_option_the_format_ignores_is_a_one_line_warning() {
    let dir = tempfile::tempdir().unwrap();
    let input = asset("camera.png");
    let cases: [(&str, &[&str], &str); 4] = [
        ("out.png", &["--quality", "80"], "PNG ignores --quality"),
        ("out.jpg", &["--lossless"], "JPEG ignores --lossless"),
        ("out.jpg", &["--png-compression", "best"], "JPEG ignores --png-compression"),
        ("out.webp", &["--lossless", "--quality", "70"], "WebP ignores --quality"),
    ];
    for (name, flags, warning) in cases {
        let out = dir.path().join(name);
        let o = nyquist(
            &[&["resize", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "64", "-q"][..], flags]
                .concat(),
        );
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        assert!(err.lines().any(|l| l == format!("warning: {warning}")), "{flags:?}: {err}");
    }
    // What a format uses says nothing.
    let out = dir.path().join("quiet.jpg");
    let o = nyquist(&[
        "resize",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--quality",
        "70",
        "-q",
    ]);
    assert!(!String::from_utf8_lossy(&o.stderr).contains("warning"));
}
