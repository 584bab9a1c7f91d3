//! `#define` and `#undef`, and macro expansion: arguments, stringizing, pasting, and the
//! expansion records that map expanded tokens back to their definition and call site.

use std::rc::Rc;

use anyscript_syntax::diagnostics::Diagnostic;

use super::lexer::{TokenKind, hash_word, tokenize};
use super::{
    Expansion, MAX_UNIT_TOKENS, Macro, MacroInfo, NO_EXPANSION, PTok, Preprocessor, owned,
};

impl Preprocessor<'_> {
    pub(super) fn define(&mut self, directive: &PTok) {
        let Some(name) = self.directive_name(directive, "#define needs a name", true) else {
            return;
        };
        let mut rest = self.rest_of_line();
        let mut params = None;
        let function_like = rest.first().is_some_and(|first| {
            self.text_of(first) == "(" && (!first.space_before || self.spaced_parameter_list(&rest))
        });
        if function_like {
            let mut names = Vec::new();
            let mut closed = false;
            let mut index = 1;
            while index < rest.len() {
                let text = self.text_of(&rest[index]).to_owned();
                index += 1;
                match text.as_str() {
                    ")" => {
                        closed = true;
                        break;
                    }
                    "," => {}
                    _ => names.push(text),
                }
            }
            if !closed {
                self.diagnostics.push(Diagnostic::error(
                    directive.file,
                    Self::range(&name),
                    "preprocessor-syntax",
                    "missing ')' in the parameter list of #define",
                ));
            }
            rest.drain(..index);
            params = Some(names);
        }
        let name_text = self.text_of(&name).to_owned();
        let body_text = rest
            .iter()
            .map(|token| self.text_of(token).to_owned())
            .collect::<Vec<_>>()
            .join(" ");
        self.macro_infos.push(MacroInfo {
            name: name_text.clone(),
            params: params.clone(),
            body: body_text,
            file: Some(name.file),
            range: Self::range(&name),
        });
        self.macros.insert(
            name_text,
            Macro {
                params,
                body: Rc::new(rest),
                used: std::cell::Cell::new(false),
                site: Some((name.file, Self::range(&name))),
            },
        );
    }

    /// `#define NAME (a, b) body` with a blank before `(`: C makes that an object-like macro
    /// whose text starts with `(a, b)`, but AnyBody takes it as parameters (AMMR's
    /// `#define ERROR_UNALLOWED_COMBINATION (ErrorMessage) AnyMessage ... Message = ErrorMessage;`
    /// is called with an argument). So it is a parameter list when it holds only names, and
    /// the body after it uses one of them; `#define ANGLE (30*pi/180)` stays a value.
    pub(super) fn spaced_parameter_list(&self, rest: &[PTok]) -> bool {
        let mut names = Vec::new();
        let mut index = 1;
        loop {
            let Some(token) = rest.get(index) else {
                return false;
            };
            if token.kind != TokenKind::Ident {
                return false;
            }
            names.push(self.text_of(token));
            match rest.get(index + 1).map(|token| self.text_of(token)) {
                Some(",") => index += 2,
                Some(")") => break,
                _ => return false,
            }
        }
        let body = &rest[index + 2..];
        body.iter()
            .any(|token| token.kind == TokenKind::Ident && names.contains(&self.text_of(token)))
    }

    pub(super) fn undef(&mut self, directive: &PTok) {
        if let Some(name) = self.directive_name(directive, "#undef needs a name", false) {
            let name = self.text_of(&name).to_owned();
            self.macros.remove(&name);
            self.paths.remove(&name);
        }
    }

    /// Expands a token list completely, in the current context.
    pub(super) fn expand_list(&mut self, tokens: Vec<PTok>) -> Vec<PTok> {
        self.expand_list_up_to(tokens, MAX_UNIT_TOKENS)
            .unwrap_or_else(|cut| cut)
    }

    /// Expands a token list completely, in the current context, up to `limit` tokens: past
    /// it, `Err` with the tokens made so far.
    pub(super) fn expand_list_up_to(
        &mut self,
        tokens: Vec<PTok>,
        limit: usize,
    ) -> Result<Vec<PTok>, Vec<PTok>> {
        if tokens.is_empty() {
            return Ok(tokens);
        }
        let saved_floor = self.floor;
        let saved_pending = std::mem::take(&mut self.pending);
        self.push_tokens(tokens, false);
        self.floor = self.frames.len() - 1;
        let mut result = Vec::new();
        let mut within = true;
        while let Some(token) = self.next_expanded() {
            result.push(token);
            if result.len() > limit {
                within = false;
                break;
            }
        }
        // Drop the list's frame and whatever it left above.
        while self.frames.len() > self.floor {
            self.frames.pop();
        }
        self.floor = saved_floor;
        self.pending = saved_pending;
        if within { Ok(result) } else { Err(result) }
    }

    pub(super) fn new_expansion(&mut self, name: &str, template: bool, site: &PTok) -> u32 {
        let parent = (site.expansion != NO_EXPANSION).then_some(site.expansion);
        self.expansions.push(Expansion {
            name: name.to_owned(),
            template,
            parameter: false,
            file: site.file,
            range: Self::range(site),
            parent,
        });
        (self.expansions.len() - 1) as u32
    }

    /// The next token with macros, template parameters and path names replaced.
    pub(super) fn next_expanded(&mut self) -> Option<PTok> {
        loop {
            let token = self.next_active()?;
            match token.kind {
                TokenKind::Ident if !token.no_expand => {
                    let name = self.text_of(&token).to_owned();
                    if let Some(value) = self.current_scope().and_then(|scope| scope.get(&name)) {
                        let value = value.clone();
                        let expansion = self.new_expansion(&name, false, &token);
                        self.expansions[expansion as usize].parameter = true;
                        let tokens = self.reposition(value, &token, expansion, true);
                        self.push_tokens(tokens, false);
                        continue;
                    }
                    if let Some(tokens) = self.expand_macro(&name, &token) {
                        self.push_tokens(tokens, false);
                        if let Some(frame) = self.frames.last_mut() {
                            frame.macro_name = Some(Rc::from(name.as_str()));
                        }
                        continue;
                    }
                    if !self.macros.contains_key(&name)
                        && let Some(value) = self.paths.get(&name).cloned()
                    {
                        // In code a folder's path ends with a separator, so that
                        // `ANYBODY_PATH_OUTPUT + "x.csv"` names a file in it.
                        let separator = if self.is_directory(&value) { "/" } else { "" };
                        let quoted = format!("\"{value}{separator}\"");
                        let mut string =
                            owned(TokenKind::String { terminated: true }, &quoted, &token);
                        string.space_before = token.space_before;
                        return Some(string);
                    }
                    return Some(token);
                }
                TokenKind::HashWord => {
                    let text = self.text_of(&token).to_owned();
                    let word = hash_word(&text);
                    if matches!(word, "var" | "default") {
                        return Some(token);
                    }
                    // `#NAME`: a stringified template argument.
                    let value = self
                        .current_scope()
                        .and_then(|scope| scope.get(word))
                        .map(|tokens| {
                            tokens
                                .iter()
                                .map(|token| self.text_of(token).to_owned())
                                .collect::<Vec<_>>()
                                .join("")
                        })
                        .unwrap_or_else(|| word.to_owned());
                    let mut string = owned(
                        TokenKind::String { terminated: true },
                        &format!("\"{value}\""),
                        &token,
                    );
                    string.space_before = token.space_before;
                    return Some(string);
                }
                _ => return Some(token),
            }
        }
    }

    /// Copies `tokens` for an expansion at `site`: the first takes the site's spacing.
    pub(super) fn reposition(
        &self,
        mut tokens: Vec<PTok>,
        site: &PTok,
        expansion: u32,
        no_expand: bool,
    ) -> Vec<PTok> {
        for (index, token) in tokens.iter_mut().enumerate() {
            if token.expansion == NO_EXPANSION {
                token.expansion = expansion;
            }
            token.no_expand |= no_expand;
            if index == 0 {
                token.space_before = site.space_before;
                token.line_start = site.line_start;
            } else {
                token.line_start = false;
            }
        }
        tokens
    }

    /// The expansion of macro `name` used at `site`, or `None` if `name` is no macro (or a
    /// function-like macro not followed by `(`).
    pub(super) fn expand_macro(&mut self, name: &str, site: &PTok) -> Option<Vec<PTok>> {
        if self.macro_disabled(name) {
            return None;
        }
        let (params, body) = {
            let found = self.macros.get(name)?;
            found.used.set(true);
            (found.params.clone(), found.body.clone())
        };
        let Some(params) = params else {
            if !self.charge_expansion(site, body.len()) {
                return None;
            }
            let expansion = self.new_expansion(name, false, site);
            return Some(self.reposition(body.to_vec(), site, expansion, false));
        };
        if self
            .peek_raw()
            .is_none_or(|next| self.text_of(&next) != "(")
        {
            return None;
        }
        self.next_raw();
        let (args, closed, last_end) = self.macro_arguments(name, site, &params);
        // Charged the body and the arguments as written before the arguments are expanded,
        // which bounds the calls nested in them; then, once they are, what the substitution
        // makes beyond that: an argument once for each time the body names its parameter.
        // Charging the arguments once let a body that names its parameter twice double at
        // each nested call, unbounded.
        let written = body.len() + args.iter().map(Vec::len).sum::<usize>();
        if !self.charge_expansion(site, written) {
            return None;
        }
        let expanded_args: Vec<Vec<PTok>> = args
            .iter()
            .map(|arg| self.expand_list(arg.clone()))
            .collect();
        let made = self.substituted_len(&body, &params, &args, &expanded_args);
        if !self.charge_tokens(site, made.saturating_sub(written)) {
            return None;
        }
        let expansion = self.new_expansion(name, false, site);
        if closed && last_end > site.end {
            // The use of a function-like macro is its name and its arguments.
            self.expansions[expansion as usize].range.end = last_end as usize;
        }
        let result = self.substitute(&body, &params, &args, &expanded_args, expansion);
        // Tokens that came from arguments were expanded already (and keep `no_expand`); the
        // rest is rescanned.
        Some(self.reposition(result, site, expansion, false))
    }

    /// The arguments of a call of macro `name`, read after its `(` and split at the top-level
    /// commas, with mistakes in the call reported; then whether the `)` was found, and where
    /// the call ends.
    fn macro_arguments(
        &mut self,
        name: &str,
        site: &PTok,
        params: &[String],
    ) -> (Vec<Vec<PTok>>, bool, u32) {
        let mut args: Vec<Vec<PTok>> = vec![Vec::new()];
        let mut depth = 0usize;
        let mut closed = false;
        let mut last_end = site.end;
        while let Some(token) = self.next_active() {
            // Unclosed arguments read on past the end of the use's file (into the file that
            // included it): the reported range ends at the last token of the use's own file.
            // Only tokens after the use count: the same file may come again, included a second
            // time (even by itself), from its start.
            if token.file == site.file && token.start >= site.end {
                last_end = last_end.max(token.end);
            }
            let text = self.text_of(&token);
            match text {
                "(" | "{" | "[" => depth += 1,
                ")" if depth == 0 => {
                    closed = true;
                    break;
                }
                ")" | "}" | "]" => depth = depth.saturating_sub(1),
                "," if depth == 0 => {
                    args.push(Vec::new());
                    continue;
                }
                _ => {}
            }
            if let Some(last) = args.last_mut() {
                last.push(token);
            }
        }
        if !closed {
            self.diagnostics.push(Diagnostic::error(
                site.file,
                site.start as usize..last_end as usize,
                "macro-arguments",
                format!("The arguments of macro '{name}' are not closed with ')'"),
            ));
        }
        if args.len() == 1 && args[0].is_empty() && params.is_empty() {
            args.clear();
        }
        if args.len() != params.len() && !(params.is_empty() && args.iter().all(Vec::is_empty)) {
            self.diagnostics.push(Diagnostic::error(
                site.file,
                site.start as usize..last_end as usize,
                "macro-arguments",
                format!(
                    "Macro '{name}' takes {} argument{}, {} given",
                    params.len(),
                    if params.len() == 1 { "" } else { "s" },
                    args.len()
                ),
            ));
        }
        (args, closed, last_end)
    }

    /// A function-like macro's body with its parameters replaced: by the expanded argument,
    /// by the argument as written next to `##`, or stringized after `#`; and `##` pasted.
    fn substitute(
        &mut self,
        body: &[PTok],
        params: &[String],
        args: &[Vec<PTok>],
        expanded_args: &[Vec<PTok>],
        expansion: u32,
    ) -> Vec<PTok> {
        let mut result: Vec<PTok> = Vec::with_capacity(body.len());
        let mut paste_next = false;
        let mut index = 0;
        while index < body.len() {
            let token = &body[index];
            index += 1;
            let text = self.text_of(token).to_owned();
            if token.kind == TokenKind::Paste {
                paste_next = true;
                continue;
            }
            let param = params.iter().position(|param| *param == text);
            let next_is_paste = body
                .get(index)
                .is_some_and(|next| next.kind == TokenKind::Paste);
            let mut pieces: Vec<PTok> = match (token.kind, param) {
                (TokenKind::Ident, Some(position)) => {
                    let source = if paste_next || next_is_paste {
                        args.get(position)
                    } else {
                        expanded_args.get(position)
                    };
                    let mut pieces = source.cloned().unwrap_or_default();
                    for piece in &mut pieces {
                        piece.no_expand = true;
                    }
                    if let Some(first) = pieces.first_mut() {
                        first.space_before = token.space_before;
                    }
                    pieces
                }
                (TokenKind::HashWord, _) => vec![self.stringize(token, &text, params, args)],
                _ => vec![token.clone()],
            };
            for piece in &mut pieces {
                if piece.expansion == NO_EXPANSION {
                    piece.expansion = expansion;
                }
            }
            if paste_next {
                paste_next = false;
                if let (Some(left), false) = (result.pop(), pieces.is_empty()) {
                    let right = pieces.remove(0);
                    let pasted = self.paste(&left, &right);
                    result.push(pasted);
                } else if let Some(left) = result.pop() {
                    result.push(left);
                }
            }
            result.extend(pieces);
        }
        result
    }

    /// How many tokens [`Self::substitute`] makes of `body` at most: a parameter counts the
    /// longer of its argument as written and expanded, every other token one.
    fn substituted_len(
        &self,
        body: &[PTok],
        params: &[String],
        args: &[Vec<PTok>],
        expanded_args: &[Vec<PTok>],
    ) -> usize {
        body.iter()
            .map(|token| {
                let param = (token.kind == TokenKind::Ident)
                    .then(|| params.iter().position(|param| param == self.text_of(token)))
                    .flatten();
                param.map_or(1, |position| {
                    let written = args.get(position).map_or(0, Vec::len);
                    let expanded = expanded_args.get(position).map_or(0, Vec::len);
                    written.max(expanded)
                })
            })
            .fold(0usize, usize::saturating_add)
    }

    /// `#param` in a macro body: the argument's tokens as a string; another `#word` stays.
    fn stringize(&self, token: &PTok, text: &str, params: &[String], args: &[Vec<PTok>]) -> PTok {
        let word = hash_word(text);
        let Some(position) = params.iter().position(|param| *param == word) else {
            return token.clone();
        };
        let value = args
            .get(position)
            .map(|arg| {
                arg.iter()
                    .map(|token| self.text_of(token).to_owned())
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .unwrap_or_default();
        let mut string = owned(
            TokenKind::String { terminated: true },
            &format!("\"{value}\""),
            token,
        );
        string.space_before = token.space_before;
        string
    }

    /// `left ## right`: one token with both texts. A string contributes its text without
    /// quotes (`Nodes##NAME` with `NAME = ""` gives `Nodes`, as AMMR's templates rely on).
    pub(super) fn paste(&self, left: &PTok, right: &PTok) -> PTok {
        let piece = |token: &PTok| {
            let text = self.text_of(token);
            match token.kind {
                TokenKind::String { .. } => text.trim_matches('"').to_owned(),
                _ => text.to_owned(),
            }
        };
        let text = format!("{}{}", piece(left), piece(right));
        let kind = match tokenize(&text).as_slice() {
            [single] => single.kind,
            _ => TokenKind::Ident,
        };
        let mut pasted = owned(kind, &text, left);
        pasted.space_before = left.space_before;
        pasted.line_start = left.line_start;
        pasted.expansion = left.expansion;
        pasted
    }
}
