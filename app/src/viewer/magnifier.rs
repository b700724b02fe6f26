//! The display magnifier: a window of the view magnified N× on the GPU by
//! three displays side by side (sample-and-hold, a Gaussian phosphor, the
//! chosen filter), and, on a zone plate, how far each display's light is
//! from the plate band-limited to the view's Nyquist: the post-aliasing.
use eframe::egui;

use std::sync::Arc;

use egui::{Color32, Pos2, Rect, Stroke, Vec2};

use super::gpu::{View, ViewGpu};
use super::setting::Setting;
use crate::explorer::{DisplayMode, MAGNIFY, SIGMA};
use nyquist::filter::Filter;
use nyquist::gpu::texture::TextureParams;
use nyquist::plan::ResizeSpec;
use nyquist::weights::EdgeMode;
use nyquist::zoneplate::exact::band_limited_plane;
use nyquist::zoneplate::ZonePlate;

/// Gap between the panes, in points.
const GAP: f32 = 6.0;
/// Tallest pane, in points.
const MAX_PANE_HEIGHT: f32 = 300.0;

/// The magnifier's settings, its window on the view, and its panes.
pub struct Magnifier {
    /// The display the readouts single out.
    pub mode: DisplayMode,
    /// The Gaussian display's σ, in view pixels.
    pub sigma: f64,
    /// View pixels become `factor × factor` screen pixels.
    pub factor: u32,
    /// Centre of the window, in view pixels; `None`: the caller's default.
    pub centre: Option<(f64, f64)>,
    panes: Vec<Arc<View>>,
    /// The window `[x, y, w, h]` in view pixels.
    window: [usize; 4],
    /// RMSE of each display (in [`DisplayMode::ALL`]'s order) against the
    /// band-limited plate, once measured.
    pub errors: Option<[f64; 3]>,
    /// Drag left over from whole-pixel pans, in view pixels.
    carry: Vec2,
}

impl Magnifier {
    /// A magnifier with no panes yet.
    pub fn new(mode: DisplayMode, sigma: f64, factor: u32) -> Magnifier {
        Magnifier {
            mode,
            sigma,
            factor,
            centre: None,
            panes: Vec::new(),
            window: [0; 4],
            errors: None,
            carry: Vec2::ZERO,
        }
    }

    /// The window `[x, y, w, h]` on the view, in view pixels.
    pub fn window(&self) -> [usize; 4] {
        self.window
    }

    /// Fits the window to panes `width` points wide in all, over a view of
    /// `view` pixels, and makes the panes' textures; true when the window
    /// or the panes changed.
    pub fn layout(
        &mut self,
        gpu: &ViewGpu,
        renderer: &mut egui_wgpu::Renderer,
        width: f32,
        view: (usize, usize),
        default_centre: (f64, f64),
    ) -> bool {
        let pane_w = ((width - 2.0 * GAP) / 3.0).max(32.0);
        let pane_h = (2.0 * pane_w).min(MAX_PANE_HEIGHT);
        let m = self.factor as f32;
        let cw = ((pane_w / m).floor() as usize).clamp(1, view.0.max(1));
        let ch = ((pane_h / m).floor() as usize).clamp(1, view.1.max(1));
        let (cx, cy) = self.centre.unwrap_or(default_centre);
        let place = |c: f64, len: usize, n: usize| {
            ((c - len as f64 / 2.0).round().max(0.0) as usize).min(n.saturating_sub(len))
        };
        let window = [place(cx, cw, view.0), place(cy, ch, view.1), cw, ch];
        let size = (cw * self.factor as usize, ch * self.factor as usize);
        let resized = self.panes.first().is_none_or(|p| {
            let s = p.texture.size();
            (s.width as usize, s.height as usize) != size
        });
        if resized {
            let old: Vec<View> = self.panes.drain(..).filter_map(|p| Arc::try_unwrap(p).ok()).collect();
            let mut old = old.into_iter();
            self.panes = (0..3).map(|_| Arc::new(gpu.view(renderer, size, old.next()))).collect();
        }
        if self.centre.is_some() {
            // A pan past the edge stops there.
            self.centre = Some((window[0] as f64 + cw as f64 / 2.0, window[1] as f64 + ch as f64 / 2.0));
        }
        let changed = resized || window != self.window;
        self.window = window;
        if changed {
            self.errors = None;
        }
        changed
    }

    /// A display's job: the hold and Gaussian displays' own kernels; the
    /// filter display runs as view A does (polar, anti-ringing and the
    /// sigmoid included).
    fn apply(&self, mode: DisplayMode, chosen: &Setting, spec: ResizeSpec) -> ResizeSpec {
        match mode {
            DisplayMode::Filter => chosen.apply(spec),
            _ => ResizeSpec { filter: mode.kernel(self.sigma, chosen.filter()).into(), ..spec },
        }
    }

    fn crop(&self) -> [f64; 4] {
        self.window.map(|v| v as f64)
    }

    /// The passes that fill the panes from the view on the texture route:
    /// (pane, parameters); the filter display is left to
    /// [`host_pane`](Self::host_pane) where view A runs on host images.
    pub fn passes(&self, chosen: &Setting) -> Vec<(Arc<View>, TextureParams)> {
        DisplayMode::ALL
            .iter()
            .zip(&self.panes)
            .filter(|(&mode, _)| !(mode == DisplayMode::Filter && chosen.on_host()))
            .map(|(&mode, pane)| {
                let mut p = TextureParams::new(mode.kernel(self.sigma, chosen.filter()));
                p.edge = EdgeMode::Clamp;
                p.crop = Some(self.crop());
                (pane.clone(), p)
            })
            .collect()
    }

    /// The filter display's pane and job where view A runs on host images:
    /// the part of A's view it reads (`[x, y, w, h]`) and the job over it.
    pub fn host_pane(&self, chosen: &Setting, view: (usize, usize)) -> Option<(Arc<View>, [usize; 4], ResizeSpec)> {
        if !chosen.on_host() {
            return None;
        }
        let i = DisplayMode::ALL.iter().position(|&m| m == DisplayMode::Filter)?;
        let (part, specs) = self.specs(chosen, view);
        Some((self.panes.get(i)?.clone(), part, specs[i].clone()))
    }

    /// The same upscales as [`Self::passes`], for the grey values behind
    /// the readouts: the part of a `view`-sized view they read (the window
    /// and the kernels' reach around it, `[x, y, w, h]`), and the upscales
    /// of that part.
    pub fn specs(&self, chosen: &Setting, view: (usize, usize)) -> ([usize; 4], Vec<ResizeSpec>) {
        let m = self.factor as usize;
        let [x0, y0, w, h] = self.window;
        let support =
            |d: DisplayMode| self.apply(d, chosen, ResizeSpec::new(Filter::Box, (1, 1), (1, 1))).filter.support();
        let reach = DisplayMode::ALL.iter().map(|&d| support(d)).fold(1.0, f64::max);
        let margin = reach.ceil() as usize + 1;
        let (px, py) = (x0.saturating_sub(margin), y0.saturating_sub(margin));
        let part = [px, py, (x0 + w + margin).min(view.0) - px, (y0 + h + margin).min(view.1) - py];
        let specs = DisplayMode::ALL
            .iter()
            .map(|&mode| {
                let mut s = self.apply(mode, chosen, ResizeSpec::new(Filter::Box, (part[2], part[3]), (w * m, h * m)));
                s.edge = EdgeMode::Clamp;
                s.crop = Some([(x0 - px) as f64, (y0 - py) as f64, w as f64, h as f64]);
                s
            })
            .collect();
        (part, specs)
    }

    /// Measures each display's grey output against `plate` (the plate in
    /// view pixels) band-limited to the view's Nyquist, ½ cycle per pixel.
    pub fn measure(&mut self, outputs: &[Vec<f32>], plate: &ZonePlate) {
        let m = f64::from(self.factor);
        let [x0, y0, w, h] = self.window;
        let at = |start: usize, n: usize| -> Vec<f64> {
            (0..n * self.factor as usize).map(|u| start as f64 + (u as f64 + 0.5) / m).collect()
        };
        let truth = band_limited_plane(plate, 0.5, &at(x0, w), &at(y0, h));
        let mut errors = [f64::NAN; 3];
        for (e, out) in errors.iter_mut().zip(outputs) {
            if out.len() == truth.data.len() {
                let sq: f64 = out.iter().zip(&truth.data).map(|(&a, &b)| (f64::from(a) - b).powi(2)).sum();
                *e = (sq / out.len() as f64).sqrt();
            }
        }
        self.errors = Some(errors);
    }

    /// The panes side by side, the selected display outlined, and the
    /// controls; true when a setting or the window moved.
    pub fn ui(&mut self, ui: &mut egui::Ui) -> bool {
        let mut changed = false;
        let Some(first) = self.panes.first() else { return false };
        let s = first.texture.size();
        let size = Vec2::new(s.width as f32, s.height as f32);
        let ppp = ui.ctx().pixels_per_point();
        ui.horizontal(|ui| {
            ui.spacing_mut().item_spacing.x = GAP;
            for (&mode, pane) in DisplayMode::ALL.iter().zip(self.panes.clone()) {
                ui.vertical(|ui| {
                    ui.small(mode.name());
                    // One texel per physical pixel: the magnification is exact.
                    let (rect, resp) = ui.allocate_exact_size(size / ppp, egui::Sense::click_and_drag());
                    let p = ui.painter_at(rect.expand(2.0));
                    p.image(pane.id, rect, Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0)), Color32::WHITE);
                    if mode == self.mode {
                        p.rect_stroke(
                            rect.expand(1.0),
                            0.0,
                            Stroke::new(2.0, Color32::YELLOW),
                            egui::StrokeKind::Middle,
                        );
                    }
                    if resp.clicked() {
                        self.mode = mode;
                        changed = true;
                    }
                    if resp.dragged() {
                        changed |= self.pan(-resp.drag_delta() * ppp / self.factor as f32);
                    }
                });
            }
        });
        ui.horizontal(|ui| {
            ui.label("display:");
            for mode in DisplayMode::ALL {
                changed |= ui.radio_value(&mut self.mode, mode, mode.name()).changed();
            }
        });
        changed |= ui.add(egui::Slider::new(&mut self.factor, MAGNIFY.0..=MAGNIFY.1).text("magnify ×")).changed();
        changed |= ui.add(egui::Slider::new(&mut self.sigma, SIGMA.0..=SIGMA.1).text("phosphor σ (view px)")).changed();
        let [x, y, w, h] = self.window;
        ui.small(format!("window {w}×{h} view pixels at ({x}, {y}); drag a pane to pan, click the view to place it"));
        changed
    }

    /// Moves the window by whole view pixels, keeping the remainder.
    fn pan(&mut self, delta: Vec2) -> bool {
        self.carry += delta;
        let step = self.carry.round();
        if step == Vec2::ZERO {
            return false;
        }
        self.carry -= step;
        let [x, y, w, h] = self.window;
        let (cx, cy) = self.centre.unwrap_or((x as f64 + w as f64 / 2.0, y as f64 + h as f64 / 2.0));
        self.centre = Some((cx + f64::from(step.x), cy + f64::from(step.y)));
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nyquist::image::Image;
    use nyquist::plan::Plan;
    use nyquist::zoneplate::exact::{exact_plane, Method};

    /// The magnified grey values of `window` on the exact plate's view
    /// pixels, through the CPU twin of the GPU passes.
    fn magnified(mag: &Magnifier, plate: &ZonePlate, mode: DisplayMode, shift: f64) -> Vec<f32> {
        let view = exact_plane(plate, &Filter::Box, Method::Best);
        let (part, specs) = mag.specs(&Setting::cubic(0.0, 0.5), (view.width, view.height));
        let [px, py, pw, ph] = part;
        let pixels = (py..py + ph).flat_map(|y| (px..px + pw).map(move |x| (x, y)));
        let img =
            Image { width: pw, height: ph, pixels: pixels.map(|(x, y)| [view.data[y * view.width + x]; 4]).collect() };
        let mut spec = specs[DisplayMode::ALL.iter().position(|&m| m == mode).unwrap()].clone();
        spec.shift = (shift, 0.0);
        let out = nyquist::cpu::resample::resample(&Plan::new(&spec).unwrap(), &img);
        out.pixels.iter().map(|p| p[0] as f32).collect()
    }

    #[test]
    fn the_readout_is_small_where_the_display_can_follow_the_plate_and_grows_when_misplaced() {
        let plate = ZonePlate::with(256, 256, std::f64::consts::PI / 512.0, None).unwrap();
        let mut mag = Magnifier::new(DisplayMode::Filter, 0.5, 8);
        // 0.1 cycles per pixel at 26 px from the centre.
        mag.window = [128 + 20, 120, 12, 16];
        let mut errors = Vec::new();
        for (mode, shift) in [(DisplayMode::Filter, 0.0), (DisplayMode::Hold, 0.0), (DisplayMode::Filter, 0.5)] {
            let out = magnified(&mag, &plate, mode, shift);
            mag.measure(&[out.clone(), out.clone(), out], &plate);
            errors.push(mag.errors.unwrap()[0]);
        }
        // Box pixels and a Catmull-Rom display: a few per cent of the
        // plate's amplitude at a fifth of Nyquist.
        assert!(errors[0] < 0.03, "{errors:?}");
        // Holding each pixel for its square is a staircase: several times worse.
        assert!(errors[1] > 3.0 * errors[0], "{errors:?}");
        // Half a pixel off, the truth no longer lines up.
        assert!(errors[2] > 3.0 * errors[0], "{errors:?}");
    }

    #[test]
    fn the_filter_display_runs_as_view_a_does_polar_included() {
        let mut mag = Magnifier::new(DisplayMode::Filter, 0.5, 8);
        mag.window = [40, 30, 12, 16];
        let i = DisplayMode::ALL.iter().position(|&m| m == DisplayMode::Filter).unwrap();
        for (setting, polar) in
            [(Setting::cubic(0.0, 0.5), false), (Setting::cubic(0.0, 0.5).running(true, 0.0, false), true)]
        {
            let (_, specs) = mag.specs(&setting, (256, 256));
            assert_eq!(specs[i].filter.is_polar(), polar);
            // The hold and Gaussian displays stay separable.
            assert!(specs.iter().enumerate().all(|(k, s)| k == i || !s.filter.is_polar()));
        }
        let ringing = Setting::cubic(0.0, 0.5).running(false, 0.6, false);
        assert!(mag.specs(&ringing, (256, 256)).1[i].antiring > 0.0);
    }
}
