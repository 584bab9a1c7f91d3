//! The unit's text: the token stream after every directive and expansion, printed with the
//! spacing the unit parse needs and a source-map entry per token.

use std::sync::Arc;

use anyscript_syntax::diagnostics::Diagnostic;

use super::lexer::{TokenKind, tokenize};
use super::{MAX_UNIT_TOKENS, MapEntry, NO_EXPANSION, PTok, Preprocessor, TokText, owned};

impl Preprocessor<'_> {
    /// The next token of the unit: expanded, with `##` outside macros pasted.
    pub(super) fn next_unit_token(&mut self) -> Option<PTok> {
        let token = match self.pending.pop_front() {
            Some(token) => token,
            None => self.next_expanded()?,
        };
        if self
            .peek_raw()
            .is_some_and(|next| next.kind == TokenKind::Paste)
        {
            // `Marker##X` in a template body: paste with the next token (a parameter is
            // replaced first, a macro is not).
            let mut left = token;
            while self
                .peek_raw()
                .is_some_and(|next| next.kind == TokenKind::Paste)
            {
                self.next_raw();
                let Some(right) = self.next_raw() else {
                    break;
                };
                let right_text = self.text_of(&right).to_owned();
                let right = match self
                    .current_scope()
                    .and_then(|scope| scope.get(&right_text))
                {
                    Some(value) if !value.is_empty() => {
                        let value = value.clone();
                        let mut joined = value[0].clone();
                        if value.len() > 1 {
                            let text: String = value
                                .iter()
                                .map(|token| self.text_of(token).to_owned())
                                .collect();
                            joined = owned(TokenKind::Ident, &text, &right);
                        }
                        joined
                    }
                    _ => right,
                };
                left = self.paste(&left, &right);
            }
            return Some(left);
        }
        Some(token)
    }

    pub(super) fn run(&mut self) {
        self.push_file(self.main);
        while let Some(token) = self.next_unit_token() {
            if self.at_statement_start && token.kind == TokenKind::Ident {
                let name = self.text_of(&token).to_owned();
                if self.templates.contains_key(&name) && self.try_instance(&name, &token) {
                    continue;
                }
            }
            self.settle_budget(&token);
            self.emit(&token);
            if !self.recursive_bodies.is_empty() {
                self.recursive_template_tokens += 1;
                if self.recursive_template_tokens
                    == super::budget::MAX_RECURSIVE_TEMPLATE_TOKENS + 1
                {
                    self.stop_recursive_bodies(&token);
                }
            }
            if self.emitted_tokens > MAX_UNIT_TOKENS {
                self.gave_up = true;
                self.diagnostics.push(Diagnostic::error(
                    token.file,
                    Self::range(&token),
                    "expansion-limit",
                    format!(
                        "The model expands to more than {} million tokens: a macro or class \
                         template expands without end",
                        MAX_UNIT_TOKENS / 1_000_000
                    ),
                ));
                break;
            }
        }
    }

    pub(super) fn emit(&mut self, token: &PTok) {
        if token.kind == (TokenKind::String { terminated: false }) {
            self.emit_unterminated_string(token);
            return;
        }
        // The token's text is emitted from where it is, not copied first: a full-body unit is
        // a million tokens.
        let source_text;
        let text = match &token.text {
            TokText::Source => {
                source_text = Arc::clone(&self.db.file(token.file).text);
                source_text
                    .get(token.start as usize..token.end as usize)
                    .unwrap_or("")
            }
            TokText::Owned(text) => text,
        };
        self.emit_text(token, text);
    }

    /// `"text` with no closing quote on its line: reported, and closed in the unit so that the
    /// parse goes on with the next line. The usual slip is `"text;`, where the `;` that ends the
    /// statement is taken into the string; it is given back to the statement.
    pub(super) fn emit_unterminated_string(&mut self, token: &PTok) {
        self.diagnostics.push(Diagnostic::error(
            token.file,
            Self::range(token),
            "syntax-error",
            "Unterminated string: the line ends before the closing '\"'",
        ));
        let text = self.text_of(token).to_owned();
        let content = text.trim_end();
        match content.strip_suffix(';') {
            Some(before)
                if matches!(token.text, TokText::Source) && token.expansion == NO_EXPANSION =>
            {
                let mut string = token.clone();
                string.end = token.start + before.len() as u32;
                self.emit_text(&string, &format!("{before}\""));
                let mut semicolon = token.clone();
                semicolon.kind = TokenKind::Punct;
                semicolon.start = string.end;
                semicolon.end = string.end + 1;
                semicolon.space_before = false;
                semicolon.line_start = false;
                self.emit_text(&semicolon, ";");
            }
            _ => self.emit_text(token, &format!("{content}\"")),
        }
    }

    pub(super) fn emit_text(&mut self, token: &PTok, text: &str) {
        if !self.text.is_empty() {
            if token.line_start && token.expansion == NO_EXPANSION {
                self.text.push('\n');
            } else if token.space_before || self.force_space {
                self.text.push(' ');
            }
        }
        self.force_space = false;
        let unit_start = self.text.len() as u32;
        self.text.push_str(text);
        if let Some(stream) = &mut self.stream
            && self.text.len() - stream.sent >= super::STREAM_PIECE_BYTES
            && !stream.send_rest(&self.text)
        {
            // The parse that read the pieces is gone: write the text alone.
            self.stream = None;
        }
        self.map.push(MapEntry {
            unit_start,
            unit_len: text.len() as u32,
            file: token.file,
            source_start: token.start,
            source_len: token.end - token.start,
            expansion: token.expansion,
        });
        self.emitted_tokens += 1;
        self.at_statement_start = token.kind == TokenKind::Punct && matches!(text, ";" | "{" | "}");
    }

    pub(super) fn synthetic(&self, text: &str, at: &PTok, expansion: u32) -> PTok {
        let kind = tokenize(text)
            .first()
            .map_or(TokenKind::Punct, |token| token.kind);
        let mut token = owned(kind, text, at);
        token.expansion = expansion;
        token
    }
}
