//! The kernel variants behind `shaders/resample_image.wgsl`, each pass of
//! 4096² → 2048² mitchell RGBA32F timed alone with timestamp markers on the
//! current adapter. Not part of the library: a record of what was measured.
//!
//! `cargo run --release --example llvmpipe_variants [tex] [img] [unchecked] [buf]`
//! (no argument runs all); `PROBE_ENTRY=h_x` runs one entry point and
//! `PROBE_RUNS=N` sets the runs per variant (for `perf record`).
//!
//! - `tex`: `textureLoad` of sampled textures (tables as `Rgba32Uint`);
//! - `img`: read-only storage textures instead;
//! - `unchecked`: `img` without naga's runtime checks;
//! - `buf`: `img` loads with a storage-buffer store instead of an image store.
//!
//! Entry points: `h_x` (lanes along x), `h_y` (one column per workgroup),
//! `h_ns` (no store), `s_only` (the store alone), `v_x`, and in `buf`
//! `s_buf` / `h_buf`.
use nyquist::filter::Filter;
use nyquist::gpu::GpuContext;
use nyquist::plan::{Plan, ResizeSpec};
use nyquist::weights::WeightTable;

/// Uniform, tables, source and the filtering functions, reading sampled
/// textures; [`storage_images`] turns them into read-only storage images.
const COMMON: &str = r#"
struct P { src_w: u32, src_h: u32, dst_w: u32, rows: u32 }
@group(0) @binding(0) var<uniform> p: P;
@group(0) @binding(1) var table: texture_2d<u32>;
@group(0) @binding(2) var src: texture_2d<f32>;

fn h_at(ox: u32, oy: u32) -> vec4<f32> {
    let hdr = textureLoad(table, vec2<u32>(0u, ox), 0);
    let first = bitcast<i32>(hdr.x);
    let n = hdr.y;
    var acc = vec4<f32>(0.0);
    let y = i32(oy);
    for (var q = 0u; q * 4u < n; q = q + 1u) {
        let w = bitcast<vec4<f32>>(textureLoad(table, vec2<u32>(q + 1u, ox), 0));
        let x = first + i32(q * 4u);
        acc = acc + w.x * textureLoad(src, vec2<i32>(x, y), 0);
        acc = acc + w.y * textureLoad(src, vec2<i32>(x + 1, y), 0);
        acc = acc + w.z * textureLoad(src, vec2<i32>(x + 2, y), 0);
        acc = acc + w.w * textureLoad(src, vec2<i32>(x + 3, y), 0);
    }
    return acc;
}

fn v_at(ox: u32, oy: u32) -> vec4<f32> {
    let hdr = textureLoad(table, vec2<u32>(0u, oy), 0);
    let first = bitcast<i32>(hdr.x);
    let n = hdr.y;
    var acc = vec4<f32>(0.0);
    let x = i32(ox);
    for (var q = 0u; q * 4u < n; q = q + 1u) {
        let w = bitcast<vec4<f32>>(textureLoad(table, vec2<u32>(q + 1u, oy), 0));
        let y = first + i32(q * 4u);
        acc = acc + w.x * textureLoad(src, vec2<i32>(x, y), 0);
        acc = acc + w.y * textureLoad(src, vec2<i32>(x, y + 1), 0);
        acc = acc + w.z * textureLoad(src, vec2<i32>(x, y + 2), 0);
        acc = acc + w.w * textureLoad(src, vec2<i32>(x, y + 3), 0);
    }
    return acc;
}

"#;

/// Entry points writing a storage texture.
const TEXTURE_DST: &str = r#"
@group(0) @binding(3) var dst: texture_storage_2d<rgba32float, write>;

// lanes along x
@compute @workgroup_size(64, 1, 1)
fn h_x(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    textureStore(dst, gid.xy, h_at(gid.x, gid.y));
}

// lanes along y: one column per workgroup
@compute @workgroup_size(64, 1, 1)
fn h_y(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) l: vec3<u32>) {
    let ox = wg.x;
    let oy = wg.y * 64u + l.x;
    if (ox >= p.dst_w || oy >= p.rows) { return; }
    textureStore(dst, vec2<u32>(ox, oy), h_at(ox, oy));
}

@compute @workgroup_size(64, 1, 1)
fn v_x(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    textureStore(dst, gid.xy, v_at(gid.x, gid.y));
}

@compute @workgroup_size(64, 1, 1)
fn h_ns(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    let v = h_at(gid.x, gid.y);
    if (v.x == 12345.0) { textureStore(dst, gid.xy, v); }
}
@compute @workgroup_size(64, 1, 1)
fn s_only(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    textureStore(dst, gid.xy, vec4<f32>(f32(gid.x), f32(textureDimensions(table).x), f32(textureDimensions(src).x), 3.0));
}
// 8x8 tiles
@compute @workgroup_size(8, 8, 1)
fn v_t(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    textureStore(dst, gid.xy, v_at(gid.x, gid.y));
}
@compute @workgroup_size(8, 8, 1)
fn h_t(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    textureStore(dst, gid.xy, h_at(gid.x, gid.y));
}
"#;

/// Entry points writing a storage buffer.
const BUFFER_DST: &str = r#"
@group(0) @binding(3) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(64, 1, 1)
fn s_buf(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    dst[gid.y * p.dst_w + gid.x] = vec4<f32>(f32(gid.x), f32(textureDimensions(table).x), f32(textureDimensions(src).x), 3.0);
}
@compute @workgroup_size(64, 1, 1)
fn h_buf(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= p.dst_w || gid.y >= p.rows) { return; }
    dst[gid.y * p.dst_w + gid.x] = h_at(gid.x, gid.y);
}
"#;

/// `COMMON` reading read-only storage images instead (no level argument).
fn storage_images(common: &str) -> String {
    common
        .replace("var table: texture_2d<u32>", "var table: texture_storage_2d<rgba32uint, read>")
        .replace("var src: texture_2d<f32>", "var src: texture_storage_2d<rgba32float, read>")
        .replace("), 0)", "))")
}

fn tex(ctx: &GpuContext, size: (u32, u32), format: wgpu::TextureFormat, usage: wgpu::TextureUsages) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

fn up(ctx: &GpuContext, size: (u32, u32), format: wgpu::TextureFormat, bytes: &[u8]) -> wgpu::Texture {
    use wgpu::util::DeviceExt;
    ctx.device.create_texture_with_data(
        &ctx.queue,
        &wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d { width: size.0, height: size.1, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytes,
    )
}

fn table(ctx: &GpuContext, t: &WeightTable) -> wgpu::Texture {
    let maxc = t.rows.iter().map(|r| r.count).max().unwrap_or(1) as usize;
    let w = 1 + maxc.div_ceil(4);
    let mut data = vec![[0u32; 4]; w * t.rows.len()];
    for (i, r) in t.rows.iter().enumerate() {
        data[i * w] = [(r.first as i32) as u32, r.count, 0, 0];
        for k in 0..r.count as usize {
            data[i * w + 1 + k / 4][k % 4] = (t.weights[r.offset as usize + k] as f32).to_bits();
        }
    }
    up(ctx, (w as u32, t.rows.len() as u32), wgpu::TextureFormat::Rgba32Uint, bytemuck::cast_slice(&data))
}

fn main() {
    let ctx = GpuContext::new().unwrap();
    println!("{}", ctx.describe());
    let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(format!("{COMMON}{TEXTURE_DST}").into()),
    });
    let module_img = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(format!("{}{TEXTURE_DST}", storage_images(COMMON)).into()),
    });
    let n = 4096usize;
    let m = 2048usize;
    let plan = Plan::new(&ResizeSpec::new(Filter::MITCHELL, (n, n), (m, m))).unwrap();
    let th = table(&ctx, &plan.h);
    let tv = table(&ctx, &plan.v);
    let pixels: Vec<[f32; 4]> = (0..n * n).map(|i| [(i % 7) as f32, 0.5, 0.25, 1.0]).collect();
    let src = up(&ctx, (n as u32, n as u32), wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(&pixels));
    use wgpu::TextureUsages as U;
    let mid =
        tex(&ctx, (m as u32, n as u32), wgpu::TextureFormat::Rgba32Float, U::STORAGE_BINDING | U::TEXTURE_BINDING);
    let out = tex(&ctx, (m as u32, m as u32), wgpu::TextureFormat::Rgba32Float, U::STORAGE_BINDING);
    use wgpu::util::DeviceExt;
    let run = |module: &wgpu::ShaderModule,
               tag: &str,
               entry: &str,
               res: Vec<wgpu::BindingResource>,
               params: [u32; 4],
               groups: (u32, u32)| {
        let ub = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let pipe = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: None,
            layout: None,
            module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        });
        let mut entries = vec![wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() }];
        for (i, r) in res.into_iter().enumerate() {
            entries.push(wgpu::BindGroupEntry { binding: i as u32 + 1, resource: r });
        }
        let bg = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipe.get_bind_group_layout(0),
            entries: &entries,
        });
        let mut ts = Vec::new();
        let reps: usize = std::env::var("PROBE_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(4);
        for _ in 0..reps {
            let ((), ms) = ctx
                .gpu_time(|| {
                    let mut e = ctx.device.create_command_encoder(&Default::default());
                    {
                        let mut pass = e.begin_compute_pass(&Default::default());
                        pass.set_pipeline(&pipe);
                        pass.set_bind_group(0, &bg, &[]);
                        pass.dispatch_workgroups(groups.0, groups.1, 1);
                    }
                    ctx.queue.submit([e.finish()]);
                    ctx.wait()
                })
                .unwrap();
            ts.push(ms.unwrap());
        }
        ts.remove(0);
        ts.sort_by(f64::total_cmp);
        println!("{tag} {entry}: {:.1} ms (runs {:?})", ts[ts.len() / 2], &ts[..ts.len().min(4)]);
    };
    let tv_ = |t: &wgpu::Texture| {
        wgpu::BindingResource::TextureView(&*Box::leak(Box::new(t.create_view(&Default::default()))))
    };
    let (n32, m32) = (n as u32, m as u32);
    let module_unchecked = unsafe {
        ctx.device.create_shader_module_trusted(
            wgpu::ShaderModuleDescriptor {
                label: None,
                source: wgpu::ShaderSource::Wgsl(format!("{}{TEXTURE_DST}", storage_images(COMMON)).into()),
            },
            wgpu::ShaderRuntimeChecks::unchecked(),
        )
    };
    let module_buf = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(format!("{}{BUFFER_DST}", storage_images(COMMON)).into()),
    });
    let midbuf = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (m * n * 16) as u64,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let hp = [n32, n32, m32, n32];
    let vp = [m32, n32, m32, m32];
    let which: Vec<String> = std::env::args().skip(1).collect();
    let want = |k: &str| which.is_empty() || which.iter().any(|w| w == k);
    let only = std::env::var("PROBE_ENTRY").ok();
    let run = |module: &wgpu::ShaderModule,
               tag: &str,
               entry: &str,
               res: Vec<wgpu::BindingResource>,
               params: [u32; 4],
               groups: (u32, u32)| {
        if only.as_deref().is_none_or(|o| o == entry) {
            run(module, tag, entry, res, params, groups)
        }
    };
    for (tag, md) in [("tex", &module), ("img", &module_img), ("unchecked", &module_unchecked)] {
        if !want(tag) {
            continue;
        }
        run(md, tag, "h_x", vec![tv_(&th), tv_(&src), tv_(&mid)], hp, (m32 / 64, n32));
        run(md, tag, "h_ns", vec![tv_(&th), tv_(&src), tv_(&mid)], hp, (m32 / 64, n32));
        run(md, tag, "s_only", vec![tv_(&th), tv_(&src), tv_(&mid)], hp, (m32 / 64, n32));
        run(md, tag, "v_x", vec![tv_(&tv), tv_(&mid), tv_(&out)], vp, (m32 / 64, m32));
    }
    if want("buf") {
        run(&module_buf, "buf", "s_buf", vec![tv_(&th), tv_(&src), midbuf.as_entire_binding()], hp, (m32 / 64, n32));
        run(&module_buf, "buf", "h_buf", vec![tv_(&th), tv_(&src), midbuf.as_entire_binding()], hp, (m32 / 64, n32));
    }
}
