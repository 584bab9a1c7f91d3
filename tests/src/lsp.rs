//! A language-server client for tests: spawns the real `anyscript-lsp` binary and drives it over
//! stdio as an editor does (initialize, didOpen, didChange, requests), with timeouts so a hung
//! server fails the test instead of hanging it.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::OnceLock;
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// How long a test waits for one answer of the server.
pub const TIMEOUT: Duration = Duration::from_secs(60);

/// The `anyscript-lsp` binary, built for the running test's profile (or `ANYSCRIPT_LSP_BIN`).
pub fn server_binary() -> &'static Path {
    static BINARY: OnceLock<PathBuf> = OnceLock::new();
    BINARY.get_or_init(|| crate::package_binary("anyscript-lsp", "ANYSCRIPT_LSP_BIN"))
}

/// A running server and the client side of its pipes.
pub struct LspClient {
    child: Child,
    stdin: ChildStdin,
    incoming: Receiver<Value>,
    /// Notifications and server requests received while waiting for something else.
    pub backlog: VecDeque<Value>,
    next_id: i64,
}

fn read_message(reader: &mut impl BufRead) -> Option<Value> {
    let mut length = None;
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line).ok()? == 0 {
            return None;
        }
        let line = line.trim_end();
        if line.is_empty() {
            break;
        }
        if let Some(value) = line.strip_prefix("Content-Length:") {
            length = value.trim().parse::<usize>().ok();
        }
    }
    let mut body = vec![0; length?];
    reader.read_exact(&mut body).ok()?;
    serde_json::from_slice(&body).ok()
}

impl LspClient {
    /// Starts the server.
    pub fn start() -> Self {
        Self::spawn(Command::new(server_binary()))
    }

    /// Starts the server with environment variables `env` set (the test-only hooks).
    pub fn start_with_env(env: &[(&str, &str)]) -> Self {
        let mut command = Command::new(server_binary());
        command.envs(env.iter().copied());
        Self::spawn(command)
    }

    /// Starts the server with `command` (another build of it, or a wrapper such as Wine running
    /// the Windows build), its stdio piped to this client and its stderr discarded.
    pub fn spawn(mut command: Command) -> Self {
        let mut child = command
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .expect("anyscript-lsp starts");
        let stdin = child.stdin.take().expect("stdin is piped");
        let stdout = child.stdout.take().expect("stdout is piped");
        let (sender, incoming) = channel();
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            while let Some(message) = read_message(&mut reader) {
                if sender.send(message).is_err() {
                    break;
                }
            }
        });
        LspClient {
            child,
            stdin,
            incoming,
            backlog: VecDeque::new(),
            next_id: 1,
        }
    }

    /// Sends raw bytes (for malformed-input tests).
    pub fn send_raw(&mut self, bytes: &[u8]) {
        let _ = self.stdin.write_all(bytes);
        let _ = self.stdin.flush();
    }

    fn send(&mut self, message: &Value) {
        let body = message.to_string();
        let frame = format!("Content-Length: {}\r\n\r\n{body}", body.len());
        self.send_raw(frame.as_bytes());
    }

    /// Sends a notification.
    pub fn notify(&mut self, method: &str, params: Value) {
        self.send(&json!({"jsonrpc": "2.0", "method": method, "params": params}));
    }

    /// Sends a request and waits for its response; returns the whole response object (with
    /// `result` or `error`).
    pub fn request(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        self.send(&json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        let deadline = Instant::now() + TIMEOUT;
        loop {
            let message = self
                .receive(deadline)
                .unwrap_or_else(|| panic!("no response to {method}"));
            if message.get("id") == Some(&json!(id)) && message.get("method").is_none() {
                return message;
            }
            self.answer_server_request(&message);
            self.backlog.push_back(message);
        }
    }

    /// Sends a request without waiting; returns its id for [`Self::response`].
    pub fn send_request(&mut self, method: &str, params: Value) -> i64 {
        let id = self.next_id;
        self.next_id += 1;
        self.send(&json!({"jsonrpc": "2.0", "id": id, "method": method, "params": params}));
        id
    }

    /// Waits for the response to request `id`.
    pub fn response(&mut self, id: i64) -> Value {
        let deadline = Instant::now() + TIMEOUT;
        if let Some(index) = self
            .backlog
            .iter()
            .position(|m| m.get("id") == Some(&json!(id)) && m.get("method").is_none())
        {
            return self.backlog.remove(index).expect("index is in range");
        }
        loop {
            let message = self
                .receive(deadline)
                .unwrap_or_else(|| panic!("no response to request {id}"));
            if message.get("id") == Some(&json!(id)) && message.get("method").is_none() {
                return message;
            }
            self.answer_server_request(&message);
            self.backlog.push_back(message);
        }
    }

    /// Waits for a message from the server (notification or request) with `method` for which
    /// `accept` holds, answering server requests on the way; returns it.
    pub fn wait_for(&mut self, method: &str, accept: impl Fn(&Value) -> bool) -> Value {
        let deadline = Instant::now() + TIMEOUT;
        let matches = |m: &Value| m.get("method") == Some(&json!(method)) && accept(m);
        if let Some(index) = self.backlog.iter().position(matches) {
            return self.backlog.remove(index).expect("index is in range");
        }
        loop {
            let message = self
                .receive(deadline)
                .unwrap_or_else(|| panic!("no {method} from the server"));
            self.answer_server_request(&message);
            if matches(&message) {
                return message;
            }
            self.backlog.push_back(message);
        }
    }

    fn receive(&mut self, deadline: Instant) -> Option<Value> {
        let left = deadline.saturating_duration_since(Instant::now());
        match self.incoming.recv_timeout(left) {
            Ok(message) => Some(message),
            Err(RecvTimeoutError::Timeout) | Err(RecvTimeoutError::Disconnected) => None,
        }
    }

    /// Server-to-client requests (registrations, progress) get an empty success.
    fn answer_server_request(&mut self, message: &Value) {
        if let (Some(id), Some(_)) = (message.get("id"), message.get("method")) {
            let id = id.clone();
            self.send(&json!({"jsonrpc": "2.0", "id": id, "result": null}));
        }
    }

    /// `initialize` + `initialized` with a workspace folder; `utf8` offers UTF-8 positions.
    pub fn initialize(&mut self, root: &Path, utf8: bool, options: Value) -> Value {
        let encodings = if utf8 {
            json!(["utf-8", "utf-16"])
        } else {
            json!(["utf-16"])
        };
        self.initialize_with(
            root,
            json!({"general": {"positionEncodings": encodings}}),
            options,
        )
    }

    /// `initialize` + `initialized` with a workspace folder and the given client capabilities.
    pub fn initialize_with(&mut self, root: &Path, capabilities: Value, options: Value) -> Value {
        let root_uri = file_uri(root);
        let response = self.request(
            "initialize",
            json!({
                "processId": null,
                "rootUri": root_uri,
                "workspaceFolders": [{"uri": root_uri, "name": "root"}],
                "capabilities": capabilities,
                "initializationOptions": options,
            }),
        );
        self.notify("initialized", json!({}));
        response
    }

    /// Opens a document with the text it has on disk.
    pub fn open(&mut self, path: &Path, version: i32) -> String {
        let text = std::fs::read_to_string(path).expect("the file exists");
        let uri = file_uri(path);
        self.notify(
            "textDocument/didOpen",
            json!({"textDocument": {"uri": uri, "languageId": "anyscript", "version": version, "text": text}}),
        );
        uri
    }

    /// Waits for `publishDiagnostics` of `uri` with `version` (any version if `None`) and
    /// returns its diagnostics.
    pub fn diagnostics(&mut self, uri: &str, version: Option<i64>) -> Vec<Value> {
        self.diagnostics_within(uri, version, TIMEOUT)
    }

    /// [`Self::diagnostics`], waiting up to `timeout` instead of [`TIMEOUT`] (a model made to
    /// be slow, on a busy machine).
    pub fn diagnostics_within(
        &mut self,
        uri: &str,
        version: Option<i64>,
        timeout: Duration,
    ) -> Vec<Value> {
        let deadline = Instant::now() + timeout;
        let matches = |message: &Value| {
            message.get("method") == Some(&json!("textDocument/publishDiagnostics"))
                && message["params"]["uri"] == json!(uri)
                && version.is_none_or(|v| message["params"]["version"] == json!(v))
        };
        if let Some(index) = self.backlog.iter().position(matches) {
            let message = self.backlog.remove(index).expect("index is in range");
            return message["params"]["diagnostics"]
                .as_array()
                .cloned()
                .unwrap_or_default();
        }
        loop {
            let message = self
                .receive(deadline)
                .unwrap_or_else(|| panic!("no diagnostics for {uri} (version {version:?})"));
            if matches(&message) {
                return message["params"]["diagnostics"]
                    .as_array()
                    .cloned()
                    .unwrap_or_default();
            }
            self.answer_server_request(&message);
            self.backlog.push_back(message);
        }
    }

    /// The last diagnostics published for `uri` once the server has been silent for `quiet`
    /// (earlier ones, and any left in the backlog, are dropped); `None` if none came.
    pub fn settled_diagnostics(&mut self, uri: &str, quiet: Duration) -> Option<Vec<Value>> {
        let is_publish = |message: &Value| {
            message.get("method") == Some(&json!("textDocument/publishDiagnostics"))
                && message["params"]["uri"] == json!(uri)
        };
        let mut last = None;
        self.backlog.retain(|message| {
            if is_publish(message) {
                last = Some(message.clone());
                false
            } else {
                true
            }
        });
        while let Some(message) = self.receive(Instant::now() + quiet) {
            if is_publish(&message) {
                last = Some(message);
            } else {
                self.answer_server_request(&message);
                self.backlog.push_back(message);
            }
        }
        last.map(|message| {
            message["params"]["diagnostics"]
                .as_array()
                .cloned()
                .unwrap_or_default()
        })
    }

    /// Sends one ranged (incremental) change of `uri` to `version`: the text between the
    /// 0-based `(line, character)` positions `start` and `end` becomes `text`.
    pub fn change(
        &mut self,
        uri: &str,
        version: i64,
        start: (usize, usize),
        end: (usize, usize),
        text: &str,
    ) {
        self.notify(
            "textDocument/didChange",
            json!({
                "textDocument": {"uri": uri, "version": version},
                "contentChanges": [{
                    "range": {
                        "start": {"line": start.0, "character": start.1},
                        "end": {"line": end.0, "character": end.1},
                    },
                    "text": text,
                }],
            }),
        );
    }

    /// Drops what the backlog holds (notifications no test step waits for), so that a long
    /// test does not search an ever longer backlog.
    pub fn clear_backlog(&mut self) {
        self.backlog.clear();
    }

    /// The server's resident memory in bytes (`/proc/PID/statm`), `None` where there is no
    /// `/proc` or the process is gone.
    pub fn resident_bytes(&self) -> Option<u64> {
        let statm = std::fs::read_to_string(format!("/proc/{}/statm", self.pid())).ok()?;
        let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
        // The page size of every Linux the tests run on; statm counts pages.
        Some(pages * 4096)
    }

    /// The server's process id (to read its memory use).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Whether the server process is still running.
    pub fn is_alive(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// `shutdown` + `exit`, and waits for the process.
    pub fn shutdown(mut self) {
        let _ = self.request("shutdown", Value::Null);
        self.notify("exit", Value::Null);
        let deadline = Instant::now() + Duration::from_secs(10);
        while Instant::now() < deadline {
            if let Ok(Some(_)) = self.child.try_wait() {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let _ = self.child.kill();
    }
}

impl Drop for LspClient {
    fn drop(&mut self) {
        let _ = self.child.kill();
    }
}

/// The `file://` URI of a path (as the server expects it).
pub fn file_uri(path: &Path) -> String {
    let path = path.canonicalize().unwrap_or_else(|_| path.to_owned());
    let mut uri = String::from("file://");
    for byte in path.to_string_lossy().bytes() {
        match byte {
            b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'/' | b'-' | b'_' | b'.' | b'~' => {
                uri.push(byte as char)
            }
            _ => uri.push_str(&format!("%{byte:02X}")),
        }
    }
    uri
}

/// The 0-based (line, character) of the first occurrence of `needle` in `text`, plus `shift`
/// characters (ASCII text).
pub fn position_of(text: &str, needle: &str, shift: usize) -> Value {
    let offset = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in the text"))
        + shift;
    let before = &text[..offset];
    let line = before.matches('\n').count();
    let character = before.rsplit('\n').next().map_or(0, str::len);
    json!({"line": line, "character": character})
}
