//! What the cursor stands in, read from the buffer's tokens alone.
//!
//! The buffer is usually half-typed (`Axis = `, `..Segs.`, an unclosed `{`), which a parser
//! recovers from in ways that say little about the spot. Completion needs much less than a tree:
//! the chain of open braces above the cursor with the heads that opened them (`AnySeg Arm = {`,
//! `Main.Model = {`), the statement the cursor is in up to the cursor, and the path being typed.
//! The preprocessor's tokenizer gives that for any text: comments are dropped, strings are
//! tokens, directives are `#word` tokens whose lines are skipped.

use std::ops::Range;

use anyscript_model::catalog::Catalog;
use anyscript_syntax::lexer::{Token, TokenKind, hash_word, token_text, tokenize};

/// A path being typed at the cursor: `..Segs.Up|` has 2 dots, segments `["Segs"]`, partial `Up`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PathPrefix {
    /// Leading dots.
    pub dots: u32,
    /// The complete segments before the last `.`.
    pub segments: Vec<String>,
    /// The name being typed after the last `.` (possibly empty).
    pub partial: String,
    /// Byte offset of the path's first character (its first dot or name).
    pub start: usize,
    /// Byte offset where `partial` starts.
    pub partial_start: usize,
}

impl PathPrefix {
    /// Whether only a plain name (or nothing) is typed: no dots, no segments.
    pub fn is_plain(&self) -> bool {
        self.dots == 0 && self.segments.is_empty()
    }
}

/// What opened a body.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Head {
    /// `Type [&] Name [args] = {`.
    Declaration {
        /// The class as written.
        class: String,
        /// The declared name.
        name: String,
    },
    /// `a.b.c = {`: a re-open.
    Reopen {
        /// The names of the path (a re-open has no leading dots).
        segments: Vec<String>,
    },
    /// `#class_template Name(..., __CLASS__ = C) {`.
    Template {
        /// The class of an instance.
        class: String,
    },
    /// Anything else.
    Unknown,
}

/// An open body above the cursor.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OpenBody {
    /// Byte offset of its `{`.
    pub open: usize,
    /// What opened it.
    pub head: Head,
    /// Its class as the text and the catalog tell it (the declared class, the type of a
    /// re-opened member), without the model.
    pub class: Option<String>,
}

/// The left side of the statement whose value the cursor is in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Lhs {
    /// `Type [&] Name = |`.
    Declaration {
        /// The class as written.
        class: String,
        /// Whether it declares a reference (`&`).
        reference: bool,
    },
    /// `a.b = |`.
    Assign {
        /// The names of the assigned path.
        segments: Vec<String>,
    },
    /// Something else (a `#define` body, template arguments).
    Unknown,
}

/// The directive whose string the cursor is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathDirective {
    /// `#include` or `#import`: `.any` files and folders.
    Include,
    /// `#path NAME "..."`, `#ifpathexists "..."`: any file or folder.
    Path,
}

/// What kind of thing may be written at the cursor.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Spot {
    /// Nothing can be offered: a comment, a plain string, a name being declared, after an
    /// operand.
    Nothing,
    /// The start of a statement: a class to declare, a member to assign, an object to re-open.
    Statement,
    /// An expression: a value, a reference, an argument.
    Value {
        /// The statement's left side.
        lhs: Lhs,
        /// Right after `&` (a pointer), or the whole value of a reference declaration.
        reference: bool,
    },
    /// The string of a path directive, with the text written before the cursor.
    PathString {
        /// Which directive.
        directive: PathDirective,
        /// The string's text from after the opening quote to the cursor.
        written: String,
        /// Byte offset after the opening quote.
        start: usize,
    },
    /// The operand of `#ifdef`, `#ifndef`, `#undef`, `#if`: a macro or path name.
    DirectiveOperand,
    /// A directive keyword being typed (`#inc|`), starting at the `#`.
    DirectiveKeyword {
        /// Byte offset of the `#`.
        start: usize,
    },
}

/// Everything completion reads from the buffer's text.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CursorContext {
    /// What may be written.
    pub spot: Spot,
    /// The path being typed.
    pub path: PathPrefix,
    /// The open bodies above the cursor, outermost first.
    pub bodies: Vec<OpenBody>,
    /// Names assigned by plain statements (`Name = ...;`, `Name.x = ...;`) directly in the
    /// innermost body, anywhere in it.
    pub assigned: Vec<String>,
    /// Names of `#define`s and `#path`s in the buffer: (name, replacement or value text,
    /// parameters of a function-like macro, whether it is a `#path`).
    pub defines: Vec<BufferDefine>,
}

/// A `#define` or `#path` written in the buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BufferDefine {
    /// The name.
    pub name: String,
    /// The rest of the line.
    pub value: String,
    /// Parameters of a function-like macro.
    pub params: Option<Vec<String>>,
    /// `#path` rather than `#define`.
    pub is_path: bool,
}

/// Directives whose operands run to the end of their line.
const LINE_DIRECTIVES: &[&str] = &[
    "define",
    "undef",
    "path",
    "if",
    "ifdef",
    "ifndef",
    "ifpathexists",
    "ifnpathexists",
    "elif",
    "else",
    "endif",
    "pragma",
    "error",
    "message",
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum LevelKind {
    Top,
    Body,
    Array,
    Paren,
}

#[derive(Debug)]
struct Level {
    kind: LevelKind,
    open: usize,
    head: Head,
    class: Option<String>,
    /// Token indices of the statement (or array element run) being read at this level.
    stmt: Vec<usize>,
}

struct Reader<'a> {
    text: &'a str,
    tokens: Vec<Token>,
    catalog: &'a Catalog,
}

impl<'a> Reader<'a> {
    fn raw(&self, index: usize) -> &'a str {
        self.tokens[index].raw(self.text)
    }

    fn is_punct(&self, index: usize, punct: &str) -> bool {
        self.tokens[index].kind == TokenKind::Punct && self.raw(index) == punct
    }

    fn ident(&self, index: usize) -> Option<String> {
        (self.tokens[index].kind == TokenKind::Ident)
            .then(|| token_text(self.raw(index)).into_owned())
    }

    fn is_operand(&self, index: usize) -> bool {
        match self.tokens[index].kind {
            TokenKind::Ident | TokenKind::Number | TokenKind::String { .. } => true,
            TokenKind::Punct => matches!(self.raw(index), ")" | "]" | "}"),
            _ => false,
        }
    }

    fn directive_word(&self, index: usize) -> Option<&'a str> {
        (self.tokens[index].kind == TokenKind::HashWord).then(|| hash_word(self.raw(index)))
    }

    /// The index after a line directive that starts at `index`.
    fn skip_line(&self, index: usize) -> usize {
        let mut next = index + 1;
        while next < self.tokens.len() && !self.tokens[next].line_start {
            next += 1;
        }
        next
    }
}

/// Reads the context of `offset` in `text`.
pub fn context_at(text: &str, offset: usize, catalog: &Catalog) -> CursorContext {
    let offset = floor_char_boundary(text, offset.min(text.len()));
    let reader = Reader {
        text,
        tokens: tokenize(text),
        catalog,
    };
    let defines = buffer_defines(&reader);
    let mut context = CursorContext {
        spot: Spot::Nothing,
        path: PathPrefix {
            start: offset,
            partial_start: offset,
            ..PathPrefix::default()
        },
        bodies: Vec::new(),
        assigned: Vec::new(),
        defines,
    };
    let tokens = &reader.tokens;
    // Tokens that start before the cursor.
    let cut = tokens.partition_point(|token| (token.start as usize) < offset);
    if let Some(last) = cut.checked_sub(1) {
        let token = tokens[last];
        if let TokenKind::String { terminated } = token.kind {
            let inside =
                offset < token.end as usize || (!terminated && offset == token.end as usize);
            if inside {
                context.spot = string_spot(&reader, last, offset);
                return context;
            }
        }
    }
    let gap_start = cut
        .checked_sub(1)
        .map_or(0, |last| tokens[last].end as usize);
    if gap_start <= offset && in_comment(&text[gap_start..offset]) {
        return context;
    }
    // The token the cursor touches: a name being typed, or a directive keyword.
    let mut k = cut;
    if let Some(last) = cut.checked_sub(1)
        && tokens[last].end as usize >= offset
    {
        match tokens[last].kind {
            TokenKind::Ident => {
                context.path.partial = text[tokens[last].start as usize..offset].replace('§', "");
                context.path.partial_start = tokens[last].start as usize;
                k = last;
            }
            TokenKind::HashWord | TokenKind::Hash if tokens[last].line_start => {
                context.spot = Spot::DirectiveKeyword {
                    start: tokens[last].start as usize,
                };
                return context;
            }
            TokenKind::Number | TokenKind::HashWord | TokenKind::Hash | TokenKind::Unknown => {
                return context;
            }
            _ => {}
        }
    }
    // The path before the name: `a.b.` or `..`.
    let mut segments = Vec::new();
    let mut dots = 0;
    let mut first = k;
    while first > 0 && reader.is_punct(first - 1, ".") {
        let dot = first - 1;
        if dot > 0 && tokens[dot - 1].kind == TokenKind::Ident && !tokens[dot].space_before {
            segments.push(reader.ident(dot - 1).unwrap_or_default());
            first = dot - 1;
            continue;
        }
        dots = 0;
        let mut index = dot + 1;
        while index > 0 && reader.is_punct(index - 1, ".") {
            dots += 1;
            index -= 1;
        }
        first = index;
        // `f(x).` or `a[0].`: a member of an expression, which nothing here can list.
        if first > 0 && reader.is_operand(first - 1) && !tokens[first].space_before {
            return context;
        }
        break;
    }
    segments.reverse();
    context.path.dots = dots;
    context.path.segments = segments;
    if first < k {
        context.path.start = tokens[first].start as usize;
    } else {
        context.path.start = context.path.partial_start;
    }
    // A newline between the last token and the cursor ends a directive line.
    let path_begin = if first < k {
        tokens[first].start as usize
    } else {
        context.path.partial_start
    };
    let newline_before = first == 0 || {
        let from = tokens[first - 1].end as usize;
        text.get(from..path_begin.max(from))
            .is_some_and(|gap| gap.contains('\n'))
    };
    let (levels, directive) = scan(&reader, first);
    if let Some(start) = directive
        && !newline_before
    {
        context.spot = directive_spot(&reader, start, first);
        return context;
    }
    context.bodies = levels
        .iter()
        .filter(|level| level.kind == LevelKind::Body)
        .map(|level| OpenBody {
            open: level.open,
            head: level.head.clone(),
            class: level.class.clone(),
        })
        .collect();
    let innermost_body = levels
        .iter()
        .rposition(|level| matches!(level.kind, LevelKind::Top | LevelKind::Body))
        .unwrap_or(0);
    context.assigned = assigned_names(&reader, &levels[innermost_body], first);
    context.spot = spot(&reader, &levels, innermost_body, first);
    context
}

fn floor_char_boundary(text: &str, mut offset: usize) -> usize {
    while offset > 0 && !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Whether the end of `gap` (text between tokens) is inside a comment.
fn in_comment(gap: &str) -> bool {
    let bytes = gap.as_bytes();
    let mut index = 0;
    while index < bytes.len() {
        if bytes[index] == b'/' && bytes.get(index + 1) == Some(&b'/') {
            match gap[index..].find('\n') {
                Some(end) => index += end + 1,
                None => return true,
            }
        } else if bytes[index] == b'/' && bytes.get(index + 1) == Some(&b'*') {
            match gap[index + 2..].find("*/") {
                Some(end) => index += end + 4,
                None => return true,
            }
        } else {
            index += 1;
        }
    }
    false
}

fn string_spot(reader: &Reader<'_>, index: usize, offset: usize) -> Spot {
    let token = reader.tokens[index];
    let start = token.start as usize + 1;
    let written = reader.text[start..offset.max(start)].to_owned();
    let directive = index
        .checked_sub(1)
        .and_then(|before| match reader.directive_word(before) {
            Some("include" | "import") => Some(PathDirective::Include),
            Some("ifpathexists" | "ifnpathexists") => Some(PathDirective::Path),
            _ => {
                let word = before.checked_sub(1).and_then(|b| reader.directive_word(b));
                (reader.tokens[before].kind == TokenKind::Ident && word == Some("path"))
                    .then_some(PathDirective::Path)
            }
        });
    match directive {
        Some(directive) => Spot::PathString {
            directive,
            written,
            start,
        },
        None => Spot::Nothing,
    }
}

fn directive_spot(reader: &Reader<'_>, start: usize, cursor_token: usize) -> Spot {
    match reader.directive_word(start) {
        Some("ifdef" | "ifndef" | "undef") if cursor_token == start + 1 => Spot::DirectiveOperand,
        Some("if" | "elif") => Spot::DirectiveOperand,
        // The replacement text of a `#define`, after its name (and parameters).
        Some("define") if cursor_token > start + 1 => Spot::Value {
            lhs: Lhs::Unknown,
            reference: false,
        },
        _ => Spot::Nothing,
    }
}

/// The `#define`s and `#path`s of the buffer.
fn buffer_defines(reader: &Reader<'_>) -> Vec<BufferDefine> {
    let mut out = Vec::new();
    let tokens = &reader.tokens;
    for index in 0..tokens.len() {
        let Some(word @ ("define" | "path")) = reader.directive_word(index) else {
            continue;
        };
        let Some(name) = (index + 1 < tokens.len() && !tokens[index + 1].line_start)
            .then(|| reader.ident(index + 1))
            .flatten()
        else {
            continue;
        };
        let end = reader.skip_line(index);
        let mut body_start = index + 2;
        let mut params = None;
        if word == "define"
            && body_start < end
            && reader.is_punct(body_start, "(")
            && !tokens[body_start].space_before
        {
            let mut names = Vec::new();
            let mut at = body_start + 1;
            while at < end && !reader.is_punct(at, ")") {
                if let Some(param) = reader.ident(at) {
                    names.push(param);
                }
                at += 1;
            }
            params = Some(names);
            body_start = (at + 1).min(end);
        }
        let value = if body_start < end {
            let from = tokens[body_start].start as usize;
            let to = tokens[end - 1].end as usize;
            reader.text[from..to].to_owned()
        } else {
            String::new()
        };
        out.push(BufferDefine {
            name,
            value,
            params,
            is_path: word == "path",
        });
    }
    out
}

/// Reads tokens `0..end` into the stack of open levels. Returns the levels and, if `end` falls
/// inside a line directive, the index of that directive's `#word`.
fn scan(reader: &Reader<'_>, end: usize) -> (Vec<Level>, Option<usize>) {
    let mut levels = vec![Level {
        kind: LevelKind::Top,
        open: 0,
        head: Head::Unknown,
        class: None,
        stmt: Vec::new(),
    }];
    let mut index = 0;
    // Whether the previous token closed a body: a statement after it on a new line starts
    // afresh even without the `;` that should follow.
    let mut closed_body = false;
    while index < end {
        let token = reader.tokens[index];
        let after_body = std::mem::take(&mut closed_body);
        if after_body
            && token.line_start
            && !(token.kind == TokenKind::Punct && reader.raw(index) == ";")
        {
            let top = levels.len() - 1;
            levels[top].stmt.clear();
        }
        if let Some(word) = reader.directive_word(index) {
            if matches!(word, "include" | "import") {
                index += 1;
                if index < end && matches!(reader.tokens[index].kind, TokenKind::String { .. }) {
                    index += 1;
                }
                continue;
            }
            if LINE_DIRECTIVES.contains(&word) {
                let next = reader.skip_line(index);
                if next >= end {
                    return (levels, Some(index));
                }
                index = next;
                continue;
            }
        }
        let top = levels.len() - 1;
        if token.kind == TokenKind::Punct {
            match reader.raw(index) {
                "{" => {
                    let enclosing = levels
                        .iter()
                        .rev()
                        .find(|level| matches!(level.kind, LevelKind::Top | LevelKind::Body))
                        .and_then(|level| level.class.clone());
                    let (kind, head) =
                        classify_brace(reader, &levels[top], index, enclosing.as_deref());
                    let class = head_class(reader.catalog, &head, enclosing.as_deref());
                    levels[top].stmt.push(index);
                    levels.push(Level {
                        kind,
                        open: token.start as usize,
                        head,
                        class,
                        stmt: Vec::new(),
                    });
                    index += 1;
                    continue;
                }
                "(" | "[" => {
                    levels[top].stmt.push(index);
                    levels.push(Level {
                        kind: LevelKind::Paren,
                        open: token.start as usize,
                        head: Head::Unknown,
                        class: None,
                        stmt: Vec::new(),
                    });
                    index += 1;
                    continue;
                }
                "}" | ")" | "]" => {
                    let closing = reader.raw(index);
                    // Pop to the matching level; a stray closer is ignored.
                    let wanted = |kind: LevelKind| match closing {
                        "}" => matches!(kind, LevelKind::Body | LevelKind::Array),
                        _ => kind == LevelKind::Paren,
                    };
                    let top = match levels.iter().rposition(|level| wanted(level.kind)) {
                        Some(position) if position > 0 => {
                            closed_body = levels[position].kind == LevelKind::Body;
                            levels.truncate(position);
                            levels.len() - 1
                        }
                        _ => {
                            // A stray closer ends whatever statement was being read.
                            levels[top].stmt.clear();
                            index += 1;
                            continue;
                        }
                    };
                    levels[top].stmt.push(index);
                    index += 1;
                    continue;
                }
                ";" => {
                    if matches!(levels[top].kind, LevelKind::Top | LevelKind::Body) {
                        levels[top].stmt.clear();
                    } else {
                        // A `;` inside an array or parentheses: the braces are unbalanced; close
                        // them so the statement structure recovers.
                        if let Some(position) = levels.iter().rposition(|level| {
                            matches!(level.kind, LevelKind::Top | LevelKind::Body)
                        }) {
                            levels.truncate(position + 1);
                        }
                        let top = levels.len() - 1;
                        levels[top].stmt.clear();
                    }
                    index += 1;
                    continue;
                }
                _ => {}
            }
        }
        levels[top].stmt.push(index);
        index += 1;
    }
    (levels, None)
}

/// The class of a body from its head alone: the declared class, `AnyFolder` for `Main`, the
/// catalog type of a re-opened member of `enclosing`.
fn head_class(catalog: &Catalog, head: &Head, enclosing: Option<&str>) -> Option<String> {
    match head {
        Head::Declaration { class, .. } | Head::Template { class } => Some(class.clone()),
        Head::Reopen { segments } if segments.len() == 1 && segments[0] == "Main" => {
            Some("AnyFolder".to_owned())
        }
        Head::Reopen { segments } => {
            let members = catalog.member_path(enclosing?, &segments.join(".")).ok()?;
            members
                .last()
                .and_then(|found| found.member.class_name())
                .map(str::to_owned)
        }
        Head::Unknown => None,
    }
}

/// The catalog member a path names in `class`, if it does.
fn member_type<'c>(catalog: &'c Catalog, class: &str, segments: &[String]) -> Option<&'c str> {
    let members = catalog.member_path(class, &segments.join(".")).ok()?;
    members.last().map(|found| found.member.ty.as_str())
}

/// Whether the `{` at `index` opens a body or an array, and what opened it. `enclosing` is the
/// class of the body the statement stands in, if known.
fn classify_brace(
    reader: &Reader<'_>,
    level: &Level,
    index: usize,
    enclosing: Option<&str>,
) -> (LevelKind, Head) {
    if matches!(level.kind, LevelKind::Array | LevelKind::Paren) {
        return (LevelKind::Array, Head::Unknown);
    }
    let stmt = &level.stmt;
    let Some(&last) = stmt.last() else {
        // `{` at the start of a statement: not AnyScript; read it as a body.
        return (LevelKind::Body, Head::Unknown);
    };
    let starts_template = stmt
        .first()
        .is_some_and(|&first| reader.directive_word(first) == Some("class_template"));
    if starts_template {
        return (LevelKind::Body, template_head(reader, stmt));
    }
    if !(reader.is_punct(last, "=") || reader.is_punct(last, "??=")) {
        return (LevelKind::Array, Head::Unknown);
    }
    let lhs = &stmt[..stmt.len() - 1];
    match parse_lhs(reader, lhs) {
        Lhs::Declaration { class, .. } => {
            let name = declared_name(reader, lhs).unwrap_or_default();
            let value_class = reader
                .catalog
                .canonical_class(&class)
                .is_some_and(|(info, _)| info.value_class.is_some());
            if value_class {
                (LevelKind::Array, Head::Unknown)
            } else {
                (LevelKind::Body, Head::Declaration { class, name })
            }
        }
        Lhs::Assign { segments } => {
            // A member the catalog knows: its type decides.
            if let Some(ty) =
                enclosing.and_then(|class| member_type(reader.catalog, class, &segments))
            {
                let value = ty.starts_with("enum:")
                    || reader
                        .catalog
                        .canonical_class(ty)
                        .is_some_and(|(info, _)| info.value_class.is_some());
                return if value {
                    (LevelKind::Array, Head::Unknown)
                } else {
                    (LevelKind::Body, Head::Reopen { segments })
                };
            }
            if looks_like_array(reader, index) {
                (LevelKind::Array, Head::Unknown)
            } else {
                (LevelKind::Body, Head::Reopen { segments })
            }
        }
        Lhs::Unknown => (LevelKind::Array, Head::Unknown),
    }
}

/// Whether the text after the `{` at `index` reads as array elements rather than statements.
fn looks_like_array(reader: &Reader<'_>, index: usize) -> bool {
    let tokens = &reader.tokens;
    let Some(first) = tokens.get(index + 1) else {
        return false;
    };
    match first.kind {
        TokenKind::Number | TokenKind::String { .. } => return true,
        TokenKind::Punct => {
            return matches!(reader.raw(index + 1), "{" | "-" | "+" | "&" | "(" | ".");
        }
        TokenKind::Ident => {}
        _ => return false,
    }
    // A name first: statements have `=` or `;` before any `,` or `}`.
    let mut depth = 0;
    let end = tokens.len().min(index + 200);
    for (at, token) in tokens.iter().enumerate().take(end).skip(index + 1) {
        if token.kind != TokenKind::Punct {
            continue;
        }
        match reader.raw(at) {
            "(" | "[" | "{" => depth += 1,
            ")" | "]" => depth -= 1,
            "}" if depth == 0 => return true,
            "}" => depth -= 1,
            "," if depth == 0 => return true,
            "=" | "??=" | ";" if depth == 0 => return false,
            _ => {}
        }
    }
    false
}

fn template_head(reader: &Reader<'_>, stmt: &[usize]) -> Head {
    // `__CLASS__ = AnySeg` among the parameters.
    for window in stmt.windows(3) {
        if reader.ident(window[0]).as_deref() == Some("__CLASS__")
            && reader.is_punct(window[1], "=")
            && let Some(class) = reader.ident(window[2])
        {
            return Head::Template { class };
        }
    }
    Head::Template {
        class: "AnyFolder".to_owned(),
    }
}

/// The tokens of a statement's left side as a declaration or an assignment.
fn parse_lhs(reader: &Reader<'_>, lhs: &[usize]) -> Lhs {
    let mut tokens: Vec<usize> = lhs.to_vec();
    if tokens
        .first()
        .is_some_and(|&first| reader.directive_word(first) == Some("var"))
    {
        tokens.remove(0);
    }
    // Template arguments after the name: `Tpl Name(A = 1)`.
    if let Some(paren) = tokens.iter().position(|&t| reader.is_punct(t, "(")) {
        tokens.truncate(paren);
    }
    let reference = tokens.iter().any(|&t| reader.is_punct(t, "&"));
    let words: Vec<usize> = tokens
        .iter()
        .copied()
        .filter(|&t| !reader.is_punct(t, "&"))
        .collect();
    // A path: names joined by dots, no blanks needed.
    let is_path = !words.is_empty()
        && words.iter().enumerate().all(|(i, &t)| {
            if i % 2 == 0 {
                reader.tokens[t].kind == TokenKind::Ident
            } else {
                reader.is_punct(t, ".")
            }
        })
        && words.len() % 2 == 1;
    if is_path && !reference {
        let segments = words
            .iter()
            .step_by(2)
            .filter_map(|&t| reader.ident(t))
            .collect();
        return Lhs::Assign { segments };
    }
    if words.len() == 2
        && let (Some(class), Some(_)) = (reader.ident(words[0]), reader.ident(words[1]))
    {
        return Lhs::Declaration { class, reference };
    }
    Lhs::Unknown
}

fn declared_name(reader: &Reader<'_>, lhs: &[usize]) -> Option<String> {
    let end = lhs
        .iter()
        .position(|&t| reader.is_punct(t, "("))
        .unwrap_or(lhs.len());
    lhs[..end].iter().rev().find_map(|&t| reader.ident(t))
}

/// What may be written at token `first` (where the typed path starts).
fn spot(reader: &Reader<'_>, levels: &[Level], innermost_body: usize, first: usize) -> Spot {
    let top = &levels[levels.len() - 1];
    let body = &levels[innermost_body];
    let previous = first.checked_sub(1);
    let previous_is = |punct: &str| previous.is_some_and(|p| reader.is_punct(p, punct));
    if top.kind == LevelKind::Top || top.kind == LevelKind::Body {
        let stmt = &top.stmt;
        let assign = stmt
            .iter()
            .position(|&t| reader.is_punct(t, "=") || reader.is_punct(t, "??="));
        match assign {
            None => {
                let only_var = stmt
                    .iter()
                    .all(|&t| reader.directive_word(t) == Some("var"));
                if only_var {
                    Spot::Statement
                } else {
                    // `Type |`, `Type &|`: a name is being declared.
                    Spot::Nothing
                }
            }
            Some(position) => value_spot(reader, &stmt[..position], previous, previous_is("&")),
        }
    } else {
        // Inside an array or parentheses.
        let open_paren = top.kind == LevelKind::Paren;
        let lhs_end = body
            .stmt
            .iter()
            .position(|&t| reader.is_punct(t, "=") || reader.is_punct(t, "??="));
        match lhs_end {
            // `Tpl Name(Arg = ...)`: template arguments, named.
            None if open_paren => {
                let args_assign = top.stmt.last().is_some_and(|&t| reader.is_punct(t, "="));
                if previous_is("=") && args_assign {
                    Spot::Value {
                        lhs: Lhs::Unknown,
                        reference: false,
                    }
                } else {
                    Spot::Nothing
                }
            }
            None => Spot::Nothing,
            Some(position) => {
                value_spot(reader, &body.stmt[..position], previous, previous_is("&"))
            }
        }
    }
}

fn value_spot(reader: &Reader<'_>, lhs: &[usize], previous: Option<usize>, pointer: bool) -> Spot {
    // After an operand a value cannot start: `Axis = z |`.
    if previous.is_some_and(|p| reader.is_operand(p)) {
        return Spot::Nothing;
    }
    let lhs = parse_lhs(reader, lhs);
    let whole_value =
        previous.is_some_and(|p| reader.is_punct(p, "=") || reader.is_punct(p, "??="));
    let reference = pointer
        || (whole_value
            && matches!(
                lhs,
                Lhs::Declaration {
                    reference: true,
                    ..
                }
            ));
    Spot::Value { lhs, reference }
}

/// The names that plain statements in the innermost body assign (first segment of the left
/// side), over the whole body, the statement at the cursor excepted.
fn assigned_names(reader: &Reader<'_>, body: &Level, cursor_token: usize) -> Vec<String> {
    let tokens = &reader.tokens;
    let start = if body.kind == LevelKind::Top {
        0
    } else {
        tokens.partition_point(|t| (t.start as usize) <= body.open)
    };
    let mut names = Vec::new();
    let mut depth = 0usize;
    let mut stmt: Vec<usize> = Vec::new();
    let mut index = start;
    while index < tokens.len() {
        if let Some(word) = reader.directive_word(index) {
            if matches!(word, "include" | "import") {
                index += 2;
                continue;
            }
            if LINE_DIRECTIVES.contains(&word) {
                index = reader.skip_line(index);
                continue;
            }
        }
        if tokens[index].kind == TokenKind::Punct {
            match reader.raw(index) {
                "{" | "(" | "[" => depth += 1,
                "}" | ")" | "]" => {
                    if depth == 0 {
                        break;
                    }
                    depth -= 1;
                }
                ";" if depth == 0 => stmt.clear(),
                "=" | "??=" if depth == 0 => {
                    let at_cursor = stmt.contains(&cursor_token);
                    if !at_cursor && let Lhs::Assign { segments } = parse_lhs(reader, &stmt) {
                        names.extend(segments.into_iter().next());
                    }
                }
                _ => {}
            }
        }
        if depth == 0 && !reader.is_punct(index, ";") {
            stmt.push(index);
        }
        index += 1;
    }
    names
}

/// The byte range the text of a completion replaces: the name being typed.
pub fn replace_range(context: &CursorContext, offset: usize) -> Range<usize> {
    context.path.partial_start..offset.max(context.path.partial_start)
}
