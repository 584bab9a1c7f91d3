//! Completion, its resolve, and the "Copy absolute name" code action: LSP positions and items
//! around `engine::ide::completion`.
//!
//! A completion request never analyses: it reads the open buffer and the latest analysis of a
//! model that holds the file (which may be one edit old; the engine reads the spot from the
//! buffer). The state lock is held only to copy what the answer needs.

use std::sync::Arc;

use engine::analysis::Analysis;
use engine::ide::completion::{
    CompletionCandidate, CompletionInput, CompletionKind, completions, documentation,
    snippet_to_plain,
};
use ropey::Rope;
use serde_json::{Value, json};
use tower_lsp_server::ls_types::*;

use super::State;
use super::documents::path_of_uri;
use super::text::{Encoding, rope_offset, rope_position};
use crate::disk::{Buffers, DiskFiles};

/// The completion options the server announces.
pub fn options() -> CompletionOptions {
    CompletionOptions {
        resolve_provider: Some(true),
        trigger_characters: Some(
            [".", "\"", "<", "/", "\\", "&", "#"]
                .iter()
                .map(|c| (*c).to_owned())
                .collect(),
        ),
        ..Default::default()
    }
}

/// Whether the client's completion items may be snippets.
pub fn snippet_support(capabilities: &ClientCapabilities) -> bool {
    capabilities
        .text_document
        .as_ref()
        .and_then(|text| text.completion.as_ref())
        .and_then(|completion| completion.completion_item.as_ref())
        .and_then(|item| item.snippet_support)
        .unwrap_or(false)
}

/// What a completion answer needs, copied out of the state.
pub struct Request {
    path: String,
    rope: Rope,
    text: String,
    offset: usize,
    analysis: Option<Arc<Analysis>>,
    encoding: Encoding,
    snippets: bool,
    /// The open documents: listed in their folders even before they are saved.
    buffers: Buffers,
}

/// Copies what [`answer`] needs (under the state lock, briefly); `None` if the document is not
/// open.
pub fn request(state: &State, params: &CompletionParams) -> Option<Request> {
    let position = &params.text_document_position;
    let path = path_of_uri(&position.text_document.uri)?;
    let doc = state.documents.get(&path)?;
    let encoding = state.encoding();
    let offset = rope_offset(&doc.rope, position.position, encoding);
    Some(Request {
        rope: doc.rope.clone(),
        text: doc.text(),
        offset,
        analysis: state.analysis_of(&path),
        encoding,
        snippets: state.snippet_support,
        buffers: super::documents::buffers(&state.documents),
        path,
    })
}

/// The completion list for a request.
pub fn answer(request: &Request) -> CompletionResponse {
    let analysis = request.analysis.as_deref();
    let file = analysis.and_then(|analysis| analysis.unit.file_by_path(&request.path));
    let lister = DiskFiles::with_buffers(Arc::clone(&request.buffers));
    let found = completions(&CompletionInput {
        analysis,
        file,
        text: &request.text,
        path: &request.path,
        offset: request.offset,
        files: Some(&lister),
    });
    let items = found
        .items
        .into_iter()
        .map(|candidate| to_item(request, candidate))
        .collect();
    CompletionResponse::List(CompletionList {
        is_incomplete: found.incomplete,
        items,
    })
}

fn kind(kind: CompletionKind) -> CompletionItemKind {
    match kind {
        CompletionKind::Class => CompletionItemKind::CLASS,
        CompletionKind::Member => CompletionItemKind::FIELD,
        CompletionKind::Object => CompletionItemKind::VARIABLE,
        CompletionKind::Function => CompletionItemKind::FUNCTION,
        CompletionKind::Constant => CompletionItemKind::CONSTANT,
        CompletionKind::Macro => CompletionItemKind::VALUE,
        CompletionKind::File => CompletionItemKind::FILE,
        CompletionKind::Folder => CompletionItemKind::FOLDER,
        CompletionKind::Snippet => CompletionItemKind::SNIPPET,
    }
}

fn to_item(request: &Request, candidate: CompletionCandidate) -> CompletionItem {
    let snippet = candidate.is_snippet && request.snippets;
    let new_text = if candidate.is_snippet && !request.snippets {
        snippet_to_plain(&candidate.insert_text)
    } else {
        candidate.insert_text
    };
    let range = Range::new(
        rope_position(&request.rope, candidate.replace.start, request.encoding),
        rope_position(&request.rope, candidate.replace.end, request.encoding),
    );
    let command = (candidate.kind == CompletionKind::Folder).then(|| Command {
        title: "Suggest".to_owned(),
        command: "editor.action.triggerSuggest".to_owned(),
        arguments: None,
    });
    CompletionItem {
        label: candidate.label,
        kind: Some(kind(candidate.kind)),
        detail: candidate.detail,
        documentation: candidate.documentation.map(markdown),
        sort_text: Some(candidate.sort_text),
        filter_text: candidate.filter_text,
        insert_text_format: Some(if snippet {
            InsertTextFormat::SNIPPET
        } else {
            InsertTextFormat::PLAIN_TEXT
        }),
        text_edit: Some(CompletionTextEdit::Edit(TextEdit { range, new_text })),
        tags: candidate
            .deprecated
            .then(|| vec![CompletionItemTag::DEPRECATED]),
        data: candidate.doc_key.map(|key| json!({ "key": key })),
        command,
        ..Default::default()
    }
}

fn markdown(value: String) -> Documentation {
    Documentation::MarkupContent(MarkupContent {
        kind: MarkupKind::Markdown,
        value,
    })
}

/// `completionItem/resolve`: the documentation of an item that has a key for it.
pub fn resolve(mut item: CompletionItem) -> CompletionItem {
    if item.documentation.is_none()
        && let Some(text) = item
            .data
            .as_ref()
            .and_then(|data| data.get("key"))
            .and_then(Value::as_str)
            .and_then(documentation)
    {
        item.documentation = Some(markdown(text));
    }
    item
}

/// Code actions at a range: "Copy absolute name" of the object declared or referenced at its
/// start, which runs `anyscript.objectName` (the client puts the answer on the clipboard).
pub fn code_actions(state: &State, params: &CodeActionParams) -> Option<CodeActionResponse> {
    // The action has no kind: a request for some kinds only (quick fixes, source actions on
    // save) does not get it.
    if params
        .context
        .only
        .as_ref()
        .is_some_and(|only| !only.is_empty())
    {
        return None;
    }
    let uri = &params.text_document.uri;
    let path = path_of_uri(uri)?;
    let position = params.range.start;
    let offset = match state.documents.get(&path) {
        Some(doc) => rope_offset(&doc.rope, position, state.encoding()),
        None => {
            let analysis = state.analysis_of(&path)?;
            let file = analysis.unit.file_by_path(&path)?;
            super::text::text_offset(&analysis.file(file).text, position, state.encoding())
        }
    };
    let analysis = state.analysis_of(&path)?;
    let file = analysis.unit.file_by_path(&path)?;
    let name = engine::ide::absolute_name_at(&analysis, file, offset)?;
    let command = Command {
        title: "Copy absolute name".to_owned(),
        command: "anyscript.objectName".to_owned(),
        arguments: Some(vec![json!({ "uri": uri, "position": position })]),
    };
    Some(vec![CodeActionOrCommand::CodeAction(CodeAction {
        title: format!("Copy absolute name ({name})"),
        command: Some(command),
        ..Default::default()
    })])
}
