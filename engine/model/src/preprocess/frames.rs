//! The token streams the preprocessor reads from: a stack of frames, each a file, a macro's
//! expansion or a template's body, with the conditional state that decides what is read.

use rustc_hash::FxHashMap as HashMap;
use std::rc::Rc;

use anyscript_syntax::diagnostics::Diagnostic;
use anyscript_syntax::source::FileId;

use super::lexer::{Token, tokenize};
use super::{Frame, FrameTokens, NO_EXPANSION, PTok, Preprocessor};

impl Preprocessor<'_> {
    pub(super) fn lex_file(&mut self, file: FileId) -> Rc<Vec<Token>> {
        if let Some(tokens) = self.lexed.get(&file) {
            return tokens.clone();
        }
        let tokens = Rc::new(tokenize(&self.db.file(file).text));
        self.lexed.insert(file, tokens.clone());
        tokens
    }

    pub(super) fn push_file(&mut self, file: FileId) {
        let tokens = self.lex_file(file);
        self.frames.push(Frame {
            tokens: FrameTokens::File(tokens),
            file,
            pos: 0,
            cond_base: self.conds.len(),
            macro_name: None,
            scope: None,
            directives: true,
            expansion: NO_EXPANSION,
        });
        self.force_space = true;
    }

    pub(super) fn push_tokens(&mut self, tokens: Vec<PTok>, directives: bool) {
        let file = tokens.first().map_or(self.main, |token| token.file);
        self.frames.push(Frame {
            tokens: FrameTokens::Tokens(Rc::new(tokens)),
            file,
            pos: 0,
            cond_base: self.conds.len(),
            macro_name: None,
            scope: None,
            directives,
            expansion: NO_EXPANSION,
        });
    }

    pub(super) fn frame_token(&self, frame: &Frame, index: usize) -> Option<PTok> {
        match &frame.tokens {
            FrameTokens::File(tokens) => {
                tokens.get(index).map(|token| self.ptok(frame.file, token))
            }
            FrameTokens::Tokens(tokens) => tokens.get(index).cloned().map(|mut token| {
                if frame.expansion != NO_EXPANSION && token.expansion == NO_EXPANSION {
                    token.expansion = frame.expansion;
                }
                token
            }),
        }
    }

    /// The next token of the input, directives not processed. `None` at the end of the input
    /// (or of the token list being expanded).
    pub(super) fn next_raw(&mut self) -> Option<PTok> {
        self.next_raw_from().map(|(token, _)| token)
    }

    /// Like [`Self::next_raw`], and also whether the frame the token came from processes
    /// directives (files and template bodies do, macro expansions do not).
    pub(super) fn next_raw_from(&mut self) -> Option<(PTok, bool)> {
        loop {
            let depth = self.frames.len();
            let frame = self.frames.last()?;
            if frame.pos < frame.len() {
                let index = frame.pos;
                let directives = frame.directives;
                let token = self.frame_token(frame, index);
                if let Some(frame) = self.frames.last_mut() {
                    frame.pos += 1;
                }
                return token.map(|token| (token, directives));
            }
            if depth <= self.floor + 1 && self.floor > 0 {
                return None;
            }
            self.pop_frame();
        }
    }

    /// The token `next_raw` would return, without taking it, looking through exhausted frames.
    pub(super) fn peek_raw(&self) -> Option<PTok> {
        for (depth, frame) in self.frames.iter().enumerate().rev() {
            if frame.pos < frame.len() {
                return self.frame_token(frame, frame.pos);
            }
            if depth < self.floor + 1 && self.floor > 0 {
                return None;
            }
        }
        None
    }

    pub(super) fn pop_frame(&mut self) {
        let Some(frame) = self.frames.pop() else {
            return;
        };
        if matches!(frame.tokens, FrameTokens::File(_)) {
            // A file must close the conditionals it opens.
            while self.conds.len() > frame.cond_base {
                if let Some(cond) = self.conds.pop() {
                    self.diagnostics.push(Diagnostic::error(
                        cond.file,
                        cond.range,
                        "unterminated-conditional",
                        "#if without #endif: the conditional is still open at the end of the file",
                    ));
                }
            }
            self.force_space = true;
        }
        if matches!(frame.tokens, FrameTokens::Tokens(_)) && frame.scope.is_some() {
            self.template_depth = self.template_depth.saturating_sub(1);
            if self.recursive_bodies.last() == Some(&frame.expansion) {
                self.recursive_bodies.pop();
            }
        }
    }

    pub(super) fn current_scope(&self) -> Option<&Rc<HashMap<String, Vec<PTok>>>> {
        self.frames
            .iter()
            .rev()
            .find_map(|frame| frame.scope.as_ref())
    }

    pub(super) fn macro_disabled(&self, name: &str) -> bool {
        self.frames
            .iter()
            .any(|frame| frame.macro_name.as_deref() == Some(name))
    }

    pub(super) fn active(&self) -> bool {
        self.conds.last().is_none_or(|cond| cond.active)
    }
}
