//! The SARIF format: a SARIF 2.1.0 log of one run of the `lsp-check` tool, one rule per code
//! seen, for code-scanning services.

use std::collections::HashMap;
use std::io::{self, Write};

use engine::diagnostics::Severity;
use serde_json::json;

use super::super::models::Location;
use super::{Positions, Report};
use crate::disk::PathDisplay;
use crate::uri::percent_encode_into;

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
    // SARIF viewers expect a drive as `file:///C:/...`, so its colon is kept.
    match path.split_at_checked(2) {
        Some((drive, rest)) if drive.as_bytes()[1] == b':' => {
            percent_encode_into(&drive[..1], &mut encoded);
            encoded.push(':');
            percent_encode_into(rest, &mut encoded);
        }
        _ => percent_encode_into(path, &mut encoded),
    }
    encoded
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uris() {
        assert_eq!(file_uri("/a b/c+.any"), "file:///a%20b/c%2B.any");
        assert_eq!(file_uri("C:/Models/x.any"), "file:///C:/Models/x.any");
        assert_eq!(percent_encode("AnyBody+ammr/x.any"), "AnyBody%2Bammr/x.any");
    }
}
