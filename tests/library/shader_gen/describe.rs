//! What the generator knows of one shader: its header comment (the words
//! and ranges an engine reads), checked against naga's reflection of the
//! expanded module (the facts), so that neither can drift from the other.

use naga::{Expression, Literal, ScalarKind, TypeInner};

/// An entry point as the header writes it.
#[derive(Debug, PartialEq)]
pub struct Entry {
    pub name: String,
    /// `@workgroup_size` per axis: a number or an override's name.
    pub size: [String; 3],
    /// `limit NAME >= N` lines under the entry.
    pub limits: Vec<(String, u32)>,
}

/// A resource binding.
#[derive(Debug, PartialEq)]
pub struct Bind {
    pub group: u32,
    pub binding: u32,
    /// The declaration after `@binding(n)`.
    pub decl: String,
}

/// A pipeline-overridable constant.
#[derive(Debug)]
pub struct Over {
    pub name: String,
    /// `u32`, `i32`, `f32` or `bool`.
    pub ty: String,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    /// The header's description, line by line.
    pub doc: Vec<String>,
}

/// A member of the `Params` uniform.
#[derive(Debug)]
pub struct Field {
    pub offset: u32,
    pub name: String,
    pub ty: String,
    pub doc: String,
}

/// A named value of an override (`const EDGE_CLAMP: u32 = 1u;`).
#[derive(Debug, Clone, PartialEq)]
pub struct Code {
    /// The constant's name.
    pub constant: String,
    pub value: u32,
}

/// One shader, described.
#[derive(Debug)]
pub struct Shader {
    /// The file stem (`resample_image`).
    pub name: String,
    /// What it does: the header's first sentence.
    pub about: String,
    pub entries: Vec<Entry>,
    pub binds: Vec<Bind>,
    pub overrides: Vec<Over>,
    /// `Params` size in bytes, and its members.
    pub params: (u32, Vec<Field>),
    /// For each override with named values: (override, its values).
    pub codes: Vec<(String, Vec<Code>)>,
}

/// A header line: its indentation after `//`, and its text.
fn header(src: &str) -> Vec<(usize, &str)> {
    src.lines()
        .take_while(|l| l.starts_with("//"))
        .map(|l| {
            let t = l.trim_start_matches('/');
            let text = t.trim_start();
            (t.len() - text.len(), text.trim_end())
        })
        .collect()
}

fn number(s: &str) -> Result<f64, String> {
    match s {
        "true" => Ok(1.0),
        "false" => Ok(0.0),
        n => n.trim_end_matches('u').trim_end_matches('i').parse().map_err(|_| format!("`{s}` is not a number")),
    }
}

/// Reads the header of `src` (an expanded shader) and checks it against
/// the module naga parses from it.
pub fn describe(name: &str, src: &str) -> Result<Shader, String> {
    let fail = |what: String| format!("shaders/{name}.wgsl: {what}");
    let h = header(src);
    // About: the text before the licence line, without the file name.
    let mut about: Vec<&str> = h.iter().take_while(|(_, t)| !t.starts_with("SPDX")).map(|(_, t)| *t).collect();
    let first = about.first().copied().unwrap_or_default();
    let prefix = format!("{name}.wgsl: ");
    about[0] = first.strip_prefix(&prefix).ok_or_else(|| fail(format!("the header starts `// {prefix}`")))?;
    let about = about.join(" ").trim_end_matches('.').to_string();

    let mut entries: Vec<Entry> = Vec::new();
    let mut binds = Vec::new();
    let mut overrides: Vec<Over> = Vec::new();
    let mut fields = Vec::new();
    let mut size = None;
    let mut i = 0;
    while i < h.len() {
        let (indent, t) = h[i];
        if let Some(rest) = t.strip_prefix("entry ") {
            let (n, wg) = rest.split_once(" @workgroup_size(").ok_or_else(|| fail(format!("bad entry line `{t}`")))?;
            let wg: Vec<String> = wg.trim_end_matches(')').split(", ").map(String::from).collect();
            let size: [String; 3] = wg.try_into().map_err(|_| fail(format!("`{t}`: three workgroup sizes")))?;
            entries.push(Entry { name: n.to_string(), size, limits: Vec::new() });
        } else if let Some(rest) = t.strip_prefix("limit ").filter(|r| r.starts_with("max") || r.starts_with("min")) {
            let (n, v) = rest.split_once(" >= ").ok_or_else(|| fail(format!("bad limit line `{t}`")))?;
            let v: u32 =
                v.split(|c: char| !c.is_ascii_digit()).next().unwrap_or("").parse().map_err(|_| fail(t.into()))?;
            let e = entries.last_mut().ok_or_else(|| fail(format!("`{t}` before any entry")))?;
            e.limits.push((n.to_string(), v));
        } else if let Some(rest) = t.strip_prefix("@group(") {
            let (g, rest) = rest.split_once(") @binding(").ok_or_else(|| fail(format!("bad binding `{t}`")))?;
            let (b, decl) = rest.split_once(") ").ok_or_else(|| fail(format!("bad binding `{t}`")))?;
            let (group, binding) = (g.parse().map_err(|_| fail(t.into()))?, b.parse().map_err(|_| fail(t.into()))?);
            binds.push(Bind { group, binding, decl: decl.trim().to_string() });
        } else if let Some(rest) = t.strip_prefix("override ") {
            // `override NAMES: TY = DEFAULT  range MIN..=MAX: description`,
            // the description going on in the deeper-indented lines below.
            let bad = || fail(format!("expected `override NAME: TYPE = DEFAULT range MIN..=MAX: what`, got `{t}`"));
            let (names, rest) = rest.split_once(": ").ok_or_else(bad)?;
            let (ty, rest) = rest.split_once(" = ").ok_or_else(bad)?;
            let (default, rest) = rest.trim().split_once(' ').ok_or_else(bad)?;
            let rest = rest.trim().strip_prefix("range ").ok_or_else(bad)?;
            let (range, what) = rest.split_once(':').ok_or_else(bad)?;
            let (lo, hi) = range.split_once("..=").ok_or_else(bad)?;
            let mut doc = vec![what.trim().to_string()];
            while i + 1 < h.len() && h[i + 1].0 > indent && !h[i + 1].1.is_empty() {
                i += 1;
                doc.push(h[i].1.to_string());
            }
            for n in names.split(", ") {
                overrides.push(Over {
                    name: n.to_string(),
                    ty: ty.to_string(),
                    default: number(default).map_err(&fail)?,
                    min: number(lo).map_err(&fail)?,
                    max: number(hi).map_err(&fail)?,
                    doc: doc.clone(),
                });
            }
        } else if let Some(rest) = t.strip_prefix("struct Params (uniform, ") {
            let n = rest.strip_suffix(" bytes):").ok_or_else(|| fail(format!("expected `{t}` to end ` bytes):`")))?;
            size = Some(n.parse::<u32>().map_err(|_| fail(t.into()))?);
        } else if let Some(rest) = t.strip_prefix("offset ") {
            let bad = || fail(format!("expected `offset N name: type  what`, got `{t}`"));
            let (off, rest) = rest.split_once(' ').ok_or_else(bad)?;
            let (n, rest) = rest.split_once(": ").ok_or_else(bad)?;
            let (ty, doc) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
            let offset = off.parse().map_err(|_| bad())?;
            fields.push(Field { offset, name: n.trim().into(), ty: ty.into(), doc: doc.trim().into() });
        }
        i += 1;
    }
    let size = size.ok_or_else(|| fail("the header has no `struct Params (uniform, N bytes):`".into()))?;

    let module = naga::front::wgsl::parse_str(src).map_err(|e| fail(e.emit_to_string(src)))?;
    check_entries(&module, &entries, &overrides).map_err(&fail)?;
    check_binds(&module, src, &binds).map_err(&fail)?;
    check_overrides(&module, &overrides).map_err(&fail)?;
    check_params(&module, size, &fields).map_err(&fail)?;
    let codes = codes(&module, &overrides).map_err(&fail)?;
    Ok(Shader { name: name.into(), about, entries, binds, overrides, params: (size, fields), codes })
}

fn check_entries(m: &naga::Module, entries: &[Entry], overrides: &[Over]) -> Result<(), String> {
    let names: Vec<&str> = m.entry_points.iter().map(|e| e.name.as_str()).collect();
    let header: Vec<&str> = entries.iter().map(|e| e.name.as_str()).collect();
    if names != header {
        return Err(format!("header entry points {header:?}, module {names:?}"));
    }
    for (e, me) in entries.iter().zip(&m.entry_points) {
        for axis in 0..3 {
            let by_override = me.workgroup_size_overrides.and_then(|o| o[axis]).map(|x| &m.global_expressions[x]);
            let module = match by_override {
                Some(Expression::Override(o)) => m.overrides[*o].name.clone().unwrap_or_default(),
                Some(other) => return Err(format!("{}: workgroup size {other:?}", e.name)),
                None => me.workgroup_size[axis].to_string(),
            };
            if module != e.size[axis] {
                return Err(format!("{}: header workgroup size {:?}, module {module} on axis {axis}", e.name, e.size));
            }
            if module.parse::<u32>().is_err() && !overrides.iter().any(|o| o.name == module) {
                return Err(format!("{}: workgroup size {module} is no override", e.name));
            }
        }
    }
    Ok(())
}

fn check_binds(m: &naga::Module, src: &str, binds: &[Bind]) -> Result<(), String> {
    let mut module: Vec<(u32, u32, String)> = m
        .global_variables
        .iter()
        .filter_map(|(_, v)| v.binding.as_ref().map(|b| (b.group, b.binding, v.name.clone().unwrap_or_default())))
        .collect();
    module.sort();
    let header: Vec<(u32, u32, String)> = binds
        .iter()
        .map(|b| {
            // `var<...> name: type`: the word before the first ": ".
            let name = b.decl.split(": ").next().unwrap_or("").rsplit(' ').next().unwrap_or("");
            (b.group, b.binding, name.to_string())
        })
        .collect();
    if module != header {
        return Err(format!("header bindings {header:?}, module {module:?}"));
    }
    for b in binds {
        let line = format!("@group({}) @binding({}) {};", b.group, b.binding, b.decl);
        if !src.lines().any(|l| l.trim() == line) {
            return Err(format!("no declaration `{line}` as the header writes it"));
        }
    }
    Ok(())
}

fn scalar(m: &naga::Module, ty: naga::Handle<naga::Type>) -> &'static str {
    match m.types[ty].inner {
        TypeInner::Scalar(s) => match (s.kind, s.width) {
            (ScalarKind::Uint, 4) => "u32",
            (ScalarKind::Sint, 4) => "i32",
            (ScalarKind::Float, 4) => "f32",
            (ScalarKind::Bool, _) => "bool",
            _ => "other",
        },
        _ => "other",
    }
}

fn literal(m: &naga::Module, e: naga::Handle<Expression>) -> Option<f64> {
    match m.global_expressions[e] {
        Expression::Literal(Literal::U32(v)) => Some(f64::from(v)),
        Expression::Literal(Literal::I32(v)) => Some(f64::from(v)),
        Expression::Literal(Literal::F32(v)) => Some(f64::from(v)),
        Expression::Literal(Literal::Bool(v)) => Some(f64::from(u8::from(v))),
        _ => None,
    }
}

fn check_overrides(m: &naga::Module, overrides: &[Over]) -> Result<(), String> {
    let module: Vec<(String, &str, Option<f64>)> = m
        .overrides
        .iter()
        .map(|(_, o)| (o.name.clone().unwrap_or_default(), scalar(m, o.ty), o.init.and_then(|e| literal(m, e))))
        .collect();
    let header: Vec<(String, &str, Option<f64>)> =
        overrides.iter().map(|o| (o.name.clone(), o.ty.as_str(), Some(o.default))).collect();
    if module != header {
        return Err(format!("header overrides (name, type, default) {header:?}, module {module:?}"));
    }
    for o in overrides {
        let whole = |v: f64| o.ty == "f32" || v.fract() == 0.0;
        if !(o.min <= o.default && o.default <= o.max && whole(o.min) && whole(o.max)) {
            return Err(format!("{}: default {} outside its range {}..={}", o.name, o.default, o.min, o.max));
        }
    }
    Ok(())
}

fn check_params(m: &naga::Module, size: u32, fields: &[Field]) -> Result<(), String> {
    let (members, span) = m
        .types
        .iter()
        .find_map(|(_, t)| match (&t.name, &t.inner) {
            (Some(n), TypeInner::Struct { members, span }) if n == "Params" => Some((members, *span)),
            _ => None,
        })
        .ok_or("no struct Params")?;
    let module: Vec<(u32, String, &str)> =
        members.iter().map(|x| (x.offset, x.name.clone().unwrap_or_default(), scalar(m, x.ty))).collect();
    let header: Vec<(u32, String, &str)> = fields.iter().map(|f| (f.offset, f.name.clone(), f.ty.as_str())).collect();
    if module != header {
        return Err(format!("header Params layout {header:?}, module {module:?}"));
    }
    if span != size {
        return Err(format!("the header says Params is {size} bytes, the module {span}"));
    }
    // Four-byte scalars back to back: a `#[repr(C)]` struct of the same
    // fields has the same layout, with no padding for bytemuck to refuse.
    for (k, f) in fields.iter().enumerate() {
        if !matches!(f.ty.as_str(), "u32" | "i32" | "f32") || f.offset != 4 * k as u32 {
            return Err(format!("Params.{}: only u32, i32 and f32 members back to back are generated", f.name));
        }
    }
    if span != 4 * fields.len() as u32 {
        return Err(format!("Params ends in {} bytes of padding: name them", span - 4 * fields.len() as u32));
    }
    Ok(())
}

/// The named values of each override: the module's `u32` constants named
/// `OVERRIDE_VALUE`, which must give each value of the range one name.
fn codes(m: &naga::Module, overrides: &[Over]) -> Result<Vec<(String, Vec<Code>)>, String> {
    let mut out = Vec::new();
    for o in overrides {
        let prefix = format!("{}_", o.name);
        let mut codes: Vec<Code> = m
            .constants
            .iter()
            .filter_map(|(_, c)| {
                let n = c.name.as_deref()?;
                let named =
                    n.strip_prefix(&prefix).is_some_and(|v| !v.is_empty() && !overrides.iter().any(|p| p.name == n));
                named.then(|| (n.to_string(), scalar(m, c.ty), literal(m, c.init)))
            })
            .map(|(constant, ty, v)| match (ty, v) {
                ("u32", Some(v)) => Ok(Code { constant, value: v as u32 }),
                _ => Err(format!("{constant}: a named value of {} is a u32 literal", o.name)),
            })
            .collect::<Result<_, _>>()?;
        if codes.is_empty() {
            continue;
        }
        codes.sort_by_key(|c| c.value);
        let values: Vec<u32> = codes.iter().map(|c| c.value).collect();
        let range: Vec<u32> = (o.min as u32..=o.max as u32).collect();
        if o.ty != "u32" || values != range {
            return Err(format!("{}: its named values {values:?} must be its range {range:?}, once each", o.name));
        }
        out.push((o.name.clone(), codes));
    }
    Ok(out)
}
