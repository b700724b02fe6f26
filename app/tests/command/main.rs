//! The command's integration tests, one binary: each module is the file a
//! test binary used to be, so the suite links once (docs/testing.md).
//! `stability` and `fuzz` stay binaries of their own: they read their own
//! process's peak memory.

#[path = "../../../tests/common/mod.rs"]
mod common;

mod batch;
mod cli;
mod embedding;
mod formats;
mod parity;
mod peers;
mod report;
mod resizer;
mod viewer;
mod zoneplate;
