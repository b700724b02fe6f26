//! The WGSL directives: `// #include`, `// #for` … `// #end` and
//! `// #generated` (the list is in `tests/library/shader_sources.rs`).

/// Expands the directives of `src` (the file `name`), reading snippets
/// with `snippet`.
pub fn expand(name: &str, src: &str, snippet: &dyn Fn(&str) -> Result<String, String>) -> Result<String, String> {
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
