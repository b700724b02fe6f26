//! Host side of `shaders/resample_image.wgsl`: the fast path of
//! [`GpuResampler::run`](super::GpuResampler::run) and of 8-bit RGBA jobs.
//!
//! Each pass writes a storage buffer, in row bands that each fit one
//! binding. The first reads the source as a read-only storage texture; a
//! second pass reads the first one's buffer in place, in windows of the
//! rows its bands reach (a texture copy where a window cannot fit one
//! binding). Where a job allows it (no NaN or infinity to honour,
//! horizontal first, blocks and outputs in flight within the shader's
//! limits), both passes run as one fused dispatch per band instead, with
//! no intermediate image ([`crate::fused`]). On devices whose storage
//! buffers map (CPU adapters), the output is mapped where it was written;
//! under Vulkan there the host writes the source into a mapped texture
//! ([`ImagePasses::set_host_write`]), and otherwise f32 uploads are read in
//! place, except by the fused kernel with its row barriers, which reads
//! them faster from a texture copy. Why
//! images for sources and buffers for results: see the shader's header
//! (on lavapipe, a divergent buffer load or store runs lane
//! by lane; an image load is a vector gather).
//!
//! It takes what fits the device's texture limits and the
//! [loop budget](super::LOOP_BUDGET); [`ImagePasses::fits`] says which
//! jobs, and everything else stays on the buffer path.

use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use wgpu::util::DeviceExt;

use super::context::{buffer_entry, compute_pipeline, storage_entry};
use super::host_copy::{par_copy, upload_rows, PixelOp, Scanned};
use super::host_image::HostImage;
use super::resample::TileLimits;
use super::{GpuContext, GpuError};
use crate::fused::{Schedule, SEGMENT_ROWS};
use crate::plan::{PassOrder, Plan};
use crate::weights::WeightTable;

/// The shader source.
pub const RESAMPLE_IMAGE_WGSL: &str = include_str!("../../shaders/resample_image.wgsl");

/// Workgroup width of both entry points.
const WG: u32 = 64;

/// Output rows per band are a multiple of this, so that every band's
/// window starts on a 256-byte boundary (binding offsets must be aligned).
const BAND_ALIGN: usize = 64;

// Fused bands hold whole segments.
const _: () = assert!(BAND_ALIGN % SEGMENT_ROWS == 0);

/// The shader's `Params` uniform (layout in the shader header).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    dst_width: u32,
    rows: u32,
    row0: u32,
    dst_stride: u32,
    src_width: u32,
    src_height: u32,
    src_stride: u32,
    src_row0: u32,
}

impl Params {
    /// A band of `rows` output rows from `row0`, `dst_width` wide with rows
    /// `dst_stride` apart, from a source of `src` pixels; the source window
    /// fields are set where a buffer is bound (see `bind_group`).
    fn band(dst_width: usize, rows: usize, row0: usize, dst_stride: usize, src: (usize, usize)) -> Params {
        Params {
            dst_width: dst_width as u32,
            rows: rows as u32,
            row0: row0 as u32,
            dst_stride: dst_stride as u32,
            src_width: src.0 as u32,
            src_height: src.1 as u32,
            src_stride: 0,
            src_row0: 0,
        }
    }
}

/// What the 8-bit ends of a job do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rgba8Conv {
    /// Colour is sRGB-encoded: decode on load, encode on store.
    pub decode: bool,
    /// Multiply colour by alpha on load, divide on store.
    pub premultiply: bool,
}

/// The pixels a job starts from, row-major, tightly packed.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    /// Working values: linear, premultiplied RGBA f32.
    F32(&'a [[f32; 4]]),
    /// Stored RGBA8 values (straight alpha), converted as [`Rgba8Conv`] says.
    Rgba8(&'a [u8]),
}

/// Where a job's result goes: a vector the caller may reuse from job to
/// job (it is resized to the output; one of the right length is
/// overwritten without a fresh allocation and its page faults).
#[derive(Debug)]
pub enum Dest<'a> {
    /// Working values.
    F32(&'a mut Vec<[f32; 4]>),
    /// Stored RGBA8 values.
    Rgba8(&'a mut Vec<u8>),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Key {
    vertical: bool,
    /// The block kernels' shape, `None` for one output per invocation.
    block: Option<BlockShape>,
    edge: u32,
    nonfinite: u32,
    src_u8: bool,
    /// The source is the previous pass's buffer (`SRC_BUF`).
    src_buf: bool,
    /// Slots of the fused kernel (`pass_hv`), `None` for one pass.
    fused: Option<u32>,
    /// `ONE_FINISH`: at most one output row finishes per step of the
    /// fused kernel's schedule; `false` in the other kernels.
    one_finish: bool,
    /// `ROW_SYNC`, the fused kernel's barrier per step: set only in fused
    /// keys (`false` in the others, whose kernels have no barrier).
    row_sync: bool,
    /// `WHOLE_BLOCKS`: every block of a row-block kernel (`pass_h4`,
    /// `pass_hv`) lies inside its row; `false` in the others.
    whole_blocks: bool,
    /// `INTERIOR`: which blocks a fused dispatch runs; `All` in the other
    /// kernels.
    blocks: Blocks,
    dst_u8: bool,
    conv: Rgba8Conv,
}

/// Which blocks a fused dispatch runs. The
/// interior's weights make it large, but it is part of a `Copy` pipeline
/// key that lives only in the pipeline cache, so it is not boxed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(clippy::large_enum_variant)]
enum Blocks {
    /// Every block, its weights from the table.
    All,
    /// The interior blocks, with their shared weights as constants
    /// (`pass_hv` under `INTERIOR`).
    Interior(Interior),
    /// The blocks outside the interior blocks `lo .. hi` (`pass_hv_edges`).
    Edges { lo: u32, hi: u32 },
}

/// A run of blocks of four outputs that share one set of weights, with
/// every pixel inside the axis: [`interior_blocks`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct Interior {
    /// The blocks `lo .. hi`.
    lo: u32,
    hi: u32,
    /// Block b's first pixel is `base + b * stride`.
    base: i32,
    stride: i32,
    /// Block pixel i's weights for the four outputs, as f32 bits (zero past
    /// the blocks' span).
    weights: [[u32; 4]; MAX_SPAN],
}

/// A block kernel's overrides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct BlockShape {
    /// `BLOCK_SPAN`: the largest span of the table's blocks.
    span: u32,
    /// `REPEAT`: rows or columns an invocation runs with one block.
    repeat: u32,
    /// `(REACH_LO, REACH_HI)`: the block pixels each of the four outputs
    /// weighs ([`block_reach`]).
    reach: (u32, u32),
}

/// Reaches that hold every pixel of any span (the shader's defaults).
const FULL_REACH: (u32, u32) = (0, 0x1818_1818);

/// What a job's first pass reads.
#[derive(Debug, Clone, Copy)]
enum Input<'a> {
    /// A source texture.
    Texture(&'a wgpu::Texture),
    /// Working values in a storage buffer, rows this many pixels apart.
    Buffer(&'a wgpu::Buffer, usize),
}

/// One recorded step of a job.
#[derive(Debug)]
enum Step {
    Dispatch {
        pipeline: wgpu::ComputePipeline,
        bind: wgpu::BindGroup,
        groups: (u32, u32),
        work: u64,
        name: &'static str,
    },
    Copy {
        buffer: wgpu::Buffer,
        stride_bytes: u32,
        texture: wgpu::Texture,
    },
}

/// A job bound to device resources: the source texture in, `out` written.
/// [`ImageJob::encode`] records it; the caller submits.
#[derive(Debug)]
pub struct ImageJob {
    steps: Vec<Step>,
    /// The result: `width × height` pixels, row-major, tightly packed
    /// (16 bytes per pixel for f32, 4 for RGBA8).
    pub out: wgpu::Buffer,
    /// Output size.
    pub size: (usize, usize),
    /// Whether `out` holds RGBA8.
    pub rgba8: bool,
    keep: Vec<wgpu::Buffer>,
    textures: Vec<wgpu::Texture>,
}

impl ImageJob {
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
    fn encode_split(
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

fn record(step: &Step, encoder: &mut wgpu::CommandEncoder) {
    match step {
        Step::Dispatch { pipeline, bind, groups, .. } => {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("resample_image"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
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

/// Pipelines, cached tables and placeholder resources of the image path on
/// one device.
pub struct ImagePasses {
    ctx: GpuContext,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: Mutex<HashMap<Key, wgpu::ComputePipeline>>,
    tables: Mutex<Vec<((u64, TableKind), wgpu::Texture)>>,
    lut: wgpu::Texture,
    dummy_f32: wgpu::Texture,
    dummy_u8: wgpu::Texture,
    dummy_buf: wgpu::Buffer,
    /// A read-only placeholder for `src_buf` (a dispatch may not bind one
    /// buffer both read-write and read-only).
    dummy_src: wgpu::Buffer,
    /// The device maps storage buffers (`MAPPABLE_PRIMARY_BUFFERS`, which
    /// [`GpuContext::new`] asks for on CPU adapters): the output buffer is
    /// then read in place, without a copy into a readback buffer.
    mappable: bool,
    /// Whether jobs that can run both axes in one dispatch do
    /// ([`set_fuse`](Self::set_fuse)).
    fuse: AtomicBool,
    /// Whether block kernels skip the products outside each output's reach
    /// ([`set_reach`](Self::set_reach)).
    reach: AtomicBool,
    /// Whether the fused kernel runs its interior blocks with constant
    /// weights ([`set_interior`](Self::set_interior)).
    interior: AtomicBool,
    /// The interior pipelines' keys of the last jobs, newest last: a job
    /// run once takes the interior route only for one of these.
    interiors: Mutex<Vec<Key>>,
    /// Whether the fused kernel opens each step with a workgroup barrier
    /// ([`set_row_sync`](Self::set_row_sync)).
    row_sync: AtomicBool,
    /// The device binds the fused kernel's fifth storage texture (the
    /// schedule): WebGPU's default limit is four per stage, so a device
    /// made with default limits runs two passes, and the layout leaves
    /// binding 8 out (only `pass_hv` uses it).
    fusable: bool,
    /// Whether [`run`](Self::run) writes sources into a texture the host
    /// maps ([`set_host_write`](Self::set_host_write)).
    host_write: AtomicBool,
    /// The steps of the last [`run`](Self::run), upload copy included.
    last_steps: Mutex<Vec<&'static str>>,
    /// The last job's buffers and textures, kept for a next job of the same
    /// shape: fresh allocations of hundreds of MiB cost more in page faults
    /// than the passes themselves on a CPU adapter.
    pool: Mutex<Pool>,
}

/// Released resources, matched by size and usage.
#[derive(Default)]
struct Pool {
    buffers: Vec<wgpu::Buffer>,
    textures: Vec<wgpu::Texture>,
    host_images: Vec<HostImage>,
}

impl Pool {
    fn buffer(&mut self, device: &wgpu::Device, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        if let Some(i) = self.buffers.iter().position(|b| b.size() == size && b.usage() == usage) {
            return self.buffers.swap_remove(i);
        }
        device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
    }

    fn texture(
        &mut self,
        device: &wgpu::Device,
        label: &str,
        size: (usize, usize),
        format: wgpu::TextureFormat,
    ) -> wgpu::Texture {
        if let Some(i) =
            self.textures.iter().position(|t| (t.width() as usize, t.height() as usize) == size && t.format() == format)
        {
            return self.textures.swap_remove(i);
        }
        texture(device, label, size, format)
    }

    /// A kept host-written source texture of this size and format, or a
    /// new one; `None` where the device cannot make one.
    fn host_image(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        size: (usize, usize),
        format: wgpu::TextureFormat,
    ) -> Option<HostImage> {
        let t = |h: &HostImage| (h.texture().width() as usize, h.texture().height() as usize, h.texture().format());
        if let Some(i) = self.host_images.iter().position(|h| t(h) == (size.0, size.1, format)) {
            return Some(self.host_images.swap_remove(i));
        }
        HostImage::new(device, queue, size, format)
    }
}

impl std::fmt::Debug for ImagePasses {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImagePasses").finish_non_exhaustive()
    }
}

/// Cached table textures.
const TABLE_CACHE: usize = 16;

/// The layouts a weight table is uploaded in (see the shader header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TableKind {
    /// One row per output.
    Output,
    /// One row per block of four outputs.
    Block,
    /// The fused pass's schedule of a vertical table.
    Schedule,
}

fn image_entry(binding: u32, format: wgpu::TextureFormat) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::ReadOnly,
            format,
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    }
}

/// The image path's textures: 2D, one level, bound as read-only storage
/// images and filled by copies.
pub(crate) fn texture_descriptor(
    label: &str,
    (w, h): (usize, usize),
    format: wgpu::TextureFormat,
) -> wgpu::TextureDescriptor<'_> {
    wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: w as u32, height: h as u32, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    }
}

fn texture(device: &wgpu::Device, label: &str, size: (usize, usize), format: wgpu::TextureFormat) -> wgpu::Texture {
    device.create_texture(&texture_descriptor(label, size, format))
}

/// Writes tightly packed rows into all of `t`.
fn write_texture(queue: &wgpu::Queue, t: &wgpu::Texture, bytes: &[u8], bytes_per_pixel: u32) {
    queue.write_texture(
        t.as_image_copy(),
        bytes,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(t.width() * bytes_per_pixel),
            rows_per_image: None,
        },
        t.size(),
    );
}

impl ImagePasses {
    /// Compiles the shader and makes the placeholders on `ctx`'s device.
    pub fn new(ctx: &GpuContext) -> ImagePasses {
        let device = &ctx.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("resample_image.wgsl"),
            source: wgpu::ShaderSource::Wgsl(RESAMPLE_IMAGE_WGSL.into()),
        });
        use wgpu::TextureFormat as F;
        let fusable = device.limits().max_storage_textures_per_shader_stage >= 5;
        let entries = [
            buffer_entry(
                0,
                wgpu::BufferBindingType::Uniform,
                wgpu::BufferSize::new(std::mem::size_of::<Params>() as u64),
            ),
            image_entry(1, F::Rgba32Uint),
            image_entry(2, F::Rgba32Float),
            image_entry(3, F::Rgba8Unorm),
            image_entry(4, F::R32Float),
            storage_entry(5, false),
            storage_entry(6, false),
            storage_entry(7, true),
            image_entry(8, F::Rgba32Uint),
        ];
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("resample_image"),
            entries: &entries[..if fusable { 9 } else { 8 }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("resample_image"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let lut = texture(device, "srgb lut", (256, 1), F::R32Float);
        let values: Vec<f32> = crate::color::decode_lut(256).iter().map(|&v| v as f32).collect();
        write_texture(&ctx.queue, &lut, bytemuck::cast_slice(&values), 4);
        let dummy_f32 = texture(device, "placeholder f32", (1, 1), F::Rgba32Float);
        let dummy_u8 = texture(device, "placeholder u8", (1, 1), F::Rgba8Unorm);
        let dummy_buf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("placeholder"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let dummy_src = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("placeholder src"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        ImagePasses {
            ctx: ctx.clone(),
            module,
            layout,
            pipeline_layout,
            pipelines: Mutex::new(HashMap::new()),
            tables: Mutex::new(Vec::new()),
            lut,
            dummy_f32,
            dummy_u8,
            dummy_buf,
            dummy_src,
            mappable: device.features().contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS),
            fuse: AtomicBool::new(true),
            reach: AtomicBool::new(true),
            interior: AtomicBool::new(true),
            interiors: Mutex::new(Vec::new()),
            row_sync: AtomicBool::new(ctx.info.device_type == wgpu::DeviceType::Cpu),
            fusable,
            host_write: AtomicBool::new(
                ctx.info.device_type == wgpu::DeviceType::Cpu && ctx.info.backend == wgpu::Backend::Vulkan,
            ),
            last_steps: Mutex::new(Vec::new()),
            pool: Mutex::new(Pool::default()),
        }
    }

    /// The steps of the last job [`run`](Self::run) ran, as
    /// [`ImageJob::step_names`] names them, with a leading `"copy"` where the
    /// upload went through a staging buffer into a texture: where the host
    /// does not write the source texture itself
    /// ([`set_host_write`](Self::set_host_write)), RGBA8 sources, devices
    /// whose storage buffers do not map, and f32 jobs the fused kernel runs
    /// with its row barriers.
    pub fn last_steps(&self) -> Vec<&'static str> {
        self.last_steps.lock().map_or_else(|p| p.into_inner().clone(), |g| g.clone())
    }

    /// Whether jobs run both axes in one dispatch where they can (on by
    /// default; see [`crate::fused`]): off, they always run as two passes,
    /// which tests and the benchmark use to compare the two.
    pub fn set_fuse(&self, on: bool) {
        self.fuse.store(on, Ordering::Relaxed);
    }

    /// Whether block kernels multiply-add only inside each output's reach
    /// in the block's span, the pixels some block gives it a nonzero weight
    /// (on by default): off, they walk the whole span with its zero
    /// weights. The sums are the same to the bit where the values they add
    /// are finite (a first pass can overflow to infinity, which a zero
    /// weight turns into NaN only inside the reach), which tests and
    /// `examples/fused_vs_two_pass.rs` use to compare the two.
    pub fn set_reach(&self, on: bool) {
        self.reach.store(on, Ordering::Relaxed);
    }

    /// Whether the fused kernel runs the blocks that share one set of
    /// weights (the interior of a row, at a ratio whose weights repeat
    /// every block, such as 2× either way) with those weights as shader
    /// constants, and the few other blocks in a second, small dispatch (on
    /// by default). On llvmpipe the constants take no registers: a few
    /// per cent off the 4096² → 2048² mitchell kernel, edges included
    /// (1.5–12% in noisy runs; README "Performance"), nothing measurable on
    /// the 2× upscale. The sums
    /// are the same to the bit where the values they add are finite, as
    /// for [`set_reach`](Self::set_reach) (the interior's reach is its own,
    /// narrower on a renormalised edge); tests use this to compare the two.
    ///
    /// Each set of weights is a pipeline of its own, plus one for the
    /// edges: on lavapipe about 170 and 125 ms to build, far more than a
    /// 4096² job saves. So [`run`](Self::run), a job that runs once, takes
    /// this route only for a pipeline key (weights, format, edge mode and
    /// the rest) one of the last 16 jobs had (the second image of a batch
    /// of one size, a loop), and a first job costs no more than
    /// before; [`prepare`](Self::prepare), whose job may be encoded many
    /// times, takes it at once.
    pub fn set_interior(&self, on: bool) {
        self.interior.store(on, Ordering::Relaxed);
    }

    /// Whether the fused kernel opens each step with a workgroup barrier
    /// (`ROW_SYNC`; on by default on CPU adapters, off elsewhere). On
    /// llvmpipe it makes the workgroup read each source row in order
    /// instead of one strip of it at a time, which the CPU's prefetchers
    /// follow: the 4096² → 2048² mitchell kernel takes about 26% less time
    /// (79 → 58 ms; README "Performance"). A GPU already interleaves a
    /// workgroup's warps, and the barrier is unmeasured there, so it stays
    /// off. The results are the same bits either way; tests use this to
    /// check that.
    pub fn set_row_sync(&self, on: bool) {
        self.row_sync.store(on, Ordering::Relaxed);
    }

    /// Whether [`run`](Self::run) writes each source straight into a
    /// texture whose memory the host maps, a linear Vulkan image (on by
    /// default on CPU adapters under Vulkan, off elsewhere). On lavapipe it
    /// spares the driver's one-thread copy of the upload into the source
    /// texture: for a 4096² f32 source, 256 MiB read and written (README
    /// "Performance"). Devices that offer no such image take the staging
    /// route. On other adapters (a GPU reading a linear image in host
    /// memory) it is unmeasured, so it stays off. The results are the same
    /// bits either way; tests use this to check that.
    pub fn set_host_write(&self, on: bool) {
        self.host_write.store(on, Ordering::Relaxed);
    }

    /// Whether an earlier job had the interior pipeline `key` (its
    /// weights, format and every other setting), which is then recorded
    /// (the last [`SEEN_INTERIORS`]).
    fn seen_interior(&self, key: &Key) -> bool {
        let mut seen = self.interiors.lock().unwrap_or_else(|p| p.into_inner());
        let found = seen.iter().position(|s| s == key).map(|at| seen.remove(at));
        if seen.len() >= SEEN_INTERIORS {
            seen.remove(0);
        }
        seen.push(*key);
        found.is_some()
    }

    /// The block kernels' shape for table `t`, whose [`block_span`] is
    /// `span`, with or without reaches.
    fn block_shape(&self, t: &WeightTable, span: usize) -> BlockShape {
        let reach =
            if self.reach.load(Ordering::Relaxed) { block_reach(t, 0..t.rows.len().div_ceil(4)) } else { FULL_REACH };
        BlockShape { span: span as u32, repeat: REPEAT, reach }
    }

    /// How many table textures are cached.
    pub fn cached_tables(&self) -> usize {
        self.tables.lock().map_or(0, |c| c.len())
    }

    /// A source texture for [`prepare`](Self::prepare): `Rgba32Float` or
    /// `Rgba8Unorm`, `size` pixels of tightly packed `bytes`.
    pub fn source_texture(&self, size: (usize, usize), format: wgpu::TextureFormat, bytes: &[u8]) -> wgpu::Texture {
        let t = texture(&self.ctx.device, "resample_image src", size, format);
        write_texture(&self.ctx.queue, &t, bytes, format.block_copy_size(None).unwrap_or(16));
        t
    }

    /// Gives a finished job's resources back to the pool, which then holds
    /// exactly those (a job of another shape does not pile memory up).
    fn release(&self, buffers: Vec<wgpu::Buffer>, textures: Vec<wgpu::Texture>, host_images: Vec<HostImage>) {
        let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
        *pool = Pool { buffers, textures, host_images };
    }

    fn pipeline(&self, key: Key) -> wgpu::ComputePipeline {
        let mut cache = self.pipelines.lock().unwrap_or_else(|p| p.into_inner());
        if matches!(key.blocks, Blocks::Interior(_)) && !cache.contains_key(&key) {
            // One pipeline per set of interior weights, and one for its
            // edges: keep only those of the interiors remembered, so that a
            // long run over many sizes does not pile them up.
            let seen = self.interiors.lock().unwrap_or_else(|p| p.into_inner());
            let remembered = |lo: u32, hi: u32| {
                seen.iter().any(|s| matches!(s.blocks, Blocks::Interior(i) if (i.lo, i.hi) == (lo, hi)))
            };
            cache.retain(|k, _| match k.blocks {
                Blocks::Interior(_) => seen.contains(k),
                Blocks::Edges { lo, hi } => remembered(lo, hi),
                Blocks::All => true,
            });
        }
        cache
            .entry(key)
            .or_insert_with(|| {
                let b = |v: bool| f64::from(u8::from(v));
                let mut constants = vec![
                    ("EDGE", f64::from(key.edge)),
                    ("NONFINITE", f64::from(key.nonfinite)),
                    ("SRC_U8", b(key.src_u8)),
                    ("DST_U8", b(key.dst_u8)),
                    ("DECODE", b(key.conv.decode)),
                    ("PREMULTIPLY", b(key.conv.premultiply)),
                    ("SRC_BUF", b(key.src_buf)),
                ];
                if let Some(shape) = key.block {
                    constants.extend([
                        ("BLOCK_SPAN", f64::from(shape.span)),
                        ("REPEAT", f64::from(shape.repeat)),
                        ("REACH_LO", f64::from(shape.reach.0)),
                        ("REACH_HI", f64::from(shape.reach.1)),
                        ("WHOLE_BLOCKS", b(key.whole_blocks)),
                    ]);
                }
                if let Some(slots) = key.fused {
                    constants.extend([
                        ("SLOTS", f64::from(slots)),
                        ("SEGMENT", SEGMENT_ROWS as f64),
                        ("ROW_SYNC", b(key.row_sync)),
                        ("ONE_FINISH", b(key.one_finish)),
                    ]);
                }
                match key.blocks {
                    Blocks::All => {}
                    Blocks::Interior(i) => {
                        constants.extend([
                            ("INTERIOR", 1.0),
                            ("INTERIOR_LO", f64::from(i.lo)),
                            ("INTERIOR_HI", f64::from(i.hi)),
                            ("INTERIOR_BASE", f64::from(i.base)),
                            ("INTERIOR_STRIDE", f64::from(i.stride)),
                        ]);
                        let names = interior_weight_names();
                        for (px, w) in i.weights.iter().enumerate() {
                            for (k, &bits) in w.iter().enumerate().filter(|(_, &bits)| bits != 0) {
                                constants.push((names[4 * px + k].name, f64::from(f32::from_bits(bits))));
                            }
                        }
                    }
                    Blocks::Edges { lo, hi } => {
                        constants.extend([("INTERIOR_LO", f64::from(lo)), ("INTERIOR_HI", f64::from(hi))]);
                    }
                }
                let entry = match (key.vertical, key.block.is_some(), key.fused.is_some()) {
                    (_, _, true) if matches!(key.blocks, Blocks::Edges { .. }) => "pass_hv_edges",
                    (_, _, true) => "pass_hv",
                    (false, false, _) => "pass_h",
                    (true, false, _) => "pass_v",
                    (false, true, _) => "pass_h4",
                    (true, true, _) => "pass_v4",
                };
                compute_pipeline(&self.ctx.device, &self.pipeline_layout, &self.module, entry, &constants)
            })
            .clone()
    }

    /// A table as an `Rgba32Uint` texture (layouts in the shader header):
    /// one row per output, one row per block of four, or the fused pass's
    /// schedule (`kind`). Cached by table identity.
    fn table(&self, t: &WeightTable, kind: TableKind) -> wgpu::Texture {
        self.table_with(t, kind, || match kind {
            TableKind::Output => output_table(t),
            TableKind::Block => block_table(t),
            TableKind::Schedule => unreachable!("schedules are built by prepare_fused"),
        })
    }

    /// [`table`](Self::table) with the texels from `build`, called only
    /// when the table is not cached.
    fn table_with(
        &self,
        t: &WeightTable,
        kind: TableKind,
        build: impl FnOnce() -> (usize, Vec<[u32; 4]>),
    ) -> wgpu::Texture {
        let key = (t.id(), kind);
        let mut cache = self.tables.lock().unwrap_or_else(|p| p.into_inner());
        if t.id() != 0 {
            if let Some(i) = cache.iter().position(|(k, _)| *k == key) {
                let hit = cache.remove(i);
                cache.push(hit.clone());
                return hit.1;
            }
        }
        let (width, data) = build();
        let height = data.len() / width;
        let tex = texture(&self.ctx.device, "resample_image table", (width, height), wgpu::TextureFormat::Rgba32Uint);
        write_texture(&self.ctx.queue, &tex, bytemuck::cast_slice(&data), 16);
        if t.id() != 0 {
            if cache.len() >= TABLE_CACHE {
                cache.remove(0);
            }
            cache.push((key, tex.clone()));
        }
        tex
    }

    /// A pass's output buffer from the pool (at least 16 bytes); the job's
    /// result (`result`) maps for reading where storage buffers map.
    fn out_buffer(&self, label: &str, bytes: u64, result: bool) -> wgpu::Buffer {
        let map = if result && self.mappable { wgpu::BufferUsages::MAP_READ } else { wgpu::BufferUsages::empty() };
        self.pool.lock().unwrap_or_else(|p| p.into_inner()).buffer(
            &self.ctx.device,
            label,
            bytes.max(16).next_multiple_of(16),
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | map,
        )
    }

    /// The source texture views of a dispatch, `(f32, u8)`: `input` where
    /// it reads one (in the binding of its format), placeholders elsewhere.
    fn source_views(&self, input: Option<&wgpu::Texture>) -> (wgpu::TextureView, wgpu::TextureView) {
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        match input {
            Some(t) if t.format() == wgpu::TextureFormat::Rgba8Unorm => (view(&self.dummy_f32), view(t)),
            Some(t) => (view(t), view(&self.dummy_u8)),
            None => (view(&self.dummy_f32), view(&self.dummy_u8)),
        }
    }

    /// One dispatch's bind group and the uniform it holds: `tables` are the
    /// table and the schedule (bindings 1 and 8), `out` the output window
    /// (RGBA8 with `out_u8`), and `src`, where the source is a buffer, that
    /// buffer, its row stride in pixels and the rows `[lo, hi)` to bind:
    /// the window also sets the uniform's `src_stride` and `src_row0`.
    fn bind_group(
        &self,
        mut params: Params,
        tables: [&wgpu::TextureView; 2],
        (src_f32, src_u8): &(wgpu::TextureView, wgpu::TextureView),
        out: wgpu::BufferBinding<'_>,
        out_u8: bool,
        src: Option<(&wgpu::Buffer, usize, (usize, usize))>,
    ) -> (wgpu::BindGroup, wgpu::Buffer) {
        let src = src.map(|(buffer, stride, (lo, hi))| {
            params.src_stride = stride as u32;
            params.src_row0 = lo as u32;
            window(buffer, lo, hi - lo, stride as u64 * 16)
        });
        let ub = self.ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("resample_image params"),
            contents: bytemuck::bytes_of(&params),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let (f32_out, u8_out) = if out_u8 {
            (self.dummy_buf.as_entire_binding(), wgpu::BindingResource::Buffer(out))
        } else {
            (wgpu::BindingResource::Buffer(out), self.dummy_buf.as_entire_binding())
        };
        let lut = self.lut.create_view(&Default::default());
        let tex = wgpu::BindingResource::TextureView;
        let entries = [
            wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
            wgpu::BindGroupEntry { binding: 1, resource: tex(tables[0]) },
            wgpu::BindGroupEntry { binding: 2, resource: tex(src_f32) },
            wgpu::BindGroupEntry { binding: 3, resource: tex(src_u8) },
            wgpu::BindGroupEntry { binding: 4, resource: tex(&lut) },
            wgpu::BindGroupEntry { binding: 5, resource: f32_out },
            wgpu::BindGroupEntry { binding: 6, resource: u8_out },
            wgpu::BindGroupEntry {
                binding: 7,
                resource: src.map_or_else(|| self.dummy_src.as_entire_binding(), wgpu::BindingResource::Buffer),
            },
            wgpu::BindGroupEntry { binding: 8, resource: tex(tables[1]) },
        ];
        let bind = self.ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("resample_image"),
            layout: &self.layout,
            entries: &entries[..if self.fusable { 9 } else { 8 }],
        });
        (bind, ub)
    }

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
            |t: &WeightTable| t.max_taps() as u64 <= super::LOOP_BUDGET && tex_ok((table_width(t), t.rows.len()));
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

    /// Binds a plan to `src` (a texture of the plan's source size, `Rgba32Float`
    /// or `Rgba8Unorm` with `STORAGE_BINDING`). The caller checked [`fits`](Self::fits).
    pub fn prepare(
        &self,
        plan: &Plan,
        src: &wgpu::Texture,
        dst_rgba8: bool,
        conv: Rgba8Conv,
        nonfinite: u32,
        limits: &TileLimits,
    ) -> Result<ImageJob, GpuError> {
        self.prepare_input(plan, Input::Texture(src), dst_rgba8, conv, nonfinite, limits, false)
    }

    /// [`prepare`](Self::prepare) from `src`; `once` for a job that runs
    /// once ([`run`](Self::run)), which takes the fused kernel's interior
    /// route only for a pipeline key an earlier job had (see
    /// [`set_interior`](Self::set_interior)).
    #[allow(clippy::too_many_arguments)]
    fn prepare_input(
        &self,
        plan: &Plan,
        src: Input<'_>,
        dst_rgba8: bool,
        conv: Rgba8Conv,
        nonfinite: u32,
        limits: &TileLimits,
        once: bool,
    ) -> Result<ImageJob, GpuError> {
        let passes = Self::passes(plan);
        if passes.is_empty() {
            return Err(GpuError::Unsupported("an identity plan has no passes".into()));
        }
        if let Some(job) = self.prepare_fused(plan, src, dst_rgba8, conv, nonfinite, limits, once) {
            return Ok(job);
        }
        let (dw, dh) = plan.spec.dst;
        let mut steps = Vec::new();
        let mut keep = Vec::new();
        let mut textures = Vec::new();
        // What the next pass reads: a texture, or the previous pass's
        // output (buffer, its row stride in pixels), which the job keeps
        // unless the caller owns it (an upload buffer).
        let (mut input, mut prev, mut prev_owned) = match src {
            Input::Texture(t) => (t.clone(), None, false),
            Input::Buffer(b, stride) => (self.dummy_f32.clone(), Some((b.clone(), stride)), false),
        };
        let (mut w, mut h) = plan.spec.src;
        let mut out = None;
        for (k, &vertical) in passes.iter().enumerate() {
            let last = k + 1 == passes.len();
            let table = if vertical { &plan.v } else { &plan.h };
            let (nw, nh) = if vertical { (w, dh) } else { (dw, h) };
            let out_u8 = last && dst_rgba8;
            let bpp: u64 = if out_u8 { 4 } else { 16 };
            // Intermediate rows are padded to 256 bytes: the windows a next
            // pass binds then start on aligned offsets, and the copy into a
            // texture (where a window would not fit) needs it too.
            let stride = if last { nw } else { padded_stride(nw, bpp) };
            let stride_bytes = stride as u64 * bpp;
            let label = if last { "resample_image dst" } else { "resample_image mid" };
            let buffer = self.out_buffer(label, stride_bytes * nh as u64, last);
            let taps = table.max_taps().max(1) as u64;
            let band = Self::band_rows_for_work(limits, stride_bytes, nh, nw as u64 * taps)
                .ok_or_else(|| GpuError::TooLarge("one output row is larger than one storage binding".into()))?;
            // Only a source texture holds RGBA8; buffers hold working values.
            let in_u8 = prev.is_none() && input.format() == wgpu::TextureFormat::Rgba8Unorm;
            let nf = if in_u8 { 2 } else { nonfinite };
            // The exact span (with the reach off, rounding it up would cost
            // loads and multiply-adds of zero weights in every block).
            let span = block_span(table);
            let block = (nf == 2 && span <= MAX_SPAN).then(|| self.block_shape(table, span));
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
            let key = Key {
                vertical,
                block,
                edge: plan.spec.edge.shader_code(),
                nonfinite: nf,
                src_u8: in_u8,
                src_buf: src_buf.is_some(),
                fused: None,
                one_finish: false,
                row_sync: false,
                whole_blocks: !vertical && block.is_some() && whole_blocks(nw, stride),
                blocks: Blocks::All,
                dst_u8: out_u8,
                conv: if in_u8 || out_u8 { conv } else { Rgba8Conv::default() },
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
                    out_u8,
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
            if last {
                out = Some(buffer);
            } else {
                prev = Some((buffer, stride));
                prev_owned = true;
            }
            (w, h) = (nw, nh);
        }
        let out = out.ok_or_else(|| GpuError::Unsupported("no pass ran".into()))?;
        Ok(ImageJob { steps, out, size: (dw, dh), rgba8: dst_rgba8, keep, textures })
    }

    /// The plan as one fused dispatch per band (`pass_hv`), where fusing is
    /// on and the job allows it: both passes, horizontal first, no NaN or
    /// infinity to honour (the block kernels' promise), a horizontal block
    /// span and a vertical schedule within the shader's limits, and source
    /// windows that fit one binding. `None` runs it as two passes.
    #[allow(clippy::too_many_arguments)]
    fn prepare_fused(
        &self,
        plan: &Plan,
        src: Input<'_>,
        dst_rgba8: bool,
        conv: Rgba8Conv,
        nonfinite: u32,
        limits: &TileLimits,
        once: bool,
    ) -> Option<ImageJob> {
        let in_u8 = matches!(src, Input::Texture(t) if t.format() == wgpu::TextureFormat::Rgba8Unorm);
        let schedule = self.fused_schedule(plan, in_u8, nonfinite)?;
        let span = block_span(&plan.h);
        let (dw, dh) = plan.spec.dst;
        let bpp: u64 = if dst_rgba8 { 4 } else { 16 };
        let stride_bytes = dw as u64 * bpp;
        // Work per output row: the horizontal filter of its share of the
        // steps, and its vertical taps.
        let per_row = (schedule.rows.len() * dw * plan.h.max_taps()).div_ceil(dh) + dw * plan.v.max_taps();
        let mut band = Self::band_rows_for_work(limits, stride_bytes, dh, per_row as u64)?;
        let segs = |r0: usize, rows: usize| r0 / SEGMENT_ROWS..(r0 + rows).div_ceil(SEGMENT_ROWS);
        // A buffer source is bound in windows of the rows each band reads:
        // bands shrink until those fit one binding.
        if let Input::Buffer(_, in_stride) = src {
            let rows_read = |r0: usize, rows: usize| schedule.input_rows(segs(r0, rows));
            band = shrink_band(band, dh, in_stride as u64 * 16, limits, rows_read)?;
        }
        let out = self.out_buffer("resample_image dst", stride_bytes * dh as u64, true);
        let shape = self.block_shape(&plan.h, span);
        let key = Key {
            vertical: false,
            block: Some(shape),
            edge: plan.spec.edge.shader_code(),
            nonfinite: 2,
            src_u8: in_u8,
            src_buf: matches!(src, Input::Buffer(..)),
            fused: Some(schedule.slots as u32),
            one_finish: schedule.finish.iter().all(|&f| f <= 1),
            row_sync: self.row_sync.load(Ordering::Relaxed),
            whole_blocks: whole_blocks(dw, dw), // the stride is dw (Params::band below)
            blocks: Blocks::All,
            dst_u8: dst_rgba8,
            conv: if in_u8 || dst_rgba8 { conv } else { Rgba8Conv::default() },
        };
        // Where the row's interior blocks share their weights, they run with
        // those as constants, the edges in a dispatch of their own, without
        // row barriers (those past the edges return early).
        let interior =
            if self.interior.load(Ordering::Relaxed) { interior_blocks(&plan.h, plan.spec.src.0) } else { None };
        let interior = interior
            .map(|i| {
                let reach = if shape.reach == FULL_REACH {
                    FULL_REACH
                } else {
                    block_reach(&plan.h, i.lo as usize..i.lo as usize + 1)
                };
                (i, Key { block: Some(BlockShape { reach, ..shape }), blocks: Blocks::Interior(i), ..key })
            })
            .filter(|(_, inner)| self.seen_interior(inner) || !once);
        let (pipeline, edges) = match interior {
            Some((i, inner)) => {
                let outer = Key { blocks: Blocks::Edges { lo: i.lo, hi: i.hi }, row_sync: false, ..key };
                let count = i.lo + dw.div_ceil(4) as u32 - i.hi;
                (self.pipeline(inner), (count > 0).then(|| (self.pipeline(outer), count)))
            }
            None => (self.pipeline(key), None),
        };
        let h_view = self.table(&plan.h, TableKind::Block).create_view(&Default::default());
        let s_view = self
            .table_with(&plan.v, TableKind::Schedule, || schedule_table(&schedule))
            .create_view(&Default::default());
        let src_views = self.source_views(match src {
            Input::Texture(t) => Some(t),
            Input::Buffer(..) => None,
        });
        let mut steps = Vec::new();
        let mut keep = Vec::new();
        let blocks = (dw as u32).div_ceil(4);
        let mut bands = |band: usize, pipeline: &wgpu::ComputePipeline, edges: Option<u32>| {
            for r0 in (0..dh).step_by(band) {
                let rows = band.min(dh - r0);
                let src_window = match src {
                    Input::Buffer(b, in_stride) => Some((b, in_stride, schedule.input_rows(segs(r0, rows)))),
                    Input::Texture(_) => None,
                };
                let (bind, ub) = self.bind_group(
                    Params::band(dw, rows, r0, dw, plan.spec.src),
                    [&h_view, &s_view],
                    &src_views,
                    window(&out, r0, rows, stride_bytes),
                    dst_rgba8,
                    src_window,
                );
                let segments = (rows as u32).div_ceil(SEGMENT_ROWS as u32);
                let work = (rows * per_row) as u64;
                steps.push(match edges {
                    None => Step::Dispatch {
                        pipeline: pipeline.clone(),
                        bind,
                        groups: (blocks.div_ceil(WG), segments),
                        work,
                        name: if interior.is_some() { "pass_hv interior" } else { "pass_hv" },
                    },
                    Some(count) => Step::Dispatch {
                        pipeline: pipeline.clone(),
                        bind,
                        groups: ((count * segments).div_ceil(EDGE_LANES), 1),
                        work: work * u64::from(count) / u64::from(blocks),
                        name: "pass_hv edges",
                    },
                });
                keep.push(ub);
            }
        };
        bands(band, &pipeline, None);
        // The edges take little work: one dispatch for every row where the
        // output fits one binding (each dispatch costs more than its few
        // SIMD groups here).
        if let Some((edge_pipeline, count)) = &edges {
            let whole = matches!(src, Input::Texture(_))
                && stride_bytes * dh as u64 <= limits.max_binding_bytes
                && (dh * per_row) as u64 * u64::from(*count) / u64::from(blocks) <= limits.max_work
                && (u64::from(*count) * dh.div_ceil(SEGMENT_ROWS) as u64).div_ceil(u64::from(EDGE_LANES))
                    <= u64::from(limits.max_groups);
            bands(if whole { dh } else { band }, edge_pipeline, Some(*count));
        }
        Some(ImageJob { steps, out, size: (dw, dh), rgba8: dst_rgba8, keep, textures: Vec::new() })
    }

    /// The fused kernel's schedule where fusing is on and the plan allows
    /// it from a source of 8-bit values (`in_u8`) or working values under
    /// `nonfinite`: both passes, horizontal first, no NaN or infinity to
    /// honour, blocks, slots, table and loop trips within the shader's and
    /// the device's limits. `None` where the plan runs as two passes.
    fn fused_schedule(&self, plan: &Plan, in_u8: bool, nonfinite: u32) -> Option<Schedule> {
        let eligible = self.fusable
            && self.fuse.load(Ordering::Relaxed)
            && plan.run_h
            && plan.run_v
            && plan.order == PassOrder::HorizontalFirst
            && (in_u8 || nonfinite == 2)
            && block_span(&plan.h) <= MAX_SPAN;
        if !eligible {
            return None;
        }
        let schedule = Schedule::for_pass_hv(&plan.v)?;
        let dim = self.ctx.device.limits().max_texture_dimension_2d as usize;
        // The table's height, and each invocation's loop trips (steps and
        // the stores between them) within llvmpipe's loop limit.
        let trips = schedule.segments.iter().map(|g| g.steps + g.rows).max().unwrap_or(0);
        if schedule.segments.len() + schedule.rows.len() > dim || trips as u64 > super::LOOP_BUDGET {
            return None;
        }
        Some(schedule)
    }

    /// Uploads `src` (the plan's source size), runs the plan and reads the
    /// result back.
    ///
    /// f32 sources are scanned as they are copied up: the plan's
    /// [`NonFinite`](crate::plan::NonFinite) policy then picks the kernels
    /// (the block kernels need the promise that no value is NaN or
    /// infinite), refuses the image under `Error`, and an opaque image
    /// comes back exactly opaque (an f32 sum of weights is 1 only to a few
    /// ulp). RGBA8 sources hold no such values.
    pub fn run(
        &self,
        plan: &Plan,
        src: Source<'_>,
        dst: Dest<'_>,
        conv: Rgba8Conv,
        limits: &TileLimits,
    ) -> Result<(), GpuError> {
        let dst_rgba8 = matches!(dst, Dest::Rgba8(_));
        let (sw, sh) = plan.spec.src;
        let (format, len, bpp): (_, usize, u32) = match src {
            Source::F32(p) => (wgpu::TextureFormat::Rgba32Float, p.len() * 16, 16),
            Source::Rgba8(b) => (wgpu::TextureFormat::Rgba8Unorm, b.len(), 4),
        };
        if len != sw * sh * bpp as usize {
            return Err(GpuError::Unsupported(format!(
                "source holds {len} bytes, the plan wants {sw}x{sh} pixels of {bpp} bytes"
            )));
        }
        let device = &self.ctx.device;
        let queue = &self.ctx.queue;
        let take_buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            self.pool.lock().unwrap_or_else(|p| p.into_inner()).buffer(device, label, size, usage)
        };
        // On a CPU adapter the source goes straight into a texture the host
        // maps (host_image.rs); elsewhere it goes up through a kept staging
        // buffer, rows padded to the copy alignment. Where storage buffers
        // map and no such texture exists, the first pass may read f32 pixels
        // from the staging buffer in place, with no copy into a texture
        // (decided after the scan below).
        let host = if self.host_write.load(Ordering::Relaxed) {
            self.pool.lock().unwrap_or_else(|p| p.into_inner()).host_image(device, queue, (sw, sh), format)
        } else {
            None
        };
        let direct = host.is_some();
        let storage_upload = self.mappable && matches!(src, Source::F32(_)) && host.is_none();
        let padded = padded_stride(sw, u64::from(bpp)) * bpp as usize;
        let upload = (!direct).then(|| {
            take_buffer(
                "resample_image upload",
                (padded * sh).max(16) as u64,
                wgpu::BufferUsages::MAP_WRITE
                    | wgpu::BufferUsages::COPY_SRC
                    | if storage_upload { wgpu::BufferUsages::STORAGE } else { wgpu::BufferUsages::empty() },
            )
        });
        let (bytes, row, op): (&[u8], usize, _) = match src {
            Source::F32(p) => (bytemuck::cast_slice(p), sw * 16, PixelOp::Scan),
            Source::Rgba8(b) => (b, sw * 4, PixelOp::Copy),
        };
        let seen = match (&upload, &host) {
            (None, Some(h)) => {
                // SAFETY: the mapped image holds `sh` rows `row_pitch` apart
                // (HostImage::new checked), of at least `row` bytes, and no
                // submitted work reads it: it is new, or came from the pool,
                // which takes it back only after its job's result was read.
                unsafe { upload_rows(h.mapped(), bytes, row, h.row_pitch(), op) }
            }
            _ => {
                let upload = upload.as_ref().expect("a staging buffer unless the host writes the texture");
                self.ctx.map_and_wait(upload, wgpu::MapMode::Write)?;
                let seen = {
                    let mut view = upload
                        .get_mapped_range_mut(..)
                        .map_err(|e| GpuError::Wgpu { stage: "uploading", message: e.to_string() })?;
                    let mut whole = view.slice(..);
                    assert!(
                        bytes.len() / row.max(1) * padded <= whole.len(),
                        "the upload buffer holds the padded rows"
                    );
                    // wgpu's write-only view is not `Send`: its raw pointer is.
                    let dst = whole.as_raw_ptr().cast::<u8>().as_ptr();
                    // SAFETY: the mapped range holds every padded row (asserted
                    // here; upload_rows asserts row <= padded), and nothing else
                    // touches it until the view drops.
                    unsafe { upload_rows(dst, bytes, row, padded, op) }
                };
                upload.unmap();
                seen
            }
        };
        let scanned = Scanned { opaque: seen.opaque && op == PixelOp::Scan, ..seen };
        let nonfinite = match (src, scanned.nonfinite) {
            (Source::F32(px), true) if plan.spec.nonfinite == crate::plan::NonFinite::Error => {
                let (x, y) = crate::image::Image::first_nonfinite_in(px, sw).unwrap_or((0, 0));
                // Refused: the pool takes back what this job took from it.
                let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
                pool.buffers.extend(upload);
                pool.host_images.extend(host);
                return Err(GpuError::NonFinite(x, y));
            }
            (Source::F32(_), has) => plan.spec.nonfinite.shader_code(has),
            (Source::Rgba8(_), _) => 2,
        };
        // The fused kernel with its row barriers reads a texture faster than
        // the buffer in place, by more than the copy costs (on lavapipe,
        // 4096² → 2048² mitchell f32, host to host: 105 ms through the copy,
        // 142 ms reading in place with the barriers, 125 ms without them;
        // README "Performance"), so it gets the copy. (prepare_fused reads
        // the setting again: a set_row_sync in between only picks the
        // slower route.)
        let copy_for_row_sync = storage_upload
            && self.row_sync.load(Ordering::Relaxed)
            && self.fused_schedule(plan, false, nonfinite).is_some();
        let tex = match &host {
            Some(h) => Some(h.texture().clone()),
            None => (!storage_upload || copy_for_row_sync).then(|| {
                self.pool.lock().unwrap_or_else(|p| p.into_inner()).texture(
                    device,
                    "resample_image src",
                    (sw, sh),
                    format,
                )
            }),
        };
        let opaque = scanned.opaque && plan.spec.edge != crate::weights::EdgeMode::Zero;
        let input = match (&tex, &upload) {
            (Some(t), _) => Input::Texture(t),
            (None, Some(u)) => Input::Buffer(u, padded / bpp as usize),
            (None, None) => unreachable!("a source without a texture is the staging buffer"),
        };
        let job = self.prepare_input(plan, input, dst_rgba8, conv, nonfinite, limits, true)?;
        let new_encoder =
            || device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("resample_image") });
        let mut encoder = new_encoder();
        let mut names = job.step_names();
        if let (Some(t), Some(u)) = (&tex, &upload) {
            record(&Step::Copy { buffer: u.clone(), stride_bytes: padded as u32, texture: t.clone() }, &mut encoder);
            names.insert(0, "copy");
        }
        *self.last_steps.lock().unwrap_or_else(|p| p.into_inner()) = names;
        job.encode_split(&mut encoder, limits.max_work, |e| {
            let full = std::mem::replace(e, new_encoder());
            queue.submit([full.finish()]);
        });
        let (dw, dh) = job.size;
        let out_bytes = dw * dh * if dst_rgba8 { 4 } else { 16 };
        // Where the output buffer itself maps (a CPU adapter), it is read in
        // place; elsewhere it is copied into a mappable one first.
        let readback = if job.out.usage().contains(wgpu::BufferUsages::MAP_READ) {
            None
        } else {
            let b = take_buffer(
                "resample_image readback",
                job.out.size(),
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            encoder.copy_buffer_to_buffer(&job.out, 0, &b, 0, job.out.size());
            Some(b)
        };
        queue.submit([encoder.finish()]);
        let mapped = readback.as_ref().unwrap_or(&job.out);
        self.ctx.map_and_wait(mapped, wgpu::MapMode::Read)?;
        {
            let view = mapped
                .get_mapped_range(..)
                .map_err(|e| GpuError::Wgpu { stage: "reading back", message: e.to_string() })?;
            let bytes = &view[..out_bytes];
            match dst {
                Dest::Rgba8(v) => {
                    v.resize(bytes.len(), 0);
                    par_copy(v, bytes, PixelOp::Copy);
                }
                Dest::F32(v) => {
                    v.resize(dw * dh, [0.0; 4]);
                    let op = if opaque { PixelOp::OpaqueAlpha } else { PixelOp::Copy };
                    par_copy(bytemuck::cast_slice_mut(v), bytes, op);
                }
            }
        }
        mapped.unmap();
        let ImageJob { out: out_buf, mut keep, mut textures, .. } = job;
        keep.push(out_buf);
        keep.extend(readback);
        // A host-written texture goes back to the pool as such, not among
        // the textures a copy fills.
        keep.extend(upload);
        if host.is_none() {
            textures.extend(tex);
        }
        self.release(keep, textures, host.into_iter().collect());
        Ok(())
    }
}

/// The largest band of at most `band` output rows (of `rows`), halved
/// down to [`BAND_ALIGN`], whose every window of input rows (`rows_read`,
/// rows of `in_bytes`) fits one binding; `None` where even that does not.
fn shrink_band(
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
fn window(buffer: &wgpu::Buffer, r0: usize, rows: usize, stride_bytes: u64) -> wgpu::BufferBinding<'_> {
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

/// Whether every block of four outputs of rows `width` wide, `stride`
/// apart, lies inside its row and starts on a four-pixel boundary (the
/// shader's `WHOLE_BLOCKS`).
fn whole_blocks(width: usize, stride: usize) -> bool {
    width % 4 == 0 && stride % 4 == 0
}

/// The input rows `[lo, hi)` that output rows `r0 .. r0 + rows` of a pass
/// read: along a vertical pass (on an axis of `len`), every row the kernel
/// loads, through the edge mode; along a horizontal one, the same rows.
/// A block kernel (`block`) loads its block's span, padded with the span's
/// last row, and row 0 for a block without taps; a one-output kernel loads
/// its taps, padded with its last tap, and nothing for a row without taps.
/// `r0` is a multiple of 4, so blocks do not straddle bands.
fn input_rows(
    t: &WeightTable,
    edge: crate::weights::EdgeMode,
    vertical: bool,
    block: bool,
    len: usize,
    r0: usize,
    rows: usize,
) -> (usize, usize) {
    if !vertical {
        return (r0, r0 + rows);
    }
    let n = len as i64;
    let ranges: Vec<(i64, i64)> = if block {
        (r0 / 4..(r0 + rows).div_ceil(4))
            .map(|b| {
                let (base, span) = block_range(t, b);
                (base, base + span.max(1) as i64)
            })
            .collect()
    } else {
        t.rows[r0..r0 + rows].iter().map(|r| (r.first, r.first + i64::from(r.count))).collect()
    };
    let mapped = ranges.into_iter().flat_map(|(a, b)| (a..b).map(move |j| edge.map(j, n).clamp(0, n - 1)));
    let (lo, hi) = mapped.fold((n - 1, 0), |(lo, hi), j| (lo.min(j), hi.max(j)));
    if lo > hi {
        (0, 1)
    } else {
        (lo as usize, hi as usize + 1)
    }
}

/// Texels per table row: a header and four weights per texel.
fn table_width(t: &WeightTable) -> usize {
    1 + t.max_taps().div_ceil(4).max(1)
}

/// Rows (invocations' rows or columns) a block invocation repeats with the
/// same weights.
const REPEAT: u32 = 8;

/// The most pixels a block may span (the shader's `MAX_SPAN`).
const MAX_SPAN: usize = 24;

/// The one-output-per-row table: `(width, texels)`.
fn output_table(t: &WeightTable) -> (usize, Vec<[u32; 4]>) {
    let width = table_width(t);
    let mut data = vec![[0u32; 4]; width * t.rows.len().max(1)];
    for (i, r) in t.rows.iter().enumerate() {
        data[i * width] = [(r.first as i32) as u32, r.count, 0, 0];
        for k in 0..r.count as usize {
            data[i * width + 1 + k / 4][k % 4] = (t.weights[r.offset as usize + k] as f32).to_bits();
        }
    }
    (width, data)
}

/// The rows of block `b`: outputs `4b .. 4b + 3` (fewer in a last block).
fn block_rows(t: &WeightTable, b: usize) -> &[crate::weights::TapRow] {
    &t.rows[4 * b..(4 * b + 4).min(t.rows.len())]
}

/// The input range `(base, span)` that outputs `4b .. 4b + 3` read.
fn block_range(t: &WeightTable, b: usize) -> (i64, usize) {
    let live = block_rows(t, b).iter().filter(|r| r.count > 0);
    let lo = live.clone().map(|r| r.first).min();
    let hi = live.map(|r| r.first + i64::from(r.count)).max();
    match (lo, hi) {
        (Some(lo), Some(hi)) => (lo, (hi - lo) as usize),
        _ => (0, 0),
    }
}

/// The largest span of a table's blocks of four outputs.
fn block_span(t: &WeightTable) -> usize {
    (0..t.rows.len().div_ceil(4)).map(|b| block_range(t, b).1).max().unwrap_or(0).max(1)
}

/// Per output k of a block, the block pixels `lo ..= hi - 1` it gives a
/// nonzero weight in any block, as bytes k of `(lo, hi)` (`(0, 0)` for an
/// output that weighs none): its reach. The block kernels multiply-add
/// only inside it: a product of a zero weight and a finite value adds
/// nothing, and the host checked the source for NaN and infinity (a
/// first pass can still overflow; see the shader's accuracy note).
/// Over the blocks `blocks` of the table.
fn block_reach(t: &WeightTable, blocks: std::ops::Range<usize>) -> (u32, u32) {
    let (mut lo, mut hi) = ([u32::MAX; 4], [0u32; 4]);
    for b in blocks {
        let (base, _) = block_range(t, b);
        for (k, r) in block_rows(t, b).iter().enumerate() {
            let w = &t.weights[r.offset as usize..][..r.count as usize];
            let nonzero = |tap: &usize| w[*tap] as f32 != 0.0;
            if let (Some(a), Some(z)) = ((0..w.len()).find(nonzero), (0..w.len()).rfind(nonzero)) {
                let at = (r.first - base) as u32;
                lo[k] = lo[k].min(at + a as u32);
                hi[k] = hi[k].max(at + z as u32 + 1);
            }
        }
    }
    (0..4).fold((0, 0), |(l, h), k| {
        let (a, z) = if lo[k] < hi[k] { (lo[k], hi[k]) } else { (0, 0) };
        (l | a << (8 * k), h | z << (8 * k))
    })
}

/// The most blocks outside the interior that [`interior_blocks`] leaves
/// to the edge dispatch (which runs every segment's edge blocks side by
/// side, without row barriers): a workgroup's worth per segment.
const MAX_EDGE_BLOCKS: usize = WG as usize;

/// Invocations of each workgroup of the fused kernel's edge dispatch that
/// run a block (the shader's `pass_hv_edges`): one SIMD group on llvmpipe, so
/// that the few blocks spread over workgroups, which run on all threads.
const EDGE_LANES: u32 = 8;

/// How many interiors [`ImagePasses`] remembers.
const SEEN_INTERIORS: usize = 16;

/// The fewest interior blocks worth a pipeline of their own: two SIMD
/// groups of 8 on llvmpipe.
const MIN_INTERIOR_BLOCKS: usize = 16;

/// The interior of table `t` along an axis of `len` pixels: the longest
/// run of blocks around the middle one that have its weights (to the bit)
/// and its span, start a fixed stride apart and lie inside the axis, so
/// that the fused kernel can run them with constant weights and no edge
/// mapping. `None` where the weights do not repeat block by block (most
/// ratios but 2^k to 1 and 1 to 2^k: the phase of four outputs must come
/// round again), or the run is short, or it leaves more than
/// [`MAX_EDGE_BLOCKS`] outside.
fn interior_blocks(t: &WeightTable, len: usize) -> Option<Interior> {
    let blocks = t.rows.len().div_ceil(4);
    if blocks < MIN_INTERIOR_BLOCKS || block_span(t) > MAX_SPAN {
        return None;
    }
    let (width, data) = block_table(t);
    let row = |b: usize| &data[b * width..(b + 1) * width];
    let m = blocks / 2;
    let (base_m, span_m) = block_range(t, m);
    let stride = block_range(t, m + 1).0 - base_m;
    let same = |b: usize| {
        let (base, span) = block_range(t, b);
        block_rows(t, b).len() == 4
            && span == span_m
            && base == base_m + (b as i64 - m as i64) * stride
            && base >= 0
            && base + span as i64 <= len as i64
            && row(b)[1..] == row(m)[1..]
    };
    if !same(m) {
        return None;
    }
    let lo = (0..m).rev().take_while(|&b| same(b)).last().unwrap_or(m);
    let hi = (m + 1..blocks).take_while(|&b| same(b)).last().map_or(m + 1, |b| b + 1);
    if hi - lo < MIN_INTERIOR_BLOCKS || lo + blocks - hi > MAX_EDGE_BLOCKS {
        return None;
    }
    let mut weights = [[0u32; 4]; MAX_SPAN];
    for (w, texel) in weights.iter_mut().zip(&row(m)[1..]) {
        *w = *texel;
    }
    Some(Interior {
        lo: lo as u32,
        hi: hi as u32,
        base: i32::try_from(base_m - m as i64 * stride).ok()?,
        stride: i32::try_from(stride).ok()?,
        weights,
    })
}

/// The names of the shader's `IW{i}_{k}` overrides, pixel by pixel (the
/// last of its table).
fn interior_weight_names() -> &'static [crate::shaders::Override] {
    let all = crate::shaders::find("resample_image").expect("resample_image is in the shader table").overrides;
    &all[all.len() - 4 * MAX_SPAN..]
}

/// The block table: `(width, texels)`, one row per block of four outputs.
fn block_table(t: &WeightTable) -> (usize, Vec<[u32; 4]>) {
    let blocks = t.rows.len().div_ceil(4);
    let width = 1 + block_span(t).next_multiple_of(4);
    let mut data = vec![[0u32; 4]; width * blocks.max(1)];
    for b in 0..blocks {
        let (base, span) = block_range(t, b);
        data[b * width] = [(base as i32) as u32, span as u32, 0, 0];
        for (k, r) in block_rows(t, b).iter().enumerate() {
            for tap in 0..r.count as usize {
                let i = (r.first - base) as usize + tap;
                data[b * width + 1 + i][k] = (t.weights[r.offset as usize + tap] as f32).to_bits();
            }
        }
    }
    (width, data)
}

/// The fused pass's schedule table: `(width, texels)`, segment headers
/// then one row per step (layout in the shader header).
fn schedule_table(s: &Schedule) -> (usize, Vec<[u32; 4]>) {
    let width = 1 + s.slots.div_ceil(4);
    let base = s.segments.len();
    let mut data = vec![[0u32; 4]; width * (base + s.rows.len())];
    for (k, g) in s.segments.iter().enumerate() {
        data[k * width] = [(base + g.first_step) as u32, g.steps as u32, g.row0 as u32, g.rows as u32];
    }
    for i in 0..s.rows.len() {
        let row = (base + i) * width;
        data[row] = [s.rows[i] as u32, s.finish[i], 0, 0];
        for (m, &w) in s.step_weights(i).iter().enumerate() {
            data[row + 1 + m / 4][m % 4] = (w as f32).to_bits();
        }
    }
    (width, data)
}

/// Pixels per buffer row such that a row is a multiple of the
/// buffer-to-texture copy alignment (256 bytes, which also satisfies any
/// device's storage-binding offset alignment: row windows start on rows).
fn padded_stride(w: usize, bpp: u64) -> usize {
    let per = (u64::from(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) / bpp) as usize;
    w.div_ceil(per) * per
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_fused_schedule_fits_the_shaders_overrides() {
        // The shader holds SLOTS accumulators (16 fields) and reads
        // segments SEGMENT rows long: the host schedule must agree.
        let info = crate::shaders::find("resample_image").expect("in the table");
        let ov = |name: &str| info.overrides.iter().find(|o| o.name == name).expect(name);
        assert_eq!(ov("SLOTS").max as usize, crate::fused::MAX_SLOTS);
        assert_eq!(ov("SEGMENT").default as usize, super::SEGMENT_ROWS);
        let slot = |l: &&str| {
            let t = l.trim();
            t.strip_prefix('s').and_then(|t| t.strip_suffix(": Acc,")).is_some_and(|n| n.parse::<u32>().is_ok())
        };
        let fields = info.source.lines().filter(slot).count();
        assert_eq!(fields, crate::fused::MAX_SLOTS, "Slots fields in the shader");
    }

    #[test]
    fn interior_blocks_share_the_tables_weights_and_no_more_blocks_do() {
        // Every interior block must have the middle block's weights to the
        // bit, its span, a first pixel on the stride and every pixel
        // inside the axis; the blocks just outside must fail one of those.
        // Ratios whose weights do not repeat block by block have none.
        use crate::filter::Filter;
        use crate::plan::{Plan, ResizeSpec};
        use crate::weights::EdgeMode;
        let table = |filter, src: usize, dst: usize, edge| {
            let mut spec = ResizeSpec::new(filter, (src, 8), (dst, 8));
            spec.edge = edge;
            Plan::new(&spec).unwrap().h
        };
        for edge in EdgeMode::ALL {
            for (filter, src, dst, stride) in [
                (Filter::MITCHELL, 4096, 2048, 8),
                (Filter::MITCHELL, 300, 150, 8),
                (Filter::LANCZOS3, 130, 260, 2),
                (Filter::Box, 256, 64, 16),
                (Filter::Gaussian { sigma: 0.8 }, 100, 200, 2),
            ] {
                let t = table(filter, src, dst, edge);
                let what = format!("{edge:?} {filter} {src}->{dst}");
                let i = super::interior_blocks(&t, src).unwrap_or_else(|| panic!("{what}: no interior"));
                assert_eq!(i.stride, stride, "{what}");
                // Independently of the block table: each of block b's rows
                // is block lo's row shifted by the stride, with the same
                // weights to the bit, and inside the axis.
                let lo = i.lo as usize;
                let fits = |b: usize| {
                    let shift = (b as i64 - lo as i64) * i64::from(i.stride);
                    (0..4).all(|k| {
                        let (x, x0) = (4 * b + k, 4 * lo + k);
                        let bits =
                            |x: usize| t.row_weights(x).iter().map(|w| (*w as f32).to_bits()).collect::<Vec<_>>();
                        x < t.rows.len()
                            && t.rows[x].first == t.rows[x0].first + shift
                            && t.rows[x].first >= 0
                            && t.rows[x].first + i64::from(t.rows[x].count) <= src as i64
                            && bits(x) == bits(x0)
                    })
                };
                let (width, data) = super::block_table(&t);
                let texels = |b: usize| &data[b * width + 1..(b + 1) * width];
                assert!(texels(lo).iter().zip(&i.weights).all(|(a, w)| a == w), "{what}: the weights are block lo's");
                assert!(i.weights[width - 1..].iter().all(|w| *w == [0; 4]), "{what}: no weights past the span");
                let blocks = t.rows.len().div_ceil(4);
                assert!((i.lo..i.hi).all(|b| fits(b as usize)), "{what}");
                assert!(i.lo == 0 || !fits(i.lo as usize - 1), "{what}: block {} left out", i.lo - 1);
                assert!(i.hi as usize == blocks || !fits(i.hi as usize), "{what}: block {} left out", i.hi);
                assert!(i.hi - i.lo >= super::MIN_INTERIOR_BLOCKS as u32, "{what}");
            }
        }
        // 2x down with renormalised edges: the first and last blocks have
        // trimmed taps; clamped ones keep their weights, but read outside.
        let i = super::interior_blocks(&table(Filter::MITCHELL, 4096, 2048, EdgeMode::Renormalise), 4096).unwrap();
        assert_eq!((i.lo, i.hi, i.base), (1, 511, -3));
        let i = super::interior_blocks(&table(Filter::MITCHELL, 4096, 2048, EdgeMode::Clamp), 4096).unwrap();
        assert_eq!((i.lo, i.hi, i.base), (1, 511, -3));
        // Weights that come round only every few blocks, or too few blocks.
        for (src, dst) in [(4096, 2000), (300, 113), (1000, 1500), (40, 20)] {
            let t = table(Filter::MITCHELL, src, dst, EdgeMode::Renormalise);
            assert!(super::interior_blocks(&t, src).is_none(), "{src}->{dst}");
        }
    }

    #[test]
    fn full_reach_is_the_shaders_defaults_and_holds_the_largest_span() {
        let info = crate::shaders::find("resample_image").expect("in the table");
        let ov = |name: &str| info.overrides.iter().find(|o| o.name == name).expect(name);
        assert_eq!((ov("REACH_LO").default as u32, ov("REACH_HI").default as u32), super::FULL_REACH);
        assert_eq!(ov("BLOCK_SPAN").max as usize, super::MAX_SPAN);
        for k in 0..4 {
            assert_eq!((super::FULL_REACH.0 >> (8 * k)) & 0xff, 0);
            assert_eq!((super::FULL_REACH.1 >> (8 * k)) & 0xff, super::MAX_SPAN as u32);
        }
    }

    #[test]
    fn params_match_the_shader_table() {
        let info = crate::shaders::find("resample_image").expect("in the table");
        assert_eq!(std::mem::size_of::<super::Params>() as u32, info.params_size);
    }

    #[test]
    fn windows_hold_every_row_the_kernels_read() {
        // The shader's reads, replayed on the host for 64-row bands: block
        // kernels read their span padded with its last row (row 0 for a
        // block without taps), one-output kernels their taps padded with
        // the last one. Zero edges with a crop past the image give rows
        // without taps next to rows with them.
        use crate::filter::Filter;
        use crate::plan::{Plan, ResizeSpec};
        use crate::weights::EdgeMode;
        for edge in EdgeMode::ALL {
            for (filter, crop, dst) in [
                (Filter::MITCHELL, Some([0.0, -40.0, 30.0, 500.0]), 300),
                (Filter::LANCZOS3, Some([0.0, 17.5, 30.0, 150.0]), 700),
                (Filter::Box, None, 37),
                (Filter::Gaussian { sigma: 0.7 }, None, 500),
            ] {
                let mut spec = ResizeSpec::new(filter, (30, 400), (20, dst));
                spec.edge = edge;
                spec.crop = crop;
                let t = &Plan::new(&spec).unwrap().v;
                let n = 400i64;
                for block in [false, true] {
                    for r0 in (0..dst).step_by(64) {
                        let rows = 64.min(dst - r0);
                        let (lo, hi) = super::input_rows(t, edge, true, block, 400, r0, rows);
                        let check = |j: i64| {
                            let m = edge.map(j, n) as usize;
                            assert!(lo <= m && m < hi, "{edge:?} {filter} block {block}: row {m} outside {lo}..{hi}");
                        };
                        if block {
                            for b in r0 / 4..(r0 + rows).div_ceil(4) {
                                let (base, span) = super::block_range(t, b);
                                let last = base + span.max(1) as i64 - 1;
                                (0..super::block_span(t) as i64).for_each(|i| check((base + i).min(last)));
                            }
                        } else {
                            for r in &t.rows[r0..r0 + rows] {
                                let last = r.first + i64::from(r.count) - 1;
                                let padded = u64::from(r.count).next_multiple_of(4) as i64;
                                (0..padded).for_each(|i| check((r.first + i).min(last)));
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn block_reach_holds_every_nonzero_weight_and_no_more() {
        // The shader multiply-adds output k of a block only at pixels
        // inside its reach: every nonzero weight of the block table must be
        // inside, and each reach's ends must be some block's nonzero weight.
        use crate::filter::Filter;
        use crate::plan::{Plan, ResizeSpec};
        use crate::weights::EdgeMode;
        let unpack = |(lo, hi): (u32, u32)| -> [(usize, usize); 4] {
            std::array::from_fn(|k| ((lo >> (8 * k) & 0xff) as usize, (hi >> (8 * k) & 0xff) as usize))
        };
        for edge in EdgeMode::ALL {
            for (filter, crop, src, dst) in [
                (Filter::MITCHELL, None, 64, 32),
                (Filter::MITCHELL, None, 64, 128),
                (Filter::LANCZOS3, None, 90, 37),
                (Filter::LANCZOS3, None, 40, 80),
                (Filter::MITCHELL, Some([0.0, -9.0, 30.0, 50.0]), 40, 23),
                (Filter::Box, None, 45, 16),
                (Filter::Gaussian { sigma: 0.7 }, None, 30, 71),
            ] {
                let mut spec = ResizeSpec::new(filter, (30, src), (20, dst));
                spec.edge = edge;
                spec.crop = crop;
                let t = &Plan::new(&spec).unwrap().v;
                let reach = unpack(super::block_reach(t, 0..t.rows.len().div_ceil(4)));
                let (width, data) = super::block_table(t);
                let mut ends = [(false, false); 4];
                for b in 0..t.rows.len().div_ceil(4) {
                    for i in 0..width - 1 {
                        for (k, &(lo, hi)) in reach.iter().enumerate() {
                            if f32::from_bits(data[b * width + 1 + i][k]) != 0.0 {
                                assert!(
                                    lo <= i && i < hi,
                                    "{edge:?} {filter} {src}->{dst}: block {b} output {k} pixel {i} outside {lo}..{hi}"
                                );
                                ends[k].0 |= i == lo;
                                ends[k].1 |= i + 1 == hi;
                            }
                        }
                    }
                }
                for (k, &(lo, hi)) in reach.iter().enumerate() {
                    assert!(
                        lo == hi || ends[k] == (true, true),
                        "{edge:?} {filter} {src}->{dst}: reach {k} {lo}..{hi} is not tight"
                    );
                }
            }
        }
        // A 2x mitchell downscale: output k weighs 8 pixels from 2k; a 2x
        // upscale: 4 pixels from 0, 1, 1, 2. Renormalised edges trim the
        // first block's taps, which start at pixel 0 for outputs 0 and 1:
        // that block widens the reach of every block.
        let reach_of = |src, dst, edge| {
            let mut spec = ResizeSpec::new(Filter::MITCHELL, (8, src), (8, dst));
            spec.edge = edge;
            unpack({
                let t = &Plan::new(&spec).unwrap().v;
                super::block_reach(t, 0..t.rows.len().div_ceil(4))
            })
        };
        assert_eq!(reach_of(64, 32, EdgeMode::Clamp), [(0, 8), (2, 10), (4, 12), (6, 14)]);
        assert_eq!(reach_of(64, 128, EdgeMode::Clamp), [(0, 4), (1, 5), (1, 5), (2, 6)]);
        assert_eq!(reach_of(64, 32, EdgeMode::Renormalise), [(0, 8), (0, 10), (1, 12), (3, 14)]);
    }

    #[test]
    fn padded_rows_are_copy_aligned() {
        for w in [1, 15, 16, 17, 1000, 4096] {
            let s = super::padded_stride(w, 16);
            assert!(s >= w && (s * 16) % 256 == 0);
        }
    }
}
