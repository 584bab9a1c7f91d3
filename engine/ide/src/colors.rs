//! Colours for an editor's colour picker: every value given to a member named `RGB` (of any
//! class: `AnyDrawSeg`, `AnyDrawNode`, a model's own `AnyVec3 RGB`) that evaluates at load time
//! to a 3-vector of numbers.
//!
//! The values come from the model, not from the file's text: a value in a comment, a string or
//! an inactive `#if` branch is no value of the model, so it never shows a colour, and a value
//! written as an expression or a reference (`RGB = .Colors.Bone;`) shows the colour it
//! evaluates to. Only a value written in the file as a plain vector of three numeric literals
//! may be replaced by the picker ([`Color::editable`]): replacing an expression or a reference
//! with numbers would cut the link the model's author made (a shared colour would no longer be
//! shared), and a value that comes from a macro or a template is not written where it shows.

use std::ops::Range;

use anyscript_model::analysis::Analysis;
use anyscript_model::catalog::catalog;
use anyscript_model::eval::{Evaluator, Value};
use anyscript_syntax::lexer::{TokenKind, tokenize};
use anyscript_syntax::source::FileId;

/// One colour of a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Color {
    /// Byte range of the value in the file.
    pub range: Range<usize>,
    /// Red, green and blue, each clamped to 0..1 (AnyBody's range) for display.
    pub rgb: [f64; 3],
    /// Whether the value is written there as a vector of three numeric literals, which the
    /// picker may replace.
    pub editable: bool,
}

/// The member name whose values are colours.
const COLOR_MEMBER: &str = "RGB";

/// The colours of `file` in `analysis`, in file order, each range once (a file included twice,
/// or a template instantiated twice, gives its value once: the first).
pub fn document_colors(analysis: &Analysis, file: FileId) -> Vec<Color> {
    let model = &analysis.model;
    let text = &analysis.file(file).text;
    let mut evaluator = Evaluator::new(model, catalog());
    let mut colors: Vec<Color> = Vec::new();
    for object in model.objects() {
        if &*object.name != COLOR_MEMBER {
            continue;
        }
        for site in &object.values {
            let expr_range = site.expr_range();
            let unit_range = expr_range.start as usize..expr_range.end as usize;
            let Some(location) = analysis.unit.source_location(unit_range) else {
                continue;
            };
            if location.file != file || colors.iter().any(|c| c.range == location.range) {
                continue;
            }
            let Some(rgb) = rgb_of(&evaluator.eval(&site.expr(), site.frame)) else {
                continue;
            };
            let written = text.get(location.range.clone()).unwrap_or("");
            colors.push(Color {
                editable: literal_vector(written).is_some(),
                range: location.range,
                rgb,
            });
        }
    }
    colors.sort_by_key(|color| color.range.start);
    colors
}

/// The colour of a value: a 3-vector of numbers, each clamped to 0..1.
fn rgb_of(value: &Value) -> Option<[f64; 3]> {
    let Value::Array(items) = value else {
        return None;
    };
    let [r, g, b] = items.as_slice() else {
        return None;
    };
    let channel = |item: &Value| {
        item.as_number()
            .filter(|number| number.is_finite())
            .map(|number| number.clamp(0.0, 1.0))
    };
    Some([channel(r)?, channel(g)?, channel(b)?])
}

/// The three numbers of `text` if it is, token for token, `{n, n, n}` with each `n` a numeric
/// literal with an optional sign (comments and blanks between tokens allowed, a trailing comma
/// too); `None` for anything else.
pub fn literal_vector(text: &str) -> Option<[f64; 3]> {
    let tokens = tokenize(text);
    let raw = |i: usize| tokens.get(i).map(|token| token.raw(text));
    if raw(0)? != "{" || raw(tokens.len() - 1)? != "}" {
        return None;
    }
    let mut numbers = Vec::new();
    let mut i = 1;
    while i < tokens.len() - 1 {
        let negative = match raw(i)? {
            "-" => {
                i += 1;
                true
            }
            "+" => {
                i += 1;
                false
            }
            _ => false,
        };
        let token = tokens.get(i)?;
        if token.kind != TokenKind::Number {
            return None;
        }
        let magnitude: f64 = token.raw(text).parse().ok()?;
        numbers.push(if negative { -magnitude } else { magnitude });
        i += 1;
        match raw(i)? {
            "," => i += 1,
            "}" if i == tokens.len() - 1 => {}
            _ => return None,
        }
    }
    <[f64; 3]>::try_from(numbers).ok()
}

/// The text the picker writes for a colour: `{r, g, b}`, each channel clamped to 0..1 and
/// written with at most three decimals in its shortest form (`0.5`, `1`, `0.333`).
pub fn color_text(rgb: [f64; 3]) -> String {
    let channel = |value: f64| {
        let rounded = format!("{:.3}", value.clamp(0.0, 1.0));
        let trimmed = rounded.trim_end_matches('0').trim_end_matches('.');
        // `-0.000` rounds to `-0`: a colour has no negative zero.
        match trimmed {
            "-0" | "" => "0".to_owned(),
            other => other.to_owned(),
        }
    };
    format!(
        "{{{}, {}, {}}}",
        channel(rgb[0]),
        channel(rgb[1]),
        channel(rgb[2])
    )
}

#[cfg(test)]
mod tests;
