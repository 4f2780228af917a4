//! The crate's modules import one way: no top-level module of `rust/` reaches, through
//! `crate::` paths, a module that reaches it back. A circle means something shared lives a
//! floor too high (issue 10, item 2); Rust compiles circles happily, so only a test sees them.
//!
//! The check reads the sources, not the compiler: every `crate::NAME` path (including the
//! names inside `use crate::{a::X, b}`) outside comments is an edge from the file's top-level
//! module to `NAME`. `rust/X.rs` and everything under `rust/X/` are module `X`. The bindings
//! (`rust/python/`) are the top floor — nothing in the core may use them — so they are left
//! out of the graph and checked on their own.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

type Graph = BTreeMap<String, BTreeSet<String>>;

/// The source with comments blanked, so doc links like [`crate::sweep`] are no edges.
/// Strings are kept: a `//` inside a string literal must not hide the rest of the line.
fn strip_comments(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    let mut in_str = false;
    while i < b.len() {
        let c = b[i];
        if in_str {
            out.push(c as char);
            if c == b'\\' && i + 1 < b.len() {
                out.push(b[i + 1] as char);
                i += 2;
                continue;
            }
            if c == b'"' {
                in_str = false;
            }
            i += 1;
        } else if c == b'"' {
            in_str = true;
            out.push('"');
            i += 1;
        } else if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let end = src[i + 2..].find("*/").map_or(b.len(), |e| i + 2 + e + 2);
            out.push(' ');
            i = end;
        } else {
            out.push(c as char);
            i += 1;
        }
    }
    out
}

fn ident_at(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The top-level module names a file refers to through `crate::`.
fn crate_refs(src: &str) -> BTreeSet<String> {
    let code = strip_comments(src);
    let mut refs = BTreeSet::new();
    let mut rest = code.as_str();
    while let Some(pos) = rest.find("crate::") {
        // `dip_crate::x` or `mycrate::x` are not ours.
        let before = rest[..pos].chars().next_back();
        rest = &rest[pos + "crate::".len()..];
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        let tail = rest.trim_start();
        if let Some(group) = tail.strip_prefix('{') {
            // `crate::{a::X, b, c::{..}}`: the first name of each item at depth 0.
            let mut depth = 0usize;
            let mut item_start = true;
            for (k, ch) in group.char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && depth == 0 && (c.is_ascii_alphabetic() || c == '_') => {
                        refs.insert(ident_at(&group[k..]).to_string());
                        item_start = false;
                    }
                    _ => {}
                }
            }
        } else {
            let name = ident_at(tail);
            if !name.is_empty() {
                refs.insert(name.to_string());
            }
        }
    }
    refs
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).expect("read rust/") {
        let path = entry.expect("dir entry").path();
        if path.is_dir() {
            rs_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Top-level module of each file under `root`, and its edges. `lib.rs` is the crate root,
/// not a module; self-references (`crate::model` inside `model`) are no edge.
fn module_graph(root: &Path) -> (Graph, BTreeSet<String>) {
    let mut files = Vec::new();
    rs_files(root, &mut files);
    let mut graph = Graph::new();
    let mut into_bindings = BTreeSet::new();
    for file in files {
        let rel = file.strip_prefix(root).expect("under rust/");
        let first = rel.components().next().expect("non-empty path");
        let first = first.as_os_str().to_str().expect("utf-8 path");
        let module = first.strip_suffix(".rs").unwrap_or(first).to_string();
        if module == "lib" {
            continue;
        }
        let src = fs::read_to_string(&file).expect("read source");
        let refs = crate_refs(&src);
        if module == "python" {
            continue;
        }
        if refs.contains("python") {
            into_bindings.insert(module.clone());
        }
        let edges = graph.entry(module.clone()).or_default();
        for r in refs {
            if r != module && r != "python" {
                edges.insert(r);
            }
        }
    }
    // Re-exports at the root (`crate::Error`, `crate::Result`) are names, not modules.
    let modules: BTreeSet<String> = graph.keys().cloned().collect();
    for edges in graph.values_mut() {
        edges.retain(|e| modules.contains(e));
    }
    (graph, into_bindings)
}

/// A circle of the graph, as `a -> b -> ... -> a`, if there is one (depth-first search).
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    #[derive(Clone, Copy, PartialEq)]
    enum Mark {
        New,
        Open,
        Done,
    }
    fn visit(
        node: &str,
        graph: &Graph,
        marks: &mut BTreeMap<String, Mark>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        marks.insert(node.to_string(), Mark::Open);
        stack.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            match marks.get(next.as_str()).copied().unwrap_or(Mark::New) {
                Mark::Open => {
                    let start = stack.iter().position(|m| m == next).expect("on stack");
                    let mut cycle = stack[start..].to_vec();
                    cycle.push(next.clone());
                    return Some(cycle);
                }
                Mark::New => {
                    if let Some(c) = visit(next, graph, marks, stack) {
                        return Some(c);
                    }
                }
                Mark::Done => {}
            }
        }
        stack.pop();
        marks.insert(node.to_string(), Mark::Done);
        None
    }
    let mut marks = BTreeMap::new();
    for node in graph.keys() {
        if marks.get(node.as_str()).copied().unwrap_or(Mark::New) == Mark::New {
            let mut stack = Vec::new();
            if let Some(c) = visit(node, graph, &mut marks, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

/// The graph of a made-up crate; `tag` keeps tests that run at once in their own folders.
fn graph_of(tag: &str, files: &[(&str, &str)]) -> Graph {
    let dir = std::env::temp_dir().join(format!("dip-module-graph-{}-{tag}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    for (path, src) in files {
        let p = dir.join(path);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, src).unwrap();
    }
    let (graph, _) = module_graph(&dir);
    fs::remove_dir_all(&dir).unwrap();
    graph
}

#[test]
fn crate_modules_import_one_way() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("rust");
    let (graph, into_bindings) = module_graph(&root);
    assert!(
        graph.len() > 10,
        "found only {:?} under {root:?}",
        graph.keys()
    );
    assert!(
        into_bindings.is_empty(),
        "the core reaches up into the bindings (crate::python) from {into_bindings:?}"
    );
    if let Some(cycle) = find_cycle(&graph) {
        panic!(
            "modules import each other in a circle: {}\n(move what they share a floor lower)",
            cycle.join(" -> ")
        );
    }
}

// The scanner itself: it must see every form of reference, and nothing in comments.

#[test]
fn scanner_sees_grouped_nested_and_inline_paths() {
    let src = "use crate::{a::X, b, c::{d, e::F}};\n\
               fn f() { crate::g::h(); let s = \"// not a comment\"; crate::i::J }\n\
               use other_crate::k;";
    let refs: Vec<String> = crate_refs(src).into_iter().collect();
    assert_eq!(refs, ["a", "b", "c", "g", "i"]);
}

#[test]
fn scanner_ignores_comments() {
    let src = "//! see [`crate::a`]\n/// and crate::b\n/* crate::c */ use crate::d; // crate::e";
    let refs: Vec<String> = crate_refs(src).into_iter().collect();
    assert_eq!(refs, ["d"]);
}

#[test]
fn a_circle_is_found_and_printed() {
    let graph = graph_of(
        "circle",
        &[
            ("lib.rs", "pub mod a; pub mod b; pub mod c;"),
            ("a.rs", "use crate::b::X;"),
            ("b.rs", "use crate::{c::Y, error::E};"),
            ("c.rs", "fn f() { crate::a::g() }"),
            ("error.rs", ""),
            ("python/mod.rs", "use crate::a;"),
        ],
    );
    let cycle = find_cycle(&graph).expect("a -> b -> c -> a is a circle");
    assert_eq!(cycle, ["a", "b", "c", "a"]);
}

#[test]
fn a_one_way_graph_passes_and_bindings_are_the_top() {
    let graph = graph_of(
        "one-way",
        &[
            ("a.rs", "use crate::b::X;"),
            ("b/mod.rs", "use crate::c::Y; mod inner;"),
            ("b/inner.rs", "use crate::c::Z; use super::X;"),
            ("c.rs", "use crate::Result;"),
            ("python/mod.rs", "use crate::{a, b, c};"),
        ],
    );
    assert_eq!(find_cycle(&graph), None);
    assert!(!graph.contains_key("python"));
    assert_eq!(graph["b"], BTreeSet::from(["c".to_string()]));
}
