//! The GitHub format: one workflow command per finding (`::error`, `::warning`, `::notice`),
//! which GitHub Actions shows as an annotation at its place.

use std::io::{self, Write};

use engine::diagnostics::Severity;

use super::{Positions, Report};
use crate::disk::PathDisplay;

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn github_escapes() {
        assert_eq!(escape_data("50% a\nb"), "50%25 a%0Ab");
        assert_eq!(escape_property("C:\\a,b.any"), "C%3A\\a%2Cb.any");
    }
}
