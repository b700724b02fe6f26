//! Float extremes (docs/accuracy.md): constant images come back as they
//! went in, and values up to f32's largest come back finite and within the
//! f32 bound, on every device path and in the f64 twin. The constants are
//! those of Pillow's own resampling tests (512×9 to 9×512 with Lanczos 3).

use crate::common::{f32_bound, gpu_paths, Rng};
use nyquist::filter::{Filter, Window};
use nyquist::image::{Image, Sample};
use nyquist::pixel::{Channels, Depth, Layout};
use nyquist::plan::{Plan, ResizeSpec};
use nyquist::resize::{resize_stored_bytes, Engine};
use nyquist::{Alpha, EdgeMode, Light};

/// Four constants per image, one per channel: f32's near-largest, 1, the
/// smallest normal's neighbour and one ulp of 1 (Pillow's cases), then
/// their like with signs and subnormals.
const CONSTANTS: [[f32; 4]; 2] =
    [[3.402_823e38, 1.0, 1.175_494e-38, 1.192_093e-7], [-3.402_823e38, 0.1, -6.0e-39, 1.0e-45]];

/// The filters with negative lobes (the sharp cubics, sincs) and without.
fn filters() -> Vec<Filter> {
    vec![
        Filter::LANCZOS3,
        Filter::MITCHELL,
        Filter::CATMULL_ROM,
        Filter::Cubic { b: 0.0, c: 1.0 },
        Filter::WindowedSinc { window: Window::Kaiser { beta: 6.5 }, lobes: 4 },
        Filter::Sinc { lobes: 3 },
        Filter::Box,
        Filter::Triangle,
        Filter::Gaussian { sigma: 0.5 },
        Filter::Nearest,
    ]
}

/// Distance in f32 steps (0 for equal bits and for ±0).
fn ulps(a: f32, b: f32) -> u64 {
    let key = |v: f32| {
        let i = v.to_bits() as i32;
        i64::from(if i < 0 { i32::MIN - i } else { i })
    };
    key(a).abs_diff(key(b))
}

/// The stored-bytes route of a plan (what a float TIFF or a numpy array
/// takes), every channel filtered alone.
fn stored(plan: &Plan, img: &Image<f32>) -> Image<f32> {
    let layout = Layout { channels: Channels::Rgba, depth: Depth::F32 };
    let bytes: Vec<u8> = img.pixels.as_flattened().iter().flat_map(|v| v.to_ne_bytes()).collect();
    let out =
        resize_stored_bytes(&bytes, layout, plan, Light::Linear, layout, Engine::Gpu(crate::common::gpu())).unwrap();
    let px = out.into_rgba32f();
    Image {
        width: px.width() as usize,
        height: px.height() as usize,
        pixels: px.as_raw().chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect(),
    }
}

#[test]
fn constant_images_come_back_exactly_on_every_path_and_in_the_twin() {
    let shapes = [((512, 9), (9, 512)), ((64, 48), (32, 24)), ((20, 15), (47, 33))];
    let mut jobs = 0;
    let mut worst = 0;
    let mut fused = 0;
    for filter in filters() {
        let edges: &[EdgeMode] =
            if filter == Filter::LANCZOS3 { &EdgeMode::ALL } else { &[EdgeMode::Renormalise, EdgeMode::Reflect] };
        for &edge in edges.iter().filter(|&&e| e != EdgeMode::Zero) {
            for (src, dst) in shapes {
                let mut spec = ResizeSpec::new(filter, src, dst);
                spec.edge = edge;
                spec.alpha = Alpha::Separate;
                let plan = Plan::new(&spec).unwrap();
                for c in CONSTANTS {
                    let img = Image::from_fn(src.0, src.1, |_, _| c);
                    let twin = nyquist::cpu::resample(&plan, &img.convert::<f64>()).convert::<f32>();
                    let mut outs = vec![("twin", twin), ("stored bytes", stored(&plan, &img))];
                    for (path, r) in gpu_paths() {
                        outs.push((path, r.run(&plan, &img).unwrap()));
                    }
                    fused += usize::from(crate::common::gpu().image_passes().last_steps().contains(&"pass_hv"));
                    for (path, out) in outs {
                        for p in &out.pixels {
                            for k in 0..4 {
                                let u = ulps(p[k], c[k]);
                                assert!(u <= 1, "{path} {filter} {edge:?} {src:?}->{dst:?}: {} for {}", p[k], c[k]);
                                worst = worst.max(u);
                            }
                        }
                    }
                    jobs += 1;
                }
            }
        }
    }
    assert!(fused > 0, "some jobs take the fused kernel's telescoped sums");
    eprintln!(
        "MEASURED constant images, {jobs} jobs on 4 paths ({fused} fused): at most {worst} ulp from the constant"
    );
}

/// Values spread over ±`f32::MAX`: random magnitudes near the limit, a step
/// from the limit to its negative, thin lines of it on a dark field.
fn near_the_limit(w: usize, h: usize, seed: u64) -> Vec<(&'static str, Image<f32>)> {
    let mut rng = Rng::new(seed);
    let m = f32::MAX;
    let random = Image::from_fn(w, h, |_, _| [0; 4].map(|_| ((rng.f64() * 2.0 - 1.0) * f64::from(m)) as f32));
    let step = Image::from_fn(w, h, |x, y| if (x + y) < (w + h) / 2 { [m, -m, m, 0.0] } else { [-m, m, 0.0, m] });
    let lines = Image::from_fn(w, h, |x, y| if x % 7 == 3 || y % 5 == 1 { [m; 4] } else { [-m, 0.0, 1.0, -m] });
    vec![("random", random), ("step", step), ("lines", lines)]
}

#[test]
fn values_near_the_f32_limit_come_back_finite_and_within_the_bound() {
    let mut worst = 0.0f64;
    for filter in filters() {
        for (src, dst) in [((40, 30), (20, 15)), ((23, 17), (53, 40)), ((512, 9), (9, 512))] {
            let mut spec = ResizeSpec::new(filter, src, dst);
            spec.alpha = Alpha::Separate;
            let plan = Plan::new(&spec).unwrap();
            // Differences from the reference are up to twice the values.
            let bound = 2.0 * f32_bound(&plan) * f64::from(f32::MAX);
            for (name, img) in near_the_limit(src.0, src.1, 9) {
                // The f64 twin, rounded as an f32 output is (saturating).
                let want = nyquist::cpu::resample(&plan, &img.convert::<f64>()).convert::<f32>();
                let mut outs = vec![("stored bytes", stored(&plan, &img))];
                for (path, r) in gpu_paths() {
                    outs.push((path, r.run(&plan, &img).unwrap()));
                }
                for (path, out) in outs {
                    for (p, q) in out.pixels.iter().zip(&want.pixels) {
                        for k in 0..4 {
                            assert!(q[k].is_finite(), "twin {filter} {name} {src:?}->{dst:?}: {}", q[k]);
                            assert!(p[k].is_finite(), "{path} {filter} {name} {src:?}->{dst:?}: {}", p[k]);
                            let err = (f64::from(p[k]) - f64::from(q[k])).abs();
                            assert!(err <= bound, "{path} {filter} {name}: {} vs {}", p[k], q[k]);
                            worst = worst.max(err / bound);
                        }
                    }
                }
            }
        }
    }
    eprintln!("MEASURED values near the f32 limit: finite, at most {worst:.3} of the bound 2·f32_bound·f32::MAX");
}

#[test]
fn a_finite_f64_result_past_the_f32_range_saturates() {
    // A lanczos overshoot of a step up to the limit lies past f32::MAX.
    assert_eq!(f32::from_f64(f64::from(f32::MAX) * 1.09), f32::MAX);
    assert_eq!(f32::from_f64(-f64::from(f32::MAX) * 1.09), -f32::MAX);
}

#[test]
fn an_outlier_costs_accuracy_only_to_the_outputs_that_read_it() {
    // A star field in f32: a dim background and stars a billion times
    // brighter. Sums from a reference pixel must take it among each output's
    // own taps: one taken elsewhere (a star) would cost outputs that never
    // read a star their accuracy (1e6 · 2⁻²⁴ against a background of 1e-3).
    let (w, h) = (96, 64);
    let mut rng = Rng::new(21);
    let star = |x: usize, y: usize| (x * 7 + y * 13) % 97 == 0;
    let img = Image::from_fn(w, h, |x, y| {
        let v = if star(x, y) { 1.0e6 } else { (rng.f64() * 1e-3) as f32 };
        [v, v, v, 1.0]
    });
    let mut worst_far = 0.0f64;
    let mut fused = 0;
    for filter in [Filter::LANCZOS3, Filter::MITCHELL, Filter::Box] {
        for dst in [(48, 32), (221, 147)] {
            let mut spec = ResizeSpec::new(filter, (w, h), dst);
            spec.alpha = Alpha::Separate;
            let plan = Plan::new(&spec).unwrap();
            let reads_a_star = |x: usize, y: usize| {
                let taps = |t: &nyquist::weights::WeightTable, o: usize| {
                    let r = t.rows[o];
                    (r.first..r.first + i64::from(r.count))
                        .map(|j| t.edge.map(j, t.n_in as i64) as usize)
                        .collect::<Vec<_>>()
                };
                let (xs, ys) = (taps(&plan.h, x), taps(&plan.v, y));
                xs.iter().any(|&i| ys.iter().any(|&j| star(i, j)))
            };
            let want = nyquist::cpu::resample(&plan, &img.convert::<f64>());
            let mut outs = vec![("stored bytes", stored(&plan, &img))];
            for (path, r) in gpu_paths() {
                outs.push((path, r.run(&plan, &img).unwrap()));
            }
            fused += usize::from(crate::common::gpu().image_passes().last_steps().contains(&"pass_hv"));
            for (path, out) in outs {
                for y in 0..dst.1 {
                    for x in 0..dst.0 {
                        let (p, q) = (out.pixels[y * dst.0 + x][0], want.pixels[y * dst.0 + x][0]);
                        let err = (f64::from(p) - q).abs();
                        let scale = if reads_a_star(x, y) { 1.0e6 } else { 1.0e-3 };
                        assert!(err <= 1e-5 * scale, "{path} {filter} {dst:?} ({x}, {y}): {p} vs {q}");
                        if scale < 1.0 {
                            worst_far = worst_far.max(err / scale);
                        }
                    }
                }
            }
        }
    }
    assert!(fused > 0, "some jobs take the fused kernel's telescoped sums");
    eprintln!("MEASURED star field ({fused} of 6 jobs fused): outputs that read no star within {worst_far:.1e} of the background's scale");
}
