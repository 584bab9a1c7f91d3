//! The engine's entry point: analyse one model from its main file. Preprocess, parse the unit,
//! build the model, run the checks; every diagnostic points into the original files.
//!
//! [`analyze`] is what the CLI and the server call; everything it needs to read comes through the
//! [`FileProvider`].

use tree_sitter::Tree;

use crate::catalog::catalog;
use crate::diagnostics::{Diagnostic, Severity};
use crate::model::Model;
use crate::preprocess::{self, Unit};
use crate::source::{FileId, FileProvider, SourceFile};

/// Settings of one analysis.
#[derive(Debug, Clone, Default)]
pub struct AnalysisOptions {
    /// Defines and path macros given by the host.
    pub preprocess: preprocess::Options,
}

/// One analysed model.
pub struct Analysis {
    /// The preprocessed unit, with its files and source map.
    pub unit: Unit,
    /// The parse of the unit text.
    pub tree: Tree,
    /// The model tree.
    pub model: Model,
    /// Every diagnostic, in file order.
    pub diagnostics: Vec<Diagnostic>,
}

impl Analysis {
    /// The file with id `id`.
    pub fn file(&self, id: FileId) -> &SourceFile {
        self.unit.file(id)
    }

    /// The number of errors.
    pub fn error_count(&self) -> usize {
        self.diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Error)
            .count()
    }

    /// The number of warnings.
    pub fn warning_count(&self) -> usize {
        self.diagnostics
            .iter()
            .filter(|d| d.severity == Severity::Warning)
            .count()
    }
}

/// Analyses the model whose main file is at `main_path` (normalised, absolute).
pub fn analyze(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &AnalysisOptions,
) -> Analysis {
    let unit = preprocess::preprocess(provider, main_path, &options.preprocess);
    let tree = crate::syntax::parse(&unit.text);
    let model = Model::build(&tree, &unit.text, catalog());
    let mut diagnostics = unit.diagnostics.clone();
    diagnostics.extend(crate::check::check(&unit, &tree, &model, catalog()));
    diagnostics.sort_by(|a, b| {
        (a.file, a.range.start, a.range.end, a.code).cmp(&(
            b.file,
            b.range.start,
            b.range.end,
            b.code,
        ))
    });
    diagnostics.dedup();
    Analysis {
        unit,
        tree,
        model,
        diagnostics,
    }
}
