//! Open documents (ropey ropes with their versions), the buffers that stand over the disk for
//! the engine ([`crate::disk::DiskFiles`]), and path <-> URI conversion.

use std::collections::HashMap;
use std::sync::Arc;

use engine::source::normalize_path;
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

/// The normalised path of a `file:` URI.
pub fn path_of_uri(uri: &Uri) -> Option<String> {
    let path = uri.to_file_path()?;
    Some(normalize_path(&path.to_string_lossy()))
}

/// The `uri` of a command's JSON argument (`{"uri": ..., ...}`).
pub fn argument_uri(argument: &Value) -> Option<Uri> {
    serde_json::from_value(argument.get("uri")?.clone()).ok()
}

/// The normalised path of the `uri` of a command's JSON argument.
pub fn argument_path(argument: &Value) -> Option<String> {
    path_of_uri(&argument_uri(argument)?)
}

/// The `file:` URI of a normalised path.
pub fn uri_of_path(path: &str) -> Option<Uri> {
    Uri::from_file_path(path)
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
