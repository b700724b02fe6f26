//! Two small plots drawn with egui's painter: the kernel k(x), and the
//! magnitude of its frequency response on a log scale with the Nyquist
//! frequency and the sampling rate marked.
use eframe::egui;

use egui::{Color32, Pos2, Rect, Stroke, Vec2};

use crate::analysis::{frequency_responses, kernel_curve};
use nyquist::filter::Filter;

const COLOURS: [Color32; 2] = [Color32::from_rgb(255, 90, 200), Color32::from_rgb(80, 200, 255)];

fn frame(ui: &mut egui::Ui, size: Vec2, title: &str) -> (Rect, egui::Painter) {
    let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_gray(20));
    painter.text(
        rect.left_top() + Vec2::new(6.0, 4.0),
        egui::Align2::LEFT_TOP,
        title,
        egui::FontId::proportional(12.0),
        Color32::GRAY,
    );
    (rect.shrink2(Vec2::new(30.0, 18.0)), painter)
}

fn polyline(painter: &egui::Painter, pts: Vec<Pos2>, colour: Color32) {
    painter.add(egui::Shape::line(pts, Stroke::new(1.5, colour)));
}

/// k(x) for each filter (A pink, B blue), over the widest support.
pub fn kernel(ui: &mut egui::Ui, filters: &[Filter], size: Vec2) {
    let (r, painter) = frame(ui, size, "kernel k(x)");
    let reach = filters.iter().map(|f| f.support()).fold(1.0, f64::max);
    let curves: Vec<Vec<(f64, f64)>> = filters.iter().map(|f| kernel_curve(f, 241)).collect();
    let (lo, hi) = curves.iter().flatten().fold((-0.2f64, 1.05f64), |(a, b), &(_, y)| (a.min(y), b.max(y)));
    let map = |x: f64, y: f64| {
        Pos2::new(
            r.center().x + (x / reach) as f32 * r.width() / 2.0,
            r.bottom() - ((y - lo) / (hi - lo)) as f32 * r.height(),
        )
    };
    let grid = Stroke::new(1.0, Color32::from_gray(60));
    painter.line_segment([map(-reach, 0.0), map(reach, 0.0)], grid);
    for i in -(reach.ceil() as i64)..=reach.ceil() as i64 {
        let x = i as f64;
        if x.abs() <= reach {
            painter.line_segment([map(x, lo), map(x, hi)], Stroke::new(0.5, Color32::from_gray(45)));
            painter.text(
                map(x, lo),
                egui::Align2::CENTER_TOP,
                format!("{i}"),
                egui::FontId::proportional(10.0),
                Color32::GRAY,
            );
        }
    }
    painter.text(map(-reach, 1.0), egui::Align2::RIGHT_CENTER, "1 ", egui::FontId::proportional(10.0), Color32::GRAY);
    painter.line_segment([map(-reach, 1.0), map(reach, 1.0)], Stroke::new(0.5, Color32::from_gray(45)));
    for (i, c) in curves.iter().enumerate() {
        polyline(&painter, c.iter().map(|&(x, y)| map(x, y)).collect(), COLOURS[i % 2]);
    }
}

/// Frequencies the response is drawn at, in cycles per pixel.
const F_MAX: f64 = 1.5;
const F_STEPS: u32 = 120;

/// |K(f)|/K(0) at the plotted frequencies (numerical integrals: compute it
/// once per filter change, not per frame).
pub fn response_curve(filter: &Filter) -> Vec<f64> {
    let freqs: Vec<f64> = (0..=F_STEPS).map(|k| F_MAX * f64::from(k) / f64::from(F_STEPS)).collect();
    frequency_responses(filter, &freqs)
}

/// |K(f)|/K(0) in dB from 0 to 1.5 cycles per pixel, from [`response_curve`]s.
pub fn response(ui: &mut egui::Ui, curves: &[Vec<f64>], size: Vec2) {
    let (r, painter) = frame(ui, size, "|K(f)|, dB (log scale)");
    let (f_max, db_lo) = (F_MAX, -80.0);
    let map = |f: f64, db: f64| {
        Pos2::new(r.left() + (f / f_max) as f32 * r.width(), r.top() + (db / db_lo).clamp(0.0, 1.0) as f32 * r.height())
    };
    for db in [0.0, -20.0, -40.0, -60.0, -80.0] {
        painter.line_segment([map(0.0, db), map(f_max, db)], Stroke::new(0.5, Color32::from_gray(45)));
        painter.text(
            map(0.0, db),
            egui::Align2::RIGHT_CENTER,
            format!("{db:.0} "),
            egui::FontId::proportional(10.0),
            Color32::GRAY,
        );
    }
    for (f, label) in [(0.5, "Nyquist 0.5"), (1.0, "sampling rate 1")] {
        painter.line_segment([map(f, 0.0), map(f, db_lo)], Stroke::new(1.0, Color32::from_rgb(200, 200, 90)));
        painter.text(
            map(f, db_lo),
            egui::Align2::CENTER_TOP,
            label,
            egui::FontId::proportional(10.0),
            Color32::from_rgb(200, 200, 90),
        );
    }
    for (i, curve) in curves.iter().enumerate() {
        let pts: Vec<Pos2> = curve
            .iter()
            .enumerate()
            .map(|(k, &m)| map(f_max * k as f64 / f64::from(F_STEPS), 20.0 * m.max(1e-5).log10()))
            .collect();
        polyline(&painter, pts, COLOURS[i % 2]);
    }
}
