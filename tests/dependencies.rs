//! The library a crate user adds pulls none of the command's crates, and its
//! layers stand on the ones below.

use std::process::Command;

/// Crates of the command, the explorer, the report and the bench.
const APP_CRATES: &[&str] = &[
    "clap",
    "indicatif",
    "ctrlc",
    "glob",
    "toml",
    "plotters",
    "ab_glyph",
    "rustfft",
    "eframe",
    "egui",
    "fast_image_resize",
];

#[test]
fn the_library_depends_on_none_of_the_apps_crates() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "-p", "nyquist", "-e", "normal", "--prefix", "none", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run cargo tree");
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && tree.contains("wgpu"),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let names: Vec<&str> = tree.lines().filter_map(|l| l.split_whitespace().next()).collect();
    let found: Vec<&&str> = APP_CRATES.iter().filter(|c| names.contains(c)).collect();
    assert!(found.is_empty(), "the library pulls {found:?}");
}

/// The layers stand on the ones below: no two sibling modules of the
/// library, the command or the Python module name each other
/// (`scripts/module_cycles.py` says how it reads a path).
#[test]
fn no_module_names_a_module_that_names_it_back() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = Command::new("python3")
        .args(["scripts/module_cycles.py", "src", "app/src", "python/src"])
        .current_dir(root)
        .output()
        .expect("run python3 scripts/module_cycles.py");
    let report = String::from_utf8_lossy(&out.stdout);
    assert!(report.contains("src: ") && report.contains("dependencies between sibling modules"), "no report: {report}");
    assert!(out.status.success(), "module cycles:\n{report}{}", String::from_utf8_lossy(&out.stderr));
}
