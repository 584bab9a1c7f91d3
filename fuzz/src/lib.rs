//! What the fuzz targets share: reading a fuzz input as a multi-file model, running the work on
//! a thread with the stack the tools give every analysing thread, and the invariants every
//! diagnostic must keep.
//!
//! An input is a fixture in the repository's multi-file convention (`//- /path` starts a file,
//! its text runs to the next such line); an input without such a line is one file,
//! [`MAIN_PATH`]. The first file is the main file. A first line `//! -D NAME=VALUE -p NAME=DIR`
//! sets the analysis's defines and path macros, as `lsp-check -D`/`-p` do. Seeds are made from
//! the repository's own models by `fuzz/run`.

use engine::analysis::{Analysis, AnalysisOptions};
use engine::source::{MemoryFiles, normalize_path};

/// The main file of an input that names no files.
pub const MAIN_PATH: &str = "/m/main.any";

/// The files of one fuzz input, in order, the main file first.
pub struct Files {
    /// `(path, text)`, as the input spells them.
    pub files: Vec<(String, String)>,
}

impl Files {
    /// Reads `data` (lossily, as the tools read a file that is neither UTF-8 nor Latin-1 they
    /// would decode otherwise; the decoding itself has its own target in `parse`).
    pub fn from_bytes(data: &[u8]) -> Files {
        Files::from_text(&String::from_utf8_lossy(data))
    }

    /// Reads a fixture text.
    pub fn from_text(text: &str) -> Files {
        let mut files: Vec<(String, String)> = Vec::new();
        for line in text.split_inclusive('\n') {
            if let Some(path) = line.trim_start().strip_prefix("//- ") {
                files.push((path.trim().to_owned(), String::new()));
            } else if let Some((_, body)) = files.last_mut() {
                body.push_str(line);
            } else {
                files.push((MAIN_PATH.to_owned(), line.to_owned()));
            }
        }
        if files.is_empty() {
            files.push((MAIN_PATH.to_owned(), String::new()));
        }
        Files { files }
    }

    /// The options of the header line `//! -D NAME[=VALUE] -p NAME=DIR ...`, if the input
    /// starts with one.
    pub fn options(&self) -> AnalysisOptions {
        let mut options = AnalysisOptions::default();
        let Some(header) = self.files[0]
            .1
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("//! "))
        else {
            return options;
        };
        let mut words = header.split_whitespace();
        while let Some(flag) = words.next() {
            let Some(setting) = words.next() else { break };
            let (name, value) = match setting.split_once('=') {
                Some((name, value)) => (name.to_owned(), Some(value.to_owned())),
                None => (setting.to_owned(), None),
            };
            match flag {
                "-D" => options.preprocess.defines.push((name, value)),
                "-p" => options
                    .preprocess
                    .paths
                    .push((name, value.unwrap_or_default())),
                _ => {}
            }
        }
        options
    }

    /// The main file's normalised path.
    pub fn main_path(&self) -> String {
        normalize_path(&self.files[0].0)
    }

    /// The files as a virtual file system.
    pub fn memory(&self) -> MemoryFiles {
        let mut memory = MemoryFiles::new();
        for (path, text) in &self.files {
            memory.insert(path, text);
        }
        memory
    }
}

/// The stack of every thread of the tools that analyses a model (`anyscript_lsp::guard`): the
/// depth bounds of the engine are measured against it, so the targets run with it too (a
/// fuzzer's main thread has 8 MiB, less under the address sanitizer's larger frames).
pub const STACK_SIZE: usize = anyscript_lsp::guard::THREAD_STACK_SIZE;

/// Runs `work` on a thread with [`STACK_SIZE`] of stack and returns what it returns. A panic
/// on that thread reaches libFuzzer's panic hook, which aborts: the crash is reported with the
/// input, as on the fuzzer's own thread.
pub fn on_big_stack<T: Send>(work: impl FnOnce() -> T + Send) -> T {
    // The engine's parallel loops run on rayon's global pool: its threads need the stack too.
    static SIZED: std::sync::Once = std::sync::Once::new();
    SIZED.call_once(anyscript_lsp::guard::size_rayon_threads);
    std::thread::scope(|scope| {
        std::thread::Builder::new()
            .stack_size(STACK_SIZE)
            .spawn_scoped(scope, work)
            .expect("a thread for the fuzz input")
            .join()
            .unwrap_or_else(|payload| std::panic::resume_unwind(payload))
    })
}

/// Every diagnostic of `analysis` lies inside its file, on character boundaries.
pub fn assert_diagnostics_in_bounds(analysis: &Analysis) {
    for diagnostic in &analysis.diagnostics {
        let file = analysis.file(diagnostic.file);
        let range = &diagnostic.range;
        assert!(range.start <= range.end, "reversed range: {diagnostic:?}");
        assert!(
            range.end <= file.text.len(),
            "{diagnostic:?} past the end of {} ({} bytes)",
            file.path,
            file.text.len()
        );
        assert!(
            file.text.is_char_boundary(range.start) && file.text.is_char_boundary(range.end),
            "{diagnostic:?} splits a character of {}",
            file.path
        );
    }
}
