//! A filter's controls in the explorer: the family, its parameters, and
//! for cubics the B/C plane.
use eframe::egui;

use super::bcplane::{self, HeatMap};
use nyquist::filter::{Filter, Window};

/// One side's filter choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Setting {
    pub(super) family: usize,
    pub(super) b: f64,
    pub(super) c: f64,
    lobes: u32,
    window: usize,
    beta: f64,
    sigma: f64,
}

const FAMILIES: [&str; 6] = ["cubic (B, C)", "windowed sinc", "sinc (truncated)", "box", "triangle", "gaussian"];
const WINDOWS: [&str; 6] = ["lanczos", "hann", "hamming", "blackman", "kaiser", "welch"];

impl Setting {
    pub(super) fn cubic(b: f64, c: f64) -> Setting {
        Setting { family: 0, b, c, lobes: 3, window: 0, beta: 6.0, sigma: 0.5 }
    }

    pub(super) fn filter(&self) -> Filter {
        let window = match self.window {
            0 => Window::Lanczos,
            1 => Window::Hann,
            2 => Window::Hamming,
            3 => Window::Blackman,
            4 => Window::Kaiser { beta: self.beta },
            _ => Window::Welch,
        };
        match self.family {
            0 => Filter::Cubic { b: self.b, c: self.c },
            1 => Filter::WindowedSinc { window, lobes: self.lobes },
            2 => Filter::Sinc { lobes: self.lobes },
            3 => Filter::Box,
            4 => Filter::Triangle,
            _ => Filter::Gaussian { sigma: self.sigma },
        }
    }

    /// The controls; returns true when anything changed.
    pub(super) fn ui(&mut self, ui: &mut egui::Ui, id: &str, heat: Option<&HeatMap>) -> bool {
        let before = *self;
        egui::ComboBox::from_id_salt(format!("{id}-family")).selected_text(FAMILIES[self.family]).show_ui(ui, |ui| {
            for (i, f) in FAMILIES.iter().enumerate() {
                ui.selectable_value(&mut self.family, i, *f);
            }
        });
        let mut dragged = false;
        match self.family {
            0 => {
                ui.add(egui::Slider::new(&mut self.b, bcplane::RANGE_B.0..=bcplane::RANGE_B.1).text("B"));
                ui.add(egui::Slider::new(&mut self.c, bcplane::RANGE_C.0..=bcplane::RANGE_C.1).text("C"));
                dragged = bcplane::picker(ui, &mut self.b, &mut self.c, heat, 300.0);
                if let Some(h) = heat {
                    bcplane::legend(ui, h, ui.available_width().min(300.0));
                }
            }
            1 | 2 => {
                ui.add(egui::Slider::new(&mut self.lobes, 1..=8).text("lobes"));
                if self.family == 1 {
                    egui::ComboBox::from_id_salt(format!("{id}-window")).selected_text(WINDOWS[self.window]).show_ui(
                        ui,
                        |ui| {
                            for (i, w) in WINDOWS.iter().enumerate() {
                                ui.selectable_value(&mut self.window, i, *w);
                            }
                        },
                    );
                    if self.window == 4 {
                        ui.add(egui::Slider::new(&mut self.beta, 0.0..=20.0).text("β"));
                    }
                }
            }
            5 => {
                ui.add(egui::Slider::new(&mut self.sigma, 0.2..=2.0).text("σ"));
            }
            _ => {}
        }
        dragged || *self != before
    }
}
