//! Host side of `shaders/polar.wgsl`: a polar job in tiles of outputs whose
//! input rectangle fits a binding, each gathered through the edge mode;
//! boxes past the loop budget run as partial sums over strips of the
//! input, added up here in f64 (docs/theory.md, "Polar filters").

use wgpu::util::DeviceExt;

use super::cache::Pipelines;
use super::context::{buffer_size, compute_pipeline, shader_layout, ShaderLayout};
use super::{GpuContext, GpuError, TileLimits, LOOP_BUDGET};
use crate::image::Image;
use crate::plan::{Plan, TapGuard};
use crate::polar::{read, PolarAxis, PolarPlan, RingSums};
use crate::shaders::polar::{Overrides, Params, SOURCE};
use crate::weights::{EdgeMode, GUARD_RATIO};

/// Bytes of one RGBA f32 pixel.
const PIXEL: u64 = 16;

/// Polar pipelines on one device.
pub(crate) struct GpuPolar {
    ctx: GpuContext,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: Pipelines<Overrides>,
}

/// Outputs `[c0, c1) × [r0, r1)` and the input rectangle they read.
#[derive(Debug, Clone, Copy)]
struct Tile {
    cols: (usize, usize),
    rows: (usize, usize),
    rect: [i64; 4],
}

/// What one job shares across its tiles: its device buffers, and the
/// main lobe's radius for anti-ringing.
struct JobBuffers {
    reach: wgpu::Buffer,
    lut: wgpu::Buffer,
    ar_radius: f32,
}

impl GpuPolar {
    pub fn new(ctx: &GpuContext) -> GpuPolar {
        let uniform = Some(std::mem::size_of::<Params>() as u64);
        let ShaderLayout { module, layout, pipeline_layout } =
            shader_layout(&ctx.device, "polar", SOURCE, uniform, &[true, true, true, false]);
        GpuPolar { ctx: ctx.clone(), module, layout, pipeline_layout, pipelines: Pipelines::new() }
    }

    fn pipeline(&self, o: Overrides) -> wgpu::ComputePipeline {
        self.pipelines
            .get(o, || compute_pipeline(&self.ctx.device, &self.pipeline_layout, &self.module, "polar", &o.constants()))
    }

    /// The reaches (columns, then rows), the radial table and the main
    /// lobe's radius of a job, on the device.
    fn job_buffers(&self, pp: &PolarPlan) -> JobBuffers {
        let mut reach: Vec<[u32; 4]> = Vec::with_capacity(pp.x.reaches.len() + pp.y.reaches.len());
        for a in [&pp.x, &pp.y] {
            reach.extend(
                a.reaches
                    .iter()
                    .map(|r| [r.lo as i32 as u32, r.count, (r.d0 as f32).to_bits(), r.centre as i32 as u32]),
            );
        }
        let init = |label, contents: &[u8]| {
            self.ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        JobBuffers {
            reach: init("polar reach", bytemuck::cast_slice(&reach)),
            lut: init("polar lut", bytemuck::cast_slice(&pp.lut())),
            ar_radius: if pp.antiring > 0.0 { pp.main_lobe() as f32 } else { 0.0 },
        }
    }

    /// Runs a polar plan on a host image (premultiplied, linear) and reads
    /// the result back.
    pub fn run(&self, plan: &Plan, src: &Image<f32>, limits: &TileLimits) -> Result<Image<f32>, GpuError> {
        let pp = PolarPlan::new(&plan.spec).map_err(|e| GpuError::Unsupported(e.to_string()))?;
        let guard = super::scanned_guard(plan, src)?;
        let (dw, dh) = plan.spec.dst;
        let bufs = self.job_buffers(&pp);
        let max_px = (limits.max_binding_bytes / PIXEL / 2) as usize;
        let box_taps = |a: &PolarAxis| a.reaches.iter().map(|r| u64::from(r.count)).max().unwrap_or(1);
        let (bx, by) = (box_taps(&pp.x), box_taps(&pp.y));
        let mut out = Image::new(dw, dh);
        let antiring = pp.antiring > 0.0;
        let o = Overrides {
            nonfinite: guard.shader_code(),
            reference: pp.sums_to_one(),
            partial: false,
            antiring,
            ..Overrides::default()
        };
        if bx * by <= LOOP_BUDGET && (bx * by) as usize <= max_px {
            for t in tiles(&pp, (0, dw), (0, dh), None, 1, max_px, limits) {
                let px = self.dispatch(&pp, &bufs, src, &t, o)?;
                for (r, row) in (t.rows.0..t.rows.1).zip(px.chunks(t.cols.1 - t.cols.0)) {
                    out.pixels[r * dw + t.cols.0..r * dw + t.cols.1].copy_from_slice(row);
                }
            }
            return Ok(out);
        }
        self.run_partial(&pp, &bufs, src, bx, guard, max_px, limits).map(|acc| {
            out.pixels = acc;
            out
        })
    }

    /// Boxes too large for one invocation: strips of input rows (and of
    /// columns, where a box is wider than the budget), each dispatched over
    /// the outputs whose boxes meet it, their raw sums added up in f64.
    #[allow(clippy::too_many_arguments)]
    fn run_partial(
        &self,
        pp: &PolarPlan,
        bufs: &JobBuffers,
        src: &Image<f32>,
        bx: u64,
        guard: TapGuard,
        max_px: usize,
        limits: &TileLimits,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        let (dw, dh) = (pp.x.reaches.len(), pp.y.reaches.len());
        let antiring = pp.antiring > 0.0;
        let o = Overrides {
            nonfinite: guard.shader_code(),
            reference: false,
            partial: true,
            antiring,
            ..Overrides::default()
        };
        let stride = if antiring { 6 } else { 2 };
        // A strip of gh rows and gw columns: any box meets at most gw·gh of its pixels.
        let gw = if bx > LOOP_BUDGET { LOOP_BUDGET } else { bx.max(1) } as i64;
        let gh = (LOOP_BUDGET / gw as u64).max(1) as i64;
        let gw = if bx > LOOP_BUDGET { gw } else { (max_px as i64 / gh).max(gw) };
        let (x_lo, x_hi) = pp.x.span(0..dw);
        let (y_lo, y_hi) = pp.y.span(0..dh);
        let mut acc = vec![[0f64; 6]; dw * dh];
        let mut bad = vec![[false; 4]; dw * dh];
        let mut rings = vec![RingSums::default(); if antiring { dw * dh } else { 0 }];
        let mut y = y_lo;
        while y < y_hi {
            let y1 = (y + gh).min(y_hi);
            let rows = meeting(&pp.y, y, y1);
            let mut x = x_lo;
            while x < x_hi {
                let x1 = (x + gw).min(x_hi);
                let cols = meeting(&pp.x, x, x1);
                if cols.0 < cols.1 && rows.0 < rows.1 {
                    for t in tiles(pp, cols, rows, Some([x, y, x1, y1]), stride, max_px, limits) {
                        let px = self.dispatch(pp, bufs, src, &t, o)?;
                        let w = t.cols.1 - t.cols.0;
                        for (k, part) in px.chunks(stride).enumerate() {
                            let i = (t.rows.0 + k / w) * dw + t.cols.0 + k % w;
                            for c in 0..4 {
                                acc[i][c] += f64::from(part[0][c]);
                                bad[i][c] |= !part[0][c].is_finite();
                            }
                            acc[i][4] += f64::from(part[1][0]);
                            acc[i][5] += f64::from(part[1][1]);
                            if antiring {
                                let r = &mut rings[i];
                                for (sum, v) in
                                    [&mut r.hi_w, &mut r.hi_s, &mut r.lo_w, &mut r.lo_s].into_iter().zip(&part[2..6])
                                {
                                    for c in 0..4 {
                                        sum[c] += f64::from(v[c]);
                                    }
                                }
                            }
                        }
                    }
                }
                x = x1;
            }
            y = y1;
        }
        let propagate = guard == TapGuard::Propagate;
        Ok(acc
            .iter()
            .zip(&bad)
            .enumerate()
            .map(|(i, (a, b))| {
                let (rx, ry) = (pp.x.reaches[i % dw], pp.y.reaches[i / dw]);
                let mut v: [f64; 4] = if a[4] > GUARD_RATIO * a[5] && a[4] > 0.0 {
                    std::array::from_fn(|c| a[c] / a[4])
                } else {
                    let p = read(src, pp.edge, rx.centre, ry.centre).unwrap_or([0.0; 4]);
                    p.map(|c| if c.is_finite() { f64::from(c) } else { 0.0 })
                };
                if antiring {
                    v = rings[i].pull(v, pp.antiring);
                }
                std::array::from_fn(|c| if b[c] && propagate { f32::NAN } else { v[c] as f32 })
            })
            .collect())
    }

    /// One tile: gathers its rectangle, dispatches, reads the outputs back
    /// (two vec4 each under PARTIAL, six with anti-ringing).
    fn dispatch(
        &self,
        pp: &PolarPlan,
        bufs: &JobBuffers,
        src: &Image<f32>,
        t: &Tile,
        o: Overrides,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        let d = &self.ctx.device;
        let sb = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("polar source"),
            contents: bytemuck::cast_slice(&gather(src, pp.edge, t.rect)),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let (tw, th) = (t.cols.1 - t.cols.0, t.rows.1 - t.rows.0);
        let n_out = tw
            * th
            * match (o.partial, o.antiring) {
                (false, _) => 1,
                (true, false) => 2,
                (true, true) => 6,
            };
        let db = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("polar output"),
            size: buffer_size(n_out as u64 * PIXEL),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let rows = (t.rect[3] - t.rect[1]) as u32;
        let pass = self.bind(
            pp,
            bufs,
            t,
            o,
            (sb.as_entire_buffer_binding(), db.as_entire_buffer_binding()),
            Placement::rectangle(rows),
        );
        let mut encoder = d.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("polar") });
        pass.record(&mut encoder);
        let flat: Vec<f32> = self.ctx.read_buffer(encoder, &db, n_out * 4)?;
        Ok(flat.chunks_exact(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
    }

    /// The pass of tile `t` over `src` (its rectangle) into `dst`.
    fn bind(
        &self,
        pp: &PolarPlan,
        bufs: &JobBuffers,
        t: &Tile,
        o: Overrides,
        (src, dst): (wgpu::BufferBinding<'_>, wgpu::BufferBinding<'_>),
        place: Placement,
    ) -> PolarPass {
        let [x0, y0, x1, y1] = t.rect;
        let (tw, th) = (t.cols.1 - t.cols.0, t.rows.1 - t.rows.0);
        let r = pp.radius();
        let last = (crate::polar::LUT_ENTRIES - 1) as u32;
        let p = Params {
            src_width: (x1 - x0) as u32,
            src_rows: (y1 - y0) as u32,
            dst_width: tw as u32,
            dst_rows: th as u32,
            rect_x: x0 as i32,
            rect_y: y0 as i32,
            col0: t.cols.0 as u32,
            row0: t.rows.0 as u32,
            rows_at: pp.x.reaches.len() as u32,
            lut_last: last,
            radius: r as f32,
            lut_scale: (f64::from(last) / r) as f32,
            inv_sx: (1.0 / pp.x.scale) as f32,
            inv_sy: (1.0 / pp.y.scale) as f32,
            guard: GUARD_RATIO as f32,
            antiring: pp.antiring as f32,
            ar_radius: bufs.ar_radius,
            img_rows: place.img_rows,
            src_origin: place.src_origin,
            dst_base: place.dst_base,
        };
        let d = &self.ctx.device;
        let ub = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("polar params"),
            contents: bytemuck::bytes_of(&p),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("polar"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: bufs.reach.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: bufs.lut.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Buffer(src) },
                wgpu::BindGroupEntry { binding: 4, resource: wgpu::BindingResource::Buffer(dst) },
            ],
        });
        PolarPass {
            pipeline: self.pipeline(o),
            bind,
            groups: ((tw as u32).div_ceil(8), (th as u32).div_ceil(8)),
            buffers: vec![ub, bufs.reach.clone(), bufs.lut.clone()],
        }
    }

    /// A polar job over a device-resident RGBA f32 buffer of the plan's
    /// source size, written into `dst` (its output size), with the edge
    /// mode mapped in the shader: one pass per band of output rows, each
    /// binding the source rows its footprints reach and its own output
    /// rows, so that the images may exceed one binding. `guard` is what
    /// its taps do about NaN and infinity. Footprints past one invocation's
    /// loop budget are for [`run`](Self::run), which sums them in strips.
    pub fn prepare(
        &self,
        plan: &Plan,
        (src, dst): (&wgpu::Buffer, &wgpu::Buffer),
        guard: TapGuard,
        limits: &TileLimits,
    ) -> Result<Vec<PolarPass>, GpuError> {
        let pp = PolarPlan::new(&plan.spec).map_err(|e| GpuError::Unsupported(e.to_string()))?;
        let (sw, sh) = plan.spec.src;
        let (dw, dh) = plan.spec.dst;
        for (what, buf, px) in [("source", src, sw * sh), ("output", dst, dw * dh)] {
            if buf.size() < px as u64 * PIXEL {
                return Err(GpuError::Unsupported(format!(
                    "the {what} buffer holds {} bytes; the plan's {what} needs {} (RGBA f32)",
                    buf.size(),
                    px as u64 * PIXEL
                )));
            }
        }
        let box_taps = |a: &PolarAxis| a.reaches.iter().map(|r| u64::from(r.count)).max().unwrap_or(1);
        let taps = box_taps(&pp.x) * box_taps(&pp.y);
        if taps > LOOP_BUDGET {
            return Err(GpuError::TooLarge(format!(
                "the polar footprints reach {taps} input pixels, past one invocation's budget of \
                 {LOOP_BUDGET}: run() sums them in strips"
            )));
        }
        if (dw as u64).div_ceil(8) > u64::from(limits.max_groups) {
            return Err(GpuError::TooLarge(format!("an output row of {dw} pixels exceeds the dispatch limit")));
        }
        let zero = pp.edge == EdgeMode::Zero;
        let o = Overrides {
            edge: pp.edge.shader_code(),
            nonfinite: guard.shader_code(),
            reference: pp.sums_to_one(),
            partial: false,
            antiring: pp.antiring > 0.0,
            zero,
        };
        let align = u64::from(self.ctx.device.limits().min_storage_buffer_offset_alignment);
        let bufs = self.job_buffers(&pp);
        let mut passes = Vec::new();
        for band in bands(&pp, (sw, sh), align, limits)? {
            let t = Tile { cols: (0, dw), rows: band.rows, rect: [0, 0, sw as i64, sh as i64] };
            let place = Placement {
                img_rows: sh as u32,
                src_origin: -((band.src.0 / PIXEL) as i64) as i32,
                dst_base: (band.dst.1 / PIXEL) as u32,
            };
            let windows = (window(src, band.src), window(dst, (band.dst.0, dst_end(&band, dw))));
            passes.push(self.bind(&pp, &bufs, &t, o, windows, place));
        }
        Ok(passes)
    }
}

/// Where a pass's tile lies in the buffers it binds: for a gathered
/// rectangle, all zero but `img_rows` (its rows).
#[derive(Debug, Clone, Copy)]
struct Placement {
    img_rows: u32,
    src_origin: i32,
    dst_base: u32,
}

impl Placement {
    fn rectangle(rows: u32) -> Placement {
        Placement { img_rows: rows, src_origin: 0, dst_base: 0 }
    }
}

/// A band of output rows of a device-resident job: its rows, the source
/// window it binds (aligned start, end, in bytes) and its output window
/// (aligned start, the bytes from there to its first output).
struct Band {
    rows: (usize, usize),
    src: (u64, u64),
    dst: (u64, u64),
}

fn dst_end(b: &Band, dw: usize) -> u64 {
    b.dst.0 + b.dst.1 + ((b.rows.1 - b.rows.0) * dw) as u64 * PIXEL
}

fn window(buffer: &wgpu::Buffer, (start, end): (u64, u64)) -> wgpu::BufferBinding<'_> {
    wgpu::BufferBinding { buffer, offset: start, size: std::num::NonZeroU64::new(end - start) }
}

/// Splits a device-resident job's output rows into bands whose source rows
/// (those their footprints read, after edge mapping) and outputs each fit
/// one binding, halving a band that does not.
fn bands(pp: &PolarPlan, (sw, sh): (usize, usize), align: u64, l: &TileLimits) -> Result<Vec<Band>, GpuError> {
    let dw = pp.x.reaches.len();
    let row_bytes = sw as u64 * PIXEL;
    let mut out = Vec::new();
    let mut todo = vec![(0, pp.y.reaches.len())];
    while let Some((r0, r1)) = todo.pop() {
        let (y0, y1) = pp.y.span(r0..r1);
        let (a, b) = source_rows(pp.edge, y0, y1, sh as i64);
        let s0 = a as u64 * row_bytes;
        let src = (s0 - s0 % align, (b as u64 * row_bytes).max(s0 - s0 % align + PIXEL));
        let d0 = (r0 * dw) as u64 * PIXEL;
        let dst = (d0 - d0 % align, d0 % align);
        let band = Band { rows: (r0, r1), src, dst };
        let fits = src.1 - src.0 <= l.max_binding_bytes
            && dst_end(&band, dw) - dst.0 <= l.max_binding_bytes
            && ((r1 - r0) as u64).div_ceil(8) <= u64::from(l.max_groups);
        if fits {
            out.push(band);
        } else if r1 - r0 > 1 {
            let m = r0 + (r1 - r0) / 2;
            todo.push((m, r1));
            todo.push((r0, m));
        } else {
            return Err(GpuError::TooLarge(format!(
                "output row {r0} of the polar job reads source rows {a}..{b} ({} bytes), past one binding \
                 of {} bytes{}: run() tiles it from a host image",
                src.1 - src.0,
                l.max_binding_bytes,
                if pp.edge == EdgeMode::Wrap { " (wrap edges reach the far side)" } else { "" }
            )));
        }
    }
    Ok(out)
}

/// The source rows `[a, b)` that input rows `[y0, y1)` read under `edge`.
fn source_rows(edge: EdgeMode, y0: i64, y1: i64, h: i64) -> (i64, i64) {
    if edge == EdgeMode::Zero || (y0 >= 0 && y1 <= h) {
        let (a, b) = (y0.clamp(0, h), y1.clamp(0, h));
        return (a, b.max(a));
    }
    let (mut a, mut b) = (h, 0);
    for y in y0..y1 {
        let m = edge.map(y, h);
        a = a.min(m);
        b = b.max(m + 1);
    }
    (a, b.max(a))
}

/// A polar pass bound to its buffers, ready to record.
#[derive(Debug)]
pub(crate) struct PolarPass {
    pub pipeline: wgpu::ComputePipeline,
    pub bind: wgpu::BindGroup,
    pub groups: (u32, u32),
    /// What the bind group reads, kept alive with it.
    pub buffers: Vec<wgpu::Buffer>,
}

impl PolarPass {
    /// Records the dispatch into `encoder`.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("polar"), timestamp_writes: None });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind, &[]);
        pass.dispatch_workgroups(self.groups.0, self.groups.1, 1);
    }
}

/// Input rectangle `[x0, y0, x1, y1]` (indices before edge mapping), row
/// by row (a row inside the image is one copy).
fn gather(src: &Image<f32>, edge: EdgeMode, [x0, y0, x1, y1]: [i64; 4]) -> Vec<[f32; 4]> {
    let (w, h) = (src.width as i64, src.height as i64);
    let mut rect = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    for y in y0..y1 {
        let my = edge.map(y, h);
        if !(0..h).contains(&my) {
            rect.resize(rect.len() + (x1 - x0) as usize, [0.0; 4]);
        } else {
            let row = &src.pixels[(my * w) as usize..((my + 1) * w) as usize];
            super::host_copy::gather_line(&mut rect, row, x0, x1, edge, w as usize);
        }
    }
    rect
}

/// The outputs whose reach on `axis` meets input indices `[a, b)`: reaches
/// never move back, so they are one run.
fn meeting(axis: &PolarAxis, a: i64, b: i64) -> (usize, usize) {
    let r = &axis.reaches;
    let first = r.partition_point(|r| r.lo + i64::from(r.count) <= a);
    let last = r.partition_point(|r| r.lo < b);
    (first, last.max(first))
}

/// Splits outputs `cols × rows` into tiles whose input rectangle (their
/// boxes' union, within `clip`) fits `max_px` pixels and output (`stride`
/// vec4 each) twice that, whose work fits the submission budget and whose
/// groups fit the dispatch limit, halving the longer side.
fn tiles(
    pp: &PolarPlan,
    cols: (usize, usize),
    rows: (usize, usize),
    clip: Option<[i64; 4]>,
    stride: usize,
    max_px: usize,
    l: &TileLimits,
) -> Vec<Tile> {
    let [cx0, cy0, cx1, cy1] = clip.unwrap_or([i64::MIN, i64::MIN, i64::MAX, i64::MAX]);
    let mut out = Vec::new();
    let mut todo = vec![(cols, rows)];
    while let Some((c, r)) = todo.pop() {
        let (x0, x1) = pp.x.span(c.0..c.1);
        let (y0, y1) = pp.y.span(r.0..r.1);
        let (x0, x1, y0, y1) = (x0.max(cx0), x1.min(cx1), y0.max(cy0), y1.min(cy1));
        let (tw, th) = (c.1 - c.0, r.1 - r.0);
        let area = ((x1 - x0) * (y1 - y0)) as usize;
        let taps: u64 = pp.x.reaches[c.0..c.1].iter().map(|r| u64::from(r.count)).sum::<u64>()
            * pp.y.reaches[r.0..r.1].iter().map(|r| u64::from(r.count)).sum::<u64>();
        let groups_ok =
            (tw as u64).div_ceil(8) <= u64::from(l.max_groups) && (th as u64).div_ceil(8) <= u64::from(l.max_groups);
        let fits = area <= max_px && tw * th * stride <= 2 * max_px && taps <= l.max_work && groups_ok;
        if fits || (tw == 1 && th == 1) {
            out.push(Tile { cols: c, rows: r, rect: [x0, y0, x1, y1] });
        } else if tw >= th {
            let m = c.0 + tw / 2;
            todo.push(((m, c.1), r));
            todo.push(((c.0, m), r));
        } else {
            let m = r.0 + th / 2;
            todo.push((c, (m, r.1)));
            todo.push((c, (r.0, m)));
        }
    }
    out
}
