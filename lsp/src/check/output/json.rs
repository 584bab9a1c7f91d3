//! The JSON format: one object, `{"diagnostics": [...], "summary": {...}}`, the same for the
//! check, `--syntax-only` and `--run` (which adds its runs to it).

use std::io::{self, Write};

use serde::Serialize;

use super::{Positions, Report};
use crate::disk::PathDisplay;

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
