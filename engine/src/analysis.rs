//! The engine's entry point: analyse one model from its main file. Preprocess, parse the unit,
//! build the model, run the checks; every diagnostic points into the original files.
//!
//! [`analyze`] is what the CLI and the server call; everything it needs to read comes through the
//! [`FileProvider`].

use tree_sitter::{InputEdit, Tree};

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
    analyze_after(provider, main_path, options, None)
}

/// Analyses again after a change, reusing the previous analysis of the same main file: the unit
/// text is compared with the previous one, and the unit parse is re-done incrementally over the
/// span that differs (an edit that leaves the directives alone changes the unit only there).
pub fn analyze_after(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &AnalysisOptions,
    previous: Option<&Analysis>,
) -> Analysis {
    let unit = preprocess::preprocess(provider, main_path, &options.preprocess);
    let tree = match previous {
        Some(previous) if previous.unit.text == unit.text => previous.tree.clone(),
        Some(previous) => {
            let edit = unit_edit(&previous.unit.text, &unit.text);
            crate::syntax::SyntaxParser::new().reparse(&unit.text, &previous.tree, &edit)
        }
        None => crate::syntax::parse(&unit.text),
    };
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

/// The single edit that turns `old` into `new`: the common prefix and suffix stay, the middle is
/// replaced (on character boundaries).
fn unit_edit(old: &str, new: &str) -> InputEdit {
    let mut prefix = old
        .bytes()
        .zip(new.bytes())
        .take_while(|(a, b)| a == b)
        .count();
    while !old.is_char_boundary(prefix) || !new.is_char_boundary(prefix) {
        prefix -= 1;
    }
    let max_suffix = old.len().min(new.len()) - prefix;
    let mut suffix = old
        .bytes()
        .rev()
        .zip(new.bytes().rev())
        .take(max_suffix)
        .take_while(|(a, b)| a == b)
        .count();
    while !old.is_char_boundary(old.len() - suffix) || !new.is_char_boundary(new.len() - suffix) {
        suffix -= 1;
    }
    let replacement = &new[prefix..new.len() - suffix];
    crate::syntax::replace_edit(old, prefix..old.len() - suffix, replacement)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::MemoryFiles;

    #[test]
    fn reanalysis_reuses_the_unit_parse_and_agrees_with_a_fresh_one() {
        let before =
            "//- /m/main.any\nMain = { AnyFolder F = { AnyVar a = 1; AnyVar b = a; }; };\n";
        let after = "//- /m/main.any\nMain = { AnyFolder F = { AnyVar a = 1; AnyVar b = q; }; };\n";
        let options = AnalysisOptions::default();
        let first = analyze(&MemoryFiles::from_fixture(before), "/m/main.any", &options);
        assert_eq!(first.error_count(), 0);
        let files = MemoryFiles::from_fixture(after);
        let again = analyze_after(&files, "/m/main.any", &options, Some(&first));
        let fresh = analyze(&files, "/m/main.any", &options);
        assert_eq!(
            again.tree.root_node().to_sexp(),
            fresh.tree.root_node().to_sexp()
        );
        assert_eq!(again.diagnostics, fresh.diagnostics);
        assert_eq!(again.error_count(), 1);
    }
}
