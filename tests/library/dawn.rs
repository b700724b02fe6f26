//! Dawn (Tint), the WebGPU of Chrome and of the engines built on it,
//! accepts every shipped shader: each entry point, with the defaults and
//! each small-range override at both ends of its range, at WebGPU's
//! default limits (an entry point that states a higher limit in its header
//! is checked at the adapter's only) and at the adapter's. naga's side is
//! tests/library/shaders.rs. Dawn runs through the `webgpu` npm package on Mesa's
//! GL ES in compatibility mode and on its null backend (core WebGPU), with
//! no GPU: `scripts/ensure-dawn.sh` installs it, and this test fails loudly
//! where it is missing.

use std::path::PathBuf;
use std::process::Command;

use nyquist::shaders::{ShaderInfo, SHADERS};

/// Overrides whose whole range is small enough to matter at both ends (the
/// reach masks are bit fields of the u32 range, checked at their defaults).
fn small_range(o: &nyquist::shaders::Override) -> bool {
    o.ty != "f32" && o.max - o.min <= 4096.0
}

fn variants(s: &ShaderInfo) -> Vec<String> {
    let mut v = vec![r#"{"label":"defaults","constants":{}}"#.to_string()];
    for o in s.overrides.iter().filter(|o| small_range(o)) {
        for x in [o.min, o.max] {
            if x != o.default {
                v.push(format!(r#"{{"label":"{}={}","constants":{{"{}":{}}}}}"#, o.name, o.show(x), o.name, x));
            }
        }
    }
    v
}

/// A manifest for tools/dawn/check.mjs: every shader, with the entry points
/// `keep` takes.
fn manifest(keep: impl Fn(&nyquist::shaders::EntryPoint) -> bool) -> String {
    let shaders: Vec<String> = SHADERS
        .iter()
        .map(|s| {
            let eps: Vec<String> =
                s.entry_points.iter().filter(|e| keep(e)).map(|e| format!("\"{}\"", e.name)).collect();
            format!(
                r#"{{"name":"{}","file":"{}","entry_points":[{}],"variants":[{}]}}"#,
                s.name,
                s.file,
                eps.join(","),
                variants(s).join(",")
            )
        })
        .collect();
    format!(r#"{{"shaders":[{}]}}"#, shaders.join(","))
}

fn check(manifest: &str, limits: &str, backends: &[&str]) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("manifest-{limits}.json"));
    std::fs::write(&path, manifest).unwrap();
    let out = Command::new("node")
        .current_dir(&root)
        .arg("tools/dawn/check.mjs")
        .arg(&path)
        .arg(format!("--limits={limits}"))
        .args(backends.iter().map(|b| format!("--backend={b}")))
        .output()
        .unwrap_or_else(|e| {
            panic!("cannot run node ({e}): run scripts/install-test-deps.sh (or scripts/ensure-dawn.sh)")
        });
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "Dawn refused shaders at {limits} limits:\n{stdout}\n{stderr}");
    let summary = stdout.lines().rev().find(|l| l.starts_with("dawn: ") && l.contains("pipelines checked"));
    let summary = summary.unwrap_or_else(|| panic!("no summary from the Dawn check:\n{stdout}\n{stderr}"));
    let n: usize = summary["dawn: ".len()..].split(' ').next().unwrap().parse().unwrap();
    assert!(n > 0 && summary.ends_with(" 0 failed"), "{summary}");
}

#[test]
fn dawn_accepts_every_shader_at_webgpu_default_limits() {
    // On GL ES in compatibility mode (Tint writes GLSL, Mesa compiles it)
    // and on the null backend (core WebGPU, no driver).
    check(&manifest(|e| e.limits.is_empty()), "default", &["opengles", "null"]);
}

#[test]
fn dawn_accepts_every_shader_and_entry_point_at_the_adapters_limits() {
    // The null backend's adapter offers only the defaults: GL ES alone.
    check(&manifest(|_| true), "adapter", &["opengles"]);
}
