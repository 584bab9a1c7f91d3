//! `AnyInputFile` on models written for these tests: the table an `AnyOutputFile` writes read
//! back as the members AnyMoCap's inverse dynamics reads (`TFile`, `TFileNumRead`,
//! `TFileIsMonotoneIncreasing`, `T`, `Data`), the defaults `T0` and `Data0` when the file is
//! missing or not wanted, the search beside the main file, and a missing or malformed file as
//! a diagnostic at the `FileName` with the data file and its line.

use engine::analysis::{Analysis, AnalysisOptions, analyze};
use engine::diagnostics::Severity;
use engine::eval::{Evaluator, Value};
use engine::mech;
use engine::source::MemoryFiles;

/// A joint-angle file as AnyMoCap's `JointAngleOutputs` has AnyBody write it: every header
/// section off, `SepSign = ","`, each number as ` %22.15e`.
const ANGLES: &str = "Main.Studies.MarkerTracking.t,Main.Studies.MarkerTracking.Out.Hip,Main.Studies.MarkerTracking.Out.Knee
  0.000000000000000e+00,  1.000000000000000e-01, -2.500000000000000e-01
  5.000000000000000e-01,  2.000000000000000e-01, -5.000000000000000e-01
  1.000000000000000e+00,  4.000000000000000e-01, -1.000000000000000e+00
";

/// An `AnyInputFile` as `Tools/AnyMocap/InterpolateJointAngleData.any` writes one (its members
/// and the interpolation that reads them), with `extra` in its body.
fn reader(file: &str, extra: &str) -> String {
    format!(
        r#"Main = {{
  AnyVector tArray = {{0.0, 0.25, 0.5, 0.75, 1.0}};
  AnyFunInterpol InterpolatedData = {{
    Type = PiecewiseLinear;
    T = .FileReader.T;
    Data = .FileReader.Data;
  }};
  AnyInputFile FileReader = {{
    FileName = "{file}";
    AnyInt Length0 = NumElemOf(.tArray);
    T0 = .tArray;
    Data0 = zeros(2, Length0);
    AnyInt ValidData = andfun(gtfun(TFileNumRead, 0), bool(TFileIsMonotoneIncreasing));
    AlwaysUseData0 ??= not(ValidData);
    FileErrorContinueOnOff = On;
    SuppressWarningsOnOff = On;
{extra}  }};
  AnyVar HalfWay = InterpolatedData(0.75)[1];
}};
"#
    )
}

fn analysis(files: &[(&str, &str)]) -> Analysis {
    let mut memory = MemoryFiles::new();
    for (path, text) in files {
        memory.insert(path, text);
    }
    analyze(&memory, files[0].0, &AnalysisOptions::default())
}

fn value(analysis: &Analysis, path: &str) -> Value {
    let catalog = engine::catalog::catalog();
    let id = mech::find_object(&analysis.model, catalog, path).expect(path);
    Evaluator::new(&analysis.model, catalog).object_value(id)
}

fn numbers(analysis: &Analysis, path: &str) -> Vec<f64> {
    match value(analysis, path) {
        Value::Array(items) => items
            .iter()
            .map(|item| item.as_number().expect("a number"))
            .collect(),
        other => vec![
            other
                .as_number()
                .unwrap_or_else(|| panic!("{path}: {other:?}")),
        ],
    }
}

fn matrix(analysis: &Analysis, path: &str) -> Vec<Vec<f64>> {
    let Value::Array(rows) = value(analysis, path) else {
        panic!("{path} is no matrix");
    };
    rows.iter()
        .map(|row| match row {
            Value::Array(items) => items
                .iter()
                .map(|item| item.as_number().expect("a number"))
                .collect(),
            other => panic!("{path}: a row {other:?}"),
        })
        .collect()
}

#[test]
fn the_table_an_output_file_writes_gives_the_members_anymocap_reads() {
    let analysis = analysis(&[
        ("/m/main.any", &reader("Output/angles.txt", "")),
        ("/m/Output/angles.txt", ANGLES),
    ]);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    assert_eq!(numbers(&analysis, "Main.FileReader.TFile"), [0.0, 0.5, 1.0]);
    assert_eq!(numbers(&analysis, "Main.FileReader.TFileNumRead"), [3.0]);
    assert_eq!(
        numbers(&analysis, "Main.FileReader.TFileIsMonotoneIncreasing"),
        [1.0]
    );
    assert_eq!(numbers(&analysis, "Main.FileReader.T"), [0.0, 0.5, 1.0]);
    assert_eq!(
        matrix(&analysis, "Main.FileReader.Data"),
        [vec![0.1, 0.2, 0.4], vec![-0.25, -0.5, -1.0]]
    );
    // The interpolation of the file's knee column halfway between its last two rows.
    assert_eq!(numbers(&analysis, "Main.HalfWay"), [-0.75]);
}

#[test]
fn always_use_data0_and_a_file_without_rows_give_the_defaults() {
    let forced = analysis(&[
        (
            "/m/main.any",
            &reader("angles.txt", "")
                .replace("AlwaysUseData0 ??= not(ValidData);", "AlwaysUseData0 = On;"),
        ),
        ("/m/angles.txt", ANGLES),
    ]);
    assert_eq!(forced.error_count(), 0, "{:#?}", forced.diagnostics);
    assert_eq!(
        numbers(&forced, "Main.FileReader.T"),
        [0.0, 0.25, 0.5, 0.75, 1.0]
    );
    assert_eq!(
        matrix(&forced, "Main.FileReader.Data"),
        vec![vec![0.0; 5]; 2]
    );
    // The file is still read: AnyMoCap compares its times with the study's.
    assert_eq!(numbers(&forced, "Main.FileReader.TFileNumRead"), [3.0]);

    let header_only = analysis(&[
        ("/m/main.any", &reader("angles.txt", "")),
        ("/m/angles.txt", "Main.Study.t,Main.Study.Out.Hip\n"),
    ]);
    assert_eq!(
        header_only.error_count(),
        0,
        "{:#?}",
        header_only.diagnostics
    );
    assert_eq!(numbers(&header_only, "Main.FileReader.TFileNumRead"), [0.0]);
    assert_eq!(numbers(&header_only, "Main.FileReader.ValidData"), [0.0]);
    assert_eq!(numbers(&header_only, "Main.FileReader.T").len(), 5);
}

#[test]
fn times_that_do_not_increase_make_the_data_invalid_for_anymocap() {
    let shuffled = ANGLES.replace("  5.000000000000000e-01,", "  1.500000000000000e+00,");
    let analysis = analysis(&[
        ("/m/main.any", &reader("angles.txt", "")),
        ("/m/angles.txt", &shuffled),
    ]);
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    assert_eq!(
        numbers(&analysis, "Main.FileReader.TFileIsMonotoneIncreasing"),
        [0.0]
    );
    // AnyMoCap's own test then takes the defaults.
    assert_eq!(numbers(&analysis, "Main.FileReader.T").len(), 5);
}

#[test]
fn a_file_is_looked_for_beside_the_including_file_then_beside_the_main_file() {
    let body = reader("angles.txt", "");
    let included = body
        .strip_prefix("Main = {\n")
        .and_then(|rest| rest.strip_suffix("};\n"))
        .expect("a Main body");
    let main = "Main = {\n#include \"Model/reader.any\"\n};\n";
    let beside_main = analysis(&[
        ("/m/main.any", main),
        ("/m/Model/reader.any", included),
        ("/m/angles.txt", ANGLES),
    ]);
    assert_eq!(
        beside_main.error_count(),
        0,
        "{:#?}",
        beside_main.diagnostics
    );
    assert_eq!(numbers(&beside_main, "Main.FileReader.TFileNumRead"), [3.0]);
    // The file beside the including file comes first.
    let beside_include = analysis(&[
        ("/m/main.any", main),
        ("/m/Model/reader.any", included),
        ("/m/angles.txt", "t,a,b\n0,0,0\n"),
        ("/m/Model/angles.txt", ANGLES),
    ]);
    assert_eq!(
        numbers(&beside_include, "Main.FileReader.TFileNumRead"),
        [3.0]
    );
}

#[test]
fn a_missing_file_is_an_error_unless_the_model_tolerates_it() {
    let strict = reader("Output/missing.txt", "").replace(
        "    FileErrorContinueOnOff = On;\n    SuppressWarningsOnOff = On;\n",
        "",
    );
    let failed = analysis(&[("/m/main.any", &strict)]);
    let errors: Vec<_> = failed
        .diagnostics
        .iter()
        .filter(|d| d.severity == Severity::Error)
        .collect();
    assert_eq!(errors.len(), 1, "{:#?}", failed.diagnostics);
    assert_eq!(errors[0].code, "data-file-not-found");
    assert!(
        errors[0]
            .message
            .contains("cannot open the data file /m/Output/missing.txt"),
        "{}",
        errors[0].message
    );
    let line = failed.unit.files[errors[0].file.0 as usize].text[..errors[0].range.start]
        .lines()
        .count();
    assert_eq!(line, 9, "the FileName line");

    let tolerated = analysis(&[("/m/main.any", &reader("Output/missing.txt", ""))]);
    assert!(
        tolerated.diagnostics.is_empty(),
        "{:#?}",
        tolerated.diagnostics
    );
    assert_eq!(numbers(&tolerated, "Main.FileReader.TFileNumRead"), [0.0]);
    assert_eq!(numbers(&tolerated, "Main.FileReader.T").len(), 5);
    assert_eq!(numbers(&tolerated, "Main.HalfWay"), [0.0]);

    let warned = reader("Output/missing.txt", "").replace("    SuppressWarningsOnOff = On;\n", "");
    let warned = analysis(&[("/m/main.any", &warned)]);
    let [warning] = warned.diagnostics.as_slice() else {
        panic!("one warning: {:#?}", warned.diagnostics);
    };
    assert_eq!(warning.severity, Severity::Warning);
    assert!(
        warning.message.ends_with("T0 and Data0 are used"),
        "{}",
        warning.message
    );
}

#[test]
fn a_malformed_file_is_an_error_naming_the_file_and_its_line() {
    for (text, line, what) in [
        (
            ANGLES.replace("-5.000000000000000e-01", "-5.0e-01x"),
            3,
            "'-5.0e-01x' is not a number",
        ),
        (
            ANGLES.replace(", -1.000000000000000e+00", ""),
            4,
            "1 values where the first row has 2",
        ),
    ] {
        let analysis = analysis(&[
            ("/m/main.any", &reader("angles.txt", "")),
            ("/m/angles.txt", &text),
        ]);
        let [error] = analysis.diagnostics.as_slice() else {
            panic!("one error: {:#?}", analysis.diagnostics);
        };
        assert_eq!(error.code, "data-file-malformed");
        assert!(
            error
                .message
                .contains(&format!("/m/angles.txt({line}) : {what}")),
            "{}",
            error.message
        );
    }
}
