//! `--warnings-as-errors`, `--error CODE`, `--warn CODE` and `--ignore CODE`: the severity a
//! team wants for a code, over the one the engine gives it (as ruff's `select`/`ignore`).
//!
//! `--warnings-as-errors` makes every warning an error; the per-code flags then apply on top
//! of it, in the order they are given on the command line, so a later flag for a code wins
//! over an earlier one (`--ignore possible-typo --error possible-typo` reports it as an
//! error). A code the engine does not know is refused with the codes close to it, so that a
//! misspelt flag does not silently do nothing.

use engine::diagnostics::Severity;
use engine::diagnostics::codes;

use super::models::Finding;

/// What a per-code flag asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// `--error CODE`: report it as an error.
    Error,
    /// `--warn CODE`: report it as a warning.
    Warn,
    /// `--ignore CODE`: do not report it.
    Ignore,
}

/// The severities of one run: `--warnings-as-errors` and the per-code flags, in order.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Policy {
    /// Every warning becomes an error (before the per-code flags).
    pub warnings_as_errors: bool,
    /// Each code's flag, the last given for it.
    overrides: Vec<(&'static str, Level)>,
}

impl Policy {
    /// The policy of `--warnings-as-errors` and the per-code flags, given as (position on the
    /// command line, level, value): a value may be a comma-separated list. The error is the
    /// message to print for an unknown code.
    pub fn new(
        warnings_as_errors: bool,
        mut flags: Vec<(usize, Level, String)>,
    ) -> Result<Policy, String> {
        flags.sort_by_key(|(position, _, _)| *position);
        let mut policy = Policy {
            warnings_as_errors,
            overrides: Vec::new(),
        };
        for (_, level, value) in flags {
            for name in value.split(',').map(str::trim).filter(|n| !n.is_empty()) {
                let code = codes::lookup(name).ok_or_else(|| unknown_code(name))?;
                policy.overrides.retain(|(known, _)| *known != code.name);
                policy.overrides.push((code.name, level));
            }
        }
        Ok(policy)
    }

    /// Whether the policy changes nothing.
    pub fn is_default(&self) -> bool {
        !self.warnings_as_errors && self.overrides.is_empty()
    }

    /// The severity a finding of `code` reported as `severity` gets; `None` to drop it.
    pub fn severity(&self, code: &str, severity: Severity) -> Option<Severity> {
        let severity = if self.warnings_as_errors && severity == Severity::Warning {
            Severity::Error
        } else {
            severity
        };
        match self.overrides.iter().find(|(known, _)| *known == code) {
            Some((_, Level::Error)) => Some(Severity::Error),
            Some((_, Level::Warn)) => Some(Severity::Warning),
            Some((_, Level::Ignore)) => None,
            None => Some(severity),
        }
    }

    /// Applies the policy to `findings`: severities changed, ignored ones dropped.
    pub fn apply(&self, findings: &mut Vec<Finding>) {
        if self.is_default() {
            return;
        }
        findings.retain_mut(
            |finding| match self.severity(finding.code, finding.severity) {
                Some(severity) => {
                    finding.severity = severity;
                    true
                }
                None => false,
            },
        );
    }
}

/// The message for a code that is not registered, with the registered codes close to it.
fn unknown_code(name: &str) -> String {
    let limit = engine::catalog::max_suggestion_distance(name).max(3);
    let lowered = name.to_lowercase();
    let mut close: Vec<(usize, &str)> = codes::CODES
        .iter()
        .map(|code| {
            let distance = engine::catalog::levenshtein(&lowered, code.name);
            let contains = code.name.contains(&lowered) || lowered.contains(code.name);
            (if contains { 0 } else { distance }, code.name)
        })
        .filter(|(distance, _)| *distance <= limit)
        .collect();
    close.sort();
    let names: Vec<&str> = close.iter().take(5).map(|(_, name)| *name).collect();
    if names.is_empty() {
        format!("unknown diagnostic code '{name}' (docs/diagnostics.md lists every code)")
    } else {
        format!(
            "unknown diagnostic code '{name}'; did you mean {}? (docs/diagnostics.md lists every code)",
            names
                .iter()
                .map(|n| format!("'{n}'"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flag(position: usize, level: Level, value: &str) -> (usize, Level, String) {
        (position, level, value.to_owned())
    }

    #[test]
    fn later_flags_win_and_lists_split() {
        let policy = Policy::new(
            false,
            vec![
                flag(5, Level::Error, "possible-typo"),
                flag(1, Level::Ignore, "possible-typo, implicit-folder"),
            ],
        )
        .expect("known codes");
        assert_eq!(
            policy.severity("possible-typo", Severity::Warning),
            Some(Severity::Error)
        );
        assert_eq!(policy.severity("implicit-folder", Severity::Warning), None);
        assert_eq!(
            policy.severity("unresolved-object", Severity::Error),
            Some(Severity::Error)
        );
    }

    #[test]
    fn per_code_flags_apply_after_warnings_as_errors() {
        let policy =
            Policy::new(true, vec![flag(1, Level::Warn, "implicit-folder")]).expect("known");
        assert_eq!(
            policy.severity("possible-typo", Severity::Warning),
            Some(Severity::Error)
        );
        assert_eq!(
            policy.severity("implicit-folder", Severity::Warning),
            Some(Severity::Warning)
        );
        assert_eq!(
            policy.severity("unresolved-object", Severity::Error),
            Some(Severity::Error)
        );
    }

    #[test]
    fn unknown_codes_are_refused_with_close_ones() {
        let error = Policy::new(false, vec![flag(1, Level::Error, "posible-typo")])
            .expect_err("not a code");
        assert!(error.contains("'posible-typo'"), "{error}");
        assert!(error.contains("'possible-typo'"), "{error}");
        let error =
            Policy::new(false, vec![flag(1, Level::Ignore, "zzzzzz")]).expect_err("not a code");
        assert!(error.contains("lists every code"), "{error}");
    }
}
