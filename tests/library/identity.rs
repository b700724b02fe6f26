//! An axis whose output grid is its input grid is copied, whatever the
//! filter, as Pillow, libvips and ImageMagick do; `filter_identity` filters
//! it anyway.

use crate::common;

use common::asset;
use nyquist::{Backend, Filter, Plan, ResizeOptions, Resizer};

fn backends() -> [(Backend, Resizer); 2] {
    let gpu = Resizer::gpu().unwrap_or_else(|e| panic!("GPU tests need an adapter (lavapipe): {e}"));
    [(Backend::Gpu, gpu), (Backend::Cpu, Resizer::cpu())]
}

#[test]
fn a_same_size_resize_returns_the_input_unchanged_with_every_filter() {
    let img = image::open(asset("astronaut.png")).unwrap();
    let (w, h) = (img.width() as usize, img.height() as usize);
    for (backend, r) in backends() {
        for filter in
            [Filter::MITCHELL, Filter::CATMULL_ROM, Filter::from_name("lanczos3", &Default::default()).unwrap()]
        {
            let o = ResizeOptions::width(w).filter(filter).backend(backend);
            let out = r.resize(&img, &o).unwrap();
            assert_eq!(out.as_bytes(), img.as_bytes(), "{backend:?} {filter}");
            let o = ResizeOptions::size(w, h / 2).filter(filter).backend(backend);
            let plan = Plan::new(&o.spec((w, h)).unwrap().unwrap()).unwrap();
            assert!(!plan.run_h && plan.run_v, "{backend:?} {filter}: only the vertical axis is filtered");
        }
    }
}

#[test]
fn a_whole_pixel_crop_is_the_window_copied() {
    let img = image::open(asset("astronaut.png")).unwrap().to_rgba8();
    let want = image::imageops::crop_imm(&img, 37, 101, 64, 48).to_image();
    let img = image::DynamicImage::ImageRgba8(img);
    for (backend, r) in backends() {
        let o = ResizeOptions::cropped([37.0, 101.0, 64.0, 48.0]).backend(backend);
        let out = r.resize(&img, &o).unwrap();
        assert_eq!(out.to_rgba8().as_raw(), want.as_raw(), "{backend:?}");
        // A shift of whole pixels is a crop too.
        let o = ResizeOptions::cropped([36.0, 100.0, 64.0, 48.0]).shift(1.0, 1.0).backend(backend);
        assert_eq!(r.resize(&img, &o).unwrap().to_rgba8().as_raw(), want.as_raw(), "{backend:?} shifted");
    }
}

#[test]
fn filter_identity_filters_an_axis_on_the_input_grid() {
    let img = image::open(asset("astronaut.png")).unwrap();
    let w = img.width() as usize;
    for (backend, r) in backends() {
        let mut o = ResizeOptions::width(w).backend(backend);
        o.filter_identity = true;
        let out = r.resize(&img, &o).unwrap();
        assert_ne!(out.as_bytes(), img.as_bytes(), "{backend:?}: mitchell blurs at its own size");
        // A sub-pixel shift is not a copy.
        let o = ResizeOptions::width(w).shift(0.5, 0.0).backend(backend);
        assert_ne!(r.resize(&img, &o).unwrap().as_bytes(), img.as_bytes(), "{backend:?}");
    }
}
