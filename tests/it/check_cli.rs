//! `lsp-check` (the full check) end to end: the real binary on small models written inline to
//! temporary directories. Exit status, positions, the JSON shape of `docs/contracts.md` §2, the other
//! formats, `-D`, `-p`, directories and AnyPyTools test headers are the contract under test.
//! The human and JSON outputs are insta snapshots; paths in them are relative to the fixture
//! directory, which is the current directory of each run.

use std::fs;
use std::path::Path;

use anyscript_tests::{Run, run_lsp_check};
use serde_json::Value;

/// A model that loads cleanly.
const CLEAN: &str = "\
Main = {
  AnyFolder Segs = {
    AnyRefNode Node = { sRel = {0, 0, 0}; };
  };
  AnyFolder Model = {
    AnyRefNode &Good = Main.Segs.Node;
  };
};
";

/// The same model with a reference to a node that does not exist (line 7).
const UNRESOLVED: &str = "\
Main = {
  AnyFolder Segs = {
    AnyRefNode Node = { sRel = {0, 0, 0}; };
  };
  AnyFolder Model = {
    AnyRefNode &Good = Main.Segs.Node;
    AnyRefNode &n = ..Segs.Missing;
  };
};
";

fn fixture(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temporary directory");
    for (name, text) in files {
        let path = dir.path().join(name);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).expect("fixture directory");
        }
        fs::write(path, text).expect("fixture can be written");
    }
    dir
}

fn json(run: &Run) -> Value {
    serde_json::from_str(&run.stdout).unwrap_or_else(|error| panic!("not JSON ({error}):\n{run:?}"))
}

fn check(dir: &Path, args: &[&str]) -> Run {
    run_lsp_check(dir, args)
}

#[test]
fn clean_model_exits_zero_in_every_format() {
    let dir = fixture(&[("Clean.main.any", CLEAN)]);
    for format in ["human", "json", "github", "sarif", "anybody"] {
        let run = check(dir.path(), &["--format", format, "Clean.main.any"]);
        assert_eq!(run.code, Some(0), "{format}: {run:?}");
    }
    let run = check(dir.path(), &["Clean.main.any"]);
    assert_eq!(
        run.stdout, "0 errors, 0 warnings in 1 models (1 files)\n",
        "{run:?}"
    );
    let output = json(&check(dir.path(), &["--format", "json", "Clean.main.any"]));
    assert_eq!(output["diagnostics"], Value::Array(Vec::new()));
    assert_eq!(output["summary"]["files"], 1);
    assert_eq!(output["summary"]["errors"], 0);
    assert_eq!(output["summary"]["warnings"], 0);
}

#[test]
fn unresolved_reference_in_human_format() {
    let dir = fixture(&[("Model.main.any", UNRESOLVED)]);
    let run = check(dir.path(), &["Model.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(run.stdout.contains("error[unresolved-object]: "), "{run:?}");
    assert!(run.stdout.contains(" --> Model.main.any:7:"), "{run:?}");
    assert!(
        run.stdout
            .contains("7 |     AnyRefNode &n = ..Segs.Missing;"),
        "{run:?}"
    );
    assert!(
        run.stdout
            .ends_with("1 errors, 0 warnings in 1 models (1 files)\n"),
        "{run:?}"
    );
    insta::assert_snapshot!("unresolved_human", run.stdout);
}

#[test]
fn unresolved_reference_in_json_format() {
    let dir = fixture(&[("Model.main.any", UNRESOLVED)]);
    let run = check(dir.path(), &["--format", "json", "Model.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    let output = json(&run);
    let diagnostics = output["diagnostics"].as_array().expect("an array");
    assert_eq!(diagnostics.len(), 1, "{run:?}");
    let first = &diagnostics[0];
    assert_eq!(first["file"], "Model.main.any");
    assert_eq!(first["line"], 7);
    assert_eq!(first["end_line"], 7);
    let column = first["column"].as_u64().expect("column");
    let end_column = first["end_column"].as_u64().expect("end_column");
    // The range lies inside `..Segs.Missing` (columns 21 to 35, 1-based, end exclusive).
    assert!((21..35).contains(&column), "{first}");
    assert!(end_column > column && end_column <= 35, "{first}");
    assert_eq!(first["severity"], "error");
    assert_eq!(first["code"], "unresolved-object");
    assert!(
        first["message"]
            .as_str()
            .is_some_and(|message| message.contains("Unresolved object")),
        "{first}"
    );
    assert_eq!(first["related"], Value::Array(Vec::new()));
    assert_eq!(output["summary"]["files"], 1);
    assert_eq!(output["summary"]["errors"], 1);
    assert_eq!(output["summary"]["warnings"], 0);
    // The exact output, field order included.
    insta::assert_snapshot!("unresolved_json", run.stdout);
}

#[test]
fn unresolved_reference_in_github_format() {
    let dir = fixture(&[("Model.main.any", UNRESOLVED)]);
    let run = check(dir.path(), &["--format", "github", "Model.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{run:?}");
    assert!(
        lines[0].starts_with("::error file=Model.main.any,line=7,col="),
        "{run:?}"
    );
    assert!(lines[0].contains(",endLine=7,endColumn="), "{run:?}");
    assert!(lines[0].contains(",title=unresolved-object::"), "{run:?}");
    assert!(lines[0].ends_with("Unresolved object."), "{run:?}");
    assert!(run.stderr.contains("1 errors, 0 warnings"), "{run:?}");
}

#[test]
fn unresolved_reference_in_sarif_format() {
    let dir = fixture(&[("Model.main.any", UNRESOLVED)]);
    let run = check(dir.path(), &["--format", "sarif", "Model.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    let log = json(&run);
    assert_eq!(log["version"], "2.1.0");
    let sarif_run = &log["runs"][0];
    assert_eq!(sarif_run["tool"]["driver"]["name"], "lsp-check");
    assert_eq!(
        sarif_run["tool"]["driver"]["rules"][0]["id"],
        "unresolved-object"
    );
    let results = sarif_run["results"].as_array().expect("results");
    assert_eq!(results.len(), 1, "{run:?}");
    let result = &results[0];
    assert_eq!(result["ruleId"], "unresolved-object");
    assert_eq!(result["level"], "error");
    assert!(
        result["message"]["text"]
            .as_str()
            .is_some_and(|text| text.contains("Unresolved object")),
        "{result}"
    );
    let location = &result["locations"][0]["physicalLocation"];
    assert_eq!(location["artifactLocation"]["uri"], "Model.main.any");
    assert_eq!(location["artifactLocation"]["uriBaseId"], "SRCROOT");
    assert_eq!(location["region"]["startLine"], 7);
    assert_eq!(location["region"]["endLine"], 7);
    assert!(
        sarif_run["originalUriBaseIds"]["SRCROOT"]["uri"]
            .as_str()
            .is_some_and(|uri| uri.starts_with("file://") && uri.ends_with('/')),
        "{sarif_run}"
    );
}

#[test]
fn unresolved_reference_in_anybody_format() {
    let dir = fixture(&[("Model.main.any", UNRESOLVED)]);
    let run = check(dir.path(), &["--format", "anybody", "Model.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines.len(), 1, "{run:?}");
    assert!(
        lines[0].starts_with("ERROR(unresolved-object) : Model.main.any(7) : Main.Model.n : "),
        "{run:?}"
    );
    assert!(lines[0].ends_with("Unresolved object."), "{run:?}");
}

#[test]
fn missing_path_is_an_io_error_that_names_it() {
    let dir = fixture(&[]);
    for format in ["human", "json", "sarif"] {
        let run = check(dir.path(), &["--format", format, "no-such.main.any"]);
        assert_eq!(run.code, Some(2), "{run:?}");
        assert!(run.stderr.contains("no-such.main.any"), "{run:?}");
        assert!(run.stdout.is_empty(), "{run:?}");
    }
    let run = check(dir.path(), &["-p", "NO_EQUALS_SIGN", "x.main.any"]);
    assert_eq!(run.code, Some(2), "{run:?}");
}

#[test]
fn define_switches_a_branch_with_an_error() {
    let model = "\
Main = {
#ifdef WITH_BUG
  AnyVar Broken = missing_name;
#endif
  AnyVar Fine = 1;
};
";
    let dir = fixture(&[("Switch.main.any", model)]);
    let run = check(dir.path(), &["--format", "json", "Switch.main.any"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    let run = check(
        dir.path(),
        &["--format", "json", "-D", "WITH_BUG", "Switch.main.any"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    let output = json(&run);
    assert_eq!(output["diagnostics"][0]["line"], 3, "{run:?}");
    assert_eq!(output["diagnostics"][0]["code"], "unresolved-object");
    // A value is accepted too, and `--define` is the long form.
    let run = check(dir.path(), &["--define", "WITH_BUG=2", "Switch.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
}

#[test]
fn path_macro_provides_an_include_folder() {
    let dir = fixture(&[
        (
            "Uses.main.any",
            "Main = {\n  #include \"<MYLIB>/Lib.any\"\n  AnyVar Total = LibValue;\n};\n",
        ),
        ("library/Lib.any", "AnyVar LibValue = 2;\n"),
    ]);
    let run = check(dir.path(), &["--format", "json", "Uses.main.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    let output = json(&run);
    let codes: Vec<&str> = output["diagnostics"]
        .as_array()
        .expect("array")
        .iter()
        .filter_map(|d| d["code"].as_str())
        .collect();
    assert!(
        codes
            .iter()
            .any(|code| matches!(*code, "include-not-found" | "unknown-path-macro")),
        "{run:?}"
    );

    let run = check(
        dir.path(),
        &["--format", "json", "-p", "MYLIB=library", "Uses.main.any"],
    );
    assert_eq!(run.code, Some(0), "{run:?}");
    assert_eq!(json(&run)["summary"]["files"], 2, "{run:?}");
}

#[test]
fn directory_checks_every_main_file_and_merges_shared_findings() {
    let shared = "AnyVar Shared = not_there;\n";
    let dir = fixture(&[
        (
            "models/A.main.any",
            "Main = {\n  #include \"Shared.any\"\n};\n",
        ),
        (
            "models/sub/B.Main.any",
            "Main = {\n  #include \"../Shared.any\"\n};\n",
        ),
        ("models/Shared.any", shared),
        ("models/NotAMain.any", "this is not even AnyScript {{{\n"),
    ]);
    let run = check(dir.path(), &["--format", "json", "models"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    let output = json(&run);
    let diagnostics = output["diagnostics"].as_array().expect("array");
    // Both models report the error in the shared file: it appears once.
    assert_eq!(diagnostics.len(), 1, "{run:?}");
    assert_eq!(diagnostics[0]["file"], "models/Shared.any");
    assert_eq!(output["summary"]["files"], 3, "{run:?}");

    let run = check(dir.path(), &["models"]);
    assert!(
        run.stdout
            .ends_with("1 errors, 0 warnings in 2 models (3 files)\n"),
        "{run:?}"
    );
}

#[test]
fn test_header_expected_error_passes() {
    let test = "\
//expect_errors = ['missing_name : unresolved object']
Main = {
  AnyVar Broken = missing_name;
};
";
    let dir = fixture(&[("test_expected.any", test)]);
    let run = check(dir.path(), &["test_expected.any"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert!(
        run.stdout.ends_with(
            "0 errors, 0 warnings in 1 models (1 files); 1 test runs: 1 passed, 0 failed\n"
        ),
        "{run:?}"
    );
}

#[test]
fn test_header_expected_error_missing_fails() {
    let test = "\
//define = [{'WITH_BUG': 1}, {'WITH_BUG': 0}]
//expect_errors = ['missing_name']
Main = {
#if WITH_BUG
  AnyVar Broken = missing_name;
#endif
};
";
    let dir = fixture(&[("test_combinations.any", test)]);
    let run = check(dir.path(), &["--format", "json", "test_combinations.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    let output = json(&run);
    let diagnostics = output["diagnostics"].as_array().expect("array");
    assert_eq!(diagnostics.len(), 1, "{run:?}");
    let missing = &diagnostics[0];
    assert_eq!(missing["code"], "expected-error-not-found");
    assert_eq!(missing["file"], "test_combinations.any");
    assert_eq!(missing["line"], 2);
    assert_eq!(missing["related"][0]["line"], 1);
    assert_eq!(
        missing["related"][0]["message"],
        "with -D WITH_BUG=0 (combination 2 of 2)"
    );

    let run = check(dir.path(), &["test_combinations.any"]);
    assert!(
        run.stdout.ends_with("; 2 test runs: 1 passed, 1 failed\n"),
        "{run:?}"
    );
    let failed: Vec<&str> = run
        .stdout
        .lines()
        .filter(|line| line.starts_with("test run failed: "))
        .collect();
    assert_eq!(failed.len(), 1, "{run:?}");
    assert!(
        failed[0].ends_with("test_combinations.any with -D WITH_BUG=0"),
        "{run:?}"
    );
}

#[test]
fn test_header_ignored_errors_and_tests_flag() {
    let test = "\
//ignore_errors = ['MISSING_NAME']
Main = {
  AnyVar Broken = missing_name;
};
";
    let dir = fixture(&[
        ("suite/test_ignored.any", test),
        ("suite/Clean.main.any", CLEAN),
    ]);
    // A directory gives main files only, unless --tests is given.
    let run = check(dir.path(), &["suite"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert!(run.stdout.contains("in 1 models"), "{run:?}");
    let run = check(dir.path(), &["--tests", "suite"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert!(
        run.stdout.ends_with(
            "0 errors, 0 warnings in 2 models (2 files); 1 test runs: 1 passed, 0 failed\n"
        ),
        "{run:?}"
    );
    // Without its header the same model fails.
    fs::write(
        dir.path().join("suite/plain.any"),
        test.lines().skip(1).collect::<Vec<_>>().join("\n"),
    )
    .expect("write");
    let run = check(dir.path(), &["suite/plain.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
}

#[test]
fn syntax_only_also_renders_sarif_and_anybody() {
    let dir = fixture(&[(
        "broken.any",
        "Main = {\n  AnyVar ok = 1.0;\n  AnyVar bad = 2.0 * ;\n};\n",
    )]);
    let run = check(
        dir.path(),
        &["--syntax-only", "--format", "anybody", "broken.any"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(
        run.stdout
            .starts_with("ERROR(syntax-error) : broken.any(3) : Main : "),
        "{run:?}"
    );
    let run = check(
        dir.path(),
        &["--syntax-only", "--format", "sarif", "broken.any"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    let log = json(&run);
    assert_eq!(log["version"], "2.1.0");
    assert_eq!(
        log["runs"][0]["results"][0]["locations"][0]["physicalLocation"]["region"]["startLine"],
        3
    );
}

#[test]
fn a_study_with_too_few_constraints_gets_anybodys_load_warning() {
    let model = "\
Main = {
  AnyFixedRefFrame Ground = {};
  AnySeg Free = { Mass = 1; Jii = {0.1, 0.1, 0.1}; };
  AnyBodyStudy Study = {
    AnyFolder &Model = .Free;
  };
};
";
    let dir = fixture(&[("Free.main.any", model)]);
    let run = check(dir.path(), &["--format", "json", "Free.main.any"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    let output = json(&run);
    let diagnostics = output["diagnostics"].as_array().expect("array");
    assert_eq!(diagnostics.len(), 1, "{run:?}");
    assert_eq!(diagnostics[0]["code"], "kinematically-indeterminate");
    assert_eq!(diagnostics[0]["severity"], "warning");
    assert_eq!(diagnostics[0]["line"], 4);
    assert_eq!(
        diagnostics[0]["message"],
        "Model Warning: Study 'Main.Study' contains too few kinematic constraints to be kinematically determinate."
    );
}

#[test]
fn explain_prints_a_code_and_rejects_an_unknown_one() {
    let dir = fixture(&[]);
    let run = check(dir.path(), &["--explain", "unresolved-object"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert!(
        run.stdout.starts_with("unresolved-object (error;"),
        "{run:?}"
    );
    assert!(run.stdout.contains("Example:"), "{run:?}");
    let run = check(dir.path(), &["--explain", "no-such-code"]);
    assert_eq!(run.code, Some(2), "{run:?}");
    assert!(run.stderr.contains("no-such-code"), "{run:?}");
    assert!(run.stdout.is_empty(), "{run:?}");
}

/// A model with one warning (`implicit-folder`, line 3) and one error (`unresolved-object`,
/// line 4).
const WARNING_AND_ERROR: &str = "\
Main = {
  AnyFolder F = { AnyVar a = 1; };
  Settings = { AnyVar b = 2; };
  AnyVar c = F.Nothing;
};
";

/// `severity code line` of each diagnostic of a JSON run.
fn severities(run: &Run) -> Vec<String> {
    json(run)["diagnostics"]
        .as_array()
        .expect("an array")
        .iter()
        .map(|d| {
            format!(
                "{} {} {}",
                d["severity"].as_str().unwrap_or(""),
                d["code"].as_str().unwrap_or(""),
                d["line"]
            )
        })
        .collect()
}

#[test]
fn severity_flags_change_the_severity_and_the_exit_status() {
    let dir = fixture(&[("Model.main.any", WARNING_AND_ERROR)]);
    let as_is = check(dir.path(), &["--format", "json", "Model.main.any"]);
    assert_eq!(as_is.code, Some(1), "{as_is:?}");
    assert_eq!(
        severities(&as_is),
        ["warning implicit-folder 3", "error unresolved-object 4"]
    );

    // The error demoted: only a warning is left, the run passes.
    let warned = check(
        dir.path(),
        &[
            "--format",
            "json",
            "--warn",
            "unresolved-object",
            "Model.main.any",
        ],
    );
    assert_eq!(warned.code, Some(0), "{warned:?}");
    assert_eq!(
        severities(&warned),
        ["warning implicit-folder 3", "warning unresolved-object 4"]
    );
    assert_eq!(json(&warned)["summary"]["errors"], 0);
    assert_eq!(json(&warned)["summary"]["warnings"], 2);

    // Every warning an error, but the per-code flag after it keeps one a warning, and a comma
    // list ignores another.
    let strict = check(
        dir.path(),
        &[
            "--format",
            "json",
            "--warnings-as-errors",
            "--warn",
            "unresolved-object",
            "Model.main.any",
        ],
    );
    assert_eq!(strict.code, Some(1), "{strict:?}");
    assert_eq!(
        severities(&strict),
        ["error implicit-folder 3", "warning unresolved-object 4"]
    );
    let ignored = check(
        dir.path(),
        &[
            "--format",
            "json",
            "--ignore",
            "implicit-folder,unresolved-object",
            "Model.main.any",
        ],
    );
    assert_eq!(ignored.code, Some(0), "{ignored:?}");
    assert_eq!(severities(&ignored), Vec::<String>::new());

    // The last flag for a code wins.
    let last = check(
        dir.path(),
        &[
            "--format",
            "json",
            "--ignore",
            "implicit-folder",
            "--error",
            "implicit-folder",
            "--warn",
            "unresolved-object",
            "Model.main.any",
        ],
    );
    assert_eq!(last.code, Some(1), "{last:?}");
    assert_eq!(
        severities(&last),
        ["error implicit-folder 3", "warning unresolved-object 4"]
    );
    let last = check(
        dir.path(),
        &[
            "--format",
            "json",
            "--error",
            "implicit-folder",
            "--ignore",
            "implicit-folder",
            "Model.main.any",
        ],
    );
    assert_eq!(severities(&last), ["error unresolved-object 4"]);
}

#[test]
fn severity_flags_apply_to_every_format() {
    let dir = fixture(&[("Model.main.any", WARNING_AND_ERROR)]);
    let args = |format: &'static str| {
        [
            "--format",
            format,
            "--warnings-as-errors",
            "--ignore",
            "unresolved-object",
            "Model.main.any",
        ]
    };
    let human = check(dir.path(), &args("human"));
    assert_eq!(human.code, Some(1), "{human:?}");
    insta::assert_snapshot!("severity_flags_human", human.stdout);
    let sarif = check(dir.path(), &args("sarif"));
    assert_eq!(sarif.code, Some(1), "{sarif:?}");
    let log: Value = serde_json::from_str(&sarif.stdout).expect("SARIF is JSON");
    let levels: Vec<String> = log["runs"][0]["results"]
        .as_array()
        .expect("results")
        .iter()
        .map(|r| {
            format!(
                "{} {}",
                r["level"].as_str().unwrap_or(""),
                r["ruleId"].as_str().unwrap_or("")
            )
        })
        .collect();
    assert_eq!(levels, ["error implicit-folder"]);
    let github = check(dir.path(), &args("github"));
    assert!(github.stdout.starts_with("::error "), "{github:?}");
    assert!(!github.stdout.contains("unresolved-object"), "{github:?}");
    let anybody = check(dir.path(), &args("anybody"));
    assert!(
        anybody.stdout.starts_with("ERROR(implicit-folder)"),
        "{anybody:?}"
    );
    let broken = fixture(&[("Broken.any", "Main = { AnyVar a = ; };\n")]);
    let syntax = check(broken.path(), &["--syntax-only", "Broken.any"]);
    assert_eq!(syntax.code, Some(1), "{syntax:?}");
    let syntax = check(
        broken.path(),
        &[
            "--syntax-only",
            "--format",
            "json",
            "--warn",
            "syntax-error",
            "Broken.any",
        ],
    );
    assert_eq!(syntax.code, Some(0), "{syntax:?}");
    assert_eq!(json(&syntax)["diagnostics"][0]["severity"], "warning");
}

#[test]
fn an_unknown_code_in_a_severity_flag_is_refused_with_close_ones() {
    let dir = fixture(&[("Model.main.any", WARNING_AND_ERROR)]);
    let run = check(dir.path(), &["--error", "posible-typo", "Model.main.any"]);
    assert_eq!(run.code, Some(2), "{run:?}");
    assert_eq!(run.stdout, "");
    insta::assert_snapshot!("severity_flags_unknown_code", run.stderr);
    let run = check(
        dir.path(),
        &[
            "--ignore",
            "implicit-folder,unresolved-objects",
            "Model.main.any",
        ],
    );
    assert_eq!(run.code, Some(2), "{run:?}");
    assert!(run.stderr.contains("'unresolved-object'"), "{run:?}");
}

/// AnyMoCap's check that a marker is in the C3D file: an `AnyMessage` of type `MSG_Error`
/// raised at load time when the file's `PointLabels` lack the label. The C3D file beside the
/// model holds the markers `Tip` and `Mid`.
#[test]
fn a_marker_the_c3d_file_lacks_stops_the_load_with_the_models_message() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let model = anyscript_tests::mocap::write_mocap_model(dir.path());
    let text = fs::read_to_string(&model).expect("the model");
    let checking = |label: &str| {
        let message = format!(
            "Main = {{\n  AnyMessage MarkerExists = {{\n    \
             TriggerPreProcess = not(sum(eqfun(Main.Model.C3D.PointLabels, \"{label}\")));\n    \
             Type = MSG_Error;\n    \
             Message = \"Marker: \" + strquote(\"{label}\") + \" does not exist in the c3d file\";\n  }};"
        );
        fs::write(&model, text.replacen("Main = {", &message, 1)).expect("the model is written");
        check(
            dir.path(),
            &[model.as_os_str().to_str().expect("a UTF-8 path")],
        )
    };
    let present = checking("Tip");
    assert_eq!(present.code, Some(0), "{present:?}");
    let missing = checking("Knee");
    assert_eq!(missing.code, Some(1), "{missing:?}");
    assert!(
        missing.stdout.contains(
            "error[fatal-message]: Main.MarkerExists : Marker: \"Knee\" does not exist in the c3d file"
        ),
        "{missing:?}"
    );
}
