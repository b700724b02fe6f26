//! Source textures the host writes in place, on CPU adapters.
//!
//! Why: on a CPU adapter (lavapipe) a host-to-host job otherwise writes the
//! upload into a staging buffer and lets the driver copy it into the source
//! texture, on one thread: for a 4096² f32 source that copy moves another
//! 256 MiB each way and took about as long as the upload itself (README
//! "Performance"). A texture whose memory the host maps needs neither.
//!
//! wgpu cannot map a texture, so this goes one level down, through
//! `wgpu::hal`: a Vulkan image with linear tiling in host-visible, coherent
//! memory, mapped once and wrapped as a `wgpu::Texture` that the kernels
//! bind as usual. Anything short of that (another backend, a format or
//! size the driver does not offer linearly, no such memory) gives `None`,
//! and the caller keeps the staging copy.
//!
//! The image starts in Vulkan's undefined layout, which the host may not
//! write: its first job fills it through the staging copy as before (wgpu
//! moves it to the transfer layout, then to the general layout for the
//! kernels' storage reads), and from then on it rests in the general layout,
//! where host writes are allowed. The caller writes only while no
//! submitted work reads it: the jobs here wait for their results before the
//! next one starts.

/// A source texture whose memory the host writes directly.
pub(crate) struct HostImage {
    texture: wgpu::Texture,
    /// The mapped first texel, valid while `texture` lives.
    ptr: *mut u8,
    /// Bytes from one row to the next in the mapped memory.
    row_pitch: usize,
    /// Whether the image has left the undefined layout (its first job
    /// filled it by a copy).
    adopted: bool,
}

// SAFETY: the pointer is into memory that `texture` owns; the image moves
// between threads with its owner and is written by one job at a time.
unsafe impl Send for HostImage {}

impl std::fmt::Debug for HostImage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HostImage").field("row_pitch", &self.row_pitch).field("adopted", &self.adopted).finish()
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

    /// Whether the host may write the memory now; until the image's first
    /// job has moved it out of the undefined layout, it may not.
    pub(crate) fn writable(&self) -> bool {
        self.adopted
    }

    /// Records that a job has filled the image by a copy and read it as a
    /// storage texture, which leaves it in the general layout.
    pub(crate) fn mark_adopted(&mut self) {
        self.adopted = true;
    }

    /// The mapped memory: `row_pitch() * height` bytes.
    ///
    /// # Safety
    /// No submitted work that reads the texture is still running, and
    /// [`writable`](Self::writable) is true.
    pub(crate) unsafe fn mapped(&self) -> *mut u8 {
        self.ptr
    }

    /// Makes a host-written `width × height` texture of `format`
    /// (`Rgba32Float` or `Rgba8Unorm`), or `None` where the device cannot.
    pub(crate) fn new(device: &wgpu::Device, (w, h): (usize, usize), format: wgpu::TextureFormat) -> Option<HostImage> {
        #[cfg(any(windows, target_os = "linux", target_os = "android", target_os = "freebsd"))]
        {
            vulkan::new(device, (w, h), format)
        }
        #[cfg(not(any(windows, target_os = "linux", target_os = "android", target_os = "freebsd")))]
        {
            let _ = (device, w, h, format);
            None
        }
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
            _ => return None,
        };
        let (width, height) = (u32::try_from(w).ok()?, u32::try_from(h).ok()?);
        if width == 0 || height == 0 {
            return None;
        }
        // SAFETY: the raw handles are used only as the Vulkan spec allows,
        // on the device wgpu made; what is created is handed to wgpu-hal,
        // which owns it from then on, or destroyed here on failure.
        let (hal_texture, ptr, row_pitch) = unsafe {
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
            let bytes = u64::from(width) * format.block_copy_size(None)? as u64;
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
            let desc = wgpu::hal::TextureDescriptor {
                label: Some("resample_image host src"),
                size: extent(width, height),
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUses::STORAGE_READ_ONLY | wgpu::TextureUses::COPY_DST,
                memory_flags: wgpu::hal::MemoryFlags::empty(),
                view_formats: Vec::new(),
            };
            // wgpu-hal takes the image and the memory (freeing the memory
            // unmaps it).
            let hal_texture =
                hal.texture_from_raw(image, &desc, None, wgpu::hal::vulkan::TextureMemory::Dedicated(memory));
            (hal_texture, mapped.cast::<u8>().add(layout.offset as usize), layout.row_pitch as usize)
        };
        let desc = wgpu::TextureDescriptor {
            label: Some("resample_image host src"),
            size: extent(width, height),
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        };
        // SAFETY: made on this device, as `desc` says, and initialised in the
        // sense wgpu asks (it never clears it); its layout is undefined, as
        // `UNINITIALIZED` tells wgpu.
        let texture =
            unsafe { device.create_texture_from_hal::<Vulkan>(hal_texture, &desc, wgpu::TextureUses::UNINITIALIZED) };
        Some(HostImage { texture, ptr, row_pitch, adopted: false })
    }

    fn extent(width: u32, height: u32) -> wgpu::Extent3d {
        wgpu::Extent3d { width, height, depth_or_array_layers: 1 }
    }
}
