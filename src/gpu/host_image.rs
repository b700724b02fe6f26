//! Source textures the host writes in place, on CPU adapters.
//!
//! Why: on a CPU adapter (lavapipe) a host-to-host job otherwise writes the
//! upload into a staging buffer and lets the driver copy it into the source
//! texture, on one thread: for a 4096² f32 source that copy moves another
//! 256 MiB each way and took about as long as the upload itself
//! (docs/performance.md). A texture whose memory the host maps needs neither.
//!
//! wgpu cannot map a texture, so this goes one level down, through
//! `wgpu::hal`: a Vulkan image with linear tiling in host-visible, coherent
//! memory, mapped once and wrapped as a `wgpu::Texture` that the kernels
//! bind as usual. Anything short of that (another backend, a format or
//! size the driver does not offer linearly, no such memory) gives `None`,
//! and the caller keeps the staging copy.
//!
//! The image starts in Vulkan's undefined layout, which the host may not
//! write: before it is handed out, one submission moves it to the general
//! layout (the layout of the kernels' storage reads, where host writes are
//! allowed), and it stays there. The caller writes only while no submitted
//! work reads it: the jobs here wait for their results before the next one
//! starts. The image and its memory are nyquist's, freed when both the
//! `HostImage` and wgpu's texture are gone, so that the mapping outlives
//! anything wgpu does to the texture (a lost or destroyed device releases
//! its textures at once).

/// A source texture whose memory the host writes directly.
pub(crate) struct HostImage {
    texture: wgpu::Texture,
    /// The mapped first texel, valid while `_memory` lives.
    ptr: *mut u8,
    /// Bytes from one row to the next in the mapped memory.
    row_pitch: usize,
    /// The image and the memory behind `ptr`, shared with the texture's
    /// drop callback.
    _memory: std::sync::Arc<dyn Send + Sync>,
}

// SAFETY: the pointer is into memory that `_memory` keeps; the image moves
// between threads with its owner and is written by one job at a time.
unsafe impl Send for HostImage {}

impl std::fmt::Debug for HostImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HostImage").field("row_pitch", &self.row_pitch).finish_non_exhaustive()
    }
}

impl HostImage {
    /// The texture (`STORAGE_BINDING | COPY_DST`).
    pub(crate) fn texture(&self) -> &wgpu::Texture {
        &self.texture
    }

    /// Bytes from one row to the next.
    pub(crate) fn row_pitch(&self) -> usize {
        self.row_pitch
    }

    /// The mapped memory: `row_pitch() * height` bytes.
    ///
    /// # Safety
    /// No submitted work that reads the texture is still running.
    pub(crate) unsafe fn mapped(&self) -> *mut u8 {
        self.ptr
    }

    /// Makes a host-written `width × height` texture of `format`
    /// (`Rgba32Float`, `Rgba32Uint` or `Rgba8Unorm`) in the general layout, or `None`
    /// where the device cannot.
    pub(crate) fn new(
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        (w, h): (usize, usize),
        format: wgpu::TextureFormat,
    ) -> Option<HostImage> {
        #[cfg(any(windows, target_os = "linux", target_os = "android", target_os = "freebsd"))]
        let image = vulkan::new(device, (w, h), format)?;
        #[cfg(not(any(windows, target_os = "linux", target_os = "android", target_os = "freebsd")))]
        let image: HostImage = {
            let _ = (device, w, h, format);
            return None;
        };
        // Out of the undefined layout, in a submission of its own; a
        // refusal (an error scope) or a lost device gives `None`.
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder =
            device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("host src layout") });
        encoder.transition_resources(
            std::iter::empty(),
            std::iter::once(wgpu::TextureTransition {
                texture: image.texture(),
                selector: None,
                state: wgpu::TextureUses::STORAGE_READ_ONLY,
            }),
        );
        queue.submit([encoder.finish()]);
        let refused = pollster::block_on(scope.pop()).is_some();
        let waited = device.poll(wgpu::PollType::wait_indefinitely()).is_ok();
        (!refused && waited).then_some(image)
    }
}

#[cfg(any(windows, target_os = "linux", target_os = "android", target_os = "freebsd"))]
mod vulkan {
    use super::HostImage;
    use ash::vk;
    use wgpu::hal::api::Vulkan;

    pub(super) fn new(device: &wgpu::Device, (w, h): (usize, usize), format: wgpu::TextureFormat) -> Option<HostImage> {
        let vk_format = match format {
            wgpu::TextureFormat::Rgba32Float => vk::Format::R32G32B32A32_SFLOAT,
            wgpu::TextureFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
            wgpu::TextureFormat::Rgba32Uint => vk::Format::R32G32B32A32_UINT,
            _ => return None,
        };
        let (width, height) = (u32::try_from(w).ok()?, u32::try_from(h).ok()?);
        let bytes = u64::from(width) * u64::from(format.block_copy_size(None)?);
        if width == 0 || height == 0 {
            return None;
        }
        let desc = crate::gpu::context::texture_descriptor("resample_image host src", (w, h), format);
        // SAFETY: the raw handles are used only as the Vulkan spec allows,
        // on the device wgpu made; what is created is handed to wgpu-hal,
        // which owns it from then on, or destroyed here on failure.
        let (hal_texture, owned, ptr, row_pitch) = unsafe {
            let hal = device.as_hal::<Vulkan>()?;
            let raw = hal.raw_device();
            let instance = hal.shared_instance().raw_instance();
            let physical = hal.raw_physical_device();
            let usage = vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_DST;
            let limits = instance
                .get_physical_device_image_format_properties(
                    physical,
                    vk_format,
                    vk::ImageType::TYPE_2D,
                    vk::ImageTiling::LINEAR,
                    usage,
                    vk::ImageCreateFlags::empty(),
                )
                .ok()?;
            if limits.max_extent.width < width || limits.max_extent.height < height {
                return None;
            }
            let info = vk::ImageCreateInfo::default()
                .image_type(vk::ImageType::TYPE_2D)
                .format(vk_format)
                .extent(vk::Extent3D { width, height, depth: 1 })
                .mip_levels(1)
                .array_layers(1)
                .samples(vk::SampleCountFlags::TYPE_1)
                .tiling(vk::ImageTiling::LINEAR)
                .usage(usage)
                .sharing_mode(vk::SharingMode::EXCLUSIVE)
                .initial_layout(vk::ImageLayout::UNDEFINED);
            let image = raw.create_image(&info, None).ok()?;
            let needs = raw.get_image_memory_requirements(image);
            let memory_types = instance.get_physical_device_memory_properties(physical);
            let wanted = vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
            let index = memory_types
                .memory_types_as_slice()
                .iter()
                .enumerate()
                .position(|(i, t)| needs.memory_type_bits & (1 << i) != 0 && t.property_flags.contains(wanted));
            let memory = index.and_then(|i| {
                let alloc = vk::MemoryAllocateInfo::default().allocation_size(needs.size).memory_type_index(i as u32);
                raw.allocate_memory(&alloc, None).ok()
            });
            let Some(memory) = memory else {
                raw.destroy_image(image, None);
                return None;
            };
            let layout = raw.get_image_subresource_layout(
                image,
                vk::ImageSubresource { aspect_mask: vk::ImageAspectFlags::COLOR, mip_level: 0, array_layer: 0 },
            );
            let mapped = raw
                .bind_image_memory(image, memory, 0)
                .and_then(|()| raw.map_memory(memory, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty()));
            let mapped = match mapped {
                Ok(p)
                    if layout.row_pitch >= bytes
                        && layout.offset + layout.row_pitch * u64::from(height) <= needs.size =>
                {
                    p
                }
                _ => {
                    raw.destroy_image(image, None);
                    raw.free_memory(memory, None);
                    return None;
                }
            };
            // The descriptor every image-path texture has; wgpu-hal's form
            // names the same usage as wgpu's internal uses.
            let hal_desc = wgpu::hal::TextureDescriptor {
                label: desc.label,
                size: desc.size,
                mip_level_count: desc.mip_level_count,
                sample_count: desc.sample_count,
                dimension: desc.dimension,
                format,
                usage: wgpu::TextureUses::STORAGE_READ_ONLY | wgpu::TextureUses::COPY_DST,
                memory_flags: wgpu::hal::MemoryFlags::empty(),
                view_formats: Vec::new(),
            };
            // The image and the memory stay nyquist's: freed when both the
            // HostImage and wgpu's texture are gone (the callback runs when
            // wgpu destroys the texture). The wgpu::Device keeps the VkDevice.
            let owned = std::sync::Arc::new(Owned { raw: raw.clone(), image, memory, _device: device.clone() });
            let keep = owned.clone();
            let hal_texture = hal.texture_from_raw(
                image,
                &hal_desc,
                Some(Box::new(move || drop(keep))),
                wgpu::hal::vulkan::TextureMemory::External,
            );
            (hal_texture, owned, mapped.cast::<u8>().add(layout.offset as usize), layout.row_pitch as usize)
        };
        // SAFETY: made on this device, as `desc` says, and initialised in the
        // sense wgpu asks (it never clears it); its layout is undefined, as
        // `UNINITIALIZED` tells wgpu. The drop callback keeps the image valid
        // until wgpu is done with it.
        let texture =
            unsafe { device.create_texture_from_hal::<Vulkan>(hal_texture, &desc, wgpu::TextureUses::UNINITIALIZED) };
        Some(HostImage { texture, ptr, row_pitch, _memory: owned })
    }

    /// A linear image and its memory (mapped), destroyed and freed when
    /// the last holder drops.
    struct Owned {
        raw: ash::Device,
        image: vk::Image,
        memory: vk::DeviceMemory,
        _device: wgpu::Device,
    }

    impl Drop for Owned {
        fn drop(&mut self) {
            // SAFETY: the last holder: neither wgpu (its texture is gone) nor
            // a HostImage uses them, and the VkDevice lives while `_device`
            // does. Freeing the memory unmaps it.
            unsafe {
                self.raw.destroy_image(self.image, None);
                self.raw.free_memory(self.memory, None);
            }
        }
    }
}
