//! A small reader of the Python that headers are written in: literals, names, assignments and
//! imports are understood; other expressions are checked for syntax and have no value.

use std::collections::HashMap;
use std::fmt;

use super::lex::{KEYWORDS, Tok, Token, tokenize};

/// A Python value, as far as this reader computes it.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Py {
    None,
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
    List(Vec<Py>),
    Tuple(Vec<Py>),
    Dict(Vec<(Py, Py)>),
    /// A value this reader does not compute (a call, an attribute, an operator, ...).
    Opaque,
}

/// The names a header assigned: their values and the line of each assignment.
#[derive(Debug, Default)]
pub(super) struct Namespace {
    /// The value of each name.
    pub(super) values: HashMap<String, Py>,
    /// The line each name was last assigned on.
    pub(super) lines: HashMap<String, u32>,
}

/// A syntax error of the header's Python, at a line of the header.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct PyError {
    /// The 1-based line.
    pub(super) line: u32,
    /// What Python would say.
    pub(super) message: String,
}

impl fmt::Display for PyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

/// Runs the header: every statement is checked, assignments to plain names are recorded.
pub(super) fn execute(code: &str) -> Result<Namespace, PyError> {
    let tokens = tokenize(code)?;
    let mut parser = Parser {
        tokens: &tokens,
        pos: 0,
        namespace: Namespace::default(),
    };
    loop {
        parser.skip_newlines();
        if parser.peek() == &Tok::End {
            break;
        }
        parser.statement()?;
    }
    Ok(parser.namespace)
}

/// An expression: its value, and whether (and as what) it can be assigned to.
struct Expr {
    value: Py,
    target: Target,
}

#[derive(PartialEq)]
enum Target {
    /// A plain name.
    Name(String),
    /// An attribute, subscript or tuple of targets: assignable, not recorded.
    Other,
    /// Not assignable (a literal, a call, an operator).
    None,
}

impl Expr {
    fn value(value: Py) -> Expr {
        Expr {
            value,
            target: Target::None,
        }
    }
}

struct Parser<'a> {
    tokens: &'a [Token],
    pos: usize,
    namespace: Namespace,
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.tokens[self.pos.min(self.tokens.len() - 1)].tok
    }

    fn line(&self) -> u32 {
        self.tokens[self.pos.min(self.tokens.len() - 1)].line
    }

    fn bump(&mut self) -> Tok {
        let tok = self.peek().clone();
        if self.pos < self.tokens.len() - 1 {
            self.pos += 1;
        }
        tok
    }

    fn is_op(&self, op: &str) -> bool {
        matches!(self.peek(), Tok::Op(o) if *o == op)
    }

    fn is_keyword(&self, word: &str) -> bool {
        matches!(self.peek(), Tok::Name(name) if name == word)
    }

    fn eat_op(&mut self, op: &str) -> bool {
        let found = self.is_op(op);
        if found {
            self.bump();
        }
        found
    }

    fn eat_keyword(&mut self, word: &str) -> bool {
        let found = self.is_keyword(word);
        if found {
            self.bump();
        }
        found
    }

    fn syntax_error<T>(&self) -> Result<T, PyError> {
        Err(PyError {
            line: self.line(),
            message: "invalid syntax".to_owned(),
        })
    }

    fn expect_op(&mut self, op: &str) -> Result<(), PyError> {
        if self.eat_op(op) {
            Ok(())
        } else {
            self.syntax_error()
        }
    }

    fn skip_newlines(&mut self) {
        while self.peek() == &Tok::Newline || self.is_op(";") {
            self.bump();
        }
    }

    fn statement(&mut self) -> Result<(), PyError> {
        let line = self.line();
        if self.eat_keyword("import") {
            loop {
                self.dotted_name()?;
                if self.eat_keyword("as") {
                    self.name()?;
                }
                if !self.eat_op(",") {
                    break;
                }
            }
        } else if self.eat_keyword("from") {
            while self.eat_op(".") || self.eat_op("...") {}
            if !self.is_keyword("import") {
                self.dotted_name()?;
            }
            if !self.eat_keyword("import") {
                return self.syntax_error();
            }
            if !self.eat_op("*") {
                let parenthesised = self.eat_op("(");
                loop {
                    self.name()?;
                    if self.eat_keyword("as") {
                        self.name()?;
                    }
                    if !self.eat_op(",") {
                        break;
                    }
                    if parenthesised && self.is_op(")") {
                        break;
                    }
                }
                if parenthesised {
                    self.expect_op(")")?;
                }
            }
        } else if self.eat_keyword("pass") {
        } else if let Tok::Name(word) = self.peek()
            && KEYWORDS.contains(&word.as_str())
            && !matches!(word.as_str(), "not" | "lambda" | "await")
        {
            return Err(PyError {
                line,
                message: format!(
                    "a '{word}' statement (lsp-check reads only assignments and imports)"
                ),
            });
        } else {
            let mut exprs = vec![self.testlist()?];
            if let Tok::Op(op) = self.peek()
                && op.len() >= 2
                && op.ends_with('=')
                && !matches!(*op, "==" | "!=" | "<=" | ">=")
            {
                // Augmented assignment: the target keeps no known value.
                self.bump();
                let target = exprs.remove(0);
                if target.target == Target::None {
                    return Err(PyError {
                        line,
                        message: "illegal expression for augmented assignment".to_owned(),
                    });
                }
                self.testlist()?;
                if let Target::Name(name) = target.target {
                    self.namespace.values.insert(name.clone(), Py::Opaque);
                    self.namespace.lines.insert(name, line);
                }
            } else {
                while self.eat_op("=") {
                    exprs.push(self.testlist()?);
                }
                if let Some(value) = exprs.pop()
                    && !exprs.is_empty()
                {
                    for target in exprs {
                        match target.target {
                            Target::Name(name) => {
                                self.namespace
                                    .values
                                    .insert(name.clone(), value.value.clone());
                                self.namespace.lines.insert(name, line);
                            }
                            Target::Other => {}
                            Target::None => {
                                return Err(PyError {
                                    line,
                                    message: "cannot assign to expression".to_owned(),
                                });
                            }
                        }
                    }
                }
            }
        }
        match self.peek() {
            Tok::Newline | Tok::End => Ok(()),
            Tok::Op(";") => {
                self.bump();
                Ok(())
            }
            _ => self.syntax_error(),
        }
    }

    fn name(&mut self) -> Result<String, PyError> {
        match self.peek() {
            Tok::Name(name) if !KEYWORDS.contains(&name.as_str()) => {
                let name = name.clone();
                self.bump();
                Ok(name)
            }
            _ => self.syntax_error(),
        }
    }

    fn dotted_name(&mut self) -> Result<(), PyError> {
        self.name()?;
        while self.eat_op(".") {
            self.name()?;
        }
        Ok(())
    }

    /// Whether the next token can start an expression.
    fn starts_expression(&self) -> bool {
        match self.peek() {
            Tok::Name(name) => {
                !KEYWORDS.contains(&name.as_str())
                    || matches!(name.as_str(), "not" | "lambda" | "await")
            }
            Tok::Num(_) | Tok::Str(_) => true,
            Tok::Op(op) => matches!(*op, "(" | "[" | "{" | "-" | "+" | "~" | "..." | "*"),
            _ => false,
        }
    }

    /// `a`, or `a, b, ...` (a tuple).
    fn testlist(&mut self) -> Result<Expr, PyError> {
        let first = self.star_or_test()?;
        if !self.is_op(",") {
            return Ok(first);
        }
        let mut items = vec![first];
        while self.eat_op(",") {
            if !self.starts_expression() {
                break;
            }
            items.push(self.star_or_test()?);
        }
        let assignable = items.iter().all(|item| item.target != Target::None);
        Ok(Expr {
            value: Py::Tuple(items.into_iter().map(|item| item.value).collect()),
            target: if assignable {
                Target::Other
            } else {
                Target::None
            },
        })
    }

    fn star_or_test(&mut self) -> Result<Expr, PyError> {
        if self.eat_op("*") {
            let inner = self.or_test()?;
            return Ok(Expr {
                value: Py::Opaque,
                target: if inner.target == Target::None {
                    Target::None
                } else {
                    Target::Other
                },
            });
        }
        self.test()
    }

    fn test(&mut self) -> Result<Expr, PyError> {
        if self.eat_keyword("lambda") {
            while !self.is_op(":") {
                if matches!(self.peek(), Tok::Newline | Tok::End) {
                    return self.syntax_error();
                }
                self.bump();
            }
            self.bump();
            self.test()?;
            return Ok(Expr::value(Py::Opaque));
        }
        let value = self.or_test()?;
        if self.eat_keyword("if") {
            self.or_test()?;
            if !self.eat_keyword("else") {
                return self.syntax_error();
            }
            self.test()?;
            return Ok(Expr::value(Py::Opaque));
        }
        if self.is_op(":=") {
            self.bump();
            self.test()?;
            return Ok(Expr::value(Py::Opaque));
        }
        Ok(value)
    }

    fn or_test(&mut self) -> Result<Expr, PyError> {
        let mut left = self.and_test()?;
        while self.eat_keyword("or") {
            self.and_test()?;
            left = Expr::value(Py::Opaque);
        }
        Ok(left)
    }

    fn and_test(&mut self) -> Result<Expr, PyError> {
        let mut left = self.not_test()?;
        while self.eat_keyword("and") {
            self.not_test()?;
            left = Expr::value(Py::Opaque);
        }
        Ok(left)
    }

    fn not_test(&mut self) -> Result<Expr, PyError> {
        if self.eat_keyword("not") {
            self.not_test()?;
            return Ok(Expr::value(Py::Opaque));
        }
        self.comparison()
    }

    fn comparison(&mut self) -> Result<Expr, PyError> {
        let mut left = self.binary(0)?;
        loop {
            let op = match self.peek() {
                Tok::Op(op) if matches!(*op, "<" | ">" | "==" | ">=" | "<=" | "!=") => true,
                Tok::Name(word) if matches!(word.as_str(), "in" | "is") => true,
                Tok::Name(word) if word == "not" => {
                    matches!(self.tokens.get(self.pos + 1), Some(Token { tok: Tok::Name(next), .. }) if next == "in")
                }
                _ => false,
            };
            if !op {
                return Ok(left);
            }
            if self.eat_keyword("not") {
                self.bump();
            } else if self.eat_keyword("is") {
                self.eat_keyword("not");
            } else {
                self.bump();
            }
            self.binary(0)?;
            left = Expr::value(Py::Opaque);
        }
    }

    /// Binary operators by precedence level: `|`, `^`, `&`, shifts, `+ -`, `* / // % @`.
    fn binary(&mut self, level: usize) -> Result<Expr, PyError> {
        const LEVELS: &[&[&str]] = &[
            &["|"],
            &["^"],
            &["&"],
            &["<<", ">>"],
            &["+", "-"],
            &["*", "/", "//", "%", "@"],
        ];
        if level == LEVELS.len() {
            return self.factor();
        }
        let mut left = self.binary(level + 1)?;
        loop {
            let Tok::Op(op) = self.peek() else {
                return Ok(left);
            };
            if !LEVELS[level].contains(op) {
                return Ok(left);
            }
            let op = *op;
            self.bump();
            let right = self.binary(level + 1)?;
            left = Expr::value(match (op, left.value, right.value) {
                ("+", Py::Str(a), Py::Str(b)) => Py::Str(a + &b),
                _ => Py::Opaque,
            });
        }
    }

    fn factor(&mut self) -> Result<Expr, PyError> {
        if self.eat_op("-") {
            let inner = self.factor()?;
            return Ok(Expr::value(match inner.value {
                Py::Int(value) => Py::Int(-value),
                Py::Float(value) => Py::Float(-value),
                _ => Py::Opaque,
            }));
        }
        if self.eat_op("+") {
            let inner = self.factor()?;
            return Ok(Expr::value(match inner.value {
                value @ (Py::Int(_) | Py::Float(_)) => value,
                _ => Py::Opaque,
            }));
        }
        if self.eat_op("~") {
            self.factor()?;
            return Ok(Expr::value(Py::Opaque));
        }
        self.power()
    }

    fn power(&mut self) -> Result<Expr, PyError> {
        self.eat_keyword("await");
        let mut value = self.atom()?;
        loop {
            if self.eat_op(".") {
                self.name()?;
                value = Expr {
                    value: Py::Opaque,
                    target: Target::Other,
                };
            } else if self.eat_op("(") {
                self.arguments()?;
                value = Expr::value(Py::Opaque);
            } else if self.eat_op("[") {
                self.subscripts()?;
                value = Expr {
                    value: Py::Opaque,
                    target: Target::Other,
                };
            } else {
                break;
            }
        }
        if self.eat_op("**") {
            self.factor()?;
            value = Expr::value(Py::Opaque);
        }
        Ok(value)
    }

    fn arguments(&mut self) -> Result<(), PyError> {
        loop {
            if self.eat_op(")") {
                return Ok(());
            }
            if self.eat_op("*") || self.eat_op("**") {
                self.test()?;
            } else {
                let argument = self.test()?;
                if self.is_keyword("for") {
                    self.skip_comprehension()?;
                } else if self.is_op("=") {
                    if !matches!(argument.target, Target::Name(_)) {
                        return self.syntax_error();
                    }
                    self.bump();
                    self.test()?;
                }
            }
            if !self.eat_op(",") {
                return self.expect_op(")");
            }
        }
    }

    fn subscripts(&mut self) -> Result<(), PyError> {
        loop {
            if self.is_op("]") {
                break;
            }
            if !self.is_op(":") {
                self.test()?;
            }
            while self.eat_op(":") {
                if !self.is_op(":") && !self.is_op("]") && !self.is_op(",") {
                    self.test()?;
                }
            }
            if !self.eat_op(",") {
                break;
            }
        }
        self.expect_op("]")
    }

    /// Skips `for ... in ... [if ...]` up to (not including) the bracket that closes it.
    fn skip_comprehension(&mut self) -> Result<(), PyError> {
        let mut depth = 0usize;
        loop {
            match self.peek() {
                Tok::Op("(" | "[" | "{") => depth += 1,
                Tok::Op(")" | "]" | "}") => {
                    if depth == 0 {
                        return Ok(());
                    }
                    depth -= 1;
                }
                Tok::Newline | Tok::End => return self.syntax_error(),
                _ => {}
            }
            self.bump();
        }
    }

    /// The items of a bracketed display up to `close`; `None` for a comprehension. The flag
    /// says whether a comma was seen.
    fn items(&mut self, close: &str) -> Result<(Option<Vec<Py>>, bool), PyError> {
        let mut items = Vec::new();
        let mut comma = false;
        loop {
            if self.eat_op(close) {
                return Ok((Some(items), comma));
            }
            let item = self.star_or_test()?;
            if items.is_empty() && !comma && self.is_keyword("for") {
                self.skip_comprehension()?;
                self.expect_op(close)?;
                return Ok((None, false));
            }
            items.push(item.value);
            if self.eat_op(",") {
                comma = true;
            } else {
                self.expect_op(close)?;
                return Ok((Some(items), comma));
            }
        }
    }

    fn atom(&mut self) -> Result<Expr, PyError> {
        match self.bump() {
            Tok::Name(name) => match name.as_str() {
                "True" => Ok(Expr::value(Py::Bool(true))),
                "False" => Ok(Expr::value(Py::Bool(false))),
                "None" => Ok(Expr::value(Py::None)),
                _ if KEYWORDS.contains(&name.as_str()) => {
                    self.pos -= 1;
                    self.syntax_error()
                }
                _ => Ok(Expr {
                    value: self
                        .namespace
                        .values
                        .get(&name)
                        .cloned()
                        .unwrap_or(Py::Opaque),
                    target: Target::Name(name),
                }),
            },
            Tok::Num(value) => Ok(Expr::value(value)),
            Tok::Str(first) => {
                let mut value = first;
                while let Tok::Str(next) = self.peek().clone() {
                    self.bump();
                    value = match (value, next) {
                        (Py::Str(a), Py::Str(b)) => Py::Str(a + &b),
                        _ => Py::Opaque,
                    };
                }
                Ok(Expr::value(value))
            }
            Tok::Op("...") => Ok(Expr::value(Py::Opaque)),
            Tok::Op("(") => {
                if self.eat_keyword("yield") {
                    return Err(PyError {
                        line: self.line(),
                        message: "a 'yield' expression (lsp-check does not read it)".to_owned(),
                    });
                }
                let (items, comma) = self.items(")")?;
                Ok(match items {
                    None => Expr::value(Py::Opaque),
                    Some(items) if !comma && items.len() == 1 => {
                        Expr::value(items.into_iter().next().unwrap_or(Py::Opaque))
                    }
                    Some(items) => Expr {
                        value: Py::Tuple(items),
                        target: Target::Other,
                    },
                })
            }
            Tok::Op("[") => {
                let (items, _) = self.items("]")?;
                Ok(Expr {
                    value: items.map_or(Py::Opaque, Py::List),
                    target: Target::Other,
                })
            }
            Tok::Op("{") => self.brace(),
            _ => {
                self.pos -= 1;
                self.syntax_error()
            }
        }
    }

    /// After `{`: a dict, a set, or a comprehension of either.
    fn brace(&mut self) -> Result<Expr, PyError> {
        if self.eat_op("}") {
            return Ok(Expr::value(Py::Dict(Vec::new())));
        }
        let mut entries = Vec::new();
        let mut known = true;
        let mut is_dict = None;
        loop {
            if self.eat_op("**") {
                self.binary(0)?;
                known = false;
                is_dict = Some(true);
            } else {
                let key = self.star_or_test()?;
                let dict = self.eat_op(":");
                if *is_dict.get_or_insert(dict) != dict {
                    return self.syntax_error();
                }
                let value = if dict { self.test()?.value } else { Py::Opaque };
                if entries.is_empty() && known && self.is_keyword("for") {
                    self.skip_comprehension()?;
                    self.expect_op("}")?;
                    return Ok(Expr::value(Py::Opaque));
                }
                entries.push((key.value, value));
            }
            if !self.eat_op(",") {
                self.expect_op("}")?;
                break;
            }
            if self.eat_op("}") {
                break;
            }
        }
        Ok(Expr::value(if is_dict == Some(true) && known {
            Py::Dict(entries)
        } else {
            Py::Opaque
        }))
    }
}

/// The value of the one expression `text` holds (a literal, as in `bm_constants.py`), or `None`
/// if it is no valid expression.
pub(super) fn literal(text: &str) -> Option<Py> {
    let tokens = tokenize(text).ok()?;
    let mut parser = Parser {
        tokens: &tokens,
        pos: 0,
        namespace: Namespace::default(),
    };
    parser.skip_newlines();
    parser.test().ok().map(|expr| expr.value)
}
