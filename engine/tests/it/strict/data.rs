//! The case lists of the strict suite as data: what `fixtures/strict/cases/*.toml` and
//! `fixtures/strict/known-failing.toml` hold, read with serde.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

/// The folder of the suite's fixtures: the models, their case lists and the known failures.
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/strict")
}

/// One case list: the model it mutates, its mistakes and its valid variants.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseList {
    /// The model's folder under `fixtures/strict/models`.
    pub model: String,
    /// The main file, relative to the model's folder.
    pub main: String,
    /// Models that AnyBody rejects or accepts with a warning, each with what it reports.
    #[serde(default)]
    pub mistake: Vec<Mistake>,
    /// Models that AnyBody loads: each must give no diagnostic at all.
    #[serde(default)]
    pub valid: Vec<Variant>,
}

/// A change of one file: the one occurrence of `from` becomes `to`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Edit {
    /// The file, relative to the model's folder.
    pub file: String,
    /// The text to replace; it must occur exactly once. Empty with `to` only: a new file.
    #[serde(default)]
    pub from: String,
    /// Its replacement.
    pub to: String,
}

/// One seeded mistake.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mistake {
    /// A unique id, quoted by failure messages and the known-failing list.
    pub id: String,
    /// The kind of mistake, for the per-category counts.
    pub category: String,
    /// The main edit (its file is the default file of the expectations).
    #[serde(flatten)]
    pub edit: Edit,
    /// Further edits, applied after the main one.
    #[serde(default)]
    pub more: Vec<Edit>,
    /// Whether AnyBody refuses to load the mutated model.
    pub anybody_rejects: bool,
    /// What AnyBody reports, as the tools must: nothing else may be reported.
    #[serde(default)]
    pub expect: Vec<Expected>,
}

/// One diagnostic a mistake must give.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    /// The file; by default the main edit's.
    pub file: Option<String>,
    /// A snippet that occurs once in the mutated file, on the diagnostic's line; by default the
    /// line where the main edit's replacement starts (its first character that is no blank).
    pub at: Option<String>,
    /// The code.
    pub code: String,
    /// `error`, `warning` or `info`.
    pub severity: String,
}

/// One valid variant.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// A unique id.
    pub id: String,
    /// The kind of unusual but valid text, for the per-category counts.
    pub category: String,
    /// The main edit.
    #[serde(flatten)]
    pub edit: Edit,
    /// Further edits.
    #[serde(default)]
    pub more: Vec<Edit>,
}

/// The cases the engine does not yet get right, by id, each with the reason.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnownFailing {
    /// Case id to the one-line reason.
    pub case: BTreeMap<String, String>,
}

/// Every case list under `fixtures/strict/cases`, sorted by file name.
pub fn case_lists() -> Vec<(String, CaseList)> {
    let folder = fixtures().join("cases");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&folder)
        .unwrap_or_else(|error| panic!("cannot read {}: {error}", folder.display()))
        .filter_map(|entry| entry.ok().map(|entry| entry.path()))
        .filter(|path| path.extension().is_some_and(|ext| ext == "toml"))
        .collect();
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let text = read(&path);
            let list: CaseList =
                toml::from_str(&text).unwrap_or_else(|error| panic!("{}: {error}", path.display()));
            (file_name(&path), list)
        })
        .collect()
}

/// The known-failing list.
pub fn known_failing() -> KnownFailing {
    let path = fixtures().join("known-failing.toml");
    toml::from_str(&read(&path)).unwrap_or_else(|error| panic!("{}: {error}", path.display()))
}

/// The `.any` files of a model, by path relative to its folder (with `/` separators).
pub fn model_files(model: &str) -> BTreeMap<String, String> {
    let root = fixtures().join("models").join(model);
    let mut files = BTreeMap::new();
    collect(&root, &root, &mut files);
    assert!(!files.is_empty(), "the model {model} has no .any file");
    files
}

fn collect(root: &Path, folder: &Path, files: &mut BTreeMap<String, String>) {
    let entries = std::fs::read_dir(folder)
        .unwrap_or_else(|error| panic!("cannot read {}: {error}", folder.display()));
    for entry in entries.filter_map(Result::ok) {
        let path = entry.path();
        if path.is_dir() {
            collect(root, &path, files);
        } else if path.extension().is_some_and(|ext| ext == "any") {
            let relative = path
                .strip_prefix(root)
                .expect("under the root")
                .components()
                .map(|part| part.as_os_str().to_string_lossy().into_owned())
                .collect::<Vec<_>>()
                .join("/");
            files.insert(relative, read(&path));
        }
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_else(|error| panic!("cannot read {}: {error}", path.display()))
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|name| name.to_string_lossy().into_owned())
        .unwrap_or_default()
}
