//! `nyquist view`: the interactive filter explorer (eframe on wgpu).
//!
//! One device: the viewer takes eframe's wgpu device and queue, and its
//! compute work (the resampled views) is recorded into the frame's own
//! encoder through a paint callback, so that dragging B or C shows in the
//! same frame. Nothing is recompiled per change.
use eframe::egui;

pub mod bcplane;
pub mod gpu;
pub mod plots;
mod setting;

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use egui::{Color32, Vec2};

use crate::analysis::{facts, KernelFacts};
use crate::cpu::zoneplate::{RenderSpec, Spp};
use crate::filter::{Filter, Window};
use crate::gpu::GpuZonePlate;
use crate::image_io::Light;
use crate::zoneplate::exact::{exact_plane, Method};
use crate::zoneplate::pattern::Pattern;
use crate::zoneplate::ZonePlate;
use bcplane::HeatMap;
use gpu::{Source, View, ViewGpu};
use setting::Setting;

/// Errors of the viewer (start-up and screenshots).
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// eframe could not open a window or a device.
    #[error("cannot open the viewer window: {0} (it needs a display: set DISPLAY, or run under xvfb-run)")]
    Window(String),
    /// eframe came up without the wgpu renderer.
    #[error("the viewer needs eframe's wgpu renderer, and it did not start")]
    NoWgpu,
    /// The screenshot could not be saved.
    #[error("cannot save the screenshot {path}: {message}")]
    Screenshot {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// A bad option value.
    #[error("{0}")]
    Usage(String),
    /// The image given on the command line could not be shown.
    #[error("{0}")]
    Image(String),
}

/// A dependency's error text without the source locations some of them
/// carry (`/root/.cargo/registry/src/.../x11.rs:123`): a user cannot act on
/// them.
fn without_source_paths(text: &str) -> String {
    let kept: Vec<&str> = text
        .split_whitespace()
        .filter(|w| !(w.contains(".cargo/") || w.contains("/registry/src/") || w.contains(".rs:")))
        .collect();
    kept.join(" ").trim_end_matches([',', ':', ' ', '(']).replace("( ", "(").replace(" )", ")")
}

/// What the command line asks for.
#[derive(Debug, Clone)]
pub struct Options {
    /// An image to open instead of the zone plate.
    pub input: Option<PathBuf>,
    /// That image, decoded already (so that a bad file fails before a
    /// window opens).
    pub decoded: Option<image::DynamicImage>,
    /// Save the window after `frames` frames and exit.
    pub screenshot: Option<PathBuf>,
    /// Frames before the screenshot.
    pub frames: u32,
    /// Starting B and C of filter A (a cubic).
    pub bc: (f64, f64),
    /// Zone plate side.
    pub size: usize,
    /// Zone plate k (None: π/size).
    pub k: Option<f64>,
    /// Zone plate pixel filter.
    pub zp_filter: Filter,
    /// Zone plate samples per pixel.
    pub spp: u32,
    /// Zone plate pattern.
    pub pattern: Pattern,
    /// View scale (output / input).
    pub scale: f64,
    /// Resample an image to fit the window (instead of `scale`).
    pub fit_image: bool,
    /// Start with the split view.
    pub split: bool,
    /// Compute the heat map at start.
    pub heatmap: bool,
    /// Move B every frame (as a drag would) and print frame times.
    pub sweep: bool,
}

/// The scene being resampled.
#[derive(Debug, Clone, PartialEq)]
enum Scene {
    ZonePlate { size: usize, k: f64, filter: usize, spp: u32, pattern: usize },
    Image(PathBuf),
}

const ZP_FILTERS: [(&str, Filter); 4] = [
    ("box", Filter::Box),
    ("gaussian", Filter::Gaussian { sigma: 0.5 }),
    ("mitchell", Filter::MITCHELL),
    ("lanczos3", Filter::WindowedSinc { window: Window::Lanczos, lobes: 3 }),
];
const PATTERNS: [Pattern; 3] = [Pattern::Grid, Pattern::Jitter, Pattern::Sobol];

/// Records the views into the frame's encoder.
struct EncodeViews {
    gpu: Arc<ViewGpu>,
    src: Arc<Source>,
    jobs: Vec<(Arc<View>, Filter)>,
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
        if let Err(e) = self.gpu.encode_views(encoder, &self.src, &views) {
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

/// Screenshot and sweep bookkeeping.
struct Scripted {
    path: Option<PathBuf>,
    frames: u32,
    frame: u32,
    sweep: bool,
    requested: bool,
    done: Arc<Mutex<Option<Result<(), ViewerError>>>>,
    frame_ms: Vec<f64>,
    gpu_ms: Vec<f64>,
    last: Option<Instant>,
}

struct App {
    gpu: Arc<ViewGpu>,
    renderer: Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    zoneplate: GpuZonePlate,
    scene: Scene,
    built: Option<(Scene, f64)>,
    source: Option<Arc<Source>>,
    render_rmse: Option<f64>,
    exact_view: Option<gpu::Reference>,
    a: Setting,
    b: Setting,
    split: bool,
    scale: f64,
    zoom: f32,
    pan: Vec2,
    views: [Option<Arc<View>>; 2],
    view_size: (usize, usize),
    dirty: bool,
    rmse: [Option<f64>; 2],
    heat: Option<HeatMap>,
    want_heat: bool,
    facts: Vec<(Filter, KernelFacts, Vec<f64>)>,
    fitted: bool,
    /// An image is still to be resampled to fit its pane.
    fit_image: bool,
    path_text: String,
    /// The command line's image, decoded before the window opened.
    decoded: Option<(PathBuf, image::DynamicImage)>,
    browser: Option<PathBuf>,
    status: String,
    gpu_error: Arc<Mutex<Option<String>>>,
    script: Scripted,
}

/// Opens the viewer; returns when its window closes.
pub fn run(opts: Options) -> Result<(), ViewerError> {
    let mut native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default().with_inner_size([1500.0, 940.0]).with_title("nyquist view"),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    if let egui_wgpu::WgpuSetup::CreateNew(setup) = &mut native.wgpu_options.wgpu_setup {
        // Timestamps for the update readout; the adapter's own limits for
        // large images.
        setup.device_descriptor = Arc::new(|adapter| wgpu::DeviceDescriptor {
            label: Some("nyquist view"),
            required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
            required_limits: adapter.limits(),
            ..Default::default()
        });
    }
    let done: Arc<Mutex<Option<Result<(), ViewerError>>>> = Arc::new(Mutex::new(None));
    let done2 = done.clone();
    let init_error: Arc<Mutex<Option<ViewerError>>> = Arc::new(Mutex::new(None));
    let init2 = init_error.clone();
    let result = eframe::run_native(
        "nyquist view",
        native,
        Box::new(move |cc| {
            let Some(rs) = cc.wgpu_render_state.as_ref() else {
                *init2.lock().unwrap_or_else(|p| p.into_inner()) = Some(ViewerError::NoWgpu);
                return Err("no wgpu render state".into());
            };
            // Solid scroll bars: egui's floating ones stay hidden until
            // hovered, so a panel that runs off the window looks cut.
            cc.egui_ctx.all_styles_mut(|s| s.spacing.scroll = egui::style::ScrollStyle::solid());
            Ok(Box::new(App::new(rs, opts, done2)))
        }),
    );
    if let Some(e) = init_error.lock().unwrap_or_else(|p| p.into_inner()).take() {
        return Err(e);
    }
    result.map_err(|e| ViewerError::Window(without_source_paths(&e.to_string())))?;
    let outcome = done.lock().unwrap_or_else(|p| p.into_inner()).take();
    outcome.unwrap_or(Ok(()))
}

impl App {
    fn new(rs: &egui_wgpu::RenderState, o: Options, done: Arc<Mutex<Option<Result<(), ViewerError>>>>) -> App {
        let gpu = Arc::new(ViewGpu::new(&rs.device, &rs.queue));
        let zoneplate = GpuZonePlate::new(&gpu.ctx);
        let zp_filter = ZP_FILTERS.iter().position(|(_, f)| *f == o.zp_filter).unwrap_or(1);
        let pattern = PATTERNS.iter().position(|p| *p == o.pattern).unwrap_or(2);
        let scene = match &o.input {
            Some(p) => Scene::Image(p.clone()),
            None => Scene::ZonePlate {
                size: o.size,
                k: o.k.unwrap_or(std::f64::consts::PI / o.size as f64),
                filter: zp_filter,
                spp: o.spp,
                pattern,
            },
        };
        App {
            gpu,
            renderer: rs.renderer.clone(),
            zoneplate,
            path_text: o.input.as_ref().map(|p| p.display().to_string()).unwrap_or_default(),
            decoded: o.input.clone().zip(o.decoded),
            scene,
            built: None,
            source: None,
            render_rmse: None,
            exact_view: None,
            a: Setting::cubic(o.bc.0, o.bc.1),
            b: Setting::cubic(0.0, 0.5),
            split: o.split,
            scale: o.scale,
            zoom: 1.0,
            pan: Vec2::ZERO,
            views: [None, None],
            view_size: (0, 0),
            dirty: true,
            rmse: [None, None],
            heat: None,
            want_heat: o.heatmap,
            facts: Vec::new(),
            fitted: false,
            fit_image: o.fit_image,
            browser: None,
            status: String::new(),
            gpu_error: Arc::new(Mutex::new(None)),
            script: Scripted {
                path: o.screenshot,
                frames: o.frames.max(1),
                frame: 0,
                sweep: o.sweep,
                requested: false,
                done,
                frame_ms: Vec::new(),
                gpu_ms: Vec::new(),
                last: None,
            },
        }
    }

    /// Renders or loads the source when the scene or scale changed, and
    /// the exact reference at the view's resolution.
    fn rebuild(&mut self) -> Result<(), String> {
        if self.built.as_ref() == Some(&(self.scene.clone(), self.scale)) && self.source.is_some() {
            return Ok(());
        }
        let scene_changed = self.built.as_ref().is_none_or(|(s, _)| *s != self.scene) || self.source.is_none();
        if scene_changed {
            self.heat = None;
            match &self.scene {
                Scene::ZonePlate { size, k, filter, spp, pattern } => {
                    let zp = ZonePlate::with(*size, *size, *k, None).map_err(|e| e.to_string())?;
                    let pat = PATTERNS[*pattern];
                    let n = pat.check_spp(u64::from(*spp)).map_err(|e| e.to_string())?;
                    let f = ZP_FILTERS[*filter].1;
                    let spec = RenderSpec { plate: zp, filter: f, pattern: pat, seed: 1, spp: Spp::Uniform(n) };
                    let (plane, _) = self.zoneplate.render(&spec).map_err(|e| e.to_string())?;
                    self.render_rmse = Some(plane.rmse(&exact_plane(&zp, &f, Method::Best)));
                    let img = crate::image::Image {
                        width: *size,
                        height: *size,
                        pixels: plane.data.iter().map(|&v| [v as f32, v as f32, v as f32, 1.0]).collect(),
                    };
                    self.source = Some(Arc::new(self.gpu.upload(&img, true)));
                }
                Scene::Image(path) => {
                    let dynimg = match self.decoded.take() {
                        Some((p, img)) if p == *path => img,
                        _ => crate::image_io::load(path).map_err(|e| e.to_string())?,
                    };
                    let max = self.gpu.ctx.device.limits().max_texture_dimension_2d;
                    if dynimg.width() > max || dynimg.height() > max {
                        return Err(format!(
                            "{}: {}x{} is larger than this device's textures ({max} a side)",
                            path.display(),
                            dynimg.width(),
                            dynimg.height()
                        ));
                    }
                    let mut img = crate::image_io::to_working::<f32>(&dynimg, Light::Srgb);
                    img.premultiply();
                    self.render_rmse = None;
                    self.source = Some(Arc::new(self.gpu.upload(&img, false)));
                }
            }
        }
        let src = self.source.as_ref().expect("built above");
        let (w, h) = src.size;
        // One factor for both sides, so that the aspect survives the
        // device's texture limit.
        let max = f64::from(self.gpu.ctx.device.limits().max_texture_dimension_2d.min(8192));
        let s = self.scale.min(max / w.max(h) as f64);
        let size = (((w as f64 * s).round() as usize).max(1), ((h as f64 * s).round() as usize).max(1));
        self.exact_view = match &self.scene {
            Scene::ZonePlate { k, .. } => {
                let s = size.0 as f64 / w as f64;
                let zp = ZonePlate::with(size.0, size.1, k / (s * s), None).map_err(|e| e.to_string())?;
                Some(self.gpu.reference(&exact_plane(&zp, &Filter::Box, Method::Best)))
            }
            Scene::Image(_) => None,
        };
        if size != self.view_size || self.views[0].is_none() {
            let mut r = self.renderer.write();
            for slot in &mut self.views {
                let old = slot.take().and_then(|v| Arc::try_unwrap(v).ok());
                *slot = Some(Arc::new(self.gpu.view(&mut r, size, old)));
            }
            self.view_size = size;
            self.heat = None;
            self.fitted = false;
        }
        self.built = Some((self.scene.clone(), self.scale));
        self.dirty = true;
        Ok(())
    }

    fn filters(&self) -> Vec<Filter> {
        if self.split {
            vec![self.a.filter(), self.b.filter()]
        } else {
            vec![self.a.filter()]
        }
    }

    fn compute_heat(&mut self) {
        let (Some(src), Some(exact)) = (&self.source, &self.exact_view) else {
            self.status = "the heat map needs a zone plate (it measures RMSE against the exact plate)".into();
            return;
        };
        let n = 17;
        let filters: Vec<Filter> = (0..n * n)
            .map(|k| {
                let (b, c) = HeatMap::bc(n, k % n, k / n);
                Filter::Cubic { b, c }
            })
            .collect();
        let t = Instant::now();
        match self.gpu.rmse_many(src, exact, &filters) {
            Ok(rmse) => {
                self.status = format!(
                    "heat map: {} cubics resampled and measured on the GPU in {:.0} ms",
                    n * n,
                    t.elapsed().as_secs_f64() * 1e3
                );
                self.heat = Some(HeatMap { n, rmse });
            }
            Err(e) => self.status = format!("heat map failed: {e}"),
        }
    }

    fn left_panel(&mut self, ui: &mut egui::Ui) {
        let always = egui::scroll_area::ScrollBarVisibility::AlwaysVisible;
        egui::ScrollArea::vertical().scroll_bar_visibility(always).show(ui, |ui| {
            ui.heading("Scene");
            let mut zp = matches!(self.scene, Scene::ZonePlate { .. });
            ui.horizontal(|ui| {
                if ui.radio_value(&mut zp, true, "zone plate").changed() {
                    self.scene =
                        Scene::ZonePlate { size: 512, k: std::f64::consts::PI / 512.0, filter: 1, spp: 16, pattern: 2 };
                }
                if ui.radio(!zp, "image").clicked() && zp {
                    self.browser = Some(std::env::current_dir().unwrap_or_default());
                }
            });
            if let Scene::ZonePlate { size, k, filter, spp, pattern } = &mut self.scene {
                let mut s = *size as u32;
                if ui.add(egui::Slider::new(&mut s, 64..=2048).text("size").logarithmic(true)).changed() {
                    *size = s as usize;
                }
                ui.add(egui::Slider::new(k, 1e-4..=0.2).logarithmic(true).text("k (rad/px²)"));
                egui::ComboBox::from_label("pixel filter").selected_text(ZP_FILTERS[*filter].0).show_ui(ui, |ui| {
                    for (i, (n, _)) in ZP_FILTERS.iter().enumerate() {
                        ui.selectable_value(filter, i, *n);
                    }
                });
                egui::ComboBox::from_label("pattern").selected_text(PATTERNS[*pattern].name()).show_ui(ui, |ui| {
                    for (i, p) in PATTERNS.iter().enumerate() {
                        ui.selectable_value(pattern, i, p.name());
                    }
                });
                egui::ComboBox::from_label("spp").selected_text(spp.to_string()).show_ui(ui, |ui| {
                    for n in [1, 4, 16, 64, 256] {
                        ui.selectable_value(spp, n, n.to_string());
                    }
                });
            }
            ui.horizontal(|ui| {
                ui.text_edit_singleline(&mut self.path_text);
                if ui.button("Open").clicked() && !self.path_text.is_empty() {
                    self.scene = Scene::Image(PathBuf::from(&self.path_text));
                }
                if ui.button("Browse…").clicked() {
                    self.browser = Some(std::env::current_dir().unwrap_or_default());
                }
            });
            ui.label("(or drop an image file on the window)");
            ui.add(egui::Slider::new(&mut self.scale, 0.1..=4.0).logarithmic(true).text("scale"));
            ui.separator();
            ui.heading("Filter A");
            let heat = self.heat.clone();
            self.dirty |= self.a.ui(ui, "a", heat.as_ref());
            self.dirty |= ui.checkbox(&mut self.split, "compare with filter B (split view)").changed();
            if self.split {
                ui.heading("Filter B");
                self.dirty |= self.b.ui(ui, "b", heat.as_ref());
            }
            ui.horizontal(|ui| {
                if ui.button("Heat map of RMSE over B, C").clicked() {
                    self.want_heat = true;
                }
                if self.heat.is_some() && ui.button("clear").clicked() {
                    self.heat = None;
                }
            });
            if let Some((b, c, e)) = self.heat.as_ref().and_then(HeatMap::best) {
                ui.label(format!("best of the grid: B = {b:.3}, C = {c:.3}, RMSE {e:.3e}"));
            }
        });
    }

    fn right_panel(&mut self, ui: &mut egui::Ui) {
        let filters = self.filters();
        ui.heading("Kernel");
        plots::kernel(ui, &filters, Vec2::new(360.0, 200.0));
        let curves: Vec<Vec<f64>> =
            filters.iter().filter_map(|f| self.facts.iter().find(|(g, ..)| g == f).map(|(.., c)| c.clone())).collect();
        plots::response(ui, &curves, Vec2::new(360.0, 200.0));
        ui.separator();
        ui.heading("Readouts");
        match self.gpu.last_update_ms() {
            Some(ms) if self.gpu.has_timestamps() => ui.label(format!("GPU time per update: {ms:.2} ms (timestamps)")),
            _ => ui.label("GPU time per update: no timestamp queries on this adapter"),
        };
        if let Some(e) = self.render_rmse {
            ui.label(format!("zone plate render vs exact: RMSE {e:.3e}"));
        }
        for (i, f) in filters.iter().enumerate() {
            let name = if i == 0 { "A" } else { "B" };
            ui.colored_label(
                if i == 0 { Color32::from_rgb(255, 90, 200) } else { Color32::from_rgb(80, 200, 255) },
                format!("{name}: {f}"),
            );
            if let Some(e) = self.rmse[i] {
                ui.label(format!("  view RMSE vs the exact plate (box pixels): {e:.3e}"));
            }
            if let Some((_, k, _)) = self.facts.iter().find(|(g, ..)| g == f) {
                ui.label(format!(
                    "  {}; negative lobes {:.3}; step overshoot {:.2} %; partition-of-unity error {:.1e}",
                    if k.interpolating { "interpolating" } else { "not interpolating" },
                    k.negative_lobe_area.max(0.0),
                    100.0 * k.step_overshoot,
                    k.partition_error
                ));
            }
        }
        ui.label(format!(
            "view {}x{}, zoom {}x (scroll to zoom, drag to pan)",
            self.view_size.0, self.view_size.1, self.zoom
        ));
        if !self.status.is_empty() {
            ui.separator();
            ui.label(&self.status);
        }
    }

    fn image_area(&mut self, ui: &mut egui::Ui) {
        let avail = ui.available_size();
        let (rect, resp) = ui.allocate_exact_size(avail, egui::Sense::drag());
        if resp.dragged() {
            self.pan += resp.drag_delta();
            self.pan = self.pan.round();
        }
        if resp.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll > 1.0 {
                self.zoom = (self.zoom * 2.0).min(32.0);
            } else if scroll < -1.0 {
                self.zoom = (self.zoom / 2.0).max(0.125);
            }
        }
        let (Some(src), Some(a)) = (self.source.clone(), self.views[0].clone()) else { return };
        let panes: Vec<(Arc<View>, Filter, &str)> = if self.split {
            vec![(a, self.a.filter(), "A"), (self.views[1].clone().expect("made with A"), self.b.filter(), "B")]
        } else {
            vec![(a, self.a.filter(), "A")]
        };
        if self.dirty {
            let jobs = panes.iter().map(|(v, f, _)| (v.clone(), *f)).collect();
            ui.painter().add(egui_wgpu::Callback::new_paint_callback(
                rect,
                EncodeViews { gpu: self.gpu.clone(), src, jobs, error: self.gpu_error.clone() },
            ));
        }
        let w = rect.width() / panes.len() as f32;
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
        if !self.fitted && self.view_size.0 > 0 {
            // Start at the largest power-of-two zoom (or reduction) that fits.
            let fit = ((w - 8.0) / self.view_size.0 as f32).min((rect.height() - 8.0) / self.view_size.1 as f32);
            self.zoom = 2f32.powf(fit.log2().floor()).clamp(0.125, 32.0);
            self.fitted = true;
        }
        for (i, (v, f, name)) in panes.iter().enumerate() {
            let pane =
                egui::Rect::from_min_size(rect.min + Vec2::new(w * i as f32, 0.0), Vec2::new(w - 4.0, rect.height()));
            let painter = ui.painter_at(pane);
            painter.rect_filled(pane, 0.0, Color32::from_gray(10));
            let size = Vec2::new(self.view_size.0 as f32, self.view_size.1 as f32) * self.zoom;
            // Whole physical pixels: a half-pixel offset would make nearest
            // sampling drop or double a column (a stripe on a zone plate).
            let ppp = ui.ctx().pixels_per_point();
            let min = ((pane.center() + self.pan - size / 2.0) * ppp).round() / ppp;
            let img = egui::Rect::from_min_size(min, size);
            painter.image(
                v.id,
                img,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                Color32::WHITE,
            );
            painter.text(
                pane.left_top() + Vec2::new(6.0, 6.0),
                egui::Align2::LEFT_TOP,
                format!("{name}: {f}"),
                egui::FontId::proportional(14.0),
                Color32::YELLOW,
            );
        }
    }

    fn browser_window(&mut self, ctx: &egui::Context) {
        let Some(dir) = self.browser.clone() else { return };
        let mut open = true;
        let mut next = None;
        egui::Window::new("Open an image").open(&mut open).show(ctx, |ui| {
            ui.label(dir.display().to_string());
            egui::ScrollArea::vertical().max_height(400.0).show(ui, |ui| {
                if let Some(parent) = dir.parent() {
                    if ui.button("..").clicked() {
                        next = Some(parent.to_path_buf());
                    }
                }
                let mut entries: Vec<PathBuf> =
                    std::fs::read_dir(&dir).map(|r| r.flatten().map(|e| e.path()).collect()).unwrap_or_default();
                entries.sort();
                for p in entries {
                    let name = p.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
                    let image = crate::image_io::is_image_name(&p);
                    if p.is_dir() && ui.button(format!("{name}/")).clicked() {
                        next = Some(p.clone());
                    } else if image && ui.button(&name).clicked() {
                        self.path_text = p.display().to_string();
                        self.scene = Scene::Image(p.clone());
                        self.browser = None;
                    }
                }
            });
        });
        if let Some(n) = next {
            self.browser = Some(n);
        } else if !open {
            self.browser = None;
        }
    }

    fn scripted(&mut self, ctx: &egui::Context) {
        if self.script.path.is_none() && !self.script.sweep {
            return;
        }
        let now = Instant::now();
        if let Some(last) = self.script.last {
            self.script.frame_ms.push(now.duration_since(last).as_secs_f64() * 1e3);
            if let Some(ms) = self.gpu.last_update_ms() {
                self.script.gpu_ms.push(ms);
            }
        }
        self.script.last = Some(now);
        self.script.frame += 1;
        if self.script.sweep {
            // As a drag would: a new B every frame.
            self.a.b = 0.1 + 0.8 * f64::from(self.script.frame % 40) / 40.0;
            self.dirty = true;
        }
        ctx.request_repaint();
        if self.script.frame >= self.script.frames && !self.script.requested {
            self.script.requested = true;
            let done = self.script.done.clone();
            let mut report = frame_report(&self.script.frame_ms, &self.script.gpu_ms, self.view_size);
            report.push_str(&format!(", zoom {}x", self.zoom));
            if let Some((b, c, e)) = self.heat.as_ref().and_then(HeatMap::best) {
                report.push_str(&format!("; heat map best B = {b:.3}, C = {c:.3}, RMSE {e:.3e}"));
            }
            match self.script.path.clone() {
                Some(path) => {
                    let ctx2 = ctx.clone();
                    ctx.request_screenshot(move |img| {
                        let r = save_screenshot(&path, &img);
                        if r.is_ok() {
                            eprintln!("{report}");
                        }
                        let r = r.map_err(|message| ViewerError::Screenshot { path: path.clone(), message });
                        *done.lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
                        ctx2.send_viewport_cmd(egui::ViewportCommand::Close);
                    });
                }
                None => {
                    eprintln!("{report}");
                    ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                }
            }
        }
    }
}

fn frame_report(frames: &[f64], gpu: &[f64], size: (usize, usize)) -> String {
    format!(
        "view {}x{}: {} frames, median frame time {:.1} ms, median GPU update {:.2} ms",
        size.0,
        size.1,
        frames.len(),
        crate::timing::median(frames),
        crate::timing::median(gpu)
    )
}

fn save_screenshot(path: &std::path::Path, img: &egui::ColorImage) -> Result<(), String> {
    let [w, h] = img.size;
    let raw: Vec<u8> = img.pixels.iter().flat_map(|c| c.to_array()).collect();
    let buf = image::RgbaImage::from_raw(w as u32, h as u32, raw).ok_or("screenshot size")?;
    buf.save(path).map_err(|e| format!("{}: {e}", path.display()))
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        // The last frame's submission holds the timestamps: map them now.
        self.gpu.collect_timing();
        if let Some(e) = self.gpu_error.lock().unwrap_or_else(|p| p.into_inner()).take() {
            self.status = format!("GPU: {e}");
        }
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw.dropped_files.iter().map(|f| f.path().to_path_buf()).filter(|p| !p.as_os_str().is_empty()).collect()
        });
        if let Some(p) = dropped.into_iter().next() {
            self.path_text = p.display().to_string();
            self.scene = Scene::Image(p);
        }
        self.scripted(&ctx);
        if let Err(e) = self.rebuild() {
            if self.built.is_none() && matches!(self.scene, Scene::Image(_)) {
                // The image the command line named: fail as `resize` would.
                *self.script.done.lock().unwrap_or_else(|p| p.into_inner()) = Some(Err(ViewerError::Image(e)));
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
                return;
            }
            self.status = e;
            if let Scene::Image(_) = self.scene {
                self.scene =
                    Scene::ZonePlate { size: 512, k: std::f64::consts::PI / 512.0, filter: 1, spp: 16, pattern: 2 };
                self.built = None;
                self.source = None;
            }
        }
        if self.want_heat {
            self.want_heat = false;
            self.compute_heat();
        }
        egui::Panel::left("controls").default_size(340.0).show(ui, |ui| self.left_panel(ui));
        if self.dirty {
            let filters = self.filters();
            for f in &filters {
                if !self.facts.iter().any(|(g, ..)| g == f) {
                    self.facts.insert(0, (*f, facts(f), plots::response_curve(f)));
                    self.facts.truncate(8);
                }
            }
            self.rmse = [None, None];
            if let (Some(src), Some(exact)) = (&self.source, &self.exact_view) {
                if let Ok(r) = self.gpu.rmse_many(src, exact, &filters) {
                    for (i, e) in r.into_iter().enumerate() {
                        self.rmse[i] = Some(e);
                    }
                }
            }
        }
        egui::Panel::right("readouts").default_size(380.0).show(ui, |ui| {
            let always = egui::scroll_area::ScrollBarVisibility::AlwaysVisible;
            egui::ScrollArea::vertical()
                .id_salt("readouts")
                .scroll_bar_visibility(always)
                .show(ui, |ui| self.right_panel(ui));
        });
        egui::CentralPanel::default_margins().show(ui, |ui| self.image_area(ui));
        self.dirty = false;
        self.browser_window(&ctx);
    }
}
