//! Host side of `shaders/zoneplate.wgsl`: pipelines per (filter family,
//! window, pattern), and row tiles so that no dispatch runs long and no
//! output binding exceeds the device limit.

use wgpu::util::DeviceExt;

use super::cache::Pipelines;
use super::context::{buffer_size, compute_pipeline, shader_layout, ShaderLayout};
use super::{GpuContext, GpuError, LOOP_BUDGET};
use crate::cpu::zoneplate::{RenderSpec, RenderStats, Spp};
use crate::filter::{Filter, Window};
use crate::zoneplate::cell_reach;
use crate::zoneplate::exact::kernel_integral;
use crate::zoneplate::Plane;

use crate::shaders::codes;
use crate::shaders::zoneplate::{Overrides, Params, SOURCE};

/// Most sample evaluations in one submission (about 0.1–0.3 s on lavapipe).
pub const MAX_SAMPLES_PER_DISPATCH: u64 = 1 << 24;

/// Loop iterations one sample costs, beyond the sample loop itself: the
/// Sobol generator loops over the index bits, and the Kaiser window over
/// a Bessel series (twice per sample: x and y).
fn inner_cost(filter: &Filter, pattern: crate::zoneplate::pattern::Pattern, max_spp: u32) -> u64 {
    let sobol =
        if pattern == crate::zoneplate::pattern::Pattern::Sobol { u64::from(32 - max_spp.leading_zeros()) } else { 0 };
    let kaiser = match filter {
        Filter::WindowedSinc { window: Window::Kaiser { beta }, .. }
        | Filter::Jinc { window: Some(Window::Kaiser { beta }), .. } => 2 * (beta.min(15.0) as u64 + 20),
        _ => 0,
    };
    // J1 costs about what a dozen loop iterations do, twice with a jinc window.
    let jinc = match filter {
        Filter::Jinc { window: Some(Window::Jinc), .. } => 24,
        Filter::Jinc { .. } | Filter::WindowedSinc { window: Window::Jinc, .. } => 12,
        _ => 0,
    };
    1 + sobol + kaiser + jinc
}

/// The `FILTER` and `WINDOW` overrides of a kernel, and a uniform with its
/// f32 parameters set (`b`, `c`, `sigma`, `lobes`, `beta`, `support`,
/// `i0_beta`), the rest left for the caller. Every 1-D filter has one.
pub fn kernel_shader_params(filter: &Filter) -> Result<(codes::Filter, codes::Window, Params), GpuError> {
    use codes::{Filter as F, Window as W};
    let p = Params { support: filter.support() as f32, i0_beta: 1.0, ..Params::default() };
    let window_code = |w: Window, p: Params| match w {
        Window::Lanczos => (W::Lanczos, p),
        Window::Hann => (W::Hann, p),
        Window::Hamming => (W::Hamming, p),
        Window::Blackman => (W::Blackman, p),
        Window::Kaiser { beta } => {
            let i0_beta = crate::filter::bessel_i0_scaled(beta) as f32;
            (W::Kaiser, Params { beta: beta as f32, i0_beta, ..p })
        }
        Window::Welch => (W::Welch, p),
        Window::Jinc => (W::Jinc, p),
    };
    Ok(match *filter {
        // A pixel filter in the plate: point sampling is the box's pixel.
        Filter::Box | Filter::Nearest => (F::Box, W::Lanczos, p),
        Filter::Triangle => (F::Triangle, W::Lanczos, p),
        Filter::Cubic { b, c } => (F::Cubic, W::Lanczos, Params { b: b as f32, c: c as f32, ..p }),
        Filter::Gaussian { sigma } => (F::Gaussian, W::Lanczos, Params { sigma: sigma as f32, ..p }),
        Filter::Sinc { lobes } => (F::Sinc, W::Lanczos, Params { lobes: lobes as f32, ..p }),
        Filter::WindowedSinc { window, lobes } => {
            let (w, p) = window_code(window, Params { lobes: lobes as f32, ..p });
            (F::WindowedSinc, w, p)
        }
        // The support (the lobes-th zero) is already in p.
        Filter::Jinc { window: None, .. } => (F::Jinc, W::None, p),
        Filter::Jinc { window: Some(w), .. } => {
            let (w, p) = window_code(w, p);
            (F::Jinc, w, p)
        }
        Filter::MagicKernelSharp(crate::filter::MagicKernel::Y2013) => (F::Mks2013, W::Lanczos, p),
        Filter::MagicKernelSharp(crate::filter::MagicKernel::Y2021) => (F::Mks2021, W::Lanczos, p),
    })
}

/// Zone-plate pipelines on one device.
pub struct GpuZonePlate {
    ctx: GpuContext,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: Pipelines<Overrides>,
}

impl std::fmt::Debug for GpuZonePlate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuZonePlate").field("adapter", &self.ctx.describe()).finish()
    }
}

impl GpuZonePlate {
    /// Compiles the shader on `ctx`'s device.
    pub fn new(ctx: &GpuContext) -> GpuZonePlate {
        let device = &ctx.device;
        let ShaderLayout { module, layout, pipeline_layout } =
            shader_layout(device, "zoneplate", SOURCE, None, &[true, false, false, false]);
        GpuZonePlate { ctx: ctx.clone(), module, layout, pipeline_layout, pipelines: Pipelines::new() }
    }

    /// The pixel filter evaluated on the GPU at each of `xs` (the shader's
    /// `kernel_values` entry point), for checking the WGSL kernels against
    /// f64 at the same f32 arguments.
    pub fn kernel_values(&self, filter: &Filter, xs: &[f32]) -> Result<Vec<f32>, GpuError> {
        let (fkind, wkind, kp) = kernel_shader_params(filter)?;
        let constants = Overrides { filter: fkind, window: wkind, ..Overrides::default() }.constants();
        let device = &self.ctx.device;
        let pipeline = compute_pipeline(device, &self.pipeline_layout, &self.module, "kernel_values", &constants);
        let p = Params { width: xs.len() as u32, ..kp };
        let init = |label, contents: &[u8], usage| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let bits: Vec<u32> = xs.iter().map(|x| x.to_bits()).collect();
        let ub = init("kernel params", bytemuck::bytes_of(&p), wgpu::BufferUsages::UNIFORM);
        let args = init("kernel args", bytemuck::cast_slice(&bits), wgpu::BufferUsages::STORAGE);
        let out = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kernel values"),
            size: buffer_size(xs.len() as u64 * 4),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let unused = || {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("unused"),
                size: 16,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        let (u3, u4) = (unused(), unused());
        let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("kernel values"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: args.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: out.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: u3.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: u4.as_entire_binding() },
            ],
        });
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("kernel values") });
        {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: None, timestamp_writes: None });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups((xs.len() as u32).div_ceil(64), 1, 1);
        }
        self.ctx.read_buffer(encoder, &out, xs.len())
    }

    fn pipeline(&self, key: Overrides) -> wgpu::ComputePipeline {
        self.pipelines.get(key, || {
            compute_pipeline(&self.ctx.device, &self.pipeline_layout, &self.module, "render", &key.constants())
        })
    }

    /// Builds (or finds cached) the pipeline a render with this filter and
    /// pattern needs, so that timing a render can leave compilation out.
    pub fn prepare(&self, filter: &Filter, pattern: crate::zoneplate::pattern::Pattern) -> Result<(), GpuError> {
        let (fkind, wkind, _) = kernel_shader_params(filter)?;
        self.pipeline(Overrides { filter: fkind, window: wkind, pattern: pattern.shader_code() });
        Ok(())
    }

    /// Renders the plate; values are returned in f64 for comparison.
    pub fn render(&self, spec: &RenderSpec<'_>) -> Result<(Plane, RenderStats), GpuError> {
        let zp = &spec.plate;
        let (w, h) = (zp.width, zp.height);
        let (lo, hi) = cell_reach(spec.filter.support());
        let cells = ((hi - lo + 1) * (hi - lo + 1)) as u64;
        let (fkind, wkind, kp) = kernel_shader_params(&spec.filter)?;
        let pipeline = self.pipeline(Overrides { filter: fkind, window: wkind, pattern: spec.pattern.shader_code() });
        let (spp, map, map_geom): (u32, Vec<u32>, (u32, u32, u32)) = match spec.spp {
            Spp::Uniform(n) => (n, vec![0u32; 4], (0, 1, 1)),
            Spp::Map(m) => (0, m.spp.clone(), (m.margin as u32, m.stride as u32, m.rows as u32)),
        };
        // Per-row work (samples evaluated), to size the row tiles.
        let row_cost: Vec<u64> = (0..h)
            .map(|j| match spec.spp {
                Spp::Uniform(n) => w as u64 * cells * u64::from(n),
                Spp::Map(m) => (0..w).map(|i| u64::from(m.get(i as i64, j as i64))).sum::<u64>() * cells,
            })
            .collect();
        let samples: u64 = match spec.spp {
            Spp::Uniform(_) => row_cost.iter().sum(),
            Spp::Map(m) => {
                let mut t = 0u64;
                for j in 0..h as i64 {
                    for i in 0..w as i64 {
                        for cy in j + lo..=j + hi {
                            for cx in i + lo..=i + hi {
                                t += u64::from(m.get(cx, cy));
                            }
                        }
                    }
                }
                t
            }
        };
        let limits = self.ctx.device.limits();
        // The accumulator holds 16 bytes per pixel: the largest binding.
        let max_rows_binding = (limits.max_storage_buffer_binding_size / (16 * w as u64)).max(1) as usize;
        let max_rows = max_rows_binding.min(8 * limits.max_compute_workgroups_per_dimension as usize);
        let device = &self.ctx.device;
        let map_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("spp map"),
            contents: bytemuck::cast_slice(&map),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let stats_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("zoneplate stats"),
            contents: bytemuck::cast_slice(&[0u32; 4]),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        });
        // Row tiles: greedy, each within the work and binding budgets.
        let mut tiles = Vec::new();
        let mut r0 = 0;
        while r0 < h {
            let mut r1 = r0 + 1;
            let mut cost = row_cost[r0];
            while r1 < h && r1 - r0 < max_rows && cost + row_cost[r1] <= MAX_SAMPLES_PER_DISPATCH {
                cost += row_cost[r1];
                r1 += 1;
            }
            tiles.push((r0, r1));
            r0 = r1;
        }
        let max_tile = tiles.iter().map(|(a, b)| b - a).max().unwrap_or(1);
        let accum_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("zoneplate accum"),
            size: buffer_size((max_tile * w * 16) as u64),
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        // Chunks of cell rows and sample indices under the loop budget.
        let max_spp = match spec.spp {
            Spp::Uniform(n) => n,
            Spp::Map(m) => m.spp.iter().copied().max().unwrap_or(1),
        };
        let cells_x = (hi - lo + 1) as u64;
        let inner = inner_cost(&spec.filter, spec.pattern, max_spp);
        let chunk_spp = ((LOOP_BUDGET / cells_x).saturating_sub(1) / inner).clamp(1, u64::from(max_spp)) as u32;
        let chunk_rows = (LOOP_BUDGET / (cells_x * (1 + u64::from(chunk_spp) * inner) + 1)).max(1) as i64;
        let mut chunks = Vec::new();
        let mut cy = lo;
        while cy <= hi {
            let cy_hi = (cy + chunk_rows - 1).min(hi);
            let mut s0 = 0;
            while s0 < max_spp {
                let s1 = (s0 + chunk_spp).min(max_spp);
                chunks.push((cy, cy_hi, s0, s1));
                s0 = s1;
            }
            cy = cy_hi + 1;
        }
        let out_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("zoneplate out"),
            size: buffer_size((max_tile * w * 4) as u64),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let t = zp.phase_rate_limbs();
        let mut p = Params {
            width: w as u32,
            height: h as u32,
            row0: 0,
            rows: 0,
            centre_x: zp.centre_fixed.0 as i32,
            centre_y: zp.centre_fixed.1 as i32,
            t0: t[0],
            t1: t[1],
            t2: t[2],
            seed: spec.seed,
            spp,
            margin: map_geom.0,
            map_stride: map_geom.1,
            map_rows: map_geom.2,
            reach_lo: lo as i32,
            reach_hi: hi as i32,
            norm2: kernel_integral(&spec.filter).powi(2) as f32,
            ..kp
        };
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut data = vec![0.0f64; w * h];
        // One uniform slot per chunk, so that a submission can hold many.
        let slot = (std::mem::size_of::<Params>() as u64)
            .next_multiple_of(u64::from(limits.min_uniform_buffer_offset_alignment));
        for &(r0, r1) in &tiles {
            let tile_cost = row_cost[r0..r1].iter().sum::<u64>().max(1);
            // Chunks per submission so that a submission stays within budget.
            let per_submit = ((MAX_SAMPLES_PER_DISPATCH as u128 * chunks.len() as u128 / u128::from(tile_cost))
                as usize)
                .clamp(1, chunks.len());
            for (g, group) in chunks.chunks(per_submit).enumerate() {
                let ub_all = device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("zoneplate params"),
                    size: slot * group.len() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let mut encoder =
                    device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("zoneplate") });
                for (c, &(cy_lo, cy_hi, s0, s1)) in group.iter().enumerate() {
                    let index = g * per_submit + c;
                    p.row0 = r0 as u32;
                    p.rows = (r1 - r0) as u32;
                    p.cy_lo = cy_lo as i32;
                    p.cy_hi = cy_hi as i32;
                    p.s0 = s0;
                    p.s1 = s1;
                    p.flags = u32::from(index == 0) | (u32::from(index + 1 == chunks.len()) << 1);
                    self.ctx.queue.write_buffer(&ub_all, slot * c as u64, bytemuck::bytes_of(&p));
                    let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("zoneplate"),
                        layout: &self.layout,
                        entries: &[
                            wgpu::BindGroupEntry {
                                binding: 0,
                                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                    buffer: &ub_all,
                                    offset: slot * c as u64,
                                    size: wgpu::BufferSize::new(std::mem::size_of::<Params>() as u64),
                                }),
                            },
                            wgpu::BindGroupEntry { binding: 1, resource: map_buf.as_entire_binding() },
                            wgpu::BindGroupEntry { binding: 2, resource: out_buf.as_entire_binding() },
                            wgpu::BindGroupEntry { binding: 3, resource: stats_buf.as_entire_binding() },
                            wgpu::BindGroupEntry { binding: 4, resource: accum_buf.as_entire_binding() },
                        ],
                    });
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("zoneplate"),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(&pipeline);
                    pass.set_bind_group(0, &bind, &[]);
                    pass.dispatch_workgroups((w as u32).div_ceil(8), p.rows.div_ceil(8), 1);
                }
                if (g + 1) * per_submit >= chunks.len() {
                    let px: Vec<f32> = self.ctx.read_buffer(encoder, &out_buf, (r1 - r0) * w)?;
                    for (d, v) in data[r0 * w..r1 * w].iter_mut().zip(px) {
                        *d = f64::from(v);
                    }
                } else {
                    self.ctx.queue.submit([encoder.finish()]);
                    self.ctx.wait()?;
                }
            }
        }
        let encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("zoneplate stats") });
        let st: Vec<u32> = self.ctx.read_buffer(encoder, &stats_buf, 4)?;
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Wgpu { stage: "zone plate", message: e.to_string() });
        }
        Ok((Plane { width: w, height: h, data }, RenderStats { samples, guarded: u64::from(st[0]) }))
    }
}
