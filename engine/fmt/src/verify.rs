//! The safety check: two texts mean the same when they differ only in whitespace that no token
//! depends on. It is independent of the formatter's own tokenizer: code tokens come from the
//! preprocessor's lexer, comments from a separate scan.

use anyscript_syntax::lexer::{self, TokenKind, hash_word};

/// Checks that `after` means what `before` means; the error says where they first differ.
///
/// Compared are, in order: the characters other than whitespace; the preprocessor's tokens
/// (kind and exact text), with, for each token, whether it belongs to a line-bounded directive
/// and, there, whether blanks precede it; and the comments, each line trimmed.
pub(crate) fn same_meaning(before: &str, after: &str) -> Result<(), String> {
    let mut left = before.chars().filter(|&c| !is_whitespace(c));
    let mut right = after.chars().filter(|&c| !is_whitespace(c));
    let mut count = 0usize;
    loop {
        match (left.next(), right.next()) {
            (None, None) => break,
            (a, b) if a == b => count += 1,
            (a, b) => {
                return Err(format!(
                    "the text other than whitespace differs after {count} characters: {a:?} \
                     became {b:?}"
                ));
            }
        }
    }
    let left = signature(before);
    let right = signature(after);
    if let Some(index) = (0..left.len().max(right.len())).find(|&i| left.get(i) != right.get(i)) {
        return Err(format!(
            "token {index} differs: {:?} became {:?}",
            left.get(index),
            right.get(index)
        ));
    }
    let left = comments(before);
    let right = comments(after);
    if let Some(index) = (0..left.len().max(right.len())).find(|&i| left.get(i) != right.get(i)) {
        return Err(format!(
            "comment {index} differs: {:?} became {:?}",
            left.get(index),
            right.get(index)
        ));
    }
    Ok(())
}

fn is_whitespace(c: char) -> bool {
    matches!(c, ' ' | '\t' | '\r' | '\n' | '\u{0b}' | '\u{0c}')
}

/// One token as the check compares it.
#[derive(Debug, PartialEq, Eq)]
struct Sig<'a> {
    kind: TokenKind,
    text: &'a str,
    /// Whether the token is part of a line-bounded directive (`#define`, `#path`, `#if`, ...).
    in_directive: bool,
    /// Inside a line-bounded directive: whether blanks precede the token (`#define F(a)` is a
    /// function-like macro, `#define F (a)` is not).
    space_before: bool,
    /// For a `#word` that is no known directive or keyword: whether it is first on its line
    /// (there it is a directive, elsewhere code).
    line_start: bool,
}

fn is_token_bounded(word: &str) -> bool {
    matches!(
        word,
        "include"
            | "import"
            | "ifdef"
            | "ifndef"
            | "ifpathexists"
            | "ifnpathexists"
            | "else"
            | "endif"
            | "undef"
            | "var"
            | "default"
            | "class_template"
    )
}

fn signature(text: &str) -> Vec<Sig<'_>> {
    let mut in_directive = false;
    lexer::tokenize(text)
        .into_iter()
        .map(|token| {
            if token.line_start {
                in_directive = false;
            }
            let raw = token.raw(text);
            let word = (token.kind == TokenKind::HashWord).then(|| hash_word(raw));
            let line_bounded =
                word.is_some_and(|word| matches!(word, "define" | "path" | "if" | "elif"));
            let unknown = word.is_some_and(|word| !line_bounded && !is_token_bounded(word));
            let sig = Sig {
                kind: token.kind,
                text: raw,
                in_directive,
                space_before: in_directive && token.space_before,
                line_start: unknown && token.line_start,
            };
            if line_bounded || (unknown && token.line_start) {
                in_directive = true;
            }
            sig
        })
        .collect()
}

/// The comments of `text` in order, each line of a comment trimmed of blanks.
fn comments(text: &str) -> Vec<String> {
    let bytes = text.as_bytes();
    let mut found = Vec::new();
    let mut pos = 0;
    while pos < bytes.len() {
        match bytes[pos] {
            b'"' => {
                pos += 1;
                while pos < bytes.len() && !matches!(bytes[pos], b'"' | b'\n' | b'\r') {
                    pos += 1;
                }
                if bytes.get(pos) == Some(&b'"') {
                    pos += 1;
                }
            }
            b'/' if bytes.get(pos + 1) == Some(&b'/') => {
                let end = text[pos..]
                    .find('\n')
                    .map_or(text.len(), |index| pos + index);
                found.push(trim_lines(&text[pos..end]));
                pos = end;
            }
            b'/' if bytes.get(pos + 1) == Some(&b'*') => {
                let end = text[pos + 2..]
                    .find("*/")
                    .map_or(text.len(), |index| pos + 2 + index + 2);
                found.push(trim_lines(&text[pos..end]));
                pos = end;
            }
            _ => pos += 1,
        }
    }
    found
}

fn trim_lines(comment: &str) -> String {
    comment
        .split('\n')
        .map(|line| line.trim_matches(is_whitespace))
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whitespace_between_tokens_is_free() {
        assert!(same_meaning("a=1;b={1,2};", "a = 1;\nb = {1, 2};\n").is_ok());
        assert!(same_meaning("/* a\n   b */", "  /* a\n b */").is_ok());
    }

    #[test]
    fn token_and_directive_changes_are_caught() {
        assert!(same_meaning("a b", "ab").is_err());
        assert!(same_meaning("\"a b\"", "\"a  b\"").is_err());
        assert!(same_meaning("#define A 1\nB", "#define A 1 B").is_err());
        assert!(same_meaning("#define F(a) a", "#define F (a) a").is_err());
        assert!(same_meaning("// a b", "// a  b").is_err());
        assert!(same_meaning("#endif x", "#endif\nx").is_ok());
        assert!(same_meaning("x; #FOO", "x;\n#FOO").is_err());
    }
}
