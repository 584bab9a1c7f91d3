//! The layout pass: one walk over the tokens of [`super::lex`] that rebuilds the text with new
//! whitespace. The rules are those of the module documentation of [`super`].

use std::collections::HashSet;

use super::FormatOptions;
use super::lex::{Kind, Tok, is_blank};

/// What the parse tells the layout; empty when the file has syntax errors.
#[derive(Debug, Default)]
pub(crate) struct SyntaxFacts {
    /// Whether the file parsed without errors: spacing and line splitting apply only then.
    pub(crate) clean: bool,
    /// Start offsets of the `&` of reference declarations (`AnyFolder &Name`).
    pub(crate) references: HashSet<usize>,
    /// End offsets of statements: a macro statement without `;` ends there too.
    pub(crate) statement_ends: HashSet<usize>,
}

/// The formatted text and, for each line of the input, the offset in the output where it
/// starts (a line split by the formatter stays one entry).
pub(crate) struct Laid {
    pub(crate) text: String,
    pub(crate) line_starts: Vec<usize>,
}

/// What the last code token of a bracket level (or of the file) was.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Last {
    /// Nothing yet: the bracket was just opened.
    Start,
    /// `;`, `,` or the end of a statement.
    Separator,
    /// Anything else: a line starting here continues an expression or a statement.
    Code,
}

/// One open bracket, or the file itself (`open == 0`).
#[derive(Debug, Clone, Copy)]
struct Frame {
    /// `{`, `(`, `[`, or 0 for the file.
    open: u8,
    /// The level of the line the bracket was opened on: its closing line gets it back.
    open_level: usize,
    /// The level of the lines inside.
    content_level: usize,
    last: Last,
    /// The output line the bracket was opened on.
    out_line: usize,
}

impl Frame {
    fn is_body_level(&self) -> bool {
        matches!(self.open, 0 | b'{')
    }
}

/// The previous token on the current output line.
#[derive(Debug, Clone, Copy)]
struct Prev {
    kind: Kind,
    /// An `=` or `??=` of a statement: one space follows.
    body_assign: bool,
    /// The `&` of a reference declaration: no space follows.
    reference: bool,
}

struct Layout<'a> {
    text: &'a str,
    tokens: &'a [Tok],
    options: &'a FormatOptions,
    newline: &'static str,
    facts: &'a SyntaxFacts,
    out: String,
    line_starts: Vec<usize>,
    frames: Vec<Frame>,
    /// Index of the current output line.
    out_line: usize,
    /// The level given to the current output line.
    line_level: usize,
    /// A `;` ended a statement on this line: a statement that follows moves to its own line.
    pending_split: bool,
    prev: Option<Prev>,
    /// The open conditionals: the level of the `#if` line and the brackets before it.
    conds: Vec<Cond>,
    /// The smallest indentation, in levels, of the input lines that start a statement of the
    /// file (not a continuation).
    top_statement_indent: Option<usize>,
}

/// An open `#if` (or `#ifdef`, ...): each branch starts from the brackets and statement state
/// before it, so that a branch that opens a bracket or ends a statement the other branch also
/// opens or ends counts once.
#[derive(Debug, Clone)]
struct Cond {
    /// The level of the line of the `#if`: `#else` and `#endif` lines get it.
    level: usize,
    frames: Vec<Frame>,
}

/// Lays out `text` (its `tokens`) with `newline` as every line end.
pub(crate) fn layout(
    text: &str,
    tokens: &[Tok],
    options: &FormatOptions,
    newline: &'static str,
    facts: &SyntaxFacts,
) -> Laid {
    let first = run(text, tokens, options, newline, facts, 0);
    // A file whose top-level statements are all indented (a fragment written to sit inside a
    // body) keeps that base indentation. Laid out with it, those lines stand at exactly that
    // level, so a second run finds the same base.
    match first.top_statement_indent {
        Some(base) if base > 0 => run(text, tokens, options, newline, facts, base).finish(),
        _ => first.finish(),
    }
}

fn run<'a>(
    text: &'a str,
    tokens: &'a [Tok],
    options: &'a FormatOptions,
    newline: &'static str,
    facts: &'a SyntaxFacts,
    base: usize,
) -> Layout<'a> {
    let mut layout = Layout {
        text,
        tokens,
        options,
        newline,
        facts,
        out: String::with_capacity(text.len() + text.len() / 8),
        line_starts: vec![0],
        frames: vec![Frame {
            open: 0,
            open_level: base,
            content_level: base,
            last: Last::Start,
            out_line: 0,
        }],
        out_line: 0,
        line_level: base,
        pending_split: false,
        prev: None,
        conds: Vec::new(),
        top_statement_indent: None,
    };
    layout.run();
    layout
}

impl Layout<'_> {
    fn finish(self) -> Laid {
        Laid {
            text: self.out,
            line_starts: self.line_starts,
        }
    }

    fn top(&self) -> &Frame {
        // The file frame is never popped.
        &self.frames[self.frames.len() - 1]
    }

    fn top_mut(&mut self) -> &mut Frame {
        let last = self.frames.len() - 1;
        &mut self.frames[last]
    }

    /// The innermost open bracket that `close` closes (never the file frame).
    fn matching(&self, close: u8) -> Option<usize> {
        (1..self.frames.len())
            .rev()
            .find(|&index| self.frames[index].open == close)
    }

    fn run(&mut self) {
        let mut at_line_start = true;
        let mut leading: &str = "";
        let mut pending_space: &str = "";
        for index in 0..self.tokens.len() {
            let token = self.tokens[index];
            let token_text = &self.text[token.start..token.end];
            match token.kind {
                Kind::Newline => {
                    self.newline(true);
                    at_line_start = true;
                    leading = "";
                    pending_space = "";
                    self.prev = None;
                    self.pending_split = false;
                    continue;
                }
                Kind::Space => {
                    if at_line_start {
                        leading = token_text;
                    } else {
                        pending_space = token_text;
                    }
                    continue;
                }
                _ => {}
            }
            let mut shift = None;
            if at_line_start {
                self.start_line(index);
                self.note_top_statement(index, leading);
                if token.kind == Kind::BlockComment
                    && !self.options.use_tabs
                    && leading.bytes().all(|byte| byte == b' ')
                {
                    shift = Some(self.indent_columns() as isize - leading.len() as isize);
                }
                at_line_start = false;
            } else if self.split_before(token) {
                self.newline(false);
                self.start_line(index);
            } else {
                let gap = self.gap(token, pending_space);
                self.out.push_str(gap);
            }
            pending_space = "";
            if token.kind.is_code() {
                self.pending_split = false;
            }
            self.emit(token, shift);
            self.prev = Some(Prev {
                kind: token.kind,
                body_assign: token.kind == Kind::Assign && self.top().is_body_level(),
                reference: self.is_reference(token),
            });
            self.track(token);
        }
    }

    fn is_reference(&self, token: Tok) -> bool {
        token.kind == Kind::Amp && self.facts.references.contains(&token.start)
    }

    fn newline(&mut self, original: bool) {
        self.out.push_str(self.newline);
        self.out_line += 1;
        if original {
            self.line_starts.push(self.out.len());
        }
    }

    fn indent_columns(&self) -> usize {
        self.line_level * self.options.indent_width
    }

    /// Notes the input indentation of a line that starts a statement of the file.
    fn note_top_statement(&mut self, index: usize, leading: &str) {
        let top = self.top();
        if self.frames.len() != 1 || self.line_level != top.content_level {
            return;
        }
        let first = self.tokens[index..]
            .iter()
            .find(|token| !matches!(token.kind, Kind::Space | Kind::Marker));
        if !first.is_some_and(|token| token.kind.is_code() && !matches!(token.kind, Kind::Close(_)))
        {
            return;
        }
        let tabs = leading.bytes().filter(|&byte| byte == b'\t').count();
        let spaces = leading.bytes().filter(|&byte| byte == b' ').count();
        let level = tabs + spaces.checked_div(self.options.indent_width).unwrap_or(0);
        self.top_statement_indent = Some(self.top_statement_indent.map_or(level, |m| m.min(level)));
    }

    /// Gives the line that starts with `tokens[index]` its level and writes its indentation.
    fn start_line(&mut self, index: usize) {
        self.line_level = self.level_of_line(index);
        if self.options.use_tabs {
            for _ in 0..self.line_level {
                self.out.push('\t');
            }
        } else {
            for _ in 0..self.indent_columns() {
                self.out.push(' ');
            }
        }
        self.prev = None;
    }

    /// The level of a line that starts with `tokens[index]`, from its first token that is not
    /// a blank or a `§` marker.
    fn level_of_line(&self, index: usize) -> usize {
        let top = self.top();
        let first = self.tokens[index..]
            .iter()
            .find(|token| !matches!(token.kind, Kind::Space | Kind::Marker));
        match first.map(|token| token.kind) {
            None | Some(Kind::Newline) => top.content_level,
            Some(Kind::Close(open)) => self
                .matching(open)
                .map_or(top.content_level, |frame| self.frames[frame].open_level),
            Some(Kind::Directive { .. }) => {
                let word = first.map_or("", |token| {
                    directive_word(&self.text[token.start..token.end])
                });
                match self.conds.last() {
                    Some(cond) if matches!(word, "else" | "elif" | "endif") => cond.level,
                    _ => top.content_level,
                }
            }
            Some(Kind::Open(b'{')) => top.content_level,
            Some(_) => top.content_level + usize::from(top.last == Last::Code),
        }
    }

    /// Whether a line break goes before `token`: a statement follows a `;` that ended one.
    /// Never before a `#word`: first on its line, an unknown one would become a directive.
    fn split_before(&self, token: Tok) -> bool {
        self.facts.clean
            && self.pending_split
            && token.kind.is_code()
            && !matches!(token.kind, Kind::Semi | Kind::Comma | Kind::Close(_))
            && !self.text[token.start..token.end].starts_with('#')
    }

    /// The whitespace between the previous token of the line and `token`, where the input had
    /// `space`.
    fn gap<'s>(&self, token: Tok, space: &'s str) -> &'s str {
        let Some(prev) = self.prev else {
            return space;
        };
        if !self.facts.clean
            || prev.kind.is_comment()
            || token.kind.is_comment()
            || prev.kind == Kind::Marker
            || token.kind == Kind::Marker
            || space.bytes().any(|byte| byte != b' ')
        {
            return space;
        }
        if prev.reference {
            return "";
        }
        if self.is_reference(token) {
            return " ";
        }
        if prev.body_assign || (token.kind == Kind::Assign && self.top().is_body_level()) {
            return " ";
        }
        if matches!(token.kind, Kind::Semi | Kind::Comma) && prev.kind.is_code() {
            return "";
        }
        if space.is_empty() { "" } else { " " }
    }

    /// Writes `token`; a token over several lines gets each of its line ends normalised, and a
    /// block comment first on its line has its inner lines moved by `shift` columns.
    fn emit(&mut self, token: Tok, shift: Option<isize>) {
        let token_text = &self.text[token.start..token.end];
        if !token_text.contains('\n') {
            self.out.push_str(token_text);
            return;
        }
        let comment = token.kind == Kind::BlockComment;
        let mut segments = token_text.split('\n').peekable();
        let mut first = true;
        while let Some(segment) = segments.next() {
            let last = segments.peek().is_none();
            if !first {
                self.newline(true);
            }
            let segment = if last {
                segment
            } else {
                segment.strip_suffix('\r').unwrap_or(segment)
            };
            if !comment {
                self.out.push_str(segment);
            } else if first {
                self.out.push_str(trim_end_blanks(segment));
            } else {
                self.push_comment_line(segment, shift);
            }
            first = false;
        }
    }

    /// An inner line of a block comment: trailing blanks dropped, and its indentation moved by
    /// `shift` columns when it is made of spaces.
    fn push_comment_line(&mut self, segment: &str, shift: Option<isize>) {
        let segment = trim_end_blanks(segment);
        let body = segment.trim_start_matches(' ');
        let spaces = segment.len() - body.len();
        match shift {
            Some(shift)
                if !body.is_empty()
                    && !body.starts_with(|c: char| c.is_ascii() && is_blank(c as u8)) =>
            {
                let spaces = (spaces as isize + shift).max(0) as usize;
                for _ in 0..spaces {
                    self.out.push(' ');
                }
                self.out.push_str(body);
            }
            _ => self.out.push_str(segment),
        }
    }

    /// Updates the bracket levels and the statement state after `token`.
    fn track(&mut self, token: Tok) {
        if let Kind::Directive { .. } = token.kind {
            self.track_conditional(token);
            return;
        }
        if !token.kind.is_code() {
            return;
        }
        match token.kind {
            Kind::Open(open) => {
                self.top_mut().last = Last::Code;
                let frame = Frame {
                    open,
                    open_level: self.line_level,
                    content_level: self.line_level + 1,
                    last: Last::Start,
                    out_line: self.out_line,
                };
                self.frames.push(frame);
            }
            Kind::Close(open) => {
                if let Some(frame) = self.matching(open) {
                    self.frames.truncate(frame);
                    self.top_mut().last = Last::Code;
                } else {
                    // A bracket opened in another file (this one is a fragment): what it closed
                    // ended there.
                    self.top_mut().last = Last::Separator;
                }
            }
            Kind::Semi => {
                let out_line = self.out_line;
                let top = self.top_mut();
                top.last = Last::Separator;
                let earlier = top.open == 0 || top.out_line < out_line;
                self.pending_split = top.is_body_level() && earlier;
            }
            Kind::Comma => self.top_mut().last = Last::Separator,
            _ => self.top_mut().last = Last::Code,
        }
        if self.facts.statement_ends.contains(&token.end) {
            self.top_mut().last = Last::Separator;
        }
    }
}

impl Layout<'_> {
    /// `#if`: remembers the state; `#else`: starts the branch from it again; `#endif`: forgets
    /// it (the last branch's state goes on).
    fn track_conditional(&mut self, token: Tok) {
        match directive_word(&self.text[token.start..token.end]) {
            "if" | "ifdef" | "ifndef" | "ifpathexists" | "ifnpathexists" => {
                self.conds.push(Cond {
                    level: self.line_level,
                    frames: self.frames.clone(),
                });
            }
            "else" | "elif" => {
                if let Some(cond) = self.conds.last() {
                    self.frames.clone_from(&cond.frames);
                }
            }
            "endif" => {
                self.conds.pop();
            }
            _ => {}
        }
    }
}

/// The word of a directive token: `#  ifdef X` -> `ifdef`.
fn directive_word(text: &str) -> &str {
    let rest = text.trim_start_matches('#').trim_start_matches([' ', '\t']);
    let end = rest
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(rest.len());
    &rest[..end]
}

fn trim_end_blanks(text: &str) -> &str {
    text.trim_end_matches(|c: char| c.is_ascii() && is_blank(c as u8))
}
