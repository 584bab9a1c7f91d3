//! The tokenizer of the header's Python: names, numbers, strings (with their prefixes and
//! escapes), operators and logical lines, with Python's errors for what it rejects.

use super::python::{Py, PyError};

/// One token of the header's Python.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Tok {
    Name(String),
    Num(Py),
    Str(Py),
    Op(&'static str),
    Newline,
    End,
}

/// A token with its line.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Token {
    /// The token.
    pub(super) tok: Tok,
    /// The 1-based line it starts on.
    pub(super) line: u32,
}

/// Python's keywords: no name can be one.
pub(super) const KEYWORDS: &[&str] = &[
    "and", "as", "assert", "async", "await", "break", "class", "continue", "def", "del", "elif",
    "else", "except", "finally", "for", "from", "global", "if", "import", "in", "is", "lambda",
    "nonlocal", "not", "or", "pass", "raise", "return", "try", "while", "with", "yield",
];

const OPERATORS: &[&str] = &[
    "**=", "//=", ">>=", "<<=", "...", "->", ":=", "**", "//", "==", "!=", "<=", ">=", "<<", ">>",
    "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^=", "@=", "+", "-", "*", "/", "%", "@", "&", "|",
    "^", "~", "<", ">", "(", ")", "[", "]", "{", "}", ",", ":", ".", ";", "=",
];

/// The tokens of `code`, ending with [`Tok::End`]; a syntax error of the tokenizer is an error.
pub(super) fn tokenize(code: &str) -> Result<Vec<Token>, PyError> {
    let mut lexer = Lexer {
        chars: code.chars().collect(),
        i: 0,
        line: 1,
        depth: 0,
        at_line_start: true,
        tokens: Vec::new(),
    };
    while lexer.i < lexer.chars.len() {
        if lexer.at_line_start && lexer.depth == 0 {
            lexer.indentation()?;
        } else {
            lexer.token()?;
        }
    }
    lexer.finish()
}

/// The state of one [`tokenize`].
struct Lexer {
    chars: Vec<char>,
    /// The next character.
    i: usize,
    /// The 1-based line of `chars[i]`.
    line: u32,
    /// Open brackets: inside them, line ends do not end the logical line.
    depth: usize,
    /// Whether `chars[i]` starts a physical line outside brackets.
    at_line_start: bool,
    tokens: Vec<Token>,
}

impl Lexer {
    fn error(&self, message: &str) -> PyError {
        PyError {
            line: self.line,
            message: message.to_owned(),
        }
    }

    fn push(&mut self, tok: Tok, line: u32) {
        self.tokens.push(Token { tok, line });
    }

    /// Measures the indentation of a new logical line: a header has no blocks, so any is an
    /// error (on a line that is not blank).
    fn indentation(&mut self) -> Result<(), PyError> {
        let mut j = self.i;
        while j < self.chars.len() && matches!(self.chars[j], ' ' | '\t' | '\x0c') {
            j += 1;
        }
        let blank = j >= self.chars.len() || matches!(self.chars[j], '\n' | '#' | '\r');
        if !blank && j > self.i {
            return Err(self.error("unexpected indent"));
        }
        self.at_line_start = false;
        self.i = j;
        Ok(())
    }

    /// Reads what starts at `chars[i]`: a line end, blanks, a comment, a continuation, or a
    /// token.
    fn token(&mut self) -> Result<(), PyError> {
        let c = self.chars[self.i];
        match c {
            '\n' => {
                if self.depth == 0 {
                    if self.tokens.last().is_some_and(|t| t.tok != Tok::Newline) {
                        self.push(Tok::Newline, self.line);
                    }
                    self.at_line_start = true;
                }
                self.line += 1;
                self.i += 1;
            }
            ' ' | '\t' | '\r' | '\x0c' => self.i += 1,
            '#' => {
                while self.i < self.chars.len() && self.chars[self.i] != '\n' {
                    self.i += 1;
                }
            }
            '\\' => {
                if self.chars.get(self.i + 1) == Some(&'\n') {
                    self.line += 1;
                    self.i += 2;
                } else {
                    return Err(
                        self.error("unexpected character after line continuation character")
                    );
                }
            }
            _ if c.is_alphabetic() || c == '_' => self.word()?,
            '\'' | '"' => {
                let start_line = self.line;
                let text = read_string(&self.chars, &mut self.i, &mut self.line, false)?;
                self.push(Tok::Str(Py::Str(text)), start_line);
            }
            _ if c.is_ascii_digit()
                || (c == '.' && self.chars.get(self.i + 1).is_some_and(char::is_ascii_digit)) =>
            {
                self.number()?;
            }
            _ => self.operator(c)?,
        }
        Ok(())
    }

    /// A name, or a string with a prefix (`r'...'`, `f"..."`).
    fn word(&mut self) -> Result<(), PyError> {
        let chars = &self.chars;
        let start = self.i;
        let mut i = self.i;
        while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
            i += 1;
        }
        self.i = i;
        let word: String = chars[start..i].iter().collect();
        let lower = word.to_ascii_lowercase();
        let is_prefix = matches!(
            lower.as_str(),
            "r" | "u" | "b" | "f" | "rb" | "br" | "fr" | "rf"
        );
        if is_prefix && matches!(chars.get(i), Some('\'' | '"')) {
            let raw = lower.contains('r');
            // Formatted and bytes strings are no text a header's value can be.
            let formatted = lower.contains('f') || lower.contains('b');
            let start_line = self.line;
            let text = read_string(&self.chars, &mut self.i, &mut self.line, raw)?;
            let value = if formatted { Py::Opaque } else { Py::Str(text) };
            self.push(Tok::Str(value), start_line);
        } else {
            self.push(Tok::Name(word), self.line);
        }
        Ok(())
    }

    /// A number: decimal, hexadecimal, octal, binary, with a fraction or an exponent.
    fn number(&mut self) -> Result<(), PyError> {
        let chars = &self.chars;
        let start = self.i;
        let mut i = self.i;
        while i < chars.len() {
            let d = chars[i];
            let exponent_sign = matches!(d, '+' | '-')
                && matches!(chars[i - 1], 'e' | 'E')
                && !chars[start..i].iter().any(|x| matches!(x, 'x' | 'X'));
            if d.is_ascii_alphanumeric() || d == '_' || d == '.' || exponent_sign {
                i += 1;
            } else {
                break;
            }
        }
        self.i = i;
        let text: String = chars[start..i].iter().collect();
        let value = parse_number(&text).ok_or_else(|| self.error("invalid number"))?;
        self.push(Tok::Num(value), self.line);
        Ok(())
    }

    /// An operator or a bracket (the longest that matches), keeping count of open brackets.
    fn operator(&mut self, c: char) -> Result<(), PyError> {
        let rest: String = self.chars[self.i..self.chars.len().min(self.i + 3)]
            .iter()
            .collect();
        let Some(op) = OPERATORS.iter().find(|op| rest.starts_with(**op)) else {
            return Err(self.error(&format!("invalid character '{c}'")));
        };
        match *op {
            "(" | "[" | "{" => self.depth += 1,
            ")" | "]" | "}" => {
                self.depth = self
                    .depth
                    .checked_sub(1)
                    .ok_or_else(|| self.error(&format!("unmatched '{op}'")))?;
            }
            _ => {}
        }
        self.push(Tok::Op(op), self.line);
        self.i += op.chars().count();
        Ok(())
    }

    /// The tokens, with the last logical line ended and [`Tok::End`] after it.
    fn finish(mut self) -> Result<Vec<Token>, PyError> {
        if self.depth > 0 {
            return Err(self.error("'(' was never closed"));
        }
        if self.tokens.last().is_some_and(|t| t.tok != Tok::Newline) {
            self.push(Tok::Newline, self.line);
        }
        self.push(Tok::End, self.line);
        Ok(self.tokens)
    }
}

fn parse_number(text: &str) -> Option<Py> {
    let clean = text.replace('_', "");
    let lower = clean.to_ascii_lowercase();
    if lower.ends_with('j') {
        return Some(Py::Opaque);
    }
    for (prefix, radix) in [("0x", 16), ("0o", 8), ("0b", 2)] {
        if let Some(digits) = lower.strip_prefix(prefix) {
            return i128::from_str_radix(digits, radix).ok().map(Py::Int);
        }
    }
    if lower.contains(['.', 'e']) {
        return lower.parse::<f64>().ok().map(Py::Float);
    }
    if lower.len() > 1 && lower.starts_with('0') && lower.bytes().any(|b| b != b'0') {
        return None; // leading zeros are not allowed in decimal integers
    }
    lower.parse::<i128>().ok().map(Py::Int)
}

/// Reads a string literal starting at the quote `chars[*i]`; `*i` ends after it.
fn read_string(
    chars: &[char],
    i: &mut usize,
    line: &mut u32,
    raw: bool,
) -> Result<String, PyError> {
    let quote = chars[*i];
    let triple = chars.get(*i + 1) == Some(&quote) && chars.get(*i + 2) == Some(&quote);
    *i += if triple { 3 } else { 1 };
    let start_line = *line;
    let mut text = String::new();
    loop {
        let Some(&c) = chars.get(*i) else {
            return Err(PyError {
                line: start_line,
                message: "unterminated string literal".to_owned(),
            });
        };
        if c == quote {
            if !triple {
                *i += 1;
                return Ok(text);
            }
            if chars.get(*i + 1) == Some(&quote) && chars.get(*i + 2) == Some(&quote) {
                *i += 3;
                return Ok(text);
            }
        }
        if c == '\n' {
            if !triple {
                return Err(PyError {
                    line: start_line,
                    message: "unterminated string literal".to_owned(),
                });
            }
            *line += 1;
        }
        if c == '\\' {
            let Some(&next) = chars.get(*i + 1) else {
                *i += 1;
                continue;
            };
            if raw {
                text.push('\\');
                text.push(next);
                if next == '\n' {
                    *line += 1;
                }
                *i += 2;
                continue;
            }
            *i += 2;
            match next {
                '\n' => *line += 1,
                '\\' => text.push('\\'),
                '\'' => text.push('\''),
                '"' => text.push('"'),
                'n' => text.push('\n'),
                't' => text.push('\t'),
                'r' => text.push('\r'),
                'a' => text.push('\x07'),
                'b' => text.push('\x08'),
                'f' => text.push('\x0c'),
                'v' => text.push('\x0b'),
                'x' | 'u' | 'U' => {
                    let len = match next {
                        'x' => 2,
                        'u' => 4,
                        _ => 8,
                    };
                    let digits: String = chars.iter().skip(*i).take(len).collect();
                    let code = u32::from_str_radix(&digits, 16)
                        .ok()
                        .filter(|_| digits.len() == len)
                        .and_then(char::from_u32)
                        .ok_or_else(|| PyError {
                            line: *line,
                            message: "invalid escape in string literal".to_owned(),
                        })?;
                    text.push(code);
                    *i += len;
                }
                '0'..='7' => {
                    let mut value = next.to_digit(8).unwrap_or(0);
                    let mut count = 1;
                    while count < 3 {
                        match chars.get(*i).and_then(|d| d.to_digit(8)) {
                            Some(digit) => {
                                value = value * 8 + digit;
                                *i += 1;
                                count += 1;
                            }
                            None => break,
                        }
                    }
                    text.push(char::from_u32(value).unwrap_or('\u{fffd}'));
                }
                other => {
                    text.push('\\');
                    text.push(other);
                }
            }
            continue;
        }
        text.push(c);
        *i += 1;
    }
}
