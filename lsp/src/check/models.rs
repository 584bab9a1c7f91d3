//! The full check of `lsp-check`: every model is analysed by [`engine::analysis::analyze`] from its
//! main file, models in parallel, and the diagnostics are collected as plain data ([`Finding`])
//! for the renderers.
//!
//! Test files (`test_*.any`, see [`super::header`]) are checked once per define combination of
//! their AnyPyTools header; errors the header ignores are dropped, errors it expects count as
//! passes, and an expected error that does not occur is itself an error
//! (`expected-error-not-found`).

use std::collections::{HashMap, HashSet};
use std::fs;
use std::io::{self, IsTerminal};
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use engine::analysis::{Analysis, AnalysisOptions, analyze};
use engine::diagnostics::Severity;
use engine::model::ObjectKind;
use engine::preprocess::NO_EXPANSION;
use engine::source::{FileId, FileProvider, file_name, join_path, parent_dir};
use rayon::prelude::*;

use super::disk::{DiskFiles, engine_path};
use super::header::{self, Header};

/// The `code` of an expected error that did not occur.
pub const EXPECTED_ERROR_NOT_FOUND: &str = "expected-error-not-found";

/// The `code` of a problem with a test file's AnyPyTools header.
pub const TEST_HEADER: &str = "test-header";

/// How to check models.
#[derive(Debug, Clone, Default)]
pub struct Settings {
    /// `-D NAME[=V]`, for every model; they override a test header's definitions of the same
    /// name.
    pub defines: Vec<(String, Option<String>)>,
    /// `-p NAME=DIR` (absolute directories, engine form), for every model; they override a test
    /// header's paths of the same name.
    pub paths: Vec<(String, String)>,
    /// Threads to analyse with (0: one per core).
    pub threads: usize,
    /// Show a progress bar on stderr when it is a terminal and there is more than one model.
    pub progress: bool,
    /// Find the innermost object of every diagnostic (for the `anybody` format).
    pub object_names: bool,
}

/// One place in a file: an engine path and a byte range of the file's text.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Location {
    /// The file (normalised absolute path, or a synthetic `<...>` name).
    pub file: String,
    /// Byte range in the file's text.
    pub range: Range<usize>,
}

/// A related location of a [`Finding`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RelatedFinding {
    /// Where.
    pub location: Location,
    /// What it is.
    pub message: String,
}

/// A diagnostic as the renderers need it: no engine ids, owned paths.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finding {
    /// Where it points.
    pub location: Location,
    /// Error, warning or info.
    pub severity: Severity,
    /// The engine's stable code, or [`EXPECTED_ERROR_NOT_FOUND`] / [`TEST_HEADER`].
    pub code: &'static str,
    /// The message.
    pub message: String,
    /// Locations that explain it.
    pub related: Vec<RelatedFinding>,
    /// The absolute name of the innermost model object whose declaration holds it (`Main` when
    /// none does, or when object names were not asked for).
    pub object: String,
}

/// The result of analysing one model (one define combination of a test file).
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The main file (engine path).
    pub main: String,
    /// For a test file: the combination's definitions and paths as `-D A=1 -p B=dir`.
    pub label: String,
    /// For a test file: the combination's index and the number of combinations.
    pub combination: Option<(usize, usize)>,
    /// Whether the main file is a test file (its header was read).
    pub test: bool,
    /// The diagnostics reported, in the engine's order (ignored and expected errors removed).
    pub findings: Vec<Finding>,
    /// Errors that an `expect_errors` substring matched.
    pub expected: usize,
    /// Errors that an `ignore_errors` substring matched.
    pub ignored: usize,
    /// Every real file the analysis read (engine paths).
    pub files: Vec<String>,
    /// The texts of the files the findings point into.
    pub texts: Vec<(String, Arc<str>)>,
    /// The 1-based line of the header's `define` statement (for notes on combinations).
    pub define_line: u32,
    /// Wall-clock time of the analysis.
    pub elapsed: Duration,
}

impl RunResult {
    /// The number of errors reported.
    pub fn errors(&self) -> usize {
        self.findings
            .iter()
            .filter(|f| f.severity == Severity::Error)
            .count()
    }

    /// The number of warnings reported.
    pub fn warnings(&self) -> usize {
        self.findings
            .iter()
            .filter(|f| f.severity == Severity::Warning)
            .count()
    }
}

/// Adds the models under `path` to `out` (engine paths): a file as it is; a directory as every
/// file under it whose name ends with `.main.any` (any case), and with `tests` also every
/// `test_*.any`, recursively, sorted. Symbolic links to directories are not followed.
pub fn collect(path: &Path, tests: bool, out: &mut Vec<String>) -> io::Result<()> {
    let metadata = fs::metadata(path)?;
    if metadata.is_dir() {
        let mut found = Vec::new();
        collect_dir(path, tests, &mut found)?;
        for file in found {
            out.push(engine_path(&file)?);
        }
    } else {
        out.push(engine_path(path)?);
    }
    Ok(())
}

/// Whether a file name is one a directory expands to.
pub fn is_model_file_name(name: &str, tests: bool) -> bool {
    name.to_ascii_lowercase().ends_with(".main.any") || (tests && header::is_test_file_name(name))
}

fn collect_dir(dir: &Path, tests: bool, out: &mut Vec<std::path::PathBuf>) -> io::Result<()> {
    let mut entries = Vec::new();
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        let file_type = entry.file_type()?;
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        if file_type.is_dir() {
            entries.push((path, true));
        } else if is_model_file_name(&name, tests) && (file_type.is_file() || path.is_file()) {
            entries.push((path, false));
        }
    }
    entries.sort();
    for (path, is_dir) in entries {
        if is_dir {
            collect_dir(&path, tests, out)?;
        } else {
            out.push(path);
        }
    }
    Ok(())
}

/// One analysis to run.
struct Job {
    main: String,
    options: AnalysisOptions,
    label: String,
    combination: Option<(usize, usize)>,
    header: Option<Arc<Header>>,
    /// A finding to report with the first combination (a header that was ignored).
    note: Option<Finding>,
}

/// A file that could not be read (or a thread pool that could not be started).
#[derive(Debug)]
pub struct ReadError {
    /// The file (engine path), or what could not be done.
    pub path: String,
    /// Why.
    pub error: io::Error,
}

/// Checks the models `mains` (engine paths, as [`collect`] gives them) with `settings`, in
/// parallel; the results are in the order of `mains` (and of the combinations of each test
/// file). A test file that cannot be read is an error.
pub fn check(
    provider: &DiskFiles,
    mains: &[String],
    settings: &Settings,
) -> Result<Vec<RunResult>, ReadError> {
    let jobs = plan(provider, mains, settings)?;
    let threads = if settings.threads == 0 {
        rayon::current_num_threads()
    } else {
        settings.threads
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|error| ReadError {
            path: format!("cannot start {threads} threads"),
            error: io::Error::other(error),
        })?;
    let progress = (settings.progress && jobs.len() > 1 && io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(jobs.len() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} models {wide_msg}",
        ) {
            bar.set_style(style);
        }
        bar
    });
    let results: Vec<RunResult> = pool.install(|| {
        jobs.par_iter()
            .map(|job| {
                let result = run_job(provider, job, settings.object_names);
                if let Some(bar) = &progress {
                    bar.set_message(file_name(&job.main).to_owned());
                    bar.inc(1);
                }
                result
            })
            .collect()
    });
    if let Some(bar) = progress {
        bar.finish_and_clear();
    }
    Ok(results)
}

/// Merges `-D`/`-p` settings over a header's: same names are replaced, new ones appended.
fn merge<V: Clone>(base: &mut Vec<(String, V)>, overrides: &[(String, V)]) {
    for (name, value) in overrides {
        match base.iter_mut().find(|(existing, _)| existing == name) {
            Some(entry) => entry.1 = value.clone(),
            None => base.push((name.clone(), value.clone())),
        }
    }
}

fn plan(
    provider: &DiskFiles,
    mains: &[String],
    settings: &Settings,
) -> Result<Vec<Job>, ReadError> {
    let mut bm_cache: HashMap<String, Option<Arc<HashMap<String, String>>>> = HashMap::new();
    let mut jobs = Vec::new();
    for main in mains {
        let name = file_name(main);
        let base_options = || {
            let mut options = AnalysisOptions::default();
            options.preprocess.defines = settings.defines.clone();
            options.preprocess.paths = settings.paths.clone();
            options
        };
        if !header::is_test_file_name(name) {
            jobs.push(Job {
                main: main.clone(),
                options: base_options(),
                label: String::new(),
                combination: None,
                header: None,
                note: None,
            });
            continue;
        }
        let text = provider.read(main).ok_or_else(|| ReadError {
            path: main.clone(),
            error: fs::read(main)
                .err()
                .unwrap_or_else(|| io::Error::other("cannot be read")),
        })?;
        let stem = name.rsplit_once('.').map_or(name, |(stem, _)| stem);
        let constants = bm_constants(provider, main, &mut bm_cache);
        match header::parse(&text, stem, constants.as_deref()) {
            Err(error) => {
                // AnyPyTools rejects the test when it collects it: report, do not analyse.
                let finding = header_finding(
                    main,
                    &text,
                    error.line,
                    Severity::Error,
                    format!("Malformed AnyPyTools test header: {}", error.message),
                );
                jobs.push(Job {
                    main: main.clone(),
                    options: base_options(),
                    label: String::new(),
                    combination: None,
                    header: None,
                    note: Some(finding),
                });
            }
            Ok(parsed) => {
                let note = parsed.ignored.as_ref().map(|(line, reason)| {
                    header_finding(
                        main,
                        &text,
                        *line,
                        Severity::Warning,
                        format!(
                            "The AnyPyTools test header is not read ({reason}); AnyPyTools ignores a header that is not valid Python"
                        ),
                    )
                });
                let parsed = Arc::new(parsed);
                let count = parsed.combinations.len();
                for (index, combination) in parsed.combinations.iter().enumerate() {
                    let mut options = AnalysisOptions::default();
                    options.preprocess.defines = combination.defines.clone();
                    options.preprocess.paths = combination
                        .paths
                        .iter()
                        .map(|(name, dir)| (name.clone(), join_path(parent_dir(main), dir)))
                        .collect();
                    // TEST_NAME stays the header's (AnyPyTools sets it last).
                    let test_name = options
                        .preprocess
                        .defines
                        .iter()
                        .position(|(name, _)| name == "TEST_NAME")
                        .map(|index| options.preprocess.defines.remove(index));
                    merge(&mut options.preprocess.defines, &settings.defines);
                    options.preprocess.defines.extend(test_name);
                    merge(&mut options.preprocess.paths, &settings.paths);
                    jobs.push(Job {
                        main: main.clone(),
                        options,
                        label: combination.label.clone(),
                        combination: Some((index, count)),
                        header: Some(Arc::clone(&parsed)),
                        note: if index == 0 { note.clone() } else { None },
                    });
                }
            }
        }
    }
    Ok(jobs)
}

/// The body-model constants of the AMMR that holds `main`, if any: the nearest
/// `Body/AAUHuman/Documentation/bm_constants.py` in the file's directory or above it.
fn bm_constants(
    provider: &DiskFiles,
    main: &str,
    cache: &mut HashMap<String, Option<Arc<HashMap<String, String>>>>,
) -> Option<Arc<HashMap<String, String>>> {
    let mut dir = parent_dir(main).to_owned();
    let mut visited = Vec::new();
    let found = loop {
        if let Some(cached) = cache.get(&dir) {
            break cached.clone();
        }
        visited.push(dir.clone());
        let candidate = join_path(&dir, "Body/AAUHuman/Documentation/bm_constants.py");
        if let Some(text) = provider.read(&candidate) {
            break header::parse_bm_constants(&text).map(Arc::new);
        }
        let parent = parent_dir(&dir).to_owned();
        if parent == dir || parent.is_empty() {
            break None;
        }
        dir = parent;
    };
    for dir in visited {
        cache.insert(dir, found.clone());
    }
    found
}

/// A finding on a line of a test file's header.
fn header_finding(
    main: &str,
    text: &str,
    line: u32,
    severity: Severity,
    message: String,
) -> Finding {
    Finding {
        location: Location {
            file: main.to_owned(),
            range: line_range(text, line),
        },
        severity,
        code: TEST_HEADER,
        message,
        related: Vec::new(),
        object: "Main".to_owned(),
    }
}

/// The byte range of the 1-based `line` of `text`, without its line end.
fn line_range(text: &str, line: u32) -> Range<usize> {
    let index = engine::text::LineIndex::new(text);
    index
        .line_range(text, line)
        .unwrap_or(text.len()..text.len())
}

fn run_job(provider: &DiskFiles, job: &Job, object_names: bool) -> RunResult {
    let started = Instant::now();
    let mut result = RunResult {
        main: job.main.clone(),
        label: job.label.clone(),
        combination: job.combination,
        test: job.header.is_some(),
        findings: Vec::new(),
        expected: 0,
        ignored: 0,
        files: Vec::new(),
        texts: Vec::new(),
        define_line: job.header.as_ref().map_or(1, |header| header.define_line),
        elapsed: Duration::ZERO,
    };
    if job.header.is_none() && job.note.is_some() {
        // A malformed header: nothing is analysed.
        result.findings.extend(job.note.clone());
        if let Some(text) = provider.read(&job.main) {
            result.texts.push((job.main.clone(), text));
        }
        result.files.push(job.main.clone());
        result.elapsed = started.elapsed();
        return result;
    }
    let analysis = analyze(provider, &job.main, &job.options);
    let header = job.header.as_deref();
    let needs_objects = object_names
        || header.is_some_and(|h| !h.ignore_errors.is_empty() || !h.expect_errors.is_empty());
    let objects = if needs_objects {
        innermost_objects(&analysis)
    } else {
        Vec::new()
    };

    let path_of = |id: FileId| analysis.file(id).path.clone();
    // A diagnostic as a finding about `object`, with its line in AnyBody's format (which the
    // header's patterns match).
    let finding_of = |diagnostic: &engine::diagnostics::Diagnostic, object: String| {
        let file = analysis.file(diagnostic.file);
        let finding = Finding {
            location: Location {
                file: file.path.clone(),
                range: diagnostic.range.clone(),
            },
            severity: diagnostic.severity,
            code: diagnostic.code,
            message: diagnostic.message.clone(),
            related: diagnostic
                .related
                .iter()
                .map(|related| RelatedFinding {
                    location: Location {
                        file: path_of(related.file),
                        range: related.range.clone(),
                    },
                    message: related.message.clone(),
                })
                .collect(),
            object,
        };
        let line = file.lines.line_col(diagnostic.range.start).line;
        let anybody = anybody_line(&finding, &finding.location.file, line).to_lowercase();
        (finding, anybody)
    };
    let mut findings: Vec<(Finding, String)> = Vec::new();
    for (index, diagnostic) in analysis.diagnostics.iter().enumerate() {
        let object = objects
            .get(index)
            .cloned()
            .flatten()
            .unwrap_or_else(|| "Main".to_owned());
        findings.push(finding_of(diagnostic, object));
    }
    // AnyBody's load-time model warnings (too few kinematic constraints, more reactions than
    // degrees of freedom), for a model that loads; a panic in the mechanics is no reason to
    // lose the check.
    if analysis.error_count() == 0 {
        let load = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            engine::mech::load_diagnostics(&analysis)
        }))
        .unwrap_or_default();
        for diagnostic in &load {
            findings.push(finding_of(diagnostic, "Main".to_owned()));
        }
    }

    // The header: drop ignored errors, then take out the expected ones.
    if let Some(header) = header {
        let ignore: Vec<String> = header
            .ignore_errors
            .iter()
            .map(|p| p.to_lowercase())
            .collect();
        let before = findings.len();
        findings.retain(|(finding, line)| {
            finding.severity != Severity::Error || !ignore.iter().any(|p| line.contains(p.as_str()))
        });
        result.ignored = before - findings.len();
        for pattern in &header.expect_errors {
            let lower = pattern.to_lowercase();
            let before = findings.len();
            findings.retain(|(finding, line)| {
                finding.severity != Severity::Error || !line.contains(lower.as_str())
            });
            let matched = before - findings.len();
            result.expected += matched;
            if matched == 0 {
                let text = &analysis.file(analysis.unit.main).text;
                findings.push((
                    Finding {
                        location: Location {
                            file: job.main.clone(),
                            range: line_range(text, header.expect_line),
                        },
                        severity: Severity::Error,
                        code: EXPECTED_ERROR_NOT_FOUND,
                        message: format!("Expected error not found: \"{pattern}\""),
                        related: Vec::new(),
                        object: "Main".to_owned(),
                    },
                    String::new(),
                ));
            }
        }
    }
    result.findings.extend(job.note.clone());
    result
        .findings
        .extend(findings.into_iter().map(|(finding, _)| finding));

    let mut wanted: HashSet<&str> = HashSet::new();
    for finding in &result.findings {
        wanted.insert(&finding.location.file);
        for related in &finding.related {
            wanted.insert(&related.location.file);
        }
    }
    if result.test {
        wanted.insert(&job.main);
    }
    for file in &analysis.unit.files {
        if wanted.contains(file.path.as_str()) {
            result
                .texts
                .push((file.path.clone(), Arc::clone(&file.text)));
        }
    }
    result.files = analysis
        .unit
        .files
        .iter()
        .filter(|file| !file.path.starts_with('<'))
        .map(|file| file.path.clone())
        .collect();
    result.elapsed = started.elapsed();
    result
}

/// The AnyBody-style line of a finding, `ERROR(code) : file(line) : object : message`, with
/// `file` as given.
pub fn anybody_line(finding: &Finding, file: &str, line: u32) -> String {
    let level = match finding.severity {
        Severity::Error => "ERROR",
        Severity::Warning => "WARNING",
        Severity::Info => "INFO",
    };
    format!(
        "{level}({}) : {file}({line}) : {} : {}",
        finding.code, finding.object, finding.message
    )
}

/// For each diagnostic of `analysis` (by index), the absolute name of the innermost object whose
/// declaring statement holds the diagnostic's start. Diagnostics are placed in the unit through
/// the source map (the first time their file's text appears there); objects are swept in unit
/// order with a stack of the declarations that are open.
fn innermost_objects(analysis: &Analysis) -> Vec<Option<String>> {
    let diagnostics = &analysis.diagnostics;
    if diagnostics.is_empty() {
        return Vec::new();
    }
    // Tokens written in the files that have diagnostics: (source start, source length, unit start).
    let files: HashSet<FileId> = diagnostics.iter().map(|d| d.file).collect();
    let mut tokens: HashMap<FileId, Vec<(usize, usize, usize)>> = HashMap::new();
    for entry in analysis.unit.map.entries() {
        if entry.expansion == NO_EXPANSION && files.contains(&entry.file) {
            tokens.entry(entry.file).or_default().push((
                entry.source_start as usize,
                entry.source_len as usize,
                entry.unit_start as usize,
            ));
        }
    }
    for list in tokens.values_mut() {
        list.sort_unstable();
    }
    let mut queries: Vec<(usize, usize)> = diagnostics
        .iter()
        .enumerate()
        .filter_map(|(index, diagnostic)| {
            let list = tokens.get(&diagnostic.file)?;
            let offset = diagnostic.range.start;
            let at = list.partition_point(|&(start, _, _)| start <= offset);
            let &(start, len, unit) = list.get(at.checked_sub(1)?)?;
            Some((unit + (offset - start).min(len), index))
        })
        .collect();
    queries.sort_unstable();

    let model = &analysis.model;
    let mut declarations: Vec<(usize, usize, usize)> = model
        .objects()
        .iter()
        .enumerate()
        .filter(|(_, object)| object.kind != ObjectKind::Global)
        .filter_map(|(index, object)| {
            let statement = object.statement.as_ref()?;
            Some((statement.start as usize, statement.end as usize, index))
        })
        .collect();
    // Outer declarations first where two start together.
    declarations.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(b.1.cmp(&a.1)));

    let mut names: Vec<Option<String>> = vec![None; diagnostics.len()];
    let mut open: Vec<(usize, usize)> = Vec::new();
    let mut next = 0;
    for (offset, index) in queries {
        while next < declarations.len() && declarations[next].0 <= offset {
            let (start, end, object) = declarations[next];
            while open.last().is_some_and(|&(open_end, _)| open_end <= start) {
                open.pop();
            }
            open.push((end, object));
            next += 1;
        }
        while open.last().is_some_and(|&(end, _)| end <= offset) {
            open.pop();
        }
        if let Some(&(_, object)) = open.last() {
            names[index] = Some(
                model.absolute_name(engine::model::ObjectId(u32::try_from(object).unwrap_or(0))),
            );
        }
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directories_expand_to_main_files_and_with_tests_to_test_files() {
        let dir = tempfile::tempdir().expect("temporary directory");
        let root = dir.path();
        fs::create_dir(root.join("sub")).expect("mkdir");
        for name in [
            "b.main.any",
            "A.Main.any",
            "lib.any",
            "test_x.any",
            "sub/c.MAIN.ANY",
            "sub/Test_y.any",
        ] {
            fs::write(root.join(name), "").expect("write");
        }
        let names = |tests: bool| -> Vec<String> {
            let mut found = Vec::new();
            collect(root, tests, &mut found).expect("collect");
            let base = engine_path(root).expect("root");
            found
                .iter()
                .map(|path| {
                    path.strip_prefix(&format!("{base}/"))
                        .unwrap_or(path)
                        .to_owned()
                })
                .collect()
        };
        assert_eq!(names(false), ["A.Main.any", "b.main.any", "sub/c.MAIN.ANY"]);
        assert_eq!(
            names(true),
            [
                "A.Main.any",
                "b.main.any",
                "sub/Test_y.any",
                "sub/c.MAIN.ANY",
                "test_x.any"
            ]
        );
    }

    #[test]
    fn settings_override_header_values_by_name() {
        let mut base = vec![("A".to_owned(), Some("1".to_owned()))];
        merge(
            &mut base,
            &[
                ("A".to_owned(), Some("2".to_owned())),
                ("B".to_owned(), None),
            ],
        );
        assert_eq!(
            base,
            [
                ("A".to_owned(), Some("2".to_owned())),
                ("B".to_owned(), None)
            ]
        );
    }
}
