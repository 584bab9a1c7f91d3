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
    /// The message, in AnyBody's words where the reference records them.
    pub message: String,
    /// Locations that explain it.
    pub related: Vec<Related>,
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
