//! Fuzzing on stable Rust (no cargo-fuzz): bounded, deterministic mutation
//! of image files fed to the decoder, and random argument vectors fed to the
//! CLI. The rule: a clear error or success, never a panic or a hang.
//! `NYQUIST_FUZZ_ITERS` raises the iteration counts for longer runs.

#[path = "../../tests/common/mod.rs"]
mod common;

use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use common::Rng;

fn iters(default: usize) -> usize {
    std::env::var("NYQUIST_FUZZ_ITERS").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn corpus() -> Vec<PathBuf> {
    let d = common::repo_root().join("tests/data");
    let mut v: Vec<PathBuf> = std::fs::read_dir(&d)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e != "md"))
        .collect();
    v.sort();
    v.push(common::asset("horse.png"));
    v.push(common::asset("retina.jpg"));
    v
}

/// Flips, inserts, deletes and truncates bytes.
fn mutate(rng: &mut Rng, data: &[u8]) -> Vec<u8> {
    let mut d = data.to_vec();
    for _ in 0..1 + rng.next_u64() % 8 {
        if d.is_empty() {
            d.push(rng.next_u64() as u8);
            continue;
        }
        let i = (rng.next_u64() as usize) % d.len();
        match rng.next_u64() % 4 {
            0 => d[i] ^= 1 << (rng.next_u64() % 8),
            1 => d[i] = rng.next_u64() as u8,
            2 => d.insert(i, rng.next_u64() as u8),
            _ => d.truncate(i),
        }
    }
    d
}

#[test]
fn the_corrupt_corpus_gives_clear_errors() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    for p in corpus() {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name.starts_with("seed") || p.starts_with(common::repo_root().join("assets")) {
            assert!(nyquist::image_io::load(&p).is_ok(), "{name} is a valid seed");
            continue;
        }
        let e = nyquist::image_io::load(&p).expect_err(&name);
        let msg = e.to_string();
        assert!(msg.contains(&name) && !msg.contains('\n'), "{name}: {msg}");
        // And through the CLI: exit 1, one line, no output.
        let out = dir.path().join("o.png");
        let o = Command::new(env!("CARGO_BIN_EXE_nyquist"))
            .args(["resize", p.to_str().unwrap(), "-o", out.to_str().unwrap(), "--width", "4"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(!out.exists());
    }
}

#[test]
fn mutated_images_never_panic_the_decoder_or_the_resampler() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let seeds: Vec<Vec<u8>> = corpus().iter().map(|p| std::fs::read(p).unwrap()).filter(|d| !d.is_empty()).collect();
    let mut rng = Rng::new(2026);
    let deadline = Instant::now() + Duration::from_secs(60);
    let (mut ok, mut err) = (0, 0);
    for n in 0..iters(400) {
        if Instant::now() > deadline {
            break;
        }
        let seed = &seeds[(rng.next_u64() as usize) % seeds.len()];
        let data = mutate(&mut rng, seed);
        let p = dir.path().join(format!("m{n}.bin"));
        std::fs::write(&p, &data).unwrap();
        let r = std::panic::catch_unwind(|| {
            let img = nyquist::image_io::load(&p)?;
            // A decoded image must also survive a resample on the CPU.
            let (w, h) = (img.width() as usize, img.height() as usize);
            if w * h <= 1 << 20 {
                let plan = nyquist::Plan::new(&nyquist::ResizeSpec::new(
                    nyquist::Filter::MITCHELL,
                    (w, h),
                    (w.div_ceil(3), h.div_ceil(3)),
                ))
                .expect("sizes from a decoded image are valid");
                let _ = nyquist::resize::resample_cpu(
                    &plan,
                    nyquist::image_io::to_working(&img, nyquist::image_io::Light::Linear),
                );
            }
            Ok::<_, nyquist::image_io::ImageIoError>(())
        });
        match r {
            Ok(Ok(())) => ok += 1,
            Ok(Err(_)) => err += 1,
            Err(_) => panic!("mutation {n} panicked (input kept at {})", p.display()),
        }
        let _ = std::fs::remove_file(&p);
    }
    eprintln!("{ok} mutated files decoded, {err} refused with an error, no panic");
    assert!(err > 0, "the mutations should break some files");
}

#[test]
fn random_command_lines_never_panic() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let input = common::asset("horse.png");
    let flags: &[(&str, &[&str])] = &[
        ("--width", &["0", "1", "17", "-3", "abc", "99999999", "1e3"]),
        ("--height", &["0", "5", "nan"]),
        ("--size", &["10x10", "0x5", "x", "10x", "3000000x1", "7X9"]),
        ("--scale", &["0.5", "0", "-1", "inf", "nan", "1e-9", "1e9"]),
        ("--filter", &["mitchell", "lanczos", "nope", "", "kaiser", "cubic", "box", "gaussian"]),
        ("--b", &["0.3", "nan", "1e308", "-1e308"]),
        ("--c", &["0.3", "inf"]),
        ("--lobes", &["0", "1", "64", "65", "-1"]),
        ("--beta", &["0", "700", "701", "-1"]),
        ("--sigma", &["0.5", "0", "1e9"]),
        ("--shift", &["0,0", "1e6,0.25", "nan,1", "1", "a,b"]),
        ("--crop", &["0,0,10,10", "-5,-5,3,3", "0,0,0,1", "1,2,3", "1e12,0,1,1"]),
        ("--edge", &["clamp", "wrap", "mirror", "bad"]),
        ("--light", &["srgb", "linear", "x"]),
        ("--backend", &["cpu", "gpu", "tpu"]),
        ("--quality", &["0", "50", "101"]),
        ("--nonfinite", &["zero", "error", "maybe"]),
        ("--window", &["hann", "square"]),
    ];
    let outs = ["o.png", "o.jpg", "o.exr", "o.tif", "o.bmp", "noext", "missing/dir/o.png"];
    let mut rng = Rng::new(7);
    for n in 0..iters(60) {
        let out = dir.path().join(outs[(rng.next_u64() as usize) % outs.len()]);
        let mut args: Vec<String> =
            vec!["resize".into(), input.to_str().unwrap().into(), "-o".into(), out.to_str().unwrap().into()];
        for _ in 0..rng.next_u64() % 4 {
            let (flag, values) = flags[(rng.next_u64() as usize) % flags.len()];
            args.push(flag.into());
            args.push(values[(rng.next_u64() as usize) % values.len()].into());
        }
        let o = Command::new(env!("CARGO_BIN_EXE_nyquist")).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let code = o.status.code();
        assert!(matches!(code, Some(0..=2)), "run {n} {args:?}: exit {code:?}: {err}");
        assert!(!err.contains("panicked"), "run {n} {args:?}: {err}");
        if code != Some(0) {
            // One line, and for a usage error perhaps clap's tip on a second.
            let lines: Vec<&str> =
                err.lines().filter(|l| !l.contains("XDG_RUNTIME_DIR") && !l.starts_with("warning:")).collect();
            let short =
                lines.len() == 1 || (lines.len() == 2 && code == Some(2) && lines[1].trim_start().starts_with("tip:"));
            assert!(short, "run {n} {args:?}: errors are a line (and a tip): {err}");
        }
    }
}

/// Small seeds in each format the long run covers, made by nyquist's own
/// encoders from a bundled photo: PNG (grey, RGB, 16-bit RGBA), JPEG
/// (colour and grey), TIFF (8- and 16-bit) and EXR.
fn format_seeds() -> Vec<(&'static str, Vec<u8>)> {
    use image::DynamicImage as D;
    use nyquist::image_io::{encode, Encoding, OutFormat};
    let photo = nyquist::image_io::load(&common::asset("chelsea.png")).unwrap();
    let small = photo.resize_exact(40, 24, image::imageops::FilterType::Triangle);
    let variants: [(&str, OutFormat, D); 8] = [
        ("png", OutFormat::Png, D::ImageLuma8(small.to_luma8())),
        ("png", OutFormat::Png, D::ImageRgb8(small.to_rgb8())),
        ("png", OutFormat::Png, D::ImageRgba16(small.to_rgba16())),
        ("jpg", OutFormat::Jpeg, D::ImageRgb8(small.to_rgb8())),
        ("jpg", OutFormat::Jpeg, D::ImageLuma8(small.to_luma8())),
        ("tif", OutFormat::Tiff, D::ImageRgb8(small.to_rgb8())),
        ("tif", OutFormat::Tiff, D::ImageRgba16(small.to_rgba16())),
        ("exr", OutFormat::Exr, D::ImageRgb32F(small.to_rgb32f())),
    ];
    variants
        .into_iter()
        .map(|(ext, format, img)| {
            let mut out = std::io::Cursor::new(Vec::new());
            encode(&img, format, Encoding::default(), None, &mut out).unwrap();
            (ext, out.into_inner())
        })
        .collect()
}

/// The long run: `NYQUIST_FUZZ_ITERS=1000000` feeds a million mutated
/// PNG, JPEG, TIFF and EXR files through decode (with shrink-on-load at
/// each scale) and the device path, with no time limit; without it, CI
/// runs a slice of at most 90 s. A mutation that runs a minute is a hang:
/// the run stops with its bytes kept.
#[test]
fn mutated_files_survive_decode_shrink_on_load_and_the_device_path() {
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    use std::sync::{Arc, Mutex};
    let long = std::env::var_os("NYQUIST_FUZZ_ITERS").is_some();
    let n_iters = iters(3000);
    let seeds = format_seeds();
    let gpu = common::gpu();
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let start = Instant::now();
    let deadline = (!long).then(|| start + Duration::from_secs(90));
    // The watchdog: the iteration in flight and when it started (ms since
    // `start`), and its bytes.
    let current = Arc::new((AtomicU64::new(0), AtomicU64::new(0), Mutex::new(Vec::<u8>::new())));
    let finished = Arc::new(AtomicBool::new(false));
    // Set however the test ends, so that a real failure is not followed by
    // a false hang.
    struct Done(Arc<AtomicBool>);
    impl Drop for Done {
        fn drop(&mut self) {
            self.0.store(true, Ordering::SeqCst);
        }
    }
    let _done = Done(finished.clone());
    let keep = dir.path().join("hang.bin");
    let watchdog = {
        let (current, finished, keep) = (current.clone(), finished.clone(), keep.clone());
        std::thread::spawn(move || {
            while !finished.load(Ordering::SeqCst) {
                std::thread::sleep(Duration::from_millis(500));
                let since = current.1.load(Ordering::SeqCst);
                if start.elapsed().as_millis() as u64 > since + 60_000 && !finished.load(Ordering::SeqCst) {
                    let bytes = current.2.lock().map(|b| b.clone()).unwrap_or_default();
                    let _ = std::fs::write(&keep, bytes);
                    eprintln!(
                        "mutation {} ran over a minute (kept at {})",
                        current.0.load(Ordering::SeqCst),
                        keep.display()
                    );
                    std::process::abort();
                }
            }
        })
    };
    let mut rng = Rng::new(2027);
    let (mut decoded, mut refused, mut shrunk, mut device_ok, mut device_err) = (0u64, 0u64, 0u64, 0u64, 0u64);
    let mut per_format = std::collections::BTreeMap::<&str, u64>::new();
    let mut n = 0;
    while n < n_iters && deadline.is_none_or(|d| Instant::now() < d) {
        let (ext, seed) = &seeds[(rng.next_u64() as usize) % seeds.len()];
        let data = mutate(&mut rng, seed);
        current.0.store(n as u64, Ordering::SeqCst);
        current.1.store(start.elapsed().as_millis() as u64, Ordering::SeqCst);
        if let Ok(mut b) = current.2.lock() {
            b.clone_from(&data);
        }
        *per_format.entry(ext).or_default() += 1;
        let denom = [1u32, 2, 4, 8][(rng.next_u64() % 4) as usize];
        let light =
            if rng.next_u64() % 2 == 0 { nyquist::image_io::Light::Linear } else { nyquist::image_io::Light::Stored };
        let name = PathBuf::from(format!("m{n}.{ext}"));
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let loaded = nyquist::image_io::load_bytes(data.clone(), &name, &|_| denom)?;
            let img = &loaded.image;
            let (w, h) = (img.width() as usize, img.height() as usize);
            let mut on_device = None;
            if w * h <= 1 << 20 {
                // Down to a third, or up to twice for the smallest.
                let dst = if w * h < 256 { (2 * w, 2 * h) } else { (w.div_ceil(3), h.div_ceil(3)) };
                let spec = nyquist::ResizeSpec::new(nyquist::Filter::MITCHELL, (w, h), dst);
                let plan = nyquist::Plan::new(&spec).expect("sizes from a decoded image are valid");
                let layout = nyquist::image_io::Layout::of(img);
                let out = nyquist::resize::resize_stored(img, &plan, light, layout, nyquist::resize::Engine::Gpu(gpu));
                if let Ok(o) = &out {
                    assert_eq!((o.width() as usize, o.height() as usize), dst, "the device gives the size asked for");
                }
                on_device = Some(out.is_ok());
            }
            Ok::<_, nyquist::image_io::ImageIoError>((loaded.shrink > 1, on_device))
        }));
        match r {
            Ok(Ok((s, dev))) => {
                decoded += 1;
                shrunk += u64::from(s);
                match dev {
                    Some(true) => device_ok += 1,
                    Some(false) => device_err += 1,
                    None => {}
                }
            }
            Ok(Err(e)) => {
                refused += 1;
                let msg = e.to_string();
                assert!(!msg.contains('\n') && msg.contains(&*name.to_string_lossy()), "mutation {n}: {msg:?}");
            }
            Err(_) => {
                let kept = dir.path().join(format!("panic-{n}.{ext}"));
                std::fs::write(&kept, &data).unwrap();
                let _ = dir.keep();
                panic!("mutation {n} panicked (input kept at {})", kept.display());
            }
        }
        n += 1;
    }
    finished.store(true, Ordering::SeqCst);
    watchdog.join().unwrap();
    let peak = common::status_mib("VmHWM");
    eprintln!(
        "{n} mutations ({per_format:?}) in {:.1} s: {decoded} decoded ({shrunk} shrunk on load), {refused} refused; \
         device path {device_ok} ok, {device_err} errors; no panic, no hang; peak RSS {peak:.0} MiB",
        start.elapsed().as_secs_f64(),
    );
    assert!(refused > 0 && decoded > 0 && device_ok > 0, "the slice reached every stage");
    // Shrink-on-load is libjpeg-turbo's.
    assert!(shrunk > 0 || !cfg!(feature = "turbojpeg"), "no JPEG was shrunk on load");
    // The decoders' limits bound what a file can make nyquist allocate:
    // 2^29 pixels of 3 bytes, with the device's own memory on top.
    assert!(peak < 4096.0, "peak RSS {peak:.0} MiB");
}
