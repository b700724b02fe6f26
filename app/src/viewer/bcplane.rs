//! The B/C plane picker: drag a point over B ∈ [−2, 1.5], C ∈ [−1, 1.5],
//! with the line B + 2C = 1, the named cubics, Mitchell and Netravali's
//! subjective regions (approximate) and, when computed, the RMSE heat map
//! with its colour scale.
use eframe::egui;

use egui::{Color32, Pos2, Rect, Sense, Stroke, Vec2};

/// The plane's range of B. Wide enough that the zone plate's RMSE minimum
/// (near B = −1.3, C = −0.7 at the default view) lies inside it.
pub const RANGE_B: (f64, f64) = (-2.0, 1.5);
/// The plane's range of C.
pub const RANGE_C: (f64, f64) = (-1.0, 1.5);

/// The named cubics, as (label, B, C).
pub fn presets() -> Vec<(&'static str, f64, f64)> {
    let (rb, rc) = nyquist::filter::robidoux_bc();
    let (sb, sc) = nyquist::filter::robidoux_sharp_bc();
    vec![
        ("B-spline", 1.0, 0.0),
        ("Hermite", 0.0, 0.0),
        ("Catmull-Rom", 0.0, 0.5),
        ("Mitchell", 1.0 / 3.0, 1.0 / 3.0),
        ("Robidoux", rb, rc),
        ("RobidouxSharp", sb, sc),
        ("Keys a=-0.75", 0.0, 0.75),
    ]
}

/// RMSE over a grid of (B, C), and its best point.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Cells per side.
    pub n: usize,
    /// RMSE per cell, row-major from C = RANGE_C.0 up, B across.
    pub rmse: Vec<f64>,
}

impl HeatMap {
    /// The (B, C) of cell (i, j).
    pub fn bc(n: usize, i: usize, j: usize) -> (f64, f64) {
        let t = |k: usize| k as f64 / (n - 1) as f64;
        (RANGE_B.0 + t(i) * (RANGE_B.1 - RANGE_B.0), RANGE_C.0 + t(j) * (RANGE_C.1 - RANGE_C.0))
    }

    /// The smallest and largest finite RMSE.
    pub fn range(&self) -> (f64, f64) {
        self.rmse.iter().filter(|v| v.is_finite()).fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)))
    }

    /// Where `v` lies between the smallest and largest RMSE, on a log scale.
    fn position(&self, v: f64) -> f32 {
        let (lo, hi) = self.range();
        if v.is_finite() && hi > lo {
            ((v.ln() - lo.ln()) / (hi.ln() - lo.ln())) as f32
        } else {
            1.0
        }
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
            (1.05, 0.72),
            Color32::from_rgba_unmultiplied(255, 200, 0, 40),
            vec![(0.9, 0.35), (1.5, 0.65), (1.5, 1.2), (0.75, 0.6)],
        ),
    ]
}

/// The heat map's colour at position `t` (0 lowest RMSE, 1 highest).
fn heat_colour(t: f32) -> Color32 {
    let shade = (255.0 * (1.0 - t.clamp(0.0, 1.0))) as u8;
    Color32::from_rgb(shade / 2, shade, 255 - shade / 2)
}

/// Where a label of `size` goes beside `point`: the first of a ring of
/// places around it, then further out, that stays inside `bounds` and
/// overlaps nothing in `placed`.
pub fn label_rect(point: Pos2, size: Vec2, placed: &[Rect], bounds: Rect) -> Rect {
    let near = [
        (8.0, -size.y / 2.0),
        (-8.0 - size.x, -size.y / 2.0),
        (-size.x / 2.0, -6.0 - size.y),
        (-size.x / 2.0, 6.0),
        (8.0, 6.0),
        (8.0, -6.0 - size.y),
        (-8.0 - size.x, 6.0),
        (-8.0 - size.x, -6.0 - size.y),
    ];
    let far = (1..8).flat_map(|k| {
        let d = 8.0 * k as f32;
        [(8.0 + d, -size.y / 2.0 - d), (8.0 + d, d), (-8.0 - size.x - d, -size.y / 2.0 - d), (-8.0 - size.x - d, d)]
    });
    near.into_iter()
        .chain(far)
        .map(|(dx, dy)| Rect::from_min_size(point + Vec2::new(dx, dy), size))
        .find(|r| bounds.contains_rect(*r) && !placed.iter().any(|p| p.intersects(*r)))
        .unwrap_or_else(|| Rect::from_min_size(point + Vec2::new(8.0, -size.y / 2.0), size))
}

/// Labels placed so far in one drawing of the plane.
struct Labels {
    placed: Vec<Rect>,
}

impl Labels {
    fn place(&mut self, painter: &egui::Painter, point: Pos2, text: &str, bounds: Rect, colour: Color32) {
        let galley = painter.layout_no_wrap(text.to_string(), egui::FontId::proportional(11.0), colour);
        let r = label_rect(point, galley.size(), &self.placed, bounds);
        // A label pushed away from its point gets a leader line.
        if r.distance_to_pos(point) > 10.0 {
            let end = Pos2::new(point.x.clamp(r.left(), r.right()), point.y.clamp(r.top(), r.bottom()));
            painter.line_segment([point, end], Stroke::new(1.0, Color32::from_gray(160)));
        }
        painter.galley(r.min, galley, colour);
        self.placed.push(r.expand(1.0));
    }
}

/// Draws the heat map's colour scale: a bar from the lowest RMSE to the
/// highest (log), with both values.
pub fn legend(ui: &mut egui::Ui, heat: &HeatMap, width: f32) {
    let (rect, _) = ui.allocate_exact_size(Vec2::new(width, 30.0), Sense::hover());
    let painter = ui.painter_at(rect);
    let bar = Rect::from_min_size(rect.min, Vec2::new(width, 12.0));
    let steps = 64;
    for k in 0..steps {
        let t = k as f32 / (steps - 1) as f32;
        let x = bar.left() + bar.width() * k as f32 / steps as f32;
        let cell = Rect::from_min_size(Pos2::new(x, bar.top()), Vec2::new(bar.width() / steps as f32 + 1.0, 12.0));
        painter.rect_filled(cell, 0.0, heat_colour(t));
    }
    let (lo, hi) = heat.range();
    let font = egui::FontId::proportional(11.0);
    let text = ui.visuals().text_color();
    let y = bar.bottom() + 2.0;
    painter.text(Pos2::new(bar.left(), y), egui::Align2::LEFT_TOP, format!("RMSE {lo:.2e}"), font.clone(), text);
    let mid = (lo * hi).sqrt();
    painter.text(Pos2::new(bar.center().x, y), egui::Align2::CENTER_TOP, format!("{mid:.2e}"), font.clone(), text);
    painter.text(Pos2::new(bar.right(), y), egui::Align2::RIGHT_TOP, format!("{hi:.2e} (log)"), font, text);
}

/// Draws the picker and lets the user drag (B, C); returns true when they
/// changed.
pub fn picker(ui: &mut egui::Ui, b: &mut f64, c: &mut f64, heat: Option<&HeatMap>, side: f32) -> bool {
    // No wider than the panel: a clipped plane hides its right edge.
    let side = side.min(ui.available_width());
    let (rect, resp) = ui.allocate_exact_size(Vec2::splat(side), Sense::click_and_drag());
    let painter = ui.painter_at(rect);
    let (span_b, span_c) = (RANGE_B.1 - RANGE_B.0, RANGE_C.1 - RANGE_C.0);
    let to_screen = |bb: f64, cc: f64| {
        Pos2::new(
            rect.left() + ((bb - RANGE_B.0) / span_b) as f32 * rect.width(),
            rect.bottom() - ((cc - RANGE_C.0) / span_c) as f32 * rect.height(),
        )
    };
    let from_screen = |p: Pos2| {
        (
            RANGE_B.0 + f64::from((p.x - rect.left()) / rect.width()) * span_b,
            RANGE_C.0 + f64::from((rect.bottom() - p.y) / rect.height()) * span_c,
        )
    };
    painter.rect_filled(rect, 0.0, Color32::from_gray(24));
    if let Some(h) = heat {
        // Cells centred on the grid's points, clipped to the plane: the
        // grid runs edge to edge, so the map covers the whole plane.
        let cell = Vec2::new(rect.width(), rect.height()) / (h.n - 1).max(1) as f32;
        for j in 0..h.n {
            for i in 0..h.n {
                let (bb, cc) = HeatMap::bc(h.n, i, j);
                let colour = heat_colour(h.position(h.rmse[j * h.n + i]));
                painter.rect_filled(Rect::from_center_size(to_screen(bb, cc), cell + Vec2::splat(1.0)), 0.0, colour);
            }
        }
    }
    // Texts at fixed places go in first; the presets' labels avoid them.
    let mut labels = Labels { placed: Vec::new() };
    let mut fixed = |pos: Pos2, align: egui::Align2, text: &str, size: f32, colour: Color32| {
        let r = painter.text(pos, align, text, egui::FontId::proportional(size), colour);
        labels.placed.push(r);
    };
    for (label, (lb, lc), colour, poly) in regions() {
        let pts: Vec<Pos2> = poly.iter().map(|&(bb, cc)| to_screen(bb, cc)).collect();
        painter.add(egui::Shape::convex_polygon(pts, colour, Stroke::NONE));
        fixed(to_screen(lb, lc), egui::Align2::CENTER_CENTER, label, 12.0, Color32::from_gray(200));
    }
    // Axes and the line B + 2C = 1.
    let axis = Stroke::new(1.0, Color32::from_gray(90));
    painter.line_segment([to_screen(0.0, RANGE_C.0), to_screen(0.0, RANGE_C.1)], axis);
    painter.line_segment([to_screen(RANGE_B.0, 0.0), to_screen(RANGE_B.1, 0.0)], axis);
    // B + 2C = 1, from C = 1.5 (B = -2) to C = -0.25 (B = 1.5).
    let line = [to_screen(-2.0, 1.5), to_screen(1.5, -0.25)];
    painter.line_segment(line, Stroke::new(1.5, Color32::from_gray(220)));
    fixed(to_screen(-1.2, 1.05), egui::Align2::RIGHT_TOP, "B + 2C = 1", 12.0, Color32::from_gray(220));
    let corner = rect.right_bottom() + Vec2::new(-4.0, -4.0);
    fixed(corner, egui::Align2::RIGHT_BOTTOM, "B (right) -2 to 1.5, C (up) -1 to 1.5", 11.0, Color32::GRAY);
    let top = rect.left_top() + Vec2::new(4.0, 4.0);
    fixed(top, egui::Align2::LEFT_TOP, "regions approximate (Mitchell & Netravali 1988)", 11.0, Color32::GRAY);
    if heat.is_some() {
        let below = rect.left_top() + Vec2::new(4.0, 18.0);
        fixed(below, egui::Align2::LEFT_TOP, "heat map: view RMSE (scale below)", 11.0, Color32::WHITE);
    }
    let mut changed = false;
    // Presets: click to jump. Every point first, so that no label covers
    // one; then the labels, each where it collides with none before it.
    for (_, pb, pc) in presets() {
        let p = to_screen(pb, pc);
        labels.placed.push(Rect::from_center_size(p, Vec2::splat(8.0)));
        painter.circle_filled(p, 4.0, Color32::WHITE);
    }
    for (name, pb, pc) in presets() {
        let p = to_screen(pb, pc);
        labels.place(&painter, p, name, rect.shrink(2.0), Color32::WHITE);
        if resp.clicked() && resp.interact_pointer_pos().is_some_and(|q| q.distance(p) < 8.0) {
            (*b, *c) = (pb, pc);
            changed = true;
        }
    }
    if let Some((bb, cc, _)) = heat.and_then(HeatMap::best) {
        let p = to_screen(bb, cc);
        let green = Color32::from_rgb(0, 255, 120);
        painter.circle_stroke(p, 7.0, Stroke::new(2.0, green));
        labels.place(&painter, p, "best", rect.shrink(2.0), green);
    }
    if !changed && (resp.dragged() || resp.clicked()) {
        if let Some(p) = resp.interact_pointer_pos() {
            let (bb, cc) = from_screen(p);
            (*b, *c) = (bb.clamp(RANGE_B.0, RANGE_B.1), cc.clamp(RANGE_C.0, RANGE_C.1));
            changed = true;
        }
    }
    let p = to_screen(*b, *c);
    painter.circle_filled(p, 6.0, Color32::from_rgb(255, 60, 200));
    painter.circle_stroke(p, 6.0, Stroke::new(1.5, Color32::WHITE));
    changed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The presets' labels at the picker's size, with a generous text
    /// size (7 px a character, 14 high): none overlaps another or a point.
    #[test]
    fn preset_labels_do_not_collide() {
        let rect = Rect::from_min_size(Pos2::ZERO, Vec2::splat(300.0));
        let to_screen = |b: f64, c: f64| {
            Pos2::new(
                ((b - RANGE_B.0) / (RANGE_B.1 - RANGE_B.0)) as f32 * 300.0,
                300.0 - ((c - RANGE_C.0) / (RANGE_C.1 - RANGE_C.0)) as f32 * 300.0,
            )
        };
        let points: Vec<Rect> =
            presets().iter().map(|&(_, b, c)| Rect::from_center_size(to_screen(b, c), Vec2::splat(8.0))).collect();
        let mut placed = points.clone();
        let mut labels = Vec::new();
        for (name, b, c) in presets() {
            let size = Vec2::new(7.0 * name.len() as f32, 14.0);
            let r = label_rect(to_screen(b, c), size, &placed, rect);
            assert!(rect.contains_rect(r), "{name} inside the plane");
            assert!(!placed.iter().any(|p| p.intersects(r)), "{name} overlaps a point or a label");
            placed.push(r);
            labels.push(r);
        }
        assert_eq!(labels.len(), presets().len());
    }

    #[test]
    fn the_heat_grid_spans_the_plane_edge_to_edge() {
        let n = 17;
        assert_eq!(HeatMap::bc(n, 0, 0), (RANGE_B.0, RANGE_C.0));
        let (b, c) = HeatMap::bc(n, n - 1, n - 1);
        assert!((b - RANGE_B.1).abs() < 1e-12 && (c - RANGE_C.1).abs() < 1e-12);
    }
}
