//! Runs the grammar's corpus (`test/corpus/*.txt`) through the Rust binding, with the same rules
//! as `tree-sitter test` 0.27, so `cargo test` catches a corpus regression without the CLI.
//!
//! The rules, as the CLI applies them:
//! - a test starts with a line of three or more `=` (all headers of a file share the suffix of
//!   the first one, if it has one), then the name, then optional attribute lines (`:skip`,
//!   `:error`, `:platform(os)`, `:language(name)`, `:cst`, `:fail-fast`), then a closing `=` line;
//! - the source runs to the longest line of three or more `-` in the test's body (on a tie, the
//!   later one); one trailing newline (and `\r`) is dropped from the source;
//! - the expected S-expression loses its comment lines (`;` first), its whitespace is collapsed;
//!   when it names no field (`name: (`), the fields are stripped from the actual tree as well;
//! - `:error` means the tree must contain an error, and the expected text is ignored.
//!
//! - `:cst` compares the trimmed expected text, exactly, with the CLI's concrete-syntax-tree
//!   rendering (`tree-sitter parse --cst` without colours), which [`render_cst`] reproduces.
//!
//! This runner also removes the space after `(` and before `)` on both sides. `Node::to_sexp`
//! prints fields as `name: (identifier)` and missing tokens as `(MISSING ";")` or
//! `(MISSING identifier)`, which is the text the CLI compares too.

use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};

/// What a test expects of its tree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Expectation {
    /// The tree must print as the expected S-expression.
    Pass,
    /// The tree must contain an ERROR or MISSING node.
    Error,
    /// Not run.
    Skip,
}

/// One corpus case.
#[derive(Debug)]
struct Case {
    file: PathBuf,
    name: String,
    input: Vec<u8>,
    expected: String,
    /// The expected text, only trimmed (what a `:cst` case compares).
    expected_raw: String,
    has_fields: bool,
    cst: bool,
    expectation: Expectation,
    /// Why a case the runner cannot check is not run, when it is not run for `:skip`.
    unsupported: Option<String>,
}

/// A header that was parsed, waiting for the next header to find where its body ends.
struct Header {
    name: String,
    cst: bool,
    expectation: Expectation,
    unsupported: Option<String>,
    body_start: usize,
}

/// `Some(suffix)` when `line` starts with three or more `c`.
fn delimiter(line: &str, c: char) -> Option<(usize, &str)> {
    let len = line.len() - line.trim_start_matches(c).len();
    (len >= 3).then(|| (len, line[len..].trim_end_matches(['\r', '\n'])))
}

fn suffix_matches(first: Option<&str>, suffix: &str) -> bool {
    match first {
        None => suffix.is_empty(),
        Some(first) => !suffix.is_empty() && first == suffix,
    }
}

fn parse_header(lines: &[&str], first_suffix: Option<&str>, start: usize) -> Option<Header> {
    let (_, suffix) = delimiter(lines[start], '=')?;
    if !suffix_matches(first_suffix, suffix) {
        return None;
    }
    let mut name = String::new();
    let mut seen_marker = false;
    let (mut skip, mut error, mut cst) = (false, false, false);
    let (mut platform_ok, mut unsupported) = (None, None);
    let mut i = start + 1;
    loop {
        let line = *lines.get(i)?;
        if let Some((_, closing)) = delimiter(line, '=')
            && suffix_matches(first_suffix, closing)
        {
            break;
        }
        let trimmed = line.trim();
        if trimmed.is_empty() && !seen_marker {
            // A blank line in the name region: this `===` line is part of some source.
            return None;
        }
        let head = trimmed.split('(').next().unwrap_or(trimmed);
        match head {
            ":skip" => (seen_marker, skip) = (true, true),
            ":error" => (seen_marker, error) = (true, true),
            ":fail-fast" => seen_marker = true,
            ":cst" => (seen_marker, cst) = (true, true),
            ":platform" => {
                if let Some(os) = trimmed
                    .strip_prefix(":platform(")
                    .and_then(|s| s.strip_suffix(')'))
                {
                    seen_marker = true;
                    platform_ok =
                        Some(platform_ok.unwrap_or(false) || os.trim() == std::env::consts::OS);
                }
            }
            ":language" => {
                if let Some(language) = trimmed
                    .strip_prefix(":language(")
                    .and_then(|s| s.strip_suffix(')'))
                {
                    seen_marker = true;
                    if language.trim() != "anyscript" {
                        unsupported = Some(format!("written for language `{language}`"));
                    }
                }
            }
            _ if !seen_marker => name.push_str(line),
            _ => {}
        }
        i += 1;
    }
    if platform_ok == Some(false) {
        unsupported = Some("not for this platform".to_owned());
    }
    let expectation = if skip {
        Expectation::Skip
    } else if error {
        Expectation::Error
    } else {
        Expectation::Pass
    };
    Some(Header {
        name: name.trim().to_owned(),
        cst,
        expectation,
        unsupported,
        body_start: i + 1,
    })
}

fn build_case(
    file: &Path,
    body: &[&str],
    first_suffix: Option<&str>,
    header: Header,
) -> Option<Case> {
    let mut divider: Option<usize> = None;
    let mut best_len = 0;
    for (j, line) in body.iter().enumerate() {
        if let Some((len, suffix)) = delimiter(line, '-')
            && suffix_matches(first_suffix, suffix)
            && len + suffix.len() >= best_len
        {
            divider = Some(j);
            best_len = len + suffix.len();
        }
    }
    let divider = divider?;
    let mut input: Vec<u8> = body[..divider].concat().into_bytes();
    if input.last() == Some(&b'\n') {
        input.pop();
    }
    if input.last() == Some(&b'\r') {
        input.pop();
    }
    let expected_raw = body[divider + 1..].concat().trim().to_owned();
    let expected = normalize(&expected_raw, true);
    Some(Case {
        file: file.to_owned(),
        name: header.name,
        input,
        has_fields: expected.contains(": ("),
        expected,
        expected_raw,
        cst: header.cst,
        expectation: header.expectation,
        unsupported: header.unsupported,
    })
}

fn parse_cases(file: &Path, content: &str) -> Vec<Case> {
    let lines: Vec<&str> = content.split_inclusive('\n').collect();
    let first_suffix = lines.iter().find_map(|line| match delimiter(line, '=') {
        Some((_, suffix)) if !suffix.is_empty() => Some(suffix.to_owned()),
        _ => None,
    });
    let first_suffix = first_suffix.as_deref();

    let mut cases = Vec::new();
    let mut pending: Option<Header> = None;
    let mut i = 0;
    while i < lines.len() {
        let Some(header) = parse_header(&lines, first_suffix, i) else {
            i += 1;
            continue;
        };
        if let Some(previous) = pending.take() {
            let body = &lines[previous.body_start..i];
            cases.extend(build_case(file, body, first_suffix, previous));
        }
        i = header.body_start;
        pending = Some(header);
    }
    if let Some(previous) = pending {
        let body = &lines[previous.body_start..];
        cases.extend(build_case(file, body, first_suffix, previous));
    }
    cases
}

/// Collapses whitespace to single spaces and removes it after `(` and before `)`. With
/// `drop_comments`, lines whose first non-blank character is `;` are dropped first (only the
/// expected text has such comment lines; `(MISSING ";")` never starts a line of `to_sexp`).
fn normalize(text: &str, drop_comments: bool) -> String {
    let mut out = String::with_capacity(text.len());
    let mut pending_space = false;
    for line in text.lines() {
        if drop_comments && line.trim_start().starts_with(';') {
            continue;
        }
        for c in line.chars() {
            if c.is_whitespace() {
                pending_space = true;
                continue;
            }
            if pending_space && !out.is_empty() && c != ')' && !out.ends_with('(') {
                out.push(' ');
            }
            pending_space = false;
            out.push(c);
        }
        pending_space = true;
    }
    out
}

/// Replaces ` field: (` by ` (`, as the CLI does when the expected text shows no fields.
fn strip_fields(sexp: &str) -> String {
    let mut out = String::with_capacity(sexp.len());
    let mut rest = sexp;
    while let Some(pos) = rest.find(": (") {
        let word_start = rest[..pos].rfind(' ').map(|space| space + 1);
        match word_start {
            Some(start)
                if start < pos
                    && rest[start..pos]
                        .bytes()
                        .all(|b| b.is_ascii_alphanumeric() || b == b'_') =>
            {
                out.push_str(&rest[..start]);
                out.push('(');
            }
            _ => out.push_str(&rest[..pos + 3]),
        }
        rest = &rest[pos + 3..];
    }
    out.push_str(rest);
    out
}

fn corpus_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = fs::read_dir(dir)
        .unwrap_or_else(|error| panic!("cannot read corpus directory {}: {error}", dir.display()));
    let mut paths: Vec<PathBuf> = entries
        .map(|entry| entry.expect("readable directory entry").path())
        .filter(|path| {
            !path
                .file_name()
                .and_then(|name| name.to_str())
                .is_some_and(|name| name.starts_with('.'))
        })
        .collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            corpus_files(&path, out);
        } else if path.extension().is_some_and(|ext| ext == "txt") {
            out.push(path);
        }
    }
}

/// `n.checked_ilog10().unwrap_or(0)`, as the CLI sizes its columns.
fn digits_less_one(n: usize) -> usize {
    n.checked_ilog10().unwrap_or(0) as usize
}

/// A `row:column - row:column` range padded like the CLI's CST output.
fn cst_range(out: &mut String, width: usize, start: tree_sitter::Point, end: tree_sitter::Point) {
    let pad = |row: usize, column: usize| {
        width
            .saturating_sub(digits_less_one(row))
            .saturating_sub(digits_less_one(column))
            .max(1)
    };
    let _ = write!(
        out,
        "{}:{}{:w1$}- {}:{}{:w2$}",
        start.row,
        start.column,
        ' ',
        end.row,
        end.column,
        ' ',
        w1 = pad(start.row, start.column),
        w2 = pad(end.row, end.column),
    );
}

/// Escapes node text as the CLI's CST output does.
fn cst_text(out: &mut String, text: &str) {
    for c in text.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\0' => out.push_str("\\0"),
            '\\' => out.push_str("\\\\"),
            '\x0b' => out.push_str("\\v"),
            '\x0c' => out.push_str("\\f"),
            '`' => out.push_str("\\`"),
            '"' => out.push_str("\\\""),
            c => out.push(c),
        }
    }
}

/// The concrete syntax tree as `tree-sitter test` renders a `:cst` case (no colours).
fn render_cst(source: &[u8], tree: &tree_sitter::Tree) -> String {
    let lossy = String::from_utf8_lossy(source);
    let width = lossy
        .lines()
        .enumerate()
        .map(|(row, line)| digits_less_one(row) + digits_less_one(line.len()) + 1)
        .max()
        .unwrap_or(1);
    let mut out = String::new();
    let mut cursor = tree.walk();
    let mut indent = 1usize;
    let mut visited_children = false;
    let mut in_error = false;
    loop {
        if visited_children {
            if cursor.goto_next_sibling() {
                visited_children = false;
            } else if cursor.goto_parent() {
                visited_children = true;
                indent -= 1;
                if !cursor.node().has_error() {
                    in_error = false;
                }
            } else {
                break;
            }
            continue;
        }
        let node = cursor.node();
        let field = cursor.field_name();
        cst_range(&mut out, width, node.start_position(), node.end_position());
        out.push_str(&"  ".repeat(indent));
        if in_error && !node.has_error() {
            out.push(' ');
        }
        if node.is_named() {
            if let Some(field) = field {
                let _ = write!(out, "{field}: ");
            }
            if node.has_error() || node.is_error() {
                out.push('•');
            }
            out.push_str(node.kind());
            if node.child_count() == 0 {
                let text = String::from_utf8_lossy(&source[node.byte_range()]);
                let multiline = text.contains('\n');
                for (i, line) in text.split_inclusive('\n').enumerate() {
                    if multiline {
                        out.push('\n');
                        let mut start = node.start_position();
                        start.row += i;
                        let end_column = line.len() + if i == 0 { start.column } else { 0 };
                        let end = tree_sitter::Point::new(start.row, end_column);
                        cst_range(&mut out, width, start, end);
                        out.push_str(&"  ".repeat(indent + 1));
                    } else {
                        out.push(' ');
                    }
                    out.push('`');
                    let mut parts = line.split('\n');
                    if let Some(first) = parts.next() {
                        cst_text(&mut out, first);
                    }
                    for part in parts {
                        out.push_str("\\n");
                        cst_text(&mut out, part);
                    }
                    out.push('`');
                }
            }
        } else if node.is_missing() {
            let _ = write!(out, "MISSING: \"{}\"", node.kind());
        } else {
            out.push('"');
            cst_text(&mut out, node.kind());
            out.push('"');
        }
        out.push('\n');
        if cursor.goto_first_child() {
            indent += 1;
            if cursor.node().has_error() {
                in_error = true;
            }
        } else {
            visited_children = true;
        }
    }
    out.trim().to_owned()
}

#[test]
fn corpus() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("test")
        .join("corpus");
    let mut files = Vec::new();
    corpus_files(&dir, &mut files);
    assert!(
        !files.is_empty(),
        "no corpus files (*.txt) under {}: the corpus test would pass vacuously",
        dir.display()
    );

    let mut parser = tree_sitter::Parser::new();
    parser
        .set_language(&tree_sitter_anyscript::LANGUAGE.into())
        .expect("the grammar's ABI matches the tree-sitter library");

    let (mut passed, mut skipped) = (0usize, 0usize);
    let mut failures = String::new();
    let mut failed = 0usize;
    for file in &files {
        let content = fs::read_to_string(file)
            .unwrap_or_else(|error| panic!("cannot read {}: {error}", file.display()));
        let cases = parse_cases(file, &content);
        assert!(
            !cases.is_empty(),
            "{} holds no test case in tree-sitter's corpus format",
            file.display()
        );
        for case in cases {
            if case.expectation == Expectation::Skip {
                skipped += 1;
                continue;
            }
            if let Some(reason) = &case.unsupported {
                eprintln!("skipped {} / {}: {reason}", case.file.display(), case.name);
                skipped += 1;
                continue;
            }
            let tree = parser
                .parse(&case.input, None)
                .expect("a parser with a language and no cancellation always returns a tree");
            let has_error = tree.root_node().has_error();
            let sexp = tree.root_node().to_sexp();
            let cst = case.cst.then(|| render_cst(&case.input, &tree));
            let ok = match (case.expectation, &cst) {
                (Expectation::Error, _) => has_error,
                (_, Some(cst)) => *cst == case.expected_raw,
                _ => {
                    let actual = if case.has_fields {
                        normalize(&sexp, false)
                    } else {
                        strip_fields(&normalize(&sexp, false))
                    };
                    actual == normalize(&case.expected, false)
                }
            };
            if ok {
                passed += 1;
                continue;
            }
            failed += 1;
            let expected = match (case.expectation, &cst) {
                (Expectation::Error, _) => {
                    "a tree with an ERROR or MISSING node (:error)".to_owned()
                }
                (_, Some(_)) => case.expected_raw.clone(),
                _ => tree_sitter::format_sexp(&case.expected, 2),
            };
            let actual = match cst {
                Some(cst) => cst,
                None => tree_sitter::format_sexp(&sexp, 2),
            };
            let _ = write!(
                failures,
                "\n--- {} / {}\n  expected:\n{expected}\n  actual:\n{actual}\n",
                case.file.strip_prefix(&dir).unwrap_or(&case.file).display(),
                case.name,
            );
        }
    }
    eprintln!(
        "corpus: {passed} passed, {failed} failed, {skipped} skipped in {} files",
        files.len()
    );
    assert!(
        passed + failed > 0,
        "the corpus under {} holds no runnable case",
        dir.display()
    );
    assert!(failed == 0, "{failed} corpus case(s) failed:{failures}");
}

#[cfg(test)]
mod format {
    use super::*;

    const FILE: &str = "\
==================
A declaration
==================

AnyVar x = 1;

---

; a comment line in the expected tree
(source_file
  (declaration type: (identifier)
    name: (identifier)))

=====
Broken
:error
=====
AnyVar = ;
-----
(anything)
";

    #[test]
    fn splits_cases_like_the_cli() {
        let cases = parse_cases(Path::new("x.txt"), FILE);
        assert_eq!(cases.len(), 2);
        assert_eq!(cases[0].name, "A declaration");
        assert_eq!(cases[0].input, b"\nAnyVar x = 1;\n");
        assert_eq!(
            cases[0].expected,
            "(source_file (declaration type: (identifier) name: (identifier)))"
        );
        assert!(cases[0].has_fields);
        assert_eq!(cases[1].name, "Broken");
        assert_eq!(cases[1].expectation, Expectation::Error);
        assert_eq!(cases[1].input, b"AnyVar = ;");
    }

    #[test]
    fn strips_fields_only_before_a_node() {
        assert_eq!(
            strip_fields("(a name: (b) value: (MISSING \";\"))"),
            "(a (b) (MISSING \";\"))"
        );
        assert_eq!(strip_fields("(a (b))"), "(a (b))");
    }

    #[test]
    fn normalizes_parens_and_space() {
        assert_eq!(normalize("( a\n   ( b )  )", false), "(a (b))");
    }
}
