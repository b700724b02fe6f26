//! The views the texture route cannot draw: polar sides, anti-ringing and
//! the sigmoid run on host images and are written into their views; on a
//! zone plate, every side's anisotropy readout follows.

use nyquist::plan::ResizeSpec;
use nyquist::zoneplate::Plane;

use super::setting::Setting;
use super::App;

impl App {
    /// The sides, in pane order.
    pub(super) fn settings(&self) -> Vec<Setting> {
        if self.split {
            vec![self.a, self.b]
        } else {
            vec![self.a]
        }
    }

    /// Each side's job at the view's size, as the texture route runs it.
    fn side_spec(&self, s: &Setting, src: (usize, usize)) -> ResizeSpec {
        s.apply(ResizeSpec { force_both_passes: true, ..ResizeSpec::new(s.filter(), src, self.view_size) })
    }

    /// The sides the texture route cannot run (polar, anti-ringing, the
    /// sigmoid) are resampled on host images into their views; on a zone
    /// plate, every side's RMSE of those and anisotropy readout follow.
    pub(super) fn host_views(&mut self) {
        self.anisotropy = [None, None];
        self.host_out = [None, None];
        let (Some(src), Some(img)) = (self.source.clone(), self.source_img.clone()) else { return };
        for (i, s) in self.settings().iter().enumerate() {
            let spec = self.side_spec(s, src.size);
            let grey: Option<Vec<f64>> = if s.on_host() {
                let Some(view) = self.views[i].clone() else { continue };
                match self.gpu.host_view(&img, &spec, &view) {
                    Ok(out) => {
                        let grey = out.pixels.iter().map(|p| f64::from(p[0])).collect();
                        self.host_out[i] = Some(std::sync::Arc::new(out));
                        Some(grey)
                    }
                    Err(e) => {
                        self.status = format!("{}: {e}", s.caption());
                        None
                    }
                }
            } else if self.exact_host.is_some() {
                self.gpu
                    .grey_chain(&src, &spec, &[])
                    .ok()
                    .and_then(|mut v| v.pop())
                    .map(|g| g.iter().map(|&v| f64::from(v)).collect())
            } else {
                None
            };
            let (Some(grey), Some((exact, iso)), Some(zp)) = (grey, &self.exact_host, self.view_plate) else {
                continue;
            };
            let got = Plane { width: self.view_size.0, height: self.view_size.1, data: grey };
            if s.on_host() {
                self.rmse[i] = Some(got.rmse(exact));
            }
            let bands = nyquist::zoneplate::anisotropy::by_angle(&got, iso, &zp, &[0.75, 1.0]);
            self.anisotropy[i] = bands.into_iter().next();
        }
    }
}

impl App {
    /// The magnifier's filter display where view A runs on host images
    /// (polar, anti-ringing, the sigmoid): A's own job over the part of
    /// its view the window reads, written into the pane, as the texture
    /// route fills the other two.
    pub(super) fn fill_host_pane(&mut self) {
        let Some(view) = self.host_out[0].clone() else { return };
        let Some((pane, [x, y, w, h], spec)) = self.magnifier.host_pane(&self.a, self.view_size) else { return };
        let pixels = (y..y + h).flat_map(|r| view.pixels[r * view.width + x..][..w].iter().copied()).collect();
        let part = nyquist::image::Image { width: w, height: h, pixels };
        if let Err(e) = self.gpu.host_view(&part, &spec, &pane) {
            self.status = format!("magnifier: {e}");
        }
    }
}
