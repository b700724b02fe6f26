//! A job's dispatches: which passes a plan runs, in which kernels and row
//! bands, bound to which windows of which buffers.

use super::kernel::{Kernel, Key};
use super::tables::{
    block_span, blocks_have_references, input_rows, schedule_table, table_width, whole_blocks, MAX_SPAN,
};
use super::{Conv, ImagePasses, Params, TableKind, BAND_ALIGN, WG};
use crate::fused::{Schedule, SEGMENT_ROWS};
use crate::gpu::cache::Pending;
use crate::gpu::limits::TileLimits;
use crate::gpu::GpuError;
use crate::pixel::{Depth, Layout};
use crate::plan::{PassOrder, Plan, TapGuard};
use crate::weights::WeightTable;

/// What a job's first pass reads.
#[derive(Debug, Clone, Copy)]
pub(super) enum Input<'a> {
    /// A source texture of working values.
    Texture(&'a wgpu::Texture),
    /// A stored image's bytes in an `Rgba32Uint` texture
    /// ([`super::raw_size`]), in this layout.
    Raw(&'a wgpu::Texture, Layout),
    /// Working values in a storage buffer, rows this many pixels apart.
    Buffer(&'a wgpu::Buffer, usize),
}

/// One recorded step of a job.
#[derive(Debug)]
pub(super) enum Step {
    Dispatch { pipeline: Pending, bind: wgpu::BindGroup, groups: (u32, u32), work: u64, name: &'static str },
    Copy { buffer: wgpu::Buffer, stride_bytes: u32, texture: wgpu::Texture },
}

/// A job bound to device resources: the source texture in, `out` written.
/// [`ImageJob::encode`] records it; the caller submits.
#[derive(Debug)]
pub struct ImageJob {
    steps: Vec<Step>,
    /// The result: `width × height` pixels, row-major, rows
    /// [`stride`](Self::stride) pixels apart (16 bytes per pixel for
    /// working values, the layout's for stored ones).
    pub out: wgpu::Buffer,
    /// Output size.
    pub size: (usize, usize),
    /// Pixels from one row of `out` to the next: the width, or for stored
    /// values the width rounded up to a multiple of 4.
    pub stride: usize,
    /// The stored layout of `out`; `None` for working values.
    pub dst: Option<Layout>,
    pub(super) keep: Vec<wgpu::Buffer>,
    pub(super) textures: Vec<wgpu::Texture>,
}

impl ImageJob {
    /// The job once every pipeline it dispatches is built.
    fn resolved(self) -> Result<ImageJob, GpuError> {
        for step in &self.steps {
            if let Step::Dispatch { pipeline, .. } = step {
                pipeline.wait()?;
            }
        }
        Ok(self)
    }

    /// Records every pass and copy of the job into `encoder`, in order.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        self.encode_split(encoder, u64::MAX, |_| {});
    }

    /// The job's steps in order, by name: `pass_h`, `pass_v` or, fused,
    /// `pass_hv` (one per row band) and `copy` (a buffer copied into a
    /// texture for the next pass, where that pass's windows would not fit
    /// one binding).
    pub fn step_names(&self) -> Vec<&'static str> {
        self.steps
            .iter()
            .map(|s| match s {
                Step::Dispatch { name, .. } => *name,
                Step::Copy { .. } => "copy",
            })
            .collect()
    }

    /// Records step `i` alone (see [`step_names`](Self::step_names)), so
    /// that a caller can time each step between timestamp markers.
    pub fn encode_step(&self, i: usize, encoder: &mut wgpu::CommandEncoder) {
        record(&self.steps[i], encoder);
    }

    /// Records the job, handing a full encoder to `submit` whenever the
    /// recorded work passes `max_work` tap evaluations (watchdogs).
    pub(super) fn encode_split(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        max_work: u64,
        mut submit: impl FnMut(&mut wgpu::CommandEncoder),
    ) {
        let mut work = 0u64;
        for step in &self.steps {
            if let Step::Dispatch { work: w, .. } = step {
                if work > 0 && work + w > max_work {
                    submit(encoder);
                    work = 0;
                }
                work += w;
            }
            record(step, encoder);
        }
    }
}

pub(super) fn record(step: &Step, encoder: &mut wgpu::CommandEncoder) {
    match step {
        Step::Dispatch { pipeline, bind, groups, .. } => {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("resample_image"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline.ready().expect("jobs are resolved before they are handed out"));
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(groups.0, groups.1, 1);
        }
        Step::Copy { buffer, stride_bytes, texture } => {
            encoder.copy_buffer_to_texture(
                wgpu::TexelCopyBufferInfo {
                    buffer,
                    layout: wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(*stride_bytes),
                        rows_per_image: None,
                    },
                },
                texture.as_image_copy(),
                texture.size(),
            );
        }
    }
}

impl ImagePasses {
    /// The passes a plan runs, in order (an identity plan runs none).
    fn passes(plan: &Plan) -> Vec<bool> {
        let order = match plan.order {
            PassOrder::HorizontalFirst => [false, true],
            PassOrder::VerticalFirst => [true, false],
        };
        order.into_iter().filter(|&v| if v { plan.run_v } else { plan.run_h }).collect()
    }

    /// Output rows per band for rows of `stride_bytes`: a multiple of
    /// [`BAND_ALIGN`] whose window fits one binding.
    fn band_rows(limits: &TileLimits, stride_bytes: u64, rows: usize) -> Option<usize> {
        // Whole 16-byte elements: windows are rounded up to them.
        let max = (limits.max_binding_bytes / 16 * 16 / stride_bytes.max(1)) as usize;
        if max >= rows {
            return Some(rows);
        }
        let aligned = max / BAND_ALIGN * BAND_ALIGN;
        (aligned > 0).then_some(aligned)
    }

    /// [`band_rows`](Self::band_rows), further cut so that one band does at
    /// most `limits.max_work` tap evaluations (at least [`BAND_ALIGN`] rows):
    /// each band is a dispatch, and submissions split between them.
    fn band_rows_for_work(limits: &TileLimits, stride_bytes: u64, rows: usize, per_row: u64) -> Option<usize> {
        let bytes = Self::band_rows(limits, stride_bytes, rows)?;
        let work = (limits.max_work / per_row.max(1)) as usize / BAND_ALIGN * BAND_ALIGN;
        Some(if work >= rows { bytes } else { bytes.min(work.max(BAND_ALIGN)) })
    }

    /// Whether this path takes the plan on this device (with `limits`).
    pub fn fits(&self, plan: &Plan, limits: &TileLimits) -> bool {
        let l = self.ctx.device.limits();
        let dim = l.max_texture_dimension_2d as usize;
        let (sw, sh) = plan.spec.src;
        let (dw, dh) = plan.spec.dst;
        let mid = match plan.order {
            PassOrder::HorizontalFirst => (dw, sh),
            PassOrder::VerticalFirst => (sw, dh),
        };
        let tex_ok = |(w, h): (usize, usize)| w >= 1 && h >= 1 && w <= dim && h <= dim;
        let table_ok =
            |t: &WeightTable| t.max_taps() as u64 <= crate::gpu::LOOP_BUDGET && tex_ok((table_width(t), t.rows.len()));
        let buf_ok = |(w, h): (usize, usize), bpp: u64| {
            let stride = padded_stride(w, bpp) as u64 * bpp;
            stride * h as u64 <= l.max_buffer_size
                && Self::band_rows(limits, stride, h).is_some()
                && (w as u64).div_ceil(u64::from(WG)) <= u64::from(limits.max_groups)
        };
        let upload = padded_stride(sw, 16) as u64 * 16 * sh as u64;
        tex_ok((sw, sh))
            && upload <= l.max_buffer_size
            && tex_ok(mid)
            && tex_ok((dw, dh))
            && table_ok(&plan.h)
            && table_ok(&plan.v)
            && buf_ok(mid, 16)
            && buf_ok((dw, dh), 16)
            && limits.max_groups >= BAND_ALIGN as u32
    }

    /// Binds a plan to `src` (a texture of the plan's source size,
    /// `Rgba32Float` with `STORAGE_BINDING`, or `Rgba32Uint` holding stored
    /// RGBA8 rows as [`source_texture`](Self::source_texture) makes it).
    /// The caller checked [`fits`](Self::fits).
    pub(crate) fn prepare(
        &self,
        plan: &Plan,
        src: &wgpu::Texture,
        dst: Option<Layout>,
        conv: Conv,
        nonfinite: TapGuard,
        limits: &TileLimits,
    ) -> Result<ImageJob, GpuError> {
        let input = match src.format() {
            wgpu::TextureFormat::Rgba32Uint => Input::Raw(src, Layout::RGBA8),
            _ => Input::Texture(src),
        };
        self.prepare_input(plan, input, dst, conv, nonfinite, limits)
    }

    /// [`prepare`](Self::prepare) from working values in a storage buffer
    /// of the plan's source size, rows `stride` pixels apart.
    pub(crate) fn prepare_from_buffer(
        &self,
        plan: &Plan,
        (src, stride): (&wgpu::Buffer, usize),
        dst: Option<Layout>,
        conv: Conv,
        nonfinite: TapGuard,
        limits: &TileLimits,
    ) -> Result<ImageJob, GpuError> {
        self.prepare_input(plan, Input::Buffer(src, stride), dst, conv, nonfinite, limits)
    }

    /// [`prepare`](Self::prepare) from `src`.
    pub(super) fn prepare_input(
        &self,
        plan: &Plan,
        src: Input<'_>,
        dst: Option<Layout>,
        conv: Conv,
        nonfinite: TapGuard,
        limits: &TileLimits,
    ) -> Result<ImageJob, GpuError> {
        let passes = Self::passes(plan);
        if passes.is_empty() {
            return Err(GpuError::Unsupported("an identity plan has no passes".into()));
        }
        if let Some(job) = self.prepare_fused(plan, src, dst, conv, nonfinite, limits) {
            return job.resolved();
        }
        let src_layout = match src {
            Input::Raw(_, l) => Some(l),
            _ => None,
        };
        let (dw, dh) = plan.spec.dst;
        let mut steps = Vec::new();
        let mut keep = Vec::new();
        let mut textures = Vec::new();
        // What the next pass reads: a texture, or the previous pass's
        // output (buffer, its row stride in pixels), which the job keeps
        // unless the caller owns it (an upload buffer).
        let (mut input, mut prev, mut prev_owned) = match src {
            Input::Texture(t) | Input::Raw(t, _) => (t.clone(), None, false),
            Input::Buffer(b, stride) => (self.dummy_f32.clone(), Some((b.clone(), stride)), false),
        };
        let (mut w, mut h) = plan.spec.src;
        let mut out = None;
        let mut out_stride = dw;
        for (k, &vertical) in passes.iter().enumerate() {
            let last = k + 1 == passes.len();
            let table = if vertical { &plan.v } else { &plan.h };
            let (nw, nh) = if vertical { (w, dh) } else { (dw, h) };
            // Only the source texture holds stored values; buffers hold
            // working values.
            let in_raw = src_layout.filter(|_| k == 0);
            let nf = if in_raw.is_some_and(|l| l.depth != Depth::F32) { TapGuard::Unneeded } else { nonfinite };
            // The exact span (with the reach off, rounding it up would cost
            // loads and multiply-adds of zero weights in every block).
            let span = block_span(table);
            // A job that sums from a reference runs blocks only where each
            // has a pixel that all its outputs read.
            let local = !self.sums_from_reference(table, dst) || blocks_have_references(table);
            let block = (nf == TapGuard::Unneeded && span <= MAX_SPAN && local).then(|| self.block_shape(table, span));
            // A last pass of blocks along rows stores stored values itself;
            // any other is followed by pass_pack, reading its working values.
            let store_raw = dst.filter(|_| last && !vertical && block.is_some());
            let packed_after = last && dst.is_some() && store_raw.is_none();
            let bpp = store_raw.map_or(16, |l| l.bytes_per_pixel() as u64);
            // Intermediate rows are padded to 256 bytes: the windows a next
            // pass binds then start on aligned offsets, and the copy into a
            // texture (where a window would not fit) needs it too. Stored
            // rows hold whole blocks of four.
            let stride = match (last, store_raw) {
                (_, Some(_)) => nw.next_multiple_of(4),
                (true, None) if !packed_after => nw,
                _ => padded_stride(nw, bpp),
            };
            let stride_bytes = stride as u64 * bpp;
            let result = last && !packed_after;
            let label = if result { "resample_image dst" } else { "resample_image mid" };
            let buffer = self.out_buffer(label, stride_bytes * nh as u64, result);
            let taps = table.max_taps().max(1) as u64;
            let band = Self::band_rows_for_work(limits, stride_bytes, nh, nw as u64 * taps)
                .ok_or_else(|| GpuError::TooLarge("one output row is larger than one storage binding".into()))?;
            let edge = plan.spec.edge;
            let rows_read = |r0: usize, rows: usize| input_rows(table, edge, vertical, block.is_some(), h, r0, rows);
            // A second pass reads the first one's buffer in place when each
            // band's window of input rows fits one binding (bands shrink to
            // make it fit); else the buffer is copied into a texture.
            let direct = prev
                .as_ref()
                .and_then(|(_, in_stride)| shrink_band(band, nh, *in_stride as u64 * 16, limits, rows_read));
            if let (Some((mid, in_stride)), None) = (&prev, direct) {
                let tex = self.pool.lock().unwrap_or_else(|p| p.into_inner()).texture(
                    &self.ctx.device,
                    "resample_image mid",
                    (w, h),
                    wgpu::TextureFormat::Rgba32Float,
                );
                textures.push(tex.clone());
                steps.push(Step::Copy {
                    buffer: mid.clone(),
                    stride_bytes: (*in_stride * 16) as u32,
                    texture: tex.clone(),
                });
                input = tex;
            }
            let band = direct.unwrap_or(band);
            let src_buf = direct.and(prev.as_ref());
            let kernel = match block {
                None => Kernel::PerOutput { vertical },
                Some(shape) => Kernel::Blocks { vertical, shape, whole_blocks: !vertical && whole_blocks(nw, stride) },
            };
            let key = Key {
                kernel,
                edge: plan.spec.edge,
                nonfinite: nf,
                src: in_raw,
                src_buf: src_buf.is_some(),
                dst: store_raw,
                conv: conv.part(in_raw.is_some(), store_raw.is_some()),
                reference: self.sums_from_reference(table, dst),
            };
            let pipeline = self.pipeline(key);
            let table_tex = self.table(table, if block.is_some() { TableKind::Block } else { TableKind::Output });
            let table_view = table_tex.create_view(&Default::default());
            let src_views = self.source_views(src_buf.is_none().then_some(&input));
            for r0 in (0..nh).step_by(band) {
                let rows = band.min(nh - r0);
                let p = Params::band(nw, rows, r0, stride, (w, h));
                let (bind, ub) = self.bind_group(
                    p,
                    [&table_view, &table_view],
                    &src_views,
                    window(&buffer, r0, rows, stride_bytes),
                    store_raw.is_some(),
                    src_buf.map(|(mid, in_stride)| (mid, *in_stride, rows_read(r0, rows))),
                );
                let (nw32, rows32) = (nw as u32, rows as u32);
                let groups = match (vertical, block) {
                    (_, None) => (nw32.div_ceil(WG), rows32),
                    (false, Some(b)) => (nw32.div_ceil(4).div_ceil(WG), rows32.div_ceil(b.repeat)),
                    (true, Some(b)) => (nw32.div_ceil(b.repeat).div_ceil(WG), rows32.div_ceil(4)),
                };
                steps.push(Step::Dispatch {
                    pipeline: pipeline.clone(),
                    bind,
                    groups,
                    work: (nw * rows) as u64 * taps,
                    name: if vertical { "pass_v" } else { "pass_h" },
                });
                keep.push(ub);
            }
            if let (Some((mid, _)), true) = (prev.take(), prev_owned) {
                keep.push(mid);
            }
            if packed_after {
                let layout = dst.expect("packed_after implies a stored output");
                let (packed, packed_stride) =
                    self.pack(&mut steps, &mut keep, plan, (&buffer, stride), layout, conv, limits)?;
                keep.push(buffer);
                out = Some(packed);
                out_stride = packed_stride;
            } else if last {
                out = Some(buffer);
                out_stride = stride;
            } else {
                prev = Some((buffer, stride));
                prev_owned = true;
            }
            (w, h) = (nw, nh);
        }
        let out = out.ok_or_else(|| GpuError::Unsupported("no pass ran".into()))?;
        ImageJob { steps, out, size: (dw, dh), stride: out_stride, dst, keep, textures }.resolved()
    }

    /// Appends pass_pack's dispatches: the working values in `src` (rows
    /// `stride` pixels apart, padded) to stored `layout` in a new result
    /// buffer, returned with its row stride in pixels.
    #[allow(clippy::too_many_arguments)]
    fn pack(
        &self,
        steps: &mut Vec<Step>,
        keep: &mut Vec<wgpu::Buffer>,
        plan: &Plan,
        (src, src_stride): (&wgpu::Buffer, usize),
        layout: Layout,
        conv: Conv,
        limits: &TileLimits,
    ) -> Result<(wgpu::Buffer, usize), GpuError> {
        let (dw, dh) = plan.spec.dst;
        let stride = dw.next_multiple_of(4);
        let stride_bytes = (stride * layout.bytes_per_pixel()) as u64;
        let out = self.out_buffer("resample_image dst", stride_bytes * dh as u64, true);
        // The working rows are the wider: a band whose window of them fits
        // one binding fits the stored one too.
        let band = Self::band_rows(limits, src_stride as u64 * 16, dh)
            .ok_or_else(|| GpuError::TooLarge("one output row is larger than one storage binding".into()))?;
        let key = Key {
            kernel: Kernel::Pack,
            edge: plan.spec.edge,
            nonfinite: TapGuard::Unneeded,
            src: None,
            src_buf: true,
            dst: Some(layout),
            conv: conv.part(false, true),
            reference: false,
        };
        let pipeline = self.pipeline(key);
        let table = self.dummy_raw.create_view(&Default::default());
        let src_views = self.source_views(None);
        for r0 in (0..dh).step_by(band) {
            let rows = band.min(dh - r0);
            let (bind, ub) = self.bind_group(
                Params::band(dw, rows, r0, stride, (dw, dh)),
                [&table, &table],
                &src_views,
                window(&out, r0, rows, stride_bytes),
                true,
                Some((src, src_stride, (r0, r0 + rows))),
            );
            steps.push(Step::Dispatch {
                pipeline: pipeline.clone(),
                bind,
                groups: ((dw as u32).div_ceil(4).div_ceil(WG), rows as u32),
                work: (dw * rows) as u64,
                name: "pass_pack",
            });
            keep.push(ub);
        }
        Ok((out, stride))
    }

    /// The plan as one fused dispatch per band (`pass_hv`), where fusing is
    /// on and the job allows it: both passes, horizontal first, no NaN or
    /// infinity to honour (the block kernels' promise), a horizontal block
    /// span and a vertical schedule within the shader's limits, and a
    /// source texture (reading a buffer in place costs the fused kernel more
    /// than a copy into a texture: docs/performance.md). `None` runs it as
    /// two passes.
    fn prepare_fused(
        &self,
        plan: &Plan,
        src: Input<'_>,
        dst: Option<Layout>,
        conv: Conv,
        nonfinite: TapGuard,
        limits: &TileLimits,
    ) -> Option<ImageJob> {
        let (src, in_raw) = match src {
            Input::Texture(t) => (t, None),
            Input::Raw(t, l) => (t, Some(l)),
            Input::Buffer(..) => return None,
        };
        let nonfinite = if in_raw.is_some_and(|l| l.depth != Depth::F32) { TapGuard::Unneeded } else { nonfinite };
        let schedule = self.fused_schedule(plan, nonfinite, dst)?;
        // Both axes' sums run from a reference, or neither's.
        let reference = self.sums_from_reference(&plan.h, dst) && self.sums_from_reference(&plan.v, dst);
        let span = block_span(&plan.h);
        let (dw, dh) = plan.spec.dst;
        let bpp = dst.map_or(16, |l| l.bytes_per_pixel() as u64);
        let stride = if dst.is_some() { dw.next_multiple_of(4) } else { dw };
        let stride_bytes = stride as u64 * bpp;
        // Work per output row: the horizontal filter of its share of the
        // steps, and its vertical taps.
        let per_row = (schedule.rows.len() * dw * plan.h.max_taps()).div_ceil(dh) + dw * plan.v.max_taps();
        let band = Self::band_rows_for_work(limits, stride_bytes, dh, per_row as u64)?;
        let out = self.out_buffer("resample_image dst", stride_bytes * dh as u64, true);
        let shape = self.block_shape(&plan.h, span);
        let kernel = Kernel::Fused {
            shape,
            slots: schedule.slots as u32,
            one_finish: schedule.finish.iter().all(|&f| f <= 1),
            row_sync: self.tuning.row_sync.applies(in_raw.is_some_and(|l| l.depth == Depth::U8)),
            whole_blocks: whole_blocks(dw, stride),
        };
        let key = Key {
            kernel,
            edge: plan.spec.edge,
            nonfinite: TapGuard::Unneeded,
            src: in_raw,
            src_buf: false,
            dst,
            conv: conv.part(in_raw.is_some(), dst.is_some()),
            reference,
        };
        let pipeline = self.pipeline(key);
        let h_view = self.table(&plan.h, TableKind::Block).create_view(&Default::default());
        let kind = if reference { TableKind::TelescopedSchedule } else { TableKind::Schedule };
        let s_view =
            self.table_with(&plan.v, kind, || schedule_table(&schedule, reference)).create_view(&Default::default());
        let src_views = self.source_views(Some(src));
        let mut steps = Vec::new();
        let mut keep = Vec::new();
        let blocks = (dw as u32).div_ceil(4);
        for r0 in (0..dh).step_by(band) {
            let rows = band.min(dh - r0);
            let (bind, ub) = self.bind_group(
                Params::band(dw, rows, r0, stride, plan.spec.src),
                [&h_view, &s_view],
                &src_views,
                window(&out, r0, rows, stride_bytes),
                dst.is_some(),
                None,
            );
            steps.push(Step::Dispatch {
                pipeline: pipeline.clone(),
                bind,
                groups: (blocks.div_ceil(WG), (rows as u32).div_ceil(SEGMENT_ROWS as u32)),
                work: (rows * per_row) as u64,
                name: "pass_hv",
            });
            keep.push(ub);
        }
        Some(ImageJob { steps, out, size: (dw, dh), stride, dst, keep, textures: Vec::new() })
    }

    /// Whether a pass over `table` in a job whose output is `dst` (`None`:
    /// working values) sums from a reference pixel (the shader's
    /// `REFERENCE`): where the table's rows sum to 1, for f32 outputs. A
    /// quantised output cannot show the few ulp a plain sum is off by on a
    /// flat region (a code k/255 or k/65535 comes back k), and integer
    /// input never nears f32's limit, so 8- and 16-bit jobs leave out the
    /// subtraction per tap (docs/performance.md, "2026-12-24").
    fn sums_from_reference(&self, table: &WeightTable, dst: Option<Layout>) -> bool {
        self.tuning.reference && table.sums_to_one() && dst.is_none_or(|l| l.depth == Depth::F32)
    }

    /// The fused kernel's schedule where fusing is on and the plan allows
    /// it from a source whose taps need `nonfinite` (integer sources need
    /// no guard): both passes, horizontal first, no NaN or infinity to
    /// honour, blocks, slots, table and loop trips within the shader's and
    /// the device's limits. `None` where the plan runs as two passes.
    pub(super) fn fused_schedule(&self, plan: &Plan, nonfinite: TapGuard, dst: Option<Layout>) -> Option<Schedule> {
        // Sums from a reference need a common tap in every horizontal block
        // (the vertical ones telescope), and both tables or neither.
        let (h, v) = (self.sums_from_reference(&plan.h, dst), self.sums_from_reference(&plan.v, dst));
        let eligible = self.fusable
            && self.tuning.fuse
            && h == v
            && (!h || blocks_have_references(&plan.h))
            && plan.run_h
            && plan.run_v
            && plan.order == PassOrder::HorizontalFirst
            && nonfinite == TapGuard::Unneeded
            && block_span(&plan.h) <= MAX_SPAN;
        if !eligible {
            return None;
        }
        let schedule = Schedule::for_pass_hv(&plan.v)?;
        let dim = self.ctx.device.limits().max_texture_dimension_2d as usize;
        // The table's height, and each invocation's loop trips (steps and
        // the stores between them) within llvmpipe's loop limit.
        let trips = schedule.segments.iter().map(|g| g.steps + g.rows).max().unwrap_or(0);
        if schedule.segments.len() + schedule.rows.len() > dim || trips as u64 > crate::gpu::LOOP_BUDGET {
            return None;
        }
        Some(schedule)
    }
}

/// The largest band of at most `band` output rows (of `rows`), halved
/// down to [`BAND_ALIGN`], whose every window of input rows (`rows_read`,
/// rows of `in_bytes`) fits one binding; `None` where even that does not.
pub(super) fn shrink_band(
    mut band: usize,
    rows: usize,
    in_bytes: u64,
    limits: &TileLimits,
    rows_read: impl Fn(usize, usize) -> (usize, usize),
) -> Option<usize> {
    let fits = |b: usize| {
        (0..rows).step_by(b).all(|r0| {
            let (lo, hi) = rows_read(r0, b.min(rows - r0));
            (hi - lo) as u64 * in_bytes <= limits.max_binding_bytes
        })
    };
    while !fits(band) {
        if band <= BAND_ALIGN {
            return None;
        }
        band = (band / 2 / BAND_ALIGN * BAND_ALIGN).max(BAND_ALIGN);
    }
    Some(band)
}

/// Rows `r0 .. r0 + rows` of a buffer of rows `stride_bytes` apart, as a
/// binding (at least 16 bytes).
pub(super) fn window(buffer: &wgpu::Buffer, r0: usize, rows: usize, stride_bytes: u64) -> wgpu::BufferBinding<'_> {
    // Whole 16-byte elements (the shader's arrays are of vec4s): an 8-bit
    // image's last pixels would be out of bounds otherwise. Bindings start
    // 256-byte aligned, so only a last band can be rounded, into the
    // padding of its buffer (whole elements long); band_rows leaves room.
    wgpu::BufferBinding {
        buffer,
        offset: r0 as u64 * stride_bytes,
        size: wgpu::BufferSize::new((rows as u64 * stride_bytes).max(16).next_multiple_of(16)),
    }
}

/// Pixels per buffer row such that a row is a multiple of the
/// buffer-to-texture copy alignment (256 bytes, which also satisfies any
/// device's storage-binding offset alignment: row windows start on rows).
pub(super) fn padded_stride(w: usize, bpp: u64) -> usize {
    let per = (u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) / bpp) as usize;
    w.div_ceil(per) * per
}

#[cfg(test)]
mod tests {
    #[test]
    fn padded_rows_are_copy_aligned() {
        for w in [1, 15, 16, 17, 1000, 4096] {
            let s = super::padded_stride(w, 16);
            assert!(s >= w && (s * 16) % 256 == 0);
        }
    }
}
