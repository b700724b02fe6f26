//! The weight tables as the shader reads them, packed on the host with no
//! wgpu: one row per output, one row per block of four outputs, or the
//! fused pass's schedule (layouts in the shader header), and what the
//! kernels read of their input.

use crate::fused::Schedule;
use crate::weights::WeightTable;

/// Reaches that hold every pixel of any span (the shader's defaults).
pub(super) const FULL_REACH: (u32, u32) = (0, 0x1818_1818);

/// Whether every block of four outputs of rows `width` wide, `stride`
/// apart, lies inside its row and starts on a four-pixel boundary (the
/// shader's `WHOLE_BLOCKS`).
pub(super) fn whole_blocks(width: usize, stride: usize) -> bool {
    width % 4 == 0 && stride % 4 == 0
}

/// The input rows `[lo, hi)` that output rows `r0 .. r0 + rows` of a pass
/// read: along a vertical pass (on an axis of `len`), every row the kernel
/// loads, through the edge mode; along a horizontal one, the same rows.
/// A block kernel (`block`) loads its block's span, padded with the span's
/// last row, and row 0 for a block without taps; a one-output kernel loads
/// its taps, padded with its last tap, and nothing for a row without taps.
/// `r0` is a multiple of 4, so blocks do not straddle bands.
pub(super) fn input_rows(
    t: &WeightTable,
    edge: crate::weights::EdgeMode,
    vertical: bool,
    block: bool,
    len: usize,
    r0: usize,
    rows: usize,
) -> (usize, usize) {
    if !vertical {
        return (r0, r0 + rows);
    }
    let n = len as i64;
    let ranges: Vec<(i64, i64)> = if block {
        (r0 / 4..(r0 + rows).div_ceil(4))
            .map(|b| {
                let (base, span) = block_range(t, b);
                (base, base + span.max(1) as i64)
            })
            .collect()
    } else {
        t.rows[r0..r0 + rows].iter().map(|r| (r.first, r.first + i64::from(r.count))).collect()
    };
    let mapped = ranges.into_iter().flat_map(|(a, b)| (a..b).map(move |j| edge.map(j, n).clamp(0, n - 1)));
    let (lo, hi) = mapped.fold((n - 1, 0), |(lo, hi), j| (lo.min(j), hi.max(j)));
    if lo > hi {
        (0, 1)
    } else {
        (lo as usize, hi as usize + 1)
    }
}

/// Texels per table row: a header and four weights per texel.
pub(super) fn table_width(t: &WeightTable) -> usize {
    1 + t.max_taps().div_ceil(4).max(1)
}

/// Rows (invocations' rows or columns) a block invocation repeats with the
/// same weights.
pub(super) const REPEAT: u32 = 8;

/// The most pixels a block may span (the shader's `MAX_SPAN`).
pub(super) const MAX_SPAN: usize = 24;

/// The one-output-per-row table: `(width, texels)`.
pub(super) fn output_table(t: &WeightTable) -> (usize, Vec<[u32; 4]>) {
    let width = table_width(t);
    let mut data = vec![[0u32; 4]; width * t.rows.len().max(1)];
    for (i, r) in t.rows.iter().enumerate() {
        data[i * width] = [(r.first as i32) as u32, r.count, 0, 0];
        for k in 0..r.count as usize {
            data[i * width + 1 + k / 4][k % 4] = (t.weights[r.offset as usize + k] as f32).to_bits();
        }
    }
    (width, data)
}

/// The rows of block `b`: outputs `4b .. 4b + 3` (fewer in a last block).
pub(super) fn block_rows(t: &WeightTable, b: usize) -> &[crate::weights::TapRow] {
    &t.rows[4 * b..(4 * b + 4).min(t.rows.len())]
}

/// The input range `(base, span)` that outputs `4b .. 4b + 3` read.
pub(super) fn block_range(t: &WeightTable, b: usize) -> (i64, usize) {
    let live = block_rows(t, b).iter().filter(|r| r.count > 0);
    let lo = live.clone().map(|r| r.first).min();
    let hi = live.map(|r| r.first + i64::from(r.count)).max();
    match (lo, hi) {
        (Some(lo), Some(hi)) => (lo, (hi - lo) as usize),
        _ => (0, 0),
    }
}

/// The block pixel (from the block's first) that every output of block
/// `b` reads ([`WeightTable::common_tap`]): the block kernels' reference
/// pixel (`REFERENCE`). `None` where their taps share no pixel (a strong
/// downscale with a short kernel).
pub(super) fn block_reference(t: &WeightTable, b: usize) -> Option<usize> {
    let (base, _) = block_range(t, b);
    let rows = 4 * b..(4 * b + 4).min(t.rows.len());
    t.common_tap(rows, base).map(|c| (c - base) as usize)
}

/// Whether every block of a table has a [`block_reference`].
pub(super) fn blocks_have_references(t: &WeightTable) -> bool {
    (0..t.rows.len().div_ceil(4)).all(|b| block_reference(t, b).is_some())
}

/// The largest span of a table's blocks of four outputs.
pub(super) fn block_span(t: &WeightTable) -> usize {
    (0..t.rows.len().div_ceil(4)).map(|b| block_range(t, b).1).max().unwrap_or(0).max(1)
}

/// Per output k of a block, the block pixels `lo ..= hi - 1` it gives a
/// nonzero weight in any block, as bytes k of `(lo, hi)` (`(0, 0)` for an
/// output that weighs none): its reach. The block kernels multiply-add
/// only inside it: a product of a zero weight and a finite value adds
/// nothing, and the host checked the source for NaN and infinity (a
/// first pass can still overflow; see the shader's accuracy note).
/// Over the blocks `blocks` of the table.
pub(super) fn block_reach(t: &WeightTable, blocks: std::ops::Range<usize>) -> (u32, u32) {
    let (mut lo, mut hi) = ([u32::MAX; 4], [0u32; 4]);
    for b in blocks {
        let (base, _) = block_range(t, b);
        for (k, r) in block_rows(t, b).iter().enumerate() {
            let w = &t.weights[r.offset as usize..][..r.count as usize];
            let nonzero = |tap: &usize| w[*tap] as f32 != 0.0;
            if let (Some(a), Some(z)) = ((0..w.len()).find(nonzero), (0..w.len()).rfind(nonzero)) {
                let at = (r.first - base) as u32;
                lo[k] = lo[k].min(at + a as u32);
                hi[k] = hi[k].max(at + z as u32 + 1);
            }
        }
    }
    (0..4).fold((0, 0), |(l, h), k| {
        let (a, z) = if lo[k] < hi[k] { (lo[k], hi[k]) } else { (0, 0) };
        (l | a << (8 * k), h | z << (8 * k))
    })
}

/// The block table: `(width, texels)`, one row per block of four outputs.
pub(super) fn block_table(t: &WeightTable) -> (usize, Vec<[u32; 4]>) {
    let blocks = t.rows.len().div_ceil(4);
    let width = 1 + block_span(t).next_multiple_of(4);
    let mut data = vec![[0u32; 4]; width * blocks.max(1)];
    for b in 0..blocks {
        let (base, span) = block_range(t, b);
        let reference = block_reference(t, b).unwrap_or(0) as u32;
        data[b * width] = [(base as i32) as u32, span as u32, reference, 0];
        for (k, r) in block_rows(t, b).iter().enumerate() {
            for tap in 0..r.count as usize {
                let i = (r.first - base) as usize + tap;
                data[b * width + 1 + i][k] = (t.weights[r.offset as usize + tap] as f32).to_bits();
            }
        }
    }
    (width, data)
}

/// The fused pass's schedule table: `(width, texels)`, segment headers
/// then one row per step (layout in the shader header).
/// With `telescoped`, the weights are [`Schedule::telescoped`]'s and each
/// step's texel holds its [entries](Schedule::entries).
pub(super) fn schedule_table(s: &Schedule, telescoped: bool) -> (usize, Vec<[u32; 4]>) {
    let width = 1 + s.slots.div_ceil(4);
    let base = s.segments.len();
    let mut data = vec![[0u32; 4]; width * (base + s.rows.len())];
    for (k, g) in s.segments.iter().enumerate() {
        data[k * width] = [(base + g.first_step) as u32, g.steps as u32, g.row0 as u32, g.rows as u32];
    }
    let tails = telescoped.then(|| s.telescoped());
    let weights = tails.as_deref().unwrap_or(&s.weights);
    for i in 0..s.rows.len() {
        let row = (base + i) * width;
        data[row] = [s.rows[i] as u32, s.finish[i], if telescoped { s.entries[i] } else { 0 }, 0];
        for (m, &w) in weights[i * s.slots..(i + 1) * s.slots].iter().enumerate() {
            data[row + 1 + m / 4][m % 4] = (w as f32).to_bits();
        }
    }
    (width, data)
}

#[cfg(test)]
mod tests {
    #[test]
    fn full_reach_is_the_shaders_defaults_and_holds_the_largest_span() {
        let info = crate::shaders::find("resample_image").expect("in the table");
        let ov = |name: &str| info.overrides.iter().find(|o| o.name == name).expect(name);
        assert_eq!((ov("REACH_LO").default as u32, ov("REACH_HI").default as u32), super::FULL_REACH);
        assert_eq!(ov("BLOCK_SPAN").max as usize, super::MAX_SPAN);
        for k in 0..4 {
            assert_eq!((super::FULL_REACH.0 >> (8 * k)) & 0xff, 0);
            assert_eq!((super::FULL_REACH.1 >> (8 * k)) & 0xff, super::MAX_SPAN as u32);
        }
    }

    #[test]
    fn windows_hold_every_row_the_kernels_read() {
        // The shader's reads, replayed on the host for 64-row bands: block
        // kernels read their span padded with its last row (row 0 for a
        // block without taps), one-output kernels their taps padded with
        // the last one. Zero edges with a crop past the image give rows
        // without taps next to rows with them.
        use crate::filter::Filter;
        use crate::plan::{Plan, ResizeSpec};
        use crate::weights::EdgeMode;
        for edge in EdgeMode::ALL {
            for (filter, crop, dst) in [
                (Filter::MITCHELL, Some([0.0, -40.0, 30.0, 500.0]), 300),
                (Filter::LANCZOS3, Some([0.0, 17.5, 30.0, 150.0]), 700),
                (Filter::Box, None, 37),
                (Filter::Gaussian { sigma: 0.7 }, None, 500),
            ] {
                let mut spec = ResizeSpec::new(filter, (30, 400), (20, dst));
                spec.edge = edge;
                spec.crop = crop;
                let t = &Plan::new(&spec).unwrap().v;
                let n = 400i64;
                for block in [false, true] {
                    for r0 in (0..dst).step_by(64) {
                        let rows = 64.min(dst - r0);
                        let (lo, hi) = super::input_rows(t, edge, true, block, 400, r0, rows);
                        let check = |j: i64| {
                            let m = edge.map(j, n) as usize;
                            assert!(lo <= m && m < hi, "{edge:?} {filter} block {block}: row {m} outside {lo}..{hi}");
                        };
                        if block {
                            for b in r0 / 4..(r0 + rows).div_ceil(4) {
                                let (base, span) = super::block_range(t, b);
                                let last = base + span.max(1) as i64 - 1;
                                (0..super::block_span(t) as i64).for_each(|i| check((base + i).min(last)));
                            }
                        } else {
                            for r in &t.rows[r0..r0 + rows] {
                                let last = r.first + i64::from(r.count) - 1;
                                let padded = u64::from(r.count).next_multiple_of(4) as i64;
                                (0..padded).for_each(|i| check((r.first + i).min(last)));
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn block_reach_holds_every_nonzero_weight_and_no_more() {
        // The shader multiply-adds output k of a block only at pixels
        // inside its reach: every nonzero weight of the block table must be
        // inside, and each reach's ends must be some block's nonzero weight.
        use crate::filter::Filter;
        use crate::plan::{Plan, ResizeSpec};
        use crate::weights::EdgeMode;
        let unpack = |(lo, hi): (u32, u32)| -> [(usize, usize); 4] {
            std::array::from_fn(|k| ((lo >> (8 * k) & 0xff) as usize, (hi >> (8 * k) & 0xff) as usize))
        };
        for edge in EdgeMode::ALL {
            for (filter, crop, src, dst) in [
                (Filter::MITCHELL, None, 64, 32),
                (Filter::MITCHELL, None, 64, 128),
                (Filter::LANCZOS3, None, 90, 37),
                (Filter::LANCZOS3, None, 40, 80),
                (Filter::MITCHELL, Some([0.0, -9.0, 30.0, 50.0]), 40, 23),
                (Filter::Box, None, 45, 16),
                (Filter::Gaussian { sigma: 0.7 }, None, 30, 71),
            ] {
                let mut spec = ResizeSpec::new(filter, (30, src), (20, dst));
                spec.edge = edge;
                spec.crop = crop;
                let t = &Plan::new(&spec).unwrap().v;
                let reach = unpack(super::block_reach(t, 0..t.rows.len().div_ceil(4)));
                let (width, data) = super::block_table(t);
                let mut ends = [(false, false); 4];
                for b in 0..t.rows.len().div_ceil(4) {
                    for i in 0..width - 1 {
                        for (k, &(lo, hi)) in reach.iter().enumerate() {
                            if f32::from_bits(data[b * width + 1 + i][k]) != 0.0 {
                                assert!(
                                    lo <= i && i < hi,
                                    "{edge:?} {filter} {src}->{dst}: block {b} output {k} pixel {i} outside {lo}..{hi}"
                                );
                                ends[k].0 |= i == lo;
                                ends[k].1 |= i + 1 == hi;
                            }
                        }
                    }
                }
                for (k, &(lo, hi)) in reach.iter().enumerate() {
                    assert!(
                        lo == hi || ends[k] == (true, true),
                        "{edge:?} {filter} {src}->{dst}: reach {k} {lo}..{hi} is not tight"
                    );
                }
            }
        }
        // A 2x mitchell downscale: output k weighs 8 pixels from 2k; a 2x
        // upscale: 4 pixels from 0, 1, 1, 2. Renormalised edges trim the
        // first block's taps, which start at pixel 0 for outputs 0 and 1:
        // that block widens the reach of every block.
        let reach_of = |src, dst, edge| {
            let mut spec = ResizeSpec::new(Filter::MITCHELL, (8, src), (8, dst));
            spec.edge = edge;
            unpack({
                let t = &Plan::new(&spec).unwrap().v;
                super::block_reach(t, 0..t.rows.len().div_ceil(4))
            })
        };
        assert_eq!(reach_of(64, 32, EdgeMode::Clamp), [(0, 8), (2, 10), (4, 12), (6, 14)]);
        assert_eq!(reach_of(64, 128, EdgeMode::Clamp), [(0, 4), (1, 5), (1, 5), (2, 6)]);
        assert_eq!(reach_of(64, 32, EdgeMode::Renormalise), [(0, 8), (0, 10), (1, 12), (3, 14)]);
    }
}
