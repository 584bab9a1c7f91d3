//! Operation objects that the tools never run. AnyBody runs an `AnyOperationShellExec` by
//! starting a program and an `AnyOperationMacro` by executing console commands; the tools
//! execute nothing but the engine, so asking for one (by its object path, in the server's
//! `anyscript.runOperation` or in `lsp-check --run`) answers a run that did not happen, with a
//! message that says nothing was executed. Both front ends answer the same way.

use engine::analysis::Analysis;
use engine::catalog::catalog;
use engine::diagnostics::Severity;
use engine::mech::{self, RunResult, RunStatus};

/// The operation classes whose objects AnyBody runs by executing something outside the model:
/// a program, or console macro commands.
const EXECUTING_OPERATIONS: [&str; 2] = ["AnyOperationShellExec", "AnyOperationMacro"];

/// The answer for `operation_path` when it names an operation object of `analysis` (an
/// `AnyOperation`, such as an `AnyOperationShellExec`) rather than a study's operation: a
/// failed run of no steps whose one message, a warning, says why it was skipped and that
/// nothing was executed. `None` when the path names no operation object.
pub fn skipped_operation(analysis: &Analysis, operation_path: &str) -> Option<RunResult> {
    let id = mech::find_object(&analysis.model, catalog(), operation_path)?;
    let class = analysis.model.object(id).class.clone();
    if !catalog().is_subclass_of(&class, "AnyOperation") {
        return None;
    }
    let what = if EXECUTING_OPERATIONS
        .iter()
        .any(|executing| catalog().is_subclass_of(&class, executing))
    {
        "it would execute a program or macro commands, which the tools never do"
    } else {
        "the tools run only the operations of a study"
    };
    let text = format!("{operation_path} ({class}) is skipped: {what}; nothing was executed");
    let mut result = not_run(operation_path, &text);
    result.messages = vec![mech::run_message(
        Severity::Warning,
        None,
        text.clone(),
        None,
        None,
        format!("WARNING : {text}"),
        None,
    )];
    Some(result)
}

/// A run of `operation_path` that did not start, with `text` as its one error message.
pub fn not_run(operation_path: &str, text: &str) -> RunResult {
    let text = text.to_owned();
    RunResult {
        operation: operation_path.to_owned(),
        status: RunStatus::Failed,
        steps: 0,
        elapsed_ms: 0.0,
        model_information: None,
        messages: vec![mech::run_message(
            Severity::Error,
            None,
            text.clone(),
            None,
            None,
            format!("ERROR : {text}"),
            None,
        )],
        series: Default::default(),
        calibration: Default::default(),
        soft_residuals: Vec::new(),
    }
}
