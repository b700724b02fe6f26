//! Host to host: the upload (written into a texture the host maps, or
//! staged), the job, the readback, and the resources kept for the next job
//! of the same shape.

use super::job::{padded_stride, record, Input, Step};
use super::{raw_size, Conv, Dest, ImageJob, ImagePasses, Source, StageTimes};
use crate::gpu::headroom::Headroom;
use crate::gpu::host_copy::{copy_run, largest_finite_bits, par_copy, upload_rows, PixelOp, Scanned};
use crate::gpu::host_image::HostImage;
use crate::gpu::limits::TileLimits;
use crate::gpu::GpuError;
use crate::pixel::{Channels, Depth, Layout};
use crate::plan::{Plan, TapGuard};

/// The first pixel (x, y) of f32 samples, `channels` to a pixel and
/// `width` pixels to a row, that holds a NaN or an infinity.
fn first_nonfinite(bytes: &[u8], channels: usize, width: usize) -> Option<(usize, usize)> {
    let i = bytes.chunks_exact(4).position(|b| !f32::from_le_bytes([b[0], b[1], b[2], b[3]]).is_finite())?;
    let px = i / channels.max(1);
    Some((px % width.max(1), px / width.max(1)))
}

/// Released resources, matched by size and usage.
#[derive(Default)]
pub(super) struct Pool {
    pub buffers: Vec<wgpu::Buffer>,
    pub textures: Vec<wgpu::Texture>,
    pub host_images: Vec<HostImage>,
}

impl Pool {
    pub(super) fn buffer(
        &mut self,
        device: &wgpu::Device,
        label: &str,
        size: u64,
        usage: wgpu::BufferUsages,
    ) -> wgpu::Buffer {
        if let Some(i) = self.buffers.iter().position(|b| b.size() == size && b.usage() == usage) {
            return self.buffers.swap_remove(i);
        }
        device.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
    }

    pub(super) fn texture(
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
        super::texture(device, label, size, format)
    }

    /// A kept host-written source texture of this size and format, or a
    /// new one; `None` where the device cannot make one.
    pub(super) fn host_image(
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

impl ImagePasses {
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
        conv: Conv,
        limits: &TileLimits,
    ) -> Result<(), GpuError> {
        let started = std::time::Instant::now();
        let (sw, sh) = plan.spec.src;
        // The source texture: working values, or the stored bytes as they
        // are, in whole 16-byte texels per row.
        let (format, tex_size, row, bytes): (_, _, usize, &[u8]) = match src {
            Source::F32(p) => (wgpu::TextureFormat::Rgba32Float, (sw, sh), sw * 16, bytemuck::cast_slice(p)),
            Source::Stored(b, l) => {
                (wgpu::TextureFormat::Rgba32Uint, raw_size((sw, sh), l.bytes_per_pixel()), sw * l.bytes_per_pixel(), b)
            }
        };
        if bytes.len() != row * sh {
            return Err(GpuError::Unsupported(format!(
                "source holds {} bytes, the plan wants {sw}x{sh} pixels of {} bytes",
                bytes.len(),
                row / sw.max(1)
            )));
        }
        let src_layout = match src {
            Source::Stored(_, l) => Some(l),
            Source::F32(_) => None,
        };
        let float_src = src_layout.is_none_or(|l| l.depth == Depth::F32);
        let device = &self.ctx.device;
        let queue = &self.ctx.queue;
        let take_buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            self.pool.lock().unwrap_or_else(|p| p.into_inner()).buffer(device, label, size, usage)
        };
        // On a CPU adapter the source goes straight into a texture the host
        // maps (host_image.rs); elsewhere it goes up through a kept staging
        // buffer, rows padded to the copy alignment. Where storage buffers
        // map and no such texture exists, the first pass may read f32
        // working values from the staging buffer in place, with no copy
        // into a texture (decided after the scan below).
        let host = if self.tuning.host_write {
            self.pool.lock().unwrap_or_else(|p| p.into_inner()).host_image(device, queue, tex_size, format)
        } else {
            None
        };
        let direct = host.is_some();
        let storage_upload = self.mappable && matches!(src, Source::F32(_)) && host.is_none();
        let padded = padded_stride(tex_size.0, 16) * 16;
        let upload = (!direct).then(|| {
            take_buffer(
                "resample_image upload",
                (padded * sh).max(16) as u64,
                wgpu::BufferUsages::MAP_WRITE
                    | wgpu::BufferUsages::COPY_SRC
                    | if storage_upload { wgpu::BufferUsages::STORAGE } else { wgpu::BufferUsages::empty() },
            )
        });
        // Whole RGBA f32 pixels are scanned for NaN, infinity and alpha as
        // they are copied; an RGB f32 image is scanned apart (no alpha, and
        // rows that are not whole 16-byte pixels).
        let rgba_f32 = src_layout.is_none_or(|l| l == Layout { channels: Channels::Rgba, depth: Depth::F32 });
        let op = if rgba_f32 { PixelOp::Scan } else { PixelOp::Copy };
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
                    assert!(sh * padded <= whole.len(), "the upload buffer holds the padded rows");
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
        let scanned = match src_layout {
            Some(l) if l.depth == Depth::F32 && !rgba_f32 => {
                let nonfinite = first_nonfinite(bytes, l.channels.count(), sw).is_some();
                Scanned { nonfinite, opaque: true, largest: largest_finite_bits(bytes) }
            }
            _ => Scanned { opaque: seen.opaque && op == PixelOp::Scan, ..seen },
        };
        // Refused: the pool takes back what this job took from it.
        let refuse = |upload: Option<wgpu::Buffer>, host: Option<HostImage>, e: GpuError| {
            let mut pool = self.pool.lock().unwrap_or_else(|p| p.into_inner());
            pool.buffers.extend(upload);
            pool.host_images.extend(host);
            Err(e)
        };
        if float_src && Headroom::exceeds(plan, scanned.largest) {
            return refuse(upload, host, GpuError::NeedsHeadroom);
        }
        let nonfinite = match (float_src, scanned.nonfinite) {
            (true, true) if plan.spec.nonfinite == crate::plan::NonFinite::Error => {
                let ch = src_layout.map_or(4, |l| l.channels.count());
                let (x, y) = first_nonfinite(bytes, ch, sw).unwrap_or((0, 0));
                return refuse(upload, host, GpuError::NonFinite(x, y));
            }
            (true, has) => plan.spec.nonfinite.guard(has),
            (false, _) => TapGuard::Unneeded,
        };
        // The fused kernel reads a texture faster than the buffer in place,
        // by more than the copy costs (on lavapipe; docs/performance.md), so
        // it gets the copy.
        let dst_layout = match &dst {
            Dest::Stored(_, l) => Some(*l),
            Dest::F32(_) => None,
        };
        let copy_for_fused = storage_upload && self.fused_schedule(plan, nonfinite, dst_layout).is_some();
        let tex = match &host {
            Some(h) => Some(h.texture().clone()),
            None => (!storage_upload || copy_for_fused).then(|| {
                self.pool.lock().unwrap_or_else(|p| p.into_inner()).texture(
                    device,
                    "resample_image src",
                    tex_size,
                    format,
                )
            }),
        };
        let opaque = scanned.opaque && plan.spec.edge != crate::weights::EdgeMode::Zero;
        let input = match (&tex, &upload, src_layout) {
            (Some(t), _, Some(l)) => Input::Raw(t, l),
            (Some(t), _, None) => Input::Texture(t),
            (None, Some(u), _) => Input::Buffer(u, padded / 16),
            (None, None, _) => unreachable!("a source without a texture is the staging buffer"),
        };
        let uploaded = std::time::Instant::now();
        let job = self.prepare_input(plan, input, dst_layout, conv, nonfinite, limits)?;
        let new_encoder =
            || device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("resample_image") });
        let mut encoder = new_encoder();
        let mut names = job.step_names();
        if let (Some(t), Some(u)) = (&tex, &upload) {
            record(&Step::Copy { buffer: u.clone(), stride_bytes: padded as u32, texture: t.clone() }, &mut encoder);
            names.insert(0, "copy");
        }
        *self.last_steps.lock().unwrap_or_else(|p| p.into_inner()) = names;
        let prepared = std::time::Instant::now();
        job.encode_split(&mut encoder, limits.max_work, |e| {
            let full = std::mem::replace(e, new_encoder());
            queue.submit([full.finish()]);
        });
        let (dw, dh) = job.size;
        let bpp = dst_layout.map_or(16, |l| l.bytes_per_pixel());
        let out_bytes = job.stride * bpp * dh;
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
        let computed = std::time::Instant::now();
        {
            let view = mapped
                .get_mapped_range(..)
                .map_err(|e| GpuError::Wgpu { stage: "reading back", message: e.to_string() })?;
            let bytes = &view[..out_bytes];
            match dst {
                Dest::Stored(v, l) => {
                    let row = dw * bpp;
                    v.resize(row * dh, 0);
                    // An opaque RGBA f32 image comes back exactly opaque, as
                    // working values do.
                    let exact = opaque && l == Layout { channels: Channels::Rgba, depth: Depth::F32 };
                    let op = if exact { PixelOp::OpaqueAlpha } else { PixelOp::Copy };
                    if row == job.stride * bpp {
                        par_copy(v, bytes, op);
                    } else {
                        for (o, r) in v.chunks_exact_mut(row).zip(bytes.chunks_exact(job.stride * bpp)) {
                            // SAFETY: `o` is `row` bytes long, ours alone.
                            unsafe { copy_run(o.as_mut_ptr(), &r[..row], op) };
                        }
                    }
                }
                Dest::F32(v) => {
                    v.resize(dw * dh, [0.0; 4]);
                    let op = if opaque { PixelOp::OpaqueAlpha } else { PixelOp::Copy };
                    par_copy(bytemuck::cast_slice_mut(v), bytes, op);
                }
            }
        }
        mapped.unmap();
        let ms = |a: std::time::Instant, b: std::time::Instant| (b - a).as_secs_f64() * 1e3;
        let mut times = self.times.lock().unwrap_or_else(|p| p.into_inner());
        *times = StageTimes {
            upload: times.upload + ms(started, uploaded),
            setup: times.setup + ms(uploaded, prepared),
            gpu: times.gpu + ms(prepared, computed),
            readback: times.readback + ms(computed, std::time::Instant::now()),
        };
        drop(times);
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
