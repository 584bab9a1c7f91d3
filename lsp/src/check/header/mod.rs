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

mod lex;
mod python;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::fmt;

use python::{Namespace, Py, execute};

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
    let Py::Dict(entries) = python::literal(text)? else {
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
