//! Arithmetic on values: element-wise operations with broadcasting, matrix products, and the
//! conversions between values and plain vectors and matrices that the built-ins and the
//! transformations compute with.

use super::Value;
use crate::model::ast::BinaryOp;

/// `f` applied to every number of `value`; `Unknown` when it holds anything else.
pub(super) fn map_numbers(value: &Value, f: &dyn Fn(f64) -> f64) -> Value {
    match value {
        Value::Number(x) => Value::Number(f(*x)),
        Value::Array(items) => {
            Value::Array(items.iter().map(|item| map_numbers(item, f)).collect())
        }
        _ => Value::Unknown,
    }
}

/// Element-wise with broadcasting of numbers over arrays; arrays of different lengths give
/// `Unknown` (AnyBody would report them at load time, but the evaluator does not know every
/// rule, and a false alarm is worse than a miss).
pub(super) fn zip_numbers(a: &Value, b: &Value, f: &dyn Fn(f64, f64) -> f64) -> Value {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => Value::Number(f(*x, *y)),
        (Value::Array(items), Value::Number(_)) => {
            Value::Array(items.iter().map(|item| zip_numbers(item, b, f)).collect())
        }
        (Value::Number(_), Value::Array(items)) => {
            Value::Array(items.iter().map(|item| zip_numbers(a, item, f)).collect())
        }
        (Value::Array(left), Value::Array(right)) if left.len() == right.len() => Value::Array(
            left.iter()
                .zip(right)
                .map(|(x, y)| zip_numbers(x, y, f))
                .collect(),
        ),
        _ => Value::Unknown,
    }
}

/// A comparison of two numbers or two strings, as 1 or 0.
pub(super) fn compare(a: &Value, b: &Value, test: impl Fn(std::cmp::Ordering) -> bool) -> Value {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => match x.partial_cmp(y) {
            Some(ordering) => Value::Number(f64::from(u8::from(test(ordering)))),
            None => Value::Unknown,
        },
        (Value::Str(x), Value::Str(y)) => Value::Number(f64::from(u8::from(test(x.cmp(y))))),
        _ => Value::Unknown,
    }
}

/// The rows of a matrix of numbers.
pub(super) fn matrix(value: &Value) -> Option<Vec<Vec<f64>>> {
    let Value::Array(rows) = value else {
        return None;
    };
    rows.iter()
        .map(|row| match row {
            Value::Array(cells) => cells.iter().map(Value::as_number).collect(),
            _ => None,
        })
        .collect()
}

/// The numbers of a vector.
pub(super) fn vector(value: &Value) -> Option<Vec<f64>> {
    match value {
        Value::Array(items) => items.iter().map(Value::as_number).collect(),
        _ => None,
    }
}

/// A matrix value from its rows.
pub(super) fn from_matrix(rows: Vec<Vec<f64>>) -> Value {
    Value::Array(
        rows.into_iter()
            .map(|row| Value::Array(row.into_iter().map(Value::Number).collect()))
            .collect(),
    )
}

/// A vector value from its numbers.
pub(super) fn from_vector(items: Vec<f64>) -> Value {
    Value::Array(items.into_iter().map(Value::Number).collect())
}

/// `*`: scalar times anything, matrix times matrix or vector, vector times matrix, and
/// element-wise for vectors of one length.
pub(super) fn multiply(a: &Value, b: &Value) -> Value {
    let (sa, sb) = (a.shape(), b.shape());
    match (sa.as_deref(), sb.as_deref()) {
        (Some([]), _) | (_, Some([])) => zip_numbers(a, b, &|x, y| x * y),
        (Some([_, k]), Some([k2, _])) if k == k2 => {
            let (Some(m), Some(n)) = (matrix(a), matrix(b)) else {
                return Value::Unknown;
            };
            let columns = n.first().map_or(0, Vec::len);
            from_matrix(
                m.iter()
                    .map(|row| {
                        (0..columns)
                            .map(|j| row.iter().zip(&n).map(|(x, r)| x * r[j]).sum())
                            .collect()
                    })
                    .collect(),
            )
        }
        (Some([_, k]), Some([k2])) if k == k2 => {
            let (Some(m), Some(v)) = (matrix(a), vector(b)) else {
                return Value::Unknown;
            };
            from_vector(
                m.iter()
                    .map(|row| row.iter().zip(&v).map(|(x, y)| x * y).sum())
                    .collect(),
            )
        }
        (Some([k]), Some([k2, _])) if k == k2 => {
            let (Some(v), Some(m)) = (vector(a), matrix(b)) else {
                return Value::Unknown;
            };
            let columns = m.first().map_or(0, Vec::len);
            from_vector(
                (0..columns)
                    .map(|j| v.iter().zip(&m).map(|(x, row)| x * row[j]).sum())
                    .collect(),
            )
        }
        (Some([k]), Some([k2])) if k == k2 => zip_numbers(a, b, &|x, y| x * y),
        _ => Value::Unknown,
    }
}

/// The message when `op` cannot combine `a` and `b` because of their shapes: element-wise
/// operands of the same rank but other sizes (`{1, 2, 3} + {1, 2}`), or a product whose inner
/// sizes differ. `None` when the shapes fit, or when one of the values is not fully known, is
/// empty, or its rank leaves the rule in doubt (a matrix with a vector in an element-wise
/// operation).
pub(super) fn shapes_unfit(op: BinaryOp, a: &Value, b: &Value) -> Option<String> {
    let (sa, sb) = (a.shape()?, b.shape()?);
    // An empty array is most often a search that found none of the built-in members AnyBody
    // has (`ObjSearchRecursive(..., "r", "AnyFloat")`): its size is in doubt.
    if sa.is_empty() || sb.is_empty() || sa.contains(&0) || sb.contains(&0) {
        return None;
    }
    let unfit = match op {
        BinaryOp::Mul => match (sa.as_slice(), sb.as_slice()) {
            ([_, k], [k2, _]) | ([_, k], [k2]) | ([k], [k2, _]) | ([k], [k2]) => k != k2,
            _ => false,
        },
        BinaryOp::Add | BinaryOp::Sub | BinaryOp::Div | BinaryOp::Pow => {
            sa.len() == sb.len() && sa != sb
        }
        _ => false,
    };
    let symbol = arithmetic_symbol(op)?;
    unfit.then(|| {
        format!(
            "The operands of '{symbol}' do not fit: {} and {}",
            a.describe(),
            b.describe()
        )
    })
}

/// How an arithmetic operator is written; `None` for the others.
fn arithmetic_symbol(op: BinaryOp) -> Option<&'static str> {
    Some(match op {
        BinaryOp::Add => "+",
        BinaryOp::Sub => "-",
        BinaryOp::Mul => "*",
        BinaryOp::Div => "/",
        BinaryOp::Pow => "^",
        _ => return None,
    })
}

/// The message when `op` cannot combine `a` and `b` because one is text: a string joined to
/// numbers (`"Trial" + 3`: AnyScript turns no number into text, `strval` does), or a string in
/// an operation other than `+`. `None` unless both values are fully known.
pub(super) fn text_unfit(op: BinaryOp, a: &Value, b: &Value) -> Option<String> {
    let is_text = |value: &Value| match value {
        Value::Str(_) => true,
        Value::Array(items) => {
            !items.is_empty() && items.iter().all(|item| matches!(item, Value::Str(_)))
        }
        _ => false,
    };
    let (text_a, text_b) = (is_text(a), is_text(b));
    let (numbers_a, numbers_b) = (a.shape().is_some(), b.shape().is_some());
    let symbol = arithmetic_symbol(op)?;
    let unfit = if op == BinaryOp::Add {
        (text_a && numbers_b) || (numbers_a && text_b)
    } else {
        let both_known = (text_a || numbers_a) && (text_b || numbers_b);
        both_known && (text_a || text_b)
    };
    unfit.then(|| {
        let hint = if op == BinaryOp::Add {
            "; strval gives a number's text"
        } else {
            ""
        };
        format!(
            "The operands of '{symbol}' do not fit: {} and {}{hint}",
            a.describe(),
            b.describe()
        )
    })
}

/// `'`: a matrix's rows as columns.
pub(super) fn transpose(value: Value) -> Value {
    match matrix(&value) {
        Some(rows) if !rows.is_empty() => {
            let columns = rows[0].len();
            if rows.iter().any(|row| row.len() != columns) {
                return Value::Unknown;
            }
            from_matrix(
                (0..columns)
                    .map(|j| rows.iter().map(|row| row[j]).collect())
                    .collect(),
            )
        }
        // A vector transposed stays a vector: AnyScript does not tell rows from columns.
        _ => transpose_rows(value),
    }
}

/// Appends the numbers of `value` (row-major) to `out`; `false` when it holds anything else.
pub fn flatten(value: &Value, out: &mut Vec<f64>) -> bool {
    match value {
        Value::Number(x) => {
            out.push(*x);
            true
        }
        Value::Array(items) => items.iter().all(|item| flatten(item, out)),
        _ => false,
    }
}

/// A rectangular array of rows transposed entry by entry, its unknown entries kept in place
/// (AMMR takes `M'[0]`, the first column of a matrix whose other column is not known at load
/// time); anything else unchanged.
fn transpose_rows(value: Value) -> Value {
    let transposed = {
        let Value::Array(rows) = &value else {
            return value;
        };
        let cells: Option<Vec<&Vec<Value>>> = rows
            .iter()
            .map(|row| match row {
                Value::Array(cells) => Some(cells),
                _ => None,
            })
            .collect();
        cells
            .filter(|cells| {
                !cells.is_empty()
                    && !cells[0].is_empty()
                    && cells.iter().all(|row| row.len() == cells[0].len())
                    && cells
                        .iter()
                        .copied()
                        .flatten()
                        .all(|cell| !matches!(cell, Value::Array(_)))
            })
            .map(|cells| {
                Value::Array(
                    (0..cells[0].len())
                        .map(|j| Value::Array(cells.iter().map(|row| row[j].clone()).collect()))
                        .collect(),
                )
            })
    };
    transposed.unwrap_or(value)
}
