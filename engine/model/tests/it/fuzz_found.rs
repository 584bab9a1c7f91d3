//! The inputs the fuzz targets (`fuzz/`) found to break a promise of the front end, kept as
//! data fixtures in `tests/fuzz_found/` (one model each, in the multi-file fixture convention;
//! the first file is the main file, the lines before it say what was found). Each goes through
//! the whole front end, from scratch and re-analysed after an edit that appends a blank line to
//! every file, and every diagnostic must lie inside its file, on character boundaries.

use std::path::Path;

use anyscript_model::analysis::{Analysis, AnalysisOptions, analyze, analyze_after};
use anyscript_syntax::source::MemoryFiles;

fn fixtures() -> Vec<(String, String)> {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_found");
    let mut found: Vec<(String, String)> = std::fs::read_dir(&folder)
        .expect("tests/fuzz_found exists")
        .filter_map(Result::ok)
        .map(|entry| entry.path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "any"))
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("a fixture is UTF-8");
            (path.display().to_string(), text)
        })
        .collect();
    found.sort();
    assert!(!found.is_empty(), "no fixtures in {}", folder.display());
    found
}

fn main_path(fixture: &str) -> &str {
    fixture
        .lines()
        .find_map(|line| line.strip_prefix("//- "))
        .map(str::trim)
        .expect("a fixture names its files")
}

fn assert_in_bounds(name: &str, analysis: &Analysis) {
    for diagnostic in &analysis.diagnostics {
        let text = &analysis.file(diagnostic.file).text;
        let range = diagnostic.range.clone();
        assert!(
            range.start <= range.end
                && range.end <= text.len()
                && text.is_char_boundary(range.start)
                && text.is_char_boundary(range.end),
            "{name}: {diagnostic:?} is not a range of {}",
            analysis.file(diagnostic.file).path
        );
    }
}

/// The analysis of a kept fuzz input of `tests/fuzz_found/` in the multi-file fixture
/// convention, read as bytes (fuzzed inputs need not be UTF-8), with every diagnostic checked
/// to lie inside its file.
fn analyze_kept_input(name: &str) -> Analysis {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fuzz_found")
        .join(name);
    let bytes = std::fs::read(path).expect("the input is kept");
    let fixture = String::from_utf8_lossy(&bytes);
    let analysis = analyze(
        &MemoryFiles::from_fixture(&fixture),
        main_path(&fixture),
        &AnalysisOptions::default(),
    );
    assert_in_bounds(name, &analysis);
    analysis
}

#[test]
fn what_the_fuzzers_found_keeps_its_diagnostics_inside_the_files() {
    let options = AnalysisOptions::default();
    for (name, fixture) in fixtures() {
        let main = main_path(&fixture);
        let first = analyze(&MemoryFiles::from_fixture(&fixture), main, &options);
        assert_in_bounds(&name, &first);
        let edited = fixture.replace("\n//- ", "\n\n//- ") + "\n";
        let again = analyze_after(
            &MemoryFiles::from_fixture(&edited),
            main,
            &options,
            Some(&first),
        );
        assert_in_bounds(&name, &again);
    }
}

/// Found by the preprocess target: fuzzed bytes around a class template whose body
/// instantiates it twice, so that every level doubles the instances up to the depth bound; it
/// took minutes until the unit's class template instances were bounded (`expansion-limit`).
/// The file is not UTF-8, so it is read as bytes. The time bound only catches a return of the
/// doubling (a debug build takes some seconds, a minute on a loaded machine; the doubling took
/// many minutes).
#[test]
fn a_doubling_class_template_is_stopped() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_found/doubling_template.bin");
    let bytes = std::fs::read(path).expect("the input is kept");
    let mut memory = MemoryFiles::new();
    memory.insert("/m/main.any", &String::from_utf8_lossy(&bytes));
    let start = std::time::Instant::now();
    let analysis = analyze(&memory, "/m/main.any", &AnalysisOptions::default());
    assert_in_bounds("doubling_template.bin", &analysis);
    assert!(
        analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "expansion-limit"),
        "the instances are bounded"
    );
    assert!(
        start.elapsed().as_secs() < 300,
        "took {:?}",
        start.elapsed()
    );
}

/// Found by the mechanics target (a 1 s bound per input, optimised build): fuzzed bytes around
/// a class template that instantiates itself, whose body declares an object of an unknown
/// class and has syntax errors, so the unit holds thousands of instances with thousands of
/// errors. It took 92 s: the checker searched the catalog for a "did you mean" once per
/// instance, and scanned every syntax error for every object. The hint is now computed once
/// per class name and the errors are searched by bisection. The input's main file does not
/// balance its braces and has syntax errors of its own, so only those are reported now; the
/// checks of many instances are timed on a model made for it
/// (`many_template_instances_with_errors_are_checked_in_linear_time`).
#[test]
fn many_instances_with_errors_are_analysed_in_bounded_time() {
    let start = std::time::Instant::now();
    let analysis = analyze_kept_input("unknown_classes_in_many_instances.bin");
    assert!(
        analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "syntax-error"),
        "the syntax errors are reported"
    );
    assert!(
        start.elapsed().as_secs() < 300,
        "took {:?}",
        start.elapsed()
    );
}

/// The checks of thousands of class template instances whose body declares an object of an
/// unknown class beside a syntax error: each instance's objects are checked, the "did you
/// mean" of the class is found once, and the instances' diagnostics at the one place in the
/// body merge into one. The time bound only catches a return of a quadratic cost.
#[test]
fn many_template_instances_with_errors_are_checked_in_linear_time() {
    const INSTANCES: usize = 3000;
    let mut main = String::from(
        "#class_template Marker(X) {\n  AnyRefNdoe Node = { sRel = {X, 0, 0}; };\n  AnyVar Bad = 1 +;\n};\nMain = {\n",
    );
    for index in 0..INSTANCES {
        main.push_str(&format!("  Marker M{index}(X = {index}) = {{}};\n"));
    }
    main.push_str("};\n");
    let mut files = MemoryFiles::new();
    files.insert("/m/main.any", &main);
    let start = std::time::Instant::now();
    let analysis = analyze(&files, "/m/main.any", &AnalysisOptions::default());
    let unknown: Vec<_> = (analysis.diagnostics.iter())
        .filter(|d| d.code == "unknown-class")
        .collect();
    assert_eq!(unknown.len(), 1, "{unknown:#?}");
    assert!(
        (analysis.diagnostics.iter()).any(|d| d.code == "syntax-error"),
        "{:#?}",
        analysis.diagnostics
    );
    assert!(
        start.elapsed().as_secs() < 300,
        "took {:?}",
        start.elapsed()
    );
}

/// Found by the preprocess target's 10-minute run (1 s bound, optimised build): a garbled class
/// template one of whose reference parameters has a default that holds an instance of the
/// template without the required argument. Each instance's reference member made the next one,
/// nested in it, and 10,000 instances nested past the depth bound of 64 until the instance cap
/// stopped them (`expansion-limit`, then `nesting-too-deep`): 9 s under the fuzzer, 4.5 s in a
/// release `lsp-check`. The depth bound was counted on the instances' body frames, and an
/// instance made without its body (an argument is missing) opens none; it is now also counted
/// on the chain of expansions, which a default's tokens join as the instance's own.
#[test]
fn a_self_nesting_template_with_wrong_arguments_stops_at_the_depth_bound() {
    let start = std::time::Instant::now();
    let analysis = analyze_kept_input("nested_instances_past_depth_bound.bin");
    assert!(
        !analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "expansion-limit" || d.code == "nesting-too-deep"),
        "the nesting is stopped at 64 instances: {:#?}",
        analysis.diagnostics
    );
    assert!(
        analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "template-syntax"
                && d.message == "class templates instantiate each other without end"),
        "the depth bound is reported: {:#?}",
        analysis.diagnostics
    );
    assert!(start.elapsed().as_secs() < 30, "took {:?}", start.elapsed());
}

/// Found by the mechanics target's second 10-minute run: a garbled class template `Contact`
/// whose reference parameter's default holds instances of `Contact`, each of which makes
/// more, reached the cap of 10,000 class template instances; 4.2 s in a release `lsp-check`,
/// too slow for an editor. The instances in a default were not seen to stand inside the
/// instance that made them, so the bound on recursive instances did not apply; they now are.
#[test]
fn a_garbled_template_stops_before_the_instance_cap() {
    let start = std::time::Instant::now();
    let analysis = analyze_kept_input("garbled_template_reaches_the_instance_cap.bin");
    assert!(
        !analysis.diagnostics.iter().any(|d| d
            .message
            .contains("more than 10000 class template instances")),
        "the instances are stopped before the cap"
    );
    assert!(
        analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "expansion-limit"
                && d.message
                    .contains("inside its own instances more than 100 times")
                || d.message == "class templates instantiate each other without end"),
        "a bound on recursive templates stops them: {:#?}",
        analysis.diagnostics
    );
    assert!(start.elapsed().as_secs() < 30, "took {:?}", start.elapsed());
}

/// Found by the mechanics target's 10-minute run at `f2a78de` (1 s bound, optimised build): a
/// function-like macro whose body names its parameter twice, called inside its own unclosed
/// argument lists a dozen times, doubled at each call: 3 KB of model made a 1.6 MB unit in one
/// use, about a second of analysis. A use was charged its arguments once, not once for each
/// time the body names the parameter, so its budget never saw the doubling.
#[test]
fn a_macro_that_doubles_its_argument_in_nested_calls_is_stopped() {
    let start = std::time::Instant::now();
    let analysis = analyze_kept_input("doubling_macro_arguments_unterminated.bin");
    assert!(
        analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "expansion-limit"),
        "the use's budget stops the doubling: {:?}",
        analysis
            .diagnostics
            .iter()
            .map(|d| d.code)
            .collect::<Vec<_>>()
    );
    assert!(
        analysis.unit.text.len() < 1_000_000,
        "the unit is {} bytes",
        analysis.unit.text.len()
    );
    assert!(start.elapsed().as_secs() < 30, "took {:?}", start.elapsed());
}

/// The preprocess target's input that took 1.8 s (`instances_include_files_of_more_instances.bin`):
/// a garbled class template whose instances nest at the end of each other's bodies, each body
/// including files that make more instances. The bound on instances inside their own instances
/// followed only the chain of expansions, which a file's tokens do not carry, so the instances
/// in the included files went uncounted: 13,855 includes and a 1.3 MB unit before the unit's
/// cap. The bound now also sees a body being read below the file.
#[test]
fn instances_in_files_their_bodies_include_count_against_the_recursion_bound() {
    let analysis = analyze_kept_input("instances_include_files_of_more_instances.bin");
    assert!(
        analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "expansion-limit"
                && d.message
                    .contains("inside its own instances more than 100 times")),
        "the recursion bound stops it: {:?}",
        analysis
            .diagnostics
            .iter()
            .map(|d| d.code)
            .collect::<Vec<_>>()
    );
    assert!(
        analysis.unit.includes.len() < 5_000,
        "{} includes",
        analysis.unit.includes.len()
    );
    assert!(
        analysis.unit.text.len() < 500_000,
        "the unit is {} bytes",
        analysis.unit.text.len()
    );
}

/// The preprocess target's input that took 1.3 s for 1 KB
/// (`instance_inside_its_own_unclosed_arguments.bin`): instances of a template written inside
/// the unclosed arguments of instances of the same template, each level's argument holding
/// the outer argument twice, 2 million tokens after 20 levels. An argument now expands to at
/// most 10,000 tokens.
#[test]
fn an_argument_that_doubles_inside_nested_instances_is_stopped() {
    let start = std::time::Instant::now();
    let analysis = analyze_kept_input("instance_inside_its_own_unclosed_arguments.bin");
    assert!(
        analysis
            .diagnostics
            .iter()
            .any(|d| d.code == "expansion-limit"
                && d.message.contains("expands to more than 10000 tokens")),
        "the argument bound stops it: {:?}",
        analysis
            .diagnostics
            .iter()
            .map(|d| d.code)
            .collect::<Vec<_>>()
    );
    assert!(start.elapsed().as_secs() < 30, "took {:?}", start.elapsed());
}

/// The preprocess target's input that took 3 s to analyse
/// (`recursive_instances_each_including_many_files.bin`): a hundred instances of a template
/// inside its own instances, each body including some eighty files, made a 1.3 MB unit with
/// 22,000 preprocessor errors. The tokens such instances bring are now bounded (20,000).
#[test]
fn recursive_instances_that_include_many_files_are_stopped_by_their_tokens() {
    let analysis = analyze_kept_input("recursive_instances_each_including_many_files.bin");
    assert!(
        analysis.unit.text.len() < 400_000,
        "the unit is {} bytes",
        analysis.unit.text.len()
    );
}

/// The front-end target's input that took over a second (`recursive_instances_nested_at_their_bodies_end.bin`):
/// a chain of instances of a template inside its own instances, each at its body's end, so
/// that every level's body reached the unit once more (110,000 tokens from 2 KB) after the
/// recursion's token bound had stopped new instances. The bodies still being read are now cut
/// off at the bound.
#[test]
fn a_chain_of_recursive_instances_is_cut_off_at_the_token_bound() {
    let analysis = analyze_kept_input("recursive_instances_nested_at_their_bodies_end.bin");
    assert!(
        analysis.unit.text.len() < 150_000,
        "the unit is {} bytes",
        analysis.unit.text.len()
    );
}
