//! Directives: which one a `#word` is, the operands on its line, and the braces and inactive
//! ranges recorded as the active tokens go by.

use anyscript_syntax::diagnostics::Diagnostic;
use anyscript_syntax::source::FileId;

use super::lexer::{TokenKind, hash_word};
use super::{NO_EXPANSION, PTok, Preprocessor, is_conditional};

impl Preprocessor<'_> {
    /// The rest of the directive's line, from the frame the directive is in.
    pub(super) fn rest_of_line(&mut self) -> Vec<PTok> {
        let mut tokens = Vec::new();
        while let Some(frame) = self.frames.last() {
            if frame.pos >= frame.len() {
                break;
            }
            let Some(token) = self.frame_token(frame, frame.pos) else {
                break;
            };
            if token.line_start {
                break;
            }
            if let Some(frame) = self.frames.last_mut() {
                frame.pos += 1;
            }
            tokens.push(token);
        }
        tokens
    }

    /// The next token of the directive's frame, if it is on the directive's line.
    pub(super) fn directive_operand(&mut self) -> Option<PTok> {
        let frame = self.frames.last()?;
        let token = self.frame_token(frame, frame.pos)?;
        if token.line_start {
            return None;
        }
        if let Some(frame) = self.frames.last_mut() {
            frame.pos += 1;
        }
        Some(token)
    }

    /// The name after a directive; without one, reports `message` at the directive and, for a
    /// line-bounded directive (`skip_line`), drops the rest of its line.
    pub(super) fn directive_name(
        &mut self,
        directive: &PTok,
        message: &str,
        skip_line: bool,
    ) -> Option<PTok> {
        let name = self
            .directive_operand()
            .filter(|t| t.kind == TokenKind::Ident);
        if name.is_none() {
            if skip_line {
                self.rest_of_line();
            }
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                Self::range(directive),
                "preprocessor-syntax",
                message,
            ));
        }
        name
    }

    /// The next token with directives processed and inactive branches skipped.
    pub(super) fn next_active(&mut self) -> Option<PTok> {
        loop {
            if self.gave_up {
                return None;
            }
            let (token, directives) = self.next_raw_from()?;
            if directives && token.kind == TokenKind::HashWord {
                let text = self.text_of(&token).to_owned();
                let word = hash_word(&text).to_owned();
                if is_conditional(&word) {
                    self.conditional(&word, &token);
                    self.force_space = true;
                    continue;
                }
                if !self.active() {
                    self.skip(&token);
                    continue;
                }
                match word.as_str() {
                    "include" | "import" => {
                        self.include(&token, word == "import");
                        self.force_space = true;
                        continue;
                    }
                    "define" => {
                        self.define(&token);
                        self.force_space = true;
                        continue;
                    }
                    "undef" => {
                        self.undef(&token);
                        self.force_space = true;
                        continue;
                    }
                    "path" => {
                        self.path(&token);
                        self.force_space = true;
                        continue;
                    }
                    "class_template" => {
                        self.class_template(&token);
                        self.force_space = true;
                        continue;
                    }
                    "var" | "default" => return Some(token),
                    _ if token.line_start => {
                        self.unknown_directive(&token, &text);
                        self.force_space = true;
                        continue;
                    }
                    _ => return Some(token),
                }
            }
            if !self.active() {
                self.skip(&token);
                continue;
            }
            if token.kind == TokenKind::Punct && token.expansion == NO_EXPANSION {
                self.count_brace(&token);
            }
            return Some(token);
        }
    }

    pub(super) fn count_brace(&mut self, token: &PTok) {
        let text = self.text_of(token);
        if text != "{" && text != "}" {
            return;
        }
        let opens = text == "{";
        let range = Self::range(token);
        let line_start = self.line_start(token.file, range.start);
        let source = &self.db.file(token.file).text;
        let indent = source[line_start..range.start]
            .chars()
            .take_while(|c| *c == ' ' || *c == '\t')
            .count();
        let count = self.braces.entry(token.file).or_default();
        if opens {
            count.open.push((indent, range));
            return;
        }
        match count.open.pop() {
            Some((open_indent, open_range)) => {
                if open_indent != indent && count.misaligned.is_none() {
                    count.misaligned = Some((range, open_range));
                }
            }
            None => {
                count.below += 1;
                if count.extra_close.is_none() {
                    count.extra_close = Some(range);
                }
            }
        }
    }

    /// The offset where the line holding `offset` of `file` starts. Braces come in file order,
    /// so the search goes on from the last one (a file on one line with 200,000 braces would
    /// otherwise be searched back 200,000 times).
    fn line_start(&mut self, file: FileId, offset: usize) -> usize {
        let source = &self.db.file(file).text;
        let (from, known) = match self.last_line_start {
            Some((last_file, searched, start)) if last_file == file && searched <= offset => {
                (searched, start)
            }
            _ => (0, 0),
        };
        let start = source[from..offset]
            .rfind('\n')
            .map_or(known, |at| from + at + 1);
        self.last_line_start = Some((file, offset, start));
        start
    }

    pub(super) fn skip(&mut self, token: &PTok) {
        let range = Self::range(token);
        if let Some((file, last)) = self.inactive.last_mut()
            && *file == token.file
            && last.end <= range.start
        {
            let between = &self.db.file(token.file).text[last.end..range.start];
            if !between.contains("#") || between.trim().is_empty() {
                last.end = range.end;
                return;
            }
        }
        self.inactive.push((token.file, range));
    }

    pub(super) fn unknown_directive(&mut self, token: &PTok, text: &str) {
        let rest = self.rest_of_line();
        let end = rest.last().map_or(token.end, |last| last.end);
        self.diagnostics.push(Diagnostic::error(
            token.file,
            token.start as usize..end as usize,
            "unknown-directive",
            format!("Unknown directive '{}'", text.trim()),
        ));
    }
}
