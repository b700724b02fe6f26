//! `nyquist shaders list` and `nyquist shaders export`.

use std::path::PathBuf;
use std::time::Instant;

use clap::{Args, Subcommand};

use super::CliError;
use nyquist::shaders::{export, find, Target, SHADERS};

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
            let chosen: Vec<_> = match shader {
                Some(n) => vec![find(n)
                    .ok_or_else(|| CliError::Usage(format!("unknown shader '{n}' (see `nyquist shaders list`)")))?],
                None => SHADERS.iter().collect(),
            };
            let mut values: Vec<(String, f64)> = Vec::new();
            for s in set {
                let (n, v) = s
                    .split_once('=')
                    .filter(|(n, v)| !n.trim().is_empty() && !v.trim().is_empty())
                    .ok_or_else(|| CliError::Usage(format!("--set {s}: expected NAME=VALUE")))?;
                let n = n.trim();
                let is_bool = chosen.iter().flat_map(|c| c.overrides).any(|o| o.name == n && o.ty == "bool");
                let v = match (v.trim(), is_bool) {
                    ("true", true) => 1.0,
                    ("false", true) => 0.0,
                    (x, _) => x.parse::<f64>().map_err(|_| {
                        CliError::Usage(format!(
                            "--set {s}: VALUE must be {}",
                            if is_bool { "true or false" } else { "a number" }
                        ))
                    })?,
                };
                if values.iter().any(|(m, _)| m == n) {
                    return Err(CliError::Usage(format!("--set {n} is given twice")));
                }
                values.push((n.to_string(), v));
            }
            // Every --set must name an override of some chosen shader, and
            // every value is checked before anything is written.
            for (n, _) in &values {
                if !chosen.iter().any(|s| s.overrides.iter().any(|o| o.name == n)) {
                    return Err(CliError::Usage(format!("--set {n}: no chosen shader has this override")));
                }
            }
            let mine = |s: &nyquist::shaders::ShaderInfo| -> Vec<(String, f64)> {
                values.iter().filter(|(n, _)| s.overrides.iter().any(|o| o.name == n)).cloned().collect()
            };
            for s in &chosen {
                s.check_overrides(&mine(s)).map_err(|e| CliError::Usage(e.to_string()))?;
            }
            std::fs::create_dir_all(output)
                .map_err(|e| CliError::Runtime(format!("{}: cannot create: {e}", output.display())))?;
            for s in chosen {
                let files = export(s, t, &mine(s)).map_err(|e| CliError::Runtime(e.to_string()))?;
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
            println!(
                "  override {}: {} = {} (range {}..={})",
                o.name,
                o.ty,
                o.show(o.default),
                o.show(o.min),
                o.show(o.max)
            );
        }
        println!("  uniform  Params, {} bytes", s.params_size);
    }
    if compile {
        compile_times()?;
    }
    Ok(())
}

/// Builds pipeline variants and reports how long each took: the defaults,
/// then each override at each end of its range, one at a time (the
/// cross product of the ranges would be far too many, and some ranges are
/// all of u32). Times are module creation plus pipeline creation; llvmpipe
/// compiles part of the work at the first dispatch, which is not included.
fn compile_times() -> Result<(), CliError> {
    let ctx = nyquist::gpu::GpuContext::new().map_err(|e| CliError::Runtime(e.to_string()))?;
    println!();
    println!("pipeline build times on {}:", ctx.describe());
    for s in SHADERS {
        let t = Instant::now();
        let module = ctx.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(s.name),
            source: wgpu::ShaderSource::Wgsl(s.source.into()),
        });
        let module_ms = t.elapsed().as_secs_f64() * 1e3;
        let mut variants: Vec<Vec<(&str, f64)>> = vec![vec![]];
        for o in s.overrides {
            for x in [o.min, o.max] {
                if x != o.default {
                    variants.push(vec![(o.name, x)]);
                }
            }
        }
        for e in s.entry_points {
            let mut times = Vec::new();
            for constants in &variants {
                let t = Instant::now();
                let _p = ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(e.name),
                    layout: None,
                    module: &module,
                    entry_point: Some(e.name),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants,
                        zero_initialize_workgroup_memory: false,
                    },
                    cache: None,
                });
                ctx.wait().map_err(|e| CliError::Runtime(e.to_string()))?;
                times.push(t.elapsed().as_secs_f64() * 1e3);
            }
            times.sort_by(f64::total_cmp);
            println!(
                "  {:<18} {:<22} {:>3} variants: median {:>7.2} ms, max {:>7.2} ms (module {:.2} ms)",
                s.name,
                e.name,
                times.len(),
                times[times.len() / 2],
                times[times.len() - 1],
                module_ms
            );
        }
    }
    Ok(())
}
