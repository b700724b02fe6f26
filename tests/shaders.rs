//! The shipped WGSL: validation with naga, every backend writer, headers
//! that match the module and the table, and the exported code accepted by
//! the reference validators (spirv-val, glslangValidator).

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

/// The header comment: the lines before the first line that is not a comment.
fn header(src: &str) -> Vec<String> {
    src.lines().take_while(|l| l.starts_with("//")).map(|l| l.trim_start_matches('/').trim().to_string()).collect()
}

#[test]
fn headers_match_the_module_and_the_table() {
    for s in SHADERS {
        let h = header(s.source);
        let module = s.parse().unwrap();
        // Bindings: header == table == source declarations == module.
        let hb: Vec<(u32, u32, String)> = h
            .iter()
            .filter_map(|l| l.strip_prefix("@group("))
            .map(|l| {
                let (g, rest) = l.split_once(") @binding(").expect("@group(g) @binding(b) decl");
                let (b, decl) = rest.split_once(") ").expect("decl");
                (g.parse().unwrap(), b.parse().unwrap(), decl.trim().to_string())
            })
            .collect();
        let tb: Vec<(u32, u32, String)> = s.bindings.iter().map(|b| (b.group, b.binding, b.decl.to_string())).collect();
        assert_eq!(hb, tb, "{}: header bindings vs table", s.file);
        for (g, b, decl) in &tb {
            let line = format!("@group({g}) @binding({b}) {decl};");
            let live = s.source.lines().any(|l| l.trim() == line);
            assert!(live, "{}: no uncommented declaration `{line}`", s.file);
        }
        let mut mb: Vec<(u32, u32, String)> = module
            .global_variables
            .iter()
            .filter_map(|(_, v)| {
                v.binding.as_ref().map(|rb| (rb.group, rb.binding, v.name.clone().unwrap_or_default()))
            })
            .collect();
        mb.sort();
        let names: Vec<(u32, u32, String)> = tb
            .iter()
            .map(|(g, b, d)| {
                // `var<...> name: type`: the word before the first ": ".
                let name = d.split(": ").next().unwrap().rsplit(' ').next().unwrap();
                (*g, *b, name.to_string())
            })
            .collect();
        assert_eq!(mb, names, "{}: module bindings vs table", s.file);
        // Overrides: header == table == module (name, type, default). A
        // header line may name several of one type and default (`A, B: f32
        // = 0.0`).
        let ho: Vec<(String, String, f64)> = h
            .iter()
            .filter_map(|l| l.strip_prefix("override "))
            .flat_map(|l| {
                let (names, rest) = l.split_once(": ").unwrap();
                let (ty, rest) = rest.split_once(" = ").unwrap();
                let v = rest.split_whitespace().next().unwrap().trim_end_matches('u');
                let v = match v {
                    "true" => 1.0,
                    "false" => 0.0,
                    n => n.parse().unwrap(),
                };
                names.split(", ").map(move |name| (name.to_string(), ty.to_string(), v)).collect::<Vec<_>>()
            })
            .collect();
        let to: Vec<(String, String, f64)> =
            s.overrides.iter().map(|o| (o.name.into(), o.ty.into(), o.default)).collect();
        assert_eq!(ho, to, "{}: header overrides vs table", s.file);
        let mo: Vec<(String, f64)> = module
            .overrides
            .iter()
            .map(|(_, o)| {
                let v = match o.init.map(|e| &module.global_expressions[e]) {
                    Some(naga::Expression::Literal(naga::Literal::U32(v))) => f64::from(*v),
                    Some(naga::Expression::Literal(naga::Literal::I32(v))) => f64::from(*v),
                    Some(naga::Expression::Literal(naga::Literal::F32(v))) => f64::from(*v),
                    Some(naga::Expression::Literal(naga::Literal::Bool(v))) => f64::from(u8::from(*v)),
                    other => panic!("{}: unexpected override default {other:?}", s.file),
                };
                (o.name.clone().unwrap(), v)
            })
            .collect();
        assert_eq!(mo, to.iter().map(|(n, _, v)| (n.clone(), *v)).collect::<Vec<_>>(), "{}: module overrides", s.file);
        // Entry points and workgroup sizes (after baking the defaults).
        let he: Vec<(String, [String; 3])> = h
            .iter()
            .filter_map(|l| l.strip_prefix("entry "))
            .map(|l| {
                let (name, wg) = l.split_once(" @workgroup_size(").unwrap();
                let wg: Vec<String> = wg.trim_end_matches(')').split(", ").map(String::from).collect();
                (name.to_string(), [wg[0].clone(), wg[1].clone(), wg[2].clone()])
            })
            .collect();
        let te: Vec<(String, [String; 3])> =
            s.entry_points.iter().map(|e| (e.name.into(), e.workgroup_size.map(String::from))).collect();
        assert_eq!(he, te, "{}: header entry points vs table", s.file);
        // The limits above WebGPU's defaults: each `limit maxNAME >= N`
        // line belongs to the entry point it follows.
        let mut hl: Vec<(String, String, u32)> = Vec::new();
        let mut current = String::new();
        for l in &h {
            if let Some(e) = l.strip_prefix("entry ") {
                current = e.split(' ').next().unwrap().to_string();
            } else if let Some(rest) = l.strip_prefix("limit ").filter(|r| r.starts_with("max") || r.starts_with("min"))
            {
                let (name, n) = rest.split_once(" >= ").unwrap_or_else(|| panic!("{}: bad limit line {l}", s.file));
                let n: u32 = n.split(|c: char| !c.is_ascii_digit()).next().unwrap().parse().unwrap();
                hl.push((current.clone(), name.to_string(), n));
            }
        }
        let tl: Vec<(String, String, u32)> = s
            .entry_points
            .iter()
            .flat_map(|e| e.limits.iter().map(|(n, v)| (e.name.to_string(), n.to_string(), *v)))
            .collect();
        assert_eq!(hl, tl, "{}: header limits vs table", s.file);
        let (special, _) = s.specialise(&[], baseline_capabilities()).unwrap();
        assert_eq!(special.entry_points.len(), s.entry_points.len(), "{}: entry point count", s.file);
        for (e, me) in s.entry_points.iter().zip(&special.entry_points) {
            assert_eq!(me.name, e.name, "{}", s.file);
            let want = e.workgroup_size.map(|w| match s.overrides.iter().find(|o| o.name == w) {
                Some(o) => o.default as u32,
                None => w.parse().unwrap(),
            });
            assert_eq!(me.workgroup_size, want, "{}: {} workgroup size", s.file, e.name);
        }
        // The Params layout: header offsets == the module's struct.
        let hl: Vec<(u32, String, String)> = h
            .iter()
            .filter_map(|l| l.strip_prefix("offset "))
            .map(|l| {
                let (off, rest) = l.split_once(' ').unwrap();
                let (name, rest) = rest.split_once(": ").unwrap();
                let ty = rest.split_whitespace().next().unwrap();
                (off.parse().unwrap(), name.trim().to_string(), ty.to_string())
            })
            .collect();
        let (members, span) = module
            .types
            .iter()
            .find_map(|(_, t)| match (&t.name, &t.inner) {
                (Some(n), naga::TypeInner::Struct { members, span }) if n == "Params" => Some((members.clone(), *span)),
                _ => None,
            })
            .expect("a Params struct");
        let scalar = |ty: naga::Handle<naga::Type>| match module.types[ty].inner {
            naga::TypeInner::Scalar(sc) => match (sc.kind, sc.width) {
                (naga::ScalarKind::Uint, 4) => "u32",
                (naga::ScalarKind::Sint, 4) => "i32",
                (naga::ScalarKind::Float, 4) => "f32",
                _ => "other",
            },
            _ => "other",
        };
        let ml: Vec<(u32, String, String)> =
            members.iter().map(|m| (m.offset, m.name.clone().unwrap(), scalar(m.ty).to_string())).collect();
        assert_eq!(hl, ml, "{}: header layout vs module", s.file);
        assert_eq!(span, s.params_size, "{}: Params size", s.file);
        let stated =
            h.iter().any(|l| l.starts_with("struct Params") && l.contains(&format!(" {} bytes", s.params_size)));
        assert!(stated, "{}: the header states the Params size", s.file);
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
