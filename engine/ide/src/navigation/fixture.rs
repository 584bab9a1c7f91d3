//! Test helpers: analyse an inline multi-file model (`//- /path` markers) and find positions in
//! it by the text around them.

use anyscript_model::analysis::{Analysis, AnalysisOptions, analyze};
use anyscript_model::preprocess::SourceLocation;
use anyscript_syntax::source::{FileId, MemoryFiles};

/// Analyses a fixture whose main file is `/main.any`.
pub fn analyse(fixture: &str) -> Analysis {
    let files = MemoryFiles::from_fixture(fixture);
    analyze(&files, "/main.any", &AnalysisOptions::default())
}

/// The file `path` of an analysis.
pub fn file(analysis: &Analysis, path: &str) -> FileId {
    analysis
        .unit
        .file_by_path(path)
        .unwrap_or_else(|| panic!("{path} is not in the model"))
}

/// The offset of `needle` in `path`, plus `shift`.
pub fn at(analysis: &Analysis, path: &str, needle: &str, shift: usize) -> (FileId, usize) {
    let id = file(analysis, path);
    let text = &analysis.file(id).text;
    let offset = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} is not in {path}"));
    (id, offset + shift)
}

/// `path:line:column text` of a location, for snapshots.
pub fn show(analysis: &Analysis, location: &SourceLocation) -> String {
    let source = analysis.file(location.file);
    let position = source.lines.line_col(location.range.start);
    let text = source.text.get(location.range.clone()).unwrap_or("");
    format!(
        "{}:{}:{} {text:?}",
        source.path, position.line, position.column
    )
}
