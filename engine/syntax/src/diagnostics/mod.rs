//! The one diagnostic type of every layer (preprocessor, syntax, model, checks, mechanics): a
//! file, a byte range in that file's original text, a severity, a stable code and a message,
//! with related locations. The CLI renders it in each output format and the server as LSP
//! diagnostics; neither invents its own.

pub mod codes;

use std::ops::Range;

use crate::source::FileId;

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The model does not load in AnyBody.
    Error,
    /// Legal but suspicious, or deprecated.
    Warning,
    /// A hint.
    Info,
}

impl Severity {
    /// The word AnyBody's message lines start with: `ERROR`, `WARNING`, `NOTICE` (AnyBody's
    /// notices are our infos).
    pub fn anybody_label(self) -> &'static str {
        match self {
            Severity::Error => "ERROR",
            Severity::Warning => "WARNING",
            Severity::Info => "NOTICE",
        }
    }

    /// The lower-case name used by the JSON output (`error`, `warning`, `info`).
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Info => "info",
        }
    }
}

/// A location that explains a diagnostic (the first declaration of a duplicate, the include
/// that leads to an error, the macro a token came from).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Related {
    /// File of the location.
    pub file: FileId,
    /// Byte range in that file.
    pub range: Range<usize>,
    /// What the location is.
    pub message: String,
}

/// What a message of a study run carries beyond its place and text: AnyBody's code, the time
/// step and the object it concerns, and the whole line as AnyBody prints it.
#[derive(Debug, Clone, PartialEq)]
pub struct RunDetail {
    /// AnyBody's code (`OBJ.MCH.MUS1`) where docs/mechanics.md §3.4 records one.
    pub anybody_code: Option<String>,
    /// The time step (0-based) it concerns.
    pub step: Option<usize>,
    /// The time it concerns.
    pub t: Option<f64>,
    /// The object the message is about (absolute name), when it is about one rather than the
    /// study.
    pub object: Option<String>,
    /// The whole line as AnyBody prints it.
    pub rendered: String,
    /// Whether the diagnostic's file and range name a place in the analysed files (a run's
    /// message may name none: a study that is not found).
    pub placed: bool,
}

// A run's times are finite, so equality is an equivalence on them.
impl Eq for RunDetail {}

/// One finding about a model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// File the diagnostic points at.
    pub file: FileId,
    /// Byte range in the original text of `file`.
    pub range: Range<usize>,
    /// Error, warning or info.
    pub severity: Severity,
    /// Stable identifier of the kind of finding (`unresolved-object`, `include-not-found`, ...).
    pub code: &'static str,
    /// The message, in AnyBody's words where docs/mechanics.md records them.
    pub message: String,
    /// Locations that explain it.
    pub related: Vec<Related>,
    /// What a message of a study run adds (none for the other diagnostics).
    pub run: Option<Box<RunDetail>>,
}

impl Diagnostic {
    /// A diagnostic with no related locations. `code` must be in the [`codes`] registry.
    pub fn new(
        file: FileId,
        range: Range<usize>,
        severity: Severity,
        code: &'static str,
        message: impl Into<String>,
    ) -> Self {
        debug_assert!(
            codes::is_registered(code),
            "diagnostic code '{code}' is not in the registry (anyscript_syntax::diagnostics::codes)"
        );
        Diagnostic {
            file,
            range,
            severity,
            code,
            message: message.into(),
            related: Vec::new(),
            run: None,
        }
    }

    /// An error with no related locations.
    pub fn error(
        file: FileId,
        range: Range<usize>,
        code: &'static str,
        message: impl Into<String>,
    ) -> Self {
        Diagnostic::new(file, range, Severity::Error, code, message)
    }

    /// A warning with no related locations.
    pub fn warning(
        file: FileId,
        range: Range<usize>,
        code: &'static str,
        message: impl Into<String>,
    ) -> Self {
        Diagnostic::new(file, range, Severity::Warning, code, message)
    }

    /// A message of a study run with the code `code`, at `place` when it has one.
    pub fn run_message(
        severity: Severity,
        place: Option<(FileId, Range<usize>)>,
        code: &'static str,
        message: impl Into<String>,
        detail: RunDetail,
    ) -> Self {
        let placed = place.is_some();
        let (file, range) = place.unwrap_or((FileId(0), 0..0));
        Diagnostic {
            severity,
            run: Some(Box::new(RunDetail { placed, ..detail })),
            ..Diagnostic::error(file, range, code, message)
        }
    }

    /// The line a run prints for it (its message for the other diagnostics).
    pub fn rendered(&self) -> &str {
        self.run.as_ref().map_or(&self.message, |run| &run.rendered)
    }

    /// AnyBody's code of a run's message, where it has one.
    pub fn anybody_code(&self) -> Option<&str> {
        self.run.as_ref()?.anybody_code.as_deref()
    }

    /// The time step a run's message concerns.
    pub fn step(&self) -> Option<usize> {
        self.run.as_ref()?.step
    }

    /// The time a run's message concerns.
    pub fn time(&self) -> Option<f64> {
        self.run.as_ref()?.t
    }

    /// The object a run's message is about (absolute name).
    pub fn object(&self) -> Option<&str> {
        self.run.as_ref()?.object.as_deref()
    }

    /// The file and range it points at, unless it is a run's message that names no place.
    pub fn place(&self) -> Option<(FileId, Range<usize>)> {
        let placed = self.run.as_ref().is_none_or(|run| run.placed);
        placed.then(|| (self.file, self.range.clone()))
    }

    /// Adds a related location.
    pub fn with_related(
        mut self,
        file: FileId,
        range: Range<usize>,
        message: impl Into<String>,
    ) -> Self {
        self.related.push(Related {
            file,
            range,
            message: message.into(),
        });
        self
    }
}
