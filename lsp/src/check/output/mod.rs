//! The formats of `lsp-check`, one module each and shared by its modes: the findings of a run
//! (merged over its models, or the syntax errors of `--syntax-only`, or the load of `--run`)
//! as a [`Report`], rendered by [`human`] (rustc-like, with source excerpts, via
//! `annotate-snippets`), [`json`] (the `docs/contracts.md` §2 shape), [`github`] (workflow commands),
//! [`sarif`] (SARIF 2.1.0) and [`anybody`] (AnyBody's own `ERROR(code) : file(line) : object :
//! message` lines). [`anydata`] is no report format but the HDF5 file `--output FILE.h5`
//! writes of a run's series.
//!
//! Lines and columns are 1-based; columns count bytes, as in `--syntax-only`, except in SARIF,
//! whose columns are UTF-16 code units by definition.

pub mod anybody;
pub mod anydata;
pub mod github;
pub mod human;
pub mod json;
pub mod sarif;

use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

use engine::analysis::Analysis;
use engine::diagnostics::Severity;
use engine::text::{LineCol, LineIndex};

use super::models::{Finding, Location, RelatedFinding, RunResult};
use super::{FileReport, Outcome};

pub use anybody::anybody;
pub use github::github;
pub use human::{human, summary_line};
pub use json::{json, json_value};
pub use sarif::sarif;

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

    /// The report with `policy`'s severities (`--error`, `--warn`, `--ignore`), counted anew.
    pub fn apply(&mut self, policy: &super::severity::Policy) {
        policy.apply(&mut self.findings);
        self.errors = count(&self.findings, Severity::Error);
        self.warnings = count(&self.findings, Severity::Warning);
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
                    code: human::SYNTAX_ERROR_CODE,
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
pub(super) struct Positions<'a> {
    texts: &'a HashMap<String, Arc<str>>,
    indexes: HashMap<&'a str, LineIndex>,
}

impl<'a> Positions<'a> {
    pub(super) fn new(texts: &'a HashMap<String, Arc<str>>) -> Self {
        Positions {
            texts,
            indexes: HashMap::new(),
        }
    }

    pub(super) fn text(&self, file: &str) -> Option<&'a str> {
        self.texts.get(file).map(|text| &**text)
    }

    pub(super) fn index(&mut self, file: &str) -> Option<&LineIndex> {
        let (key, text) = self.texts.get_key_value(file)?;
        Some(
            self.indexes
                .entry(key.as_str())
                .or_insert_with(|| LineIndex::new(text)),
        )
    }

    /// The 1-based line and byte column of `offset` in `file`.
    pub(super) fn line_col(&mut self, file: &str, offset: usize) -> LineCol {
        self.index(file)
            .map_or(LineCol { line: 1, column: 1 }, |index| {
                index.line_col(offset)
            })
    }

    /// The 1-based line and UTF-16 column of `offset` in `file`.
    pub(super) fn line_col_utf16(&mut self, file: &str, offset: usize) -> LineCol {
        let Some(text) = self.text(file) else {
            return LineCol { line: 1, column: 1 };
        };
        self.index(file)
            .map_or(LineCol { line: 1, column: 1 }, |index| {
                index.line_col_utf16(text, offset)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::disk::PathDisplay;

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
