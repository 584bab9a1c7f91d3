//! The AnyBody format: one `ERROR(code) : file(line) : object : message` line per finding, as
//! AnyBody writes its own.

use std::io::{self, Write};

use super::super::models::anybody_line;
use super::{Positions, Report};
use crate::disk::PathDisplay;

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
