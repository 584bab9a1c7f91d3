//! The strict seeded-mistake suite: models written for these tests (under
//! `tests/fixtures/strict/models`, none from a corpus), and in `tests/fixtures/strict/cases`
//! lists of mistakes seeded into them and of valid variants of them, as data. A mistake says
//! what AnyBody does with it: whether its load fails, and each diagnostic (file, line, code,
//! severity) the tools must give, and nothing else. A valid variant is a model AnyBody loads:
//! it must give no diagnostic at all.
//!
//! The expectations are AnyBody's behaviour, not the engine's: the cases the engine does not
//! yet get right are listed, each with its reason, in `known-failing.toml`. The suite passes
//! when exactly the listed cases fail, so a fix must take its cases off the list. `figures`
//! prints how the rejected mistakes come out (errors at the right line, errors elsewhere,
//! warnings only, nothing found) and how the valid variants do. With the environment variable
//! `STRICT_SUITE_ACTUAL` set to a path, `strict_suite` also writes there, one line a case, the
//! id, whether it passed, and what the engine reported: the material for updating the list.

mod data;

use std::collections::{BTreeMap, BTreeSet};
use std::sync::mpsc;
use std::time::Duration;

use engine::analysis::{AnalysisOptions, analyze};
use engine::diagnostics::Severity;
use engine::source::MemoryFiles;

use data::{CaseList, Edit, Expected};

/// Every model's files are put under this folder of the in-memory file system, in a folder
/// of the model's name.
const ROOT: &str = "/strict/";
/// A case whose analysis takes longer than this is reported as a hang.
const TIMEOUT: Duration = Duration::from_secs(60);

/// One diagnostic as the cases compare them: file (relative to the model), line, code,
/// severity.
type Place = (String, u32, String, &'static str);

/// What one analysis gave.
enum Outcome {
    /// The diagnostics' places and their rendering (`file:line:col severity[code]: message`).
    Reported(Vec<Place>, Vec<String>),
    /// The engine panicked.
    Crashed(String),
    /// The engine did not finish within [`TIMEOUT`].
    Hung,
}

impl Outcome {
    fn places(&self) -> &[Place] {
        match self {
            Outcome::Reported(places, _) => places,
            _ => &[],
        }
    }

    fn describe(&self) -> String {
        match self {
            Outcome::Reported(_, rendered) if rendered.is_empty() => "nothing".to_owned(),
            Outcome::Reported(_, rendered) => rendered.join("\n      "),
            Outcome::Crashed(message) => format!("ENGINE CRASH: {message}"),
            Outcome::Hung => format!("ENGINE HANG: no result in {TIMEOUT:?}"),
        }
    }
}

/// Applies `edit` to `files`.
fn apply(files: &mut BTreeMap<String, String>, edit: &Edit, case: &str) -> Result<(), String> {
    if edit.from.is_empty() {
        if files.contains_key(&edit.file) {
            return Err(format!("{case}: a new file {} exists already", edit.file));
        }
        files.insert(edit.file.clone(), edit.to.clone());
        return Ok(());
    }
    let text = files
        .get_mut(&edit.file)
        .ok_or_else(|| format!("{case}: the model has no file {}", edit.file))?;
    let count = text.matches(&edit.from).count();
    if count != 1 {
        return Err(format!(
            "{case}: {:?} occurs {count} times in {}, not once",
            edit.from, edit.file
        ));
    }
    *text = text.replacen(&edit.from, &edit.to, 1);
    Ok(())
}

/// The 1-based line of byte `offset` of `text`.
fn line_at(text: &str, offset: usize) -> u32 {
    1 + text[..offset].matches('\n').count() as u32
}

/// The model `list` mutates with `edits` applied, and the line of the first edit's
/// replacement (its first character that is no blank) in its file.
fn mutated(
    base: &BTreeMap<String, String>,
    edits: &[&Edit],
    case: &str,
) -> Result<(BTreeMap<String, String>, u32), String> {
    let mut files = base.clone();
    let first = edits[0];
    let start = if first.from.is_empty() {
        0
    } else {
        files
            .get(&first.file)
            .and_then(|text| text.find(&first.from))
            .ok_or_else(|| format!("{case}: {:?} is not in {}", first.from, first.file))?
    };
    for edit in edits {
        apply(&mut files, edit, case)?;
    }
    let blanks = first.to.len() - first.to.trim_start().len();
    let line = line_at(&files[&first.file], start + blanks);
    Ok((files, line))
}

/// The places `expect` stands for in the mutated `files`.
fn expected_places(
    files: &BTreeMap<String, String>,
    default_file: &str,
    default_line: u32,
    expect: &[Expected],
    case: &str,
) -> Result<Vec<Place>, String> {
    let mut places = Vec::new();
    for expected in expect {
        let file = expected.file.as_deref().unwrap_or(default_file);
        let line = match &expected.at {
            None if file == default_file => default_line,
            None => return Err(format!("{case}: an expectation in {file} needs `at`")),
            Some(snippet) => {
                let text = files
                    .get(file)
                    .ok_or_else(|| format!("{case}: the model has no file {file}"))?;
                let count = text.matches(snippet.as_str()).count();
                if count != 1 {
                    return Err(format!(
                        "{case}: {snippet:?} occurs {count} times in the mutated {file}"
                    ));
                }
                line_at(text, text.find(snippet.as_str()).expect("counted"))
            }
        };
        let severity = match expected.severity.as_str() {
            "error" => "error",
            "warning" => "warning",
            "info" => "info",
            other => return Err(format!("{case}: unknown severity {other:?}")),
        };
        places.push((file.to_owned(), line, expected.code.clone(), severity));
    }
    places.sort();
    Ok(places)
}

/// Analyses the model `files` (main file `main`) of `model`, on a thread of its own so that
/// a panic or a hang is reported as such instead of stopping the suite.
fn analyse(model: &str, main: &str, files: &BTreeMap<String, String>) -> Outcome {
    let root = format!("{ROOT}{model}/");
    let mut provider = MemoryFiles::new();
    for (path, text) in files {
        provider.insert(&format!("{root}{path}"), text);
    }
    let main = format!("{root}{main}");
    let (sender, receiver) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let analysis = analyze(&provider, &main, &AnalysisOptions::default());
        let mut places = Vec::new();
        let mut rendered = Vec::new();
        for diagnostic in &analysis.diagnostics {
            let file = analysis.file(diagnostic.file);
            let path = file
                .path
                .strip_prefix(&root)
                .unwrap_or(&file.path)
                .to_owned();
            let at = file.lines.line_col(diagnostic.range.start);
            let severity = match diagnostic.severity {
                Severity::Error => "error",
                Severity::Warning => "warning",
                Severity::Info => "info",
            };
            rendered.push(format!(
                "{path}:{}:{} {severity}[{}]: {}",
                at.line, at.column, diagnostic.code, diagnostic.message
            ));
            places.push((path, at.line, diagnostic.code.to_owned(), severity));
        }
        places.sort();
        let _ = sender.send((places, rendered));
    });
    match receiver.recv_timeout(TIMEOUT) {
        Ok((places, rendered)) => {
            let _ = worker.join();
            Outcome::Reported(places, rendered)
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            let message = match worker.join() {
                Err(payload) => payload
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| payload.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                    .unwrap_or_else(|| "a panic".to_owned()),
                Ok(()) => "no result".to_owned(),
            };
            Outcome::Crashed(message)
        }
        Err(mpsc::RecvTimeoutError::Timeout) => Outcome::Hung,
    }
}

/// How a rejected mistake came out, for the figures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Verdict {
    /// An error at every place where an error is expected.
    ErrorAtTheLine,
    /// Errors, but not at every expected place.
    ErrorElsewhere,
    /// Warnings or notes, no error.
    WarningsOnly,
    /// No diagnostic (or a crash or hang).
    NothingFound,
}

fn verdict(expected: &[Place], outcome: &Outcome) -> Verdict {
    let actual = outcome.places();
    let errors: Vec<&Place> = actual.iter().filter(|p| p.3 == "error").collect();
    if errors.is_empty() {
        return if actual.is_empty() {
            Verdict::NothingFound
        } else {
            Verdict::WarningsOnly
        };
    }
    let all_placed = expected
        .iter()
        .filter(|p| p.3 == "error")
        .all(|want| errors.iter().any(|got| got.0 == want.0 && got.1 == want.1));
    if all_placed {
        Verdict::ErrorAtTheLine
    } else {
        Verdict::ErrorElsewhere
    }
}

/// The result of one case.
struct Ran {
    id: String,
    category: String,
    /// `Some(rejects)` for a mistake, `None` for a valid variant.
    rejects: Option<bool>,
    expected: Vec<Place>,
    outcome: Outcome,
}

impl Ran {
    fn passed(&self) -> bool {
        matches!(&self.outcome, Outcome::Reported(places, _) if *places == self.expected)
    }
}

/// Runs every case of every list. Problems of the data itself (a snippet that is not in the
/// model) are returned apart: they are mistakes of the suite, not of the engine.
fn run_all() -> (Vec<Ran>, Vec<String>) {
    let mut ran = Vec::new();
    let mut broken = Vec::new();
    for (_, list) in data::case_lists() {
        run_list(&list, &mut ran, &mut broken);
    }
    (ran, broken)
}

fn run_list(list: &CaseList, ran: &mut Vec<Ran>, broken: &mut Vec<String>) {
    let base = data::model_files(&list.model);
    for mistake in &list.mistake {
        let edits: Vec<&Edit> = std::iter::once(&mistake.edit)
            .chain(&mistake.more)
            .collect();
        let prepared = mutated(&base, &edits, &mistake.id).and_then(|(files, line)| {
            let expected = expected_places(
                &files,
                &mistake.edit.file,
                line,
                &mistake.expect,
                &mistake.id,
            )?;
            Ok((files, expected))
        });
        match prepared {
            Err(problem) => broken.push(problem),
            Ok((files, expected)) => ran.push(Ran {
                id: mistake.id.clone(),
                category: mistake.category.clone(),
                rejects: Some(mistake.anybody_rejects),
                expected,
                outcome: analyse(&list.model, &list.main, &files),
            }),
        }
    }
    for variant in &list.valid {
        let edits: Vec<&Edit> = std::iter::once(&variant.edit)
            .chain(&variant.more)
            .collect();
        match mutated(&base, &edits, &variant.id) {
            Err(problem) => broken.push(problem),
            Ok((files, _)) => ran.push(Ran {
                id: variant.id.clone(),
                category: variant.category.clone(),
                rejects: None,
                expected: Vec::new(),
                outcome: analyse(&list.model, &list.main, &files),
            }),
        }
    }
}

fn report(case: &Ran) -> String {
    let expected: Vec<String> = case
        .expected
        .iter()
        .map(|(file, line, code, severity)| format!("{file}:{line} {severity}[{code}]"))
        .collect();
    format!(
        "{} ({}):\n    expected: {}\n    actual:   {}",
        case.id,
        case.category,
        if expected.is_empty() {
            "nothing".to_owned()
        } else {
            expected.join(", ")
        },
        case.outcome.describe()
    )
}

#[test]
fn every_base_model_is_clean() {
    let mut dirty = Vec::new();
    for (name, list) in data::case_lists() {
        let outcome = analyse(&list.model, &list.main, &data::model_files(&list.model));
        if !outcome.places().is_empty() || !matches!(outcome, Outcome::Reported(..)) {
            dirty.push(format!("{name} ({}): {}", list.model, outcome.describe()));
            continue;
        }
        // The studies must also be sound mechanically (as many constraints as degrees of
        // freedom), so that the mistakes are seeded into models that AnyBody would run.
        let mut provider = MemoryFiles::new();
        let root = format!("{ROOT}{}/", list.model);
        for (path, text) in data::model_files(&list.model) {
            provider.insert(&format!("{root}{path}"), &text);
        }
        let analysis = analyze(
            &provider,
            &format!("{root}{}", list.main),
            &AnalysisOptions::default(),
        );
        for diagnostic in engine::mech::load_diagnostics(&analysis) {
            dirty.push(format!("{name} ({}): {}", list.model, diagnostic.message));
        }
    }
    assert!(
        dirty.is_empty(),
        "base models not clean:\n{}",
        dirty.join("\n")
    );
}

#[test]
fn case_ids_are_unique_and_known_failures_exist() {
    let mut ids = BTreeSet::new();
    for (name, list) in data::case_lists() {
        let all = list
            .mistake
            .iter()
            .map(|m| &m.id)
            .chain(list.valid.iter().map(|v| &v.id));
        for id in all {
            assert!(ids.insert(id.clone()), "{name}: the id {id} is used twice");
        }
    }
    for id in data::known_failing().case.keys() {
        assert!(
            ids.contains(id),
            "known-failing.toml lists {id}, which no case has"
        );
    }
}

/// The suite: every case gives what it expects, except exactly the known failures; and the
/// figures of the issue, printed and held to the thresholds the known failures leave.
#[test]
fn strict_suite() {
    let (ran, broken) = run_all();
    assert!(
        broken.is_empty(),
        "cases that do not apply:\n{}",
        broken.join("\n")
    );
    let known = data::known_failing().case;
    let mut unexpected = Vec::new();
    let mut fixed = Vec::new();
    for case in &ran {
        if matches!(case.outcome, Outcome::Crashed(_) | Outcome::Hung) {
            unexpected.push(report(case));
            continue;
        }
        match (case.passed(), known.contains_key(&case.id)) {
            (false, false) => unexpected.push(report(case)),
            (true, true) => fixed.push(format!("{} (listed: {})", case.id, known[&case.id])),
            _ => {}
        }
    }
    println!("{}", figures(&ran));
    if let Ok(path) = std::env::var("STRICT_SUITE_ACTUAL") {
        let lines: Vec<String> = ran
            .iter()
            .map(|case| {
                let verdict = case
                    .rejects
                    .map(|_| format!("{:?}", verdict(&case.expected, &case.outcome)));
                format!(
                    "{}\t{}\t{}\t{}",
                    case.id,
                    case.passed(),
                    verdict.unwrap_or_default(),
                    case.outcome.describe().replace('\n', " | ")
                )
            })
            .collect();
        std::fs::write(&path, lines.join("\n"))
            .unwrap_or_else(|error| panic!("cannot write {path}: {error}"));
    }
    assert!(
        ran.iter().filter(|case| case.rejects == Some(true)).count() >= 300,
        "the suite needs at least 300 mistakes that AnyBody rejects"
    );
    assert!(
        unexpected.is_empty() && fixed.is_empty(),
        "{} cases fail that known-failing.toml does not list:\n{}\n\n{} listed cases pass now; \
         take them off the list:\n{}",
        unexpected.len(),
        unexpected.join("\n"),
        fixed.len(),
        fixed.join("\n")
    );
}

/// The bar of issue 18: at least 95% of the mistakes AnyBody rejects are errors at the right
/// line, and every valid variant is clean. `strict_suite` holds today's figures through the
/// known failures; this holds the bar itself.
#[test]
fn issue_18_bar() {
    let (ran, broken) = run_all();
    assert!(
        broken.is_empty(),
        "cases that do not apply:\n{}",
        broken.join("\n")
    );
    let rejected: Vec<&Ran> = ran
        .iter()
        .filter(|case| case.rejects == Some(true))
        .collect();
    let at_line = rejected
        .iter()
        .filter(|case| verdict(&case.expected, &case.outcome) == Verdict::ErrorAtTheLine)
        .count();
    let not_clean: Vec<&str> = ran
        .iter()
        .filter(|case| case.rejects.is_none() && !case.passed())
        .map(|case| case.id.as_str())
        .collect();
    println!("{}", figures(&ran));
    assert!(
        at_line * 100 >= rejected.len() * 95,
        "{at_line} of {} rejected mistakes are errors at the right line, below 95%",
        rejected.len()
    );
    assert!(
        not_clean.is_empty(),
        "valid variants not clean: {not_clean:?}"
    );
}

/// The figures: how the rejected mistakes and the valid variants come out, in all and per
/// category.
fn figures(ran: &[Ran]) -> String {
    let mut out = String::new();
    let mut verdicts: BTreeMap<Verdict, usize> = BTreeMap::new();
    // Per (kind, category): the cases right by the figure's measure, those exactly as expected, all.
    let mut per_category: BTreeMap<(&str, &str), (usize, usize, usize)> = BTreeMap::new();
    let (mut clean, mut not_clean, mut accepted_right, mut accepted) = (0, 0, 0, 0);
    for case in ran {
        let kind = match case.rejects {
            Some(true) => "rejected",
            Some(false) => "accepted",
            None => "valid",
        };
        let entry = per_category.entry((kind, &case.category)).or_default();
        entry.2 += 1;
        if case.passed() {
            entry.1 += 1;
        }
        match case.rejects {
            Some(true) => {
                let verdict = verdict(&case.expected, &case.outcome);
                *verdicts.entry(verdict).or_default() += 1;
                if verdict == Verdict::ErrorAtTheLine {
                    entry.0 += 1;
                }
            }
            Some(false) => {
                accepted += 1;
                if case.passed() {
                    accepted_right += 1;
                    entry.0 += 1;
                }
            }
            None => {
                if case.outcome.places().is_empty() && case.passed() {
                    clean += 1;
                    entry.0 += 1;
                } else {
                    not_clean += 1;
                }
            }
        }
    }
    let rejected: usize = verdicts.values().sum();
    let share = |n: usize, of: usize| {
        if of == 0 {
            100.0
        } else {
            100.0 * n as f64 / of as f64
        }
    };
    let at_line = verdicts.get(&Verdict::ErrorAtTheLine).copied().unwrap_or(0);
    out.push_str(&format!(
        "strict suite: {rejected} mistakes AnyBody rejects, {accepted} it accepts, {} valid variants\n",
        clean + not_clean
    ));
    for (verdict, count) in &verdicts {
        out.push_str(&format!(
            "  {verdict:?}: {count} ({:.1}%)\n",
            share(*count, rejected)
        ));
    }
    out.push_str(&format!(
        "  accepted mistakes reported exactly as expected: {accepted_right} of {accepted}\n"
    ));
    out.push_str(&format!(
        "  valid variants: {clean} clean, {not_clean} not clean\n  errors at the right line: {:.1}% (bar: 95%)\n",
        share(at_line, rejected)
    ));
    out.push_str(
        "  per category (kind, category: right / exactly as expected / cases; right is an error \
         at the line for a rejected mistake, the expected result otherwise):\n",
    );
    for ((kind, category), (right, exact, total)) in &per_category {
        out.push_str(&format!(
            "    {kind:8} {category}: {right} / {exact} / {total}\n"
        ));
    }
    out
}
