//! The shipped WGSL in `shaders/` is generated from `shaders/src/`: shared
//! snippets (`shaders/src/common/`) are included once, and repeated lines
//! are unrolled, so that each shipped file stands alone for engines that
//! copy it. This test is the generator: it fails when a shipped file is
//! stale, and `make shaders` (`NYQUIST_WRITE_SHADERS=1`) rewrites them.
//!
//! Directives, each on a line of its own:
//! * `// #include NAME`: the text of `shaders/src/common/NAME`;
//! * `// #for V in A..B` … `// #end`: the lines between, once for each
//!   integer V from A to B - 1, with each `{{V}}` replaced by it (or
//!   `{{V+N}}`, `{{V-N}}`, `{{V*N}}`, `{{V/N}}`, `{{V%N}}` by that value);
//! * `// #generated`: a line saying where the file comes from.
//!
//! From the shipped files it also writes `src/shaders/generated.rs`: the
//! shader table, each shader's `Params` uniform as a `#[repr(C)]` struct,
//! its overrides as a typed struct with their ranges, and an enum for each
//! override whose values the WGSL names (`const EDGE_CLAMP: u32 = 1u;`).
//! The header comment is the source of the words and ranges, naga's
//! reflection of the module the source of the facts, and the generator
//! stops where the two disagree.

use std::path::{Path, PathBuf};

use crate::shader_gen;
use crate::shader_gen::expand::expand;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn sources() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("shaders/src"))
        .expect("shaders/src exists")
        .map(|e| e.expect("a readable entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "wgsl"))
        .collect();
    v.sort();
    v
}

fn generate(path: &Path) -> String {
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    let src = std::fs::read_to_string(path).unwrap();
    let common = root().join("shaders/src/common");
    let snippet = |n: &str| std::fs::read_to_string(common.join(n)).map_err(|e| format!("{name}: snippet {n}: {e}"));
    expand(&name, &src, &snippet).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn shipped_shaders_are_generated_from_their_sources() {
    let write = std::env::var_os("NYQUIST_WRITE_SHADERS").is_some();
    let mut stale = Vec::new();
    let mut keep = |path: PathBuf, text: &str| {
        if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
            if write {
                std::fs::write(&path, text).unwrap();
            } else {
                stale.push(path.display().to_string());
            }
        }
    };
    let sources = sources();
    assert!(sources.len() >= 5, "shaders/src holds every shader's source");
    let mut described = Vec::new();
    for path in &sources {
        let text = generate(path);
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        described.push(shader_gen::describe::describe(&stem, &text).unwrap_or_else(|e| panic!("{e}")));
        keep(root().join("shaders").join(path.file_name().unwrap()), &text);
    }
    let rust = shader_gen::emit::emit(&described).unwrap_or_else(|e| panic!("{e}"));
    keep(root().join("src/shaders/generated.rs"), &rust);
    assert!(stale.is_empty(), "stale generated files (run `make shaders`): {}", stale.join(", "));
    // Every shipped shader has a source: none is edited by hand.
    for e in std::fs::read_dir(root().join("shaders")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|e| e == "wgsl") {
            assert!(root().join("shaders/src").join(p.file_name().unwrap()).exists(), "{} has no source", p.display());
        }
    }
}

#[test]
fn generator_includes_unrolls_and_refuses_bad_directives() {
    let snippet = |n: &str| if n == "a.wgsl" { Ok("fn a() {}\n".to_string()) } else { Err(format!("no {n}")) };
    let src = "// #generated\n// #include a.wgsl\n// #for i in 0..3\nlet x{{i}} = w{{i/2}}[{{i%2}}] + {{i+1}};\n// #end\nend\n";
    let out = expand("t", src, &snippet).unwrap();
    assert_eq!(
        out,
        "// Generated from shaders/src/t by `make shaders`: edit that file, not this one.\n\
         fn a() {}\nlet x0 = w0[0] + 1;\nlet x1 = w0[1] + 2;\nlet x2 = w1[0] + 3;\nend\n"
    );
    assert!(expand("t", "// #for i in 0..2\n{{j}}\n// #end\n", &snippet).is_err());
    assert!(expand("t", "// #for i in 0..2\n{{i^2}}\n// #end\n", &snippet).is_err());
    assert!(expand("t", "// #include b.wgsl\n", &snippet).is_err());
    assert!(expand("t", "// #for i in 0..2\nx\n", &snippet).is_err());
    assert!(expand("t", "// #for i in 0..2\n// #for j in 0..2\n// #end\n// #end\n", &snippet).is_err());
    assert!(expand("t", "// #unroll\n", &snippet).is_err());
}

#[test]
fn generator_stops_where_a_header_and_its_module_disagree() {
    let path = |n: &str| root().join("shaders/src").join(n);
    let sq = generate(&path("sq_error.wgsl"));
    shader_gen::describe::describe("sq_error", &sq).unwrap();
    let cases = [
        ("a Params offset", sq.replace("//   offset 4 groups: u32", "//   offset 8 groups: u32")),
        ("a Params size", sq.replace("(uniform, 16 bytes)", "(uniform, 32 bytes)")),
        (
            "a binding",
            sq.replace(
                "//   @group(0) @binding(2) var<storage, read> b:",
                "//   @group(0) @binding(5) var<storage, read> b:",
            ),
        ),
        (
            "a workgroup size",
            sq.replace("//   entry sum_sq @workgroup_size(64, 1, 1)", "//   entry sum_sq @workgroup_size(32, 1, 1)"),
        ),
    ];
    for (what, text) in &cases {
        assert_ne!(text, &sq, "{what}: the case edits the header");
        assert!(shader_gen::describe::describe("sq_error", text).is_err(), "{what} that differs is refused");
    }
    let zp = generate(&path("zoneplate.wgsl"));
    shader_gen::describe::describe("zoneplate", &zp).unwrap();
    let cases = [
        (
            "an override range",
            zp.replace("override FILTER: u32 = 0u   range 0..=8", "override FILTER: u32 = 0u   range 0..=9"),
        ),
        ("an override default", zp.replace("override PATTERN: u32 = 1u  range", "override PATTERN: u32 = 2u  range")),
        ("a missing named value", zp.replace("const FILTER_SINC: u32 = 4u;", "")),
        ("a repeated named value", zp.replace("const WINDOW_WELCH: u32 = 5u;", "const WINDOW_WELCH: u32 = 4u;")),
    ];
    for (what, text) in &cases {
        assert_ne!(text, &zp, "{what}: the case edits the shader");
        assert!(shader_gen::describe::describe("zoneplate", text).is_err(), "{what} is refused");
    }
}
