//! Checks the highlighting assertions in `test/highlight/*` against `HIGHLIGHTS_QUERY` (with
//! `LOCALS_QUERY`), with the semantics of `tree-sitter test` 0.27:
//!
//! - an assertion is a comment node (any node whose kind contains `comment`) that is not on the
//!   first line and holds `^` or `<-`, an optional `!`, then a capture name;
//! - `^` points at its own column (`^^^` at a run of columns), `<-` at the column where the
//!   comment starts;
//! - it applies to the nearest line above it that is neither an assertion line nor too short to
//!   reach that column;
//! - the file is highlighted as `tree-sitter-highlight` does it (every capture name recognised,
//!   the innermost highlight wins, locals resolved), and the assertion passes when a highlight
//!   overlapping its columns has that name, or for `!name`, when one has another name (so `!name`
//!   also fails where nothing is highlighted, as in the CLI).
//!
//! Columns count characters, where the CLI counts grapheme clusters; the two agree on every file
//! without combining characters.

use std::fs;
use std::path::{Path, PathBuf};

use tree_sitter::{Language, Parser};
use tree_sitter_highlight::{HighlightConfiguration, HighlightEvent, Highlighter};

/// A (row, column) position, 0-based, the column counted in characters.
type Pos = (usize, usize);

#[derive(Debug)]
struct Assertion {
    position: Pos,
    length: usize,
    negative: bool,
    capture: String,
}

fn language() -> Language {
    tree_sitter_anyscript::LANGUAGE.into()
}

/// Converts a byte column on `row` into a character column.
fn char_column(lines: &[&[u8]], row: usize, byte_column: usize) -> usize {
    let line = lines.get(row).copied().unwrap_or_default();
    let end = byte_column.min(line.len());
    String::from_utf8_lossy(&line[..end]).chars().count()
}

fn is_capture_char(c: char) -> bool {
    c.is_alphanumeric() || c == '_' || c == '-' || c == '.'
}

/// Parses the assertion in one comment's text, if it holds one: (column offset of the arrow in
/// bytes, or `None` for `<-`; caret count; negative; capture name).
fn parse_comment(text: &str) -> Option<(Option<usize>, usize, bool, String)> {
    let mut caret_at = None;
    let mut arrow_end = None;
    let mut count = 1;
    let mut previous_was_lt = false;
    for (i, c) in text.char_indices() {
        if c == '-' && previous_was_lt {
            arrow_end = Some(i + 1);
            break;
        }
        if c == '^' {
            caret_at = Some(i);
            let run = text[i + 1..].chars().take_while(|&c| c == '^').count();
            count += run;
            arrow_end = Some(i + 1 + run);
            break;
        }
        previous_was_lt = c == '<';
    }
    let mut rest = &text[arrow_end?..];
    let mut negative = false;
    let trimmed = rest.trim_start();
    if let Some(after) = trimmed.strip_prefix('!') {
        negative = true;
        rest = after;
    }
    let start = rest.find(is_capture_char)?;
    let name: String = rest[start..]
        .chars()
        .take_while(|&c| is_capture_char(c))
        .collect();
    Some((caret_at, count, negative, name))
}

fn parse_assertions(source: &[u8]) -> Result<Vec<Assertion>, String> {
    let mut parser = Parser::new();
    parser
        .set_language(&language())
        .expect("the grammar's ABI matches the tree-sitter library");
    let tree = parser
        .parse(source, None)
        .expect("a parser with a language always returns a tree");
    let lines: Vec<&[u8]> = source.split_inclusive(|&b| b == b'\n').collect();

    let mut assertions = Vec::new();
    let mut comment_rows = Vec::new();
    let mut cursor = tree.walk();
    let mut descend = true;
    loop {
        if descend && cursor.goto_first_child() {
            continue;
        }
        let node = cursor.node();
        let start = node.start_position();
        if node.kind().to_lowercase().contains("comment")
            && start.row > 0
            && let Ok(text) = node.utf8_text(source)
            && let Some((caret, length, negative, capture)) = parse_comment(text)
        {
            let byte_column = start.column + caret.unwrap_or(0);
            comment_rows.push(start.row);
            assertions.push(Assertion {
                position: (start.row, char_column(&lines, start.row, byte_column)),
                length,
                negative,
                capture,
            });
        }
        if cursor.goto_next_sibling() {
            descend = true;
        } else if cursor.goto_parent() {
            descend = false;
        } else {
            break;
        }
    }

    // Move each assertion up to the line of code it describes.
    let mut first = 0;
    for assertion in &mut assertions {
        let original = assertion.position;
        loop {
            let (row, column) = assertion.position;
            let on_assertion_line = comment_rows[first..].contains(&row);
            let on_short_line = lines.get(row).is_none_or(|line| line.len() <= column);
            if !(on_assertion_line || on_short_line) {
                while first < comment_rows.len() && comment_rows[first] < row {
                    first += 1;
                }
                break;
            }
            if row == 0 {
                return Err(format!(
                    "no line of code above the assertion `{}` at {original:?}",
                    assertion.capture
                ));
            }
            assertion.position.0 -= 1;
        }
    }
    assertions.sort_by_key(|a| a.position);
    Ok(assertions)
}

/// The highlighted spans of `source`: (start, end, capture name), innermost highlight only.
fn highlights(
    config: &HighlightConfiguration,
    names: &[String],
    source: &[u8],
) -> Vec<(Pos, Pos, String)> {
    let lines: Vec<&[u8]> = source.split_inclusive(|&b| b == b'\n').collect();
    let mut line_starts = Vec::with_capacity(lines.len());
    let mut offset = 0;
    for line in &lines {
        line_starts.push(offset);
        offset += line.len();
    }
    let position = |byte: usize| -> Pos {
        let row = line_starts
            .partition_point(|&start| start <= byte)
            .saturating_sub(1);
        let row_start = line_starts.get(row).copied().unwrap_or(0);
        (row, char_column(&lines, row, byte - row_start))
    };

    let mut highlighter = Highlighter::new();
    let events = highlighter
        .highlight(config, source, None, None, |_| None)
        .unwrap_or_else(|error| panic!("highlighting failed: {error}"));
    let mut stack = Vec::new();
    let mut spans = Vec::new();
    for event in events {
        match event.unwrap_or_else(|error| panic!("highlighting failed: {error}")) {
            HighlightEvent::HighlightStart(highlight) => stack.push(highlight.0),
            HighlightEvent::HighlightEnd => {
                stack.pop();
            }
            HighlightEvent::Source { start, end } => {
                if let Some(&index) = stack.last() {
                    spans.push((position(start), position(end), names[index].clone()));
                }
            }
        }
    }
    spans
}

/// Checks every assertion; returns one message per failed assertion.
fn check(assertions: &[Assertion], spans: &[(Pos, Pos, String)]) -> Vec<String> {
    let mut failures = Vec::new();
    let mut first = 0;
    for assertion in assertions {
        let (row, column) = assertion.position;
        let end_column = column + assertion.length - 1;
        let mut seen = Vec::new();
        let mut passed = false;
        for (start, end, name) in &spans[first..] {
            if *end <= assertion.position {
                first += 1;
                continue;
            }
            if start.0 > row || (start.0 == row && start.1 > end_column) {
                break;
            }
            if (*name == assertion.capture) != assertion.negative {
                passed = true;
                break;
            }
            seen.push(name.as_str());
        }
        if !passed {
            failures.push(format!(
                "row {row}, column {end_column} (0-based): expected {}{}, found {}",
                if assertion.negative { "!" } else { "" },
                assertion.capture,
                if seen.is_empty() {
                    "no highlight".to_owned()
                } else {
                    seen.join(", ")
                }
            ));
        }
    }
    failures
}

fn highlight_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = fs::read_dir(dir).unwrap_or_else(|error| {
        panic!(
            "cannot read highlight test directory {}: {error}",
            dir.display()
        )
    });
    let mut paths: Vec<PathBuf> = entries
        .map(|entry| entry.expect("readable directory entry").path())
        .collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            highlight_files(&path, out);
        } else {
            out.push(path);
        }
    }
}

#[test]
fn highlight_assertions() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("test")
        .join("highlight");
    let mut files = Vec::new();
    highlight_files(&dir, &mut files);
    assert!(
        !files.is_empty(),
        "no files under {}: the highlight test would pass vacuously",
        dir.display()
    );

    let mut config = HighlightConfiguration::new(
        language(),
        "anyscript",
        tree_sitter_anyscript::HIGHLIGHTS_QUERY,
        "",
        tree_sitter_anyscript::LOCALS_QUERY,
    )
    .unwrap_or_else(|error| panic!("highlights.scm / locals.scm do not compile: {error}"));
    // As `tree-sitter test` does: every capture name is a highlight name.
    let names: Vec<String> = config
        .names()
        .iter()
        .map(|name| (*name).to_owned())
        .collect();
    config.configure(&names);

    let mut total = 0;
    let mut report = String::new();
    for file in &files {
        let shown = file
            .strip_prefix(&dir)
            .unwrap_or(file)
            .display()
            .to_string();
        let source = fs::read(file).unwrap_or_else(|error| panic!("cannot read {shown}: {error}"));
        let assertions = match parse_assertions(&source) {
            Ok(assertions) => assertions,
            Err(error) => {
                report.push_str(&format!("\n{shown}: {error}"));
                continue;
            }
        };
        if assertions.is_empty() {
            report.push_str(&format!("\n{shown}: holds no assertion"));
            continue;
        }
        total += assertions.len();
        let spans = highlights(&config, &names, &source);
        for failure in check(&assertions, &spans) {
            report.push_str(&format!("\n{shown}: {failure}"));
        }
    }
    eprintln!("highlight: {total} assertions in {} files", files.len());
    assert!(report.is_empty(), "highlight assertions failed:{report}");
}

#[cfg(test)]
mod format {
    use super::*;

    #[test]
    fn reads_arrows_like_the_cli() {
        let (caret, length, negative, name) = parse_comment("//   ^^^ keyword.directive").unwrap();
        assert_eq!(
            (caret, length, negative, name.as_str()),
            (Some(5), 3, false, "keyword.directive")
        );
        let (caret, length, negative, name) = parse_comment("// <- !type").unwrap();
        assert_eq!(
            (caret, length, negative, name.as_str()),
            (None, 1, true, "type")
        );
        assert!(parse_comment("// a plain comment").is_none());
    }

    #[test]
    fn checks_innermost_spans_and_negations() {
        let spans = vec![
            ((1, 0), (1, 6), "type".to_owned()),
            ((1, 7), (1, 8), "variable".to_owned()),
        ];
        let at = |column, negative, capture: &str| Assertion {
            position: (1, column),
            length: 1,
            negative,
            capture: capture.to_owned(),
        };
        assert!(check(&[at(2, false, "type")], &spans).is_empty());
        assert!(check(&[at(7, true, "type")], &spans).is_empty());
        assert_eq!(check(&[at(7, false, "type")], &spans).len(), 1);
        // As in the CLI, a negative assertion where nothing is highlighted fails.
        assert_eq!(check(&[at(6, true, "type")], &spans).len(), 1);
    }
}
