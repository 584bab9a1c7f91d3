//! The expression language of `#if`: numbers, strings and names, `==`, `!=`, `<`, `>`, `<=`,
//! `>=`, `&` / `&&` (and), `|` / `||` (or), `!`, `+`, `-`, `*`, `/` and parentheses.
//!
//! Macros are expanded before the expression gets here. A name that is still a name is not
//! defined, and counts as 0: docs/language.md §8.2 leaves this open, and C does the
//! same. Strings compare by text; a string and a number are never equal.

/// A value of an `#if` expression.
#[derive(Debug, Clone, PartialEq)]
pub enum CondValue {
    /// A number (integers and decimals alike).
    Number(f64),
    /// A string literal's text, without the quotes.
    Str(String),
}

impl CondValue {
    /// Whether the value counts as true: a non-zero number or a non-empty string.
    pub fn is_true(&self) -> bool {
        match self {
            CondValue::Number(value) => *value != 0.0,
            CondValue::Str(text) => !text.is_empty(),
        }
    }
}

/// One token of a condition: its text and whether it is a string literal, a number or a name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CondToken<'a> {
    /// A number literal.
    Number(&'a str),
    /// A string literal, with its quotes.
    Str(&'a str),
    /// A name no macro defines.
    Name(&'a str),
    /// An operator or parenthesis.
    Punct(&'a str),
}

/// Evaluates a condition. The error message says what is wrong, in words for the user.
pub fn evaluate(tokens: &[CondToken<'_>]) -> Result<CondValue, String> {
    if tokens.is_empty() {
        return Err("#if needs a condition".into());
    }
    let mut parser = Parser { tokens, pos: 0 };
    let value = parser.or()?;
    match parser.tokens.get(parser.pos) {
        None => Ok(value),
        Some(token) => Err(format!("unexpected {} in #if condition", describe(token))),
    }
}

fn describe(token: &CondToken<'_>) -> String {
    match token {
        CondToken::Number(text)
        | CondToken::Str(text)
        | CondToken::Name(text)
        | CondToken::Punct(text) => format!("'{text}'"),
    }
}

struct Parser<'t, 'a> {
    tokens: &'t [CondToken<'a>],
    pos: usize,
}

fn number(value: bool) -> CondValue {
    CondValue::Number(if value { 1.0 } else { 0.0 })
}

impl Parser<'_, '_> {
    fn eat(&mut self, operators: &[&'static str]) -> Option<&'static str> {
        match self.tokens.get(self.pos) {
            Some(CondToken::Punct(text)) => {
                let found = operators.iter().find(|op| *op == text).copied()?;
                self.pos += 1;
                Some(found)
            }
            _ => None,
        }
    }

    fn or(&mut self) -> Result<CondValue, String> {
        let mut left = self.and()?;
        while self.eat(&["|", "||"]).is_some() {
            let right = self.and()?;
            left = number(left.is_true() || right.is_true());
        }
        Ok(left)
    }

    fn and(&mut self) -> Result<CondValue, String> {
        let mut left = self.comparison()?;
        while self.eat(&["&", "&&"]).is_some() {
            let right = self.comparison()?;
            left = number(left.is_true() && right.is_true());
        }
        Ok(left)
    }

    fn comparison(&mut self) -> Result<CondValue, String> {
        let mut left = self.additive()?;
        while let Some(op) = self.eat(&["==", "!=", "<", ">", "<=", ">="]) {
            let right = self.additive()?;
            let result = match (&left, &right) {
                (CondValue::Number(a), CondValue::Number(b)) => match op {
                    "==" => a == b,
                    "!=" => a != b,
                    "<" => a < b,
                    ">" => a > b,
                    "<=" => a <= b,
                    _ => a >= b,
                },
                (CondValue::Str(a), CondValue::Str(b)) => match op {
                    "==" => a == b,
                    "!=" => a != b,
                    "<" => a < b,
                    ">" => a > b,
                    "<=" => a <= b,
                    _ => a >= b,
                },
                _ => match op {
                    "==" => false,
                    "!=" => true,
                    _ => return Err(format!("cannot compare a string and a number with '{op}'")),
                },
            };
            left = number(result);
        }
        Ok(left)
    }

    fn additive(&mut self) -> Result<CondValue, String> {
        let mut left = self.multiplicative()?;
        while let Some(op) = self.eat(&["+", "-"]) {
            let right = self.multiplicative()?;
            left = match (op, left, right) {
                ("+", CondValue::Str(a), CondValue::Str(b)) => CondValue::Str(a + &b),
                ("+", CondValue::Number(a), CondValue::Number(b)) => CondValue::Number(a + b),
                ("-", CondValue::Number(a), CondValue::Number(b)) => CondValue::Number(a - b),
                (op, _, _) => return Err(format!("'{op}' needs two numbers in #if")),
            };
        }
        Ok(left)
    }

    fn multiplicative(&mut self) -> Result<CondValue, String> {
        let mut left = self.unary()?;
        while let Some(op) = self.eat(&["*", "/"]) {
            let right = self.unary()?;
            left = match (left, right) {
                (CondValue::Number(a), CondValue::Number(b)) => {
                    if op == "*" {
                        CondValue::Number(a * b)
                    } else if b == 0.0 {
                        return Err("division by zero in #if".into());
                    } else {
                        CondValue::Number(a / b)
                    }
                }
                _ => return Err(format!("'{op}' needs two numbers in #if")),
            };
        }
        Ok(left)
    }

    fn unary(&mut self) -> Result<CondValue, String> {
        if self.eat(&["!"]).is_some() {
            return Ok(number(!self.unary()?.is_true()));
        }
        if self.eat(&["-"]).is_some() {
            return match self.unary()? {
                CondValue::Number(value) => Ok(CondValue::Number(-value)),
                CondValue::Str(_) => Err("'-' needs a number in #if".into()),
            };
        }
        if self.eat(&["+"]).is_some() {
            return self.unary();
        }
        self.primary()
    }

    fn primary(&mut self) -> Result<CondValue, String> {
        let token = self
            .tokens
            .get(self.pos)
            .copied()
            .ok_or_else(|| "#if condition ends too early".to_owned())?;
        self.pos += 1;
        match token {
            CondToken::Number(text) => text
                .parse::<f64>()
                .map(CondValue::Number)
                .map_err(|_| format!("'{text}' is not a number")),
            CondToken::Str(text) => Ok(CondValue::Str(
                text.trim_start_matches('"')
                    .trim_end_matches('"')
                    .to_owned(),
            )),
            CondToken::Name(_) => Ok(CondValue::Number(0.0)),
            CondToken::Punct("(") => {
                let value = self.or()?;
                if self.eat(&[")"]).is_none() {
                    return Err("missing ')' in #if condition".into());
                }
                Ok(value)
            }
            other => Err(format!("unexpected {} in #if condition", describe(&other))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn eval(text: &str) -> Result<CondValue, String> {
        let tokens: Vec<CondToken> = text
            .split_whitespace()
            .map(|word| {
                if word.starts_with('"') {
                    CondToken::Str(word)
                } else if word.chars().next().is_some_and(|c| c.is_ascii_digit()) {
                    CondToken::Number(word)
                } else if word
                    .chars()
                    .next()
                    .is_some_and(|c| c.is_alphabetic() || c == '_')
                {
                    CondToken::Name(word)
                } else {
                    CondToken::Punct(word)
                }
            })
            .collect();
        evaluate(&tokens)
    }

    #[test]
    fn version_checks_and_strings() {
        assert!(eval("( 8 < 8 ) | ( 8 == 8 & 1 < 2 )").unwrap().is_true());
        assert!(!eval("( 8 < 8 ) | ( 8 == 8 & 3 < 2 )").unwrap().is_true());
        assert!(eval("\"LEFT\" == \"LEFT\"").unwrap().is_true());
        assert!(eval("! UNDEFINED").unwrap().is_true());
        assert!(eval("1 * 0 + 1 * 1 == 1").unwrap().is_true());
        assert!(eval("\"a\" == 1").is_ok_and(|value| !value.is_true()));
    }

    #[test]
    fn errors_are_words() {
        assert!(eval("( 1").unwrap_err().contains("missing ')'"));
        assert!(eval("1 1").unwrap_err().contains("unexpected '1'"));
        assert!(eval("1 / 0").unwrap_err().contains("division by zero"));
        assert!(evaluate(&[]).is_err());
    }
}
