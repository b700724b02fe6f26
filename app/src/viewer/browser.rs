//! The viewer's file browser (the "Browse…" button and the image radio).
use eframe::egui;

use std::path::PathBuf;

use super::{App, Scene};

impl App {
    pub(super) fn browser_window(&mut self, ctx: &egui::Context) {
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
                    let image = nyquist::image_io::is_image_name(&p);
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
}
