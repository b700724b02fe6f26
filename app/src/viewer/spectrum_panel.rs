//! The spectrum panel: the spectrum of the samples over two periods, with
//! the comb's teeth, the Nyquist box and the filter's passband; the
//! spectrum of the view; and the slice through the centre, where a zone
//! plate's continuous copies show how they overlap (aliasing) and how much
//! of them the filter keeps.
use eframe::egui;

use std::time::Instant;

use egui::{Color32, ColorImage, Pos2, Rect, Stroke, TextureHandle, TextureOptions, Vec2};

use crate::analysis::frequency_responses;
use crate::spectrum::{centre_slice, spectrum_2d, zone_plate_slice, Slice, Spectrum2, Window};
use nyquist::filter::Filter;
use nyquist::zoneplate::ZonePlate;

/// The slice spans ±this many cycles per source pixel (the copies at ±1
/// and half of those at ±2).
const SLICE_REACH: f64 = 1.5;
/// The largest source side analysed (a larger one, at its centre): a
/// DFT grows past interactive cost (docs/performance.md).
const MAX_SOURCE: usize = 2048;
/// Cells across the slice plot (its envelope's resolution).
const SLICE_CELLS: usize = 360;
/// Side of the samples' spectrum picture, covering ±1 cycle per pixel.
const SAMPLES_PX: usize = 256;
/// Side of the view's spectrum picture, covering its own ±½.
const OUTPUT_PX: usize = 150;
/// The pictures' dB range below their peak.
const FLOOR_DB: f64 = -70.0;
/// The passband is drawn where |K(fx)·K(fy)| ≥ this (−6 dB).
const PASSBAND: f64 = 0.5;

const PINK: Color32 = Color32::from_rgb(255, 90, 200);
const BLUE: Color32 = Color32::from_rgb(80, 200, 255);
const NYQUIST: Color32 = Color32::from_rgb(230, 220, 90);
const VIEW_NYQUIST: Color32 = Color32::from_rgb(90, 230, 230);

/// The source's spectra, computed once per scene.
struct SourceSpectra {
    plane: Spectrum2,
    slice: Slice,
    continuous: Option<Slice>,
}

/// Energy the filter lets through from outside the view's band, as a share
/// of what it keeps inside (from the sampled slice).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leaks {
    /// From between the view's Nyquist and the source's (a reduction
    /// folds it back: aliasing in the view); `None` when not reducing.
    pub above_view: Option<f64>,
    /// From the copies past the source's Nyquist (imaging: post-aliasing).
    pub images: f64,
}

/// The panel's state: spectra, their pictures, and the costs of updating.
#[derive(Default)]
pub struct SpectrumPanel {
    source: Option<SourceSpectra>,
    samples: Option<TextureHandle>,
    output: Option<TextureHandle>,
    key: Option<(Vec<Filter>, f64)>,
    /// |K(f/s′)| at the slice's cells, per filter.
    response: Vec<Vec<f64>>,
    /// Filter A's leaks, for the readouts.
    pub leaks: Option<Leaks>,
    /// Milliseconds of the last source analysis and of the last update.
    pub ms: (f64, f64),
}

/// A colour for `db` in [FLOOR_DB, 0]: dark purple through orange to pale
/// yellow (an "inferno"-like ramp, readable on the dark panel).
fn ramp(db: f64) -> Color32 {
    const STOPS: [[u8; 3]; 8] = [
        [0, 0, 4],
        [40, 11, 84],
        [101, 21, 110],
        [159, 42, 99],
        [212, 72, 66],
        [245, 125, 21],
        [250, 193, 39],
        [252, 255, 164],
    ];
    let t = ((db - FLOOR_DB) / -FLOOR_DB).clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let u = t - i as f64;
    let c: Vec<u8> =
        (0..3).map(|k| (f64::from(STOPS[i][k]) * (1.0 - u) + f64::from(STOPS[i + 1][k]) * u) as u8).collect();
    Color32::from_rgb(c[0], c[1], c[2])
}

fn db(v: f64, peak: f64) -> f64 {
    20.0 * (v.max(1e-300) / peak.max(1e-300)).log10()
}

/// Cell centres of `n` equal cells over `[-r, r]`.
fn centres(r: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| -r + (i as f64 + 0.5) * 2.0 * r / n as f64).collect()
}

/// |K(f/s′)| at `freqs` (source cycles per pixel): a reduction widens the
/// kernel by 1/s, which narrows its passband by s.
fn responses(filter: &Filter, scale: f64, freqs: &[f64]) -> Vec<f64> {
    let s = scale.min(1.0);
    frequency_responses(filter, &freqs.iter().map(|f| f.abs() / s).collect::<Vec<_>>())
}

impl SpectrumPanel {
    /// Analyses a new source: `values` are its grey pixels; `plate` is the
    /// zone plate and the pixel filter it was rendered with, when it is one.
    /// A source past [`MAX_SOURCE`] a side is analysed at its centre.
    pub fn set_source(&mut self, values: &[f32], size: (usize, usize), plate: Option<(&ZonePlate, &Filter)>) {
        let t = Instant::now();
        let (w, h) = (size.0.min(MAX_SOURCE), size.1.min(MAX_SOURCE));
        let (x0, y0) = ((size.0 - w) / 2, (size.1 - h) / 2);
        let part: Vec<f32> =
            (y0..y0 + h).flat_map(|y| values[y * size.0 + x0..y * size.0 + x0 + w].iter().copied()).collect();
        // The same plate over the part, its centre where it was.
        let plate = plate.and_then(|(zp, f)| {
            let (cx, cy) = zp.centre();
            ZonePlate::with(w, h, zp.k, Some((cx - x0 as f64, cy - y0 as f64))).ok().map(|p| (p, *f))
        });
        self.source = Some(SourceSpectra {
            plane: spectrum_2d(&part, w, h, Window::Tukey),
            slice: centre_slice(&part, w, h),
            continuous: plate.map(|(zp, f)| zone_plate_slice(&zp, &f, SLICE_REACH + 2.0)),
        });
        self.ms.0 = t.elapsed().as_secs_f64() * 1e3;
        self.key = None;
        self.output = None;
    }

    /// Rebuilds what `filters` and `scale` change, and the view's spectrum
    /// from its grey values when given.
    pub fn update(
        &mut self,
        ctx: &egui::Context,
        filters: &[Filter],
        scale: f64,
        view: Option<(&[f32], (usize, usize))>,
    ) {
        let Some(src) = &self.source else { return };
        let t = Instant::now();
        let mut worked = view.is_some();
        if self.key.as_ref() != Some(&(filters.to_vec(), scale)) {
            let cells = centres(SLICE_REACH, SLICE_CELLS);
            self.response = filters.iter().map(|f| responses(f, scale, &cells)).collect();
            self.leaks = self.response.first().map(|k| leaks(&src.slice, k, scale));
            let pixels = centres(1.0, SAMPLES_PX);
            let k = responses(&filters[0], scale, &pixels);
            let image = samples_picture(&src.plane, &k);
            self.samples = Some(ctx.load_texture("spectrum samples", image, TextureOptions::NEAREST));
            self.key = Some((filters.to_vec(), scale));
            worked = true;
        }
        if let Some((values, (w, h))) = view {
            let s = spectrum_2d(values, w, h, Window::Tukey);
            let peak = f64::from(s.magnitude.iter().cloned().fold(0.0, f32::max));
            let step = 1.0 / OUTPUT_PX as f64;
            let pixels: Vec<Color32> = (0..OUTPUT_PX * OUTPUT_PX)
                .map(|i| {
                    let (fx, fy) = (-0.5 + (i % OUTPUT_PX) as f64 * step, -0.5 + (i / OUTPUT_PX) as f64 * step);
                    ramp(db(f64::from(s.peak_in((fx, fx + step), (fy, fy + step))), peak))
                })
                .collect();
            let image = ColorImage::new([OUTPUT_PX, OUTPUT_PX], pixels);
            self.output = Some(ctx.load_texture("spectrum view", image, TextureOptions::NEAREST));
        }
        if worked {
            self.ms.1 = t.elapsed().as_secs_f64() * 1e3;
        }
    }

    /// Whether the view's spectrum is still to be computed.
    pub fn wants_view(&self) -> bool {
        self.source.is_some() && self.output.is_none()
    }

    /// The view changed (B, C, scale): its spectrum is to be computed
    /// again, even if the panel is not shown now.
    pub fn view_changed(&mut self) {
        self.output = None;
    }

    /// Draws the panel.
    pub fn ui(&self, ui: &mut egui::Ui, filters: &[Filter], scale: f64) {
        let (Some(src), Some(samples)) = (&self.source, &self.samples) else {
            ui.label("computing the spectra…");
            return;
        };
        ui.horizontal(|ui| {
            ui.vertical(|ui| {
                ui.label("samples, ±1 cycle/px");
                let (rect, _) = ui.allocate_exact_size(Vec2::splat(SAMPLES_PX as f32), egui::Sense::hover());
                let p = ui.painter_at(rect);
                p.image(samples.id(), rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
                let map =
                    |fx: f64, fy: f64| rect.center() + Vec2::new(fx as f32, fy as f32) * (SAMPLES_PX as f32 / 2.0);
                let boxed = |h: f64, colour: Color32| {
                    p.rect_stroke(
                        Rect::from_two_pos(map(-h, -h), map(h, h)),
                        0.0,
                        Stroke::new(1.0, colour),
                        egui::StrokeKind::Middle,
                    );
                };
                boxed(0.5, NYQUIST);
                if (scale - 1.0).abs() > 1e-9 && scale / 2.0 < 1.0 {
                    boxed(scale / 2.0, VIEW_NYQUIST);
                }
                // The comb's teeth: a copy of the spectrum is centred on each.
                for (fx, fy) in [(-1.0, -1.0), (0.0, -1.0), (1.0, -1.0), (-1.0, 0.0), (0.0, 0.0), (1.0, 0.0)]
                    .into_iter()
                    .chain([(-1.0, 1.0), (0.0, 1.0), (1.0, 1.0)])
                {
                    let c = map(fx, fy);
                    for s in [Stroke::new(4.0, Color32::BLACK), Stroke::new(1.5, Color32::WHITE)] {
                        p.line_segment([c - Vec2::new(6.0, 0.0), c + Vec2::new(6.0, 0.0)], s);
                        p.line_segment([c - Vec2::new(0.0, 6.0), c + Vec2::new(0.0, 6.0)], s);
                    }
                }
            });
            ui.vertical(|ui| {
                ui.label("the view, ±½ cycle/px");
                let (rect, _) = ui.allocate_exact_size(Vec2::splat(OUTPUT_PX as f32), egui::Sense::hover());
                if let Some(out) = &self.output {
                    ui.painter_at(rect).image(
                        out.id(),
                        rect,
                        Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)),
                        Color32::WHITE,
                    );
                }
                ui.small("white +: the comb's teeth, where the copies centre");
                ui.colored_label(NYQUIST, "box: Nyquist of the samples");
                ui.colored_label(VIEW_NYQUIST, "box: Nyquist of the view");
                ui.colored_label(PINK, "outline: filter A's passband (−6 dB)");
            });
        });
        self.slice_plot(ui, src, filters, scale);
    }

    fn slice_plot(&self, ui: &mut egui::Ui, src: &SourceSpectra, filters: &[Filter], scale: f64) {
        let width = ui.available_width().clamp(300.0, 440.0);
        let (outer, _) = ui.allocate_exact_size(Vec2::new(width, 230.0), egui::Sense::hover());
        let p = ui.painter_at(outer);
        p.rect_filled(outer, 2.0, Color32::from_gray(20));
        p.text(
            outer.left_top() + Vec2::new(6.0, 4.0),
            egui::Align2::LEFT_TOP,
            "slice at fy = 0, dB: copies, overlap, filter",
            egui::FontId::proportional(12.0),
            Color32::GRAY,
        );
        let r = outer.shrink2(Vec2::new(28.0, 20.0));
        let (lo_db, hi_db) = (-60.0, 6.0);
        let x_of = |i: usize| r.left() + (i as f32 + 0.5) * r.width() / SLICE_CELLS as f32;
        let f_to_x = |f: f64| r.left() + ((f + SLICE_REACH) / (2.0 * SLICE_REACH)) as f32 * r.width();
        let y_of = |d: f64| r.top() + ((hi_db - d.clamp(lo_db, hi_db)) / (hi_db - lo_db)) as f32 * r.height();
        for d in [0.0, -20.0, -40.0, -60.0] {
            p.line_segment(
                [Pos2::new(r.left(), y_of(d)), Pos2::new(r.right(), y_of(d))],
                Stroke::new(0.5, Color32::from_gray(45)),
            );
            p.text(
                Pos2::new(r.left(), y_of(d)),
                egui::Align2::RIGHT_CENTER,
                format!("{d:.0}"),
                egui::FontId::proportional(10.0),
                Color32::GRAY,
            );
        }
        for f in [-1.0, 0.0, 1.0] {
            p.line_segment(
                [Pos2::new(f_to_x(f), r.top()), Pos2::new(f_to_x(f), r.bottom())],
                Stroke::new(0.5, Color32::from_gray(70)),
            );
            p.text(
                Pos2::new(f_to_x(f), r.bottom()),
                egui::Align2::CENTER_TOP,
                format!("{f:.0}"),
                egui::FontId::proportional(10.0),
                Color32::GRAY,
            );
        }
        for f in [-0.5, 0.5] {
            p.line_segment(
                [Pos2::new(f_to_x(f), r.top()), Pos2::new(f_to_x(f), r.bottom())],
                Stroke::new(1.0, NYQUIST),
            );
        }
        if scale < 1.0 {
            for f in [-scale / 2.0, scale / 2.0] {
                p.line_segment(
                    [Pos2::new(f_to_x(f), r.top()), Pos2::new(f_to_x(f), r.bottom())],
                    Stroke::new(1.0, VIEW_NYQUIST),
                );
            }
        }
        let (lo, hi) = (-SLICE_REACH, SLICE_REACH);
        let sampled = src.slice.envelope(lo, hi, SLICE_CELLS);
        let copies: Vec<Vec<f64>> = src
            .continuous
            .iter()
            .flat_map(|c| (-2..=2).map(move |n| c.envelope(lo - f64::from(n), hi - f64::from(n), SLICE_CELLS)))
            .collect();
        let peak = if copies.is_empty() {
            sampled.iter().cloned().fold(0.0, f64::max)
        } else {
            copies[2].iter().cloned().fold(0.0, f64::max)
        };
        let line = |values: &[f64], colour: Color32, width: f32| {
            let pts: Vec<Pos2> =
                values.iter().enumerate().map(|(i, &v)| Pos2::new(x_of(i), y_of(db(v, peak)))).collect();
            p.add(egui::Shape::line(pts, Stroke::new(width, colour)));
        };
        if !copies.is_empty() {
            // The overlap: wherever a second copy is present, the samples
            // cannot tell it from the first.
            for i in 0..SLICE_CELLS {
                let mut v: Vec<f64> = copies.iter().map(|c| c[i]).collect();
                v.sort_by(|a, b| b.total_cmp(a));
                let second = db(v[1], peak);
                if second > lo_db {
                    p.line_segment(
                        [Pos2::new(x_of(i), y_of(lo_db)), Pos2::new(x_of(i), y_of(second))],
                        Stroke::new(
                            r.width() / SLICE_CELLS as f32 + 0.5,
                            Color32::from_rgba_unmultiplied(220, 40, 40, 110),
                        ),
                    );
                }
            }
            for (n, c) in copies.iter().enumerate() {
                let colour = if n == 2 { Color32::from_gray(235) } else { Color32::from_rgb(240, 150, 60) };
                line(c, colour, 1.0);
            }
        }
        line(&sampled, Color32::from_rgb(120, 140, 255), 1.0);
        for (i, k) in self.response.iter().enumerate().take(filters.len()) {
            let pts: Vec<Pos2> =
                k.iter().enumerate().map(|(j, &v)| Pos2::new(x_of(j), y_of(20.0 * v.max(1e-5).log10()))).collect();
            p.add(egui::Shape::line(pts, Stroke::new(1.5, if i == 0 { PINK } else { BLUE })));
        }
        let legend = if copies.is_empty() {
            "blue: the samples' slice; pink: |K|"
        } else {
            "white: the plate; orange: its copies; red: overlap; blue: samples; pink: |K|"
        };
        p.text(
            outer.left_bottom() + Vec2::new(6.0, -3.0),
            egui::Align2::LEFT_BOTTOM,
            legend,
            egui::FontId::proportional(10.0),
            Color32::GRAY,
        );
    }
}

/// The picture of the samples' spectrum over ±1 cycle per pixel, with the
/// filter's passband tinted and outlined (`k` is |K| at the columns' and
/// rows' centres).
fn samples_picture(s: &Spectrum2, k: &[f64]) -> ColorImage {
    let n = SAMPLES_PX;
    let peak = f64::from(s.magnitude.iter().cloned().fold(0.0, f32::max));
    let step = 2.0 / n as f64;
    let pass = |i: usize, j: usize| k[i] * k[j] >= PASSBAND;
    let pixels = (0..n * n)
        .map(|idx| {
            let (i, j) = (idx % n, idx / n);
            let (fx, fy) = (-1.0 + i as f64 * step, -1.0 + j as f64 * step);
            let c = ramp(db(f64::from(s.peak_in((fx, fx + step), (fy, fy + step))), peak));
            let inside = pass(i, j);
            let edge = (i + 1 < n && pass(i + 1, j) != inside) || (j + 1 < n && pass(i, j + 1) != inside);
            if edge {
                PINK
            } else if inside {
                let mix = |a: u8, b: u8| ((u16::from(a) * 7 + u16::from(b)) / 8) as u8;
                Color32::from_rgb(mix(c.r(), PINK.r()), mix(c.g(), PINK.g()), mix(c.b(), PINK.b()))
            } else {
                c
            }
        })
        .collect();
    ColorImage::new([n, n], pixels)
}

/// [`Leaks`] of the sampled slice through `k` (|K| at the slice's cells).
fn leaks(slice: &Slice, k: &[f64], scale: f64) -> Leaks {
    let n = slice.magnitude.len();
    let width = 2.0 * SLICE_REACH / SLICE_CELLS as f64;
    let k_at = |f: f64| {
        let t = ((f + SLICE_REACH) / width - 0.5).clamp(0.0, (SLICE_CELLS - 1) as f64);
        let i = (t.floor() as usize).min(SLICE_CELLS - 2);
        k[i] + (k[i + 1] - k[i]) * (t - i as f64)
    };
    let view = (scale / 2.0).min(0.5);
    let (mut inside, mut above, mut images) = (0.0, 0.0, 0.0);
    let top = (SLICE_REACH / slice.df).floor() as i64;
    for m in -top..=top {
        let f = m as f64 * slice.df;
        let bin = (((f - slice.f0) / slice.df).round() as i64).rem_euclid(n as i64) as usize;
        let e = (slice.magnitude[bin] * k_at(f)).powi(2);
        if f.abs() <= view {
            inside += e;
        } else if f.abs() <= 0.5 {
            above += e;
        } else {
            images += e;
        }
    }
    let share = |v: f64| if inside > 0.0 { v / inside } else { 0.0 };
    Leaks { above_view: (scale < 1.0).then(|| share(above)), images: share(images) }
}
