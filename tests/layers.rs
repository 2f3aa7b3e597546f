//! The library's import graph points downwards: every module of `src/` (packages: a file
//! or a directory under `src/`) uses only modules of lower layers, and the graph has no
//! cycle, neither between packages nor between files (`no_file_imports_in_a_circle`). An edge is any `crate::module` path in code (comments, doc links and
//! `#[cfg(test)]` sections are not code); `pub use` re-exports of a package's own children
//! are its façade, not an edge. The binary (`main.rs`, `cli/`) sits on top and uses the
//! library as `mmp::`, so it is not part of this graph.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;

/// Bottom to top; a package may use packages of strictly lower layers only.
const LAYERS: &[&[&str]] = &[
    &["names", "resources", "rng", "render", "mem"],
    &["mdp"],
    &["plan"],
    &["learn"],
    &["data", "report"],
    &["io"],
    &["model", "eval"],
    &["select", "synth", "roads"],
    &["train"],
    &["nav", "objectworld", "highway"],
];

fn layer_of(package: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&package))
}

/// Code lines of a source file: no comments, nothing after the first `#[cfg(test)]`.
fn code_of(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// The packages a file's code names as `crate::name` or inside `use crate::{name, …}`.
fn packages_used(code: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + "crate::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            // use crate::{a::X, b, c::{…}}: the first identifier of each top-level item
            let mut depth = 0usize;
            let mut item_start = true;
            for (k, ch) in group.char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && (c.is_ascii_alphabetic() || c == '_') => {
                        out.insert(ident(&group[k..]));
                        item_start = false;
                    }
                    _ => {}
                }
            }
        } else {
            let name = ident(after);
            if !name.is_empty() {
                out.insert(name);
            }
        }
        rest = &rest[i + "crate::".len()..];
    }
    out
}

fn package_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap();
    let first = rel
        .components()
        .next()
        .unwrap()
        .as_os_str()
        .to_string_lossy();
    first.trim_end_matches(".rs").to_string()
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn import_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let package = package_of(&src, &file);
        if ["lib", "main", "cli"].contains(&package.as_str()) {
            continue;
        }
        let code = code_of(&fs::read_to_string(&file).unwrap());
        let used = packages_used(&code);
        let entry = graph.entry(package.clone()).or_default();
        for u in used {
            if u != package && u != "self" && u != "super" {
                entry.insert(u);
            }
        }
    }
    graph
}

#[test]
fn every_import_points_to_a_lower_layer() {
    let graph = import_graph();
    let mut wrong = Vec::new();
    for (from, tos) in &graph {
        let Some(lf) = layer_of(from) else {
            wrong.push(format!("{from}: not in LAYERS (add it where it belongs)"));
            continue;
        };
        for to in tos {
            match layer_of(to) {
                Some(lt) if lt < lf => {}
                Some(lt) => wrong.push(format!("{from} (layer {lf}) uses {to} (layer {lt})")),
                None => wrong.push(format!("{from} uses {to}, which is not in LAYERS")),
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "upward or unknown imports:\n{}",
        wrong.join("\n")
    );
    // the layers are a strict order, so there is no cycle; check it directly all the same
    let mut state: BTreeMap<&str, u8> = BTreeMap::new();
    fn visit<'a>(
        v: &'a str,
        g: &'a BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<&'a str, u8>,
        stack: &mut Vec<&'a str>,
    ) {
        match state.get(v) {
            Some(1) => panic!("import cycle: {} → {v}", stack.join(" → ")),
            Some(_) => return,
            None => {}
        }
        state.insert(v, 1);
        stack.push(v);
        for w in g.get(v).into_iter().flatten() {
            visit(w, g, state, stack);
        }
        stack.pop();
        state.insert(v, 2);
    }
    for v in graph.keys() {
        visit(v, &graph, &mut state, &mut Vec::new());
    }
}

#[test]
fn the_graph_reader_sees_what_it_must() {
    // the reader itself, on text whose imports are known
    let code = code_of(
        "use crate::data::X;\nuse crate::{plan::{A, B}, learn, model::M};\n\
         // crate::nav in a comment\n/// [`crate::train`] in a doc link\n\
         fn f() { crate::eval::evaluate(); }\n#[cfg(test)]\nmod tests { use crate::cli; }",
    );
    let used: Vec<String> = packages_used(&code).into_iter().collect();
    assert_eq!(used, ["data", "eval", "learn", "model", "plan"]);
    // and the real graph has the edges everyone knows of
    let graph = import_graph();
    assert!(graph["train"].contains("learn") && graph["learn"].contains("plan"));
    assert!(graph["select"].contains("eval"), "{:?}", graph["select"]);
}

#[test]
fn library_text_speaks_of_options_not_flags() {
    // Errors and advice of the library name options by their field (`lambda`, `horizon`);
    // the command line renders them as flags (`cli::words`), Python as keyword arguments.
    // So no string literal of the library may contain a `--flag`.
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut found = Vec::new();
    for file in files {
        let package = package_of(&src, &file);
        if ["main", "cli"].contains(&package.as_str()) {
            continue;
        }
        for (n, line) in code_of(&fs::read_to_string(&file).unwrap())
            .lines()
            .enumerate()
        {
            // inside a string literal: an odd number of quotes before the flag
            let mut quotes = 0;
            let bytes = line.as_bytes();
            for (i, &b) in bytes.iter().enumerate() {
                if b == b'"' && (i == 0 || bytes[i - 1] != b'\\') {
                    quotes += 1;
                }
                if quotes % 2 == 1
                    && bytes[i..].starts_with(b"--")
                    && bytes.get(i + 2).is_some_and(|c| c.is_ascii_lowercase())
                {
                    found.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
                    break;
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "flags in library text:\n{}",
        found.join("\n")
    );
}

/// The module of a file: `train/learner/bundle.rs` → `train::learner::bundle`,
/// `train/mod.rs` → `train`.
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .filter(|c| c != "mod")
        .collect();
    parts.join("::")
}

/// Every path a file's code starts with `crate::` or `super::`, made absolute (from the
/// crate root) and with `use` groups expanded: `use super::{a::X, b}` in `train::run` gives
/// `train::a::X` and `train::b`.
fn paths_used(code: &str, module: &str) -> Vec<Vec<String>> {
    fn ident(s: &str) -> &str {
        let n = s
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(s.len());
        &s[..n]
    }
    /// Parses `a::b::{c, d::e}` at `s` into the paths it names, prefixed by `prefix`.
    fn tree(s: &str, prefix: Vec<String>, out: &mut Vec<Vec<String>>) -> usize {
        let mut path = prefix;
        let mut i = 0;
        loop {
            let rest = &s[i..];
            if let Some(group) = rest.strip_prefix('{') {
                i += 1;
                let mut consumed = 0;
                loop {
                    let g = &group[consumed..];
                    let skip = g.len() - g.trim_start().len();
                    consumed += skip;
                    let g = &group[consumed..];
                    if g.starts_with('}') || g.is_empty() {
                        return i + consumed + 1;
                    }
                    consumed += tree(g, path.clone(), out);
                    let g = &group[consumed..];
                    let skip = g.len() - g.trim_start().len();
                    consumed += skip;
                    if group[consumed..].starts_with(',') {
                        consumed += 1;
                    }
                }
            }
            let name = ident(rest);
            if name.is_empty() {
                out.push(path);
                return i + rest.len().min(1);
            }
            path.push(name.to_string());
            i += name.len();
            if s[i..].starts_with("::") {
                i += 2;
            } else {
                out.push(path);
                return i;
            }
        }
    }
    // what `super` means here: the parent of this module
    let mut parent: Vec<String> = module.split("::").map(str::to_string).collect();
    parent.pop();
    let mut out = Vec::new();
    for (head, base) in [("crate::", Vec::new()), ("super::", parent)] {
        let mut at = 0;
        while let Some(k) = code[at..].find(head) {
            let start = at + k;
            let before = code[..start].chars().last();
            at = start + head.len();
            if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
                continue; // `mmp::crate…`, `self::super…`: not ours
            }
            tree(&code[at..], base.clone(), &mut out);
        }
    }
    out
}

/// The file-level import graph: module → modules its code names (a path's longest prefix
/// that is a module of `src/`). A `mod.rs` re-exporting its children is their façade: a
/// child naming `super::X` depends on the façade, not on the sibling behind it.
fn file_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let modules: BTreeMap<String, std::path::PathBuf> = files
        .iter()
        .map(|f| (module_of(&src, f), f.clone()))
        .filter(|(m, _)| !["lib", "main"].contains(&m.as_str()) && !m.starts_with("cli"))
        .collect();
    let mut graph = BTreeMap::new();
    for (module, file) in &modules {
        let code = code_of(&fs::read_to_string(file).unwrap());
        let mut uses = BTreeSet::new();
        for path in paths_used(&code, module) {
            let target = (1..=path.len())
                .rev()
                .map(|k| path[..k].join("::"))
                .find(|m| modules.contains_key(m));
            if let Some(t) = target {
                if &t != module {
                    uses.insert(t);
                }
            }
        }
        graph.insert(module.clone(), uses);
    }
    graph
}

#[test]
fn no_file_imports_in_a_circle() {
    let graph = file_graph();
    assert!(graph.len() > 60, "{} modules", graph.len());
    // a known edge and a known façade edge, so that the reader is seen to work
    assert!(graph["train::learner::bundle"].contains("learn::bundle"));
    assert!(
        graph["train::latent"].contains("train"),
        "{:?}",
        graph["train::latent"]
    );
    let mut state: BTreeMap<&str, u8> = BTreeMap::new();
    let mut cycles = Vec::new();
    fn visit<'a>(
        v: &'a str,
        g: &'a BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<&'a str, u8>,
        stack: &mut Vec<&'a str>,
        cycles: &mut Vec<String>,
    ) {
        match state.get(v) {
            Some(1) => {
                let from = stack.iter().position(|s| *s == v).unwrap_or(0);
                cycles.push(format!("{} → {v}", stack[from..].join(" → ")));
                return;
            }
            Some(_) => return,
            None => {}
        }
        state.insert(v, 1);
        stack.push(v);
        for w in g.get(v).into_iter().flatten() {
            visit(w, g, state, stack, cycles);
        }
        stack.pop();
        state.insert(v, 2);
    }
    for v in graph.keys() {
        visit(v, &graph, &mut state, &mut Vec::new(), &mut cycles);
    }
    assert!(
        cycles.is_empty(),
        "file-level import cycles:\n{}",
        cycles.join("\n")
    );
}

#[test]
fn the_path_reader_expands_groups_and_super() {
    let code = "use super::{a::X, b::{c, d::E}};\nuse crate::learn::Fit;\nfn f() { super::g::h(); mmp::crate_x(); }";
    let got: Vec<String> = paths_used(code, "train::run")
        .into_iter()
        .map(|p| p.join("::"))
        .collect();
    assert_eq!(
        got,
        [
            "learn::Fit",
            "train::a::X",
            "train::b::c",
            "train::b::d::E",
            "train::g::h"
        ]
    );
}
