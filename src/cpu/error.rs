//! CPU twin of `shaders/sq_error.wgsl`, in f64: the same lanes, the same
//! stride and the same tree, so that the two sums differ only by rounding.

/// Workgroup width of the shader.
pub const LANES: usize = 64;

/// The partial sums of squared differences, one per workgroup, exactly as
/// the shader forms them.
pub fn sum_sq_partials(a: &[f64], b: &[f64], groups: usize) -> Vec<f64> {
    let n = a.len().min(b.len());
    let stride = groups * LANES;
    (0..groups)
        .map(|g| {
            let mut lanes = [0.0f64; LANES];
            for (l, lane) in lanes.iter_mut().enumerate() {
                let mut i = g * LANES + l;
                while i < n {
                    let d = a[i] - b[i];
                    *lane += d * d;
                    i += stride;
                }
            }
            let mut half = LANES / 2;
            while half > 0 {
                for l in 0..half {
                    lanes[l] += lanes[l + half];
                }
                half /= 2;
            }
            lanes[0]
        })
        .collect()
}

/// RMSE of `a` against `b` through [`sum_sq_partials`].
pub fn rmse(a: &[f64], b: &[f64], groups: usize) -> f64 {
    let n = a.len().min(b.len()).max(1);
    (sum_sq_partials(a, b, groups).iter().sum::<f64>() / n as f64).sqrt()
}

#[cfg(test)]
mod tests {
    #[test]
    fn partials_add_up_to_the_plain_sum() {
        let a: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..1000).map(|i| (i as f64 * 0.11).cos()).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| (x - y) * (x - y)).sum();
        let parts: f64 = super::sum_sq_partials(&a, &b, 3).iter().sum();
        assert!((plain - parts).abs() < 1e-9 * plain);
    }
}
