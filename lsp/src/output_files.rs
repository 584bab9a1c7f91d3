//! Writing the files of a study's `AnyOutputFile` objects after a run, for `lsp-check --run`
//! and the server's runs alike: the engine makes their text, this writes it.

use engine::analysis::Analysis;
use engine::diagnostics::{Diagnostic, Severity};
use engine::mech::{self, RunResult};

/// What one run's output files did.
#[derive(Debug, Default)]
pub struct Written {
    /// Each file written (its path as the system names it) with its rows.
    pub files: Vec<(String, usize)>,
    /// The messages for the run: the engine's warnings about the files, a notice for each
    /// file written and a warning for each that could not be.
    pub messages: Vec<Diagnostic>,
}

/// Writes the files the `AnyOutputFile` objects of `result`'s study ask for, as AnyBody does
/// when an operation runs (with the steps the run did).
pub fn write(analysis: &Analysis, result: &RunResult) -> Written {
    let made = mech::output_file::output_files(analysis, result);
    let mut written = Written {
        files: Vec::new(),
        messages: made.problems,
    };
    for file in made.files {
        let path = std::path::Path::new(&file.path);
        match std::fs::write(path, &file.text) {
            Ok(()) => {
                written.messages.push(file.message(
                    Severity::Info,
                    &format!("wrote {} ({} rows)", path.display(), file.rows),
                ));
                written.files.push((path.display().to_string(), file.rows));
            }
            Err(error) => written.messages.push(file.message(
                Severity::Warning,
                &format!("cannot write {}: {error}", path.display()),
            )),
        }
    }
    written
}
