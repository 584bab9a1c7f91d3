//! What the developer examples share: the disk as the engine's file provider.

use std::sync::Arc;

use engine::source::FileProvider;

/// The files on disk, decoded as the editor decodes them.
pub struct Disk;

impl FileProvider for Disk {
    fn read(&self, path: &str) -> Option<Arc<str>> {
        let bytes = std::fs::read(path).ok()?;
        Some(Arc::from(engine::text::decode(&bytes)))
    }
    fn read_bytes(&self, path: &str) -> Option<Arc<[u8]>> {
        std::fs::read(path).ok().map(Arc::from)
    }
    fn list_dir(&self, path: &str) -> Option<Vec<String>> {
        let entries = std::fs::read_dir(if path.is_empty() { "." } else { path }).ok()?;
        Some(
            entries
                .filter_map(|e| e.ok()?.file_name().into_string().ok())
                .collect(),
        )
    }
    fn exists(&self, path: &str) -> bool {
        std::path::Path::new(path).exists()
    }
}
