//! The command line as a user meets it: exit codes, one-line errors, no
//! output on failure, layouts written back, and every --help.

use crate::common;

use std::path::Path;
use std::process::{Command, Output};

use common::asset;

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nyquist")).args(args).output().expect("run nyquist")
}

fn tmpdir() -> tempfile::TempDir {
    tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs a command that must fail with `code`, print one line on stderr
/// mentioning `needle`, never panic, and leave no output file.
fn expect_failure(args: &[&str], out: &Path, code: i32, needle: &str) {
    let o = run(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{args:?}: exit code; stderr: {err}");
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert!(err.to_lowercase().contains(&needle.to_lowercase()), "{args:?}: stderr lacks '{needle}': {err}");
    if code == 1 {
        // Mesa's own XDG_RUNTIME_DIR complaint is not ours (make sets it).
        let ours = err.lines().filter(|l| !l.contains("XDG_RUNTIME_DIR")).count();
        assert_eq!(ours, 1, "{args:?}: runtime errors are one line: {err}");
    }
    assert!(!out.exists(), "{args:?} left an output file");
    let dir = out.parent().unwrap();
    if !dir.exists() {
        return;
    }
    let stray: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("nyquist-tmp"))
        .collect();
    assert!(stray.is_empty(), "{args:?} left temporary files: {stray:?}");
}

#[test]
fn bad_input_gets_a_clear_error_the_right_exit_code_and_no_output() {
    let d = tmpdir();
    let out = d.path().join("out.png");
    let good = asset("astronaut.png");
    let g = s(&good);
    let o = s(&out);
    // Runtime errors (exit 1).
    let missing = d.path().join("missing.png");
    expect_failure(&["resize", s(&missing), "-o", o, "--width", "10"], &out, 1, "missing.png");
    let corrupt = d.path().join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nthis is not a png at all").unwrap();
    expect_failure(&["resize", s(&corrupt), "-o", o, "--width", "10"], &out, 1, "corrupt.png");
    let bytes = std::fs::read(&good).unwrap();
    let truncated = d.path().join("truncated.png");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    expect_failure(&["resize", s(&truncated), "-o", o, "--width", "10"], &out, 1, "truncated.png");
    let jpeg = std::fs::read(asset("retina.jpg")).unwrap();
    let truncated_jpeg = d.path().join("truncated.jpg");
    std::fs::write(&truncated_jpeg, &jpeg[..20_000]).unwrap();
    expect_failure(&["resize", s(&truncated_jpeg), "-o", o, "--width", "10"], &out, 1, "truncated");
    let empty = d.path().join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    expect_failure(&["resize", s(&empty), "-o", o, "--width", "10"], &out, 1, "empty.png");
    let no_dir = d.path().join("no-such-dir").join("out.png");
    expect_failure(&["resize", g, "-o", s(&no_dir), "--width", "10"], &no_dir, 1, "cannot write");
    // Usage errors (exit 2).
    expect_failure(&["resize", g, "-o", o, "--size", "0x10"], &out, 2, "must be at least 1");
    expect_failure(&["resize", g, "-o", o, "--width", "0"], &out, 2, "must be at least 1");
    expect_failure(&["resize", g, "-o", o, "--size", "2000000x10"], &out, 2, "too large");
    expect_failure(&["resize", g, "-o", o, "--size", "100000x100000"], &out, 2, "too large");
    expect_failure(&["resize", g, "-o", o, "--scale", "-1"], &out, 2, "--scale");
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--filter", "nope"], &out, 2, "unknown filter");
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--filter", "sinc", "--lobes", "0"], &out, 2, "--lobes");
    expect_failure(
        &["resize", g, "-o", o, "--width", "10", "--filter", "lanczos", "--lobes", "-2"],
        &out,
        2,
        "--lobes",
    );
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--filter", "cubic", "--b", "nan"], &out, 2, "finite");
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--filter", "cubic", "--c", "inf"], &out, 2, "finite");
    expect_failure(
        &["resize", g, "-o", o, "--width", "10", "--filter", "lanczos3", "--b", "0.5"],
        &out,
        2,
        "does not apply",
    );
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--edge", "bounce"], &out, 2, "bounce");
    expect_failure(&["resize", g, "-o", o], &out, 2, "output size");
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--crop", "0,0,-5,5"], &out, 2, "--crop");
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--shift", "nan,0"], &out, 2, "--shift");
    let gif = d.path().join("out.gif");
    expect_failure(&["resize", g, "-o", s(&gif), "--width", "10"], &gif, 2, "cannot write this format");
    expect_failure(&["resize", g, "-o", o, "--width", "10", "--size", "5x5"], &out, 2, "cannot be used");
    expect_failure(&["frobnicate"], &out, 2, "unrecognized");
    // Usage errors are found before the input is even opened.
    expect_failure(&["resize", s(&missing), "-o", o, "--size", "0x5"], &out, 2, "must be at least 1");
    expect_failure(&["resize", s(&missing), "-o", o, "--shift", "abc"], &out, 2, "--shift");
    expect_failure(&["resize", s(&missing), "-o", o, "--size", "3000000x2"], &out, 2, "too large");
    // clap's errors are one line too.
    let o2 = run(&["resize", g, "-o", o, "--width", "10", "--edge", "bounce"]);
    let err = String::from_utf8_lossy(&o2.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
}

#[test]
fn strips_are_valid_input() {
    let d = tmpdir();
    let strip = d.path().join("strip.png");
    let buf = image::RgbImage::from_fn(100_000, 1, |x, _| image::Rgb([(x % 256) as u8, 0, 255]));
    buf.save(&strip).unwrap();
    let out = d.path().join("strip-out.png");
    let o = run(&["resize", s(&strip), "-o", s(&out), "--size", "10x1", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(image::image_dimensions(&out).unwrap(), (10, 1));
    let tall = d.path().join("tall.png");
    image::GrayImage::from_fn(1, 5000, |_, y| image::Luma([(y % 256) as u8])).save(&tall).unwrap();
    let out2 = d.path().join("tall-out.png");
    let o = run(&["resize", s(&tall), "-o", s(&out2), "--height", "77", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(image::image_dimensions(&out2).unwrap(), (1, 77));
}

#[test]
fn one_side_keeps_the_aspect_ratio_and_scale_rounds() {
    let d = tmpdir();
    let out = d.path().join("a.png");
    let g = asset("coffee.png"); // 600 x 400
    for (args, want) in [
        (vec!["--width", "300"], (300, 200)),
        (vec!["--height", "101"], (152, 101)),
        (vec!["--scale", "0.3333"], (200, 133)),
        (vec!["--scale", "0.0001"], (1, 1)),
        (vec!["--size", "64x48"], (64, 48)),
        (vec!["--crop", "10.5,20,100,50"], (100, 50)),
        (vec!["--crop", "10,20,100,50", "--scale", "2"], (200, 100)),
    ] {
        let mut a = vec!["resize", s(&g), "-o", s(&out), "-q"];
        a.extend(args.iter());
        let o = run(&a);
        assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(image::image_dimensions(&out).unwrap(), want, "{args:?}");
    }
}

fn layout_of(p: &Path) -> image::ColorType {
    image::open(p).unwrap().color()
}

#[test]
fn layouts_are_written_back_in_the_inputs_own_form() {
    let d = tmpdir();
    let p = |n: &str| d.path().join(n);
    // grey 8, grey+alpha 8, grey 16, RGB 16, RGBA 16, and a palette image.
    image::GrayImage::from_fn(40, 30, |x, y| image::Luma([(x * 6 + y) as u8])).save(p("l8.png")).unwrap();
    image::GrayAlphaImage::from_fn(40, 30, |x, y| image::LumaA([(x * 6) as u8, (y * 8) as u8]))
        .save(p("la8.png"))
        .unwrap();
    image::ImageBuffer::<image::Luma<u16>, _>::from_fn(40, 30, |x, y| image::Luma([(x * 1500 + y) as u16]))
        .save(p("l16.png"))
        .unwrap();
    image::ImageBuffer::<image::Rgb<u16>, _>::from_fn(40, 30, |x, y| {
        image::Rgb([(x * 1500) as u16, (y * 2000) as u16, 7])
    })
    .save(p("rgb16.png"))
    .unwrap();
    image::ImageBuffer::<image::Rgba<u16>, _>::from_fn(40, 30, |x, _| image::Rgba([(x * 1500) as u16, 1, 2, 40000]))
        .save(p("rgba16.png"))
        .unwrap();
    {
        let file = std::fs::File::create(p("pal.png")).unwrap();
        let mut enc = png::Encoder::new(std::io::BufWriter::new(file), 16, 8);
        enc.set_color(png::ColorType::Indexed);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_palette(vec![255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255]);
        let mut w = enc.write_header().unwrap();
        let idx: Vec<u8> = (0..16 * 8).map(|i| (i % 4) as u8).collect();
        w.write_image_data(&idx).unwrap();
    }
    use image::ColorType::*;
    for (input, output, want) in [
        ("pal.png", "pal-out.png", Rgb8),
        ("l8.png", "l8-out.png", L8),
        ("la8.png", "la8-out.png", La8),
        ("l16.png", "l16-out.png", L16),
        ("rgb16.png", "rgb16-out.png", Rgb16),
        ("rgba16.png", "rgba16-out.png", Rgba16),
        ("l8.png", "l8-out.tiff", L8),
        ("la8.png", "la8-out.tif", Rgba8),
        ("rgba16.png", "rgba16-out.tif", Rgba16),
        ("la8.png", "la8-out.exr", Rgba32F),
        ("rgb16.png", "rgb16-out.jpg", Rgb8),
        ("la8.png", "la8-out.jpg", L8),
    ] {
        let o = run(&["resize", s(&p(input)), "-o", s(&p(output)), "--scale", "0.5", "-q"]);
        assert!(o.status.success(), "{input} -> {output}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(layout_of(&p(output)), want, "{input} -> {output}");
    }
    // --depth chooses: f32 linear (colour), or 16 bits from an 8-bit input.
    for (input, output, depth, want) in [
        ("l8.png", "l8-f32.tif", "f32", Rgb32F),
        ("l8.png", "l8-16.png", "16", L16),
        ("rgb16.png", "rgb8.tif", "8", Rgb8),
    ] {
        let o = run(&["resize", s(&p(input)), "-o", s(&p(output)), "--scale", "0.5", "--depth", depth, "-q"]);
        assert!(o.status.success(), "{input} -> {output}: {}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(layout_of(&p(output)), want, "{input} -> {output} --depth {depth}");
    }
    // Horse is RGBA with hard alpha; camera is grey; both keep their layout.
    let o = run(&["resize", s(&asset("horse.png")), "-o", s(&p("horse.png")), "--width", "100", "-q"]);
    assert!(o.status.success());
    assert_eq!(layout_of(&p("horse.png")), Rgba8);
    let o = run(&["resize", s(&asset("camera.png")), "-o", s(&p("camera.png")), "--width", "100", "-q"]);
    assert!(o.status.success());
    assert_eq!(layout_of(&p("camera.png")), L8);
}

#[test]
fn float_outputs_hold_linear_values_and_round_trip() {
    let d = tmpdir();
    let src = d.path().join("grey.png");
    // sRGB code 188 is linear 0.5029.
    image::RgbImage::from_pixel(8, 8, image::Rgb([188, 188, 188])).save(&src).unwrap();
    let exr = d.path().join("g.exr");
    assert!(run(&["resize", s(&src), "-o", s(&exr), "--size", "4x4", "-q"]).status.success());
    let v = image::open(&exr).unwrap().into_rgb32f();
    let want = nyquist::color::srgb_to_linear(188.0 / 255.0) as f32;
    assert!((v.get_pixel(1, 1)[0] - want).abs() < 1e-5, "{} vs {want}", v.get_pixel(1, 1)[0]);
    let tif = d.path().join("g.tiff");
    assert!(run(&["resize", s(&exr), "-o", s(&tif), "--size", "2x2", "-q"]).status.success());
    let t = image::open(&tif).unwrap().into_rgb32f();
    assert!((t.get_pixel(0, 0)[0] - want).abs() < 1e-5);
    let back = d.path().join("back.png");
    assert!(run(&["resize", s(&tif), "-o", s(&back), "--size", "2x2", "-q"]).status.success());
    assert_eq!(
        image::open(&back).unwrap().into_rgb16().get_pixel(0, 0)[0],
        (188.0f64 / 255.0 * 65535.0).round() as u16
    );
}

#[test]
fn exif_orientation_is_applied() {
    use image::ImageEncoder;
    let d = tmpdir();
    let src = d.path().join("rotated.jpg");
    // A 40 x 20 image whose EXIF says "rotate 90° clockwise" (orientation 6).
    let img = image::RgbImage::from_fn(40, 20, |x, _| image::Rgb([if x < 20 { 255 } else { 0 }, 0, 0]));
    let exif: Vec<u8> = vec![
        b'M', b'M', 0, 42, 0, 0, 0, 8, // TIFF header, IFD at 8
        0, 1, // one entry
        0x01, 0x12, 0, 3, 0, 0, 0, 1, 0, 6, 0, 0, // Orientation, SHORT, 1, value 6
        0, 0, 0, 0, // no next IFD
    ];
    let mut bytes = Vec::new();
    let mut enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 95);
    enc.set_exif_metadata(exif).unwrap();
    enc.write_image(img.as_raw(), 40, 20, image::ExtendedColorType::Rgb8).unwrap();
    std::fs::write(&src, bytes).unwrap();
    let out = d.path().join("upright.png");
    let o = run(&["resize", s(&src), "-o", s(&out), "--scale", "1", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let up = image::open(&out).unwrap().into_rgb8();
    assert_eq!(up.dimensions(), (20, 40), "orientation 6 turns 40x20 into 20x40");
    // The left half (red) ends up on top after a clockwise turn.
    assert!(up.get_pixel(10, 5)[0] > 200 && up.get_pixel(10, 35)[0] < 50);
}

#[test]
fn every_command_has_help_and_there_is_a_version() {
    for args in
        [vec!["--help"], vec!["resize", "--help"], vec!["info", "--help"], vec!["filters", "--help"], vec!["--version"]]
    {
        let o = run(&args);
        assert!(o.status.success(), "{args:?}");
        assert!(!o.stdout.is_empty(), "{args:?} printed nothing");
    }
    let help = String::from_utf8(run(&["resize", "--help"]).stdout).unwrap();
    for flag in [
        "--width",
        "--height",
        "--size",
        "--scale",
        "--filter",
        "--b",
        "--c",
        "--a",
        "--lobes",
        "--window",
        "--beta",
        "--sigma",
        "--shift",
        "--crop",
        "--edge",
        "--light",
        "--backend",
    ] {
        assert!(help.contains(flag), "resize --help lacks {flag}");
    }
    let v = String::from_utf8(run(&["--version"]).stdout).unwrap();
    assert!(v.contains(env!("CARGO_PKG_VERSION")));
}

#[test]
fn filters_lists_every_family_with_support() {
    let o = run(&["filters"]);
    assert!(o.status.success());
    let t = String::from_utf8(o.stdout).unwrap();
    for name in [
        "mitchell",
        "catmull-rom",
        "bspline",
        "hermite",
        "robidoux",
        "robidoux-sharp",
        "keys",
        "sinc",
        "lanczos3",
        "hann",
        "hamming",
        "blackman",
        "kaiser",
        "welch",
        "box",
        "triangle",
        "gaussian",
    ] {
        assert!(t.contains(name), "filters lacks {name}");
    }
    assert!(t.contains("0.3782157551"), "robidoux B value");
}

#[test]
fn info_names_the_adapter() {
    let o = run(&["info"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "nyquist info failed (is lavapipe installed?): {}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("adapter:") && out.contains("max storage buffer binding"), "{out}");
}

#[test]
fn gpu_and_cpu_backends_agree_on_a_photo() {
    let d = tmpdir();
    let (a, b) = (d.path().join("g.png"), d.path().join("c.png"));
    let src = asset("horse.png");
    for (out, backend) in [(&a, "gpu"), (&b, "cpu")] {
        let o = run(&[
            "resize",
            s(&src),
            "-o",
            s(out),
            "--width",
            "157",
            "--filter",
            "lanczos3",
            "--backend",
            backend,
            "-q",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let (x, y) = (image::open(&a).unwrap().into_rgba8(), image::open(&b).unwrap().into_rgba8());
    for (p, q) in x.pixels().zip(y.pixels()) {
        for c in 0..4 {
            if c == 3 || p[3] > 0 {
                assert!((i32::from(p[c]) - i32::from(q[c])).abs() <= 1, "{p:?} vs {q:?}");
            }
        }
    }
}

/// CRC-32 (IEEE) for hand-made PNG chunks.
fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

fn png_with_header(w: u32, h: u32) -> Vec<u8> {
    let mut v = b"\x89PNG\r\n\x1a\n".to_vec();
    let mut chunk = |kind: &[u8], data: &[u8]| {
        v.extend((data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        v.extend_from_slice(&body);
        v.extend(crc32(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend(w.to_be_bytes());
    ihdr.extend(h.to_be_bytes());
    ihdr.extend([8, 6, 0, 0, 0]); // 8-bit RGBA
    chunk(b"IHDR", &ihdr);
    chunk(b"IDAT", &[0x78, 0x9c, 0x03, 0x00, 0x00, 0x00, 0x00, 0x01]);
    chunk(b"IEND", &[]);
    v
}

#[test]
fn decompression_bombs_are_refused_before_decoding() {
    let d = tmpdir();
    let out = d.path().join("out.png");
    // A header that claims 100000 x 100000 RGBA (40 GB decoded) in 57 bytes.
    let bomb = d.path().join("bomb.png");
    std::fs::write(&bomb, png_with_header(100_000, 100_000)).unwrap();
    expect_failure(&["resize", s(&bomb), "-o", s(&out), "--width", "10"], &out, 1, "limit");
    // Past the per-side limit.
    let wide = d.path().join("wide.png");
    std::fs::write(&wide, png_with_header(3_000_000, 1)).unwrap();
    expect_failure(&["resize", s(&wide), "-o", s(&out), "--width", "10"], &out, 1, "wide.png");
}

#[test]
fn bench_quick_writes_every_competitor_with_the_csv_columns() {
    // Speed is never asserted here: this checks that the benchmark runs
    // and reports every competitor and CSV column it documents.
    let dir = tmpdir();
    let csv = dir.path().join("bench.csv");
    let o = run(&["bench", "--quick", "--no-cpu", "--csv", csv.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for col in ["job", "competitor", "mpix_per_s"] {
        assert!(header.contains(&col), "{header:?}");
    }
    for who in
        ["nyquist-gpu host-to-host", "nyquist-gpu device-resident", "nyquist-gpu cold start", "fast_image_resize"]
    {
        assert_eq!(text.lines().filter(|l| l.split(',').nth(1) == Some(who)).count(), 8, "{who}");
    }
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("copy bandwidth") && stdout.contains("per-pass breakdown"), "{stdout}");
}

#[test]
fn geometry_takes_imagemagick_and_vips_forms_fit_fill_and_only_shrink() {
    // coffee.png is 600x400 (3:2).
    let dir = tmpdir();
    let input = asset("coffee.png");
    let resize = |name: &str, args: &[&str]| -> (image::RgbImage, String) {
        let out = dir.path().join(name);
        let mut all = vec!["resize", s(&input), "-o", s(&out)];
        all.extend(args);
        let o = run(&all);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{args:?}: {err}");
        (image::open(&out).unwrap().to_rgb8(), err)
    };
    let dims = |i: &image::RgbImage| (i.width(), i.height());
    for (args, want) in [
        (&["--fit", "256x256"][..], (256, 171)),
        (&["--fit", "256"], (256, 171)),
        (&["--fit", "1000x100"], (150, 100)),
        (&["--fill", "256x256"], (256, 256)),
        (&["--size", "256"], (256, 171)),
        (&["--size", "256x"], (256, 171)),
        (&["--size", "x100"], (150, 100)),
        (&["--scale", "50%"], (300, 200)),
        (&["--width", "300", "--only-shrink"], (300, 200)),
        (&["--fit", "2000x2000", "--only-shrink"], (600, 400)),
        (&["--size", "1000x1000>"], (600, 400)),
    ] {
        let (img, _) = resize("g.png", args);
        assert_eq!(dims(&img), want, "{args:?}");
    }
    // An exact size that changes the aspect says so; one that keeps it does not.
    assert!(resize("a.png", &["--size", "256x256"]).1.contains("aspect changed from 3:2 to 1:1"));
    assert!(!resize("b.png", &["--size", "300x200"]).1.contains("aspect changed"));
    // A fill is the centred crop of the box's aspect, resized: the same bits.
    let (fill, _) = resize("fill.png", &["--fill", "256x256"]);
    let (crop, _) = resize("crop.png", &["--crop", "100,0,400,400", "--size", "256x256"]);
    assert!(fill == crop, "--fill 256x256 is --crop 100,0,400,400 --size 256x256");
    let (west, _) = resize("west.png", &["--fill", "100x200", "--gravity", "west"]);
    let (west_crop, _) = resize("west-crop.png", &["--crop", "0,0,200,400", "--size", "100x200"]);
    assert!(west == west_crop, "--gravity west keeps the left edge");
    // Shrink-only leaves an image the size would not shrink as it is.
    let (same, err) = resize("same.png", &["--width", "1000", "--only-shrink"]);
    assert!(same == image::open(&input).unwrap().to_rgb8() && err.contains("left as it is"), "{err}");
    // Usage errors name the flag and the value.
    let out = dir.path().join("never.png");
    let o = s(&out);
    let g = s(&input);
    expect_failure(&["resize", g, "-o", o, "--width", "-5"], &out, 2, "--width must be a positive integer, got -5");
    expect_failure(&["resize", g, "-o", o, "--width=-5"], &out, 2, "--width must be a positive integer, got -5");
    expect_failure(&["resize", g, "-o", o, "--height", "abc"], &out, 2, "--height must be a positive integer");
    expect_failure(&["resize", g, "-o", o, "--fit", "3x"], &out, 2, "--fit expects WxH or N");
    expect_failure(&["resize", g, "-o", o, "--fill", "0x10"], &out, 2, "must be at least 1");
    expect_failure(&["resize", g, "-o", o, "--fill", "10x10", "--gravity", "up"], &out, 2, "unknown --gravity up");
    expect_failure(&["resize", g, "-o", o, "--scale", "0%"], &out, 2, "positive number or percentage");
    expect_failure(&["resize", g, "-o", o, "--size", "-3x4"], &out, 2, "--size WxH: W must be a positive integer");
    expect_failure(&["resize", g, "-o", o, "--fit", "10x10", "--fill", "10x10"], &out, 2, "cannot be used");
}

#[test]
fn batch_takes_the_same_geometry() {
    let dir = tmpdir();
    let out = dir.path().join("out");
    let pattern = format!("{}/*.png", common::asset("").display());
    let o = run(&["batch", &pattern, "-o", s(&out), "--fit", "64x64", "--format", "png"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut n = 0;
    for e in std::fs::read_dir(&out).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "png") {
            let (w, h) = image::image_dimensions(&p).unwrap();
            assert!(w.max(h) == 64 && w <= 64 && h <= 64, "{}: {w}x{h}", p.display());
            n += 1;
        }
    }
    assert!(n >= 4, "{n} outputs");
}

#[test]
fn usage_errors_keep_clap_s_help_and_bare_nyquist_prints_usage() {
    let dir = tmpdir();
    let out = dir.path().join("x.png");
    let (g, o) = (asset("coffee.png"), s(&out).to_string());
    let g = s(&g);
    expect_failure(&["resize", g, "--width", "10"], &out, 2, "not provided: --output <OUT>");
    expect_failure(&["resize", g, "-o", &o, "--filtr", "mitchell"], &out, 2, "a similar argument exists: '--filter'");
    expect_failure(
        &["resize", g, "-o", &o, "--width", "4", "--edge", "mirrror"],
        &out,
        2,
        "possible values: renormalise",
    );
    expect_failure(
        &["resize", g, "-o", &o, "--width", "4", "--edge", "mirrror"],
        &out,
        2,
        "similar value exists: 'mirror'",
    );
    for args in [&["resize", g, "--width", "10"][..], &["resize", g, "-o", &o, "--filtr", "mitchell"]] {
        let err = String::from_utf8_lossy(&run(args).stderr).into_owned();
        assert!(err.lines().count() <= 2 && !err.contains("Usage:") && !err.contains("For more"), "{args:?}: {err}");
    }
    let bare = run(&[]);
    let err = String::from_utf8_lossy(&bare.stderr);
    assert_eq!(bare.status.code(), Some(2));
    assert!(err.contains("Usage: nyquist <COMMAND>") && err.contains("resize"), "{err}");
}

#[test]
fn resize_never_replaces_its_input_and_names_a_directory_output() {
    let dir = tmpdir();
    let copy = dir.path().join("c.png");
    std::fs::copy(asset("coffee.png"), &copy).unwrap();
    let before = std::fs::read(&copy).unwrap();
    let o = run(&["resize", s(&copy), "-o", s(&copy), "--width", "10"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is the input; give --overwrite"), "{err}");
    assert_eq!(std::fs::read(&copy).unwrap(), before, "the input is untouched");
    let o = run(&["resize", s(&copy), "-o", s(&copy), "--width", "10", "--overwrite", "-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(image::image_dimensions(&copy).unwrap(), (10, 7));
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    for target in [sub.clone(), dir.path().join("sub/")] {
        let o = run(&["resize", s(&asset("coffee.png")), "-o", s(&target), "--width", "10"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2));
        assert!(err.contains("is a directory"), "{err}");
    }
}

#[test]
fn filters_and_info_read_as_text() {
    let f = String::from_utf8_lossy(&run(&["filters"]).stdout).into_owned();
    let row = f.lines().find(|l| l.starts_with("lanczos2, lanczos3, lanczos4")).unwrap();
    assert!(row.contains("2, 3, 4"), "each lanczos's own support: {row}");
    let i = String::from_utf8_lossy(&run(&["info"]).stdout).into_owned();
    let enabled = i.lines().find(|l| l.trim_start().starts_with("enabled:")).unwrap();
    assert!(!enabled.contains("Features {") && !enabled.contains("FeaturesWGPU"), "{enabled}");
}

#[test]
fn zoneplate_refuses_unused_parameters_and_formats_that_lose_its_values() {
    let d = tmpdir();
    let out = d.path().join("z.png");
    let o = s(&out);
    expect_failure(
        &["zoneplate", "-o", o, "--size", "64x64", "--exact", "--spp", "64"],
        &out,
        2,
        "--spp does not apply",
    );
    expect_failure(&["zoneplate", "-o", o, "--size", "64x64", "--exact", "--pattern", "sobol"], &out, 2, "--pattern");
    expect_failure(&["zoneplate", "-o", o, "--size", "64x64", "--adaptive", "--spp", "4"], &out, 2, "--spp");
    let tif = d.path().join("z.tif");
    expect_failure(&["zoneplate", "-o", s(&tif), "--size", "64x64", "--bits", "16"], &tif, 2, "--bits applies to .png");
    for ext in ["jpg", "webp", "bmp"] {
        let bad = d.path().join(format!("z.{ext}"));
        expect_failure(
            &["zoneplate", "-o", s(&bad), "--size", "64x64"],
            &bad,
            2,
            "zoneplate writes .png, .tif or .exr",
        );
    }
    let ok = run(&["zoneplate", "-o", o, "--size", "64x64", "--exact", "-q"]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
}

#[test]
fn view_fails_like_resize_on_a_missing_or_bad_image() {
    let d = tmpdir();
    let missing = d.path().join("missing.png");
    let bad = d.path().join("bad.png");
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\nnot a png").unwrap();
    for p in [&missing, &bad] {
        // No window opens (and none is needed): the image is read first.
        let o =
            Command::new(env!("CARGO_BIN_EXE_nyquist")).args(["view", s(p)]).env_remove("DISPLAY").output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{}: {err}", p.display());
        assert!(err.contains(s(p)), "the error names the file: {err}");
        assert!(!err.contains(".cargo") && !err.contains(".rs:"), "no source path reaches the user: {err}");
    }
}

#[test]
fn without_a_display_view_says_so_without_source_paths() {
    let o = Command::new(env!("CARGO_BIN_EXE_nyquist"))
        .args(["view"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("it needs a display"), "{err}");
    assert!(!err.contains(".cargo") && !err.contains(".rs:"), "no source path reaches the user: {err}");
}

#[test]
fn a_dash_reads_standard_input_and_writes_standard_output() {
    use std::io::Write;
    use std::process::Stdio;
    let bytes = std::fs::read(asset("horse.png")).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_nyquist"))
        .args(["resize", "-", "-o", "-", "--width", "50", "--format", "webp"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(&bytes));
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::load_from_memory(&o.stdout).unwrap();
    assert_eq!((img.width(), img.height()), (50, 41));
    assert_eq!(image::guess_format(&o.stdout).unwrap(), image::ImageFormat::WebP);
    assert!(String::from_utf8_lossy(&o.stderr).contains("standard input 400x328 -> standard output 50x41"));
    // --format names standard output's format only.
    let d = tmpdir();
    let out = d.path().join("x.png");
    let h = asset("horse.png");
    expect_failure(
        &["resize", s(&h), "-o", s(&out), "-W", "5", "--format", "png"],
        &out,
        2,
        "--format applies to -o -",
    );
    let o = run(&["resize", s(&h), "-o", "-", "-W", "5", "--format", "gif"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(o.stdout.is_empty());
}

#[test]
fn jpegs_shrink_on_load_in_srgb_light_unless_exact_decode_and_png_compression_keeps_the_pixels() {
    let dir = tmpdir();
    // A JPEG large enough that a 64-wide output leaves room for 1/8 scale.
    let big = dir.path().join("big.jpg");
    let o = run(&["resize", s(&asset("coffee.png")), "-o", s(&big), "--width", "1200"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let small = dir.path().join("small.png");
    let o = run(&["resize", s(&big), "-o", s(&small), "--width", "64", "--light", "srgb"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && err.contains("decoded at 1/8 scale"), "{err}");
    // Linear light (the default) decodes whole: a scaled IDCT would average
    // the stored values.
    for extra in [&[][..], &["--light", "srgb", "--exact-decode"][..]] {
        let o = run(&[&["resize", s(&big), "-o", s(&small), "--width", "64"][..], extra].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success() && !err.contains("decoded at"), "{extra:?}: {err}");
    }
    // Every level writes the same pixels; best is no larger than fast.
    let (fast, best) = (dir.path().join("fast.png"), dir.path().join("best.png"));
    for (out, level) in [(&fast, "fast"), (&best, "best")] {
        let o = run(&["resize", s(&asset("coffee.png")), "-o", s(out), "--width", "200", "--png-compression", level]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(image::open(&fast).unwrap(), image::open(&best).unwrap());
    assert!(std::fs::metadata(&best).unwrap().len() <= std::fs::metadata(&fast).unwrap().len());
    let (coffee, bad) = (asset("coffee.png"), dir.path().join("bad.png"));
    let args = ["resize", s(&coffee), "-o", s(&bad), "--width", "9", "--png-compression", "max"];
    expect_failure(&args, &bad, 2, "png-compression");
}

#[test]
fn data_options_reach_the_command_and_bad_ones_are_usage_errors() {
    let dir = tmpdir();
    let mask = dir.path().join("mask.png");
    image::GrayImage::from_fn(40, 30, |x, y| image::Luma([[10, 30, 200][((x + 2 * y) / 3) as usize % 3]]))
        .save(&mask)
        .unwrap();
    let out = dir.path().join("out.png");
    for filter in ["nearest", "point"] {
        let o = run(&["resize", s(&mask), "-o", s(&out), "--size", "13x9", "--filter", filter, "-q"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let img = image::open(&out).unwrap().to_luma8();
        assert!(img.pixels().all(|p| [10, 30, 200].contains(&p[0])), "--filter {filter} keeps the labels");
    }
    let o = run(&["resize", s(&mask), "-o", s(&out), "--width", "13", "--light", "stored", "--alpha", "none"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && err.contains("stored light"), "{err}");
    let o = run(&["resize", s(&mask), "-o", s(&out), "--width", "13", "--light", "srgb", "-q"]);
    assert!(o.status.success(), "srgb is stored light's old name");
    let bad = dir.path().join("bad.png");
    expect_failure(&["resize", s(&mask), "-o", s(&bad), "--width", "9", "--alpha", "straight"], &bad, 2, "alpha");
    expect_failure(&["resize", s(&mask), "-o", s(&bad), "--width", "9", "--profile", "p3"], &bad, 2, "profile");
}
