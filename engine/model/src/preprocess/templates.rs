//! `#class_template` definitions and their instances: the parameters, the declaration that
//! instantiates a template, and the body it expands to.

use rustc_hash::FxHashMap as HashMap;
use std::rc::Rc;

use anyscript_syntax::diagnostics::Diagnostic;

use super::lexer::TokenKind;
use super::{
    Frame, FrameTokens, PTok, Preprocessor, Template, TemplateInfo, TemplateParam, TokText,
};

/// How deep class template instances may nest, one inside another's body or members, before
/// the preprocessor takes them for templates that instantiate each other without end.
const MAX_TEMPLATE_NESTING: usize = 64;

impl Preprocessor<'_> {
    /// Reads a `#class_template` definition from the directive's frame, unexpanded.
    pub(super) fn class_template(&mut self, directive: &PTok) {
        let Some(name) = self
            .next_raw_in_frame()
            .filter(|t| t.kind == TokenKind::Ident)
        else {
            self.diagnostics.push(Diagnostic::error(
                directive.file,
                Self::range(directive),
                "template-syntax",
                "#class_template needs a name",
            ));
            return;
        };
        let name_text = self.text_of(&name).to_owned();
        let mut params = Vec::new();
        let mut class = "AnyFolder".to_owned();
        let mut token = self.next_raw_in_frame();
        if token.as_ref().is_some_and(|t| self.text_of(t) == "(") {
            let Some(list) = self.balanced_tail("(", ")") else {
                self.template_error(
                    &name,
                    "missing ')' after the parameters of the class template",
                );
                return;
            };
            for part in self.split_commas(&list) {
                let Some(param) = self.template_param(&part) else {
                    continue;
                };
                if param.name == "__CLASS__"
                    && let Some(default) = &param.default
                {
                    class = default
                        .iter()
                        .map(|token| self.text_of(token).to_owned())
                        .collect();
                }
                params.push(param);
            }
            token = self.next_raw_in_frame();
        }
        if token.as_ref().is_some_and(|t| self.text_of(t) == "=") {
            token = self.next_raw_in_frame();
        }
        let body = if token.as_ref().is_none_or(|t| self.text_of(t) != "{") {
            self.template_error(&name, "expected '{' to open the body of the class template");
            // Only the '{' forgotten: the body runs to the '}' that closes nothing. Without such
            // a '}' in the file, the tokens stay code.
            let Some(after_head) = self.frames.last().map(|frame| frame.pos) else {
                return;
            };
            if token.is_some()
                && let Some(frame) = self.frames.last_mut()
            {
                frame.pos -= 1;
            }
            match self.balanced_tail("{", "}") {
                Some(body) if token.is_some() => body,
                _ => {
                    if let Some(frame) = self.frames.last_mut() {
                        frame.pos = after_head;
                    }
                    return;
                }
            }
        } else {
            let Some(body) = self.balanced_tail("{", "}") else {
                self.template_error(
                    &name,
                    "the body of the class template is not closed with '}'",
                );
                return;
            };
            body
        };
        if self.peek_raw().is_some_and(|t| self.text_of(&t) == ";") {
            self.next_raw_in_frame();
        }
        let redefined = self.report_redefinition(&name, &name_text);
        let info_index = self.template_infos.len();
        self.template_infos.push(TemplateInfo {
            name: name_text.clone(),
            params: params.iter().map(|param| param.name.clone()).collect(),
            class,
            file: name.file,
            range: Self::range(&name),
        });
        // AnyBody refuses the second definition: the instances keep the first.
        if redefined {
            return;
        }
        self.templates.insert(
            name_text,
            Template {
                info_index,
                params,
                body: Rc::new(body),
            },
        );
    }

    /// Whether template `name_text` is defined already, elsewhere; if so, an error at the second
    /// definition, with the first as a related place. The same definition read again (a
    /// template defined in the body of another template, made once per instance) is not one.
    fn report_redefinition(&mut self, name: &PTok, name_text: &str) -> bool {
        let Some(earlier) = self.templates.get(name_text) else {
            return false;
        };
        let first = &self.template_infos[earlier.info_index];
        let (first_file, first_range) = (first.file, first.range.clone());
        if first_file == name.file && first_range == Self::range(name) {
            return false;
        }
        self.diagnostics.push(
            Diagnostic::error(
                name.file,
                Self::range(name),
                "template-redefined",
                format!("Class template '{name_text}' is already defined"),
            )
            .with_related(first_file, first_range, "the first definition"),
        );
        true
    }

    pub(super) fn template_error(&mut self, at: &PTok, message: &str) {
        self.diagnostics.push(Diagnostic::error(
            at.file,
            Self::range(at),
            "template-syntax",
            message,
        ));
    }

    /// `NAME`, `NAME = default`, `Type &NAME`, `Type &NAME = default`.
    pub(super) fn template_param(&self, tokens: &[PTok]) -> Option<TemplateParam> {
        let equals = tokens.iter().position(|token| self.text_of(token) == "=");
        let head = &tokens[..equals.unwrap_or(tokens.len())];
        let name = head
            .iter()
            .rev()
            .find(|token| token.kind == TokenKind::Ident)?;
        let default = equals.map(|index| tokens[index + 1..].to_vec());
        let reference_type = head
            .iter()
            .position(|token| self.text_of(token) == "&")
            .map(|amp| head[..amp].to_vec())
            .filter(|ty| !ty.is_empty());
        Some(TemplateParam {
            name: self.text_of(name).to_owned(),
            default,
            reference_type,
        })
    }

    /// The next raw token of the top frame only (definitions do not span files).
    pub(super) fn next_raw_in_frame(&mut self) -> Option<PTok> {
        let frame = self.frames.last()?;
        let token = self.frame_token(frame, frame.pos)?;
        if let Some(frame) = self.frames.last_mut() {
            frame.pos += 1;
        }
        Some(token)
    }

    /// After an opening `open` (`(` or `{`): the tokens up to the matching `close`, which is
    /// consumed; `None` when the frame ends first.
    pub(super) fn balanced_tail(&mut self, open: &str, close: &str) -> Option<Vec<PTok>> {
        let mut depth = 0usize;
        let mut tokens = Vec::new();
        while let Some(token) = self.next_raw_in_frame() {
            let text = self.text_of(&token);
            if text == open {
                depth += 1;
            } else if text == close {
                if depth == 0 {
                    return Some(tokens);
                }
                depth -= 1;
            }
            tokens.push(token);
        }
        None
    }

    pub(super) fn split_commas(&self, tokens: &[PTok]) -> Vec<Vec<PTok>> {
        let mut parts = vec![Vec::new()];
        let mut depth = 0usize;
        for token in tokens {
            let text = self.text_of(token);
            match text {
                "(" | "{" | "[" => depth += 1,
                ")" | "}" | "]" => depth = depth.saturating_sub(1),
                "," if depth == 0 => {
                    parts.push(Vec::new());
                    continue;
                }
                _ => {}
            }
            if let Some(last) = parts.last_mut() {
                last.push(token.clone());
            }
        }
        parts.retain(|part| !part.is_empty());
        parts
    }

    /// At a statement that starts with the name of a class template: if it is an instance
    /// (`Tpl Name(ARG = v) = {...};`), emits `Class Name = {` and pushes the template's body
    /// with the arguments bound. Returns false if the statement is no instance.
    pub(super) fn try_instance(&mut self, template_name: &str, head: &PTok) -> bool {
        let Some(name) = self.next_unit_token() else {
            self.emit(head);
            return true;
        };
        if name.kind != TokenKind::Ident {
            self.emit(head);
            self.pending.push_front(name);
            return true;
        }
        let args = self.instance_arguments(&name);
        let Some((after, has_body)) = self.instance_opening(&name) else {
            return true;
        };
        if self.template_depth >= MAX_TEMPLATE_NESTING
            || self.template_nesting(head) >= MAX_TEMPLATE_NESTING
        {
            self.template_error(head, "class templates instantiate each other without end");
            self.emit_runaway_instance(template_name, head, &name, &after, has_body);
            return true;
        }
        let recursive = self.instantiates_itself(template_name, head);
        if recursive {
            self.recursive_template_instances += 1;
            let too_many =
                self.recursive_template_instances > super::budget::MAX_RECURSIVE_TEMPLATE_INSTANCES;
            let too_large =
                self.recursive_template_tokens > super::budget::MAX_RECURSIVE_TEMPLATE_TOKENS;
            if too_many || too_large {
                // Past the token bound `stop_recursive_bodies` has reported already.
                if !self.recursion_stopped {
                    self.recursion_stopped = true;
                    self.diagnostics.push(Diagnostic::error(
                        head.file,
                        Self::range(head),
                        "expansion-limit",
                        format!(
                            "Class template '{template_name}' is instantiated inside its own \
                             instances more than {} times; the rest are not expanded",
                            super::budget::MAX_RECURSIVE_TEMPLATE_INSTANCES
                        ),
                    ));
                }
                self.emit_runaway_instance(template_name, head, &name, &after, has_body);
                return true;
            }
        }
        if self.template_instances >= super::budget::MAX_TEMPLATE_INSTANCES {
            if self.template_instances == super::budget::MAX_TEMPLATE_INSTANCES {
                self.diagnostics.push(Diagnostic::error(
                    head.file,
                    Self::range(head),
                    "expansion-limit",
                    format!(
                        "The model makes more than {} class template instances (a template \
                         that instantiates itself more than once?); the rest are not expanded",
                        super::budget::MAX_TEMPLATE_INSTANCES
                    ),
                ));
                self.template_instances += 1;
            }
            self.emit_runaway_instance(template_name, head, &name, &after, has_body);
            return true;
        }
        self.template_instances += 1;
        let Some(template) = self.templates.get(template_name) else {
            return false;
        };
        let (info_index, params, body) = (
            template.info_index,
            template.params.clone(),
            template.body.clone(),
        );
        let expansion = self.new_expansion(template_name, true, head);
        let (mut scope, missing_argument) =
            self.instance_scope(template_name, &name, &args, &params);
        let class = scope.get("__CLASS__").cloned();
        scope.insert("__NAME__".to_owned(), vec![name.clone()]);
        let given: Vec<&str> = args.iter().map(|(arg, _, _)| arg.as_str()).collect();
        let members = self.reference_members(&params, &given, &mut scope, head, expansion);
        self.emit_instance_head(info_index, class, head, &name, expansion);
        if !has_body {
            self.close_instance(&after, expansion);
        }
        if !missing_argument {
            let file = body.first().map_or(head.file, |token| token.file);
            self.frames.push(Frame {
                tokens: FrameTokens::Tokens(body),
                file,
                pos: 0,
                cond_base: self.conds.len(),
                macro_name: None,
                scope: Some(Rc::new(scope)),
                directives: true,
                expansion,
            });
            self.template_depth += 1;
            if recursive {
                self.recursive_bodies.push(expansion);
            }
        }
        // Else the body would hold the parameter's uses with nothing in them, each a mistake
        // of its own: the instance is made without it.
        if !members.is_empty() {
            self.push_tokens(members, false);
        }
        true
    }

    /// Past the token bound of recursive instances: the rest of every recursive instance body
    /// being read is dropped (a chain of such instances, each at the end of the one before,
    /// would otherwise bring its whole body once per level, up to the nesting bound), and no
    /// more such instances are made.
    pub(super) fn stop_recursive_bodies(&mut self, at: &PTok) {
        let Some(&outermost) = self.recursive_bodies.first() else {
            return;
        };
        let template_name = self
            .expansions
            .get(outermost as usize)
            .map(|expansion| expansion.name.clone())
            .unwrap_or_default();
        if !self.recursion_stopped {
            self.recursion_stopped = true;
            self.diagnostics.push(Diagnostic::error(
                at.file,
                Self::range(at),
                "expansion-limit",
                format!(
                    "The instances of class template '{template_name}' inside its own \
                     instances make more than {} tokens; the rest are not expanded",
                    super::budget::MAX_RECURSIVE_TEMPLATE_TOKENS
                ),
            ));
        }
        let Some(first) = self
            .frames
            .iter()
            .position(|frame| frame.expansion == outermost && frame.scope.is_some())
        else {
            return;
        };
        for frame in &mut self.frames[first..] {
            if matches!(frame.tokens, FrameTokens::Tokens(_)) {
                frame.pos = frame.len();
            }
        }
    }

    /// How many class template instances `head` stands inside, counted on the chain of
    /// expansions it came from (up to [`MAX_TEMPLATE_NESTING`]). The body frames count the
    /// same nesting for instances made with a body; this also counts the instances made
    /// without one (an argument is missing), whose reference members may hold the next.
    fn template_nesting(&self, head: &PTok) -> usize {
        let mut nesting = 0;
        let mut at = (head.expansion != super::NO_EXPANSION).then_some(head.expansion);
        while let Some(index) = at {
            let Some(expansion) = self.expansions.get(index as usize) else {
                break;
            };
            if expansion.template {
                nesting += 1;
                if nesting >= MAX_TEMPLATE_NESTING {
                    break;
                }
            }
            at = expansion.parent;
        }
        nesting
    }

    /// Whether the instance of `template_name` at `head` stands inside an instance of the
    /// same template: the chain of expansions `head` came from holds one, or the body of one
    /// is being read below the current file (an instance in a file that an instance's body
    /// includes: the file's tokens carry no expansion, so only the frames tell).
    fn instantiates_itself(&self, template_name: &str, head: &PTok) -> bool {
        let is_instance_of_template = |index: u32| {
            self.expansions
                .get(index as usize)
                .is_some_and(|expansion| expansion.template && expansion.name == template_name)
        };
        let mut at = (head.expansion != super::NO_EXPANSION).then_some(head.expansion);
        while let Some(expansion) = at.and_then(|index| self.expansions.get(index as usize)) {
            if expansion.template && expansion.name == template_name {
                return true;
            }
            at = expansion.parent;
        }
        self.frames.iter().any(|frame| {
            matches!(frame.tokens, FrameTokens::Tokens(_))
                && frame.expansion != super::NO_EXPANSION
                && is_instance_of_template(frame.expansion)
        })
    }

    /// The named arguments `(NAME = value, ...)` of an instance, expanded, if the instance
    /// has any.
    fn instance_arguments(&mut self, name: &PTok) -> Vec<(String, PTok, Vec<PTok>)> {
        let mut args = Vec::new();
        if self
            .peek_raw()
            .is_none_or(|next| self.text_of(&next) != "(")
        {
            return args;
        }
        self.next_raw();
        let mut raw = Vec::new();
        let mut depth = 0usize;
        let mut closed = false;
        while let Some(token) = self.next_active() {
            match self.text_of(&token) {
                "(" => depth += 1,
                ")" if depth == 0 => {
                    closed = true;
                    break;
                }
                ")" => depth -= 1,
                _ => {}
            }
            raw.push(token);
        }
        if !closed {
            self.template_error(
                name,
                "the arguments of the class template instance are not closed with ')'",
            );
        }
        for part in self.split_commas(&raw) {
            let equals = part.iter().position(|token| self.text_of(token) == "=");
            match equals {
                Some(1) if part[0].kind == TokenKind::Ident => {
                    let arg_name = self.text_of(&part[0]).to_owned();
                    let value = match self
                        .expand_list_up_to(part[2..].to_vec(), super::budget::MAX_ARGUMENT_TOKENS)
                    {
                        Ok(value) => value,
                        Err(_) => {
                            self.diagnostics.push(Diagnostic::error(
                                part[0].file,
                                Self::range(&part[0]),
                                "expansion-limit",
                                format!(
                                    "The class template argument '{arg_name}' expands to more \
                                     than {} tokens (an instance inside its own unclosed \
                                     arguments?); it is left unexpanded",
                                    super::budget::MAX_ARGUMENT_TOKENS
                                ),
                            ));
                            part[2..].to_vec()
                        }
                    };
                    args.push((arg_name, part[0].clone(), value));
                }
                _ => {
                    let at = part.first().cloned().unwrap_or_else(|| name.clone());
                    self.template_error(
                        &at,
                        "class template arguments are named: write NAME = value",
                    );
                }
            }
        }
        args
    }

    /// What follows an instance's name and arguments: `= {` (a body follows) or `;` (none).
    /// Returns the token read and whether a body follows; `None` at the end of the unit.
    fn instance_opening(&mut self, name: &PTok) -> Option<(PTok, bool)> {
        let Some(after) = self.next_unit_token() else {
            self.template_error(name, "expected '=' or ';' after a class template instance");
            return None;
        };
        let after_text = self.text_of(&after).to_owned();
        let has_body = match after_text.as_str() {
            "=" => {
                let open = self.next_unit_token();
                if open.as_ref().is_none_or(|open| self.text_of(open) != "{") {
                    self.template_error(
                        &after,
                        "expected '{' after '=' of a class template instance",
                    );
                    if let Some(open) = open {
                        self.pending.push_front(open);
                    }
                }
                true
            }
            ";" => false,
            _ => {
                self.template_error(
                    &after,
                    "expected '=' or ';' after a class template instance",
                );
                self.pending.push_front(after.clone());
                false
            }
        };
        Some((after, has_body))
    }

    /// An instance of templates that instantiate each other without end: it stays, as an
    /// empty folder, so that its own body still has a head.
    fn emit_runaway_instance(
        &mut self,
        template_name: &str,
        head: &PTok,
        name: &PTok,
        after: &PTok,
        has_body: bool,
    ) {
        let expansion = self.new_expansion(template_name, true, head);
        for text in ["AnyFolder", "", "=", "{"] {
            let token = if text.is_empty() {
                name.clone()
            } else {
                self.synthetic(text, head, expansion)
            };
            self.emit(&token);
        }
        if !has_body {
            self.close_instance(after, expansion);
        }
    }

    /// The template's parameters bound to the instance's arguments, or to their defaults;
    /// and whether an argument without a default is missing (bound to nothing, and reported).
    fn instance_scope(
        &mut self,
        template_name: &str,
        name: &PTok,
        args: &[(String, PTok, Vec<PTok>)],
        params: &[TemplateParam],
    ) -> (HashMap<String, Vec<PTok>>, bool) {
        let mut scope: HashMap<String, Vec<PTok>> = HashMap::default();
        for (arg_name, at, value) in args {
            if !params.iter().any(|param| param.name == *arg_name) {
                self.diagnostics.push(Diagnostic::error(
                    at.file,
                    Self::range(at),
                    "template-argument-unknown",
                    format!("Class template '{template_name}' has no parameter '{arg_name}'"),
                ));
                continue;
            }
            let mut value = value.clone();
            for token in &mut value {
                token.no_expand = true;
            }
            scope.insert(arg_name.clone(), value);
        }
        let mut missing_argument = false;
        for param in params {
            if scope.contains_key(&param.name) {
                continue;
            }
            match &param.default {
                Some(default) => {
                    scope.insert(param.name.clone(), default.clone());
                }
                None if param.name == "__CLASS__" => {}
                None => {
                    missing_argument = true;
                    self.diagnostics.push(Diagnostic::error(
                        name.file,
                        Self::range(name),
                        "template-argument-missing",
                        format!(
                            "Class template '{template_name}' needs the argument '{}'",
                            param.name
                        ),
                    ));
                    scope.insert(param.name.clone(), Vec::new());
                }
            }
        }
        (scope, missing_argument)
    }

    /// The typed reference parameters bound in `scope`, taken out of it as reference members
    /// of the instance: `Type &Name = argument;`. `given` names the arguments the instance
    /// gave (the others are bound to their defaults).
    fn reference_members(
        &self,
        params: &[TemplateParam],
        given: &[&str],
        scope: &mut HashMap<String, Vec<PTok>>,
        head: &PTok,
        expansion: u32,
    ) -> Vec<PTok> {
        let mut members: Vec<PTok> = Vec::new();
        for param in params {
            let Some(ty) = &param.reference_type else {
                continue;
            };
            let Some(value) = scope.remove(&param.name) else {
                continue;
            };
            if value.is_empty() {
                continue;
            }
            // The template's own text in the members (the type, a default) is part of the
            // instance, as its body is: a token that no expansion made is marked as the
            // instance's, so that an instance of the template in a default is seen to stand
            // inside this one (the bounds on recursion and nesting count it). An argument is
            // the instance site's text and keeps its origin.
            let of_instance = |mut token: PTok| {
                if token.expansion == super::NO_EXPANSION {
                    token.expansion = expansion;
                }
                token
            };
            let from_default = !given.contains(&param.name.as_str());
            members.extend(ty.iter().cloned().map(of_instance));
            members.push(self.synthetic("&", head, expansion));
            members.push(self.synthetic(&param.name, head, expansion));
            members.push(self.synthetic("=", head, expansion));
            if from_default {
                members.extend(value.into_iter().map(of_instance));
            } else {
                members.extend(value);
            }
            members.push(self.synthetic(";", head, expansion));
        }
        members
    }

    /// `Class Name = {` of an instance: the class is the `__CLASS__` argument when given, else
    /// the template's class, written where the template's name stood.
    fn emit_instance_head(
        &mut self,
        info_index: usize,
        class: Option<Vec<PTok>>,
        head: &PTok,
        name: &PTok,
        expansion: u32,
    ) {
        let class_tokens = class
            .filter(|tokens| !tokens.is_empty())
            .unwrap_or_else(|| {
                let class = self.template_infos[info_index].class.clone();
                vec![self.synthetic(&class, head, expansion)]
            });
        for mut token in class_tokens {
            let text = self.text_of(&token).to_owned();
            token.text = TokText::Owned(Rc::from(text.as_str()));
            // The class keeps the place it is written at (the `__CLASS__` default, or the
            // instance's argument), where a diagnostic on it belongs; the editor's features
            // map it to the instance, as every token the instance makes.
            token.expansion = expansion;
            token.line_start = head.line_start;
            token.space_before = head.space_before;
            self.emit(&token);
        }
        self.emit(name);
        let equals = self.synthetic("=", name, expansion);
        self.emit(&equals);
        let open = self.synthetic("{", name, expansion);
        self.emit(&open);
    }

    /// `};` of an instance written without a body, read after what the template expands to.
    fn close_instance(&mut self, after: &PTok, expansion: u32) {
        let close = vec![
            self.synthetic("}", after, expansion),
            self.synthetic(";", after, expansion),
        ];
        self.push_tokens(close, false);
    }
}
