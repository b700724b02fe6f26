//! Error against run time, log–log, one line per method, with the Pareto
//! front marked: the settings no other setting beats in both error and time.
//!
//! Drawn with plotters into an RGB buffer and saved with our own PNG
//! encoder; the font (DejaVu Sans) is bundled, so no system font library
//! is needed.

use std::path::Path;

use plotters::prelude::*;

use super::scene::ReportError;

/// The bundled font; its licence is in `assets/fonts/LICENSE-DejaVu.txt`.
const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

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

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is bundled and valid; a failure would only lose labels.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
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
            .caption(title, ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("run time (ms, median)")
            .y_desc("RMSE against the exact reference")
            .x_label_formatter(&|v| format!("{v:.3}"))
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        let mut methods: Vec<&str> = Vec::new();
        for p in &usable {
            if !methods.contains(&p.method.as_str()) {
                methods.push(&p.method);
            }
        }
        let font = ("sans-serif", 13).into_font();
        for (i, m) in methods.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            // In sweep order (the order of the rows), not time order: short
            // runs are noisy and would zig-zag.
            let line: Vec<(f64, f64)> = usable.iter().filter(|p| p.method == *m).map(|p| (p.ms, p.error)).collect();
            chart.draw_series(LineSeries::new(line.clone(), colour.stroke_width(2))).map_err(|e| err(e.to_string()))?;
            chart
                .draw_series(line.iter().map(|&(x, y)| Circle::new((x, y), 3, colour.filled())))
                .map_err(|e| err(e.to_string()))?;
            let y = 40 + 18 * i as i32;
            legend
                .draw(&PathElement::new(vec![(4, y), (26, y)], colour.stroke_width(3)))
                .map_err(|e| err(e.to_string()))?;
            legend.draw(&Text::new(m.to_string(), (32, y - 7), font.clone())).map_err(|e| err(e.to_string()))?;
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
        let y = 40 + 18 * methods.len() as i32 + 8;
        legend.draw(&Circle::new((15, y), 6, BLACK.stroke_width(2))).map_err(|e| err(e.to_string()))?;
        legend
            .draw(&Text::new("Pareto front (no row is faster and more accurate)", (32, y - 7), font.clone()))
            .map_err(|e| err(e.to_string()))?;
        root.present().map_err(|e| err(e.to_string()))?;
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
}
