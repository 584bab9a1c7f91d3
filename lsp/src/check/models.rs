//! The full check of `lsp-check`: every model is analysed by
//! [`engine::analysis::analyze_beside`] from its main file (the mechanics' load warnings
//! collected beside the checks), models in parallel, and the diagnostics are collected as plain
//! data ([`Finding`]) for the renderers.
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

use engine::analysis::{Analysis, AnalysisOptions, analyze_beside};
use engine::diagnostics::Severity;
use engine::source::{FileId, FileProvider, file_name, join_path, parent_dir};
use engine::workspace::{self, Discovery};
use rayon::prelude::*;

use super::disk::{DiskFiles, absolute_engine_path, engine_path, folder_entries};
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
    if !metadata.is_dir() {
        out.push(engine_path(path)?);
        return Ok(());
    }
    let root = absolute_engine_path(path)?;
    let mut entries = |dir: &str| folder_entries(dir, false);
    for file in workspace::discover(&root, &Discovery::everything(tests), &mut entries)? {
        out.push(engine_path(Path::new(&file))?);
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
        .stack_size(crate::guard::THREAD_STACK_SIZE)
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
        if !workspace::is_test_file_name(name) {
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
    // The load warnings read the model only: they are collected while the checks run, and kept
    // only for a model that loads.
    let (analysis, load_warnings) = analyze_beside(provider, &job.main, &job.options, |model| {
        load_warnings(model)
    });
    let header = job.header.as_deref();
    let needs_objects = object_names
        || header.is_some_and(|h| !h.ignore_errors.is_empty() || !h.expect_errors.is_empty());
    let mut findings = findings_of(&analysis, needs_objects, load_warnings);
    if let Some(header) = header {
        apply_header(&mut result, &mut findings, header, &analysis);
    }
    result.findings.extend(job.note.clone());
    result
        .findings
        .extend(findings.into_iter().map(|(finding, _)| finding));
    result.texts = texts_of(&analysis, &result);
    result.files = analysis
        .real_files()
        .map(|file| file.path.clone())
        .collect();
    result.elapsed = started.elapsed();
    drop_beside(analysis);
    result
}

/// Frees `analysis` on a thread of its own: a full-body model is a million small allocations
/// and the unit's tree, tens of milliseconds to free, which need not hold up the next model or
/// the report (a run of one model exits without waiting for it). The thread has the stack of
/// the analysis threads, since dropping a deeply nested expression recurses.
fn drop_beside(analysis: Analysis) {
    // When no thread can be started, `spawn` drops the closure, and the analysis in it, here.
    let _detached = std::thread::Builder::new()
        .name("drop analysis".to_owned())
        .stack_size(crate::guard::THREAD_STACK_SIZE)
        .spawn(move || drop(analysis));
}

impl Finding {
    /// `diagnostic` of `analysis` as a finding about `object`.
    pub fn of(
        analysis: &Analysis,
        diagnostic: &engine::diagnostics::Diagnostic,
        object: String,
    ) -> Finding {
        let location = |file: FileId, range: &Range<usize>| Location {
            file: analysis.file(file).path.clone(),
            range: range.clone(),
        };
        Finding {
            location: location(diagnostic.file, &diagnostic.range),
            severity: diagnostic.severity,
            code: diagnostic.code,
            message: diagnostic.message.clone(),
            related: diagnostic
                .related
                .iter()
                .map(|related| RelatedFinding {
                    location: location(related.file, &related.range),
                    message: related.message.clone(),
                })
                .collect(),
            object,
        }
    }
}

/// AnyBody's load-time model warnings of `analysis` (too few kinematic constraints, more
/// reactions than degrees of freedom); a panic in the mechanics is no reason to lose the check.
fn load_warnings(analysis: &Analysis) -> Vec<engine::diagnostics::Diagnostic> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        engine::mech::load_diagnostics(analysis)
    }))
    .unwrap_or_default()
}

/// Every diagnostic of `analysis` as a finding with its line in AnyBody's format, lowercase
/// (which the patterns of a test header match), each about its innermost object when
/// `object_names`; then `load_warnings`, AnyBody's load-time model warnings, for a model that
/// loads.
fn findings_of(
    analysis: &Analysis,
    object_names: bool,
    load_warnings: Vec<engine::diagnostics::Diagnostic>,
) -> Vec<(Finding, String)> {
    let objects = if object_names {
        innermost_objects(analysis)
    } else {
        Vec::new()
    };
    let with_line = |diagnostic: &engine::diagnostics::Diagnostic, object: String| {
        let finding = Finding::of(analysis, diagnostic, object);
        let line = analysis
            .file(diagnostic.file)
            .lines
            .line_col(diagnostic.range.start)
            .line;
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
        findings.push(with_line(diagnostic, object));
    }
    if analysis.error_count() == 0 {
        for diagnostic in &load_warnings {
            findings.push(with_line(diagnostic, "Main".to_owned()));
        }
    }
    findings
}

/// Applies a test header to the findings of its run: drops the ignored errors, then takes out
/// the expected ones, with an error for each expected one that did not occur.
fn apply_header(
    result: &mut RunResult,
    findings: &mut Vec<(Finding, String)>,
    header: &Header,
    analysis: &Analysis,
) {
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
                        file: result.main.clone(),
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

/// The texts of the files the findings of `result` point into (and of a test file itself, for
/// the notes on its combinations).
fn texts_of(analysis: &Analysis, result: &RunResult) -> Vec<(String, Arc<str>)> {
    let mut wanted: HashSet<&str> = HashSet::new();
    for finding in &result.findings {
        wanted.insert(&finding.location.file);
        for related in &finding.related {
            wanted.insert(&related.location.file);
        }
    }
    if result.test {
        wanted.insert(&result.main);
    }
    analysis
        .unit
        .files
        .iter()
        .filter(|file| wanted.contains(file.path.as_str()))
        .map(|file| (file.path.clone(), Arc::clone(&file.text)))
        .collect()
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
/// declaration holds it.
fn innermost_objects(analysis: &Analysis) -> Vec<Option<String>> {
    let model = &analysis.model;
    engine::enclosing::innermost_objects(model, &analysis.unit, &analysis.diagnostics)
        .into_iter()
        .map(|object| object.map(|id| model.absolute_name(id)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// lsp-check's own findings are not `Diagnostic`s, so the registry's debug check does not
    /// see their codes: this test does.
    #[test]
    fn the_checkers_own_codes_are_registered() {
        for code in [EXPECTED_ERROR_NOT_FOUND, TEST_HEADER] {
            assert!(
                engine::diagnostics::codes::is_registered(code),
                "{code} is not in the registry"
            );
        }
    }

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
