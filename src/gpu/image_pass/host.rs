//! Host to host: the upload (written into a texture the host maps, or
//! staged), the job, the readback, and the resources kept for the next job
//! of the same shape.

use super::job::{padded_stride, record, Input, Step};
use super::{Dest, ImageJob, ImagePasses, Rgba8Conv, Source};
use crate::gpu::host_copy::{par_copy, upload_rows, PixelOp, Scanned};
use crate::gpu::host_image::HostImage;
use crate::gpu::limits::TileLimits;
use crate::gpu::GpuError;
use crate::plan::{Plan, TapGuard};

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
        let host = if self.tuning.host_write {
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
            (Source::F32(_), has) => plan.spec.nonfinite.guard(has),
            (Source::Rgba8(_), _) => TapGuard::Unneeded,
        };
        // The fused kernel reads a texture faster than the buffer in place,
        // by more than the copy costs (on lavapipe; docs/performance.md), so
        // it gets the copy.
        let copy_for_fused = storage_upload && self.fused_schedule(plan, false, nonfinite).is_some();
        let tex = match &host {
            Some(h) => Some(h.texture().clone()),
            None => (!storage_upload || copy_for_fused).then(|| {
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
        let job = self.prepare_input(plan, input, dst_rgba8, conv, nonfinite, limits)?;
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
