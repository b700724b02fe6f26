//! The shader generator, in three steps: expand the directives of
//! `shaders/src/*.wgsl`, describe each expanded shader from its header and
//! naga's reflection (checking one against the other), and emit the Rust
//! the host compiles against.

pub mod describe;
pub mod emit;
pub mod expand;
