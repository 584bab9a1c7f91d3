//! Integration tests of the formatter, one binary (each module one concern).

mod format_corpus;
mod format_fuzz;
mod format_rules;
