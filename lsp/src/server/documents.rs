//! Open documents (ropey ropes with their versions), the buffers that stand over the disk for
//! the engine ([`crate::disk::DiskFiles`]), and path <-> URI conversion: a file the client
//! opened is always sent back with the client's own URI string, byte for byte; any other file
//! with the canonical spelling of [`crate::uri::file_uri_of_path`].

use std::collections::HashMap;
use std::sync::Arc;

use engine::source::PathStyle;
use ropey::Rope;
use serde_json::Value;
use tower_lsp_server::ls_types::{TextDocumentContentChangeEvent, Uri};

use crate::disk::Buffers;

use super::text::{Encoding, rope_offset};

/// One open document.
#[derive(Debug, Clone)]
pub struct Document {
    /// The URI the client uses for it.
    pub uri: Uri,
    /// The text.
    pub rope: Rope,
    /// The client's version of it.
    pub version: i32,
    /// The text as one string, made once per change: the analyses, the completion's listings
    /// and the lookups share it.
    shared: Arc<str>,
}

impl Document {
    /// A document opened with `text`.
    pub fn new(uri: Uri, text: &str, version: i32) -> Self {
        Document {
            uri,
            rope: Rope::from_str(text),
            version,
            shared: Arc::from(text),
        }
    }

    /// The text as one string.
    pub fn text(&self) -> String {
        self.shared.to_string()
    }

    /// The text, shared.
    pub fn shared_text(&self) -> Arc<str> {
        Arc::clone(&self.shared)
    }

    /// Applies the changes of one `didChange`, in order. A range past the end of the document
    /// clamps to the end rather than failing.
    pub fn apply(
        &mut self,
        changes: &[TextDocumentContentChangeEvent],
        version: i32,
        encoding: Encoding,
    ) {
        for change in changes {
            match change.range {
                Some(range) => {
                    let start = rope_offset(&self.rope, range.start, encoding);
                    let end = rope_offset(&self.rope, range.end, encoding).max(start);
                    let start_char = self.rope.byte_to_char(start);
                    let end_char = self.rope.byte_to_char(end);
                    self.rope.remove(start_char..end_char);
                    self.rope.insert(start_char, &change.text);
                }
                None => self.rope = Rope::from_str(&change.text),
            }
        }
        self.version = version;
        self.shared = Arc::from(self.rope.to_string());
    }
}

/// The normalised path of a `file:` URI, by the host's rules.
pub fn path_of_uri(uri: &Uri) -> Option<String> {
    crate::uri::path_of_file_uri(uri.as_str(), PathStyle::HOST)
}

/// The `uri` of a command's JSON argument (`{"uri": ..., ...}`).
pub fn argument_uri(argument: &Value) -> Option<Uri> {
    serde_json::from_value(argument.get("uri")?.clone()).ok()
}

/// The normalised path of the `uri` of a command's JSON argument.
pub fn argument_path(argument: &Value) -> Option<String> {
    path_of_uri(&argument_uri(argument)?)
}

/// The `file:` URI of a normalised path in the canonical spelling, for a file the client never
/// named; [`client_uri`] is what the server sends.
pub fn uri_of_path(path: &str) -> Option<Uri> {
    crate::uri::file_uri_of_path(path, PathStyle::HOST)?
        .parse()
        .ok()
}

/// The URI to send the client for the file at `path`: the one the client itself used for that
/// file (`client_uris`, every URI it opened a document with, kept after the document closes), else
/// the canonical spelling. A client that compares URIs as strings finds its own.
pub fn client_uri(client_uris: &HashMap<String, Uri>, path: &str) -> Option<Uri> {
    match client_uris.get(path) {
        Some(uri) => Some(uri.clone()),
        None => uri_of_path(path),
    }
}

/// The open documents as buffers over the disk: what the engine reads in the server.
pub fn buffers(documents: &HashMap<String, Document>) -> Buffers {
    Arc::new(
        documents
            .iter()
            .map(|(path, doc)| (path.clone(), doc.shared_text()))
            .collect(),
    )
}
