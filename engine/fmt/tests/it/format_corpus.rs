//! Runs the formatter over a real AnyScript corpus.
//!
//! Set `ANYSCRIPT_CORPUS` to the folder that holds `AnyBody+ammr` and `AnyBody+tutorials`;
//! every `.any` file under those two is formatted, and for each the test asserts that
//! (a) the token stream is unchanged: the preprocessor's tokens (kind and text) and the
//!     comments (each comment line trimmed) are the same, checked here independently of the
//!     formatter's own check, which must not have rejected the result either;
//! (b) formatting is idempotent: `format(format(x)) == format(x)`;
//! (c) line ends are kept: a file that uses one line end throughout still does, and whether it
//!     ends with a line end (ignoring blanks after it) is kept.
//!
//! It prints the number of files, of files the formatter changes, and the failures.

use anyscript_fmt::{FormatOptions, format, try_format};
use anyscript_syntax::lexer::{TokenKind, tokenize};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn any_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            any_files(&path, out);
        } else if path
            .extension()
            .is_some_and(|ext| ext.eq_ignore_ascii_case("any"))
        {
            out.push(path);
        }
    }
}

/// The code tokens (kind, text) of `text`, as the preprocessor's lexer sees them.
fn code_tokens(text: &str) -> Vec<(TokenKind, &str)> {
    tokenize(text)
        .iter()
        .map(|token| (token.kind, token.raw(text)))
        .collect()
}

/// The comments of `text`, each line trimmed.
fn comments(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    let mut rest = text;
    while let Some(index) = rest.find(['"', '/']) {
        let tail = &rest[index..];
        if let Some(string) = tail.strip_prefix('"') {
            let end = string.find(['"', '\n', '\r']).map_or(tail.len(), |i| {
                i + 1 + usize::from(string.as_bytes()[i] == b'"')
            });
            rest = &tail[end..];
        } else if tail.starts_with("//") {
            let end = tail.find('\n').unwrap_or(tail.len());
            found.push(tail[..end].trim().to_owned());
            rest = &tail[end..];
        } else if let Some(body) = tail.strip_prefix("/*") {
            let end = body.find("*/").map_or(tail.len(), |i| i + 4);
            let lines: Vec<&str> = tail[..end].split('\n').map(str::trim).collect();
            found.push(lines.join("\n"));
            rest = &tail[end..];
        } else {
            rest = &tail[1..];
        }
    }
    found
}

#[derive(PartialEq, Eq, Debug)]
enum Ends {
    Lf,
    Crlf,
    Mixed,
    None,
}

fn line_ends(text: &str) -> Ends {
    let lf = text.matches('\n').count();
    let crlf = text.matches("\r\n").count();
    match (lf, crlf) {
        (0, _) => Ends::None,
        (n, c) if n == c => Ends::Crlf,
        (_, 0) => Ends::Lf,
        _ => Ends::Mixed,
    }
}

/// The failures of one file, and whether formatting changed it.
fn check(text: &str, options: &FormatOptions) -> (bool, Vec<String>) {
    let mut failures = Vec::new();
    let once = match try_format(text, options) {
        Ok(once) => once,
        Err(error) => {
            return (
                false,
                vec![format!("rejected by the safety check: {error}")],
            );
        }
    };
    if code_tokens(text) != code_tokens(&once) {
        failures.push("the token stream changed".to_owned());
    }
    if comments(text) != comments(&once) {
        failures.push("a comment changed".to_owned());
    }
    let twice = format(&once, options);
    if twice != once {
        let line = once
            .lines()
            .zip(twice.lines())
            .position(|(a, b)| a != b)
            .map_or(0, |index| index + 1);
        failures.push(format!("not idempotent (first difference at line {line})"));
    }
    let before = line_ends(text);
    if before != Ends::Mixed && line_ends(&once) != before {
        failures.push(format!(
            "line ends changed: {before:?} became {:?}",
            line_ends(&once)
        ));
    }
    // Blanks after the last line end are trailing blanks of an empty last line: they go.
    let ends_with_line_end = |text: &str| text.trim_end_matches([' ', '\t']).ends_with('\n');
    if ends_with_line_end(text) != ends_with_line_end(&once) {
        failures.push("the final line end changed".to_owned());
    }
    (once != text, failures)
}

#[test]
fn formats_every_corpus_file_safely_and_idempotently() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS") else {
        println!("ANYSCRIPT_CORPUS is not set: formatter corpus test skipped");
        return;
    };
    let corpus = PathBuf::from(corpus);
    let mut files = Vec::new();
    for part in ["AnyBody+ammr", "AnyBody+tutorials"] {
        any_files(&corpus.join(part), &mut files);
    }
    assert!(
        !files.is_empty(),
        "no .any files under {}",
        corpus.display()
    );
    let started = Instant::now();
    let options = FormatOptions::default();
    let results: Vec<(PathBuf, bool, Vec<String>)> = files
        .par_iter()
        .map(|path| {
            let bytes = std::fs::read(path).unwrap_or_default();
            let text = anyscript_syntax::text::decode(&bytes);
            let (changed, failures) = check(&text, &options);
            (path.clone(), changed, failures)
        })
        .collect();
    let elapsed = started.elapsed();
    let changed = results.iter().filter(|(_, changed, _)| *changed).count();
    let failed: Vec<_> = results
        .iter()
        .filter(|(_, _, failures)| !failures.is_empty())
        .collect();
    println!(
        "formatter corpus: {} files, {} changed, {} failures, {:.1} s",
        results.len(),
        changed,
        failed.len(),
        elapsed.as_secs_f64()
    );
    for (path, _, failures) in &failed {
        let shown = path.strip_prefix(&corpus).unwrap_or(path);
        println!("  {}: {}", shown.display(), failures.join("; "));
    }
    assert!(failed.is_empty(), "{} files failed", failed.len());
}
