//! The `nyquist` command's modules: the command line, batch jobs, the
//! explorer (`nyquist view`), the report, the bench and their analysis. The
//! resampling itself is the `nyquist` library's; nothing here is public
//! API, and it is free to change in any release. A library in its own crate
//! so that the tests and benches can reach the modules.

#![warn(missing_docs)]

pub mod analysis;
pub mod batch;
pub mod bench;
pub mod cli;
pub mod explorer;
pub mod report;
pub mod spectrum;
pub mod timing;
#[cfg(feature = "viewer")]
pub mod viewer;
