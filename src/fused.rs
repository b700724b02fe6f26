//! The schedule of the fused pass (`pass_hv` in
//! `shaders/resample_image.wgsl`, twin in [`crate::cpu::fused`]): both axes
//! in one dispatch, with no intermediate image.
//!
//! The output rows are cut into segments of [`SEGMENT_ROWS`]. A segment
//! streams the input rows its outputs' vertical taps reach, in order, one
//! step per row: each step filters that row horizontally, then adds it,
//! weighted, into the outputs it feeds. Those outputs are in flight in
//! slots: slot `m` holds output `r0 + m`, where `r0` is the oldest output
//! not yet finished. After a step, the outputs whose last tap it was are
//! slots `0 .. finish`: they are written and the slots shift down.
//!
//! Why: two separate passes store the intermediate and load it again,
//! which on a CPU adapter costs more than the arithmetic (a divergent
//! buffer access runs lane by lane there). Here the intermediate lives in
//! registers. The price is the rows a segment's taps share with the next
//! segment's, which are filtered twice (about 5% on a 2x downscale).

use crate::weights::WeightTable;

/// Output rows per segment (one invocation's rows): long enough that the
/// rows shared with the next segment cost little, short enough to leave
/// many segments to spread over the cores.
pub const SEGMENT_ROWS: usize = 64;

/// The most outputs a step may feed (the shader's `SLOTS` range): 2x
/// mitchell downscales need 4, 2x lanczos3 upscales 13.
pub const MAX_SLOTS: usize = 16;

/// One segment: output rows `row0 .. row0 + rows`, fed by steps
/// `first_step .. first_step + steps`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment {
    /// First output row.
    pub row0: usize,
    /// Output rows.
    pub rows: usize,
    /// Index of the segment's first step.
    pub first_step: usize,
    /// Steps of the segment.
    pub steps: usize,
}

/// The steps of every segment of a vertical table.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Slots in flight: the most outputs one step feeds.
    pub slots: usize,
    /// The segments, top to bottom.
    pub segments: Vec<Segment>,
    /// The input row each step reads (edge mode applied).
    pub rows: Vec<usize>,
    /// How many outputs finish after each step.
    pub finish: Vec<u32>,
    /// `slots` weights per step: slot `m`'s weight for the step's row
    /// (zero where the row is outside that output's taps).
    pub weights: Vec<f64>,
    /// Per step, bit `m` set where slot `m`'s output begins at it (its
    /// first step in flight): what [`telescoped`](Self::telescoped) sums start from.
    pub entries: Vec<u32>,
}

impl Schedule {
    /// The schedule of `t` (a vertical table) in segments of `segment_rows`,
    /// or `None` where it does not stream: an output without taps (zero
    /// edges past the image), or more than `max_slots` outputs in flight.
    ///
    /// Outputs must start and finish in order, and a row whose taps were
    /// trimmed (a lanczos output on an input pixel keeps one tap) or
    /// guarded would break that: each output's range is widened to the
    /// hull of its neighbours' first and last taps, with zero weights.
    pub fn new(t: &WeightTable, segment_rows: usize, max_slots: usize) -> Option<Schedule> {
        let rows = &t.rows;
        if rows.is_empty() || segment_rows == 0 || rows.iter().any(|r| r.count == 0) {
            return None;
        }
        // first: the least first tap of this output and every later one;
        // last: the greatest last tap of this output and every earlier one.
        let mut first: Vec<i64> = rows.iter().map(|r| r.first).collect();
        for r in (1..rows.len()).rev() {
            first[r - 1] = first[r - 1].min(first[r]);
        }
        let mut last: Vec<i64> = rows.iter().map(|r| r.first + i64::from(r.count) - 1).collect();
        for r in 1..rows.len() {
            last[r] = last[r].max(last[r - 1]);
        }
        let n = t.n_in as i64;
        // Steps as (row, finish, weights of the live slots, entries).
        let mut steps: Vec<(usize, u32, Vec<f64>, u32)> = Vec::new();
        let mut segments = Vec::new();
        let mut slots = 1;
        for row0 in (0..rows.len()).step_by(segment_rows) {
            let end = (row0 + segment_rows).min(rows.len());
            let first_step = steps.len();
            let mut r0 = row0;
            for j in first[row0]..=last[end - 1] {
                // Outputs in flight: r0 .. r0 + live, those begun.
                let live = (r0..end).take_while(|&r| first[r] <= j).count();
                if live > max_slots {
                    return None;
                }
                slots = slots.max(live);
                let w: Vec<f64> = (r0..r0 + live)
                    .map(|r| {
                        let off = j - rows[r].first;
                        if (0..i64::from(rows[r].count)).contains(&off) {
                            t.row_weights(r)[off as usize]
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let done = (r0..r0 + live).take_while(|&r| last[r] == j).count();
                let entries = (r0..r0 + live).filter(|&r| first[r] == j).fold(0, |m, r| m | 1 << (r - r0));
                steps.push((t.edge.map(j, n).clamp(0, n - 1) as usize, done as u32, w, entries));
                r0 += done;
            }
            debug_assert_eq!(r0, end, "every output of a segment finishes in it");
            segments.push(Segment { row0, rows: end - row0, first_step, steps: steps.len() - first_step });
        }
        let mut weights = vec![0.0; steps.len() * slots];
        for (i, (_, _, w, _)) in steps.iter().enumerate() {
            weights[i * slots..i * slots + w.len()].copy_from_slice(w);
        }
        Some(Schedule {
            slots,
            segments,
            rows: steps.iter().map(|s| s.0).collect(),
            finish: steps.iter().map(|s| s.1).collect(),
            weights,
            entries: steps.iter().map(|s| s.3).collect(),
        })
    }

    /// The schedule `pass_hv` runs (and its CPU twin replays): in
    /// segments of [`SEGMENT_ROWS`] with up to [`MAX_SLOTS`] in flight, its
    /// finishes [split](Self::split_finishes) where that adds at most one
    /// step in 32 (a downscale's bottom edge; not an upscale, which
    /// finishes two or more rows at most steps).
    pub fn for_pass_hv(t: &WeightTable) -> Option<Schedule> {
        let s = Schedule::new(t, SEGMENT_ROWS, MAX_SLOTS)?;
        Some(if s.split_steps_added() * 32 <= s.rows.len() { s.split_finishes() } else { s })
    }

    /// The same outputs with at most one finishing per step: after a step
    /// that finishes `k > 1`, `k - 1` steps that read its row again with
    /// zero weights and finish one each. The fused kernel then writes a
    /// finished row under an if instead of a loop (its `ONE_FINISH`),
    /// which llvmpipe compiles to faster code. On a 2x downscale with
    /// renormalised or zero edges only the bottom edge finishes two rows
    /// at once (its trimmed taps end the last two outputs on one row);
    /// with clamped edges none does. A zero weight adds nothing to a
    /// finite sum (slots start at +0, so no -0 turns into +0); an
    /// intermediate that overflowed to infinity gives 0 x inf = NaN in
    /// every slot in flight, where the unsplit schedule kept infinity.
    pub fn split_finishes(&self) -> Schedule {
        let (mut rows, mut finish, mut weights, mut segments) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        let mut entries = Vec::new();
        for seg in &self.segments {
            let first_step = rows.len();
            for i in seg.first_step..seg.first_step + seg.steps {
                for k in 0..self.finish[i].max(1) {
                    rows.push(self.rows[i]);
                    finish.push(self.finish[i].min(1));
                    if k == 0 {
                        weights.extend_from_slice(self.step_weights(i));
                        entries.push(self.entries[i]);
                    } else {
                        weights.extend(std::iter::repeat_n(0.0, self.slots));
                        entries.push(0);
                    }
                }
            }
            segments.push(Segment { first_step, steps: rows.len() - first_step, ..*seg });
        }
        Schedule { slots: self.slots, segments, rows, finish, weights, entries }
    }

    /// The slot weights of the telescoped sums, which `pass_hv` runs under
    /// `REFERENCE`: an output starts as the horizontal value h of its
    /// first step (an [entry](Self::entries)) and then adds, at each later
    /// step j, T_j · (h_j − h_{j−1}), where T_j is the sum of its weights
    /// from step j on. Where its weights sum to 1 that is the same value,
    /// Σ v_j h_j, but a flat column (every h_j equal) comes back exactly,
    /// and each term is a difference of two rows among its own taps, so
    /// an outlier elsewhere costs it nothing. 0 at and before the entry.
    pub fn telescoped(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.weights.len()];
        for seg in &self.segments {
            let steps = seg.first_step..seg.first_step + seg.steps;
            // Each step's slot-0 output (counted from the segment's first),
            // and each output's entry step.
            let (mut oldest, mut entry) = (Vec::with_capacity(seg.steps), vec![usize::MAX; seg.rows + self.slots]);
            let mut r = 0;
            for i in steps.clone() {
                oldest.push(r);
                for m in (0..self.slots).filter(|m| self.entries[i] & (1 << m) != 0) {
                    entry[r + m] = i;
                }
                r += self.finish[i] as usize;
            }
            // Per output, the sum of its weights from a step on.
            let mut tail = vec![0.0f64; entry.len()];
            for i in steps.rev() {
                for m in 0..self.slots {
                    let o = oldest[i - seg.first_step] + m;
                    tail[o] += self.weights[i * self.slots + m];
                    out[i * self.slots + m] = if entry[o] < i { tail[o] } else { 0.0 };
                }
            }
        }
        out
    }

    /// The steps that [`split_finishes`](Self::split_finishes) adds.
    pub fn split_steps_added(&self) -> usize {
        self.finish.iter().map(|&f| f.saturating_sub(1) as usize).sum()
    }

    /// Slot weights of step `i`.
    pub fn step_weights(&self, i: usize) -> &[f64] {
        &self.weights[i * self.slots..(i + 1) * self.slots]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::Filter;
    use crate::plan::{Plan, ResizeSpec};
    use crate::weights::EdgeMode;

    /// Every output gets each of its taps once, at the right input row,
    /// and finishes in its own segment.
    #[test]
    fn schedules_replay_every_tap_of_every_output_once() {
        for edge in EdgeMode::ALL {
            for (filter, src, dst, crop) in [
                (Filter::MITCHELL, 400, 200, None),
                (Filter::LANCZOS3, 100, 230, None),
                // Outputs on an input pixel keep one tap: trimmed rows.
                (Filter::LANCZOS3, 150, 310, None),
                (Filter::Box, 300, 37, None),
                (Filter::Gaussian { sigma: 0.7 }, 50, 170, Some([0.0, -10.0, 10.0, 70.0])),
                (Filter::CATMULL_ROM, 7, 5, None),
            ] {
                let mut spec = ResizeSpec::new(filter, (10, src), (10, dst));
                spec.edge = edge;
                spec.crop = crop;
                let t = Plan::new(&spec).unwrap().v;
                let what = format!("{edge:?} {filter} {src}->{dst}");
                // Zero edges with a crop past the image leave outputs
                // without taps: those tables run as two passes.
                let schedule = Schedule::new(&t, SEGMENT_ROWS, 64);
                if t.rows.iter().any(|r| r.count == 0) {
                    assert!(schedule.is_none(), "{what}: outputs without taps do not stream");
                    continue;
                }
                let Some(whole) = schedule else {
                    panic!("{what}: expected a schedule");
                };
                let split = whole.split_finishes();
                assert!(split.finish.iter().all(|&f| f <= 1), "{what}: split");
                assert_eq!(split.rows.len(), whole.rows.len() + whole.split_steps_added(), "{what}: split");
                for s in [whole, split] {
                    // Replay: (output, input row) -> summed weight.
                    let mut got = vec![vec![0.0f64; src]; dst];
                    for seg in &s.segments {
                        let mut r0 = seg.row0;
                        for i in seg.first_step..seg.first_step + seg.steps {
                            for (m, &w) in s.step_weights(i).iter().enumerate() {
                                if w != 0.0 {
                                    assert!(r0 + m < seg.row0 + seg.rows, "{what}: slot past the segment");
                                    got[r0 + m][s.rows[i]] += w;
                                }
                            }
                            r0 += s.finish[i] as usize;
                        }
                        assert_eq!(r0, seg.row0 + seg.rows, "{what}: outputs left unfinished");
                    }
                    for (r, row) in got.iter().enumerate() {
                        let mut want = vec![0.0f64; src];
                        let first = t.rows[r].first;
                        for (k, &w) in t.row_weights(r).iter().enumerate() {
                            want[edge.map(first + k as i64, src as i64) as usize] += w;
                        }
                        assert_eq!(row, &want, "{what}: output {r}");
                    }
                }
            }
        }
    }

    #[test]
    fn downscales_run_one_finish_per_step_and_upscales_keep_their_loop() {
        // The bench's 2x downscale (renormalised edges) finishes two rows
        // once, at its bottom edge: split. A 2x upscale finishes two at
        // most steps: left as it is.
        let down = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (10, 4096), (10, 2048))).unwrap().v;
        let whole = Schedule::new(&down, SEGMENT_ROWS, MAX_SLOTS).unwrap();
        assert!(whole.finish.iter().any(|&f| f > 1));
        let run = Schedule::for_pass_hv(&down).unwrap();
        assert!(run.finish.iter().all(|&f| f <= 1));
        assert_eq!(run.rows.len(), whole.rows.len() + whole.split_steps_added());
        let up = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (10, 4096), (10, 8192))).unwrap().v;
        let run = Schedule::for_pass_hv(&up).unwrap();
        assert_eq!(run, Schedule::new(&up, SEGMENT_ROWS, MAX_SLOTS).unwrap());
        assert!(run.finish.iter().any(|&f| f > 1));
    }

    #[test]
    fn schedules_refuse_more_outputs_in_flight_than_slots() {
        let t = Plan::new(&ResizeSpec::new(Filter::LANCZOS3, (10, 100), (10, 200))).unwrap().v;
        assert!(Schedule::new(&t, SEGMENT_ROWS, 4).is_none());
        let s = Schedule::new(&t, SEGMENT_ROWS, MAX_SLOTS).unwrap();
        assert!(s.slots > 4 && s.slots <= MAX_SLOTS);
    }
}
