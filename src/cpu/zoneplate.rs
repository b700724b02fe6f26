//! CPU twin of `shaders/zoneplate.wgsl`, in f64, on the same samples.
//!
//! Loop order as in the shader: for each pixel, each cell its filter
//! reaches (row by row), each sample of that cell; the cell's weighted sum,
//! divided by the cell's sample count n (each sample stands for 1/n of the
//! cell), is added to the pixel's once the cell is done. The estimate is
//! `p̂ = Σ K·z/n / Σ K/n`; where negative lobes cancel so that `Σ K/n`
//! is at most half of `Σ |K|/n`, it falls back to the unbiased
//! `Σ K·z/n / (∫K)²` (docs/theory.md, "The zone plate", with ρ folded into the 1/n). The GPU splits
//! the same loops into chunks across dispatches; the sums are the same.

use crate::filter::Filter;
use crate::zoneplate::adaptive::SppMap;
use crate::zoneplate::cell_reach;
use crate::zoneplate::exact::kernel_integral;
use crate::zoneplate::pattern::Pattern;
use crate::zoneplate::{Plane, ZonePlate, SUB, SUB_BITS};

/// When negative lobes cancel so that `Σ K/n ≤ GUARD_FRACTION·Σ |K|/n`,
/// the ratio `Σ K·z / Σ K` is unstable and the unbiased estimate is used
/// instead (docs/theory.md, "The zone plate"). Positive kernels never trip it.
pub const GUARD_FRACTION: f32 = 0.5;

/// How many samples each cell gets.
#[derive(Debug, Clone, Copy)]
pub enum Spp<'a> {
    /// The same count everywhere.
    Uniform(u32),
    /// Per-cell counts.
    Map(&'a SppMap),
}

impl Spp<'_> {
    /// The count of cell `(cx, cy)`.
    pub fn get(&self, cx: i64, cy: i64) -> u32 {
        match self {
            Spp::Uniform(n) => *n,
            Spp::Map(m) => m.get(cx, cy),
        }
    }
}

/// A render's settings.
#[derive(Debug, Clone, Copy)]
pub struct RenderSpec<'a> {
    /// The plate.
    pub plate: ZonePlate,
    /// Pixel filter K.
    pub filter: Filter,
    /// Sample placement.
    pub pattern: Pattern,
    /// Seed of the jitter and scrambling.
    pub seed: u32,
    /// Samples per cell.
    pub spp: Spp<'a>,
}

/// What a render did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RenderStats {
    /// Samples whose weight was evaluated (all cells each pixel reaches).
    pub samples: u64,
    /// Pixels whose Σ K was near zero and used the unbiased fallback.
    pub guarded: u64,
}

/// Renders the plate by supersampling, in f64.
pub fn render(spec: &RenderSpec<'_>) -> (Plane, RenderStats) {
    let zp = &spec.plate;
    let (lo, hi) = cell_reach(spec.filter.support());
    let norm2 = kernel_integral(&spec.filter).powi(2);
    let half = SUB / 2;
    let mut data = vec![0.0; zp.width * zp.height];
    let mut stats = RenderStats::default();
    let rows: Vec<(Vec<f64>, RenderStats)> = {
        let mut out = vec![(Vec::new(), RenderStats::default()); zp.height];
        crate::parallel::par_rows(&mut out, 1, |j, slot| {
            let mut row = Vec::with_capacity(zp.width);
            let mut st = RenderStats::default();
            for i in 0..zp.width {
                let (i, j) = (i as i64, j as i64);
                let (mut sum_w, mut sum_wz, mut sum_abs) = (0.0, 0.0, 0.0);
                for cy in j + lo..=j + hi {
                    for cx in i + lo..=i + hi {
                        let n = spec.spp.get(cx, cy);
                        let (mut cell_w, mut cell_wz, mut cell_abs) = (0.0, 0.0, 0.0);
                        for s in 0..n {
                            let (mx, my) = spec.pattern.sample(spec.seed, cx as i32, cy as i32, s, n);
                            let dx = ((cx - i) * SUB + i64::from(mx) - half) as f64 / SUB as f64;
                            let dy = ((cy - j) * SUB + i64::from(my) - half) as f64 / SUB as f64;
                            let w = spec.filter.eval(dx) * spec.filter.eval(dy);
                            st.samples += 1;
                            if w != 0.0 {
                                let z = zp.z_fixed((cx << SUB_BITS) + i64::from(mx), (cy << SUB_BITS) + i64::from(my));
                                cell_w += w;
                                cell_wz += w * z;
                                cell_abs += w.abs();
                            }
                        }
                        // Each sample stands for 1/n of its cell: with
                        // per-cell counts (adaptive), denser cells must not
                        // weigh more.
                        let inv_n = 1.0 / f64::from(n.max(1));
                        sum_w += cell_w * inv_n;
                        sum_wz += cell_wz * inv_n;
                        sum_abs += cell_abs * inv_n;
                    }
                }
                let p = if sum_w > f64::from(GUARD_FRACTION) * sum_abs {
                    sum_wz / sum_w
                } else {
                    // Σ K·z/n already integrates K·z: divide by ∫∫K.
                    st.guarded += 1;
                    sum_wz / norm2
                };
                row.push(p);
            }
            slot[0] = (row, st);
        });
        out
    };
    for (j, (row, st)) in rows.into_iter().enumerate() {
        data[j * zp.width..(j + 1) * zp.width].copy_from_slice(&row);
        stats.samples += st.samples;
        stats.guarded += st.guarded;
    }
    (Plane { width: zp.width, height: zp.height, data }, stats)
}
