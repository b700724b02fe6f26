//! `nyquist view`: the interactive filter explorer (eframe on wgpu).
//!
//! One device: the viewer takes eframe's wgpu device and queue, and its
//! compute work (the resampled views) is recorded into the frame's own
//! encoder through a paint callback, so that dragging B or C shows in the
//! same frame. Nothing is recompiled per change.
use eframe::egui;

pub mod bcplane;
mod browser;
mod canvas;
pub mod gpu;
mod host;
mod kernel2d;
mod magnifier;
pub mod plots;
mod script;
mod setting;
mod spectrum_panel;

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Instant;

use egui::{Color32, Vec2};

use crate::explorer::{DisplayMode, Panel};
use nyquist::plan::ResizeSpec;

use crate::analysis::{facts, KernelFacts};
use bcplane::HeatMap;
use canvas::Zoom;
use gpu::{Source, View, ViewGpu};
use magnifier::Magnifier;
use nyquist::cpu::zoneplate::{RenderSpec, Spp};
use nyquist::filter::{Filter, Window};
use nyquist::gpu::GpuZonePlate;
use nyquist::image_io::Light;
use nyquist::zoneplate::anisotropy::BandErrors;
use nyquist::zoneplate::exact::{exact_plane, Method};
use nyquist::zoneplate::pattern::Pattern;
use nyquist::zoneplate::{Plane, ZonePlate};
use script::Scripted;
use setting::Setting;
use spectrum_panel::SpectrumPanel;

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
    /// The right-hand panel.
    pub panel: Panel,
    /// The display the magnifier's readouts single out.
    pub display: DisplayMode,
    /// The magnifier's factor.
    pub magnify: u32,
    /// The Gaussian display's σ in view pixels.
    pub sigma: f64,
    /// Filter A runs radially (EWA).
    pub polar: bool,
    /// Filter A's anti-ringing strength.
    pub antiring: f64,
    /// Filter A's sigmoidal upscaling.
    pub sigmoid: bool,
}

/// The scene being resampled.
#[derive(Debug, Clone, PartialEq)]
enum Scene {
    ZonePlate { size: usize, k: f64, filter: usize, spp: u32, pattern: usize },
    Image(PathBuf),
}

/// The zone plate's pixel filters the viewer offers (`--zp-filter`).
pub const ZP_FILTERS: [(&str, Filter); 6] = [
    ("box", Filter::Box),
    ("gaussian", Filter::Gaussian { sigma: 0.5 }),
    ("mitchell", Filter::MITCHELL),
    ("lanczos3", Filter::WindowedSinc { window: Window::Lanczos, lobes: 3 }),
    ("mks2013", Filter::MagicKernelSharp(nyquist::filter::MagicKernel::Y2013)),
    // ewa-lanczos's kernel, read along one axis.
    ("jinc-jinc", Filter::Jinc { window: Some(Window::Jinc), lobes: 3 }),
];
const PATTERNS: [Pattern; 3] = [Pattern::Grid, Pattern::Jitter, Pattern::Sobol];

/// The largest side of the view the spectrum panel transforms (its
/// centre): a transform of a 4096² view would hold gigabytes.
const MAX_VIEW_SPECTRUM: usize = 1024;

/// The right panel's starting width, in points: room for the spectrum
/// pictures side by side and the magnifier's three panes.
const RIGHT_WIDTH: f32 = 440.0;

struct App {
    gpu: Arc<ViewGpu>,
    renderer: Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>,
    zoneplate: GpuZonePlate,
    scene: Scene,
    built: Option<(Scene, f64)>,
    source: Option<Arc<Source>>,
    /// The source's working values on the host, for the host route
    /// ([`Setting::on_host`]).
    source_img: Option<Arc<nyquist::image::Image<f32>>>,
    render_rmse: Option<f64>,
    exact_view: Option<gpu::Reference>,
    /// The exact plate at the view's size (box pixels, as `exact_view`)
    /// and under a Gaussian pixel filter (the anisotropy's isotropic
    /// reference), on the host.
    exact_host: Option<(Plane, Plane)>,
    /// Each side's anisotropy readout near Nyquist (zone plates).
    anisotropy: [Option<BandErrors>; 2],
    /// Each side's view where it ran on host images: the magnifier's
    /// filter display reads A's.
    host_out: [Option<Arc<nyquist::image::Image<f32>>>; 2],
    /// The kernel panel's 2-D pictures.
    kernel2d: kernel2d::Kernel2d,
    a: Setting,
    b: Setting,
    split: bool,
    scale: f64,
    zoom: Zoom,
    /// The factor the views were last drawn at, and whether it was
    /// pixel-exact.
    shown_zoom: (f32, bool),
    pan: Vec2,
    views: [Option<Arc<View>>; 2],
    view_size: (usize, usize),
    dirty: bool,
    rmse: [Option<f64>; 2],
    heat: Option<HeatMap>,
    want_heat: bool,
    facts: Vec<(Filter, KernelFacts, Vec<f64>)>,
    panel: Panel,
    spectrum: SpectrumPanel,
    magnifier: Magnifier,
    /// The magnifier's panes need recording (a setting or its window moved).
    mag_dirty: bool,
    /// The right panel's width last frame (the magnifier's layout).
    right_width: f32,
    /// The plate in view pixels (zone plates only), for the band-limited
    /// reference of the magnifier's readouts.
    view_plate: Option<ZonePlate>,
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
            source_img: None,
            render_rmse: None,
            exact_view: None,
            exact_host: None,
            anisotropy: [None, None],
            host_out: [None, None],
            kernel2d: kernel2d::Kernel2d::default(),
            a: Setting::cubic(o.bc.0, o.bc.1).running(o.polar, o.antiring, o.sigmoid),
            b: Setting::cubic(0.0, 0.5),
            split: o.split,
            scale: o.scale,
            zoom: Zoom::Fit,
            shown_zoom: (1.0, true),
            pan: Vec2::ZERO,
            views: [None, None],
            view_size: (0, 0),
            dirty: true,
            rmse: [None, None],
            heat: None,
            want_heat: o.heatmap,
            facts: Vec::new(),
            panel: o.panel,
            spectrum: SpectrumPanel::default(),
            magnifier: Magnifier::new(o.display, o.sigma, o.magnify),
            mag_dirty: true,
            right_width: RIGHT_WIDTH,
            view_plate: None,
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
                    let img = nyquist::image::Image {
                        width: *size,
                        height: *size,
                        pixels: plane.data.iter().map(|&v| [v as f32, v as f32, v as f32, 1.0]).collect(),
                    };
                    let (source, grey) = self.gpu.upload(&img);
                    self.spectrum.set_source(&grey, (*size, *size), Some((&zp, &f)));
                    self.source = Some(Arc::new(source));
                    self.source_img = Some(Arc::new(img));
                }
                Scene::Image(path) => {
                    let dynimg = match self.decoded.take() {
                        Some((p, img)) if p == *path => img,
                        _ => nyquist::image_io::load(path).map_err(|e| e.to_string())?,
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
                    let mut img = nyquist::image_io::to_working::<f32>(&dynimg, Light::Stored);
                    img.premultiply();
                    self.render_rmse = None;
                    let (source, grey) = self.gpu.upload(&img);
                    self.spectrum.set_source(&grey, (img.width, img.height), None);
                    self.source = Some(Arc::new(source));
                    self.source_img = Some(Arc::new(img));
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
                self.view_plate = Some(zp);
                let exact = exact_plane(&zp, &Filter::Box, Method::Best);
                let iso = exact_plane(&zp, &Filter::Gaussian { sigma: 0.5 }, Method::Best);
                let reference = self.gpu.reference(&exact);
                self.exact_host = Some((exact, iso));
                Some(reference)
            }
            Scene::Image(_) => {
                self.view_plate = None;
                self.exact_host = None;
                None
            }
        };
        if size != self.view_size || self.views[0].is_none() {
            let mut r = self.renderer.write();
            for slot in &mut self.views {
                let old = slot.take().and_then(|v| Arc::try_unwrap(v).ok());
                *slot = Some(Arc::new(self.gpu.view(&mut r, size, old)));
            }
            self.view_size = size;
            self.heat = None;
        }
        self.mag_dirty = true;
        self.magnifier.errors = None;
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
        ui.horizontal(|ui| {
            for (panel, name) in [(Panel::Kernel, "kernel"), (Panel::Spectrum, "spectrum"), (Panel::Display, "display")]
            {
                if ui.selectable_value(&mut self.panel, panel, name).changed() {
                    self.mag_dirty = true;
                }
            }
        });
        match self.panel {
            Panel::Kernel => {
                ui.heading("Kernel");
                plots::kernel(ui, &filters, Vec2::new(360.0, 200.0));
                let curves: Vec<Vec<f64>> = filters
                    .iter()
                    .filter_map(|f| self.facts.iter().find(|(g, ..)| g == f).map(|(.., c)| c.clone()))
                    .collect();
                plots::response(ui, &curves, Vec2::new(360.0, 200.0));
                let kernels: Vec<(&str, nyquist::kernel::Kernel)> =
                    ["A", "B"].into_iter().zip(self.settings().iter().map(|s| s.kernel())).collect();
                self.kernel2d.ui(ui, &kernels);
            }
            Panel::Spectrum => {
                ui.heading("Spectrum");
                self.spectrum.ui(ui, &filters, self.view_scale());
            }
            Panel::Display => {
                ui.heading("Display reconstruction");
                if self.magnifier.ui(ui) {
                    self.mag_dirty = true;
                    self.magnifier.errors = None;
                }
            }
        }
        ui.separator();
        ui.heading("Readouts");
        match self.gpu.last_update_ms() {
            Some(ms) if self.gpu.has_timestamps() => ui.label(format!("GPU time per update: {ms:.2} ms (timestamps)")),
            _ => ui.label("GPU time per update: no timestamp queries on this adapter"),
        };
        self.aliasing_readouts(ui);
        let captions: Vec<String> = self.settings().iter().map(|s| s.caption()).collect();
        for (i, f) in filters.iter().enumerate() {
            let name = if i == 0 { "A" } else { "B" };
            ui.colored_label(
                if i == 0 { Color32::from_rgb(255, 90, 200) } else { Color32::from_rgb(80, 200, 255) },
                format!("{name}: {}", captions[i]),
            );
            if let Some(e) = self.rmse[i] {
                ui.label(format!("  view RMSE vs the exact plate (box pixels): {e:.3e}"));
            }
            if let Some(b) = &self.anisotropy[i] {
                ui.label(format!("  anisotropy, RMSE by angle near Nyquist: {b}"));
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
        let (z, exact) = self.shown_zoom;
        ui.label(format!(
            "view {}×{}, shown at {}× ({}); scroll: integer zoom, double-click: fit, drag: pan",
            self.view_size.0,
            self.view_size.1,
            canvas::short(z),
            if exact { "pixel-exact" } else { "fitted, linear" }
        ));
        if !self.status.is_empty() {
            ui.separator();
            ui.label(&self.status);
        }
    }

    /// The view's size over the source's: the resampling's rate.
    fn view_scale(&self) -> f64 {
        self.source.as_ref().map_or(self.scale, |s| self.view_size.0 as f64 / s.size.0 as f64)
    }

    /// The error split in two: sampling (pre-aliasing) and reconstruction
    /// (post-aliasing), with what the spectrum says the filter lets in.
    fn aliasing_readouts(&self, ui: &mut egui::Ui) {
        if let Some(e) = self.render_rmse {
            ui.label(format!("sampling (pre-aliasing): rendered pixels vs their exact values, RMSE {e:.3e}"));
        }
        if let (Panel::Spectrum, Some(l)) = (self.panel, self.spectrum.leaks) {
            if let Some(a) = l.above_view {
                ui.label(format!("A passes {:.2} % (energy) from above the view's Nyquist: it aliases", 100.0 * a));
            }
            ui.label(format!("A passes {:.2} % from the copies past ½ cycle/px (imaging)", 100.0 * l.images));
            ui.small(format!(
                "spectra: {:.0} ms per source, {:.1} ms per update (rustfft)",
                self.spectrum.ms.0, self.spectrum.ms.1
            ));
        }
        if let (Panel::Display, Some(errors)) = (self.panel, self.magnifier.errors) {
            ui.label(format!(
                "reconstruction (post-aliasing) at {}×: RMSE against the plate band-limited to the view's Nyquist",
                self.magnifier.factor
            ));
            for (mode, e) in DisplayMode::ALL.iter().zip(errors) {
                let text = format!("  {}: {e:.3e}", mode.name());
                if *mode == self.magnifier.mode {
                    ui.colored_label(Color32::YELLOW, text);
                } else {
                    ui.label(text);
                }
            }
        }
    }

    /// The resampling that renders the window `[x, y, w, h]` of view A
    /// alone: the same pixels as the whole view's, without its cost.
    fn view_part(&self, src: &Source, [x, y, w, h]: [usize; 4]) -> ResizeSpec {
        let (sx, sy) = (src.size.0 as f64 / self.view_size.0 as f64, src.size.1 as f64 / self.view_size.1 as f64);
        let mut spec = self.a.apply(ResizeSpec::new(self.a.filter(), src.size, (w, h)));
        spec.crop = Some([x as f64 * sx, y as f64 * sy, w as f64 * sx, h as f64 * sy]);
        spec
    }

    /// The grey chain of view A's part `first`, then `then`: on the device,
    /// or on the host route where A runs there ([`Setting::on_host`]).
    fn chain(
        &self,
        src: &Source,
        first: &ResizeSpec,
        then: &[ResizeSpec],
    ) -> Result<Vec<Vec<f32>>, nyquist::gpu::GpuError> {
        match (&self.source_img, self.a.on_host()) {
            (Some(img), true) => self.gpu.grey_chain_host(img, first, then),
            _ => self.gpu.grey_chain(src, first, then),
        }
    }

    /// The work of the right panel that reads the view back: the view's
    /// spectrum (of its central part, up to [`MAX_VIEW_SPECTRUM`] a side),
    /// and the magnifier's readouts (zone plates only).
    fn analyse(&mut self, ctx: &egui::Context) {
        let Some(src) = self.source.clone() else { return };
        match self.panel {
            Panel::Spectrum if self.spectrum.wants_view() => {
                let (filters, scale) = (self.filters(), self.view_scale());
                let (vw, vh) = self.view_size;
                let (w, h) = (vw.min(MAX_VIEW_SPECTRUM), vh.min(MAX_VIEW_SPECTRUM));
                let part = self.view_part(&src, [(vw - w) / 2, (vh - h) / 2, w, h]);
                match self.chain(&src, &part, &[]) {
                    Ok(out) => self.spectrum.update(ctx, &filters, scale, Some((&out[0], (w, h)))),
                    Err(e) => self.status = format!("spectrum: {e}"),
                }
            }
            Panel::Spectrum => {
                let (filters, scale) = (self.filters(), self.view_scale());
                self.spectrum.update(ctx, &filters, scale, None);
            }
            Panel::Display => {
                let mut renderer = self.renderer.write();
                // On a zone plate, where the rings run at 0.3 cycles per view
                // pixel: fine enough to tell the displays apart, below Nyquist.
                let (w, h) = (self.view_size.0 as f64, self.view_size.1 as f64);
                let centre = self.view_plate.map_or((w / 2.0, h / 2.0), |p| {
                    let (cx, cy) = p.centre();
                    (cx + 0.3 * std::f64::consts::PI / p.k, cy)
                });
                if self.magnifier.layout(&self.gpu, &mut renderer, self.right_width - 20.0, self.view_size, centre) {
                    self.mag_dirty = true;
                }
                drop(renderer);
                if let (Some(plate), None) = (self.view_plate, self.magnifier.errors) {
                    let (part, specs) = self.magnifier.specs(&self.a, self.view_size);
                    match self.chain(&src, &self.view_part(&src, part), &specs) {
                        Ok(out) => self.magnifier.measure(&out[1..], &plate),
                        Err(e) => self.status = format!("magnifier: {e}"),
                    }
                }
            }
            Panel::Kernel => {}
        }
    }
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
            self.host_views();
        }
        if self.dirty {
            self.magnifier.errors = None;
            self.mag_dirty = true;
            self.spectrum.view_changed();
        }
        self.analyse(&ctx);
        let right = egui::Panel::right("readouts").default_size(RIGHT_WIDTH).show(ui, |ui| {
            let always = egui::scroll_area::ScrollBarVisibility::AlwaysVisible;
            egui::ScrollArea::vertical()
                .id_salt("readouts")
                .scroll_bar_visibility(always)
                .show(ui, |ui| self.right_panel(ui));
        });
        self.right_width = right.response.rect.width();
        egui::CentralPanel::default_margins().show(ui, |ui| self.image_area(ui));
        self.dirty = false;
        self.mag_dirty = false;
        self.browser_window(&ctx);
    }
}
