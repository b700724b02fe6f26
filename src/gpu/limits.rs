//! How large one binding, one dispatch and one submission may be on a
//! device: what every route shapes its tiles and bands by.

/// Limits that shape tiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TileLimits {
    /// Largest buffer bound as one storage binding, in bytes.
    pub max_binding_bytes: u64,
    /// Largest number of workgroups per dispatch dimension.
    pub max_groups: u32,
    /// Most tap evaluations (output pixels × taps) in one submission: about
    /// 0.1 s on lavapipe, far less on a GPU, so no watchdog ever fires.
    pub max_work: u64,
}

impl TileLimits {
    /// Work budget per submission on a CPU adapter (lavapipe), in tap
    /// evaluations: about 0.1 s there.
    pub const CPU_MAX_WORK: u64 = 1 << 25;
    /// Work budget per submission on a real GPU: still well under a second
    /// on a slow one.
    pub const GPU_MAX_WORK: u64 = 1 << 30;

    /// The limits of a device.
    pub fn for_device(device: &wgpu::Device) -> TileLimits {
        let l = device.limits();
        let cpu = device.adapter_info().device_type == wgpu::DeviceType::Cpu;
        TileLimits {
            max_binding_bytes: l.max_storage_buffer_binding_size.min(l.max_buffer_size),
            max_groups: l.max_compute_workgroups_per_dimension,
            max_work: if cpu { Self::CPU_MAX_WORK } else { Self::GPU_MAX_WORK },
        }
    }
}
