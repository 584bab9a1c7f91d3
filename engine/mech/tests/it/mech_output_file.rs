//! `AnyOutputFile` (`anyscript_mech::output_file`) on the arm of `tests/fixtures/mech/arm2d.any`:
//! the file's path, its column names, and numbers that read back as the run's series; and
//! the mistakes a user makes (a pattern that finds nothing, a pointer to no output) as
//! warnings at the file object, with the rest of the file still written.

use anyscript_mech::output_file::{OutputFiles, output_files};
use anyscript_mech::{Operation, RunResult};
use anyscript_model::analysis::Analysis;

use crate::common;

const ARM: &str = include_str!("../../../../tests/fixtures/mech/arm2d.any");

fn with_files(files: &str) -> String {
    ARM.replace("    nStep = 11;\n", &format!("    nStep = 11;\n{files}"))
}

/// The inverse dynamics of the arm `text`, which must load without errors and run to its end.
fn run(text: &str) -> (Analysis, RunResult) {
    let analysis = common::loaded("arm2d.any", text);
    let result = common::ok(common::run_analysis(
        &analysis,
        "Main.ArmStudy",
        Operation::InverseDynamics,
    ));
    (analysis, result)
}

fn made(text: &str) -> (RunResult, OutputFiles) {
    let (analysis, result) = run(text);
    let files = output_files(&analysis, &result);
    (result, files)
}

/// The column names and the rows of numbers of a file written with the default header.
fn table(text: &str, separator: char) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines().filter(|line| !line.starts_with('#'));
    let names = lines
        .next()
        .expect("column names")
        .split(separator)
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|line| {
            line.split(separator)
                .map(|field| field.trim().parse::<f64>().expect("a number"))
                .collect()
        })
        .collect();
    (names, rows)
}

#[test]
fn a_file_holds_its_variables_pointers_and_found_outputs_at_every_step() {
    let (result, files) = made(&with_files(
        r#"    AnyOutputFile Forces = {
      FileName = "out/forces.csv";
      SepSign = ";";
      AnyVar MaxAct = .MaxMuscleActivity;
      AnyVar Scale = 2.5;
      Values = {&..ArmModel.Segs.ForeArm.r, &..ArmModel.Drivers.ElbowMotion.Pos, &..ArmModel.Drivers.ElbowMotion.Vel};
      Search = {"ArmModel.Muscles.Biceps*.Fm"};
    };
"#,
    ));
    assert!(files.problems.is_empty(), "{:#?}", files.problems);
    let [file] = files.files.as_slice() else {
        panic!("one file: {:#?}", files.files);
    };
    assert_eq!(file.object, "Main.ArmStudy.Forces");
    assert_eq!(file.path, "/m/out/forces.csv");
    assert_eq!(file.rows, 11);
    // The constant is in the header, not a column.
    assert!(
        file.text.contains("# Scale = 2.500000000000000e+00\n"),
        "{}",
        file.text
    );
    let (names, rows) = table(&file.text, ';');
    assert_eq!(
        names,
        [
            "Main.ArmStudy.t",
            "Main.ArmStudy.Forces.MaxAct",
            "Main.ArmStudy.Forces.ForeArm[0]",
            "Main.ArmStudy.Forces.ForeArm[1]",
            "Main.ArmStudy.Forces.ForeArm[2]",
            "Main.ArmStudy.Forces.ElbowMotion[0]",
            "Main.ArmStudy.Forces.ElbowMotion.Vel[0]",
            "Main.ArmModel.Muscles.BicepsShort.Fm",
            "Main.ArmModel.Muscles.BicepsLong.Fm",
        ]
    );
    assert_eq!(rows.len(), 11);
    let series = |name: &str| result.numbers(name).expect(name);
    let t = series("t");
    let activity = series("Main.ArmStudy.MaxMuscleActivity");
    let biceps = series("Main.ArmModel.Muscles.BicepsLong.Fm");
    for (step, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), names.len());
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1.0);
        assert!(same(row[0], t[step]));
        assert!(same(row[1], activity[step]));
        assert!(same(row[8], biceps[step]));
        let r = &result.series["Main.ArmModel.Segs.ForeArm.r"][step];
        assert!(same(row[3], r[1].as_f64().expect("a number")));
    }
    // Each number as AnyBody prints it: a space, then 22 characters.
    let data = file
        .text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .nth(1)
        .expect("a row");
    assert!(data.split(';').all(|field| field.len() == 23), "{data}");
}

#[test]
fn header_sections_can_be_switched_off() {
    let (_, files) = made(&with_files(
        r#"    AnyOutputFile Plain = {
      FileName = "plain.txt";
      Header = { TitleSectionOnOff = Off; ConstSectionOnOff = Off; VarSectionOnOff = Off; };
      AnyVar MaxAct = .MaxMuscleActivity;
    };
"#,
    ));
    let file = &files.files[0];
    assert_eq!(file.path, "/m/plain.txt");
    let mut lines = file.text.lines();
    assert_eq!(
        lines.next(),
        Some("Main.ArmStudy.t,Main.ArmStudy.Plain.MaxAct")
    );
    assert_eq!(lines.count(), 11);
    assert!(!file.text.contains('#'));
}

#[test]
fn mistakes_are_warnings_at_the_file_and_the_rest_is_written() {
    let (_, files) = made(&with_files(
        r#"    AnyOutputFile Partial = {
      FileName = "partial.csv";
      Values = {&..ArmModel.Segs.ForeArm.Mass, &..ArmModel.Drivers.ElbowMotion.Pos};
      Search = {"ArmModel.Nothing.*"};
    };
"#,
    ));
    let texts: Vec<&str> = files.problems.iter().map(|p| p.rendered()).collect();
    assert_eq!(texts.len(), 2, "{texts:#?}");
    assert!(texts[0].starts_with("WARNING: arm2d.any("), "{texts:#?}");
    assert!(
        texts[0].ends_with(
            "Main.ArmStudy.Partial : Values : 'ArmModel.Segs.ForeArm.Mass' is not an output of this run, left out"
        ),
        "{texts:#?}"
    );
    assert!(
        texts[1].ends_with("Search : 'ArmModel.Nothing.*' matches no output of this run"),
        "{texts:#?}"
    );
    let [file] = files.files.as_slice() else {
        panic!("one file: {:#?}", files.files);
    };
    assert!(file.text.contains("Main.ArmStudy.Partial.ElbowMotion[0]"));
}

/// What an `AnyInputFile` reads from `file` (written at `/m/<path>`), beside a model that reads
/// nothing else.
fn read_back(path: &str, file: &str) -> Analysis {
    let mut files = anyscript_syntax::source::MemoryFiles::new();
    files.insert(
        "/m/reader.any",
        &format!("Main = {{ AnyInputFile Reader = {{ FileName = \"{path}\"; }}; }};\n"),
    );
    files.insert(&format!("/m/{path}"), file);
    let analysis = anyscript_model::analysis::analyze(
        &files,
        "/m/reader.any",
        &anyscript_model::analysis::AnalysisOptions::default(),
    );
    assert_eq!(analysis.error_count(), 0, "{:#?}", analysis.diagnostics);
    analysis
}

fn numbers_of(analysis: &Analysis, path: &str) -> Vec<Vec<f64>> {
    let catalog = anyscript_model::catalog::catalog();
    let id = anyscript_mech::find_object(&analysis.model, catalog, path).expect(path);
    let value = anyscript_model::eval::Evaluator::new(&analysis.model, catalog).object_value(id);
    let row = |value: &anyscript_model::eval::Value| match value {
        anyscript_model::eval::Value::Array(items) => items
            .iter()
            .map(|item| item.as_number().expect("a number"))
            .collect(),
        other => vec![other.as_number().expect("a number")],
    };
    match &value {
        anyscript_model::eval::Value::Array(items)
            if items
                .iter()
                .all(|item| matches!(item, anyscript_model::eval::Value::Array(_))) =>
        {
            items.iter().map(row).collect()
        }
        other => vec![row(other)],
    }
}

#[test]
fn an_input_file_reads_back_what_the_output_file_wrote() {
    // With every header section on (the default) and with them off as AnyMoCap writes its
    // joint angles, `,` and `;` separated.
    for (header, separator) in [
        ("", ","),
        (
            "Header = { TitleSectionOnOff = Off; ConstSectionOnOff = Off; VarSectionOnOff = Off; ShortenNamesOnOff = Off; };",
            ";",
        ),
    ] {
        let (result, files) = made(&with_files(&format!(
            r#"    AnyOutputFile Angles = {{
      FileName = "Output/angles.txt";
      SepSign = "{separator}";
      {header}
      AnyVar Scale = 2.5;
      Values = {{&..ArmModel.Drivers.ElbowMotion.Pos, &..ArmModel.Segs.ForeArm.r}};
    }};
"#
        )));
        assert!(files.problems.is_empty(), "{:#?}", files.problems);
        let file = &files.files[0];
        let analysis = read_back("Output/angles.txt", &file.text);
        let times = &numbers_of(&analysis, "Main.Reader.TFile")[0];
        let t = result.numbers("t").expect("t");
        assert_eq!(times.len(), t.len());
        let data = numbers_of(&analysis, "Main.Reader.Data");
        // The elbow angle, then the forearm's position.
        assert_eq!(data.len(), 4, "{data:?}");
        let same = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1.0);
        for step in 0..t.len() {
            assert!(same(times[step], t[step]), "{header}");
            let elbow = &result.series["Main.ArmModel.Drivers.ElbowMotion.Pos"][step];
            assert!(same(data[0][step], elbow[0].as_f64().expect("a number")));
            let r = &result.series["Main.ArmModel.Segs.ForeArm.r"][step];
            assert!(same(data[2][step], r[1].as_f64().expect("a number")));
        }
        assert_eq!(
            numbers_of(&analysis, "Main.Reader.TFileNumRead"),
            [vec![t.len() as f64]]
        );
    }
}
