//! The file parse: bytes decoded as the tools decode a file, parsed by the grammar, its syntax
//! errors listed, the file-level editor features made from the parse alone (folds, selection,
//! outline, semantic tokens), and an incremental re-parse after one edit compared with a fresh
//! parse of the edited text.
#![no_main]

use engine::syntax::{MAX_TREE_DEPTH, SyntaxParser, parse, replace_edit, syntax_errors, too_deep};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    anyscript_fuzz::on_big_stack(|| check(data));
});

fn check(data: &[u8]) {
    // The last three bytes, when there are enough, choose an edit of the text.
    let (body, edit) = match data.len().checked_sub(3) {
        Some(at) if at > 0 => (&data[..at], Some(&data[at..])),
        _ => (data, None),
    };
    let text = engine::text::decode(body);
    let tree = parse(&text);
    for error in syntax_errors(&tree, &text) {
        assert!(error.range.start <= error.range.end && error.range.end <= text.len());
        assert!(text.is_char_boundary(error.range.start) && text.is_char_boundary(error.range.end));
    }
    if too_deep(&tree, MAX_TREE_DEPTH).is_none() {
        let _ = engine::ide::folding::folding_ranges(&tree, &text);
        let _ = engine::ide::symbols::syntax_symbols(&tree, &text);
        let _ = engine::ide::folding::selection_ranges(&tree, &text, text.len() / 2);
    }
    let _ = engine::ide::semantic::semantic_tokens(&tree, &text, None);

    let Some(edit) = edit else { return };
    let mut start = usize::from(edit[0]) * text.len() / 256;
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let mut end = (start + usize::from(edit[1] % 16)).min(text.len());
    while !text.is_char_boundary(end) {
        end += 1;
    }
    let pieces = [
        "", "{", "}", ";", "=", "AnyVar x", "\"", "/*", "*/", "//", "\n", "#if 1\n", "(", ")",
    ];
    let inserted = pieces[usize::from(edit[2]) % pieces.len()];
    let mut edited = text.clone();
    edited.replace_range(start..end, inserted);
    let input = replace_edit(&text, start..end, inserted);
    let reparsed = SyntaxParser::new().reparse(&edited, &tree, &input);
    let fresh = parse(&edited);
    // Tree-sitter recovers from an error by what it can reuse, so only clean parses must agree.
    // The comparison walks the trees recursively, so it is made within the depth bound only.
    let clean = |tree: &tree_sitter::Tree| {
        !tree.root_node().has_error() && too_deep(tree, MAX_TREE_DEPTH).is_none()
    };
    if clean(&reparsed) && clean(&fresh) {
        assert_eq!(
            reparsed.root_node().to_sexp(),
            fresh.root_node().to_sexp(),
            "an incremental re-parse differs from a fresh parse"
        );
    }
}
