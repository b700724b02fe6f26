//! The facade ([`nyquist::Resizer`]): the five-line library. Its defaults
//! are `nyquist resize`'s, so its output is the CLI's to the bit, on the GPU
//! and on the CPU reference, and its errors name what is wrong.

use crate::common;

use std::process::Command;

use common::asset;
use nyquist::{Backend, EdgeMode, Filter, Light, ResizeError, ResizeOptions, Resizer, SizeRequest};

fn cli(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_nyquist")).args(args).output().expect("run nyquist");
    assert!(out.status.success(), "nyquist {args:?}: {}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn the_facade_gives_the_clis_bits_on_the_gpu_and_the_cpu() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = Resizer::gpu().unwrap_or_else(|e| panic!("GPU tests need an adapter (lavapipe): {e}"));
    assert!(gpu.is_gpu() && gpu.describe().starts_with("gpu: "));
    let cpu = Resizer::cpu();
    assert!(!cpu.is_gpu());
    for (name, options, flags) in [
        ("chelsea.png", ResizeOptions::width(97), vec!["--width", "97"]),
        (
            "coffee.png",
            ResizeOptions::scale(0.3).filter(Filter::LANCZOS3),
            vec!["--scale", "0.3", "--filter", "lanczos3"],
        ),
        (
            "camera.png",
            ResizeOptions::size(64, 80).edge(EdgeMode::Clamp).light(Light::Stored),
            vec!["--size", "64x80", "--edge", "clamp", "--light", "srgb"],
        ),
        ("retina.jpg", ResizeOptions::height(50), vec!["--height", "50"]),
    ] {
        let input = asset(name);
        // nyquist's own decoder (libjpeg-turbo for JPEG), as the CLI reads.
        let img = nyquist::image_io::load(&input).unwrap();
        for (engine, r, backend) in [("gpu", &gpu, Backend::Gpu), ("cpu", &cpu, Backend::Cpu)] {
            let options = options.clone().backend(backend);
            let cli_out = dir.path().join(format!("cli-{engine}-{name}.png"));
            let mut args = vec!["resize", input.to_str().unwrap(), "-o", cli_out.to_str().unwrap(), "-q"];
            args.extend(&flags);
            args.extend(["--backend", engine]);
            // An image in memory is resized from its full size: the CLI
            // decodes at full size too.
            let exact: Vec<&str> = args.iter().copied().chain(["--exact-decode"]).collect();
            cli(&exact);
            let want = image::open(&cli_out).unwrap();
            let got = r.resize(&img, &options).unwrap();
            assert_eq!(got.color(), img.color(), "{name} {engine}: the layout is the input's");
            assert_eq!(
                got.to_rgba16().as_raw(),
                want.to_rgba16().as_raw(),
                "{name} {engine}: resize differs from the CLI"
            );
            let file_out = dir.path().join(format!("file-{engine}-{name}.png"));
            let exact_options = nyquist::ResizeOptions { exact_decode: true, ..options.clone() };
            r.resize_file(&input, &file_out, &exact_options).unwrap();
            assert_eq!(
                image::open(&file_out).unwrap().to_rgba16().as_raw(),
                want.to_rgba16().as_raw(),
                "{name} {engine}"
            );
            // A file, with shrink-on-load as the CLI does it by default.
            cli(&args);
            let want = image::open(&cli_out).unwrap();
            r.resize_file(&input, &file_out, &options).unwrap();
            assert_eq!(
                image::open(&file_out).unwrap().to_rgba16().as_raw(),
                want.to_rgba16().as_raw(),
                "{name} {engine}"
            );
        }
    }
}

#[test]
fn resizer_new_takes_the_gpu_where_there_is_one() {
    // CI has lavapipe: the fallback to the CPU must not hide a missing
    // adapter there.
    assert!(Resizer::new().is_gpu());
}

#[test]
fn bad_options_and_files_are_one_line_errors_naming_the_problem() {
    let r = Resizer::cpu();
    let img = image::DynamicImage::new_rgba8(8, 8);
    let err = |o: ResizeOptions| r.resize(&img, &o).unwrap_err();
    for (options, words) in [
        (ResizeOptions::width(0), "width must be at least 1"),
        (ResizeOptions::height(0), "height must be at least 1"),
        (ResizeOptions::scale(-1.0), "positive finite"),
        (ResizeOptions::scale(f64::NAN), "positive finite"),
        (ResizeOptions::new(SizeRequest::Both(1 << 20, 1 << 20)), "too large"),
    ] {
        let e = err(options.clone());
        assert!(matches!(e, ResizeError::Options(_) | ResizeError::Plan(_)), "{options:?}: {e:?}");
        let text = e.to_string();
        assert!(text.contains(words) && !text.contains('\n'), "{options:?}: {text}");
    }
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing.png");
    let e = r.resize_file(&missing, dir.path().join("out.png"), &ResizeOptions::width(4)).unwrap_err();
    assert!(matches!(e, ResizeError::Io(_)) && e.to_string().contains("missing.png"), "{e}");
    let e = r.resize_file(asset("chelsea.png"), dir.path().join("out.xyz"), &ResizeOptions::width(4)).unwrap_err();
    assert!(matches!(e, ResizeError::Io(_)) && e.to_string().contains("out.xyz"), "{e}");
}

#[test]
fn fit_fill_and_only_shrink_give_the_clis_bits() {
    let dir = tempfile::tempdir().unwrap();
    let r = Resizer::gpu().unwrap();
    let input = asset("coffee.png");
    let img = image::open(&input).unwrap();
    for (options, flags) in [
        (ResizeOptions::fit(200, 200), vec!["--fit", "200x200"]),
        (ResizeOptions::fill(120, 160), vec!["--fill", "120x160"]),
        (ResizeOptions::width(900).only_shrink(), vec!["--width", "900", "--only-shrink"]),
        (ResizeOptions::width(90).only_shrink(), vec!["--width", "90", "--only-shrink"]),
    ] {
        let out = dir.path().join("cli.png");
        // The same backend on both sides: under auto the CLI runs a job
        // this small on the f64 reference, which rounds apart from f32.
        let mut args = vec!["resize", input.to_str().unwrap(), "-o", out.to_str().unwrap(), "-q", "--backend", "gpu"];
        args.extend(&flags);
        cli(&args);
        let want = image::open(&out).unwrap();
        let got = r.resize(&img, &options.backend(Backend::Gpu)).unwrap();
        assert_eq!(got.to_rgba16().as_raw(), want.to_rgba16().as_raw(), "{flags:?}");
    }
    // Left as it is: the very pixels.
    let same = r.resize(&img, &ResizeOptions::fit(4000, 4000).only_shrink()).unwrap();
    assert_eq!(same.to_rgba8().as_raw(), img.to_rgba8().as_raw());
}

#[test]
fn a_callers_buffer_resizes_as_the_image_it_holds_on_the_gpu_and_the_cpu() {
    use nyquist::image_io::Layout;
    let photo = image::open(asset("chelsea.png")).unwrap();
    let layouts = [photo.to_luma8().into(), photo.to_rgba16().into(), photo.to_rgb32f().into()];
    for resizer in [Resizer::gpu().expect("a GPU adapter (lavapipe at least)"), Resizer::cpu()] {
        for img in &layouts {
            let img: &image::DynamicImage = img;
            let options = ResizeOptions::width(97);
            let want = resizer.resize(img, &options).unwrap();
            let size = (img.width() as usize, img.height() as usize);
            let got = resizer.resize_bytes(img.as_bytes(), Layout::of(img), size, &options).unwrap();
            assert_eq!(got, want, "{:?} on {}", Layout::of(img), resizer.describe());
        }
        // A buffer that does not hold the size is refused, not read past.
        let img = &layouts[0];
        let short = &img.as_bytes()[1..];
        let e = resizer.resize_bytes(short, Layout::of(img), (451, 300), &ResizeOptions::width(9)).unwrap_err();
        assert!(e.to_string().contains("bytes do not hold a 451x300"), "{e}");
    }
}
