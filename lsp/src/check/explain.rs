//! `lsp-check --explain CODE`: what a diagnostic code means, from the engine's registry (as
//! `ruff rule` does), so that a CI log's `error[unresolved-object]` can be looked up where it
//! is read.

use std::io::Write;

use engine::catalog::closest;
use engine::diagnostics::codes::{CODES, Code, lookup};

use super::Status;

/// Prints the registry's entry for `name` to `out`; an unknown code is a usage error on `err`
/// with the nearest registered code as a hint.
pub fn explain(name: &str, out: &mut dyn Write, err: &mut dyn Write) -> Status {
    let Some(code) = lookup(name.trim()) else {
        let hint = closest(name.trim(), CODES.iter().map(|code| code.name))
            .map(|near| format!("; did you mean `{near}`?"))
            .unwrap_or_default();
        // Nothing more can be reported when stderr itself fails.
        let _ = writeln!(err, "lsp-check: unknown diagnostic code `{name}`{hint}");
        return Status::Failure;
    };
    match writeln!(out, "{}", render(code)) {
        Ok(()) => Status::Clean,
        Err(_) => Status::Failure,
    }
}

/// The entry as text: the code, its severity and origin, its description, and its example
/// model indented.
fn render(code: &Code) -> String {
    let example: Vec<String> = code
        .example
        .lines()
        .map(|line| format!("    {line}").trim_end().to_owned())
        .collect();
    format!(
        "{} ({}; {})\n\n{}\n\nExample:\n\n{}",
        code.name,
        code.severity.as_str(),
        code.origin.title(),
        code.description,
        example.join("\n")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_registered_code_is_explained() {
        for code in CODES {
            let (mut out, mut err) = (Vec::new(), Vec::new());
            assert_eq!(explain(code.name, &mut out, &mut err), Status::Clean);
            let text = String::from_utf8(out).expect("UTF-8");
            assert!(text.starts_with(code.name), "{text}");
            assert!(text.contains(code.description), "{text}");
            assert!(err.is_empty());
        }
    }

    #[test]
    fn an_unknown_code_is_a_usage_error_with_a_hint() {
        let (mut out, mut err) = (Vec::new(), Vec::new());
        assert_eq!(
            explain("unresolved-objekt", &mut out, &mut err),
            Status::Failure
        );
        assert!(out.is_empty());
        let message = String::from_utf8(err).expect("UTF-8");
        assert!(
            message.contains("did you mean `unresolved-object`"),
            "{message}"
        );
    }
}
