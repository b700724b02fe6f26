//! # nyquist
//!
//! Image sampling and reconstruction on the GPU: separable resampling with
//! the Mitchell–Netravali cubics, truncated and windowed sinc, box, triangle
//! and Gaussian kernels, in WGSL compute shaders on wgpu, with an f64 CPU
//! reference for every GPU path.
//!
//! The pieces, in the order data flows through them:
//! * [`filter`]: kernels as small value types;
//! * [`weights`]: per-axis f64 weight tables in the layout the shader reads;
//! * [`plan`]: which passes a job needs and in which order;
//! * [`cpu`] and [`gpu`]: the two backends that execute a plan;
//! * [`image`], [`color`], [`image_io`]: the working image, the sRGB
//!   transfer, and files;
//! * [`resize`]: a whole job on a stored image;
//! * [`cli`]: the `nyquist` command.

pub mod cli;
pub mod color;
pub mod cpu;
pub mod filter;
pub mod gpu;
pub mod image;
pub mod image_io;
pub mod plan;
pub mod resize;
pub mod weights;

pub use filter::{Filter, Window};
pub use plan::{Plan, ResizeSpec};
pub use weights::EdgeMode;
