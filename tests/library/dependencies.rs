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

/// Each package of `cargo tree` (`name vX.Y.Z|features`) for one selection
/// of the workspace: a package built for the host (build scripts, proc
/// macros) and for the target has a line for each.
fn features(selection: &[&str]) -> std::collections::BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["tree", "-e", "normal,build,dev", "--format", "{p}|{f}", "--prefix", "none", "--no-dedupe", "--offline"])
        .args(selection)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run cargo tree");
    assert!(out.status.success(), "cargo tree failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| {
            let (p, f) = l.split_once('|')?;
            Some(format!("{}|{}", p.split(" (").next()?, f.trim_end_matches(" (*)")))
        })
        .collect()
}

/// `make python` (maturin, the module alone) compiles every dependency with
/// the features `cargo test` (the whole workspace) compiled it with, so it
/// reuses those builds instead of compiling wgpu, naga and image again.
#[test]
fn the_python_module_alone_asks_its_dependencies_for_the_workspaces_features() {
    // The default selection is what a plain `cargo test` builds: all
    // three packages (without `default-members`, the root package alone).
    let workspace = features(&[]);
    for member in ["nyquist ", "nyquist-cli ", "nyquist-python "] {
        assert!(workspace.iter().any(|l| l.starts_with(member)), "cargo test does not build {member}");
    }
    let module = features(&["-p", "nyquist-python"]);
    assert!(module.iter().any(|l| l.starts_with("nyquist-python ")) && module.len() > 50, "{module:?}");
    let differ: Vec<&String> = module.difference(&workspace).collect();
    assert!(differ.is_empty(), "features the module alone gets (set them in python/Cargo.toml):\n{differ:#?}");
}
