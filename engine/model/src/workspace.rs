//! Which files of a folder are models: what a main file is called and looks like, what an
//! AnyPyTools test file is called, and the walk that finds them under a folder.
//!
//! The engine does no IO: [`discover`] asks its caller for each folder's entries, so the CLI
//! (which reports an unreadable folder) and the server (which skips it) share the naming rules,
//! the folders left out and the order, and differ only in how they read the disk.

use anyscript_syntax::source::join_path;

/// Whether `name` (a file name, no folder) is a main file's: `*.main.any`, any case.
pub fn is_main_file_name(name: &str) -> bool {
    name.to_ascii_lowercase().ends_with(".main.any")
}

/// Whether `name` (a file name, no folder) is an AnyPyTools test file's: `test_*.any`, any case.
pub fn is_test_file_name(name: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    lower.starts_with("test_") && lower.ends_with(".any")
}

/// Whether the file at `path` with `text` looks like a main file: it is called `*.main.any`, or
/// a line of it starts the model's root, `Main = {` (or `Main =` with the brace on the next
/// line), as opposed to an include that adds to it (`Main.X = ...`).
pub fn looks_like_main(path: &str, text: &str) -> bool {
    // The whole path ends as its name does.
    if is_main_file_name(path) {
        return true;
    }
    text.lines().any(|line| {
        let line = line.trim_start();
        line.strip_prefix("Main")
            .map(str::trim_start)
            .and_then(|rest| rest.strip_prefix('='))
            .is_some_and(|rest| rest.trim_start().starts_with('{') || rest.trim().is_empty())
            && !line.starts_with("Main.")
    })
}

/// What one entry of a folder is, as the caller's file system tells it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntryKind {
    /// A folder to walk into.
    Folder,
    /// A file (or a link to one).
    File,
    /// Anything else (a link the caller does not follow, a socket): left out.
    Other,
}

/// One entry of a folder: its name and kind.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Entry {
    /// The name, no folder.
    pub name: String,
    /// What it is.
    pub kind: EntryKind,
}

/// What [`discover`] looks for, and where it stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Discovery {
    /// Also AnyPyTools test files (`test_*.any`), besides main files.
    pub tests: bool,
    /// Leave out the folders tools make and no model lives in: hidden ones (`.git`), `target`
    /// and `node_modules` (for an editor's workspace, which may hold anything).
    pub skip_tool_folders: bool,
    /// Stop after this many files found.
    pub max_files: usize,
    /// Stop after this many folder entries looked at.
    pub max_entries: usize,
}

impl Discovery {
    /// Every main file (and with `tests` every test file) under a folder, no folder left out:
    /// what `lsp-check` checks when given a folder.
    pub fn everything(tests: bool) -> Self {
        Discovery {
            tests,
            skip_tool_folders: false,
            max_files: usize::MAX,
            max_entries: usize::MAX,
        }
    }

    /// The main files of an editor's workspace folder, within bounds that keep the walk short
    /// in a folder that holds far more than models.
    pub fn workspace() -> Self {
        Discovery {
            tests: false,
            skip_tool_folders: true,
            max_files: 5000,
            max_entries: 200_000,
        }
    }

    /// Whether a file called `name` is one this discovery finds.
    pub fn finds(&self, name: &str) -> bool {
        is_main_file_name(name) || (self.tests && is_test_file_name(name))
    }

    fn walks_into(&self, name: &str) -> bool {
        if !self.skip_tool_folders {
            return true;
        }
        let lower = name.to_ascii_lowercase();
        !lower.starts_with('.') && lower != "target" && lower != "node_modules"
    }
}

/// The model files under the folder `root` (engine paths joined from it), in the order of a
/// walk that takes each folder's entries sorted by name, recursively: main files, and test
/// files when asked. `entries` lists a folder; its error ends the walk and is returned.
pub fn discover<E>(
    root: &str,
    discovery: &Discovery,
    entries: &mut dyn FnMut(&str) -> Result<Vec<Entry>, E>,
) -> Result<Vec<String>, E> {
    let mut walk = Walk {
        discovery,
        entries,
        found: Vec::new(),
        seen: 0,
    };
    walk.folder(root)?;
    Ok(walk.found)
}

/// The state of one [`discover`].
struct Walk<'a, E> {
    discovery: &'a Discovery,
    entries: &'a mut dyn FnMut(&str) -> Result<Vec<Entry>, E>,
    found: Vec<String>,
    seen: usize,
}

impl<E> Walk<'_, E> {
    /// Whether a limit of the discovery is reached.
    fn done(&self) -> bool {
        self.found.len() >= self.discovery.max_files || self.seen >= self.discovery.max_entries
    }

    fn folder(&mut self, dir: &str) -> Result<(), E> {
        let mut listed = (self.entries)(dir)?;
        listed.sort_by(|a, b| a.name.cmp(&b.name));
        for entry in listed {
            if self.done() {
                return Ok(());
            }
            self.seen += 1;
            match entry.kind {
                EntryKind::Folder if self.discovery.walks_into(&entry.name) => {
                    self.folder(&join_path(dir, &entry.name))?;
                }
                EntryKind::File if self.discovery.finds(&entry.name) => {
                    self.found.push(join_path(dir, &entry.name));
                }
                _ => {}
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::*;

    #[test]
    fn main_and_test_file_names_any_case() {
        assert!(is_main_file_name("Arm.Main.ANY"));
        assert!(!is_main_file_name("main.any"));
        assert!(is_test_file_name("test_a.any"));
        assert!(is_test_file_name("Test_ADL_Gait.any"));
        assert!(is_test_file_name("test_S.Main.any"));
        assert!(!is_test_file_name("mytest_a.any"));
        assert!(!is_test_file_name("test_a.txt"));
    }

    #[test]
    fn a_main_file_starts_the_root_folder() {
        assert!(looks_like_main("/m/x.main.any", ""));
        assert!(looks_like_main("/m/x.any", "// model\nMain = {\n};\n"));
        assert!(looks_like_main("/m/x.any", "  Main =\n{ };\n"));
        assert!(!looks_like_main("/m/x.any", "Main.Extra = {};\n"));
        assert!(!looks_like_main("/m/x.any", "AnyFolder Main2 = {};\n"));
    }

    /// A folder tree as listings: every path ending with `/` is a folder.
    fn tree(paths: &[&str]) -> HashMap<String, Vec<Entry>> {
        let mut folders: HashMap<String, Vec<Entry>> = HashMap::new();
        for path in paths {
            let is_folder = path.ends_with('/');
            let path = path.trim_end_matches('/');
            let (dir, name) = path.rsplit_once('/').unwrap_or(("", path));
            let dir = format!("/r{}{dir}", if dir.is_empty() { "" } else { "/" });
            let kind = if is_folder {
                EntryKind::Folder
            } else {
                EntryKind::File
            };
            folders.entry(dir).or_default().push(Entry {
                name: name.to_owned(),
                kind,
            });
        }
        folders
    }

    fn found(paths: &[&str], discovery: &Discovery) -> Vec<String> {
        let folders = tree(paths);
        let result: Result<_, ()> = discover("/r", discovery, &mut |dir: &str| {
            Ok(folders.get(dir).cloned().unwrap_or_default())
        });
        result
            .unwrap_or_default()
            .into_iter()
            .map(|path| path.trim_start_matches("/r/").to_owned())
            .collect()
    }

    #[test]
    fn discovery_walks_sorted_and_leaves_out_tool_folders_when_asked() {
        let paths = [
            "b.main.any",
            "A.Main.any",
            "lib.any",
            "test_x.any",
            "sub/",
            "sub/c.MAIN.ANY",
            "sub/Test_y.any",
            ".git/",
            ".git/d.main.any",
        ];
        assert_eq!(
            found(&paths, &Discovery::everything(false)),
            [
                ".git/d.main.any",
                "A.Main.any",
                "b.main.any",
                "sub/c.MAIN.ANY"
            ]
        );
        assert_eq!(
            found(&paths, &Discovery::everything(true)),
            [
                ".git/d.main.any",
                "A.Main.any",
                "b.main.any",
                "sub/Test_y.any",
                "sub/c.MAIN.ANY",
                "test_x.any"
            ]
        );
        assert_eq!(
            found(&paths, &Discovery::workspace()),
            ["A.Main.any", "b.main.any", "sub/c.MAIN.ANY"]
        );
        let one = Discovery {
            max_files: 1,
            ..Discovery::workspace()
        };
        assert_eq!(found(&paths, &one), ["A.Main.any"]);
    }

    #[test]
    fn a_listing_error_ends_the_walk() {
        let result = discover("/r", &Discovery::everything(false), &mut |_| Err("denied"));
        assert_eq!(result, Err("denied"));
    }
}
