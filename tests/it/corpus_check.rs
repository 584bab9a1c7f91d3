//! The real-world gate of the full check: every `*.main.any` of the AnyBody model repository
//! loads without an error, as it does in AnyBody, except the few main files listed below.
//!
//! The corpus is licensed and not part of this repository: set `ANYSCRIPT_CORPUS` to the folder
//! that holds `AnyBody+ammr`. Without it the test says so and passes. It calls the library
//! (`anyscript_lsp::check::models`), not the binary; run it with `--release` to be quick.
//! `ANYBODY_PATH_INSTALLDIR` points at a temporary folder with a link `AMMR` to the repository,
//! as an AnyBody installation holds its AMMR.

use std::path::PathBuf;

use anyscript_lsp::check::disk::{DiskFiles, engine_path};
use anyscript_lsp::check::models::{self, Settings};
use engine::diagnostics::Severity;

/// Main files that do not load cleanly, each with the reason (paths relative to the AMMR).
const ALLOWED: &[(&str, &str)] = &[
    (
        "Application/Beta/UlmRatHindlimbModel/UlmRatHindLimbModel.Main.any",
        "its DrawSettings assigns members that nothing declares",
    ),
    (
        "Application/Beta/UlmRatHindlimbModel/UlmRatHindLimbModel_Split.Main.any",
        "its DrawSettings assigns members that nothing declares",
    ),
    (
        "Application/Validation/AalborgMandibleValidation/BaseModel/Mandible.Main.any",
        "a base model that the trial main files include after defining its inputs",
    ),
];

#[cfg(unix)]
fn link_dir(target: &std::path::Path, link: &std::path::Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(target, link)
}

#[cfg(windows)]
fn link_dir(target: &std::path::Path, link: &std::path::Path) -> std::io::Result<()> {
    std::os::windows::fs::symlink_dir(target, link)
}

#[test]
fn every_ammr_main_file_loads_without_errors() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS").map(PathBuf::from) else {
        println!("ANYSCRIPT_CORPUS is not set: corpus check skipped");
        return;
    };
    let ammr = corpus.join("AnyBody+ammr");
    assert!(
        ammr.is_dir(),
        "ANYSCRIPT_CORPUS={} has no AnyBody+ammr folder",
        corpus.display()
    );
    let install = tempfile::tempdir().expect("temporary directory");
    link_dir(&ammr, &install.path().join("AMMR")).expect("link AMMR into the install folder");

    let mut mains = Vec::new();
    models::collect(&ammr, false, &mut mains).expect("the AMMR can be listed");
    assert!(!mains.is_empty(), "no *.main.any under {}", ammr.display());
    let settings = Settings {
        paths: vec![(
            "ANYBODY_PATH_INSTALLDIR".to_owned(),
            engine_path(install.path()).expect("the install folder exists"),
        )],
        ..Settings::default()
    };
    let runs = models::check(&DiskFiles::new(), &mains, &settings)
        .unwrap_or_else(|error| panic!("cannot read {}: {}", error.path, error.error));

    let root = format!("{}/", engine_path(&ammr).expect("the AMMR exists"));
    let mut unexpected = Vec::new();
    let mut allowed_seen = Vec::new();
    for run in &runs {
        let relative = run.main.strip_prefix(&root).unwrap_or(&run.main);
        println!(
            "{relative}: {} errors, {} warnings, {} files, {:.2} s",
            run.errors(),
            run.warnings(),
            run.files.len(),
            run.elapsed.as_secs_f64()
        );
        if run.errors() == 0 {
            continue;
        }
        if let Some((_, reason)) = ALLOWED.iter().find(|(path, _)| *path == relative) {
            println!("  allowed: {reason}");
            allowed_seen.push(relative.to_owned());
            continue;
        }
        let first = run
            .findings
            .iter()
            .find(|finding| finding.severity == Severity::Error)
            .map(|finding| format!("{}: {}", finding.location.file, finding.message))
            .unwrap_or_default();
        unexpected.push(format!(
            "{relative} ({} errors; first: {first})",
            run.errors()
        ));
    }
    for (path, _) in ALLOWED {
        if !allowed_seen.iter().any(|seen| seen == path) {
            println!("note: {path} is allowed to fail but loads cleanly now (or is gone)");
        }
    }
    println!(
        "corpus check: {} main files, {} with unexpected errors",
        runs.len(),
        unexpected.len()
    );
    assert!(
        unexpected.is_empty(),
        "main files with errors:\n  {}",
        unexpected.join("\n  ")
    );
}

/// AMMR's own `Tests/` folder, checked as AnyPyTools would load it (every define combination of
/// every test header): prints one line per test run, `ok` or `FAILED` with its first errors. Many
/// of these tests also run a study, which `lsp-check` does not, and some expect errors that only
/// AnyBody's solvers produce; so this is a report, not a gate. Run it with
/// `cargo test --release -p anyscript-tests --test it corpus_check -- --ignored --nocapture`.
#[test]
#[ignore = "a report over AMMR's Tests folder (minutes); run with --ignored"]
fn ammr_tests_folder_report() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS").map(PathBuf::from) else {
        println!("ANYSCRIPT_CORPUS is not set: corpus check skipped");
        return;
    };
    let ammr = corpus.join("AnyBody+ammr");
    let install = tempfile::tempdir().expect("temporary directory");
    link_dir(&ammr, &install.path().join("AMMR")).expect("link AMMR into the install folder");
    let mut mains = Vec::new();
    models::collect(&ammr.join("Tests"), true, &mut mains).expect("Tests can be listed");
    let settings = Settings {
        paths: vec![(
            "ANYBODY_PATH_INSTALLDIR".to_owned(),
            engine_path(install.path()).expect("the install folder exists"),
        )],
        object_names: true,
        ..Settings::default()
    };
    let runs = models::check(&DiskFiles::new(), &mains, &settings)
        .unwrap_or_else(|error| panic!("cannot read {}: {}", error.path, error.error));
    let root = format!("{}/", engine_path(&ammr).expect("the AMMR exists"));
    let mut failed = 0;
    for run in &runs {
        let relative = run.main.strip_prefix(&root).unwrap_or(&run.main);
        let combination = run
            .combination
            .map(|(index, count)| format!(" #{}/{count}", index + 1))
            .unwrap_or_default();
        let status = if run.errors() == 0 { "ok" } else { "FAILED" };
        println!(
            "{status} {relative}{combination} {} ({} errors, {} warnings, {} expected, {} ignored)",
            run.label,
            run.errors(),
            run.warnings(),
            run.expected,
            run.ignored
        );
        if run.errors() > 0 {
            failed += 1;
            for finding in run
                .findings
                .iter()
                .filter(|finding| finding.severity == Severity::Error)
                .take(3)
            {
                let file = finding
                    .location
                    .file
                    .strip_prefix(&root)
                    .unwrap_or(&finding.location.file);
                println!("    {file}: [{}] {}", finding.code, finding.message);
            }
        }
        for finding in run
            .findings
            .iter()
            .filter(|f| f.code == models::TEST_HEADER)
        {
            println!("    header: {}", finding.message);
        }
    }
    println!(
        "AMMR Tests: {} test runs, {} passed, {failed} failed",
        runs.len(),
        runs.len() - failed
    );
}

/// The AMMR rat hind-limb model drives its joints with B-spline interpolation drivers whose
/// tables are text files (`FileName = "..\Input\Drivers\*.txt"`): its kinematics run from the
/// command line with those tables.
#[test]
fn an_ammr_model_runs_its_kinematics_from_data_files() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS").map(PathBuf::from) else {
        println!("ANYSCRIPT_CORPUS is not set: corpus check skipped");
        return;
    };
    let ammr = corpus.join("AnyBody+ammr");
    let main = ammr.join("Application/Beta/UlmRatHindlimbModel/UlmRatHindLimbModel.Main.any");
    if !main.is_file() {
        println!("{} is not in the corpus: skipped", main.display());
        return;
    }
    let install = tempfile::tempdir().expect("temporary directory");
    link_dir(&ammr, &install.path().join("AMMR")).expect("link AMMR into the install folder");
    let output = install.path().join("kinematics.json");
    let run = anyscript_tests::run_lsp_check(
        install.path(),
        [
            "-p".to_owned(),
            format!("ANYBODY_PATH_INSTALLDIR={}", install.path().display()),
            "--run".to_owned(),
            "Main.Study.Kinematics".to_owned(),
            "--output".to_owned(),
            output.display().to_string(),
            main.display().to_string(),
        ],
    );
    assert_eq!(run.code, Some(0), "{}\n{}", run.stdout, run.stderr);
    let last = run.stdout.lines().last().unwrap_or_default();
    println!("{last}");
    assert!(
        last.starts_with("Main.Study.Kinematics: ok, 200 steps"),
        "{last}"
    );
    let series: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&output).expect("output written"))
            .expect("json");
    assert_eq!(series["t"].as_array().map(Vec::len), Some(200));
}

/// The bike's design studies (docs/mechanics.md §6 PS-1, AnyBody/tutorials:Parameter_studies_and_
/// optimization lessons 1 and 2): the parameter study analyses the whole 10 × 10 grid of saddle
/// heights and positions with its two measures; the optimisation with the seat-distance
/// constraint lowers the metabolism and ends on the constraint, which no accepted design
/// violates ("At no point in time, does the constraint value become negative").
#[test]
fn the_bike_design_studies_run_from_the_tutorial_files() {
    let Some(corpus) = std::env::var_os("ANYSCRIPT_CORPUS").map(PathBuf::from) else {
        println!("ANYSCRIPT_CORPUS is not set: corpus check skipped");
        return;
    };
    let ammr = corpus.join("AnyBody+ammr");
    let main = corpus
        .join("AnyBody+tutorials/Parameter_studies_and_optimization/lesson3/BikeModel2D.main.any");
    if !main.is_file() || !ammr.is_dir() {
        println!("{} or AMMR is not in the corpus: skipped", main.display());
        return;
    }
    let install = tempfile::tempdir().expect("temporary directory");
    link_dir(&ammr, &install.path().join("AMMR")).expect("link AMMR into the install folder");
    let run = |operation: &str| {
        let output = install.path().join("design.json");
        let run = anyscript_tests::run_lsp_check(
            install.path(),
            [
                "-p".to_owned(),
                format!("ANYBODY_PATH_INSTALLDIR={}", install.path().display()),
                "--run".to_owned(),
                operation.to_owned(),
                "--output".to_owned(),
                output.display().to_string(),
                main.display().to_string(),
            ],
        );
        assert_eq!(run.code, Some(0), "{}\n{}", run.stdout, run.stderr);
        println!("{}", run.stdout.trim_end());
        let series: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&output).expect("output written"))
                .expect("json");
        move |name: &str| -> Vec<f64> {
            series[name]
                .as_array()
                .unwrap_or_else(|| panic!("{name} in the output"))
                .iter()
                .map(|v| {
                    v.as_f64()
                        .unwrap_or_else(|| panic!("{name}: {v} is not a number"))
                })
                .collect()
        }
    };

    let grid = run("Main.ParamStudy.ParameterStudy");
    let (height, position) = (
        grid("Main.ParamStudy.SaddleHeight.Val"),
        grid("Main.ParamStudy.SaddlePos.Val"),
    );
    assert_eq!(height.len(), 100);
    assert!((height[0] - 0.57).abs() < 1e-12 && (height[99] - 0.65).abs() < 1e-12);
    assert!((position[0] + 0.22).abs() < 1e-12 && (position[9] + 0.12).abs() < 1e-12);
    let activity = grid("Main.ParamStudy.MaxAct.Val");
    let metabolism = grid("Main.ParamStudy.Metab.Val");
    assert!(
        activity.iter().all(|a| (0.0..1.0).contains(a)),
        "{activity:?}"
    );
    assert!(metabolism.iter().all(|m| *m > 0.0), "{metabolism:?}");
    // The designs differ: the saddle moves the hip.
    let spread = metabolism.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - metabolism.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(spread > 1.0, "{spread}");

    let optimum = run("Main.OptStudy.Optimization");
    let metabolism = optimum("Main.OptStudy.Metab.Val");
    let distance = optimum("Main.OptStudy.SeatDist.Val");
    assert!(
        metabolism[metabolism.len() - 1] < metabolism[0],
        "{metabolism:?}"
    );
    assert!(distance.iter().all(|d| *d >= -1e-6), "{distance:?}");
    assert!(distance[distance.len() - 1].abs() < 1e-4, "{distance:?}");
}
