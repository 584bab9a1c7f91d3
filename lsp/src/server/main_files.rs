//! `anyscript.mainFiles {"uri"}` (`docs/contracts.md` §5.3): which main files a document is
//! analysed under, and which a client may offer for "Select Main File".

use serde_json::{Value, json};

use super::State;
use super::documents::{argument_path, uri_of_path};

/// `{"mainFiles": [...], "candidates": [...]}`: the main files whose model holds the document
/// (the first is the one whose status a client shows), and every main file known to the
/// server: the `anyscript.mainFiles` setting's, then those discovered in the workspace, then
/// any other that was analysed. Each entry is `{"path", "uri"}`.
pub fn main_files(state: &State, argument: &Value) -> Option<Value> {
    let path = argument_path(argument)?;
    let holding: Vec<Value> = state
        .mains_of_file
        .get(&path)
        .into_iter()
        .flatten()
        .filter(|main| state.models.contains_key(*main))
        .map(|main| entry(main))
        .collect();
    let mut analysed: Vec<&String> = state.models.keys().collect();
    analysed.sort();
    let mut candidates: Vec<Value> = Vec::new();
    let known = state
        .settings
        .main_files
        .iter()
        .chain(&state.discovered_mains)
        .chain(analysed);
    for main in known {
        let candidate = entry(main);
        if !candidates.contains(&candidate) {
            candidates.push(candidate);
        }
    }
    Some(json!({"mainFiles": holding, "candidates": candidates}))
}

fn entry(main: &str) -> Value {
    json!({"path": main, "uri": uri_of_path(main)})
}
