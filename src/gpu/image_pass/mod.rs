//! Host side of `shaders/resample_image.wgsl`: the fast path of
//! [`GpuResampler::run`](super::GpuResampler::run) (working values) and of
//! [`GpuResampler::run_stored`](super::GpuResampler::run_stored) (a stored
//! image's bytes, converted on the device both ways).
//!
//! Each pass writes a storage buffer, in row bands that each fit one
//! binding. The first reads the source as a read-only storage texture
//! (working f32, or the stored bytes in an `Rgba32Uint` one); a
//! second pass reads the first one's buffer in place, in windows of the
//! rows its bands reach (a texture copy where a window cannot fit one
//! binding). Where a job allows it (no NaN or infinity to honour,
//! horizontal first, blocks and outputs in flight within the shader's
//! limits), both passes run as one fused dispatch per band instead, with
//! no intermediate image ([`crate::fused`]). On devices whose storage
//! buffers map (CPU adapters), the output is mapped where it was written;
//! under Vulkan there the host writes the source into a mapped texture
//! (`Tuning::host_write`), and otherwise f32 uploads are read in
//! place, except by the fused kernel with its row barriers, which reads
//! them faster from a texture copy. Why
//! images for sources and buffers for results: see the shader's header
//! (on lavapipe, a divergent buffer load or store runs lane
//! by lane; an image load is a vector gather).
//!
//! It takes what fits the device's texture limits and the
//! [loop budget](super::LOOP_BUDGET); [`ImagePasses::fits`] says which
//! jobs, and everything else stays on the buffer path.
//!
//! The pieces: `tables` packs the weight tables (no wgpu), `kernel`
//! names the kernel a pass runs and its constants, `job` prepares a job's
//! dispatches, and `host` uploads, reads back and keeps resources.

mod host;
mod job;
mod kernel;
mod tables;

use host::Pool;
use job::window;
pub use job::ImageJob;
use kernel::{BlockShape, Key};
use tables::{block_reach, block_table, output_table, FULL_REACH, REPEAT};

use std::sync::Mutex;

use wgpu::util::DeviceExt;

use super::cache::{Pending, SpawnedPipelines, Tables};
use super::context::{buffer_entry, compute_pipeline, storage_entry, texture_descriptor};
use super::host_image::HostImage;
use super::{GpuContext, Tuning};
use crate::fused::SEGMENT_ROWS;
use crate::pixel::{Alpha, Depth, Layout, Light};
use crate::weights::WeightTable;

use crate::shaders::resample_image::{Params, SOURCE};

/// Workgroup width of both entry points.
const WG: u32 = 64;

/// Output rows per band are a multiple of this, so that every band's
/// window starts on a 256-byte boundary (binding offsets must be aligned).
const BAND_ALIGN: usize = 64;

// Fused bands hold whole segments.
const _: () = assert!(BAND_ALIGN % SEGMENT_ROWS == 0);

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

/// What the 8-bit ends of an RGBA8 to RGBA8 job do
/// ([`GpuResampler::run_rgba8`](super::GpuResampler::run_rgba8)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rgba8Conv {
    /// Colour is sRGB-encoded: decode on load, encode on store.
    pub decode: bool,
    /// Multiply colour by alpha on load, divide on store.
    pub premultiply: bool,
}

/// What the stored ends of a job convert, as the host's
/// [`to_working`](crate::image_io::to_working) and
/// [`from_working`](crate::image_io::from_working) do (the shader's
/// overrides of the same names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Conv {
    /// The source is grey: its value rides in the red lane alone.
    pub grey: bool,
    /// Stored integer colour is sRGB: decode it on load.
    pub decode: bool,
    /// Multiply colour by alpha on load.
    pub premultiply: bool,
    /// Encode colour to sRGB before an integer store.
    pub encode: bool,
    /// Decode colour to linear before an f32 store.
    pub linearise: bool,
    /// Divide colour by alpha before a stored store.
    pub unpremultiply: bool,
}

impl Conv {
    /// An RGBA8 job's conversions: `decode` both ways, `premultiply` both
    /// ways.
    pub fn rgba8(c: Rgba8Conv) -> Conv {
        Conv {
            grey: false,
            decode: c.decode,
            premultiply: c.premultiply,
            encode: c.decode,
            linearise: false,
            unpremultiply: c.premultiply,
        }
    }

    /// The flags a pass uses: those of loading stored values (`load`) and of
    /// storing them (`store`), the rest cleared so that passes which differ
    /// only in flags they ignore share a pipeline.
    pub(super) fn part(self, load: bool, store: bool) -> Conv {
        Conv {
            grey: store && self.grey,
            decode: load && self.decode,
            premultiply: load && self.premultiply,
            encode: store && self.encode,
            linearise: store && self.linearise,
            unpremultiply: store && self.unpremultiply,
        }
    }

    /// The conversions of a resize from stored `src` to stored `dst`
    /// filtered in `light`, as [`crate::resize::resize_stored`] does them
    /// on the host: linear-light integer colour is decoded and encoded
    /// again; float outputs are linear; alpha (as [`Alpha::Premultiply`]
    /// takes it) is premultiplied, and divided out wherever the result may
    /// not be opaque (zero edges make an opaque source partly transparent).
    /// With [`Alpha::Separate`] nothing is premultiplied.
    pub fn between(src: Layout, dst: Layout, light: Light, zero_edges: bool, alpha: Alpha) -> Conv {
        let linear = crate::pixel::working_is_linear(src.depth, light);
        let int = |l: Layout| l.depth != Depth::F32;
        let coverage = alpha == Alpha::Premultiply;
        let has_alpha = src.channels.has_alpha() && coverage;
        Conv {
            grey: src.channels.is_grey(),
            decode: int(src) && linear,
            premultiply: has_alpha,
            encode: int(dst) && linear,
            linearise: !int(dst) && !linear,
            unpremultiply: has_alpha || (zero_edges && coverage),
        }
    }
}

/// The pixels a job starts from, row-major, tightly packed.
#[derive(Debug, Clone, Copy)]
pub enum Source<'a> {
    /// Working values: linear, premultiplied RGBA f32.
    F32(&'a [[f32; 4]]),
    /// A stored image's samples as they are (straight alpha), converted on
    /// the device.
    Stored(&'a [u8], Layout),
}

/// Where a job's result goes: a vector the caller may reuse from job to
/// job (it is resized to the output; one of the right length is
/// overwritten without a fresh allocation and its page faults).
#[derive(Debug)]
pub enum Dest<'a> {
    /// Working values.
    F32(&'a mut Vec<[f32; 4]>),
    /// Stored samples in this layout, tightly packed.
    Stored(&'a mut Vec<u8>, Layout),
}

/// Where the host's clock saw a job's time go, in ms, for the stage times
/// `nyquist batch` reports.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// Copying the source's bytes up (into a mapped texture or a staging
    /// buffer).
    pub upload: f64,
    /// Building the job: its pipelines (the first time a batch needs
    /// them), tables and bind groups.
    pub setup: f64,
    /// From the first submission until the output maps: the device's work.
    pub gpu: f64,
    /// Copying the output out of the mapped buffer.
    pub readback: f64,
}

/// Pipelines, cached tables and placeholder resources of the image path on
/// one device.
pub struct ImagePasses {
    ctx: GpuContext,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: SpawnedPipelines<Key>,
    tables: Tables<(u64, TableKind), wgpu::Texture>,
    lut: wgpu::Texture,
    dummy_f32: wgpu::Texture,
    dummy_raw: wgpu::Texture,
    dummy_buf: wgpu::Buffer,
    /// A read-only placeholder for `src_buf` (a dispatch may not bind one
    /// buffer both read-write and read-only).
    dummy_src: wgpu::Buffer,
    /// The device maps storage buffers (`MAPPABLE_PRIMARY_BUFFERS`, which
    /// [`GpuContext::new`] asks for on CPU adapters): the output buffer is
    /// then read in place, without a copy into a readback buffer.
    mappable: bool,
    /// Which routes jobs take.
    tuning: Tuning,
    /// The device binds the fused kernel's fifth storage texture (the
    /// schedule): WebGPU's default limit is four per stage, so a device
    /// made with default limits runs two passes, and the layout leaves
    /// binding 8 out (only `pass_hv` uses it).
    fusable: bool,
    /// The steps of the last [`run`](Self::run), upload copy included.
    last_steps: Mutex<Vec<&'static str>>,
    times: Mutex<StageTimes>,
    /// The last job's buffers and textures, kept for a next job of the same
    /// shape: fresh allocations of hundreds of MiB cost more in page faults
    /// than the passes themselves on a CPU adapter.
    pool: Mutex<Pool>,
}

impl std::fmt::Debug for ImagePasses {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ImagePasses").finish_non_exhaustive()
    }
}

/// The layouts a weight table is uploaded in (see the shader header).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TableKind {
    /// One row per output.
    Output,
    /// One row per block of four outputs.
    Block,
    /// The fused pass's schedule of a vertical table.
    Schedule,
    /// The same, with [telescoped](crate::fused::Schedule::telescoped)
    /// weights (under `REFERENCE`).
    TelescopedSchedule,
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
    /// Compiles the shader and makes the placeholders on `ctx`'s device;
    /// jobs take the routes `tuning` chooses.
    pub fn new(ctx: &GpuContext, tuning: Tuning) -> ImagePasses {
        let device = &ctx.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("resample_image.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SOURCE.into()),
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
            image_entry(3, F::Rgba32Uint),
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
        // Row 0: the 8-bit codes; rows 1 ..= 256: the 16-bit ones.
        let lut = texture(device, "srgb lut", (256, 257), F::R32Float);
        let values: Vec<f32> = crate::color::decode_lut(256)
            .iter()
            .chain(crate::color::decode_lut(65536).iter())
            .map(|&v| v as f32)
            .collect();
        write_texture(&ctx.queue, &lut, bytemuck::cast_slice(&values), 4);
        let dummy_f32 = texture(device, "placeholder f32", (1, 1), F::Rgba32Float);
        let dummy_raw = texture(device, "placeholder raw", (1, 1), F::Rgba32Uint);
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
            pipelines: SpawnedPipelines::new(),
            tables: Tables::new(),
            lut,
            dummy_f32,
            dummy_raw,
            dummy_buf,
            dummy_src,
            mappable: device.features().contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS),
            tuning,
            fusable,
            last_steps: Mutex::new(Vec::new()),
            times: Mutex::new(StageTimes::default()),
            pool: Mutex::new(Pool::default()),
        }
    }

    /// The steps of the last job [`run`](Self::run) ran, as
    /// [`ImageJob::step_names`] names them, with a leading `"copy"` where the
    /// upload went through a staging buffer into a texture: where the host
    /// does not write the source texture itself
    /// (`Tuning::host_write`), stored sources, devices
    /// whose storage buffers do not map, and f32 jobs the fused kernel runs
    /// with its row barriers.
    pub fn last_steps(&self) -> Vec<&'static str> {
        self.last_steps.lock().map_or_else(|p| p.into_inner().clone(), |g| g.clone())
    }

    /// The stage times of the jobs [`run`](Self::run) ran since the last
    /// call (a job cut into bands runs several), summed; resets them.
    pub fn take_times(&self) -> StageTimes {
        std::mem::take(&mut *self.times.lock().unwrap_or_else(|p| p.into_inner()))
    }

    /// The block kernels' shape for table `t`, whose [`block_span`] is
    /// `span`, with or without reaches.
    fn block_shape(&self, t: &WeightTable, span: usize) -> BlockShape {
        let reach = if self.tuning.reach { block_reach(t, 0..t.rows.len().div_ceil(4)) } else { FULL_REACH };
        BlockShape { span: span as u32, repeat: REPEAT, reach }
    }

    /// How many table textures are cached.
    pub fn cached_tables(&self) -> usize {
        self.tables.len()
    }

    /// A source texture for [`prepare`](Self::prepare), `size` pixels of
    /// tightly packed `bytes`: `Rgba32Float` working values, or (for
    /// `Rgba8Unorm`) stored RGBA8 rows in an `Rgba32Uint` texture of
    /// [`raw_size`] texels.
    pub(crate) fn source_texture(
        &self,
        size: (usize, usize),
        format: wgpu::TextureFormat,
        bytes: &[u8],
    ) -> wgpu::Texture {
        if format == wgpu::TextureFormat::Rgba8Unorm {
            let t =
                texture(&self.ctx.device, "resample_image raw src", raw_size(size, 4), wgpu::TextureFormat::Rgba32Uint);
            let rows = raw_rows(bytes, size.0 * 4, t.width() as usize * 16);
            write_texture(&self.ctx.queue, &t, &rows, 16);
            return t;
        }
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

    /// The pipeline of `key`, building on its own thread if new: the job
    /// waits for all of its pipelines at once ([`ImageJob::resolved`]).
    fn pipeline(&self, key: Key) -> Pending {
        let (device, layout, module) = (self.ctx.device.clone(), self.pipeline_layout.clone(), self.module.clone());
        self.pipelines.spawn(key, move || {
            compute_pipeline(&device, &layout, &module, key.entry_point(), &key.overrides().constants())
        })
    }

    /// A table as an `Rgba32Uint` texture (layouts in the shader header):
    /// one row per output, one row per block of four, or the fused pass's
    /// schedule (`kind`). Cached by table identity.
    fn table(&self, t: &WeightTable, kind: TableKind) -> wgpu::Texture {
        self.table_with(t, kind, || match kind {
            TableKind::Output => output_table(t),
            TableKind::Block => block_table(t),
            TableKind::Schedule | TableKind::TelescopedSchedule => {
                unreachable!("schedules are built by prepare_fused")
            }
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
        let built = self.tables.get((t.id() != 0).then_some((t.id(), kind)), || {
            let (width, data) = build();
            let height = data.len() / width;
            let tex =
                texture(&self.ctx.device, "resample_image table", (width, height), wgpu::TextureFormat::Rgba32Uint);
            write_texture(&self.ctx.queue, &tex, bytemuck::cast_slice(&data), 16);
            Ok::<_, std::convert::Infallible>(tex)
        });
        built.unwrap_or_else(|e| match e {})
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

    /// The source texture views of a dispatch, `(f32, raw)`: `input` where
    /// it reads one (in the binding of its format), placeholders elsewhere.
    fn source_views(&self, input: Option<&wgpu::Texture>) -> (wgpu::TextureView, wgpu::TextureView) {
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        match input {
            Some(t) if t.format() == wgpu::TextureFormat::Rgba32Uint => (view(&self.dummy_f32), view(t)),
            Some(t) => (view(t), view(&self.dummy_raw)),
            None => (view(&self.dummy_f32), view(&self.dummy_raw)),
        }
    }

    /// One dispatch's bind group and the uniform it holds: `tables` are the
    /// table and the schedule (bindings 1 and 8), `out` the output window
    /// (stored values with `out_raw`), and `src`, where the source is a buffer, that
    /// buffer, its row stride in pixels and the rows `[lo, hi)` to bind:
    /// the window also sets the uniform's `src_stride` and `src_row0`.
    fn bind_group(
        &self,
        mut params: Params,
        tables: [&wgpu::TextureView; 2],
        (src_f32, src_raw): &(wgpu::TextureView, wgpu::TextureView),
        out: wgpu::BufferBinding<'_>,
        out_raw: bool,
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
        let (f32_out, raw_out) = if out_raw {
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
            wgpu::BindGroupEntry { binding: 3, resource: tex(src_raw) },
            wgpu::BindGroupEntry { binding: 4, resource: tex(&lut) },
            wgpu::BindGroupEntry { binding: 5, resource: f32_out },
            wgpu::BindGroupEntry { binding: 6, resource: raw_out },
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
}

/// The `Rgba32Uint` texels a stored image of `size` pixels, `bpp` bytes
/// each, takes: its rows' bytes in whole 16-byte texels.
pub(crate) fn raw_size(size: (usize, usize), bpp: usize) -> (usize, usize) {
    ((size.0 * bpp).div_ceil(16).max(1), size.1)
}

/// Tightly packed rows of `row` bytes, each padded to `pitch` bytes (a
/// copy only where they differ).
fn raw_rows(bytes: &[u8], row: usize, pitch: usize) -> std::borrow::Cow<'_, [u8]> {
    if row == pitch {
        return std::borrow::Cow::Borrowed(bytes);
    }
    let mut out = vec![0u8; bytes.len() / row.max(1) * pitch];
    for (o, r) in out.chunks_exact_mut(pitch).zip(bytes.chunks_exact(row.max(1))) {
        o[..row].copy_from_slice(r);
    }
    std::borrow::Cow::Owned(out)
}
