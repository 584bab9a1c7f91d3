//! Folding and selection ranges, from one file's text and its file parse alone (they need no
//! model and work on any file in any state).
//!
//! Folds: bodies, arrays and argument lists over several lines; `#if`/`#ifdef`/`#ifpathexists`
//! blocks, split at `#else`/`#elif` (directives are flat extras in the tree, so they are paired
//! here); block comments and runs of line comments; runs of `#include` lines.

use std::ops::Range;

use tree_sitter::{Node, Tree};

use anyscript_model::model::ast::split_path;
use anyscript_syntax::text::LineIndex;

/// What a fold holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FoldKind {
    /// Code: a body, an array, an `#if` branch.
    Region,
    /// Comments.
    Comment,
    /// `#include` lines.
    Imports,
}

/// A folding range: lines `start_line..=end_line` (0-based), of which the first stays visible.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Fold {
    /// The first line (stays visible).
    pub start_line: u32,
    /// The last line folded away.
    pub end_line: u32,
    /// What it holds.
    pub kind: FoldKind,
}

/// Every node of the tree, in document order.
fn preorder<'t>(tree: &'t Tree) -> Vec<Node<'t>> {
    let mut nodes = Vec::new();
    let mut cursor = tree.walk();
    loop {
        nodes.push(cursor.node());
        if cursor.goto_first_child() {
            continue;
        }
        loop {
            if cursor.goto_next_sibling() {
                break;
            }
            if !cursor.goto_parent() {
                return nodes;
            }
        }
    }
}

fn directive_word(node: Node<'_>, text: &str) -> Option<String> {
    let directive = match node.kind() {
        "preproc_call" => node.child_by_field_name("directive")?,
        _ => node,
    };
    let raw = text.get(directive.byte_range())?;
    Some(
        raw.trim_start_matches('#')
            .trim_start()
            .split(|c: char| !c.is_ascii_alphanumeric() && c != '_')
            .next()
            .unwrap_or("")
            .to_owned(),
    )
}

/// Whether only blanks stand before `offset` on its line.
fn first_on_line(text: &str, offset: usize) -> bool {
    let begin = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    text[begin..offset].trim().is_empty()
}

/// The folding ranges of a file.
pub fn folding_ranges(tree: &Tree, text: &str) -> Vec<Fold> {
    // A file nested too deep is not analysed; it gets no folds either (nor thousands of them).
    if anyscript_syntax::parse::too_deep(tree, anyscript_syntax::parse::MAX_TREE_DEPTH).is_some() {
        return Vec::new();
    }
    let lines = LineIndex::new(text);
    let line = |offset: usize| {
        lines
            .line_col(offset.min(text.len()))
            .line
            .saturating_sub(1)
    };
    let mut folds = Vec::new();
    let push = |start: u32, end: u32, kind: FoldKind, folds: &mut Vec<Fold>| {
        if end > start {
            folds.push(Fold {
                start_line: start,
                end_line: end,
                kind,
            });
        }
    };
    let mut conditionals: Vec<u32> = Vec::new();
    // (first line, last line) of the current run of line comments / includes.
    let mut comment_run: Option<(u32, u32)> = None;
    let mut include_run: Option<(u32, u32)> = None;
    for node in preorder(tree) {
        let start = line(node.start_byte());
        let last = line(node.end_byte().saturating_sub(1).max(node.start_byte()));
        match node.kind() {
            "body" | "array" | "argument_list" | "template_arguments" | "template_parameters" => {
                // Up to the line before the closing bracket, which stays visible.
                push(start, last.saturating_sub(1), FoldKind::Region, &mut folds);
            }
            "comment" | "doc_comment" => {
                let raw = text.get(node.byte_range()).unwrap_or("");
                if raw.starts_with("/*") {
                    push(start, last, FoldKind::Comment, &mut folds);
                } else if first_on_line(text, node.start_byte()) {
                    comment_run = match comment_run {
                        Some((first, previous)) if start == previous + 1 => Some((first, start)),
                        Some((first, previous)) => {
                            push(first, previous, FoldKind::Comment, &mut folds);
                            Some((start, start))
                        }
                        None => Some((start, start)),
                    };
                }
            }
            "preproc_include" | "preproc_import" => {
                include_run = match include_run {
                    Some((first, previous)) if start == previous + 1 => Some((first, start)),
                    Some((first, previous)) => {
                        push(first, previous, FoldKind::Imports, &mut folds);
                        Some((start, start))
                    }
                    None => Some((start, start)),
                };
            }
            "preproc_if" | "preproc_ifdef" | "preproc_ifpathexists" => conditionals.push(start),
            "preproc_else" => {
                if let Some(open) = conditionals.pop() {
                    push(open, start.saturating_sub(1), FoldKind::Region, &mut folds);
                }
                conditionals.push(start);
            }
            "preproc_call" if directive_word(node, text).as_deref() == Some("elif") => {
                if let Some(open) = conditionals.pop() {
                    push(open, start.saturating_sub(1), FoldKind::Region, &mut folds);
                }
                conditionals.push(start);
            }
            "preproc_endif" => {
                if let Some(open) = conditionals.pop() {
                    push(open, start.saturating_sub(1), FoldKind::Region, &mut folds);
                }
            }
            _ => {}
        }
    }
    if let Some((first, last)) = comment_run {
        push(first, last, FoldKind::Comment, &mut folds);
    }
    if let Some((first, last)) = include_run {
        push(first, last, FoldKind::Imports, &mut folds);
    }
    folds.sort_by_key(|fold| (fold.start_line, std::cmp::Reverse(fold.end_line)));
    folds.dedup_by(|a, b| a.start_line == b.start_line && a.end_line == b.end_line);
    folds
}

/// The ranges a "expand selection" steps through from `offset`, innermost first, each holding
/// the one before: the name segment under the cursor and the path up to it, then every
/// enclosing node (the inside of a body or array before the whole of it).
pub fn selection_ranges(tree: &Tree, text: &str, offset: usize) -> Vec<Range<usize>> {
    let mut ranges: Vec<Range<usize>> = Vec::new();
    let push = |range: Range<usize>, ranges: &mut Vec<Range<usize>>| {
        let grows = ranges.last().is_none_or(|last| {
            range.start <= last.start && range.end >= last.end && range != *last
        });
        if grows {
            ranges.push(range);
        }
    };
    let offset = offset.min(text.len());
    let Some(mut node) = tree.root_node().descendant_for_byte_range(offset, offset) else {
        return ranges;
    };
    if matches!(node.kind(), "path" | "scoped_path")
        || node.parent().is_some_and(|p| p.kind() == "scoped_path")
    {
        let path =
            if node.kind() == "path" && node.parent().is_some_and(|p| p.kind() == "scoped_path") {
                node.parent().unwrap_or(node)
            } else {
                node
            };
        let start = path.start_byte();
        let (_, segments) = split_path(text.get(path.byte_range()).unwrap_or(""), start as u32);
        if let Some(segment) = segments
            .iter()
            .find(|s| s.range.start as usize <= offset && offset <= s.range.end as usize)
        {
            push(
                segment.range.start as usize..segment.range.end as usize,
                &mut ranges,
            );
            push(start..segment.range.end as usize, &mut ranges);
        }
        node = path;
    }
    let mut current = Some(node);
    while let Some(n) = current {
        if matches!(n.kind(), "body" | "array" | "argument_list") && n.named_child_count() > 0 {
            let first = n.named_child(0);
            let last = n.named_child((n.named_child_count() - 1) as u32);
            if let (Some(first), Some(last)) = (first, last) {
                push(first.start_byte()..last.end_byte(), &mut ranges);
            }
        }
        push(n.byte_range(), &mut ranges);
        current = n.parent();
    }
    ranges
}

#[cfg(test)]
mod tests;
