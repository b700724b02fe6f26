//! Text for the report's plots, laid out with ab_glyph and blended into the
//! RGB buffer. plotters 0.3.7's ab_glyph backend places each glyph without
//! its side bearing, which runs narrow letters and spaces together ("gpu box
//! jtter"); so every label is drawn here instead.

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};

/// The bundled font; its licence is in `assets/fonts/LICENSE-DejaVu.txt`.
pub const FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

/// Which point of the text's box `pos` names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Anchor {
    /// The left end, vertically centred.
    Left,
    /// The centre.
    Centre,
    /// The right end, vertically centred.
    Right,
}

/// An RGB8 buffer, `width` pixels a row, that text is drawn into.
pub struct Canvas<'a> {
    /// The pixels, three bytes each.
    pub rgb: &'a mut [u8],
    /// Pixels per row.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Canvas<'_> {
    /// The text's width in pixels at `px`, kerned.
    pub fn measure(text: &str, px: f32) -> f32 {
        let Ok(font) = FontRef::try_from_slice(FONT) else { return 0.0 };
        let font = font.as_scaled(PxScale::from(px));
        let mut x = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                x += font.kern(p, id);
            }
            x += font.h_advance(id);
            prev = Some(id);
        }
        x
    }

    /// Draws `text` at `px` pixels, anchored at `pos`, in `colour`.
    pub fn text(&mut self, text: &str, pos: (f32, f32), px: f32, anchor: Anchor, colour: [u8; 3]) {
        let Ok(font) = FontRef::try_from_slice(FONT) else { return };
        let scaled = font.as_scaled(PxScale::from(px));
        let width = Canvas::measure(text, px);
        let x0 = match anchor {
            Anchor::Left => pos.0,
            Anchor::Centre => pos.0 - width / 2.0,
            Anchor::Right => pos.0 - width,
        };
        // Vertically centred on the cap height's middle.
        let baseline = pos.1 + (scaled.ascent() + scaled.descent()) / 2.0;
        let mut x = x0;
        let mut prev = None;
        for c in text.chars() {
            let id = scaled.glyph_id(c);
            if let Some(p) = prev {
                x += scaled.kern(p, id);
            }
            let glyph = id.with_scale_and_position(PxScale::from(px), point(x, baseline));
            if let Some(outline) = font.outline_glyph(glyph) {
                let bounds = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    let (px_x, px_y) = (bounds.min.x as i64 + i64::from(gx), bounds.min.y as i64 + i64::from(gy));
                    self.blend(px_x, px_y, colour, coverage);
                });
            }
            x += scaled.h_advance(id);
            prev = Some(id);
        }
    }

    fn blend(&mut self, x: i64, y: i64, colour: [u8; 3], coverage: f32) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let i = 3 * (y as usize * self.width as usize + x as usize);
        let a = coverage.clamp(0.0, 1.0);
        for (k, &c) in colour.iter().enumerate() {
            let old = f32::from(self.rgb[i + k]);
            self.rgb[i + k] = (old + (f32::from(c) - old) * a).round() as u8;
        }
    }
}

/// A millisecond tick label without trailing zeros: 0.05, 1, 10, 100.
pub fn ms_label(v: f64) -> String {
    let rounded = (v * 1e6).round() / 1e6;
    format!("{rounded}")
}

/// Tick values over `[lo, hi]` on a log axis: the decades, and 2 and 5
/// times each where fewer than three decades are shown.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    let (k0, k1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let steps: &[f64] = if hi.log10() - lo.log10() < 3.0 { &[1.0, 2.0, 5.0] } else { &[1.0] };
    (k0..=k1).flat_map(|k| steps.iter().map(move |s| s * 10f64.powi(k))).filter(|v| (lo..=hi).contains(v)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ms_labels_have_no_trailing_zeros() {
        assert_eq!(ms_label(1.0), "1");
        assert_eq!(ms_label(10.0), "10");
        assert_eq!(ms_label(100.0), "100");
        assert_eq!(ms_label(0.05), "0.05");
        assert_eq!(ms_label(2.0000000001), "2");
    }

    #[test]
    fn log_ticks_cover_the_range_with_round_values() {
        assert_eq!(log_ticks(0.8, 120.0), vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]);
        assert_eq!(log_ticks(0.5, 5000.0), vec![1.0, 10.0, 100.0, 1000.0]);
        assert!(log_ticks(0.0, 1.0).is_empty());
    }

    /// Narrow glyphs and spaces keep their room: "i" and " " advance the
    /// pen, so that the drawn text is as wide as its measure says and
    /// inked on both sides of a space.
    #[test]
    fn spaces_and_narrow_letters_separate_words() {
        let (w, h) = (200u32, 30u32);
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        let mut canvas = Canvas { rgb: &mut rgb, width: w, height: h };
        canvas.text("ii  ii", (10.0, 15.0), 16.0, Anchor::Left, [0, 0, 0]);
        let inked: Vec<bool> = (0..w).map(|x| (0..h).any(|y| rgb[3 * (y * w + x) as usize] < 128)).collect();
        let first = inked.iter().position(|&b| b).unwrap();
        let last = inked.iter().rposition(|&b| b).unwrap();
        let gap = (first..last).filter(|&x| !inked[x]).count();
        let space = Canvas::measure(" ", 16.0);
        assert!(gap as f32 >= 2.0 * space - 2.0, "the two spaces leave {gap} blank columns (a space is {space:.1})");
        let width = Canvas::measure("ii  ii", 16.0);
        assert!(((last - first) as f32 - width).abs() < 4.0, "inked {} px, measured {width:.1}", last - first);
    }
}
