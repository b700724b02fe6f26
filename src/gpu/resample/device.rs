//! Device-resident work: one [`GpuResampler::prepare`] for every source an
//! engine holds (a buffer, a texture, or a host image it uploads once),
//! returning a job that any encoder can record as often as wanted, and
//! [`GpuResampler::encode_texture`] for texture-to-texture work.

use super::{DeviceJob, GpuResampler, RecordedPass, Variant};
use crate::gpu::image_pass::{Conv, ImageJob, Rgba8Conv};
use crate::gpu::GpuError;
use crate::image::Image;
use crate::plan::{Plan, TapGuard};
use wgpu::util::DeviceExt;

/// What a device-resident job reads, and where it writes.
#[derive(Debug, Clone, Copy)]
pub enum DeviceSource<'a> {
    /// `channels` (1 to 4) interleaved f32 per pixel in a storage buffer,
    /// row-major and premultiplied, written into `dst` in the same layout
    /// (the buffer path: the plan must [fit](GpuResampler::fits_direct)
    /// one binding; NaN and infinity are checked at every tap). A polar
    /// plan takes 4 channels and runs in bands of rows, so its images may
    /// exceed a binding.
    Buffer {
        /// Channels per pixel.
        channels: u32,
        /// The source pixels.
        src: &'a wgpu::Buffer,
        /// The output, `dst_width × dst_height` pixels.
        dst: &'a wgpu::Buffer,
    },
    /// A read-only storage texture (the image path): `Rgba32Float` working
    /// values of the plan's source size, or stored RGBA8 rows in the
    /// `Rgba32Uint` texture [`GpuResampler::source_texture`] makes,
    /// converted as `conv` says, into an output buffer the job owns (stored
    /// RGBA8 with `rgba8_out`). `guard` says what its taps do about NaN and
    /// infinity: [`TapGuard::Unneeded`], the promise that there are none,
    /// lets the fast block and fused kernels run.
    Texture {
        /// The source texture.
        src: &'a wgpu::Texture,
        /// Store RGBA8 rather than working values.
        rgba8_out: bool,
        /// The 8-bit conversions.
        conv: Rgba8Conv,
        /// The non-finite checks.
        guard: TapGuard,
    },
    /// Working values (linear, premultiplied RGBA) on the host, uploaded
    /// once into a texture the job keeps (a buffer, for a polar plan);
    /// scanned, so that the plan's [`NonFinite`](crate::plan::NonFinite)
    /// policy picks the kernels.
    Host(&'a Image<f32>),
}

/// A job bound to device resources. [`encode`](Self::encode) records it
/// into a caller's encoder; the caller submits.
#[derive(Debug)]
pub enum PreparedJob {
    /// From [`DeviceSource::Buffer`]: it writes the caller's `dst`.
    Buffers(DeviceJob),
    /// From a texture or a host image: it writes [`ImageJob::out`].
    Image(ImageJob, Option<wgpu::Texture>),
    /// A polar plan from a texture: the texture's values converted into
    /// working values (an identity image-path job), the polar passes, and,
    /// for stored RGBA8 out, the conversion back (another identity job,
    /// whose `out` is the result).
    Polar {
        /// Texture to working values.
        input: ImageJob,
        /// The polar passes, into [`DeviceJob`]'s own output.
        polar: DeviceJob,
        /// Working values to stored RGBA8, where asked.
        output: Option<ImageJob>,
    },
}

impl PreparedJob {
    /// Records every pass into `encoder`. It neither submits nor waits.
    pub fn encode(&self, encoder: &mut wgpu::CommandEncoder) {
        match self {
            PreparedJob::Buffers(j) => j.encode(encoder),
            PreparedJob::Image(j, _) => j.encode(encoder),
            PreparedJob::Polar { input, polar, output } => {
                input.encode(encoder);
                polar.encode(encoder);
                if let Some(o) = output {
                    o.encode(encoder);
                }
            }
        }
    }

    /// The names of the dispatches and copies it records, in order.
    pub fn step_names(&self) -> Vec<&'static str> {
        match self {
            PreparedJob::Buffers(j) => j.pass_names(),
            PreparedJob::Image(j, _) => j.step_names(),
            PreparedJob::Polar { input, polar, output } => {
                let mut names = input.step_names();
                names.extend(polar.pass_names());
                names.extend(output.iter().flat_map(|o| o.step_names()));
                names
            }
        }
    }

    /// The buffer the job writes where it owns one, rows
    /// [`output_stride`](Self::output_stride) pixels apart (16 bytes per
    /// pixel, or 4 for RGBA8); `None` where it writes the caller's buffer.
    pub fn output(&self) -> Option<&wgpu::Buffer> {
        match self {
            PreparedJob::Buffers(j) => j.out.as_ref(),
            PreparedJob::Image(j, _) => Some(&j.out),
            PreparedJob::Polar { polar, output, .. } => output.as_ref().map(|o| &o.out).or(polar.out.as_ref()),
        }
    }

    /// Pixels from one row of [`output`](Self::output) to the next: the
    /// width, or [`ImageJob::stride`] for stored values; `None` where the
    /// job writes the caller's buffer.
    pub fn output_stride(&self) -> Option<usize> {
        match self {
            PreparedJob::Buffers(j) => j.out.as_ref().map(|_| j.width),
            PreparedJob::Image(j, _) => Some(j.stride),
            PreparedJob::Polar { polar, output, .. } => Some(output.as_ref().map_or(polar.width, |o| o.stride)),
        }
    }
}

/// The tap guard of a job over a host image of the plan's source size
/// ([`scanned_guard`](crate::gpu::scanned_guard)).
fn host_guard(plan: &Plan, img: &Image<f32>) -> Result<TapGuard, GpuError> {
    if (img.width, img.height) != plan.spec.src {
        return Err(GpuError::Unsupported(format!(
            "the image is {}x{}, the plan's source {}x{}",
            img.width, img.height, plan.spec.src.0, plan.spec.src.1
        )));
    }
    crate::gpu::scanned_guard(plan, img)
}

impl GpuResampler {
    /// Binds `plan` to device-resident `source`, for callers that hold
    /// their images on the GPU (engines, the viewer). The job owns its
    /// tables and intermediates and may be encoded as often as wanted.
    pub fn prepare(&self, plan: &Plan, source: DeviceSource<'_>) -> Result<PreparedJob, GpuError> {
        match source {
            DeviceSource::Buffer { channels, src, dst } if plan.is_polar() => {
                if channels != 4 {
                    return Err(GpuError::Unsupported(format!(
                        "device-resident polar jobs take RGBA buffers (4 channels), got {channels}"
                    )));
                }
                // Device data cannot be scanned: check every tap (Error acts as Propagate).
                let guard = plan.spec.nonfinite.guard(true);
                Ok(PreparedJob::Buffers(self.prepare_polar(plan, (src, dst), guard, Vec::new(), None)?))
            }
            DeviceSource::Host(img) if plan.is_polar() => {
                let guard = host_guard(plan, img)?;
                let d = &self.ctx.device;
                let bytes = |px: usize| px as u64 * 16;
                let (need, most) =
                    (bytes(img.pixels.len()).max(bytes(plan.spec.dst.0 * plan.spec.dst.1)), d.limits().max_buffer_size);
                if need > most {
                    return Err(GpuError::TooLarge(format!(
                        "the polar job's images need buffers of {need} bytes, past the device's {most}: run() tiles it"
                    )));
                }
                let src = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("polar job source"),
                    contents: bytemuck::cast_slice(&img.pixels),
                    usage: wgpu::BufferUsages::STORAGE,
                });
                let out = self.polar_output(plan);
                let job = self.prepare_polar(plan, (&src, &out), guard, vec![src.clone()], Some(out.clone()))?;
                Ok(PreparedJob::Buffers(job))
            }
            DeviceSource::Texture { src, rgba8_out, conv, guard } if plan.is_polar() => {
                self.prepare_polar_texture(plan, src, rgba8_out, Conv::rgba8(conv), guard)
            }
            DeviceSource::Buffer { channels, src, dst } => {
                if !(1..=4).contains(&channels) {
                    return Err(GpuError::Unsupported(format!("channels must be 1 to 4, got {channels}")));
                }
                // Device data cannot be scanned: check every tap (Error acts as Propagate).
                let v = Variant { channels, nonfinite: plan.spec.nonfinite.guard(true), reference: false };
                Ok(PreparedJob::Buffers(self.prepare_variant(plan, v, src, dst)?))
            }
            DeviceSource::Texture { src, rgba8_out, conv, guard } => {
                self.check_image_path(plan)?;
                let dst = rgba8_out.then_some(crate::pixel::Layout::RGBA8);
                let job = self.image.prepare(plan, src, dst, Conv::rgba8(conv), guard, &self.limits)?;
                Ok(PreparedJob::Image(job, None))
            }
            DeviceSource::Host(img) => {
                self.check_image_path(plan)?;
                let guard = host_guard(plan, img)?;
                let tex = self.image.source_texture(
                    plan.spec.src,
                    wgpu::TextureFormat::Rgba32Float,
                    bytemuck::cast_slice(&img.pixels),
                );
                let job = self.image.prepare(plan, &tex, None, Conv::default(), guard, &self.limits)?;
                Ok(PreparedJob::Image(job, Some(tex)))
            }
        }
    }

    /// A source texture for [`DeviceSource::Texture`]: for `Rgba32Float`,
    /// `size` pixels of tightly packed working values; for `Rgba8Unorm`,
    /// stored RGBA8 rows, in an `Rgba32Uint` texture of their bytes; with
    /// the usage the image path binds.
    pub fn source_texture(&self, size: (usize, usize), format: wgpu::TextureFormat, bytes: &[u8]) -> wgpu::Texture {
        self.image.source_texture(size, format, bytes)
    }

    /// Records `src` resampled into `dst`, sampled texture in and storage
    /// texture out, into `encoder`: the texture route of
    /// [`TextureResampler::encode`](crate::gpu::TextureResampler::encode), on
    /// this resampler's device (built on first use).
    pub fn encode_texture(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        src: &wgpu::TextureView,
        dst: &wgpu::TextureView,
        params: &crate::gpu::TextureParams,
    ) -> Result<(), GpuError> {
        self.textures
            .get_or_init(|| crate::gpu::TextureResampler::new(&self.ctx.device))
            .encode(encoder, src, dst, params)
    }

    /// The RGBA f32 output a polar job owns, of the plan's output size.
    fn polar_output(&self, plan: &Plan) -> wgpu::Buffer {
        let (dw, dh) = plan.spec.dst;
        self.ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("polar job output"),
            size: crate::gpu::context::buffer_size((dw * dh) as u64 * 16),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        })
    }

    /// A polar job over `src` into `dst` (RGBA f32), keeping `keep` alive
    /// and owning `out` where it is the job's.
    fn prepare_polar(
        &self,
        plan: &Plan,
        buffers: (&wgpu::Buffer, &wgpu::Buffer),
        guard: TapGuard,
        keep: Vec<wgpu::Buffer>,
        out: Option<wgpu::Buffer>,
    ) -> Result<DeviceJob, GpuError> {
        let polar = self.polar.get_or_init(|| crate::gpu::polar::GpuPolar::new(&self.ctx));
        let mut buffers_kept = keep;
        let passes = polar
            .prepare(plan, buffers, guard, &self.limits)?
            .into_iter()
            .map(|p| {
                buffers_kept.extend(p.buffers);
                RecordedPass { pipeline: p.pipeline, bind: p.bind, groups: p.groups, label: "polar" }
            })
            .collect();
        Ok(DeviceJob { passes, _buffers: buffers_kept, out, width: plan.spec.dst.0 })
    }

    /// A polar plan over a texture ([`PreparedJob::Polar`]): the texture
    /// into working values by an identity job of the image path (a one-tap
    /// box: exact), the polar bands, and back to stored RGBA8 the same way.
    fn prepare_polar_texture(
        &self,
        plan: &Plan,
        src: &wgpu::Texture,
        rgba8_out: bool,
        conv: Conv,
        guard: TapGuard,
    ) -> Result<PreparedJob, GpuError> {
        let identity = |size: (usize, usize)| {
            let spec = crate::plan::ResizeSpec {
                force_both_passes: true,
                nonfinite: plan.spec.nonfinite,
                ..crate::plan::ResizeSpec::new(crate::filter::Filter::Box, size, size)
            };
            let p = Plan::new(&spec).map_err(|e| GpuError::Unsupported(e.to_string()))?;
            self.check_image_path(&p)?;
            Ok::<Plan, GpuError>(p)
        };
        let (sw, sh) = plan.spec.src;
        let (dw, dh) = plan.spec.dst;
        let input = self.image.prepare(&identity((sw, sh))?, src, None, conv, guard, &self.limits)?;
        if input.stride != sw {
            return Err(GpuError::Unsupported(format!("working rows {} pixels apart, not {sw}", input.stride)));
        }
        let out = self.polar_output(plan);
        let polar = self.prepare_polar(plan, (&input.out, &out), guard, Vec::new(), Some(out.clone()))?;
        let output = if rgba8_out {
            let p = identity((dw, dh))?;
            let layout = Some(crate::pixel::Layout::RGBA8);
            Some(self.image.prepare_from_buffer(&p, (&out, dw), layout, conv, guard, &self.limits)?)
        } else {
            None
        };
        Ok(PreparedJob::Polar { input, polar, output })
    }

    fn check_image_path(&self, plan: &Plan) -> Result<(), GpuError> {
        if !self.image.fits(plan, &self.limits) {
            return Err(GpuError::TooLarge(
                "the job does not fit the image path's texture limits: use a buffer source or run()".into(),
            ));
        }
        Ok(())
    }
}
