//! The value classes are typed: a value their class cannot hold is an error at load time
//! (`AnyVar b = "text";`, `AnyString s = 1;`), as `wrong-dimension` is for `AnyVec3 w = {1, 2};`.
//! Only a value whose type is certain counts: a literal, or what the evaluator computed; an
//! [`Value::Unknown`] is never a problem.

use super::Value;
use crate::model::ObjectKind;

/// What a value class holds, as far as a type mismatch can be told.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Holds {
    /// One number (`AnyVar`).
    Scalar,
    /// Numbers of any shape (`AnyFloat`, `AnyVector`, `AnyMatrix`, `AnyVec3`...).
    Numbers,
    /// An integer (`AnyInt`, `AnyIntVar`).
    Integer,
    /// Integers of any shape (`AnyIntArray`).
    Integers,
    /// A string (`AnyString`, `AnyStringVar`, `AnyFileVar`).
    Text,
    /// Strings of any shape (`AnyStringArray`).
    Texts,
}

fn holds(class: &str) -> Option<Holds> {
    Some(match class {
        "AnyVar" => Holds::Scalar,
        "AnyFloat" | "AnyFloatVar" | "AnyVec3" | "AnyVec4" | "AnyMat33" | "AnyVector"
        | "AnyMatrix" => Holds::Numbers,
        "AnyInt" | "AnyIntVar" => Holds::Integer,
        "AnyIntArray" => Holds::Integers,
        "AnyString" | "AnyStringVar" | "AnyFileVar" => Holds::Text,
        "AnyStringArray" => Holds::Texts,
        _ => return None,
    })
}

/// Whether objects of `class` hold a value of their own (numbers or strings).
pub(super) fn is_value_class(class: &str) -> bool {
    holds(class).is_some()
}

/// Whether `value` holds a string anywhere, and a number anywhere.
fn contents(value: &Value) -> (bool, bool) {
    match value {
        Value::Str(_) => (true, false),
        Value::Number(_) => (false, true),
        Value::Array(items) => items.iter().fold((false, false), |(s, n), item| {
            let (is, in_) = contents(item);
            (s || is, n || in_)
        }),
        Value::Pointer(_) | Value::Unknown => (false, false),
    }
}

/// Whether `value` is an array of other than one element (`{1.0}` is one number).
fn not_one_number(value: &Value) -> bool {
    matches!(value, Value::Array(items) if items.len() != 1)
}

/// Whether the evaluator was unsure of a part of `value`.
fn has_unknown(value: &Value) -> bool {
    match value {
        Value::Unknown | Value::Pointer(_) => true,
        Value::Array(items) => items.iter().any(has_unknown),
        Value::Number(_) | Value::Str(_) => false,
    }
}

/// The problem of an object `name` of value class `class` (or a built-in member of that type,
/// `kind` [`ObjectKind::Member`], `scalar_member` saying whether the catalog marks it as
/// holding one number: asked only of a member given an array) with the value `value`: the
/// code and the message; `None` when the class can hold the value or its type is not certain.
pub(super) fn type_problem(
    class: &str,
    kind: ObjectKind,
    scalar_member: impl Fn() -> bool,
    name: &str,
    value: &Value,
) -> Option<(&'static str, String)> {
    let holds = holds(class)?;
    // An object made from a data file has the class the reader labels it with, not one the
    // user chose: only declarations and built-in members are checked.
    if !matches!(kind, ObjectKind::Declared | ObjectKind::Member) || has_unknown(value) {
        return None;
    }
    let (strings, numbers) = contents(value);
    let wrong = match holds {
        // A built-in member's type in the catalog says "AnyVar" for some members that take a
        // vector too: only a string is certain to be wrong there, unless the catalog marks the
        // member as one number.
        // `AnyInt` holds arrays in AMMR (`#var AnyInt NodesRGB = {1, 0, 1};`); a member the
        // catalog marks as one number (a study's `nStep`) does not.
        Holds::Scalar | Holds::Integer if kind == ObjectKind::Member => {
            strings || (not_one_number(value) && scalar_member())
        }
        Holds::Scalar => strings || not_one_number(value),
        Holds::Numbers | Holds::Integer | Holds::Integers => strings,
        Holds::Text | Holds::Texts => numbers,
    };
    let expected = match holds {
        Holds::Scalar => "a number",
        Holds::Integer if kind == ObjectKind::Member && scalar_member() => "one integer",
        Holds::Numbers => "numbers",
        Holds::Integer => "an integer",
        Holds::Integers => "integers",
        Holds::Text => "a string",
        Holds::Texts => "strings",
    };
    if wrong {
        return Some((
            "wrong-type",
            format!(
                "{name} : expected {expected} ({class}), got {}",
                value.describe()
            ),
        ));
    }
    if holds == Holds::Integer
        && let Value::Number(number) = value
        && number.fract() != 0.0
    {
        return Some((
            "int-fraction",
            format!(
                "{name} : {class} holds an integer, but the value is {number}; what AnyBody makes of the fraction is not established, so this is only a warning"
            ),
        ));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem(class: &str, value: Value) -> Option<&'static str> {
        type_problem(class, ObjectKind::Declared, || false, "x", &value).map(|(code, _)| code)
    }

    fn numbers(items: &[f64]) -> Value {
        Value::Array(items.iter().map(|&x| Value::Number(x)).collect())
    }

    #[test]
    fn a_value_its_class_cannot_hold_is_wrong() {
        assert_eq!(
            problem("AnyVar", Value::Str("text".into())),
            Some("wrong-type")
        );
        assert_eq!(problem("AnyVar", numbers(&[1.0, 2.0])), Some("wrong-type"));
        assert_eq!(problem("AnyString", Value::Number(1.0)), Some("wrong-type"));
        assert_eq!(
            problem("AnyInt", Value::Str("a".into())),
            Some("wrong-type")
        );
        assert_eq!(
            problem("AnyVec3", Value::Str("a".into())),
            Some("wrong-type")
        );
        assert_eq!(
            problem("AnyStringArray", numbers(&[1.0])),
            Some("wrong-type")
        );
        assert_eq!(problem("AnyInt", Value::Number(1.5)), Some("int-fraction"));
    }

    #[test]
    fn a_value_it_can_hold_or_of_unknown_type_is_fine() {
        assert_eq!(problem("AnyVar", Value::Number(1.0)), None);
        assert_eq!(problem("AnyFloat", numbers(&[1.0, 2.0])), None);
        assert_eq!(problem("AnyInt", Value::Number(2.0)), None);
        assert_eq!(problem("AnyString", Value::Str("a".into())), None);
        assert_eq!(problem("AnyVar", Value::Unknown), None);
        assert_eq!(
            problem(
                "AnyVar",
                Value::Array(vec![Value::Number(1.0), Value::Unknown])
            ),
            None
        );
        assert_eq!(problem("AnySeg", Value::Str("a".into())), None);
        // A built-in member typed AnyVar may take a vector.
        assert_eq!(
            type_problem(
                "AnyVar",
                ObjectKind::Member,
                || false,
                "x",
                &numbers(&[1.0, 2.0])
            ),
            None
        );
        assert_eq!(problem("AnyInt", numbers(&[1.0, 0.0, 1.0])), None);
    }

    #[test]
    fn a_member_of_one_number_given_a_vector_is_wrong() {
        let member = |class: &str, value: Value| {
            type_problem(class, ObjectKind::Member, || true, "tEnd", &value).map(|(code, _)| code)
        };
        assert_eq!(member("AnyVar", numbers(&[1.0, 2.0])), Some("wrong-type"));
        assert_eq!(member("AnyInt", numbers(&[10.0, 10.0])), Some("wrong-type"));
        assert_eq!(member("AnyVar", numbers(&[1.0])), None);
        assert_eq!(member("AnyVar", Value::Number(2.0)), None);
    }
}
