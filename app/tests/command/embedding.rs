//! The engine-facing texture API and the embedding example.

use crate::common;

use std::path::PathBuf;
use std::process::Command;

use common::{gpu, max_abs_diff, random_image};
use nyquist::gpu::{TextureParams, TextureResampler};
use nyquist::image::Image;
use nyquist::plan::{Plan, ResizeSpec};
use nyquist::{EdgeMode, Filter};

fn texture(ctx: &nyquist::gpu::GpuContext, img: &Image<f64>) -> wgpu::Texture {
    let px: Vec<[f32; 4]> = img.pixels.iter().map(|p| p.map(|v| v as f32)).collect();
    nyquist::gpu::texture::upload_rgba32f(&ctx.device, &ctx.queue, "src", (img.width as u32, img.height as u32), &px)
}

fn read(ctx: &nyquist::gpu::GpuContext, tex: &wgpu::Texture, encoder: wgpu::CommandEncoder) -> Image<f64> {
    read_level(ctx, tex, encoder, 0)
}

/// Mip level `level` of `tex`, after submitting `encoder`.
fn read_level(
    ctx: &nyquist::gpu::GpuContext,
    tex: &wgpu::Texture,
    encoder: wgpu::CommandEncoder,
    level: u32,
) -> Image<f64> {
    let size = tex.size().mip_level_size(level, tex.dimension());
    let (w, h) = (size.width, size.height);
    let bpp = tex.format().block_copy_size(None).unwrap();
    let row = (w * bpp).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = encoder;
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: tex,
            mip_level: level,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    ctx.queue.submit([enc.finish()]);
    buf.map_async(wgpu::MapMode::Read, .., |r| r.unwrap());
    ctx.device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let view = buf.get_mapped_range(..).unwrap();
    let mut px = Vec::new();
    for y in 0..h {
        let line = &view[(y * row) as usize..(y * row + w * bpp) as usize];
        match tex.format() {
            wgpu::TextureFormat::Rgba32Float => {
                let f: &[f32] = bytemuck::cast_slice(line);
                px.extend(f.chunks(4).map(|c| [c[0], c[1], c[2], c[3]].map(f64::from)));
            }
            wgpu::TextureFormat::Rgba16Float => {
                let f: &[u16] = bytemuck::cast_slice(line);
                px.extend(f.chunks(4).map(|c| [c[0], c[1], c[2], c[3]].map(|h| f64::from(half_to_f32(h)))));
            }
            _ => px.extend(line.chunks(4).map(|c| [c[0], c[1], c[2], c[3]].map(|v| f64::from(v) / 255.0))),
        }
    }
    Image { width: w as usize, height: h as usize, pixels: px }
}

/// A destination texture the API can write and the test can read back.
fn storage_texture(
    ctx: &nyquist::gpu::GpuContext,
    width: u32,
    height: u32,
    format: wgpu::TextureFormat,
    mip_level_count: u32,
) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("dst"),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    })
}

/// IEEE half to f32, for reading Rgba16Float back.
fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let man = f32::from(h & 0x3ff);
    sign * match exp {
        0 => man * 2f32.powi(-24),
        31 => f32::INFINITY,
        e => (1.0 + man / 1024.0) * 2f32.powi(e - 15),
    }
}

#[test]
fn texture_api_matches_the_cpu_reference_for_every_edge_mode_and_format() {
    let ctx = gpu().context();
    let mut input = random_image(45, 38, 21);
    input.premultiply();
    let input = input.convert::<f32>().convert::<f64>();
    let src = texture(ctx, &input);
    let mut banded = TextureResampler::new(&ctx.device);
    // An intermediate of at most 9 rows of 30 pixels forces bands of a few
    // output rows each.
    banded.limits_mut().max_binding_bytes = 30 * 16 * 9;
    let whole = TextureResampler::new(&ctx.device);
    for edge in EdgeMode::ALL {
        for (format, tol) in [
            (wgpu::TextureFormat::Rgba32Float, 1e-5),
            (wgpu::TextureFormat::Rgba16Float, 1e-3), // half: 11-bit mantissa
            (wgpu::TextureFormat::Rgba8Unorm, 0.5 / 255.0 + 1e-5), // one rounding
        ] {
            let dst = storage_texture(ctx, 30, 61, format, 1);
            let mut params = TextureParams::new(Filter::LANCZOS3);
            params.edge = edge;
            params.shift = (0.25, -1.5);
            let mut spec = ResizeSpec::new(Filter::LANCZOS3, (45, 38), (30, 61));
            spec.edge = edge;
            spec.shift = params.shift;
            let cpu = nyquist::cpu::resample(&Plan::new(&spec).unwrap(), &input);
            // Clamp as an 8-bit texture does.
            let cpu8 =
                Image { pixels: cpu.pixels.iter().map(|p| p.map(|v| v.clamp(0.0, 1.0))).collect(), ..cpu.clone() };
            let want = if format == wgpu::TextureFormat::Rgba8Unorm { &cpu8 } else { &cpu };
            for (what, r) in [("banded", &banded), ("whole", &whole)] {
                let mut enc = ctx.device.create_command_encoder(&Default::default());
                r.encode(
                    &mut enc,
                    &src.create_view(&Default::default()),
                    &dst.create_view(&Default::default()),
                    &params,
                )
                .unwrap();
                let got = read(ctx, &dst, enc);
                let err = max_abs_diff(want, &got);
                assert!(err <= tol, "{what} {edge:?} {format:?}: error {err:e} > {tol:e}");
            }
        }
    }
}

/// `input` resampled by the texture API into a `dst`-sized texture of
/// `format` with `params`, and the CPU's premultiplied resize of the same.
fn texture_and_cpu(
    input: Image<f64>,
    dst: (u32, u32),
    format: wgpu::TextureFormat,
    params: &TextureParams,
) -> (Image<f64>, Image<f64>) {
    let ctx = gpu().context();
    let src = texture(ctx, &input);
    let out = storage_texture(ctx, dst.0, dst.1, format, 1);
    let r = TextureResampler::new(&ctx.device);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    r.encode(&mut enc, &src.create_view(&Default::default()), &out.create_view(&Default::default()), params).unwrap();
    let got = read(ctx, &out, enc);
    let size = (input.width, input.height);
    let plan = Plan::new(&ResizeSpec::new(params.filter, size, (dst.0 as usize, dst.1 as usize))).unwrap();
    (got, nyquist::resize::resample_cpu(&plan, input))
}

#[test]
fn texture_api_premultiplies_straight_alpha_when_asked() {
    let mut params = TextureParams::new(Filter::MITCHELL);
    params.premultiply = true;
    let (got, cpu) = texture_and_cpu(random_image(20, 20, 5), (9, 13), wgpu::TextureFormat::Rgba32Float, &params);
    // Un-premultiplying divides the f32 error by alpha: allow for it.
    for (p, q) in cpu.pixels.iter().zip(&got.pixels) {
        let tol = 1e-5 / p[3].max(1e-3);
        assert!((0..4).all(|c| (p[c] - q[c]).abs() <= tol), "{p:?} vs {q:?}");
    }
}

#[test]
fn texture_api_encodes_linear_light_into_srgb_codes_within_one_code() {
    let mut params = TextureParams::new(Filter::CATMULL_ROM);
    params.premultiply = true;
    params.encode = true;
    let (got, cpu) = texture_and_cpu(random_image(31, 27, 8), (17, 40), wgpu::TextureFormat::Rgba8Unorm, &params);
    let code = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round();
    let mut worst = 0.0f64;
    for (p, q) in cpu.pixels.iter().zip(&got.pixels) {
        for c in 0..4 {
            let want = if c == 3 { code(p[3]) } else { code(nyquist::color::linear_to_srgb(p[c])) };
            worst = worst.max((want - (q[c] * 255.0).round()).abs());
        }
    }
    assert!(worst <= 1.0, "the encoded texture is {worst} codes from the CPU's");
}

fn example_binary() -> PathBuf {
    // target/<profile>/deps/embedding-… → target/<profile>/examples/embed
    let exe = std::env::current_exe().unwrap();
    exe.parent().unwrap().parent().unwrap().join("examples").join("embed")
}

#[test]
fn the_embedding_example_output_equals_the_cli_output() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let (ex, cli) = (dir.path().join("embed.exr"), dir.path().join("cli.exr"));
    let bin = example_binary();
    assert!(bin.exists(), "{} missing: a plain `cargo test` builds examples", bin.display());
    let src = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).join("examples/embed.rs");
    let (bin_t, src_t) = (bin.metadata().unwrap().modified().unwrap(), src.metadata().unwrap().modified().unwrap());
    assert!(
        bin_t >= src_t,
        "{} is older than its source: run a plain `cargo test` (it builds examples)",
        bin.display()
    );
    let o = Command::new(&bin).arg(&ex).args(["200", "150"]).output().unwrap();
    assert!(
        o.status.success(),
        "example failed: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let asset = common::asset("astronaut.png");
    let o = Command::new(env!("CARGO_BIN_EXE_nyquist"))
        .args([
            "resize",
            asset.to_str().unwrap(),
            "-o",
            cli.to_str().unwrap(),
            "--size",
            "200x150",
            "--filter",
            "mitchell",
            "-q",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let (a, b) = (image::open(&ex).unwrap().into_rgb32f(), image::open(&cli).unwrap().into_rgb32f());
    assert_eq!(a.dimensions(), b.dimensions());
    // The same job in linear light, both in f32 on the GPU from f64 tables
    // rounded to f32; they differ only in summation order (the CLI may run
    // the vertical pass first): a few f32 ulps of the 8-tap sums, far below
    // 1e-5.
    let worst = a.as_raw().iter().zip(b.as_raw()).map(|(x, y)| (x - y).abs()).fold(0.0f32, f32::max);
    assert!(worst <= 1e-5, "example and CLI differ by {worst:e}");
    assert!(a.as_raw().iter().any(|&v| v > 0.1), "the output is not blank");
}

#[test]
fn texture_api_writes_a_chosen_mip_level() {
    let ctx = gpu().context();
    let input = random_image(40, 30, 7).convert::<f32>().convert::<f64>();
    let src = texture(ctx, &input);
    let dst = storage_texture(ctx, 64, 32, wgpu::TextureFormat::Rgba32Float, 2);
    let level1 = dst.create_view(&wgpu::TextureViewDescriptor {
        base_mip_level: 1,
        mip_level_count: Some(1),
        ..Default::default()
    });
    let mut params = TextureParams::new(Filter::CATMULL_ROM);
    params.dst_mip_level = 1;
    let r = TextureResampler::new(&ctx.device);
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    r.encode(&mut enc, &src.create_view(&Default::default()), &level1, &params).unwrap();
    let got = read_level(ctx, &dst, enc, 1);
    assert_eq!((got.width, got.height), (32, 16));
    let cpu =
        nyquist::cpu::resample(&Plan::new(&ResizeSpec::new(Filter::CATMULL_ROM, (40, 30), (32, 16))).unwrap(), &input);
    assert!(max_abs_diff(&cpu, &got) <= 1e-5);
    // A level the texture lacks is refused, not written out of range.
    params.dst_mip_level = 2;
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    assert!(r.encode(&mut enc, &src.create_view(&Default::default()), &level1, &params).is_err());
}

#[test]
fn the_resamplers_texture_route_gives_the_bits_of_the_texture_api() {
    // GpuResampler::encode_texture is the texture route of the one
    // resampler: the same shader and tables as a TextureResampler made on
    // the same device, so the same bits, here for a lanczos downscale with
    // wrapped edges.
    let ctx = gpu().context();
    let input = random_image(37, 29, 11);
    let src = texture(ctx, &input);
    let mut params = TextureParams::new(Filter::LANCZOS3);
    params.edge = EdgeMode::Wrap;
    let run = |encode: &dyn Fn(&mut wgpu::CommandEncoder, &wgpu::TextureView, &wgpu::TextureView)| {
        let dst = storage_texture(ctx, 17, 23, wgpu::TextureFormat::Rgba32Float, 1);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        encode(&mut enc, &src.create_view(&Default::default()), &dst.create_view(&Default::default()));
        read(ctx, &dst, enc).pixels.iter().flat_map(|p| p.map(|v| (v as f32).to_bits())).collect::<Vec<u32>>()
    };
    let direct = TextureResampler::new(&ctx.device);
    let a = run(&|e, s, d| direct.encode(e, s, d, &params).unwrap());
    let b = run(&|e, s, d| gpu().encode_texture(e, s, d, &params).unwrap());
    assert!(a == b && !a.is_empty());
}

#[test]
fn texture_api_returns_a_constant_image_exactly() {
    // Sums from a reference tap (REFERENCE): Pillow's constants, f32's
    // near-largest among them, come back bit for bit (tests/library/extremes.rs
    // runs the other paths).
    let ctx = gpu().context();
    let c = [3.402_823e38_f32, 1.0, 1.175_494e-38, 1.192_093e-7];
    let input = Image::from_fn(512, 9, |_, _| c.map(f64::from));
    let src = texture(ctx, &input);
    let r = TextureResampler::new(&ctx.device);
    for edge in [EdgeMode::Renormalise, EdgeMode::Reflect, EdgeMode::Wrap] {
        let dst = storage_texture(ctx, 9, 512, wgpu::TextureFormat::Rgba32Float, 1);
        let mut params = TextureParams::new(Filter::LANCZOS3);
        params.edge = edge;
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        r.encode(&mut enc, &src.create_view(&Default::default()), &dst.create_view(&Default::default()), &params)
            .unwrap();
        let got = read(ctx, &dst, enc);
        for p in &got.pixels {
            assert_eq!(p.map(|v| v as f32), c, "{edge:?}");
        }
    }
}
