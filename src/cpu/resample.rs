//! CPU twin of `shaders/resample.wgsl`, in f64.
//!
//! Same loop order as the shader: one output pixel at a time, taps in table
//! order, edge mapping applied to each tap index. The GPU adds tiling on
//! top (a memory concern only); the arithmetic per pixel is this.

use crate::image::Image;
use crate::plan::{PassOrder, Plan};
use crate::weights::WeightTable;

/// Horizontal pass (`resample_h` in the shader): each output pixel `(x, y)`
/// is the weighted sum of row `y` of `src` over the taps of table row `x`.
pub fn resample_h(table: &WeightTable, src: &Image<f64>) -> Image<f64> {
    let (w_out, n) = (table.n_out(), src.width as i64);
    let mut dst = Image::new(w_out, src.height);
    super::par_rows(&mut dst.pixels, w_out, |y, out_row| {
        let in_row = &src.pixels[y * src.width..(y + 1) * src.width];
        for (x, out) in out_row.iter_mut().enumerate() {
            let row = table.rows[x];
            let mut acc = [0.0f64; 4];
            for (t, &w) in table.row_weights(x).iter().enumerate() {
                let j = table.edge.map(row.first + t as i64, n) as usize;
                let p = in_row[j];
                for c in 0..4 {
                    acc[c] += w * p[c];
                }
            }
            *out = acc;
        }
    });
    dst
}

/// Vertical pass (`resample_v` in the shader): each output pixel `(x, y)` is
/// the weighted sum of column `x` of `src` over the taps of table row `y`.
pub fn resample_v(table: &WeightTable, src: &Image<f64>) -> Image<f64> {
    let (h_out, n) = (table.n_out(), src.height as i64);
    let mut dst = Image::new(src.width, h_out);
    super::par_rows(&mut dst.pixels, src.width, |y, out_row| {
        let row = table.rows[y];
        let ws = table.row_weights(y);
        for (x, out) in out_row.iter_mut().enumerate() {
            let mut acc = [0.0f64; 4];
            for (t, &w) in ws.iter().enumerate() {
                let j = table.edge.map(row.first + t as i64, n) as usize;
                let p = src.pixels[j * src.width + x];
                for c in 0..4 {
                    acc[c] += w * p[c];
                }
            }
            *out = acc;
        }
    });
    dst
}

/// Runs a plan: the passes it keeps, in its order.
pub fn resample(plan: &Plan, src: &Image<f64>) -> Image<f64> {
    let h = |img: &Image<f64>| if plan.run_h { resample_h(&plan.h, img) } else { img.clone() };
    let v = |img: &Image<f64>| if plan.run_v { resample_v(&plan.v, img) } else { img.clone() };
    match plan.order {
        PassOrder::HorizontalFirst => v(&h(src)),
        PassOrder::VerticalFirst => h(&v(src)),
    }
}
