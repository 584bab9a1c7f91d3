//! The server's requests, each a short translation between LSP and an engine query.

use serde_json::Value;
use tower_lsp_server::ls_types::*;

use super::State;
use super::documents::path_of_uri;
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
        declaration_provider: Some(DeclarationCapability::Simple(true)),
        references_provider: Some(OneOf::Left(true)),
        rename_provider: Some(OneOf::Right(RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        document_link_provider: Some(DocumentLinkOptions {
            resolve_provider: Some(false),
            work_done_progress_options: Default::default(),
        }),
        hover_provider: Some(HoverProviderCapability::Simple(true)),
        document_formatting_provider: Some(OneOf::Left(true)),
        document_range_formatting_provider: Some(OneOf::Left(true)),
        completion_provider: Some(super::completion::options()),
        code_action_provider: Some(CodeActionProviderCapability::Simple(true)),
        document_symbol_provider: Some(OneOf::Left(true)),
        workspace_symbol_provider: Some(OneOf::Left(true)),
        code_lens_provider: Some(CodeLensOptions {
            resolve_provider: Some(true),
        }),
        inlay_hint_provider: Some(OneOf::Left(true)),
        color_provider: Some(ColorProviderCapability::Simple(true)),
        folding_range_provider: Some(FoldingRangeProviderCapability::Simple(true)),
        selection_range_provider: Some(SelectionRangeProviderCapability::Simple(true)),
        semantic_tokens_provider: Some(SemanticTokensServerCapabilities::SemanticTokensOptions(
            SemanticTokensOptions {
                legend: super::structure::legend(),
                range: Some(true),
                full: Some(SemanticTokensFullOptions::Bool(true)),
                ..Default::default()
            },
        )),
        execute_command_provider: Some(ExecuteCommandOptions {
            commands: vec![
                "anyscript.objectName".to_owned(),
                "anyscript.modelTree".to_owned(),
                "anyscript.modelInformation".to_owned(),
                "anyscript.runOperation".to_owned(),
                "anyscript.studyOutput".to_owned(),
                "anyscript.operations".to_owned(),
                "anyscript.mainFiles".to_owned(),
                "anyscript.outputNames".to_owned(),
            ],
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
    let uri = super::documents::argument_uri(argument)?;
    let position: Position = serde_json::from_value(argument.get("position")?.clone()).ok()?;
    let (path, offset) = locate(state, &uri, position)?;
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    engine::ide::absolute_name_at(&analysis, file, offset).map(Value::String)
}
