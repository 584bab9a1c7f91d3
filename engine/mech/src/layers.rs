//! The crate's module order as a test: reads `src/**/*.rs`, collects the `crate::X` and
//! `super::X` references between top-level modules and fails on a cycle, so that the layers
//! listed in the crate's documentation stay layers.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, with its module path relative to `src` (`lib.rs` and
/// `mod.rs` name their directory's module).
fn sources(dir: &Path, prefix: &[String], out: &mut Vec<(Vec<String>, PathBuf)>) {
    let mut entries: Vec<_> = fs::read_dir(dir)
        .expect("the crate's sources are readable")
        .filter_map(Result::ok)
        .map(|entry| entry.path())
        .collect();
    entries.sort();
    for path in entries {
        let name = path
            .file_stem()
            .and_then(|stem| stem.to_str())
            .unwrap_or_default()
            .to_string();
        if path.is_dir() {
            let mut inner = prefix.to_vec();
            inner.push(name);
            sources(&path, &inner, out);
        } else if path.extension().is_some_and(|ext| ext == "rs") {
            let mut module = prefix.to_vec();
            if name != "mod" && name != "lib" {
                module.push(name);
            }
            out.push((module, path));
        }
    }
}

/// The code of a file without its comments, its string literals and its unit tests (whose
/// `super` is the file).
fn code_of(text: &str) -> String {
    let text = text
        .split("#[cfg(test)]\nmod tests")
        .next()
        .unwrap_or_default();
    let mut code = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        code.push('\n');
                        break;
                    }
                }
            }
            // A quote as a character literal starts no string.
            '\'' if chars.peek() == Some(&'"') => {
                chars.next();
                chars.next();
            }
            '"' => {
                while let Some(c) = chars.next() {
                    match c {
                        '\\' => {
                            chars.next();
                        }
                        '"' => break,
                        _ => {}
                    }
                }
                code.push_str("\"\"");
            }
            _ => code.push(c),
        }
    }
    code
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The first identifier of each item of a `{a, b::c, d as e}` group starting at `rest[0]`.
fn group_heads(rest: &str) -> Vec<String> {
    let mut heads = Vec::new();
    let mut depth = 0;
    let mut item_start = true;
    let mut chars = rest.char_indices().peekable();
    while let Some((at, c)) = chars.next() {
        match c {
            '{' => {
                depth += 1;
                item_start = depth == 1;
            }
            '}' => {
                depth -= 1;
                if depth == 0 {
                    break;
                }
            }
            ',' if depth == 1 => item_start = true,
            c if item_start && depth == 1 && is_ident(c) => {
                let end = rest[at..]
                    .find(|c| !is_ident(c))
                    .map_or(rest.len(), |n| at + n);
                heads.push(rest[at..end].to_string());
                item_start = false;
                while chars.peek().is_some_and(|&(i, _)| i < end) {
                    chars.next();
                }
            }
            _ => {}
        }
    }
    heads
}

/// The absolute paths (first two components at most) that `code` in `module` refers to.
fn references(module: &[String], code: &str) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let mut at = 0;
    while let Some(offset) = code[at..].find(['c', 's']) {
        let start = at + offset;
        at = start + 1;
        if code[..start]
            .chars()
            .next_back()
            .is_some_and(|c| is_ident(c) || c == ':')
        {
            continue;
        }
        let (mut base, mut rest) = if let Some(rest) = code[start..].strip_prefix("crate::") {
            (Vec::new(), rest)
        } else if let Some(rest) = code[start..].strip_prefix("super::") {
            (module[..module.len().saturating_sub(1)].to_vec(), rest)
        } else {
            continue;
        };
        while let Some(inner) = rest.strip_prefix("super::") {
            base.pop();
            rest = inner;
        }
        let heads = if rest.starts_with('{') {
            group_heads(rest)
        } else {
            let end = rest.find(|c| !is_ident(c)).unwrap_or(rest.len());
            vec![rest[..end].to_string()]
        };
        for head in heads.into_iter().filter(|head| !head.is_empty()) {
            let mut path = base.clone();
            path.push(head);
            found.push(path);
        }
    }
    found
}

/// The edges between top-level modules (`from` uses something of `to`), and the items of the
/// crate root that a module uses (`module: item`): the root only declares and re-exports, so
/// that it can sit on top of every layer.
fn module_graph() -> (BTreeMap<String, BTreeSet<String>>, Vec<String>) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &[], &mut files);
    let top: BTreeSet<String> = files
        .iter()
        .filter_map(|(module, _)| module.first().cloned())
        .collect();
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut root_items = Vec::new();
    for (module, path) in &files {
        let Some(from) = module.first() else {
            continue;
        };
        let text = fs::read_to_string(path).expect("a source file is readable");
        let edges = graph.entry(from.clone()).or_default();
        for reference in references(module, &code_of(&text)) {
            match reference.as_slice() {
                [to, ..] if to != from && top.contains(to) => {
                    edges.insert(to.clone());
                }
                [item] if !top.contains(item) && item != "*" => {
                    root_items.push(format!("{from}: {item}"));
                }
                _ => {}
            }
        }
    }
    (graph, root_items)
}

/// A cycle of the graph, if it has one (depth-first search, each module's path kept).
fn find_cycle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        node: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        done: &mut BTreeSet<String>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|n| n == node) {
            let mut cycle = path[at..].to_vec();
            cycle.push(node.to_string());
            return Some(cycle);
        }
        if done.contains(node) {
            return None;
        }
        path.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(cycle) = visit(next, graph, done, path) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(node.to_string());
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|node| visit(node, graph, &mut done, &mut Vec::new()))
}

#[test]
fn the_modules_form_no_cycle() {
    let (graph, root_items) = module_graph();
    assert!(
        root_items.is_empty(),
        "modules use the crate root: {root_items:?}"
    );
    assert!(graph.len() > 10, "the sources were found: {graph:?}");
    if let Some(cycle) = find_cycle(&graph) {
        panic!("module cycle: {}", cycle.join(" -> "));
    }
}

#[test]
fn the_reader_sees_grouped_and_nested_imports() {
    let module = vec!["system".to_string(), "collect".to_string()];
    let code =
        "use super::super::kin::State;\nuse crate::{diff::Scalar, torus};\nuse super::Collector;";
    let found = references(&module, code);
    assert_eq!(
        found,
        vec![
            vec!["kin".to_string()],
            vec!["diff".to_string()],
            vec!["torus".to_string()],
            vec!["system".to_string(), "Collector".to_string()],
        ]
    );
    let mut cyclic = BTreeMap::new();
    cyclic.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    cyclic.insert("b".to_string(), BTreeSet::from(["a".to_string()]));
    assert!(find_cycle(&cyclic).is_some());
}
