//! The shrink-on-load scene: a camera-sized JPEG resized to several widths,
//! decoded whole or at 1/2, 1/4 or 1/8 scale in its IDCT, each timed from
//! the file's bytes to the output and measured against the f64 reference
//! of the whole decode. It shows the trade `--exact-decode` turns off.

use image::DynamicImage;

use super::*;
use nyquist::image_io::{self, Encoding, Layout, Light, OutFormat};
use nyquist::resize::{resize_stored, Engine};

/// The photos a shrink scene may start from, bundled with the binary.
const PHOTOS: &[(&str, &[u8])] = &[("chelsea.png", include_bytes!("../../../assets/chelsea.png"))];

/// The scene's JPEG: `photo` upscaled to `size` with a fixed grain (a
/// camera's noise, which the IDCT's scaling averages), at quality 90.
fn camera_jpeg(photo: &str, (w, h): (u32, u32)) -> Result<Vec<u8>, String> {
    let bytes = PHOTOS
        .iter()
        .find(|(n, _)| *n == photo)
        .map(|(_, b)| *b)
        .ok_or_else(|| format!("photo '{photo}' is not bundled; one of: {}", photo_names()))?;
    let img = image::load_from_memory(bytes).map_err(|e| e.to_string())?;
    let mut big = img.resize_exact(w, h, image::imageops::FilterType::CatmullRom).to_rgb8();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    for p in big.pixels_mut() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let grain = (state % 13) as i16 - 6;
        for c in p.0.iter_mut() {
            *c = (i16::from(*c) + grain).clamp(0, 255) as u8;
        }
    }
    let mut out = std::io::Cursor::new(Vec::new());
    let encoding = Encoding { quality: 90, ..Encoding::default() };
    image_io::encode(&DynamicImage::ImageRgb8(big), OutFormat::Jpeg, encoding, None, &mut out)?;
    Ok(out.into_inner())
}

/// The bundled photos' names, for messages.
pub(super) fn photo_names() -> String {
    PHOTOS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
}

/// Whether `photo` is bundled.
pub(super) fn has_photo(photo: &str) -> bool {
    PHOTOS.iter().any(|(n, _)| *n == photo)
}

/// Whether the rule shrinks the scene's JPEG on load for `width`.
pub(super) fn shrinks(d: &scene::ShrinkScene, width: usize) -> bool {
    let [w, h] = d.size;
    let height = height_for(d, width);
    scene::filter(&d.filter).is_ok_and(|f| ResizeSpec::new(f, (w, h), (width, height)).shrink_allowed() > 1)
}

/// A stored 8-bit output as a plane of values in [0, 1], its channels
/// side by side, for [`Plane`]'s metrics.
fn values(img: &DynamicImage) -> Plane {
    let rgb = img.to_rgb8();
    let data = rgb.as_raw().iter().map(|&v| f64::from(v) / 255.0).collect();
    Plane { width: 3 * rgb.width() as usize, height: rgb.height() as usize, data }
}

/// The output height for `width`, keeping the scene's aspect.
fn height_for(d: &scene::ShrinkScene, width: usize) -> usize {
    let [w, h] = d.size;
    ((h as f64 * width as f64 / w as f64).round() as usize).max(1)
}

pub(super) fn shrink_scene(
    s: &Scene,
    d: &scene::ShrinkScene,
    gpu: Option<&Gpu>,
    dir: &Path,
    progress: &Progress,
) -> Result<SceneResult, ReportError> {
    let scene_err = |m: String| ReportError::Scene { scene: d.name.clone(), message: m };
    let filter = scene::filter(&d.filter).map_err(scene_err)?;
    let (w, h) = (d.size[0], d.size[1]);
    progress.step(&format!("{}: making the JPEG", d.name));
    let jpeg = camera_jpeg(&d.photo, (w as u32, h as u32)).map_err(scene_err)?;
    let name = Path::new("scene.jpg");
    let decode =
        |denom: u32| image_io::load_bytes(jpeg.clone(), name, &|_| denom).map_err(|e| scene_err(e.to_string()));
    let full = decode(1)?;
    let layout = Layout::of(&full.image);
    let mut notes = vec![format!(
        "{w}x{h} JPEG ({} KB, quality 90) from {} upscaled with grain; times run from its bytes to the output, decode included",
        jpeg.len() / 1024,
        d.photo
    )];
    let mut rows = Vec::new();
    for &width in &d.widths {
        let height = height_for(d, width);
        let spec = ResizeSpec::new(filter, (w, h), (width, height));
        let plan = Plan::new(&spec).map_err(|e| scene_err(e.to_string()))?;
        let t = Instant::now();
        let reference = resize_stored(&full.image, &plan, Light::Linear, layout, Engine::Cpu)?;
        notes.push(format!(
            "{width} wide: f64 reference of the whole decode in {:.0} ms",
            t.elapsed().as_secs_f64() * 1e3
        ));
        let reference = values(&reference);
        let denom = spec.shrink_allowed();
        let decodes: Vec<(u32, &str)> =
            if denom > 1 { vec![(1, "exact decode"), (denom, "shrink-on-load")] } else { vec![(1, "exact decode")] };
        for &engine in &d.engines {
            let run_engine = match engine {
                EngineName::Gpu => Engine::Gpu(&need_gpu(gpu).resampler),
                EngineName::Cpu => Engine::Cpu,
            };
            for &(denom, how) in &decodes {
                progress.step(&format!("{}: {} {width} wide, {how}", d.name, engine.name()));
                // The output and the scale the decoder used (without
                // libjpeg-turbo, always the whole).
                let job = || -> Result<(DynamicImage, u32), ReportError> {
                    let loaded = decode(denom)?;
                    let decoded = (loaded.image.width() as usize, loaded.image.height() as usize);
                    let plan = Plan::new(&spec.shrunk(loaded.shrink, decoded)).map_err(|e| scene_err(e.to_string()))?;
                    Ok((resize_stored(&loaded.image, &plan, Light::Linear, layout, run_engine)?, loaded.shrink))
                };
                let t = Instant::now();
                let first = job()?;
                let setup_ms = t.elapsed().as_secs_f64() * 1e3;
                let runs = if engine == EngineName::Cpu { d.runs.min(CPU_MAX_RUNS) } else { d.runs };
                let ((out, denom), run_ms) = wall_median(runs, job)?;
                drop(first);
                if engine == EngineName::Gpu {
                    let path = dir.join(format!("{}.png", slug(&format!("gpu {width} {how}"))));
                    out.save(&path).map_err(|e| ReportError::Write { path, message: e.to_string() })?;
                }
                let got = values(&out);
                let (rmse, max_abs) = (got.rmse(&reference), got.max_abs_diff(&reference));
                rows.push(Row {
                    scene: d.name.clone(),
                    kind: s.kind(),
                    method: format!("{} {how}", engine.name()),
                    engine,
                    filter: filter.to_string(),
                    pattern: String::new(),
                    panel: format!("{width} wide"),
                    series: how.to_string(),
                    setting: format!("{w}x{h} -> {width} wide, decoded at 1/{denom}"),
                    spp: None,
                    work: (w as u64 * h as u64) / u64::from(denom * denom),
                    rmse,
                    psnr_db: psnr(rmse),
                    max_abs,
                    setup_ms,
                    run_ms,
                    timing: WALL_CPU,
                });
            }
        }
    }
    let left_out = vec![format!(
        "shrink-on-load decodes {} of the pixels at 1/2, {} at 1/4, {} at 1/8",
        "a quarter", "a sixteenth", "a sixty-fourth"
    )];
    Ok(SceneResult { scene: s.clone(), rows, left_out, notes, convergence: Vec::new() })
}
