//! Every option of `nyquist resize` through the library and through the
//! command, compared byte for byte (each on the f64 reference, a dozen on
//! the device too): the command parses into
//! `ResizeOptions` and runs the library's one file pipeline, so the same
//! options must write the same file.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use nyquist::filter::{Filter, FilterParams};
use nyquist::image_io::{OutDepth, PngCompression};
use nyquist::plan::NonFinite;
use nyquist::{Backend, EdgeMode, FileJob, Gravity, Light, ResizeOptions, Resizer};

/// A filter as the library's user names it.
fn filter(name: Option<&str>, p: FilterParams) -> Filter {
    Filter::resolve(name, &p, "mitchell").unwrap()
}

/// One case: the command's arguments, the library's options, the input and
/// the output's extension.
struct Case {
    args: &'static [&'static str],
    options: ResizeOptions,
    input: PathBuf,
    ext: &'static str,
}

fn case(args: &'static [&'static str], options: ResizeOptions) -> Case {
    Case { args, options, input: common::asset("astronaut.png"), ext: "png" }
}

/// A 48×40 RGBA f32 TIFF with a NaN and an infinity, for the non-finite
/// policies.
fn float_tiff(dir: &Path) -> PathBuf {
    let img = image::Rgba32FImage::from_fn(48, 40, |x, y| {
        let v = (x as f32 * 0.02 + y as f32 * 0.01).fract();
        image::Rgba([v, 1.0 - v, 0.5, 0.25 + v / 2.0])
    });
    let mut img = img;
    img.get_pixel_mut(7, 9).0[1] = f32::NAN;
    img.get_pixel_mut(30, 21).0[0] = f32::INFINITY;
    let path = dir.join("specials.tif");
    let tiff = nyquist::image_io::OutFormat::Tiff;
    nyquist::image_io::save(&image::DynamicImage::ImageRgba32F(img), &path, tiff, Default::default(), None).unwrap();
    path
}

#[test]
fn every_resize_option_writes_the_same_bytes_from_the_library_and_the_command() {
    let dir = tempfile::tempdir().unwrap();
    let cpu = |o: ResizeOptions| o.backend(Backend::Cpu);
    let p = FilterParams::default;
    let mut cases = vec![
        case(&["--width", "100"], ResizeOptions::width(100)),
        case(&["--height", "90"], ResizeOptions::height(90)),
        case(&["--width", "100", "--height", "50"], ResizeOptions::size(100, 50)),
        case(&["--size", "120x70"], ResizeOptions::size(120, 70)),
        case(&["--scale", "0.3"], ResizeOptions::scale(0.3)),
        case(&["--fit", "120x80"], ResizeOptions::fit(120, 80)),
        case(&["--fill", "120x80"], ResizeOptions::fill(120, 80)),
        case(
            &["--fill", "120x80", "--gravity", "north-east"],
            ResizeOptions::fill(120, 80).gravity(Gravity::NorthEast),
        ),
        case(
            &["--width", "90", "--crop", "10.5,20,300,200"],
            ResizeOptions::width(90).crop([10.5, 20.0, 300.0, 200.0]),
        ),
        case(&["--crop", "10,20,64,48"], ResizeOptions::cropped([10.0, 20.0, 64.0, 48.0])),
        case(&["--width", "100", "--shift", "0.25,-0.5"], ResizeOptions::width(100).shift(0.25, -0.5)),
        case(&["--width", "1000", "--only-shrink"], ResizeOptions::width(1000).only_shrink()),
        case(&["--width", "700"], ResizeOptions::width(700)),
        case(
            &["--width", "100", "--filter", "lanczos", "--lobes", "4"],
            ResizeOptions::width(100).filter(filter(Some("lanczos"), FilterParams { lobes: Some(4), ..p() })),
        ),
        case(
            &["--width", "100", "--b", "0", "--c", "0.75"],
            ResizeOptions::width(100).filter(filter(None, FilterParams { b: Some(0.0), c: Some(0.75), ..p() })),
        ),
        case(
            &["--width", "100", "--filter", "keys", "--a", "-0.75"],
            ResizeOptions::width(100).filter(Filter::keys(-0.75)),
        ),
        case(
            &["--width", "100", "--filter", "kaiser", "--beta", "4"],
            ResizeOptions::width(100).filter(filter(Some("kaiser"), FilterParams { beta: Some(4.0), ..p() })),
        ),
        case(
            &["--width", "100", "--filter", "windowed", "--window", "welch"],
            ResizeOptions::width(100)
                .filter(filter(Some("windowed"), FilterParams { window: Some("welch".into()), ..p() })),
        ),
        case(
            &["--width", "100", "--filter", "gaussian", "--sigma", "0.7"],
            ResizeOptions::width(100).filter(filter(Some("gaussian"), FilterParams { sigma: Some(0.7), ..p() })),
        ),
        case(&["--width", "512", "--height", "256", "--filter-identity"], {
            let mut o = ResizeOptions::size(512, 256);
            o.filter_identity = true;
            o
        }),
        case(&["--width", "100", "--light", "srgb"], ResizeOptions::width(100).light(Light::Stored)),
        case(&["--width", "100", "--png-compression", "best"], {
            let mut o = ResizeOptions::width(100);
            o.png_compression = PngCompression::Best;
            o
        }),
        case(&["--width", "100", "--depth", "16"], {
            let mut o = ResizeOptions::width(100);
            o.depth = OutDepth::U16;
            o
        }),
        Case {
            ext: "tif",
            ..case(&["--width", "100", "--depth", "f32"], {
                let mut o = ResizeOptions::width(100);
                o.depth = OutDepth::F32;
                o
            })
        },
        Case {
            ext: "jpg",
            ..case(&["--width", "100", "--quality", "70"], {
                let mut o = ResizeOptions::width(100);
                o.quality = 70;
                o
            })
        },
        Case { input: common::asset("retina.jpg"), ..case(&["--width", "64"], ResizeOptions::width(64)) },
        Case {
            input: common::asset("retina.jpg"),
            ..case(&["--width", "64", "--exact-decode"], {
                let mut o = ResizeOptions::width(64);
                o.exact_decode = true;
                o
            })
        },
        Case { input: common::asset("camera.png"), ..case(&["--width", "77"], ResizeOptions::width(77)) },
    ];
    for (flag, edge) in
        [("clamp", EdgeMode::Clamp), ("reflect", EdgeMode::Reflect), ("wrap", EdgeMode::Wrap), ("zero", EdgeMode::Zero)]
    {
        let args: &'static [&'static str] = Box::leak(vec!["--width", "100", "--edge", flag].into_boxed_slice());
        cases.push(case(args, ResizeOptions::width(100).edge(edge)));
    }
    let specials = float_tiff(dir.path());
    for (flag, policy) in [("zero", NonFinite::Zero), ("propagate", NonFinite::Propagate)] {
        let args: &'static [&'static str] = Box::leak(vec!["--width", "20", "--nonfinite", flag].into_boxed_slice());
        let mut o = ResizeOptions::width(20);
        o.nonfinite = policy;
        cases.push(Case { input: specials.clone(), ext: "tif", ..case(args, o) });
    }
    let resizer = Resizer::new();
    let mut n = 0;
    // Every case on the f64 reference; the device's runs check that the
    // backend travels too (the first cases: sizes, a crop and a shift).
    for (backend, cases) in [(Backend::Cpu, &cases[..]), (Backend::Gpu, &cases[..12])] {
        for c in cases {
            let flag = if backend == Backend::Gpu { "gpu" } else { "cpu" };
            let (cli_out, lib_out) =
                (dir.path().join(format!("cli-{n}.{}", c.ext)), dir.path().join(format!("lib-{n}.{}", c.ext)));
            n += 1;
            let o = Command::new(env!("CARGO_BIN_EXE_nyquist"))
                .arg("resize")
                .arg(&c.input)
                .arg("-o")
                .arg(&cli_out)
                .args(c.args)
                .args(["--backend", flag, "-q"])
                .output()
                .unwrap();
            assert!(o.status.success(), "{:?}: {}", c.args, String::from_utf8_lossy(&o.stderr));
            let options =
                if backend == Backend::Gpu { c.options.clone().backend(Backend::Gpu) } else { cpu(c.options.clone()) };
            resizer
                .run_file(&FileJob::new(&c.input, &lib_out), &options)
                .unwrap_or_else(|e| panic!("{:?}: {e}", c.args));
            let (a, b) = (std::fs::read(&cli_out).unwrap(), std::fs::read(&lib_out).unwrap());
            assert!(
                a == b,
                "{:?} --backend {flag}: the command wrote {} bytes, the library {} (different)",
                c.args,
                a.len(),
                b.len()
            );
        }
    }
    assert!(n == cases.len() + 12 && cases.len() >= 34, "{n} runs");
}
