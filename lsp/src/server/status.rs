//! The `anyscript/status` notification (`docs/contracts.md` §5.6): what a model is doing, for a
//! client's status bar. Sent when an analysis of a model starts (`analysing`), when it ends
//! (`ready`, with the counts of its diagnostics), while a study of it runs (`running`, with the
//! operation) and when the run ends (`ready` again). Clients advertise nothing for it: one that
//! does not know the method ignores it, as LSP asks of unknown notifications.

use engine::analysis::Analysis;
use engine::diagnostics::Severity;
use serde::{Deserialize, Serialize};
use tower_lsp_server::Client;
use tower_lsp_server::ls_types::Uri;
use tower_lsp_server::ls_types::notification::Notification;

/// What a model is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelState {
    /// An analysis of it is under way.
    Analysing,
    /// Its last analysis is done and nothing runs.
    Ready,
    /// A study operation of it runs.
    Running,
}

/// The notification's parameters.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub struct StatusParams {
    /// The main file, as the server names it (the engine's normalised path).
    pub main_file: String,
    /// The main file's `file:` URI.
    pub uri: Option<Uri>,
    /// What the model is doing.
    pub state: ModelState,
    /// Errors among the diagnostics of the model's last analysis, over all its files.
    pub errors: usize,
    /// Warnings among them.
    pub warnings: usize,
    /// While `running`, the operation (`Main.ArmStudy.InverseDynamics`).
    pub operation: Option<String>,
    /// While `running`, whether the server started the run on its own (a background run,
    /// which a client shows in its status item rather than in a pop-up).
    #[serde(default)]
    pub background: bool,
}

/// The `anyscript/status` notification type.
pub enum Status {}

impl Notification for Status {
    type Params = StatusParams;
    const METHOD: &'static str = "anyscript/status";
}

/// The counts of errors and warnings of an analysis (`(0, 0)` before the first one).
pub fn counts(analysis: Option<&Analysis>) -> (usize, usize) {
    let Some(analysis) = analysis else {
        return (0, 0);
    };
    analysis
        .diagnostics
        .iter()
        .fold((0, 0), |(errors, warnings), d| match d.severity {
            Severity::Error => (errors + 1, warnings),
            Severity::Warning => (errors, warnings + 1),
            Severity::Info => (errors, warnings),
        })
}

/// Sends the status of `main`, with the counts of `analysis` (its last analysis) and the URI
/// the client knows the main file by.
pub async fn send(
    client: &Client,
    server: &std::sync::Mutex<super::State>,
    main: &str,
    state: ModelState,
    analysis: Option<&Analysis>,
    operation: Option<&str>,
) {
    let (errors, warnings) = counts(analysis);
    let params = StatusParams {
        main_file: main.to_owned(),
        uri: super::lock(server).uri_of(main),
        state,
        errors,
        warnings,
        operation: operation.map(str::to_owned),
        background: false,
    };
    client.send_notification::<Status>(params).await;
}

/// Sends `running` for the background run of `operation` on `main`.
pub async fn send_background(
    client: &Client,
    server: &std::sync::Mutex<super::State>,
    main: &str,
    analysis: &Analysis,
    operation: &str,
) {
    let (errors, warnings) = counts(Some(analysis));
    let params = StatusParams {
        main_file: main.to_owned(),
        uri: super::lock(server).uri_of(main),
        state: ModelState::Running,
        errors,
        warnings,
        operation: Some(operation.to_owned()),
        background: true,
    };
    client.send_notification::<Status>(params).await;
}

/// Sends the status of `main` after an analysis of it: `ready`, or `running` while a study run
/// of it goes on (an edit during a run re-analyses the model; the run still holds the old one).
pub async fn send_analysed(
    client: &Client,
    state: &std::sync::Mutex<super::State>,
    main: &str,
    analysis: Option<&Analysis>,
) {
    let operation = super::studies::running_operation(&super::lock(state), main);
    let model_state = if operation.is_some() {
        ModelState::Running
    } else {
        ModelState::Ready
    };
    send(
        client,
        state,
        main,
        model_state,
        analysis,
        operation.as_deref(),
    )
    .await;
}
