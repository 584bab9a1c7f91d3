//! Open documents (ropey ropes with their versions), the file provider that puts them over the
//! disk for the engine, and path <-> URI conversion.

use std::collections::HashMap;
use std::sync::Arc;

use engine::source::{FileProvider, normalize_path};
use ropey::Rope;
use serde_json::Value;
use tower_lsp_server::ls_types::{TextDocumentContentChangeEvent, Uri};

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
}

impl Document {
    /// A document opened with `text`.
    pub fn new(uri: Uri, text: &str, version: i32) -> Self {
        Document {
            uri,
            rope: Rope::from_str(text),
            version,
        }
    }

    /// The text as one string.
    pub fn text(&self) -> String {
        self.rope.to_string()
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

/// Open buffers over the disk: what the engine reads in the server.
#[derive(Clone)]
pub struct Overlay {
    buffers: Arc<HashMap<String, Arc<str>>>,
}

impl Overlay {
    /// A snapshot of the open documents.
    pub fn new(documents: &HashMap<String, Document>) -> Self {
        let buffers = documents
            .iter()
            .map(|(path, doc)| (path.clone(), Arc::from(doc.text())))
            .collect();
        Overlay {
            buffers: Arc::new(buffers),
        }
    }
}

impl FileProvider for Overlay {
    fn read(&self, path: &str) -> Option<Arc<str>> {
        if let Some(text) = self.buffers.get(path) {
            return Some(text.clone());
        }
        let bytes = std::fs::read(path).ok()?;
        Some(Arc::from(engine::text::decode(&bytes)))
    }

    fn list_dir(&self, path: &str) -> Option<Vec<String>> {
        let dir = if path.is_empty() { "." } else { path };
        let entries = std::fs::read_dir(dir).ok()?;
        let mut names: Vec<String> = entries
            .filter_map(|entry| entry.ok()?.file_name().into_string().ok())
            .collect();
        // Open buffers that are not on disk yet.
        let prefix = format!("{}/", path.trim_end_matches('/'));
        for buffer in self.buffers.keys() {
            if let Some(rest) = buffer.strip_prefix(&prefix)
                && !rest.contains('/')
                && !names.iter().any(|name| name == rest)
            {
                names.push(rest.to_owned());
            }
        }
        Some(names)
    }

    fn read_bytes(&self, path: &str) -> Option<Arc<[u8]>> {
        std::fs::read(path).ok().map(Arc::from)
    }

    fn exists(&self, path: &str) -> bool {
        self.buffers.contains_key(path) || std::path::Path::new(path).exists()
    }
}
