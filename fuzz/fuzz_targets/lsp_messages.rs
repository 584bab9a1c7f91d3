//! The language server's message decoding, end to end: the real service (`server::serve`, with
//! the framing guard in front of tower-lsp-server) is driven over in-memory pipes by a client
//! that sends `initialize`, then a fuzzed sequence of messages (documents opened and changed,
//! requests with fuzzed parameters, `workspace/executeCommand` with fuzzed arguments, settings,
//! cancellations, malformed frames), then `shutdown` and `exit`. A panic anywhere in the
//! server aborts the fuzzer (libFuzzer's panic hook runs before the server's isolation could
//! turn it into an error answer), and an answer with "internal error" fails the input.
//!
//! Runs never write files (every settings message is given `run.writeOutputFiles: false`) and
//! the documents live under a folder that does not exist, so nothing of the machine's is read
//! or written through the model.
#![no_main]

use std::time::Duration;

use arbitrary::{Arbitrary, Result as ArbitraryResult, Unstructured};
use libfuzzer_sys::fuzz_target;
use serde_json::{Map, Value, json};
use tokio::io::{AsyncBufReadExt, AsyncReadExt, AsyncWriteExt, BufReader};
use tokio::sync::mpsc;

/// The documents a message can name.
const URIS: &[&str] = &[
    "file:///fuzz-nowhere/m/Main.main.any",
    "file:///fuzz-nowhere/m/Part.any",
    "file:///fuzz-nowhere/m/sub/Other.main.any",
    "file:///c%3A/fuzz-nowhere/W.main.any",
    "file://server/share/fuzz-nowhere/U.any",
    "untitled:Untitled-1",
    "file:///fuzz-nowhere/m/%E2%82%AC%20x.any",
];

/// Texts a document can be opened with (besides fuzzed ones).
const TEXTS: &[&str] = &[
    include_str!("../models/lsp_arm.any"),
    "#include \"Part.any\"\nMain = { AnyVar a = 1; AnyVar b = .a + Part; };\n",
    "AnyVar Part = 2;\n",
    "Main = { AnyFolder F = { AnyVar x = 1/0; }; AnyBodyStudy S = { AnyFolder &M = .F; }; };\n",
    "",
];

/// Request methods, each with the parameters it takes when not fuzzed.
const REQUESTS: &[&str] = &[
    "textDocument/hover",
    "textDocument/definition",
    "textDocument/declaration",
    "textDocument/references",
    "textDocument/documentSymbol",
    "textDocument/foldingRange",
    "textDocument/selectionRange",
    "textDocument/semanticTokens/full",
    "textDocument/semanticTokens/range",
    "textDocument/completion",
    "completionItem/resolve",
    "textDocument/codeAction",
    "textDocument/formatting",
    "textDocument/rangeFormatting",
    "textDocument/codeLens",
    "codeLens/resolve",
    "textDocument/documentLink",
    "textDocument/prepareRename",
    "textDocument/rename",
    "textDocument/documentColor",
    "textDocument/colorPresentation",
    "workspace/symbol",
    "anyscript/testPanic",
    "anyscript/unknown",
];

/// The commands of `workspace/executeCommand`.
const COMMANDS: &[&str] = &[
    "anyscript.objectName",
    "anyscript.modelTree",
    "anyscript.modelInformation",
    "anyscript.operations",
    "anyscript.outputNames",
    "anyscript.mainFiles",
    "anyscript.studyOutput",
    "anyscript.runOperation",
    "anyscript.nothing",
];

/// Strings the fuzzed JSON draws from: names the server looks up.
const STRINGS: &[&str] = &[
    "Main.Study",
    "Main.Study.Kinematics",
    "Main.Study.InverseDynamics",
    "Main.Study.InitialConditions",
    "Main.Model",
    "Main",
    "",
    "..",
    "file:///",
    "file:",
    "t",
    "Main.Study.Output.Abscissa.t",
];

/// Keys the fuzzed JSON draws from: the ones the server reads.
const KEYS: &[&str] = &[
    "uri",
    "position",
    "line",
    "character",
    "study",
    "operation",
    "names",
    "key",
    "textDocument",
    "range",
    "start",
    "end",
    "mainFiles",
    "defines",
    "pathMacros",
    "format",
    "indentSize",
    "insertSpaces",
    "run",
    "enabled",
    "timeLimitSeconds",
    "anyscript",
    "query",
    "newName",
    "context",
    "diagnostics",
    "color",
    "red",
    "token",
    "id",
];

/// One message of the fuzzed session.
#[derive(Debug, Arbitrary)]
enum Message {
    Open {
        document: u8,
        text: Text,
    },
    Change {
        document: u8,
        start: (u8, u8),
        end: (u8, u8),
        text: Text,
    },
    Close {
        document: u8,
    },
    Request {
        method: u8,
        document: u8,
        position: (u8, u8),
        fuzz: Option<u16>,
    },
    Command {
        command: u8,
        document: u8,
        position: (u8, u8),
        fuzz: Option<u16>,
    },
    Settings {
        fuzz: u16,
    },
    Cancel {
        id: i8,
    },
    WatchedFiles {
        document: u8,
        kind: u8,
    },
    Frame {
        body: Vec<u8>,
    },
    Garbage {
        bytes: Vec<u8>,
    },
    /// Waits for the diagnostics of the analyses scheduled so far.
    Wait,
}

/// A document's text: one of [`TEXTS`] or anything.
#[derive(Debug, Arbitrary)]
enum Text {
    Known(u8),
    Fuzzed(String),
}

impl Text {
    fn text(&self) -> String {
        match self {
            Text::Known(index) => TEXTS[usize::from(*index) % TEXTS.len()].to_owned(),
            Text::Fuzzed(text) => text.clone(),
        }
    }
}

/// The most messages one input sends.
const MAX_MESSAGES: usize = 40;

/// How long the client waits for something before it goes on (the server answers in
/// milliseconds; a hang is libFuzzer's `-timeout` to find).
const WAIT: Duration = Duration::from_secs(1);

fuzz_target!(|data: &[u8]| {
    let mut input = Unstructured::new(data);
    let mut messages = Vec::new();
    while messages.len() < MAX_MESSAGES && !input.is_empty() {
        match Message::arbitrary(&mut input) {
            Ok(message) => messages.push(message),
            Err(_) => break,
        }
    }
    // What the fuzzed JSON values are drawn from: the rest of the input, and the seeds each
    // message carries.
    let rest = input.take_rest().to_vec();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_stack_size(anyscript_fuzz::STACK_SIZE)
        .enable_all()
        .build()
        .expect("a runtime");
    runtime.block_on(session(&messages, &rest));
    // An analysis or run still going on the blocking pool is left to finish on its own.
    runtime.shutdown_timeout(Duration::from_millis(200));
});

/// Fuzzed JSON drawn from `bytes` from `seed` on.
fn fuzzed_json(bytes: &[u8], seed: u16) -> Value {
    let start = usize::from(seed) % bytes.len().max(1);
    let mut input = Unstructured::new(bytes.get(start..).unwrap_or_default());
    json_value(&mut input, 0).unwrap_or(Value::Null)
}

fn json_value(input: &mut Unstructured<'_>, depth: usize) -> ArbitraryResult<Value> {
    let choice = if depth > 4 {
        input.int_in_range(0..=5)?
    } else {
        input.int_in_range(0..=8)?
    };
    Ok(match choice {
        0 => Value::Null,
        1 => Value::Bool(input.arbitrary()?),
        2 => json!(input.arbitrary::<i64>()?),
        3 => serde_json::Number::from_f64(input.arbitrary()?).map_or(Value::Null, Value::Number),
        4 => Value::String(input.choose(STRINGS)?.to_string()),
        5 => Value::String(input.arbitrary()?),
        6 => Value::String(input.choose(URIS)?.to_string()),
        7 => {
            let count = input.int_in_range(0..=4)?;
            let mut array = Vec::new();
            for _ in 0..count {
                array.push(json_value(input, depth + 1)?);
            }
            Value::Array(array)
        }
        _ => {
            let count = input.int_in_range(0..=5)?;
            let mut object = Map::new();
            for _ in 0..count {
                let key = if input.arbitrary()? {
                    input.choose(KEYS)?.to_string()
                } else {
                    input.arbitrary()?
                };
                object.insert(key, json_value(input, depth + 1)?);
            }
            Value::Object(object)
        }
    })
}

/// Settings that never let a run write files or run long, whatever else they say.
fn safe_settings(mut settings: Value) -> Value {
    if !settings.is_object() {
        settings = json!({});
    }
    let run = json!({"enabled": true, "timeLimitSeconds": 2, "writeOutputFiles": false});
    if let Some(object) = settings.as_object_mut() {
        object.remove("run.writeOutputFiles");
        object.remove("run.timeLimitSeconds");
        object.insert("run".to_owned(), run);
    }
    json!({ "anyscript": settings })
}

fn uri(index: u8) -> &'static str {
    URIS[usize::from(index) % URIS.len()]
}

fn position((line, character): (u8, u8)) -> Value {
    json!({"line": line, "character": character})
}

/// The parameters a request takes, well formed.
fn request_params(method: &str, document: &str, at: Value) -> Value {
    let text_document = json!({ "uri": document });
    let range = json!({"start": {"line": 0, "character": 0}, "end": at});
    match method {
        "textDocument/documentSymbol"
        | "textDocument/foldingRange"
        | "textDocument/semanticTokens/full"
        | "textDocument/codeLens"
        | "textDocument/documentLink"
        | "textDocument/documentColor" => json!({ "textDocument": text_document }),
        "textDocument/selectionRange" => {
            json!({ "textDocument": text_document, "positions": [at] })
        }
        "textDocument/semanticTokens/range" => {
            json!({ "textDocument": text_document, "range": range })
        }
        "textDocument/references" => json!({
            "textDocument": text_document, "position": at,
            "context": {"includeDeclaration": true}
        }),
        "textDocument/codeAction" => json!({
            "textDocument": text_document, "range": range,
            "context": {"diagnostics": []}
        }),
        "textDocument/formatting" => json!({
            "textDocument": text_document, "options": {"tabSize": 2, "insertSpaces": true}
        }),
        "textDocument/rangeFormatting" => json!({
            "textDocument": text_document, "range": range,
            "options": {"tabSize": 4, "insertSpaces": false}
        }),
        "textDocument/rename" => {
            json!({ "textDocument": text_document, "position": at, "newName": "Renamed" })
        }
        "textDocument/colorPresentation" => json!({
            "textDocument": text_document, "range": range,
            "color": {"red": 0.5, "green": 0.25, "blue": 1.0, "alpha": 1.0}
        }),
        "workspace/symbol" => json!({ "query": "a" }),
        "completionItem/resolve" => json!({ "label": "AnyVar" }),
        "codeLens/resolve" => json!({ "range": range }),
        _ => json!({ "textDocument": text_document, "position": at }),
    }
}

/// The message as JSON-RPC, with `id` for a request.
fn encode(message: &Message, id: i64, rest: &[u8], versions: &mut i32) -> Option<Value> {
    let fuzz_or = |fuzz: &Option<u16>, well_formed: Value| match fuzz {
        Some(seed) => fuzzed_json(rest, *seed),
        None => well_formed,
    };
    Some(match message {
        Message::Open { document, text } => json!({
            "jsonrpc": "2.0", "method": "textDocument/didOpen",
            "params": {"textDocument": {
                "uri": uri(*document), "languageId": "anyscript", "version": 0,
                "text": text.text()
            }}
        }),
        Message::Change {
            document,
            start,
            end,
            text,
        } => {
            *versions += 1;
            json!({
                "jsonrpc": "2.0", "method": "textDocument/didChange",
                "params": {
                    "textDocument": {"uri": uri(*document), "version": *versions},
                    "contentChanges": [{
                        "range": {"start": position(*start), "end": position(*end)},
                        "text": text.text()
                    }]
                }
            })
        }
        Message::Close { document } => json!({
            "jsonrpc": "2.0", "method": "textDocument/didClose",
            "params": {"textDocument": {"uri": uri(*document)}}
        }),
        Message::Request {
            method,
            document,
            position: at,
            fuzz,
        } => {
            let method = REQUESTS[usize::from(*method) % REQUESTS.len()];
            let params = fuzz_or(fuzz, request_params(method, uri(*document), position(*at)));
            json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params})
        }
        Message::Command {
            command,
            document,
            position: at,
            fuzz,
        } => {
            let command = COMMANDS[usize::from(*command) % COMMANDS.len()];
            let argument = fuzz_or(
                fuzz,
                json!({
                    "uri": uri(*document), "position": position(*at),
                    "study": "Main.Study", "operation": "Main.Study.Kinematics"
                }),
            );
            json!({
                "jsonrpc": "2.0", "id": id, "method": "workspace/executeCommand",
                "params": {"command": command, "arguments": [argument]}
            })
        }
        Message::Settings { fuzz } => json!({
            "jsonrpc": "2.0", "method": "workspace/didChangeConfiguration",
            "params": {"settings": safe_settings(fuzzed_json(rest, *fuzz))}
        }),
        Message::Cancel { id: cancelled } => json!({
            "jsonrpc": "2.0", "method": "$/cancelRequest",
            "params": {"id": id + i64::from(*cancelled)}
        }),
        Message::WatchedFiles { document, kind } => json!({
            "jsonrpc": "2.0", "method": "workspace/didChangeWatchedFiles",
            "params": {"changes": [{"uri": uri(*document), "type": 1 + kind % 3}]}
        }),
        Message::Frame { .. } | Message::Garbage { .. } | Message::Wait => return None,
    })
}

fn frame(body: &[u8]) -> Vec<u8> {
    let mut out = format!("Content-Length: {}\r\n\r\n", body.len()).into_bytes();
    out.extend_from_slice(body);
    out
}

/// Reads the server's frames and sends each message to `messages`.
async fn read_frames<R: tokio::io::AsyncRead + Unpin>(
    output: R,
    messages: mpsc::UnboundedSender<Value>,
) {
    let mut output = BufReader::new(output);
    loop {
        let mut length = None;
        loop {
            let mut line = String::new();
            match output.read_line(&mut line).await {
                Ok(0) | Err(_) => return,
                Ok(_) => {}
            }
            let line = line.trim_end();
            if line.is_empty() {
                break;
            }
            if let Some(value) = line.strip_prefix("Content-Length:") {
                length = value.trim().parse::<usize>().ok();
            }
        }
        let Some(length) = length else { return };
        let mut body = vec![0; length];
        if output.read_exact(&mut body).await.is_err() {
            return;
        }
        let message: Value = serde_json::from_slice(&body).expect("the server sends JSON");
        if messages.send(message).is_err() {
            return;
        }
    }
}

/// What the client does with a message from the server: answers its requests, and fails on
/// an internal error (a panic the isolation caught).
fn receive(message: &Value, answers: &mut Vec<Vec<u8>>) {
    if let Some(error) = message.get("error") {
        assert_ne!(
            error.get("code").and_then(Value::as_i64),
            Some(-32603),
            "the server failed a request: {message}"
        );
    }
    if message.get("method").is_some()
        && let Some(id) = message.get("id")
    {
        let answer = json!({"jsonrpc": "2.0", "id": id, "result": null});
        answers.push(frame(answer.to_string().as_bytes()));
    }
}

async fn session(messages: &[Message], rest: &[u8]) {
    let (client_out, server_in) = tokio::io::duplex(1 << 16);
    let (server_out, client_in) = tokio::io::duplex(1 << 16);
    let server = tokio::spawn(anyscript_lsp::server::serve(server_in, server_out));
    let (sender, mut incoming) = mpsc::unbounded_channel();
    tokio::spawn(read_frames(client_in, sender));
    let mut client_out = client_out;
    let mut answers = Vec::new();

    let initialize = json!({
        "jsonrpc": "2.0", "id": 0, "method": "initialize",
        "params": {
            "capabilities": {
                "general": {"positionEncodings": ["utf-16"]},
                "window": {"workDoneProgress": true},
                "textDocument": {"completion": {"completionItem": {"snippetSupport": true}}}
            },
            "initializationOptions": safe_settings(json!({}))
        }
    });
    let _ = client_out
        .write_all(&frame(initialize.to_string().as_bytes()))
        .await;
    let initialized = json!({"jsonrpc": "2.0", "method": "initialized", "params": {}});
    let _ = client_out
        .write_all(&frame(initialized.to_string().as_bytes()))
        .await;

    let mut versions = 0;
    for (index, message) in messages.iter().enumerate() {
        let bytes = match message {
            Message::Frame { body } => frame(body),
            Message::Garbage { bytes } => bytes.clone(),
            Message::Wait => {
                // Until the server has been quiet for a while: its analyses are published.
                while let Ok(Some(message)) =
                    tokio::time::timeout(Duration::from_millis(100), incoming.recv()).await
                {
                    receive(&message, &mut answers);
                }
                Vec::new()
            }
            other => match encode(other, index as i64 + 1, rest, &mut versions) {
                Some(value) => frame(value.to_string().as_bytes()),
                None => Vec::new(),
            },
        };
        for answer in answers.drain(..) {
            let _ = client_out.write_all(&answer).await;
        }
        if client_out.write_all(&bytes).await.is_err() {
            break;
        }
        while let Ok(message) = incoming.try_recv() {
            receive(&message, &mut answers);
        }
    }

    // A fuzzed frame may have left the framing in the middle of a header or a body: a blank
    // line and a frame of padding end it, then the session ends in order.
    let _ = client_out.write_all(b"\r\n\r\n").await;
    let shutdown = json!({"jsonrpc": "2.0", "id": 100_000, "method": "shutdown"});
    let _ = client_out
        .write_all(&frame(shutdown.to_string().as_bytes()))
        .await;
    let deadline = tokio::time::Instant::now() + WAIT;
    while let Ok(Some(message)) = tokio::time::timeout_at(deadline, incoming.recv()).await {
        receive(&message, &mut answers);
        for answer in answers.drain(..) {
            let _ = client_out.write_all(&answer).await;
        }
        if message.get("id") == Some(&json!(100_000)) {
            break;
        }
    }
    let exit = json!({"jsonrpc": "2.0", "method": "exit"});
    let _ = client_out
        .write_all(&frame(exit.to_string().as_bytes()))
        .await;
    drop(client_out);
    let _ = tokio::time::timeout(WAIT, server).await;
}
