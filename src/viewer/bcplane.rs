//! The B/C plane picker: drag a point over B, C ∈ [−0.5, 1.5], with the
//! line B + 2C = 1, the named cubics, Mitchell and Netravali's subjective
//! regions (approximate) and, when computed, the RMSE heat map.
use eframe::egui;

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

/// The plane's range on both axes.
pub const RANGE: (f64, f64) = (-0.5, 1.5);

/// The named cubics, as (label, B, C, where the label goes).
pub fn presets() -> Vec<(&'static str, f64, f64, egui::Align2)> {
    use egui::Align2;
    let (rb, rc) = crate::filter::robidoux_bc();
    let (sb, sc) = crate::filter::robidoux_sharp_bc();
    vec![
        ("B-spline", 1.0, 0.0, Align2::LEFT_TOP),
        ("Hermite", 0.0, 0.0, Align2::LEFT_BOTTOM),
        ("Catmull-Rom", 0.0, 0.5, Align2::LEFT_BOTTOM),
        ("Mitchell", 1.0 / 3.0, 1.0 / 3.0, Align2::RIGHT_TOP),
        ("Robidoux", rb, rc, Align2::LEFT_TOP),
        ("RobidouxSharp", sb, sc, Align2::LEFT_BOTTOM),
        ("Keys a=-0.75", 0.0, 0.75, Align2::LEFT_BOTTOM),
    ]
}

/// RMSE over a grid of (B, C), and its best point.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Cells per side.
    pub n: usize,
    /// RMSE per cell, row-major from C = RANGE.0 up, B across.
    pub rmse: Vec<f64>,
}

impl HeatMap {
    /// The (B, C) of cell (i, j).
    pub fn bc(n: usize, i: usize, j: usize) -> (f64, f64) {
        let step = (RANGE.1 - RANGE.0) / (n - 1) as f64;
        (RANGE.0 + i as f64 * step, RANGE.0 + j as f64 * step)
    }

    /// The cell with the smallest RMSE, as (B, C, RMSE).
    pub fn best(&self) -> Option<(f64, f64, f64)> {
        let k = (0..self.rmse.len())
            .filter(|&k| self.rmse[k].is_finite())
            .min_by(|&a, &b| self.rmse[a].total_cmp(&self.rmse[b]))?;
        let (b, c) = HeatMap::bc(self.n, k % self.n, k / self.n);
        Some((b, c, self.rmse[k]))
    }
}

/// Mitchell and Netravali's regions (1988, their figure of subjective
/// quality), traced by eye: polygons in (B, C) with a label.
/// A region: its label, where the label goes, its colour and its outline.
type Region = (&'static str, (f64, f64), Color32, Vec<(f64, f64)>);

fn regions() -> Vec<Region> {
    vec![
        (
            "blurring",
            (1.15, -0.35),
            Color32::from_rgba_unmultiplied(60, 120, 255, 40),
            vec![(0.55, -0.5), (1.5, -0.5), (1.5, 0.55), (0.8, 0.1)],
        ),
        (
            "ringing",
            (0.3, 1.2),
            Color32::from_rgba_unmultiplied(255, 80, 60, 40),
            vec![(-0.5, 0.6), (-0.5, 1.5), (1.5, 1.5), (0.6, 0.55)],
        ),
        (
            "anisotropy",
            (-0.2, -0.35),
            Color32::from_rgba_unmultiplied(255, 200, 0, 40),
            vec![(-0.5, -0.5), (0.5, -0.5), (0.0, 0.25), (-0.5, 0.45)],
        ),
        (
            "anisotropy",
            (1.2, 0.8),
            Color32::from_rgba_unmultiplied(255, 200, 0, 40),
            vec![(0.9, 0.35), (1.5, 0.65), (1.5, 1.2), (0.75, 0.6)],
        ),
    ]
}

/// Draws the picker and lets the user drag (B, C); returns true when they
/// changed.
pub fn picker(ui: &mut egui::Ui, b: &mut f64, c: &mut f64, heat: Option<&HeatMap>, side: f32) -> bool {
    let (rect, resp) = ui.allocate_exact_size(Vec2::splat(side), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    let span = RANGE.1 - RANGE.0;
    let to_screen = |bb: f64, cc: f64| {
        Pos2::new(
            rect.left() + ((bb - RANGE.0) / span) as f32 * rect.width(),
            rect.bottom() - ((cc - RANGE.0) / span) as f32 * rect.height(),
        )
    };
    let from_screen = |p: Pos2| {
        (
            RANGE.0 + f64::from((p.x - rect.left()) / rect.width()) * span,
            RANGE.0 + f64::from((rect.bottom() - p.y) / rect.height()) * span,
        )
    };
    painter.rect_filled(rect, 0.0, Color32::from_gray(24));
    if let Some(h) = heat {
        let (lo, hi) =
            h.rmse.iter().filter(|v| v.is_finite()).fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let cell = rect.width() / (h.n - 1).max(1) as f32;
        for j in 0..h.n {
            for i in 0..h.n {
                let v = h.rmse[j * h.n + i];
                let t = if v.is_finite() && hi > lo { ((v.ln() - lo.ln()) / (hi.ln() - lo.ln())) as f32 } else { 1.0 };
                let (bb, cc) = HeatMap::bc(h.n, i, j);
                let centre = to_screen(bb, cc);
                let shade = (255.0 * (1.0 - t)) as u8;
                painter.rect_filled(
                    Rect::from_center_size(centre, Vec2::splat(cell + 1.0)),
                    0.0,
                    Color32::from_rgb(shade / 2, shade, 255 - shade / 2),
                );
            }
        }
    }
    for (label, (lb, lc), colour, poly) in regions() {
        let pts: Vec<Pos2> = poly.iter().map(|&(bb, cc)| to_screen(bb, cc)).collect();
        painter.add(egui::Shape::convex_polygon(pts, colour, Stroke::NONE));
        painter.text(
            to_screen(lb, lc),
            egui::Align2::CENTER_CENTER,
            label,
            egui::FontId::proportional(12.0),
            Color32::from_gray(200),
        );
    }
    // Axes and the line B + 2C = 1.
    let axis = Stroke::new(1.0, Color32::from_gray(90));
    painter.line_segment([to_screen(0.0, RANGE.0), to_screen(0.0, RANGE.1)], axis);
    painter.line_segment([to_screen(RANGE.0, 0.0), to_screen(RANGE.1, 0.0)], axis);
    painter
        .line_segment([to_screen(RANGE.0, 0.75), to_screen(RANGE.1, -0.25)], Stroke::new(1.5, Color32::from_gray(220)));
    painter.text(
        to_screen(-0.45, 0.72),
        egui::Align2::LEFT_TOP,
        "B + 2C = 1",
        egui::FontId::proportional(12.0),
        Color32::from_gray(220),
    );
    painter.text(
        rect.right_bottom() + Vec2::new(-4.0, -4.0),
        egui::Align2::RIGHT_BOTTOM,
        "B (right), C (up): -0.5 to 1.5",
        egui::FontId::proportional(11.0),
        Color32::GRAY,
    );
    painter.text(
        rect.left_top() + Vec2::new(4.0, 4.0),
        egui::Align2::LEFT_TOP,
        "regions approximate (Mitchell & Netravali 1988)",
        egui::FontId::proportional(11.0),
        Color32::GRAY,
    );
    let mut changed = false;
    // Presets: click to jump.
    for (name, pb, pc, align) in presets() {
        let p = to_screen(pb, pc);
        painter.circle_filled(p, 4.0, Color32::WHITE);
        let off = Vec2::new(
            if align.x() == egui::Align::Min { 6.0 } else { -6.0 },
            if align.y() == egui::Align::Min { 3.0 } else { -3.0 },
        );
        painter.text(p + off, align, name, egui::FontId::proportional(11.0), Color32::WHITE);
        if resp.clicked() && resp.interact_pointer_pos().is_some_and(|q| q.distance(p) < 8.0) {
            (*b, *c) = (pb, pc);
            changed = true;
        }
    }
    if heat.is_some() {
        painter.text(
            rect.left_top() + Vec2::new(4.0, 18.0),
            egui::Align2::LEFT_TOP,
            "heat map: view RMSE, green low, blue high (log)",
            egui::FontId::proportional(11.0),
            Color32::WHITE,
        );
    }
    if let Some((bb, cc, _)) = heat.and_then(HeatMap::best) {
        let p = to_screen(bb, cc);
        painter.circle_stroke(p, 7.0, Stroke::new(2.0, Color32::from_rgb(0, 255, 120)));
        painter.text(
            p + Vec2::new(8.0, 8.0),
            egui::Align2::LEFT_TOP,
            "best",
            egui::FontId::proportional(12.0),
            Color32::from_rgb(0, 255, 120),
        );
    }
    if !changed && (resp.dragged() || resp.clicked()) {
        if let Some(p) = resp.interact_pointer_pos() {
            let (bb, cc) = from_screen(p);
            (*b, *c) = (bb.clamp(RANGE.0, RANGE.1), cc.clamp(RANGE.0, RANGE.1));
            changed = true;
        }
    }
    let p = to_screen(*b, *c);
    painter.circle_filled(p, 6.0, Color32::from_rgb(255, 60, 200));
    painter.circle_stroke(p, 6.0, Stroke::new(1.5, Color32::WHITE));
    changed
}
