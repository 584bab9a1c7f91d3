//! Conditions and comparisons, as 1 for true and 0 for false.

use super::math::{binary, unary};
use super::{Builtin, number, truth};
use crate::eval::Value;

/// The logical functions.
pub(super) const FUNCTIONS: &[Builtin] = &[
    Builtin::fixed("iffun", 3, |args| match number(args, 0) {
        Some(condition) => args
            .get(if condition != 0.0 { 1 } else { 2 })
            .cloned()
            .unwrap_or(Value::Unknown),
        None => Value::Unknown,
    }),
    // `assert(cond, message)`: the condition when it holds (AMMR adds `0*Check` to a value to
    // have the check made first); a failed or unknown one has no value at load time.
    Builtin::fixed("assert", 1, asserted),
    Builtin::fixed("assert", 2, asserted),
    Builtin::fixed("eqfun", 2, |args| {
        strings_compared(args, true).unwrap_or_else(|| comparison(args, |x, y| x == y))
    }),
    Builtin::fixed("neqfun", 2, |args| {
        strings_compared(args, false).unwrap_or_else(|| comparison(args, |x, y| x != y))
    }),
    Builtin::fixed("gtfun", 2, |args| comparison(args, |x, y| x > y)),
    Builtin::fixed("ltfun", 2, |args| comparison(args, |x, y| x < y)),
    Builtin::fixed("gteqfun", 2, |args| comparison(args, |x, y| x >= y)),
    Builtin::fixed("lteqfun", 2, |args| comparison(args, |x, y| x <= y)),
    Builtin::fixed("andfun", 2, |args| {
        match (number(args, 0), number(args, 1)) {
            (Some(a), Some(b)) => truth(a != 0.0 && b != 0.0),
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("orfun", 2, |args| {
        match (number(args, 0), number(args, 1)) {
            (Some(a), Some(b)) => truth(a != 0.0 || b != 0.0),
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("not", 1, |args| {
        unary(args, |x| f64::from(u8::from(x == 0.0)))
    }),
    Builtin::fixed("bool", 1, |args| {
        unary(args, |x| f64::from(u8::from(x != 0.0)))
    }),
];

/// `test` of the first two arguments, element-wise with broadcasting.
fn comparison(args: &[Value], test: fn(f64, f64) -> bool) -> Value {
    binary(args, |x, y| f64::from(u8::from(test(x, y))))
}

/// `eqfun` (`equal`) or `neqfun` of strings, element-wise with broadcasting: AnyMoCap looks a
/// marker's label up in the C3D file's `PointLabels` so. `None` when the arguments are not
/// strings or arrays of them.
fn strings_compared(args: &[Value], equal: bool) -> Option<Value> {
    fn compared(a: &Value, b: &Value, equal: bool) -> Option<Value> {
        match (a, b) {
            (Value::Str(a), Value::Str(b)) => Some(truth((a == b) == equal)),
            (Value::Array(items), single @ Value::Str(_)) => items
                .iter()
                .map(|item| compared(item, single, equal))
                .collect::<Option<Vec<_>>>()
                .map(Value::Array),
            (single @ Value::Str(_), Value::Array(items)) => items
                .iter()
                .map(|item| compared(single, item, equal))
                .collect::<Option<Vec<_>>>()
                .map(Value::Array),
            (Value::Array(left), Value::Array(right))
                if left.len() == right.len() && !left.is_empty() =>
            {
                left.iter()
                    .zip(right)
                    .map(|(a, b)| compared(a, b, equal))
                    .collect::<Option<Vec<_>>>()
                    .map(Value::Array)
            }
            _ => None,
        }
    }
    match args {
        [a, b] => compared(a, b, equal),
        _ => None,
    }
}

/// `assert(cond [, message])`: `cond` when every number of it is nonzero.
fn asserted(args: &[Value]) -> Value {
    let Some(condition) = args.first() else {
        return Value::Unknown;
    };
    let mut numbers = Vec::new();
    if crate::eval::values::flatten(condition, &mut numbers)
        && !numbers.is_empty()
        && numbers.iter().all(|x| *x != 0.0)
    {
        condition.clone()
    } else {
        Value::Unknown
    }
}
