//! `lsp-check --run OPERATION [--run OPERATION ...] [--output FILE]`: load one model, and when
//! it loads without errors run the operations of its studies in order with the engine's
//! mechanics (each with the calibrated values of the ones before), reporting the outcomes in
//! the chosen format and writing the last one's output series.

use std::io::Write;
use std::sync::atomic::AtomicBool;

use engine::analysis::{AnalysisOptions, analyze};
use engine::diagnostics::Severity;
use engine::mech::{self, Operation, RunResult, RunStatus};
use serde_json::{Value, json};

use super::disk::{DiskFiles, engine_path};
use super::{Args, Format, Status, parse_define, parse_path_macro};

/// Runs `--run` (each of them, in order).
pub fn run(args: &Args, out: &mut dyn Write, err: &mut dyn Write) -> Status {
    let mut operations = Vec::new();
    for operation_text in &args.run {
        let Some(operation) = mech::split_operation(operation_text) else {
            let _ = writeln!(
                err,
                "lsp-check: --run {operation_text}: expected STUDY.OPERATION, e.g. Main.ArmStudy.InverseDynamics \
                 (operations: {})",
                Operation::names()
            );
            return Status::Failure;
        };
        operations.push((operation_text.as_str(), operation));
    }
    if operations.is_empty() {
        return Status::Failure;
    }
    let [path] = args.paths.as_slice() else {
        let _ = writeln!(err, "lsp-check: --run takes exactly one main file");
        return Status::Failure;
    };
    if !path.is_file() {
        let _ = writeln!(err, "lsp-check: {}: no such file", path.display());
        return Status::Failure;
    }
    let main = match engine_path(path) {
        Ok(main) => main,
        Err(error) => {
            let _ = writeln!(err, "lsp-check: {}: {error}", path.display());
            return Status::Failure;
        }
    };
    let mut options = AnalysisOptions::default();
    for define in &args.defines {
        match parse_define(define) {
            Some(define) => options.preprocess.defines.push(define),
            None => {
                let _ = writeln!(err, "lsp-check: -D {define}: expected NAME or NAME=VALUE");
                return Status::Failure;
            }
        }
    }
    for macro_path in &args.path_macros {
        match parse_path_macro(macro_path) {
            Some(macro_path) => options.preprocess.paths.push(macro_path),
            None => {
                let _ = writeln!(err, "lsp-check: -p {macro_path}: expected NAME=DIR");
                return Status::Failure;
            }
        }
    }
    let files = DiskFiles::new();
    let analysis = analyze(&files, &main, &options);
    let diagnostics: Vec<Value> = analysis
        .diagnostics
        .iter()
        .map(|d| {
            let file = analysis.file(d.file);
            let start = file.lines.line_col(d.range.start);
            let end = file.lines.line_col(d.range.end);
            json!({
                "file": file.path, "line": start.line, "column": start.column,
                "end_line": end.line, "end_column": end.column,
                "severity": d.severity.as_str(), "code": d.code, "message": d.message,
                "related": d.related.iter().map(|r| {
                    let other = analysis.file(r.file);
                    let at = other.lines.line_col(r.range.start);
                    json!({"file": other.path, "line": at.line, "column": at.column, "message": r.message})
                }).collect::<Vec<_>>(),
            })
        })
        .collect();
    let errors = analysis.error_count();
    let warnings = analysis.warning_count();
    let files_count = analysis
        .unit
        .files
        .iter()
        .filter(|f| !f.path.starts_with('<'))
        .count();

    // Each operation with what the calibrations before it set; a failure stops the rest.
    let mut results: Vec<RunResult> = Vec::new();
    // Per run: the files its study's AnyOutputFile objects wrote (their messages join the
    // run's, as in the server).
    let mut written: Vec<Vec<(String, usize)>> = Vec::new();
    if errors == 0 {
        let cancel = AtomicBool::new(false);
        let mut calibration = mech::Calibration::new();
        for (_, (study, operation)) in &operations {
            let mut progress = |_done: usize, _total: usize| {};
            let mut result = mech::run_calibrated(
                &analysis,
                study,
                *operation,
                &calibration,
                &cancel,
                &mut progress,
            );
            calibration.extend(result.calibration.clone());
            let failed = result.status != RunStatus::Ok;
            let files = crate::output_files::write(&analysis, &result);
            result.messages.extend(files.messages);
            written.push(files.files);
            results.push(result);
            if failed {
                break;
            }
        }
    }
    let not_run: Vec<&str> = operations[results.len()..]
        .iter()
        .map(|(text, _)| *text)
        .collect();

    if let (Some(result), Some(output)) = (results.last(), &args.output)
        && let Err(error) = write_output(result, output)
    {
        let _ = writeln!(err, "lsp-check: {}: {error}", output.display());
        return Status::Failure;
    }
    let skipped = |text: &str| {
        if errors > 0 {
            format!(
                "{text}: not run: the model has {errors} error{} (Model loading skipped)",
                if errors == 1 { "" } else { "s" }
            )
        } else {
            format!("{text}: not run: an operation before it failed")
        }
    };

    match args.format {
        Format::Json => {
            let mut object = json!({
                "diagnostics": diagnostics,
                "summary": {"files": files_count, "errors": errors, "warnings": warnings},
            });
            let mut runs: Vec<Value> = results
                .iter()
                .zip(&written)
                .map(|(result, files)| {
                    let mut run = json!({
                        "operation": result.operation,
                        "status": match result.status { RunStatus::Ok => "ok", _ => "failed" },
                        "steps": result.steps,
                        "elapsed_ms": result.elapsed_ms,
                        "model_information": result.model_information,
                        "messages": result.messages.iter().map(|m| m.rendered().to_owned()).collect::<Vec<_>>(),
                    });
                    if !files.is_empty() {
                        run["output_files"] = Value::Array(files.iter().map(|(path, rows)| {
                            json!({"path": path, "rows": rows})
                        }).collect());
                    }
                    run
                })
                .collect();
            runs.extend(not_run.iter().map(|text| {
                let message = if errors > 0 {
                    "Model loading skipped: the model has errors"
                } else {
                    "Not run: an operation before it failed"
                };
                json!({
                    "operation": text, "status": "failed", "steps": 0, "elapsed_ms": 0.0,
                    "model_information": null, "messages": [message],
                })
            }));
            // `run` is the last operation, as when one runs; `runs` lists them all.
            let run = runs.last().cloned().unwrap_or(Value::Null);
            if runs.len() > 1 {
                object["runs"] = Value::Array(runs);
            }
            object["run"] = run;
            let _ = writeln!(out, "{object}");
        }
        _ => {
            for d in &analysis.diagnostics {
                let file = analysis.file(d.file);
                let at = file.lines.line_col(d.range.start);
                let _ = writeln!(
                    out,
                    "{}:{}:{}: {}[{}]: {}",
                    file.path,
                    at.line,
                    at.column,
                    d.severity.as_str(),
                    d.code,
                    d.message
                );
            }
            for result in &results {
                for message in &result.messages {
                    let _ = writeln!(out, "{}", message.rendered());
                }
                let outcome = match result.status {
                    RunStatus::Ok => "ok",
                    RunStatus::Failed => "failed",
                    RunStatus::Cancelled => "cancelled",
                };
                let _ = writeln!(
                    out,
                    "{}: {outcome}, {} steps in {:.1} ms",
                    result.operation, result.steps, result.elapsed_ms
                );
            }
            for text in &not_run {
                let _ = writeln!(out, "{}", skipped(text));
            }
        }
    }
    let failed = errors > 0
        || !not_run.is_empty()
        || results.iter().any(|r| r.status != RunStatus::Ok)
        || analysis
            .diagnostics
            .iter()
            .any(|d| d.severity == Severity::Error);
    if failed {
        Status::Errors
    } else {
        Status::Clean
    }
}

/// Writes the output series: `.csv` as one column per number (vectors and matrices flattened
/// into `name[i]` columns), anything else as the JSON object of DESIGN.md.
fn write_output(result: &RunResult, path: &std::path::Path) -> std::io::Result<()> {
    let is_csv = path
        .extension()
        .is_some_and(|ext| ext.eq_ignore_ascii_case("csv"));
    let mut file = std::io::BufWriter::new(std::fs::File::create(path)?);
    if !is_csv {
        let object: serde_json::Map<String, Value> = result
            .series
            .iter()
            .map(|(name, values)| (name.clone(), Value::Array(values.json_rows().clone())))
            .collect();
        writeln!(file, "{}", Value::Object(object))?;
        return file.flush();
    }
    fn flatten(value: &Value, out: &mut Vec<f64>) {
        match value {
            Value::Number(n) => out.push(n.as_f64().unwrap_or(f64::NAN)),
            Value::Array(items) => items.iter().for_each(|item| flatten(item, out)),
            _ => out.push(f64::NAN),
        }
    }
    let names: Vec<&String> = result.series.keys().collect();
    let steps = result.series.values().map(|s| s.len()).max().unwrap_or(0);
    let mut header = Vec::new();
    let mut widths = Vec::new();
    for name in &names {
        let mut first = Vec::new();
        if let Some(value) = result.series[*name].first() {
            flatten(value, &mut first);
        }
        widths.push(first.len().max(1));
        if first.len() <= 1 {
            header.push((*name).clone());
        } else {
            header.extend((0..first.len()).map(|i| format!("{name}[{i}]")));
        }
    }
    writeln!(file, "{}", header.join(","))?;
    for step in 0..steps {
        let mut row = Vec::new();
        for (name, width) in names.iter().zip(&widths) {
            let mut cells = Vec::new();
            if let Some(value) = result.series[*name].json(step) {
                flatten(value, &mut cells);
            }
            cells.resize(*width, f64::NAN);
            row.extend(cells.iter().map(|x| format!("{x}")));
        }
        writeln!(file, "{}", row.join(","))?;
    }
    file.flush()
}
