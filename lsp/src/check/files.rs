//! Which files `lsp-check` looks at: expanding directories, the `//expect_errors` marker of
//! deliberately invalid test files, and the markdown list of known-unparsable files.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Adds `path` to `out`: a file as it is (whatever its extension), a directory as every `*.any`
/// file under it, recursively, in sorted order. Symbolic links to directories are not followed.
pub fn collect(path: &Path, out: &mut Vec<PathBuf>) -> io::Result<()> {
    let metadata = fs::metadata(path)?;
    if metadata.is_dir() {
        collect_dir(path, out)
    } else {
        out.push(path.to_owned());
        Ok(())
    }
}

fn collect_dir(dir: &Path, out: &mut Vec<PathBuf>) -> io::Result<()> {
    let mut entries = Vec::new();
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        let file_type = entry.file_type()?;
        let path = entry.path();
        if file_type.is_dir() {
            entries.push((path, true));
        } else if is_any_file(&path) && (file_type.is_file() || path.is_file()) {
            entries.push((path, false));
        }
    }
    entries.sort();
    for (path, is_dir) in entries {
        if is_dir {
            collect_dir(&path, out)?;
        } else {
            out.push(path);
        }
    }
    Ok(())
}

/// Whether `path` names an AnyScript file (`.any`, any case).
pub fn is_any_file(path: &Path) -> bool {
    path.extension()
        .is_some_and(|extension| extension.eq_ignore_ascii_case("any"))
}

/// Whether the file's first line starts with `//expect_errors` (after blanks): the AnyPyTools
/// marker of a test file that is invalid on purpose.
pub fn expects_errors(text: &str) -> bool {
    text.lines()
        .next()
        .is_some_and(|line| line.trim_start().starts_with("//expect_errors"))
}

/// Files known not to parse, read from a markdown list.
#[derive(Debug, Default, Clone, PartialEq, Eq)]
pub struct KnownList {
    /// Relative paths with `/` separators, as listed.
    entries: Vec<String>,
}

impl KnownList {
    /// Reads the list from a markdown file.
    pub fn read(path: &Path) -> io::Result<KnownList> {
        let bytes = fs::read(path)?;
        Ok(KnownList::parse(&engine::text::decode(&bytes)))
    }

    /// Takes every line of the form ``- `relative/path.any` anything`` (leading blanks allowed);
    /// other lines are prose and ignored. Backslashes count as `/`.
    pub fn parse(markdown: &str) -> KnownList {
        let entries = markdown
            .lines()
            .filter_map(|line| {
                let rest = line.trim_start().strip_prefix("- `")?;
                let (entry, _) = rest.split_once('`')?;
                let entry = entry.trim().replace('\\', "/");
                let entry = entry.trim_start_matches("./").trim_end_matches('/');
                (!entry.is_empty()).then(|| entry.to_owned())
            })
            .collect();
        KnownList { entries }
    }

    /// The listed paths.
    pub fn entries(&self) -> &[String] {
        &self.entries
    }

    /// Whether `path` is listed: an entry matches when it equals the path or is a suffix of it
    /// made of whole components (`Body/Seg.any` matches `/corpus/AnyBody+ammr/Body/Seg.any`), so
    /// the list does not depend on where the checked tree lies.
    pub fn contains(&self, path: &Path) -> bool {
        if self.entries.is_empty() {
            return false;
        }
        let path = path.to_string_lossy().replace('\\', "/");
        self.entries.iter().any(|entry| {
            path == *entry
                || path
                    .strip_suffix(entry.as_str())
                    .is_some_and(|head| head.ends_with('/'))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_list_reads_backticked_items_only() {
        let list = KnownList::parse(
            "# Known\n\nProse with `code`.\n- `AnyBody+ammr/A/b.any` — uses a macro as a statement\n  - `c\\d.any`\n- no backticks\n",
        );
        assert_eq!(list.entries(), ["AnyBody+ammr/A/b.any", "c/d.any"]);
    }

    #[test]
    fn known_list_matches_whole_trailing_components() {
        let list = KnownList::parse("- `A/b.any`\n");
        assert!(list.contains(Path::new("/corpus/A/b.any")));
        assert!(list.contains(Path::new("A/b.any")));
        assert!(!list.contains(Path::new("/corpus/XA/b.any")));
        assert!(!list.contains(Path::new("/corpus/A/b.any.bak")));
    }

    #[test]
    fn expect_errors_marker_is_on_the_first_line() {
        assert!(expects_errors("//expect_errors = ['x']\nMain = {};"));
        assert!(expects_errors("  //expect_errors\r\n"));
        assert!(!expects_errors("// note\n//expect_errors\n"));
        assert!(!expects_errors(""));
    }

    #[test]
    fn directories_expand_to_sorted_any_files() {
        let dir = tempfile::tempdir().expect("temporary directory");
        let root = dir.path();
        fs::create_dir(root.join("sub")).expect("mkdir");
        for name in ["b.any", "a.ANY", "notes.txt", "sub/c.any"] {
            fs::write(root.join(name), "").expect("write");
        }
        let mut found = Vec::new();
        collect(root, &mut found).expect("collect");
        let names: Vec<String> = found
            .iter()
            .map(|path| {
                path.strip_prefix(root)
                    .expect("under root")
                    .to_string_lossy()
                    .replace('\\', "/")
            })
            .collect();
        assert_eq!(names, ["a.ANY", "b.any", "sub/c.any"]);
    }
}
