//! Host side of `shaders/resample.wgsl`: pipelines, table upload, passes
//! recorded into a caller's encoder, and tiling for large images.
//!
//! Two ways to run a plan:
//! * **direct**: input, intermediate and output each fit one storage binding
//!   and the work fits one submission. Both passes are recorded into one
//!   encoder, the intermediate never leaves the device, and the shader maps
//!   edge indices itself (its `EDGE` override).
//! * **tiled**: otherwise each pass runs on its own over output tiles. For a
//!   tile the host gathers exactly the input lines the tile's taps read, with
//!   edge mapping already applied, so every binding stays under the limit and
//!   every submission stays short (docs/theory.md, "Numerics": watchdogs, and lavapipe is slow).

use wgpu::util::DeviceExt;

mod device;
mod tiled;

use super::cache::{Pipelines, Tables};
use super::context::{buffer_size, compute_pipeline, shader_layout, ShaderLayout};
use super::headroom::Headroom;
use super::image_pass::{Conv, Dest, Rgba8Conv, Source};
pub use super::limits::TileLimits;
use super::{GpuContext, GpuError, Tuning};
use crate::image::Image;
use crate::plan::{PassOrder, Plan};
use crate::weights::{EdgeMode, WeightTable};
pub use device::{DeviceSource, PreparedJob};
use tiled::table_bytes;

/// Workgroup width of both entry points: the host sets the shader's `WG`
/// to it, and sizes its dispatches by it.
pub const WORKGROUP_X: u32 = 64;

/// Bytes per RGBA f32 pixel.
const PIXEL_BYTES: u64 = 16;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Axis {
    H,
    V,
}

impl Axis {
    fn entry(self) -> &'static str {
        match self {
            Axis::H => "resample_h",
            Axis::V => "resample_v",
        }
    }
}

use crate::shaders::resample::{Overrides, Params, SOURCE};

/// Workgroups for a pass writing `p.dst_width × p.dst_rows` pixels.
fn groups(p: &Params) -> (u32, u32) {
    (p.dst_width.div_ceil(WORKGROUP_X), p.dst_rows)
}

/// One pass, ready to record.
#[derive(Debug)]
struct RecordedPass {
    pipeline: wgpu::ComputePipeline,
    bind: wgpu::BindGroup,
    groups: (u32, u32),
    label: &'static str,
}

impl RecordedPass {
    fn record(&self, encoder: &mut wgpu::CommandEncoder) {
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(self.label), timestamp_writes: None });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind, &[]);
        pass.dispatch_workgroups(self.groups.0, self.groups.1, 1);
    }
}

/// A plan bound to device-resident buffers ([`DeviceSource::Buffer`]).
#[derive(Debug)]
pub struct DeviceJob {
    passes: Vec<RecordedPass>,
    _buffers: Vec<wgpu::Buffer>,
    /// The output where the job owns it (a polar job from a host image).
    out: Option<wgpu::Buffer>,
    /// The output's width (its row stride).
    width: usize,
}

impl DeviceJob {
    /// Records the job's passes into a caller's encoder. It neither submits
    /// nor waits: the caller decides when the work runs.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        for p in &self.passes {
            p.record(encoder);
        }
    }

    /// Number of compute passes it records: 1 or 2 for separable jobs,
    /// one per band of output rows for polar ones.
    pub fn pass_count(&self) -> usize {
        self.passes.len()
    }

    /// The names of the passes it records, in order.
    pub fn pass_names(&self) -> Vec<&'static str> {
        self.passes.iter().map(|p| p.label).collect()
    }
}

/// A weight table on the device.
/// What a run specialises beyond the axis, edge and tap count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Variant {
    /// `CHANNELS`.
    channels: u32,
    /// `NONFINITE`.
    nonfinite: crate::plan::TapGuard,
    /// `REFERENCE`: the pass's table sums to 1 ([`WeightTable::sums_to_one`]).
    reference: bool,
}

impl Variant {
    /// This variant for a pass over `table`.
    fn over(self, table: &WeightTable) -> Variant {
        Variant { reference: table.sums_to_one(), ..self }
    }
}

#[derive(Clone)]
struct GpuTable {
    taps: wgpu::Buffer,
    weights: wgpu::Buffer,
}

/// Resampling pipelines on one device. Pipelines are built once per
/// (entry point, edge mode) and cached.
pub struct GpuResampler {
    ctx: GpuContext,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: Pipelines<(Axis, EdgeMode, Variant, u32)>,
    /// Device copies of recently used tables, by table identity.
    tables: Tables<u64, GpuTable>,
    /// Tile shaping limits.
    limits: TileLimits,
    /// The image path (`shaders/resample_image.wgsl`).
    image: super::image_pass::ImagePasses,
    /// Whether [`run`](Self::run) may take the image path ([`Tuning`]).
    image_path: bool,
    /// The texture route ([`encode_texture`](Self::encode_texture)), made
    /// on first use.
    textures: std::sync::OnceLock<super::TextureResampler>,
    /// The polar route (`shaders/polar.wgsl`), made on first use.
    polar: std::sync::OnceLock<super::polar::GpuPolar>,
}

impl std::fmt::Debug for GpuResampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuResampler").field("adapter", &self.ctx.describe()).field("limits", &self.limits).finish()
    }
}

impl GpuResampler {
    /// Compiles the shader on `ctx`'s device.
    pub fn new(ctx: &GpuContext) -> GpuResampler {
        GpuResampler::build(ctx, Tuning::for_adapter(&ctx.info))
    }

    /// [`new`](Self::new) with the routes `tuning` chooses: for tests and
    /// benchmarks that compare a route with the simpler code (feature
    /// `internals`).
    #[cfg(feature = "internals")]
    pub fn with_tuning(ctx: &GpuContext, tuning: Tuning) -> GpuResampler {
        GpuResampler::build(ctx, tuning)
    }

    /// The tile shaping limits this device allows.
    pub fn limits(&self) -> &TileLimits {
        &self.limits
    }

    /// The tile shaping limits, to lower them so that tests force tiling
    /// (feature `internals`).
    #[cfg(feature = "internals")]
    pub fn limits_mut(&mut self) -> &mut TileLimits {
        &mut self.limits
    }

    fn build(ctx: &GpuContext, tuning: Tuning) -> GpuResampler {
        let device = &ctx.device;
        let uniform = Some(std::mem::size_of::<Params>() as u64);
        let ShaderLayout { module, layout, pipeline_layout } =
            shader_layout(device, "resample", SOURCE, uniform, &[true, true, true, false]);
        GpuResampler {
            ctx: ctx.clone(),
            module,
            layout,
            pipeline_layout,
            pipelines: Pipelines::new(),
            tables: Tables::new(),
            limits: TileLimits::for_device(device),
            image: super::image_pass::ImagePasses::new(ctx, tuning),
            image_path: tuning.image_path,
            textures: std::sync::OnceLock::new(),
            polar: std::sync::OnceLock::new(),
        }
    }

    /// Where the image jobs' time went (upload, setup, GPU, readback) since
    /// the last call, as the host's clock saw it; resets it.
    pub fn take_stage_times(&self) -> super::image_pass::StageTimes {
        self.image.take_times()
    }

    /// How many whole tables are cached on the device (both paths).
    pub fn cached_tables(&self) -> usize {
        self.tables.len() + self.image.cached_tables()
    }

    /// The context this resampler runs on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    fn pipeline(&self, axis: Axis, edge: EdgeMode, v: Variant, taps: u32) -> wgpu::ComputePipeline {
        self.pipelines.get((axis, edge, v, taps), || {
            let constants = Overrides {
                edge: edge.shader_code(),
                channels: v.channels,
                taps,
                nonfinite: v.nonfinite.shader_code(),
                wg: WORKGROUP_X,
                reference: v.reference,
            }
            .constants();
            compute_pipeline(&self.ctx.device, &self.pipeline_layout, &self.module, axis.entry(), &constants)
        })
    }

    /// The device copy of a whole table, uploaded on first use.
    fn upload_table(&self, table: &WeightTable) -> Result<GpuTable, GpuError> {
        self.tables.get((table.id() != 0).then_some(table.id()), || self.upload_table_uncached(table))
    }

    fn upload_table_uncached(&self, table: &WeightTable) -> Result<GpuTable, GpuError> {
        let (taps, weights) = tiled::gpu_table(table, 0..table.rows.len());
        let bytes = (taps.len() * 16).max(weights.len() * 4) as u64;
        if bytes > self.limits.max_binding_bytes {
            return Err(GpuError::TooLarge(format!(
                "a weight table needs {bytes} bytes, more than one storage binding ({})",
                self.limits.max_binding_bytes
            )));
        }
        let mk = |label, data: &[u8]| {
            let mut padded = data.to_vec();
            padded.resize(buffer_size(data.len() as u64) as usize, 0);
            self.ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: &padded,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        Ok(GpuTable {
            taps: mk("taps", bytemuck::cast_slice(&taps)),
            weights: mk("weights", bytemuck::cast_slice(&weights)),
        })
    }

    fn storage_buffer(&self, label: &str, bytes: u64, extra: wgpu::BufferUsages) -> wgpu::Buffer {
        self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: buffer_size(bytes),
            usage: wgpu::BufferUsages::STORAGE | extra,
            mapped_at_creation: false,
        })
    }

    fn uniform(&self, p: &Params) -> wgpu::Buffer {
        self.ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("resample params"),
            contents: bytemuck::bytes_of(p),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        })
    }

    fn bind_group(
        &self,
        params: &wgpu::Buffer,
        table: &GpuTable,
        src: &wgpu::Buffer,
        dst: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("resample"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: table.taps.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: table.weights.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: src.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: dst.as_entire_binding() },
            ],
        })
    }

    /// Records one pass into `encoder`.
    #[allow(clippy::too_many_arguments)]
    fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        axis: Axis,
        edge: EdgeMode,
        v: Variant,
        taps: u32,
        p: &Params,
        bind: &wgpu::BindGroup,
    ) {
        let pipeline = self.pipeline(axis, edge, v, taps);
        let mut pass = encoder
            .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(axis.entry()), timestamp_writes: None });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, bind, &[]);
        pass.dispatch_workgroups(p.dst_width.div_ceil(WORKGROUP_X), p.dst_rows, 1);
    }

    /// Whether a plan runs as one direct submission on this device.
    pub fn fits_direct(&self, plan: &Plan) -> bool {
        let (sw, sh) = plan.spec.src;
        let (dw, dh) = plan.spec.dst;
        let (mw, mh) = match plan.order {
            PassOrder::HorizontalFirst => (dw, sh),
            PassOrder::VerticalFirst => (sw, dh),
        };
        let max_px = self.limits.max_binding_bytes / PIXEL_BYTES;
        let groups_ok = |w: usize, h: usize| {
            (w as u64).div_ceil(u64::from(WORKGROUP_X)) <= u64::from(self.limits.max_groups)
                && h as u64 <= u64::from(self.limits.max_groups)
        };
        let table_ok = |t: &WeightTable| table_bytes(t.rows.len(), t.weights.len()) <= self.limits.max_binding_bytes;
        [(sw, sh), (mw, mh), (dw, dh)].iter().all(|&(w, h)| (w * h) as u64 <= max_px && groups_ok(w, h))
            && plan.taps_evaluated() as u64 <= self.limits.max_work
            && i32::try_from(sw.max(sh)).is_ok()
            && table_ok(&plan.h)
            && table_ok(&plan.v)
    }

    /// Runs a plan on a host image and reads the result back. Values
    /// near the top of f32's range run scaled ([`Headroom`]): a finite
    /// input gives a finite output.
    pub fn run(&self, plan: &Plan, src: &Image<f32>) -> Result<Image<f32>, GpuError> {
        if plan.is_polar() {
            if Headroom::for_pixels(plan, &src.pixels).is_some() {
                return self.run_with_headroom(plan, src);
            }
            let polar = self.polar.get_or_init(|| super::polar::GpuPolar::new(&self.ctx));
            return self.with_scopes("resampling", || polar.run(plan, src, &self.limits));
        }
        if !plan.run_h && !plan.run_v {
            return Ok(src.clone());
        }
        if self.takes_image_path(plan) {
            // The upload's scan finds values that need headroom.
            let mut dst = Image { width: 0, height: 0, pixels: Vec::new() };
            return match self.image_run_into(plan, src, &mut dst) {
                Err(GpuError::NeedsHeadroom) => self.run_with_headroom(plan, src),
                r => r.map(|()| dst),
            };
        }
        if Headroom::for_pixels(plan, &src.pixels).is_some() {
            return self.run_with_headroom(plan, src);
        }
        // Leave out the channels the image does not need, and the
        // non-finite checks when it holds no NaN or infinity (docs/theory.md, "Leave out what a job does not need").
        let nonfinite = super::scanned_guard(plan, src)?;
        // The variant is chosen per chunk on the long-row path, so the
        // channel scan happens only where it is used.
        let variant = || Variant { channels: channels_needed(src, plan.spec.edge), nonfinite, reference: false };
        let long_rows = [&plan.h, &plan.v].iter().any(|t| t.max_taps() as u64 > crate::gpu::LOOP_BUDGET);
        self.with_scopes("resampling", || {
            if long_rows {
                // Rows past the loop budget run as chunks whose partial sums add up.
                crate::stream::resample_tiled(plan, crate::stream::Budget::DEFAULT, src, |p, img| self.run(p, &img))
                    .map_err(|e| match e {
                        crate::stream::StreamError::NonFinite(x, y) => GpuError::NonFinite(x, y),
                        crate::stream::StreamError::Callback(e) => e,
                        e @ crate::stream::StreamError::Polar => GpuError::Unsupported(e.to_string()),
                    })
            } else if self.fits_direct(plan) {
                self.run_direct(plan, src, variant())
            } else {
                self.run_tiled(plan, src, variant())
            }
        })
    }

    /// Whether [`run`](Self::run) takes the image path for `plan`.
    pub fn takes_image_path(&self, plan: &Plan) -> bool {
        // Anti-ringing is in the buffer kernels (resample.wgsl) only.
        self.image_path
            && !plan.is_polar()
            && plan.spec.antiring == 0.0
            && (plan.run_h || plan.run_v)
            && self.image.fits(plan, &self.limits)
    }

    /// Runs `f` inside validation and out-of-memory error scopes, turning
    /// what they catch into [`GpuError::Wgpu`].
    fn with_scopes<R>(&self, stage: &'static str, f: impl FnOnce() -> Result<R, GpuError>) -> Result<R, GpuError> {
        let scope = self.ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = self.ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let r = f();
        if let Some(e) = pollster::block_on(oom.pop()) {
            drop(scope);
            return Err(GpuError::Wgpu { stage, message: format!("out of memory: {e}") });
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Wgpu { stage, message: e.to_string() });
        }
        r
    }

    /// [`run`](Self::run) into `dst`. On the image path its pixel vector is
    /// reused: a caller resizing many images to one size keeps one output
    /// image and skips a fresh allocation (and, on a CPU adapter, its page
    /// faults) per job. Other jobs replace `dst`.
    pub fn run_into(&self, plan: &Plan, src: &Image<f32>, dst: &mut Image<f32>) -> Result<(), GpuError> {
        if self.takes_image_path(plan) {
            match self.image_run_into(plan, src, dst) {
                Err(GpuError::NeedsHeadroom) => {}
                r => return r,
            }
        }
        *dst = self.run(plan, src)?;
        Ok(())
    }

    /// The image path of [`run_into`](Self::run_into); `NeedsHeadroom`
    /// where the upload's scan found values near the top of the range.
    fn image_run_into(&self, plan: &Plan, src: &Image<f32>, dst: &mut Image<f32>) -> Result<(), GpuError> {
        self.with_scopes("resampling", || {
            self.image.run(plan, Source::F32(&src.pixels), Dest::F32(&mut dst.pixels), Conv::default(), &self.limits)
        })?;
        (dst.width, dst.height) = plan.spec.dst;
        Ok(())
    }

    /// [`run`](Self::run) at the scale [`Headroom`] gives each channel,
    /// and back: for values near the top of f32's range.
    fn run_with_headroom(&self, plan: &Plan, src: &Image<f32>) -> Result<Image<f32>, GpuError> {
        let Some(room) = Headroom::for_pixels(plan, &src.pixels) else {
            return Err(GpuError::Unsupported("the headroom scan and the upload's disagree".into()));
        };
        let mut scaled = src.clone();
        room.scale_down(&mut scaled.pixels);
        let mut out = self.run(plan, &scaled)?;
        room.scale_up(&mut out.pixels);
        Ok(out)
    }

    /// Resamples stored RGBA8 pixels (`plan.spec.src`, tightly packed,
    /// straight alpha) to RGBA8 on the image path, converting on the device
    /// as [`crate::resize::resize_stored`] does on the host: sRGB decoded to
    /// linear when `conv.decode`, colour premultiplied when
    /// `conv.premultiply`. `None` when the plan does not take the image path.
    pub fn run_rgba8(&self, plan: &Plan, src: &[u8], conv: Rgba8Conv) -> Option<Result<Vec<u8>, GpuError>> {
        let mut out = Vec::new();
        self.run_rgba8_into(plan, src, conv, &mut out).map(|r| r.map(|()| out))
    }

    /// [`run_rgba8`](Self::run_rgba8) into `dst`, reused as
    /// [`run_into`](Self::run_into) reuses its image.
    pub fn run_rgba8_into(
        &self,
        plan: &Plan,
        src: &[u8],
        conv: Rgba8Conv,
        dst: &mut Vec<u8>,
    ) -> Option<Result<(), GpuError>> {
        let rgba8 = crate::pixel::Layout::RGBA8;
        self.run_stored_into(plan, (src, rgba8), (dst, rgba8), Conv::rgba8(conv))
    }

    /// Resamples a stored image's samples (`plan.spec.src` pixels in
    /// `src_layout`, tightly packed, straight alpha) to stored samples in
    /// `dst_layout`, with every conversion on the device: what goes up and
    /// comes back is the stored bytes. `None` when the plan does not take
    /// the image path, or when f32 samples come so near the top of the
    /// range that they need [`Headroom`] ([`run`](Self::run) gives it).
    pub fn run_stored(
        &self,
        plan: &Plan,
        src: &[u8],
        src_layout: crate::pixel::Layout,
        dst_layout: crate::pixel::Layout,
        conv: Conv,
    ) -> Option<Result<Vec<u8>, GpuError>> {
        let mut out = Vec::new();
        self.run_stored_into(plan, (src, src_layout), (&mut out, dst_layout), conv).map(|r| r.map(|()| out))
    }

    /// [`run_stored`](Self::run_stored) into `dst`, reused as
    /// [`run_into`](Self::run_into) reuses its image.
    pub fn run_stored_into(
        &self,
        plan: &Plan,
        (src, src_layout): (&[u8], crate::pixel::Layout),
        (dst, dst_layout): (&mut Vec<u8>, crate::pixel::Layout),
        conv: Conv,
    ) -> Option<Result<(), GpuError>> {
        if !self.takes_image_path(plan) {
            return None;
        }
        let r = self.with_scopes("resampling", || {
            self.image.run(plan, Source::Stored(src, src_layout), Dest::Stored(dst, dst_layout), conv, &self.limits)
        });
        // Stored values scale apart from alpha, before the device
        // premultiplies: the working-values path (run) does it.
        (!matches!(r, Err(GpuError::NeedsHeadroom))).then_some(r)
    }

    /// The image path itself, for tests and benchmarks that look at the
    /// steps a job took (feature `internals`).
    #[cfg(feature = "internals")]
    pub fn image_passes(&self) -> &super::image_pass::ImagePasses {
        &self.image
    }

    fn run_direct(&self, plan: &Plan, src: &Image<f32>, v: Variant) -> Result<Image<f32>, GpuError> {
        let c = v.channels;
        let (dw, dh) = plan.spec.dst;
        let input = self.ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("resample src"),
            contents: bytemuck::cast_slice(&pack(&src.pixels, c)),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let out =
            self.storage_buffer("resample dst", (dw * dh) as u64 * 4 * u64::from(c), wgpu::BufferUsages::COPY_SRC);
        let job = self.prepare_variant(plan, v, &input, &out)?;
        let mut encoder =
            self.ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("resample") });
        job.encode(&mut encoder);
        let pixels = self.read_back(encoder, &out, dw * dh, c)?;
        Ok(Image { width: dw, height: dh, pixels })
    }

    fn prepare_variant(
        &self,
        plan: &Plan,
        v: Variant,
        src: &wgpu::Buffer,
        dst: &wgpu::Buffer,
    ) -> Result<DeviceJob, GpuError> {
        let channels = v.channels;
        check_loop_budget(plan)?;
        if !self.fits_direct(plan) {
            return Err(GpuError::TooLarge(format!(
                "{}x{} -> {}x{} does not fit one binding or one submission on this device; use run() to tile",
                plan.spec.src.0, plan.spec.src.1, plan.spec.dst.0, plan.spec.dst.1
            )));
        }
        let (sw, sh) = plan.spec.src;
        let (dw, dh) = plan.spec.dst;
        let edge = plan.spec.edge;
        let axes = match plan.order {
            PassOrder::HorizontalFirst => [Axis::H, Axis::V],
            PassOrder::VerticalFirst => [Axis::V, Axis::H],
        };
        // The passes that run, in order; an identity job still runs the
        // horizontal pass so that `dst` is always written.
        let mut todo: Vec<(Axis, &WeightTable)> = axes
            .into_iter()
            .filter(|a| if *a == Axis::H { plan.run_h } else { plan.run_v })
            .map(|a| (a, if a == Axis::H { &plan.h } else { &plan.v }))
            .collect();
        if todo.is_empty() {
            todo.push((Axis::H, &plan.h));
        }
        let mut passes = Vec::new();
        let mut buffers = Vec::new();
        let (mut w, mut h) = (sw, sh);
        let mut current = src.clone();
        for (k, &(axis, table)) in todo.iter().enumerate() {
            let (nw, nh) = if axis == Axis::H { (dw, h) } else { (w, dh) };
            let gt = self.upload_table(table)?;
            let target = if k + 1 == todo.len() {
                dst.clone()
            } else {
                self.storage_buffer(
                    "resample mid",
                    (nw * nh) as u64 * 4 * u64::from(channels),
                    wgpu::BufferUsages::empty(),
                )
            };
            let p = Params {
                src_width: w as u32,
                src_rows: h as u32,
                dst_width: nw as u32,
                dst_rows: nh as u32,
                axis_len: if axis == Axis::H { w as u32 } else { h as u32 },
                antiring: plan.spec.antiring as f32,
                ..Params::default()
            };
            let ub = self.uniform(&p);
            let bind = self.bind_group(&ub, &gt, &current, &target);
            passes.push(RecordedPass {
                pipeline: self.pipeline(axis, edge, v.over(table), taps_override(table)),
                bind,
                groups: groups(&p),
                label: axis.entry(),
            });
            buffers.extend([gt.taps, gt.weights, ub, target.clone()]);
            current = target;
            (w, h) = (nw, nh);
        }
        Ok(DeviceJob { passes, _buffers: buffers, out: None, width: plan.spec.dst.0 })
    }

    /// Submits `encoder` with a copy of `buf`, waits, and returns the
    /// first `n` pixels of `c` channels, expanded to RGBA.
    fn read_back(
        &self,
        encoder: wgpu::CommandEncoder,
        buf: &wgpu::Buffer,
        n: usize,
        c: u32,
    ) -> Result<Vec<[f32; 4]>, GpuError> {
        let raw: Vec<f32> = self.ctx.read_buffer(encoder, buf, n * c as usize)?;
        Ok(unpack(&raw, c))
    }
}

/// Refuses a plan with rows longer than the [loop budget](crate::gpu::LOOP_BUDGET)
/// for paths that cannot chunk them (device-resident jobs, textures):
/// lavapipe would silently cut such a row short.
pub(crate) fn check_loop_budget(plan: &Plan) -> Result<(), GpuError> {
    let taps = plan.h.max_taps().max(plan.v.max_taps());
    if taps as u64 > crate::gpu::LOOP_BUDGET {
        return Err(GpuError::TooLarge(format!(
            "a row needs {taps} taps, more than one invocation may loop over ({}); use run(), which chunks such rows",
            crate::gpu::LOOP_BUDGET
        )));
    }
    Ok(())
}

/// The `TAPS` specialisation for a table: its tap count when every row has
/// the same one (at most 64), so that the loop has a constant trip count;
/// otherwise 0 (each row's own count).
pub fn taps_override(table: &WeightTable) -> u32 {
    let first = table.rows.first().map_or(0, |r| r.count);
    if first > 0 && first <= 64 && table.rows.iter().all(|r| r.count == first) {
        first
    } else {
        0
    }
}

/// Channels a job needs: grey images (R = G = B everywhere) keep one colour
/// channel, and alpha is left out when it is 1 everywhere and stays so (no
/// zero edges).
pub fn channels_needed(img: &Image<f32>, edge: EdgeMode) -> u32 {
    let grey = img.pixels.iter().all(|p| p[0] == p[1] && p[1] == p[2]);
    let alpha = edge == EdgeMode::Zero || !img.is_opaque();
    match (grey, alpha) {
        (true, false) => 1,
        (true, true) => 2,
        (false, false) => 3,
        (false, true) => 4,
    }
}

/// RGBA pixels to `c` interleaved channels (grey keeps R; 2 is grey + alpha).
pub fn pack(px: &[[f32; 4]], c: u32) -> Vec<f32> {
    match c {
        1 => px.iter().map(|p| p[0]).collect(),
        2 => px.iter().flat_map(|p| [p[0], p[3]]).collect(),
        3 => px.iter().flat_map(|p| [p[0], p[1], p[2]]).collect(),
        _ => px.iter().flat_map(|p| *p).collect(),
    }
}

/// The inverse of [`pack`]; a missing alpha is 1.
pub fn unpack(v: &[f32], c: u32) -> Vec<[f32; 4]> {
    match c {
        1 => v.iter().map(|&g| [g, g, g, 1.0]).collect(),
        2 => v.chunks_exact(2).map(|p| [p[0], p[0], p[0], p[1]]).collect(),
        3 => v.chunks_exact(3).map(|p| [p[0], p[1], p[2], 1.0]).collect(),
        _ => v.chunks_exact(4).map(|p| [p[0], p[1], p[2], p[3]]).collect(),
    }
}
