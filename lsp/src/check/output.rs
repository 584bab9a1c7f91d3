//! Renders a [`Report`] (the findings of one `lsp-check` run, merged over its models) in each
//! format: human (rustc-like, with source excerpts, via `annotate-snippets`), JSON (the
//! `DESIGN.md` shape), GitHub workflow commands, SARIF 2.1.0 and AnyBody's own
//! `ERROR(code) : file(line) : object : message` lines.
//!
//! Lines and columns are 1-based; columns count bytes, as in `--syntax-only`, except in SARIF,
//! whose columns are UTF-16 code units by definition.

use std::collections::{BTreeMap, HashMap};
use std::io::{self, Write};
use std::sync::Arc;

use annotate_snippets::{AnnotationKind, Group, Level, Renderer, Snippet};
use engine::diagnostics::Severity;
use engine::text::{LineCol, LineIndex};
use serde::Serialize;
use serde_json::json;

use super::disk::PathDisplay;
use super::models::{Finding, Location, RelatedFinding, RunResult, anybody_line};
use engine::analysis::Analysis;

use super::{FileReport, Outcome, render};

/// The findings of a run, merged over its models, with what the renderers need.
#[derive(Debug, Default)]
pub struct Report {
    /// Every finding once (identical file, range, code and message from several models are
    /// merged), in model order.
    pub findings: Vec<Finding>,
    /// Models analysed (each define combination of a test file counts).
    pub models: usize,
    /// Distinct real files read over all models.
    pub files: usize,
    /// Errors among `findings`.
    pub errors: usize,
    /// Warnings among `findings`.
    pub warnings: usize,
    /// Models that are test files (with their header).
    pub test_runs: usize,
    /// Test runs with an error left after the header's ignored and expected errors.
    pub failed_tests: usize,
    /// Each failed test run: the test file and its definitions (`with ...`).
    pub failed_runs: Vec<String>,
    /// The texts of the files the findings point into, by engine path.
    pub texts: HashMap<String, Arc<str>>,
    /// Shown after the summary of the human format (`--syntax-only` leftovers).
    pub label: &'static str,
}

impl Report {
    /// Merges the results of the models of one run.
    pub fn from_runs(runs: &[RunResult]) -> Report {
        let mut report = Report {
            models: runs.len(),
            label: "models",
            ..Report::default()
        };
        let mut index: HashMap<(String, usize, usize, &'static str, String), usize> =
            HashMap::new();
        // Per merged finding: the combinations of each test file it occurred in.
        let mut combinations: Vec<BTreeMap<String, (usize, Vec<RelatedFinding>)>> = Vec::new();
        let mut files = std::collections::HashSet::new();
        for run in runs {
            files.extend(run.files.iter().cloned());
            for (path, text) in &run.texts {
                report
                    .texts
                    .entry(path.clone())
                    .or_insert_with(|| Arc::clone(text));
            }
            if run.test {
                report.test_runs += 1;
                if run.errors() > 0 {
                    report.failed_tests += 1;
                    let with = if run.label.is_empty() {
                        String::new()
                    } else {
                        format!(" with {}", run.label)
                    };
                    report.failed_runs.push(format!("{}{with}", run.main));
                }
            }
            let note = run.combination.filter(|&(_, n)| n > 1).map(|(i, n)| {
                let text = report.texts.get(&run.main).cloned().unwrap_or_default();
                let lines = LineIndex::new(&text);
                let range = lines.line_range(&text, run.define_line).unwrap_or(0..0);
                let with = if run.label.is_empty() {
                    "no definitions from the header".to_owned()
                } else {
                    run.label.clone()
                };
                (
                    n,
                    RelatedFinding {
                        location: Location {
                            file: run.main.clone(),
                            range,
                        },
                        message: format!("with {with} (combination {} of {n})", i + 1),
                    },
                )
            });
            for finding in &run.findings {
                let key = (
                    finding.location.file.clone(),
                    finding.location.range.start,
                    finding.location.range.end,
                    finding.code,
                    finding.message.clone(),
                );
                let at = *index.entry(key).or_insert_with(|| {
                    report.findings.push(finding.clone());
                    combinations.push(BTreeMap::new());
                    report.findings.len() - 1
                });
                if let Some((n, note)) = &note {
                    let entry = combinations[at]
                        .entry(run.main.clone())
                        .or_insert_with(|| (*n, Vec::new()));
                    if !entry.1.contains(note) {
                        entry.1.push(note.clone());
                    }
                }
            }
        }
        for (finding, by_file) in report.findings.iter_mut().zip(combinations) {
            for (_, (n, notes)) in by_file {
                if notes.len() == n {
                    let mut note = notes[0].clone();
                    note.message =
                        format!("with every define combination of the test header ({n})");
                    finding.related.push(note);
                } else {
                    finding.related.extend(notes);
                }
            }
        }
        report.files = files.len();
        report.errors = count(&report.findings, Severity::Error);
        report.warnings = count(&report.findings, Severity::Warning);
        report
    }

    /// The diagnostics of one analysis (for `--run`), with its real files counted.
    pub fn from_analysis(analysis: &Analysis) -> Report {
        let mut report = Report {
            models: 1,
            label: "models",
            files: analysis.real_files().count(),
            ..Report::default()
        };
        for diagnostic in &analysis.diagnostics {
            report
                .findings
                .push(Finding::of(analysis, diagnostic, "Main".to_owned()));
        }
        for file in &analysis.unit.files {
            report
                .texts
                .insert(file.path.clone(), Arc::clone(&file.text));
        }
        report.errors = count(&report.findings, Severity::Error);
        report.warnings = count(&report.findings, Severity::Warning);
        report
    }

    /// The findings of `--syntax-only` (paths as the command line gave them).
    pub fn from_syntax(reports: &[FileReport]) -> Report {
        let mut report = Report {
            label: "files",
            ..Report::default()
        };
        for file in reports {
            if matches!(
                file.outcome,
                Outcome::Clean | Outcome::Errors(_) | Outcome::Known { .. }
            ) {
                report.files += 1;
            }
            let (Outcome::Errors(errors), Some(text)) = (&file.outcome, &file.text) else {
                continue;
            };
            let path = file.path.display().to_string();
            report.texts.insert(path.clone(), Arc::from(text.as_str()));
            for error in errors {
                report.findings.push(Finding {
                    location: Location {
                        file: path.clone(),
                        range: error.range.clone(),
                    },
                    severity: Severity::Error,
                    code: render::SYNTAX_ERROR_CODE,
                    message: error.message.clone(),
                    related: Vec::new(),
                    object: "Main".to_owned(),
                });
            }
        }
        report.models = report.files;
        report.errors = report.findings.len();
        report
    }
}

fn count(findings: &[Finding], severity: Severity) -> usize {
    findings.iter().filter(|f| f.severity == severity).count()
}

/// Line indexes of the report's files, built when first needed.
struct Positions<'a> {
    texts: &'a HashMap<String, Arc<str>>,
    indexes: HashMap<&'a str, LineIndex>,
}

impl<'a> Positions<'a> {
    fn new(texts: &'a HashMap<String, Arc<str>>) -> Self {
        Positions {
            texts,
            indexes: HashMap::new(),
        }
    }

    fn text(&self, file: &str) -> Option<&'a str> {
        self.texts.get(file).map(|text| &**text)
    }

    fn index(&mut self, file: &str) -> Option<&LineIndex> {
        let (key, text) = self.texts.get_key_value(file)?;
        Some(
            self.indexes
                .entry(key.as_str())
                .or_insert_with(|| LineIndex::new(text)),
        )
    }

    /// The 1-based line and byte column of `offset` in `file`.
    fn line_col(&mut self, file: &str, offset: usize) -> LineCol {
        self.index(file)
            .map_or(LineCol { line: 1, column: 1 }, |index| {
                index.line_col(offset)
            })
    }

    /// The 1-based line and UTF-16 column of `offset` in `file`.
    fn line_col_utf16(&mut self, file: &str, offset: usize) -> LineCol {
        let Some(text) = self.text(file) else {
            return LineCol { line: 1, column: 1 };
        };
        self.index(file)
            .map_or(LineCol { line: 1, column: 1 }, |index| {
                index.line_col_utf16(text, offset)
            })
    }
}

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

#[derive(Serialize)]
struct JsonOutput<'a> {
    diagnostics: Vec<JsonDiagnostic<'a>>,
    summary: JsonSummary,
}

#[derive(Serialize)]
struct JsonDiagnostic<'a> {
    file: &'a str,
    line: u32,
    column: u32,
    end_line: u32,
    end_column: u32,
    severity: &'static str,
    code: &'static str,
    message: &'a str,
    related: Vec<JsonRelated<'a>>,
}

#[derive(Serialize)]
struct JsonRelated<'a> {
    file: &'a str,
    line: u32,
    column: u32,
    message: &'a str,
}

#[derive(Serialize)]
struct JsonSummary {
    files: usize,
    errors: usize,
    warnings: usize,
}

/// Writes the JSON format: one object, `{"diagnostics": [...], "summary": {...}}`, and a newline.
pub fn json(out: &mut dyn Write, report: &Report, display: &PathDisplay) -> io::Result<()> {
    let mut positions = Positions::new(&report.texts);
    serde_json::to_writer(&mut *out, &json_output(report, display, &mut positions))
        .map_err(io::Error::other)?;
    writeln!(out)
}

/// The object of the JSON format, for a caller that adds to it (`--run` adds its runs).
pub fn json_value(report: &Report, display: &PathDisplay) -> serde_json::Value {
    let mut positions = Positions::new(&report.texts);
    serde_json::to_value(json_output(report, display, &mut positions))
        .unwrap_or(serde_json::Value::Null)
}

/// The diagnostics and summary of the JSON format.
fn json_output<'a>(
    report: &'a Report,
    display: &'a PathDisplay,
    positions: &mut Positions<'a>,
) -> JsonOutput<'a> {
    let diagnostics = report
        .findings
        .iter()
        .map(|finding| {
            let file = &finding.location.file;
            let start = positions.line_col(file, finding.location.range.start);
            let end = positions.line_col(file, finding.location.range.end);
            JsonDiagnostic {
                file: display.show(file),
                line: start.line,
                column: start.column,
                end_line: end.line,
                end_column: end.column,
                severity: finding.severity.as_str(),
                code: finding.code,
                message: &finding.message,
                related: finding
                    .related
                    .iter()
                    .map(|related| {
                        let at = positions
                            .line_col(&related.location.file, related.location.range.start);
                        JsonRelated {
                            file: display.show(&related.location.file),
                            line: at.line,
                            column: at.column,
                            message: &related.message,
                        }
                    })
                    .collect(),
            }
        })
        .collect();
    JsonOutput {
        diagnostics,
        summary: JsonSummary {
            files: report.files,
            errors: report.errors,
            warnings: report.warnings,
        },
    }
}

/// Writes one GitHub Actions workflow command per finding (`::error`, `::warning`, `::notice`).
pub fn github(out: &mut dyn Write, report: &Report, display: &PathDisplay) -> io::Result<()> {
    let mut positions = Positions::new(&report.texts);
    for finding in &report.findings {
        let command = match finding.severity {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "notice",
        };
        let file = &finding.location.file;
        let start = positions.line_col(file, finding.location.range.start);
        let end = positions.line_col(file, finding.location.range.end);
        writeln!(
            out,
            "::{command} file={},line={},col={},endLine={},endColumn={},title={}::{}",
            escape_property(display.show(file)),
            start.line,
            start.column,
            end.line,
            end.column,
            escape_property(finding.code),
            escape_data(&finding.message),
        )?;
    }
    Ok(())
}

/// Escapes the message of a workflow command.
fn escape_data(text: &str) -> String {
    text.replace('%', "%25")
        .replace('\r', "%0D")
        .replace('\n', "%0A")
}

/// Escapes a property value of a workflow command.
fn escape_property(text: &str) -> String {
    escape_data(text).replace(':', "%3A").replace(',', "%2C")
}

/// Writes one AnyBody-style line per finding: `ERROR(code) : file(line) : object : message`
/// (`WARNING(...)` for warnings).
pub fn anybody(out: &mut dyn Write, report: &Report, display: &PathDisplay) -> io::Result<()> {
    let mut positions = Positions::new(&report.texts);
    for finding in &report.findings {
        let file = &finding.location.file;
        let line = positions.line_col(file, finding.location.range.start).line;
        let text = anybody_line(finding, display.show(file), line);
        // One diagnostic, one line.
        writeln!(out, "{}", text.replace(['\r', '\n'], " "))?;
    }
    Ok(())
}

/// Writes the SARIF 2.1.0 log: one run of the `lsp-check` tool, one rule per code seen.
pub fn sarif(out: &mut dyn Write, report: &Report, display: &PathDisplay) -> io::Result<()> {
    let mut positions = Positions::new(&report.texts);
    let mut rules: Vec<&'static str> = report.findings.iter().map(|f| f.code).collect();
    rules.sort_unstable();
    rules.dedup();
    let rule_index: HashMap<&str, usize> = rules
        .iter()
        .enumerate()
        .map(|(i, code)| (*code, i))
        .collect();
    let base = display.base();
    let location = |positions: &mut Positions<'_>, location: &Location, end: bool| {
        let start = positions.line_col_utf16(&location.file, location.range.start);
        let mut region = json!({"startLine": start.line, "startColumn": start.column});
        if end {
            let stop = positions.line_col_utf16(&location.file, location.range.end);
            region["endLine"] = json!(stop.line);
            region["endColumn"] = json!(stop.column);
        }
        let shown = display.show(&location.file);
        let artifact = if shown != location.file && base.is_some() {
            json!({"uri": percent_encode(shown), "uriBaseId": "SRCROOT"})
        } else {
            json!({"uri": file_uri(&location.file)})
        };
        json!({"artifactLocation": artifact, "region": region})
    };
    let results: Vec<serde_json::Value> = report
        .findings
        .iter()
        .map(|finding| {
            let level = match finding.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
                Severity::Info => "note",
            };
            let mut result = json!({
                "ruleId": finding.code,
                "ruleIndex": rule_index.get(finding.code).copied().unwrap_or(0),
                "level": level,
                "message": {"text": finding.message},
                "locations": [{"physicalLocation": location(&mut positions, &finding.location, true)}],
            });
            if !finding.related.is_empty() {
                result["relatedLocations"] = finding
                    .related
                    .iter()
                    .enumerate()
                    .map(|(id, related)| {
                        json!({
                            "id": id,
                            "physicalLocation": location(&mut positions, &related.location, false),
                            "message": {"text": related.message},
                        })
                    })
                    .collect();
            }
            result
        })
        .collect();
    let mut run = json!({
        "tool": {"driver": {
            "name": "lsp-check",
            "version": env!("CARGO_PKG_VERSION"),
            "rules": rules.iter().map(|code| json!({
                "id": code,
                "shortDescription": {"text": code},
            })).collect::<Vec<_>>(),
        }},
        "columnKind": "utf16CodeUnits",
        "results": results,
    });
    if let Some(base) = base {
        run["originalUriBaseIds"] = json!({"SRCROOT": {"uri": file_uri(base)}});
    }
    let log = json!({
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [run],
    });
    serde_json::to_writer(&mut *out, &log).map_err(io::Error::other)?;
    writeln!(out)
}

/// A `file://` URI for an absolute engine path (`/a/b` or `C:/a/b`); other paths are only
/// percent-encoded.
fn file_uri(path: &str) -> String {
    if path.starts_with('/') {
        format!("file://{}", percent_encode(path))
    } else if path.as_bytes().get(1) == Some(&b':') {
        format!("file:///{}", percent_encode(path))
    } else {
        percent_encode(path)
    }
}

/// Percent-encodes everything in a path but unreserved characters, `/` and a drive's `:`.
fn percent_encode(path: &str) -> String {
    let mut encoded = String::with_capacity(path.len());
    for (index, byte) in path.bytes().enumerate() {
        let keep = byte.is_ascii_alphanumeric()
            || matches!(byte, b'-' | b'.' | b'_' | b'~' | b'/')
            || (byte == b':' && index == 1);
        if keep {
            encoded.push(char::from(byte));
        } else {
            encoded.push_str(&format!("%{byte:02X}"));
        }
    }
    encoded
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn github_escapes() {
        assert_eq!(escape_data("50% a\nb"), "50%25 a%0Ab");
        assert_eq!(escape_property("C:\\a,b.any"), "C%3A\\a%2Cb.any");
    }

    #[test]
    fn uris() {
        assert_eq!(file_uri("/a b/c+.any"), "file:///a%20b/c%2B.any");
        assert_eq!(file_uri("C:/Models/x.any"), "file:///C:/Models/x.any");
        assert_eq!(percent_encode("AnyBody+ammr/x.any"), "AnyBody%2Bammr/x.any");
    }

    fn finding(file: &str, range: std::ops::Range<usize>, message: &str) -> Finding {
        Finding {
            location: Location {
                file: file.to_owned(),
                range,
            },
            severity: Severity::Error,
            code: "unresolved-object",
            message: message.to_owned(),
            related: Vec::new(),
            object: "Main.M".to_owned(),
        }
    }

    fn run(main: &str, combination: Option<(usize, usize)>, findings: Vec<Finding>) -> RunResult {
        RunResult {
            main: main.to_owned(),
            label: combination.map_or(String::new(), |(i, _)| format!("-D A={i}")),
            combination,
            test: combination.is_some(),
            findings,
            expected: 0,
            ignored: 0,
            files: vec![main.to_owned(), "/m/lib.any".to_owned()],
            texts: vec![
                (
                    main.to_owned(),
                    Arc::from("//define = [{'A':0},{'A':1}]\nMain = {};\n"),
                ),
                ("/m/lib.any".to_owned(), Arc::from("AnyVar x = y;\n")),
            ],
            define_line: 1,
            elapsed: std::time::Duration::ZERO,
        }
    }

    #[test]
    fn identical_findings_of_several_models_appear_once() {
        let a = finding("/m/lib.any", 11..12, "y : Unresolved object.");
        let runs = [
            run("/m/a.main.any", None, vec![a.clone()]),
            run(
                "/m/b.main.any",
                None,
                vec![a.clone(), finding("/m/lib.any", 0..6, "other")],
            ),
        ];
        let report = Report::from_runs(&runs);
        assert_eq!(report.findings.len(), 2);
        assert_eq!(report.errors, 2);
        assert_eq!(report.files, 3);
        assert_eq!(report.models, 2);
    }

    #[test]
    fn combinations_become_notes_and_collapse_when_all_have_it() {
        let a = finding("/m/lib.any", 11..12, "y : Unresolved object.");
        let b = finding("/m/lib.any", 0..6, "only in the second");
        let runs = [
            run("/m/test_t.any", Some((0, 2)), vec![a.clone()]),
            run("/m/test_t.any", Some((1, 2)), vec![a.clone(), b.clone()]),
        ];
        let report = Report::from_runs(&runs);
        assert_eq!(report.findings.len(), 2);
        assert_eq!(report.test_runs, 2);
        assert_eq!(report.failed_tests, 2);
        assert_eq!(report.findings[0].related.len(), 1);
        assert_eq!(
            report.findings[0].related[0].message,
            "with every define combination of the test header (2)"
        );
        assert_eq!(
            report.findings[1].related[0].message,
            "with -D A=1 (combination 2 of 2)"
        );
        let mut out = Vec::new();
        anybody(&mut out, &report, &PathDisplay::relative_to(Some("/m"))).expect("write");
        assert_eq!(
            String::from_utf8_lossy(&out).lines().next(),
            Some("ERROR(unresolved-object) : lib.any(1) : Main.M : y : Unresolved object.")
        );
    }
}
