//! The image area: the views, fitted to their panes or at integer zoom
//! steps, and the paint callback that records their GPU work into the
//! frame.
use eframe::egui;

use std::sync::{Arc, Mutex};

use egui::{Color32, Vec2};

use super::gpu::{Source, View, ViewGpu};
use super::setting::Setting;
use super::{App, Scene};
use nyquist::filter::Filter;
use nyquist::gpu::texture::TextureParams;

/// Records the views into the frame's encoder, then the magnifier's panes
/// from the first view.
struct EncodeViews {
    gpu: Arc<ViewGpu>,
    src: Arc<Source>,
    jobs: Vec<(Arc<View>, Filter)>,
    then: Vec<(Arc<View>, Arc<View>, TextureParams)>,
    error: Arc<Mutex<Option<String>>>,
}

impl egui_wgpu::CallbackTrait for EncodeViews {
    fn prepare(
        &self,
        _device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        _resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        let views: Vec<(&View, Filter)> = self.jobs.iter().map(|(v, f)| (v.as_ref(), *f)).collect();
        let then: Vec<(&View, &View, TextureParams)> =
            self.then.iter().map(|(a, b, p)| (a.as_ref(), b.as_ref(), *p)).collect();
        if let Err(e) = self.gpu.encode_views(encoder, &self.src, &views, &then) {
            *self.error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e.to_string());
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        _pass: &mut wgpu::RenderPass<'static>,
        _res: &egui_wgpu::CallbackResources,
    ) {
    }
}

/// How the views are scaled onto the screen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Zoom {
    /// As large as the pane allows (linear filtering unless the factor is
    /// whole).
    Fit,
    /// A fixed factor: whole numbers up, powers of two down (nearest,
    /// pixel-exact).
    Step(f32),
}

/// Largest and smallest zoom step.
const ZOOM: (f32, f32) = (1.0 / 8.0, 32.0);

impl Zoom {
    /// The factor shown in a pane that fits `fit`, and whether it is
    /// pixel-exact (a fit up to 5 % above a step is shown at the step).
    pub(super) fn shown(self, fit: f32) -> (f32, bool) {
        match self {
            Zoom::Step(z) => (z, true),
            Zoom::Fit => {
                // Only down to a step, so that the view still fits.
                let step = if fit >= 1.0 { fit.floor() } else { 2f32.powf(fit.log2().floor()).max(ZOOM.0) };
                if fit - step < 0.05 * fit {
                    (step, true)
                } else {
                    (fit, false)
                }
            }
        }
    }

    /// One step in (`up`) or out from the factor `now`.
    fn step(now: f32, up: bool) -> Zoom {
        let next = match (up, now >= 1.0) {
            (true, true) => now.floor() + 1.0,
            (false, true) if now > 1.0 => now.ceil() - 1.0,
            (true, false) => 2f32.powf(now.log2().floor() + 1.0),
            _ => 2f32.powf(now.log2().ceil() - 1.0),
        };
        Zoom::Step(next.clamp(ZOOM.0, ZOOM.1))
    }
}

impl App {
    /// The factor that fits the views into panes of `pane` points.
    fn fit(&self, pane: Vec2) -> f32 {
        ((pane.x - 8.0) / self.view_size.0.max(1) as f32).min((pane.y - 8.0) / self.view_size.1.max(1) as f32)
    }

    pub(super) fn image_area(&mut self, ui: &mut egui::Ui) {
        let avail = ui.available_size();
        let (rect, resp) = ui.allocate_exact_size(avail, egui::Sense::click_and_drag());
        let (Some(src), Some(a)) = (self.source.clone(), self.views[0].clone()) else { return };
        let panes: Vec<(Arc<View>, Setting, &str)> = if self.split {
            vec![(a, self.a, "A"), (self.views[1].clone().expect("made with A"), self.b, "B")]
        } else {
            vec![(a, self.a, "A")]
        };
        let w = rect.width() / panes.len() as f32;
        let pane_size = Vec2::new(w - 4.0, rect.height());
        let (zoom, exact) = self.zoom.shown(self.fit(pane_size));
        self.shown_zoom = (zoom, exact);
        if resp.dragged() {
            self.pan += resp.drag_delta();
            self.pan = self.pan.round();
        }
        if resp.double_clicked() {
            self.zoom = Zoom::Fit;
            self.pan = Vec2::ZERO;
        } else if resp.clicked() {
            // Place the magnifier on the view pixel under the pointer.
            if let Some(pos) = resp.interact_pointer_pos() {
                let i = ((pos.x - rect.left()) / w).floor().max(0.0);
                let pane = egui::Rect::from_min_size(rect.min + Vec2::new(w * i, 0.0), pane_size);
                let origin =
                    pane.center() + self.pan - Vec2::new(self.view_size.0 as f32, self.view_size.1 as f32) * zoom / 2.0;
                let v = (pos - origin) / zoom;
                self.magnifier.centre = Some((f64::from(v.x), f64::from(v.y)));
                self.mag_dirty = true;
            }
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll.abs() > 1.0 {
                self.zoom = Zoom::step(zoom, scroll > 0.0);
            }
        }
        if self.dirty || self.mag_dirty {
            // The host route's sides were written into their views already.
            let jobs = if self.dirty {
                panes.iter().filter(|(_, s, _)| !s.on_host()).map(|(v, s, _)| (v.clone(), s.filter())).collect()
            } else {
                Vec::new()
            };
            let then = if self.panel == crate::explorer::Panel::Display {
                let from = panes[0].0.clone();
                self.fill_host_pane();
                self.magnifier.passes(&self.a).into_iter().map(|(to, p)| (from.clone(), to, p)).collect()
            } else {
                Vec::new()
            };
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                rect,
                EncodeViews { gpu: self.gpu.clone(), src, jobs, then, error: self.gpu_error.clone() },
            ));
        }
        if self.fit_image && matches!(self.scene, Scene::Image(_)) && self.view_size.0 > 0 {
            // A photo opens resampled by the filter to fit its pane, at zoom
            // 1, rather than magnified with nearest sampling.
            self.fit_image = false;
            let (sw, sh) = self.source.as_ref().map_or((1.0, 1.0), |s| (s.size.0 as f64, s.size.1 as f64));
            // A margin beyond the zoom's own, so that the fitted view is
            // shown at zoom 1.
            let fit = ((f64::from(w) - 16.0) / sw).min((f64::from(rect.height()) - 16.0) / sh).clamp(0.1, 4.0);
            if (fit - self.scale).abs() > 1e-3 {
                self.scale = fit;
                return; // rebuilt at the new scale next frame
            }
        }
        let ppp = ui.ctx().pixels_per_point();
        let size = Vec2::new(self.view_size.0 as f32, self.view_size.1 as f32) * zoom;
        for (i, (v, setting, name)) in panes.iter().enumerate() {
            let f = setting.caption();
            let pane = egui::Rect::from_min_size(rect.min + Vec2::new(w * i as f32, 0.0), pane_size);
            let painter = ui.painter_at(pane);
            painter.rect_filled(pane, 0.0, Color32::from_gray(10));
            // Whole physical pixels: a half-pixel offset would make nearest
            // sampling drop or double a column (a stripe on a zone plate).
            let min = ((pane.center() + self.pan - size / 2.0) * ppp).round() / ppp;
            let img = egui::Rect::from_min_size(min, size);
            let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
            painter.image(if exact { v.id } else { v.linear_id }, img, uv, Color32::WHITE);
            if i == 0 && self.panel == crate::explorer::Panel::Display {
                let [x, y, mw, mh] = self.magnifier.window();
                let r = egui::Rect::from_min_size(
                    min + Vec2::new(x as f32, y as f32) * zoom,
                    Vec2::new(mw as f32, mh as f32) * zoom,
                );
                painter.rect_stroke(r, 0.0, egui::Stroke::new(1.5, Color32::YELLOW), egui::StrokeKind::Outside);
            }
            let how = if exact { "" } else { ", linear" };
            painter.text(
                pane.left_top() + Vec2::new(6.0, 6.0),
                egui::Align2::LEFT_TOP,
                format!("{name}: {f}  {}×{} at {}×{how}", self.view_size.0, self.view_size.1, short(zoom)),
                egui::FontId::proportional(14.0),
                Color32::YELLOW,
            );
        }
    }
}

/// A zoom factor with at most two decimals.
pub(super) fn short(z: f32) -> String {
    let s = format!("{z:.2}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::Zoom;

    #[test]
    fn a_fit_near_a_whole_factor_is_shown_pixel_exact_and_steps_are_whole() {
        assert_eq!(Zoom::Fit.shown(2.29), (2.29, false));
        assert_eq!(Zoom::Fit.shown(2.04), (2.0, true));
        assert_eq!(Zoom::Fit.shown(1.97), (1.97, false));
        assert_eq!(Zoom::Fit.shown(0.52), (0.5, true));
        assert_eq!(Zoom::Fit.shown(0.7), (0.7, false));
        // From a fit of 2.29: in to 3, out to 2; then whole steps, and
        // powers of two below one.
        assert_eq!(Zoom::step(2.29, true), Zoom::Step(3.0));
        assert_eq!(Zoom::step(2.29, false), Zoom::Step(2.0));
        assert_eq!(Zoom::step(1.0, false), Zoom::Step(0.5));
        assert_eq!(Zoom::step(0.5, true), Zoom::Step(1.0));
        assert_eq!(Zoom::step(0.7, false), Zoom::Step(0.5));
        assert_eq!(Zoom::step(32.0, true), Zoom::Step(32.0));
        assert_eq!(Zoom::step(0.125, false), Zoom::Step(0.125));
        assert_eq!(Zoom::Step(3.0).shown(2.29), (3.0, true));
    }
}
