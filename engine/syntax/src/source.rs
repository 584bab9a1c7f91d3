//! Where the engine gets file text from: the [`FileProvider`] trait, which the language server
//! backs with open buffers over disk, the CLI with disk, and tests with [`MemoryFiles`]; and the
//! [`SourceDb`], which holds every file of one analysis with an id.
//!
//! The engine never touches the file system itself. Paths are plain strings with `/` separators,
//! as AnyScript writes them on Windows with `\` or `/`; [`normalize_path`] turns either into one
//! form. Because AnyScript was written on Windows, [`SourceDb::resolve`] matches a path
//! case-insensitively, component by component, when the exact spelling does not exist.

use std::collections::HashMap;
use std::sync::Arc;

use crate::text::LineIndex;

/// Reads files for the engine. Implementations decide what "a file" is: an open editor buffer, a
/// file on disk, an entry of an in-memory map.
pub trait FileProvider: Send + Sync {
    /// The decoded text of the file at `path` (normalised, absolute), or `None` if there is none.
    fn read(&self, path: &str) -> Option<Arc<str>>;

    /// The names of the entries of the directory at `path` (normalised, absolute), or `None` if
    /// it is not a directory. Used to match names case-insensitively.
    fn list_dir(&self, path: &str) -> Option<Vec<String>>;

    /// The bytes of the file at `path` as stored, for binary data files (C3D); `None` if there
    /// is none. Open editor buffers are text, so a provider may read these from disk alone.
    fn read_bytes(&self, path: &str) -> Option<Arc<[u8]>>;

    /// Whether a file or directory exists at `path` (for `#ifpathexists`).
    fn exists(&self, path: &str) -> bool {
        self.read(path).is_some() || self.list_dir(path).is_some()
    }
}

/// An in-memory file tree, for tests, fuzzing and benchmarks. Directories are implied by the
/// paths of the files.
#[derive(Debug, Default, Clone)]
pub struct MemoryFiles {
    files: HashMap<String, Arc<str>>,
    binaries: HashMap<String, Arc<[u8]>>,
}

impl MemoryFiles {
    /// An empty tree.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds (or replaces) the file at `path`, which is normalised first.
    pub fn insert(&mut self, path: &str, text: &str) {
        self.files.insert(normalize_path(path), Arc::from(text));
    }

    /// Adds (or replaces) a binary file at `path` (a C3D file), read by
    /// [`FileProvider::read_bytes`] only.
    pub fn insert_bytes(&mut self, path: &str, bytes: &[u8]) {
        self.binaries.insert(normalize_path(path), Arc::from(bytes));
    }

    /// Builds a tree from one fixture string in rust-analyzer's multi-file convention: each file
    /// starts with a line `//- /path/to/file.any`, and its text runs to the next such line.
    pub fn from_fixture(fixture: &str) -> Self {
        let mut files = Self::new();
        let mut current: Option<(String, String)> = None;
        for line in fixture.split_inclusive('\n') {
            if let Some(path) = line.trim_start().strip_prefix("//- ") {
                if let Some((path, text)) = current.take() {
                    files.insert(&path, &text);
                }
                current = Some((path.trim().to_owned(), String::new()));
            } else if let Some((_, text)) = current.as_mut() {
                text.push_str(line);
            }
        }
        if let Some((path, text)) = current {
            files.insert(&path, &text);
        }
        files
    }
}

impl FileProvider for MemoryFiles {
    fn read(&self, path: &str) -> Option<Arc<str>> {
        self.files.get(path).cloned()
    }

    fn exists(&self, path: &str) -> bool {
        self.files.contains_key(path)
            || self.binaries.contains_key(path)
            || self.list_dir(path).is_some()
    }

    fn read_bytes(&self, path: &str) -> Option<Arc<[u8]>> {
        self.binaries
            .get(path)
            .cloned()
            .or_else(|| self.files.get(path).map(|text| Arc::from(text.as_bytes())))
    }

    fn list_dir(&self, path: &str) -> Option<Vec<String>> {
        let prefix = if path.ends_with('/') {
            path.to_owned()
        } else {
            format!("{path}/")
        };
        let mut names: Vec<String> = self
            .files
            .keys()
            .chain(self.binaries.keys())
            .filter_map(|file| file.strip_prefix(&prefix))
            .map(|rest| rest.split('/').next().unwrap_or(rest).to_owned())
            .collect();
        if names.is_empty() {
            return None;
        }
        names.sort();
        names.dedup();
        Some(names)
    }
}

/// Turns an AnyScript path into the engine's form: `/` separators, no `.` components, `..`
/// applied where it can be, no trailing separator, surrounding blanks trimmed. A Windows drive
/// prefix (`C:`) is kept.
pub fn normalize_path(path: &str) -> String {
    let path = path.trim().replace('\\', "/");
    let absolute = path.starts_with('/');
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                if parts.last().is_some_and(|last| *last != "..") {
                    parts.pop();
                } else if !absolute {
                    parts.push("..");
                }
            }
            _ => parts.push(part),
        }
    }
    let joined = parts.join("/");
    if absolute {
        format!("/{joined}")
    } else {
        joined
    }
}

/// Whether a normalised path is absolute (`/x`, or a drive `C:/x`).
pub fn is_absolute(path: &str) -> bool {
    path.starts_with('/') || path.as_bytes().get(1) == Some(&b':')
}

/// Joins `relative` to the directory `dir` and normalises the result; an absolute `relative` is
/// returned as it is.
pub fn join_path(dir: &str, relative: &str) -> String {
    let relative = relative.trim().replace('\\', "/");
    if is_absolute(&relative) {
        return normalize_path(&relative);
    }
    normalize_path(&format!("{dir}/{relative}"))
}

/// The directory part of a normalised path (`/a/b.any` -> `/a`).
pub fn parent_dir(path: &str) -> &str {
    match path.rfind('/') {
        Some(0) => "/",
        Some(index) => &path[..index],
        None => "",
    }
}

/// The last component of a normalised path (`/a/b.any` -> `b.any`).
pub fn file_name(path: &str) -> &str {
    path.rsplit('/').next().unwrap_or(path)
}

/// Whether `path` names a virtual file: text the engine made itself (a `-D` definition's value,
/// `<define NAME>`) rather than one a provider read. Such paths start with `<`, which no
/// normalised file path does; they are no file to watch, count or show as a file of the model.
pub fn is_virtual_path(path: &str) -> bool {
    path.starts_with('<')
}

/// Identifies one file of a [`SourceDb`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct FileId(pub u32);

/// One file of an analysis: its path, text and line index.
#[derive(Debug, Clone)]
pub struct SourceFile {
    /// The normalised path the file was found at (with the spelling that exists).
    pub path: String,
    /// The decoded text.
    pub text: Arc<str>,
    /// Lines of `text`, for converting offsets at the edges.
    pub lines: LineIndex,
}

impl SourceFile {
    /// Whether the file is virtual (see [`is_virtual_path`]), not read from a provider.
    pub fn is_virtual(&self) -> bool {
        is_virtual_path(&self.path)
    }
}

/// The files of one analysis, each with a [`FileId`], read through a [`FileProvider`].
pub struct SourceDb<'a> {
    provider: &'a dyn FileProvider,
    files: Vec<SourceFile>,
    by_path: HashMap<String, FileId>,
    dir_cache: HashMap<String, Option<Vec<String>>>,
}

impl<'a> SourceDb<'a> {
    /// An empty database over `provider`.
    pub fn new(provider: &'a dyn FileProvider) -> Self {
        SourceDb {
            provider,
            files: Vec::new(),
            by_path: HashMap::new(),
            dir_cache: HashMap::new(),
        }
    }

    /// The provider the files are read from.
    pub fn provider(&self) -> &'a dyn FileProvider {
        self.provider
    }

    /// The file with id `id`.
    pub fn file(&self, id: FileId) -> &SourceFile {
        &self.files[id.0 as usize]
    }

    /// Every file loaded so far, in the order they were loaded.
    pub fn files(&self) -> impl Iterator<Item = (FileId, &SourceFile)> {
        self.files
            .iter()
            .enumerate()
            .map(|(index, file)| (FileId(index as u32), file))
    }

    /// Takes the loaded files out of the database.
    pub fn into_files(self) -> Vec<SourceFile> {
        self.files
    }

    /// Finds the spelling of `path` that exists: the exact one, or else the first entry of each
    /// directory that matches the component case-insensitively (as Windows does). `None` if no
    /// file or directory matches.
    pub fn resolve(&mut self, path: &str) -> Option<String> {
        let path = normalize_path(path);
        if self.provider.exists(&path) {
            return Some(path);
        }
        let (root, rest) = split_root(&path);
        let mut current = root.to_owned();
        for component in rest.split('/').filter(|part| !part.is_empty()) {
            let candidate = join_component(&current, component);
            if self.exists_cached(&current, component) {
                current = candidate;
                continue;
            }
            let entries = self.list_dir_cached(&current)?;
            let found = entries
                .iter()
                .find(|entry| entry.eq_ignore_ascii_case(component))?
                .clone();
            current = join_component(&current, &found);
        }
        self.provider.exists(&current).then_some(current)
    }

    /// Loads the file at `path` (resolved with [`SourceDb::resolve`]), once: a second call with
    /// any spelling of the same file returns the same id.
    pub fn load(&mut self, path: &str) -> Option<FileId> {
        let resolved = self.resolve(path)?;
        if let Some(&id) = self.by_path.get(&resolved) {
            return Some(id);
        }
        let text = self.provider.read(&resolved)?;
        Some(self.add(resolved, text))
    }

    /// Adds a file whose text the caller already has.
    pub fn add(&mut self, path: String, text: Arc<str>) -> FileId {
        let id = FileId(self.files.len() as u32);
        let lines = LineIndex::new(&text);
        self.by_path.insert(path.clone(), id);
        self.files.push(SourceFile { path, text, lines });
        id
    }

    fn exists_cached(&mut self, dir: &str, component: &str) -> bool {
        match self.list_dir_cached(dir) {
            Some(entries) => entries.iter().any(|entry| entry == component),
            None => false,
        }
    }

    fn list_dir_cached(&mut self, dir: &str) -> Option<&Vec<String>> {
        if !self.dir_cache.contains_key(dir) {
            let listing = self.provider.list_dir(dir);
            self.dir_cache.insert(dir.to_owned(), listing);
        }
        self.dir_cache.get(dir).and_then(Option::as_ref)
    }
}

fn split_root(path: &str) -> (&str, &str) {
    if let Some(rest) = path.strip_prefix('/') {
        ("/", rest)
    } else if path.as_bytes().get(1) == Some(&b':') {
        let end = path.find('/').unwrap_or(path.len());
        (&path[..end], &path[end..])
    } else {
        ("", path)
    }
}

fn join_component(dir: &str, component: &str) -> String {
    if dir.is_empty() {
        component.to_owned()
    } else if dir.ends_with('/') {
        format!("{dir}{component}")
    } else {
        format!("{dir}/{component}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalizes_windows_and_relative_paths() {
        assert_eq!(normalize_path("a\\b\\..\\c.any "), "a/c.any");
        assert_eq!(normalize_path("/x/./y/../z"), "/x/z");
        assert_eq!(normalize_path("../../a"), "../../a");
        assert_eq!(join_path("/m/Model", "..\\Body\\x.any"), "/m/Body/x.any");
        assert_eq!(join_path("/m", "/abs/x.any"), "/abs/x.any");
        assert_eq!(parent_dir("/m/a.any"), "/m");
        assert_eq!(file_name("/m/a.any"), "a.any");
    }

    #[test]
    fn only_engine_made_paths_are_virtual() {
        assert!(is_virtual_path("<define X>"));
        assert!(!is_virtual_path("/m/a.any"));
        assert!(!is_virtual_path("C:/m/<odd>.any"));
        let files = MemoryFiles::new();
        let mut db = SourceDb::new(&files);
        let made = db.add("<define X>".to_owned(), Arc::from("1"));
        assert!(db.file(made).is_virtual());
    }

    #[test]
    fn resolves_case_insensitively_only_when_exact_is_missing() {
        let files = MemoryFiles::from_fixture(
            "//- /m/DrawSettings/Mus.any\nA\n//- /m/Model/AnyInc.any\nB\n//- /m/model/anyinc.any\nC\n",
        );
        let mut db = SourceDb::new(&files);
        assert_eq!(
            db.resolve("/m/drawSettings/mus.any").as_deref(),
            Some("/m/DrawSettings/Mus.any")
        );
        assert_eq!(
            db.resolve("/m/model/anyinc.any").as_deref(),
            Some("/m/model/anyinc.any")
        );
        assert_eq!(db.resolve("/m/missing.any"), None);
        let first = db.load("/m/DrawSettings/Mus.any");
        let second = db.load("/M/drawsettings/MUS.ANY");
        assert!(first.is_some());
        assert_eq!(first, second);
    }
}
