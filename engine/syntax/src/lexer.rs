//! The preprocessor's tokenizer: AnyScript text to tokens, as a C preprocessor sees them
//! (identifiers and dots apart, so that a macro inside a path is found; comments dropped).
//!
//! It never fails: a character that starts no token becomes an [`TokenKind::Unknown`] token, an
//! unterminated string or comment ends at the end of its line or file (the `/*` of a comment
//! that is never closed stays, as an unknown token). `§`, the highlight marker
//! of the tutorial snippets, is not AnyScript and is skipped wherever it stands, even inside a
//! name or a number.

/// The kind of a token.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TokenKind {
    /// `Name`, `_LEFT_RIGHT_`.
    Ident,
    /// `1`, `0.5`, `.25`, `3e-5`.
    Number,
    /// `"text"` (no escapes). `terminated` is false when the line ended first.
    String {
        /// Whether the closing quote was found.
        terminated: bool,
    },
    /// An operator or delimiter: `= ??= == != <= >= && || + - * / ^ ' ! < > & | ( ) [ ] { } ; , .`
    Punct,
    /// `#` + a word: a directive (`#include`), a keyword (`#var`, `#class_template`,
    /// `#default`), a stringified template argument (`#NAME`) or an unknown directive.
    HashWord,
    /// `##`, token pasting.
    Paste,
    /// A `#` followed by no word.
    Hash,
    /// A character that starts no token.
    Unknown,
}

/// One token: its kind and byte range in the file, and the spacing before it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Token {
    /// What it is.
    pub kind: TokenKind,
    /// Byte offset of its first character.
    pub start: u32,
    /// Byte offset after its last character.
    pub end: u32,
    /// Whether blanks, a line end or a comment separate it from the previous token.
    pub space_before: bool,
    /// Whether it is the first token of its line (a `\` line continuation does not count as a
    /// line end). Line-bounded directives end before the next token with this flag.
    pub line_start: bool,
}

impl Token {
    /// The token's text in `source` (with `§` markers still in it; see [`token_text`]).
    pub fn raw<'a>(&self, source: &'a str) -> &'a str {
        source
            .get(self.start as usize..self.end as usize)
            .unwrap_or("")
    }
}

/// The text of a token without `§` markers.
pub fn token_text(raw: &str) -> std::borrow::Cow<'_, str> {
    if raw.contains('§') {
        std::borrow::Cow::Owned(raw.replace('§', ""))
    } else {
        std::borrow::Cow::Borrowed(raw)
    }
}

/// The word of a [`TokenKind::HashWord`] token: `#  include` -> `include`.
pub fn hash_word(text: &str) -> &str {
    text.trim_start_matches('#').trim_start_matches([' ', '\t'])
}

const SECTION_SIGN: &str = "§";

/// Splits `source` into tokens.
pub fn tokenize(source: &str) -> Vec<Token> {
    let mut lexer = Lexer {
        bytes: source.as_bytes(),
        source,
        pos: 0,
        tokens: Vec::with_capacity(source.len() / 4),
    };
    lexer.run();
    lexer.tokens
}

struct Lexer<'a> {
    bytes: &'a [u8],
    source: &'a str,
    pos: usize,
    tokens: Vec<Token>,
}

fn is_ident_start(byte: u8) -> bool {
    byte.is_ascii_alphabetic() || byte == b'_'
}

fn is_ident_continue(byte: u8) -> bool {
    byte.is_ascii_alphanumeric() || byte == b'_'
}

impl Lexer<'_> {
    fn peek(&self, offset: usize) -> u8 {
        self.bytes.get(self.pos + offset).copied().unwrap_or(0)
    }

    fn at_section_sign(&self) -> bool {
        self.source
            .get(self.pos..)
            .is_some_and(|rest| rest.starts_with(SECTION_SIGN))
    }

    /// Skips `§` markers at the current position; returns whether there were any.
    fn skip_section_signs(&mut self) -> bool {
        let mut skipped = false;
        while self.at_section_sign() {
            self.pos += SECTION_SIGN.len();
            skipped = true;
        }
        skipped
    }

    fn run(&mut self) {
        let mut space_before = true;
        let mut line_start = true;
        while self.pos < self.bytes.len() {
            let byte = self.bytes[self.pos];
            match byte {
                b'\n' => {
                    self.pos += 1;
                    space_before = true;
                    line_start = true;
                    continue;
                }
                b' ' | b'\t' | b'\r' | 0x0b | 0x0c => {
                    self.pos += 1;
                    space_before = true;
                    continue;
                }
                b'\\' if self.continues_line() => {
                    space_before = true;
                    continue;
                }
                b'/' if self.peek(1) == b'/' => {
                    while self.pos < self.bytes.len() && self.bytes[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                    space_before = true;
                    continue;
                }
                b'/' if self.peek(1) == b'*' => {
                    let body_start = self.pos + 2;
                    let end = self.source[body_start..]
                        .find("*/")
                        .map_or(self.bytes.len(), |index| body_start + index + 2);
                    if !self.source[body_start..].contains("*/") {
                        // Never closed: the rest of the file is comment, and the `/*` stays as
                        // an unknown token, so that the mistake is reported where it is.
                        self.tokens.push(Token {
                            kind: TokenKind::Unknown,
                            start: self.pos as u32,
                            end: body_start as u32,
                            space_before,
                            line_start,
                        });
                    }
                    if self.source[self.pos..end].contains('\n') {
                        line_start = true;
                    }
                    self.pos = end;
                    space_before = true;
                    continue;
                }
                _ => {}
            }
            if self.skip_section_signs() {
                continue;
            }
            let start = self.pos;
            let kind = self.lex_token(byte);
            self.tokens.push(Token {
                kind,
                start: start as u32,
                end: self.pos as u32,
                space_before,
                line_start,
            });
            space_before = false;
            line_start = false;
        }
    }

    /// At a `\`: if only blanks stand between it and the line end, skips through the line end
    /// (a continuation) and returns true.
    fn continues_line(&mut self) -> bool {
        let mut index = self.pos + 1;
        while matches!(self.bytes.get(index), Some(b' ' | b'\t' | b'\r')) {
            index += 1;
        }
        if self.bytes.get(index) == Some(&b'\n') {
            self.pos = index + 1;
            true
        } else {
            false
        }
    }

    fn previous_ends_operand(&self) -> bool {
        self.tokens.last().is_some_and(|token| {
            token.end as usize == self.pos
                && match token.kind {
                    TokenKind::Ident | TokenKind::Number | TokenKind::String { .. } => true,
                    TokenKind::Punct => matches!(self.bytes[token.start as usize], b')' | b']'),
                    _ => false,
                }
        })
    }

    fn lex_token(&mut self, byte: u8) -> TokenKind {
        if is_ident_start(byte) {
            self.pos += 1;
            self.eat_while_with_section_signs(is_ident_continue);
            return TokenKind::Ident;
        }
        if byte.is_ascii_digit()
            || (byte == b'.' && self.peek(1).is_ascii_digit() && !self.previous_ends_operand())
        {
            self.lex_number();
            return TokenKind::Number;
        }
        match byte {
            b'"' => {
                self.pos += 1;
                while self.pos < self.bytes.len() {
                    match self.bytes[self.pos] {
                        b'"' => {
                            self.pos += 1;
                            return TokenKind::String { terminated: true };
                        }
                        b'\n' | b'\r' => break,
                        _ => self.pos += 1,
                    }
                }
                TokenKind::String { terminated: false }
            }
            b'#' => {
                if self.peek(1) == b'#' {
                    self.pos += 2;
                    return TokenKind::Paste;
                }
                let mut index = self.pos + 1;
                while matches!(self.bytes.get(index), Some(b' ' | b'\t')) {
                    index += 1;
                }
                if self.bytes.get(index).copied().is_some_and(is_ident_start) {
                    self.pos = index + 1;
                    self.eat_while_with_section_signs(is_ident_continue);
                    TokenKind::HashWord
                } else {
                    self.pos += 1;
                    TokenKind::Hash
                }
            }
            _ => {
                let three = self.bytes.get(self.pos..self.pos + 3);
                let two = self.bytes.get(self.pos..self.pos + 2);
                if three == Some(b"??=") {
                    self.pos += 3;
                    return TokenKind::Punct;
                }
                if let Some(two) = two
                    && matches!(two, b"==" | b"!=" | b"<=" | b">=" | b"&&" | b"||")
                {
                    self.pos += 2;
                    return TokenKind::Punct;
                }
                if b"=+-*/^'!<>&|()[]{};,.".contains(&byte) {
                    self.pos += 1;
                    return TokenKind::Punct;
                }
                // One character, whole (a stray `¨` is two bytes).
                let width = self.source[self.pos..]
                    .chars()
                    .next()
                    .map_or(1, char::len_utf8);
                self.pos += width;
                TokenKind::Unknown
            }
        }
    }

    fn eat_while_with_section_signs(&mut self, accept: impl Fn(u8) -> bool) {
        loop {
            while self.pos < self.bytes.len() && accept(self.bytes[self.pos]) {
                self.pos += 1;
            }
            // `Any§Opt§Study`: a marker inside a name is skipped, the name goes on.
            let marker_start = self.pos;
            if self.skip_section_signs() && self.bytes.get(self.pos).copied().is_some_and(&accept) {
                continue;
            }
            self.pos = marker_start;
            return;
        }
    }

    fn lex_number(&mut self) {
        self.eat_while_with_section_signs(|byte| byte.is_ascii_digit());
        if self.peek(0) == b'.' && !is_ident_start(self.peek(1)) {
            self.pos += 1;
            self.eat_while_with_section_signs(|byte| byte.is_ascii_digit());
        }
        if matches!(self.peek(0), b'e' | b'E') {
            let sign = usize::from(matches!(self.peek(1), b'+' | b'-'));
            if self.peek(1 + sign).is_ascii_digit() {
                self.pos += 1 + sign;
                self.eat_while_with_section_signs(|byte| byte.is_ascii_digit());
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(source: &str) -> Vec<(TokenKind, String)> {
        tokenize(source)
            .iter()
            .map(|token| (token.kind, token_text(token.raw(source)).into_owned()))
            .collect()
    }

    fn texts(source: &str) -> Vec<String> {
        kinds(source).into_iter().map(|(_, text)| text).collect()
    }

    #[test]
    fn splits_paths_operators_and_numbers() {
        assert_eq!(
            texts("r0=.Thigh.sRel*.Thigh.Axes0'+..a[0] ??= 1.5e-3;"),
            [
                "r0", "=", ".", "Thigh", ".", "sRel", "*", ".", "Thigh", ".", "Axes0", "'", "+",
                ".", ".", "a", "[", "0", "]", "??=", "1.5e-3", ";"
            ]
        );
        assert_eq!(
            texts("x = .25 + 0. + 2e22;"),
            ["x", "=", ".25", "+", "0.", "+", "2e22", ";"]
        );
        assert_eq!(texts("a.5"), ["a", ".", "5"]);
    }

    #[test]
    fn strings_have_no_escapes() {
        let tokens = kinds(r#"F = "..\Output\" + x;"#);
        assert_eq!(
            tokens[2],
            (
                TokenKind::String { terminated: true },
                r#""..\Output\""#.into()
            )
        );
        assert_eq!(
            kinds("s = \"open\nx")[2].0,
            TokenKind::String { terminated: false }
        );
    }

    #[test]
    fn directives_are_hash_words_and_line_flags_follow_continuations() {
        let source = "#define F(a) a \\\n + 1\n#endif#endif x";
        let tokens = tokenize(source);
        let words: Vec<_> = tokens
            .iter()
            .map(|t| (t.raw(source), t.line_start))
            .collect();
        assert_eq!(
            words,
            [
                ("#define", true),
                ("F", false),
                ("(", false),
                ("a", false),
                (")", false),
                ("a", false),
                ("+", false),
                ("1", false),
                ("#endif", true),
                ("#endif", false),
                ("x", false),
            ]
        );
        assert!(!tokens[2].space_before);
        assert_eq!(tokens[0].kind, TokenKind::HashWord);
        assert_eq!(hash_word("#  include"), "include");
        assert_eq!(kinds("A##B")[1].0, TokenKind::Paste);
    }

    #[test]
    fn comments_are_dropped_and_section_signs_vanish() {
        assert_eq!(
            texts("/* a /* b */ x // y\n§Any§Opt§Study §Opt§Study = 0.5§8§;"),
            ["x", "AnyOptStudy", "OptStudy", "=", "0.58", ";"]
        );
    }

    #[test]
    fn stray_characters_are_unknown_tokens() {
        assert_eq!(kinds("¨ a")[0], (TokenKind::Unknown, "¨".into()));
        assert_eq!(
            kinds("a /* open\nb"),
            [
                (TokenKind::Ident, "a".into()),
                (TokenKind::Unknown, "/*".into())
            ]
        );
    }
}
