//! The library's integration tests, one binary: each module is the file a
//! test binary used to be, so the suite links once (docs/testing.md).

#[path = "../common/mod.rs"]
mod common;
mod shader_gen;

mod data;
mod dawn;
mod dependencies;
mod extremes;
mod filter_properties;
mod gpu_vs_cpu;
mod identity;
mod image_path;
mod polar;
mod profiles;
mod properties;
mod ringing;
mod shader_sources;
mod shaders;
mod stored_layouts;
mod web_golden;
