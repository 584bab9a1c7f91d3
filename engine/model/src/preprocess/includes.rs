//! `#include`, `#import` and `#path`: file paths written with path macros, resolved against
//! the including file, and the files they splice in.

use anyscript_syntax::diagnostics::Diagnostic;
use anyscript_syntax::source::{is_absolute, join_path_in, parent_dir};

use super::lexer::TokenKind;
use super::{FrameTokens, Include, MAX_FRAME_DEPTH, PTok, Preprocessor};

impl Preprocessor<'_> {
    /// Replaces `<NAME>` in a preprocessor string by the path `NAME` stands for.
    pub(super) fn expand_path_macros(&mut self, written: &str, at: &PTok) -> String {
        let mut result = String::with_capacity(written.len());
        let mut rest = written;
        while let Some(open) = rest.find('<') {
            let Some(close) = rest[open..].find('>') else {
                break;
            };
            let name = &rest[open + 1..open + close];
            let valid = !name.is_empty()
                && name
                    .bytes()
                    .all(|byte| byte.is_ascii_alphanumeric() || byte == b'_');
            result.push_str(&rest[..open]);
            if !valid {
                result.push_str(&rest[open..open + close + 1]);
            } else if let Some(value) = self.paths.get(name).cloned() {
                result.push_str(&value);
                // A path name that stands for a folder ends with a separator in AnyBody:
                // `"<DATASET_PATH>STL.any"` is a file in that folder.
                let next = rest[open + close + 1..].chars().next();
                if !matches!(next, Some('/' | '\\')) && self.is_directory(&value) {
                    result.push('/');
                }
            } else if let Some(value) = self.macro_string_value(name) {
                result.push_str(&value);
            } else {
                // At most two edits: <ANYBODY_PATH_BODY> is no slip of <ANYBODY_PATH_EXEDIR>.
                let hint = crate::catalog::closest(name, self.paths.keys().map(String::as_str))
                    .filter(|near| {
                        crate::catalog::levenshtein(&near.to_lowercase(), &name.to_lowercase()) <= 2
                    })
                    .map(|near| format!(". Did you mean <{near}>?"))
                    .unwrap_or_default();
                self.diagnostics.push(Diagnostic::error(
                    at.file,
                    Self::range(at),
                    "unknown-path-macro",
                    format!("Unknown path name <{name}>: no #path defines it{hint}"),
                ));
                result.push_str(&rest[open..open + close + 1]);
            }
            rest = &rest[open + close + 1..];
        }
        result.push_str(rest);
        result
    }

    /// Whether `path` names an existing folder.
    pub(super) fn is_directory(&mut self, path: &str) -> bool {
        match self.db.resolve(path) {
            Some(resolved) => self.db.provider().list_dir(&resolved).is_some(),
            None => false,
        }
    }

    /// The text of a macro whose body is one string literal.
    pub(super) fn macro_string_value(&self, name: &str) -> Option<String> {
        let definition = self.macros.get(name)?;
        definition.used.set(true);
        let body = &definition.body;
        match body.as_slice() {
            [token] if matches!(token.kind, TokenKind::String { .. }) => {
                Some(self.text_of(token).trim_matches('"').to_owned())
            }
            _ => None,
        }
    }

    pub(super) fn include(&mut self, directive: &PTok, import: bool) {
        let Some(operand) = self.directive_operand() else {
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                Self::range(directive),
                "preprocessor-syntax",
                "#include needs a file name in quotes",
            ));
            return;
        };
        let range = directive.start as usize..operand.end as usize;
        if !matches!(operand.kind, TokenKind::String { .. }) {
            // `#include Joints.any`: the rest of the line is the file name the quotes were
            // forgotten around, not code.
            let rest = self.rest_of_line();
            let end = rest
                .last()
                .filter(|last| last.file == directive.file)
                .map_or(range.end, |last| last.end as usize);
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range.start..end,
                "preprocessor-syntax",
                "#include needs a file name in quotes",
            ));
            return;
        }
        if operand.kind == (TokenKind::String { terminated: false }) {
            self.diagnostics.push(Diagnostic::error(
                operand.file,
                Self::range(&operand),
                "syntax-error",
                "Unterminated string: the line ends before the closing '\"'",
            ));
        }
        let written = self.text_of(&operand).trim_matches('"').to_owned();
        let reported = self.diagnostics.len();
        let expanded = self.expand_path_macros(&written, &operand);
        // A path name that is not defined was reported: that the file cannot be opened then
        // says nothing new.
        let unknown_path_name = self.diagnostics.len() > reported;
        let base = parent_dir(&self.db.file(directive.file).path).to_owned();
        let resolved = join_path_in(&base, expanded.trim(), self.db.style());
        let target = self.db.load(&resolved);
        let mut include = Include {
            from: directive.file,
            range: range.clone(),
            written: written.clone(),
            resolved: resolved.clone(),
            to: target,
        };
        let Some(target) = target else {
            self.includes.push(include);
            if unknown_path_name {
                return;
            }
            let why = self
                .db
                .unreadable(&resolved)
                .map(|reason| format!(" ({reason})"))
                .unwrap_or_default();
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range,
                "include-not-found",
                format!("Cannot open file : {written}{why}"),
            ));
            return;
        };
        if import && !self.imported.insert(target) {
            include.to = None;
            self.includes.push(include);
            return;
        }
        self.imported.insert(target);
        let cycle = self
            .frames
            .iter()
            .any(|frame| matches!(frame.tokens, FrameTokens::File(_)) && frame.file == target);
        self.includes.push(include);
        if cycle {
            let path = self.db.file(target).path.clone();
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range,
                "include-cycle",
                format!("Include cycle: {path} includes itself (directly or through other files)"),
            ));
            return;
        }
        if self.frames.len() >= MAX_FRAME_DEPTH {
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                range,
                "include-cycle",
                "Includes nest too deeply",
            ));
            return;
        }
        if !self.recursive_bodies.is_empty()
            && self.recursive_template_tokens > super::budget::MAX_RECURSIVE_TEMPLATE_TOKENS
        {
            if !self.recursive_includes_stopped {
                self.recursive_includes_stopped = true;
                self.diagnostics.push(Diagnostic::error(
                    directive.file,
                    range,
                    "expansion-limit",
                    format!(
                        "This #include is read inside class template instances made inside \
                         instances of their own template, which already make more than {} \
                         tokens; it and the rest like it are not read",
                        super::budget::MAX_RECURSIVE_TEMPLATE_TOKENS
                    ),
                ));
            }
            return;
        }
        self.push_file(target);
    }

    pub(super) fn path(&mut self, directive: &PTok) {
        let Some(name) = self.directive_name(directive, "#path needs a name and a value", true)
        else {
            return;
        };
        let written = self.rest_of_line();
        let name_text = self.text_of(&name).to_owned();
        // Macros expand first: a value may be a macro that stands for a string or a path name.
        let operands = self.expand_list(written.clone());
        let mut value = String::new();
        let mut expect_operand = true;
        let mut error = None;
        for operand in &operands {
            let text = self.text_of(operand).to_owned();
            if !expect_operand {
                if text == "+" {
                    expect_operand = true;
                } else {
                    error = Some(format!("unexpected '{text}' in #path value"));
                    break;
                }
                continue;
            }
            expect_operand = false;
            match operand.kind {
                TokenKind::String { terminated } => {
                    if !terminated {
                        // As in `#include`: an error, and the path read as far as it goes.
                        self.diagnostics.push(Diagnostic::error(
                            operand.file,
                            Self::range(operand),
                            "syntax-error",
                            "Unterminated string: the line ends before the closing '\"'",
                        ));
                    }
                    let expanded = self.expand_path_macros(text.trim_matches('"'), operand);
                    value.push_str(&expanded);
                }
                _ => {
                    error = Some(format!(
                        "'{text}' in a #path value is neither a string nor a path name"
                    ));
                    break;
                }
            }
        }
        if operands.is_empty() || expect_operand {
            error.get_or_insert_with(|| "#path needs a value".to_owned());
        }
        if let Some(message) = error {
            let end = written
                .last()
                .filter(|last| last.file == directive.file)
                .map_or(name.end, |last| last.end);
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                directive.start as usize..end as usize,
                "preprocessor-syntax",
                message,
            ));
            return;
        }
        let value = if is_absolute(&value.replace('\\', "/")) {
            join_path_in("/", &value, self.db.style())
        } else {
            join_path_in(
                parent_dir(&self.db.file(directive.file).path),
                &value,
                self.db.style(),
            )
        };
        self.define_path(name_text, value, Some(name.file), Self::range(&name));
    }
}
