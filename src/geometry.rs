//! How an output size is asked for, and the size (and crop) it gives:
//! shared by the CLI, [`crate::Resizer`] and the batch jobs, so that each
//! rounds alike. The forms follow ImageMagick's and libvips' habits: a box
//! to fit inside or to fill, one side, a scale, or an exact size.

use crate::plan::{PlanError, MAX_DIMENSION, MAX_OUTPUT_PIXELS};

/// How the output size was asked for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SizeRequest {
    /// Both sides, exactly (the aspect ratio may change).
    Both(usize, usize),
    /// The width; the height keeps the aspect ratio.
    Width(usize),
    /// The height; the width keeps the aspect ratio.
    Height(usize),
    /// A scale factor for both sides.
    Scale(f64),
    /// The largest size inside the box that keeps the aspect ratio
    /// (`convert -resize WxH`, `vipsthumbnail -s WxH`).
    Fit(usize, usize),
    /// The box exactly, covered with the aspect ratio kept and the overflow
    /// cropped at the [`Gravity`] (`convert -resize WxH^ -extent WxH`,
    /// `vipsthumbnail --smartcrop centre`).
    Fill(usize, usize, Gravity),
}

/// Where a fill keeps the image when it crops the overflow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Gravity {
    /// The middle (the default).
    #[default]
    Centre,
    /// The top edge, centred across.
    North,
    /// The bottom edge.
    South,
    /// The right edge.
    East,
    /// The left edge.
    West,
    /// The top left corner.
    NorthWest,
    /// The top right corner.
    NorthEast,
    /// The bottom left corner.
    SouthWest,
    /// The bottom right corner.
    SouthEast,
}

impl Gravity {
    /// Every gravity, with its CLI name.
    pub const ALL: [(Gravity, &'static str); 9] = [
        (Gravity::Centre, "centre"),
        (Gravity::North, "north"),
        (Gravity::South, "south"),
        (Gravity::East, "east"),
        (Gravity::West, "west"),
        (Gravity::NorthWest, "north-west"),
        (Gravity::NorthEast, "north-east"),
        (Gravity::SouthWest, "south-west"),
        (Gravity::SouthEast, "south-east"),
    ];

    /// Parses a CLI name (`center` and names without the hyphen too).
    pub fn parse(s: &str) -> Option<Gravity> {
        let s = s.to_ascii_lowercase().replace(['-', '_'], "");
        let s = if s == "center" { "centre".to_string() } else { s };
        Gravity::ALL.iter().find(|(_, n)| n.replace('-', "") == s).map(|(g, _)| *g)
    }

    /// Where the kept window sits in the overflow, 0 to 1 across and down.
    fn fractions(self) -> (f64, f64) {
        match self {
            Gravity::Centre => (0.5, 0.5),
            Gravity::North => (0.5, 0.0),
            Gravity::South => (0.5, 1.0),
            Gravity::East => (1.0, 0.5),
            Gravity::West => (0.0, 0.5),
            Gravity::NorthWest => (0.0, 0.0),
            Gravity::NorthEast => (1.0, 0.0),
            Gravity::SouthWest => (0.0, 1.0),
            Gravity::SouthEast => (1.0, 1.0),
        }
    }
}

/// The output a request gives for a source window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Resolved {
    /// Output size.
    pub dst: (usize, usize),
    /// The part of the window to resample, `[x, y, w, h]` from the window's
    /// corner, where a fill crops it; `None` for the whole window.
    pub crop: Option<[f64; 4]>,
}

impl SizeRequest {
    /// Refuses requests that give no output: a zero side, a scale that is
    /// not a positive finite number, or a size past the limits.
    pub fn check(&self) -> Result<(), String> {
        match *self {
            SizeRequest::Both(0, _) | SizeRequest::Width(0) | SizeRequest::Fit(0, _) | SizeRequest::Fill(0, _, _) => {
                Err("the output width must be at least 1".into())
            }
            SizeRequest::Both(_, 0) | SizeRequest::Height(0) | SizeRequest::Fit(_, 0) | SizeRequest::Fill(_, 0, _) => {
                Err("the output height must be at least 1".into())
            }
            SizeRequest::Scale(s) if !(s.is_finite() && s > 0.0) => {
                Err(format!("the scale must be a positive finite number, got {s}"))
            }
            SizeRequest::Both(w, h) | SizeRequest::Fit(w, h) | SizeRequest::Fill(w, h, _)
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
    pub fn resolve(&self, src: (f64, f64)) -> Result<(usize, usize), String> {
        Ok(self.resolve_with(src, false)?.dst)
    }

    /// The output and crop for a source window of `src` pixels; with
    /// `only_shrink` (ImageMagick's `>`), a request that would not make the
    /// image smaller on either side leaves it at its own size.
    pub fn resolve_with(&self, (cw, ch): (f64, f64), only_shrink: bool) -> Result<Resolved, String> {
        self.check()?;
        let round = |v: f64| (v.round().min(usize::MAX as f64) as usize).max(1);
        let (wide, crop) = (|w: usize, h: usize| cw * h as f64 > ch * w as f64, None);
        let mut out = match *self {
            SizeRequest::Both(w, h) => Resolved { dst: (w, h), crop },
            SizeRequest::Width(w) => Resolved { dst: (w, round(w as f64 * ch / cw)), crop },
            SizeRequest::Height(h) => Resolved { dst: (round(h as f64 * cw / ch), h), crop },
            SizeRequest::Scale(s) => Resolved { dst: (round(cw * s), round(ch * s)), crop },
            SizeRequest::Fit(w, h) if wide(w, h) => Resolved { dst: (w, round(w as f64 * ch / cw)), crop },
            SizeRequest::Fit(_, h) => Resolved { dst: (round(h as f64 * cw / ch), h), crop },
            SizeRequest::Fill(w, h, gravity) => {
                // The window's largest part with the box's aspect ratio.
                let (kw, kh) = if wide(w, h) { (ch * w as f64 / h as f64, ch) } else { (cw, cw * h as f64 / w as f64) };
                let (fx, fy) = gravity.fractions();
                let crop = (kw < cw || kh < ch).then_some([(cw - kw) * fx, (ch - kh) * fy, kw, kh]);
                Resolved { dst: (w, h), crop }
            }
        };
        let grows = out.dst.0 as f64 >= cw && out.dst.1 as f64 >= ch;
        if only_shrink && grows {
            out = Resolved { dst: (round(cw), round(ch)), crop: None };
        }
        Ok(out)
    }

    /// Whether `only_shrink` leaves an image of `src` pixels as it is: the
    /// request would not shrink it, so it keeps its size and is not cropped.
    pub fn leaves_alone(&self, src: (usize, usize), only_shrink: bool) -> bool {
        only_shrink
            && self.resolve_with((src.0 as f64, src.1 as f64), true).is_ok_and(|r| r.dst == src && r.crop.is_none())
    }
}

/// `a:b` in lowest terms, as an aspect ratio reads.
pub fn aspect(w: usize, h: usize) -> String {
    let gcd = |mut a: usize, mut b: usize| {
        while b != 0 {
            (a, b) = (b, a % b);
        }
        a.max(1)
    };
    let g = gcd(w, h);
    format!("{}:{}", w / g, h / g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_and_fill_keep_the_aspect_and_fill_crops_at_its_gravity() {
        let fit = |w, h| SizeRequest::Fit(w, h).resolve_with((600.0, 400.0), false).unwrap();
        assert_eq!(fit(256, 256), Resolved { dst: (256, 171), crop: None });
        assert_eq!(fit(1000, 100), Resolved { dst: (150, 100), crop: None });
        let fill = |g| SizeRequest::Fill(256, 256, g).resolve_with((600.0, 400.0), false).unwrap();
        assert_eq!(fill(Gravity::Centre), Resolved { dst: (256, 256), crop: Some([100.0, 0.0, 400.0, 400.0]) });
        assert_eq!(fill(Gravity::West).crop, Some([0.0, 0.0, 400.0, 400.0]));
        assert_eq!(fill(Gravity::SouthEast).crop, Some([200.0, 0.0, 400.0, 400.0]));
        let tall = SizeRequest::Fill(300, 100, Gravity::North).resolve_with((600.0, 400.0), false).unwrap();
        assert_eq!(tall.crop, Some([0.0, 0.0, 600.0, 200.0]));
        // The same aspect: nothing to crop.
        assert_eq!(
            SizeRequest::Fill(300, 200, Gravity::Centre).resolve_with((600.0, 400.0), false).unwrap().crop,
            None
        );
    }

    #[test]
    fn only_shrink_leaves_images_that_would_grow_alone() {
        let r = |req: SizeRequest| req.resolve_with((600.0, 400.0), true).unwrap().dst;
        assert_eq!(r(SizeRequest::Width(1000)), (600, 400));
        assert_eq!(r(SizeRequest::Fit(2000, 2000)), (600, 400));
        assert_eq!(r(SizeRequest::Width(300)), (300, 200));
        assert_eq!(r(SizeRequest::Both(256, 256)), (256, 256));
        assert_eq!(r(SizeRequest::Scale(2.0)), (600, 400));
    }

    #[test]
    fn gravity_names_parse_and_aspects_reduce() {
        assert_eq!(Gravity::parse("Center"), Some(Gravity::Centre));
        assert_eq!(Gravity::parse("northwest"), Some(Gravity::NorthWest));
        assert_eq!(Gravity::parse("south-east"), Some(Gravity::SouthEast));
        assert_eq!(Gravity::parse("up"), None);
        assert_eq!(aspect(600, 400), "3:2");
        assert_eq!(aspect(256, 256), "1:1");
    }
}
