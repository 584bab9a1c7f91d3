//! `#if`, `#ifdef`, `#ifndef`, `#ifpathexists` and their `#elif`, `#else` and `#endif`: the
//! conditional stack and the value of a condition.

use anyscript_syntax::diagnostics::Diagnostic;
use anyscript_syntax::source::{join_path, parent_dir};

use super::condition::{self, CondToken};
use super::lexer::TokenKind;
use super::{Cond, PTok, Preprocessor};

impl Preprocessor<'_> {
    pub(super) fn conditional(&mut self, word: &str, token: &PTok) {
        let directive_range = Self::range(token);
        match word {
            "if" | "ifdef" | "ifndef" | "ifpathexists" | "ifnpathexists" => {
                let parent_active = self.active();
                let (operands, value) = if parent_active {
                    let operands = if word == "if" {
                        self.rest_of_line()
                    } else {
                        self.directive_operand().into_iter().collect()
                    };
                    let value = self.condition_value(word, token, &operands);
                    (operands, value)
                } else {
                    let operands = if word == "if" {
                        self.rest_of_line()
                    } else {
                        self.directive_operand().into_iter().collect()
                    };
                    (operands, false)
                };
                let end = operands.last().map_or(token.end, |last| last.end) as usize;
                self.conds.push(Cond {
                    active: parent_active && value,
                    taken: value,
                    parent_active,
                    seen_else: false,
                    file: token.file,
                    range: directive_range.start..end,
                });
            }
            "else" | "elif" => {
                let operands = if word == "elif" {
                    self.rest_of_line()
                } else {
                    Vec::new()
                };
                let in_this_file = self.conds.len() > self.frames.last().map_or(0, |f| f.cond_base);
                if !in_this_file || self.conds.is_empty() {
                    self.diagnostics.push(Diagnostic::error(
                        token.file,
                        directive_range,
                        "unbalanced-conditional",
                        format!("#{word} without #if"),
                    ));
                    return;
                }
                let taken_before = self.conds.last().is_some_and(|cond| cond.taken);
                let parent_active = self.conds.last().is_some_and(|cond| cond.parent_active);
                let seen_else = self.conds.last().is_some_and(|cond| cond.seen_else);
                if seen_else {
                    self.diagnostics.push(Diagnostic::error(
                        token.file,
                        directive_range.clone(),
                        "unbalanced-conditional",
                        format!("#{word} after #else"),
                    ));
                }
                let value = if word == "elif" && parent_active && !taken_before {
                    // The condition is expanded as active text: while the branch before it
                    // is the inactive one, expansion would skip every token of it.
                    if let Some(cond) = self.conds.last_mut() {
                        cond.active = true;
                    }
                    self.condition_value("if", token, &operands)
                } else {
                    word == "else"
                };
                if let Some(cond) = self.conds.last_mut() {
                    cond.active = parent_active && !taken_before && value;
                    cond.taken = taken_before || value;
                    cond.seen_else = word == "else";
                }
            }
            _ => {
                let in_this_file = self.conds.len() > self.frames.last().map_or(0, |f| f.cond_base);
                if !in_this_file {
                    self.diagnostics.push(Diagnostic::error(
                        token.file,
                        directive_range,
                        "unbalanced-conditional",
                        "#endif without #if",
                    ));
                    return;
                }
                self.conds.pop();
            }
        }
    }

    pub(super) fn condition_value(
        &mut self,
        word: &str,
        directive: &PTok,
        operands: &[PTok],
    ) -> bool {
        let range = || {
            directive.start as usize
                ..operands.last().map_or(directive.end, |last| last.end) as usize
        };
        match word {
            "ifdef" | "ifndef" => {
                let Some(name) = operands.first().filter(|t| t.kind == TokenKind::Ident) else {
                    self.diagnostics.push(Diagnostic::error(
                        directive.file,
                        range(),
                        "preprocessor-syntax",
                        format!("#{word} needs a name"),
                    ));
                    return false;
                };
                let name = self.text_of(name).to_owned();
                let defined = self
                    .macros
                    .get(&name)
                    .inspect(|definition| definition.used.set(true))
                    .is_some()
                    || self.paths.contains_key(&name)
                    || self
                        .current_scope()
                        .is_some_and(|scope| scope.contains_key(&name));
                defined == (word == "ifdef")
            }
            "ifpathexists" | "ifnpathexists" => {
                let Some(operand) = operands.first() else {
                    self.diagnostics.push(Diagnostic::error(
                        directive.file,
                        range(),
                        "preprocessor-syntax",
                        format!("#{word} needs a path"),
                    ));
                    return false;
                };
                let path = match operand.kind {
                    TokenKind::String { .. } => {
                        let written = self.text_of(operand).trim_matches('"').to_owned();
                        let expanded = self.expand_path_macros(&written, operand);
                        join_path(parent_dir(&self.db.file(operand.file).path), &expanded)
                    }
                    _ => {
                        let name = self.text_of(operand).to_owned();
                        self.paths.get(&name).cloned().unwrap_or_default()
                    }
                };
                let exists = !path.is_empty() && self.db.resolve(&path).is_some();
                exists == (word == "ifpathexists")
            }
            _ => {
                let expanded = self.expand_list(operands.to_vec());
                let texts: Vec<(TokenKind, String)> = expanded
                    .iter()
                    .map(|token| (token.kind, self.text_of(token).to_owned()))
                    .collect();
                let tokens: Vec<CondToken> = texts
                    .iter()
                    .map(|(kind, text)| match kind {
                        TokenKind::Number => CondToken::Number(text),
                        TokenKind::String { .. } => CondToken::Str(text),
                        TokenKind::Ident => CondToken::Name(text),
                        _ => CondToken::Punct(text),
                    })
                    .collect();
                // A name still left is defined by nothing and counts as 0; near a defined
                // macro's name it is likely that macro misspelled, which silently switches a
                // branch.
                for (token, (kind, text)) in expanded.iter().zip(&texts) {
                    if *kind != TokenKind::Ident {
                        continue;
                    }
                    // At most two edits: further off, a defined name is another flag
                    // (BM_LEG_LEFT is no slip of BM_ARM_LEFT).
                    let lowered = text.to_lowercase();
                    let near = self
                        .macros
                        .keys()
                        .filter(|name| name.len() >= 4 && *name != text)
                        .filter_map(|name| {
                            let distance = crate::catalog::levenshtein_within(
                                &lowered,
                                &name.to_lowercase(),
                                2,
                            )?;
                            Some((distance, name))
                        })
                        .min()
                        .map(|(_, name)| name.clone());
                    if let Some(near) = near {
                        let at = if token.file == directive.file {
                            Self::range(token)
                        } else {
                            range()
                        };
                        self.diagnostics.push(Diagnostic::warning(
                            directive.file,
                            at,
                            "possible-typo",
                            format!("'{text}' is not defined and counts as 0 here. Did you mean '{near}'?"),
                        ));
                    }
                }
                match condition::evaluate(&tokens) {
                    Ok(value) => value.is_true(),
                    Err(message) => {
                        self.diagnostics.push(Diagnostic::error(
                            directive.file,
                            range(),
                            "preprocessor-expression",
                            message,
                        ));
                        false
                    }
                }
            }
        }
    }
}
