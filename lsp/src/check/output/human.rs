//! The human format: each finding with a rustc-like excerpt of its lines and its notes, then a
//! summary line; for `--syntax-only`, the parser's own lines with their speed.

use std::io::{self, IsTerminal, Write};

use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};
use engine::diagnostics::Severity;
use engine::syntax::{SyntaxError, SyntaxErrorKind};
use engine::text::LineIndex;

use super::super::models::Location;
use super::super::{FileReport, Outcome, Summary};
use super::{Positions, Report};
use crate::disk::PathDisplay;

/// Writes the human format: each finding with its excerpt and notes, then the summary line.
pub fn human(
    out: &mut dyn Write,
    report: &Report,
    display: &PathDisplay,
    color: bool,
) -> io::Result<()> {
    let renderer = if color {
        Renderer::styled()
    } else {
        Renderer::plain()
    };
    let mut positions = Positions::new(&report.texts);
    for finding in &report.findings {
        let level = match finding.severity {
            Severity::Error => Level::ERROR,
            Severity::Warning => Level::WARNING,
            Severity::Info => Level::INFO,
        };
        let title = level
            .primary_title(finding.message.as_str())
            .id(finding.code);
        let mut groups = Vec::new();
        let main = excerpt(
            &mut positions,
            &finding.location,
            display,
            AnnotationKind::Primary,
            None,
        );
        groups.push(match main {
            Some(snippet) => title.element(snippet),
            None => Group::with_title(title),
        });
        for related in &finding.related {
            let note = Level::NOTE.secondary_title(related.message.as_str());
            groups.push(
                match excerpt(
                    &mut positions,
                    &related.location,
                    display,
                    AnnotationKind::Context,
                    None,
                ) {
                    Some(snippet) => Group::with_title(note).element(snippet),
                    None => Group::with_title(note),
                },
            );
        }
        let help = crate::hints::command_line_help(finding.code, &finding.message);
        if let Some(help) = &help {
            groups.push(Group::with_title(
                Level::HELP.secondary_title(help.as_str()),
            ));
        }
        writeln!(out, "{}", renderer.render(&groups))?;
        writeln!(out)?;
    }
    summary_line(out, report)
}

/// The excerpt of the lines `location` spans, with the range marked.
fn excerpt<'a>(
    positions: &mut Positions<'a>,
    location: &Location,
    display: &'a PathDisplay,
    kind: AnnotationKind,
    label: Option<&'a str>,
) -> Option<Snippet<'a, annotate_snippets::Annotation<'a>>> {
    let text = positions.text(&location.file)?;
    let start = positions.line_col(&location.file, location.range.start);
    let end = positions.line_col(&location.file, location.range.end);
    let index = positions.index(&location.file)?;
    let first = index.line_start(start.line).unwrap_or(0);
    let last = index
        .line_range(text, end.line)
        .map_or(text.len(), |range| range.end)
        .max(first);
    let source = text.get(first..last)?;
    let span_start = location.range.start.saturating_sub(first).min(source.len());
    let span_end = location
        .range
        .end
        .saturating_sub(first)
        .clamp(span_start, source.len());
    let path = display.show(&location.file).to_owned();
    let annotation = kind.span(span_start..span_end);
    let annotation = match label {
        Some(label) => annotation.label(label),
        None => annotation,
    };
    Some(
        Snippet::source(source)
            .line_start(usize::try_from(start.line).unwrap_or(1))
            .path(path)
            .annotation(annotation),
    )
}

/// Writes the last line of the human format:
/// `N errors, M warnings in K models (F files)`, then `; T test runs: P passed, Q failed` when
/// test files were checked, after one `test run failed: FILE with DEFINES` line per failed run.
pub fn summary_line(out: &mut dyn Write, report: &Report) -> io::Result<()> {
    for failed in &report.failed_runs {
        writeln!(out, "test run failed: {failed}")?;
    }
    let tests = if report.test_runs > 0 {
        format!(
            "; {} test runs: {} passed, {} failed",
            report.test_runs,
            report.test_runs - report.failed_tests,
            report.failed_tests
        )
    } else {
        String::new()
    };
    writeln!(
        out,
        "{} errors, {} warnings in {} {} ({} files){tests}",
        report.errors, report.warnings, report.models, report.label, report.files
    )
}

/// The `code` of a syntax diagnostic.
pub const SYNTAX_ERROR_CODE: &str = "syntax-error";

/// Whether human output should be coloured: stdout is a terminal and `NO_COLOR` is unset.
pub fn use_color() -> bool {
    io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|value| value.is_empty())
}

/// Writes the human format of `--syntax-only`: each syntax error with its excerpt, then the
/// summary.
pub fn syntax(
    out: &mut dyn Write,
    reports: &[FileReport],
    summary: &Summary,
    color: bool,
) -> io::Result<()> {
    let renderer = if color {
        Renderer::styled()
    } else {
        Renderer::plain()
    };
    for report in reports {
        let (Outcome::Errors(errors), Some(text)) = (&report.outcome, &report.text) else {
            continue;
        };
        let index = LineIndex::new(text);
        for error in errors {
            writeln!(
                out,
                "{}:{}:{}: error[syntax]: {}",
                report.path.display(),
                error.line,
                error.column,
                error.message
            )?;
            writeln!(out, "{}", syntax_excerpt(&renderer, text, &index, error))?;
            writeln!(out)?;
        }
    }
    if !summary.known_now_clean.is_empty() {
        writeln!(
            out,
            "note: {} files listed as known-unparsable parse cleanly now; remove them from the list:",
            summary.known_now_clean.len()
        )?;
        for path in &summary.known_now_clean {
            writeln!(out, "  {}", path.display())?;
        }
    }
    if summary.unreadable > 0 {
        writeln!(out, "{} files could not be read", summary.unreadable)?;
    }
    syntax_summary_line(out, summary)
}

/// Writes the one-line summary of `--syntax-only`, the last line of its human format:
/// `parsed N files (M clean, K with errors), X.X MB in Y.YY s, Z.Z MB/s (...)`, then
/// `; skipped S files marked //expect_errors` when there are such files.
///
/// The time is the wall-clock time of reading and parsing on all threads; the parenthesis adds
/// the time spent in the parser alone, summed over threads, and its single-thread rate.
pub fn syntax_summary_line(out: &mut dyn Write, summary: &Summary) -> io::Result<()> {
    let megabytes = summary.bytes as f64 / 1e6;
    let wall = summary.wall_time.as_secs_f64();
    let parse = summary.parse_time.as_secs_f64();
    let known = if summary.known > 0 {
        format!(", {} known unparsable", summary.known)
    } else {
        String::new()
    };
    let skipped = if summary.skipped_expect_errors > 0 {
        format!(
            "; skipped {} files marked //expect_errors",
            summary.skipped_expect_errors
        )
    } else {
        String::new()
    };
    writeln!(
        out,
        "parsed {} files ({} clean, {} with errors{known}), {megabytes:.1} MB in {wall:.2} s, {:.1} MB/s ({} threads; parser alone {parse:.2} s, {:.1} MB/s single-threaded){skipped}",
        summary.parsed,
        summary.clean,
        summary.with_errors,
        rate(megabytes, wall),
        summary.threads,
        rate(megabytes, parse),
    )
}

fn rate(megabytes: f64, seconds: f64) -> f64 {
    if seconds > 0.0 {
        megabytes / seconds
    } else {
        0.0
    }
}

/// The rustc-like excerpt of the lines that `error` spans, with its range marked.
fn syntax_excerpt(
    renderer: &Renderer,
    text: &str,
    index: &LineIndex,
    error: &SyntaxError,
) -> String {
    let start = index.line_start(error.line).unwrap_or(0);
    let end = index
        .line_range(text, error.end_line)
        .map_or(text.len(), |range| range.end)
        .max(start);
    let source = text.get(start..end).unwrap_or_default();
    let span_start = error.range.start.saturating_sub(start).min(source.len());
    let span_end = error
        .range
        .end
        .saturating_sub(start)
        .clamp(span_start, source.len());
    let label = match &error.kind {
        // The message is `expected ';'` or `expected identifier`: say it at the spot.
        SyntaxErrorKind::Missing(kind) => format!(
            "{} expected here",
            error.message.strip_prefix("expected ").unwrap_or(kind)
        ),
        SyntaxErrorKind::Error => "not valid here".to_owned(),
    };
    let line_start = usize::try_from(error.line).unwrap_or(1);
    let report = [Group::with_level(Level::ERROR).element(
        Snippet::source(source).line_start(line_start).annotation(
            AnnotationKind::Primary
                .span(span_start..span_end)
                .label(label),
        ),
    )];
    renderer.render(&report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn excerpt_marks_the_span_with_line_numbers() {
        let text = "Main = {\r\n  AnyVar x = 1.0;\r\n  ) \r\n};\r\n";
        let at = text.find(')').expect("fixture has ')'");
        let error = SyntaxError {
            range: at..at + 1,
            line: 3,
            column: 3,
            end_line: 3,
            end_column: 4,
            kind: SyntaxErrorKind::Error,
            message: "unexpected ')'".to_owned(),
        };
        let rendered = syntax_excerpt(&Renderer::plain(), text, &LineIndex::new(text), &error);
        assert!(rendered.contains("3 |   ) "), "{rendered}");
        assert!(rendered.contains("^ not valid here"), "{rendered}");
        assert!(!rendered.contains('\r'), "{rendered:?}");
    }
}
