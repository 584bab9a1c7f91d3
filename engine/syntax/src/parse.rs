//! The file parse: one AnyScript file on its own, without preprocessing, as tree-sitter parses
//! it (directives are nodes of the tree). It serves what needs no context: syntax errors while
//! typing, highlighting, folding, outlines. It knows nothing of includes or the model.
//!
//! [`SyntaxParser`] parses and re-parses incrementally; [`syntax_errors`] lists the ERROR and
//! MISSING nodes of a tree as [`SyntaxError`]s with byte ranges and 1-based positions.

use std::ops::Range;
use std::sync::Arc;

use tree_sitter::{InputEdit, Language, Node, Parser, Point, Tree, TreeCursor};

/// The AnyScript tree-sitter language.
pub fn language() -> Language {
    tree_sitter_anyscript::LANGUAGE.into()
}

/// Parses `text` on its own with a fresh parser. Use a [`SyntaxParser`] to parse many texts or to
/// re-parse after edits.
pub fn parse(text: &str) -> Tree {
    SyntaxParser::new().parse(text)
}

/// A reusable AnyScript parser: one per thread (it is `Send`, not `Sync`).
pub struct SyntaxParser {
    parser: Parser,
}

impl SyntaxParser {
    /// A parser set to the AnyScript language.
    pub fn new() -> Self {
        let mut parser = Parser::new();
        parser
            .set_language(&language())
            .expect("the generated parser's ABI is one this tree-sitter library supports");
        SyntaxParser { parser }
    }

    /// Parses `text` from scratch.
    pub fn parse(&mut self, text: &str) -> Tree {
        self.parser
            .parse(text, None)
            .expect("a parser with a language and no cancellation always returns a tree")
    }

    /// Parses the text made of `pieces`, in order, reading each piece when the parse reaches
    /// it: a producer on another thread can still be writing the text (the preprocessor writes
    /// the unit), and the parse keeps pace with it. The tree is the one [`Self::parse`] gives
    /// for the whole text.
    pub fn parse_pieces(&mut self, pieces: impl IntoIterator<Item = Arc<str>>) -> Tree {
        let mut pieces = pieces.into_iter();
        // Each piece with its offset in the text: the parse can read again from an earlier
        // offset, so every piece is kept until the tree is made.
        let mut received: Vec<(usize, Arc<str>)> = Vec::new();
        let mut length = 0usize;
        let mut more = true;
        let mut read = |offset: usize, _: Point| {
            while more && offset >= length {
                match pieces.next() {
                    Some(piece) if !piece.is_empty() => {
                        let start = length;
                        length += piece.len();
                        received.push((start, piece));
                    }
                    Some(_) => {}
                    None => more = false,
                }
            }
            if offset >= length {
                return PieceTail::default();
            }
            let index = received.partition_point(|(start, _)| *start <= offset) - 1;
            let (start, piece) = &received[index];
            PieceTail {
                piece: Some(Arc::clone(piece)),
                from: offset - start,
            }
        };
        self.parser
            .parse_with_options(&mut read, None, None)
            .expect("a parser with a language and no cancellation always returns a tree")
    }

    /// Re-parses after one edit, reusing the unchanged parts of `old_tree`.
    ///
    /// `old_tree` is the tree of the text before the edit, unedited (it is cloned, cheaply, and
    /// the clone edited, so the caller keeps it for `Tree::changed_ranges`); `new_text` is the
    /// whole text after the edit; `edit` describes the edit in the old text's coordinates, as
    /// [`replace_edit`] computes it.
    pub fn reparse(&mut self, new_text: &str, old_tree: &Tree, edit: &InputEdit) -> Tree {
        let mut edited = old_tree.clone();
        edited.edit(edit);
        self.parse_after(new_text, &edited)
    }

    /// Parses `new_text` reusing `edited`, an old tree that [`Tree::edit`] has already been
    /// told the edits (keep it to ask [`Tree::changed_ranges`]).
    pub fn parse_after(&mut self, new_text: &str, edited: &Tree) -> Tree {
        self.parser
            .parse(new_text, Some(edited))
            .expect("a parser with a language and no cancellation always returns a tree")
    }
}

impl Default for SyntaxParser {
    fn default() -> Self {
        Self::new()
    }
}

/// What [`SyntaxParser::parse_pieces`] gives tree-sitter to read: the rest of one piece from an
/// offset, or nothing at the end of the text.
#[derive(Default)]
struct PieceTail {
    piece: Option<Arc<str>>,
    from: usize,
}

impl AsRef<[u8]> for PieceTail {
    fn as_ref(&self) -> &[u8] {
        self.piece
            .as_deref()
            .map_or(&[], |piece| &piece.as_bytes()[self.from..])
    }
}

/// The [`InputEdit`] that replaces `range` of `old_text` with `replacement`.
///
/// Computing the points scans `old_text` up to `range.end`; an editor with a rope computes them
/// from the rope instead.
///
/// # Panics
/// If `range` is not a range of character boundaries of `old_text`.
pub fn replace_edit(old_text: &str, range: Range<usize>, replacement: &str) -> InputEdit {
    assert!(
        range.start <= range.end
            && old_text.is_char_boundary(range.start)
            && old_text.is_char_boundary(range.end),
        "edit range {range:?} is not a range of the text"
    );
    input_edit(&old_text[..range.start], &old_text[range], replacement)
}

/// The [`InputEdit`] that replaces `removed` by `inserted` after the text `before`.
pub fn input_edit(before: &str, removed: &str, inserted: &str) -> InputEdit {
    let start_position = point_after(Point::new(0, 0), before);
    InputEdit {
        start_byte: before.len(),
        old_end_byte: before.len() + removed.len(),
        new_end_byte: before.len() + inserted.len(),
        start_position,
        old_end_position: point_after(start_position, removed),
        new_end_position: point_after(start_position, inserted),
    }
}

/// The point reached from `start` after `text` (tree-sitter columns are bytes).
fn point_after(start: Point, text: &str) -> Point {
    match text.rfind('\n') {
        None => Point::new(start.row, start.column + text.len()),
        Some(last) => Point::new(
            start.row + text.bytes().filter(|&b| b == b'\n').count(),
            text.len() - last - 1,
        ),
    }
}

/// The deepest a syntax tree may be for the layers above to walk it: a node deeper than this
/// (counting the root as depth 0) makes the file or unit "nested too deep", and no recursive walk
/// (the model builder, the evaluator, the checks, folding, outlines, semantic tokens, the
/// formatter) is let near it.
///
/// Why this number: the tree-sitter parse is iterative and takes any depth, but our own walks
/// recurse, one Rust frame (or a few) per level. Real models are far shallower: the deepest file
/// of AMMR is 148 levels deep (a generated sum of 140 terms: a chain of binary operators is one
/// level per operator), and folders nest some 20 deep (about 3 levels of tree each). This admits
/// some 1,300 nested folders, 2,000 nested brackets or a sum of 4,000 terms, far past any real
/// model, while every walk stays within the stacks the tools give their analysis and request
/// threads (see `docs/contracts.md`, "Limits").
pub const MAX_TREE_DEPTH: usize = 4_000;

/// The first node of `tree` (in document order) that lies deeper than `max_depth`, or `None`
/// when the whole tree is within it. Iterative: it takes any tree, however deep.
///
/// Only the subtrees that hold enough nodes to reach past the limit are descended into (see
/// [`first_past`]), so a tree of ordinary depth costs a walk of its few largest nodes, not of
/// every node.
pub fn too_deep(tree: &Tree, max_depth: usize) -> Option<Node<'_>> {
    first_past(tree.walk(), 0, max_depth)
}

/// Whether `node` of `tree`, or a node below it, lies deeper than `max_depth`. It walks the
/// path from the root down to `node` and then `node`'s subtree only: after an edit that left
/// the tree outside one node as it was, that node is all [`too_deep`] would have to look at.
pub fn too_deep_below(tree: &Tree, node: Node<'_>, max_depth: usize) -> bool {
    let mut depth = 0usize;
    let mut ancestor = tree.root_node();
    while ancestor != node {
        let Some(child) = ancestor.child_with_descendant(node) else {
            // Not a node of this tree: no depth to vouch for.
            return true;
        };
        ancestor = child;
        depth += 1;
        if depth > max_depth {
            return true;
        }
    }
    first_past(node.walk(), depth, max_depth).is_some()
}

/// The depth of the deepest node of `tree` (the root is depth 0). Iterative, as [`too_deep`].
pub fn max_depth(tree: &Tree) -> usize {
    let mut deepest = 0usize;
    first_at_depth(tree.walk(), 0, |depth| {
        deepest = deepest.max(depth);
        false
    });
    deepest
}

/// The first node (in document order) of the subtree of `cursor`'s node, which is at depth
/// `depth`, that lies deeper than `max_depth`; as [`first_at_depth`] would find it, without
/// walking the subtrees that cannot hold one.
///
/// A node below which a path runs `k` levels down has at least `k` descendants, and tree-sitter
/// keeps each node's count of descendants (`Node::descendant_count`, the node itself included,
/// counting the nodes a cursor visits): a node at depth `d` with `n` of them has nothing deeper
/// than `d + n - 1`. Such a subtree is stepped over when that is within the limit.
fn first_past<'tree>(
    mut cursor: TreeCursor<'tree>,
    mut depth: usize,
    max_depth: usize,
) -> Option<Node<'tree>> {
    loop {
        if depth > max_depth {
            return Some(cursor.node());
        }
        let deepest_below = depth + cursor.node().descendant_count().saturating_sub(1);
        if deepest_below > max_depth && cursor.goto_first_child() {
            depth += 1;
            continue;
        }
        loop {
            if cursor.goto_next_sibling() {
                break;
            }
            if !cursor.goto_parent() {
                return None;
            }
            depth -= 1;
        }
    }
}

/// Walks the subtree of `cursor`'s node (at depth `depth`) in document order (no recursion, so
/// any depth is fine) and returns the first node whose depth `stop` accepts.
fn first_at_depth<'tree>(
    mut cursor: TreeCursor<'tree>,
    mut depth: usize,
    mut stop: impl FnMut(usize) -> bool,
) -> Option<Node<'tree>> {
    loop {
        if stop(depth) {
            return Some(cursor.node());
        }
        if cursor.goto_first_child() {
            depth += 1;
            continue;
        }
        loop {
            if cursor.goto_next_sibling() {
                break;
            }
            if !cursor.goto_parent() {
                return None;
            }
            depth -= 1;
        }
    }
}

/// What kind of syntax error a [`SyntaxError`] is.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum SyntaxErrorKind {
    /// Text the grammar cannot place (an ERROR node).
    Error,
    /// A token or node the parser inserted to recover (a MISSING node); holds its node kind,
    /// e.g. `";"` or `"identifier"`.
    Missing(String),
}

/// One syntax error of a file parse.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct SyntaxError {
    /// Byte range in the parsed text; empty for a MISSING node.
    pub range: Range<usize>,
    /// Line of `range.start`, 1-based.
    pub line: u32,
    /// Column of `range.start`, 1-based, in bytes.
    pub column: u32,
    /// Line of `range.end`, 1-based.
    pub end_line: u32,
    /// Column of `range.end`, 1-based, in bytes.
    pub end_column: u32,
    /// ERROR or MISSING.
    pub kind: SyntaxErrorKind,
    /// A one-line message: `expected ';'` or `unexpected 'AnyVar'`.
    pub message: String,
}

/// The longest token text quoted in an `unexpected '…'` message, in characters.
const MAX_TOKEN_CHARS: usize = 30;

/// Lists the syntax errors of `tree`, the parse of `text`, in source order.
///
/// Every MISSING node is reported where it stands, and every ERROR node that is not inside
/// another ERROR node (the text of an ERROR is reported once, from its first token). Subtrees
/// without errors are not visited, so a clean tree costs one check.
pub fn syntax_errors(tree: &Tree, text: &str) -> Vec<SyntaxError> {
    let mut errors = Vec::new();
    if !tree.root_node().has_error() {
        return errors;
    }
    let mut cursor = tree.walk();
    loop {
        let node = cursor.node();
        let mut descend = node.has_error();
        if node.is_missing() {
            errors.push(missing_error(node));
            descend = false;
        } else if node.is_error() {
            errors.push(unexpected_error(node, text));
            descend = false;
        }
        if descend && cursor.goto_first_child() {
            continue;
        }
        loop {
            if cursor.goto_next_sibling() {
                break;
            }
            if !cursor.goto_parent() {
                return errors;
            }
        }
    }
}

fn missing_error(node: Node<'_>) -> SyntaxError {
    let kind = node.kind().to_owned();
    let message = if node.is_named() {
        format!("expected {kind}")
    } else {
        format!("expected '{kind}'")
    };
    error_at(node, SyntaxErrorKind::Missing(kind), message)
}

fn unexpected_error(node: Node<'_>, text: &str) -> SyntaxError {
    let token = first_token(node).unwrap_or(node);
    let token_text = text.get(token.byte_range()).unwrap_or_default();
    let first_line = token_text.lines().next().unwrap_or_default().trim();
    let message = if first_line.is_empty() {
        "syntax error".to_owned()
    } else {
        format!("unexpected '{}'", truncate(first_line, MAX_TOKEN_CHARS))
    };
    error_at(node, SyntaxErrorKind::Error, message)
}

fn error_at(node: Node<'_>, kind: SyntaxErrorKind, message: String) -> SyntaxError {
    let start = node.start_position();
    let end = node.end_position();
    SyntaxError {
        range: node.byte_range(),
        line: to_u32(start.row + 1),
        column: to_u32(start.column + 1),
        end_line: to_u32(end.row + 1),
        end_column: to_u32(end.column + 1),
        kind,
        message,
    }
}

/// The first leaf of `node` that is neither empty nor an extra (a comment or a directive).
fn first_token(node: Node<'_>) -> Option<Node<'_>> {
    let mut cursor = node.walk();
    loop {
        let current = cursor.node();
        if current.child_count() == 0 {
            if !current.is_extra() && current.start_byte() < current.end_byte() {
                return Some(current);
            }
        } else if cursor.goto_first_child() {
            continue;
        }
        // The cursor cannot climb above `node`, where it started.
        loop {
            if cursor.goto_next_sibling() {
                break;
            }
            if !cursor.goto_parent() {
                return None;
            }
        }
    }
}

fn truncate(text: &str, max_chars: usize) -> String {
    match text.char_indices().nth(max_chars) {
        None => text.to_owned(),
        Some((cut, _)) => format!("{}...", &text[..cut]),
    }
}

fn to_u32(value: usize) -> u32 {
    u32::try_from(value).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clean_file_has_no_errors() {
        let text = "Main = {\n  AnyVar x = 1.0;\n};\n";
        let tree = parse(text);
        assert_eq!(syntax_errors(&tree, text), []);
    }

    #[test]
    fn reports_a_stray_token_with_its_position() {
        let text = "Main = {\n  AnyVar x = 1.0;\n  ) \n};\n";
        let tree = parse(text);
        let errors = syntax_errors(&tree, text);
        assert!(!errors.is_empty(), "{}", tree.root_node().to_sexp());
        let error = &errors[0];
        assert_eq!((error.line, error.column), (3, 3), "{errors:?}");
        assert_eq!(error.message, "unexpected ')'");
        assert_eq!(error.kind, SyntaxErrorKind::Error);
    }

    #[test]
    fn errors_are_in_source_order_with_consistent_positions() {
        let text = "AnyVar a = ;\nAnyVar b = 2;\nAnyVar = = 3;\n} }\n";
        let tree = parse(text);
        let errors = syntax_errors(&tree, text);
        assert!(errors.len() >= 2, "{errors:?}");
        let index = crate::text::LineIndex::new(text);
        for pair in errors.windows(2) {
            assert!(pair[0].range.start <= pair[1].range.start, "{errors:?}");
        }
        for error in &errors {
            let start = index.line_col(error.range.start);
            let end = index.line_col(error.range.end);
            assert_eq!((error.line, error.column), (start.line, start.column));
            assert_eq!((error.end_line, error.end_column), (end.line, end.column));
            assert!(!error.message.is_empty());
        }
    }

    #[test]
    fn missing_nodes_name_what_is_expected() {
        // A missing `;` between two declarations is a classic MISSING recovery; whatever the
        // grammar does, every MISSING error must say what it expected.
        let text = "Main = {\n  AnyVar x = 1.0\n  AnyVar y = 2.0;\n};\n";
        let tree = parse(text);
        let errors = syntax_errors(&tree, text);
        assert!(!errors.is_empty(), "{}", tree.root_node().to_sexp());
        for error in &errors {
            if let SyntaxErrorKind::Missing(kind) = &error.kind {
                assert!(error.message.contains(kind.as_str()), "{error:?}");
                assert!(error.range.is_empty());
            }
        }
    }

    #[test]
    fn diagnostics_of_a_small_fixture() {
        let text = "Main = {\n  AnyVar ok = 1.0;\n  AnyVar bad = 2.0 * ;\n  AnyVar fine = 3.0\n\n  AnyVar next = 4.0;\n  ) \n};\n";
        let rendered: Vec<String> = syntax_errors(&parse(text), text)
            .iter()
            .map(|e| {
                let (line, column, end_line, end_column) =
                    (e.line, e.column, e.end_line, e.end_column);
                format!(
                    "{line}:{column}-{end_line}:{end_column} {:?}: {}",
                    e.kind, e.message
                )
            })
            .collect();
        insta::assert_snapshot!(rendered.join("\n"), @r#"
        3:21-3:21 Missing("identifier"): expected identifier
        4:20-4:20 Missing(";"): expected ';'
        7:3-7:4 Error: unexpected ')'
        "#);
    }

    #[test]
    fn long_tokens_are_truncated() {
        assert_eq!(truncate("abcdef", 3), "abc...");
        assert_eq!(truncate("abc", 3), "abc");
        assert_eq!(truncate("ééééé", 2), "éé...");
    }

    #[test]
    fn a_text_parsed_in_pieces_gives_the_tree_of_the_whole() {
        let text = "Main = {\n  AnyVar x = 1.0; // ä comment\n  AnyString s = \"ü\";\n  AnyFolder F = { AnyVar y = {1, 2}; };\n};\n";
        let whole = parse(text);
        let boundaries: Vec<usize> = (0..=text.len())
            .filter(|&at| text.is_char_boundary(at))
            .collect();
        let mut parser = SyntaxParser::new();
        for step in [1, 2, 3, 7, 40, text.len()] {
            let mut pieces: Vec<Arc<str>> = Vec::new();
            let mut start = 0;
            for &at in boundaries.iter().step_by(step).skip(1).chain([&text.len()]) {
                pieces.push(Arc::from(&text[start..at]));
                start = at;
            }
            // An empty piece (the producer had nothing new) reads as nothing.
            pieces.insert(1, Arc::from(""));
            assert_eq!(pieces.concat(), text);
            let tree = parser.parse_pieces(pieces);
            assert_eq!(
                tree.root_node().to_sexp(),
                whole.root_node().to_sexp(),
                "pieces of {step} characters"
            );
            assert_eq!(
                tree.root_node().byte_range(),
                whole.root_node().byte_range()
            );
        }
        let nothing = parser.parse_pieces(Vec::new());
        assert_eq!(
            nothing.root_node().to_sexp(),
            parse("").root_node().to_sexp()
        );
    }

    #[test]
    fn reparse_matches_a_fresh_parse() {
        let old_text = "Main = {\n  AnyVar x = 1.0;\n  AnyVar y = 2.0;\n};\n";
        let mut parser = SyntaxParser::new();
        let old_tree = parser.parse(old_text);
        let at = old_text.find("1.0").unwrap();
        let edit = replace_edit(old_text, at..at + 3, "{1, 2,\n 3}");
        let new_text = format!(
            "{}{}{}",
            &old_text[..at],
            "{1, 2,\n 3}",
            &old_text[at + 3..]
        );
        let new_tree = parser.reparse(&new_text, &old_tree, &edit);
        assert_eq!(
            new_tree.root_node().to_sexp(),
            parse(&new_text).root_node().to_sexp()
        );
        assert_eq!(edit.new_end_position, Point::new(2, 3));
        assert_eq!(edit.old_end_position, Point::new(1, 16));
    }

    /// The guard steps over the subtrees too small to pass the limit; the node it finds is the
    /// one a walk of every node finds, at every limit (aliased nodes, comments and
    /// MISSING nodes included).
    #[test]
    fn depth_guard_finds_what_a_walk_of_every_node_finds() {
        let texts = [
            "Main = { AnyVar x = 1 + 2 * (3 - 4); // note\n AnyFolder F = { AnyVar y = {1, {2, 3}}; }; };".to_owned(),
            "Main = { AnyFolder A = { AnyFolder B = { #define M(x) x\n AnyVar v = f(a.b, g(-c))'; }; }; M(1) };".to_owned(),
            "Main = { AnyVar x = {1, 2; AnyVar y = ; };".to_owned(),
            format!("Main = {{ AnyVar x = a{}; /* c */ }};", "+a".repeat(300)),
            format!("Main = {{ {}{} }};", "AnyFolder F = {".repeat(40), "};".repeat(40)),
        ];
        for text in &texts {
            let tree = parse(text);
            let deepest = max_depth(&tree);
            let mut limits = vec![
                0,
                1,
                2,
                deepest / 2,
                deepest.saturating_sub(1),
                deepest,
                deepest + 1,
            ];
            limits.sort_unstable();
            limits.dedup();
            for limit in limits {
                let walked = first_at_depth(tree.walk(), 0, |depth| depth > limit);
                let guarded = too_deep(&tree, limit);
                assert_eq!(guarded, walked, "limit {limit} of {deepest} in {text}");
                assert_eq!(
                    guarded.is_some(),
                    limit < deepest,
                    "limit {limit} of {deepest}"
                );
                let root = tree.root_node();
                let inner = root.named_child(0).unwrap_or(root);
                assert_eq!(
                    too_deep_below(&tree, inner, limit),
                    first_at_depth(inner.walk(), usize::from(inner != root), |depth| depth
                        > limit)
                    .is_some(),
                    "limit {limit} below the first child in {text}"
                );
            }
        }
    }

    #[test]
    fn depth_of_a_small_file() {
        let tree = parse("Main = { AnyVar x = 1 + 2; };");
        let depth = max_depth(&tree);
        assert!((3..20).contains(&depth), "depth {depth}");
        assert!(too_deep(&tree, depth).is_none());
        assert!(too_deep(&tree, depth - 1).is_some());
    }

    #[test]
    fn depth_below_one_node_agrees_with_the_whole_tree() {
        let text = "Main = { AnyFolder F = { AnyVar x = ((1 + 2) * 3); }; AnyVar y = 4; };";
        let tree = parse(text);
        let depth = max_depth(&tree);
        let at = text.find("((").expect("the value");
        let end = text.find("3)").expect("the value's end") + 2;
        let value = tree
            .root_node()
            .descendant_for_byte_range(at, end)
            .expect("a node");
        // The deepest node is in `x`'s value: below it, the limits agree with the whole tree's.
        assert!(!too_deep_below(&tree, value, depth));
        assert!(too_deep_below(&tree, value, depth - 1));
        // `y`'s value is shallower than the deepest node.
        let at = text.find('4').expect("y's value");
        let shallow = tree
            .root_node()
            .descendant_for_byte_range(at, at + 1)
            .expect("a node");
        assert!(!too_deep_below(&tree, shallow, depth - 1));
        // A node of another tree has no depth in this one.
        let other = parse(text);
        assert!(too_deep_below(&tree, other.root_node(), depth));
    }

    #[test]
    fn deep_trees_are_measured_without_recursion() {
        let n = 200_000;
        for text in [
            format!(
                "Main = {{ AnyVar x = {}1{}; }};",
                "(".repeat(n),
                ")".repeat(n)
            ),
            format!("Main = {{ AnyVar x = {}1; }};", "- ".repeat(n)),
            format!("Main = {{ AnyVar x = a{}; }};", "+a".repeat(n)),
            format!(
                "Main = {{ AnyVar x = {}1{}; }};",
                "{".repeat(n),
                "}".repeat(n)
            ),
            format!(
                "Main = {{ {}{} }};",
                "AnyFolder F = {".repeat(n),
                "};".repeat(n)
            ),
        ] {
            let tree = parse(&text);
            let node = too_deep(&tree, MAX_TREE_DEPTH).expect("too deep");
            assert!(node.start_byte() < text.len());
            assert!(too_deep_below(&tree, tree.root_node(), MAX_TREE_DEPTH));
            assert!(max_depth(&tree) > MAX_TREE_DEPTH);
        }
    }

    /// Prints the deepest file of `ANYSCRIPT_CORPUS` (the figure behind [`MAX_TREE_DEPTH`]).
    #[test]
    #[ignore = "reads the corpus; run with --ignored and ANYSCRIPT_CORPUS set"]
    fn corpus_depths() {
        let Some(root) = std::env::var_os("ANYSCRIPT_CORPUS") else {
            return;
        };
        let mut stack = vec![std::path::PathBuf::from(root)];
        let mut deepest = (0, std::path::PathBuf::new());
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).into_iter().flatten().flatten() {
                let path = entry.path();
                if path.is_dir() {
                    stack.push(path);
                } else if path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("any"))
                {
                    let bytes = std::fs::read(&path).unwrap_or_default();
                    let depth = max_depth(&parse(&String::from_utf8_lossy(&bytes)));
                    if depth > deepest.0 {
                        deepest = (depth, path);
                    }
                }
            }
        }
        println!(
            "deepest file parse: {} levels in {}",
            deepest.0,
            deepest.1.display()
        );
    }
}
