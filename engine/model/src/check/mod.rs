//! The checks: syntax errors of the unit parse, what the model could not place, and the rules
//! of AnyScript that the model and the class catalog decide (unknown classes and members,
//! obligatory members, read-only members, references of the wrong class, folders assigned
//! without `&`, double initialisation, names that do not resolve). Every finding becomes one
//! [`Diagnostic`] at the place in the original files that the user wrote.
//!
//! Messages use AnyBody's own words where docs/mechanics.md records them
//! (`Obligatory initialization of member : AnyVec3 Jii is missing.`, `t : Initialization
//! denied.`, `Folder assignment expected for this object.`).

use std::collections::HashSet;
use std::ops::Range;
use std::sync::Arc;

use tree_sitter::Tree;

use crate::catalog::{Catalog, MemberKind, closest};
use crate::eval::{Evaluator, Problem};
use crate::model::{ExprKind, Finding, Model, ObjectId, ObjectKind, is_global_name};
use crate::preprocess::Unit;
use crate::preprocess::splice::shift_diagnostic;
use anyscript_syntax::diagnostics::{Diagnostic, Severity};
use anyscript_syntax::edit::TextEdit;
use anyscript_syntax::source::FileId;

mod names;

/// The class the model gives a folder that `Name = {...};` makes without a declaration.
const IMPLICIT_FOLDER_CLASS: &str = "AnyBuiltinFolder";

/// Every diagnostic of one analysed unit (the preprocessor's come separately, from the unit).
pub fn check(unit: &Unit, tree: &Tree, model: &Model, catalog: &Catalog) -> Vec<Diagnostic> {
    check_keeping_state(unit, tree, model, catalog).0
}

/// What the checks found, kept by the object each finding is about, so that a re-analysis
/// after an edit of one value re-checks only the objects the value can reach
/// ([`recheck_value`]).
#[derive(Debug, Clone, Default)]
pub struct CheckState {
    /// The syntax gate closed (the top level did not parse): only syntax errors were reported.
    gated: bool,
    /// Findings about each object's declaration or assignments (classes, members, obligatory
    /// members, references, double initialisation).
    objects: Vec<(ObjectId, Diagnostic)>,
    /// Names in each object's values that do not resolve.
    expressions: Vec<(ObjectId, Diagnostic)>,
    /// Evaluation problems, in unit ranges, before the ones inside syntax errors are dropped.
    evaluation: Vec<Problem>,
    /// Which object's value reads which: (reader, read), sorted. Shared with the state after
    /// an edit that changed no value (hundreds of thousands of pairs in a full-body model).
    reads: Arc<Vec<(ObjectId, ObjectId)>>,
    /// The same pairs as (read, reader), sorted; shared like `reads`.
    readers: Arc<Vec<(ObjectId, ObjectId)>>,
}

impl CheckState {
    /// The state of checks that stopped at the syntax gate or at a fatal message.
    fn gated() -> CheckState {
        CheckState {
            gated: true,
            ..CheckState::default()
        }
    }

    /// With `reads` complete: the reverse index, and every diagnostic (the checker's own, then
    /// the kept ones).
    fn finish(mut self, checker: Checker<'_>) -> (Vec<Diagnostic>, CheckState) {
        let mut readers: Vec<_> = self.reads.iter().map(|&(a, b)| (b, a)).collect();
        readers.sort_unstable();
        self.readers = Arc::new(readers);
        self.finish_with_readers(checker)
    }

    /// [`Self::finish`] with `readers` already the reverse index of `reads`.
    fn finish_with_readers(self, checker: Checker<'_>) -> (Vec<Diagnostic>, CheckState) {
        let mut out = checker.out;
        out.extend(self.objects.iter().map(|(_, d)| d.clone()));
        out.extend(self.expressions.iter().map(|(_, d)| d.clone()));
        out.extend(evaluation_diagnostics(
            checker.unit,
            checker.model,
            &checker.syntax_ranges,
            &self.evaluation,
        ));
        (out, self)
    }

    /// The same findings after an edit of `file` that left the unit text as it was.
    pub fn shifted(&self, file: FileId, edit: &TextEdit) -> CheckState {
        let shift = |(id, d): &(ObjectId, Diagnostic)| (*id, shift_diagnostic(d, file, edit));
        CheckState {
            gated: self.gated,
            objects: self.objects.iter().map(shift).collect(),
            expressions: self.expressions.iter().map(shift).collect(),
            evaluation: self.evaluation.clone(),
            reads: Arc::clone(&self.reads),
            readers: Arc::clone(&self.readers),
        }
    }
}

/// [`check`], also returning the state that [`recheck_value`] starts from.
pub fn check_keeping_state(
    unit: &Unit,
    tree: &Tree,
    model: &Model,
    catalog: &Catalog,
) -> (Vec<Diagnostic>, CheckState) {
    let mut checker = Checker::new(unit, model, catalog);
    checker.syntax(tree);
    if tree.root_node().is_error() || checker.braces_misplaced {
        // The parse could not close the top level: the braces do not balance from the first
        // error on, so which body a statement is in, and with it every name, is a guess. Only
        // the syntax errors are reported (AnyBody too stops at a syntax error).
        return (checker.out, CheckState::gated());
    }
    if checker.fatal_messages_among((0..model.objects().len()).map(|i| ObjectId(i as u32))) {
        // AnyBody stops loading at a fatal message raised while it reads the model: nothing
        // after it is reported.
        return (checker.out, CheckState::gated());
    }
    checker.findings();
    // The checks of each object and the evaluation of every value only read the model, so on
    // two cores they run side by side; each keeps its findings in its own order, so the result
    // is the sequential one (a pool of one thread runs them one after the other).
    let ((objects, expressions), (evaluation, reads)) = rayon::join(
        || {
            let mut objects = Vec::new();
            let mut expressions = Vec::new();
            for index in 0..model.objects().len() {
                let id = ObjectId(index as u32);
                objects.extend(checker.tagged(id, |checker| checker.object(id)));
                expressions.extend(checker.tagged(id, |checker| checker.expressions_of(id)));
            }
            (objects, expressions)
        },
        || {
            let mut evaluator = Evaluator::new(model, catalog);
            evaluator.record_reads();
            let evaluation = evaluator.check_all();
            (evaluation, evaluator.take_reads())
        },
    );
    let state = CheckState {
        objects,
        expressions,
        evaluation,
        reads: Arc::new(reads),
        ..CheckState::default()
    };
    state.finish(checker)
}

/// The checks after an edit that replaced the value of `changed` and nothing else (the model
/// is the previous one patched, see [`Model::with_values_replaced`]): findings about other
/// objects are kept and moved, the changed objects are checked again, and so is every object
/// whose value reads one, directly or through others. `file_edit` is the edit of `file`;
/// `unit_edits` those of the unit text (one per inclusion of the file). `None` when the previous checks stopped at the syntax
/// gate (there is nothing to keep).
#[allow(clippy::too_many_arguments)]
pub fn recheck_value(
    unit: &Unit,
    tree: &Tree,
    model: &Model,
    catalog: &Catalog,
    previous: &CheckState,
    file: FileId,
    file_edit: &TextEdit,
    unit_edits: &[TextEdit],
    changed: &[ObjectId],
) -> Option<(Vec<Diagnostic>, CheckState)> {
    if previous.gated {
        return None;
    }
    let mut checker = Checker::new(unit, model, catalog);
    checker.syntax(tree);
    if tree.root_node().is_error() || checker.braces_misplaced {
        return None;
    }
    // Everything whose value can change with the edited one.
    let mut affected: Vec<ObjectId> = changed.to_vec();
    let mut seen: rustc_hash::FxHashSet<ObjectId> = affected.iter().copied().collect();
    let mut next = 0;
    while let Some(&read) = affected.get(next) {
        next += 1;
        let from = previous.readers.partition_point(|&(r, _)| r < read);
        for &(_, reader) in previous.readers[from..]
            .iter()
            .take_while(|(r, _)| *r == read)
        {
            if seen.insert(reader) {
                affected.push(reader);
            }
        }
    }
    affected.sort_unstable();
    // The previous checks found no fatal message (they would have stopped): one can appear
    // only where a value changed, in a message that holds the changed or affected object.
    let messages = affected
        .iter()
        .filter_map(|&id| model.object(id).parent)
        .collect::<Vec<_>>();
    if checker.fatal_messages_among(messages.into_iter()) {
        return None;
    }
    checker.findings();
    let shift = |(id, d): &(ObjectId, Diagnostic)| (*id, shift_diagnostic(d, file, file_edit));
    let mut state = CheckState {
        objects: previous
            .objects
            .iter()
            .filter(|(id, _)| !changed.contains(id))
            .map(shift)
            .collect(),
        ..CheckState::default()
    };
    for &id in changed {
        state
            .objects
            .extend(checker.tagged(id, |checker| checker.object(id)));
    }
    state.expressions = previous
        .expressions
        .iter()
        .filter(|(id, _)| !changed.contains(id))
        .map(shift)
        .collect();
    for &id in changed {
        state
            .expressions
            .extend(checker.tagged(id, |checker| checker.expressions_of(id)));
    }
    let mut evaluator = Evaluator::new(model, catalog);
    evaluator.record_reads();
    let fresh = evaluator.check_objects(affected.iter().copied());
    state.evaluation = previous
        .evaluation
        .iter()
        .filter(|problem| !problem.owner.is_some_and(|owner| seen.contains(&owner)))
        .map(|problem| Problem {
            range: unit_edits
                .iter()
                .fold(problem.range.clone(), |range, edit| {
                    edit.shift_range32(range)
                }),
            ..problem.clone()
        })
        .chain(
            fresh
                .into_iter()
                .filter(|problem| problem.owner.is_none_or(|owner| seen.contains(&owner))),
        )
        .collect();
    let mut fresh_reads: Vec<_> = evaluator
        .take_reads()
        .into_iter()
        .filter(|(reader, _)| seen.contains(reader))
        .collect();
    fresh_reads.sort_unstable();
    fresh_reads.dedup();
    // What the re-evaluated objects read before the edit (`reads` is sorted by reader, and
    // `affected` is every reader re-evaluated, sorted).
    let kept_reads = affected.iter().flat_map(|&reader| {
        let from = previous.reads.partition_point(|&(r, _)| r < reader);
        previous.reads[from..]
            .iter()
            .take_while(move |(r, _)| *r == reader)
            .copied()
    });
    if kept_reads.eq(fresh_reads.iter().copied()) {
        // A value edit seldom changes what reads what (a number typed for another): the record
        // and its reverse index are shared with the previous state rather than copied and
        // sorted again (hundreds of thousands of pairs in a full-body model).
        state.reads = Arc::clone(&previous.reads);
        state.readers = Arc::clone(&previous.readers);
        return Some(state.finish_with_readers(checker));
    }
    let mut reads: Vec<_> = previous
        .reads
        .iter()
        .copied()
        .filter(|(reader, _)| !seen.contains(reader))
        .chain(fresh_reads)
        .collect();
    reads.sort_unstable();
    reads.dedup();
    state.reads = Arc::new(reads);
    Some(state.finish(checker))
}

/// The evaluation problems as diagnostics, except those in a value with a syntax error in it,
/// or in the statement that gives it: such a value is not what the user wrote (`{0.005 0.01,
/// 0.01}` parses as two elements; `Mass = M, Jii = {...};` gives `Mass` the vector), the
/// syntax error is the one to report.
fn evaluation_diagnostics(
    unit: &Unit,
    model: &Model,
    syntax_ranges: &[Range<u32>],
    problems: &[Problem],
) -> Vec<Diagnostic> {
    let overlaps_syntax_error = |range: &Range<u32>| {
        syntax_ranges
            .iter()
            .any(|error| error.start <= range.end && range.start <= error.end)
    };
    problems
        .iter()
        .filter(|problem| {
            if overlaps_syntax_error(&problem.range) {
                return false;
            }
            let Some(owner) = problem
                .owner
                .and_then(|id| model.objects().get(id.0 as usize))
            else {
                return true;
            };
            !owner.values.iter().any(|site| {
                site.statement.start <= problem.range.start
                    && problem.range.end <= site.statement.end
                    && overlaps_syntax_error(&site.statement)
            })
        })
        .filter_map(|problem| {
            // Most are errors; a code registered as a warning (`int-fraction`) stays one.
            let severity = anyscript_syntax::diagnostics::codes::lookup(problem.code)
                .map_or(Severity::Error, |code| code.severity);
            unit.diagnostic_at(
                problem.range.start as usize..problem.range.end as usize,
                severity,
                problem.code,
                problem.message.clone(),
            )
        })
        .collect()
}

struct Checker<'a> {
    unit: &'a Unit,
    model: &'a Model,
    catalog: &'a Catalog,
    out: Vec<Diagnostic>,
    /// Unit ranges of the syntax errors (empty at a missing token).
    syntax_ranges: Vec<Range<u32>>,
    /// A '}' too many or too few was found in a file: the bodies are not what the user wrote.
    braces_misplaced: bool,
    /// Every name an object of the model has, and every member name of the catalog (made when
    /// first needed).
    known_names: std::cell::OnceCell<HashSet<&'a str>>,
    /// The hint of each unknown class name met so far: a class template's body repeats its
    /// declarations in every instance, and a search of the catalog per instance made a model
    /// of thousands of instances take minutes.
    class_hints: std::collections::HashMap<String, String>,
    /// The (file, offset) of each class template instance name the preprocessor reported
    /// wrong arguments at (made when first needed).
    wrong_argument_instances: std::cell::OnceCell<HashSet<(FileId, usize)>>,
}

/// One syntax error of the unit parse: a missing token (empty range) or text the grammar could
/// not place.
enum ParseError {
    Missing(Range<u32>, String),
    Unexpected(Range<u32>, String),
    /// The unit ends with a '{' open.
    Eof(Range<u32>),
}

/// The syntax errors below `node`, an ERROR node that stands for the whole unit: the errors the
/// parse recovered from inside it, as [`anyscript_syntax::parse::syntax_errors`] lists them for a tree.
fn errors_below(node: tree_sitter::Node<'_>, text: &str, out: &mut Vec<ParseError>) {
    let mut cursor = node.walk();
    for child in node.children(&mut cursor) {
        let range = child.start_byte() as u32..child.end_byte() as u32;
        if child.is_missing() {
            out.push(ParseError::Missing(range, child.kind().to_owned()));
        } else if child.is_error() {
            let token = first_token(child).unwrap_or(child);
            let token_text = text.get(token.byte_range()).unwrap_or_default();
            let first_line = token_text.lines().next().unwrap_or_default().trim();
            let message = if first_line.is_empty() {
                "syntax error".to_owned()
            } else {
                format!(
                    "unexpected '{}'",
                    first_line.chars().take(30).collect::<String>()
                )
            };
            out.push(ParseError::Unexpected(range, message));
        } else if child.has_error() {
            errors_below(child, text, out);
        }
    }
}

/// The first leaf of `node` that is neither empty nor an extra.
fn first_token(node: tree_sitter::Node<'_>) -> Option<tree_sitter::Node<'_>> {
    if node.child_count() == 0 {
        return (!node.is_extra() && node.start_byte() < node.end_byte()).then_some(node);
    }
    let mut cursor = node.walk();
    let children: Vec<_> = node.children(&mut cursor).collect();
    children.into_iter().find_map(first_token)
}

/// A readable name for a MISSING node's kind.
fn missing_name(kind: &str) -> String {
    if kind.ends_with("_token1") || kind.ends_with("_token2") || kind.contains("path") {
        return "a name".to_owned();
    }
    match kind {
        "identifier" | "type_identifier" => "a name".to_owned(),
        "number" => "a number".to_owned(),
        _ if kind.chars().all(|c| !c.is_alphanumeric() || c == '_') || kind.len() <= 3 => {
            format!("'{kind}'")
        }
        _ => kind.replace('_', " "),
    }
}

impl<'a> Checker<'a> {
    fn new(unit: &'a Unit, model: &'a Model, catalog: &'a Catalog) -> Self {
        Checker {
            unit,
            model,
            catalog,
            out: Vec::new(),
            syntax_ranges: Vec::new(),
            braces_misplaced: false,
            known_names: std::cell::OnceCell::new(),
            class_hints: std::collections::HashMap::new(),
            wrong_argument_instances: std::cell::OnceCell::new(),
        }
    }

    /// Runs `check` and takes what it emitted, tagged with `id`.
    fn tagged(
        &mut self,
        id: ObjectId,
        check: impl FnOnce(&mut Self),
    ) -> Vec<(ObjectId, Diagnostic)> {
        let before = self.out.len();
        check(self);
        self.out.drain(before..).map(|d| (id, d)).collect()
    }

    /// The checks of one object's declaration or assignments.
    fn object(&mut self, id: ObjectId) {
        let object = self.model.object(id);
        match object.kind {
            ObjectKind::Declared | ObjectKind::Reference => self.declared(id),
            ObjectKind::Member => self.member(id),
            // Made from a data file: no statement of the user's to check.
            ObjectKind::Global | ObjectKind::Root | ObjectKind::Generated => {}
        }
        self.double_initialization(id);
    }

    fn emit(
        &mut self,
        range: Range<u32>,
        severity: Severity,
        code: &'static str,
        message: String,
    ) -> Option<&mut Diagnostic> {
        let diagnostic = self.unit.diagnostic_at(
            range.start as usize..range.end as usize,
            severity,
            code,
            message,
        )?;
        self.out.push(diagnostic);
        self.out.last_mut()
    }

    fn relate(&mut self, range: Range<u32>, message: &str) {
        let Some(location) = self
            .unit
            .diagnostic_location(range.start as usize..range.end as usize)
        else {
            return;
        };
        if let Some(last) = self.out.last_mut() {
            last.related.push(anyscript_syntax::diagnostics::Related {
                file: location.place.file,
                range: location.place.range,
                message: message.to_owned(),
            });
        }
    }

    /// The syntax errors of the unit parse, reported, with their ranges kept sorted by start
    /// for [`Checker::syntax_error_starts_in`].
    fn syntax(&mut self, tree: &Tree) {
        self.report_syntax_errors(tree);
        self.syntax_ranges
            .sort_by_key(|range| (range.start, range.end));
    }

    fn report_syntax_errors(&mut self, tree: &Tree) {
        let text = &self.unit.text;
        let root = tree.root_node();
        let mut errors = Vec::new();
        if root.is_error() {
            // The top level is one ERROR node: an error inside made the parse lose count of the
            // braces (the ERROR's own first token, `Main`, is no mistake). Report the errors
            // inside it; if there are none, a '{' is never closed.
            errors_below(root, text, &mut errors);
            if errors.is_empty() {
                let end = text.trim_end().len() as u32;
                errors.push(ParseError::Eof(end.saturating_sub(1)..end));
            }
        } else {
            for error in anyscript_syntax::parse::syntax_errors(tree, text) {
                let range = error.range.start as u32..error.range.end as u32;
                errors.push(match error.kind {
                    anyscript_syntax::parse::SyntaxErrorKind::Missing(kind) => {
                        ParseError::Missing(range, kind)
                    }
                    anyscript_syntax::parse::SyntaxErrorKind::Error => {
                        ParseError::Unexpected(range, error.message)
                    }
                });
            }
        }
        self.place_brace_errors(&mut errors);
        for error in errors {
            let (range, message) = match error {
                ParseError::Eof(range) => (range, "'EOF' unexpected: a '}' is missing".to_owned()),
                ParseError::Missing(range, kind) => {
                    (range, format!("{} expected here", missing_name(&kind)))
                }
                ParseError::Unexpected(range, _)
                    if text
                        .get(range.start as usize..)
                        .is_some_and(|rest| rest.starts_with("/*")) =>
                {
                    // The lexer leaves the `/*` of a comment that is never closed.
                    (
                        range.start..range.start + 2,
                        "Unterminated comment: this '/*' is never closed with '*/'".to_owned(),
                    )
                }
                ParseError::Unexpected(range, message) => match self.skipped_brace(&range) {
                    // `F0 = 300 };`: the parse skipped the '}' rather than invent the ';' that
                    // is missing before it.
                    Some(before) => (before..before, "';' expected here".to_owned()),
                    None => (range, message),
                },
            };
            self.syntax_ranges.push(range.clone());
            // A missing token is empty: point at the end of the token before it.
            let range = if range.is_empty() && range.start > 0 {
                range.start - 1..range.start
            } else {
                range
            };
            self.emit(range, Severity::Error, "syntax-error", message);
        }
    }

    /// A '}' too many or too few shows in the unit parse only where the braces run out, often
    /// at the end of the main file. The file that does not balance its own braces is where
    /// the mistake is (the corpus has no file that does not, so it is a sure sign): report it
    /// there instead, and leave the names alone (the bodies are not what the user wrote).
    fn place_brace_errors(&mut self, errors: &mut Vec<ParseError>) {
        if self.unit.unbalanced_braces.is_empty() {
            return;
        }
        let text = &self.unit.text;
        let is_brace_error = |error: &ParseError| match error {
            ParseError::Eof(_) => true,
            ParseError::Unexpected(range, _) => text
                .get(range.start as usize..range.end as usize)
                .is_some_and(|found| {
                    found.contains('}')
                        && found
                            .chars()
                            .all(|c| matches!(c, '}' | ';') || c.is_whitespace())
                }),
            ParseError::Missing(..) => false,
        };
        if !errors.iter().any(is_brace_error) {
            return;
        }
        let range_of = |error: &ParseError| match error {
            ParseError::Eof(range)
            | ParseError::Missing(range, _)
            | ParseError::Unexpected(range, _) => range.clone(),
        };
        let others: Vec<FileId> = errors
            .iter()
            .filter(|error| !is_brace_error(error))
            .filter_map(|error| {
                let range = range_of(error);
                self.unit
                    .source_location(range.start as usize..range.end as usize)
                    .map(|location| location.file)
            })
            .collect();
        let mut placed = Vec::new();
        // A file that does not balance its braces and has a syntax error of its own: that
        // error is the mistake (`AnyForce3D Load =` without its '{'), and the brace errors
        // the parse meets in other files follow from it.
        let mut explained = false;
        for entry in &self.unit.unbalanced_braces {
            if others.contains(&entry.file) {
                explained = true;
                continue;
            }
            let line_of =
                |range: &Range<usize>| self.unit.file(entry.file).lines.line_col(range.start).line;
            let (range, message) = match (&entry.extra_close, &entry.misaligned) {
                // A '}' too many: the first '}' indented unlike the '{' it closes is the one.
                (Some(_), Some((close, open))) => (
                    close.clone(),
                    format!(
                        "'}}' too many: by count it closes the '{{' of line {}, which is indented otherwise",
                        line_of(open)
                    ),
                ),
                (Some(close), None) => (
                    close.clone(),
                    "'}' too many: it closes a body this file did not open".to_owned(),
                ),
                // A '}' missing: the '{' that the first misaligned '}' closes by count is the
                // one left open.
                (None, Some((close, open))) => (
                    open.clone(),
                    format!(
                        "'{{' not closed: a '}}' is missing in this body (the '}}' of line {} closes it by count, but is indented as an outer one)",
                        line_of(close)
                    ),
                ),
                (None, None) => {
                    let file_text = &self.unit.file(entry.file).text;
                    let end = file_text.trim_end().len();
                    // The last character, which may be longer than a byte.
                    let last = file_text[..end]
                        .chars()
                        .next_back()
                        .map_or(0, char::len_utf8);
                    let count = entry.open_at_end;
                    let what = if count == 1 {
                        "a '{' that is not closed: a '}' is missing".to_owned()
                    } else {
                        format!("{count} '{{' that are not closed: '}}' are missing")
                    };
                    (end - last..end, format!("The file ends with {what}"))
                }
            };
            placed.push(Diagnostic::error(
                entry.file,
                range,
                "syntax-error",
                message,
            ));
        }
        if placed.is_empty() && !explained {
            return;
        }
        errors.retain(|error| {
            if !is_brace_error(error) {
                return true;
            }
            // With nothing placed, a brace error in a file whose own error explains it stays.
            let range = range_of(error);
            placed.is_empty()
                && self
                    .unit
                    .source_location(range.start as usize..range.end as usize)
                    .is_some_and(|location| others.contains(&location.file))
        });
        self.out.extend(placed);
        self.braces_misplaced = true;
    }

    /// If the unexpected text at `range` is a lone '}' that follows a value or a body, the end
    /// of that value or body: the ';' before the '}' is what is missing (`= {}` then `};`, a
    /// body's '}' needs its ';' too). A '}' too many in a file is placed before this
    /// ([`Self::place_brace_errors`]), so braces here balance.
    fn skipped_brace(&self, range: &Range<u32>) -> Option<u32> {
        let text = &self.unit.text;
        if text.get(range.start as usize..range.end as usize)?.trim() != "}" {
            return None;
        }
        let before = text.get(..range.start as usize)?.trim_end();
        let last = before.chars().next_back()?;
        (!matches!(last, ';' | '{' | ',')).then_some(before.len() as u32)
    }

    fn findings(&mut self) {
        for finding in &self.model.findings {
            match finding {
                Finding::Duplicate { first, second } => {
                    let object = self.model.object(*first);
                    let owner = object
                        .parent
                        .map(|parent| self.model.absolute_name(parent))
                        .unwrap_or_default();
                    let message = format!("'{}' is already declared in {owner}", object.name);
                    let first_range = object.name_range.clone();
                    self.emit(
                        second.clone(),
                        Severity::Error,
                        "duplicate-declaration",
                        message,
                    );
                    if let Some(first_range) = first_range {
                        self.relate(first_range, "first declared here");
                    }
                }
                Finding::UnresolvedTarget {
                    range,
                    name,
                    name_range,
                    within,
                } => {
                    // A class with built-in members that are all known: the name is no member.
                    // A plain folder has no built-in members, only the objects the model declares
                    // in it, so a name missing there is an unresolved object.
                    let complete_class = within
                        .and_then(|owner| self.model.class_of(owner, self.catalog))
                        .filter(|class| {
                            self.catalog.member_list_complete(&class.name)
                                && !self.catalog.members(&class.name).is_empty()
                        });
                    let suggestion = within.and_then(|owner| self.suggest(owner, name));
                    let hint = suggestion
                        .map(|s| format!(" Did you mean '{s}'?"))
                        .unwrap_or_default();
                    match complete_class {
                        Some(class)
                            if within.is_some_and(|owner| {
                                self.model.object(owner).kind != ObjectKind::Global
                            }) =>
                        {
                            let message = format!(
                                "'{name}' is not a member of class '{}'.{hint}",
                                class.name
                            );
                            self.emit(
                                name_range.clone(),
                                Severity::Error,
                                "unknown-member",
                                message,
                            );
                        }
                        _ => {
                            // The path as written, up to the name that failed.
                            let written = self
                                .unit
                                .text
                                .get(range.start as usize..name_range.end as usize)
                                .filter(|text| !text.is_empty() && range.start <= name_range.start)
                                .unwrap_or(name);
                            let message = format!("{written} : Unresolved object.{hint}");
                            self.emit(
                                name_range.clone(),
                                Severity::Error,
                                "unresolved-object",
                                message,
                            );
                        }
                    }
                }
                Finding::UnknownMacro { range, name } => {
                    // `Mass 1.5;`: the name is the start of a statement the parse could not
                    // read, whose syntax error follows on the same line.
                    let line_end = self.unit.text[range.end as usize..]
                        .find('\n')
                        .map_or(self.unit.text.len(), |at| range.end as usize + at)
                        as u32;
                    if self.syntax_error_starts_in(range.start, line_end) {
                        continue;
                    }
                    let message = format!(
                        "'{name}' is not a defined macro, and a name or call alone is no statement"
                    );
                    self.emit(range.clone(), Severity::Error, "unknown-macro", message);
                }
                Finding::Placeholder { range, text } => {
                    self.placeholder(range.clone(), text);
                }
                Finding::ImplicitFolder { range, name } => {
                    let message = format!(
                        "'{name}' is not declared, so this makes a new folder; declare it with 'AnyFolder {name} = {{...}};' to say so"
                    );
                    self.emit(range.clone(), Severity::Warning, "implicit-folder", message);
                }
            }
        }
    }

    fn placeholder(&mut self, range: Range<u32>, text: &str) {
        let message = format!(
            "'{text}' is a placeholder left by the class inserter: replace it with a name or value"
        );
        self.emit(range, Severity::Error, "placeholder", message);
    }

    /// The name among the children of `owner` and the members of its class closest to `name`.
    fn suggest(&self, owner: ObjectId, name: &str) -> Option<String> {
        let object = self.model.object(owner);
        let mut candidates: Vec<String> = object
            .children
            .iter()
            .map(|&child| self.model.object(child).name.to_string())
            .collect();
        if let Some(class) = self.model.class_of(owner, self.catalog) {
            candidates.extend(
                self.catalog
                    .members(&class.name)
                    .into_iter()
                    .map(|(_, member)| member.name.clone()),
            );
        }
        closest(name, candidates.iter().map(String::as_str)).map(str::to_owned)
    }

    fn declared(&mut self, id: ObjectId) {
        let object = self.model.object(id);
        let Some(name_range) = object.name_range.clone() else {
            return;
        };
        let class_name = object.class.clone();
        if is_global_name(&object.name, self.catalog) {
            let message = format!(
                "'{}' hides the built-in name '{}' in this scope",
                object.name, object.name
            );
            self.emit(
                name_range.clone(),
                Severity::Warning,
                "shadows-builtin",
                message,
            );
        }
        let class = match self.catalog.canonical_class(&class_name) {
            Some((class, Some(old))) => {
                let message = format!("'{old}' is the old name of class '{}'", class.name);
                if let Some(range) = self.class_range(id) {
                    self.emit(range, Severity::Warning, "deprecated-class", message);
                }
                Some(class)
            }
            Some((class, None)) => Some(class),
            None => {
                if !class_name.starts_with('<') {
                    let hint = self.unknown_class_hint(&class_name);
                    let message = format!("Unknown class '{class_name}'.{hint}");
                    if let Some(range) = self.class_range(id) {
                        self.emit(range, Severity::Error, "unknown-class", message);
                    }
                }
                None
            }
        };
        let Some(class) = class else {
            return;
        };
        let object = self.model.object(id);
        if object.kind == ObjectKind::Reference {
            self.reference_class(id, &class.name);
            return;
        }
        // `AnyFolder Copy = Original;`: a folder is given an expression instead of a body.
        let expression_value = object
            .values
            .iter()
            .find(|site| site.declaration && !site.class_default);
        let folder_given_a_path = class.value_class.is_none()
            && class.folder_like
            && !object.has_body
            && matches!(
                expression_value.map(|site| &site.expr_unplaced().kind),
                Some(ExprKind::Path { .. })
            );
        // `AnyRefNode Pelvis& = ...`: the misplaced `&` is the syntax error to report.
        if folder_given_a_path && !self.statement_has_syntax_error(id) {
            self.emit(
                name_range.clone(),
                Severity::Error,
                "folder-assignment-expected",
                "Folder assignment expected for this object. Write 'Type &Name = ...;' to refer to another object.".to_owned(),
            );
        }
        if class.value_class.is_some() && object.values.is_empty() && object.required && !object.var
        {
            // `AnyVar x;` outside a class template: it never gets a value.
            let message = format!(
                "Obligatory initialization of member : {} {} is missing.",
                class.name, object.name
            );
            self.emit(
                name_range.clone(),
                Severity::Error,
                "obligatory-member-missing",
                message,
            );
        }
        // A folder given a path was meant as a reference (the `&` is missing): what a
        // declaration must hold does not apply to it.
        if class.value_class.is_none() && !folder_given_a_path && !self.instance_lacks_arguments(id)
        {
            self.obligatory_members(id, &class.name, name_range.clone());
            self.reference_minimums(id, &class.name, name_range);
        }
    }

    /// Whether `id` is a class template instance whose arguments are wrong (one missing or
    /// unknown): what its body lacks follows from that error, reported at the instance.
    fn instance_lacks_arguments(&self, id: ObjectId) -> bool {
        // Where the preprocessor reported wrong arguments: the instances' names. Gathered once,
        // since the check runs for every object.
        let instances = self.wrong_argument_instances.get_or_init(|| {
            self.unit
                .diagnostics
                .iter()
                .filter(|diagnostic| {
                    matches!(
                        diagnostic.code,
                        "template-argument-missing" | "template-argument-unknown"
                    )
                })
                .map(|diagnostic| (diagnostic.file, diagnostic.range.start))
                .collect()
        });
        if instances.is_empty() {
            return false;
        }
        let Some(name) = self.model.object(id).name_range.clone() else {
            return false;
        };
        self.unit
            .source_location(name.start as usize..name.end as usize)
            .is_some_and(|location| instances.contains(&(location.file, location.range.start)))
    }

    /// Whether a syntax error lies in the statement that declares `id`: its body may hold what
    /// the parse could not read.
    fn statement_has_syntax_error(&self, id: ObjectId) -> bool {
        self.model
            .object(id)
            .statement
            .clone()
            .is_some_and(|statement| self.syntax_error_starts_in(statement.start, statement.end))
    }

    /// Whether a syntax error starts at or after `start` and at or before `end`. The ranges are
    /// sorted by start ([`Checker::syntax`]), so this is a binary search: it runs for every
    /// object, and a unit of thousands of template instances has thousands of errors.
    fn syntax_error_starts_in(&self, start: u32, end: u32) -> bool {
        let first = self
            .syntax_ranges
            .partition_point(|error| error.start < start);
        self.syntax_ranges
            .get(first)
            .is_some_and(|error| error.start <= end)
    }

    /// The reference inputs a class cannot do without: the measures of a driver, the strength
    /// model of a muscle, the model of a ligament, the points of a via-point path. They have no
    /// member name (any name will do), so they are counted by class among the object's declared
    /// children and references. An object with a child whose class the catalog cannot place
    /// (a class template instance, a class known only by name) or a reference that does not
    /// follow may have them: nothing is said.
    fn reference_minimums(&mut self, id: ObjectId, class: &str, name_range: Range<u32>) {
        let slots: Vec<(String, u32, String)> = self
            .catalog
            .reference_slots(class)
            .into_iter()
            .filter(|(_, slot)| slot.min > 0)
            .map(|(_, slot)| (slot.class.clone(), slot.min, slot.description.clone()))
            .collect();
        if slots.is_empty() || self.statement_has_syntax_error(id) {
            return;
        }
        let object = self.model.object(id);
        let mut child_classes = Vec::new();
        for &child in &object.children {
            let entry = self.model.object(child);
            if !matches!(entry.kind, ObjectKind::Declared | ObjectKind::Reference) {
                continue;
            }
            // A reference counts as its declared class and as the class of what it refers
            // to: `AnyFolder &Surf = ...;` may name a surface, and `AnyRefNode &Node = .Folder;`
            // is a wrong reference (reported as such), not a missing one.
            let mut classes = Vec::new();
            if entry.kind == ObjectKind::Reference {
                match self.model.follow(child, self.catalog) {
                    Some(target) if self.model.object(target).kind != ObjectKind::Member => {
                        classes.push(target);
                    }
                    _ => return,
                }
            }
            classes.push(child);
            let mut names = Vec::new();
            for counted in classes {
                match self.model.class_of(counted, self.catalog) {
                    Some(info) if !info.name_only => names.push(info.name.clone()),
                    _ => return,
                }
            }
            child_classes.push(names);
        }
        for (slot_class, min, description) in slots {
            let count = child_classes
                .iter()
                .filter(|names| {
                    names
                        .iter()
                        .any(|name| self.catalog.is_subclass_of(name, &slot_class))
                })
                .count();
            if count >= min as usize {
                continue;
            }
            let what = description.trim_end_matches('.').to_lowercase();
            let message = if count == 0 {
                format!(
                    "Obligatory initialization missing: {class} '{}' has no reference of class {slot_class} ({what}). Declare one in its body: '{slot_class} &Name = ...;'.",
                    object.name
                )
            } else {
                format!(
                    "Obligatory initialization missing: {class} '{}' has {count} reference{} of class {slot_class} and needs at least {min} ({what}).",
                    object.name,
                    if count == 1 { "" } else { "s" }
                )
            };
            self.emit(
                name_range.clone(),
                Severity::Error,
                "obligatory-member-missing",
                message,
            );
        }
    }

    /// "Did you mean" for an unknown class: the catalog class in another case, a class template
    /// of the model, or a catalog class close to it (computed once per name).
    fn unknown_class_hint(&mut self, class_name: &str) -> String {
        if let Some(hint) = self.class_hints.get(class_name) {
            return hint.clone();
        }
        let hint = match self.catalog.class_case_insensitive(class_name) {
            Some(found) => format!(
                " Did you mean '{}'? Class names are case-sensitive.",
                found.name
            ),
            // A class template of the model is a class too (`AxisNod` for the
            // template `AxisNode`).
            None => closest(
                class_name,
                self.unit
                    .templates
                    .iter()
                    .map(|template| template.name.as_str()),
            )
            .map(|s| format!(" Did you mean the class template '{s}'?"))
            .or_else(|| {
                self.catalog
                    .suggest_class(class_name)
                    .map(|s| format!(" Did you mean '{s}'?"))
            })
            .unwrap_or_default(),
        };
        self.class_hints.insert(class_name.to_owned(), hint.clone());
        hint
    }

    fn class_range(&self, id: ObjectId) -> Option<Range<u32>> {
        let object = self.model.object(id);
        let statement = object.statement.clone()?;
        let name = object.name_range.clone()?;
        // The class is the first word of the statement, after an optional `#var`.
        let text = self
            .unit
            .text
            .get(statement.start as usize..name.start as usize)?;
        let mut offset = statement.start as usize;
        let mut rest = text;
        if let Some(after) = rest.trim_start().strip_prefix("#var") {
            offset += rest.len() - after.len();
            rest = after;
        }
        let trimmed = rest.trim_start();
        offset += rest.len() - trimmed.len();
        let length = trimmed
            .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == '#'))
            .unwrap_or(trimmed.len());
        Some(offset as u32..(offset + length) as u32)
    }

    fn obligatory_members(&mut self, id: ObjectId, class: &str, name_range: Range<u32>) {
        if self.statement_has_syntax_error(id) {
            return;
        }
        let required: Vec<(String, String, Vec<String>)> = self
            .catalog
            .members(class)
            .into_iter()
            .filter(|(_, member)| member.kind == MemberKind::Obligatory)
            .map(|(_, member)| {
                // An old spelling gives the member; so does a member that stands in for it.
                let aliases = member
                    .aliases
                    .iter()
                    .map(|alias| alias.name.clone())
                    .chain(member.unless.iter().cloned())
                    .collect();
                // An enumeration-typed member is named by its enumeration (`RotationType`).
                let ty = member.enumeration().unwrap_or(&member.ty).to_owned();
                (member.name.clone(), ty, aliases)
            })
            .collect();
        // A segment with `UseInertiaObjects = On` takes its mass and inertia from its inertia
        // objects (AMMR's CoM and inertia helpers rely on it): they are not obligatory then.
        let inertia_objects = self
            .model
            .child(id, "UseInertiaObjects")
            .and_then(|child| self.model.object(child).values.first())
            .is_some_and(|site| match &site.expr_unplaced().kind {
                ExprKind::Path { segments, .. } => segments.len() == 1 && segments[0].name == "On",
                ExprKind::Number(value) => *value != 0.0,
                _ => false,
            });
        for (member, ty, aliases) in required {
            if inertia_objects && matches!(member.as_str(), "Mass" | "Jii") {
                continue;
            }
            // The member may be given under an old spelling (`Epsilonbar` for `Epsilon0`) or
            // replaced by another one (`FileName` for `Data`).
            let given = std::iter::once(&member).chain(&aliases).any(|name| {
                self.model.child(id, name).is_some_and(|child| {
                    let child = self.model.object(child);
                    !child.values.is_empty() || child.has_body || !child.reopened.is_empty()
                })
            });
            if !given {
                let message =
                    format!("Obligatory initialization of member : {ty} {member} is missing.");
                self.emit(
                    name_range.clone(),
                    Severity::Error,
                    "obligatory-member-missing",
                    message,
                );
            }
        }
    }

    fn reference_class(&mut self, id: ObjectId, class: &str) {
        let Some(target) = self.model.follow(id, self.catalog) else {
            self.reference_cycle(id);
            return;
        };
        if target == id {
            return;
        }
        let Some(target_class) = self.model.class_of(target, self.catalog) else {
            return;
        };
        // A built-in member's type in the catalog is not always its exact class; only a value
        // (`Mass`) where a folder-like object is declared (`AnyFolder &Model = ...Mass;`) is
        // certain to be wrong.
        if self.model.object(target).kind == ObjectKind::Member
            && !(target_class.value_class.is_some()
                && self
                    .catalog
                    .class(class)
                    .is_some_and(|declared| declared.folder_like))
        {
            return;
        }
        // A class known only by name has no known place in the class tree: either side of it
        // may be related to anything.
        if self.catalog.is_name_only(class) || self.catalog.is_name_only(&target_class.name) {
            return;
        }
        // The target's class must be the declared class or derive from it: a base-class
        // reference to a subclass is fine, a subclass reference to a base-class object is not.
        if self.catalog.is_subclass_of(&target_class.name, class) {
            return;
        }
        let Some(range) = self.model.object(id).name_range.clone() else {
            return;
        };
        let message = format!(
            "Reference of class '{class}' cannot refer to an object of class '{}'",
            target_class.name
        );
        self.emit(range, Severity::Error, "reference-class", message);
    }

    /// A reference that does not follow: if following it comes back to itself, through its
    /// chain or through a member of a reference on the way, say so.
    fn reference_cycle(&mut self, id: ObjectId) {
        let Some(cycle) = self.model.reference_cycle(id, self.catalog) else {
            return;
        };
        let Some(range) = self.model.object(id).name_range.clone() else {
            return;
        };
        let chain: Vec<String> = cycle
            .iter()
            .map(|&o| self.model.object(o).name.to_string())
            .collect();
        let message = format!(
            "{} : the references refer to each other in a cycle ({} -> {})",
            self.model.object(id).name,
            chain.join(" -> "),
            self.model.object(id).name
        );
        self.emit(range, Severity::Error, "reference-cycle", message);
    }

    fn member(&mut self, id: ObjectId) {
        let object = self.model.object(id);
        let Some(owner) = object.parent else {
            return;
        };
        let Some(owner_class) = self.model.class_of(owner, self.catalog) else {
            return;
        };
        let first_site = object
            .values
            .first()
            .map(|site| site.target.clone())
            .or_else(|| object.reopened.first().cloned());
        let Some(site) = first_site else {
            return;
        };
        let name = object.name.clone();
        // The assigned name is the last segment of the left side.
        let site = self.last_segment(site, &name);
        match self.catalog.member(&owner_class.name, &name) {
            Some(found) => {
                if found.member.kind == MemberKind::Output && !object.values.is_empty() {
                    self.emit(
                        site.clone(),
                        Severity::Error,
                        "initialization-denied",
                        format!("{name} : Initialization denied."),
                    );
                }
                if let Some(alias) = found.alias_used.filter(|alias| alias.deprecated) {
                    let message = format!(
                        "'{}' is the old name of member '{}' of '{}'",
                        alias.name, found.member.name, found.declared_in.name
                    );
                    self.emit(site, Severity::Warning, "deprecated-member", message);
                }
            }
            None => self.unknown_member(owner, &owner_class.name, &name, site),
        }
    }

    /// An assignment to `name` in `owner`, whose class `class` the catalog knows only in part
    /// and does not list `name` among its members. A near miss of a member the catalog knows or
    /// of an object declared beside it is a misspelling (`Axisq = z;`): an error, as AnyBody
    /// gives. Any other name may be a built-in member the catalog lacks: a warning that says
    /// so. A class known only by name, or the folder an undeclared `Name = {...}` makes,
    /// accepts any member.
    fn unknown_member(&mut self, owner: ObjectId, class: &str, name: &str, site: Range<u32>) {
        if class == IMPLICIT_FOLDER_CLASS {
            // The members of a folder nobody declared are still worth a warning (they are most
            // often a built-in sub-object the catalog lacks, such as a chart's Font).
            let message = format!(
                "'{name}' is not among the known members of class '{class}', which the catalog knows only in part."
            );
            self.emit(
                site,
                Severity::Warning,
                "unknown-member-unverified",
                message,
            );
            return;
        }
        if self.catalog.is_name_only(class) {
            return;
        }
        let member_hint = self.catalog.suggest_member(class, name).map(str::to_owned);
        let sibling_hint = || {
            let declared = self
                .model
                .object(owner)
                .children
                .iter()
                .filter_map(|&child| {
                    let child = self.model.object(child);
                    matches!(child.kind, ObjectKind::Declared | ObjectKind::Reference)
                        .then_some(&*child.name)
                });
            closest(name, declared).map(str::to_owned)
        };
        match member_hint.or_else(sibling_hint) {
            Some(near) => {
                let message =
                    format!("'{name}' is not a member of class '{class}'. Did you mean '{near}'?");
                self.emit(site, Severity::Error, "unknown-member", message);
            }
            None => {
                let message = format!(
                    "'{name}' is not among the known members of class '{class}', which the catalog knows only in part; nothing known is close to it, so it may be a built-in member."
                );
                self.emit(
                    site,
                    Severity::Warning,
                    "unknown-member-unverified",
                    message,
                );
            }
        }
    }

    fn last_segment(&self, range: Range<u32>, name: &str) -> Range<u32> {
        let text = self
            .unit
            .text
            .get(range.start as usize..range.end as usize)
            .unwrap_or("");
        match text.rfind(name) {
            Some(offset) => {
                let start = range.start + offset as u32;
                start..start + name.len() as u32
            }
            None => range,
        }
    }

    /// `AnyMessage`s that stop the load: `Type = MSG_ErrorFatal` or `MSG_Error` with
    /// `TriggerPreProcess` true (AMMR's body model reports forbidden combinations of its
    /// switches so, and AnyMoCap a marker the C3D file lacks), among the objects `ids`. Each
    /// is an error with its message; returns whether there was one.
    fn fatal_messages_among(&mut self, ids: impl Iterator<Item = ObjectId>) -> bool {
        let mut evaluator = Evaluator::new(self.model, self.catalog);
        let mut fatal = Vec::new();
        for id in ids {
            let object = self.model.object(id);
            if object.kind != ObjectKind::Declared
                || !self.catalog.is_subclass_of(&object.class, "AnyMessage")
            {
                continue;
            }
            let member = |name: &str| {
                let child = self.model.child(id, name)?;
                Evaluator::winning_site(self.model, child)
            };
            let is_fatal = member("Type").is_some_and(|site| {
                matches!(&site.expr_unplaced().kind, ExprKind::Path { segments, .. }
                    if segments.last().is_some_and(|s| matches!(&*s.name, "MSG_ErrorFatal" | "MSG_Error")))
            });
            let Some(trigger) = self.model.child(id, "TriggerPreProcess") else {
                continue;
            };
            let at_load = matches!(evaluator.object_value(trigger), crate::eval::Value::Number(v) if v != 0.0);
            if !is_fatal || !at_load {
                continue;
            }
            let text = match self
                .model
                .child(id, "Message")
                .map(|m| evaluator.object_value(m))
            {
                Some(crate::eval::Value::Str(text)) => text,
                _ => String::new(),
            };
            if let Some(range) = object.name_range.clone() {
                fatal.push((range, format!("{} : {text}", self.model.absolute_name(id))));
            }
        }
        let found = !fatal.is_empty();
        for (range, message) in fatal {
            self.emit(range, Severity::Error, "fatal-message", message);
        }
        found
    }

    /// An object given two plain values.
    fn double_initialization(&mut self, id: ObjectId) {
        let object = self.model.object(id);
        let plain: Vec<&crate::model::ValueSite> = object
            .values
            .iter()
            .filter(|site| !site.optional && !site.var && !site.class_default)
            .collect();
        if plain.len() > 1 && object.kind != ObjectKind::Reference {
            let first = plain[0].target.clone();
            let second = plain[1].target.clone();
            let name = object.name.clone();
            self.emit(
                second,
                Severity::Error,
                "double-initialization",
                format!("{name} : Double initialization: the object already has a value"),
            );
            self.relate(first, "first initialized here");
        }
    }
}
