//! Navigation requests: definition (references followed), declaration (stopping at the
//! reference), references, rename (with prepare), document links on include paths, and hover.
//! Each is a translation between LSP positions and an `engine::ide` query.

use std::collections::HashMap;
use std::sync::Arc;

use engine::analysis::Analysis;
use engine::ide::{hover as engine_hover, navigation as nav};
use engine::preprocess::SourceLocation;
use engine::source::FileId;
use tower_lsp_server::jsonrpc::{Error, Result};
use tower_lsp_server::ls_types::*;

use super::State;
use super::documents::path_of_uri;
use super::text::{self, Encoding};

/// The analysis that holds a document, the document's file in it, and the byte offset of a
/// position, counted in the text the analysis read.
pub(super) fn position_in(
    state: &State,
    uri: &Uri,
    position: Position,
) -> Option<(Arc<Analysis>, FileId, usize)> {
    let path = path_of_uri(uri)?;
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    let offset = text::text_offset(&analysis.file(file).text, position, state.encoding());
    Some((analysis, file, offset))
}

/// The LSP range of a byte range of a file of an analysis.
pub(super) fn lsp_range(
    analysis: &Analysis,
    file: FileId,
    range: std::ops::Range<usize>,
    encoding: Encoding,
) -> Range {
    let source = analysis.file(file);
    text::text_range(&source.text, &source.lines, range, encoding)
}

/// The LSP location of an engine location, with the client's URI for the file.
pub(super) fn lsp_location(
    state: &State,
    analysis: &Analysis,
    location: &SourceLocation,
) -> Option<Location> {
    let uri = state.uri_of(&analysis.file(location.file).path)?;
    Some(Location::new(
        uri,
        lsp_range(
            analysis,
            location.file,
            location.range.clone(),
            state.encoding(),
        ),
    ))
}

/// `textDocument/definition` (`follow`: through every `&` reference to the real object) and
/// `textDocument/declaration` (not following: the reference itself).
pub fn definition(
    state: &State,
    params: &TextDocumentPositionParams,
    follow: bool,
) -> Option<GotoDefinitionResponse> {
    let (analysis, file, offset) = position_in(state, &params.text_document.uri, params.position)?;
    let location = nav::definition(&analysis, file, offset, follow)?;
    lsp_location(state, &analysis, &location).map(GotoDefinitionResponse::Scalar)
}

/// `textDocument/references`.
pub fn references(state: &State, params: &ReferenceParams) -> Option<Vec<Location>> {
    let position = &params.text_document_position;
    let (analysis, file, offset) =
        position_in(state, &position.text_document.uri, position.position)?;
    let include_declaration = params.context.include_declaration;
    let locations = nav::references(&analysis, file, offset, include_declaration);
    Some(
        locations
            .iter()
            .filter_map(|location| lsp_location(state, &analysis, location))
            .collect(),
    )
}

/// `textDocument/prepareRename`: the name's range, or the reason it cannot be renamed.
pub fn prepare_rename(
    state: &State,
    params: &TextDocumentPositionParams,
) -> Result<Option<PrepareRenameResponse>> {
    let Some((analysis, file, offset)) =
        position_in(state, &params.text_document.uri, params.position)
    else {
        return Ok(None);
    };
    let plan = nav::prepare_rename(&analysis, file, offset).map_err(Error::invalid_params)?;
    let range = lsp_range(&analysis, plan.at.file, plan.at.range, state.encoding());
    Ok(Some(PrepareRenameResponse::RangeWithPlaceholder {
        range,
        placeholder: plan.name,
    }))
}

/// `textDocument/rename`: a workspace edit over every file that writes the name, or the reason
/// the rename is refused.
pub fn rename(state: &State, params: &RenameParams) -> Result<Option<WorkspaceEdit>> {
    let position = &params.text_document_position;
    let Some((analysis, file, offset)) =
        position_in(state, &position.text_document.uri, position.position)
    else {
        return Ok(None);
    };
    let edits =
        nav::rename(&analysis, file, offset, &params.new_name).map_err(Error::invalid_params)?;
    let mut changes: HashMap<Uri, Vec<TextEdit>> = HashMap::new();
    for edit in edits {
        let Some(location) = lsp_location(state, &analysis, &edit) else {
            continue;
        };
        changes
            .entry(location.uri)
            .or_default()
            .push(TextEdit::new(location.range, params.new_name.clone()));
    }
    Ok(Some(WorkspaceEdit::new(changes)))
}

/// `textDocument/documentLink`: include paths, linked to the files they include.
pub fn document_links(state: &State, params: &DocumentLinkParams) -> Option<Vec<DocumentLink>> {
    let path = path_of_uri(&params.text_document.uri)?;
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    let encoding = state.encoding();
    Some(
        nav::document_links(&analysis, file)
            .into_iter()
            .filter_map(|link| {
                let target = analysis.file(link.target);
                Some(DocumentLink {
                    range: lsp_range(&analysis, file, link.range, encoding),
                    target: Some(state.uri_of(&target.path)?),
                    tooltip: Some(target.path.clone()),
                    data: None,
                })
            })
            .collect(),
    )
}

/// `textDocument/hover`.
pub fn hover(state: &State, params: &TextDocumentPositionParams) -> Option<Hover> {
    let (analysis, file, offset) = position_in(state, &params.text_document.uri, params.position)?;
    let info = engine_hover::hover(&analysis, file, offset)?;
    Some(Hover {
        contents: HoverContents::Markup(MarkupContent {
            kind: MarkupKind::Markdown,
            value: info.markdown,
        }),
        range: Some(lsp_range(&analysis, file, info.range, state.encoding())),
    })
}
