//! Checks the class catalog against a real AnyScript corpus.
//!
//! Set `ANYSCRIPT_CORPUS` to a folder of `.any` files (searched recursively). The test scans
//! every declaration `AnyXxx Name = { ... };` and the members assigned directly in its body,
//! with a rough text scan rather than the parser: comments and string contents are dropped,
//! preprocessor lines are blanked (an `#include` inside a body is remembered, since the included
//! file may declare children the scan cannot see).
//!
//! For a class whose member list the catalog calls complete, every assigned name must be a
//! member, a child declared in the same body, an absolute `Main.` path or a re-opened child
//! (`Name = { ...; };`); anything else fails the test. For the other classes it prints what the
//! catalog does not know, as a to-do list.

use anyscript_model::catalog::{Catalog, MemberKind, catalog};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};

/// One assignment `path = value;` found at the top level of a body, or inside a body that
/// re-opens a sub-object there (`Header = { ColumnNamesOnOff = On; };` gives
/// `Header.ColumnNamesOnOff`).
struct Assignment {
    path: String,
    value_is_body: bool,
    /// For an assignment inside a re-opened body, how many segments of `path` name the
    /// re-opened object (0 at the top level): when those do not resolve, the body re-opens a
    /// declared child, not a built-in sub-object, and says nothing about the class.
    reopened_prefix: usize,
}

/// One `AnyXxx Name = { ... };` declaration.
struct Declaration {
    class: String,
    line: usize,
    children: HashSet<String>,
    assignments: Vec<Assignment>,
    has_include: bool,
}

/// Drops comments and string contents (keeping `""`), then blanks preprocessor lines; an
/// `#include` or `#import` line becomes the marker statement `@include;`.
fn clean(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '/' if chars.peek() == Some(&'/') => {
                for c in chars.by_ref() {
                    if c == '\n' {
                        out.push('\n');
                        break;
                    }
                }
            }
            '/' if chars.peek() == Some(&'*') => {
                chars.next();
                let mut previous = ' ';
                for c in chars.by_ref() {
                    if c == '\n' {
                        out.push('\n');
                    }
                    if previous == '*' && c == '/' {
                        break;
                    }
                    previous = c;
                }
                out.push(' ');
            }
            '"' => {
                out.push_str("\"\"");
                for c in chars.by_ref() {
                    if c == '"' || c == '\n' {
                        if c == '\n' {
                            out.push('\n');
                        }
                        break;
                    }
                }
            }
            _ => out.push(c),
        }
    }
    let mut cleaned = String::with_capacity(out.len());
    let mut continued = false;
    for line in out.split_inclusive('\n') {
        let trimmed = line.trim_start();
        let directive = continued || (trimmed.starts_with('#') && !trimmed.starts_with("#var"));
        if directive {
            if !continued && (trimmed.starts_with("#include") || trimmed.starts_with("#import")) {
                cleaned.push_str("@include;");
            }
            continued = line.trim_end().ends_with('\\');
            cleaned.push('\n');
        } else {
            cleaned.push_str(line);
        }
    }
    cleaned
}

fn is_ident_char(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

fn ident_at(bytes: &[u8], i: usize) -> usize {
    let mut j = i;
    while j < bytes.len() && is_ident_char(bytes[j]) {
        j += 1;
    }
    j
}

fn skip_space(bytes: &[u8], mut i: usize) -> usize {
    while i < bytes.len() && bytes[i].is_ascii_whitespace() {
        i += 1;
    }
    i
}

/// Splits the body starting after `{` at `start` into its top-level statements.
fn statements(text: &str, start: usize) -> Vec<&str> {
    let bytes = text.as_bytes();
    let mut depth = 0usize;
    let mut begin = start;
    let mut out = Vec::new();
    for (i, &b) in bytes.iter().enumerate().skip(start) {
        match b {
            b'{' | b'(' | b'[' => depth += 1,
            b'}' | b')' | b']' => {
                if depth == 0 {
                    out.push(&text[begin..i]);
                    return out;
                }
                depth -= 1;
            }
            b';' if depth == 0 => {
                out.push(&text[begin..i]);
                begin = i + 1;
            }
            _ => {}
        }
    }
    out
}

/// Classifies one statement of a body: a declaration (its name), an assignment, or neither.
fn classify(statement: &str, declaration: &mut Declaration) {
    let s = statement.trim();
    if s.starts_with("@include") {
        declaration.has_include = true;
        return;
    }
    if s.is_empty() || s.starts_with("#var") {
        return;
    }
    let bytes = s.as_bytes();
    let first_end = ident_at(bytes, 0);
    if first_end == 0 {
        return;
    }
    // A declaration: `Type Name ...` or `Type &Name ...`.
    let after = skip_space(bytes, first_end);
    let mut name_start = after;
    if name_start < bytes.len() && bytes[name_start] == b'&' {
        name_start = skip_space(bytes, name_start + 1);
    }
    if (name_start > first_end) && name_start < bytes.len() && is_ident_char(bytes[name_start]) {
        let name_end = ident_at(bytes, name_start);
        declaration
            .children
            .insert(s[name_start..name_end].to_owned());
        return;
    }
    // An assignment: `a.b.c = value` or `a.b.c ??= value`.
    let mut end = first_end;
    while end < bytes.len()
        && bytes[end] == b'.'
        && end + 1 < bytes.len()
        && is_ident_char(bytes[end + 1])
    {
        end = ident_at(bytes, end + 1);
    }
    let operator = skip_space(bytes, end);
    let value = if s[operator..].starts_with("??=") {
        &s[operator + 3..]
    } else if s[operator..].starts_with('=') && !s[operator..].starts_with("==") {
        &s[operator + 1..]
    } else {
        return;
    };
    let value = value.trim_start();
    let value_is_body = value.starts_with('{') && value.contains(';');
    let path = &s[..end];
    declaration.assignments.push(Assignment {
        path: path.to_owned(),
        value_is_body,
        reopened_prefix: 0,
    });
    if value_is_body {
        reopened_body(path, value, declaration);
    }
}

/// The statements of a body `{ ... }` that re-opens `path`: its assignments are recorded as
/// `path.name`, its declarations as children `path.name`.
fn reopened_body(path: &str, body: &str, declaration: &mut Declaration) {
    let mut inner = Declaration {
        class: String::new(),
        line: 0,
        children: HashSet::new(),
        assignments: Vec::new(),
        has_include: false,
    };
    for statement in statements(body, 1) {
        classify(statement, &mut inner);
    }
    if inner.has_include {
        // The included file may declare what the body's assignments name.
        return;
    }
    let depth = path.split('.').count();
    for child in inner.children {
        declaration.children.insert(format!("{path}.{child}"));
    }
    for assignment in inner.assignments {
        declaration.assignments.push(Assignment {
            path: format!("{path}.{}", assignment.path),
            value_is_body: assignment.value_is_body,
            reopened_prefix: depth + assignment.reopened_prefix,
        });
    }
}

/// Every `AnyXxx Name = {` declaration in a cleaned file.
fn declarations(text: &str) -> Vec<Declaration> {
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(offset) = text[i..].find("Any") {
        let start = i + offset;
        let class_end = ident_at(bytes, start);
        i = class_end.max(start + 3);
        if start > 0 && (is_ident_char(bytes[start - 1]) || bytes[start - 1] == b'.') {
            continue;
        }
        let name_start = skip_space(bytes, class_end);
        if name_start == class_end || name_start >= bytes.len() || !is_ident_char(bytes[name_start])
        {
            continue; // a reference (`&`), a path or a call, not a declaration with a body
        }
        let name_end = ident_at(bytes, name_start);
        let mut j = skip_space(bytes, name_end);
        if text[j..].starts_with("??=") {
            j += 3;
        } else if text[j..].starts_with('=') {
            j += 1;
        } else {
            continue;
        }
        j = skip_space(bytes, j);
        if j >= bytes.len() || bytes[j] != b'{' {
            continue;
        }
        let mut declaration = Declaration {
            class: text[start..class_end].to_owned(),
            line: text[..start].matches('\n').count() + 1,
            children: HashSet::new(),
            assignments: Vec::new(),
            has_include: false,
        };
        for statement in statements(text, j + 1) {
            classify(statement, &mut declaration);
        }
        out.push(declaration);
    }
    out
}

fn any_files(root: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(root) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        if path.is_dir() {
            any_files(&path, out);
        } else if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("any"))
        {
            out.push(path);
        }
    }
}

#[derive(Default)]
struct Tally {
    known: usize,
    unknown: BTreeMap<String, (usize, String)>,
    outputs_assigned: BTreeMap<String, (usize, String)>,
}

fn note(map: &mut BTreeMap<String, (usize, String)>, key: String, place: String) {
    let entry = map.entry(key).or_insert((0, place));
    entry.0 += 1;
}

fn top(map: &BTreeMap<String, (usize, String)>, n: usize) -> String {
    let mut items: Vec<_> = map.iter().collect();
    items.sort_by(|a, b| b.1.0.cmp(&a.1.0).then(a.0.cmp(b.0)));
    items
        .iter()
        .take(n)
        .map(|(k, (c, _))| format!("{k} ({c})"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[test]
fn corpus_members_are_known_to_the_catalog() {
    let Some(root) = std::env::var_os("ANYSCRIPT_CORPUS") else {
        println!("ANYSCRIPT_CORPUS is not set: catalog corpus test skipped");
        return;
    };
    let root = PathBuf::from(root);
    let mut files = Vec::new();
    any_files(&root, &mut files);
    assert!(!files.is_empty(), "no .any files under {}", root.display());

    let cat: &Catalog = catalog();
    let mut tallies: BTreeMap<String, Tally> = BTreeMap::new();
    let mut unknown_classes: BTreeMap<String, (usize, String)> = BTreeMap::new();
    let mut deprecated: BTreeMap<String, (usize, String)> = BTreeMap::new();
    let (mut scanned, mut reopened, mut unverifiable) = (0usize, 0usize, 0usize);

    for file in &files {
        let Ok(bytes) = std::fs::read(file) else {
            continue;
        };
        let text = clean(&String::from_utf8_lossy(&bytes));
        let shown = file
            .strip_prefix(&root)
            .unwrap_or(file)
            .display()
            .to_string();
        for declaration in declarations(&text) {
            let place = format!("{shown}:{}", declaration.line);
            let Some((class, old)) = cat.canonical_class(&declaration.class) else {
                note(&mut unknown_classes, declaration.class.clone(), place);
                continue;
            };
            if let Some(old) = old {
                note(&mut deprecated, format!("class {old}"), place.clone());
            }
            scanned += 1;
            for assignment in &declaration.assignments {
                let segments: Vec<&str> = assignment.path.split('.').collect();
                let declared_prefix = (1..=segments.len())
                    .any(|n| declaration.children.contains(&segments[..n].join(".")));
                if segments[0] == "Main" || declared_prefix {
                    continue;
                }
                match cat.member_path(&class.name, &assignment.path) {
                    Ok(found) => {
                        let tally = tallies.entry(class.name.clone()).or_default();
                        tally.known += 1;
                        if found.iter().any(|m| m.is_deprecated()) {
                            note(
                                &mut deprecated,
                                format!("{}.{}", class.name, assignment.path),
                                place.clone(),
                            );
                        }
                        if found.iter().any(|m| m.member.kind == MemberKind::Output) {
                            note(
                                &mut tally.outputs_assigned,
                                assignment.path.clone(),
                                place.clone(),
                            );
                        }
                    }
                    Err(_) if assignment.value_is_body => reopened += 1,
                    Err(failed) if failed < assignment.reopened_prefix => reopened += 1,
                    Err(0) if declaration.has_include => unverifiable += 1,
                    Err(failed) => {
                        // The class that lacks the member: the declared one, or the class of
                        // the sub-object before the failing segment.
                        let prefix = segments[..failed].join(".");
                        let owner = match cat.member_path(&class.name, &prefix) {
                            Ok(found) if failed > 0 => found
                                .last()
                                .map(|m| m.member.ty.clone())
                                .unwrap_or_else(|| class.name.clone()),
                            _ => class.name.clone(),
                        };
                        let rest = segments[failed..].join(".");
                        let tally = tallies.entry(owner).or_default();
                        note(&mut tally.unknown, rest, place.clone());
                    }
                }
            }
        }
    }

    println!(
        "catalog corpus scan: {} files, {scanned} declarations with a body, {reopened} re-opened \
         children, {unverifiable} names in bodies with an #include",
        files.len()
    );
    let mut errors = Vec::new();
    for (class, tally) in &tallies {
        let complete = cat.member_list_complete(class);
        if complete {
            for (path, (count, place)) in &tally.unknown {
                errors.push(format!("{class}.{path}: {count}x, first at {place}"));
            }
        } else if !tally.unknown.is_empty() {
            let count: usize = tally.unknown.values().map(|(c, _)| c).sum();
            println!(
                "partial {class}: {} known, {count} unknown: {}",
                tally.known,
                top(&tally.unknown, 8)
            );
        }
        if !tally.outputs_assigned.is_empty() {
            println!(
                "outputs assigned in {class}: {}",
                top(&tally.outputs_assigned, 8)
            );
        }
    }
    if !unknown_classes.is_empty() {
        println!(
            "Any* types the catalog lacks (templates or unknown): {}",
            top(&unknown_classes, 20)
        );
    }
    if !deprecated.is_empty() {
        println!("deprecated spellings in use: {}", top(&deprecated, 20));
    }
    assert!(
        errors.is_empty(),
        "members of classes the catalog calls complete, but unknown to it:\n{}",
        errors.join("\n")
    );
}

#[test]
fn the_scanner_finds_members_children_and_reopens() {
    let text = clean(
        "AnySeg Arm = {\n  Mass = 2; // a comment with Jii = 1;\n  Jii = {1,1,1};\n  \
         AnyRefNode Node = { sRel = {0,0,0}; };\n  Node.ARel = RotMat(0, z);\n  \
         Other = { AnyVar v = 1; };\n  #include \"x.any\"\n  s = \"a;b\";\n};\n",
    );
    let found = declarations(&text);
    assert_eq!(found.len(), 2);
    let arm = &found[0];
    assert_eq!(arm.class, "AnySeg");
    assert!(arm.children.contains("Node"));
    assert!(arm.has_include);
    let paths: Vec<(&str, bool)> = arm
        .assignments
        .iter()
        .map(|a| (a.path.as_str(), a.value_is_body))
        .collect();
    assert_eq!(
        paths,
        [
            ("Mass", false),
            ("Jii", false),
            ("Node.ARel", false),
            ("Other", true),
            ("s", false)
        ]
    );
    assert_eq!(found[1].class, "AnyRefNode");
    assert_eq!(found[1].assignments[0].path, "sRel");
}

#[test]
fn the_scanner_looks_inside_a_reopened_sub_object() {
    let text = clean(
        "AnyOutputFile Out = {\n  FileName = \"o.txt\";\n  \
         Header = { ColumnNamesOnOff = On; AnyVar w = 1; NumberFormat = { Digits = 3; }; };\n};\n",
    );
    let found = declarations(&text);
    let out = &found[0];
    let paths: Vec<(&str, usize)> = out
        .assignments
        .iter()
        .map(|a| (a.path.as_str(), a.reopened_prefix))
        .collect();
    assert_eq!(
        paths,
        [
            ("FileName", 0),
            ("Header", 0),
            ("Header.ColumnNamesOnOff", 1),
            ("Header.NumberFormat", 1),
            ("Header.NumberFormat.Digits", 2)
        ]
    );
    assert!(out.children.contains("Header.w"));
}
