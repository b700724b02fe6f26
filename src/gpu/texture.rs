//! The host API for engines: textures in, textures out, on the engine's
//! own device (`shaders/resample_texture.wgsl`).
//!
//! [`TextureResampler::encode`] records the work into the caller's encoder.
//! It never submits, never waits and never creates a device. The weight
//! tables it uploads are built with `create_buffer_init` (no queue
//! involved) and cached per geometry (the last 16 geometries);
//! each call still creates its intermediate band buffer, one small uniform
//! per band and two bind groups per band. All of a call's work goes into the
//! caller's one encoder: on a slow adapter, split very large jobs (crops)
//! across submissions.
//!
//! Output is linear light (an `-srgb` source reads as linear). An
//! `Rgba8Unorm` destination therefore stores linear values in 8 bits, which
//! bands in dark tones: prefer `Rgba16Float` for display, or encode sRGB in
//! a later pass.

use std::collections::HashMap;
use std::sync::Arc;

use wgpu::util::DeviceExt;

use super::cache::{Pipelines, Tables};
use super::context::{buffer_entry, buffer_size, compute_pipeline, storage_entry};
use super::limits::TileLimits;
use super::GpuError;
use crate::filter::Filter;
use crate::plan::{Plan, ResizeSpec};
use crate::weights::{EdgeMode, WeightTable};

use crate::shaders::resample_texture::{Overrides, Params, SOURCE};

/// What to do, beyond the two textures' sizes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextureParams {
    /// The kernel.
    pub filter: Filter,
    /// What pixels outside the source read.
    pub edge: EdgeMode,
    /// Multiply colour by alpha before filtering and divide after (for
    /// straight-alpha textures; leave false for premultiplied or opaque).
    pub premultiply: bool,
    /// Encode colour to sRGB after filtering: linear-light work whose
    /// `Rgba8Unorm` destination holds sRGB codes (a storage texture cannot
    /// be `Rgba8UnormSrgb`).
    pub encode: bool,
    /// Source window `(x, y, w, h)` in source pixels; `None` is all of it.
    pub crop: Option<[f64; 4]>,
    /// Sub-pixel shift of every output centre, in source pixels.
    pub shift: (f64, f64),
    /// The mip level the source view shows (its size is the texture's
    /// shifted right by this); wgpu views do not report their own size.
    pub src_mip_level: u32,
    /// The mip level the destination view shows.
    pub dst_mip_level: u32,
    /// The destination view's format, when it differs from the texture's
    /// (an `Rgba8UnormSrgb` texture viewed as `Rgba8Unorm`).
    pub dst_view_format: Option<wgpu::TextureFormat>,
}

impl TextureParams {
    /// A plain resize with `filter` and default edges.
    pub fn new(filter: Filter) -> TextureParams {
        TextureParams {
            filter,
            edge: EdgeMode::default(),
            premultiply: false,
            encode: false,
            crop: None,
            shift: (0.0, 0.0),
            src_mip_level: 0,
            dst_mip_level: 0,
            dst_view_format: None,
        }
    }
}

/// Uploads `bytes` (tightly packed rows) as a 2-D texture of `format` that
/// a [`TextureResampler`] can read (`TEXTURE_BINDING`).
pub fn upload_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    bytes: &[u8],
) -> wgpu::Texture {
    device.create_texture_with_data(
        queue,
        &wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        wgpu::util::TextureDataOrder::LayerMajor,
        bytes,
    )
}

/// [`upload_texture`] of RGBA f32 pixels as `Rgba32Float`.
pub fn upload_rgba32f(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    label: &str,
    size: (u32, u32),
    pixels: &[[f32; 4]],
) -> wgpu::Texture {
    upload_texture(device, queue, label, size, wgpu::TextureFormat::Rgba32Float, bytemuck::cast_slice(pixels))
}

/// Weight tables of one geometry, on the device.
struct GeometryTables {
    plan: Plan,
    taps_h: wgpu::Buffer,
    weights_h: wgpu::Buffer,
    taps_v: wgpu::Buffer,
    weights_v: wgpu::Buffer,
}

#[derive(Debug, Clone, PartialEq, Eq, Hash)]
struct TableKey(String);

/// Texture-to-texture resampling on a caller's device.
pub struct TextureResampler {
    device: wgpu::Device,
    module: wgpu::ShaderModule,
    h_layout: wgpu::BindGroupLayout,
    v_layouts: HashMap<wgpu::TextureFormat, wgpu::BindGroupLayout>,
    pipelines: Pipelines<(&'static str, EdgeMode, bool, bool)>,
    tables: Tables<TableKey, Arc<GeometryTables>>,
    /// Band shaping limits (the intermediate band must fit one binding).
    limits: TileLimits,
}

impl std::fmt::Debug for TextureResampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TextureResampler").field("limits", &self.limits).finish()
    }
}

/// Destination formats and the entry point that writes each.
pub const DST_FORMATS: [(wgpu::TextureFormat, &str); 3] = [
    (wgpu::TextureFormat::Rgba8Unorm, "vertical_rgba8unorm"),
    (wgpu::TextureFormat::Rgba16Float, "vertical_rgba16float"),
    (wgpu::TextureFormat::Rgba32Float, "vertical_rgba32float"),
];

fn buf(binding: u32, read_only: bool) -> wgpu::BindGroupLayoutEntry {
    storage_entry(binding, read_only)
}

fn uniform(binding: u32) -> wgpu::BindGroupLayoutEntry {
    buffer_entry(binding, wgpu::BufferBindingType::Uniform, wgpu::BufferSize::new(std::mem::size_of::<Params>() as u64))
}

impl TextureResampler {
    /// The band shaping limits, to lower them so that tests force bands
    /// (feature `internals`).
    #[cfg(feature = "internals")]
    pub fn limits_mut(&mut self) -> &mut TileLimits {
        &mut self.limits
    }

    /// Compiles the shader on the caller's device.
    pub fn new(device: &wgpu::Device) -> TextureResampler {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("resample_texture.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SOURCE.into()),
        });
        let h_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("resample_texture horizontal"),
            entries: &[
                uniform(0),
                buf(1, true),
                buf(2, true),
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                buf(6, false),
            ],
        });
        let v_layouts = DST_FORMATS
            .iter()
            .enumerate()
            .map(|(i, &(format, _))| {
                let l = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                    label: Some("resample_texture vertical"),
                    entries: &[
                        uniform(0),
                        buf(3, true),
                        buf(4, true),
                        buf(6, false),
                        wgpu::BindGroupLayoutEntry {
                            binding: 7 + i as u32,
                            visibility: wgpu::ShaderStages::COMPUTE,
                            ty: wgpu::BindingType::StorageTexture {
                                access: wgpu::StorageTextureAccess::WriteOnly,
                                format,
                                view_dimension: wgpu::TextureViewDimension::D2,
                            },
                            count: None,
                        },
                    ],
                });
                (format, l)
            })
            .collect();
        let l = device.limits();
        TextureResampler {
            device: device.clone(),
            module,
            h_layout,
            v_layouts,
            pipelines: Pipelines::new(),
            tables: Tables::new(),
            limits: TileLimits {
                max_binding_bytes: l.max_storage_buffer_binding_size.min(l.max_buffer_size),
                max_groups: l.max_compute_workgroups_per_dimension,
                max_work: u64::MAX,
            },
        }
    }

    fn pipeline(
        &self,
        entry: &'static str,
        layout: &wgpu::BindGroupLayout,
        edge: EdgeMode,
        (premul, encode): (bool, bool),
    ) -> wgpu::ComputePipeline {
        self.pipelines.get((entry, edge, premul, encode), || {
            let pl = self.device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            });
            // Every table of one edge mode sums to 1 but the zero mode's.
            let reference = edge != EdgeMode::Zero;
            let constants = Overrides { edge: edge.shader_code(), premultiply: premul, encode, reference }.constants();
            compute_pipeline(&self.device, &pl, &self.module, entry, &constants)
        })
    }

    fn tables(&self, spec: &ResizeSpec) -> Result<Arc<GeometryTables>, GpuError> {
        self.tables.get(Some(TableKey(format!("{spec:?}"))), || self.upload_tables(spec))
    }

    fn upload_tables(&self, spec: &ResizeSpec) -> Result<Arc<GeometryTables>, GpuError> {
        let plan = Plan::new(spec).map_err(|e| GpuError::TooLarge(e.to_string()))?;
        super::resample::check_loop_budget(&plan)?;
        let up = |label: &str, t: &WeightTable| -> (wgpu::Buffer, wgpu::Buffer) {
            let taps: Vec<[u32; 4]> = t.rows.iter().map(|r| [(r.first as i32) as u32, r.count, r.offset, 0]).collect();
            let mut w: Vec<f32> = t.weights.iter().map(|&v| v as f32).collect();
            w.resize(w.len().max(4), 0.0);
            let mk = |contents: &[u8]| {
                self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: wgpu::BufferUsages::STORAGE,
                })
            };
            (mk(bytemuck::cast_slice(&taps)), mk(bytemuck::cast_slice(&w)))
        };
        for t in [&plan.h, &plan.v] {
            let bytes = (t.rows.len() * 16).max(t.weights.len() * 4) as u64;
            if bytes > self.limits.max_binding_bytes {
                return Err(GpuError::TooLarge(format!("a weight table needs {bytes} bytes, more than one binding")));
            }
        }
        let (taps_h, weights_h) = up("taps_h", &plan.h);
        let (taps_v, weights_v) = up("taps_v", &plan.v);
        Ok(Arc::new(GeometryTables { plan, taps_h, weights_h, taps_v, weights_v }))
    }

    /// Records `src` resampled into all of `dst`. `dst` must be
    /// `Rgba8Unorm`, `Rgba16Float` or `Rgba32Float` with `STORAGE_BINDING`
    /// usage; `src` any float-sampled 2-D texture with `TEXTURE_BINDING`
    /// (an `-srgb` source is read as linear light). Each view must show one
    /// whole mip level: say which in `params` (level 0 by default). Work is
    /// split into row bands so that the intermediate fits one storage
    /// binding.
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        src: &wgpu::TextureView,
        dst: &wgpu::TextureView,
        params: &TextureParams,
    ) -> Result<(), GpuError> {
        let (st, dt) = (src.texture(), dst.texture());
        let level = |t: &wgpu::Texture, l: u32| -> Result<wgpu::Extent3d, GpuError> {
            if l >= t.mip_level_count() {
                return Err(GpuError::Unsupported(format!(
                    "mip level {l} of a texture with {} levels",
                    t.mip_level_count()
                )));
            }
            Ok(t.size().mip_level_size(l, t.dimension()))
        };
        let (ss, ds) = (level(st, params.src_mip_level)?, level(dt, params.dst_mip_level)?);
        let dst_format = params.dst_view_format.unwrap_or(dt.format());
        let Some(&(_, entry)) = DST_FORMATS.iter().find(|(f, _)| *f == dst_format) else {
            return Err(GpuError::Unsupported(format!(
                "destination format {dst_format:?} is not writable here (use Rgba8Unorm, Rgba16Float or Rgba32Float)"
            )));
        };
        let spec = ResizeSpec {
            filter: params.filter.into(),
            src: (ss.width as usize, ss.height as usize),
            dst: (ds.width as usize, ds.height as usize),
            crop: params.crop,
            shift: params.shift,
            edge: params.edge,
            force_both_passes: true,
            nonfinite: crate::plan::NonFinite::Propagate,
            // The texture path premultiplies by `params.premultiply` itself.
            alpha: crate::pixel::Alpha::Premultiply,
            sigmoid: None,
            antiring: 0.0,
        };
        let tables = self.tables(&spec)?;
        let (dw, dh) = spec.dst;
        let edge = spec.edge;
        let v_layout = &self.v_layouts[&dst_format];
        let h_pipe = self.pipeline("horizontal", &self.h_layout, edge, (params.premultiply, false));
        let v_pipe = self.pipeline(entry, v_layout, edge, (params.premultiply, params.encode));
        // Row bands: each band's intermediate must fit one binding and one
        // dispatch's rows.
        let max_rows_mid =
            ((self.limits.max_binding_bytes / (16 * dw as u64)) as usize).min(self.limits.max_groups as usize);
        let mut bands = Vec::new();
        let mut r0 = 0;
        while r0 < dh {
            let mut r1 = (r0 + 1).min(dh);
            let fits = |r1: usize| {
                let (lo, hi) = tables.plan.v.span(r0..r1);
                ((hi - lo).max(1) as usize) <= max_rows_mid && r1 - r0 <= self.limits.max_groups as usize
            };
            if !fits(r1) {
                return Err(GpuError::TooLarge("one output row needs more source rows than one binding holds".into()));
            }
            // Grow the band by doubling, then settle on the largest that fits.
            let mut step = 1;
            while r1 < dh && fits((r1 + step).min(dh)) {
                r1 = (r1 + step).min(dh);
                step *= 2;
            }
            while step > 1 {
                step /= 2;
                if r1 < dh && fits((r1 + step).min(dh)) {
                    r1 = (r1 + step).min(dh);
                }
            }
            bands.push((r0, r1));
            r0 = r1;
        }
        let max_mid = bands
            .iter()
            .map(|&(a, b)| {
                let (lo, hi) = tables.plan.v.span(a..b);
                (hi - lo).max(1) as usize
            })
            .max()
            .unwrap_or(1);
        let mid = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("resample_texture mid"),
            size: buffer_size((max_mid * dw * 16) as u64),
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let dst_binding = 7 + DST_FORMATS.iter().position(|(f, _)| *f == dst_format).unwrap_or(0) as u32;
        for &(r0, r1) in &bands {
            let (lo, hi) = tables.plan.v.span(r0..r1);
            let mid_rows = (hi - lo).max(1) as u32;
            let p = Params {
                src_width: ss.width,
                src_height: ss.height,
                dst_width: dw as u32,
                dst_height: dh as u32,
                row0: r0 as u32,
                rows: (r1 - r0) as u32,
                v0: lo as i32,
                mid_rows,
            };
            let ub = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("resample_texture params"),
                contents: bytemuck::bytes_of(&p),
                usage: wgpu::BufferUsages::UNIFORM,
            });
            let hb = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("resample_texture horizontal"),
                layout: &self.h_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: tables.taps_h.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: tables.weights_h.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 5, resource: wgpu::BindingResource::TextureView(src) },
                    wgpu::BindGroupEntry { binding: 6, resource: mid.as_entire_binding() },
                ],
            });
            let vb = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("resample_texture vertical"),
                layout: v_layout,
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: ub.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 3, resource: tables.taps_v.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 4, resource: tables.weights_v.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 6, resource: mid.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: dst_binding, resource: wgpu::BindingResource::TextureView(dst) },
                ],
            });
            for (pipe, bind, rows) in [(&h_pipe, &hb, mid_rows), (&v_pipe, &vb, (r1 - r0) as u32)] {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("resample_texture"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(pipe);
                pass.set_bind_group(0, bind, &[]);
                pass.dispatch_workgroups((dw as u32).div_ceil(64), rows, 1);
            }
        }
        Ok(())
    }
}
