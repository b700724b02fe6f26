//! `nyquist shaders list` and `nyquist shaders export`.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};

use super::CliError;
use crate::shaders::{export, find, Target, SHADERS};

/// `nyquist shaders ...`
#[derive(Debug, Args)]
pub struct ShadersArgs {
    #[command(subcommand)]
    command: ShadersCommand,
}

#[derive(Debug, Subcommand)]
enum ShadersCommand {
    /// List every shader with its entry points, bindings and overrides.
    List {
        /// Also build each pipeline variant on the GPU and report how long it took.
        #[arg(long)]
        compile: bool,
    },
    /// Write shaders for another API, with overrides baked in (naga).
    Export {
        /// wgsl, spv (Vulkan), glsl (OpenGL 4.3), msl (Metal), hlsl (Direct3D).
        #[arg(long, value_name = "TARGET")]
        target: String,
        /// An override value, NAME=VALUE (repeatable); unset ones keep their default.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
        /// Only this shader (default: all).
        #[arg(long, value_name = "NAME")]
        shader: Option<String>,
        /// Output directory (created if missing).
        #[arg(long, short = 'o', value_name = "DIR")]
        output: PathBuf,
    },
}

pub(super) fn run(args: &ShadersArgs) -> Result<(), CliError> {
    match &args.command {
        ShadersCommand::List { compile } => list(*compile),
        ShadersCommand::Export { target, set, shader, output } => {
            let t = Target::parse(target).ok_or_else(|| {
                CliError::Usage(format!("unknown --target {target} (expected wgsl, spv, glsl, msl or hlsl)"))
            })?;
            let mut values = Vec::new();
            for s in set {
                let (n, v) =
                    s.split_once('=').ok_or_else(|| CliError::Usage(format!("--set {s}: expected NAME=VALUE")))?;
                let v = match v.trim() {
                    "true" => 1.0,
                    "false" => 0.0,
                    x => x.parse::<f64>().map_err(|_| CliError::Usage(format!("--set {s}: VALUE must be a number")))?,
                };
                values.push((n.trim().to_string(), v));
            }
            let chosen: Vec<_> = match shader {
                Some(n) => vec![find(n)
                    .ok_or_else(|| CliError::Usage(format!("unknown shader '{n}' (see `nyquist shaders list`)")))?],
                None => SHADERS.iter().collect(),
            };
            // Every --set must name an override of some chosen shader; each
            // shader takes the ones it has.
            for (n, _) in &values {
                if !chosen.iter().any(|s| s.overrides.iter().any(|o| o.name == n)) {
                    return Err(CliError::Usage(format!("--set {n}: no chosen shader has this override")));
                }
            }
            std::fs::create_dir_all(output)
                .map_err(|e| CliError::Runtime(format!("{}: cannot create: {e}", output.display())))?;
            for s in chosen {
                let mine: Vec<(String, f64)> =
                    values.iter().filter(|(n, _)| s.overrides.iter().any(|o| o.name == n)).cloned().collect();
                s.check_overrides(&mine).map_err(|e| CliError::Usage(e.to_string()))?;
                let files = export(s, t, &mine).map_err(|e| CliError::Runtime(e.to_string()))?;
                for (name, bytes) in files {
                    let p = output.join(name);
                    std::fs::write(&p, bytes)
                        .map_err(|e| CliError::Runtime(format!("{}: cannot write: {e}", p.display())))?;
                    eprintln!("wrote {}", p.display());
                }
            }
            Ok(())
        }
    }
}

fn list(compile: bool) -> Result<(), CliError> {
    for s in SHADERS {
        println!("{} ({}): {}", s.name, s.file, s.about);
        for e in s.entry_points {
            println!("  entry    {} @workgroup_size({})", e.name, e.workgroup_size.join(", "));
        }
        for b in s.bindings {
            println!("  binding  @group({}) @binding({}) {}", b.group, b.binding, b.decl);
        }
        for o in s.overrides {
            println!("  override {}: {} = {} (range {}..={})", o.name, o.ty, o.default, o.min, o.max);
        }
        println!("  uniform  Params, {} bytes", s.params_size);
    }
    if compile {
        compile_times()?;
    }
    Ok(())
}

/// Builds every pipeline variant the host uses and reports the time each
/// took (shader module creation plus pipeline creation, which is where a
/// driver compiles).
fn compile_times() -> Result<(), CliError> {
    let ctx = crate::gpu::GpuContext::new().map_err(|e| CliError::Runtime(e.to_string()))?;
    println!();
    println!("pipeline build times on {}:", ctx.describe());
    for s in SHADERS {
        let t = Instant::now();
        let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(s.name),
            source: wgpu::ShaderSource::Wgsl(s.source.into()),
        });
        println!("  {:<18} module                  {:>8.2} ms", s.name, t.elapsed().as_secs_f64() * 1e3);
        for e in s.entry_points {
            let t = Instant::now();
            let _p = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(e.name),
                layout: None,
                module: &module,
                entry_point: Some(e.name),
                compilation_options: Default::default(),
                cache: None,
            });
            ctx.wait().map_err(|e| CliError::Runtime(e.to_string()))?;
            println!("  {:<18} {:<23} {:>8.2} ms", s.name, e.name, t.elapsed().as_secs_f64() * 1e3);
        }
    }
    Ok(())
}
