//! CPU twin of `pass_hv` in `shaders/resample_image.wgsl`, in f64: both
//! axes in one pass, streaming each segment's input rows through slots of
//! outputs in flight ([`crate::fused`] has the schedule and the why).
//!
//! Same loop order as the shader: per segment and per block of four
//! columns, each step filters its row horizontally, adds the four values
//! into every slot with that slot's weight, then writes the finished slots
//! and shifts the rest down. The shader walks each output's reach in the
//! block's span (its taps in any block, with zero weights outside its
//! own); this walks each output's taps: the same nonzero products in the
//! same order. The shader runs it only on
//! images without NaN or infinity, so there is no policy here. Its barrier
//! per step (`ROW_SYNC`) changes only the order in which invocations run,
//! not what any of them computes, so it has no counterpart here; nor
//! have `WHOLE_BLOCKS` and `ONE_FINISH`, which change only how the shader
//! tests for what it writes. The zero-weight steps of a split schedule
//! ([`Schedule::split_finishes`]) are replayed here as there.

use crate::fused::Schedule;
use crate::image::Image;
use crate::plan::Plan;

/// The plan's two passes fused, or `None` where its vertical table does
/// not stream (see [`Schedule::new`]). With `reference` (the shader's
/// `REFERENCE`, for tables that sum to 1), each step's horizontal sums run
/// from the block's [common tap](crate::weights::WeightTable::common_tap)
/// in that row, and the vertical ones are [telescoped](Schedule::telescoped).
pub fn resample_fused(plan: &Plan, src: &Image<f64>, reference: bool) -> Option<Image<f64>> {
    let s = Schedule::for_pass_hv(&plan.v)?;
    let h = &plan.h;
    let (dw, dh) = plan.spec.dst;
    let n = src.width as i64;
    let tails = reference.then(|| s.telescoped());
    let weights = tails.as_deref().unwrap_or(&s.weights);
    let mut out = Image::new(dw, dh);
    for seg in &s.segments {
        for b in 0..dw.div_ceil(4) {
            let cols = 4 * b..(4 * b + 4).min(dw);
            let common = h.common_tap(cols.clone(), 0).unwrap_or(0);
            let mut slots = vec![[[0.0f64; 4]; 4]; s.slots];
            let mut before = [[0.0f64; 4]; 4];
            let mut r = seg.row0;
            for i in seg.first_step..seg.first_step + seg.steps {
                let row = &src.pixels[s.rows[i] * src.width..(s.rows[i] + 1) * src.width];
                let rv = if reference { row[h.edge.map(common, n) as usize] } else { [0.0; 4] };
                let mut hv = [[0.0f64; 4]; 4];
                for (c, x) in cols.clone().enumerate() {
                    let first = h.rows[x].first;
                    for (t, &w) in h.row_weights(x).iter().enumerate() {
                        let p = row[h.edge.map(first + t as i64, n) as usize];
                        (0..4).for_each(|k| hv[c][k] += w * (p[k] - rv[k]));
                    }
                    (0..4).for_each(|k| hv[c][k] += rv[k]);
                }
                // Telescoped: the difference from the step before.
                let d: [[f64; 4]; 4] = std::array::from_fn(|c| std::array::from_fn(|k| hv[c][k] - before[c][k]));
                let step = &weights[i * s.slots..(i + 1) * s.slots];
                for (m, (slot, &w)) in slots.iter_mut().zip(step).enumerate() {
                    if reference && s.entries[i] & (1 << m) != 0 {
                        *slot = hv;
                        continue;
                    }
                    let add = if reference { &d } else { &hv };
                    for (acc, v) in slot.iter_mut().zip(add) {
                        (0..4).for_each(|k| acc[k] += w * v[k]);
                    }
                }
                before = hv;
                for _ in 0..s.finish[i] {
                    for (c, x) in cols.clone().enumerate() {
                        out.pixels[r * dw + x] = slots[0][c];
                    }
                    slots.remove(0);
                    slots.push([[0.0; 4]; 4]);
                    r += 1;
                }
            }
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use crate::filter::Filter;
    use crate::fused::{Schedule, MAX_SLOTS, SEGMENT_ROWS};
    use crate::image::Image;
    use crate::plan::{Plan, ResizeSpec};
    use crate::weights::EdgeMode;

    #[test]
    fn the_fused_twin_matches_the_two_pass_reference() {
        let src = Image::from_fn(37, 150, |x, y| {
            let v = ((x * 7 + y * 13) % 23) as f64 / 23.0;
            [v, 1.0 - v, (x % 5) as f64 / 5.0, 0.25 + 0.5 * ((y % 3) as f64 / 3.0)]
        });
        for edge in EdgeMode::ALL {
            for (filter, dst, crop) in [
                (Filter::MITCHELL, (18, 75), None),
                (Filter::LANCZOS3, (50, 310), None),
                (Filter::Box, (9, 20), Some([1.5, -4.0, 30.0, 140.0])),
                (Filter::Gaussian { sigma: 0.6 }, (37, 149), None),
            ] {
                // Telescoped sums need tables that sum to 1: not zero edges.
                for reference in [false, edge != EdgeMode::Zero] {
                    let mut spec = ResizeSpec::new(filter, (37, 150), dst);
                    spec.edge = edge;
                    spec.crop = crop;
                    let plan = Plan::new(&spec).unwrap();
                    let want = crate::cpu::resample(&plan, &src);
                    let Some(got) = super::resample_fused(&plan, &src, reference) else {
                        // Refused only for a documented reason: outputs
                        // without taps, or more in flight than slots.
                        let no_taps = plan.v.rows.iter().any(|r| r.count == 0);
                        let unbounded = Schedule::new(&plan.v, SEGMENT_ROWS, usize::MAX);
                        assert!(
                            no_taps || unbounded.is_some_and(|s| s.slots > MAX_SLOTS),
                            "{edge:?} {filter} {dst:?}: refused"
                        );
                        continue;
                    };
                    let err = want
                        .pixels
                        .iter()
                        .zip(&got.pixels)
                        .flat_map(|(p, q)| (0..4).map(move |c| (p[c] - q[c]).abs()))
                        .fold(0.0, f64::max);
                    assert!(err <= 1e-12, "{edge:?} {filter} {dst:?} reference {reference}: error {err:e}");
                }
            }
        }
    }
}
