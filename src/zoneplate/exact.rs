//! The exact pixel values of the zone plate under a separable pixel filter
//! (docs/theory.md, "The zone plate"), in f64:
//!
//! `p(i, j) = ½ + ½·(Sx(i)·Cy(j) + Cx(i)·Sy(j))`,
//! `Sx(i) = ∫ sin(k u²) K(u − (i + ½ − cx)) du / ∫K`, and `Cx` with cos.
//!
//! The box filter uses Fresnel integrals in closed form. Every other kernel
//! (and the box too, when asked: tests compare the two) uses Gauss–Legendre
//! quadrature on each smooth piece of the kernel, split so that the phase
//! k·u² changes by at most one radian and the kernel by at most half a
//! pixel per subinterval: far from the centre the phase changes fast, and
//! the order grows with it.

use std::f64::consts::PI;
use std::sync::OnceLock;

use super::{Plane, ZonePlate};
use crate::filter::Filter;

/// Points per Gauss–Legendre panel.
const GL_ORDER: usize = 16;
/// Largest phase change across one panel, in radians.
const MAX_PANEL_PHASE: f64 = 1.0;
/// Largest panel width, in pixels (kernels such as sinc oscillate too).
const MAX_PANEL_WIDTH: f64 = 0.5;

/// How the 1-D integrals are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Fresnel closed form for the box, quadrature for the rest.
    Best,
    /// Quadrature for every kernel.
    Quadrature,
}

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton's method on the
/// Legendre polynomial (accurate to a few ulps).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n.div_ceil(2) {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, 0.0);
            for j in 0..n {
                let p2 = p1;
                p1 = p0;
                p0 = ((2 * j + 1) as f64 * z * p1 - j as f64 * p2) / (j + 1) as f64;
            }
            dp = n as f64 * (z * p0 - p1) / (z * z - 1.0);
            let dz = p0 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        w[n - 1 - i] = w[i];
    }
    (x, w)
}

fn gl16() -> &'static (Vec<f64>, Vec<f64>) {
    static T: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    T.get_or_init(|| gauss_legendre(GL_ORDER))
}

/// The kernel's breakpoints: it is smooth between consecutive ones.
fn pieces(filter: &Filter) -> Vec<f64> {
    let r = filter.support();
    match filter {
        Filter::Cubic { .. } => vec![-2.0, -1.0, 0.0, 1.0, 2.0],
        Filter::Triangle => vec![-1.0, 0.0, 1.0],
        // Piecewise quadratics: their knots.
        Filter::MagicKernelSharp(_) => {
            let half: Vec<f64> = (0..).map(|k| 0.5 + f64::from(k)).take_while(|&x| x < r + 0.25).collect();
            half.iter().rev().map(|x| -x).chain([0.0]).chain(half.iter().copied()).collect()
        }
        _ => vec![-r, 0.0, r],
    }
}

/// `∫ K(x) dx` over the support, by quadrature (windowed sincs do not
/// integrate to exactly 1).
pub fn kernel_integral(filter: &Filter) -> f64 {
    // With k = 0 the cosine integral is ∫K itself.
    integrate(filter, 0.0, 0.0).1
}

/// `(∫ sin(k u²) K(u − d) du, ∫ cos(k u²) K(u − d) du)`.
fn integrate(filter: &Filter, d: f64, k: f64) -> (f64, f64) {
    let (nodes, weights) = gl16();
    let bp = pieces(filter);
    let mut acc_s = 0.0;
    let mut acc_c = 0.0;
    for w in bp.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        let (u0, u1) = (x0 + d, x1 + d);
        let phase_rate = 2.0 * k * u0.abs().max(u1.abs());
        let n = ((x1 - x0) / MAX_PANEL_WIDTH).ceil().max((phase_rate * (x1 - x0) / MAX_PANEL_PHASE).ceil()).max(1.0)
            as usize;
        let h = (x1 - x0) / n as f64;
        for p in 0..n {
            let a = x0 + p as f64 * h;
            let mid = a + 0.5 * h;
            for (t, wt) in nodes.iter().zip(weights) {
                let x = mid + 0.5 * h * t;
                let kx = filter.eval(x) * wt * 0.5 * h;
                let u = x + d;
                let (s, c) = (k * u * u).sin_cos();
                acc_s += kx * s;
                acc_c += kx * c;
            }
        }
    }
    (acc_s, acc_c)
}

/// Fresnel integrals `(S(x), C(x))` with `S(x) = ∫₀ˣ sin(πt²/2) dt`.
/// `phase` must be `πx²/2`, passed separately so that callers can compute
/// it from exact quantities (it is k·u² here). Series below 1.5, the
/// continued fraction of Numerical Recipes (modified Lentz) above.
pub fn fresnel(x: f64, phase: f64) -> (f64, f64) {
    let ax = x.abs();
    let (s, c) = if ax < 1.5 {
        // S = Σ (−1)^n (π/2)^(2n+1) x^(4n+3) / ((2n+1)! (4n+3)), C likewise.
        let t = PI / 2.0 * ax * ax;
        let (mut sum_s, mut sum_c) = (0.0, 0.0);
        let mut term = ax; // (π/2)^j x^(2j+1) / j!
        for j in 0..60 {
            let contrib = term / (2 * j + 1) as f64;
            match j % 4 {
                0 => sum_c += contrib,
                1 => sum_s += contrib,
                2 => sum_c -= contrib,
                _ => sum_s -= contrib,
            }
            term *= t / (j + 1) as f64;
            if term < 1e-18 * (sum_c.abs() + sum_s.abs() + 1e-300) {
                break;
            }
        }
        (sum_s, sum_c)
    } else {
        // C + iS = (1 + i)/2 · (1 − (cos φ + i sin φ)·h), h from the fraction.
        let pix2 = PI * ax * ax;
        let mut b = (1.0, -pix2);
        let tiny = 1e-300;
        let cdiv = |a: (f64, f64), b: (f64, f64)| {
            let den = b.0 * b.0 + b.1 * b.1;
            ((a.0 * b.0 + a.1 * b.1) / den, (a.1 * b.0 - a.0 * b.1) / den)
        };
        let cmul = |a: (f64, f64), b: (f64, f64)| (a.0 * b.0 - a.1 * b.1, a.0 * b.1 + a.1 * b.0);
        let mut cc = (1.0 / tiny, 0.0);
        let mut d = cdiv((1.0, 0.0), b);
        let mut h = d;
        let mut n = -1.0f64;
        for _ in 2..200 {
            n += 2.0;
            let a = -n * (n + 1.0);
            b = (b.0 + 4.0, b.1);
            d = cdiv((1.0, 0.0), (a * d.0 + b.0, a * d.1 + b.1));
            cc = {
                let q = cdiv((a, 0.0), cc);
                (b.0 + q.0, b.1 + q.1)
            };
            let del = cmul(cc, d);
            h = cmul(h, del);
            if (del.0 - 1.0).abs() + del.1.abs() < 1e-16 {
                break;
            }
        }
        h = cmul((ax, -ax), h);
        let (sp, cp) = phase.sin_cos();
        let e = cmul((cp, sp), h);
        let cs = cmul((0.5, 0.5), (1.0 - e.0, -e.1));
        (cs.1, cs.0)
    };
    if x < 0.0 {
        (-s, -c)
    } else {
        (s, c)
    }
}

/// `(∫ₐᵇ sin(k u²) du, ∫ₐᵇ cos(k u²) du)` in closed form.
pub fn fresnel_box(k: f64, a: f64, b: f64) -> (f64, f64) {
    let scale = (2.0 * k / PI).sqrt();
    let (sa, ca) = fresnel(a * scale, k * a * a);
    let (sb, cb) = fresnel(b * scale, k * b * b);
    let f = (PI / (2.0 * k)).sqrt();
    (f * (sb - sa), f * (cb - ca))
}

/// `(S(d), C(d))`: the normalised 1-D integrals for a pixel whose centre is
/// `d` pixels from the plate's centre.
pub fn integrals_1d(filter: &Filter, k: f64, d: f64, method: Method) -> (f64, f64) {
    if *filter == Filter::Box && method == Method::Best {
        return fresnel_box(k, d - 0.5, d + 0.5);
    }
    let norm = kernel_integral(filter);
    let (s, c) = integrate(filter, d, k);
    (s / norm, c / norm)
}

/// The exact image (values in [0, 1] before any quantisation).
pub fn exact_plane(zp: &ZonePlate, filter: &Filter, method: Method) -> Plane {
    let (cx, cy) = zp.centre();
    // The W + H integrals are independent: spread them over the cores.
    let integrals = |n: usize, c: f64| -> Vec<(f64, f64)> {
        let mut out = vec![(0.0, 0.0); n];
        crate::parallel::par_rows(&mut out, 1, |i, slot| {
            slot[0] = integrals_1d(filter, zp.k, i as f64 + 0.5 - c, method)
        });
        out
    };
    let sx = integrals(zp.width, cx);
    let sy = integrals(zp.height, cy);
    let mut data = Vec::with_capacity(zp.width * zp.height);
    for &(syj, cyj) in &sy {
        for &(sxi, cxi) in &sx {
            data.push(0.5 + 0.5 * (sxi * cyj + cxi * syj));
        }
    }
    Plane { width: zp.width, height: zp.height, data }
}

/// The chirp `e^{iku²}` with its spectrum cut to `|f| ≤ b` cycles per
/// pixel, at `u`, as `(re, im)`: completing the square turns the cut into
/// one Fresnel integral, so the band-limited plate the explorer measures
/// displays against needs no FFT.
pub fn band_limited_chirp(k: f64, b: f64, u: f64) -> (f64, f64) {
    // g_B(u) = √(π/k)·e^{iπ/4}·e^{iku²}·∫_{−b−ku/π}^{b−ku/π} e^{−i(π²/k)t²} dt.
    let kt = PI * PI / k;
    let centre = k * u / PI;
    let (s, c) = fresnel_box(kt, -b - centre, b - centre);
    let amp = (PI / k).sqrt();
    let (sp, cp) = (k * u * u + PI / 4.0).sin_cos();
    // amp·(cp + i·sp)·(c − i·s)
    (amp * (cp * c + sp * s), amp * (sp * c - cp * s))
}

/// The plate with its spectrum cut to the box `|fx|, |fy| ≤ b` cycles per
/// pixel, at the grid `xs × ys` (pixel coordinates): the continuous signal a
/// display with that Nyquist limit could show at best.
pub fn band_limited_plane(zp: &ZonePlate, b: f64, xs: &[f64], ys: &[f64]) -> Plane {
    let (cx, cy) = zp.centre();
    let gx: Vec<(f64, f64)> = xs.iter().map(|&x| band_limited_chirp(zp.k, b, x - cx)).collect();
    let gy: Vec<(f64, f64)> = ys.iter().map(|&y| band_limited_chirp(zp.k, b, y - cy)).collect();
    // z = ½ + ½·Im(g(dx)·g(dy)), the constant term inside any band.
    let data =
        gy.iter().flat_map(|&(yr, yi)| gx.iter().map(move |&(xr, xi)| 0.5 + 0.5 * (xr * yi + xi * yr))).collect();
    Plane { width: xs.len(), height: ys.len(), data }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre(16);
        let int = |p: i32| x.iter().zip(&w).map(|(x, w)| w * x.powi(p)).sum::<f64>();
        assert!((int(0) - 2.0).abs() < 1e-14);
        assert!((int(30) - 2.0 / 31.0).abs() < 1e-14);
    }

    #[test]
    fn fresnel_matches_known_values_on_both_branches() {
        // S(1) = 0.4382591473903548, C(1) = 0.7798934003768228
        let (s, c) = fresnel(1.0, PI / 2.0);
        assert!((s - 0.438_259_147_390_354_8).abs() < 1e-14 && (c - 0.779_893_400_376_822_8).abs() < 1e-14);
        // S(2) = 0.3434156783636982, C(2) = 0.4882534060753408
        let (s, c) = fresnel(2.0, 2.0 * PI);
        assert!((s - 0.343_415_678_363_698_2).abs() < 1e-14 && (c - 0.488_253_406_075_340_8).abs() < 1e-14);
        // Continuity across the branch point.
        let (s1, c1) = fresnel(1.5 - 1e-12, PI / 2.0 * (1.5f64 - 1e-12).powi(2));
        let (s2, c2) = fresnel(1.5, PI / 2.0 * 2.25);
        assert!((s1 - s2).abs() < 1e-11 && (c1 - c2).abs() < 1e-11);
    }

    #[test]
    fn the_band_limited_chirp_is_the_integral_of_its_cut_spectrum() {
        // ∫_{−b}^{b} G(f)·e^{2πifu} df with G(f) = √(π/k)·e^{iπ/4}·e^{−iπ²f²/k},
        // by Simpson's rule on a fine grid.
        let (k, b) = (PI / 300.0, 0.5);
        for u in [0.0, 17.3, 80.0, 149.0, 151.0, 220.0, -95.5] {
            let n = 200_000;
            let h = 2.0 * b / n as f64;
            let (mut re, mut im) = (0.0, 0.0);
            for i in 0..=n {
                let f = -b + i as f64 * h;
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let ph = PI / 4.0 - PI * PI * f * f / k + 2.0 * PI * f * u;
                re += w * ph.cos();
                im += w * ph.sin();
            }
            let amp = (PI / k).sqrt() * h / 3.0;
            let (gr, gi) = band_limited_chirp(k, b, u);
            assert!(
                (gr - amp * re).abs() < 1e-8 && (gi - amp * im).abs() < 1e-8,
                "u {u}: {gr},{gi} vs {},{}",
                amp * re,
                amp * im
            );
        }
    }

    #[test]
    fn the_band_limited_plate_keeps_low_frequencies_and_drops_high_ones() {
        let zp = ZonePlate::with(512, 512, PI / 512.0, None).unwrap();
        // Local frequency k·r/π: 0.1 at r = 51, 0.9 at r = 461.
        let near: Vec<f64> = (0..8).map(|i| 256.0 + 40.0 + i as f64 * 0.37).collect();
        let far: Vec<f64> = (0..8).map(|i| 256.0 + 461.0 + i as f64 * 0.37).collect();
        let mid = [256.0];
        let low = band_limited_plane(&zp, 0.5, &near, &mid);
        for (i, x) in near.iter().enumerate() {
            assert!((low.data[i] - zp.z(*x, 256.0)).abs() < 0.02, "x {x}: {} vs {}", low.data[i], zp.z(*x, 256.0));
        }
        let high = band_limited_plane(&zp, 0.5, &far, &mid);
        for v in &high.data {
            assert!((v - 0.5).abs() < 0.05, "above the cut the plate is its mean: {v}");
        }
        // A band past every frequency in play gives the plate itself.
        let all = band_limited_plane(&zp, 50.0, &far, &mid);
        for (i, x) in far.iter().enumerate() {
            assert!((all.data[i] - zp.z(*x, 256.0)).abs() < 0.01);
        }
    }
}
