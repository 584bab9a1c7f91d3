//! Where the engine gets file text from: the [`FileProvider`] trait, which the language server
//! backs with open buffers over disk, the CLI with disk, and tests with [`MemoryFiles`]; and the
//! [`SourceDb`], which holds every file of one analysis with an id.
//!
//! The engine never touches the file system itself. Paths are plain strings with `/` separators,
//! as AnyScript writes them on Windows with `\` or `/`; [`normalize_path`] turns either into one
//! form. Because AnyScript was written on Windows, [`SourceDb::resolve`] matches a path
//! case-insensitively, component by component, when the exact spelling does not exist.
//!
//! The rules that differ between file systems are a [`PathStyle`], which each provider states
//! ([`FileProvider::path_style`], the host's by default), so that the Windows rules are pure
//! functions that tests on Linux run with Windows inputs:
//!
//! - **Posix**: one root `/`; names are compared exactly, and case-insensitively only when the
//!   exact spelling does not exist.
//! - **Windows**: roots are drives, written with an upper-case letter (`C:/`), and UNC shares
//!   (`//server/share/`, from `\\server\share\`); a `..` never climbs above a root; names are
//!   case-insensitive, so every component is looked up in its directory's listing and the path
//!   takes the spelling that is on disk. Two spellings of one file resolve to one path, hence
//!   to one file of the analysis.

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

    /// Why the file at `path` was not read although it may be there (`not a regular file`,
    /// `larger than 256 MiB`, `permission denied`), for the message of an include or data file
    /// that cannot be opened; `None` when it is simply absent or was read.
    fn unreadable(&self, path: &str) -> Option<String> {
        let _ = path;
        None
    }

    /// Whether a file or directory exists at `path` (for `#ifpathexists`).
    fn exists(&self, path: &str) -> bool {
        self.read(path).is_some() || self.list_dir(path).is_some()
    }

    /// How the files behind this provider spell and compare paths: the host's unless the
    /// provider says otherwise (a test standing in for a Windows disk).
    fn path_style(&self) -> PathStyle {
        PathStyle::HOST
    }
}

/// The path rules of a file system (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum PathStyle {
    /// Linux and macOS: one root `/`, case-sensitive names.
    #[default]
    Posix,
    /// Windows: drive and UNC roots, case-insensitive names.
    Windows,
}

impl PathStyle {
    /// The style of the platform the engine was built for.
    pub const HOST: PathStyle = if cfg!(windows) {
        PathStyle::Windows
    } else {
        PathStyle::Posix
    };

    /// Whether two names of directory entries name the same entry in this style.
    pub fn same_name(self, a: &str, b: &str) -> bool {
        match self {
            PathStyle::Posix => a == b,
            // Windows folds case over all of Unicode, not only ASCII (`É` is `é`).
            PathStyle::Windows => {
                a == b
                    || a.chars()
                        .flat_map(char::to_uppercase)
                        .eq(b.chars().flat_map(char::to_uppercase))
            }
        }
    }
}

/// An in-memory file tree, for tests, fuzzing and benchmarks. Directories are implied by the
/// paths of the files.
#[derive(Debug, Default, Clone)]
pub struct MemoryFiles {
    files: HashMap<String, Arc<str>>,
    binaries: HashMap<String, Arc<[u8]>>,
    style: PathStyle,
}

impl MemoryFiles {
    /// An empty tree.
    pub fn new() -> Self {
        Self::default()
    }

    /// The same tree, stating `style` as its path rules ([`FileProvider::path_style`]): a tree
    /// with `C:/...` paths and [`PathStyle::Windows`] stands in for a Windows disk in tests.
    /// Names are still stored with the spelling they were inserted with, as a disk lists them.
    pub fn with_style(mut self, style: PathStyle) -> Self {
        self.style = style;
        self
    }

    /// Adds (or replaces) the file at `path`, which is normalised first.
    pub fn insert(&mut self, path: &str, text: &str) {
        self.files
            .insert(normalize_path_in(path, self.style), Arc::from(text));
    }

    /// Adds (or replaces) a binary file at `path` (a C3D file), read by
    /// [`FileProvider::read_bytes`] only.
    pub fn insert_bytes(&mut self, path: &str, bytes: &[u8]) {
        self.binaries
            .insert(normalize_path_in(path, self.style), Arc::from(bytes));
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

    fn path_style(&self) -> PathStyle {
        self.style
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

/// Turns an AnyScript path into the engine's form by the host's rules ([`normalize_path_in`]).
pub fn normalize_path(path: &str) -> String {
    normalize_path_in(path, PathStyle::HOST)
}

/// Turns an AnyScript path into the engine's form: `/` separators, no `.` components, `..`
/// applied where it can be (never above a root), no trailing separator, surrounding blanks
/// trimmed. A drive prefix (`C:`) is kept in either style; in the Windows style its letter is
/// upper-cased, a leading `/` before it (`/c:/x`, as a URI's path spells it) is dropped, and a
/// UNC root (`\\server\share`) is kept as `//server/share`.
pub fn normalize_path_in(path: &str, style: PathStyle) -> String {
    let path = path.trim().replace('\\', "/");
    let (root, rest) = path_root(&path, style);
    let absolute = !root.is_empty();
    let mut parts: Vec<&str> = Vec::new();
    for part in rest.split('/') {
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
    // A `..` after the root can leave a drive first (`/../c:/x`): that is the drive, as
    // normalising `/c:/x` again would make it.
    if style == PathStyle::Windows
        && root == Root::Slash
        && let Some(first) = parts.first()
        && let [letter, b':'] = first.as_bytes()
        && letter.is_ascii_alphabetic()
    {
        let letter = char::from(letter.to_ascii_uppercase());
        let rest = parts[1..].join("/");
        return if rest.is_empty() {
            format!("{letter}:")
        } else {
            format!("{letter}:/{rest}")
        };
    }
    let joined = parts.join("/");
    match root {
        Root::None => joined,
        Root::Slash => format!("/{joined}"),
        Root::Drive(letter) if joined.is_empty() => format!("{letter}:"),
        Root::Drive(letter) => format!("{letter}:/{joined}"),
        Root::Unc(share) if joined.is_empty() => format!("//{share}"),
        Root::Unc(share) => format!("//{share}/{joined}"),
    }
}

/// The root of a path with `/` separators.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Root {
    /// A relative path.
    None,
    /// `/`.
    Slash,
    /// A drive, with its letter as the style spells it.
    Drive(char),
    /// A UNC share, `server/share` (Windows style only).
    Unc(String),
}

impl Root {
    fn is_empty(&self) -> bool {
        *self == Root::None
    }
}

/// Splits a path with `/` separators into its root and the rest.
fn path_root(path: &str, style: PathStyle) -> (Root, &str) {
    let drive_at = |text: &str| {
        let bytes = text.as_bytes();
        (bytes.len() >= 2
            && bytes[0].is_ascii_alphabetic()
            && bytes[1] == b':'
            && (bytes.len() == 2 || bytes[2] == b'/'))
            .then(|| char::from(bytes[0]))
    };
    if let Some(letter) = drive_at(path) {
        let letter = match style {
            PathStyle::Posix => letter,
            PathStyle::Windows => letter.to_ascii_uppercase(),
        };
        return (Root::Drive(letter), &path[2..]);
    }
    if style == PathStyle::Windows {
        if let Some(after) = path.strip_prefix('/')
            && let Some(letter) = drive_at(after)
        {
            return (Root::Drive(letter.to_ascii_uppercase()), &after[2..]);
        }
        if let Some(unc) = path.strip_prefix("//")
            && !unc.starts_with('/')
        {
            let mut parts = unc.splitn(3, '/');
            let server = parts.next().unwrap_or_default();
            let share = parts.next().unwrap_or_default();
            let rest = parts.next().unwrap_or_default();
            if !server.is_empty() && !share.is_empty() {
                return (Root::Unc(format!("{server}/{share}")), rest);
            }
        }
        // More slashes before a drive than a URI's one (`//C:`, no UNC share): still the
        // drive, or the result (`/C:`) would normalise again to another path.
        let after = path.trim_start_matches('/');
        if let Some(letter) = drive_at(after) {
            return (Root::Drive(letter.to_ascii_uppercase()), &after[2..]);
        }
    }
    match path.strip_prefix('/') {
        Some(rest) => (Root::Slash, rest),
        None => (Root::None, path),
    }
}

/// Whether a normalised path is absolute (`/x`, a drive `C:/x`, a UNC path `//server/share/x`).
pub fn is_absolute(path: &str) -> bool {
    path.starts_with('/') || path.as_bytes().get(1) == Some(&b':')
}

/// Joins `relative` to the directory `dir` and normalises the result by the host's rules; an
/// absolute `relative` is returned as it is.
pub fn join_path(dir: &str, relative: &str) -> String {
    join_path_in(dir, relative, PathStyle::HOST)
}

/// [`join_path`] by the rules of `style`.
pub fn join_path_in(dir: &str, relative: &str, style: PathStyle) -> String {
    let relative = relative.trim().replace('\\', "/");
    if is_absolute(&relative) {
        return normalize_path_in(&relative, style);
    }
    normalize_path_in(&format!("{dir}/{relative}"), style)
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
    /// Whether the engine made the text itself (a `-D` definition's value, named
    /// `<define NAME>`) rather than a provider read it: no file to watch, count or show as a
    /// file of the model. A flag, not the path's spelling: a main file may be named anything,
    /// `<a.any` too.
    pub made: bool,
}

impl SourceFile {
    /// Whether the file is virtual ([`SourceFile::made`]), not read from a provider.
    pub fn is_virtual(&self) -> bool {
        self.made
    }
}

/// The files of one analysis, each with a [`FileId`], read through a [`FileProvider`].
pub struct SourceDb<'a> {
    provider: &'a dyn FileProvider,
    style: PathStyle,
    files: Vec<SourceFile>,
    by_path: HashMap<String, FileId>,
    dir_cache: HashMap<String, Option<Vec<String>>>,
}

impl<'a> SourceDb<'a> {
    /// An empty database over `provider`.
    pub fn new(provider: &'a dyn FileProvider) -> Self {
        SourceDb {
            provider,
            style: provider.path_style(),
            files: Vec::new(),
            by_path: HashMap::new(),
            dir_cache: HashMap::new(),
        }
    }

    /// The provider the files are read from.
    pub fn provider(&self) -> &'a dyn FileProvider {
        self.provider
    }

    /// The path rules of the provider.
    pub fn style(&self) -> PathStyle {
        self.style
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

    /// Finds the spelling of `path` that exists. In the Posix style that is the exact one, or
    /// else the first entry of each directory that matches the component case-insensitively
    /// (as Windows would). In the Windows style the file system itself ignores case, so every
    /// component takes the spelling its directory lists: an exact match first, else a
    /// case-insensitive one. `None` if no file or directory matches.
    pub fn resolve(&mut self, path: &str) -> Option<String> {
        let path = normalize_path_in(path, self.style);
        if self.style == PathStyle::Posix && self.provider.exists(&path) {
            return Some(path);
        }
        let style = self.style;
        let (root, rest) = split_root(&path, style);
        let mut current = root.to_owned();
        for component in rest.split('/').filter(|part| !part.is_empty()) {
            let candidate = join_component(&current, component);
            if self.exists_cached(&current, component) {
                current = candidate;
                continue;
            }
            let Some(entries) = self.list_dir_cached(&current) else {
                // A folder that cannot be listed (a UNC server, a folder without the right
                // to list it) may still hold the file: take the path as written.
                if style == PathStyle::Windows && self.provider.exists(&candidate) {
                    current = candidate;
                    continue;
                }
                return None;
            };
            let found = entries
                .iter()
                .find(|entry| match style {
                    PathStyle::Posix => entry.eq_ignore_ascii_case(component),
                    PathStyle::Windows => style.same_name(entry, component),
                })?
                .clone();
            current = join_component(&current, &found);
        }
        if current.is_empty() {
            return None;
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

    /// Why the file at `path` could not be loaded although it exists (the provider's
    /// [`FileProvider::unreadable`] of the resolved path), for the message that says so.
    pub fn unreadable(&mut self, path: &str) -> Option<String> {
        let resolved = self.resolve(path)?;
        self.provider.unreadable(&resolved)
    }

    /// Adds a file whose text the caller already has.
    pub fn add(&mut self, path: String, text: Arc<str>) -> FileId {
        self.push(path, text, false)
    }

    /// Adds a virtual file: text the engine made itself, under a name no provider reads
    /// (`<define NAME>`).
    pub fn add_virtual(&mut self, path: String, text: Arc<str>) -> FileId {
        self.push(path, text, true)
    }

    fn push(&mut self, path: String, text: Arc<str>, made: bool) -> FileId {
        let id = FileId(self.files.len() as u32);
        let lines = LineIndex::new(&text);
        self.by_path.insert(path.clone(), id);
        self.files.push(SourceFile {
            path,
            text,
            lines,
            made,
        });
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

/// The root of a normalised path as a directory to list (`/`, `C:/`, `//server/share/`, or
/// `""` for a relative path), and the rest.
fn split_root(path: &str, style: PathStyle) -> (String, &str) {
    match path_root(path, style) {
        (Root::None, rest) => (String::new(), rest),
        (Root::Slash, rest) => ("/".to_owned(), rest),
        (Root::Drive(letter), rest) => (format!("{letter}:/"), rest),
        (Root::Unc(share), rest) => (format!("//{share}/"), rest),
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
    fn normalizing_a_normalized_path_changes_nothing() {
        let found = include_str!("../tests/fuzz_found/paths.txt");
        let paths = found.lines().filter(|line| !line.starts_with('#'));
        for path in paths.chain(["C:/x", "//server/share/x", "/m/../x", "/c:/x"]) {
            for style in [PathStyle::Posix, PathStyle::Windows] {
                let once = normalize_path_in(path, style);
                assert_eq!(
                    normalize_path_in(&once, style),
                    once,
                    "{path:?} in {style:?}"
                );
            }
        }
    }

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
    fn windows_roots_are_drives_and_unc_shares() {
        let win = |path: &str| normalize_path_in(path, PathStyle::Windows);
        assert_eq!(
            win(r"c:\Users\Me\Model\..\Main.any"),
            "C:/Users/Me/Main.any"
        );
        assert_eq!(win("/c:/Users/Me"), "C:/Users/Me");
        assert_eq!(win(r"C:\..\..\x.any"), "C:/x.any");
        assert_eq!(win("c:/"), "C:");
        assert_eq!(win(r"\\server\share\m\x.any"), "//server/share/m/x.any");
        assert_eq!(win(r"\\server\share\..\..\x.any"), "//server/share/x.any");
        assert_eq!(win("//server/share"), "//server/share");
        assert_eq!(win(r"Model\Segs.any"), "Model/Segs.any");
        assert!(is_absolute(&win(r"\\server\share\x.any")));
        assert_eq!(
            join_path_in("//server/share/m", r"..\Body\x.any", PathStyle::Windows),
            "//server/share/Body/x.any"
        );
        assert_eq!(
            join_path_in("C:/m", r"\\nas\lib\x.any", PathStyle::Windows),
            "//nas/lib/x.any"
        );
        // The Posix style keeps what it always did: a drive is only protected from `..`.
        assert_eq!(normalize_path_in("c:/a/../../b", PathStyle::Posix), "c:/b");
        assert_eq!(normalize_path_in(r"\\s\x", PathStyle::Posix), "/s/x");
    }

    #[test]
    fn windows_names_are_case_insensitive_and_take_the_disk_spelling() {
        let files = MemoryFiles::new().with_style(PathStyle::Windows);
        let mut files = files;
        files.insert(r"C:\m\Model\Segs.any", "A");
        files.insert("C:/m/Über/Ä.any", "B");
        files.insert("//nas/lib/Body/Arm.any", "C");
        let mut db = SourceDb::new(&files);
        assert_eq!(db.style(), PathStyle::Windows);
        assert_eq!(
            db.resolve(r"c:\M\model\segs.ANY").as_deref(),
            Some("C:/m/Model/Segs.any")
        );
        assert_eq!(
            db.resolve("C:/m/über/ä.any").as_deref(),
            Some("C:/m/Über/Ä.any")
        );
        assert_eq!(
            db.resolve(r"\\nas\lib\body\ARM.any").as_deref(),
            Some("//nas/lib/Body/Arm.any")
        );
        assert_eq!(db.resolve("D:/m/Model/Segs.any"), None);
        let first = db.load("C:/m/Model/Segs.any");
        let second = db.load(r"c:\m\MODEL\segs.any");
        assert!(first.is_some());
        assert_eq!(first, second);
        assert_eq!(db.files().count(), 1);
    }

    #[test]
    fn only_engine_made_paths_are_virtual() {
        let files = MemoryFiles::from_fixture("//- <odd.any\nMain = {};\n");
        let mut db = SourceDb::new(&files);
        let made = db.add_virtual("<define X>".to_owned(), Arc::from("1"));
        assert!(db.file(made).is_virtual());
        // A file read from the provider is real whatever its name.
        let odd = db.load("<odd.any").expect("the fixture's file loads");
        assert!(!db.file(odd).is_virtual());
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
