//! `lsp-check --syntax-only` end to end: the real binary on the bundled example and on small
//! fixtures written inline to temporary directories. Exit status, file:line positions and the
//! JSON shape of `docs/contracts.md` §2 are the contract under test.

use std::fs;
use std::path::Path;

use anyscript_tests::{run_lsp_check, workspace_root};
use serde_json::Value;

/// A fixture with one syntax error, on line 3 (an operator with no right operand).
const BROKEN: &str =
    "Main = {\n  AnyVar ok = 1.0;\n  AnyVar bad = 2.0 * ;\n  AnyVar fine = 3.0;\n};\n";

fn write(dir: &Path, name: &str, text: impl AsRef<[u8]>) {
    fs::write(dir.join(name), text).expect("fixture can be written");
}

/// The summary: the last line of the human format.
fn summary(stdout: &str) -> &str {
    stdout.lines().last().unwrap_or_default()
}

fn json(stdout: &str) -> Value {
    serde_json::from_str(stdout).unwrap_or_else(|error| panic!("not JSON ({error}):\n{stdout}"))
}

fn any_files_under(dir: &Path) -> usize {
    fs::read_dir(dir)
        .expect("directory can be read")
        .map(|entry| entry.expect("entry").path())
        .map(|path| {
            if path.is_dir() {
                any_files_under(&path)
            } else {
                usize::from(
                    path.extension()
                        .is_some_and(|ext| ext.eq_ignore_ascii_case("any")),
                )
            }
        })
        .sum()
}

#[test]
fn bundled_example_is_clean_in_json() {
    let root = workspace_root();
    let run = run_lsp_check(
        &root,
        ["--syntax-only", "--format", "json", "examples/arm2d"],
    );
    assert_eq!(run.code, Some(0), "{run:?}");
    let output = json(&run.stdout);
    assert_eq!(output["diagnostics"], Value::Array(Vec::new()), "{run:?}");
    let files = any_files_under(&root.join("examples/arm2d"));
    assert!(
        files >= 2,
        "the example has a main file and an included file"
    );
    assert_eq!(output["summary"]["files"], files);
    assert_eq!(output["summary"]["errors"], 0);
    assert_eq!(output["summary"]["warnings"], 0);
}

#[test]
fn bundled_example_human_summary() {
    let root = workspace_root();
    let run = run_lsp_check(&root, ["--syntax-only", "examples/arm2d/Arm2D.main.any"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert_eq!(run.stdout.lines().count(), 1, "{run:?}");
    let summary = summary(&run.stdout);
    assert!(
        summary.starts_with("parsed 1 files (1 clean, 0 with errors), "),
        "{run:?}"
    );
    assert!(summary.contains(" MB/s"), "{run:?}");
}

#[test]
fn broken_file_reports_its_line_in_every_format() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write(dir.path(), "broken.any", BROKEN);

    let human = run_lsp_check(dir.path(), ["--syntax-only", "broken.any"]);
    assert_eq!(human.code, Some(1), "{human:?}");
    let first = human.stdout.lines().next().unwrap_or_default();
    assert!(first.starts_with("broken.any:3:"), "{human:?}");
    assert!(first.contains(": error[syntax]: "), "{human:?}");
    // The excerpt shows the offending line with its number.
    assert!(
        human.stdout.contains("3 |   AnyVar bad = 2.0 * ;"),
        "{}",
        human.stdout
    );
    assert!(
        human
            .stdout
            .contains("parsed 1 files (0 clean, 1 with errors)"),
        "{}",
        human.stdout
    );

    let run = run_lsp_check(
        dir.path(),
        ["--syntax-only", "--format", "json", "broken.any"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    let output = json(&run.stdout);
    let diagnostics = output["diagnostics"]
        .as_array()
        .expect("diagnostics is an array");
    assert!(!diagnostics.is_empty(), "{run:?}");
    let first = &diagnostics[0];
    assert_eq!(first["file"], "broken.any");
    assert_eq!(first["line"], 3);
    assert_eq!(first["severity"], "error");
    assert_eq!(first["code"], "syntax-error");
    assert_eq!(first["related"], Value::Array(Vec::new()));
    for key in ["column", "end_line", "end_column"] {
        assert!(
            first[key].as_u64().is_some_and(|n| n >= 1),
            "{key}: {first}"
        );
    }
    assert!(first["message"].as_str().is_some_and(|m| !m.is_empty()));
    assert_eq!(output["summary"]["files"], 1);
    assert_eq!(output["summary"]["errors"], diagnostics.len());

    let run = run_lsp_check(
        dir.path(),
        ["--syntax-only", "--format", "github", "broken.any"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(
        run.stdout
            .starts_with("::error file=broken.any,line=3,col="),
        "{run:?}"
    );
}

#[test]
fn directory_means_every_any_file_under_it() {
    let dir = tempfile::tempdir().expect("temporary directory");
    fs::create_dir(dir.path().join("sub")).expect("mkdir");
    write(dir.path(), "a.any", "AnyVar a = 1;\n");
    write(dir.path(), "sub/b.main.any", "Main = { AnyVar b = 2; };\n");
    write(dir.path(), "notes.txt", "not AnyScript at all {{{\n");
    let run = run_lsp_check(dir.path(), ["--syntax-only", "--format", "json", "."]);
    assert_eq!(run.code, Some(0), "{run:?}");
    assert_eq!(json(&run.stdout)["summary"]["files"], 2);
}

#[test]
fn encodings_and_line_ends_are_accepted() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write(
        dir.path(),
        "bom.any",
        b"\xEF\xBB\xBFMain = {\r\n  AnyVar x = 1;\r\n};\r\n",
    );
    // A Latin-1 byte (0xE6, `ae`) in a comment: not UTF-8.
    write(dir.path(), "latin1.any", b"// Lars \xE6\nAnyVar y = 2;\n");
    let run = run_lsp_check(dir.path(), ["--syntax-only", "bom.any", "latin1.any"]);
    assert_eq!(run.code, Some(0), "{run:?}");

    // A CRLF file with an error: the line number is right, and no `\r` leaks into the output.
    write(dir.path(), "crlf.any", BROKEN.replace('\n', "\r\n"));
    let run = run_lsp_check(dir.path(), ["--syntax-only", "crlf.any"]);
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(run.stdout.starts_with("crlf.any:3:"), "{run:?}");
    assert!(!run.stdout.contains('\r'), "{:?}", run.stdout);
}

#[test]
fn expect_errors_files_are_skipped_unless_asked() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write(
        dir.path(),
        "invalid.any",
        format!("//expect_errors = ['on purpose']\n{BROKEN}"),
    );

    let run = run_lsp_check(dir.path(), ["--syntax-only", "invalid.any"]);
    assert_eq!(run.code, Some(0), "{run:?}");
    let summary = summary(&run.stdout);
    assert!(summary.starts_with("parsed 0 files"), "{run:?}");
    assert!(
        summary.ends_with("; skipped 1 files marked //expect_errors"),
        "{run:?}"
    );

    let run = run_lsp_check(
        dir.path(),
        ["--syntax-only", "--include-expect-errors", "invalid.any"],
    );
    assert_eq!(run.code, Some(1), "{run:?}");
    assert!(run.stdout.starts_with("invalid.any:4:"), "{run:?}");
}

#[test]
fn known_unparsable_files_are_counted_not_reported() {
    let dir = tempfile::tempdir().expect("temporary directory");
    fs::create_dir(dir.path().join("models")).expect("mkdir");
    write(dir.path(), "models/broken.any", BROKEN);
    write(dir.path(), "models/stale.any", "AnyVar fixed = 1;\n");
    write(
        dir.path(),
        "KNOWN.md",
        "# Known\n\n- `models/broken.any` (operator without operand)\n- `models/stale.any`\n",
    );
    let run = run_lsp_check(
        dir.path(),
        ["--syntax-only", "--known-unparsable", "KNOWN.md", "models"],
    );
    assert_eq!(run.code, Some(0), "{run:?}");
    assert!(
        summary(&run.stdout)
            .starts_with("parsed 2 files (1 clean, 0 with errors, 1 known unparsable)"),
        "{run:?}"
    );
    assert!(run.stdout.contains("parse cleanly now"), "{run:?}");
    assert!(!run.stdout.contains("error[syntax]"), "{run:?}");
}

#[test]
fn missing_path_is_an_io_error() {
    let dir = tempfile::tempdir().expect("temporary directory");
    let run = run_lsp_check(dir.path(), ["--syntax-only", "no-such-file.any"]);
    assert_eq!(run.code, Some(2), "{run:?}");
    assert!(run.stderr.contains("no-such-file.any"), "{run:?}");

    let run = run_lsp_check(
        dir.path(),
        ["--syntax-only", "--known-unparsable", "nope.md", "."],
    );
    assert_eq!(run.code, Some(2), "{run:?}");
}

#[test]
fn usage_errors_exit_2() {
    let dir = tempfile::tempdir().expect("temporary directory");
    write(dir.path(), "a.any", "AnyVar a = 1;\n");

    // A path that does not exist is named on stderr.
    let run = run_lsp_check(dir.path(), ["missing.any"]);
    assert_eq!(run.code, Some(2), "{run:?}");
    assert!(run.stderr.contains("missing.any"), "{run:?}");

    let run = run_lsp_check(dir.path(), ["--syntax-only", "--format", "yaml", "a.any"]);
    assert_eq!(run.code, Some(2), "{run:?}");

    let run = run_lsp_check(dir.path(), ["--syntax-only"]);
    assert_eq!(run.code, Some(2), "{run:?}");
}
