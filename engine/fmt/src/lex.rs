//! The formatter's lossless tokenizer: every byte of the text belongs to exactly one token, so
//! the layout pass can rebuild the text from the tokens and change only the whitespace between
//! them.
//!
//! Tokens are as coarse as the layout rules allow. Expressions are runs of [`Kind::Other`]
//! text between the tokens the rules look at (brackets, `;`, `,`, `=`, `??=`, `&`), so nothing
//! inside `..Sign*-0.013`, `a.b`, `mat'`, `A##B` or `==` can ever be pulled apart. A directive
//! is one token: `#include "x"`, `#ifdef NAME`, `#endif`, and for the line-bounded directives
//! (`#define`, `#path`, `#if`, `#elif`, an unknown `#word` first on its line) the whole rest of
//! the line with its `\` continuations, kept verbatim.

/// What a token is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Blanks within a line: spaces, tabs, a `\r` not before `\n`, vertical tab, form feed.
    Space,
    /// A line end, `\n` or `\r\n`.
    Newline,
    /// `// …` up to the line end (a `\r` before `\n` excluded).
    LineComment,
    /// `/* … */`, possibly over several lines; unterminated, it runs to the end of the text.
    BlockComment,
    /// `"…"`; unterminated, it stops before the line end (as the preprocessor's lexer does).
    Str,
    /// A directive kept as one unit. `line_bounded` ones end at the line end and may span
    /// several lines through `\` continuations.
    Directive {
        /// Whether the directive takes the rest of its line (`#define`, `#path`, `#if`, ...).
        line_bounded: bool,
    },
    /// `{`, `(` or `[` (the byte).
    Open(u8),
    /// `}`, `)` or `]` (the byte of the matching opener).
    Close(u8),
    /// `;`.
    Semi,
    /// `,`.
    Comma,
    /// `=` or `??=`.
    Assign,
    /// A single `&` (not `&&`).
    Amp,
    /// A run of `§`, the highlight marker of the tutorial snippets: not AnyScript.
    Marker,
    /// Any other text up to the next blank or token the layout rules look at.
    Other,
}

impl Kind {
    /// Whether the token is code: not blank, comment, directive or marker.
    pub(crate) fn is_code(self) -> bool {
        !matches!(
            self,
            Kind::Space
                | Kind::Newline
                | Kind::LineComment
                | Kind::BlockComment
                | Kind::Directive { .. }
                | Kind::Marker
        )
    }

    /// Whether the token is a comment.
    pub(crate) fn is_comment(self) -> bool {
        matches!(self, Kind::LineComment | Kind::BlockComment)
    }
}

/// One token: its kind and byte range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tok {
    pub(crate) kind: Kind,
    pub(crate) start: usize,
    pub(crate) end: usize,
}

const SECTION_SIGN: &str = "§";

/// Blanks as the preprocessor's lexer counts them (a `\n` is a line end, not a blank).
pub(crate) fn is_blank(byte: u8) -> bool {
    matches!(byte, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

fn is_word_byte(byte: u8) -> bool {
    byte.is_ascii_alphanumeric() || byte == b'_'
}

/// `#` words that are keywords of the code, not directives.
fn is_code_keyword(word: &str) -> bool {
    matches!(word, "var" | "default" | "class_template")
}

/// Splits `text` into tokens that cover it exactly, in order.
pub(crate) fn tokenize(text: &str) -> Vec<Tok> {
    let mut lexer = Lexer {
        text,
        bytes: text.as_bytes(),
        pos: 0,
        tokens: Vec::with_capacity(text.len() / 3),
        code_on_line: false,
    };
    lexer.run();
    lexer.tokens
}

struct Lexer<'a> {
    text: &'a str,
    bytes: &'a [u8],
    pos: usize,
    tokens: Vec<Tok>,
    /// Whether a code or directive token stands on the current line before `pos` (an unknown
    /// `#word` is a directive only first on its line, as in the preprocessor).
    code_on_line: bool,
}

impl Lexer<'_> {
    fn at(&self, offset: usize) -> u8 {
        self.bytes.get(self.pos + offset).copied().unwrap_or(0)
    }

    fn rest(&self) -> &[u8] {
        self.bytes.get(self.pos..).unwrap_or(&[])
    }

    fn push(&mut self, kind: Kind, start: usize) {
        self.tokens.push(Tok {
            kind,
            start,
            end: self.pos,
        });
        match kind {
            Kind::Newline => self.code_on_line = false,
            Kind::BlockComment => {
                if self.text[start..self.pos].contains('\n') {
                    self.code_on_line = false;
                }
            }
            Kind::Space | Kind::LineComment | Kind::Marker => {}
            _ => self.code_on_line = true,
        }
    }

    /// The length of the next character (1 at the end or inside a character, never 0).
    fn char_len(&self) -> usize {
        self.text
            .get(self.pos..)
            .and_then(|rest| rest.chars().next())
            .map_or(1, char::len_utf8)
    }

    fn run(&mut self) {
        while self.pos < self.bytes.len() {
            let start = self.pos;
            let byte = self.bytes[self.pos];
            if byte == b'\n' {
                self.pos += 1;
                self.push(Kind::Newline, start);
            } else if byte == b'\r' && self.at(1) == b'\n' {
                self.pos += 2;
                self.push(Kind::Newline, start);
            } else if is_blank(byte) {
                while self.pos < self.bytes.len()
                    && is_blank(self.bytes[self.pos])
                    && !(self.bytes[self.pos] == b'\r' && self.at(1) == b'\n')
                {
                    self.pos += 1;
                }
                self.push(Kind::Space, start);
            } else if let Some((kind, len)) = self.special() {
                self.pos += len;
                self.push(kind, start);
            } else if byte == b'"' {
                self.string();
                self.push(Kind::Str, start);
            } else if byte == b'/' && self.at(1) == b'/' {
                self.line_comment();
                self.push(Kind::LineComment, start);
            } else if byte == b'/' && self.at(1) == b'*' {
                let body = self.pos + 2;
                self.pos = self.text[body..]
                    .find("*/")
                    .map_or(self.bytes.len(), |index| body + index + 2);
                self.push(Kind::BlockComment, start);
            } else if self.rest().starts_with(SECTION_SIGN.as_bytes()) {
                while self.rest().starts_with(SECTION_SIGN.as_bytes()) {
                    self.pos += SECTION_SIGN.len();
                }
                self.push(Kind::Marker, start);
            } else if byte == b'#' && self.at(1) != b'#' {
                let kind = self.hash();
                self.push(kind, start);
            } else {
                self.other();
                self.push(Kind::Other, start);
            }
        }
    }

    /// The one-token punctuation the layout rules look at, with its length.
    fn special(&self) -> Option<(Kind, usize)> {
        let rest = self.rest();
        if rest.starts_with(b"??=") {
            return Some((Kind::Assign, 3));
        }
        if starts_with_two_char_operator(rest) {
            return None;
        }
        let kind = match rest.first()? {
            b'{' => Kind::Open(b'{'),
            b'(' => Kind::Open(b'('),
            b'[' => Kind::Open(b'['),
            b'}' => Kind::Close(b'{'),
            b')' => Kind::Close(b'('),
            b']' => Kind::Close(b'['),
            b';' => Kind::Semi,
            b',' => Kind::Comma,
            b'=' => Kind::Assign,
            b'&' => Kind::Amp,
            _ => return None,
        };
        Some((kind, 1))
    }

    /// Whether a token other than [`Kind::Other`] starts at `pos`.
    fn at_boundary(&self) -> bool {
        let byte = self.at(0);
        byte == b'\n'
            || is_blank(byte)
            || byte == b'"'
            || (byte == b'/' && matches!(self.at(1), b'/' | b'*'))
            || (byte == b'#' && self.at(1) != b'#')
            || self.rest().starts_with(SECTION_SIGN.as_bytes())
            || self.special().is_some()
    }

    fn other(&mut self) {
        loop {
            let rest = self.rest();
            if rest.starts_with(b"##") || starts_with_two_char_operator(rest) {
                self.pos += 2;
            } else {
                self.pos += self.char_len();
            }
            if self.pos >= self.bytes.len() || self.at_boundary() {
                return;
            }
        }
    }

    /// Through the closing quote, or up to the line end (`\r` or `\n`).
    fn string(&mut self) {
        self.pos += 1;
        while self.pos < self.bytes.len() {
            match self.bytes[self.pos] {
                b'"' => {
                    self.pos += 1;
                    return;
                }
                b'\n' | b'\r' => return,
                _ => self.pos += 1,
            }
        }
    }

    /// Up to the `\n`, leaving a `\r` before it (and the blanks before that) out.
    fn line_comment(&mut self) {
        let end = self.text[self.pos..]
            .find('\n')
            .map_or(self.bytes.len(), |index| self.pos + index);
        let mut stop = end;
        while stop > self.pos + 2 && is_blank(self.bytes[stop - 1]) {
            stop -= 1;
        }
        self.pos = stop;
    }

    /// At a `#` not followed by `#`.
    fn hash(&mut self) -> Kind {
        let start = self.pos;
        let mut index = self.pos + 1;
        while matches!(self.bytes.get(index), Some(b' ' | b'\t')) {
            index += 1;
        }
        let word_start = index;
        if !self
            .bytes
            .get(index)
            .is_some_and(|&byte| byte.is_ascii_alphabetic() || byte == b'_')
        {
            self.pos += 1;
            return Kind::Other;
        }
        while self.bytes.get(index).copied().is_some_and(is_word_byte) {
            index += 1;
        }
        let word = &self.text[word_start..index];
        self.pos = index;
        match word {
            "include" | "import" => {
                self.operand(true, false);
                Kind::Directive {
                    line_bounded: false,
                }
            }
            "ifdef" | "ifndef" | "undef" => {
                self.operand(false, true);
                Kind::Directive {
                    line_bounded: false,
                }
            }
            "ifpathexists" | "ifnpathexists" => {
                self.operand(true, true);
                Kind::Directive {
                    line_bounded: false,
                }
            }
            "else" | "endif" => Kind::Directive {
                line_bounded: false,
            },
            "define" | "path" | "if" | "elif" => {
                self.rest_of_line();
                Kind::Directive { line_bounded: true }
            }
            _ if is_code_keyword(word) => Kind::Other,
            _ if !self.code_on_line => {
                self.rest_of_line();
                Kind::Directive { line_bounded: true }
            }
            _ => {
                // `#NAME` in a template body (a stringified argument) is code; so is anything
                // the other rules leave: take the word, and let `other` go on from there.
                self.pos = start + 1;
                self.other();
                Kind::Other
            }
        }
    }

    /// Takes the operand of a token-bounded directive, when it stands on the same line: a
    /// string (if `string`) or a word (if `word`), after blanks.
    fn operand(&mut self, string: bool, word: bool) {
        let mut index = self.pos;
        while matches!(self.bytes.get(index), Some(b' ' | b'\t')) {
            index += 1;
        }
        match self.bytes.get(index) {
            Some(b'"') if string => {
                self.pos = index;
                self.string();
            }
            Some(&byte) if word && is_word_byte(byte) => {
                while self.bytes.get(index).copied().is_some_and(is_word_byte) {
                    index += 1;
                }
                self.pos = index;
            }
            _ => {}
        }
    }

    /// From inside a line-bounded directive to its end: the line end, with `\` continuations
    /// followed, or a block comment that spans lines (the preprocessor ends the directive
    /// there). Blanks before the end are left out.
    fn rest_of_line(&mut self) {
        // Blanks at the end of an unterminated string are the string's.
        let mut keep = self.pos;
        while let Some(&byte) = self.bytes.get(self.pos) {
            match byte {
                b'\n' => break,
                b'"' => {
                    self.string();
                    keep = self.pos;
                }
                b'/' if self.at(1) == b'/' => self.line_comment(),
                b'/' if self.at(1) == b'*' => {
                    let body = self.pos + 2;
                    let end = self.text[body..]
                        .find("*/")
                        .map_or(self.bytes.len(), |index| body + index + 2);
                    if self.text[self.pos..end].contains('\n') {
                        break;
                    }
                    self.pos = end;
                }
                b'\\' => {
                    let mut index = self.pos + 1;
                    while matches!(self.bytes.get(index), Some(b' ' | b'\t' | b'\r')) {
                        index += 1;
                    }
                    if self.bytes.get(index) == Some(&b'\n') {
                        self.pos = index + 1;
                    } else {
                        self.pos += 1;
                    }
                }
                _ => self.pos += self.char_len(),
            }
        }
        while self.pos > keep && is_blank(self.bytes[self.pos - 1]) {
            self.pos -= 1;
        }
    }
}

fn starts_with_two_char_operator(rest: &[u8]) -> bool {
    rest.len() >= 2 && matches!(&rest[..2], b"==" | b"!=" | b"<=" | b">=" | b"&&" | b"||")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(text: &str) -> Vec<(Kind, &str)> {
        tokenize(text)
            .into_iter()
            .map(|token| (token.kind, &text[token.start..token.end]))
            .collect()
    }

    #[test]
    fn covers_the_text() {
        for text in [
            "a = 1;\r\n  b ??= {1,2};// c \r\n",
            "#define F(a) a \\\n + 1\n#endif#endif x",
            "x = \"open\n/* never closed",
            "§AnyVar§ x§=0.5§8§; ¨ \r\r\n",
            "#include \"a\"};#else #if A == 1\nz",
        ] {
            let tokens = tokenize(text);
            let mut pos = 0;
            for token in &tokens {
                assert_eq!(token.start, pos, "{text:?}");
                assert!(token.end > token.start, "{text:?}");
                pos = token.end;
            }
            assert_eq!(pos, text.len(), "{text:?}");
        }
    }

    #[test]
    fn keeps_operators_whole() {
        let tokens = kinds("a??=b==c<=d&e&&f;A##B");
        let texts: Vec<_> = tokens.iter().map(|(_, text)| *text).collect();
        assert_eq!(texts, ["a", "??=", "b==c<=d", "&", "e&&f", ";", "A##B"]);
    }

    #[test]
    fn directives_are_units() {
        let tokens = kinds("#include \"x\"};\n#ifdef A\n#define B \\\n  2 // c\n#endif#endif");
        assert_eq!(
            tokens[0],
            (
                Kind::Directive {
                    line_bounded: false
                },
                "#include \"x\""
            )
        );
        assert_eq!(tokens[4].1, "#ifdef A");
        assert_eq!(
            tokens[6],
            (
                Kind::Directive { line_bounded: true },
                "#define B \\\n  2 // c"
            )
        );
        assert_eq!(tokens[8].1, "#endif");
        assert_eq!(tokens[9].1, "#endif");
        assert_eq!(kinds("x = #NAME;")[4], (Kind::Other, "#NAME"));
        assert_eq!(
            kinds("#NOT_SUPPORTED ++ x\n")[0],
            (
                Kind::Directive { line_bounded: true },
                "#NOT_SUPPORTED ++ x"
            )
        );
        assert_eq!(kinds("#var X;")[0], (Kind::Other, "#var"));
    }
}
