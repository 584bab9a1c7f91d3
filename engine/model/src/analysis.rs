//! The engine's entry point: analyse one model from its main file. Preprocess, parse the unit,
//! build the model, run the checks; every diagnostic points into the original files.
//!
//! [`analyze`] is what the CLI and the server call; everything it needs to read comes through the
//! [`FileProvider`].

use std::ops::Range;
use std::sync::Arc;

use tree_sitter::{Node, Tree};

use crate::bvh::add_bvh_objects;
use crate::catalog::catalog;
use crate::check::CheckState;
use crate::datafile::{DATA_FILE_MALFORMED, DATA_FILE_NOT_FOUND, DataFiles, read_data_files};
use crate::inputfile::add_input_file_objects;
use crate::mocap::{C3D_UNREADABLE, add_c3d_objects};
use crate::model::{Model, ObjectId};
use crate::preprocess::splice::shift_diagnostic;
use crate::preprocess::{self, INSTANCE_NOTE, Unit};
use anyscript_syntax::diagnostics::{Diagnostic, Severity};
use anyscript_syntax::edit::TextEdit;
use anyscript_syntax::parse::{MAX_TREE_DEPTH, too_deep, too_deep_below};
use anyscript_syntax::source::{FileId, FileProvider, SourceFile};

/// Settings of one analysis.
#[derive(Debug, Clone, Default, PartialEq)]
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
    /// The model tree (shared with the re-analysis after an edit that leaves it as it is).
    pub model: Arc<Model>,
    /// Every diagnostic, in file order.
    pub diagnostics: Vec<Diagnostic>,
    /// The data files the model reads (interpolation tables), read through the provider.
    pub data_files: Arc<DataFiles>,
    /// The objects whose values shaped the objects made from C3D files and `AnyInputFile`
    /// tables (sorted): editing one means analysing in full.
    c3d_inputs: Arc<Vec<ObjectId>>,
    /// The settings it was made with.
    options: AnalysisOptions,
    /// The main file's path as it was asked for (the unit has the spelling that exists).
    main_path: String,
    /// What the checks keep for the next re-analysis.
    checks: CheckState,
    /// How much of the previous analysis it reused.
    reuse: Reuse,
    /// The unit parse nests deeper than [`MAX_TREE_DEPTH`]: `tree` is then the parse of an
    /// empty text and the model is empty, so that no recursive walk meets the deep tree; the
    /// next analysis cannot reuse this one.
    nested_too_deep: bool,
}

/// How a re-analysis was made from the previous one (for logs, tests and benchmarks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Reuse {
    /// Preprocessed, parsed, built and checked from scratch (the unit parse may still reuse
    /// the previous tree).
    Full,
    /// The unit was patched from the previous one and re-parsed from the edit; the model was
    /// built and checked in full.
    PatchedUnit,
    /// The unit and the model were patched, and only the objects that the edited value can
    /// reach were checked again.
    PatchedValue,
    /// The edit left the unit text as it was (a comment, blanks, an inactive branch): only
    /// places in the edited file moved.
    UnitUnchanged,
}

impl Analysis {
    /// The file with id `id`.
    pub fn file(&self, id: FileId) -> &SourceFile {
        self.unit.file(id)
    }

    /// The files of the model that a provider read (the virtual ones left out), in the order
    /// they were read: what a host watches, counts and lists as the model's files.
    pub fn real_files(&self) -> impl Iterator<Item = &SourceFile> {
        self.unit.files.iter().filter(|file| !file.is_virtual())
    }

    /// How much of the previous analysis this one reused.
    pub fn reuse(&self) -> Reuse {
        self.reuse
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

/// [`analyze`], with `beside` run on the analysis as soon as its model is built, side by side
/// with the checks (on another core when the pool has one): what a host does next with a model
/// that reads only the model, the files and the data files (the mechanics' load warnings) need
/// not wait for the checks.
///
/// The analysis `beside` is given is the one returned, before the checks: its `diagnostics` are
/// empty (a host that acts on the model's errors decides with the returned analysis). For a unit
/// nested too deep to build, `beside` runs after, on the analysis returned.
pub fn analyze_beside<T: Send>(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &AnalysisOptions,
    beside: impl FnOnce(&Analysis) -> T + Send,
) -> (Analysis, T) {
    let (unit, tree) = preprocessed_and_parsed(provider, main_path, options);
    Settings {
        options,
        main_path,
        provider,
    }
    .built_beside(unit, tree, Reuse::Full, beside)
}

/// Analyses again after a change, reusing the previous analysis of the same main file.
///
/// When one file changed and the change stays inside ordinary code (no directive, brace, macro
/// or template name; see [`preprocess::splice`]), the unit is patched instead of preprocessed
/// again, and the unit parse is re-done incrementally from the edit. When the edit also stays
/// inside one value that is not a reference's, the model is patched
/// ([`Model::with_values_replaced`]) and only the objects that the value can reach are checked
/// again ([`crate::check::recheck_value`]). Anything else is analysed in full, with the unit
/// parse still re-done incrementally over the span of the unit that differs. Either way the
/// result is the analysis [`analyze`] would give (tests compare the two on random edits).
///
/// Files are compared by their text: the previous analysis is taken to hold for files it did
/// not read. After a file was created or deleted (an include that was missing may now resolve,
/// an `#ifpathexists` may decide otherwise), pass no previous analysis.
pub fn analyze_after(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &AnalysisOptions,
    previous: Option<&Analysis>,
) -> Analysis {
    // A model nested too deep kept no tree of its unit to re-parse from.
    let previous = previous.filter(|previous| !previous.nested_too_deep);
    if let Some(previous) = previous
        && let Some(analysis) = reanalyze_one_file(provider, main_path, options, previous)
    {
        return analysis;
    }
    let Some(previous) = previous else {
        let (unit, tree) = preprocessed_and_parsed(provider, main_path, options);
        return Settings {
            options,
            main_path,
            provider,
        }
        .built(unit, tree, Reuse::Full);
    };
    let unit = preprocess::preprocess(provider, main_path, &options.preprocess);
    let tree = match previous {
        previous if previous.unit.text == unit.text => previous.tree.clone(),
        previous => {
            let edit = TextEdit::between(&previous.unit.text, &unit.text);
            let input = anyscript_syntax::parse::replace_edit(
                &previous.unit.text,
                edit.start..edit.old_end,
                &unit.text[edit.start..edit.new_end],
            );
            anyscript_syntax::parse::SyntaxParser::new().reparse(&unit.text, &previous.tree, &input)
        }
    };
    Settings {
        options,
        main_path,
        provider,
    }
    .built(unit, tree, Reuse::Full)
}

/// The unit of the model at `main_path` and its parse, made as the preprocessor writes the text:
/// the parse reads each piece of it as it is sent, on a second core when the pool has a free
/// one, so that a cold load takes about the parse's time rather than the preprocessor's and
/// the parse's. On a pool of one thread the preprocessor runs to its end first, then the parse.
fn preprocessed_and_parsed(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &AnalysisOptions,
) -> (Unit, Tree) {
    let (pieces, received) = std::sync::mpsc::channel();
    rayon::join(
        move || preprocess::preprocess_streaming(provider, main_path, &options.preprocess, pieces),
        move || anyscript_syntax::parse::SyntaxParser::new().parse_pieces(received),
    )
}

/// What the checks of a model found, and what they keep.
struct Found {
    diagnostics: Vec<Diagnostic>,
    data_files: Arc<DataFiles>,
    c3d_inputs: Arc<Vec<ObjectId>>,
    checks: CheckState,
}

/// What an analysis was asked for with.
#[derive(Clone, Copy)]
struct Settings<'a> {
    options: &'a AnalysisOptions,
    main_path: &'a str,
    provider: &'a dyn FileProvider,
}

impl Settings<'_> {
    /// The analysis of `unit` parsed as `tree`: the model built and checked in full.
    fn built(self, unit: Unit, tree: Tree, reuse: Reuse) -> Analysis {
        self.built_beside(unit, tree, reuse, |_| ()).0
    }

    /// [`Self::built`], with `beside` run on the analysis before its checks, side by side with
    /// them (see [`analyze_beside`]).
    fn built_beside<T: Send>(
        self,
        unit: Unit,
        tree: Tree,
        reuse: Reuse,
        beside: impl FnOnce(&Analysis) -> T + Send,
    ) -> (Analysis, T) {
        if let Some(deep) = too_deep(&tree, MAX_TREE_DEPTH) {
            let range = deep.byte_range();
            let analysis = self.nested_too_deep(unit, range, reuse);
            let besides = beside(&analysis);
            return (analysis, besides);
        }
        let mut model = Model::build(&tree, &unit.text, catalog());
        // The objects made from C3D files go in before the checks, which resolve names in them.
        let mut made = add_c3d_objects(self.provider, &unit, &mut model, catalog());
        let tables = add_input_file_objects(self.provider, &unit, &mut model, catalog());
        made.merge(tables);
        made.merge(add_bvh_objects(self.provider, &unit, &mut model, catalog()));
        // The data files depend on the model alone: read before the checks, so that `beside`
        // sees them.
        let (data_files, mut unreadable) = read_data_files(self.provider, &unit, &model, catalog());
        unreadable.extend(made.diagnostics);
        let before_checks = Found {
            diagnostics: Vec::new(),
            data_files: Arc::new(data_files),
            c3d_inputs: Arc::new(made.inputs),
            checks: CheckState::default(),
        };
        let mut analysis = self.assembled(unit, tree, Arc::new(model), before_checks, reuse);
        let ((found, checks), besides) = rayon::join(
            || {
                crate::check::check_keeping_state(
                    &analysis.unit,
                    &analysis.tree,
                    &analysis.model,
                    catalog(),
                )
            },
            || beside(&analysis),
        );
        analysis.diagnostics = merged(&analysis.unit, found, unreadable);
        analysis.checks = checks;
        (analysis, besides)
    }

    /// The analysis of a unit whose parse is too deep to walk: the preprocessor's diagnostics
    /// and `nesting-too-deep` at `deep` (the unit range of the first node past the limit), an
    /// empty model, and the parse of an empty text in place of the unit's.
    fn nested_too_deep(self, unit: Unit, deep: Range<usize>, reuse: Reuse) -> Analysis {
        let empty_tree = anyscript_syntax::parse::parse("");
        let model = Model::build(&empty_tree, "", catalog());
        let mut diagnostics = unit.diagnostics.clone();
        // Point at the first character of the deep node: its range can be megabytes.
        let at = deep.start..(deep.start + 1).min(deep.end.max(deep.start));
        if let Some(location) = unit.source_location(at) {
            diagnostics.push(Diagnostic::error(
                location.file,
                location.range,
                "nesting-too-deep",
                format!(
                    "This is nested too deeply to analyse: more than {MAX_TREE_DEPTH} levels of \
                     braces, brackets, parentheses or operators. The model is not checked \
                     further; split the expression or the folder."
                ),
            ));
        }
        let found = Found {
            diagnostics,
            data_files: Arc::new(DataFiles::default()),
            c3d_inputs: Arc::new(Vec::new()),
            checks: CheckState::default(),
        };
        let mut analysis = self.assembled(unit, empty_tree, Arc::new(model), found, reuse);
        analysis.nested_too_deep = true;
        analysis
    }

    fn assembled(
        self,
        unit: Unit,
        tree: Tree,
        model: Arc<Model>,
        found: Found,
        reuse: Reuse,
    ) -> Analysis {
        let Found {
            diagnostics,
            data_files,
            c3d_inputs,
            checks,
        } = found;
        Analysis {
            unit,
            tree,
            model,
            diagnostics,
            data_files,
            c3d_inputs,
            options: self.options.clone(),
            main_path: self.main_path.to_owned(),
            checks,
            reuse,
            nested_too_deep: false,
        }
    }
}

/// How many class template instances a diagnostic in a template's body names; a template made
/// a hundred times gives one diagnostic, not a hundred related places.
const MAX_INSTANCES_NAMED: usize = 8;

/// The preprocessor's diagnostics, the checks' and the unreadable data files', in file order,
/// without repeats: the same mistake in a class template's body, made by several instances, is
/// one diagnostic with their places (up to [`MAX_INSTANCES_NAMED`]) beside it, and the message
/// of the first (the messages may name the instance: "looked in Main.Seg.Node1").
pub fn merged(
    unit: &Unit,
    checks: Vec<Diagnostic>,
    data_files: Vec<Diagnostic>,
) -> Vec<Diagnostic> {
    let mut diagnostics = unit.diagnostics.clone();
    // AnyBody stops at an include it cannot open. What the file would have declared (objects,
    // class templates) is not known, so the names and classes nothing declares follow from
    // that one mistake: it is the one reported (they are, once the file is found, if they are
    // still unresolved).
    let include_missing = unit.an_include_is_unread();
    let follows_from_missing_include =
        |diagnostic: &Diagnostic| matches!(diagnostic.code, "unresolved-object" | "unknown-class");
    diagnostics.extend(
        checks
            .into_iter()
            .filter(|diagnostic| !(include_missing && follows_from_missing_include(diagnostic))),
    );
    diagnostics.extend(data_files);
    diagnostics.sort_by(|a, b| {
        (a.file, a.range.start, a.range.end, a.code).cmp(&(
            b.file,
            b.range.start,
            b.range.end,
            b.code,
        ))
    });
    diagnostics.dedup_by(|later, kept| {
        let in_instances = |diagnostic: &Diagnostic| {
            (diagnostic.related.iter()).any(|related| related.message == INSTANCE_NOTE)
        };
        let same = later.file == kept.file
            && later.range == kept.range
            && later.code == kept.code
            && later.severity == kept.severity
            && (later.message == kept.message || in_instances(later) && in_instances(kept));
        if same {
            for related in later.related.drain(..) {
                if !kept.related.contains(&related) && kept.related.len() < MAX_INSTANCES_NAMED {
                    kept.related.push(related);
                }
            }
        }
        same
    });
    diagnostics
}

/// The re-analysis after an edit of one file, patched from `previous`; `None` when the edit
/// needs a full analysis (or more than one file changed).
fn reanalyze_one_file(
    provider: &dyn FileProvider,
    main_path: &str,
    options: &AnalysisOptions,
    previous: &Analysis,
) -> Option<Analysis> {
    if previous.options != *options || previous.main_path != main_path {
        return None;
    }
    let settings = Settings {
        options,
        main_path,
        provider,
    };
    let mut changed = None;
    for (index, file) in previous.unit.files.iter().enumerate() {
        if file.is_virtual() {
            continue;
        }
        let text = provider.read(&file.path)?;
        if Arc::ptr_eq(&text, &file.text) || *text == *file.text {
            continue;
        }
        if changed.is_some() {
            return None;
        }
        changed = Some((FileId(index as u32), text));
    }
    let Some((file, text)) = changed else {
        // Nothing changed (a save, a re-open): the previous analysis stands.
        return Some(settings.assembled(
            previous.unit.clone(),
            previous.tree.clone(),
            Arc::clone(&previous.model),
            Found {
                diagnostics: previous.diagnostics.clone(),
                data_files: Arc::clone(&previous.data_files),
                c3d_inputs: Arc::clone(&previous.c3d_inputs),
                checks: previous.checks.clone(),
            },
            Reuse::UnitUnchanged,
        ));
    };
    let spliced = preprocess::splice::splice(&previous.unit, file, text)?;
    let unit = spliced.unit;
    let file_edit = spliced.file_edit;
    if spliced.unit_edits.is_empty() {
        // A comment, blanks or an inactive branch: the unit text, and with it the tree, the
        // model and every check, is the same; only the places in the file move.
        let diagnostics = previous
            .diagnostics
            .iter()
            .map(|d| shift_diagnostic(d, file, &file_edit))
            .collect();
        return Some(settings.assembled(
            unit,
            previous.tree.clone(),
            Arc::clone(&previous.model),
            Found {
                diagnostics,
                data_files: Arc::clone(&previous.data_files),
                c3d_inputs: Arc::clone(&previous.c3d_inputs),
                checks: previous.checks.shifted(file, &file_edit),
            },
            Reuse::UnitUnchanged,
        ));
    }
    let unit_edits = spliced.unit_edits;
    let mut edited = previous.tree.clone();
    for (edit, moved) in with_moves(&unit_edits) {
        // Each edit is in the offsets the ones before it made: the text before it is the new
        // text's, the text it removed the old one's.
        let old_start = edit.start.saturating_add_signed(-moved);
        let removed = &previous.unit.text[old_start..old_start + (edit.old_end - edit.start)];
        edited.edit(&anyscript_syntax::parse::input_edit(
            &unit.text[..edit.start],
            removed,
            &unit.text[edit.start..edit.new_end],
        ));
    }
    let tree = anyscript_syntax::parse::SyntaxParser::new().parse_after(&unit.text, &edited);
    // `value_edits` measures the depth of the new values only (the tree around them is the
    // previous one, which was within the limit); `built` measures the whole tree.
    let patched = value_edits(previous, &edited, &tree, &unit.text, &unit_edits)
        .and_then(|replaced| previous.model.with_values_replaced(replaced, &unit_edits));
    let Some((model, changed_objects)) = patched else {
        return Some(settings.built(unit, tree, Reuse::PatchedUnit));
    };
    if crate::mocap::touches(&previous.c3d_inputs, &changed_objects) {
        return Some(settings.built(unit, tree, Reuse::PatchedUnit));
    }
    let Some((found, checks)) = crate::check::recheck_value(
        &unit,
        &tree,
        &model,
        catalog(),
        &previous.checks,
        file,
        &file_edit,
        &unit_edits,
        &changed_objects,
    ) else {
        return Some(settings.built(unit, tree, Reuse::PatchedUnit));
    };
    // Only an edit of a `FileName` can change which data files the model reads.
    let names_a_file = changed_objects
        .iter()
        .any(|&id| &*model.object(id).name == "FileName");
    if names_a_file && !previous.c3d_inputs.is_empty() {
        // The C3D files' findings are made with the objects: all again.
        return Some(settings.built(unit, tree, Reuse::PatchedUnit));
    }
    let (data_files, unreadable) = if names_a_file {
        let (files, unreadable) = read_data_files(provider, &unit, &model, catalog());
        (Arc::new(files), unreadable)
    } else {
        let unreadable = previous
            .diagnostics
            .iter()
            .filter(|d| {
                d.code == DATA_FILE_NOT_FOUND
                    || d.code == C3D_UNREADABLE
                    || d.code == DATA_FILE_MALFORMED
            })
            .map(|d| shift_diagnostic(d, file, &file_edit))
            .collect();
        (Arc::clone(&previous.data_files), unreadable)
    };
    let diagnostics = merged(&unit, found, unreadable);
    Some(settings.assembled(
        unit,
        tree,
        Arc::new(model),
        Found {
            diagnostics,
            data_files,
            c3d_inputs: Arc::clone(&previous.c3d_inputs),
            checks,
        },
        Reuse::PatchedValue,
    ))
}

/// Each of `edits` (applied one after the other) with how far the edits before it moved the
/// offsets: its old-text offsets are its own minus that.
fn with_moves(edits: &[TextEdit]) -> impl Iterator<Item = (&TextEdit, isize)> {
    edits.iter().scan(0isize, |moved, edit| {
        let before = *moved;
        *moved += edit.delta();
        Some((edit, before))
    })
}

/// If every unit edit stays inside the value of one statement (the same statement before and
/// after, its value no body, and the syntax around the values unchanged) and no new value nests
/// deeper than [`MAX_TREE_DEPTH`]: each old statement's unit range with its new value as an
/// expression.
fn value_edits(
    previous: &Analysis,
    edited: &Tree,
    tree: &Tree,
    text: &str,
    edits: &[TextEdit],
) -> Option<Vec<(std::ops::Range<u32>, crate::model::Expr)>> {
    let mut replaced = Vec::with_capacity(edits.len());
    let mut value_ranges = Vec::with_capacity(edits.len());
    for (edit, moved) in with_moves(edits) {
        let old_start = edit.start.saturating_add_signed(-moved);
        let old_end = edit.old_end.saturating_add_signed(-moved);
        let (old_statement, old_value) = value_statement(&previous.tree, old_start, old_end)?;
        let (new_statement, new_value) = value_statement(tree, edit.start, edit.new_end)?;
        // Where an old offset of this statement is in the new text.
        let moved = |old: usize, after_edit: bool| {
            let shift = edit.start as isize - old_start as isize;
            old.checked_add_signed(shift + if after_edit { edit.delta() } else { 0 })
        };
        if old_statement.kind() != new_statement.kind()
            || moved(old_statement.start_byte(), false) != Some(new_statement.start_byte())
            || moved(old_value.start_byte(), false) != Some(new_value.start_byte())
            || moved(old_statement.end_byte(), true) != Some(new_statement.end_byte())
            || moved(old_value.end_byte(), true) != Some(new_value.end_byte())
        {
            return None;
        }
        if too_deep_below(tree, new_value, MAX_TREE_DEPTH) {
            // Converting the deep value would recurse past the limit: `built` reports it.
            return None;
        }
        value_ranges.push(new_value.byte_range());
        let statement = old_statement.start_byte() as u32..old_statement.end_byte() as u32;
        replaced.push((statement, crate::model::value_expr(new_value, text)));
    }
    let inside_a_value = |changed: tree_sitter::Range| {
        value_ranges
            .iter()
            .any(|value| value.start <= changed.start_byte && changed.end_byte <= value.end)
    };
    if !edited.changed_ranges(tree).all(inside_a_value) {
        return None;
    }
    Some(replaced)
}

/// The innermost declaration or assignment around `start..end` whose value holds it, with that
/// value; `None` if the innermost statement's value does not hold it or is a body.
fn value_statement(tree: &Tree, start: usize, end: usize) -> Option<(Node<'_>, Node<'_>)> {
    let mut node = tree.root_node().descendant_for_byte_range(start, end)?;
    loop {
        if matches!(node.kind(), "declaration" | "assignment") {
            break;
        }
        if node.kind() == "body" {
            return None;
        }
        node = node.parent()?;
    }
    let value = node.child_by_field_name("value")?;
    if matches!(value.kind(), "body" | "default_value")
        || value.start_byte() > start
        || value.end_byte() < end
    {
        return None;
    }
    Some((node, value))
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyscript_syntax::source::MemoryFiles;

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

    #[test]
    fn data_files_follow_edits_like_a_fresh_analysis() {
        let main = "Main = {\n  AnyVar a = 1;\n  AnyFunInterpol F = {\n    Type = PiecewiseLinear;\n    FileName = \"one.txt\";\n  };\n};\n";
        let options = AnalysisOptions::default();
        let mut files = MemoryFiles::new();
        files.insert("/m/main.any", main);
        files.insert("/m/two.txt", "0 1\n1 2\n");
        let mut previous = analyze(&files, "/m/main.any", &options);
        assert_eq!(previous.error_count(), 1, "{:#?}", previous.diagnostics);
        // A value elsewhere (the previous data files and their error stay, moved), then the
        // file's name (read again), then back.
        for text in [
            main.replacen("a = 1;", "a = 12345;", 1),
            main.replacen("a = 1;", "a = 12345;", 1)
                .replacen("one.txt", "two.txt", 1),
            main.replacen("one.txt", "two.txt", 1),
        ] {
            files.insert("/m/main.any", &text);
            let again = analyze_after(&files, "/m/main.any", &options, Some(&previous));
            let fresh = analyze(&files, "/m/main.any", &options);
            assert_eq!(again.diagnostics, fresh.diagnostics, "{text}");
            assert_eq!(again.data_files, fresh.data_files, "{text}");
            assert_eq!(again.reuse(), Reuse::PatchedValue, "{text}");
            previous = again;
        }
        assert_eq!(previous.error_count(), 0);
        let table = previous.data_files.values().next().expect("one table");
        assert_eq!(table.path, "/m/two.txt");
        assert!(table.text.is_some());
    }

    #[test]
    fn a_fatal_message_at_load_stops_the_checks() {
        let fixture = r#"//- /m/main.any
#define FORBID (Why) AnyMessage Forbidden = { TriggerPreProcess = On; Type = MSG_ErrorFatal; Message = Why; };
Main = {
  AnyFolder Body = {
    FORBID ("This combination is not allowed")
  };
  AnyVar Broken = .Nowhere;
};
"#;
        let analysis = analyze(
            &MemoryFiles::from_fixture(fixture),
            "/m/main.any",
            &AnalysisOptions::default(),
        );
        let found: Vec<(&str, &str)> = analysis
            .diagnostics
            .iter()
            .map(|d| (d.code, d.message.as_str()))
            .collect();
        assert_eq!(
            found,
            [(
                "fatal-message",
                "Main.Body.Forbidden : This combination is not allowed"
            )]
        );
        // A warning-only message, or one not raised at load, is no fatal error.
        let quiet = fixture.replace("MSG_ErrorFatal", "MSG_Warning");
        let analysis = analyze(
            &MemoryFiles::from_fixture(&quiet),
            "/m/main.any",
            &AnalysisOptions::default(),
        );
        assert_eq!(
            analysis
                .diagnostics
                .iter()
                .map(|d| d.code)
                .collect::<Vec<_>>(),
            ["unresolved-object"]
        );
    }
}
