//! Error against run time, log–log, one line per method, with the Pareto
//! front marked: the settings no other setting beats in both error and time.
//!
//! Drawn with plotters into an RGB buffer, with the text laid out by
//! [`super::text`] (DejaVu Sans, bundled, so no system font library is
//! needed).

use std::path::Path;

use plotters::prelude::*;

use super::scene::ReportError;

use super::text::{log_ticks, ms_label, Anchor, Canvas};

/// One point of a plot: a method's setting.
#[derive(Debug, Clone)]
pub struct Point {
    /// The line it belongs to.
    pub method: String,
    /// Run time in milliseconds.
    pub ms: f64,
    /// RMSE.
    pub error: f64,
}

/// Indices of the points on the Pareto front: no other point is at least as
/// fast and at least as accurate, and strictly better in one.
pub fn pareto_front(points: &[Point]) -> Vec<usize> {
    let ok = |p: &Point| p.ms.is_finite() && p.error.is_finite();
    (0..points.len())
        .filter(|&i| {
            let p = &points[i];
            ok(p)
                && !points
                    .iter()
                    .filter(|q| ok(q))
                    .any(|q| q.ms <= p.ms && q.error <= p.error && (q.ms < p.ms || q.error < p.error))
        })
        .collect()
}

/// Series colours: strong on white (none pale), told apart in print.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

/// Line styles, taken in turn once the colours run out: solid, then four
/// patterns of (dash, gap), so that no two series look alike.
const DASHES: [Option<(u32, u32)>; 5] = [None, Some((10, 5)), Some((3, 4)), Some((18, 4)), Some((6, 10))];

/// The colour and dash of series `i`: distinct for up to 50 series.
pub fn series_style(i: usize) -> (RGBColor, Option<(u32, u32)>) {
    (COLOURS[i % COLOURS.len()], DASHES[(i / COLOURS.len()) % DASHES.len()])
}

/// plotters' mesh asks for a font even with no labels to draw.
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is bundled and valid; a failure would only lose labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, super::text::FONT);
    });
}

/// Draws `points` to a PNG at `path`.
pub fn error_vs_time(path: &Path, title: &str, points: &[Point]) -> Result<(), ReportError> {
    register_font();
    let err = |e: String| ReportError::Write { path: path.into(), message: e };
    let usable: Vec<&Point> = points.iter().filter(|p| p.ms > 0.0 && p.error > 0.0 && p.error.is_finite()).collect();
    if usable.is_empty() {
        return Err(err("no point with a positive time and error to plot".into()));
    }
    let (w, h) = (1200u32, 700u32);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let grey = RGBColor(225, 225, 225);
    let mut methods: Vec<&str> = Vec::new();
    for p in &usable {
        if !methods.contains(&p.method.as_str()) {
            methods.push(&p.method);
        }
    }
    // Text is drawn after plotters is done with the buffer: (text, where,
    // size, anchor).
    let mut labels: Vec<(String, (f32, f32), f32, Anchor)> = Vec::new();
    // Legend rows: 18 px, closer where many series must fit the height.
    let row = (18i32).min((h as i32 - 60) / (methods.len() as i32 + 2)).max(10);
    let legend_px = if row < 16 { 11.0 } else { 13.0 };
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        // The chart on the left, the legend in a panel of its own.
        let (left, legend) = root.split_horizontally(880);
        let span = |v: Vec<f64>| {
            let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            (lo / 1.5, hi * 1.5)
        };
        let (x0, x1) = span(usable.iter().map(|p| p.ms).collect());
        let (y0, y1) = span(usable.iter().map(|p| p.error).collect());
        let mut chart = ChartBuilder::on(&left)
            .margin(16)
            .margin_top(56)
            .x_label_area_size(48)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(e.to_string()))?;
        // Axes only: the grid and every label are drawn below, at round
        // values.
        chart
            .configure_mesh()
            .disable_x_mesh()
            .disable_y_mesh()
            .x_labels(0)
            .y_labels(0)
            .x_label_formatter(&|_| String::new())
            .y_label_formatter(&|_| String::new())
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let at = |x: f64, y: f64| {
            let (px, py) = chart.backend_coord(&(x, y));
            (px as f32, py as f32)
        };
        let (x_ticks, y_ticks) = (log_ticks(x0, x1), log_ticks(y0, y1));
        for &v in &x_ticks {
            let (px, py) = at(v, y0);
            labels.push((ms_label(v), (px, py + 14.0), 15.0, Anchor::Centre));
        }
        for &v in &y_ticks {
            let (px, py) = at(x0, v);
            labels.push((format!("{v:.0e}"), (px - 8.0, py), 15.0, Anchor::Right));
        }
        let (left_px, bottom_px) = at(x0, y0);
        let (right_px, top_px) = at(x1, y1);
        labels.push((title.to_string(), ((left_px + right_px) / 2.0, 18.0), 22.0, Anchor::Centre));
        labels.push(("RMSE against the exact reference".into(), (left_px, top_px - 14.0), 15.0, Anchor::Left));
        let centre = (left_px + right_px) / 2.0;
        labels.push(("run time (ms, median)".into(), (centre, bottom_px + 38.0), 15.0, Anchor::Centre));
        let grid = |a: (f64, f64), b: (f64, f64)| LineSeries::new([a, b], grey.stroke_width(1));
        for &v in &x_ticks {
            chart.draw_series(grid((v, y0), (v, y1))).map_err(|e| err(e.to_string()))?;
        }
        for &v in &y_ticks {
            chart.draw_series(grid((x0, v), (x1, v))).map_err(|e| err(e.to_string()))?;
        }
        for (i, m) in methods.iter().enumerate() {
            let (colour, dash) = series_style(i);
            let style = colour.stroke_width(2);
            // In sweep order (the order of the rows), not time order: short
            // runs are noisy and would zig-zag.
            let line: Vec<(f64, f64)> = usable.iter().filter(|p| p.method == *m).map(|p| (p.ms, p.error)).collect();
            let y = 40 + row * i as i32;
            let key = vec![(4, y), (26, y)];
            match dash {
                None => {
                    chart.draw_series(LineSeries::new(line.clone(), style)).map_err(|e| err(e.to_string()))?;
                    legend.draw(&PathElement::new(key, colour.stroke_width(3))).map_err(|e| err(e.to_string()))?;
                }
                Some((on, off)) => {
                    chart
                        .draw_series(DashedLineSeries::new(line.clone(), on, off, style))
                        .map_err(|e| err(e.to_string()))?;
                    legend
                        .draw(&plotters::element::DashedPathElement::new(key, on, off, colour.stroke_width(3)))
                        .map_err(|e| err(e.to_string()))?;
                }
            }
            chart
                .draw_series(line.iter().map(|&(x, y)| Circle::new((x, y), 3, colour.filled())))
                .map_err(|e| err(e.to_string()))?;
            labels.push((m.to_string(), (880.0 + 32.0, y as f32), legend_px, Anchor::Left));
        }
        // The front: large black rings, joined in time order.
        let owned: Vec<Point> = usable.iter().map(|p| (*p).clone()).collect();
        let mut front: Vec<(f64, f64)> =
            pareto_front(&owned).into_iter().map(|i| (owned[i].ms, owned[i].error)).collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(LineSeries::new(front.clone(), BLACK.stroke_width(1))).map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(front.iter().map(|&(x, y)| Circle::new((x, y), 7, BLACK.stroke_width(2))))
            .map_err(|e| err(e.to_string()))?;
        let y = 40 + row * methods.len() as i32 + 8;
        legend.draw(&Circle::new((15, y), 6, BLACK.stroke_width(2))).map_err(|e| err(e.to_string()))?;
        labels.push((
            "Pareto front (no row is faster and more accurate)".into(),
            (880.0 + 32.0, y as f32),
            legend_px,
            Anchor::Left,
        ));
        root.present().map_err(|e| err(e.to_string()))?;
    }
    let mut canvas = Canvas { rgb: &mut buf, width: w, height: h };
    for (text, pos, px, anchor) in labels {
        canvas.text(&text, pos, px, anchor, [0, 0, 0]);
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| err("plot buffer size".into()))?;
    img.save_with_format(path, image::ImageFormat::Png).map_err(|e| err(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pareto_front_keeps_only_undominated_points() {
        let p = |ms: f64, error: f64| Point { method: "m".into(), ms, error };
        let pts = vec![p(1.0, 1.0), p(2.0, 0.5), p(2.0, 0.8), p(3.0, 0.6), p(0.5, 2.0)];
        assert_eq!(pareto_front(&pts), vec![0, 1, 4]);
    }

    #[test]
    fn no_two_series_share_a_colour_and_a_dash_and_none_is_pale() {
        let styles: Vec<_> = (0..50).map(series_style).collect();
        for i in 0..styles.len() {
            for j in 0..i {
                assert_ne!(styles[i], styles[j], "series {i} and {j} look alike");
            }
        }
        for (RGBColor(r, g, b), _) in styles {
            let luma = 0.2126 * f64::from(r) + 0.7152 * f64::from(g) + 0.0722 * f64::from(b);
            assert!(luma < 190.0, "({r}, {g}, {b}) is too pale on white");
        }
    }
}
