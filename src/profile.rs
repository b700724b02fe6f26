//! What a file's colour profile does to its pixels (docs/theory.md,
//! "Colour profiles"). The transforms are moxcms's: its tone curves take
//! stored values to the profile's linear light and back, and its matrices
//! take one set of primaries to another. Nothing here is a colour engine of
//! its own; this module only decides which of moxcms's pieces a job needs.

use std::sync::Arc;

use image::DynamicImage;
use moxcms::{ColorProfile, DataColorSpace, Layout as CmsLayout, RenderingIntent, ToneReprCurve, TransformOptions};

use crate::color::{linear_to_srgb, quantise, srgb_to_linear};
use crate::pixel::{from_stored_bytes, Depth, Layout};

/// What an output's colours are (`--profile`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum ProfileMode {
    /// The source's own space: filtered in its linear light, written with
    /// its profile (what libvips and Pillow do). The default.
    #[default]
    Keep,
    /// Converted to sRGB (relative colorimetric) and written untagged, for
    /// the web.
    Srgb,
}

impl ProfileMode {
    /// Every mode, in the order the help lists them.
    pub const ALL: [ProfileMode; 2] = [ProfileMode::Keep, ProfileMode::Srgb];

    /// The name the CLI and Python use.
    pub fn name(self) -> &'static str {
        match self {
            ProfileMode::Keep => "keep",
            ProfileMode::Srgb => "srgb",
        }
    }

    /// The mode of a name.
    pub fn from_name(name: &str) -> Option<ProfileMode> {
        ProfileMode::ALL.into_iter().find(|m| m.name() == name.to_ascii_lowercase())
    }
}

/// What a file says about its colours, as stored.
#[derive(Debug, Clone, PartialEq)]
pub enum Tag {
    /// An embedded ICC profile, its bytes as found.
    Icc(Vec<u8>),
    /// PNG's cICP chunk: colour primaries, transfer, matrix, full range.
    Cicp([u8; 4]),
    /// PNG's gAMA chunk (the file gamma, such as 1/2.2) with its cHRM
    /// chromaticities where present (white, red, green, blue, each x and y).
    Gamma(f64, Option<[f64; 8]>),
    /// PNG's sRGB chunk: the values are sRGB, whatever else is stored.
    Srgb,
}

/// A source's colours, as read from its file: the profile to carry into
/// the output, and the transforms where its space is not sRGB.
#[derive(Debug, Clone, Default)]
pub struct Colour {
    /// ICC bytes for an output that keeps the source's space: the file's
    /// own, or one built from PNG's cICP or gAMA. `None`: untagged.
    pub icc: Option<Arc<[u8]>>,
    /// The space, where it is not sRGB.
    space: Option<Arc<Space>>,
}

/// A colour space that is not sRGB, parsed by moxcms.
#[derive(Debug)]
struct Space {
    profile: ColorProfile,
    /// Its name, for messages.
    name: String,
    /// Grey (a grey tone curve) rather than RGB.
    grey: bool,
    /// Tone curves and primaries (what linear light in the space needs):
    /// false for a table-based profile, which only converts to sRGB.
    shaper: bool,
}

impl Colour {
    /// sRGB, untagged.
    pub fn srgb() -> Colour {
        Colour::default()
    }

    /// The colours a file's tag describes for an image of `layout`: `Err`
    /// with the reason where the profile is broken, unsupported or does not
    /// match the pixels (the caller warns and takes sRGB). f32 values are
    /// linear by nyquist's convention, so only their primaries are read.
    pub fn from_tag(tag: &Tag, layout: Layout) -> Result<Colour, String> {
        let channels = layout.channels;
        let (profile, icc) = match tag {
            Tag::Srgb => return Ok(Colour::srgb()),
            Tag::Icc(bytes) => {
                let p =
                    ColorProfile::new_from_slice(bytes).map_err(|e| format!("its ICC profile is unreadable ({e})"))?;
                (p, Arc::from(&bytes[..]))
            }
            Tag::Cicp(c) => {
                let cicp = moxcms::CicpProfile {
                    color_primaries: moxcms::CicpColorPrimaries::try_from(c[0])
                        .map_err(|_| format!("its cICP primaries {} are unknown", c[0]))?,
                    transfer_characteristics: moxcms::TransferCharacteristics::try_from(c[1])
                        .map_err(|_| format!("its cICP transfer {} is unknown", c[1]))?,
                    matrix_coefficients: moxcms::MatrixCoefficients::Identity,
                    full_range: c[3] != 0,
                };
                if c[0] == 1 && c[1] == 13 {
                    return Ok(Colour::srgb());
                }
                let p = ColorProfile::new_from_cicp(cicp);
                if !p.is_matrix_shaper() {
                    return Err(format!("its cICP code points {}/{} have no tone curve nyquist applies", c[0], c[1]));
                }
                let icc = p.encode().map_err(|e| format!("its cICP space cannot be written as ICC ({e})"))?;
                (p, Arc::from(icc))
            }
            Tag::Gamma(g, chrm) => {
                // sRGB's white and primaries (PNG's own cHRM for sRGB).
                let srgb = [0.3127, 0.329, 0.64, 0.33, 0.3, 0.6, 0.15, 0.06];
                let primaries = chrm.filter(|c| c.iter().zip(srgb).any(|(a, b)| (a - b).abs() > 0.002));
                if !(0.01..=10.0).contains(g) {
                    return Err(format!("its gAMA {g} is out of range"));
                }
                // 1/2.2 is how ImageMagick and libpng tag sRGB without the
                // sRGB chunk; libpng reads it as sRGB too.
                if (g - 0.45455).abs() < 0.0005 && primaries.is_none() {
                    return Ok(Colour::srgb());
                }
                let mut p =
                    if channels.is_grey() { ColorProfile::new_gray_with_gamma(1.0) } else { ColorProfile::new_srgb() };
                set_curves(&mut p, channels.is_grey(), moxcms::curve_from_gamma((1.0 / g) as f32));
                if let (Some(c), false) = (primaries, channels.is_grey()) {
                    // moxcms builds the colorants from the chromaticities
                    // (Bradford-adapted to D50, as ICC asks).
                    if c.iter().any(|v| !(0.0..=1.0).contains(v)) || [c[1], c[3], c[5], c[7]].contains(&0.0) {
                        return Err("its cHRM chromaticities are out of range".into());
                    }
                    let xy = |i: usize| moxcms::Chromaticity::new(c[i] as f32, c[i + 1] as f32);
                    let white = moxcms::XyY { x: c[0], y: c[1], yb: 1.0 };
                    p.update_rgb_colorimetry(white, moxcms::ColorPrimaries { red: xy(2), green: xy(4), blue: xy(6) });
                    let finite = |v: moxcms::Xyzd| v.x.is_finite() && v.y.is_finite() && v.z.is_finite();
                    if ![p.red_colorant, p.green_colorant, p.blue_colorant].into_iter().all(finite) {
                        return Err("its cHRM chromaticities give no colour space".into());
                    }
                }
                let name = format!("gamma {:.3}", 1.0 / g);
                p.description = Some(moxcms::ProfileText::PlainString(name));
                let icc = p.encode().map_err(|e| format!("its gAMA cannot be written as ICC ({e})"))?;
                (p, Arc::from(icc))
            }
        };
        let grey = match (profile.color_space, channels.is_grey()) {
            (DataColorSpace::Rgb, false) => false,
            (DataColorSpace::Gray, true) => true,
            (space, _) => {
                let pixels = if channels.is_grey() { "grey" } else { "colour" };
                return Err(format!("its ICC profile is for {space:?} data, not {pixels} pixels"));
            }
        };
        let shaper = if grey { profile.gray_trc.is_some() } else { profile.is_matrix_shaper() };
        let name = profile_name(&profile);
        let space = Space { profile, name, grey, shaper };
        if space.shaper && space.is_srgb(layout.depth != Depth::F32) {
            return Ok(Colour { icc: Some(icc), space: None });
        }
        if !space.shaper && grey {
            return Err("its grey ICC profile has no tone curve".into());
        }
        Ok(Colour { icc: Some(icc), space: Some(Arc::new(space)) })
    }

    /// Whether the values are sRGB (untagged, or a profile that is sRGB's).
    pub fn is_srgb(&self) -> bool {
        self.space.is_none()
    }

    /// The space's name for messages (`sRGB` where it is sRGB).
    pub fn name(&self) -> &str {
        self.space.as_ref().map_or("sRGB", |s| &s.name)
    }

    /// Whether a job can filter in the space's own linear light and write
    /// the result back in it: tone curves and primaries, not tables.
    pub fn keeps_linear(&self) -> bool {
        self.space.as_ref().is_none_or(|s| s.shaper)
    }

    /// An integer image's values in the space's own linear light, as
    /// linear f32 (RGB or RGBA; grey is replicated, as the working image
    /// does): the input of a job that keeps the space.
    pub fn linearise(&self, img: &DynamicImage) -> Result<DynamicImage, String> {
        let space = self.space.as_ref().ok_or("sRGB needs no linearising")?;
        let curves = space.curves(Direction::ToLinear)?;
        Ok(map_to_f32(img, |c, v| curves[c.min(curves.len() - 1)](v)))
    }

    /// A linear f32 image in the space (what [`linearise`](Self::linearise)
    /// gave, filtered) encoded by the space's tone curves into `layout`.
    pub fn encode(&self, img: &DynamicImage, layout: Layout) -> Result<DynamicImage, String> {
        let space = self.space.as_ref().ok_or("sRGB is encoded by the resampler")?;
        let curves = space.curves(Direction::FromLinear)?;
        Ok(from_f32(img, layout, |c, v| curves[c.min(curves.len() - 1)](v)))
    }

    /// The profile of the space's linear light (its primaries, a gamma 1.0
    /// curve), for an f32 output that keeps the space.
    pub fn linear_icc(&self) -> Option<Vec<u8>> {
        let space = self.space.as_ref()?;
        let mut p = space.profile.clone();
        set_curves(&mut p, space.grey, moxcms::curve_from_gamma(1.0));
        p.encode().ok()
    }

    /// An image's values converted to sRGB: linear f32 where `linear`,
    /// else sRGB-encoded 16-bit (for a job that filters stored values). An
    /// f32 input is linear in the space's primaries, and stays f32.
    pub fn to_srgb(&self, img: &DynamicImage, linear: bool) -> Result<DynamicImage, String> {
        let Some(space) = self.space.as_ref() else { return Ok(img.clone()) };
        let depth = Layout::of(img).depth;
        let lin = if depth == Depth::F32 {
            let m = space.matrix_to_srgb()?;
            map_pixels_f32(img, m)
        } else if space.shaper {
            let m = if space.grey { None } else { Some(space.matrix_to_srgb()?) };
            let curves = space.curves(Direction::ToLinear)?;
            let lin = map_to_f32(img, |c, v| curves[c.min(curves.len() - 1)](v));
            match m {
                Some(m) => map_pixels_f32(&lin, m),
                None => lin,
            }
        } else {
            space.table_to_linear_srgb(img)?
        };
        if linear || depth == Depth::F32 {
            return Ok(lin);
        }
        let channels = Layout::of(img).channels;
        let out = Layout { channels, depth: Depth::U16 };
        Ok(from_f32(&lin, out, |_, v| linear_to_srgb(v)))
    }
}

/// CMYK samples (ink amounts, 0 none, `size` pixels of four bytes)
/// converted through their CMYK ICC profile to 8-bit sRGB, relative
/// colorimetric, by moxcms; with the profile's name. `Err` names why
/// where the profile is not CMYK's or gives no transform.
pub fn cmyk_to_srgb(icc: &[u8], cmyk: &[u8], size: (usize, usize)) -> Result<(DynamicImage, String), String> {
    let p = ColorProfile::new_from_slice(icc).map_err(|e| format!("its ICC profile is unreadable ({e})"))?;
    if p.color_space != DataColorSpace::Cmyk {
        return Err(format!("its pixels are CMYK but its ICC profile is for {:?} data", p.color_space));
    }
    let options =
        TransformOptions { rendering_intent: RenderingIntent::RelativeColorimetric, ..TransformOptions::default() };
    // moxcms takes four-channel CMYK in its RGBA layout.
    let t = p
        .create_transform_8bit(CmsLayout::Rgba, &ColorProfile::new_srgb(), CmsLayout::Rgb, options)
        .map_err(|e| format!("its CMYK profile gives no transform to sRGB ({e})"))?;
    let mut rgb = vec![0u8; size.0 * size.1 * 3];
    t.transform(cmyk, &mut rgb).map_err(|e| format!("its CMYK transform failed ({e})"))?;
    let img = image::RgbImage::from_raw(size.0 as u32, size.1 as u32, rgb).ok_or("the CMYK image's size is wrong")?;
    Ok((DynamicImage::ImageRgb8(img), profile_name(&p)))
}

/// Which way a tone curve goes.
#[derive(Clone, Copy)]
enum Direction {
    ToLinear,
    FromLinear,
}

/// A channel's transfer: a value in, a value out.
type Curve = Box<dyn Fn(f64) -> f64 + Send + Sync>;

impl Space {
    /// Whether the space is sRGB's, to within what an 8-bit value shows:
    /// the primaries within 0.002 and (`with_curves`) the curves within
    /// 0.001 in linear light (a profile such as `sRGB IEC61966-2.1` runs
    /// the fast path).
    fn is_srgb(&self, with_curves: bool) -> bool {
        let Ok(curves) = self.curves(Direction::ToLinear) else { return false };
        let curves_match = !with_curves
            || curves
                .iter()
                .all(|f| (0..=64).all(|i| (f(f64::from(i) / 64.0) - srgb_to_linear(f64::from(i) / 64.0)).abs() < 1e-3));
        if self.grey {
            return curves_match;
        }
        let srgb = ColorProfile::new_srgb();
        let near = |a: moxcms::Xyzd, b: moxcms::Xyzd| {
            (a.x - b.x).abs() < 2e-3 && (a.y - b.y).abs() < 2e-3 && (a.z - b.z).abs() < 2e-3
        };
        curves_match
            && near(self.profile.red_colorant, srgb.red_colorant)
            && near(self.profile.green_colorant, srgb.green_colorant)
            && near(self.profile.blue_colorant, srgb.blue_colorant)
    }

    /// The tone curves, one per channel (grey: one), as moxcms evaluates
    /// them.
    fn curves(&self, dir: Direction) -> Result<Vec<Curve>, String> {
        let trcs: Vec<&ToneReprCurve> = if self.grey {
            vec![self.profile.gray_trc.as_ref().ok_or("its grey profile has no tone curve")?]
        } else {
            [&self.profile.red_trc, &self.profile.green_trc, &self.profile.blue_trc]
                .into_iter()
                .map(|t| t.as_ref().ok_or("its profile lacks a tone curve"))
                .collect::<Result<_, _>>()?
        };
        trcs.into_iter()
            .map(|t| {
                // A one-entry curve is a pure gamma (ICC's curveType), which
                // is evaluated here in f64: moxcms's fast power is far off
                // at 0. Values below 0 (a filter's undershoot) mirror.
                if let ToneReprCurve::Lut(l) = t {
                    if l.len() <= 1 {
                        let g = l.first().map_or(1.0, |&g| f64::from(g) / 256.0);
                        let g = match dir {
                            Direction::ToLinear => g,
                            Direction::FromLinear => 1.0 / g,
                        };
                        return Ok(Box::new(move |v: f64| v.signum() * v.abs().powf(g)) as Curve);
                    }
                }
                let eval = match dir {
                    Direction::ToLinear => t.make_linear_evaluator(),
                    Direction::FromLinear => t.make_gamma_evaluator(),
                }
                .map_err(|e| format!("its tone curve cannot be evaluated ({e})"))?;
                Ok(Box::new(move |v: f64| f64::from(eval.evaluate_value(v as f32))) as Curve)
            })
            .collect()
    }

    /// Linear RGB in the space's primaries to linear sRGB: moxcms's matrix
    /// through the profile connection space (both adapted to D50).
    fn matrix_to_srgb(&self) -> Result<impl Fn([f64; 3]) -> [f64; 3], String> {
        if self.grey {
            // Grey's linear light is the same in any space with its white.
            return Ok(matrix_fn(moxcms::Matrix3d { v: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] }));
        }
        if !self.shaper {
            return Err("its profile is table-based, so f32 values cannot be converted".into());
        }
        Ok(matrix_fn(self.profile.transform_matrix(&ColorProfile::new_srgb())))
    }

    /// A table-based (LUT) profile's image to linear sRGB f32, by a moxcms
    /// transform (its float path, extended range).
    fn table_to_linear_srgb(&self, img: &DynamicImage) -> Result<DynamicImage, String> {
        let mut dst = ColorProfile::new_srgb();
        set_curves(&mut dst, false, moxcms::curve_from_gamma(1.0));
        let alpha = Layout::of(img).channels.has_alpha();
        let layout = if alpha { CmsLayout::Rgba } else { CmsLayout::Rgb };
        let options = TransformOptions {
            rendering_intent: RenderingIntent::RelativeColorimetric,
            prefer_fixed_point: false,
            ..TransformOptions::default()
        };
        let t = self
            .profile
            .create_transform_f32(layout, &dst, layout, options)
            .map_err(|e| format!("its profile gives no transform to sRGB ({e})"))?;
        let src = if alpha { img.to_rgba32f().into_raw() } else { img.to_rgb32f().into_raw() };
        let mut out = vec![0f32; src.len()];
        t.transform(&src, &mut out).map_err(|e| format!("its transform to sRGB failed ({e})"))?;
        let (w, h) = (img.width(), img.height());
        Ok(if alpha {
            DynamicImage::ImageRgba32F(image::ImageBuffer::from_raw(w, h, out).expect("same size"))
        } else {
            DynamicImage::ImageRgb32F(image::ImageBuffer::from_raw(w, h, out).expect("same size"))
        })
    }
}

/// `p` with `curve` on every channel (grey: its one), and no cICP code
/// points (they would name the old curve).
fn set_curves(p: &mut ColorProfile, grey: bool, curve: ToneReprCurve) {
    if grey {
        p.gray_trc = Some(curve);
    } else {
        p.red_trc = Some(curve.clone());
        p.green_trc = Some(curve.clone());
        p.blue_trc = Some(curve);
    }
    p.cicp = None;
}

fn matrix_fn(m: moxcms::Matrix3d) -> impl Fn([f64; 3]) -> [f64; 3] {
    move |p| {
        let r = |i: usize| m.v[i][0] * p[0] + m.v[i][1] * p[1] + m.v[i][2] * p[2];
        [r(0), r(1), r(2)]
    }
}

/// The profile's description, or `an ICC profile` where it has none.
fn profile_name(p: &ColorProfile) -> String {
    match &p.description {
        Some(moxcms::ProfileText::PlainString(s)) => s.clone(),
        Some(moxcms::ProfileText::Localizable(v)) if !v.is_empty() => v[0].value.clone(),
        Some(moxcms::ProfileText::Description(d)) => d.ascii_string.clone(),
        _ => "an ICC profile".into(),
    }
    .trim_end_matches('\0')
    .to_string()
}

/// An integer image as f32 RGB(A), colour channel `c` through `f` (by a
/// table of every stored value), alpha scaled to 0..1; grey replicated.
fn map_to_f32(img: &DynamicImage, f: impl Fn(usize, f64) -> f64) -> DynamicImage {
    let layout = Layout::of(img);
    let ch = layout.channels.count();
    let colours = if layout.channels.is_grey() { 1 } else { 3 };
    let alpha = layout.channels.has_alpha();
    let (max, raw): (usize, Vec<u32>) = match layout.depth {
        Depth::U8 => (255, img.as_bytes().iter().map(|&v| u32::from(v)).collect()),
        Depth::U16 => (65535, bytemuck::cast_slice::<u8, u16>(img.as_bytes()).iter().map(|&v| u32::from(v)).collect()),
        Depth::F32 => return img.clone(),
    };
    let tables: Vec<Vec<f32>> =
        (0..colours).map(|c| (0..=max).map(|v| f(c, v as f64 / max as f64) as f32).collect()).collect();
    let out_ch = if alpha { 4 } else { 3 };
    let mut out = Vec::with_capacity(raw.len() / ch * out_ch);
    for px in raw.chunks_exact(ch) {
        for c in 0..3 {
            let k = if colours == 1 { 0 } else { c };
            out.push(tables[k][px[k] as usize]);
        }
        if alpha {
            out.push(px[ch - 1] as f32 / max as f32);
        }
    }
    let (w, h) = (img.width(), img.height());
    if alpha {
        DynamicImage::ImageRgba32F(image::ImageBuffer::from_raw(w, h, out).expect("sized above"))
    } else {
        DynamicImage::ImageRgb32F(image::ImageBuffer::from_raw(w, h, out).expect("sized above"))
    }
}

/// An f32 RGB(A) image with each pixel's colour through `f`.
fn map_pixels_f32(img: &DynamicImage, f: impl Fn([f64; 3]) -> [f64; 3]) -> DynamicImage {
    let alpha = Layout::of(img).channels.has_alpha();
    let mut raw = if alpha { img.to_rgba32f().into_raw() } else { img.to_rgb32f().into_raw() };
    let ch = if alpha { 4 } else { 3 };
    for px in raw.chunks_exact_mut(ch) {
        let out = f([0, 1, 2].map(|i| f64::from(px[i])));
        for i in 0..3 {
            px[i] = out[i] as f32;
        }
    }
    let (w, h) = (img.width(), img.height());
    if alpha {
        DynamicImage::ImageRgba32F(image::ImageBuffer::from_raw(w, h, raw).expect("same size"))
    } else {
        DynamicImage::ImageRgb32F(image::ImageBuffer::from_raw(w, h, raw).expect("same size"))
    }
}

/// An f32 RGB(A) image stored in `layout`: colour channel `c` through `f`
/// (grey takes red), then clamped and rounded; alpha is scaled. An f32
/// layout keeps the values as they are.
fn from_f32(img: &DynamicImage, layout: Layout, f: impl Fn(usize, f64) -> f64) -> DynamicImage {
    if layout.depth == Depth::F32 {
        return img.clone();
    }
    let src_alpha = Layout::of(img).channels.has_alpha();
    let raw = if src_alpha { img.to_rgba32f().into_raw() } else { img.to_rgb32f().into_raw() };
    let src_ch = if src_alpha { 4 } else { 3 };
    let ch = layout.channels.count();
    let grey = layout.channels.is_grey();
    let max = if layout.depth == Depth::U8 { 255.0 } else { 65535.0 };
    let mut samples = Vec::with_capacity(raw.len() / src_ch * ch);
    for px in raw.chunks_exact(src_ch) {
        for c in 0..ch {
            let is_alpha = layout.channels.has_alpha() && c == ch - 1;
            let v = if is_alpha {
                if src_alpha {
                    f64::from(px[3])
                } else {
                    1.0
                }
            } else {
                let k = if grey { 0 } else { c };
                f(k, f64::from(px[k]))
            };
            samples.push(quantise(v, max));
        }
    }
    let bytes: Vec<u8> = if layout.depth == Depth::U8 {
        samples.into_iter().map(|v| v as u8).collect()
    } else {
        samples.into_iter().flat_map(|v| (v as u16).to_ne_bytes()).collect()
    };
    from_stored_bytes(img.width(), img.height(), layout, bytes).expect("sized above")
}
