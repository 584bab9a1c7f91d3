//! The AnyPyTools test header of `test_*.any` files, read the way AnyPyTools' pytest plugin reads
//! it, so that AMMR's own `Tests/` folder can be checked with `lsp-check`.
//!
//! The header is the run of lines at the top of the file that start with `//`. AnyPyTools strips
//! the slashes and executes what is left as Python; the names it then looks at are:
//! - `define`: a dict of preprocessor definitions (one combination), a list of dicts (one
//!   combination each), or a tuple of lists of dicts (every combination of one dict from each
//!   list, merged);
//! - `path`: path macros, in the same forms; every define combination is checked with every path
//!   combination;
//! - `expect_errors`: substrings that some error of the load must contain; those errors then
//!   count as passes;
//! - `ignore_errors`: substrings of errors to drop.
//!
//! A header that is not valid Python is ignored by AnyPyTools as a whole (the `SyntaxError` is
//! swallowed), and so it is here, with a warning. Values are converted as AnyPyTools passes
//! them to AnyBodyCon: a string is the macro text (`'"x"'` a string literal), `None` an empty
//! definition, numbers as `%d`/`%g`, booleans as 1/0; a string that names an AMMR body-model
//! constant (`'ON'`, `'_LEG_MODEL_TLEM2_'`) is replaced by its value from the AMMR's
//! `Body/AAUHuman/Documentation/bm_constants.py`, when the test file lies inside an AMMR; and
//! `TEST_NAME` is defined as `"<file stem>_<combination number>"`.
//!
//! Only this header knowledge lives in `lsp`; this module does not know AnyScript.

use std::collections::HashMap;
use std::fmt;

/// One combination of definitions and path macros to check a test file with.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Combination {
    /// Preprocessor definitions, as `-D NAME[=V]` gives them (sorted by name, `TEST_NAME` last).
    pub defines: Vec<(String, Option<String>)>,
    /// Path macros, `NAME` to a directory as written (relative to the test file).
    pub paths: Vec<(String, String)>,
    /// The header's definitions and paths in command-line form (`-D A=1 -p B=dir`), without
    /// `TEST_NAME`; empty when the header gives none.
    pub label: String,
}

/// What a test header asks for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Header {
    /// The combinations to check: at least one.
    pub combinations: Vec<Combination>,
    /// `expect_errors`: substrings that the errors must contain, each at least once.
    pub expect_errors: Vec<String>,
    /// `ignore_errors`: substrings of errors to drop.
    pub ignore_errors: Vec<String>,
    /// The 1-based line of the `define` statement (1 when there is none).
    pub define_line: u32,
    /// The 1-based line of the `expect_errors` statement (1 when there is none).
    pub expect_line: u32,
    /// Why the header was ignored as a whole (it is not valid Python, or uses Python that this
    /// reader does not follow), with the 1-based line.
    pub ignored: Option<(u32, String)>,
}

/// A header that AnyPyTools would reject when it collects the test (a `TypeError` or
/// `ValueError` there), or whose values this reader cannot compute.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeaderError {
    /// The 1-based line of the offending statement.
    pub line: u32,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for HeaderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

/// The Python code of the header of `text`: the leading lines that start with `//`, with the
/// slashes removed. Lines keep their numbers (line `n` of the code is line `n` of the file).
pub fn header_code(text: &str) -> String {
    let mut code = String::new();
    for line in text.split_inclusive('\n') {
        let Some(rest) = line.strip_prefix("//") else {
            break;
        };
        let rest = rest.trim_start_matches('/');
        let rest = rest.strip_suffix('\n').unwrap_or(rest);
        let rest = rest.strip_suffix('\r').unwrap_or(rest);
        code.push_str(rest);
        code.push('\n');
    }
    code
}

/// Reads the header of the test file whose text is `text` and file name stem (`test_x` of
/// `test_x.any`) is `stem`. `bm_constants` maps body-model constant names to their values.
pub fn parse(
    text: &str,
    stem: &str,
    bm_constants: Option<&HashMap<String, String>>,
) -> Result<Header, HeaderError> {
    let code = header_code(text);
    let mut header = Header {
        combinations: Vec::new(),
        expect_errors: Vec::new(),
        ignore_errors: Vec::new(),
        define_line: 1,
        expect_line: 1,
        ignored: None,
    };
    let namespace = match execute(&code) {
        Ok(namespace) => namespace,
        Err(error) => {
            header.ignored = Some((error.line, error.to_string()));
            Namespace::default()
        }
    };
    let line_of = |name: &str| namespace.lines.get(name).copied().unwrap_or(1);
    header.define_line = line_of("define");
    header.expect_line = line_of("expect_errors");

    let defines = switches(namespace.values.get("define"), "define", line_of("define"))?;
    let paths = switches(namespace.values.get("path"), "path", line_of("path"))?;
    header.expect_errors = patterns(
        namespace.values.get("expect_errors"),
        "expect_errors",
        line_of("expect_errors"),
    )?;
    header.ignore_errors = patterns(
        namespace.values.get("ignore_errors"),
        "ignore_errors",
        line_of("ignore_errors"),
    )?;

    for define_set in &defines {
        for path_set in &paths {
            let number = header.combinations.len();
            let mut combination = Combination {
                defines: Vec::new(),
                paths: Vec::new(),
                label: String::new(),
            };
            let mut labels = Vec::new();
            for (name, value) in sorted(define_set) {
                let value = match (value, bm_constants) {
                    (Py::Str(text), Some(map)) => match map.get(text) {
                        Some(mapped) => Py::Str(mapped.clone()),
                        None => value.clone(),
                    },
                    _ => value.clone(),
                };
                let value = define_value(&value).ok_or_else(|| HeaderError {
                    line: line_of("define"),
                    message: format!(
                        "the value of define '{name}' must be a string, a number, a boolean or None"
                    ),
                })?;
                labels.push(match &value {
                    Some(value) => format!("-D {name}={value}"),
                    None => format!("-D {name}"),
                });
                combination.defines.push((name.to_owned(), value));
            }
            for (name, value) in sorted(path_set) {
                let Py::Str(dir) = value else {
                    return Err(HeaderError {
                        line: line_of("path"),
                        message: format!("the value of path '{name}' must be a string"),
                    });
                };
                labels.push(format!("-p {name}={dir}"));
                combination.paths.push((name.to_owned(), dir.clone()));
            }
            combination.label = labels.join(" ");
            combination
                .defines
                .retain(|(name, _)| name.as_str() != "TEST_NAME");
            combination
                .defines
                .push(("TEST_NAME".to_owned(), Some(format!("\"{stem}_{number}\""))));
            header.combinations.push(combination);
        }
    }
    Ok(header)
}

/// The entries of a dict value, sorted by key (AnyPyTools sorts them when it writes the load
/// command), later duplicates winning.
fn sorted(dict: &[(String, Py)]) -> Vec<(&str, &Py)> {
    let mut map: std::collections::BTreeMap<&str, &Py> = std::collections::BTreeMap::new();
    for (key, value) in dict {
        map.insert(key, value);
    }
    map.into_iter().collect()
}

/// `_format_switches`: the combinations of a `define` or `path` value.
fn switches(
    value: Option<&Py>,
    name: &str,
    line: u32,
) -> Result<Vec<Vec<(String, Py)>>, HeaderError> {
    let error = |message: String| HeaderError { line, message };
    let dict = |value: &Py| -> Result<Vec<(String, Py)>, HeaderError> {
        match value {
            Py::Dict(entries) => entries
                .iter()
                .map(|(key, value)| match key {
                    Py::Str(key) => Ok((key.clone(), value.clone())),
                    _ => Err(error(format!("the keys of {name} must be strings"))),
                })
                .collect(),
            Py::Opaque => Err(error(format!(
                "lsp-check cannot compute this value of {name} (only literals are read)"
            ))),
            _ => Err(error(format!("malformed {name}: expected dicts"))),
        }
    };
    let list: Vec<Vec<(String, Py)>> = match value {
        None | Some(Py::Str(_)) => Vec::new(),
        Some(value @ Py::Dict(_)) => vec![dict(value)?],
        Some(Py::List(items)) => items.iter().map(dict).collect::<Result<_, _>>()?,
        Some(Py::Tuple(groups)) => {
            let mut product: Vec<Vec<(String, Py)>> = vec![Vec::new()];
            for group in groups {
                let options = match group {
                    Py::List(items) | Py::Tuple(items) => {
                        items.iter().map(dict).collect::<Result<Vec<_>, _>>()?
                    }
                    Py::Opaque => {
                        return Err(error(format!(
                            "lsp-check cannot compute this value of {name} (only literals are read)"
                        )));
                    }
                    _ => {
                        return Err(error(format!(
                            "malformed {name}: a tuple must hold lists of dicts"
                        )));
                    }
                };
                let mut next = Vec::new();
                for done in &product {
                    for option in &options {
                        let mut merged = done.clone();
                        merged.extend(option.iter().cloned());
                        next.push(merged);
                    }
                }
                product = next;
            }
            product
        }
        Some(Py::Opaque) => {
            return Err(error(format!(
                "lsp-check cannot compute this value of {name} (only literals are read)"
            )));
        }
        Some(_) => {
            return Err(error(format!(
                "{name} must be one of the following type(s) (dict, Sequence)"
            )));
        }
    };
    Ok(if list.is_empty() {
        vec![Vec::new()]
    } else {
        list
    })
}

/// `expect_errors` or `ignore_errors`: a sequence of strings (a single string counts as one).
fn patterns(value: Option<&Py>, name: &str, line: u32) -> Result<Vec<String>, HeaderError> {
    let error = |message: String| HeaderError { line, message };
    match value {
        None => Ok(Vec::new()),
        Some(Py::Str(text)) => Ok(vec![text.clone()]),
        Some(Py::List(items) | Py::Tuple(items)) => items
            .iter()
            .map(|item| match item {
                Py::Str(text) => Ok(text.clone()),
                _ => Err(error(format!("the items of {name} must be strings"))),
            })
            .collect(),
        Some(Py::Opaque) => Err(error(format!(
            "lsp-check cannot compute this value of {name} (only literals are read)"
        ))),
        Some(_) => Err(error(format!(
            "{name} must be one of the following type(s) (Sequence)"
        ))),
    }
}

/// `define2str`: the macro text AnyPyTools gives AnyBodyCon for a value; `None` for a value it
/// cannot pass. The outer `Option` is the failure, the inner one "defined without a value"
/// (never produced: `None` is passed as an empty definition).
fn define_value(value: &Py) -> Option<Option<String>> {
    Some(Some(match value {
        Py::Str(text) => match text.strip_prefix('"').and_then(|t| t.strip_suffix('"')) {
            Some(inner) if text.len() >= 2 => format!("\"{}\"", inner.replace('\\', "\\\\")),
            _ => text.clone(),
        },
        Py::None => String::new(),
        Py::Bool(value) => u8::from(*value).to_string(),
        Py::Int(value) => value.to_string(),
        Py::Float(value) => format_g(*value),
        _ => return None,
    }))
}

/// Python's `'%g' % value`: six significant digits, trailing zeros removed, an exponent when it
/// is below -4 or at least 6.
fn format_g(value: f64) -> String {
    if value == 0.0 {
        return if value.is_sign_negative() { "-0" } else { "0" }.to_owned();
    }
    if !value.is_finite() {
        return if value.is_nan() {
            "nan".to_owned()
        } else if value > 0.0 {
            "inf".to_owned()
        } else {
            "-inf".to_owned()
        };
    }
    let scientific = format!("{value:.5e}");
    let (mantissa, exponent) = scientific.split_once('e').unwrap_or((&scientific, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let trim = |text: &str| -> String {
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_owned()
        } else {
            text.to_owned()
        }
    };
    if !(-4..6).contains(&exponent) {
        let sign = if exponent < 0 { '-' } else { '+' };
        format!("{}e{sign}{:02}", trim(mantissa), exponent.abs())
    } else {
        let decimals = usize::try_from(5 - exponent).unwrap_or(0);
        trim(&format!("{value:.decimals$}"))
    }
}

/// Reads the AMMR's body-model constants (`bm_constants.py`: one Python dict literal of
/// strings), or `None` if the text is not such a dict.
pub fn parse_bm_constants(text: &str) -> Option<HashMap<String, String>> {
    let tokens = tokenize(text).ok()?;
    let mut parser = Parser {
        tokens: &tokens,
        pos: 0,
        namespace: Namespace::default(),
    };
    parser.skip_newlines();
    let value = parser.test().ok()?;
    let Py::Dict(entries) = value.value else {
        return None;
    };
    let mut map = HashMap::new();
    for (key, value) in entries {
        if let (Py::Str(key), Py::Str(value)) = (key, value) {
            map.insert(key, value);
        }
    }
    Some(map)
}

// ---------------------------------------------------------------------------------------------
// A small reader of the Python that headers are written in: literals, names, assignments and
// imports are understood; other expressions are checked for syntax and have no value.

/// A Python value, as far as this reader computes it.
#[derive(Debug, Clone, PartialEq)]
enum Py {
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

#[derive(Debug, Default)]
struct Namespace {
    values: HashMap<String, Py>,
    lines: HashMap<String, u32>,
}

#[derive(Debug, Clone, PartialEq)]
struct PyError {
    line: u32,
    message: String,
}

impl fmt::Display for PyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Name(String),
    Num(Py),
    Str(Py),
    Op(&'static str),
    Newline,
    End,
}

#[derive(Debug, Clone, PartialEq)]
struct Token {
    tok: Tok,
    line: u32,
}

const KEYWORDS: &[&str] = &[
    "and", "as", "assert", "async", "await", "break", "class", "continue", "def", "del", "elif",
    "else", "except", "finally", "for", "from", "global", "if", "import", "in", "is", "lambda",
    "nonlocal", "not", "or", "pass", "raise", "return", "try", "while", "with", "yield",
];

const OPERATORS: &[&str] = &[
    "**=", "//=", ">>=", "<<=", "...", "->", ":=", "**", "//", "==", "!=", "<=", ">=", "<<", ">>",
    "+=", "-=", "*=", "/=", "%=", "&=", "|=", "^=", "@=", "+", "-", "*", "/", "%", "@", "&", "|",
    "^", "~", "<", ">", "(", ")", "[", "]", "{", "}", ",", ":", ".", ";", "=",
];

fn tokenize(code: &str) -> Result<Vec<Token>, PyError> {
    let chars: Vec<char> = code.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    let mut line: u32 = 1;
    let mut depth: usize = 0;
    let mut at_line_start = true;
    let error = |line: u32, message: &str| PyError {
        line,
        message: message.to_owned(),
    };
    while i < chars.len() {
        if at_line_start && depth == 0 {
            // Measure the indentation of a new logical line.
            let mut j = i;
            while j < chars.len() && matches!(chars[j], ' ' | '\t' | '\x0c') {
                j += 1;
            }
            let blank = j >= chars.len() || matches!(chars[j], '\n' | '#' | '\r');
            if !blank && j > i {
                return Err(error(line, "unexpected indent"));
            }
            at_line_start = false;
            i = j;
            continue;
        }
        let c = chars[i];
        match c {
            '\n' => {
                if depth == 0 {
                    if tokens.last().is_some_and(|t: &Token| t.tok != Tok::Newline) {
                        tokens.push(Token {
                            tok: Tok::Newline,
                            line,
                        });
                    }
                    at_line_start = true;
                }
                line += 1;
                i += 1;
            }
            ' ' | '\t' | '\r' | '\x0c' => i += 1,
            '#' => {
                while i < chars.len() && chars[i] != '\n' {
                    i += 1;
                }
            }
            '\\' => {
                if chars.get(i + 1) == Some(&'\n') {
                    line += 1;
                    i += 2;
                } else {
                    return Err(error(
                        line,
                        "unexpected character after line continuation character",
                    ));
                }
            }
            _ if c.is_alphabetic() || c == '_' => {
                let start = i;
                while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                    i += 1;
                }
                let word: String = chars[start..i].iter().collect();
                let lower = word.to_ascii_lowercase();
                let is_prefix = matches!(
                    lower.as_str(),
                    "r" | "u" | "b" | "f" | "rb" | "br" | "fr" | "rf"
                );
                if is_prefix && matches!(chars.get(i), Some('\'' | '"')) {
                    let raw = lower.contains('r');
                    let formatted = lower.contains('f') || lower.contains('b');
                    let start_line = line;
                    let text = read_string(&chars, &mut i, &mut line, raw)?;
                    tokens.push(Token {
                        tok: Tok::Str(if formatted { Py::Opaque } else { Py::Str(text) }),
                        line: start_line,
                    });
                } else {
                    tokens.push(Token {
                        tok: Tok::Name(word),
                        line,
                    });
                }
            }
            '\'' | '"' => {
                let start_line = line;
                let text = read_string(&chars, &mut i, &mut line, false)?;
                tokens.push(Token {
                    tok: Tok::Str(Py::Str(text)),
                    line: start_line,
                });
            }
            _ if c.is_ascii_digit()
                || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit)) =>
            {
                let start = i;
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
                let text: String = chars[start..i].iter().collect();
                let value = parse_number(&text).ok_or_else(|| error(line, "invalid number"))?;
                tokens.push(Token {
                    tok: Tok::Num(value),
                    line,
                });
            }
            _ => {
                let rest: String = chars[i..chars.len().min(i + 3)].iter().collect();
                let Some(op) = OPERATORS.iter().find(|op| rest.starts_with(**op)) else {
                    return Err(error(line, &format!("invalid character '{c}'")));
                };
                match *op {
                    "(" | "[" | "{" => depth += 1,
                    ")" | "]" | "}" => {
                        depth = depth
                            .checked_sub(1)
                            .ok_or_else(|| error(line, &format!("unmatched '{op}'")))?;
                    }
                    _ => {}
                }
                tokens.push(Token {
                    tok: Tok::Op(op),
                    line,
                });
                i += op.chars().count();
            }
        }
    }
    if depth > 0 {
        return Err(error(line, "'(' was never closed"));
    }
    if tokens.last().is_some_and(|t| t.tok != Tok::Newline) {
        tokens.push(Token {
            tok: Tok::Newline,
            line,
        });
    }
    tokens.push(Token {
        tok: Tok::End,
        line,
    });
    Ok(tokens)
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

/// Runs the header: every statement is checked, assignments to plain names are recorded.
fn execute(code: &str) -> Result<Namespace, PyError> {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn header(text: &str) -> Header {
        parse(text, "test_x", None).expect("valid header")
    }

    fn defines(combination: &Combination) -> Vec<(String, Option<String>)> {
        combination
            .defines
            .iter()
            .filter(|(name, _)| name != "TEST_NAME")
            .cloned()
            .collect()
    }

    fn d(name: &str, value: &str) -> (String, Option<String>) {
        (name.to_owned(), Some(value.to_owned()))
    }

    #[test]
    fn header_is_the_leading_comment_lines() {
        assert_eq!(
            header_code("//a = 1\r\n///b = 2\n// c\nMain = {};\n//d = 3\n"),
            "a = 1\nb = 2\n c\n"
        );
        assert_eq!(header_code(" //a = 1\n"), "");
    }

    #[test]
    fn a_list_of_dicts_is_one_combination_each() {
        let h = header(
            "//define = [\n//  {'A':'1'},  # first\n//#  {'A':'2'},\n//  {'A': 3, \"B\": None},\n//]\nMain = {};\n",
        );
        assert_eq!(h.combinations.len(), 2);
        assert_eq!(defines(&h.combinations[0]), [d("A", "1")]);
        assert_eq!(defines(&h.combinations[1]), [d("A", "3"), d("B", "")]);
        assert_eq!(h.combinations[1].label, "-D A=3 -D B=");
        assert_eq!(h.define_line, 1);
        assert_eq!(
            h.combinations[1].defines.last(),
            Some(&d("TEST_NAME", "\"test_x_1\""))
        );
    }

    #[test]
    fn a_tuple_of_lists_is_their_product() {
        let h = header(
            "//define = (\n// [\n//  {'FP':'\"1\"'},\n//  {'FP':'\"2a\"'},\n// ],\n// [\n//  {'D':0.01},\n//  {'D': 0.5}, {'D': 1e-7}, {'D': True}\n// ],\n//)\n",
        );
        assert_eq!(h.combinations.len(), 8);
        assert_eq!(
            defines(&h.combinations[0]),
            [d("D", "0.01"), d("FP", "\"1\"")]
        );
        assert_eq!(defines(&h.combinations[2])[0], d("D", "1e-07"));
        assert_eq!(
            defines(&h.combinations[7]),
            [d("D", "1"), d("FP", "\"2a\"")]
        );
    }

    #[test]
    fn a_dict_is_one_combination_and_no_define_is_one_empty_one() {
        let h = header("//define = {'X': 'ON'}\n");
        assert_eq!(h.combinations.len(), 1);
        assert_eq!(defines(&h.combinations[0]), [d("X", "ON")]);
        let h = header("// no header here\nMain = {};");
        assert_eq!(h.combinations.len(), 1, "{h:?}");
        assert!(defines(&h.combinations[0]).is_empty());
        let h = header("//define = []\n");
        assert_eq!(h.combinations.len(), 1);
    }

    #[test]
    fn errors_lists_and_other_statements() {
        let h = header(
            "//import pytest\n//ignore_errors = [\"'Set Value' operation on\", 'x']\n//fatal_warnings = True;\n//pytest_markers = [pytest.mark.xfail]\n//save_study=[\n//  \"Main.S\",\n//]\n//expect_errors = ['Unresolved object']\n",
        );
        assert_eq!(h.ignore_errors, ["'Set Value' operation on", "x"]);
        assert_eq!(h.expect_errors, ["Unresolved object"]);
        assert_eq!(h.expect_line, 8);
        assert_eq!(h.ignored, None);
    }

    #[test]
    fn invalid_python_ignores_the_whole_header() {
        // A double comma, and prose after the slashes: both are syntax errors for Python,
        // which AnyPyTools swallows, dropping every setting.
        for text in [
            "//define = [\n//  {'A':'1'},,\n//]\n//ignore_errors = ['x']\n",
            "//define = {'A':'1'}\n// Test related setup.\n",
            "//define = {'A':'1'}\n//Test related setup.\n",
        ] {
            let h = header(text);
            assert!(h.ignored.is_some(), "{text}");
            assert_eq!(h.combinations.len(), 1);
            assert!(defines(&h.combinations[0]).is_empty(), "{text}");
            assert!(h.ignore_errors.is_empty());
        }
    }

    #[test]
    fn malformed_values_are_errors() {
        assert!(parse("//define = 3\n", "t", None).is_err());
        assert!(parse("//define = [1]\n", "t", None).is_err());
        assert!(parse("//define = {'A': [1]}\n", "t", None).is_err());
        assert!(parse("//expect_errors = [1]\n", "t", None).is_err());
        let error = parse(
            "//x = 1\n//define = [{'A': i} for i in range(3)]\n",
            "t",
            None,
        )
        .expect_err("a comprehension is not computed");
        assert_eq!(error.line, 2);
    }

    #[test]
    fn bm_constants_replace_values() {
        let map = parse_bm_constants(
            "## generated\n\n# Mapping\n{\n'ON': '1',\n'_LEG_MODEL_TLEM2_': '2',\n'X': '\"Leg\"',\n}\n",
        )
        .expect("a dict");
        let h = parse(
            "//define = {'BM_ARM':'ON', 'BM_LEG':'_LEG_MODEL_TLEM2_', 'Y': 'X', 'Z': 'other'}\n",
            "t",
            Some(&map),
        )
        .expect("valid");
        assert_eq!(
            defines(&h.combinations[0]),
            [
                d("BM_ARM", "1"),
                d("BM_LEG", "2"),
                d("Y", "\"Leg\""),
                d("Z", "other")
            ]
        );
    }

    #[test]
    fn paths_multiply_with_defines() {
        let h = header("//define = [{'A':'1'}, {'A':'2'}]\n//path = {'P': '../data'}\n");
        assert_eq!(h.combinations.len(), 2);
        assert_eq!(
            h.combinations[1].paths,
            [("P".to_owned(), "../data".to_owned())]
        );
        assert_eq!(h.combinations[1].label, "-D A=2 -p P=../data");
    }

    #[test]
    fn percent_g() {
        for (value, text) in [
            (0.01, "0.01"),
            (0.5, "0.5"),
            (1.0, "1"),
            (1.75, "1.75"),
            (123456.0, "123456"),
            (1234567.0, "1.23457e+06"),
            (0.0001, "0.0001"),
            (0.00001, "1e-05"),
            (-2.5, "-2.5"),
        ] {
            assert_eq!(format_g(value), text, "{value}");
        }
    }
}
