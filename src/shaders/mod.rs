//! The shader table: every WGSL file nyquist ships, with its entry points,
//! bindings and overrides, and the naga plumbing to validate, specialise
//! and export them.
//!
//! The table, each shader's `Params` uniform (`resample_image::Params`),
//! its typed overrides (`resample_image::Overrides`) and the enums of
//! [`codes`] are generated (`generated.rs`, by `make shaders`) from the
//! shaders' header comments and naga's reflection of the modules, which the
//! generator checks against each other: no name or layout is typed twice.

use naga::back::PipelineConstants;
use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};

#[rustfmt::skip]
mod generated;
pub use generated::*;

/// An entry point and its workgroup size (as written: an override name or a
/// number per axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EntryPoint {
    /// Function name.
    pub name: &'static str,
    /// `@workgroup_size(x, y, z)` as written.
    pub workgroup_size: [&'static str; 3],
    /// WebGPU limits it needs above their defaults, as its header's
    /// `limit NAME >= N` lines state: the host has a fallback for devices
    /// that lack them.
    pub limits: &'static [(&'static str, u32)],
}

/// A resource binding, as declared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    /// Bind group.
    pub group: u32,
    /// Binding index.
    pub binding: u32,
    /// The declaration after `@binding(n)`, e.g. `var<storage, read> taps: array<vec4<u32>>`.
    pub decl: &'static str,
}

/// A pipeline-overridable constant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Override {
    /// Name.
    pub name: &'static str,
    /// WGSL type: `u32`, `i32`, `f32` or `bool`.
    pub ty: &'static str,
    /// Default value.
    pub default: f64,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
}

/// One shader file.
#[derive(Debug, Clone, Copy)]
pub struct ShaderInfo {
    /// Short name, used by `nyquist shaders`.
    pub name: &'static str,
    /// Path relative to the crate root.
    pub file: &'static str,
    /// The WGSL source.
    pub source: &'static str,
    /// What it does.
    pub about: &'static str,
    /// Entry points.
    pub entry_points: &'static [EntryPoint],
    /// Bindings.
    pub bindings: &'static [Binding],
    /// Overrides.
    pub overrides: &'static [Override],
    /// Size in bytes of its `Params` uniform.
    pub params_size: u32,
}

/// Looks a shader up by name.
pub fn find(name: &str) -> Option<&'static ShaderInfo> {
    SHADERS.iter().find(|s| s.name == name)
}

/// Errors from the shader tools.
#[derive(Debug, thiserror::Error)]
pub enum ShaderError {
    /// No such shader.
    #[error("unknown shader '{0}' (run `nyquist shaders list`)")]
    Unknown(String),
    /// The WGSL does not parse.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: &'static str,
        /// naga's message, with the location.
        message: String,
    },
    /// The module fails validation.
    #[error("{file}: validation failed: {message}")]
    Validate {
        /// The file.
        file: &'static str,
        /// naga's message.
        message: String,
    },
    /// An override the shader does not have.
    #[error("{file} has no override '{name}' (it has: {known})")]
    UnknownOverride {
        /// The file.
        file: &'static str,
        /// The name given.
        name: String,
        /// The names it has.
        known: String,
    },
    /// An override value outside its documented range.
    #[error("{name} = {value}: expected {expected}")]
    OutOfRange {
        /// The override.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is accepted, in words.
        expected: String,
    },
    /// The same override set twice.
    #[error("{0} is set twice")]
    Repeated(String),
    /// Override processing failed.
    #[error("{file}: cannot apply overrides: {message}")]
    Overrides {
        /// The file.
        file: &'static str,
        /// naga's message.
        message: String,
    },
    /// A backend writer failed.
    #[error("{file}: {target} writer failed: {message}")]
    Backend {
        /// The file.
        file: &'static str,
        /// The target.
        target: &'static str,
        /// naga's message.
        message: String,
    },
}

/// The capabilities of WebGPU's baseline: none beyond the core.
pub fn baseline_capabilities() -> Capabilities {
    Capabilities::empty()
}

impl Override {
    /// The value as WGSL would write it (`true`/`false` for bools).
    pub fn show(&self, v: f64) -> String {
        if self.ty == "bool" {
            (v != 0.0).to_string()
        } else {
            format!("{v}")
        }
    }
}

impl ShaderInfo {
    /// Parses the WGSL.
    pub fn parse(&self) -> Result<naga::Module, ShaderError> {
        naga::front::wgsl::parse_str(self.source)
            .map_err(|e| ShaderError::Parse { file: self.file, message: e.emit_to_string(self.source) })
    }

    /// Parses and validates under `caps`.
    pub fn validate(&self, caps: Capabilities) -> Result<(naga::Module, ModuleInfo), ShaderError> {
        let module = self.parse()?;
        let info = Validator::new(ValidationFlags::all(), caps)
            .validate(&module)
            .map_err(|e| ShaderError::Validate { file: self.file, message: e.emit_to_string(self.source) })?;
        Ok((module, info))
    }

    /// Checks `NAME=VALUE` settings against the table: known names, values
    /// in range, integers for u32.
    pub fn check_overrides(&self, set: &[(String, f64)]) -> Result<PipelineConstants, ShaderError> {
        let mut constants = PipelineConstants::default();
        for (name, value) in set {
            let o = self.overrides.iter().find(|o| o.name == name).ok_or_else(|| ShaderError::UnknownOverride {
                file: self.file,
                name: name.clone(),
                known: self.overrides.iter().map(|o| o.name).collect::<Vec<_>>().join(", "),
            })?;
            let whole = o.ty == "f32" || value.fract() == 0.0;
            if !whole || !(o.min..=o.max).contains(value) {
                return Err(ShaderError::OutOfRange {
                    name: o.name,
                    value: *value,
                    expected: match o.ty {
                        "bool" => "true or false (1 or 0)".to_string(),
                        "f32" => "a finite f32".to_string(),
                        _ => format!("an integer in {}..={}", o.min, o.max),
                    },
                });
            }
            if constants.insert(name.clone(), *value).is_some() {
                return Err(ShaderError::Repeated(name.clone()));
            }
        }
        Ok(constants)
    }

    /// Validates, then bakes the overrides in (naga's override processing),
    /// returning a module with no overrides left.
    pub fn specialise(
        &self,
        set: &[(String, f64)],
        caps: Capabilities,
    ) -> Result<(naga::Module, ModuleInfo), ShaderError> {
        let constants = self.check_overrides(set)?;
        let (module, info) = self.validate(caps)?;
        let (m, _) = naga::back::pipeline_constants::process_overrides(&module, &info, None, &constants)
            .map_err(|e| ShaderError::Overrides { file: self.file, message: e.to_string() })?;
        // naga 30 keeps the baked overrides' declarations; nothing refers to
        // them any more, so drop them and validate again.
        let mut m = m.into_owned();
        m.overrides = Default::default();
        let info = Validator::new(ValidationFlags::all(), caps)
            .validate(&m)
            .map_err(|e| ShaderError::Validate { file: self.file, message: format!("after specialising: {e}") })?;
        Ok((m, info))
    }
}

/// The Metal buffer index of the array-sizes buffer naga's MSL needs for
/// runtime-sized arrays: one u32 per such binding, in declaration order.
pub const MSL_SIZES_BUFFER: u8 = 30;

/// Export targets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// WGSL with overrides baked in.
    Wgsl,
    /// SPIR-V 1.0 binary (Vulkan).
    Spv,
    /// GLSL 4.30 core, one file per entry point (OpenGL).
    Glsl,
    /// Metal Shading Language 2.0.
    Msl,
    /// HLSL shader model 5.1 (Direct3D 12).
    Hlsl,
}

impl Target {
    /// Parses a CLI name.
    pub fn parse(s: &str) -> Option<Target> {
        Some(match s.to_ascii_lowercase().as_str() {
            "wgsl" => Target::Wgsl,
            "spv" | "spirv" => Target::Spv,
            "glsl" => Target::Glsl,
            "msl" | "metal" => Target::Msl,
            "hlsl" => Target::Hlsl,
            _ => return None,
        })
    }

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            Target::Wgsl => "wgsl",
            Target::Spv => "spv",
            Target::Glsl => "glsl",
            Target::Msl => "msl",
            Target::Hlsl => "hlsl",
        }
    }
}

/// Writes a specialised module for `target`: a list of (file name, bytes).
pub fn export(
    shader: &ShaderInfo,
    target: Target,
    set: &[(String, f64)],
) -> Result<Vec<(String, Vec<u8>)>, ShaderError> {
    let (module, info) = shader.specialise(set, baseline_capabilities())?;
    let fail = |message: String| ShaderError::Backend { file: shader.file, target: target.name(), message };
    // Every resource keeps its WGSL binding number as its GL binding, Metal
    // buffer or texture index and D3D register (docs/embedding.md, "Other APIs: shader export").
    let resources: Vec<(naga::ResourceBinding, bool, bool)> = module
        .global_variables
        .iter()
        .filter_map(|(_, v)| {
            let rb = v.binding?;
            let is_texture = matches!(module.types[v.ty].inner, naga::TypeInner::Image { .. });
            let mutable = match v.space {
                naga::AddressSpace::Storage { access } => access.contains(naga::StorageAccess::STORE),
                _ => is_texture,
            };
            Some((rb, is_texture, mutable))
        })
        .collect();
    // WebGPU semantics for out-of-range indices (clamp), not undefined behaviour.
    let policies = naga::proc::BoundsCheckPolicies {
        index: naga::proc::BoundsCheckPolicy::Restrict,
        buffer: naga::proc::BoundsCheckPolicy::Restrict,
        image_load: naga::proc::BoundsCheckPolicy::Restrict,
        binding_array: naga::proc::BoundsCheckPolicy::Restrict,
    };
    Ok(match target {
        Target::Wgsl => {
            let s = naga::back::wgsl::write_string(&module, &info, naga::back::wgsl::WriterFlags::EXPLICIT_TYPES)
                .map_err(|e| fail(e.to_string()))?;
            vec![(format!("{}.wgsl", shader.name), s.into_bytes())]
        }
        Target::Spv => {
            let opts = naga::back::spv::Options {
                lang_version: (1, 0),
                flags: naga::back::spv::WriterFlags::empty(),
                bounds_check_policies: policies,
                ..Default::default()
            };
            let words = naga::back::spv::write_vec(&module, &info, &opts, None).map_err(|e| fail(e.to_string()))?;
            vec![(format!("{}.spv", shader.name), bytemuck::cast_slice(&words).to_vec())]
        }
        Target::Glsl => {
            let mut files = Vec::new();
            for ep in shader.entry_points {
                let opts = naga::back::glsl::Options {
                    version: naga::back::glsl::Version::Desktop(430),
                    binding_map: resources.iter().map(|(rb, _, _)| (*rb, rb.binding as u8)).collect(),
                    ..Default::default()
                };
                let popts = naga::back::glsl::PipelineOptions {
                    shader_stage: naga::ShaderStage::Compute,
                    entry_point: ep.name.to_string(),
                    multiview: None,
                };
                let mut out = String::new();
                let mut w = naga::back::glsl::Writer::new(&mut out, &module, &info, &opts, &popts, policies)
                    .map_err(|e| fail(e.to_string()))?;
                w.write().map_err(|e| fail(e.to_string()))?;
                files.push((format!("{}.{}.comp", shader.name, ep.name), out.into_bytes()));
            }
            files
        }
        Target::Msl => {
            let map: naga::back::msl::BindingMap = resources
                .iter()
                .map(|(rb, is_texture, mutable)| {
                    let slot = rb.binding as u8;
                    let t = naga::back::msl::BindTarget {
                        buffer: (!is_texture).then_some(slot),
                        texture: is_texture.then_some(slot),
                        mutable: *mutable,
                        ..Default::default()
                    };
                    (*rb, t)
                })
                .collect();
            let per_entry_point_map = shader
                .entry_points
                .iter()
                .map(|e| {
                    let r = naga::back::msl::EntryPointResources {
                        resources: map.clone(),
                        immediates_buffer: None,
                        sizes_buffer: Some(MSL_SIZES_BUFFER),
                    };
                    (e.name.to_string(), r)
                })
                .collect();
            let opts = naga::back::msl::Options {
                lang_version: (2, 0),
                per_entry_point_map,
                fake_missing_bindings: false,
                bounds_check_policies: policies,
                ..Default::default()
            };
            let (s, _) =
                naga::back::msl::write_string(&module, &info, &opts, &naga::back::msl::PipelineOptions::default())
                    .map_err(|e| fail(e.to_string()))?;
            vec![(format!("{}.metal", shader.name), s.into_bytes())]
        }
        Target::Hlsl => {
            let opts = naga::back::hlsl::Options { restrict_indexing: true, ..Default::default() };
            let popts = naga::back::hlsl::PipelineOptions::default();
            let mut out = String::new();
            let mut w = naga::back::hlsl::Writer::new(&mut out, &opts, &popts);
            w.write(&module, &info, None).map_err(|e| fail(e.to_string()))?;
            vec![(format!("{}.hlsl", shader.name), out.into_bytes())]
        }
    })
}
