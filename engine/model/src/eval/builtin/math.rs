//! Element-wise arithmetic: each function applies to a number, or to every number of an
//! array.

use super::{Builtin, number};
use crate::eval::Value;
use crate::eval::values::{map_numbers, zip_numbers};

/// The functions of one number, applied element-wise.
pub(super) const FUNCTIONS: &[Builtin] = &[
    Builtin::fixed("sin", 1, |args| unary(args, f64::sin)),
    Builtin::fixed("cos", 1, |args| unary(args, f64::cos)),
    Builtin::fixed("tan", 1, |args| unary(args, f64::tan)),
    Builtin::fixed("asin", 1, |args| unary(args, f64::asin)),
    Builtin::fixed("acos", 1, |args| unary(args, f64::acos)),
    Builtin::fixed("atan", 1, |args| unary(args, f64::atan)),
    Builtin::fixed("sinh", 1, |args| unary(args, f64::sinh)),
    Builtin::fixed("cosh", 1, |args| unary(args, f64::cosh)),
    Builtin::fixed("tanh", 1, |args| unary(args, f64::tanh)),
    Builtin::fixed("sqrt", 1, |args| unary(args, f64::sqrt)),
    Builtin::fixed("abs", 1, |args| unary(args, f64::abs)),
    Builtin::fixed("exp", 1, |args| unary(args, f64::exp)),
    Builtin::fixed("log", 1, |args| unary(args, f64::ln)),
    Builtin::fixed("log10", 1, |args| unary(args, f64::log10)),
    Builtin::fixed("round", 1, |args| unary(args, f64::round)),
    Builtin::fixed("floor", 1, |args| unary(args, f64::floor)),
    Builtin::fixed("ceil", 1, |args| unary(args, f64::ceil)),
    Builtin::fixed("atan2", 2, |args| {
        match (number(args, 0), number(args, 1)) {
            (Some(y), Some(x)) => Value::Number(y.atan2(x)),
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("pow", 2, |args| binary(args, f64::powf)),
    Builtin::fixed("mult", 2, |args| binary(args, |x, y| x * y)),
    Builtin::fixed("div", 2, |args| binary(args, |x, y| x / y)),
    Builtin::fixed("smoothramp", 3, smooth_ramp),
];

/// `f` of the first argument, element-wise.
pub(super) fn unary(args: &[Value], f: fn(f64) -> f64) -> Value {
    match args.first() {
        Some(value) => map_numbers(value, &f),
        None => Value::Unknown,
    }
}

/// `f` of the first two arguments, element-wise with broadcasting.
pub(super) fn binary(args: &[Value], f: impl Fn(f64, f64) -> f64) -> Value {
    match (args.first(), args.get(1)) {
        (Some(a), Some(b)) => zip_numbers(a, b, &f),
        _ => Value::Unknown,
    }
}

/// `smoothramp(edge0, edge1, x)`, element-wise in `x`: with `s = (x − edge0) / (2 (edge1 −
/// edge0))`, 0 for `s < 0`, Perlin's smoother step `6s⁵ − 15s⁴ + 10s³` up to `s = 0.5` (at
/// `x = edge1`), then the line `2s − 0.5` (as AMMR's kinematic-limit template spells the
/// function out in AnyScript for the versions without it).
fn smooth_ramp(args: &[Value]) -> Value {
    let (Some(edge0), Some(edge1), Some(x)) = (
        args.first().and_then(Value::as_number),
        args.get(1).and_then(Value::as_number),
        args.get(2),
    ) else {
        return Value::Unknown;
    };
    let ramp = move |x: f64| {
        let s = (x - edge0) / (2.0 * (edge1 - edge0));
        if s > 0.5 {
            2.0 * s - 0.5
        } else {
            let c = s.clamp(0.0, 0.5);
            c * c * c * (c * (c * 6.0 - 15.0) + 10.0)
        }
    };
    map_numbers(x, &ramp)
}
