//! The GPU path: a context (adapter, device, queue), the resampling
//! pipelines, and host-side tiling for images larger than one binding.
//!
//! Everything takes an existing [`wgpu::Device`] and [`wgpu::Queue`] through
//! [`GpuContext::from_device`], so an engine or the viewer shares its device.

mod cache;
pub mod context;
pub mod error;
pub mod headroom;
mod host_copy;
mod host_image;
pub mod image_pass;
mod limits;
mod polar;
pub mod resample;
pub mod texture;
mod tuning;
pub mod zoneplate;

pub use context::GpuContext;
pub use image_pass::StageTimes;
pub use resample::{DeviceJob, DeviceSource, GpuResampler, PreparedJob, TileLimits};
pub use texture::{TextureParams, TextureResampler};
// The route switches are for tests and benchmarks, not a user setting.
#[cfg(not(feature = "internals"))]
pub(crate) use tuning::Tuning;
#[cfg(feature = "internals")]
pub use tuning::{RowSync, Tuning};
pub use zoneplate::GpuZonePlate;

pub use crate::stream::LOOP_BUDGET;

/// Errors on the GPU boundary.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter at all.
    #[error(
        "no GPU adapter found{0}: install a Vulkan driver (on Debian/Ubuntu: apt-get install mesa-vulkan-drivers, which provides lavapipe), or use the CPU reference (backend cpu)"
    )]
    NoAdapter(String),
    /// No adapter sits on the PCI bus asked for.
    #[error("no adapter on PCI bus {wanted}; available: {available}")]
    NoAdapterOnBus {
        /// The bus id asked for.
        wanted: String,
        /// The adapters that exist, with their bus ids.
        available: String,
    },
    /// `WGPU_ADAPTER_NAME` names no adapter.
    #[error("WGPU_ADAPTER_NAME={wanted} matches no adapter; available: {available}")]
    AdapterNotFound {
        /// What was asked for.
        wanted: String,
        /// The adapters that exist.
        available: String,
    },
    /// The device could not be created.
    #[error("could not create a device on '{adapter}': {source}")]
    RequestDevice {
        /// Adapter name.
        adapter: String,
        /// The cause.
        source: wgpu::RequestDeviceError,
    },
    /// The device was lost (driver reset, watchdog, out of memory).
    #[error("GPU device lost: {0}")]
    DeviceLost(String),
    /// A validation or out-of-memory error from wgpu.
    #[error("GPU error during {stage}: {message}")]
    Wgpu {
        /// What was being done.
        stage: &'static str,
        /// wgpu's message.
        message: String,
    },
    /// Non-finite input under the policy that refuses it (`--nonfinite
    /// error`, `nonfinite="error"`).
    #[error("non-finite input value (NaN or infinity) at pixel ({0}, {1}), refused by the non-finite policy `error`")]
    NonFinite(usize, usize),
    /// A texture format, usage or parameter the API does not take.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The job does not fit the device even after tiling.
    #[error("job does not fit the device: {0}")]
    TooLarge(String),
    /// f32 input comes so near the top of the range that its sums would
    /// overflow ([`headroom`]): refused by the image path's upload scan,
    /// run scaled by [`GpuResampler::run`], which never returns it.
    #[error("f32 values near the top of the range need headroom (run them through GpuResampler::run)")]
    NeedsHeadroom,
}

/// What a job's taps over host image `img` do about NaN and infinity, from
/// one scan of it: an error naming the first under
/// [`NonFinite::Error`](crate::plan::NonFinite::Error), no checks where it
/// holds none (docs/theory.md, "Leave out what a job does not need").
pub(crate) fn scanned_guard(
    plan: &crate::plan::Plan,
    img: &crate::image::Image<f32>,
) -> Result<crate::plan::TapGuard, GpuError> {
    let bad = img.first_nonfinite();
    if let (Some((x, y)), crate::plan::NonFinite::Error) = (bad, plan.spec.nonfinite) {
        return Err(GpuError::NonFinite(x, y));
    }
    Ok(plan.spec.nonfinite.guard(bad.is_some()))
}
