//! The shipped WGSL: validation with naga, every backend writer, the typed
//! overrides and uniforms the generator writes, and the exported code
//! accepted by the reference validators (spirv-val, glslangValidator). That
//! the headers match the modules, the generator checks
//! (`tests/library/shader_sources.rs`).

use std::process::Command;

use naga::valid::Capabilities;
use nyquist::shaders::{baseline_capabilities, export, Target, SHADERS};

/// Values to try for each override: default, the ends of its range.
fn samples(o: &nyquist::shaders::Override) -> Vec<f64> {
    let mut v = vec![o.default, o.min, o.max];
    v.dedup();
    v
}

#[test]
fn every_shader_validates_under_webgpu_baseline_with_default_and_sample_overrides() {
    for s in SHADERS {
        s.validate(baseline_capabilities()).unwrap_or_else(|e| panic!("{e}"));
        s.specialise(&[], baseline_capabilities()).unwrap_or_else(|e| panic!("{e}"));
        for o in s.overrides {
            for v in samples(o) {
                s.specialise(&[(o.name.to_string(), v)], baseline_capabilities())
                    .unwrap_or_else(|e| panic!("{} {}={v}: {e}", s.file, o.name));
            }
        }
    }
}

#[test]
fn shipped_shaders_use_no_f64_and_no_f16() {
    for s in SHADERS {
        let m = s.parse().unwrap();
        for (_, ty) in m.types.iter() {
            if let naga::TypeInner::Scalar(sc) | naga::TypeInner::Vector { scalar: sc, .. } = ty.inner {
                assert!(
                    !(sc.kind == naga::ScalarKind::Float && sc.width != 4),
                    "{}: float of width {}",
                    s.file,
                    sc.width
                );
            }
        }
        // Nothing beyond WebGPU's baseline is needed (no f16 variant ships).
        assert!(s.validate(Capabilities::empty()).is_ok());
    }
}

#[test]
fn out_of_range_and_unknown_overrides_are_refused() {
    let s = nyquist::shaders::find("resample").unwrap();
    assert!(s.check_overrides(&[("EDGE".into(), 4.0)]).is_err());
    assert!(s.check_overrides(&[("EDGE".into(), 1.5)]).is_err());
    assert!(s.check_overrides(&[("NOPE".into(), 1.0)]).is_err());
    assert!(s.check_overrides(&[("WG".into(), 128.0)]).is_ok());
}

/// Override settings to export: the defaults, then each override at each
/// end of its range.
fn settings(s: &nyquist::shaders::ShaderInfo) -> Vec<Vec<(String, f64)>> {
    let mut v = vec![vec![]];
    for o in s.overrides {
        for x in samples(o) {
            v.push(vec![(o.name.to_string(), x)]);
        }
    }
    v
}

#[test]
fn every_backend_writer_succeeds_for_every_shader_and_setting() {
    for s in SHADERS {
        for set in settings(s) {
            for t in [Target::Wgsl, Target::Spv, Target::Glsl, Target::Msl, Target::Hlsl] {
                let files = export(s, t, &set).unwrap_or_else(|e| panic!("{e}"));
                assert!(!files.is_empty() && files.iter().all(|(_, b)| !b.is_empty()), "{} {t:?} {set:?}", s.file);
                for (name, bytes) in &files {
                    let text = String::from_utf8_lossy(bytes);
                    match t {
                        Target::Wgsl => assert!(!text.contains("override "), "{name}: overrides left"),
                        Target::Msl => assert!(!text.contains("fake"), "{name}: unbound resources"),
                        Target::Glsl => assert!(text.contains("binding = "), "{name}: no explicit bindings"),
                        _ => {}
                    }
                }
            }
        }
    }
}

#[test]
fn typed_overrides_name_every_override_of_their_shader_within_its_range() {
    use nyquist::shaders::{resample, resample_image, resample_texture, zoneplate};
    let sets: [(&str, Vec<(&str, f64)>); 4] = [
        ("resample", resample::Overrides::default().constants().into()),
        ("resample_image", resample_image::Overrides::default().constants().into()),
        ("resample_texture", resample_texture::Overrides::default().constants().into()),
        ("zoneplate", zoneplate::Overrides::default().constants().into()),
    ];
    for (name, set) in sets {
        let s = nyquist::shaders::find(name).unwrap();
        let names: Vec<&str> = set.iter().map(|(n, _)| *n).collect();
        let table: Vec<&str> = s.overrides.iter().map(|o| o.name).collect();
        assert_eq!(names, table, "{name}");
        let owned: Vec<(String, f64)> = set.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        s.check_overrides(&owned).unwrap_or_else(|e| panic!("{name}: {e}"));
        // The defaults are the shader's.
        for ((_, v), o) in set.iter().zip(s.overrides) {
            assert_eq!(*v, o.default, "{name}: {}", o.name);
        }
    }
    // Every named value specialises.
    let zp = nyquist::shaders::find("zoneplate").unwrap();
    for f in nyquist::shaders::codes::Filter::ALL {
        let o = zoneplate::Overrides { filter: f, ..Default::default() };
        let set: Vec<(String, f64)> = o.constants().iter().map(|(n, v)| (n.to_string(), *v)).collect();
        zp.specialise(&set, baseline_capabilities()).unwrap_or_else(|e| panic!("{f:?}: {e}"));
    }
}

#[test]
fn generated_uniforms_have_the_size_the_shaders_declare() {
    use nyquist::shaders::{resample, resample_image, resample_texture, sq_error, zoneplate};
    let sizes = [
        (resample::INFO, std::mem::size_of::<resample::Params>()),
        (resample_image::INFO, std::mem::size_of::<resample_image::Params>()),
        (resample_texture::INFO, std::mem::size_of::<resample_texture::Params>()),
        (sq_error::INFO, std::mem::size_of::<sq_error::Params>()),
        (zoneplate::INFO, std::mem::size_of::<zoneplate::Params>()),
    ];
    for (info, size) in sizes {
        assert_eq!(size as u32, info.params_size, "{}", info.file);
        let (module, _) = info.validate(baseline_capabilities()).unwrap();
        let span = module.types.iter().find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), naga::TypeInner::Struct { span, .. }) if n == "Params" => Some(*span),
            _ => None,
        });
        assert_eq!(span, Some(size as u32), "{}", info.file);
    }
}

fn tool(name: &str) -> String {
    let ok = Command::new(name).arg("--version").output().is_ok();
    assert!(ok, "{name} is missing: make deps installs it (Debian: spirv-tools, glslang-tools)");
    name.to_string()
}

#[test]
fn exported_spirv_passes_spirv_val_and_glsl_passes_glslang() {
    let dir = tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap();
    let spirv_val = tool("spirv-val");
    let glslang = tool("glslangValidator");
    for s in SHADERS {
        for (name, bytes) in export(s, Target::Spv, &[]).unwrap() {
            let p = dir.path().join(&name);
            std::fs::write(&p, bytes).unwrap();
            let o = Command::new(&spirv_val).args(["--target-env", "vulkan1.0"]).arg(&p).output().unwrap();
            assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        }
        let edge = if s.overrides.iter().any(|o| o.name == "EDGE") { vec![("EDGE".to_string(), 2.0)] } else { vec![] };
        for (name, bytes) in export(s, Target::Glsl, &edge).unwrap() {
            let p = dir.path().join(&name);
            std::fs::write(&p, bytes).unwrap();
            let o = Command::new(&glslang).arg(&p).output().unwrap();
            assert!(
                o.status.success(),
                "{name}: {}{}",
                String::from_utf8_lossy(&o.stdout),
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
}
