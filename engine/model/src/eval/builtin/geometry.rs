//! Vectors and matrices in space: norms, cross products, rotations, diagonals, transposes and
//! identities.

use super::{Builtin, number};
use crate::eval::Value;
use crate::eval::values::{from_matrix, from_vector, matrix, transpose, vector};

/// The geometric functions.
pub(super) const FUNCTIONS: &[Builtin] = &[
    Builtin::between("vnorm", 1, 2, vnorm),
    Builtin::fixed("cross", 2, |args| {
        match (args.first().and_then(vector), args.get(1).and_then(vector)) {
            (Some(a), Some(b)) if a.len() == 3 && b.len() == 3 => from_vector(vec![
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]),
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("normalize", 1, |args| match args.first().and_then(vector) {
        Some(v) => {
            let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 0.0 {
                from_vector(v.iter().map(|x| x / norm).collect())
            } else {
                Value::Unknown
            }
        }
        None => Value::Unknown,
    }),
    Builtin::fixed("skewmat3d", 1, |args| {
        match args.first().and_then(vector).as_deref() {
            Some(&[x, y, z]) => {
                from_matrix(vec![vec![0.0, -z, y], vec![z, 0.0, -x], vec![-y, x, 0.0]])
            }
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("RotMat", 2, |args| {
        match (number(args, 0), number(args, 1)) {
            (Some(angle), Some(axis)) => rot_mat(angle, axis).unwrap_or(Value::Unknown),
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("RotMat", 3, |args| {
        match (
            args[0].shape().as_deref() == Some(&[3]),
            args.iter().map(vector).collect::<Option<Vec<_>>>(),
        ) {
            (true, Some(points)) if points.iter().all(|p| p.len() == 3) => {
                frame_from_points(&points[0], &points[1], &points[2]).unwrap_or(Value::Unknown)
            }
            _ => Value::Unknown,
        }
    }),
    Builtin::fixed("diag", 1, |args| match args.first().and_then(vector) {
        Some(v) if v.len() <= 3000 => from_matrix(
            (0..v.len())
                .map(|i| {
                    (0..v.len())
                        .map(|j| if i == j { v[i] } else { 0.0 })
                        .collect()
                })
                .collect(),
        ),
        _ => Value::Unknown,
    }),
    Builtin::fixed("diagonal", 1, |args| match args.first().and_then(matrix) {
        Some(m) if m.iter().all(|row| row.len() == m[0].len()) => from_vector(
            (0..m.len().min(m.first().map_or(0, Vec::len)))
                .map(|i| m[i][i])
                .collect(),
        ),
        _ => Value::Unknown,
    }),
    Builtin::fixed("transpose", 1, |args| {
        args.first().cloned().map_or(Value::Unknown, transpose)
    }),
    Builtin::between("eye", 1, 2, |args| match number(args, 0) {
        Some(n) if (0.0..=1000.0).contains(&n) => {
            let n = n as usize;
            from_matrix(
                (0..n)
                    .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
                    .collect(),
            )
        }
        _ => Value::Unknown,
    }),
];

/// `vnorm(v [, p])`: the p-norm (2 unless given) of a vector, or of each column of a matrix.
fn vnorm(args: &[Value]) -> Value {
    let power = match args.get(1) {
        None => 2.0,
        Some(p) => match p.as_number() {
            Some(p) if p >= 1.0 => p,
            _ => return Value::Unknown,
        },
    };
    let norm = |v: &[f64]| {
        v.iter()
            .map(|x| x.abs().powf(power))
            .sum::<f64>()
            .powf(1.0 / power)
    };
    match args.first() {
        // A number is a vector of one (AMMR's finger bones: `vnorm(a[1] - b[1], 2)`).
        Some(Value::Number(x)) => Value::Number(x.abs()),
        Some(value) if value.shape().is_some_and(|s| s.len() == 1) => {
            vector(value).map_or(Value::Unknown, |v| Value::Number(norm(&v)))
        }
        // A matrix: the norm of each column. **(I)** AMMR's ellipsoids take their
        // `Radius` as `vnorm(P)` of a matrix whose columns are the scaled semi-axes.
        Some(value) => match matrix(value) {
            Some(rows) if !rows.is_empty() && rows.iter().all(|r| r.len() == rows[0].len()) => {
                from_vector(
                    (0..rows[0].len())
                        .map(|j| norm(&rows.iter().map(|r| r[j]).collect::<Vec<_>>()))
                        .collect(),
                )
            }
            _ => Value::Unknown,
        },
        None => Value::Unknown,
    }
}

/// The rotation by `angle` about axis `axis` (0, 1 or 2: x, y or z).
fn rot_mat(angle: f64, axis: f64) -> Option<Value> {
    let (s, c) = angle.sin_cos();
    let rows = match axis as i64 {
        0 => vec![vec![1.0, 0.0, 0.0], vec![0.0, c, -s], vec![0.0, s, c]],
        1 => vec![vec![c, 0.0, s], vec![0.0, 1.0, 0.0], vec![-s, 0.0, c]],
        2 => vec![vec![c, -s, 0.0], vec![s, c, 0.0], vec![0.0, 0.0, 1.0]],
        _ => return None,
    };
    Some(from_matrix(rows))
}

/// `RotMat(p0, p1, p2)`: the axes (as columns) of the frame with its x axis from `p0` towards
/// `p1`, its y axis in the plane of the three points on the side of `p2`, and z = x × y. **(I)**
/// The manual's wording is not at hand; this is the reading under which AMMR's anatomical
/// frames come out as the ISB frames its comments name (the thigh's
/// `RotMat(hip, knee centre, medial epicondyle)·RotMat(π/2,x)·RotMat(π/2,z)` gives X anterior,
/// Y from knee to hip, Z lateral). Points in a line give no frame.
fn frame_from_points(p0: &[f64], p1: &[f64], p2: &[f64]) -> Option<Value> {
    let difference = |a: &[f64], b: &[f64]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: &[f64; 3], b: &[f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let unit = |a: [f64; 3]| {
        let norm = dot(&a, &a).sqrt();
        (norm > 1e-300 && norm.is_finite()).then(|| a.map(|c| c / norm))
    };
    let x = unit(difference(p1, p0))?;
    let towards = difference(p2, p0);
    let along = dot(&towards, &x);
    let y = unit([
        towards[0] - along * x[0],
        towards[1] - along * x[1],
        towards[2] - along * x[2],
    ])?;
    let z = [
        x[1] * y[2] - x[2] * y[1],
        x[2] * y[0] - x[0] * y[2],
        x[0] * y[1] - x[1] * y[0],
    ];
    Some(from_matrix(
        (0..3).map(|row| vec![x[row], y[row], z[row]]).collect(),
    ))
}
