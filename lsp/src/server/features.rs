//! The server's requests, each a short translation between LSP and an engine query.

use serde_json::Value;
use tower_lsp_server::ls_types::*;

use super::State;
use super::documents::{path_of_uri, uri_of_path};
use super::text::{self, Encoding};

/// What the server offers.
pub fn capabilities(encoding: Encoding) -> ServerCapabilities {
    ServerCapabilities {
        position_encoding: Some(match encoding {
            Encoding::Utf8 => PositionEncodingKind::UTF8,
            Encoding::Utf16 => PositionEncodingKind::UTF16,
        }),
        text_document_sync: Some(TextDocumentSyncCapability::Options(
            TextDocumentSyncOptions {
                open_close: Some(true),
                change: Some(TextDocumentSyncKind::INCREMENTAL),
                save: Some(TextDocumentSyncSaveOptions::Supported(true)),
                ..Default::default()
            },
        )),
        definition_provider: Some(OneOf::Left(true)),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        execute_command_provider: Some(ExecuteCommandOptions {
            commands: vec!["anyscript.objectName".to_owned()],
            ..Default::default()
        }),
        ..Default::default()
    }
}

/// (path, byte offset) of an LSP document position, reading the open document or the file the
/// analysis holds.
fn locate(state: &State, uri: &Uri, position: Position) -> Option<(String, usize)> {
    let path = path_of_uri(uri)?;
    let encoding = state.encoding();
    if let Some(doc) = state.documents.get(&path) {
        return Some((path, text::rope_offset(&doc.rope, position, encoding)));
    }
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    Some((
        path,
        text::text_offset(&analysis.file(file).text, position, encoding),
    ))
}

/// `anyscript.objectName {"uri", "position"}`: the absolute name at a position, or null.
pub fn object_name(state: &State, argument: &Value) -> Option<Value> {
    let uri: Uri = serde_json::from_value(argument.get("uri")?.clone()).ok()?;
    let position: Position = serde_json::from_value(argument.get("position")?.clone()).ok()?;
    let (path, offset) = locate(state, &uri, position)?;
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    engine::ide::absolute_name_at(&analysis, file, offset).map(Value::String)
}

/// Go to definition: the declaration of the object at the position, references followed.
pub fn definition(
    state: &State,
    params: &TextDocumentPositionParams,
) -> Option<GotoDefinitionResponse> {
    let (path, offset) = locate(state, &params.text_document.uri, params.position)?;
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    let (target_file, range) = engine::ide::definition_at(&analysis, file, offset, true)?;
    let target = analysis.file(target_file);
    let uri = uri_of_path(&target.path)?;
    let range = text::text_range(&target.text, &target.lines, range, state.encoding());
    Some(GotoDefinitionResponse::Scalar(Location::new(uri, range)))
}

/// Hover: the absolute name and class of the object at the position.
pub fn hover(state: &State, params: &TextDocumentPositionParams) -> Option<Hover> {
    let (path, offset) = locate(state, &params.text_document.uri, params.position)?;
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    let hit = engine::ide::hit_at(&analysis, file, offset)?;
    let name = engine::ide::target_name(&analysis, &hit.target);
    let class = match &hit.target {
        engine::ide::Target::Object(id) => analysis.model.object(*id).class.clone(),
        engine::ide::Target::Member(..) => String::new(),
    };
    let mut markdown = format!("```anyscript\n{class} {name}\n```");
    if let Some(description) = engine::catalog::catalog()
        .class(&class)
        .map(|info| info.description.clone())
        .filter(|d| !d.is_empty())
    {
        markdown.push_str("\n\n");
        markdown.push_str(&description);
    }
    Some(Hover {
        contents: HoverContents::Markup(MarkupContent {
            kind: MarkupKind::Markdown,
            value: markdown,
        }),
        range: None,
    })
}
