//! Requests about a document's structure, answered from its text and file parse (so they work
//! on any file in any state): folding ranges, selection ranges, and semantic tokens, refined
//! with the model when one holds the document as it is.

use std::sync::Arc;

use engine::analysis::Analysis;
use engine::ide::folding::{self, FoldKind};
use engine::ide::semantic::{self, TokenType, modifiers};
use engine::source::FileId;
use engine::text::LineIndex;
use tower_lsp_server::ls_types::*;

use super::State;
use super::documents::path_of_uri;
use super::text;

/// The legend of the semantic tokens: types in the order of [`TokenType::ALL`], modifiers in
/// bit order.
pub fn legend() -> SemanticTokensLegend {
    SemanticTokensLegend {
        token_types: TokenType::ALL
            .iter()
            .map(|ty| match ty {
                TokenType::Class => SemanticTokenType::CLASS,
                TokenType::Object => SemanticTokenType::VARIABLE,
                TokenType::Member => SemanticTokenType::PROPERTY,
                TokenType::Reference => SemanticTokenType::new("reference"),
                TokenType::Macro => SemanticTokenType::MACRO,
                TokenType::PathMacro => SemanticTokenType::new("pathMacro"),
            })
            .collect(),
        token_modifiers: modifiers::ALL
            .iter()
            .map(|name| match *name {
                "declaration" => SemanticTokenModifier::DECLARATION,
                "readonly" => SemanticTokenModifier::READONLY,
                "deprecated" => SemanticTokenModifier::DEPRECATED,
                _ => SemanticTokenModifier::DEFAULT_LIBRARY,
            })
            .collect(),
    }
}

/// A document's text as the editor has it, and the analysis that holds it if that analysis
/// read the same text.
struct Source {
    text: String,
    lines: LineIndex,
    model: Option<(Arc<Analysis>, FileId)>,
}

fn source(state: &State, uri: &Uri) -> Option<Source> {
    let path = path_of_uri(uri)?;
    let analysis = state.analysis_of(&path).and_then(|analysis| {
        let file = analysis.unit.file_by_path(&path)?;
        Some((analysis, file))
    });
    let text = match (state.documents.get(&path), &analysis) {
        (Some(doc), _) => doc.text(),
        (None, Some((analysis, file))) => analysis.file(*file).text.to_string(),
        (None, None) => return None,
    };
    let model = analysis.filter(|(analysis, file)| *analysis.file(*file).text == *text);
    Some(Source {
        lines: LineIndex::new(&text),
        text,
        model,
    })
}

/// `textDocument/foldingRange`.
pub fn folding_ranges(state: &State, params: &FoldingRangeParams) -> Option<Vec<FoldingRange>> {
    let source = source(state, &params.text_document.uri)?;
    let tree = engine::syntax::parse(&source.text);
    Some(
        folding::folding_ranges(&tree, &source.text)
            .into_iter()
            .map(|fold| FoldingRange {
                start_line: fold.start_line,
                end_line: fold.end_line,
                kind: Some(match fold.kind {
                    FoldKind::Region => FoldingRangeKind::Region,
                    FoldKind::Comment => FoldingRangeKind::Comment,
                    FoldKind::Imports => FoldingRangeKind::Imports,
                }),
                ..Default::default()
            })
            .collect(),
    )
}

/// `textDocument/selectionRange`.
pub fn selection_ranges(
    state: &State,
    params: &SelectionRangeParams,
) -> Option<Vec<SelectionRange>> {
    let source = source(state, &params.text_document.uri)?;
    let tree = engine::syntax::parse(&source.text);
    let encoding = state.encoding();
    let answers = params
        .positions
        .iter()
        .map(|position| {
            let offset = text::text_offset(&source.text, *position, encoding);
            let ranges = folding::selection_ranges(&tree, &source.text, offset);
            // Outermost first, so each range is the parent of the next.
            let mut selection: Option<SelectionRange> = None;
            for range in ranges.into_iter().rev() {
                selection = Some(SelectionRange {
                    range: text::text_range(&source.text, &source.lines, range, encoding),
                    parent: selection.map(Box::new),
                });
            }
            selection.unwrap_or(SelectionRange {
                range: Range::new(*position, *position),
                parent: None,
            })
        })
        .collect();
    Some(answers)
}

/// Semantic tokens of a document, in LSP's relative encoding, restricted to `range` if given.
fn tokens(state: &State, uri: &Uri, range: Option<Range>) -> Option<Vec<SemanticToken>> {
    let source = source(state, uri)?;
    let tree = engine::syntax::parse(&source.text);
    let encoding = state.encoding();
    let model = source
        .model
        .as_ref()
        .map(|(analysis, file)| (analysis.as_ref(), *file));
    let found = semantic::semantic_tokens(&tree, &source.text, model);
    let mut out = Vec::new();
    let (mut previous_line, mut previous_start) = (0, 0);
    for token in found {
        let start = text::text_position(&source.text, &source.lines, token.range.start, encoding);
        let end = text::text_position(&source.text, &source.lines, token.range.end, encoding);
        if end.line != start.line {
            continue;
        }
        if let Some(range) = range
            && (start < range.start || start > range.end)
        {
            continue;
        }
        let delta_line = start.line - previous_line;
        let delta_start = if delta_line == 0 {
            start.character - previous_start
        } else {
            start.character
        };
        out.push(SemanticToken {
            delta_line,
            delta_start,
            length: end.character - start.character,
            token_type: token.ty.index(),
            token_modifiers_bitset: token.modifiers,
        });
        previous_line = start.line;
        previous_start = start.character;
    }
    Some(out)
}

/// `textDocument/semanticTokens/full`.
pub fn semantic_tokens_full(
    state: &State,
    params: &SemanticTokensParams,
) -> Option<SemanticTokensResult> {
    let data = tokens(state, &params.text_document.uri, None)?;
    Some(SemanticTokensResult::Tokens(SemanticTokens {
        result_id: None,
        data,
    }))
}

/// `textDocument/semanticTokens/range`.
pub fn semantic_tokens_range(
    state: &State,
    params: &SemanticTokensRangeParams,
) -> Option<SemanticTokensRangeResult> {
    let data = tokens(state, &params.text_document.uri, Some(params.range))?;
    Some(SemanticTokensRangeResult::Tokens(SemanticTokens {
        result_id: None,
        data,
    }))
}
