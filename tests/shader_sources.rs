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

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Expands the directives of `src` (the file `name`), reading snippets
/// with `snippet`.
fn expand(name: &str, src: &str, snippet: &dyn Fn(&str) -> Result<String, String>) -> Result<String, String> {
    let mut out = String::new();
    let lines: Vec<&str> = src.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let t = line.trim();
        if let Some(rest) = t.strip_prefix("// #include ") {
            let text = snippet(rest.trim())?;
            if text.contains("// #") {
                return Err(format!("{name}: snippet {rest} has directives of its own"));
            }
            out.push_str(&text);
            if !text.ends_with('\n') {
                out.push('\n');
            }
        } else if let Some(rest) = t.strip_prefix("// #for ") {
            let (var, range) =
                rest.split_once(" in ").ok_or_else(|| format!("{name}:{}: expected `// #for V in A..B`", i + 1))?;
            let (a, b) =
                range.trim().split_once("..").ok_or_else(|| format!("{name}:{}: expected a range A..B", i + 1))?;
            let parse = |s: &str| s.trim().parse::<i64>().map_err(|e| format!("{name}:{}: {s}: {e}", i + 1));
            let (a, b) = (parse(a)?, parse(b)?);
            let end = lines[i + 1..]
                .iter()
                .position(|l| l.trim() == "// #end")
                .ok_or_else(|| format!("{name}:{}: `// #for` without `// #end`", i + 1))?;
            let body = &lines[i + 1..i + 1 + end];
            if body.iter().any(|l| l.trim().starts_with("// #for")) {
                return Err(format!("{name}:{}: nested `// #for`", i + 1));
            }
            for v in a..b {
                for (k, l) in body.iter().enumerate() {
                    out.push_str(&substitute(l, var.trim(), v).map_err(|e| format!("{name}:{}: {e}", i + 2 + k))?);
                    out.push('\n');
                }
            }
            i += end + 1;
        } else if t == "// #generated" {
            out.push_str(&format!(
                "// Generated from shaders/src/{name} by `make shaders`: edit that file, not this one.\n"
            ));
        } else if t.starts_with("// #") {
            return Err(format!("{name}:{}: unknown directive `{t}`", i + 1));
        } else {
            out.push_str(line);
            out.push('\n');
        }
        i += 1;
    }
    Ok(out)
}

/// `line` with each `{{EXPR}}` replaced by its value for `var` = `v`.
fn substitute(line: &str, var: &str, v: i64) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = line;
    while let Some(at) = rest.find("{{") {
        out.push_str(&rest[..at]);
        let end = rest[at..].find("}}").ok_or_else(|| format!("unclosed {{{{ in `{line}`"))?;
        let expr = rest[at + 2..at + end].replace(' ', "");
        let tail = expr.strip_prefix(var).ok_or_else(|| format!("`{expr}` does not start with {var}"))?;
        let value = if tail.is_empty() {
            v
        } else {
            let (op, n) = tail.split_at(1);
            let n: i64 = n.parse().map_err(|e| format!("`{expr}`: {e}"))?;
            match op {
                "+" => v + n,
                "-" => v - n,
                "*" => v * n,
                "/" if n != 0 => v / n,
                "%" if n != 0 => v % n,
                _ => return Err(format!("`{expr}`: expected {var}, or {var} then one of + - * / % and an integer")),
            }
        };
        out.push_str(&value.to_string());
        rest = &rest[at + end + 2..];
    }
    out.push_str(rest);
    Ok(out)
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
    let sources = sources();
    assert!(sources.len() >= 5, "shaders/src holds every shader's source");
    for path in &sources {
        let shipped = root().join("shaders").join(path.file_name().unwrap());
        let text = generate(path);
        if std::fs::read_to_string(&shipped).ok().as_deref() != Some(text.as_str()) {
            if write {
                std::fs::write(&shipped, &text).unwrap();
            } else {
                stale.push(shipped.display().to_string());
            }
        }
    }
    assert!(stale.is_empty(), "stale generated shaders (run `make shaders`): {}", stale.join(", "));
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
