//! Property test over random jobs: sizes 1 to 300, scales 0.001 to 1000,
//! B and C, lobes, edge modes and formats. Each job either succeeds and
//! matches the f64 reference within its f32 bound, or is refused with a
//! typed error, and only where it lies outside a documented limit.

use crate::common;

use common::{gpu, max_abs_diff, random_image};
use nyquist::filter::{Filter, Window};
use nyquist::plan::{Plan, PlanError, ResizeSpec, MAX_DIMENSION};
use nyquist::EdgeMode;
use proptest::prelude::*;

/// Outputs are capped at a few megapixels per case to keep the suite fast.
const MAX_CASE_PIXELS: usize = 1 << 21;

fn filter() -> impl Strategy<Value = Filter> {
    prop_oneof![
        (-2.0f64..10.0, -2.0f64..10.0).prop_map(|(b, c)| Filter::Cubic { b, c }),
        (1u32..=8).prop_map(|lobes| Filter::Sinc { lobes }),
        (1u32..=8, 0usize..6, 0.0f64..50.0).prop_map(|(lobes, w, beta)| {
            let window = [
                Window::Lanczos,
                Window::Hann,
                Window::Hamming,
                Window::Blackman,
                Window::Kaiser { beta },
                Window::Welch,
            ][w];
            Filter::WindowedSinc { window, lobes }
        }),
        Just(Filter::Box),
        Just(Filter::Triangle),
        (0.1f64..3.0).prop_map(|sigma| Filter::Gaussian { sigma }),
    ]
}

fn edge() -> impl Strategy<Value = EdgeMode> {
    (0usize..5).prop_map(|i| EdgeMode::ALL[i])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, .. ProptestConfig::default() })]

    #[test]
    fn random_jobs_match_the_reference_or_are_refused_for_a_documented_reason(
        w in 1usize..=300, h in 1usize..=300,
        log_sx in -3.0f64..3.0, log_sy in -3.0f64..3.0,
        f in filter(), e in edge(), u8_path in any::<bool>(), seed in any::<u64>(),
    ) {
        let dw = ((w as f64 * 10f64.powf(log_sx)).round() as usize).max(1);
        let dh = ((h as f64 * 10f64.powf(log_sy)).round() as usize).max(1);
        prop_assume!(dw.saturating_mul(dh) <= MAX_CASE_PIXELS);
        let mut spec = ResizeSpec::new(f, (w, h), (dw, dh));
        spec.edge = e;
        match Plan::new(&spec) {
            Err(PlanError::TooLarge(..)) => prop_assert!(dw > MAX_DIMENSION || dh > MAX_DIMENSION),
            Err(other) => prop_assert!(false, "unexpected refusal: {other}"),
            Ok(plan) => {
                let input = random_image(w, h, seed);
                if u8_path {
                    // Through 8-bit storage: within one code of the reference.
                    let q = input.convert::<f64>();
                    let g = gpu().run(&plan, &q.convert::<f32>()).unwrap().convert::<f64>();
                    let c = nyquist::cpu::resample(&plan, &q);
                    for (p, r) in c.pixels.iter().zip(&g.pixels) {
                        for k in 0..4 {
                            let (a, b) = ((p[k].clamp(0.0, 1.0) * 255.0).round(), (r[k].clamp(0.0, 1.0) * 255.0).round());
                            prop_assert!((a - b).abs() <= 1.0, "{a} vs {b}");
                        }
                    }
                } else {
                    let g = gpu().run(&plan, &input.convert::<f32>()).unwrap().convert::<f64>();
                    let c = nyquist::cpu::resample(&plan, &input);
                    // n·2⁻²⁴·Σ|wᵢxᵢ| per pass, |x| ≤ 1, times 4 (see stability.rs).
                    let l1 = |t: &nyquist::weights::WeightTable| (0..t.n_out()).map(|i| t.row_weights(i).iter().map(|x| x.abs()).sum::<f64>()).fold(0.0, f64::max);
                    let n = (plan.h.max_taps() + plan.v.max_taps()) as f64;
                    let bound = (4.0 * n * 2f64.powi(-24) * l1(&plan.h) * l1(&plan.v)).max(1e-6);
                    let err = max_abs_diff(&c, &g);
                    prop_assert!(err <= bound, "{spec:?}: error {err:e} > {bound:e}");
                }
            }
        }
    }
}
