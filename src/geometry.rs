//! How an output size is asked for, and the size it gives: shared by the
//! CLI, [`crate::Resizer`] and the batch jobs, so that each rounds alike.

use crate::plan::{PlanError, MAX_DIMENSION, MAX_OUTPUT_PIXELS};

/// How the output size was asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SizeRequest {
    /// Both sides, exactly.
    Both(usize, usize),
    /// The width; the height keeps the aspect ratio.
    Width(usize),
    /// The height; the width keeps the aspect ratio.
    Height(usize),
    /// A scale factor for both sides.
    Scale(f64),
}

impl SizeRequest {
    /// Refuses requests that give no output: a zero side, a scale that is
    /// not a positive finite number, or a size past the limits.
    pub fn check(&self) -> Result<(), String> {
        match *self {
            SizeRequest::Both(0, _) | SizeRequest::Width(0) => Err("the output width must be at least 1".into()),
            SizeRequest::Both(_, 0) | SizeRequest::Height(0) => Err("the output height must be at least 1".into()),
            SizeRequest::Scale(s) if !(s.is_finite() && s > 0.0) => {
                Err(format!("the scale must be a positive finite number, got {s}"))
            }
            SizeRequest::Both(w, h)
                if w > MAX_DIMENSION || h > MAX_DIMENSION || w.saturating_mul(h) > MAX_OUTPUT_PIXELS =>
            {
                Err(PlanError::TooLarge(w, h).to_string())
            }
            _ => Ok(()),
        }
    }

    /// The output size for a source window of `src` pixels (fractions
    /// allowed): sides round as `max(1, round(n · S))`, and one given side
    /// keeps the aspect ratio (docs/theory.md, "The axis convention").
    pub fn resolve(&self, (cw, ch): (f64, f64)) -> Result<(usize, usize), String> {
        self.check()?;
        let round = |v: f64| (v.round().min(usize::MAX as f64) as usize).max(1);
        Ok(match *self {
            SizeRequest::Both(w, h) => (w, h),
            SizeRequest::Width(w) => (w, round(w as f64 * ch / cw)),
            SizeRequest::Height(h) => (round(h as f64 * cw / ch), h),
            SizeRequest::Scale(s) => (round(cw * s), round(ch * s)),
        })
    }
}
