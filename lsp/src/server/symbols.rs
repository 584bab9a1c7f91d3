//! Symbol requests: the outline of a document (the model tree of the file, or the file parse's
//! outline when no model holds it), workspace symbols over every analysed model, and the
//! `anyscript.modelTree` command for the editor's tree view.

use std::collections::HashSet;

use engine::analysis::Analysis;
use engine::ide::symbols::{self, ModelNode, Symbol, SymbolKind as Kind};
use serde_json::{Value, json};
use tower_lsp_server::ls_types::*;

use super::State;
use super::documents::{argument_path, path_of_uri};
use super::navigation::{lsp_location, lsp_range};
use super::text;

/// Workspace symbols answer with at most this many.
const MAX_WORKSPACE_SYMBOLS: usize = 256;

fn lsp_kind(kind: Kind) -> SymbolKind {
    match kind {
        Kind::Folder => SymbolKind::NAMESPACE,
        Kind::Object => SymbolKind::OBJECT,
        Kind::Value => SymbolKind::VARIABLE,
        Kind::Reference => SymbolKind::VARIABLE,
        Kind::Reopen => SymbolKind::MODULE,
        Kind::Template => SymbolKind::CLASS,
        Kind::Member => SymbolKind::PROPERTY,
    }
}

fn kind_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Folder => "folder",
        Kind::Object => "object",
        Kind::Value => "value",
        Kind::Reference => "reference",
        Kind::Reopen => "reopen",
        Kind::Template => "template",
        Kind::Member => "member",
    }
}

fn to_document_symbol(
    symbol: Symbol,
    range_of: &dyn Fn(std::ops::Range<usize>) -> Range,
) -> DocumentSymbol {
    let children: Vec<DocumentSymbol> = symbol
        .children
        .into_iter()
        .map(|child| to_document_symbol(child, range_of))
        .collect();
    #[allow(deprecated)]
    DocumentSymbol {
        name: symbol.name,
        detail: (!symbol.detail.is_empty()).then_some(symbol.detail),
        kind: lsp_kind(symbol.kind),
        tags: None,
        deprecated: None,
        range: range_of(symbol.range),
        selection_range: range_of(symbol.selection_range),
        children: (!children.is_empty()).then_some(children),
    }
}

/// `textDocument/documentSymbol`.
pub fn document_symbols(
    state: &State,
    params: &DocumentSymbolParams,
) -> Option<DocumentSymbolResponse> {
    let path = path_of_uri(&params.text_document.uri)?;
    let encoding = state.encoding();
    if let Some(analysis) = state.analysis_of(&path)
        && let Some(file) = analysis.unit.file_by_path(&path)
    {
        let range_of = |range| lsp_range(&analysis, file, range, encoding);
        let symbols = symbols::document_symbols(&analysis, file)
            .into_iter()
            .map(|symbol| to_document_symbol(symbol, &range_of))
            .collect();
        return Some(DocumentSymbolResponse::Nested(symbols));
    }
    // No model holds the file: its outline from the file parse.
    let text = state.documents.get(&path)?.text();
    let tree = engine::syntax::parse(&text);
    let lines = engine::text::LineIndex::new(&text);
    let range_of = |range| text::text_range(&text, &lines, range, encoding);
    let symbols = symbols::syntax_symbols(&tree, &text)
        .into_iter()
        .map(|symbol| to_document_symbol(symbol, &range_of))
        .collect();
    Some(DocumentSymbolResponse::Nested(symbols))
}

/// `workspace/symbol`: declared objects and class templates of every analysed model.
pub fn workspace_symbols(state: &State, params: &WorkspaceSymbolParams) -> WorkspaceSymbolResponse {
    let mut seen = HashSet::new();
    let mut found = Vec::new();
    let mut mains: Vec<&String> = state.models.keys().collect();
    mains.sort();
    for main in mains {
        let analysis = &state.models[main].analysis;
        for symbol in symbols::workspace_symbols(analysis, &params.query, MAX_WORKSPACE_SYMBOLS) {
            let Some(location) = lsp_location(state, analysis, &symbol.location) else {
                continue;
            };
            if !seen.insert((location.uri.clone(), location.range.start)) {
                continue;
            }
            found.push(WorkspaceSymbol {
                name: symbol.name,
                kind: lsp_kind(symbol.kind),
                tags: None,
                container_name: (!symbol.container.is_empty()).then_some(symbol.container),
                location: OneOf::Left(location),
                data: None,
            });
        }
    }
    found.truncate(MAX_WORKSPACE_SYMBOLS);
    WorkspaceSymbolResponse::Nested(found)
}

fn tree_json(state: &State, analysis: &Analysis, node: ModelNode) -> Value {
    let location = node
        .location
        .as_ref()
        .and_then(|location| lsp_location(state, analysis, location));
    let children: Vec<Value> = node
        .children
        .into_iter()
        .map(|child| tree_json(state, analysis, child))
        .collect();
    let mut value = json!({
        "name": node.name,
        "class": node.class,
        "absoluteName": node.absolute_name,
        "kind": kind_name(node.kind),
        "uri": location.as_ref().map(|l| l.uri.to_string()),
        "range": location.map(|l| l.range),
        "children": children,
    });
    if let (Some(target), Some(map)) = (node.target, value.as_object_mut()) {
        map.insert("target".to_owned(), Value::String(target));
    }
    value
}

/// `anyscript.modelTree {"uri"}`: the model tree of the model that holds the document, from
/// `Main` down: `{"name", "class", "absoluteName", "kind", "uri", "range", "children"}` (and
/// `"target"`, the absolute name a reference stands for); null when no model holds it.
pub fn model_tree(state: &State, argument: &Value) -> Option<Value> {
    let path = argument_path(argument)?;
    let analysis = state.analysis_of(&path)?;
    let tree = symbols::model_tree(&analysis);
    Some(tree_json(state, &analysis, tree))
}
