//! Embedding nyquist's shaders in your own wgpu program.
//!
//! The program owns its device and textures. It first resamples a photo with
//! `shaders/resample_texture.wgsl` used directly: its own bind groups, its
//! own weight tables (built here from the documented layout), none of
//! nyquist's host code. It then does the same job through nyquist's host API
//! (`TextureResampler::encode`), checks that the two agree, and writes the
//! first result as an 8-bit sRGB PNG.
//!
//! Run: `cargo run --example embed -- [OUT.png] [WIDTH HEIGHT]`

use wgpu::util::DeviceExt;

const SHADER: &str = include_str!("../shaders/resample_texture.wgsl");

/// The Mitchell–Netravali cubic with B = C = 1/3.
fn mitchell(x: f64) -> f64 {
    let (b, c, x) = (1.0 / 3.0, 1.0 / 3.0, x.abs());
    if x < 1.0 {
        ((12.0 - 9.0 * b - 6.0 * c) * x * x * x + (-18.0 + 12.0 * b + 6.0 * c) * x * x + (6.0 - 2.0 * b)) / 6.0
    } else if x < 2.0 {
        ((-b - 6.0 * c) * x * x * x + (6.0 * b + 30.0 * c) * x * x + (-12.0 * b - 48.0 * c) * x + (8.0 * b + 24.0 * c))
            / 6.0
    } else {
        0.0
    }
}

/// One axis's table in the shader's layout: per output pixel a vec4<u32>
/// (first input index, tap count, weight offset, 0), and the f32 weights.
/// Output i is centred at (i + 0.5)·n_in/n_out, the kernel is widened by
/// max(n_in/n_out, 1), taps outside the input are dropped and each row is
/// normalised (the "renormalise" edge mode, EDGE = 0).
fn table(n_in: u32, n_out: u32) -> (Vec<[u32; 4]>, Vec<f32>) {
    let ratio = f64::from(n_in) / f64::from(n_out);
    let s = ratio.max(1.0);
    let (mut rows, mut weights) = (Vec::new(), Vec::new());
    for i in 0..n_out {
        let c = (f64::from(i) + 0.5) * ratio;
        let lo = ((c - 0.5 - 2.0 * s).ceil() as i64).max(0);
        let hi = ((c - 0.5 + 2.0 * s).ceil() as i64 - 1).min(i64::from(n_in) - 1);
        let w: Vec<f64> = (lo..=hi).map(|j| mitchell((j as f64 + 0.5 - c) / s)).collect();
        let sum: f64 = w.iter().sum();
        rows.push([lo as u32, w.len() as u32, weights.len() as u32, 0]);
        weights.extend(w.iter().map(|v| (v / sum) as f32));
    }
    (rows, weights)
}

fn read_texture(device: &wgpu::Device, queue: &wgpu::Queue, tex: &wgpu::Texture) -> Vec<f32> {
    let (w, h) = (tex.width(), tex.height());
    let row = (w * 16).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buf = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    enc.copy_texture_to_buffer(
        tex.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buf,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
        },
        tex.size(),
    );
    queue.submit([enc.finish()]);
    buf.map_async(wgpu::MapMode::Read, .., |r| r.expect("map"));
    device.poll(wgpu::PollType::wait_indefinitely()).expect("poll");
    let view = buf.get_mapped_range(..).expect("mapped");
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for y in 0..h {
        let start = (y * row) as usize;
        out.extend_from_slice(bytemuck::cast_slice(&view[start..start + (w * 16) as usize]));
    }
    out
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let out_path = args.get(1).cloned().unwrap_or_else(|| "out/embed.png".into());
    let (dw, dh): (u32, u32) = match (args.get(2), args.get(3)) {
        (Some(w), Some(h)) => (w.parse().expect("WIDTH"), h.parse().expect("HEIGHT")),
        _ => (256, 256),
    };
    // Our own device.
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
        .expect("no GPU adapter: install mesa-vulkan-drivers for lavapipe");
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).expect("device");

    // Our own source texture: a photo, decoded from sRGB to linear light
    // here (exactly, in f64) and uploaded as RGBA f32.
    let photo = image::open(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/astronaut.png")).expect("asset").into_rgba8();
    let (sw, sh) = photo.dimensions();
    let decode = |c: u8| {
        let v = f64::from(c) / 255.0;
        (if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }) as f32
    };
    let linear: Vec<f32> =
        photo.pixels().flat_map(|p| [decode(p[0]), decode(p[1]), decode(p[2]), f32::from(p[3]) / 255.0]).collect();
    let src = device.create_texture_with_data(
        &queue,
        &wgpu::TextureDescriptor {
            label: Some("photo"),
            size: wgpu::Extent3d { width: sw, height: sh, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytemuck::cast_slice(&linear),
    );
    let make_dst = || {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("resized"),
            size: wgpu::Extent3d { width: dw, height: dh, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    let src_view = src.create_view(&Default::default());

    // 1. The WGSL file on its own: our bind groups, our tables, one band.
    let dst1 = make_dst();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("resample_texture.wgsl"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let pipeline = |entry: &str| {
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        })
    };
    let (hp, vp) = (pipeline("horizontal"), pipeline("vertical_rgba32float"));
    let storage = |label, data: &[u8]| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: data,
            usage: wgpu::BufferUsages::STORAGE,
        })
    };
    let (th, wh) = table(sw, dw);
    let (tv, wv) = table(sh, dh);
    let (taps_h, weights_h) =
        (storage("taps_h", bytemuck::cast_slice(&th)), storage("weights_h", bytemuck::cast_slice(&wh)));
    let (taps_v, weights_v) =
        (storage("taps_v", bytemuck::cast_slice(&tv)), storage("weights_v", bytemuck::cast_slice(&wv)));
    // One band: every destination row; mid holds every source row.
    let params: [u32; 8] = [sw, sh, dw, dh, 0, dh, 0, sh];
    let ub = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("params"),
        contents: bytemuck::cast_slice(&params),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let mid = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("mid"),
        size: u64::from(dw * sh * 16),
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let dst1_view = dst1.create_view(&Default::default());
    let hb = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("h"),
        layout: &hp.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: taps_h.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 2, resource: weights_h.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(&src_view) },
            wgpu::BindGroupEntry { binding: 6, resource: mid.as_entire_binding() },
        ],
    });
    let vb = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("v"),
        layout: &vp.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 3, resource: taps_v.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 4, resource: weights_v.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 6, resource: mid.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 9, resource: wgpu::BindingResource::TextureView(&dst1_view) },
        ],
    });
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    for (p, b, rows) in [(&hp, &hb, sh), (&vp, &vb, dh)] {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
        pass.set_pipeline(p);
        pass.set_bind_group(0, b, &[]);
        pass.dispatch_workgroups(dw.div_ceil(64), rows, 1);
    }
    queue.submit([enc.finish()]);
    let raw = read_texture(&device, &queue, &dst1);

    // 2. The same job through nyquist's host API, on our device.
    let dst2 = make_dst();
    let resampler = nyquist::gpu::TextureResampler::new(&device);
    let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
    resampler
        .encode(
            &mut enc,
            &src_view,
            &dst2.create_view(&Default::default()),
            &nyquist::gpu::TextureParams::new(nyquist::Filter::MITCHELL),
        )
        .expect("encode");
    queue.submit([enc.finish()]);
    let api = read_texture(&device, &queue, &dst2);

    let max_diff = raw.iter().zip(&api).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
    println!("resampled {sw}x{sh} -> {dw}x{dh} with mitchell; raw WGSL vs host API: max |diff| = {max_diff:e}");
    // Both run the same shader on tables that differ only in f64 rounding.
    assert!(max_diff <= 1e-6, "the two paths disagree by {max_diff}");

    if let Some(dir) = std::path::Path::new(&out_path).parent() {
        std::fs::create_dir_all(dir).ok();
    }
    if out_path.ends_with(".exr") {
        // Linear RGB f32, as `nyquist resize` writes EXR.
        let rgb: Vec<f32> = raw.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
        let img = image::Rgb32FImage::from_raw(dw, dh, rgb).expect("sized");
        image::DynamicImage::ImageRgb32F(img).save(&out_path).expect("write EXR");
        println!("wrote {out_path}");
        return;
    }
    // Otherwise sRGB-encoded 8-bit, as `nyquist resize` writes PNG.
    let encode = |v: f32| {
        let v = f64::from(v);
        let e = if v <= 0.0031308 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
        (e * 255.0).round().clamp(0.0, 255.0) as u8
    };
    let bytes: Vec<u8> = raw
        .chunks(4)
        .flat_map(|p| [encode(p[0]), encode(p[1]), encode(p[2]), (p[3] * 255.0).round().clamp(0.0, 255.0) as u8])
        .collect();
    let img = image::RgbaImage::from_raw(dw, dh, bytes).expect("sized");
    image::DynamicImage::ImageRgba8(img).to_rgb8().save(&out_path).expect("write PNG");
    println!("wrote {out_path}");
}
