//! `lsp-check`: checks AnyScript models from a terminal or CI, with the command-line surface of
//! `docs/contracts.md` §1.
//!
//! By default each model is analysed from its main file by the engine (preprocessor, model,
//! checks; [`models`]), models in parallel, and the findings of all models are merged and
//! rendered in one of five formats ([`output`]). Test files (`test_*.any`) are checked per
//! define combination of their AnyPyTools header ([`header`]). With `--syntax-only` each file is
//! parsed on its own instead (no includes, no model), and every ERROR or MISSING node becomes a
//! `syntax-error` diagnostic.
//!
//! This module owns the options and the runs; [`files`] and [`models::collect`] find the files,
//! [`disk`] reads them, [`output`] prints the results (one module per format). It does not
//! interpret AnyScript itself: that is the engine.

pub mod class_catalog;
pub mod explain;
pub mod files;
pub mod header;
pub mod models;
pub mod output;
pub mod severity;
pub mod study;

/// The disk the checks read ([`crate::disk`]), by the name it has always had here.
pub use crate::disk;

use std::cell::RefCell;
use std::io::{self, Write};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::{Parser, ValueEnum};
use engine::diagnostics::Severity;
use engine::syntax::{SyntaxError, SyntaxParser, syntax_errors};
use rayon::prelude::*;

/// Command-line options of `lsp-check`.
#[derive(Debug, Parser)]
#[command(
    name = "lsp-check",
    version,
    about = "Check AnyScript models from a terminal or CI",
    after_help = "\
Test files: a file named test_*.any (any case) is read as an AnyPyTools test. The `//` lines at
its top are its header, as AnyPyTools reads it: `//define = {...}` (or a list of dicts, or a
tuple of lists of dicts) gives the define combinations, each checked as its own model;
`//path = {...}` the path macros (relative to the test file); `//ignore_errors = [...]` drops
the errors that contain one of the strings; `//expect_errors = [...]` makes each string an error
that must occur (matched case-insensitively against `ERROR(code) : file(line) : object :
message`): those errors count as passes, a missing one is an error. -D and -p override the
header's values of the same name.

Exit status: 0 no error, 1 errors found (or an expected error of a test header missing), 2 usage
or I/O error."
)]
pub struct Args {
    /// A model main file or any .any file. A directory means every *.main.any under it (any
    /// case; with --tests also every test_*.any; with --syntax-only every *.any).
    #[arg(required_unless_present_any = ["explain", "class_catalog"], value_name = "PATH")]
    pub paths: Vec<PathBuf>,

    /// Explain a diagnostic code (its severity, meaning and an example model), e.g.
    /// --explain unresolved-object; every code is listed in docs/diagnostics.md.
    #[arg(long, value_name = "CODE", conflicts_with_all = ["syntax_only", "run"])]
    pub explain: Option<String>,

    /// Print the built-in classes as JSON (name, base, description, the members a declaration
    /// may set with their types, defaults and whether they are required, required first), for
    /// tools that generate snippets. Takes no PATH.
    #[arg(long, conflicts_with_all = ["paths", "explain", "syntax_only", "run"])]
    pub class_catalog: bool,

    /// Parse each file on its own: no includes, no model.
    #[arg(long)]
    pub syntax_only: bool,

    /// In directories, also check the AnyPyTools test files (test_*.any, any case), each with
    /// its header's define combinations.
    #[arg(long)]
    pub tests: bool,

    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,

    /// Preprocessor definition, as AnyBodyCon's -def: `NAME` (defined as 1) or `NAME=VALUE`.
    /// Repeatable.
    #[arg(short = 'D', long = "define", value_name = "NAME[=V]")]
    pub defines: Vec<String>,

    /// Path macro, as AnyBodyCon's -p, e.g. ANYBODY_PATH_INSTALLDIR=/opt/AnyBody (a relative
    /// DIR is taken from the current directory). Repeatable.
    #[arg(short = 'p', long = "path", value_name = "NAME=DIR")]
    pub path_macros: Vec<String>,

    /// After a clean load, run this study operation, e.g. Main.ArmStudy.InverseDynamics
    /// (InitialConditions, Kinematics, InverseDynamics, ...); its messages are reported like
    /// the load's. Repeatable: the operations run in order, each with the values the
    /// calibration operations before it set (as AnyBody keeps them until the model is
    /// reloaded), e.g. --run Main.CalibrationStudy.TendonLengthAdjustment --run
    /// Main.ArmStudy.InverseDynamics; a failed operation stops the ones after it.
    #[arg(long, value_name = "OPERATION")]
    pub run: Vec<String>,

    /// With --run: write the study's Output series (.json, .csv, or .h5 in the layout of
    /// AnyBody's "Save data", e.g. output.anydata.h5); of the last operation when several run.
    #[arg(long, value_name = "FILE", requires = "run")]
    pub output: Option<PathBuf>,

    /// With --syntax-only: skip files whose first line starts with `//expect_errors`
    /// (deliberately invalid test files), counting them apart. This is the default.
    #[arg(long, overrides_with = "include_expect_errors")]
    pub skip_expect_errors: bool,

    /// With --syntax-only: check files marked `//expect_errors` like any other.
    #[arg(long, overrides_with = "skip_expect_errors")]
    pub include_expect_errors: bool,

    /// With --syntax-only: a markdown list of files known not to parse (lines "-
    /// `relative/path.any` ..."); their errors are counted as known instead of reported.
    #[arg(long, value_name = "FILE")]
    pub known_unparsable: Option<PathBuf>,

    /// Number of threads to check with (default: one per core).
    #[arg(short = 'j', long, value_name = "N")]
    pub jobs: Option<usize>,

    /// Report every warning as an error, so that warnings fail the run too (exit 1). The
    /// per-code flags apply after it: `--warn CODE` keeps CODE a warning.
    #[arg(long)]
    pub warnings_as_errors: bool,

    /// Report the diagnostics of CODE as errors. Repeatable, and CODE may be a comma list; of
    /// --error, --warn and --ignore for one code, the last given wins.
    #[arg(long = "error", value_name = "CODE")]
    pub error_codes: Vec<String>,

    /// Report the diagnostics of CODE as warnings (they no longer fail the run). Repeatable,
    /// comma lists allowed.
    #[arg(long = "warn", value_name = "CODE")]
    pub warn_codes: Vec<String>,

    /// Do not report the diagnostics of CODE. Repeatable, comma lists allowed.
    #[arg(long = "ignore", value_name = "CODE")]
    pub ignore_codes: Vec<String>,

    /// Where on the command line each --error, --warn and --ignore value stood, so that the
    /// last one wins ([`Args::parse_ordered`]); `None` when the options were built otherwise.
    #[arg(skip)]
    pub severity_positions: Option<Vec<(usize, severity::Level, String)>>,
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Diagnostics with rustc-like source excerpts, then a summary line.
    Human,
    /// One JSON object: `{"diagnostics": [...], "summary": {...}}`.
    Json,
    /// GitHub Actions workflow commands (`::error file=...::message`).
    Github,
    /// A SARIF 2.1.0 log.
    Sarif,
    /// AnyBody's own lines: `ERROR(code) : file(line) : object : message`.
    Anybody,
}

/// How a run ended, which decides the exit status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// No error: exit 0.
    Clean,
    /// Errors were found: exit 1.
    Errors,
    /// A usage or I/O error: exit 2.
    Failure,
}

impl Status {
    /// The process exit status.
    pub fn code(self) -> u8 {
        match self {
            Status::Clean => 0,
            Status::Errors => 1,
            Status::Failure => 2,
        }
    }
}

/// What became of one file.
#[derive(Debug)]
pub enum Outcome {
    /// Parsed without an ERROR or MISSING node.
    Clean,
    /// Parsed with syntax errors that are not expected.
    Errors(Vec<SyntaxError>),
    /// Listed as known-unparsable: parsed, and its errors (if any: none means the list is stale)
    /// are not reported.
    Known {
        /// Whether the file still has syntax errors.
        has_errors: bool,
    },
    /// Marked `//expect_errors` on its first line and skipped.
    SkippedExpectErrors,
    /// Could not be read.
    Unreadable(io::Error),
}

/// The result of checking one file.
#[derive(Debug)]
pub struct FileReport {
    /// The path as found (the command-line path, joined with the relative path in a directory).
    pub path: PathBuf,
    /// Size of the file in bytes.
    pub bytes: usize,
    /// Time spent in the parser alone.
    pub parse_time: Duration,
    /// The decoded text, kept only when there are errors to show.
    pub text: Option<String>,
    /// What became of the file.
    pub outcome: Outcome,
}

/// Totals over a run.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Summary {
    /// Files parsed (clean, with errors, or known-unparsable).
    pub parsed: usize,
    /// Files parsed without errors (known-unparsable files that now parse included).
    pub clean: usize,
    /// Files with unexpected syntax errors.
    pub with_errors: usize,
    /// Error diagnostics reported.
    pub errors: usize,
    /// Files listed as known-unparsable that still have errors.
    pub known: usize,
    /// Files listed as known-unparsable that parse cleanly now (the list is stale).
    pub known_now_clean: Vec<PathBuf>,
    /// Files skipped for `//expect_errors`.
    pub skipped_expect_errors: usize,
    /// Files that could not be read.
    pub unreadable: usize,
    /// Bytes of the parsed files.
    pub bytes: usize,
    /// Wall-clock time of the parallel read-and-parse phase.
    pub wall_time: Duration,
    /// Time spent in the parser, summed over all threads.
    pub parse_time: Duration,
    /// Threads used.
    pub threads: usize,
}

impl Summary {
    fn of(reports: &[FileReport], wall_time: Duration, threads: usize) -> Summary {
        let mut summary = Summary {
            wall_time,
            threads,
            ..Summary::default()
        };
        for report in reports {
            match &report.outcome {
                Outcome::Clean => summary.clean += 1,
                Outcome::Errors(errors) => {
                    summary.with_errors += 1;
                    summary.errors += errors.len();
                }
                Outcome::Known { has_errors: true } => summary.known += 1,
                Outcome::Known { has_errors: false } => {
                    summary.clean += 1;
                    summary.known_now_clean.push(report.path.clone());
                }
                Outcome::SkippedExpectErrors => summary.skipped_expect_errors += 1,
                Outcome::Unreadable(_) => summary.unreadable += 1,
            }
            if matches!(
                report.outcome,
                Outcome::Clean | Outcome::Errors(_) | Outcome::Known { .. }
            ) {
                summary.parsed += 1;
                summary.bytes += report.bytes;
                summary.parse_time += report.parse_time;
            }
        }
        summary
    }
}

/// Runs `lsp-check` with `args`, printing to stdout and stderr.
pub fn run(args: &Args) -> Status {
    let stdout = io::stdout();
    let mut out = stdout.lock();
    let status = run_to(args, &mut out, &mut io::stderr());
    match out.flush() {
        Ok(()) => status,
        Err(_) => Status::Failure,
    }
}

/// Runs `lsp-check` with `args`, writing results to `out` and problems to `err`.
pub fn run_to(args: &Args, out: &mut dyn Write, err: &mut dyn Write) -> Status {
    if args.class_catalog {
        return class_catalog::print(out);
    }
    if let Some(code) = &args.explain {
        return explain::explain(code, out, err);
    }
    if !args.run.is_empty() {
        return study::run(args, out, err);
    }
    if args.syntax_only {
        run_syntax(args, out, err)
    } else {
        run_models(args, out, err)
    }
}

/// Parses `-D NAME[=V]` into a define; `None` for an empty name.
pub fn parse_define(text: &str) -> Option<(String, Option<String>)> {
    let (name, value) = match text.split_once('=') {
        Some((name, value)) => (name.trim(), Some(value.to_owned())),
        None => (text.trim(), None),
    };
    (!name.is_empty()).then(|| (name.to_owned(), value))
}

/// Parses `-p NAME=DIR` into a path macro with `DIR` made absolute; `None` without a name or `=`.
pub fn parse_path_macro(text: &str) -> Option<(String, String)> {
    let (name, dir) = text.split_once('=')?;
    let name = name.trim();
    if name.is_empty() || dir.trim().is_empty() {
        return None;
    }
    let dir = disk::absolute_engine_path(std::path::Path::new(dir.trim())).ok()?;
    Some((name.to_owned(), dir))
}

/// The `-D` and `-p` options, parsed: what every model of a run is loaded with.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Definitions {
    /// `-D NAME[=V]`, in order.
    pub defines: Vec<(String, Option<String>)>,
    /// `-p NAME=DIR`, in order, each directory absolute (engine form).
    pub paths: Vec<(String, String)>,
}

impl Args {
    /// Parses the process's command line, keeping the order of the severity flags.
    pub fn parse_ordered() -> Args {
        use clap::{CommandFactory as _, FromArgMatches as _};
        let matches = Args::command().get_matches();
        match Args::from_arg_matches(&matches) {
            Ok(mut args) => {
                args.severity_positions = Some(severity_positions(&matches));
                args
            }
            Err(error) => error.exit(),
        }
    }

    /// The severity policy of `--warnings-as-errors`, `--error`, `--warn` and `--ignore`; the
    /// error is the message to print, after `lsp-check: `.
    pub fn severity_policy(&self) -> Result<severity::Policy, String> {
        let flags = match &self.severity_positions {
            Some(positions) => positions.clone(),
            None => {
                // Without positions: --error, then --warn, then --ignore, each in order.
                let levels = [
                    (severity::Level::Error, &self.error_codes),
                    (severity::Level::Warn, &self.warn_codes),
                    (severity::Level::Ignore, &self.ignore_codes),
                ];
                levels
                    .into_iter()
                    .flat_map(|(level, values)| values.iter().map(move |v| (level, v.clone())))
                    .enumerate()
                    .map(|(position, (level, value))| (position, level, value))
                    .collect()
            }
        };
        severity::Policy::new(self.warnings_as_errors, flags)
    }

    /// Parses the `-D` and `-p` options; the error is the message to print, after
    /// `lsp-check: `.
    pub fn definitions(&self) -> Result<Definitions, String> {
        let mut definitions = Definitions::default();
        for define in &self.defines {
            let parsed = parse_define(define)
                .ok_or_else(|| format!("-D {define}: expected NAME or NAME=VALUE"))?;
            definitions.defines.push(parsed);
        }
        for path in &self.path_macros {
            let parsed =
                parse_path_macro(path).ok_or_else(|| format!("-p {path}: expected NAME=DIR"))?;
            definitions.paths.push(parsed);
        }
        Ok(definitions)
    }

    /// [`Args::definitions`], with a parse error written to `err`.
    fn definitions_or_report(&self, err: &mut dyn Write) -> Option<Definitions> {
        match self.definitions() {
            Ok(definitions) => Some(definitions),
            Err(message) => {
                let _ = writeln!(err, "lsp-check: {message}");
                None
            }
        }
    }
}

/// Each value of --error, --warn and --ignore with its index on the command line.
fn severity_positions(matches: &clap::ArgMatches) -> Vec<(usize, severity::Level, String)> {
    let mut positions = Vec::new();
    for (id, level) in [
        ("error_codes", severity::Level::Error),
        ("warn_codes", severity::Level::Warn),
        ("ignore_codes", severity::Level::Ignore),
    ] {
        let (Some(indices), Some(values)) =
            (matches.indices_of(id), matches.get_many::<String>(id))
        else {
            continue;
        };
        positions.extend(
            indices
                .zip(values)
                .map(|(index, value)| (index, level, value.clone())),
        );
    }
    positions
}

/// [`Args::severity_policy`], with an unknown code written to `err`.
fn policy_or_report(args: &Args, err: &mut dyn Write) -> Option<severity::Policy> {
    match args.severity_policy() {
        Ok(policy) => Some(policy),
        Err(message) => {
            let _ = writeln!(err, "lsp-check: {message}");
            None
        }
    }
}

/// The full check: every model from its main file.
fn run_models(args: &Args, out: &mut dyn Write, err: &mut dyn Write) -> Status {
    if args.known_unparsable.is_some() || args.include_expect_errors {
        let _ = writeln!(
            err,
            "lsp-check: warning: --known-unparsable and --include-expect-errors apply to --syntax-only only"
        );
    }
    let Some(definitions) = args.definitions_or_report(err) else {
        return Status::Failure;
    };
    let Some(policy) = policy_or_report(args, err) else {
        return Status::Failure;
    };
    let settings = models::Settings {
        threads: args.jobs.unwrap_or(0),
        progress: true,
        object_names: args.format == Format::Anybody,
        defines: definitions.defines,
        paths: definitions.paths,
    };

    let mut mains: Vec<String> = Vec::new();
    let mut io_failure = false;
    for path in &args.paths {
        let before = mains.len();
        if let Err(error) = models::collect(path, args.tests, &mut mains) {
            let _ = writeln!(err, "lsp-check: {}: {error}", path.display());
            io_failure = true;
        } else if mains.len() == before {
            let what = if args.tests {
                "*.main.any or test_*.any"
            } else {
                "*.main.any (--tests adds test_*.any)"
            };
            let _ = writeln!(
                err,
                "lsp-check: warning: {}: no {what} file under it",
                path.display()
            );
        }
    }
    if io_failure {
        return Status::Failure;
    }
    let mut seen = std::collections::HashSet::new();
    mains.retain(|main| seen.insert(main.clone()));

    let provider = disk::DiskFiles::new();
    let mut runs = match models::check(&provider, &mains, &settings) {
        Ok(runs) => runs,
        Err(error) => {
            let _ = writeln!(err, "lsp-check: {}: {}", error.path, error.error);
            return Status::Failure;
        }
    };
    for run in &mut runs {
        policy.apply(&mut run.findings);
    }
    let report = output::Report::from_runs(&runs);
    let display = disk::PathDisplay::current_dir();
    let written = match args.format {
        Format::Human => output::human(out, &report, &display, output::human::use_color()),
        Format::Json => output::json(out, &report, &display),
        Format::Github => {
            output::github(out, &report, &display).and_then(|()| output::summary_line(err, &report))
        }
        Format::Sarif => output::sarif(out, &report, &display),
        Format::Anybody => output::anybody(out, &report, &display)
            .and_then(|()| output::summary_line(err, &report)),
    };
    if written.is_err() {
        Status::Failure
    } else if report.errors > 0 {
        Status::Errors
    } else {
        Status::Clean
    }
}

/// `--syntax-only`: every file parsed on its own.
fn run_syntax(args: &Args, out: &mut dyn Write, err: &mut dyn Write) -> Status {
    if !args.defines.is_empty() || !args.path_macros.is_empty() {
        let _ = writeln!(
            err,
            "lsp-check: warning: -D/--define and -p/--path do not apply to --syntax-only (files are parsed without preprocessing)"
        );
    }

    let Some(policy) = policy_or_report(args, err) else {
        return Status::Failure;
    };
    let known = match &args.known_unparsable {
        None => files::KnownList::default(),
        Some(path) => match files::KnownList::read(path) {
            Ok(list) => list,
            Err(error) => {
                let _ = writeln!(err, "lsp-check: cannot read {}: {error}", path.display());
                return Status::Failure;
            }
        },
    };

    let mut io_failure = false;
    let mut paths = Vec::new();
    for path in &args.paths {
        if let Err(error) = files::collect(path, &mut paths) {
            let _ = writeln!(err, "lsp-check: {}: {error}", path.display());
            io_failure = true;
        }
    }

    let threads = match args.jobs {
        Some(jobs) => jobs.max(1),
        None => rayon::current_num_threads(),
    };
    let pool = match rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .stack_size(crate::guard::THREAD_STACK_SIZE)
        .build()
    {
        Ok(pool) => pool,
        Err(error) => {
            let _ = writeln!(err, "lsp-check: cannot start {threads} threads: {error}");
            return Status::Failure;
        }
    };
    let skip_expect_errors = !args.include_expect_errors;
    let started = Instant::now();
    let reports: Vec<FileReport> = pool.install(|| {
        paths
            .par_iter()
            .map(|path| check_file(path, skip_expect_errors, &known))
            .collect()
    });
    let summary = Summary::of(&reports, started.elapsed(), threads);

    for report in &reports {
        if let Outcome::Unreadable(error) = &report.outcome {
            let _ = writeln!(
                err,
                "lsp-check: cannot read {}: {error}",
                report.path.display()
            );
            io_failure = true;
        }
    }

    // The paths as the command line gave them.
    let as_is = disk::PathDisplay::relative_to(None);
    let report = || {
        let mut report = output::Report::from_syntax(&reports);
        report.apply(&policy);
        report
    };
    // Every finding of --syntax-only is a syntax error: the policy decides for all at once.
    let errors = match policy.severity(output::human::SYNTAX_ERROR_CODE, Severity::Error) {
        Some(Severity::Error) => summary.errors,
        _ => 0,
    };
    let written = match args.format {
        Format::Human if policy.is_default() => {
            output::human::syntax(out, &reports, &summary, output::human::use_color())
        }
        Format::Human => output::human(out, &report(), &as_is, output::human::use_color()),
        Format::Json => output::json(out, &report(), &as_is),
        Format::Github => output::github(out, &report(), &as_is)
            .and_then(|()| output::human::syntax_summary_line(err, &summary)),
        Format::Sarif => output::sarif(out, &report(), &as_is),
        Format::Anybody => output::anybody(out, &report(), &as_is)
            .and_then(|()| output::human::syntax_summary_line(err, &summary)),
    };
    if written.is_err() || io_failure {
        Status::Failure
    } else if errors > 0 {
        Status::Errors
    } else {
        Status::Clean
    }
}

thread_local! {
    /// One parser per thread of the pool, reused for every file the thread parses.
    static PARSER: RefCell<SyntaxParser> = RefCell::new(SyntaxParser::new());
}

/// Reads, decodes and parses one file.
fn check_file(
    path: &std::path::Path,
    skip_expect_errors: bool,
    known: &files::KnownList,
) -> FileReport {
    let mut report = FileReport {
        path: path.to_owned(),
        bytes: 0,
        parse_time: Duration::ZERO,
        text: None,
        outcome: Outcome::Clean,
    };
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(error) => {
            report.outcome = Outcome::Unreadable(error);
            return report;
        }
    };
    report.bytes = bytes.len();
    let text = engine::text::decode(&bytes);
    drop(bytes);
    if skip_expect_errors && files::expects_errors(&text) {
        report.outcome = Outcome::SkippedExpectErrors;
        return report;
    }
    let (tree, parse_time) = PARSER.with_borrow_mut(|parser| {
        let started = Instant::now();
        let tree = parser.parse(&text);
        (tree, started.elapsed())
    });
    report.parse_time = parse_time;
    let errors = syntax_errors(&tree, &text);
    report.outcome = if known.contains(path) {
        Outcome::Known {
            has_errors: !errors.is_empty(),
        }
    } else if errors.is_empty() {
        Outcome::Clean
    } else {
        report.text = Some(text);
        Outcome::Errors(errors)
    };
    report
}
