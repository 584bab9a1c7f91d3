//! Arrays: filled and counted arrays, ranges, repetitions, concatenation, reshaping,
//! selection, sets, and the sizes of an array.

use super::{Builtin, number};
use crate::eval::Value;
use crate::eval::values::{flatten, from_vector, vector};

/// The array functions.
pub(super) const FUNCTIONS: &[Builtin] = &[
    Builtin::at_least("zeros", 1, |args| filled(args, 0.0)),
    Builtin::at_least("ones", 1, |args| filled(args, 1.0)),
    Builtin::fixed("iarr", 2, |args| match (number(args, 0), number(args, 1)) {
        (Some(a), Some(b)) if b - a <= 1e6 => {
            let (a, b) = (a as i64, b as i64);
            from_vector((a..=b).map(|i| i as f64).collect())
        }
        _ => Value::Unknown,
    }),
    Builtin::fixed("iarr", 3, stepped_range),
    // `farr(first, step, count)`.
    Builtin::fixed("farr", 3, |args| {
        match (number(args, 0), number(args, 1), number(args, 2)) {
            (Some(first), Some(step), Some(count))
                if (0.0..=1e7).contains(&count) && count.fract() == 0.0 =>
            {
                from_vector((0..count as i64).map(|k| first + step * k as f64).collect())
            }
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("linspace", 3, |args| {
        match (number(args, 0), number(args, 1), number(args, 2)) {
            (Some(a), Some(b), Some(n)) if (1.0..=1e6).contains(&n) => {
                let n = n as usize;
                if n == 1 {
                    return from_vector(vec![a]);
                }
                from_vector(
                    (0..n)
                        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                        .collect(),
                )
            }
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("repmat", 2, |args| match (number(args, 0), args.get(1)) {
        (Some(n), Some(item))
            if (0.0..=1e6).contains(&n) && n.fract() == 0.0 && n * element_count(item) <= 1e7 =>
        {
            Value::Array(vec![item.clone(); n as usize])
        }
        _ => Value::Unknown,
    }),
    Builtin::fixed("repmat", 3, repeated_grid),
    Builtin::at_least("arrcat", 1, |args| {
        let mut items = Vec::new();
        for arg in args {
            match arg {
                Value::Array(part) => items.extend(part.iter().cloned()),
                Value::Unknown => return Value::Unknown,
                other => items.push(other.clone()),
            }
        }
        Value::Array(items)
    }),
    Builtin::fixed("flatten", 1, |args| {
        let mut items = Vec::new();
        match args.first() {
            Some(value) if flatten(value, &mut items) => from_vector(items),
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("reshape", 2, reshape),
    Builtin::fixed("flip", 1, |args| match args.first() {
        Some(Value::Array(items)) => Value::Array(items.iter().rev().cloned().collect()),
        _ => Value::Unknown,
    }),
    Builtin::fixed("take", 2, take),
    Builtin::fixed("unique", 1, |args| match args.first().and_then(vector) {
        Some(mut v) => {
            v.sort_by(f64::total_cmp);
            v.dedup();
            from_vector(v)
        }
        None => Value::Unknown,
    }),
    Builtin::fixed("nonzeros", 1, |args| match args.first().and_then(vector) {
        Some(v) => from_vector(v.into_iter().filter(|x| *x != 0.0).collect()),
        None => Value::Unknown,
    }),
    Builtin::at_least("set_union", 2, |args| {
        set(args, |a, b| a.iter().chain(b).copied().collect())
    }),
    Builtin::at_least("set_intersection", 2, |args| {
        set(args, |a, b| {
            a.iter().filter(|x| b.contains(x)).copied().collect()
        })
    }),
    Builtin::at_least("set_difference", 2, |args| {
        set(args, |a, b| {
            a.iter().filter(|x| !b.contains(x)).copied().collect()
        })
    }),
    Builtin::fixed("NumElemOf", 1, |args| match args.first() {
        Some(Value::Array(items)) => Value::Number(items.len() as f64),
        Some(Value::Number(_)) => Value::Number(1.0),
        _ => Value::Unknown,
    }),
    Builtin::fixed("DimOf", 1, |args| {
        match args.first().and_then(Value::shape) {
            Some(shape) => Value::Number(shape.len() as f64),
            None => Value::Unknown,
        }
    }),
    Builtin::fixed("SizesOf", 1, |args| {
        match args.first().and_then(Value::shape) {
            Some(shape) => from_vector(shape.iter().map(|n| *n as f64).collect()),
            None => Value::Unknown,
        }
    }),
];

/// `iarr(first, step, last)`, as a range `first:step:last`: AMMR's `iarr(0, 3, 17) + 2` picks
/// the z component of six spherical joints (2, 5, ..., 17).
fn stepped_range(args: &[Value]) -> Value {
    match (number(args, 0), number(args, 1), number(args, 2)) {
        (Some(first), Some(step), Some(last)) if step != 0.0 && ((last - first) / step) <= 1e6 => {
            let count = ((last - first) / step).floor();
            if count < 0.0 {
                Value::Array(Vec::new())
            } else {
                from_vector(
                    (0..=count as i64)
                        .map(|k| first + step * k as f64)
                        .collect(),
                )
            }
        }
        _ => Value::Unknown,
    }
}

/// `repmat(m, n, a)`: m × n copies of `a`, then every dimension of size one dropped.
/// **(I)** This is the one reading that fits all of AMMR's uses: `repmat(5,1,{{x,y,z}})`
/// is 5×3, and `repmat(1,3,v)` of a 3-vector is 3×3 with v in each row (the ellipsoid
/// axes `diag(r) + repmat(1,3,origin)` are points in rows).
fn repeated_grid(args: &[Value]) -> Value {
    match (number(args, 0), number(args, 1), args.get(2)) {
        (Some(m), Some(n), Some(item))
            if m >= 0.0 && n >= 0.0 && m.fract() == 0.0 && n.fract() == 0.0 && m * n <= 1e6 =>
        {
            let mut items = Vec::new();
            match item.shape() {
                Some(shape) if m * n * element_count(item) <= 1e7 && flatten(item, &mut items) => {
                    let copies = (m * n) as usize;
                    let all: Vec<f64> = (0..copies).flat_map(|_| items.iter().copied()).collect();
                    let mut sizes = vec![m as usize, n as usize];
                    sizes.extend(shape);
                    let kept: Vec<usize> = sizes.iter().copied().filter(|s| *s != 1).collect();
                    if kept.contains(&0) || all.is_empty() {
                        Value::Array(Vec::new())
                    } else {
                        shaped(&all, &kept)
                    }
                }
                _ => Value::Unknown,
            }
        }
        _ => Value::Unknown,
    }
}

/// `reshape(a, sizes)`: the numbers of `a` (row-major) in an array of the given sizes.
fn reshape(args: &[Value]) -> Value {
    let mut items = Vec::new();
    // No sizes (`reshape(x, repmat(0, 0))`, as AMMR's force plates read a C3D parameter)
    // make the one element a scalar: the product of no sizes is 1.
    match (args.first(), args.get(1).and_then(vector)) {
        (Some(value), Some(sizes))
            if flatten(value, &mut items)
                && sizes.iter().all(|n| *n >= 0.0 && n.fract() == 0.0)
                && sizes.iter().product::<f64>() == items.len() as f64 =>
        {
            let sizes: Vec<usize> = sizes.iter().map(|n| *n as usize).collect();
            shaped(&items, &sizes)
        }
        _ => Value::Unknown,
    }
}

/// `take(a, i)`: element `i` of `a`, or the elements at each index of an array `i`.
fn take(args: &[Value]) -> Value {
    match (args.first(), args.get(1)) {
        (Some(Value::Array(items)), Some(index)) => {
            let pick = |i: &Value| match i.as_number() {
                Some(i) if i >= 0.0 && i.fract() == 0.0 => items.get(i as usize).cloned(),
                _ => None,
            };
            match index {
                Value::Array(indices) => indices
                    .iter()
                    .map(pick)
                    .collect::<Option<Vec<_>>>()
                    .map_or(Value::Unknown, Value::Array),
                single => pick(single).unwrap_or(Value::Unknown),
            }
        }
        _ => Value::Unknown,
    }
}

/// A set operation on the first two arguments: the numbers `choose` picks, each once.
fn set(args: &[Value], choose: fn(&[f64], &[f64]) -> Vec<f64>) -> Value {
    match (args.first().and_then(vector), args.get(1).and_then(vector)) {
        (Some(a), Some(b)) => {
            let mut out: Vec<f64> = Vec::new();
            for x in choose(&a, &b) {
                if !out.contains(&x) {
                    out.push(x);
                }
            }
            // AnyBody's sets come out sorted, as numpy's do. (I)
            out.sort_by(f64::total_cmp);
            from_vector(out)
        }
        _ => Value::Unknown,
    }
}

/// How many numbers a value holds (1 for anything that is not an array), to keep the
/// built-ins that copy values from making arrays no model needs.
fn element_count(value: &Value) -> f64 {
    match value {
        Value::Array(items) => items.iter().map(element_count).sum(),
        _ => 1.0,
    }
}

/// The numbers `items` (row-major) as an array of shape `sizes`.
fn shaped(items: &[f64], sizes: &[usize]) -> Value {
    match sizes.split_first() {
        None => items.first().map_or(Value::Unknown, |x| Value::Number(*x)),
        Some((&count, rest)) => {
            let stride: usize = rest.iter().product();
            Value::Array(
                (0..count)
                    .map(|i| shaped(&items[i * stride..(i + 1) * stride], rest))
                    .collect(),
            )
        }
    }
}

/// `zeros(n, m, ...)` and `ones(...)`: an array of the given sizes filled with `value`.
fn filled(args: &[Value], value: f64) -> Value {
    let sizes: Option<Vec<f64>> = args.iter().map(Value::as_number).collect();
    match sizes {
        Some(sizes)
            if !sizes.is_empty()
                && sizes.iter().all(|n| *n >= 0.0 && n.fract() == 0.0)
                && sizes.iter().product::<f64>() <= 1e7 =>
        {
            sizes.iter().rev().fold(Value::Number(value), |inner, n| {
                Value::Array(vec![inner; *n as usize])
            })
        }
        _ => Value::Unknown,
    }
}
