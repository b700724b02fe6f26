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
    /// The small panel it is drawn in.
    pub panel: String,
    /// Its series in the panel (the colour).
    pub series: String,
    /// Whether the GPU ran it (solid line, filled marker) or the CPU
    /// (dashed, hollow).
    pub gpu: bool,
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

/// The colour of series `i` and its marker (0 circle, 1 triangle, 2
/// square), the shape changing once the colours run out: distinct for 30
/// series.
pub fn series_style(i: usize) -> (RGBColor, usize) {
    (COLOURS[i % COLOURS.len()], (i / COLOURS.len()) % 3)
}

/// Draws marker `shape` (0 circle, 1 triangle, 2 square) at `at` on
/// `area`, filled or hollow as `style` says.
fn marker<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    at: CT::From,
    shape: usize,
    style: ShapeStyle,
) -> Result<(), String>
where
    CT::From: Clone + 'static,
{
    let base = EmptyElement::at(at);
    match shape {
        0 => area.draw(&(base + Circle::new((0, 0), 4, style))),
        // plotters fills every polygon: a hollow one is a closed path.
        1 if style.filled => area.draw(&(base + Polygon::new(vec![(0, -6), (5, 3), (-5, 3)], style))),
        1 => area.draw(&(base + PathElement::new(vec![(0, -6), (5, 3), (-5, 3), (0, -6)], style))),
        _ => area.draw(&(base + Rectangle::new([(-4, -4), (4, 4)], style))),
    }
    .map_err(|e| e.to_string())
}

/// (dash, gap) of the CPU's lines.
const CPU_DASH: (u32, u32) = (7, 5);

/// plotters' mesh asks for a font even with no labels to draw.
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is bundled and valid; a failure would only lose labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, super::text::FONT);
    });
}

/// In order of first appearance.
fn distinct<'a>(items: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut out: Vec<&str> = Vec::new();
    for s in items {
        if !out.contains(&s) {
            out.push(s);
        }
    }
    out
}

/// Draws `points` to a PNG at `path`: one small log-log panel per
/// [`Point::panel`] on shared axes, colour for the series, solid GPU and
/// dashed CPU, the Pareto front ringed, and the legend beside the panels.
pub fn error_vs_time(path: &Path, title: &str, points: &[Point]) -> Result<(), ReportError> {
    register_font();
    let err = |e: String| ReportError::Write { path: path.into(), message: e };
    let usable: Vec<&Point> = points.iter().filter(|p| p.ms > 0.0 && p.error > 0.0 && p.error.is_finite()).collect();
    if usable.is_empty() {
        return Err(err("no point with a positive time and error to plot".into()));
    }
    let panels = distinct(usable.iter().map(|p| p.panel.as_str()));
    let series = distinct(usable.iter().map(|p| p.series.as_str()));
    let cols = if panels.len() > 4 { 3 } else { panels.len().min(2) };
    let rows = panels.len().div_ceil(cols);
    let (chart_w, legend_w, panel_h) = (900u32, 300u32, 320u32);
    let row_px = 18u32;
    let legend_rows = series.len() as u32 + 5;
    let w = chart_w + legend_w;
    let h = (70 + rows as u32 * panel_h + 50).max(50 + legend_rows * row_px);
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let grey = RGBColor(225, 225, 225);
    // Text is drawn after plotters is done with the buffer: (text, where,
    // size, anchor).
    let mut labels: Vec<(String, (f32, f32), f32, Anchor)> = Vec::new();
    let span = |v: Vec<f64>| {
        let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (lo / 1.5, hi * 1.5)
    };
    let (x0, x1) = span(usable.iter().map(|p| p.ms).collect());
    let (y0, y1) = span(usable.iter().map(|p| p.error).collect());
    let (x_ticks, y_ticks) = (log_ticks(x0, x1), log_ticks(y0, y1));
    let owned: Vec<Point> = usable.iter().map(|p| (*p).clone()).collect();
    let front = pareto_front(&owned);
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        let (charts, legend) = root.split_horizontally(chart_w);
        let body = charts.margin(60, 50, 0, 0);
        let areas = body.split_evenly((rows, cols));
        for (k, (panel, area)) in panels.iter().zip(areas.iter()).enumerate() {
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .margin_top(28)
                .x_label_area_size(24)
                .y_label_area_size(56)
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
            for &v in &x_ticks {
                let (px, py) = at(v, y0);
                labels.push((ms_label(v), (px, py + 10.0), 12.0, Anchor::Centre));
            }
            for &v in &y_ticks {
                let (px, py) = at(x0, v);
                labels.push((format!("{v:.0e}"), (px - 6.0, py), 12.0, Anchor::Right));
            }
            let (left_px, _) = at(x0, y0);
            let (right_px, top_px) = at(x1, y1);
            labels.push((panel.to_string(), ((left_px + right_px) / 2.0, top_px - 12.0), 15.0, Anchor::Centre));
            let grid = |a: (f64, f64), b: (f64, f64)| LineSeries::new([a, b], grey.stroke_width(1));
            for &v in &x_ticks {
                chart.draw_series(grid((v, y0), (v, y1))).map_err(|e| err(e.to_string()))?;
            }
            for &v in &y_ticks {
                chart.draw_series(grid((x0, v), (x1, v))).map_err(|e| err(e.to_string()))?;
            }
            for (i, name) in series.iter().enumerate() {
                let (colour, shape) = series_style(i);
                for gpu in [true, false] {
                    // In sweep order (the order of the rows), not time order:
                    // short runs are noisy and would zig-zag.
                    let line: Vec<(f64, f64)> = usable
                        .iter()
                        .filter(|p| p.panel == *panel && p.series == *name && p.gpu == gpu)
                        .map(|p| (p.ms, p.error))
                        .collect();
                    if line.is_empty() {
                        continue;
                    }
                    let style = colour.stroke_width(2);
                    if gpu {
                        chart.draw_series(LineSeries::new(line.clone(), style)).map_err(|e| err(e.to_string()))?;
                    } else {
                        let (on, off) = CPU_DASH;
                        chart
                            .draw_series(DashedLineSeries::new(line.clone(), on, off, style))
                            .map_err(|e| err(e.to_string()))?;
                    }
                    let fill = if gpu { colour.filled() } else { colour.stroke_width(1) };
                    for &(x, y) in &line {
                        marker(chart.plotting_area(), (x, y), shape, fill).map_err(err)?;
                    }
                }
            }
            // The front: large black rings, joined in time order.
            let mut ring: Vec<(f64, f64)> =
                front.iter().filter(|&&i| owned[i].panel == *panel).map(|&i| (owned[i].ms, owned[i].error)).collect();
            ring.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart.draw_series(LineSeries::new(ring.clone(), BLACK.stroke_width(1))).map_err(|e| err(e.to_string()))?;
            chart
                .draw_series(ring.iter().map(|&(x, y)| Circle::new((x, y), 8, BLACK.stroke_width(2))))
                .map_err(|e| err(e.to_string()))?;
            if k == 0 {
                labels.push(("RMSE against the exact reference".into(), (left_px, 48.0), 14.0, Anchor::Left));
            }
        }
        labels.push((title.to_string(), (chart_w as f32 / 2.0, 18.0), 22.0, Anchor::Centre));
        labels.push(("run time (ms, median)".into(), (chart_w as f32 / 2.0, h as f32 - 20.0), 14.0, Anchor::Centre));
        // The legend: a row per series, then the engines' styles and the
        // front.
        let row = row_px as i32;
        let text_x = chart_w as f32 + 40.0;
        for (i, name) in series.iter().enumerate() {
            let (colour, shape) = series_style(i);
            let y = 60 + row * i as i32;
            legend
                .draw(&PathElement::new(vec![(6, y), (30, y)], colour.stroke_width(3)))
                .map_err(|e| err(e.to_string()))?;
            marker(&legend, (18, y), shape, colour.filled()).map_err(err)?;
            labels.push((name.to_string(), (text_x, y as f32), 13.0, Anchor::Left));
        }
        let y = 60 + row * series.len() as i32 + 10;
        legend.draw(&PathElement::new(vec![(6, y), (30, y)], BLACK.stroke_width(2))).map_err(|e| err(e.to_string()))?;
        legend.draw(&Circle::new((18, y), 4, BLACK.filled())).map_err(|e| err(e.to_string()))?;
        labels.push(("GPU: solid line, filled marker".into(), (text_x, y as f32), 13.0, Anchor::Left));
        let y = y + row;
        let (on, off) = CPU_DASH;
        legend
            .draw(&plotters::element::DashedPathElement::new(vec![(6, y), (30, y)], on, off, BLACK.stroke_width(2)))
            .map_err(|e| err(e.to_string()))?;
        legend.draw(&Circle::new((18, y), 4, BLACK.stroke_width(2))).map_err(|e| err(e.to_string()))?;
        labels.push(("CPU: dashed line, hollow marker".into(), (text_x, y as f32), 13.0, Anchor::Left));
        let y = y + row + 4;
        legend.draw(&Circle::new((18, y), 7, BLACK.stroke_width(2))).map_err(|e| err(e.to_string()))?;
        labels.push(("Pareto front (no row is faster".into(), (text_x, y as f32), 13.0, Anchor::Left));
        labels.push(("and more accurate)".into(), (text_x, (y + row) as f32), 13.0, Anchor::Left));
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
        let p = |ms: f64, error: f64| Point { panel: "p".into(), series: "s".into(), gpu: true, ms, error };
        let pts = vec![p(1.0, 1.0), p(2.0, 0.5), p(2.0, 0.8), p(3.0, 0.6), p(0.5, 2.0)];
        assert_eq!(pareto_front(&pts), vec![0, 1, 4]);
    }

    #[test]
    fn no_two_series_share_a_colour_and_a_marker_and_none_is_pale() {
        let styles: Vec<_> = (0..30).map(series_style).collect();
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

    #[test]
    fn each_panel_gets_its_own_chart_and_every_series_a_legend_key_beside_them() {
        let dir = tempfile::tempdir().unwrap();
        let mut points = Vec::new();
        for (k, panel) in ["a", "b", "c", "d", "e"].iter().enumerate() {
            for s in 0..12 {
                for gpu in [true, false] {
                    for n in 1..4 {
                        let ms = f64::from(n) * (1.0 + s as f64) * if gpu { 1.0 } else { 3.0 };
                        let error = 0.1 / f64::from(n * n) / (1.0 + k as f64);
                        points.push(Point { panel: panel.to_string(), series: format!("s{s}"), gpu, ms, error });
                    }
                }
            }
        }
        let draw = |pts: &[Point], name: &str| {
            let path = dir.path().join(name);
            error_vs_time(&path, "t", pts).unwrap();
            image::open(&path).unwrap().into_rgb8()
        };
        let five = draw(&points, "five.png");
        let two: Vec<Point> = points.iter().filter(|p| p.panel == "a" || p.panel == "b").cloned().collect();
        let two = draw(&two, "two.png");
        // Five panels take two rows of three; two panels one row.
        assert!(five.height() > two.height() + 200, "{} against {}", five.height(), two.height());
        // Every series' colour is in the legend column, beside the charts.
        for i in 0..12 {
            let (RGBColor(r, g, b), _) = series_style(i);
            let in_legend = (900..five.width())
                .flat_map(|x| (0..five.height()).map(move |y| (x, y)))
                .any(|(x, y)| five.get_pixel(x, y).0 == [r, g, b]);
            assert!(in_legend, "series {i} has no legend key");
        }
    }
}
